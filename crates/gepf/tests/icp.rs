//! Gradient tracking (§4.1): closest-point correspondences and Gauss-Newton, on
//! noise-free samples of the model's own surface, and bad input.

#![allow(clippy::unwrap_used)]

use gepf::{ArticulatedBody, Error, GradientTracker, IcpParams};
use nalgebra::Point3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A standing pose at (2, 0, 0) facing the cameras with the arms raised a little.
fn pose(body: &ArticulatedBody) -> Vec<f64> {
    let mut q = body.model().neutral_configuration();
    let [tx, _, tz, rz, _, _] = body.base_dofs();
    q[tx] = 2.0;
    q[tz] = 0.95;
    q[rz] = std::f64::consts::PI;
    for (name, v) in [
        ("r_shoulder_abd", 0.5),
        ("r_elbow_flex", 0.6),
        ("l_shoulder_flex", 0.4),
        ("l_elbow_flex", 0.8),
        ("r_hip_flex", 0.3),
        ("r_knee_flex", 0.4),
    ] {
        q[body.model().dof_index(name).unwrap()] = v;
    }
    body.model().check_limits(&q).unwrap();
    q
}

/// Points sampled area-uniformly on the model's exposed surface at `q` (of `n`
/// samples, those not buried in a neighbouring shape, which no camera sees).
fn surface(body: &ArticulatedBody, q: &[f64], n: usize) -> Vec<Point3<f64>> {
    let mut ws = body.new_workspace();
    body.pose(q, &mut ws).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut samples = body.shapes().sample_local(n, &mut rng);
    body.shapes()
        .retain_exposed(ws.shape_poses(), &mut samples, 0.0)
        .unwrap();
    samples
        .into_iter()
        .map(|s| ws.state().link_pose(s.link).unwrap() * s.local_point)
        .collect()
}

#[test]
fn icp_converges_on_noise_free_data() {
    let body = ArticulatedBody::full_body().unwrap();
    let q_true = pose(&body);
    let points = surface(&body, &q_true, 5000);
    assert!(points.len() > 3000, "{} exposed samples", points.len());
    // Start 2 cm and 3° off in every DOF.
    let mut q = q_true.clone();
    for (k, v) in q.iter_mut().enumerate() {
        let s = if k % 2 == 0 { 1.0 } else { -1.0 };
        *v += s * if k < 3 { 0.02 } else { 0.05 };
    }
    let mut tracker = GradientTracker::new(
        &body,
        IcpParams {
            rounds: 30,
            ..IcpParams::default()
        },
    )
    .unwrap();
    let report = tracker.track(&body, &points, &mut q).unwrap();
    assert_eq!(report.correspondences, points.len());
    // The residual falls in every round and heads for zero (the samples lie on the
    // model's own surface). Point-to-point ICP converges linearly (measured: the cost
    // shrinks by about a fifth per round, 2.2 → 0.0009 m² over 30 rounds), so after
    // 30 rounds the RMS residual is below 1 mm and every DOF within about 1°.
    let costs: Vec<f64> = report.rounds.iter().map(|r| r.final_cost).collect();
    assert!(costs.windows(2).all(|w| w[1] < w[0]), "{costs:?}");
    assert!(costs[29] < 1e-3 * costs[0], "{costs:?}");
    assert!(report.mean_sq_residual.sqrt() < 1e-3, "{report:?}");
    let worst = (0..body.dof())
        .map(|k| (q[k] - q_true[k]).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.02, "largest DOF error {worst}");
}

#[test]
fn bad_point_clouds_and_settings_are_errors() {
    let body = ArticulatedBody::full_body().unwrap();
    let mut q = pose(&body);
    let mut tracker = GradientTracker::new(&body, IcpParams::default()).unwrap();
    assert!(matches!(
        tracker.track(&body, &[], &mut q),
        Err(Error::Empty { .. })
    ));
    let mut points = surface(&body, &q, 10);
    points[4].y = f64::NAN;
    assert!(matches!(
        tracker.track(&body, &points, &mut q),
        Err(Error::NonFinite { index: 4, .. })
    ));
    // Points far from the model with a distance gate: no correspondence at all.
    let far = vec![Point3::new(50.0, 50.0, 50.0); 5];
    let mut gated = GradientTracker::new(
        &body,
        IcpParams {
            max_distance_m: 0.5,
            ..IcpParams::default()
        },
    )
    .unwrap();
    assert!(matches!(
        gated.track(&body, &far, &mut q),
        Err(Error::Empty { .. })
    ));
    assert!(matches!(
        GradientTracker::new(
            &body,
            IcpParams {
                rounds: 0,
                ..IcpParams::default()
            }
        ),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(q.iter().all(|v| v.is_finite()));
}
