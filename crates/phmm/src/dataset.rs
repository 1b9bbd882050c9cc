//! Synthetic motion capture of a seated person pointing at and grasping objects on a
//! table, for the experiments of Herzog, Krüger & Grest (paper 02 §5, paper 03 §5).
//! `docs/herzog-pointing-grasping.md` gives the scene, every parameter, why it is
//! plausible and the measured calibration.
//!
//! **Scene** (world frame of `CONVENTIONS.md`: x forward, y left, z up, metres). The
//! person is `robot-model`'s `human_upper_body.urdf`, seated: the pelvis frame (the
//! floating base) at [`GeneratorParams::seat_height_m`] above the floor, facing +x, so
//! the sternum marker is at x = 0.10 m. The table top is at
//! [`GeneratorParams::table_height_m`]; the action region on it is
//! [`GeneratorParams::table_width_m`] (along y, the width) ×
//! [`GeneratorParams::table_depth_m`] (along x, the depth) and is parameterised by
//! `(u, v) ∈ [0, 1]²`: [`GeneratorParams::table_point`] maps `u` linearly across the
//! width (u = 0 at the person's right, −y end; u = 1 at the left) and `v` in depth
//! (v = 0 at the near edge, v = 1 at the far edge).
//!
//! **A movement** starts and ends in the base pose (right arm hanging beside the chair)
//! and has five phases: rest, reach, hold, return, rest. The reach target is solved by
//! `robot-model`'s damped least-squares IK for the right arm (6 DOF) with the trunk
//! leaning and turning towards the target by a smooth rule ([`Generator`] docs):
//! - **grasping**: the palm centre (`r_palm`) at the object's grasp point,
//!   [`GeneratorParams::object_height_m`] above the table point, the fingers pointing
//!   forward-down towards the object with the thumb up (a cup grasp);
//! - **pointing**: the index fingertip stops *above* the table, on the ray from the eye
//!   to the table point, [`GeneratorParams::pointing_stop_m`] short of the table point,
//!   the finger pointing along the ray (paper 03 Tab. 4: the fingertip never touches
//!   the table).
//!
//! **Hand shape.** The index and thumb tips move with the hand's posture, not rigidly
//! with the palm: relaxed at rest, an open cup grip (aperture ≈ 9.6 cm) for grasping,
//! the index extended and the thumb tucked for pointing; the shape forms during the
//! first [`GeneratorParams::hand_preshape_end`] of the reach (pre-shaping, Jeannerod
//! 1984) and relaxes over the end of the return ([`HAND_SHAPES`]).
//!
//! Each joint moves in joint space with a minimum-jerk profile, the elbow leading on
//! the reach (and lagging on the return) and flexing a little extra in transit so the
//! hand clears the table edge.
//!
//! **Variation** per repetition (all drawn from the repetition's own seeded stream):
//! total duration, phase lengths, a smooth monotone time warp, start and end base pose,
//! via-point offsets of the joint paths (path scatter), the reach target (endpoint
//! scatter; for pointing mostly along the pointing ray) and the hand orientation; plus
//! i.i.d. Gaussian marker noise from a second stream. The defaults are calibrated so
//! that [`intrinsic_errors`] reproduces the "intrinsic error" columns of paper 03
//! (Tables 1–4).

use crate::error::{Error, Result};
use nalgebra::{Point3, UnitQuaternion, Vector3};
use oac_core::rng::{item_rng, item_seed};
use oac_core::Trajectory;
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use rayon::prelude::*;
use robot_model::{IkParams, IkSolver, IkTarget, Model, State};
use serde::{Deserialize, Serialize};

/// The body model (robot-model's `datasets/models/human_upper_body.urdf`).
const URDF: &str = include_str!("../../../datasets/models/human_upper_body.urdf");

/// `(u, v)` may exceed `[0, 1]` by at most this much (rounding); larger excursions are
/// errors.
pub const UV_TOLERANCE: f64 = 1e-9;

/// Largest accepted number of samples of one recording (guards absurd settings).
const MAX_SAMPLES: f64 = 1e6;

/// The arm joints driven by the generator (right arm), in this order everywhere.
const ARM_JOINTS: [&str; 6] = [
    "r_shoulder_flex",
    "r_shoulder_abd",
    "r_shoulder_rot",
    "r_elbow_flex",
    "r_wrist_flex",
    "r_wrist_dev",
];

/// The left arm's joints; it rests in the base pose throughout.
const LEFT_ARM_JOINTS: [&str; 6] = [
    "l_shoulder_flex",
    "l_shoulder_abd",
    "l_shoulder_rot",
    "l_elbow_flex",
    "l_wrist_flex",
    "l_wrist_dev",
];

/// Default base pose of each arm (rad, order of [`ARM_JOINTS`]): arm hanging beside the
/// chair, slightly abducted (clear of the seat) and with the elbow slightly flexed
/// ([`GeneratorParams::rest_arm_rad`]).
const REST_ARM: [f64; 6] = [0.05, 0.12, 0.0, 0.20, 0.0, 0.0];

/// IK start configuration of the right arm for the reach (rad): a generic forward reach,
/// the same for every target, so nearby targets get nearby solutions.
const IK_START: [f64; 6] = [0.9, 0.15, 0.2, 1.0, 0.0, 0.0];

/// Index of the elbow in [`ARM_JOINTS`].
const ELBOW: usize = 3;
/// Index of the shoulder flexion in [`ARM_JOINTS`].
const SHOULDER_FLEX: usize = 0;

/// Number of moving coordinates of a movement: trunk yaw, trunk pitch, 6 arm joints.
const MOVING: usize = 8;

/// Downward tilt of the grasping hand's approach direction below the horizontal (deg).
const GRASP_TILT_DEG: f64 = 15.0;

/// The index and thumb tip positions (m) in the right hand's frame (`r_hand`: origin at
/// the wrist centre, fingers along −z, palm facing +y, thumb side +x) for the three hand
/// shapes, `[index, thumb]`:
/// - `relaxed` (arm hanging): fingers loosely curled, thumb beside the index
///   (aperture ≈ 6.5 cm);
/// - `grasp` (cup grip, the model's `r_index_tip` / `r_thumb_tip` markers): the index
///   flexed 20° / 45° at its joints, the thumb opposed (aperture ≈ 9.6 cm for a cup of
///   ≈ 8 cm);
/// - `point`: the index straight along the hand (palm 0.110 m + finger 0.079 m), the
///   thumb tucked over the flexed middle finger.
pub const HAND_SHAPES: HandShapes = HandShapes {
    relaxed: [[0.026, 0.048, -0.160], [0.060, 0.045, -0.093]],
    grasp: [
        [0.028272, 0.04164, -0.174981],
        [0.085256, 0.043556, -0.097865],
    ],
    point: [[0.028, 0.0, -0.189], [0.012, 0.040, -0.105]],
};

/// Index and thumb tip positions of the hand shapes ([`HAND_SHAPES`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandShapes {
    /// At rest.
    pub relaxed: [[f64; 3]; 2],
    /// Held while grasping.
    pub grasp: [[f64; 3]; 2],
    /// Held while pointing.
    pub point: [[f64; 3]; 2],
}

/// The two movement types of the papers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Action {
    /// "This object there": the index finger points at a table position and stops
    /// above the table.
    Pointing,
    /// The hand reaches the object at a table position.
    Grasping,
}

impl Action {
    /// Both actions, pointing first.
    pub const ALL: [Action; 2] = [Action::Pointing, Action::Grasping];

    /// Lower-case name (`"pointing"`, `"grasping"`).
    pub fn name(self) -> &'static str {
        match self {
            Action::Pointing => "pointing",
            Action::Grasping => "grasping",
        }
    }

    /// Stream index that separates the two actions' random numbers under one seed.
    fn stream(self) -> u64 {
        match self {
            Action::Pointing => 0,
            Action::Grasping => 1,
        }
    }
}

/// Which seven markers a recording contains (both papers record seven 3-D points).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum MarkerLayout {
    /// Paper 02 (Vicon): sternum, shoulder, elbow, wrist, knuckles, index finger, thumb
    /// (the paper names six; the seventh is taken to be the wrist, see
    /// `docs/models.md`).
    Herzog2008,
    /// Paper 03 (magnetic sensors, Fig. 3): neck, shoulder, elbow, wrist, middle of
    /// the hand (palm), index finger, thumb.
    Herzog2007,
}

impl MarkerLayout {
    /// The seven marker names of `human_upper_body.urdf`, in recording order.
    pub fn names(self) -> [&'static str; 7] {
        match self {
            MarkerLayout::Herzog2008 => [
                "sternum",
                "r_shoulder",
                "r_elbow",
                "r_wrist",
                "r_knuckles",
                "r_index_tip",
                "r_thumb_tip",
            ],
            MarkerLayout::Herzog2007 => [
                "neck",
                "r_shoulder",
                "r_elbow",
                "r_wrist",
                "r_palm",
                "r_index_tip",
                "r_thumb_tip",
            ],
        }
    }
}

/// Settings of the generator (SI units: m, s, rad; relative spreads are fractions).
/// [`Default`] gives the calibrated values of `docs/herzog-pointing-grasping.md`;
/// [`Generator::new`] checks them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeneratorParams {
    // --- scene ---
    /// Height of the pelvis frame (hip joint centres) above the floor when seated, m.
    /// Default 0.57 (seat surface ≈ 0.47 m plus ≈ 0.10 m to the hip joints).
    pub seat_height_m: f64,
    /// Height of the table top above the floor, m. Default 0.75.
    pub table_height_m: f64,
    /// World x of the action region's near edge (v = 0), m. Default 0.35: 25 cm in
    /// front of the sternum marker (x = 0.10 m).
    pub region_near_x_m: f64,
    /// World y of the action region's centre line, m. Default −0.15 (centred slightly
    /// to the right, in front of the acting right arm).
    pub region_center_y_m: f64,
    /// Width of the action region (along y, parameter u), m. Papers: 0.80.
    pub table_width_m: f64,
    /// Depth of the action region (along x, parameter v), m. Papers: 0.30.
    pub table_depth_m: f64,
    /// Height of the object's grasp point (where the palm centre goes) above the table
    /// top, m. Default 0.05 (the middle of a cup).
    pub object_height_m: f64,
    /// Mean distance by which the pointing fingertip stops short of the table point,
    /// measured along the eye–table-point ray, m. Default 0.15.
    pub pointing_stop_m: f64,
    /// Markers recorded. Default [`MarkerLayout::Herzog2008`].
    pub markers: MarkerLayout,
    // --- timing ---
    /// Sampling rate, Hz. Paper 02: 60; paper 03: 25.
    pub rate_hz: f64,
    /// Mean duration of a recording (rest, reach, hold, return, rest), s. Default 2.0
    /// (paper 03: 50 samples at 25 Hz).
    pub duration_s: f64,
    /// Relative standard deviation of the duration per repetition. Default 0.07.
    pub duration_jitter: f64,
    /// Mean fractions of the duration spent in the phases rest, reach, hold, return
    /// (the final rest takes the remainder). Default `[0.06, 0.38, 0.12, 0.38]`.
    pub phase_fractions: [f64; 4],
    /// Relative standard deviation of each phase's length per repetition (the five
    /// lengths are renormalised to the duration). Default 0.06.
    pub phase_jitter: f64,
    /// Standard deviation of the two coefficients `a_k` of the monotone time warp
    /// `w(τ) = τ + Σ_k a_k sin(kπτ)/(kπ)` (k = 1, 2; normalised time τ ∈ [0, 1]).
    /// Default 0.022.
    pub time_warp: f64,
    // --- spatial variation ---
    /// Standard deviation of the start and end base pose per arm joint and of the trunk
    /// angles (half of it), rad. Default 0.02.
    pub base_pose_jitter_rad: f64,
    /// Standard deviation of the via-point offset of each arm joint's path during the
    /// reach and (independently) the return, applied with the bump `64 s³(1−s)³` of
    /// the phase's progress `s`, rad (trunk: a third of it). Default 0.028.
    pub via_jitter_rad: f64,
    /// Extra elbow flexion in transit (amplitude of the lift bump `bump(s^γ)`, whose
    /// peak sits at reach progress [`GeneratorParams::lift_peak`]), rad: the hand rises
    /// close to the body before it moves forward over the table edge. Default 1.6.
    pub elbow_lift_rad: f64,
    /// Extra shoulder flexion in transit (same bump; negative = extension, the elbow
    /// moves back while the hand rises), rad. Default −0.75.
    pub shoulder_lift_rad: f64,
    /// Reach progress (0–1) at which the extra elbow flexion peaks (the return
    /// mirrors it). Default 0.3.
    pub lift_peak: f64,
    /// Fraction of a phase by which the elbow leads the other joints (the elbow's
    /// minimum-jerk profile runs over the first `1 − lead` of the reach and the last
    /// `1 − lead` of the return). Default 0.4.
    pub elbow_lead: f64,
    /// Fraction of a phase by which the shoulder flexion lags (its profile runs over the
    /// last `1 − lag` of the reach and the first `1 − lag` of the return). Default 0.
    pub shoulder_lag: f64,
    /// Standard deviation per axis of the grasp target (the palm's stop), m.
    /// Default 0.0043.
    pub grasp_scatter_m: f64,
    /// Standard deviation of the pointing fingertip's stop along the pointing ray, m.
    /// Default 0.0185.
    pub point_scatter_along_m: f64,
    /// Standard deviation per axis of the pointing fingertip's stop across the ray, m.
    /// Default 0.0122.
    pub point_scatter_lateral_m: f64,
    /// Standard deviation per axis of a random rotation of the target hand
    /// orientation, rad. Default 0.05.
    pub orientation_jitter_rad: f64,
    /// Standard deviation per coordinate of the i.i.d. Gaussian marker noise, m.
    /// Default 0.003.
    pub marker_noise_m: f64,
    /// Fraction of the reach by which the hand has formed its shape (and of the return,
    /// counted from its end, over which it relaxes). Default 0.7.
    pub hand_preshape_end: f64,
    /// Standard deviation per axis of the index and thumb tips' positions in the held
    /// hand shape (hand frame), m. Default 0.003.
    pub hand_shape_jitter_m: f64,
    /// Rest pose of each arm (rad: shoulder flexion, abduction, rotation, elbow
    /// flexion, wrist flexion, deviation; the left arm's mirrored axes make the same
    /// values a mirrored pose): where every movement starts and ends (plus
    /// [`GeneratorParams::base_pose_jitter_rad`]), and the idle left arm. Default: the
    /// arm hanging beside the chair, slightly abducted and with the elbow slightly
    /// flexed, `[0.05, 0.12, 0, 0.20, 0, 0]`.
    #[serde(default = "default_rest_arm")]
    pub rest_arm_rad: [f64; 6],
}

fn default_rest_arm() -> [f64; 6] {
    REST_ARM
}

impl Default for GeneratorParams {
    fn default() -> Self {
        GeneratorParams {
            seat_height_m: 0.57,
            table_height_m: 0.75,
            region_near_x_m: 0.35,
            region_center_y_m: -0.15,
            table_width_m: 0.80,
            table_depth_m: 0.30,
            object_height_m: 0.05,
            pointing_stop_m: 0.15,
            markers: MarkerLayout::Herzog2008,
            rate_hz: 60.0,
            duration_s: 2.0,
            duration_jitter: 0.07,
            phase_fractions: [0.06, 0.38, 0.12, 0.38],
            phase_jitter: 0.06,
            time_warp: 0.022,
            base_pose_jitter_rad: 0.02,
            via_jitter_rad: 0.028,
            elbow_lift_rad: 1.6,
            shoulder_lift_rad: -0.75,
            lift_peak: 0.3,
            elbow_lead: 0.4,
            shoulder_lag: 0.0,
            grasp_scatter_m: 0.0043,
            point_scatter_along_m: 0.0185,
            point_scatter_lateral_m: 0.0122,
            orientation_jitter_rad: 0.05,
            marker_noise_m: 0.003,
            hand_preshape_end: 0.7,
            hand_shape_jitter_m: 0.003,
            rest_arm_rad: REST_ARM,
        }
    }
}

fn check_positive(name: &'static str, value: f64) -> Result<()> {
    if !value.is_finite() {
        return Err(Error::NonFinite { what: name, value });
    }
    if value <= 0.0 {
        return Err(Error::InvalidParameter {
            name,
            value,
            reason: "must be positive",
        });
    }
    Ok(())
}

fn check_spread(name: &'static str, value: f64, max: f64) -> Result<()> {
    if !value.is_finite() {
        return Err(Error::NonFinite { what: name, value });
    }
    if !(0.0..=max).contains(&value) {
        return Err(Error::InvalidParameter {
            name,
            value,
            reason: "must be non-negative and not absurdly large",
        });
    }
    Ok(())
}

impl GeneratorParams {
    /// Paper 02's protocol: 60 Hz, markers of [`MarkerLayout::Herzog2008`].
    pub fn herzog2008() -> Self {
        GeneratorParams::default()
    }

    /// Paper 03's protocol: 25 Hz (2 s = 50 samples), markers of
    /// [`MarkerLayout::Herzog2007`].
    pub fn herzog2007() -> Self {
        GeneratorParams {
            rate_hz: 25.0,
            markers: MarkerLayout::Herzog2007,
            ..GeneratorParams::default()
        }
    }

    /// Checks every setting (finite, positive where needed, phase fractions leaving
    /// room for the final rest).
    pub fn check(&self) -> Result<()> {
        check_positive("seat_height_m", self.seat_height_m)?;
        check_positive("table_height_m", self.table_height_m)?;
        check_positive("table_width_m", self.table_width_m)?;
        check_positive("table_depth_m", self.table_depth_m)?;
        check_positive("region_near_x_m", self.region_near_x_m)?;
        check_positive("rate_hz", self.rate_hz)?;
        check_positive("duration_s", self.duration_s)?;
        if !self.region_center_y_m.is_finite() {
            return Err(Error::NonFinite {
                what: "region_center_y_m",
                value: self.region_center_y_m,
            });
        }
        check_spread("object_height_m", self.object_height_m, 0.5)?;
        check_spread("pointing_stop_m", self.pointing_stop_m, 0.5)?;
        check_spread("duration_jitter", self.duration_jitter, 0.2)?;
        check_spread("phase_jitter", self.phase_jitter, 0.3)?;
        check_spread("time_warp", self.time_warp, 0.15)?;
        check_spread("base_pose_jitter_rad", self.base_pose_jitter_rad, 0.3)?;
        check_spread("via_jitter_rad", self.via_jitter_rad, 0.5)?;
        check_spread("elbow_lift_rad", self.elbow_lift_rad, 2.5)?;
        if !(self.shoulder_lift_rad.is_finite() && self.shoulder_lift_rad.abs() <= 1.5) {
            return Err(Error::InvalidParameter {
                name: "shoulder_lift_rad",
                value: self.shoulder_lift_rad,
                reason: "must be finite with magnitude at most 1.5 rad",
            });
        }
        check_spread("grasp_scatter_m", self.grasp_scatter_m, 0.1)?;
        check_spread("point_scatter_along_m", self.point_scatter_along_m, 0.1)?;
        check_spread("point_scatter_lateral_m", self.point_scatter_lateral_m, 0.1)?;
        check_spread("orientation_jitter_rad", self.orientation_jitter_rad, 0.5)?;
        check_spread("marker_noise_m", self.marker_noise_m, 1.0)?;
        check_spread("hand_shape_jitter_m", self.hand_shape_jitter_m, 0.02)?;
        if !(self.hand_preshape_end > 0.0 && self.hand_preshape_end <= 1.0) {
            return Err(Error::InvalidParameter {
                name: "hand_preshape_end",
                value: self.hand_preshape_end,
                reason: "must lie in (0, 1]",
            });
        }
        for (name, value) in [
            ("elbow_lead", self.elbow_lead),
            ("shoulder_lag", self.shoulder_lag),
        ] {
            if !(value.is_finite() && (0.0..0.9).contains(&value)) {
                return Err(Error::InvalidParameter {
                    name,
                    value,
                    reason: "must lie in [0, 0.9)",
                });
            }
        }
        if !(self.lift_peak.is_finite() && self.lift_peak > 0.05 && self.lift_peak < 0.95) {
            return Err(Error::InvalidParameter {
                name: "lift_peak",
                value: self.lift_peak,
                reason: "must lie in (0.05, 0.95)",
            });
        }
        let mut sum = 0.0;
        for &f in &self.phase_fractions {
            if !(f.is_finite() && f > 0.0) {
                return Err(Error::InvalidParameter {
                    name: "phase_fractions",
                    value: f,
                    reason: "every phase fraction must be finite and positive",
                });
            }
            sum += f;
        }
        if sum >= 1.0 {
            return Err(Error::InvalidParameter {
                name: "phase_fractions",
                value: sum,
                reason:
                    "the four fractions must sum to less than 1 (the final rest takes the rest)",
            });
        }
        let samples = self.duration_s * (1.0 + 4.0 * self.duration_jitter) * self.rate_hz;
        if samples > MAX_SAMPLES {
            return Err(Error::InvalidParameter {
                name: "rate_hz",
                value: self.rate_hz,
                reason: "duration × rate gives too many samples",
            });
        }
        if self.duration_s * (1.0 - 4.0 * self.duration_jitter) * self.rate_hz < 8.0 {
            return Err(Error::InvalidParameter {
                name: "rate_hz",
                value: self.rate_hz,
                reason: "duration × rate must give at least 8 samples",
            });
        }
        Ok(())
    }

    /// World position of table parameter `(u, v)` on the table top (a linear map; it
    /// extrapolates outside `[0, 1]²`): `x = near_x + v · depth`,
    /// `y = center_y + (u − ½) · width`, `z = table height`.
    pub fn table_point(&self, u: f64, v: f64) -> Point3<f64> {
        Point3::new(
            self.region_near_x_m + v * self.table_depth_m,
            self.region_center_y_m + (u - 0.5) * self.table_width_m,
            self.table_height_m,
        )
    }

    /// The inverse of [`GeneratorParams::table_point`] for the horizontal coordinates
    /// (z is ignored): `(u, v)` of a world point (not clamped).
    pub fn table_uv(&self, p: &Point3<f64>) -> [f64; 2] {
        [
            (p.y - self.region_center_y_m) / self.table_width_m + 0.5,
            (p.x - self.region_near_x_m) / self.table_depth_m,
        ]
    }
}

/// One recorded movement: 7 markers × xyz over time, with its ground truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recording {
    /// Movement type.
    pub action: Action,
    /// Table parameter `(u, v)` (see [`GeneratorParams::table_point`]).
    pub table_uv: [f64; 2],
    /// The table point of `table_uv` on the table top (world, m): the object's position
    /// (grasping) or the meant pointing position (pointing).
    pub table_point: [f64; 3],
    /// Where the reach aimed before scatter (world, m): the object's grasp point
    /// (grasping) or the nominal fingertip stop on the eye ray (pointing).
    pub nominal_stop: [f64; 3],
    /// The effector's noise-free position during the hold (world, m): the palm centre
    /// (grasping: the grasp position of paper 03 Tab. 3) or the index fingertip
    /// (pointing: the fingertip position of Tab. 4).
    pub stop_position: [f64; 3],
    /// The index fingertip's noise-free stop for pointing (`None` for grasping).
    pub fingertip_stop: Option<[f64; 3]>,
    /// Marker names, in the order of the trajectory's channels (3 per marker).
    pub marker_names: Vec<String>,
    /// Marker positions (m), 21 channels `x, y, z` per marker, times from 0 s at
    /// `rate_hz`, with marker noise.
    pub markers: Trajectory,
    /// The noise-free configuration of [`Generator::model`] at every sample (channels
    /// in the model's DOF order, same times as `markers`): what a renderer needs to
    /// show the movement.
    pub joints: Trajectory,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Start and end of the hold phase, s.
    pub hold_s: [f64; 2],
}

impl Recording {
    /// Duration (first to last sample), s.
    pub fn duration_s(&self) -> f64 {
        self.markers.duration()
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.markers.len()
    }

    /// Always false (a recording has samples); for clippy's `len` convention.
    pub fn is_empty(&self) -> bool {
        self.markers.is_empty()
    }

    /// Track of marker `name` (noisy positions over time).
    pub fn marker_track(&self, name: &str) -> Result<Vec<Point3<f64>>> {
        let m =
            self.marker_names
                .iter()
                .position(|n| n == name)
                .ok_or(Error::InvalidParameter {
                    name: "marker name",
                    value: f64::NAN,
                    reason: "not a marker of this recording",
                })?;
        Ok(self
            .markers
            .samples()
            .map(|s| Point3::new(s[3 * m], s[3 * m + 1], s[3 * m + 2]))
            .collect())
    }
}

/// The generator: holds the body model and the scene; thread-safe (`&self` methods).
///
/// **Trunk.** The seated trunk turns (yaw ψ) and leans forward (pitch θ, about the hip
/// joint centres) towards the wrist target `w`: `ψ = 0.3 · atan2(w_y − s_y, w_x − s_x)`
/// from the upright right shoulder `s`, and θ is the smallest lean that brings the
/// shoulder to the "comfortable" distance `d = d₀ − softplus(d₀ − r_c)` from `w`
/// (`d₀`: distance from the upright, turned shoulder; `r_c` = 0.85 × the
/// shoulder–wrist length; softplus width 4 cm), at most 0.7 rad — searched before the
/// lean that brings the shoulder closest to `w`, which is taken when no lean reaches
/// `d` (upright for targets close in front of the chest). `d` is smooth in `w`, so is
/// the whole posture. The arm's 6 joints then solve the target by IK (see
/// `solve_reach`: wrist centre by shoulder and elbow, effector by the wrist joints,
/// position polish by all six), always from the same start configuration.
#[derive(Debug, Clone)]
pub struct Generator {
    params: GeneratorParams,
    model: Model,
    /// Configuration entries: base tx, ty, tz, rz (yaw), ry (pitch), rx (roll).
    base_dofs: [usize; 6],
    arm_dofs: [usize; 6],
    left_dofs: [usize; 6],
    /// Model point indices of the recorded markers.
    marker_points: Vec<usize>,
    marker_names: Vec<String>,
    /// The right hand's link and the palm centre in its frame.
    hand_link: usize,
    palm_offset: Vector3<f64>,
    /// Channels (marker slots) of the index and thumb tips, which follow the hand shape.
    shape_slots: [Option<usize>; 2],
    wrist_point: usize,
    /// Right shoulder centre in the pelvis (torso) frame.
    shoulder_in_pelvis: Vector3<f64>,
    /// Eye position (world) in the upright base pose.
    eye: Point3<f64>,
    /// Shoulder-to-wrist length of the arm (m).
    reach_wrist_m: f64,
}

/// Minimum-jerk profile `10s³ − 15s⁴ + 6s⁵` on `[0, 1]` (clamped outside).
fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
}

/// Bump `64 s³ (1 − s)³`: 0 with zero first and second derivatives at both ends, 1 at
/// s = ½.
fn bump(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    let b = s * (1.0 - s);
    64.0 * b * b * b
}

fn gauss<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    rng.sample(StandardNormal)
}

/// Smooth `ln(1 + e^(x/w)) · w`.
fn softplus(x: f64, w: f64) -> f64 {
    let z = x / w;
    if z > 30.0 {
        x
    } else {
        w * z.exp().ln_1p()
    }
}

/// The random draws of one repetition (all drawn up front, in a fixed order).
struct Variation {
    duration_s: f64,
    /// Phase boundaries in normalised time: rest end, reach end, hold end, return end.
    bounds: [f64; 4],
    warp: [f64; 2],
    start: [f64; MOVING],
    end: [f64; MOVING],
    via_reach: [f64; MOVING],
    via_return: [f64; MOVING],
    target_offset: Vector3<f64>,
    orientation: Vector3<f64>,
    /// Offsets (unit σ) of the index and thumb tips in the held hand shape.
    hand: [Vector3<f64>; 2],
}

/// A planned movement: the 8 moving coordinates through the phases.
struct Plan {
    var: Variation,
    target: [f64; MOVING],
    /// Elbow lead, shoulder-flexion lag (fractions of a phase).
    lead: f64,
    lag: f64,
    /// Extra elbow flexion in transit (rad) and the exponent `γ` that puts the peak of
    /// `bump(s^γ)` at the configured progress.
    lift: f64,
    shoulder_lift: f64,
    lift_gamma: f64,
}

impl Plan {
    /// Normalised warped time of normalised clock time `t ∈ [0, 1]`.
    fn warp(&self, t: f64) -> f64 {
        let [a1, a2] = self.var.warp;
        let pi = std::f64::consts::PI;
        (t + a1 * (pi * t).sin() / pi + a2 * (2.0 * pi * t).sin() / (2.0 * pi)).clamp(0.0, 1.0)
    }

    /// Progress of coordinate `j` at reach progress `s`: the elbow leads, the shoulder
    /// flexion lags, the others follow `s`.
    fn shaped(&self, j: usize, s: f64) -> f64 {
        if j == 2 + ELBOW {
            s / (1.0 - self.lead)
        } else if j == 2 + SHOULDER_FLEX {
            (s - self.lag) / (1.0 - self.lag)
        } else {
            s
        }
    }

    /// Reach-shaped transition from `rest` to the target at reach progress `r`
    /// (the return is the time-reversed reach to its own end pose).
    fn transit(&self, rest: &[f64; MOVING], r: f64, via: &[f64; MOVING], s: f64) -> [f64; MOVING] {
        let mut out = [0.0; MOVING];
        let lift = bump(r.clamp(0.0, 1.0).powf(self.lift_gamma));
        for (j, o) in out.iter_mut().enumerate() {
            *o = rest[j]
                + (self.target[j] - rest[j]) * min_jerk(self.shaped(j, r))
                + via[j] * bump(s);
            if j == 2 + ELBOW {
                *o += self.lift * lift;
            } else if j == 2 + SHOULDER_FLEX {
                *o += self.shoulder_lift * lift;
            }
        }
        out
    }

    /// Hand-shape activation at normalised (warped) time τ: 0 relaxed, 1 the held
    /// shape; minimum jerk over the first `end` of the reach and the last `end` of the
    /// return.
    fn shape_activation(&self, tau: f64, end: f64) -> f64 {
        let [b0, b1, b2, b3] = self.var.bounds;
        if tau < b0 || tau >= b3 {
            0.0
        } else if tau < b1 {
            min_jerk(((tau - b0) / (b1 - b0) / end).min(1.0))
        } else if tau < b2 {
            1.0
        } else {
            min_jerk(((b3 - tau) / (b3 - b2) / end).min(1.0))
        }
    }

    /// The moving coordinates at normalised (warped) time τ.
    fn at(&self, tau: f64) -> [f64; MOVING] {
        let [b0, b1, b2, b3] = self.var.bounds;
        if tau < b0 {
            self.var.start
        } else if tau < b1 {
            let s = (tau - b0) / (b1 - b0);
            self.transit(&self.var.start, s, &self.var.via_reach, s)
        } else if tau < b2 {
            self.target
        } else if tau < b3 {
            let s = (tau - b2) / (b3 - b2);
            self.transit(&self.var.end, 1.0 - s, &self.var.via_return, s)
        } else {
            self.var.end
        }
    }
}

impl Generator {
    /// A generator with checked settings; loads the body model.
    pub fn new(params: GeneratorParams) -> Result<Self> {
        params.check()?;
        let model = Model::from_urdf_str(URDF)?;
        let base_names = [
            "base_tx", "base_ty", "base_tz", "base_rz", "base_ry", "base_rx",
        ];
        let mut base_dofs = [0; 6];
        for (d, n) in base_dofs.iter_mut().zip(base_names) {
            *d = model.dof_index(n)?;
        }
        let mut arm_dofs = [0; 6];
        for (d, n) in arm_dofs.iter_mut().zip(ARM_JOINTS) {
            *d = model.dof_index(n)?;
        }
        let mut left_dofs = [0; 6];
        for (d, n) in left_dofs.iter_mut().zip(LEFT_ARM_JOINTS) {
            *d = model.dof_index(n)?;
        }
        let names = params.markers.names();
        let marker_points = names
            .iter()
            .map(|n| model.point_index(n))
            .collect::<std::result::Result<Vec<_>, _>>()?;
        let palm = model.point_index("r_palm")?;
        let hand_link = model.link_index("r_hand")?;
        let palm_offset = model
            .points()
            .get(palm)
            .filter(|p| p.link == hand_link)
            .map(|p| p.offset)
            .ok_or(Error::InvalidParameter {
                name: "r_palm",
                value: 0.0,
                reason: "the palm point must be attached to r_hand",
            })?;
        let shape_slots =
            ["r_index_tip", "r_thumb_tip"].map(|n| names.iter().position(|m| *m == n));
        let head_point = model.point_index("head")?;
        let shoulder_point = model.point_index("r_shoulder")?;
        // Neutral pose with the pelvis at the world origin: offsets in the pelvis frame.
        let mut state = model.new_state();
        let q0 = model.neutral_configuration();
        model.forward(&q0, &mut state)?;
        let shoulder = model.point_position(&state, shoulder_point)?;
        let head = model.point_position(&state, head_point)?;
        let up = Vector3::new(0.0, 0.0, params.seat_height_m);
        // Eyes: 8 cm in front of the head centre.
        let eye = Point3::from(head.coords + up + Vector3::new(0.08, 0.0, 0.0));
        let wrist_point = model.point_index("r_wrist")?;
        let wrist = model.point_position(&state, wrist_point)?;
        let gen = Generator {
            reach_wrist_m: (wrist - shoulder).norm(),
            shoulder_in_pelvis: shoulder.coords,
            eye,
            params,
            model,
            base_dofs,
            arm_dofs,
            left_dofs,
            marker_points,
            marker_names: names.iter().map(|s| (*s).to_owned()).collect(),
            hand_link,
            palm_offset,
            shape_slots,
            wrist_point,
        };
        // The base pose must be a valid configuration (limits): check once.
        let mut rest = [0.0; MOVING];
        rest[2..].copy_from_slice(&gen.params.rest_arm_rad);
        let q = gen.full_configuration(&rest);
        gen.model.check_limits(&q)?;
        Ok(gen)
    }

    /// The settings.
    pub fn params(&self) -> &GeneratorParams {
        &self.params
    }

    /// The body model (`human_upper_body.urdf`).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// World position of table parameter `(u, v)` ([`GeneratorParams::table_point`]).
    pub fn table_point(&self, u: f64, v: f64) -> Point3<f64> {
        self.params.table_point(u, v)
    }

    /// The eye position (world, upright base pose) from which pointing rays start.
    pub fn eye_point(&self) -> Point3<f64> {
        self.eye
    }

    /// Names of the recorded markers, in channel order.
    pub fn marker_names(&self) -> &[String] {
        &self.marker_names
    }

    /// Full 18-DOF configuration from the 8 moving coordinates given as offsets:
    /// `moving = [yaw, pitch, arm…]` absolute values (the arm's base pose is added by
    /// the caller where wanted).
    fn full_configuration(&self, moving: &[f64; MOVING]) -> Vec<f64> {
        let mut q = vec![0.0; self.model.dof()];
        q[self.base_dofs[2]] = self.params.seat_height_m;
        q[self.base_dofs[3]] = moving[0];
        q[self.base_dofs[4]] = moving[1];
        for (k, &d) in self.arm_dofs.iter().enumerate() {
            q[d] = moving[2 + k];
        }
        for (k, &d) in self.left_dofs.iter().enumerate() {
            q[d] = self.params.rest_arm_rad[k];
        }
        q
    }

    /// World position of the right shoulder for trunk yaw `psi` and pitch `theta`.
    fn shoulder_at(&self, psi: f64, theta: f64) -> Point3<f64> {
        let r = UnitQuaternion::from_euler_angles(0.0, theta, psi);
        Point3::new(0.0, 0.0, self.params.seat_height_m) + r * self.shoulder_in_pelvis
    }

    /// Trunk yaw and pitch for a reach of `effector` to `p` (see [`Generator`]).
    fn trunk_posture(&self, p: &Point3<f64>, reach_m: f64) -> (f64, f64) {
        let s0 = self.shoulder_at(0.0, 0.0);
        let psi = 0.3 * (p.y - s0.y).atan2(p.x - s0.x);
        let r_c = 0.85 * reach_m;
        let d0 = (self.shoulder_at(psi, 0.0) - p).norm();
        let want = d0 - softplus(d0 - r_c, 0.04);
        let dist = |theta: f64| (self.shoulder_at(psi, theta) - p).norm();
        let max_lean = 0.7;
        // The shoulder turns about the hips, so its distance to `p` is unimodal in the
        // lean: find the closest lean (golden section), then the smallest lean before it
        // that reaches `want` (bisection on the decreasing part). Without such a lean,
        // the closest one: the largest for far targets, upright for targets close in
        // front of the chest, where leaning only moves the shoulder away.
        let (mut a, mut b) = (0.0, max_lean);
        let r = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..60 {
            let (c, d) = (b - r * (b - a), a + r * (b - a));
            if dist(c) <= dist(d) {
                b = d;
            } else {
                a = c;
            }
        }
        let closest = 0.5 * (a + b);
        if dist(closest) >= want {
            return (psi, closest);
        }
        let (mut lo, mut hi) = (0.0, closest);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if dist(mid) > want {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (psi, 0.5 * (lo + hi))
    }

    /// The arm model for trunk yaw `psi` and pitch `theta`: everything but the right
    /// arm locked (pelvis on the seat, left arm at rest), plus the extra `locks`.
    fn arm_model(&self, psi: f64, theta: f64, locks: &[(&str, f64)]) -> Result<Model> {
        let mut all: Vec<(&str, f64)> = vec![
            ("base_tx", 0.0),
            ("base_ty", 0.0),
            ("base_tz", self.params.seat_height_m),
            ("base_rz", psi),
            ("base_ry", theta),
            ("base_rx", 0.0),
        ];
        for (k, n) in LEFT_ARM_JOINTS.iter().enumerate() {
            all.push((n, self.params.rest_arm_rad[k]));
        }
        all.extend_from_slice(locks);
        Ok(self.model.with_locked_joints(&all)?)
    }

    /// Position-only damped least-squares IK of model point `point` at `p` from `q0`.
    fn solve_point(
        model: &Model,
        point: usize,
        p: &Point3<f64>,
        q0: &[f64],
    ) -> Result<(Vec<f64>, f64)> {
        let pt = model.points().get(point).ok_or(Error::Empty {
            what: "model point",
        })?;
        Self::solve_at(model, (pt.link, pt.offset), p, q0)
    }

    /// Position-only damped least-squares IK of the point `offset` of `link` at `p`.
    fn solve_at(
        model: &Model,
        (link, offset): (usize, Vector3<f64>),
        p: &Point3<f64>,
        q0: &[f64],
    ) -> Result<(Vec<f64>, f64)> {
        let params = IkParams {
            max_iterations: 300,
            position_tolerance: 1e-7,
            ..IkParams::default()
        };
        let mut solver = IkSolver::new(model, params)?;
        let sol = solver.solve(model, &IkTarget::position(link, offset, *p), q0)?;
        Ok((sol.q, sol.position_error))
    }

    /// Solves the right arm so that the effector (a link and a point in its frame) is at `p` with the
    /// wrist centre on the line through `p` along `-dir` (the hand points along `dir`):
    /// (1) shoulder and elbow put the wrist centre at `p − L·dir` (`L`: wrist-to-effector
    /// distance), (2) the two wrist joints turn the hand onto `p`, (3) if the wrist hit
    /// its limits, all six joints correct the position (minimal change). Returns the 8
    /// moving coordinates and the remaining position error (m).
    fn solve_reach(
        &self,
        effector: (usize, Vector3<f64>),
        p: &Point3<f64>,
        dir: &Vector3<f64>,
        psi: f64,
        theta: f64,
    ) -> Result<([f64; MOVING], f64)> {
        let arm = self.arm_model(psi, theta, &[])?;
        let idx = ARM_JOINTS
            .iter()
            .map(|n| arm.dof_index(n))
            .collect::<std::result::Result<Vec<_>, _>>()?;
        let mut q0 = vec![0.0; arm.dof()];
        for (k, &d) in idx.iter().enumerate() {
            q0[d] = IK_START[k];
        }
        let length = self.wrist_to(effector)?;
        let wrist_target = p - dir * length;
        let (q_arm, _) = Self::solve_point(&arm, self.wrist_point, &wrist_target, &q0)?;
        // Wrist joints only, the arm held.
        let held: Vec<(&str, f64)> = (0..4).map(|k| (ARM_JOINTS[k], q_arm[idx[k]])).collect();
        let hand = self.arm_model(psi, theta, &held)?;
        let wrist_idx = [
            hand.dof_index(ARM_JOINTS[4])?,
            hand.dof_index(ARM_JOINTS[5])?,
        ];
        let mut w0 = vec![0.0; hand.dof()];
        w0[wrist_idx[0]] = q_arm[idx[4]];
        w0[wrist_idx[1]] = q_arm[idx[5]];
        let (q_wrist, wrist_err) = Self::solve_at(&hand, effector, p, &w0)?;
        let mut q = q_arm;
        q[idx[4]] = q_wrist[wrist_idx[0]];
        q[idx[5]] = q_wrist[wrist_idx[1]];

        let (q, err) = if wrist_err > 1e-6 {
            Self::solve_at(&arm, effector, p, &q)?
        } else {
            (q, wrist_err)
        };
        let mut out = [0.0; MOVING];
        out[0] = psi;
        out[1] = theta;
        for (k, &d) in idx.iter().enumerate() {
            out[2 + k] = q[d];
        }
        Ok((out, err))
    }

    /// Distance from the wrist centre to the point `offset` of `link` (on the hand), m.
    fn wrist_to(&self, (link, offset): (usize, Vector3<f64>)) -> Result<f64> {
        let mut state = self.model.new_state();
        self.model
            .forward(&self.model.neutral_configuration(), &mut state)?;
        let a = self.model.point_position(&state, self.wrist_point)?;
        let b = Self::at_link(&state, link, &offset)?;
        Ok((b - a).norm())
    }

    /// World position of the point `offset` of `link` in `state`.
    fn at_link(state: &State, link: usize, offset: &Vector3<f64>) -> Result<Point3<f64>> {
        let pose = state
            .link_pose(link)
            .ok_or(Error::Empty { what: "link pose" })?;
        Ok(pose * Point3::from(*offset))
    }

    fn draw_variation<R: Rng + ?Sized>(&self, rng: &mut R) -> Variation {
        let p = &self.params;
        let duration_s = p.duration_s * (1.0 + p.duration_jitter * gauss(rng).clamp(-3.0, 3.0));
        let f = p.phase_fractions;
        let last = 1.0 - f.iter().sum::<f64>();
        let mut lengths = [f[0], f[1], f[2], f[3], last];
        for l in lengths.iter_mut() {
            *l *= (1.0 + p.phase_jitter * gauss(rng).clamp(-3.0, 3.0)).max(0.1);
        }
        let total: f64 = lengths.iter().sum();
        let mut bounds = [0.0; 4];
        let mut acc = 0.0;
        for (b, l) in bounds.iter_mut().zip(lengths) {
            acc += l / total;
            *b = acc;
        }
        let warp = [
            (p.time_warp * gauss(rng)).clamp(-0.4, 0.4),
            (p.time_warp * gauss(rng)).clamp(-0.4, 0.4),
        ];
        let pose = |rng: &mut R| {
            let mut q = [0.0; MOVING];
            q[0] = 0.5 * p.base_pose_jitter_rad * gauss(rng);
            q[1] = 0.5 * p.base_pose_jitter_rad * gauss(rng);
            for k in 0..6 {
                q[2 + k] = p.rest_arm_rad[k] + p.base_pose_jitter_rad * gauss(rng);
            }
            q
        };
        let start = pose(rng);
        let end = pose(rng);
        let via = |rng: &mut R| {
            let mut q = [0.0; MOVING];
            for (j, v) in q.iter_mut().enumerate() {
                let scale = if j < 2 { 1.0 / 3.0 } else { 1.0 };
                *v = scale * p.via_jitter_rad * gauss(rng);
            }
            q
        };
        let via_reach = via(rng);
        let via_return = via(rng);
        let target_offset = Vector3::new(gauss(rng), gauss(rng), gauss(rng));
        let orientation = Vector3::new(gauss(rng), gauss(rng), gauss(rng));
        // Drawn last, so the other draws do not depend on it.
        let hand = [
            Vector3::new(gauss(rng), gauss(rng), gauss(rng)),
            Vector3::new(gauss(rng), gauss(rng), gauss(rng)),
        ];
        Variation {
            duration_s,
            bounds,
            warp,
            start,
            end,
            via_reach,
            via_return,
            target_offset,
            orientation,
            hand,
        }
    }

    /// Records one repetition of `action` at table parameter `uv`; all its randomness
    /// comes from `repetition_seed` (movement and marker noise from separate streams,
    /// so the marker noise level does not change the movement).
    pub fn record(&self, action: Action, uv: [f64; 2], repetition_seed: u64) -> Result<Recording> {
        for &c in &uv {
            if !c.is_finite() {
                return Err(Error::NonFinite {
                    what: "table_uv",
                    value: c,
                });
            }
            if !(-UV_TOLERANCE..=1.0 + UV_TOLERANCE).contains(&c) {
                return Err(Error::InvalidParameter {
                    name: "table_uv",
                    value: c,
                    reason: "table parameters must lie in [0, 1]",
                });
            }
        }
        let uv = [uv[0].clamp(0.0, 1.0), uv[1].clamp(0.0, 1.0)];
        let p = &self.params;
        let mut rng = item_rng(repetition_seed, 0);
        let mut noise_rng = item_rng(repetition_seed, 1);
        let var = self.draw_variation(&mut rng);
        let table = self.table_point(uv[0], uv[1]);

        // The held hand shape (index and thumb tips in the hand frame).
        let shape = match action {
            Action::Grasping => HAND_SHAPES.grasp,
            Action::Pointing => HAND_SHAPES.point,
        };
        let held = [0, 1].map(|m| Vector3::from(shape[m]) + var.hand[m] * p.hand_shape_jitter_m);
        let relaxed = HAND_SHAPES.relaxed.map(Vector3::from);
        // Reach target and hand orientation.
        let (effector, nominal, target, finger_dir) = match action {
            Action::Grasping => {
                let g = table + Vector3::new(0.0, 0.0, p.object_height_m);
                let target = g + var.target_offset * p.grasp_scatter_m;
                let s = self.shoulder_at(0.0, 0.0);
                let mut horizontal = Vector3::new(g.x - s.x, g.y - s.y, 0.0);
                horizontal = horizontal.try_normalize(1e-9).unwrap_or(Vector3::x());
                // Fingers forward-down: halfway between the shoulder bearing and +x,
                // tilted down by GRASP_TILT_DEG.
                let h = (horizontal + Vector3::x() * 0.5)
                    .try_normalize(1e-9)
                    .unwrap_or(Vector3::x());
                let tilt: f64 = GRASP_TILT_DEG.to_radians();
                let dir = h * tilt.cos() - Vector3::z() * tilt.sin();
                ((self.hand_link, self.palm_offset), g, target, dir)
            }
            Action::Pointing => {
                let to_eye =
                    (self.eye - table)
                        .try_normalize(1e-9)
                        .ok_or(Error::InvalidParameter {
                            name: "table_uv",
                            value: uv[0],
                            reason: "table point coincides with the eye",
                        })?;
                let nominal = table + to_eye * p.pointing_stop_m;
                let e1 = to_eye
                    .cross(&Vector3::z())
                    .try_normalize(1e-9)
                    .unwrap_or(Vector3::y());
                let e2 = to_eye.cross(&e1);
                let o = var.target_offset;
                let target = nominal
                    + to_eye * (p.point_scatter_along_m * o.x)
                    + e1 * (p.point_scatter_lateral_m * o.y)
                    + e2 * (p.point_scatter_lateral_m * o.z);
                ((self.hand_link, held[0]), nominal, target, -to_eye)
            }
        };
        let dir = UnitQuaternion::from_scaled_axis(var.orientation * p.orientation_jitter_rad)
            * finger_dir
                .try_normalize(1e-9)
                .ok_or(Error::InvalidParameter {
                    name: "table_uv",
                    value: uv[0],
                    reason: "degenerate hand direction",
                })?;
        let wrist_target = target - dir * self.wrist_to(effector)?;
        let (psi, mut theta) = self.trunk_posture(&wrist_target, self.reach_wrist_m);
        let mut solved = None;
        for _ in 0..8 {
            let (q, err) = self.solve_reach(effector, &target, &dir, psi, theta)?;
            if err <= 1e-3 {
                solved = Some(q);
                break;
            }
            theta = (theta + 0.05).min(1.2);
        }
        let target_q = solved.ok_or(Error::InvalidParameter {
            name: "table_uv",
            value: uv[1],
            reason: "reach target out of the arm's reach",
        })?;

        let plan = Plan {
            var,
            target: target_q,
            lead: p.elbow_lead,
            lag: p.shoulder_lag,
            lift: p.elbow_lift_rad,
            shoulder_lift: p.shoulder_lift_rad,
            lift_gamma: 0.5f64.ln() / p.lift_peak.ln(),
        };
        let n = ((plan.var.duration_s * p.rate_hz).round() as usize).max(8) + 1;
        let span = (n - 1) as f64;
        let dim = 3 * self.marker_points.len();
        let mut values = Vec::with_capacity(n * dim);
        let mut joint_values = Vec::with_capacity(n * self.model.dof());
        let mut times = Vec::with_capacity(n);
        let mut state = self.model.new_state();
        for k in 0..n {
            let t = k as f64 / span;
            let m = plan.at(plan.warp(t));
            let mut q = self.full_configuration(&m);
            self.model.clamp(&mut q);
            self.model.forward(&q, &mut state)?;
            joint_values.extend_from_slice(&q);
            let a = plan.shape_activation(plan.warp(t), p.hand_preshape_end);
            for (slot, &pt) in self.marker_points.iter().enumerate() {
                let x = match self.shape_slots.iter().position(|s| *s == Some(slot)) {
                    Some(m) => {
                        let offset = relaxed[m] + (held[m] - relaxed[m]) * a;
                        Self::at_link(&state, self.hand_link, &offset)?
                    }
                    None => self.model.point_position(&state, pt)?,
                };
                for c in 0..3 {
                    values.push(x[c] + p.marker_noise_m * gauss(&mut noise_rng));
                }
            }
            times.push(k as f64 / p.rate_hz);
        }
        let mut q = self.full_configuration(&plan.target);
        self.model.clamp(&mut q);
        self.model.forward(&q, &mut state)?;
        let stop = Self::at_link(&state, effector.0, &effector.1)?;
        let duration = span / p.rate_hz;
        // Hold interval in clock time: invert the monotone warp by bisection.
        let clock = |tau: f64| {
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..50 {
                let mid = 0.5 * (lo + hi);
                if plan.warp(mid) < tau {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi) * duration
        };
        let hold_s = [clock(plan.var.bounds[1]), clock(plan.var.bounds[2])];
        let stop_arr = [stop.x, stop.y, stop.z];
        Ok(Recording {
            action,
            table_uv: uv,
            table_point: [table.x, table.y, table.z],
            nominal_stop: [nominal.x, nominal.y, nominal.z],
            stop_position: stop_arr,
            fingertip_stop: (action == Action::Pointing).then_some(stop_arr),
            marker_names: self.marker_names.clone(),
            joints: Trajectory::new(times.clone(), self.model.dof(), joint_values)?,
            markers: Trajectory::new(times, dim, values)?,
            rate_hz: p.rate_hz,
            hold_s,
        })
    }

    /// Records `repetitions` repetitions of `action` at each table parameter of `uvs`
    /// (in parallel). The result is ordered position-major: recording
    /// `i · repetitions + r` is repetition `r` at `uvs[i]`, and its repetition seed is
    /// `item_seed(item_seed(seed, action), i · repetitions + r)`, so the data do not
    /// depend on the thread count and pointing and grasping draw different numbers.
    pub fn record_many(
        &self,
        action: Action,
        uvs: &[[f64; 2]],
        repetitions: usize,
        seed: u64,
    ) -> Result<Vec<Recording>> {
        if uvs.is_empty() {
            return Err(Error::Empty {
                what: "table positions",
            });
        }
        if repetitions == 0 {
            return Err(Error::Empty {
                what: "repetitions",
            });
        }
        let total = uvs
            .len()
            .checked_mul(repetitions)
            .ok_or(Error::InvalidParameter {
                name: "repetitions",
                value: repetitions as f64,
                reason: "too many recordings",
            })?;
        let action_seed = item_seed(seed, action.stream());
        (0..total)
            .into_par_iter()
            .map(|i| {
                let uv = uvs[i / repetitions];
                self.record(action, uv, item_seed(action_seed, i as u64))
            })
            .collect()
    }
}

/// Linear resampling of a recording's markers to `n_samples` (paper 02: 100; paper 03:
/// 50), keeping its first and last time stamps.
pub fn resample(recording: &Recording, n_samples: usize) -> Result<Trajectory> {
    Ok(recording.markers.resample_linear(n_samples)?)
}

/// A raster of table parameters: `nu` values of u (across the width) × `nv` values of
/// v (in depth), evenly spaced over `[0, 1]` (a single value sits at ½), ordered with
/// u running fastest: `[u_i, v_j]` at index `j · nu + i`.
///
/// The papers' rasters: paper 02 trains on `raster(3, 3)` and its corners
/// `raster(2, 2)` and tests on the 5 × 7 raster `raster(7, 5)` (7 across the 80 cm
/// width × 5 in the 30 cm depth); paper 03's six exemplars (two left, two middle, two
/// right) are `raster(3, 2)`.
pub fn raster(nu: usize, nv: usize) -> Result<Vec<[f64; 2]>> {
    if nu == 0 || nv == 0 {
        return Err(Error::Empty { what: "raster" });
    }
    let at = |i: usize, n: usize| {
        if n == 1 {
            0.5
        } else {
            i as f64 / (n - 1) as f64
        }
    };
    let mut out = Vec::with_capacity(nu * nv);
    for j in 0..nv {
        for i in 0..nu {
            out.push([at(i, nu), at(j, nv)]);
        }
    }
    Ok(out)
}

/// `n` table parameters drawn uniformly from `[0, 1]²` (paper 03's 10 random test
/// positions), from `rng`.
pub fn random_positions<R: Rng + ?Sized>(n: usize, rng: &mut R) -> Vec<[f64; 2]> {
    (0..n)
        .map(|_| [rng.random_range(0.0..=1.0), rng.random_range(0.0..=1.0)])
        .collect()
}

/// Mean Euclidean marker distance between two marker trajectories of equal length and
/// dimension (a multiple of 3): the average over samples and markers of
/// `|a_k,m − b_k,m|` (m). Paper 03's synthesis error measure ("average Euclidean
/// distance between the synthesized movement and the reference movement").
pub fn mean_marker_distance(a: &Trajectory, b: &Trajectory) -> Result<f64> {
    if a.dim() != b.dim() {
        return Err(Error::DimensionMismatch {
            what: "marker trajectories (channels)",
            expected: a.dim(),
            got: b.dim(),
        });
    }
    if a.len() != b.len() {
        return Err(Error::DimensionMismatch {
            what: "marker trajectories (samples)",
            expected: a.len(),
            got: b.len(),
        });
    }
    if !a.dim().is_multiple_of(3) {
        return Err(Error::DimensionMismatch {
            what: "marker trajectory channels (multiple of 3)",
            expected: 3 * (a.dim() / 3 + 1),
            got: a.dim(),
        });
    }
    let mut sum = 0.0;
    let mut count = 0usize;
    for (x, y) in a.samples().zip(b.samples()) {
        for (p, q) in x.chunks_exact(3).zip(y.chunks_exact(3)) {
            let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
            sum += d;
            count += 1;
        }
    }
    Ok(sum / count as f64)
}

/// Sample-wise mean of trajectories of equal length and dimension (times of the first).
pub fn mean_trajectory(trajectories: &[Trajectory]) -> Result<Trajectory> {
    let first = trajectories.first().ok_or(Error::Empty {
        what: "trajectories to average",
    })?;
    let mut values = vec![0.0; first.values().len()];
    for t in trajectories {
        if t.dim() != first.dim() || t.len() != first.len() {
            return Err(Error::DimensionMismatch {
                what: "trajectories to average (values)",
                expected: first.values().len(),
                got: t.values().len(),
            });
        }
        for (v, x) in values.iter_mut().zip(t.values()) {
            *v += x;
        }
    }
    let n = trajectories.len() as f64;
    values.iter_mut().for_each(|v| *v /= n);
    Ok(Trajectory::new(
        first.times().to_vec(),
        first.dim(),
        values,
    )?)
}

/// The "intrinsic errors" of paper 03 (Tables 1–5) of a set of recordings, in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IntrinsicErrors {
    /// Mean over movements of the mean marker distance ([`mean_marker_distance`])
    /// between a repetition (resampled) and the mean movement of its group (Tables 1,
    /// 2: ≈ 1.4–1.5 cm).
    pub path_mean_m: f64,
    /// Sample standard deviation of that distance over movements (Tables 1, 2: 0.3–0.4 cm).
    pub path_std_m: f64,
    /// Mean over movements of the distance between a repetition's stop position (palm
    /// for grasping, fingertip for pointing) and its group's mean stop (Tab. 3 grasp:
    /// 0.6 cm; Tab. 4 fingertip: 2.0 cm).
    pub stop_mean_m: f64,
    /// Sample standard deviation of that distance over movements (Tab. 3: 0.3 cm;
    /// Tab. 4: 0.9 cm).
    pub stop_std_m: f64,
    /// Movements evaluated.
    pub movements: usize,
    /// Groups (distinct action and table parameter).
    pub groups: usize,
}

fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = if x.len() > 1 {
        x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// Intrinsic errors of `recordings` (paper 03): the recordings are grouped by action
/// and table parameter (the repetitions of one position, e.g. the 4 test repetitions
/// of each of the 10 random positions); every recording is resampled to `n_samples`
/// (paper 03: 50), and each is compared with its group's sample-wise mean movement
/// and mean stop position. Every group needs at least 2 recordings.
pub fn intrinsic_errors(recordings: &[Recording], n_samples: usize) -> Result<IntrinsicErrors> {
    if recordings.is_empty() {
        return Err(Error::Empty { what: "recordings" });
    }
    let mut groups: Vec<Vec<&Recording>> = Vec::new();
    for r in recordings {
        match groups
            .iter_mut()
            .find(|g| g[0].action == r.action && g[0].table_uv == r.table_uv)
        {
            Some(g) => g.push(r),
            None => groups.push(vec![r]),
        }
    }
    let mut path = Vec::with_capacity(recordings.len());
    let mut stop = Vec::with_capacity(recordings.len());
    for g in &groups {
        if g.len() < 2 {
            return Err(Error::InvalidParameter {
                name: "repetitions per group",
                value: g.len() as f64,
                reason: "intrinsic errors need at least 2 repetitions per position",
            });
        }
        let resampled = g
            .iter()
            .map(|r| resample(r, n_samples))
            .collect::<Result<Vec<_>>>()?;
        let mean = mean_trajectory(&resampled)?;
        let mut mean_stop = Vector3::zeros();
        for r in g {
            mean_stop += Vector3::from(r.stop_position);
        }
        mean_stop /= g.len() as f64;
        for (r, t) in g.iter().zip(&resampled) {
            path.push(mean_marker_distance(t, &mean)?);
            stop.push((Vector3::from(r.stop_position) - mean_stop).norm());
        }
    }
    let (path_mean_m, path_std_m) = mean_std(&path);
    let (stop_mean_m, stop_std_m) = mean_std(&stop);
    Ok(IntrinsicErrors {
        path_mean_m,
        path_std_m,
        stop_mean_m,
        stop_std_m,
        movements: path.len(),
        groups: groups.len(),
    })
}
