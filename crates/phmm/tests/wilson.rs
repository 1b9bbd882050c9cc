//! Wilson & Bobick's linear PHMM on a synthetic family whose state means truly depend
//! linearly on a 2-D parameter.

#![allow(clippy::unwrap_used)] // tests may unwrap (CONVENTIONS.md)

use nalgebra::{DMatrix, DVector};
use oac_core::{rng_from_seed, Gaussian};
use phmm::hmm::{BaumWelch, CovarianceKind, Hmm, Transitions, Workspace};
use phmm::wilson::{LinearPhmm, WilsonParams, WilsonRecogniseParams};
use phmm::Error;

const N: usize = 8;
const DIM: usize = 3;
const T: usize = 32;
const D_MIN: usize = 3;
const D_MAX: usize = 5;
const SIGMA: f64 = 0.1;

/// The true model: well separated offsets, slopes of order 1, σ = 0.1 per axis.
fn truth() -> LinearPhmm {
    let emissions = (0..N)
        .map(|j| {
            let j = j as f64;
            Gaussian::diagonal(
                DVector::from_vec(vec![j, (0.7 * j).sin(), 0.3 * j]),
                DVector::from_element(DIM, SIGMA * SIGMA),
            )
            .unwrap()
        })
        .collect();
    let base = Hmm::left_right_with_durations(emissions, D_MIN, D_MAX).unwrap();
    let slopes = (0..N)
        .map(|j| {
            let j = j as f64;
            DMatrix::from_row_slice(
                DIM,
                2,
                &[
                    0.5 * (0.9 * j).cos(),
                    0.3,
                    1.0,
                    -0.8 + 0.1 * j,
                    0.2 * j - 0.6,
                    0.9 * (1.3 * j).sin(),
                ],
            )
        })
        .collect();
    LinearPhmm::new(base, slopes, vec![[0.0, 1.0]; 2]).unwrap()
}

/// 3×3 raster over [0, 1]², `reps` sampled sequences per position.
fn training_set(model: &LinearPhmm, reps: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let mut rng = rng_from_seed(seed);
    let (mut seqs, mut params) = (Vec::new(), Vec::new());
    for u in [0.0, 0.5, 1.0] {
        for v in [0.0, 0.5, 1.0] {
            let hmm = model.model_at(&[u, v]).unwrap();
            for _ in 0..reps {
                seqs.push(hmm.sample(T, &mut rng).unwrap().observations);
                params.push(vec![u, v]);
            }
        }
    }
    (seqs, params)
}

fn global_init(seqs: &[&[f64]]) -> Hmm {
    let mut init = Hmm::left_right_with_durations_from_segments(
        seqs,
        DIM,
        N,
        D_MIN,
        D_MAX,
        CovarianceKind::Diagonal,
        1e-6,
    )
    .unwrap();
    BaumWelch {
        max_iterations: 10,
        covariance: CovarianceKind::Diagonal,
        ..BaumWelch::default()
    }
    .fit(&mut init, seqs)
    .unwrap();
    init
}

fn settings() -> WilsonParams {
    WilsonParams {
        covariance: CovarianceKind::Diagonal,
        max_iterations: 30,
        ..WilsonParams::default()
    }
}

fn trained() -> (LinearPhmm, phmm::FitReport) {
    let (seqs, params) = training_set(&truth(), 6, 11);
    let refs: Vec<&[f64]> = seqs.iter().map(Vec::as_slice).collect();
    let init = global_init(&refs);
    LinearPhmm::train(&init, &refs, &params, &settings()).unwrap()
}

#[test]
fn training_recovers_slopes_and_offsets_and_never_decreases_the_likelihood() {
    let (model, report) = trained();
    let lls = &report.log_likelihoods;
    assert!(report.iterations >= 2, "{report:?}");
    for w in lls.windows(2) {
        assert!(w[1] >= w[0] - 1e-9 * w[0].abs(), "{lls:?}");
    }
    // The linear model explains the family much better than the global one (W = 0).
    assert!(lls[lls.len() - 1] > lls[0] + 100.0, "{lls:?}");
    let truth = truth();
    let mut max_w: f64 = 0.0;
    let mut max_mu: f64 = 0.0;
    for j in 0..N {
        max_w = max_w.max((&model.slopes()[j] - &truth.slopes()[j]).amax());
        max_mu = max_mu.max((model.offsets()[j] - truth.offsets()[j]).amax());
        let var = model.base().emissions()[j].covariance().diagonal();
        for v in var.iter() {
            // σ = 0.1 recovered within 30 % (≈ 54 samples per state).
            assert!((v.sqrt() - SIGMA).abs() < 0.03, "state {j}: var {v}");
        }
    }
    // 6 × 9 sequences, ≈ 4 samples per state each, σ = 0.1: standard errors ≈ 0.03.
    assert!(max_w < 0.12, "slope error {max_w}");
    assert!(max_mu < 0.08, "offset error {max_mu}");
    assert_eq!(model.param_range(), &[[0.0, 1.0], [0.0, 1.0]]);
    assert_eq!(model.param_mean(), &[0.5, 0.5]);
}

/// From a poor start (uniform segmentation, no Baum-Welch) with full covariances and
/// transition re-estimation EM takes many steps; none may lose likelihood.
#[test]
fn training_from_uniform_segmentation_is_monotone() {
    let (seqs, params) = training_set(&truth(), 3, 17);
    let refs: Vec<&[f64]> = seqs.iter().map(Vec::as_slice).collect();
    let init = Hmm::left_right_with_durations_from_segments(
        &refs,
        DIM,
        N,
        D_MIN,
        D_MAX,
        CovarianceKind::Full,
        1e-6,
    )
    .unwrap();
    let settings = WilsonParams {
        max_iterations: 40,
        tolerance: 1e-9,
        ..WilsonParams::default()
    };
    let (_, report) = LinearPhmm::train(&init, &refs, &params, &settings).unwrap();
    let lls = &report.log_likelihoods;
    assert!(report.iterations >= 3, "{report:?}");
    for w in lls.windows(2) {
        assert!(w[1] >= w[0] - 1e-9 * w[0].abs(), "{lls:?}");
    }
}

#[test]
fn training_is_deterministic() {
    let (a, ra) = trained();
    let (b, rb) = trained();
    assert_eq!(a, b);
    assert_eq!(ra, rb);
}

/// With every training parameter 0 the design `Ω = [0, 0, 1]` has rank 1: the slopes
/// must stay 0 and one EM iteration must equal one Baum-Welch step of the model at 0
/// (same responsibilities, same pooled transition statistics) — for the duration and
/// the plain left-right forms, full covariances.
#[test]
fn one_iteration_at_a_single_parameter_equals_baum_welch() {
    let (seqs, _) = training_set(&truth(), 2, 5);
    let refs: Vec<&[f64]> = seqs.iter().map(Vec::as_slice).collect();
    let params = vec![vec![0.0, 0.0]; refs.len()];
    let dur = Hmm::left_right_with_durations_from_segments(
        &refs,
        DIM,
        N,
        D_MIN,
        D_MAX,
        CovarianceKind::Full,
        1e-6,
    )
    .unwrap();
    let lr = Hmm::left_right_from_segments(&refs, DIM, N, CovarianceKind::Full, 1e-6).unwrap();
    for init in [dur, lr] {
        let settings = WilsonParams {
            max_iterations: 1,
            tolerance: 0.0,
            ..WilsonParams::default()
        };
        let (model, report) = LinearPhmm::train(&init, &refs, &params, &settings).unwrap();
        assert_eq!(report.iterations, 1);
        let mut bw = init.clone();
        let ll0 = BaumWelch::default()
            .step(&mut bw, &refs, &mut Workspace::new())
            .unwrap();
        assert!((report.log_likelihoods[0] - ll0).abs() < 1e-9 * ll0.abs());
        for w in model.slopes() {
            assert!(w.amax() < 1e-9, "{w}");
        }
        let ours = model.model_at(&[0.0, 0.0]).unwrap();
        for (a, b) in ours.emissions().iter().zip(bw.emissions()) {
            assert!((a.mean() - b.mean()).amax() < 1e-9);
            assert!((a.covariance() - b.covariance()).amax() < 1e-9);
        }
        match (ours.transitions(), bw.transitions()) {
            (
                Transitions::Durations { log_pmf: a, .. },
                Transitions::Durations { log_pmf: b, .. },
            ) => {
                for (ra, rb) in a.iter().zip(b) {
                    for (x, y) in ra.iter().zip(rb) {
                        assert!(
                            (x.exp() - y.exp()).abs() < 1e-9,
                            "durations {ra:?} vs {rb:?}"
                        );
                    }
                }
            }
            (
                Transitions::LeftRight { stay: a, next: an },
                Transitions::LeftRight { stay: b, next: bn },
            ) => {
                for (x, y) in a.iter().chain(an).zip(b.iter().chain(bn)) {
                    assert!((x.exp() - y.exp()).abs() < 1e-9);
                }
            }
            other => panic!("transition forms differ: {other:?}"),
        }
    }
}

#[test]
fn recognition_recovers_a_known_parameter() {
    let (model, _) = trained();
    let truth = truth();
    let mut rng = rng_from_seed(99);
    let mut ws = Workspace::new();
    let settings = WilsonRecogniseParams::unit_box(2, 0.1).unwrap();
    for theta in [[0.3, 0.7], [0.8, 0.15], [0.55, 0.45]] {
        let seq = truth
            .model_at(&theta)
            .unwrap()
            .sample(T, &mut rng)
            .unwrap()
            .observations;
        let r = model.recognise(&seq, &settings, &mut ws).unwrap();
        let err = ((r.theta[0] - theta[0]).powi(2) + (r.theta[1] - theta[1]).powi(2)).sqrt();
        assert!(err < 0.08, "θ {theta:?} → {:?} (error {err})", r.theta);
        assert_eq!(r.starts, 10);
        // The result is a local maximum: nearby parameters are no better.
        let ll = model.log_likelihood(&seq, &r.theta, &mut ws).unwrap();
        assert!((ll - r.log_likelihood).abs() < 1e-9 * ll.abs());
        for delta in [[0.02, 0.0], [-0.02, 0.0], [0.0, 0.02], [0.0, -0.02]] {
            let p = [r.theta[0] + delta[0], r.theta[1] + delta[1]];
            assert!(model.log_likelihood(&seq, &p, &mut ws).unwrap() <= ll + 1e-9 * ll.abs());
        }
    }
}

#[test]
fn recognition_respects_the_box() {
    let truth = truth();
    let mut rng = rng_from_seed(7);
    let mut ws = Workspace::new();
    let seq = truth
        .model_at(&[1.6, 0.4])
        .unwrap()
        .sample(T, &mut rng)
        .unwrap()
        .observations;
    let free = truth
        .recognise(&seq, &WilsonRecogniseParams::default(), &mut ws)
        .unwrap();
    assert!((free.theta[0] - 1.6).abs() < 0.1, "{free:?}");
    let boxed = WilsonRecogniseParams::unit_box(2, 0.1).unwrap();
    let r = truth.recognise(&seq, &boxed, &mut ws).unwrap();
    assert!((r.theta[0] - 1.1).abs() < 1e-9, "{r:?}");
    // θ₁ is the maximiser on the face θ₀ = 1.1 (it need not be 0.4: the slopes couple
    // the coordinates, and the model is wrong there).
    for k in 0..=24 {
        let v = -0.1 + 1.2 * k as f64 / 24.0;
        let ll = truth.log_likelihood(&seq, &[1.1, v], &mut ws).unwrap();
        assert!(ll <= r.log_likelihood + 1e-6, "θ₁ = {v}: {ll} > {r:?}");
    }
    assert!(r.log_likelihood < free.log_likelihood);
    // EM from one start also stays in the box and never loses likelihood.
    let one = truth
        .recognise_from(&seq, &[0.0, 0.0], &boxed, &mut ws)
        .unwrap();
    let ll0 = truth.log_likelihood(&seq, &[0.0, 0.0], &mut ws).unwrap();
    assert!(one.log_likelihood >= ll0);
    assert!(one.theta.iter().all(|&v| (-0.1..=1.1).contains(&v)));
}

#[test]
fn model_at_a_training_parameter_fits_its_sequences_better_than_far_away() {
    let (model, _) = trained();
    let (seqs, params) = training_set(&truth(), 2, 23);
    let mut ws = Workspace::new();
    for (seq, theta) in seqs.iter().zip(&params) {
        let far = [1.0 - theta[0], 1.0 - theta[1]];
        if far == [theta[0], theta[1]] {
            continue; // the centre of the raster
        }
        let near = model.log_likelihood(seq, theta, &mut ws).unwrap();
        let away = model.log_likelihood(seq, &far, &mut ws).unwrap();
        assert!(near > away + 10.0, "θ {theta:?}: {near} vs {away}");
    }
}

#[test]
fn bad_input_is_an_error() {
    let (seqs, params) = training_set(&truth(), 1, 3);
    let refs: Vec<&[f64]> = seqs.iter().map(Vec::as_slice).collect();
    let init = truth().base().clone();
    let s = settings();
    assert!(matches!(
        LinearPhmm::train(&init, &refs, &params[1..], &s),
        Err(Error::DimensionMismatch { .. })
    ));
    let mut nan = params.clone();
    nan[3][1] = f64::NAN;
    assert!(matches!(
        LinearPhmm::train(&init, &refs, &nan, &s),
        Err(Error::NonFinite { .. })
    ));
    let mut ragged = params.clone();
    ragged[2].push(0.0);
    assert!(matches!(
        LinearPhmm::train(&init, &refs, &ragged, &s),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        LinearPhmm::train(&init, &[], &[], &s),
        Err(Error::Empty { .. })
    ));
    let empty_theta = vec![Vec::new(); refs.len()];
    assert!(LinearPhmm::train(&init, &refs, &empty_theta, &s).is_err());
    let bad_floor = WilsonParams {
        variance_floor: 0.0,
        ..s.clone()
    };
    assert!(LinearPhmm::train(&init, &refs, &params, &bad_floor).is_err());
    // A sequence of the wrong width.
    let short = [0.0; 7];
    let mut refs2 = refs.clone();
    refs2[0] = &short;
    assert!(LinearPhmm::train(&init, &refs2, &params, &s).is_err());

    let m = truth();
    let mut ws = Workspace::new();
    assert!(matches!(
        m.model_at(&[0.5]),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        m.model_at(&[0.5, f64::NAN]),
        Err(Error::NonFinite { .. })
    ));
    assert!(m.model_at(&[f64::MAX, f64::MAX]).is_err());
    assert!(m
        .log_likelihood(&seqs[0], &[f64::INFINITY, 0.0], &mut ws)
        .is_err());
    let bad_bounds = WilsonRecogniseParams {
        bounds: Some(vec![[0.0, 1.0]]),
        ..WilsonRecogniseParams::default()
    };
    assert!(m.recognise(&seqs[0], &bad_bounds, &mut ws).is_err());
    let inverted = WilsonRecogniseParams {
        bounds: Some(vec![[1.0, 0.0]; 2]),
        ..WilsonRecogniseParams::default()
    };
    assert!(m.recognise(&seqs[0], &inverted, &mut ws).is_err());
    let huge_grid = WilsonRecogniseParams {
        grid: 100,
        ..WilsonRecogniseParams::default()
    };
    assert!(m.recognise(&seqs[0], &huge_grid, &mut ws).is_err());
    assert!(WilsonRecogniseParams::unit_box(2, f64::NAN).is_err());
    assert!(m
        .recognise_from(&seqs[0], &[0.0], &WilsonRecogniseParams::default(), &mut ws)
        .is_err());
    assert!(m
        .recognise(
            &seqs[0][..DIM * 5],
            &WilsonRecogniseParams::default(),
            &mut ws
        )
        .is_err());

    // Constructor checks.
    let base = m.base().clone();
    let slopes = m.slopes().to_vec();
    assert!(LinearPhmm::new(base.clone(), slopes[1..].to_vec(), vec![[0.0, 1.0]; 2]).is_err());
    assert!(LinearPhmm::new(base.clone(), slopes.clone(), vec![[0.0, 1.0]]).is_err());
    assert!(LinearPhmm::new(base.clone(), slopes.clone(), vec![[1.0, 0.0]; 2]).is_err());
    let mut wide = slopes.clone();
    wide[2] = DMatrix::zeros(DIM + 1, 2);
    assert!(LinearPhmm::new(base.clone(), wide, vec![[0.0, 1.0]; 2]).is_err());
    let mut nan_slope = slopes;
    nan_slope[0][(1, 1)] = f64::NAN;
    assert!(LinearPhmm::new(base, nan_slope, vec![[0.0, 1.0]; 2]).is_err());
}

#[test]
fn serde_round_trip_and_validation_on_load() {
    let (model, _) = trained();
    let json = model.to_json().unwrap();
    let back = LinearPhmm::from_json(&json).unwrap();
    assert_eq!(model, back);
    let (seqs, _) = training_set(&truth(), 1, 4);
    let mut ws = Workspace::new();
    let a = model
        .log_likelihood(&seqs[0], &[0.2, 0.9], &mut ws)
        .unwrap();
    let b = back.log_likelihood(&seqs[0], &[0.2, 0.9], &mut ws).unwrap();
    assert_eq!(a, b);

    // Drop one slope: the sizes no longer agree.
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["slopes"].as_array_mut().unwrap().pop();
    assert!(LinearPhmm::from_json(&v.to_string()).is_err());
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["param_range"].as_array_mut().unwrap().pop();
    assert!(LinearPhmm::from_json(&v.to_string()).is_err());
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["param_mean"] = serde_json::json!([0.5]);
    assert!(LinearPhmm::from_json(&v.to_string()).is_err());
}
