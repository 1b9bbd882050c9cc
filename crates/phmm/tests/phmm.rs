//! Interpolation, synchronised exemplar training and synthesis on a known family.

#![allow(clippy::unwrap_used)] // tests may unwrap (CONVENTIONS.md)

use oac_core::rng_from_seed;
use phmm::hmm::{BaumWelch, CovarianceKind, Hmm};
use phmm::interp::{
    affine3_weights, bilinear_weights, interpolate, linear_weights, trilinear_weights,
};
use phmm::sync::{train_synchronized, SyncParams};
use phmm::synthesis::synthesize;
use rand::RngExt;
use rand_distr::{Distribution, Normal};

const T: usize = 50;

/// The family: x = s, y = u·sin(πs) over phase s ∈ [0, 1].
fn truth(u: f64, s: f64) -> [f64; 2] {
    [s, u * (std::f64::consts::PI * s).sin()]
}

/// A repetition: a random smooth time warp and 5 mm noise, `T` samples.
fn repetition(u: f64, rng: &mut impl rand::Rng) -> Vec<f64> {
    let a: f64 = rng.random_range(-0.15..0.15);
    let noise = Normal::new(0.0, 0.005).unwrap();
    (0..T)
        .flat_map(|k| {
            let r = k as f64 / (T - 1) as f64;
            let s = r + a * r * (1.0 - r); // monotone for |a| < 1
            let p = truth(u, s);
            [p[0] + noise.sample(rng), p[1] + noise.sample(rng)]
        })
        .collect()
}

fn trained(us: &[f64]) -> (Hmm, Vec<Hmm>) {
    let mut rng = rng_from_seed(3);
    let groups_owned: Vec<Vec<Vec<f64>>> = us
        .iter()
        .map(|&u| (0..6).map(|_| repetition(u, &mut rng)).collect())
        .collect();
    let groups: Vec<Vec<&[f64]>> = groups_owned
        .iter()
        .map(|g| g.iter().map(Vec::as_slice).collect())
        .collect();
    let all: Vec<&[f64]> = groups.iter().flatten().copied().collect();
    let init =
        Hmm::left_right_with_durations_from_segments(&all, 2, 10, 3, 7, CovarianceKind::Full, 1e-6)
            .unwrap();
    let params = SyncParams {
        global: BaumWelch {
            max_iterations: 20,
            ..BaumWelch::default()
        },
        extra_iterations: 0,
    };
    let s = train_synchronized(init, &groups, &params).unwrap();
    (s.global, s.exemplars)
}

#[test]
fn weights_are_affine_and_select_corners() {
    assert_eq!(linear_weights(0.25), [0.75, 0.25]);
    assert_eq!(bilinear_weights(1.0, 0.0), [0.0, 1.0, 0.0, 0.0]);
    assert!((bilinear_weights(0.3, 0.7).iter().sum::<f64>() - 1.0).abs() < 1e-15);
    assert_eq!(trilinear_weights(0.0, 1.0, 1.0)[6], 1.0);
    assert!((trilinear_weights(0.2, 0.5, 0.9).iter().sum::<f64>() - 1.0).abs() < 1e-15);
    assert_eq!(affine3_weights(0.0, 0.0), [1.0, 0.0, 0.0]);
}

#[test]
fn interpolation_at_an_exemplar_reproduces_it() {
    let (_, ex) = trained(&[0.0, 1.0]);
    let m = interpolate(&[&ex[0], &ex[1]], &[1.0, 0.0]).unwrap();
    for (a, b) in m.emissions().iter().zip(ex[0].emissions()) {
        assert!((a.mean() - b.mean()).amax() < 1e-12);
        assert!((a.covariance() - b.covariance()).amax() < 1e-12);
    }
    // Transitions go through linear probabilities: equal up to rounding.
    for (a, b) in m
        .expected_durations()
        .iter()
        .zip(ex[0].expected_durations())
    {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
}

#[test]
fn exemplar_states_are_aligned_in_phase() {
    let (_, ex) = trained(&[0.0, 1.0]);
    // x = phase: state i covers the same phase in both exemplars.
    for (a, b) in ex[0].emissions().iter().zip(ex[1].emissions()) {
        assert!(
            (a.mean()[0] - b.mean()[0]).abs() < 0.05,
            "{} vs {}",
            a.mean()[0],
            b.mean()[0]
        );
    }
}

#[test]
fn synthesis_between_exemplars_follows_the_family() {
    let (_, ex) = trained(&[0.0, 1.0]);
    for u in [0.0, 0.3, 0.5, 1.0] {
        let m = interpolate(&[&ex[0], &ex[1]], &linear_weights(u)).unwrap();
        let tr = synthesize(&m, 100, 0.04).unwrap();
        // Compare with the family at the same phase (x coordinate = phase).
        let mut worst: f64 = 0.0;
        for s in tr.samples() {
            if s[0] > 0.1 && s[0] < 0.9 {
                worst = worst.max((s[1] - truth(u, s[0])[1]).abs());
            }
        }
        assert!(worst < 0.06, "u = {u}: {worst}");
    }
}

#[test]
fn extrapolated_covariances_stay_positive_definite() {
    let (_, ex) = trained(&[0.0, 1.0]);
    let m = interpolate(&[&ex[0], &ex[1]], &[-0.1, 1.1]).unwrap();
    for g in m.emissions() {
        assert!(g.covariance().clone().symmetric_eigen().eigenvalues.min() > 0.0);
    }
}

#[test]
fn misaligned_or_bad_inputs_are_errors() {
    let (_, ex) = trained(&[0.0, 1.0]);
    assert!(interpolate(&[], &[]).is_err());
    assert!(interpolate(&[&ex[0], &ex[1]], &[0.5]).is_err());
    assert!(interpolate(&[&ex[0], &ex[1]], &[0.5, 0.6]).is_err());
    assert!(interpolate(&[&ex[0], &ex[1]], &[f64::NAN, 1.0]).is_err());
    assert!(synthesize(&ex[0], 1, 0.04).is_err());
    assert!(train_synchronized(ex[0].clone(), &[], &SyncParams::default()).is_err());
}

/// A 2-parameter family: x = s, y = u·sin(πs), z = v·s².
fn repetition2(u: f64, v: f64, rng: &mut impl rand::Rng) -> Vec<f64> {
    let a: f64 = rng.random_range(-0.15..0.15);
    let noise = Normal::new(0.0, 0.005).unwrap();
    (0..T)
        .flat_map(|k| {
            let r = k as f64 / (T - 1) as f64;
            let s = r + a * r * (1.0 - r);
            [
                s + noise.sample(rng),
                u * (std::f64::consts::PI * s).sin() + noise.sample(rng),
                v * s * s + noise.sample(rng),
            ]
        })
        .collect()
}

fn grid(n: usize) -> phmm::recognize::ExemplarGrid {
    grid_with(n, CovarianceKind::Full)
}

fn grid_with(n: usize, kind: CovarianceKind) -> phmm::recognize::ExemplarGrid {
    let mut rng = rng_from_seed(9);
    let coords: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let mut owned = Vec::new();
    for &v in &coords {
        for &u in &coords {
            owned.push(
                (0..6)
                    .map(|_| repetition2(u, v, &mut rng))
                    .collect::<Vec<_>>(),
            );
        }
    }
    let groups: Vec<Vec<&[f64]>> = owned
        .iter()
        .map(|g| g.iter().map(Vec::as_slice).collect())
        .collect();
    let all: Vec<&[f64]> = groups.iter().flatten().copied().collect();
    let init = Hmm::left_right_with_durations_from_segments(&all, 3, 10, 3, 7, kind, 1e-6).unwrap();
    let params = SyncParams {
        global: BaumWelch {
            max_iterations: 20,
            covariance: kind,
            ..BaumWelch::default()
        },
        extra_iterations: 0,
    };
    let s = train_synchronized(init, &groups, &params).unwrap();
    phmm::recognize::ExemplarGrid::new(coords.clone(), coords, s.exemplars).unwrap()
}

#[test]
fn recognition_recovers_the_parameter_of_a_new_movement() {
    use phmm::recognize::{classify, RecogParams};
    let mut rng = rng_from_seed(77);
    for n in [2, 3] {
        let g = grid(n);
        for &(u, v) in &[(0.3, 0.6), (0.75, 0.2), (0.5, 0.5)] {
            let x = repetition2(u, v, &mut rng);
            let r = g.recognise(&x, &RecogParams::default()).unwrap();
            let err = (r.u - u).hypot(r.v - v);
            println!(
                "{n}x{n} grid: ({u}, {v}) -> ({:.3}, {:.3}), {} evaluations",
                r.u, r.v, r.evaluations
            );
            assert!(
                err < 0.08,
                "{n}x{n}: ({u}, {v}) recognised as ({}, {})",
                r.u,
                r.v
            );
        }
    }
    // Classification between two movement types (here the same grid twice: both
    // give the same likelihood and the first wins ties).
    let g = grid(2);
    let x = repetition2(0.4, 0.4, &mut rng);
    let (best, recs) = classify(&[&g, &g], &x, &RecogParams::default()).unwrap();
    assert_eq!(recs.len(), 2);
    assert_eq!(best, 0);
    // A sequence whose length is not a multiple of the dimension is an error.
    assert!(g.recognise(&x[..5], &RecogParams::default()).is_err());
    // So is a bad setting.
    let bad = RecogParams {
        inflation: 0.5,
        ..RecogParams::default()
    };
    assert!(g.recognise(&x, &bad).is_err());
}

/// Asserts that recognition `r` of `x` reaches the largest `ln P(x | λ^{uv})` of a
/// 41 × 41 brute-force scan of `[0, 1]²`, and that its reported likelihood is the
/// model's at its estimate.
fn assert_scan_maximum(
    g: &phmm::recognize::ExemplarGrid,
    x: &[f64],
    r: &phmm::recognize::Recognition,
    ws: &mut phmm::hmm::Workspace,
    case: &str,
) {
    let mut best = f64::NEG_INFINITY;
    for iv in 0..=40 {
        for iu in 0..=40 {
            let m = g.model_at(iu as f64 / 40.0, iv as f64 / 40.0).unwrap();
            if let Ok(l) = m.log_likelihood(x, ws) {
                best = best.max(l);
            }
        }
    }
    assert!(
        r.log_likelihood >= best - 1e-6 * best.abs().max(1.0),
        "{case}: recognised ln P {} at ({}, {}) below the scan's {best}",
        r.log_likelihood,
        r.u,
        r.v
    );
    let at = g.model_at(r.u, r.v).unwrap().log_likelihood(x, ws).unwrap();
    assert!(
        (at - r.log_likelihood).abs() < 1e-6 * at.abs().max(1.0),
        "{case}: reported ln P {} vs the model's at the estimate {at}",
        r.log_likelihood
    );
}

/// The quasi-Newton recognition (analytic gradients of diagonal models) reaches the
/// maximum of a brute-force scan of the likelihood over the grid, also next to the
/// cells' boundaries, and recovers the parameter.
#[test]
fn recognition_reaches_the_brute_force_maximum() {
    use phmm::hmm::Workspace;
    use phmm::recognize::RecogParams;
    let mut rng = rng_from_seed(78);
    let mut ws = Workspace::new();
    for n in [2, 3] {
        let g = grid_with(n, CovarianceKind::Diagonal);
        // The last four lie next to the 3 × 3 grid's inner cell boundaries, where the
        // first cell's climb can end in its margin, i.e. in the neighbouring cell.
        for &(u, v) in &[
            (0.2, 0.7),
            (0.6, 0.35),
            (0.9, 0.9),
            (0.52, 0.47),
            (0.47, 0.53),
            (0.51, 0.2),
            (0.8, 0.49),
        ] {
            let x = repetition2(u, v, &mut rng);
            let r = g.recognise(&x, &RecogParams::default()).unwrap();
            assert_scan_maximum(&g, &x, &r, &mut ws, &format!("{n}x{n} ({u}, {v})"));
            assert!(
                (r.u - u).hypot(r.v - v) < 0.08,
                "({u}, {v}) -> ({}, {})",
                r.u,
                r.v
            );
        }
    }
}

/// A movement synthesized at a known parameter is recognised at that parameter.
#[test]
fn recognition_recovers_the_parameter_of_a_synthesized_movement() {
    use phmm::recognize::RecogParams;
    for kind in [CovarianceKind::Diagonal, CovarianceKind::Full] {
        let g = grid_with(3, kind);
        for &(u, v) in &[(0.25, 0.8), (0.6, 0.4), (0.1, 0.1)] {
            let x = synthesize(&g.model_at(u, v).unwrap(), T, 1.0).unwrap();
            let r = g.recognise(x.values(), &RecogParams::default()).unwrap();
            assert!(
                (r.u - u).hypot(r.v - v) < 0.05,
                "{kind:?}: synthesized at ({u}, {v}), recognised at ({}, {})",
                r.u,
                r.v
            );
        }
    }
}

#[test]
fn warped_rms_of_eq3_is_invariant_to_timing_and_sees_offsets() {
    use oac_core::Trajectory;
    use phmm::eval2008::warped_rms;
    // One marker moving along a curve; the same path played with another timing.
    let path = |s: f64| [s, (3.0 * s).sin(), 0.5 * s * s];
    let a: Vec<f64> = (0..100).flat_map(|k| path(k as f64 / 99.0)).collect();
    let b: Vec<f64> = (0..100)
        .flat_map(|k| {
            let r = k as f64 / 99.0;
            path(r * r * (3.0 - 2.0 * r))
        })
        .collect();
    let ta = Trajectory::uniform(0.0, 0.01, 3, a.clone()).unwrap();
    let tb = Trajectory::uniform(0.0, 0.01, 3, b).unwrap();
    assert!(warped_rms(&ta, &ta).unwrap() < 1e-12);
    assert!(
        warped_rms(&ta, &tb).unwrap() < 0.01,
        "{}",
        warped_rms(&ta, &tb).unwrap()
    );
    // A constant 2 cm offset of the marker is seen (warping can only lower it a little,
    // by pairing points along the path).
    let off: Vec<f64> = a
        .chunks(3)
        .flat_map(|p| [p[0], p[1], p[2] + 0.02])
        .collect();
    let to = Trajectory::uniform(0.0, 0.01, 3, off).unwrap();
    let e = warped_rms(&ta, &to).unwrap();
    assert!(e > 0.015 && e <= 0.02 + 1e-9, "{e}");
    let two = Trajectory::uniform(0.0, 0.01, 2, vec![0.0; 20]).unwrap();
    assert!(warped_rms(&ta, &two).is_err());
}

/// A noisy movement next to the 3 × 3 grid's centre (found by a search over 300
/// seeds: the one whose first cell's climb ended beyond the cell, in a margin it no
/// longer has inside the grid, at (0.500, 0.503) with ln P −21.2 against the scan's
/// −17.9): the climb continues in the neighbouring cell and reaches the brute-force
/// maximum, with the likelihood of the model at the estimate.
#[test]
fn a_climb_ending_in_the_cell_margin_moves_to_the_neighbouring_cell() {
    use phmm::hmm::Workspace;
    use phmm::recognize::RecogParams;
    let mut ws = Workspace::new();
    let g = grid_with(3, CovarianceKind::Diagonal);
    let mut rng = rng_from_seed(1106);
    let (u, v): (f64, f64) = (rng.random_range(0.3..0.7), rng.random_range(0.3..0.7));
    assert!(
        (u - 0.492).abs() < 1e-3 && (v - 0.453).abs() < 1e-3,
        "({u}, {v})"
    );
    let noise = Normal::new(0.0, 0.03).unwrap();
    let x: Vec<f64> = repetition2(u, v, &mut rng)
        .iter()
        .map(|a| a + noise.sample(&mut rng))
        .collect();
    let r = g.recognise(&x, &RecogParams::default()).unwrap();
    assert_scan_maximum(&g, &x, &r, &mut ws, "next to the centre");
}
