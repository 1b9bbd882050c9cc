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

use gepf::eval::{
    body_truth, limb_dofs, run_body, subtree_links, walk_truth, BodyConfig, BodyError, BodyRun,
    BODY_FRAMES, LIMBS, LOST_BASE_M, WALK_FRAMES,
};
use gepf::{DepthFrame, DepthSensor};

/// Points on each of `LIMBS` in the sensor's view of `q` (noise-free).
fn limb_points(body: &ArticulatedBody, config: &BodyConfig, q: &[f64]) -> [usize; 4] {
    use rand::SeedableRng;
    let m = body.model();
    let camera = DepthSensor::look_at(config.eye, config.target).unwrap();
    let mut sensor = DepthSensor::new(m.clone(), config.depth, camera).unwrap();
    let mut state = m.new_state();
    m.forward(q, &mut state).unwrap();
    let mut frame = DepthFrame::default();
    sensor
        .capture(
            &state,
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(1),
            &mut frame,
        )
        .unwrap();
    let mut out = [0; 4];
    for (o, (_, joints)) in out.iter_mut().zip(LIMBS) {
        let links = subtree_links(m, joints[0]).unwrap();
        *o = frame.links.iter().filter(|&&l| links[l]).count();
    }
    out
}

#[test]
fn the_turn_hides_the_left_arm_and_leg_and_stays_human() {
    let body = ArticulatedBody::full_body().unwrap();
    let truth = body_truth(&body, BODY_FRAMES).unwrap();
    assert_eq!(truth.len(), 180);
    for q in &truth {
        body.model().check_limits(q).unwrap();
    }
    // Every joint of every limb moves; no joint faster than 4 rad/s (the knees of the
    // marching steps reach 3.5 rad/s).
    for dofs in limb_dofs(&body).unwrap() {
        for k in dofs {
            let (lo, hi) = truth
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
                    (a.min(q[k]), b.max(q[k]))
                });
            assert!(hi - lo > 5f64.to_radians(), "DOF {k} spans {} rad", hi - lo);
        }
    }
    let speed = truth
        .windows(2)
        .flat_map(|w| (6..body.dof()).map(move |k| (w[1][k] - w[0][k]).abs() * 25.0))
        .fold(0.0, f64::max);
    assert!(speed < 4.0, "{speed} rad/s");
    // Facing the camera at the start, the left limbs are seen about as well as the
    // right; turned (frame 120), the left arm and leg are mostly hidden.
    let config = BodyConfig::new(true);
    let start = limb_points(&body, &config, &truth[0]);
    let turned = limb_points(&body, &config, &truth[120]);
    assert!(
        start[1] * 2 > start[0] && start[3] * 2 > start[2],
        "{start:?}"
    );
    assert!(
        turned[1] * 3 < start[1] && turned[3] * 3 < start[3],
        "{start:?} → {turned:?}"
    );
}

#[test]
fn the_recorded_walk_is_continuous_and_stays_in_view() {
    let body = ArticulatedBody::full_body().unwrap();
    let (truth, rms) = walk_truth(&body, WALK_FRAMES).unwrap();
    assert_eq!(truth.len(), 130);
    assert!(rms < 0.02, "retargeting RMS {rms} m");
    let [tx, ty, ..] = body.base_dofs();
    for q in &truth {
        body.model().check_limits(q).unwrap();
        // On the treadmill: the pelvis stays within 30 cm of its place.
        assert!(
            (q[tx] - 2.8).hypot(q[ty]) < 0.3,
            "pelvis at ({}, {})",
            q[tx],
            q[ty]
        );
    }
    // The loop seams are no larger than a walking step's frame-to-frame change.
    let jumps: Vec<f64> = truth
        .windows(2)
        .map(|w| {
            (6..body.dof())
                .map(|k| (w[1][k] - w[0][k]).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    let max = jumps.iter().copied().fold(0.0, f64::max);
    assert!(max < 0.5, "largest joint change per frame {max} rad");
    assert!(matches!(
        walk_truth(&body, 0),
        Err(gepf::Error::Empty { .. })
    ));
}

#[test]
fn body_errors_lost_frames_and_recovery_by_hand() {
    let body = ArticulatedBody::full_body().unwrap();
    let limbs = limb_dofs(&body).unwrap();
    let truth = body.model().neutral_configuration();
    let mut q = truth.clone();
    // 20° on one of the four right-arm joints: that limb's mean is 5°, the mean of all
    // 18 joints 20/18°.
    q[limbs[0][1]] += 20f64.to_radians();
    let [tx, ..] = body.base_dofs();
    q[tx] += 0.05;
    let e = BodyError::new(&body, &limbs, &q, &truth);
    assert!((e.limb_deg[0] - 5.0).abs() < 1e-9 && e.limb_deg[1] == 0.0);
    assert!((e.joints_deg - 20.0 / 18.0).abs() < 1e-9);
    assert!((e.base_m - 0.05).abs() < 1e-12);
    assert!(!e.lost());
    q[tx] += LOST_BASE_M;
    let far = BodyError::new(&body, &limbs, &q, &truth);
    assert!(far.lost());
    let ok = BodyError::new(&body, &limbs, &truth, &truth);
    // Occluded in frames 1-2; lost in frames 2-3, fine from frame 4 on: recovered 2
    // frames after the occlusion; lost in the last frame: never.
    let run = BodyRun {
        gn: vec![],
        gepf: vec![],
        gepf_min_joints_deg: vec![],
        gepf_hypotheses: vec![],
        limb_points: vec![],
        occluded: vec![false, true, true, false, false, false],
        points_mean: 0.0,
        gn_s_per_frame: 0.0,
        gepf_s_per_frame: 0.0,
    };
    let seq = [&ok, &ok, &far, &far, &ok, &ok].map(Clone::clone);
    assert_eq!(run.frames_to_recovery(&seq), Some(1));
    assert_eq!(BodyRun::frames_lost(&seq), 2);
    let never = [&ok, &ok, &ok, &ok, &ok, &far].map(Clone::clone);
    assert_eq!(run.frames_to_recovery(&never), None);
    let clean = [&ok, &ok, &ok, &ok, &ok, &ok].map(Clone::clone);
    assert_eq!(run.frames_to_recovery(&clean), Some(0));
}

#[test]
fn a_short_full_body_run_tracks_the_noise_free_start() {
    let body = ArticulatedBody::full_body().unwrap();
    let truth = body_truth(&body, 6).unwrap();
    let mut config = BodyConfig::new(true);
    config.depth.depth_sigma_m = 0.0;
    config.depth.lateral_sigma_m = 0.0;
    let run = run_body(&body, &config, &truth, 2).unwrap();
    assert_eq!(run.gn.len(), 6);
    // Gradient tracking from the true pose stays within 2° (three ICP rounds per frame
    // lag the motion a little). The GEPF's particles are
    // spread by d = 4° in all 24 DOF every frame, which 3 ICP rounds do not fully
    // remove (the twists of the nearly straight left arm and legs are barely
    // observable): its quality is measured by `cargo xtask eval grest2007`, not here.
    // Its first frame is still close, and its best hypothesis is never worse than the
    // best-weighted one.
    for (g, p) in run.gn.iter().zip(&run.gepf) {
        assert!(g.joints_deg < 2.0 && g.base_m < 0.01, "{g:?}");
        assert!(p.base_m < 0.05, "{p:?}");
    }
    assert!(run.gepf[0].joints_deg < 3.0, "{:?}", run.gepf[0]);
    for ((p, min), m) in run
        .gepf
        .iter()
        .zip(&run.gepf_min_joints_deg)
        .zip(&run.gepf_hypotheses)
    {
        assert!(*min <= p.joints_deg + 1e-12);
        assert!((1..=config.particles).contains(m));
    }
    assert!(run.points_mean > 2500.0);
    assert!(run_body(&body, &config, &[], 2).is_err());
}
