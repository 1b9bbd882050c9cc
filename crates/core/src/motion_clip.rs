//! Recorded human motion clips in the DeepMimic format, and their forward kinematics.
//!
//! The clips of `datasets/motions/` (from pybullet 3.2.7's `pybullet_data`, zlib
//! licence; see `datasets/motions/README.md`) drive pybullet's `humanoid.urdf`. A
//! clip is JSON:
//!
//! ```text
//! {"Loop": "wrap" | "none",
//!  "Frames": [[dt, root_pos(3), root_rot(4), chest(4), neck(4),
//!              right_hip(4), right_knee(1), right_ankle(4), right_shoulder(4), right_elbow(1),
//!              left_hip(4), left_knee(1), left_ankle(4), left_shoulder(4), left_elbow(1)], ...]}
//! ```
//!
//! 44 numbers a frame ([`FRAME_VALUES`]); quaternions are **w first** (`w x y z`);
//! knees and elbows are revolute angles (rad). The order is that of the moving joints
//! of `humanoid.urdf` (chest, neck, right hip, knee, ankle, shoulder, elbow, left ...;
//! the wrists are fixed) and of pybullet's `HumanoidPoseInterpolator`, which reads
//! `frame[4..8]` as the root rotation `w x y z`, `frame[20]` as the right knee and so on
//! (the unit test `field_order_matches_humanoid_urdf` checks it against the URDF copy).
//! `dt` is the time from this frame to the next; the last frame's `dt` (0 in every
//! shipped clip) is ignored, so the clip lasts `Σ dt` over all frames but the last.
//!
//! # Validation
//!
//! [`MotionClip::from_json_str`] / [`MotionClip::from_file`] reject a frame of the wrong
//! length, a non-finite value, a non-positive `dt` (except the last frame's, which
//! must be finite and ≥ 0), and a quaternion whose norm differs from 1 by more than
//! [`ClipOptions::quaternion_norm_tolerance`]; quaternions within the tolerance are
//! normalised (as Bullet does: its quaternion-to-matrix conversion divides by |q|²).
//! The default tolerance [`DEFAULT_QUATERNION_NORM_TOLERANCE`] = 0.5 is wide on
//! purpose: the shipped clips are not all normalised — `kick`'s right hip has norms
//! down to 0.583 (frames 16-35) and its right ankle up to 1.059, `punch`'s neck down to
//! 0.917 (frames 55-64); `walk` and `dance_a` are unit to 1e-6. A zero, tiny or huge
//! quaternion (e.g. a field order mix-up putting an angle into a quaternion slot) is
//! still an error; pass a tighter tolerance to demand normalised input.
//!
//! # Skeleton and forward kinematics
//!
//! The skeleton is `humanoid.urdf` at pybullet's `globalScaling = 0.25` (the clips'
//! root positions are in those metres). Its joint origins, read from the URDF once and
//! multiplied by 0.25, are the `HUMANOID_*` constants below, in the URDF's own axes
//! (**y up, x forward, z to the character's right**). Every joint frame of that URDF is
//! parallel to its parent link's frame (`rpy = 0`), a spherical joint rotates its child
//! by its quaternion in that frame, and the knees and elbows turn about their URDF axis
//! `(0, 0, 1)` (knee flexion negative, elbow flexion positive). With every rotation at
//! identity the humanoid stands upright, arms hanging, facing +x.
//!
//! [`Skeleton`] holds the same offsets in oac's body axes and can be replaced by another
//! body's (see `robot_model::retarget`): [`MotionClip::landmarks_with`] drives it with the
//! clip's rotations, which is how a clip is carried over to a body of other proportions.
//!
//! # World frame
//!
//! Landmarks are returned in oac's world frame (right-handed, **z up**):
//!
//! 1. axes: `(x, y, z)_oac = (x, −z, y)_clip`, a rotation by +90° about x (clip forward
//!    stays forward, clip up becomes z, the character's right −z becomes y = left);
//! 2. heading: a rotation about z so that the character's **initial facing direction** —
//!    the horizontal projection of the root's forward (+x) axis at frame 0, DeepMimic's
//!    heading convention — is +x (if that axis is vertical at frame 0 the heading is
//!    left as it is);
//! 3. origin: on the floor (clip y = 0 → z = 0) below the root at frame 0.
//!
//! [`MotionClip::world_from_clip`] is this isometry; the root position is then multiplied
//! by the caller's `root_scale` about that origin (1 for the humanoid itself).
//!
//! ```
//! use oac_core::motion_clip::{Landmark, MotionClip};
//!
//! let text = r#"{"Loop": "none", "Frames": [
//!   [0.5, 0, 0.9, 0, 1,0,0,0, 1,0,0,0, 1,0,0,0, 1,0,0,0, 0, 1,0,0,0, 1,0,0,0, 0,
//!    1,0,0,0, 0, 1,0,0,0, 1,0,0,0, 0],
//!   [0.0, 0.2, 0.9, 0, 1,0,0,0, 1,0,0,0, 1,0,0,0, 1,0,0,0, -1.0, 1,0,0,0, 1,0,0,0, 1.0,
//!    1,0,0,0, -1.0, 1,0,0,0, 1,0,0,0, 1.0]]}"#;
//! let clip = MotionClip::from_json_str(text)?;
//! assert_eq!(clip.len(), 2);
//! assert!((clip.duration() - 0.5).abs() < 1e-12);
//! let rest = clip.landmarks(0)?;
//! let width = (rest.get(Landmark::LeftShoulder) - rest.get(Landmark::RightShoulder)).norm();
//! assert!((width - 2.0 * 0.18311).abs() < 1e-9);
//! let at_30hz = clip.resample(30.0)?;
//! assert_eq!(at_30hz.len(), 16);
//! # Ok::<(), oac_core::Error>(())
//! ```

use crate::error::{Error, Result};
use crate::trajectory::MarkerSet;
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::f64::consts::FRAC_PI_2;
use std::path::Path;

/// Numbers per frame: `dt`, root position (3), 9 quaternions (4 each), 4 angles.
pub const FRAME_VALUES: usize = 44;

/// Default bound on `| |q| − 1 |` for a clip's quaternions (see the module docs for why
/// it is this wide).
pub const DEFAULT_QUATERNION_NORM_TOLERANCE: f64 = 0.5;

/// pybullet's `globalScaling` for `humanoid.urdf` in the DeepMimic environment; the
/// `HUMANOID_*` offsets are the URDF's numbers times this.
pub const HUMANOID_GLOBAL_SCALING: f64 = 0.25;

/// Chest joint in the root frame (URDF joint `chest`, `0 0.944604 0`), m, clip axes.
pub const HUMANOID_CHEST_OFFSET: [f64; 3] = [0.0, 0.236151, 0.0];
/// Neck joint in the chest frame (joint `neck`, `0 0.895576 0`), m, clip axes.
pub const HUMANOID_NECK_OFFSET: [f64; 3] = [0.0, 0.223894, 0.0];
/// Head centre in the neck frame: the centre of link `neck`'s collision sphere
/// (`0 0.7 0`, radius 0.41 → 0.1025 m), m, clip axes.
pub const HUMANOID_HEAD_CENTRE: [f64; 3] = [0.0, 0.175, 0.0];
/// Right hip joint in the root frame (joint `right_hip`, `0 0 0.339548`), m, clip
/// axes; the left hip mirrors it (z negated).
pub const HUMANOID_RIGHT_HIP_OFFSET: [f64; 3] = [0.0, 0.0, 0.084887];
/// Knee joint in the hip (thigh) frame (joints `right_knee`, `left_knee`,
/// `0 -1.686184 0`), m, clip axes.
pub const HUMANOID_KNEE_OFFSET: [f64; 3] = [0.0, -0.421546, 0.0];
/// Ankle joint in the knee (shank) frame (joints `*_ankle`, `0 -1.639480 0`), m, clip axes.
pub const HUMANOID_ANKLE_OFFSET: [f64; 3] = [0.0, -0.40987, 0.0];
/// Height of the ankle joint above the sole at rest: the foot box (centre `y = −0.09`,
/// height 0.36) reaches down to `y = −0.27` → 0.0675 m.
pub const HUMANOID_ANKLE_HEIGHT: f64 = 0.0675;
/// Right shoulder joint in the chest frame (joint `right_shoulder`,
/// `-0.0962 0.974 0.73244`), m, clip axes; the left mirrors it (z negated).
pub const HUMANOID_RIGHT_SHOULDER_OFFSET: [f64; 3] = [-0.02405, 0.2435, 0.18311];
/// Elbow joint in the shoulder (upper-arm) frame (joints `*_elbow`, `0 -1.099152 0`), m,
/// clip axes.
pub const HUMANOID_ELBOW_OFFSET: [f64; 3] = [0.0, -0.274788, 0.0];
/// Wrist in the elbow (forearm) frame (fixed joints `*_wrist`, `0 -1.035788 0`), m, clip
/// axes.
pub const HUMANOID_WRIST_OFFSET: [f64; 3] = [0.0, -0.258947, 0.0];
/// Axis of the revolute knees and elbows in their joint frames (URDF `axis xyz="0 0 1"`),
/// clip axes: knee flexion is a negative angle (limit `[−3.14, 0]`), elbow flexion a
/// positive one (`[0, 3.14]`).
pub const HUMANOID_HINGE_AXIS: [f64; 3] = [0.0, 0.0, 1.0];

/// The fields of a frame: name, first index, length (checked against [`FRAME_VALUES`]
/// in the tests).
const FIELDS: [(&str, usize, usize); 15] = [
    ("dt", 0, 1),
    ("root_position", 1, 3),
    ("root_rotation", 4, 4),
    ("chest", 8, 4),
    ("neck", 12, 4),
    ("right_hip", 16, 4),
    ("right_knee", 20, 1),
    ("right_ankle", 21, 4),
    ("right_shoulder", 25, 4),
    ("right_elbow", 29, 1),
    ("left_hip", 30, 4),
    ("left_knee", 34, 1),
    ("left_ankle", 35, 4),
    ("left_shoulder", 39, 4),
    ("left_elbow", 43, 1),
];

/// How a clip continues after its last frame (the clip's `"Loop"` entry).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopMode {
    /// `"wrap"`: the motion is cyclic (walk, run, dance).
    Wrap,
    /// `"none"` (or no `"Loop"` entry): played once.
    None,
}

/// Reader settings (checked by the readers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipOptions {
    /// Largest accepted `| |q| − 1 |` of a quaternion (in `[0, 1)`); quaternions within it
    /// are normalised, others are an error.
    pub quaternion_norm_tolerance: f64,
}

impl Default for ClipOptions {
    fn default() -> Self {
        ClipOptions {
            quaternion_norm_tolerance: DEFAULT_QUATERNION_NORM_TOLERANCE,
        }
    }
}

/// Rotations of one side's limbs in a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimbRotations {
    /// Hip (spherical), in the root frame.
    pub hip: UnitQuaternion<f64>,
    /// Knee angle (rad) about [`HUMANOID_HINGE_AXIS`]; flexion is negative.
    pub knee: f64,
    /// Ankle (spherical), in the shank frame.
    pub ankle: UnitQuaternion<f64>,
    /// Shoulder (spherical), in the chest frame.
    pub shoulder: UnitQuaternion<f64>,
    /// Elbow angle (rad) about [`HUMANOID_HINGE_AXIS`]; flexion is positive.
    pub elbow: f64,
}

impl LimbRotations {
    /// Every joint at rest (identity rotations, zero angles).
    pub fn rest() -> Self {
        LimbRotations {
            hip: UnitQuaternion::identity(),
            knee: 0.0,
            ankle: UnitQuaternion::identity(),
            shoulder: UnitQuaternion::identity(),
            elbow: 0.0,
        }
    }
}

/// One frame of a clip, in the clip's own axes (y up; see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipFrame {
    /// Time from this frame to the next (s); ignored for the last frame.
    pub dt: f64,
    /// Root (pelvis) position in the clip's world (m, y up).
    pub root_position: Vector3<f64>,
    /// Root orientation in the clip's world.
    pub root_rotation: UnitQuaternion<f64>,
    /// Chest joint, in the root frame.
    pub chest: UnitQuaternion<f64>,
    /// Neck joint, in the chest frame.
    pub neck: UnitQuaternion<f64>,
    /// Right hip, knee, ankle, shoulder, elbow.
    pub right: LimbRotations,
    /// Left hip, knee, ankle, shoulder, elbow.
    pub left: LimbRotations,
}

impl ClipFrame {
    /// The rest pose (every rotation identity) with the root at `root_position`.
    pub fn rest(dt: f64, root_position: Vector3<f64>) -> Self {
        ClipFrame {
            dt,
            root_position,
            root_rotation: UnitQuaternion::identity(),
            chest: UnitQuaternion::identity(),
            neck: UnitQuaternion::identity(),
            right: LimbRotations::rest(),
            left: LimbRotations::rest(),
        }
    }

    /// A frame from its 44 numbers in the clip order (quaternions `w x y z`), checked
    /// as the readers do (the `dt` sign is checked by [`MotionClip::from_frames`], which
    /// knows whether the frame is the last); `index` names the frame in errors.
    pub fn from_values(index: usize, values: &[f64], options: &ClipOptions) -> Result<Self> {
        check_options(options)?;
        if values.len() != FRAME_VALUES {
            return Err(Error::MalformedClipFrame {
                frame: index,
                field: "frame",
                reason: format!(
                    "{} values, expected {FRAME_VALUES} (dt, root position 3, 9 quaternions, 4 angles)",
                    values.len()
                ),
            });
        }
        for &(field, start, len) in &FIELDS {
            if let Some(v) = values[start..start + len].iter().find(|v| !v.is_finite()) {
                return Err(Error::MalformedClipFrame {
                    frame: index,
                    field,
                    reason: format!("non-finite value {v}"),
                });
            }
        }
        let tol = options.quaternion_norm_tolerance;
        let quat = |field: usize| -> Result<UnitQuaternion<f64>> {
            let (name, s, _) = FIELDS[field];
            let q = Quaternion::new(values[s], values[s + 1], values[s + 2], values[s + 3]);
            let n = q.norm();
            if (n - 1.0).abs() > tol {
                return Err(Error::MalformedClipFrame {
                    frame: index,
                    field: name,
                    reason: format!(
                        "quaternion (w x y z) {:?} has norm {n}, more than {tol} from 1",
                        [q.w, q.i, q.j, q.k]
                    ),
                });
            }
            Ok(UnitQuaternion::new_normalize(q))
        };
        Ok(ClipFrame {
            dt: values[0],
            root_position: Vector3::new(values[1], values[2], values[3]),
            root_rotation: quat(2)?,
            chest: quat(3)?,
            neck: quat(4)?,
            right: LimbRotations {
                hip: quat(5)?,
                knee: values[20],
                ankle: quat(7)?,
                shoulder: quat(8)?,
                elbow: values[29],
            },
            left: LimbRotations {
                hip: quat(10)?,
                knee: values[34],
                ankle: quat(12)?,
                shoulder: quat(13)?,
                elbow: values[43],
            },
        })
    }

    /// The frame's 44 numbers in the clip order (quaternions `w x y z`, as stored:
    /// normalised).
    pub fn to_values(&self) -> [f64; FRAME_VALUES] {
        let mut v = [0.0; FRAME_VALUES];
        let put_q = |v: &mut [f64; FRAME_VALUES], s: usize, q: &UnitQuaternion<f64>| {
            v[s] = q.w;
            v[s + 1] = q.i;
            v[s + 2] = q.j;
            v[s + 3] = q.k;
        };
        v[0] = self.dt;
        v[1..4].copy_from_slice(self.root_position.as_slice());
        put_q(&mut v, 4, &self.root_rotation);
        put_q(&mut v, 8, &self.chest);
        put_q(&mut v, 12, &self.neck);
        put_q(&mut v, 16, &self.right.hip);
        v[20] = self.right.knee;
        put_q(&mut v, 21, &self.right.ankle);
        put_q(&mut v, 25, &self.right.shoulder);
        v[29] = self.right.elbow;
        put_q(&mut v, 30, &self.left.hip);
        v[34] = self.left.knee;
        put_q(&mut v, 35, &self.left.ankle);
        put_q(&mut v, 39, &self.left.shoulder);
        v[43] = self.left.elbow;
        v
    }

    /// Interpolation between `self` (u = 0) and `next` (u = 1): root position and
    /// angles linearly, rotations by slerp (shortest arc). `dt` is taken from `self`.
    pub fn interpolate(&self, next: &ClipFrame, u: f64) -> ClipFrame {
        let lerp = |a: f64, b: f64| a + u * (b - a);
        let limb = |a: &LimbRotations, b: &LimbRotations| LimbRotations {
            hip: slerp(&a.hip, &b.hip, u),
            knee: lerp(a.knee, b.knee),
            ankle: slerp(&a.ankle, &b.ankle, u),
            shoulder: slerp(&a.shoulder, &b.shoulder, u),
            elbow: lerp(a.elbow, b.elbow),
        };
        ClipFrame {
            dt: self.dt,
            root_position: self.root_position.lerp(&next.root_position, u),
            root_rotation: slerp(&self.root_rotation, &next.root_rotation, u),
            chest: slerp(&self.chest, &next.chest, u),
            neck: slerp(&self.neck, &next.neck, u),
            right: limb(&self.right, &next.right),
            left: limb(&self.left, &next.left),
        }
    }

    fn is_finite(&self) -> bool {
        self.to_values().iter().all(|v| v.is_finite())
    }
}

/// Spherical linear interpolation along the shorter arc (never panics: nearly equal
/// rotations fall back to normalised linear interpolation).
fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, u: f64) -> UnitQuaternion<f64> {
    let (qa, mut qb) = (a.into_inner(), b.into_inner());
    let mut dot = qa.coords.dot(&qb.coords);
    if dot < 0.0 {
        qb = -qb;
        dot = -dot;
    }
    let q = if dot > 0.9995 {
        qa * (1.0 - u) + qb * u
    } else {
        let theta = dot.min(1.0).acos();
        let s = theta.sin();
        qa * (((1.0 - u) * theta).sin() / s) + qb * ((u * theta).sin() / s)
    };
    UnitQuaternion::new_normalize(q)
}

/// A named point of the skeleton. Names ([`Landmark::name`]) follow the body models'
/// marker names (`r_`/`l_` prefixes), so they match `robot_model` points directly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Landmark {
    /// The root: the pelvis centre, midway between the hip joints.
    Pelvis,
    /// The chest (spine) joint.
    Chest,
    /// The neck joint.
    Neck,
    /// The head centre.
    Head,
    /// Right shoulder joint centre.
    RightShoulder,
    /// Right elbow joint centre.
    RightElbow,
    /// Right wrist centre.
    RightWrist,
    /// Right hip joint centre.
    RightHip,
    /// Right knee joint centre.
    RightKnee,
    /// Right ankle joint centre.
    RightAnkle,
    /// Left shoulder joint centre.
    LeftShoulder,
    /// Left elbow joint centre.
    LeftElbow,
    /// Left wrist centre.
    LeftWrist,
    /// Left hip joint centre.
    LeftHip,
    /// Left knee joint centre.
    LeftKnee,
    /// Left ankle joint centre.
    LeftAnkle,
}

impl Landmark {
    /// Number of landmarks.
    pub const COUNT: usize = 16;

    /// Every landmark, in index order.
    pub const ALL: [Landmark; Landmark::COUNT] = [
        Landmark::Pelvis,
        Landmark::Chest,
        Landmark::Neck,
        Landmark::Head,
        Landmark::RightShoulder,
        Landmark::RightElbow,
        Landmark::RightWrist,
        Landmark::RightHip,
        Landmark::RightKnee,
        Landmark::RightAnkle,
        Landmark::LeftShoulder,
        Landmark::LeftElbow,
        Landmark::LeftWrist,
        Landmark::LeftHip,
        Landmark::LeftKnee,
        Landmark::LeftAnkle,
    ];

    /// Position in [`Landmark::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The name: `pelvis`, `chest`, `neck`, `head`, `r_shoulder`, `r_elbow`, `r_wrist`,
    /// `r_hip`, `r_knee`, `r_ankle`, and the same with `l_`.
    pub fn name(self) -> &'static str {
        match self {
            Landmark::Pelvis => "pelvis",
            Landmark::Chest => "chest",
            Landmark::Neck => "neck",
            Landmark::Head => "head",
            Landmark::RightShoulder => "r_shoulder",
            Landmark::RightElbow => "r_elbow",
            Landmark::RightWrist => "r_wrist",
            Landmark::RightHip => "r_hip",
            Landmark::RightKnee => "r_knee",
            Landmark::RightAnkle => "r_ankle",
            Landmark::LeftShoulder => "l_shoulder",
            Landmark::LeftElbow => "l_elbow",
            Landmark::LeftWrist => "l_wrist",
            Landmark::LeftHip => "l_hip",
            Landmark::LeftKnee => "l_knee",
            Landmark::LeftAnkle => "l_ankle",
        }
    }

    /// The landmark with this [`Landmark::name`].
    pub fn from_name(name: &str) -> Option<Landmark> {
        Landmark::ALL.into_iter().find(|l| l.name() == name)
    }
}

/// World positions (m, oac world frame) of every [`Landmark`] in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landmarks {
    positions: [Point3<f64>; Landmark::COUNT],
}

impl Landmarks {
    /// Position of `landmark`.
    pub fn get(&self, landmark: Landmark) -> Point3<f64> {
        self.positions[landmark.index()]
    }

    /// All positions in [`Landmark::ALL`] order.
    pub fn positions(&self) -> &[Point3<f64>; Landmark::COUNT] {
        &self.positions
    }

    /// `(landmark, position)` pairs in [`Landmark::ALL`] order.
    pub fn iter(&self) -> impl Iterator<Item = (Landmark, Point3<f64>)> + '_ {
        Landmark::ALL
            .into_iter()
            .zip(self.positions.iter().copied())
    }
}

/// One side's segment offsets of a [`Skeleton`] (m, oac body axes, each in its parent
/// joint's frame at rest).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimbOffsets {
    /// Hip joint in the root frame.
    pub root_to_hip: Vector3<f64>,
    /// Knee in the thigh frame.
    pub hip_to_knee: Vector3<f64>,
    /// Ankle in the shank frame.
    pub knee_to_ankle: Vector3<f64>,
    /// Shoulder joint in the chest frame.
    pub chest_to_shoulder: Vector3<f64>,
    /// Elbow in the upper-arm frame.
    pub shoulder_to_elbow: Vector3<f64>,
    /// Wrist in the forearm frame.
    pub elbow_to_wrist: Vector3<f64>,
}

/// Segment offsets that a clip's rotations drive (m, in **oac body axes**: x forward,
/// y left, z up, every frame parallel to the body frame at rest as in both the
/// humanoid and oac's body models).
///
/// [`Skeleton::humanoid`] is the clips' own skeleton; a body of other proportions (a
/// `robot_model` body model) puts its own offsets here to retarget a clip per segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Skeleton {
    /// Chest joint in the root frame.
    pub root_to_chest: Vector3<f64>,
    /// Neck joint in the chest frame.
    pub chest_to_neck: Vector3<f64>,
    /// Head centre in the neck frame.
    pub neck_to_head: Vector3<f64>,
    /// Right side.
    pub right: LimbOffsets,
    /// Left side.
    pub left: LimbOffsets,
}

/// The rotation taking clip axes (y up, z right) to oac axes (z up, y left): +90° about x.
pub fn oac_from_clip_axes() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2)
}

/// `[x, y, z]` in clip axes → oac body axes `(x, −z, y)`.
fn body(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], -v[2], v[1])
}

/// A clip-axes rotation expressed in oac body axes (`M q M⁻¹`).
fn body_rotation(m: &UnitQuaternion<f64>, q: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    m * q * m.inverse()
}

impl Skeleton {
    /// The DeepMimic humanoid (`humanoid.urdf` × 0.25; the `HUMANOID_*` constants in
    /// oac body axes).
    pub fn humanoid() -> Self {
        let mirror = |v: [f64; 3]| [v[0], v[1], -v[2]];
        let side = |hip: [f64; 3], shoulder: [f64; 3]| LimbOffsets {
            root_to_hip: body(hip),
            hip_to_knee: body(HUMANOID_KNEE_OFFSET),
            knee_to_ankle: body(HUMANOID_ANKLE_OFFSET),
            chest_to_shoulder: body(shoulder),
            shoulder_to_elbow: body(HUMANOID_ELBOW_OFFSET),
            elbow_to_wrist: body(HUMANOID_WRIST_OFFSET),
        };
        Skeleton {
            root_to_chest: body(HUMANOID_CHEST_OFFSET),
            chest_to_neck: body(HUMANOID_NECK_OFFSET),
            neck_to_head: body(HUMANOID_HEAD_CENTRE),
            right: side(HUMANOID_RIGHT_HIP_OFFSET, HUMANOID_RIGHT_SHOULDER_OFFSET),
            left: side(
                mirror(HUMANOID_RIGHT_HIP_OFFSET),
                mirror(HUMANOID_RIGHT_SHOULDER_OFFSET),
            ),
        }
    }

    /// Checks that every offset is finite.
    pub fn check(&self) -> Result<()> {
        let limb = |l: &LimbOffsets| {
            [
                l.root_to_hip,
                l.hip_to_knee,
                l.knee_to_ankle,
                l.chest_to_shoulder,
                l.shoulder_to_elbow,
                l.elbow_to_wrist,
            ]
        };
        let all = [self.root_to_chest, self.chest_to_neck, self.neck_to_head]
            .into_iter()
            .chain(limb(&self.right))
            .chain(limb(&self.left));
        for (index, v) in all.enumerate() {
            if let Some(value) = v.iter().copied().find(|x| !x.is_finite()) {
                return Err(Error::NonFinite {
                    what: "skeleton offset (index = segment)",
                    index,
                    value,
                });
            }
        }
        Ok(())
    }

    /// Landmark positions of `frame` for the root pose `world_from_root` (the frame's
    /// root rotation and scaled position already in oac axes) and the frame's joint
    /// rotations; `m` is [`oac_from_clip_axes`].
    fn forward(
        &self,
        m: &UnitQuaternion<f64>,
        world_from_root: &Isometry3<f64>,
        frame: &ClipFrame,
    ) -> Landmarks {
        let hinge = Vector3::from(HUMANOID_HINGE_AXIS);
        let hinge = nalgebra::Unit::new_normalize(hinge);
        let child = |parent: &Isometry3<f64>, offset: &Vector3<f64>, q: UnitQuaternion<f64>| {
            Isometry3::from_parts(
                Translation3::from(parent.translation.vector + parent.rotation * offset),
                parent.rotation * q,
            )
        };
        let pos = |f: &Isometry3<f64>| Point3::from(f.translation.vector);
        let root = *world_from_root;
        let chest = child(&root, &self.root_to_chest, body_rotation(m, &frame.chest));
        let neck = child(&chest, &self.chest_to_neck, body_rotation(m, &frame.neck));
        let head = neck * Point3::from(self.neck_to_head);
        let limb = |o: &LimbOffsets, r: &LimbRotations| {
            let shoulder = child(&chest, &o.chest_to_shoulder, body_rotation(m, &r.shoulder));
            let elbow_q = UnitQuaternion::from_axis_angle(&hinge, r.elbow);
            let elbow = child(&shoulder, &o.shoulder_to_elbow, body_rotation(m, &elbow_q));
            let wrist = elbow * Point3::from(o.elbow_to_wrist);
            let hip = child(&root, &o.root_to_hip, body_rotation(m, &r.hip));
            let knee_q = UnitQuaternion::from_axis_angle(&hinge, r.knee);
            let knee = child(&hip, &o.hip_to_knee, body_rotation(m, &knee_q));
            let ankle = knee * Point3::from(o.knee_to_ankle);
            [
                pos(&shoulder),
                pos(&elbow),
                wrist,
                pos(&hip),
                pos(&knee),
                ankle,
            ]
        };
        let r = limb(&self.right, &frame.right);
        let l = limb(&self.left, &frame.left);
        Landmarks {
            positions: [
                pos(&root),
                pos(&chest),
                pos(&neck),
                head,
                r[0],
                r[1],
                r[2],
                r[3],
                r[4],
                r[5],
                l[0],
                l[1],
                l[2],
                l[3],
                l[4],
                l[5],
            ],
        }
    }

    /// Landmarks of the rest pose (every rotation identity) with the root at the
    /// origin, in body axes.
    pub fn rest_landmarks(&self) -> Landmarks {
        self.forward(
            &oac_from_clip_axes(),
            &Isometry3::identity(),
            &ClipFrame::rest(0.0, Vector3::zeros()),
        )
    }
}

/// The JSON layout of a clip file.
#[derive(Deserialize)]
struct ClipFile {
    #[serde(rename = "Loop", default)]
    loop_mode: Option<String>,
    #[serde(rename = "Frames")]
    frames: Vec<Vec<f64>>,
}

/// A validated motion clip: at least one frame, finite values, unit quaternions,
/// positive frame durations (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct MotionClip {
    loop_mode: LoopMode,
    frames: Vec<ClipFrame>,
    /// Start time of each frame (s), from 0.
    times: Vec<f64>,
    /// Clip axes → oac world (heading and origin from frame 0).
    world_from_clip: Isometry3<f64>,
}

fn check_root_scale(root_scale: f64) -> Result<()> {
    if root_scale.is_finite() && root_scale > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name: "root_scale",
            value: root_scale,
            reason: "must be finite and positive",
        })
    }
}

fn check_options(options: &ClipOptions) -> Result<()> {
    let tol = options.quaternion_norm_tolerance;
    if !(0.0..1.0).contains(&tol) {
        return Err(Error::InvalidParameter {
            name: "quaternion_norm_tolerance",
            value: tol,
            reason: "must lie in [0, 1)",
        });
    }
    Ok(())
}

impl MotionClip {
    /// Parses a DeepMimic clip (JSON text, e.g. from `include_str!`) with the default
    /// [`ClipOptions`].
    pub fn from_json_str(text: &str) -> Result<Self> {
        Self::from_json_str_with(text, &ClipOptions::default())
    }

    /// Parses a DeepMimic clip with the given options.
    pub fn from_json_str_with(text: &str, options: &ClipOptions) -> Result<Self> {
        check_options(options)?;
        let file: ClipFile = serde_json::from_str(text)?;
        let loop_mode = match file.loop_mode.as_deref() {
            None => LoopMode::None,
            Some(s) if s.eq_ignore_ascii_case("wrap") => LoopMode::Wrap,
            Some(s) if s.eq_ignore_ascii_case("none") => LoopMode::None,
            Some(s) => {
                return Err(Error::MalformedClip {
                    reason: format!("unknown \"Loop\" mode {s:?} (expected \"wrap\" or \"none\")"),
                })
            }
        };
        let frames = file
            .frames
            .iter()
            .enumerate()
            .map(|(i, v)| ClipFrame::from_values(i, v, options))
            .collect::<Result<Vec<_>>>()?;
        Self::from_frames(loop_mode, frames)
    }

    /// Reads a DeepMimic clip file with the default [`ClipOptions`].
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        Self::from_file_with(path, &ClipOptions::default())
    }

    /// Reads a DeepMimic clip file with the given options.
    pub fn from_file_with(path: impl AsRef<Path>, options: &ClipOptions) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_json_str_with(&text, options)
    }

    /// A clip from frames: at least one, finite values, `dt > 0` for every frame but
    /// the last (whose `dt` must be finite and ≥ 0 and is ignored).
    pub fn from_frames(loop_mode: LoopMode, frames: Vec<ClipFrame>) -> Result<Self> {
        let Some(first) = frames.first() else {
            return Err(Error::MalformedClip {
                reason: "the clip has no frames".into(),
            });
        };
        let n = frames.len();
        let mut times = Vec::with_capacity(n);
        let mut t = 0.0;
        for (i, f) in frames.iter().enumerate() {
            if !f.is_finite() {
                return Err(Error::MalformedClipFrame {
                    frame: i,
                    field: "frame",
                    reason: "non-finite value".into(),
                });
            }
            let last = i + 1 == n;
            if !(f.dt > 0.0 || (last && f.dt >= 0.0)) {
                return Err(Error::MalformedClipFrame {
                    frame: i,
                    field: "dt",
                    reason: format!(
                        "frame duration {} s must be positive{}",
                        f.dt,
                        if last { " or 0 (last frame)" } else { "" }
                    ),
                });
            }
            times.push(t);
            t += f.dt;
        }
        let world_from_clip = world_from_clip(first);
        Ok(MotionClip {
            loop_mode,
            frames,
            times,
            world_from_clip,
        })
    }

    /// How the clip continues after its last frame.
    pub fn loop_mode(&self) -> LoopMode {
        self.loop_mode
    }

    /// Number of frames (≥ 1).
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Always `false`: a clip has at least one frame.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// The frames.
    pub fn frames(&self) -> &[ClipFrame] {
        &self.frames
    }

    /// Frame `i`.
    pub fn frame(&self, i: usize) -> Result<&ClipFrame> {
        self.frames.get(i).ok_or(Error::IndexOutOfRange {
            what: "motion clip frame",
            index: i,
            len: self.frames.len(),
        })
    }

    /// Time of each frame (s): 0 for the first, then the running sum of `dt`.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Duration (s): the time of the last frame.
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Clip axes and positions → oac world frame (see the module docs): axis swap,
    /// heading of frame 0 onto +x, origin on the floor below the frame-0 root.
    pub fn world_from_clip(&self) -> Isometry3<f64> {
        self.world_from_clip
    }

    /// The pose interpolated at `t_s` ∈ `[0, duration]` (see [`ClipFrame::interpolate`]).
    pub fn sample(&self, t_s: f64) -> Result<ClipFrame> {
        let end = self.duration();
        if !(t_s >= 0.0 && t_s <= end) {
            return Err(Error::TimeOutOfRange {
                t: t_s,
                start: 0.0,
                end,
            });
        }
        // The last frame starting at or before t.
        let i = self
            .times
            .partition_point(|&ti| ti <= t_s)
            .saturating_sub(1);
        let f = &self.frames[i];
        match self.frames.get(i + 1) {
            Some(next) if f.dt > 0.0 => {
                let u = ((t_s - self.times[i]) / f.dt).clamp(0.0, 1.0);
                Ok(f.interpolate(next, u))
            }
            _ => Ok(*f),
        }
    }

    /// The clip resampled at `rate_hz`: frames at `t = k / rate_hz` for every such `t`
    /// in `[0, duration]` (root positions and angles interpolated linearly, rotations
    /// by slerp; each new frame's `dt` is `1 / rate_hz`, the last one's 0). The heading
    /// and origin of the world frame are unchanged (frame 0 is kept exactly).
    pub fn resample(&self, rate_hz: f64) -> Result<MotionClip> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(Error::InvalidParameter {
                name: "rate_hz",
                value: rate_hz,
                reason: "the frame rate must be finite and positive",
            });
        }
        let dt = 1.0 / rate_hz;
        // A 1 ns slack keeps a last frame that lies on the grid up to rounding.
        let steps = (self.duration() * rate_hz + 1e-9 * rate_hz).floor();
        if steps > 1e7 {
            return Err(Error::InvalidParameter {
                name: "rate_hz",
                value: rate_hz,
                reason: "more than 10^7 resampled frames",
            });
        }
        let n = steps as usize + 1;
        let end = self.duration();
        let mut frames = Vec::with_capacity(n);
        for k in 0..n {
            let t = (k as f64 * dt).min(end);
            let mut f = self.sample(t)?;
            f.dt = if k + 1 == n { 0.0 } else { dt };
            frames.push(f);
        }
        MotionClip::from_frames(self.loop_mode, frames)
    }

    /// `world_from_root` of frame `frame`: the root (pelvis) frame in oac body axes
    /// (x forward, y left, z up) placed in the oac world, its position multiplied by
    /// `root_scale` (> 0) about the world origin (see [`MotionClip::landmarks_with`]).
    pub fn world_from_root(&self, frame: usize, root_scale: f64) -> Result<Isometry3<f64>> {
        check_root_scale(root_scale)?;
        Ok(self.root_pose(self.frame(frame)?, root_scale))
    }

    fn root_pose(&self, frame: &ClipFrame, root_scale: f64) -> Isometry3<f64> {
        let m = oac_from_clip_axes();
        let p = self.world_from_clip * Point3::from(frame.root_position);
        Isometry3::from_parts(
            Translation3::from(p.coords * root_scale),
            self.world_from_clip.rotation * frame.root_rotation * m.inverse(),
        )
    }

    /// World positions (oac world frame, m) of the landmarks of frame `frame` on the
    /// clip's own skeleton ([`Skeleton::humanoid`]).
    pub fn landmarks(&self, frame: usize) -> Result<Landmarks> {
        self.landmarks_with(frame, &Skeleton::humanoid(), 1.0)
    }

    /// Landmarks of frame `frame` when the clip's rotations drive `skeleton` and its
    /// root position (in the world frame) is multiplied by `root_scale` (> 0), so a
    /// body of other proportions does the same motion (see `robot_model::retarget`).
    pub fn landmarks_with(
        &self,
        frame: usize,
        skeleton: &Skeleton,
        root_scale: f64,
    ) -> Result<Landmarks> {
        check_root_scale(root_scale)?;
        skeleton.check()?;
        let f = self.frame(frame)?;
        let root = self.root_pose(f, root_scale);
        Ok(skeleton.forward(&oac_from_clip_axes(), &root, f))
    }

    /// All frames' landmarks as a [`MarkerSet`] (names [`Landmark::name`], times
    /// [`MotionClip::times`]); see [`MotionClip::landmarks_with`].
    pub fn marker_set(&self, skeleton: &Skeleton, root_scale: f64) -> Result<MarkerSet> {
        let names = Landmark::ALL.iter().map(|l| l.name().to_owned()).collect();
        let mut set = MarkerSet::new(names)?;
        for (i, &t) in self.times.iter().enumerate() {
            let l = self.landmarks_with(i, skeleton, root_scale)?;
            let frame: Vec<_> = l.positions().iter().map(|p| Some(*p)).collect();
            set.push_frame(t, &frame)?;
        }
        Ok(set)
    }
}

/// Clip → oac world for a clip whose first frame is `first` (see the module docs).
fn world_from_clip(first: &ClipFrame) -> Isometry3<f64> {
    let m = oac_from_clip_axes();
    let root = m * first.root_rotation * m.inverse();
    let forward = root * Vector3::x();
    let heading = if forward.x.hypot(forward.y) > 1e-9 {
        forward.y.atan2(forward.x)
    } else {
        0.0
    };
    let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -heading) * m;
    let p0 = rotation * first.root_position;
    Isometry3::from_parts(Translation3::new(-p0.x, -p0.y, 0.0), rotation)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn fields_tile_the_frame() {
        let mut next = 0;
        for &(_, start, len) in &FIELDS {
            assert_eq!(start, next);
            next += len;
        }
        assert_eq!(next, FRAME_VALUES);
    }

    /// The clip order is the order of humanoid.urdf's moving joints, and the offsets
    /// are its joint origins × 0.25 (read from the copy in datasets/motions).
    #[test]
    fn field_order_matches_humanoid_urdf() {
        let urdf = include_str!("../../../datasets/motions/humanoid.urdf");
        let mut joints = Vec::new();
        for chunk in urdf.split("<joint name=\"").skip(1) {
            let name = chunk.split('"').next().unwrap().to_owned();
            let kind = chunk
                .split("type=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap();
            let xyz: Vec<f64> = chunk
                .split("<origin")
                .nth(1)
                .unwrap()
                .split("xyz = \"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap()
                .split_whitespace()
                .map(|s| s.parse().unwrap())
                .collect();
            joints.push((name, kind.to_owned(), xyz));
        }
        let moving: Vec<&str> = joints
            .iter()
            .filter(|(_, k, _)| k != "fixed")
            .map(|(n, _, _)| n.as_str())
            .collect();
        let fields: Vec<&str> = FIELDS[3..].iter().map(|f| f.0).collect();
        assert_eq!(moving, fields);
        let origin = |n: &str| {
            let (_, _, xyz) = joints.iter().find(|(j, _, _)| j == n).unwrap();
            [xyz[0] * 0.25, xyz[1] * 0.25, xyz[2] * 0.25]
        };
        let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12);
        assert!(close(origin("chest"), HUMANOID_CHEST_OFFSET));
        assert!(close(origin("neck"), HUMANOID_NECK_OFFSET));
        assert!(close(origin("right_hip"), HUMANOID_RIGHT_HIP_OFFSET));
        assert!(close(origin("right_knee"), HUMANOID_KNEE_OFFSET));
        assert!(close(origin("left_knee"), HUMANOID_KNEE_OFFSET));
        assert!(close(origin("right_ankle"), HUMANOID_ANKLE_OFFSET));
        assert!(close(
            origin("right_shoulder"),
            HUMANOID_RIGHT_SHOULDER_OFFSET
        ));
        let l = origin("left_shoulder");
        assert!(close([l[0], l[1], -l[2]], HUMANOID_RIGHT_SHOULDER_OFFSET));
        assert!(close(origin("right_elbow"), HUMANOID_ELBOW_OFFSET));
        assert!(close(origin("right_wrist"), HUMANOID_WRIST_OFFSET));
        assert!(close(origin("left_wrist"), HUMANOID_WRIST_OFFSET));
        // Knee and elbow axes: z.
        for j in ["right_knee", "left_elbow"] {
            let c = urdf.split(&format!("<joint name=\"{j}\"")).nth(1).unwrap();
            let axis = c.split("<axis xyz = \"").nth(1).unwrap();
            assert!(
                axis.starts_with("0.000000 0.000000 1.000000"),
                "{j}: {axis}"
            );
        }
    }

    #[test]
    fn slerp_endpoints_midpoint_and_shortest_arc() {
        let a = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        let b = UnitQuaternion::from_euler_angles(-0.4, 0.5, 1.1);
        assert_relative_eq!(slerp(&a, &b, 0.0).angle_to(&a), 0.0, epsilon = 1e-9);
        assert_relative_eq!(slerp(&a, &b, 1.0).angle_to(&b), 0.0, epsilon = 1e-9);
        let mid = slerp(&a, &b, 0.5);
        assert_relative_eq!(mid.angle_to(&a), mid.angle_to(&b), epsilon = 1e-9);
        assert_relative_eq!(mid.angle_to(&a), 0.5 * a.angle_to(&b), epsilon = 1e-9);
        // The same rotation with the opposite sign: no detour through 360°.
        let b_neg = UnitQuaternion::new_unchecked(-b.into_inner());
        assert_relative_eq!(slerp(&a, &b_neg, 0.5).angle_to(&mid), 0.0, epsilon = 1e-9);
    }

    #[test]
    fn last_frame_dt_zero_is_accepted_elsewhere_not() {
        let f = |dt| ClipFrame::rest(dt, Vector3::new(0.0, 0.9, 0.0));
        assert!(MotionClip::from_frames(LoopMode::None, vec![f(0.1), f(0.0)]).is_ok());
        let e = MotionClip::from_frames(LoopMode::None, vec![f(0.0), f(0.0)]).unwrap_err();
        assert!(matches!(
            e,
            Error::MalformedClipFrame {
                frame: 0,
                field: "dt",
                ..
            }
        ));
        assert!(MotionClip::from_frames(LoopMode::None, vec![f(0.1), f(-0.1)]).is_err());
    }
}
