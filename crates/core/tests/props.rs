//! Property tests of oac-core's invariants: resampling, time normalisation,
//! velocities, stereo projection / triangulation round trips, Gaussians.

#![allow(clippy::unwrap_used)] // tests may unwrap (CONVENTIONS.md)

use approx::assert_relative_eq;
use nalgebra::{DMatrix, DVector, Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use oac_core::{Camera, Gaussian, Intrinsics, StereoRig, Trajectory};
use proptest::prelude::*;

/// Strictly increasing times from positive gaps, starting at `t0`.
fn times_strategy(n: std::ops::Range<usize>) -> impl Strategy<Value = Vec<f64>> {
    (-10.0..10.0f64, prop::collection::vec(0.001..1.0f64, n)).prop_map(|(t0, gaps)| {
        let mut t = t0;
        gaps.iter()
            .map(|g| {
                t += g;
                t
            })
            .collect()
    })
}

fn trajectory_strategy() -> impl Strategy<Value = Trajectory> {
    (times_strategy(2..40), 1usize..4).prop_flat_map(|(times, dim)| {
        let n = times.len();
        prop::collection::vec(-5.0..5.0f64, n * dim)
            .prop_map(move |v| Trajectory::new(times.clone(), dim, v).unwrap())
    })
}

proptest! {
    #[test]
    fn resampling_keeps_endpoints_and_stays_in_range(tr in trajectory_strategy(), n in 2usize..100) {
        let r = tr.resample_linear(n).unwrap();
        prop_assert_eq!(r.len(), n);
        prop_assert_eq!(r.start_time(), tr.start_time());
        prop_assert_eq!(r.end_time(), tr.end_time());
        prop_assert_eq!(r.sample(0).unwrap(), tr.sample(0).unwrap());
        prop_assert_eq!(r.sample(n - 1).unwrap(), tr.sample(tr.len() - 1).unwrap());
        // Linear interpolation is a convex combination: no overshoot per channel.
        for c in 0..tr.dim() {
            let ch = tr.channel(c).unwrap();
            let lo = ch.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = ch.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            for v in r.channel(c).unwrap() {
                prop_assert!(v >= lo - 1e-12 && v <= hi + 1e-12);
            }
        }
        // Uniform spacing.
        let dt = r.duration() / (n - 1) as f64;
        for w in r.times().windows(2) {
            prop_assert!((w[1] - w[0] - dt).abs() <= 1e-9 * (1.0 + dt));
        }
    }

    #[test]
    fn resampling_matches_interpolation(tr in trajectory_strategy(), n in 2usize..60) {
        let r = tr.resample_linear(n).unwrap();
        for (t, s) in r.times().iter().zip(r.samples()) {
            let v = tr.interpolate(*t).unwrap();
            for (a, b) in v.iter().zip(s) {
                prop_assert!((a - b).abs() <= 1e-9);
            }
        }
    }

    #[test]
    fn interpolation_reproduces_samples(tr in trajectory_strategy()) {
        for (i, t) in tr.times().iter().enumerate() {
            prop_assert_eq!(tr.interpolate(*t).unwrap(), tr.sample(i).unwrap().to_vec());
        }
    }

    #[test]
    fn time_normalisation_round_trips(tr in trajectory_strategy()) {
        let n = tr.normalize_time().unwrap();
        prop_assert_eq!(n.trajectory.start_time(), 0.0);
        prop_assert_eq!(n.trajectory.end_time(), 1.0);
        let back = n.denormalize().unwrap();
        for (a, b) in back.times().iter().zip(tr.times()) {
            prop_assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()));
        }
        prop_assert_eq!(back.values(), tr.values());
    }

    #[test]
    fn velocities_of_linear_motion_are_constant(times in times_strategy(2..30), a in -3.0..3.0f64, b in -3.0..3.0f64) {
        let v: Vec<f64> = times.iter().map(|t| a * t + b).collect();
        let tr = Trajectory::new(times, 1, v).unwrap();
        for s in tr.velocities().unwrap().values() {
            prop_assert!((s - a).abs() <= 1e-6 * (1.0 + a.abs()), "{} vs {}", s, a);
        }
    }
}

/// A random but plausible rig: baseline 3-50 cm along x, small relative rotation.
fn rig_strategy() -> impl Strategy<Value = StereoRig> {
    (
        0.03..0.5f64,
        prop::array::uniform3(-0.15..0.15f64),
        prop::array::uniform3(-0.3..0.3f64),
        prop::array::uniform3(-1.0..1.0f64),
        400.0..900.0f64,
        400.0..900.0f64,
    )
        .prop_map(|(b, rot, head_rot, head_pos, f1, f2)| {
            let head = Isometry3::from_parts(
                Translation3::new(head_pos[0], head_pos[1], head_pos[2]),
                UnitQuaternion::from_euler_angles(head_rot[0], head_rot[1], head_rot[2]),
            );
            let kl = Intrinsics::new(f1, f1 * 1.01, 320.0, 240.0).unwrap();
            let kr = Intrinsics::new(f2, f2, 330.0, 235.0).unwrap();
            let left = Camera::new(kl, 640, 480, head).unwrap();
            let right_in_head = Isometry3::from_parts(
                Translation3::new(b, 0.01 * rot[0], 0.01 * rot[1]),
                UnitQuaternion::from_euler_angles(rot[0], rot[1], rot[2]),
            );
            let right = Camera::new(kr, 640, 480, head * right_in_head).unwrap();
            StereoRig::new(left, right).unwrap()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn project_then_triangulate_recovers_the_point(
        rig in rig_strategy(),
        x in -0.3..0.3f64, y in -0.3..0.3f64, z in 0.4..3.0f64,
    ) {
        // A point in front of the left camera, expressed in world coordinates.
        let p = rig.left().world_from_camera() * Point3::new(x, y, z);
        prop_assume!(rig.right().camera_from_world(&p).unwrap().z > 0.1);
        let (pl, pr) = rig.project_ideal(&p).unwrap();
        // Epipolar constraint (paper 06 eq. 6) and distance (eq. 7).
        let f = rig.fundamental();
        let c = Vector3::new(pr.x, pr.y, 1.0).dot(&(f * Vector3::new(pl.x, pl.y, 1.0)));
        prop_assert!(c.abs() <= 1e-9 * f.norm() * 1e6, "p_R^T F p_L = {}", c);
        prop_assert!(rig.epipolar_distance(&pl, &pr).unwrap() < 1e-7);
        prop_assert!(rig.epipolar_line_in_left(&pr).unwrap().dot(&Vector3::new(pl.x, pl.y, 1.0)).abs() < 1e-7);
        let dlt = rig.triangulate_dlt(&pl, &pr).unwrap();
        let mid = rig.triangulate_midpoint(&pl, &pr).unwrap();
        prop_assert!((dlt - p).norm() < 1e-9, "DLT error {}", (dlt - p).norm());
        prop_assert!((mid - p).norm() < 1e-9, "midpoint error {}", (mid - p).norm());
    }

    #[test]
    fn essential_matrix_constraint_in_camera_frames(rig in rig_strategy(), x in -0.5..0.5f64, y in -0.5..0.5f64, z in 0.5..4.0f64) {
        let pl = Point3::new(x, y, z);
        let pr = rig.right_from_left() * pl;
        let c = pr.coords.dot(&(rig.essential() * pl.coords));
        prop_assert!(c.abs() < 1e-12, "P_R^T E P_L = {}", c);
    }

    #[test]
    fn diagonal_and_full_gaussians_agree(
        mean in prop::collection::vec(-2.0..2.0f64, 1..6),
        seed_var in prop::collection::vec(0.01..4.0f64, 6),
        x in prop::collection::vec(-3.0..3.0f64, 6),
    ) {
        let d = mean.len();
        let var = DVector::from_column_slice(&seed_var[..d]);
        let mean = DVector::from_vec(mean);
        let a = Gaussian::diagonal(mean.clone(), var.clone()).unwrap();
        let b = Gaussian::new(mean, DMatrix::from_diagonal(&var)).unwrap();
        let la = a.log_pdf(&x[..d]).unwrap();
        let lb = b.log_pdf(&x[..d]).unwrap();
        prop_assert!((la - lb).abs() < 1e-10 * (1.0 + la.abs()));
    }
}

#[test]
fn log_pdf_integrates_to_one_in_1d() {
    // Riemann sum of exp(log N(x; 0.3, 0.25)) over ±10 σ.
    let g = Gaussian::new(
        DVector::from_vec(vec![0.3]),
        DMatrix::from_element(1, 1, 0.25),
    )
    .unwrap();
    let h = 1e-3;
    let total: f64 = (-5000..5000)
        .map(|i| (g.log_pdf(&[0.3 + i as f64 * h]).unwrap()).exp() * h)
        .sum();
    assert_relative_eq!(total, 1.0, epsilon = 1e-9);
}
