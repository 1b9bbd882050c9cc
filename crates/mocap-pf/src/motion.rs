//! Scripted upper-body motions for the synthetic sequences of paper 04 (§V): standing
//! still for the automatic initialisation (Fig. 4), waving, reaching and pointing at a
//! table, and fast arm motion. (The punch of Fig. 5 and the other recorded sequences
//! come from motion-capture clips, not from here.)
//!
//! A motion is a joint trajectory of the 14-DOF [`UpperBody`] at a frame rate: the base
//! (the pelvis) stands at a [`Placement`] facing the cameras, and each arm follows
//! minimum-jerk segments (Flash & Hogan 1985) between arm poses, plus a periodic part
//! for waving and fast swinging. Every amplitude, pose and timing is drawn per sequence
//! from the seed within documented ranges (person-to-person and repetition-to-repetition
//! variation), and a slow postural sway of the trunk is added throughout.
//!
//! Arm poses are `(flexion, abduction, rotation, elbow flexion)` in radians with the
//! model's signs (docs/models.md): flexion moves the arm forward, abduction away from
//! the body, rotation is internal (+) / external (−).

use crate::error::{Error, Result};
use crate::model::UpperBody;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// The scripted motions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ScriptedMotion {
    /// Standing with relaxed, slightly spread arms and a slow sway (§V, Fig. 4).
    Stand,
    /// The right hand raised and waving in the frontal plane.
    Waving,
    /// Reaching forward and down to a table in front, first right, then left, holding
    /// each pointing pose.
    Reaching,
    /// Both arms swinging fast, alternately forward and back.
    Fast,
    /// Walking 0.8–1.4 m (towards the cameras and sideways) at a peak of 0.8–1.5 m/s while
    /// turning by up to ±35°, arms swinging with the steps, then gesturing with the right
    /// arm: the base moves as in the recorded clips. Used for training the filter's
    /// settings, not in the test sequences.
    Step,
}

impl ScriptedMotion {
    /// All scripted motions.
    pub const ALL: [ScriptedMotion; 5] = [
        ScriptedMotion::Stand,
        ScriptedMotion::Waving,
        ScriptedMotion::Reaching,
        ScriptedMotion::Fast,
        ScriptedMotion::Step,
    ];

    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            ScriptedMotion::Stand => "stand",
            ScriptedMotion::Waving => "waving",
            ScriptedMotion::Reaching => "reaching",
            ScriptedMotion::Fast => "fast",
            ScriptedMotion::Step => "step",
        }
    }
}

/// Where the person stands: world position of the pelvis and the yaw (rad, about z).
/// Yaw π faces a camera on the world's −x side, looking along +x.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// Pelvis position (m).
    pub pelvis: [f64; 3],
    /// Yaw (rad).
    pub yaw_rad: f64,
}

/// One arm's pose: `[flexion, abduction, rotation, elbow flexion]` (rad).
pub type ArmPose = [f64; 4];

/// The joint names of one arm (`'l'` or `'r'`), in [`ArmPose`] order.
pub(crate) fn arm_joints(side: char) -> [String; 4] {
    [
        "shoulder_flex",
        "shoulder_abd",
        "shoulder_rot",
        "elbow_flex",
    ]
    .map(|j| format!("{side}_{j}"))
}

/// Minimum-jerk blend `10 u³ − 15 u⁴ + 6 u⁵` of `u ∈ [0, 1]`.
fn min_jerk(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

fn lerp(a: &ArmPose, b: &ArmPose, s: f64) -> ArmPose {
    [0, 1, 2, 3].map(|k| a[k] + (b[k] - a[k]) * s)
}

/// Piecewise minimum-jerk motion through `(time_s, pose)` keyframes (held before the
/// first and after the last).
fn keyframes(keys: &[(f64, ArmPose)], t: f64) -> ArmPose {
    let Some(first) = keys.first() else {
        return [0.0; 4];
    };
    if t <= first.0 {
        return first.1;
    }
    for w in keys.windows(2) {
        let ((t0, a), (t1, b)) = (w[0], w[1]);
        if t <= t1 {
            let s = if t1 > t0 {
                min_jerk((t - t0) / (t1 - t0))
            } else {
                1.0
            };
            return lerp(&a, &b, s);
        }
    }
    keys.last().map_or([0.0; 4], |k| k.1)
}

fn uniform<R: Rng + ?Sized>(rng: &mut R, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// A relaxed arm: slightly forward, spread and bent.
fn rest_pose<R: Rng + ?Sized>(rng: &mut R) -> ArmPose {
    [
        uniform(rng, 0.05, 0.25),
        uniform(rng, 0.25, 0.45),
        uniform(rng, -0.1, 0.1),
        uniform(rng, 0.25, 0.55),
    ]
}

/// The joint trajectory (frames × dof, frame-major) of `motion` for `frames` frames at
/// `rate_hz`, placed at `placement`.
///
/// # Errors
/// [`Error::Empty`] for zero frames, [`Error::InvalidParameter`] for a bad rate, and
/// model errors if `body` lacks the arm joints.
pub fn scripted_motion<R: Rng + ?Sized>(
    body: &UpperBody,
    motion: ScriptedMotion,
    placement: &Placement,
    frames: usize,
    rate_hz: f64,
    rng: &mut R,
) -> Result<Vec<Vec<f64>>> {
    if frames == 0 {
        return Err(Error::Empty { what: "frames" });
    }
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(Error::InvalidParameter {
            name: "rate_hz",
            value: rate_hz,
            reason: "must be finite and positive",
        });
    }
    let model = body.model();
    let index = |side| -> Result<[usize; 4]> {
        let names = arm_joints(side);
        let mut out = [0; 4];
        for (o, n) in out.iter_mut().zip(&names) {
            *o = model.dof_index(n)?;
        }
        Ok(out)
    };
    let (left, right) = (index('l')?, index('r')?);
    let duration = frames as f64 / rate_hz;
    // Postural sway: ±0.5–1.5 cm sideways at 0.2–0.4 Hz, ±1–2° of yaw.
    let sway_amp = uniform(rng, 0.005, 0.015);
    let sway_f = uniform(rng, 0.2, 0.4);
    let sway_phase = uniform(rng, 0.0, TAU);
    let yaw_amp = uniform(rng, 1.0, 2.0).to_radians();
    let (rest_l, rest_r) = (rest_pose(rng), rest_pose(rng));
    type ArmFn = Box<dyn Fn(f64) -> (ArmPose, ArmPose)>;
    let arms: ArmFn = match motion {
        ScriptedMotion::Stand => Box::new(move |_| (rest_l, rest_r)),
        ScriptedMotion::Waving => {
            // Upper arm out to the side and a little forward, forearm up (external
            // rotation), the elbow swinging the hand side to side.
            let up = [
                uniform(rng, 0.2, 0.4),
                uniform(rng, 1.3, 1.5),
                uniform(rng, -1.5, -1.3),
                uniform(rng, 1.4, 1.6),
            ];
            let raise = uniform(rng, 1.0, 1.4);
            let amp = uniform(rng, 0.25, 0.35);
            let f = uniform(rng, 1.2, 1.6);
            Box::new(move |t| {
                let mut r = keyframes(&[(0.0, rest_r), (raise, up)], t);
                if t > raise {
                    // Ramp the swing in over a quarter period.
                    let ramp = min_jerk((t - raise) * 4.0 * f);
                    r[3] += ramp * amp * (TAU * f * (t - raise)).sin();
                }
                (rest_l, r)
            })
        }
        ScriptedMotion::Reaching => {
            // Forward and down to a table about 40 cm in front, nearly straight arm.
            let reach = |rng: &mut R| -> ArmPose {
                [
                    uniform(rng, 1.0, 1.3),
                    uniform(rng, 0.05, 0.3),
                    uniform(rng, -0.2, 0.2),
                    uniform(rng, 0.1, 0.35),
                ]
            };
            let (target_r, target_l) = (reach(rng), reach(rng));
            let (go, hold) = (uniform(rng, 0.8, 1.1), uniform(rng, 0.5, 0.8));
            let start = uniform(rng, 0.3, 0.5);
            let r_keys = vec![
                (start, rest_r),
                (start + go, target_r),
                (start + go + hold, target_r),
                (start + 2.0 * go + hold, rest_r),
            ];
            let l0 = start + 2.0 * go + hold + uniform(rng, 0.2, 0.4);
            let l_keys = vec![
                (l0, rest_l),
                (l0 + go, target_l),
                (l0 + go + hold, target_l),
                (l0 + 2.0 * go + hold, rest_l),
            ];
            Box::new(move |t| (keyframes(&l_keys, t), keyframes(&r_keys, t)))
        }
        ScriptedMotion::Step => {
            // Arms swinging opposite to each other at the step frequency while walking,
            // then the right arm points forward and comes back.
            let f = uniform(rng, 0.8, 1.0);
            let amp = uniform(rng, 0.15, 0.3);
            let point = [
                uniform(rng, 1.0, 1.4),
                uniform(rng, 0.1, 0.4),
                uniform(rng, -0.2, 0.2),
                uniform(rng, 0.1, 0.4),
            ];
            let t_point = uniform(rng, 2.4, 2.8);
            Box::new(move |t| {
                let swing = amp * (TAU * f * t).sin() * (1.0 - min_jerk((t - 2.0) / 0.4));
                let mut l = rest_l;
                let mut r = rest_r;
                l[0] += swing;
                r[0] -= swing;
                let r = keyframes(
                    &[
                        (t_point, r),
                        (t_point + 0.7, point),
                        (t_point + 1.2, point),
                        (t_point + 1.9, rest_r),
                    ],
                    t,
                );
                (l, r)
            })
        }
        ScriptedMotion::Fast => {
            // Alternating swings of ±0.6–0.8 rad about a slightly forward arm at
            // 1.3–1.7 Hz, elbows bending with the swing: peak hand speeds of 3–4 m/s.
            let amp = uniform(rng, 0.6, 0.8);
            let f = uniform(rng, 1.3, 1.7);
            let start = uniform(rng, 0.2, 0.4);
            Box::new(move |t| {
                let ramp = min_jerk((t - start) * f);
                let phase = TAU * f * (t - start).max(0.0);
                let swing = |mut p: ArmPose, sign: f64| {
                    p[0] += ramp * (0.3 + amp * sign * phase.sin());
                    p[3] += ramp * 0.4 * (1.0 + sign * phase.sin());
                    p
                };
                (swing(rest_l, 1.0), swing(rest_r, -1.0))
            })
        }
    };
    // The base path of `Step` (zero for the other motions): a minimum-jerk walk of
    // `walk_m` in the person's frame (forward = towards the cameras, left) and a turn.
    let walk = if motion == ScriptedMotion::Step {
        let dist = uniform(rng, 0.8, 1.4);
        let dir = uniform(rng, -1.2, 1.2); // 0: straight towards the cameras
        let start = uniform(rng, 0.3, 0.6);
        let duration = dist / uniform(rng, 0.8, 1.5) * 1.875; // the min-jerk peak speed
        let turn = uniform(rng, -0.6, 0.6);
        Some((dist * dir.cos(), dist * dir.sin(), start, duration, turn))
    } else {
        None
    };
    let mut out = Vec::with_capacity(frames);
    for k in 0..frames {
        let t = k as f64 / rate_hz;
        let mut q = model.neutral_configuration();
        let sway = sway_amp * (TAU * sway_f * t + sway_phase).sin();
        let (s, c) = placement.yaw_rad.sin_cos();
        let (fwd, side, turn) = walk.map_or((0.0, 0.0, 0.0), |(f, l, start, dur, turn)| {
            let u = min_jerk((t - start) / dur);
            (f * u, l * u, turn * u)
        });
        // Forward is the person's +x, sideways their +y (world: rotated by the yaw).
        let (dx, dy) = (c * fwd - s * side, s * fwd + c * side);
        q[0] = placement.pelvis[0] + dx - s * sway;
        q[1] = placement.pelvis[1] + dy + c * sway;
        q[2] = placement.pelvis[2];
        q[3] =
            placement.yaw_rad + turn + yaw_amp * (TAU * sway_f * t + sway_phase + 0.5 * PI).sin();
        let (l, r) = arms(t.min(duration));
        for (idx, pose) in [(left, l), (right, r)] {
            for (&i, &v) in idx.iter().zip(&pose) {
                q[i] = v;
            }
        }
        model.clamp(&mut q);
        out.push(q);
    }
    Ok(out)
}

/// The recorded clips of `datasets/motions/` that drive sequences (DeepMimic format,
/// pybullet 3.2.7, zlib licence; see that directory's README).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum RecordedMotion {
    /// `humanoid3d_punch.txt`: a punch (the paper's Fig. 5).
    Punch,
    /// `humanoid3d_dance_a.txt`: dancing with both arms.
    Dance,
}

impl RecordedMotion {
    /// Both clips.
    pub const ALL: [RecordedMotion; 2] = [RecordedMotion::Punch, RecordedMotion::Dance];

    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            RecordedMotion::Punch => "punch",
            RecordedMotion::Dance => "dance",
        }
    }

    /// The clip's text (embedded).
    pub fn text(self) -> &'static str {
        match self {
            RecordedMotion::Punch => include_str!("../../../datasets/motions/humanoid3d_punch.txt"),
            RecordedMotion::Dance => {
                include_str!("../../../datasets/motions/humanoid3d_dance_a.txt")
            }
        }
    }
}

/// The joint trajectory of a recorded clip on `body`: the clip resampled to `rate_hz`,
/// retargeted by inverse kinematics on its landmarks (`robot_model::retarget`, default
/// settings: the base solved with the limbs), then moved so that the clip's frame-0
/// floor point is at `placement.pelvis` (x, y) and its initial heading is turned by
/// `placement.yaw_rad` (the clip faces +x; yaw π faces the cameras). Returns the
/// configurations and the retargeting's RMS landmark residual (m).
///
/// # Errors
/// Clip and retargeting errors ([`Error::Core`], [`Error::Robot`]).
pub fn recorded_motion(
    body: &UpperBody,
    motion: RecordedMotion,
    placement: &Placement,
    rate_hz: f64,
) -> Result<(Vec<Vec<f64>>, f64)> {
    recorded_motion_at_speed(body, motion, placement, rate_hz, 1.0)
}

/// As [`recorded_motion`], played at `speed` times the recorded speed (0.5: twice as
/// many frames, every motion half as fast), e.g. a demonstration of the recorded
/// movement at a slower pace.
///
/// # Errors
/// As [`recorded_motion`]; [`Error::InvalidParameter`] unless `speed` is finite and
/// positive.
pub fn recorded_motion_at_speed(
    body: &UpperBody,
    motion: RecordedMotion,
    placement: &Placement,
    rate_hz: f64,
    speed: f64,
) -> Result<(Vec<Vec<f64>>, f64)> {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    if !(speed.is_finite() && speed > 0.0) {
        return Err(Error::InvalidParameter {
            name: "speed",
            value: speed,
            reason: "must be finite and positive",
        });
    }
    let clip = oac_core::MotionClip::from_json_str(motion.text())?.resample(rate_hz / speed)?;
    let retargeter =
        robot_model::Retargeter::new(body.model(), robot_model::RetargetParams::default())?;
    let result = retargeter.retarget(&clip)?;
    let place = Isometry3::from_parts(
        Translation3::new(placement.pelvis[0], placement.pelvis[1], 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), placement.yaw_rad),
    );
    let out = result.placed(body.model(), &place)?;
    Ok((out, result.rms()))
}
