//! The §5 arm protocol: the motion stays within the joint limits and moves the four
//! arm DOF only; a short noise-free run tracks it; lost frames are counted against the
//! documented threshold.

#![allow(clippy::unwrap_used)]

use gepf::eval::{
    arm_dofs, arm_truth, frames_lost, run_arm, ArmConfig, ARM_FRAMES, LOST_THRESHOLD_DEG,
};
use gepf::{ArticulatedBody, DepthParams};

#[test]
fn the_arm_motion_moves_four_dofs_within_their_limits() {
    let body = ArticulatedBody::full_body().unwrap();
    let truth = arm_truth(&body, ARM_FRAMES).unwrap();
    assert_eq!(truth.len(), 176);
    let arm = arm_dofs(&body).unwrap();
    for q in &truth {
        body.model().check_limits(q).unwrap();
        for k in 0..body.dof() {
            if !arm.contains(&k) {
                assert_eq!(q[k], truth[0][k], "DOF {k} moves");
            }
        }
    }
    for &k in &arm {
        let (lo, hi) = truth
            .iter()
            .map(|q| q[k])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        assert!(hi - lo > 0.5, "DOF {k} spans only {} rad", hi - lo);
    }
    // Largest joint speed: 2.2 rad/s at 25 Hz (a human arm, not a throw).
    let speed = truth
        .windows(2)
        .flat_map(|w| arm.map(|k| (w[1][k] - w[0][k]).abs() * 25.0))
        .fold(0.0, f64::max);
    assert!(speed < 3.0, "{speed} rad/s");
}

#[test]
fn a_short_noise_free_run_tracks_the_arm() {
    let body = ArticulatedBody::full_body().unwrap();
    let mut config = ArmConfig::new(true);
    config.frames = 8;
    config.depth = DepthParams {
        target_points: 2000,
        ..config.depth
    };
    config.gepf.particles = 4;
    let run = run_arm(&body, &config, 0.0, 3).unwrap();
    assert_eq!(run.gn_err_deg.len(), 8);
    assert!(
        run.points_mean > 1500.0 && run.arm_points_mean > 100.0,
        "{run:?}"
    );
    for e in run.gn_err_deg.iter().chain(&run.gepf_best_err_deg) {
        assert!(*e < 5.0, "{run:?}");
    }
    for (m, b) in run.gepf_min_err_deg.iter().zip(&run.gepf_best_err_deg) {
        assert!(m <= b);
    }
    assert_eq!(
        frames_lost(&[1.0, LOST_THRESHOLD_DEG, LOST_THRESHOLD_DEG + 0.1, 40.0]),
        2
    );
}
