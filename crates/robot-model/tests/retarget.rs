//! Retargeting recorded motion clips (datasets/motions, copies of pybullet_data's
//! DeepMimic clips) onto the body models by IK.

#![allow(clippy::unwrap_used)] // test helpers may unwrap

mod common;

use common::load;
use nalgebra::Point3;
use oac_core::motion_clip::Landmark;
use oac_core::MotionClip;
use robot_model::{BaseMode, Error, Model, RetargetParams, Retargeted, Retargeter};

const PUNCH: &str = include_str!("../../../datasets/motions/humanoid3d_punch.txt");
const DANCE: &str = include_str!("../../../datasets/motions/humanoid3d_dance_a.txt");
const WALK: &str = include_str!("../../../datasets/motions/humanoid3d_walk.txt");
const KICK: &str = include_str!("../../../datasets/motions/humanoid3d_kick.txt");

fn clip(text: &str) -> MotionClip {
    MotionClip::from_json_str(text).unwrap()
}

/// Every frame's configuration lies within the model's limits, everything is finite,
/// one sample per clip frame at the clip's times.
fn check_output(model: &Model, clip: &MotionClip, out: &Retargeted) {
    assert_eq!(out.joints.dim(), model.dof());
    assert_eq!(out.joints.len(), clip.len());
    assert_eq!(out.joints.times(), clip.times());
    for q in out.joints.samples() {
        model.check_limits(q).unwrap();
        assert!(q.iter().all(|v| v.is_finite()));
    }
    assert_eq!(out.residuals.len(), clip.len());
    for r in &out.residuals {
        assert_eq!(r.len(), out.landmarks.len());
        assert!(r.iter().all(|v| v.is_finite() && *v >= 0.0));
    }
    assert_eq!(out.targets.len(), clip.len());
}

/// The residuals recomputed from the joint trajectory by FK.
fn check_residuals(model: &Model, r: &Retargeter, out: &Retargeted) {
    let mut state = model.new_state();
    for (k, q) in out.joints.samples().enumerate() {
        model.forward(q, &mut state).unwrap();
        for (i, p) in r.points().iter().enumerate() {
            let x = state.link_poses()[p.link] * Point3::from(p.offset);
            let t = out.targets.get(k, i).unwrap();
            assert!(((x - t).norm() - out.residuals[k][i]).abs() < 1e-12);
        }
    }
}

fn landmark_rms(out: &Retargeted, which: &[Landmark]) -> f64 {
    let rms = out.landmark_rms();
    let v: Vec<f64> = out
        .landmarks
        .iter()
        .zip(&rms)
        .filter(|(l, _)| which.contains(l))
        .map(|(_, r)| r * r)
        .collect();
    (v.iter().sum::<f64>() / v.len() as f64).sqrt()
}

const ARMS: [Landmark; 4] = [
    Landmark::RightElbow,
    Landmark::RightWrist,
    Landmark::LeftElbow,
    Landmark::LeftWrist,
];
const LEGS: [Landmark; 4] = [
    Landmark::RightKnee,
    Landmark::RightAnkle,
    Landmark::LeftKnee,
    Landmark::LeftAnkle,
];

#[test]
fn upper_body_mapping_and_scaling() {
    let model = load("human_upper_body.urdf");
    let r = Retargeter::new(&model, RetargetParams::default()).unwrap();
    let names: Vec<&str> = r.points().iter().map(|p| p.landmark.name()).collect();
    // The legs and the chest are not on the model; the pelvis is the torso frame.
    assert_eq!(
        names,
        [
            "pelvis",
            "neck",
            "head",
            "r_shoulder",
            "r_elbow",
            "r_wrist",
            "l_shoulder",
            "l_elbow",
            "l_wrist"
        ]
    );
    assert_eq!(r.points()[0].link, model.link_index("torso").unwrap());
    // Root scale: trunk heights, pelvis → neck 0.504 m (docs/models.md) over the
    // humanoid's 0.236151 + 0.223894 m.
    assert!((r.root_scale() - 0.504 / 0.460045).abs() < 1e-6);
    // The skeleton has the model's segments (docs/models.md: upper arm 0.3255 m,
    // forearm 0.2555 m, shoulder width 0.45325 m, head centre 0.2185 m above the neck).
    let rest = r.skeleton().rest_landmarks();
    let d = |a: Landmark, b: Landmark| (rest.get(a) - rest.get(b)).norm();
    assert!((d(Landmark::RightShoulder, Landmark::RightElbow) - 0.3255).abs() < 1e-9);
    assert!((d(Landmark::LeftElbow, Landmark::LeftWrist) - 0.2555).abs() < 1e-9);
    assert!((d(Landmark::RightShoulder, Landmark::LeftShoulder) - 0.45325).abs() < 1e-6);
    assert!((d(Landmark::Neck, Landmark::Head) - 0.2185).abs() < 1e-9);
    // The model's rest points coincide with the skeleton's rest landmarks.
    let mut state = model.new_state();
    model
        .forward(&model.neutral_configuration(), &mut state)
        .unwrap();
    for p in r.points() {
        let x = state.link_poses()[p.link] * Point3::from(p.offset);
        assert!((x - rest.get(p.landmark)).norm() < 1e-9, "{:?}", p.landmark);
    }
}

#[test]
fn full_body_mapping_and_scaling() {
    let model = load("human_full_body.urdf");
    let r = Retargeter::new(&model, RetargetParams::default()).unwrap();
    assert_eq!(r.points().len(), 14);
    assert!(r.points().iter().all(|p| p.landmark != Landmark::Neck));
    // Leg lengths: (0.42875 + 0.4305) / (0.421546 + 0.40987).
    assert!((r.root_scale() - 0.85925 / 0.831416).abs() < 1e-6);
    let rest = r.skeleton().rest_landmarks();
    let d = |a: Landmark, b: Landmark| (rest.get(a) - rest.get(b)).norm();
    assert!((d(Landmark::RightHip, Landmark::RightKnee) - 0.42875).abs() < 1e-9);
    assert!((d(Landmark::LeftKnee, Landmark::LeftAnkle) - 0.4305).abs() < 1e-9);
    assert!((d(Landmark::RightHip, Landmark::LeftHip) - 0.18).abs() < 1e-9);
}

/// punch onto the upper body: RMS residual 1.5 cm (bound 2 cm), arms 0.6 cm (bound
/// 1 cm); what remains is the clip's chest and neck bending, which the rigid trunk
/// cannot follow (head 3.5 cm).
#[test]
fn punch_onto_the_upper_body() {
    let model = load("human_upper_body.urdf");
    let punch = clip(PUNCH);
    let r = Retargeter::new(&model, RetargetParams::default()).unwrap();
    let out = r.retarget(&punch).unwrap();
    check_output(&model, &punch, &out);
    check_residuals(&model, &r, &out);
    assert!(out.rms() < 0.02, "rms {}", out.rms());
    assert!(landmark_rms(&out, &ARMS) < 0.01);
    // The targets have the model's segment lengths in every frame.
    let i = |l: Landmark| out.landmarks.iter().position(|x| *x == l).unwrap();
    for k in 0..punch.len() {
        let t = |l| out.targets.get(k, i(l)).unwrap();
        let upper = (t(Landmark::RightShoulder) - t(Landmark::RightElbow)).norm();
        assert!((upper - 0.3255).abs() < 1e-9);
        let width = (t(Landmark::RightShoulder) - t(Landmark::LeftShoulder)).norm();
        assert!((width - 0.45325).abs() < 1e-6);
    }
    // The wrists, which no landmark constrains, stay at 0.
    for n in ["r_wrist_flex", "l_wrist_dev"] {
        let k = model.dof_index(n).unwrap();
        assert!(out.joints.samples().all(|q| q[k] == 0.0));
    }
    // Deterministic.
    assert_eq!(r.retarget(&punch).unwrap(), out);
    // Resampled input: one configuration per new frame.
    let fast = punch.resample(60.0).unwrap();
    let out60 = r.retarget(&fast).unwrap();
    check_output(&model, &fast, &out60);
    assert!(out60.rms() < 0.02);
}

/// walk onto the full body: RMS residual 0.4 cm (bound 1 cm).
#[test]
fn walk_onto_the_full_body() {
    let model = load("human_full_body.urdf");
    let walk = clip(WALK);
    let r = Retargeter::new(&model, RetargetParams::default()).unwrap();
    let out = r.retarget(&walk).unwrap();
    check_output(&model, &walk, &out);
    check_residuals(&model, &r, &out);
    assert!(out.rms() < 0.01, "rms {}", out.rms());
    assert!(out.max_residual() < 0.02);
    assert!(landmark_rms(&out, &LEGS) < 0.005);
    assert_eq!(r.retarget(&walk).unwrap(), out);
    // The body walks forward along +x, the feet stay near the floor: the lower ankle
    // at the model's ankle height 0.0683 m within 2.5 cm.
    let x = |k: usize| out.joints.sample(k).unwrap()[model.dof_index("base_tx").unwrap()];
    assert!(x(walk.len() - 1) - x(0) > 1.0);
    let mut state = model.new_state();
    let (ra, la) = (
        model.point_index("r_ankle").unwrap(),
        model.point_index("l_ankle").unwrap(),
    );
    for q in out.joints.samples() {
        model.forward(q, &mut state).unwrap();
        let z = model
            .point_position(&state, ra)
            .unwrap()
            .z
            .min(model.point_position(&state, la).unwrap().z);
        assert!((z - 0.0683).abs() < 0.025, "lower ankle at {z}");
    }
}

/// dance_a onto the upper body and kick onto the full body: the clips bend the chest
/// (up to 44°) and the neck (up to 80°) far more, so the rigid trunks leave larger
/// residuals: measured RMS 3.2 and 3.3 cm (bound 4 cm), arms 1.6 / 1.9 cm.
#[test]
fn dance_and_kick() {
    let upper = load("human_upper_body.urdf");
    let dance = clip(DANCE);
    let r = Retargeter::new(&upper, RetargetParams::default()).unwrap();
    let out = r.retarget(&dance).unwrap();
    check_output(&upper, &dance, &out);
    assert!(out.rms() < 0.04, "dance rms {}", out.rms());
    assert!(landmark_rms(&out, &ARMS) < 0.025);

    let full = load("human_full_body.urdf");
    let kick = clip(KICK);
    let r = Retargeter::new(&full, RetargetParams::default()).unwrap();
    let out = r.retarget(&kick).unwrap();
    check_output(&full, &kick, &out);
    assert!(out.rms() < 0.04, "kick rms {}", out.rms());
    assert!(landmark_rms(&out, &LEGS) < 0.03);
}

/// Restarts matter when limits trap the warm start: without them dance_a's residual
/// is much larger (5.0 cm).
#[test]
fn restarts_escape_limit_traps() {
    let upper = load("human_upper_body.urdf");
    let dance = clip(DANCE).resample(30.0).unwrap();
    let run = |restarts| {
        let p = RetargetParams {
            restarts,
            ..RetargetParams::default()
        };
        Retargeter::new(&upper, p)
            .unwrap()
            .retarget(&dance)
            .unwrap()
            .rms()
    };
    let (without, with) = (run(0), run(4));
    assert!(with < 0.8 * without, "{with} vs {without}");
}

/// `BaseMode::FromRoot` holds the base at the clip's root pose.
#[test]
fn base_from_root() {
    let model = load("human_upper_body.urdf");
    let punch = clip(PUNCH).resample(10.0).unwrap();
    let params = RetargetParams {
        base: BaseMode::FromRoot,
        ..RetargetParams::default()
    };
    let r = Retargeter::new(&model, params).unwrap();
    let out = r.retarget(&punch).unwrap();
    check_output(&model, &punch, &out);
    let torso = model.link_index("torso").unwrap();
    let mut state = model.new_state();
    for (k, q) in out.joints.samples().enumerate() {
        model.forward(q, &mut state).unwrap();
        let want = punch.world_from_root(k, r.root_scale()).unwrap();
        let got = state.link_poses()[torso];
        assert!((got.translation.vector - want.translation.vector).norm() < 1e-9);
        assert!(got.rotation.angle_to(&want.rotation) < 1e-9);
        // The pelvis landmark is then met exactly.
        assert!(out.residuals[k][0] < 1e-9);
    }
    // The rigid trunk cannot follow the chest: a larger residual than when solved.
    let solved = Retargeter::new(&model, RetargetParams::default())
        .unwrap()
        .retarget(&punch)
        .unwrap();
    assert!(out.rms() > solved.rms());
    // A model without a floating base cannot take the root pose.
    let arm = load("humanoid_arm_7dof.urdf");
    let p = RetargetParams {
        base: BaseMode::FromRoot,
        ..RetargetParams::default()
    };
    assert!(matches!(
        Retargeter::new(&arm, p),
        Err(Error::UnknownJoint { .. })
    ));
}

#[test]
fn bad_settings_are_errors() {
    let model = load("human_upper_body.urdf");
    let bad = |p: RetargetParams| Retargeter::new(&model, p).is_err();
    let d = RetargetParams::default;
    assert!(bad(RetargetParams {
        smoothness: 0.0,
        ..d()
    }));
    assert!(bad(RetargetParams {
        max_iterations: 0,
        ..d()
    }));
    assert!(bad(RetargetParams {
        step_tolerance: f64::NAN,
        ..d()
    }));
    assert!(bad(RetargetParams {
        root_scale: Some(-1.0),
        ..d()
    }));
    assert!(bad(RetargetParams {
        restart_threshold: 0.0,
        ..d()
    }));
    assert!(bad(RetargetParams {
        restart_margin: -1.0,
        ..d()
    }));
    assert!(bad(RetargetParams {
        weights: vec![(Landmark::Head, -1.0)],
        ..d()
    }));
    // A landmark the model does not carry.
    assert!(matches!(
        Retargeter::new(
            &model,
            RetargetParams {
                weights: vec![(Landmark::RightKnee, 2.0)],
                ..d()
            }
        ),
        Err(Error::UnknownPoint { .. })
    ));
    // Every weight 0.
    let zero = Landmark::ALL
        .iter()
        .filter(|l| model.point_index(l.name()).is_ok() || **l == Landmark::Pelvis)
        .map(|l| (*l, 0.0))
        .collect();
    assert!(bad(RetargetParams {
        weights: zero,
        ..d()
    }));
    // The 7-DOF arm's points (shoulder, elbow, ...) have no side prefix: nothing maps.
    let arm = load("humanoid_arm_7dof.urdf");
    assert!(Retargeter::new(&arm, d()).is_err());
    // A custom root scale is used as given.
    let r = Retargeter::new(
        &model,
        RetargetParams {
            root_scale: Some(1.0),
            ..d()
        },
    )
    .unwrap();
    assert_eq!(r.root_scale(), 1.0);
}

/// `Retargeted::placed` moves the whole performance rigidly: every link pose becomes
/// `place · pose`, the joint angles are unchanged; a model without the floating base
/// or of another size is refused.
#[test]
fn placed_moves_the_performance_rigidly() {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    let model = load("human_full_body.urdf");
    let kick = clip(KICK).resample(10.0).unwrap();
    let out = Retargeter::new(&model, RetargetParams::default())
        .unwrap()
        .retarget(&kick)
        .unwrap();
    let place = Isometry3::from_parts(
        Translation3::new(2.5, -0.7, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 2.3),
    );
    let moved = out.placed(&model, &place).unwrap();
    assert_eq!(moved.len(), out.joints.len());
    let (mut a, mut b) = (model.new_state(), model.new_state());
    let base: Vec<usize> = [
        "base_tx", "base_ty", "base_tz", "base_rz", "base_ry", "base_rx",
    ]
    .iter()
    .map(|n| model.dof_index(n).unwrap())
    .collect();
    for (q, m) in out.joints.samples().zip(&moved) {
        for k in (0..model.dof()).filter(|k| !base.contains(k)) {
            assert_eq!(q[k], m[k]);
        }
        model.forward(q, &mut a).unwrap();
        model.forward(m, &mut b).unwrap();
        // The body's links (not the world link or the base chain's virtual links).
        let body_links = model
            .links()
            .iter()
            .zip(a.link_poses().iter().zip(b.link_poses()))
            .filter(|(l, _)| l.name != "world" && !l.name.starts_with("base::"));
        for (_, (pa, pb)) in body_links {
            let want = place * pa;
            assert!((want.translation.vector - pb.translation.vector).norm() < 1e-9);
            assert!(want.rotation.angle_to(&pb.rotation) < 1e-9);
        }
    }
    let upper = load("human_upper_body.urdf");
    assert!(matches!(
        out.placed(&upper, &place),
        Err(Error::JointVectorLength { .. })
    ));
}
