//! The SVM: dual optimality (KKT), closed-form cases, shrinking, multi-class voting,
//! determinism, serde and bad input. The libsvm oracle comparison is in
//! `tests/svm_libsvm.rs`.

#![allow(clippy::unwrap_used)]

use oac_core::rng_from_seed;
use primitives_crf::svm::{grid_search, solve_binary, Precision, Svm, SvmParams, SvmWorkspace};
use primitives_crf::Error;
use rand::RngExt;
use rand_distr::{Distribution, Normal};

/// `n` points per class around `k` centres on a circle of radius `r` in 2-D (+ noise).
fn blobs(k: usize, n: usize, r: f64, sigma: f64, seed: u64) -> (Vec<f64>, Vec<usize>) {
    let mut rng = rng_from_seed(seed);
    let noise = Normal::new(0.0, sigma).unwrap();
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for i in 0..n * k {
        let c = i % k;
        let a = std::f64::consts::TAU * c as f64 / k as f64;
        x.push(r * a.cos() + noise.sample(&mut rng));
        x.push(r * a.sin() + noise.sample(&mut rng));
        y.push(c);
    }
    (x, y)
}

fn rbf(a: &[f64], b: &[f64], gamma: f64) -> f64 {
    (-gamma * a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum::<f64>()).exp()
}

#[test]
fn two_points_have_the_closed_form_solution() {
    // α₁ = α₂ = a minimises ½ a² (2 − 2k) − 2a: a = 1 / (1 − k); ρ = 0 by symmetry.
    let x = [0.0, 0.0, 1.0, 0.5];
    let gamma = 0.7;
    let k = rbf(&x[..2], &x[2..], gamma);
    let params = SvmParams {
        c: 100.0,
        gamma,
        tol: 1e-10,
        precision: Precision::F64,
        ..SvmParams::default()
    };
    let s = solve_binary(&x, 2, &[1.0, -1.0], &params).unwrap();
    let a = 1.0 / (1.0 - k);
    assert!(
        (s.alpha[0] - a).abs() < 1e-9 && (s.alpha[1] - a).abs() < 1e-9,
        "{:?} vs {a}",
        s.alpha
    );
    assert!(s.rho.abs() < 1e-9);
    // With C below a, both sit at the bound.
    let s = solve_binary(
        &x,
        2,
        &[1.0, -1.0],
        &SvmParams {
            c: 0.5 * a,
            ..params
        },
    )
    .unwrap();
    assert!((s.alpha[0] - 0.5 * a).abs() < 1e-12 && (s.alpha[1] - 0.5 * a).abs() < 1e-12);
}

/// KKT conditions at the solution, checked from scratch (not from the solver's
/// gradient): feasibility, and `m(α) − M(α) ≤ tol` with a freshly computed gradient.
fn check_kkt(x: &[f64], y: &[f64], p: &SvmParams, alpha: &[f64]) -> f64 {
    let l = y.len();
    let sum: f64 = alpha.iter().zip(y).map(|(a, b)| a * b).sum();
    assert!(sum.abs() < 1e-9, "yᵀα = {sum}");
    assert!(alpha.iter().all(|&a| (0.0..=p.c).contains(&a)));
    let (mut m_up, mut m_low) = (f64::NEG_INFINITY, f64::INFINITY);
    for t in 0..l {
        let g: f64 = (0..l)
            .map(|s| {
                y[t] * y[s] * rbf(&x[2 * t..2 * t + 2], &x[2 * s..2 * s + 2], p.gamma) * alpha[s]
            })
            .sum::<f64>()
            - 1.0;
        let v = -y[t] * g;
        let up = (y[t] > 0.0 && alpha[t] < p.c) || (y[t] < 0.0 && alpha[t] > 0.0);
        let low = (y[t] > 0.0 && alpha[t] > 0.0) || (y[t] < 0.0 && alpha[t] < p.c);
        if up {
            m_up = m_up.max(v);
        }
        if low {
            m_low = m_low.min(v);
        }
    }
    m_up - m_low
}

#[test]
fn smo_reaches_the_dual_optimum_with_and_without_shrinking() {
    let (x, labels) = blobs(2, 80, 1.0, 0.8, 3);
    let y: Vec<f64> = labels
        .iter()
        .map(|&c| if c == 0 { 1.0 } else { -1.0 })
        .collect();
    for (c, gamma) in [(1.0, 0.5), (10.0, 2.0), (0.1, 0.1)] {
        let base = SvmParams {
            c,
            gamma,
            tol: 1e-5,
            precision: Precision::F64,
            ..SvmParams::default()
        };
        let with = solve_binary(&x, 2, &y, &base).unwrap();
        let without = solve_binary(
            &x,
            2,
            &y,
            &SvmParams {
                shrinking: false,
                ..base.clone()
            },
        )
        .unwrap();
        for s in [&with, &without] {
            let gap = check_kkt(&x, &y, &base, &s.alpha);
            assert!(gap <= 1e-5 + 1e-9, "C = {c}, γ = {gamma}: KKT gap {gap}");
            assert!(s.kkt_violation <= 1e-5 + 1e-9);
        }
        // The dual optimum is unique in value; both runs reach it.
        assert!(
            (with.objective - without.objective).abs() <= 1e-6 * with.objective.abs().max(1.0),
            "{} vs {}",
            with.objective,
            without.objective
        );
        assert!((with.rho - without.rho).abs() < 1e-3);
        // libsvm's f32 kernel storage reaches the same optimum to its rounding.
        let f32_run = solve_binary(
            &x,
            2,
            &y,
            &SvmParams {
                precision: Precision::F32,
                ..base.clone()
            },
        )
        .unwrap();
        assert!(
            (f32_run.objective - with.objective).abs() <= 1e-5 * with.objective.abs().max(1.0),
            "{} vs {}",
            f32_run.objective,
            with.objective
        );
        // A bounded and a free variable exist for the overlapping blobs with small C.
        if c == 1.0 {
            assert!(with.alpha.contains(&c));
            assert!(with.alpha.iter().any(|&a| a > 0.0 && a < c));
        }
    }
}

#[test]
fn a_tiny_cache_gives_the_same_solution() {
    let (x, labels) = blobs(2, 60, 1.0, 0.7, 4);
    let y: Vec<f64> = labels
        .iter()
        .map(|&c| if c == 0 { 1.0 } else { -1.0 })
        .collect();
    let p = SvmParams {
        c: 2.0,
        gamma: 1.0,
        ..SvmParams::default()
    };
    let big = solve_binary(&x, 2, &y, &p).unwrap();
    let small = solve_binary(
        &x,
        2,
        &y,
        &SvmParams {
            cache_mb: 1e-6,
            ..p
        },
    )
    .unwrap();
    assert_eq!(big.alpha, small.alpha);
    assert!(small.kernel_rows > big.kernel_rows);
}

#[test]
fn one_against_one_separates_clusters_and_votes() {
    let (x, y) = blobs(5, 30, 3.0, 0.3, 5);
    let p = SvmParams {
        c: 10.0,
        gamma: 0.5,
        ..SvmParams::default()
    };
    let (svm, report) = Svm::train_with_report(&x, 2, &y, 5, &p).unwrap();
    assert_eq!(svm.pairs().len(), 10);
    assert_eq!(report.pairs.len(), 10);
    assert!(report.pairs.iter().all(|r| r.kkt_violation <= p.tol));
    let pred = svm.predict(&x).unwrap();
    let acc = pred.iter().zip(&y).filter(|(a, b)| a == b).count() as f64 / y.len() as f64;
    assert!(acc > 0.99, "training accuracy {acc}");
    // The decision values vote as predict does.
    let mut ws = SvmWorkspace::new();
    let dv = svm.decision_values(&x[..2], &mut ws).unwrap().to_vec();
    let mut votes = [0usize; 5];
    for (m, f) in svm.pairs().iter().zip(&dv) {
        votes[if *f > 0.0 { m.positive } else { m.negative }] += 1;
    }
    let best = (0..5).fold(0, |b, c| if votes[c] > votes[b] { c } else { b });
    assert_eq!(best, svm.predict_with(&x[..2], &mut ws).unwrap());
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let (x, y) = blobs(4, 40, 1.0, 0.6, 6);
    let p = SvmParams {
        c: 1.0,
        gamma: 1.0,
        ..SvmParams::default()
    };
    let many = Svm::train(&x, 2, &y, 4, &p).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let one = pool.install(|| Svm::train(&x, 2, &y, 4, &p).unwrap());
    assert_eq!(many, one);
    assert_eq!(
        many.predict(&x).unwrap(),
        pool.install(|| one.predict(&x).unwrap())
    );
}

#[test]
fn serde_round_trip_and_validation() {
    let (x, y) = blobs(3, 20, 1.0, 0.5, 7);
    let svm = Svm::train(&x, 2, &y, 3, &SvmParams::default()).unwrap();
    let back = Svm::from_json(&svm.to_json().unwrap()).unwrap();
    assert_eq!(svm, back);
    assert_eq!(svm.predict(&x).unwrap(), back.predict(&x).unwrap());
    // A corrupted file is an error, not a panic.
    let bad = svm.to_json().unwrap().replacen("\"dim\":2", "\"dim\":3", 1);
    assert!(Svm::from_json(&bad).is_err());
    assert!(Svm::from_json("{}").is_err());
}

#[test]
fn grid_search_prefers_a_sensible_width() {
    // Concentric rings: no (nearly) linear boundary separates them.
    let mut rng = rng_from_seed(8);
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for k in 0..150 {
        let c = k % 3;
        let r = 0.5 + c as f64 + 0.15 * (rng.random::<f64>() - 0.5);
        let a = std::f64::consts::TAU * rng.random::<f64>();
        x.extend([r * a.cos(), r * a.sin()]);
        y.push(c);
    }
    let gs = grid_search(
        &x,
        2,
        &y,
        3,
        &[1.0, 10.0],
        &[1e-4, 2.0],
        3,
        1,
        &SvmParams::default(),
    )
    .unwrap();
    assert_eq!(gs.scores.len(), 4);
    assert_eq!(gs.best.1, 2.0, "{:?}", gs.scores);
    assert!(gs.best_accuracy > 0.9, "{:?}", gs.scores);
    let narrow = gs
        .scores
        .iter()
        .filter(|s| s.1 == 1e-4)
        .map(|s| s.2)
        .fold(0.0, f64::max);
    assert!(narrow < 0.8, "{:?}", gs.scores);
}

#[test]
fn bad_input_gives_clear_errors() {
    let (x, y) = blobs(3, 5, 1.0, 0.3, 9);
    let p = SvmParams::default();
    assert!(matches!(
        Svm::train(&[], 2, &[], 3, &p),
        Err(Error::Empty { .. })
    ));
    assert!(matches!(
        Svm::train(&x, 2, &y[1..], 3, &p),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        Svm::train(&x[1..], 2, &y, 3, &p),
        Err(Error::DimensionMismatch { .. })
    ));
    let mut nan = x.clone();
    nan[3] = f64::NAN;
    assert!(matches!(
        Svm::train(&nan, 2, &y, 3, &p),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        Svm::train(&x, 2, &y, 4, &p),
        Err(Error::NoExamples { .. })
    ));
    let mut unknown = y.clone();
    unknown[0] = 7;
    assert!(matches!(
        Svm::train(&x, 2, &unknown, 3, &p),
        Err(Error::UnknownLabel { .. })
    ));
    for bad in [
        SvmParams {
            c: 0.0,
            ..p.clone()
        },
        SvmParams {
            gamma: f64::NAN,
            ..p.clone()
        },
        SvmParams {
            tol: -1.0,
            ..p.clone()
        },
    ] {
        assert!(Svm::train(&x, 2, &y, 3, &bad).is_err());
    }
    assert!(solve_binary(&x[..4], 2, &[1.0, 1.0], &p).is_err());
    assert!(solve_binary(&x[..4], 2, &[1.0, 0.0], &p).is_err());
    let svm = Svm::train(&x, 2, &y, 3, &p).unwrap();
    let mut ws = SvmWorkspace::new();
    assert!(svm.predict_with(&[0.0], &mut ws).is_err());
    assert!(svm.predict_with(&[0.0, f64::INFINITY], &mut ws).is_err());
    // An iteration cap that is too small is reported, not silently accepted.
    let capped = SvmParams {
        max_iterations: Some(1),
        c: 10.0,
        ..p.clone()
    };
    let (xb, yb) = blobs(2, 30, 0.5, 0.5, 10);
    let yb: Vec<f64> = yb
        .iter()
        .map(|&c| if c == 0 { 1.0 } else { -1.0 })
        .collect();
    assert!(matches!(
        solve_binary(&xb, 2, &yb, &capped),
        Err(Error::NotConverged { .. })
    ));
    let _ = rng_from_seed(0).random::<f64>();
}
