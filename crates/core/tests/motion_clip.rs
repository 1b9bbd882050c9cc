//! Public API of `oac_core::motion_clip`: parsing and validation of DeepMimic clips,
//! forward kinematics of the humanoid skeleton in oac's world frame, resampling.

#![allow(clippy::unwrap_used)] // test helpers may unwrap

use approx::assert_relative_eq;
use nalgebra::{Point3, UnitQuaternion, Vector3};
use oac_core::motion_clip::{
    oac_from_clip_axes, ClipFrame, ClipOptions, Landmark, LoopMode, MotionClip, Skeleton,
    FRAME_VALUES, HUMANOID_ANKLE_OFFSET, HUMANOID_CHEST_OFFSET, HUMANOID_ELBOW_OFFSET,
    HUMANOID_HEAD_CENTRE, HUMANOID_KNEE_OFFSET, HUMANOID_NECK_OFFSET, HUMANOID_RIGHT_HIP_OFFSET,
    HUMANOID_RIGHT_SHOULDER_OFFSET, HUMANOID_WRIST_OFFSET,
};
use oac_core::Error;
use proptest::prelude::*;

const PUNCH: &str = include_str!("../../../datasets/motions/humanoid3d_punch.txt");
const WALK: &str = include_str!("../../../datasets/motions/humanoid3d_walk.txt");
const KICK: &str = include_str!("../../../datasets/motions/humanoid3d_kick.txt");
const DANCE: &str = include_str!("../../../datasets/motions/humanoid3d_dance_a.txt");

/// A hand-written two-frame clip. Frame 0: rest pose, root at (0, 0.9, 0), the chest
/// quaternion given with norm 1.1 (within the default tolerance: normalised to the
/// identity). Frame 1: root at (0.2, 0.95, -0.1), chest turned 90° about clip y
/// (w = x = 0, y = z = √½... here (√½, 0, √½, 0)), right knee −1.0, left elbow 0.5.
const TWO_FRAMES: &str = r#"{"Loop": "wrap", "Frames": [
 [0.25, 0.0, 0.9, 0.0,  1,0,0,0,  1.1,0,0,0,  1,0,0,0,
  1,0,0,0, 0.0, 1,0,0,0, 1,0,0,0, 0.0,
  1,0,0,0, 0.0, 1,0,0,0, 1,0,0,0, 0.0],
 [0.0, 0.2, 0.95, -0.1,  1,0,0,0,  0.70710678,0,0.70710678,0,  1,0,0,0,
  1,0,0,0, -1.0, 1,0,0,0, 1,0,0,0, 0.0,
  1,0,0,0, 0.0, 1,0,0,0, 1,0,0,0, 0.5]
]}"#;

fn p3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::from(a)
}

/// Clip axes (y up, z right) → oac axes (z up, y left).
fn oac(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], -v[2], v[1])
}

fn dist(a: Point3<f64>, b: Point3<f64>) -> f64 {
    (a - b).norm()
}

#[test]
fn parses_a_two_frame_clip() {
    let clip = MotionClip::from_json_str(TWO_FRAMES).unwrap();
    assert_eq!(clip.loop_mode(), LoopMode::Wrap);
    assert_eq!(clip.len(), 2);
    assert!(!clip.is_empty());
    assert_eq!(clip.times(), &[0.0, 0.25]);
    assert_eq!(clip.duration(), 0.25);
    let f0 = clip.frame(0).unwrap();
    assert_eq!(f0.dt, 0.25);
    assert_eq!(f0.root_position, Vector3::new(0.0, 0.9, 0.0));
    // Norm 1.1 normalised to the identity.
    assert_relative_eq!(f0.chest.angle(), 0.0, epsilon = 1e-12);
    let f1 = clip.frame(1).unwrap();
    assert_eq!(f1.root_position, Vector3::new(0.2, 0.95, -0.1));
    assert_eq!(f1.right.knee, -1.0);
    assert_eq!(f1.left.elbow, 0.5);
    assert_eq!(f1.right.elbow, 0.0);
    // (√½, 0, √½, 0) w-first: 90° about clip y.
    let expected = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
    assert_relative_eq!(f1.chest.angle_to(&expected), 0.0, epsilon = 1e-8);
    // Round trip of the numbers.
    let v = f1.to_values();
    assert_eq!(v.len(), FRAME_VALUES);
    assert_eq!(v[20], -1.0);
    assert_eq!(v[43], 0.5);
    assert_eq!(&v[1..4], &[0.2, 0.95, -0.1]);
    assert!(clip.frame(2).is_err());
}

#[test]
fn reads_the_shipped_clips() {
    for (text, frames, mode) in [
        (PUNCH, 65, LoopMode::None),
        (WALK, 39, LoopMode::Wrap),
        (KICK, 47, LoopMode::None),
        (DANCE, 98, LoopMode::Wrap),
    ] {
        let clip = MotionClip::from_json_str(text).unwrap();
        assert_eq!(clip.len(), frames);
        assert_eq!(clip.loop_mode(), mode);
    }
    let walk = MotionClip::from_json_str(WALK).unwrap();
    assert_relative_eq!(walk.duration(), 38.0 * 0.033332, epsilon = 1e-9);
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../datasets/motions/humanoid3d_walk.txt"
    );
    assert_eq!(MotionClip::from_file(path).unwrap(), walk);
    assert!(matches!(
        MotionClip::from_file("/nonexistent/clip.txt"),
        Err(Error::Io { .. })
    ));
}

/// Replaces value `index` of frame `frame` in `TWO_FRAMES` (by re-serialising).
fn two_frames_with(frame: usize, index: usize, value: serde_json::Value) -> String {
    let mut v: serde_json::Value = serde_json::from_str(TWO_FRAMES).unwrap();
    v["Frames"][frame][index] = value;
    v.to_string()
}

#[test]
fn malformed_clips_are_clear_errors() {
    // Wrong frame length.
    let mut v: serde_json::Value = serde_json::from_str(TWO_FRAMES).unwrap();
    v["Frames"][1].as_array_mut().unwrap().pop();
    let e = MotionClip::from_json_str(&v.to_string()).unwrap_err();
    assert!(
        matches!(
            e,
            Error::MalformedClipFrame {
                frame: 1,
                field: "frame",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("43 values, expected 44"), "{e}");
    // Non-unit quaternions: zero, norm 2, norm 0.4.
    for (w, field) in [
        (0.0, "root_rotation"),
        (2.0, "root_rotation"),
        (0.4, "root_rotation"),
    ] {
        let e = MotionClip::from_json_str(&two_frames_with(1, 4, w.into())).unwrap_err();
        assert!(
            matches!(e, Error::MalformedClipFrame { frame: 1, field: f, .. } if f == field),
            "{e}"
        );
    }
    let e = MotionClip::from_json_str(&two_frames_with(0, 35, 3.0.into())).unwrap_err();
    assert!(
        matches!(
            e,
            Error::MalformedClipFrame {
                frame: 0,
                field: "left_ankle",
                ..
            }
        ),
        "{e}"
    );
    // Non-positive dt (not the last frame).
    for dt in [0.0, -0.1] {
        let e = MotionClip::from_json_str(&two_frames_with(0, 0, dt.into())).unwrap_err();
        assert!(
            matches!(
                e,
                Error::MalformedClipFrame {
                    frame: 0,
                    field: "dt",
                    ..
                }
            ),
            "{e}"
        );
    }
    // The last frame's dt may be 0 but not negative.
    assert!(MotionClip::from_json_str(&two_frames_with(1, 0, (-1.0).into())).is_err());
    // Non-finite values cannot be written in JSON; through the value API they are caught.
    let mut values = ClipFrame::rest(0.1, Vector3::zeros()).to_values();
    values[29] = f64::NAN;
    let e = ClipFrame::from_values(3, &values, &ClipOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            Error::MalformedClipFrame {
                frame: 3,
                field: "right_elbow",
                ..
            }
        ),
        "{e}"
    );
    let mut f = ClipFrame::rest(0.1, Vector3::zeros());
    f.root_position.y = f64::INFINITY;
    assert!(MotionClip::from_frames(LoopMode::None, vec![f]).is_err());
    // Whole-clip errors.
    assert!(matches!(
        MotionClip::from_json_str(r#"{"Loop": "wrap", "Frames": []}"#),
        Err(Error::MalformedClip { .. })
    ));
    let bad_loop = TWO_FRAMES.replace("\"wrap\"", "\"bounce\"");
    assert!(matches!(
        MotionClip::from_json_str(&bad_loop),
        Err(Error::MalformedClip { .. })
    ));
    assert!(matches!(
        MotionClip::from_json_str(r#"{"Loop": "none"}"#),
        Err(Error::Json(_))
    ));
    assert!(matches!(
        MotionClip::from_json_str("not json"),
        Err(Error::Json(_))
    ));
    assert!(matches!(
        MotionClip::from_json_str(&two_frames_with(0, 3, "x".into())),
        Err(Error::Json(_))
    ));
    // A missing "Loop" means played once.
    let no_loop = TWO_FRAMES.replace("\"Loop\": \"wrap\",", "");
    assert_eq!(
        MotionClip::from_json_str(&no_loop).unwrap().loop_mode(),
        LoopMode::None
    );
}

#[test]
fn quaternion_tolerance_is_configurable() {
    // kick's right hip has quaternion norms down to 0.583: accepted by default,
    // rejected when normalised input is demanded.
    let strict = ClipOptions {
        quaternion_norm_tolerance: 1e-3,
    };
    let e = MotionClip::from_json_str_with(KICK, &strict).unwrap_err();
    assert!(matches!(e, Error::MalformedClipFrame { .. }), "{e}");
    assert!(MotionClip::from_json_str_with(WALK, &strict).is_ok());
    assert!(MotionClip::from_json_str_with(DANCE, &strict).is_ok());
    // Within the tolerance, quaternions are stored normalised.
    let kick = MotionClip::from_json_str(KICK).unwrap();
    for f in kick.frames() {
        assert_relative_eq!(f.right.hip.into_inner().norm(), 1.0, epsilon = 1e-12);
    }
    for tol in [-0.1, 1.0, f64::NAN] {
        let o = ClipOptions {
            quaternion_norm_tolerance: tol,
        };
        assert!(matches!(
            MotionClip::from_json_str_with(WALK, &o),
            Err(Error::InvalidParameter { .. })
        ));
    }
}

/// The rest pose (identity rotations) with the root at clip (0, 0.9, 0): every landmark
/// by hand from the URDF offsets (× 0.25) with the axis map (x, y, z)_oac = (x, −z, y)_clip.
#[test]
fn rest_pose_landmarks_by_hand() {
    let rest = ClipFrame::rest(0.0, Vector3::new(0.0, 0.9, 0.0));
    let clip = MotionClip::from_frames(LoopMode::None, vec![rest]).unwrap();
    let l = clip.landmarks(0).unwrap();
    let pelvis = Vector3::new(0.0, 0.0, 0.9);
    let chest = pelvis + Vector3::new(0.0, 0.0, 0.236151);
    let neck = chest + Vector3::new(0.0, 0.0, 0.223894);
    let head = neck + Vector3::new(0.0, 0.0, 0.175);
    let r_shoulder = chest + Vector3::new(-0.02405, -0.18311, 0.2435);
    let r_elbow = r_shoulder - Vector3::new(0.0, 0.0, 0.274788);
    let r_wrist = r_elbow - Vector3::new(0.0, 0.0, 0.258947);
    let r_hip = pelvis + Vector3::new(0.0, -0.084887, 0.0);
    let r_knee = r_hip - Vector3::new(0.0, 0.0, 0.421546);
    let r_ankle = r_knee - Vector3::new(0.0, 0.0, 0.40987);
    let mirror = |v: Vector3<f64>| Vector3::new(v.x, -v.y, v.z);
    let expected = [
        (Landmark::Pelvis, pelvis),
        (Landmark::Chest, chest),
        (Landmark::Neck, neck),
        (Landmark::Head, head),
        (Landmark::RightShoulder, r_shoulder),
        (Landmark::RightElbow, r_elbow),
        (Landmark::RightWrist, r_wrist),
        (Landmark::RightHip, r_hip),
        (Landmark::RightKnee, r_knee),
        (Landmark::RightAnkle, r_ankle),
        (Landmark::LeftShoulder, mirror(r_shoulder)),
        (Landmark::LeftElbow, mirror(r_elbow)),
        (Landmark::LeftWrist, mirror(r_wrist)),
        (Landmark::LeftHip, mirror(r_hip)),
        (Landmark::LeftKnee, mirror(r_knee)),
        (Landmark::LeftAnkle, mirror(r_ankle)),
    ];
    for (lm, p) in expected {
        assert_relative_eq!(l.get(lm).coords, p, epsilon = 1e-12);
    }
    // The constants agree with the by-hand numbers.
    assert_relative_eq!(oac(HUMANOID_CHEST_OFFSET), chest - pelvis, epsilon = 1e-12);
    assert_relative_eq!(oac(HUMANOID_NECK_OFFSET), neck - chest, epsilon = 1e-12);
    assert_relative_eq!(oac(HUMANOID_HEAD_CENTRE), head - neck, epsilon = 1e-12);
    assert_relative_eq!(
        oac(HUMANOID_RIGHT_SHOULDER_OFFSET),
        r_shoulder - chest,
        epsilon = 1e-12
    );
    assert_relative_eq!(
        oac(HUMANOID_RIGHT_HIP_OFFSET),
        r_hip - pelvis,
        epsilon = 1e-12
    );
    // The skeleton's own rest landmarks are the same, root at the origin.
    let sk = Skeleton::humanoid().rest_landmarks();
    for (lm, p) in sk.iter() {
        assert_relative_eq!(p.coords + pelvis, l.get(lm).coords, epsilon = 1e-12);
    }
    assert_eq!(sk.iter().count(), Landmark::COUNT);
}

#[test]
fn hinge_signs_and_axis_mapping() {
    // Frame 1 of TWO_FRAMES: right knee −1 rad (flexion: the ankle moves backward and
    // up), left elbow +0.5 rad (flexion: the wrist moves forward and up); root at clip
    // (0.2, 0.95, −0.1) → oac (0.2, 0.1, 0.95) (frame 0's root is at the origin).
    let clip = MotionClip::from_json_str(TWO_FRAMES).unwrap();
    let l = clip.landmarks(1).unwrap();
    assert_relative_eq!(
        l.get(Landmark::Pelvis).coords,
        Vector3::new(0.2, 0.1, 0.95),
        epsilon = 1e-12
    );
    let shank = l.get(Landmark::RightAnkle) - l.get(Landmark::RightKnee);
    let (s, c) = 1.0f64.sin_cos();
    assert_relative_eq!(shank, 0.40987 * Vector3::new(-s, 0.0, -c), epsilon = 1e-12);
    let forearm = l.get(Landmark::LeftWrist) - l.get(Landmark::LeftElbow);
    let (s, c) = 0.5f64.sin_cos();
    // The chest is turned 90° about the vertical: the left upper arm still hangs, the
    // forearm flexes forward in the chest's frame, whose forward axis now points to
    // clip −z (the character's left) → oac +y.
    let chest_turn =
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
    assert_relative_eq!(
        forearm,
        chest_turn * (0.258947 * Vector3::new(s, 0.0, -c)),
        epsilon = 1e-7
    );
    // The axis rotation is +90° about x.
    let m = oac_from_clip_axes();
    assert_relative_eq!(m * Vector3::y(), Vector3::z(), epsilon = 1e-15);
    assert_relative_eq!(m * Vector3::z(), -Vector3::y(), epsilon = 1e-15);
}

#[test]
fn heading_and_origin_come_from_frame_zero() {
    // A rest frame yawed by 0.7 rad about the clip's vertical, at clip (1, 0.9, 2):
    // the world frame turns and shifts so that its landmarks are those of the un-yawed
    // rest pose at the origin.
    let mut yawed = ClipFrame::rest(0.0, Vector3::new(1.0, 0.9, 2.0));
    yawed.root_rotation = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.7);
    let a = MotionClip::from_frames(LoopMode::None, vec![yawed]).unwrap();
    let b = MotionClip::from_frames(
        LoopMode::None,
        vec![ClipFrame::rest(0.0, Vector3::new(0.0, 0.9, 0.0))],
    )
    .unwrap();
    let (la, lb) = (a.landmarks(0).unwrap(), b.landmarks(0).unwrap());
    for lm in Landmark::ALL {
        assert_relative_eq!(la.get(lm).coords, lb.get(lm).coords, epsilon = 1e-12);
    }
    // For the recorded clips: frame 0's root faces +x and stands above the origin.
    for text in [PUNCH, WALK, KICK, DANCE] {
        let clip = MotionClip::from_json_str(text).unwrap();
        let f0 = clip.frame(0).unwrap();
        let w = clip.world_from_clip();
        let forward = w.rotation * f0.root_rotation * Vector3::x();
        assert!(forward.y.abs() < 1e-12 && forward.x > 0.5, "{forward}");
        let pelvis = clip.landmarks(0).unwrap().get(Landmark::Pelvis);
        assert_relative_eq!(pelvis.x, 0.0, epsilon = 1e-12);
        assert_relative_eq!(pelvis.y, 0.0, epsilon = 1e-12);
        assert_relative_eq!(pelvis.z, f0.root_position.y, epsilon = 1e-12);
    }
    // walk goes forward along +x.
    let walk = MotionClip::from_json_str(WALK).unwrap();
    let end = walk
        .landmarks(walk.len() - 1)
        .unwrap()
        .get(Landmark::Pelvis);
    assert!(end.x > 1.0 && end.y.abs() < 0.2, "{end}");
}

/// Segment lengths of a frame's landmarks on the humanoid skeleton.
fn check_segments(l: &oac_core::Landmarks) {
    use Landmark::*;
    let shoulder_width = 2.0 * HUMANOID_RIGHT_SHOULDER_OFFSET[2];
    let hip_width = 2.0 * HUMANOID_RIGHT_HIP_OFFSET[2];
    let norm = |v: [f64; 3]| p3(v).norm();
    let cases = [
        (LeftShoulder, RightShoulder, shoulder_width),
        (LeftHip, RightHip, hip_width),
        (RightShoulder, RightElbow, norm(HUMANOID_ELBOW_OFFSET)),
        (LeftShoulder, LeftElbow, norm(HUMANOID_ELBOW_OFFSET)),
        (RightElbow, RightWrist, norm(HUMANOID_WRIST_OFFSET)),
        (LeftElbow, LeftWrist, norm(HUMANOID_WRIST_OFFSET)),
        (RightHip, RightKnee, norm(HUMANOID_KNEE_OFFSET)),
        (LeftKnee, LeftAnkle, norm(HUMANOID_ANKLE_OFFSET)),
        (Pelvis, Chest, norm(HUMANOID_CHEST_OFFSET)),
        (Chest, Neck, norm(HUMANOID_NECK_OFFSET)),
        (Neck, Head, norm(HUMANOID_HEAD_CENTRE)),
        (Chest, RightShoulder, norm(HUMANOID_RIGHT_SHOULDER_OFFSET)),
    ];
    for (a, b, len) in cases {
        assert_relative_eq!(dist(l.get(a), l.get(b)), len, epsilon = 1e-9);
    }
}

#[test]
fn first_frame_fk_of_the_recorded_clips() {
    for text in [PUNCH, WALK, KICK, DANCE] {
        let clip = MotionClip::from_json_str(text).unwrap();
        let l = clip.landmarks(0).unwrap();
        // Shoulder width 0.36622 m, upper arm 0.274788 m, forearm 0.258947 m, ...
        check_segments(&l);
        // Upright: the head is above the pelvis, the lower ankle near the floor.
        let pelvis = l.get(Landmark::Pelvis);
        assert!(l.get(Landmark::Head).z > pelvis.z + 0.5);
        let z = l
            .get(Landmark::RightAnkle)
            .z
            .min(l.get(Landmark::LeftAnkle).z);
        assert!((0.0..0.15).contains(&z), "ankle height {z}");
        // The right side is on the right (−y).
        assert!(l.get(Landmark::RightShoulder).y < l.get(Landmark::LeftShoulder).y);
    }
    assert_relative_eq!(
        2.0 * HUMANOID_RIGHT_SHOULDER_OFFSET[2],
        0.36622,
        epsilon = 1e-12
    );
}

/// Physical check of the FK: along the walk, one foot is always on the ground, so the
/// lower ankle stays at the humanoid's ankle height (0.0675 m) within 2 cm (measured: −1.5 … +1.2 cm).
#[test]
fn walk_keeps_a_foot_on_the_floor() {
    let walk = MotionClip::from_json_str(WALK).unwrap();
    for k in 0..walk.len() {
        let l = walk.landmarks(k).unwrap();
        let z = l
            .get(Landmark::RightAnkle)
            .z
            .min(l.get(Landmark::LeftAnkle).z);
        assert!(
            (z - oac_core::motion_clip::HUMANOID_ANKLE_HEIGHT).abs() < 0.02,
            "frame {k}: lower ankle at {z} m"
        );
    }
}

#[test]
fn resampling() {
    // TWO_FRAMES at 8 Hz: 0, 0.125, 0.25 s.
    let clip = MotionClip::from_json_str(TWO_FRAMES).unwrap();
    let r = clip.resample(8.0).unwrap();
    assert_eq!(r.len(), 3);
    assert_relative_eq!(r.times()[1], 0.125, epsilon = 1e-15);
    let (r0, c0) = (r.frame(0).unwrap(), clip.frame(0).unwrap());
    assert_eq!(r0.root_position, c0.root_position);
    assert_eq!(r0.chest, c0.chest);
    let mid = r.frame(1).unwrap();
    assert_relative_eq!(
        mid.root_position,
        Vector3::new(0.1, 0.925, -0.05),
        epsilon = 1e-12
    );
    assert_relative_eq!(mid.right.knee, -0.5, epsilon = 1e-12);
    assert_relative_eq!(mid.left.elbow, 0.25, epsilon = 1e-12);
    // Slerp: half of the 90° chest turn about clip y.
    let half = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_4);
    assert_relative_eq!(mid.chest.angle_to(&half), 0.0, epsilon = 1e-8);
    assert_eq!(mid.dt, 0.125);
    assert_eq!(r.frame(2).unwrap().dt, 0.0);
    assert_eq!(
        r.frame(2).unwrap().root_position,
        clip.frame(1).unwrap().root_position
    );
    // Same as sampling.
    assert_eq!(clip.sample(0.125).unwrap().root_position, mid.root_position);
    assert!(clip.sample(0.3).is_err());
    assert!(clip.sample(-0.01).is_err());
    // A grid that misses the end: 0.25 s at 6 Hz → 0, 1/6 s.
    assert_eq!(clip.resample(6.0).unwrap().len(), 2);
    for bad in [0.0, -30.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            clip.resample(bad),
            Err(Error::InvalidParameter { .. })
        ));
    }
    // Resampling walk at its own rate reproduces its frames; the heading frame stays.
    let walk = MotionClip::from_json_str(WALK).unwrap();
    let same = walk.resample(1.0 / 0.033332).unwrap();
    assert_eq!(same.len(), walk.len());
    assert_eq!(same.world_from_clip(), walk.world_from_clip());
    for k in 0..walk.len() {
        let (a, b) = (walk.landmarks(k).unwrap(), same.landmarks(k).unwrap());
        for lm in Landmark::ALL {
            assert!(dist(a.get(lm), b.get(lm)) < 1e-9);
        }
    }
    // At 120 Hz the landmarks move smoothly: no step larger than the original's.
    let fine = walk.resample(120.0).unwrap();
    assert_eq!(fine.len(), (walk.duration() * 120.0).floor() as usize + 1);
    let max_step = |c: &MotionClip| {
        (1..c.len())
            .map(|k| {
                let (a, b) = (c.landmarks(k - 1).unwrap(), c.landmarks(k).unwrap());
                Landmark::ALL
                    .iter()
                    .map(|&lm| dist(a.get(lm), b.get(lm)))
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    };
    assert!(max_step(&fine) < max_step(&walk) * 0.5);
}

#[test]
fn marker_set_and_scaled_skeleton() {
    let walk = MotionClip::from_json_str(WALK).unwrap();
    let set = walk.marker_set(&Skeleton::humanoid(), 1.0).unwrap();
    assert_eq!(set.len(), walk.len());
    assert_eq!(set.names().len(), Landmark::COUNT);
    assert_eq!(set.times(), walk.times());
    let k = set.marker_index("r_wrist").unwrap();
    assert_eq!(
        set.get(5, k).unwrap(),
        walk.landmarks(5).unwrap().get(Landmark::RightWrist)
    );
    // A skeleton twice as large with root_scale 2 doubles every landmark.
    let h = Skeleton::humanoid();
    let double = |l: oac_core::LimbOffsets| oac_core::LimbOffsets {
        root_to_hip: 2.0 * l.root_to_hip,
        hip_to_knee: 2.0 * l.hip_to_knee,
        knee_to_ankle: 2.0 * l.knee_to_ankle,
        chest_to_shoulder: 2.0 * l.chest_to_shoulder,
        shoulder_to_elbow: 2.0 * l.shoulder_to_elbow,
        elbow_to_wrist: 2.0 * l.elbow_to_wrist,
    };
    let big = Skeleton {
        root_to_chest: 2.0 * h.root_to_chest,
        chest_to_neck: 2.0 * h.chest_to_neck,
        neck_to_head: 2.0 * h.neck_to_head,
        right: double(h.right),
        left: double(h.left),
    };
    let (a, b) = (
        walk.landmarks(7).unwrap(),
        walk.landmarks_with(7, &big, 2.0).unwrap(),
    );
    for lm in Landmark::ALL {
        assert_relative_eq!(b.get(lm).coords, 2.0 * a.get(lm).coords, epsilon = 1e-12);
    }
    assert!(walk.landmarks_with(0, &h, 0.0).is_err());
    let mut nan = h;
    nan.left.hip_to_knee.z = f64::NAN;
    assert!(walk.landmarks_with(0, &nan, 1.0).is_err());
    assert!(walk.landmarks(walk.len()).is_err());
    for lm in Landmark::ALL {
        assert_eq!(Landmark::from_name(lm.name()), Some(lm));
        assert_eq!(Landmark::ALL[lm.index()], lm);
    }
    assert_eq!(Landmark::from_name("r_palm"), None);
}

fn unit_quaternion() -> impl Strategy<Value = UnitQuaternion<f64>> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
        .prop_filter("not near zero", |(w, x, y, z)| {
            w * w + x * x + y * y + z * z > 0.01
        })
        .prop_map(|(w, x, y, z)| {
            UnitQuaternion::new_normalize(nalgebra::Quaternion::new(w, x, y, z))
        })
}

proptest! {
    /// Any pose keeps every segment length of the skeleton.
    #[test]
    fn segment_lengths_are_pose_invariant(
        qs in proptest::collection::vec(unit_quaternion(), 9),
        angles in proptest::collection::vec(-3.0..3.0f64, 4),
        root in (-2.0..2.0f64, 0.5..1.0f64, -2.0..2.0f64),
    ) {
        let mut f = ClipFrame::rest(0.0, Vector3::new(root.0, root.1, root.2));
        f.root_rotation = qs[0];
        f.chest = qs[1];
        f.neck = qs[2];
        f.right.hip = qs[3];
        f.right.ankle = qs[4];
        f.right.shoulder = qs[5];
        f.left.hip = qs[6];
        f.left.ankle = qs[7];
        f.left.shoulder = qs[8];
        f.right.knee = angles[0];
        f.right.elbow = angles[1];
        f.left.knee = angles[2];
        f.left.elbow = angles[3];
        let rest = ClipFrame::rest(0.1, Vector3::new(0.0, 0.9, 0.0));
        let clip = MotionClip::from_frames(LoopMode::None, vec![rest, f]).unwrap();
        check_segments(&clip.landmarks(1).unwrap());
    }
}
