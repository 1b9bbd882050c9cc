//! The protocol of `cargo xtask eval grest2007` (paper 05): so far the §5 arm
//! experiment.
//!
//! **§5, the arm sequence.** The 24-DOF full body stands 2 m in front of a depth
//! camera at 1.3 m height; its right arm moves through [`ARM_FRAMES`] frames at 25 Hz
//! (7 s): shoulder flexion 6°→69°→6°, abduction 11°→52°→11° with a faster wobble,
//! shoulder twist ±29° (one and a half cycles) and elbow flexion 17°→92°→17° (see
//! [`arm_truth`]). The sensor ([`crate::sim`]) gives ≈ 10 000 points per frame with
//! σ_depth = 15 cm and σ_lateral = 1 cm (and a noise-free run). As the paper says, the
//! motion involves four DOF: the trackers estimate the four arm angles, with the rest
//! of the body at its true pose ([`crate::GaussNewton::set_fixed`]).
//!
//! Compared, from the true first pose:
//! - gradient tracking ([`crate::GradientTracker`], 3 ICP rounds per frame from the
//!   last estimate);
//! - the GEPF ([`crate::Gepf`], 20 particles); its error is reported for the
//!   best-weighted hypothesis (what a user gets) and as the minimum over its
//!   hypotheses (what the paper plots in Fig. 5).
//!
//! The error of a frame is the mean absolute error of the four arm angles; a frame is
//! lost when it exceeds [`LOST_THRESHOLD_DEG`].

use crate::body::{ArticulatedBody, BASE_PARAMS};
use crate::error::{Error, Result};
use crate::filter::{Gepf, GepfParams};
use crate::icp::{GradientTracker, IcpParams};
use crate::likelihood::{DepthLikelihood, DepthLikelihoodParams};
use crate::projective::{ProjectiveAssociation, ProjectiveParams};
use crate::sim::{DepthFrame, DepthParams, DepthSensor};
use nalgebra::Point3;
use oac_core::rng::{item_rng, item_seed};
use serde::Serialize;
use std::time::Instant;

/// Frames of the §5 arm sequence.
pub const ARM_FRAMES: usize = 176;
/// The four DOF of the arm sequence.
pub const ARM_JOINTS: [&str; 4] = [
    "r_shoulder_flex",
    "r_shoulder_abd",
    "r_shoulder_rot",
    "r_elbow_flex",
];
/// A frame is lost when its mean arm-angle error exceeds this (deg).
pub const LOST_THRESHOLD_DEG: f64 = 15.0;
/// Base seed of the evaluation.
pub const SEED: u64 = 0x6E9F_2007;

/// Settings of the arm experiment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmConfig {
    /// Frames (quick: 60).
    pub frames: usize,
    /// GEPF particles (the paper: 20).
    pub particles: usize,
    /// The sensor (σ_depth is set per run).
    pub depth: DepthParams,
    /// The GEPF settings (particles set from `particles`).
    pub gepf: GepfParams,
    /// Gradient tracking's settings.
    pub icp: IcpParams,
    /// Weigh residuals by the sensor's noise (`R diag(1, 1, σ_lat²/σ_depth²) Rᵀ`,
    /// [`crate::GaussNewton::set_metric`]) in both trackers; `false` is eq. 3's
    /// Euclidean cost.
    pub noise_weighted: bool,
    /// Weigh the GEPF's particles by the depth-map likelihood ([`crate::likelihood`],
    /// beyond the paper; its σ is set to the run's σ_depth, at least σ_lateral) instead
    /// of the residual.
    pub depth_likelihood: Option<DepthLikelihoodParams>,
    /// Match points by projective association ([`crate::projective`], beyond the
    /// paper) in both trackers instead of closest points.
    pub projective: Option<ProjectiveParams>,
    /// Play the motion backwards: a training variant on which settings are chosen
    /// (with another seed), not the protocol's sequence.
    pub reversed: bool,
}

impl ArmConfig {
    /// The protocol (`quick`: 60 frames, 5 000 points, 10 particles).
    pub fn new(quick: bool) -> Self {
        let particles = if quick { 10 } else { 20 };
        Self {
            frames: if quick { 60 } else { ARM_FRAMES },
            particles,
            depth: DepthParams {
                target_points: if quick { 5_000 } else { 10_000 },
                ..DepthParams::default()
            },
            gepf: GepfParams {
                particles,
                ..GepfParams::default()
            },
            icp: IcpParams::default(),
            noise_weighted: false,
            depth_likelihood: None,
            projective: None,
            reversed: false,
        }
    }
}

/// The body's configuration at every frame of the arm sequence (module docs).
///
/// # Errors
/// [`Error::Robot`] if the body lacks a joint of [`ARM_JOINTS`].
pub fn arm_truth(body: &ArticulatedBody, frames: usize) -> Result<Vec<Vec<f64>>> {
    let m = body.model();
    let arm = arm_dofs(body)?;
    let mut q0 = m.neutral_configuration();
    let [tx, _, tz, rz, _, _] = body.base_dofs();
    q0[tx] = 2.0;
    q0[tz] = 0.95;
    q0[rz] = std::f64::consts::PI;
    let span = (ARM_FRAMES - 1) as f64;
    Ok((0..frames)
        .map(|f| {
            let t = f as f64 / span;
            let swing = 0.5 - 0.5 * (std::f64::consts::TAU * t).cos();
            let mut q = q0.clone();
            q[arm[0]] = 0.1 + 1.1 * swing;
            q[arm[1]] = (0.2 + 0.7 * swing) * (1.0 + 0.3 * (5.0 * t).sin());
            q[arm[2]] = 0.5 * (3.0 * std::f64::consts::PI * t).sin();
            q[arm[3]] = 0.3 + 1.3 * swing;
            m.clamp(&mut q);
            q
        })
        .collect())
}

/// Configuration indices of [`ARM_JOINTS`].
///
/// # Errors
/// [`Error::Robot`] for a missing joint.
pub fn arm_dofs(body: &ArticulatedBody) -> Result<[usize; 4]> {
    let mut out = [0; 4];
    for (o, name) in out.iter_mut().zip(ARM_JOINTS) {
        *o = body.model().dof_index(name)?;
    }
    Ok(out)
}

/// Mean absolute error (deg) of the arm angles of `q` against `truth`.
pub fn arm_error_deg(arm: &[usize; 4], q: &[f64], truth: &[f64]) -> f64 {
    arm.iter()
        .map(|&k| (q[k] - truth[k]).abs().to_degrees())
        .sum::<f64>()
        / arm.len() as f64
}

/// Frames whose error exceeds [`LOST_THRESHOLD_DEG`].
pub fn frames_lost(errors_deg: &[f64]) -> usize {
    errors_deg
        .iter()
        .filter(|&&e| e > LOST_THRESHOLD_DEG)
        .count()
}

/// One run of the arm sequence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmRun {
    /// σ_depth of the run (m).
    pub depth_sigma_m: f64,
    /// Per frame: gradient tracking's error (deg).
    pub gn_err_deg: Vec<f64>,
    /// Per frame: the GEPF's best-weighted hypothesis' error (deg).
    pub gepf_best_err_deg: Vec<f64>,
    /// Per frame: the smallest error over the GEPF's hypotheses (deg).
    pub gepf_min_err_deg: Vec<f64>,
    /// Per frame: gradient tracking's absolute error of each of [`ARM_JOINTS`] (deg).
    pub gn_joint_err_deg: Vec<[f64; 4]>,
    /// Per frame: the best-weighted GEPF hypothesis' error of each of [`ARM_JOINTS`]
    /// (deg).
    pub gepf_joint_err_deg: Vec<[f64; 4]>,
    /// Per frame: hypotheses after merging.
    pub gepf_hypotheses: Vec<usize>,
    /// Mean points per frame.
    pub points_mean: f64,
    /// Mean points per frame on the right arm.
    pub arm_points_mean: f64,
    /// Wall time per frame of gradient tracking (s).
    pub gn_s_per_frame: f64,
    /// Wall time per frame of the GEPF, all particles, all threads (s).
    pub gepf_s_per_frame: f64,
}

impl ArmRun {
    /// Mean of a per-frame series (0 for none).
    pub fn mean(v: &[f64]) -> f64 {
        v.iter().sum::<f64>() / v.len().max(1) as f64
    }
}

/// Runs the arm sequence with depth noise `depth_sigma_m` (module docs).
///
/// # Errors
/// Component errors; [`Error::Empty`] for zero frames.
pub fn run_arm(
    body: &ArticulatedBody,
    config: &ArmConfig,
    depth_sigma_m: f64,
    seed: u64,
) -> Result<ArmRun> {
    if config.frames == 0 {
        return Err(Error::Empty { what: "arm frames" });
    }
    let mut truth = arm_truth(body, config.frames)?;
    if config.reversed {
        truth.reverse();
    }
    let arm = arm_dofs(body)?;
    let m = body.model();
    // The four arm angles are estimated; every other update parameter is fixed.
    let arm_params: Vec<usize> = arm
        .iter()
        .filter_map(|k| body.joint_dofs().iter().position(|d| d == k))
        .map(|i| BASE_PARAMS + i)
        .collect();
    let fixed: Vec<usize> = (0..body.dof())
        .filter(|k| !arm_params.contains(k))
        .collect();
    let arm_links = subtree_links(m, ARM_JOINTS[0])?;
    let camera = DepthSensor::look_at(Point3::new(0.0, 0.0, 1.3), Point3::new(2.0, 0.0, 0.9))?;
    let mut sensor = DepthSensor::new(
        m.clone(),
        DepthParams {
            depth_sigma_m,
            ..config.depth
        },
        camera,
    )?;
    let mut gn = GradientTracker::new(body, config.icp)?;
    gn.set_fixed(&fixed)?;
    let mut pf = Gepf::new(body.clone(), config.gepf, &truth[0], item_seed(seed, 1))?;
    pf.set_fixed(&fixed)?;
    if config.noise_weighted && depth_sigma_m > 0.0 {
        let r = sensor
            .camera()
            .world_from_camera()
            .rotation
            .to_rotation_matrix()
            .into_inner();
        let ratio = (config.depth.lateral_sigma_m / depth_sigma_m).powi(2);
        let metric = r
            * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, ratio))
            * r.transpose();
        gn.set_metric(Some(metric))?;
        pf.set_metric(Some(metric))?;
    }
    if let Some(p) = config.projective {
        gn.set_projective(Some(ProjectiveAssociation::new(m, sensor.camera(), p)?))?;
        pf.set_projective(Some(ProjectiveAssociation::new(m, sensor.camera(), p)?))?;
    }
    if let Some(p) = config.depth_likelihood {
        let params = DepthLikelihoodParams {
            depth_sigma_m: depth_sigma_m.max(config.depth.lateral_sigma_m),
            ..p
        };
        pf.set_likelihood(Some(DepthLikelihood::new(m, sensor.camera(), params)?))?;
    }
    let mut gn_q = truth[0].clone();
    let mut state = m.new_state();
    let mut frame = DepthFrame::default();
    let mut run = ArmRun {
        depth_sigma_m,
        gn_err_deg: Vec::with_capacity(config.frames),
        gepf_best_err_deg: Vec::with_capacity(config.frames),
        gepf_min_err_deg: Vec::with_capacity(config.frames),
        gn_joint_err_deg: Vec::with_capacity(config.frames),
        gepf_joint_err_deg: Vec::with_capacity(config.frames),
        gepf_hypotheses: Vec::with_capacity(config.frames),
        points_mean: 0.0,
        arm_points_mean: 0.0,
        gn_s_per_frame: 0.0,
        gepf_s_per_frame: 0.0,
    };
    let (mut points, mut arm_points, mut gn_s, mut pf_s) = (0.0, 0.0, 0.0, 0.0);
    for (f, q) in truth.iter().enumerate() {
        m.forward(q, &mut state)?;
        sensor.capture(&state, &mut item_rng(seed, 1000 + f as u64), &mut frame)?;
        points += frame.points.len() as f64;
        arm_points += frame.links.iter().filter(|&&l| arm_links[l]).count() as f64;
        let t = Instant::now();
        gn.track(body, &frame.points, &mut gn_q)?;
        gn_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let est = pf.step(&frame.points)?;
        pf_s += t.elapsed().as_secs_f64();
        run.gn_err_deg.push(arm_error_deg(&arm, &gn_q, q));
        run.gepf_best_err_deg
            .push(arm_error_deg(&arm, &est.best, q));
        run.gepf_min_err_deg.push(
            pf.hypotheses()
                .iter()
                .map(|h| arm_error_deg(&arm, &h.q, q))
                .fold(f64::INFINITY, f64::min),
        );
        run.gepf_hypotheses.push(est.hypotheses);
        let per_joint = |e: &[f64]| arm.map(|k| (e[k] - q[k]).abs().to_degrees());
        run.gn_joint_err_deg.push(per_joint(&gn_q));
        run.gepf_joint_err_deg.push(per_joint(&est.best));
    }
    let n = config.frames as f64;
    run.points_mean = points / n;
    run.arm_points_mean = arm_points / n;
    run.gn_s_per_frame = gn_s / n;
    run.gepf_s_per_frame = pf_s / n;
    Ok(run)
}

/// Time (s) of one particle's gradient tracking (3 ICP rounds) on one frame of the arm
/// scene with ≈ `target_points` points (the rest of [`DepthParams::default`]), with the
/// update parameters `fixed` held: the fastest of `repeats` runs. The paper: "2
/// seconds per particle and approximately 10000 data points" with 24 DOF, "200 ms per
/// particle" for 1 000 points and 14 DOF.
///
/// # Errors
/// Component errors.
pub fn time_per_particle(
    body: &ArticulatedBody,
    target_points: usize,
    fixed: &[usize],
    repeats: usize,
    seed: u64,
) -> Result<f64> {
    let truth = arm_truth(body, 1)?;
    let m = body.model();
    let camera = DepthSensor::look_at(Point3::new(0.0, 0.0, 1.3), Point3::new(2.0, 0.0, 0.9))?;
    let params = DepthParams {
        target_points,
        ..DepthParams::default()
    };
    let mut sensor = DepthSensor::new(m.clone(), params, camera)?;
    let mut state = m.new_state();
    m.forward(&truth[0], &mut state)?;
    let mut frame = DepthFrame::default();
    sensor.capture(&state, &mut item_rng(seed, 7), &mut frame)?;
    let mut tracker = GradientTracker::new(body, IcpParams::default())?;
    tracker.set_fixed(fixed)?;
    let mut best = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let mut q = truth[0].clone();
        let t = Instant::now();
        tracker.track(body, &frame.points, &mut q)?;
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok(best)
}

/// The update parameters of the leg joints (hips, knees, ankles) of `body`: held, the
/// full body has the paper's 14 DOF (6 global, 3 per shoulder, 1 per elbow).
///
/// # Errors
/// [`Error::Robot`] for a missing leg joint.
pub fn leg_params(body: &ArticulatedBody) -> Result<Vec<usize>> {
    let legs = limb_dofs(body)?;
    Ok(legs[2..]
        .iter()
        .flatten()
        .filter_map(|k| body.joint_dofs().iter().position(|d| d == k))
        .map(|i| BASE_PARAMS + i)
        .collect())
}

// ---------------------------------------------------------------------------------
// §6: the full-body sequence, and a recorded clip.
// ---------------------------------------------------------------------------------

/// Frames of the §6 full-body sequence (7.2 s at 25 Hz).
pub const BODY_FRAMES: usize = 180;
/// Frames of the recorded walk sequence (5.2 s, four gait cycles).
pub const WALK_FRAMES: usize = 130;
/// Frame rate of the sequences (Hz; the paper's cameras: 25 fps).
pub const FRAME_RATE_HZ: f64 = 25.0;
/// The limbs of the full body and their joints (all 18 joint DOF of the 24).
pub const LIMBS: [(&str, &[&str]); 4] = [
    ("right arm", &ARM_JOINTS),
    (
        "left arm",
        &[
            "l_shoulder_flex",
            "l_shoulder_abd",
            "l_shoulder_rot",
            "l_elbow_flex",
        ],
    ),
    (
        "right leg",
        &[
            "r_hip_flex",
            "r_hip_abd",
            "r_hip_rot",
            "r_knee_flex",
            "r_ankle_flex",
        ],
    ),
    (
        "left leg",
        &[
            "l_hip_flex",
            "l_hip_abd",
            "l_hip_rot",
            "l_knee_flex",
            "l_ankle_flex",
        ],
    ),
];
/// A full-body frame is lost when the base is farther than this from the truth (m)
/// (or a limb's mean angle error exceeds [`LOST_THRESHOLD_DEG`]).
pub const LOST_BASE_M: f64 = 0.10;
/// A limb counts as occluded in a frame when fewer than this fraction of its points
/// in its best-seen frame of the sequence are visible.
pub const OCCLUDED_FRACTION: f64 = 0.25;

/// Settings of a full-body run (§6 and the recorded clip).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodyConfig {
    /// GEPF particles (the paper: 100).
    pub particles: usize,
    /// The sensor.
    pub depth: DepthParams,
    /// The GEPF settings (particles set from `particles`).
    pub gepf: GepfParams,
    /// Gradient tracking's settings.
    pub icp: IcpParams,
    /// Camera centre (world, m).
    pub eye: Point3<f64>,
    /// Point the camera looks at (world, m).
    pub target: Point3<f64>,
}

impl BodyConfig {
    /// The §6 protocol: 100 particles, ≈ 10 000 points from a 512 × 512 stereo depth
    /// map of a person 2.8 m away, σ_depth = 2 cm and σ_lateral = 0.5 cm (a 25 cm stereo
    /// baseline at f = 600 px and 2.8 m with ½ px disparity error: δz = z² δd / (f b) ≈
    /// 2.6 cm). `quick`: 10 particles and 3 000 points.
    pub fn new(quick: bool) -> Self {
        let particles = if quick { 10 } else { 100 };
        Self {
            particles,
            depth: DepthParams {
                target_points: if quick { 3_000 } else { 10_000 },
                depth_sigma_m: 0.02,
                lateral_sigma_m: 0.005,
                ..DepthParams::default()
            },
            gepf: GepfParams {
                particles,
                ..GepfParams::default()
            },
            icp: IcpParams::default(),
            eye: Point3::new(0.0, 0.0, 1.3),
            target: Point3::new(2.8, 0.0, 0.9),
        }
    }
}

/// `sin²(π (f − a) / (b − a))` on `[a, b]`, 0 outside: a smooth excursion from 0 to 1
/// and back between frames `a` and `b`.
fn bump(f: f64, a: f64, b: f64) -> f64 {
    if f <= a || f >= b {
        0.0
    } else {
        (std::f64::consts::PI * (f - a) / (b - a)).sin().powi(2)
    }
}

/// Smooth step from 0 (frame ≤ `a`) to 1 (frame ≥ `b`).
fn ramp(f: f64, a: f64, b: f64) -> f64 {
    let u = ((f - a) / (b - a)).clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

/// The body's configuration at every frame of the §6 sequence (documented in
/// `docs/grest2007-depth-sequences.md`): the person stands 2.8 m in front of the
/// camera, facing it, swaying and leaning a little; reaches forward with the right
/// arm (frames 10–70), marches a step with each leg (left 30–55, right 75–100), then
/// turns 90° to the left (frames 60–110) so that the right side faces the camera and
/// the left arm and leg are hidden behind the body; while they are hidden the left arm
/// reaches forward and up (95–160) and the left leg steps (115–145); from frame 145 the
/// person turns back 60° (to 145–175) and the left limbs reappear; the right arm keeps
/// moving throughout. Peak speeds: the knees 3.5 rad/s (a marching step in 1 s), the
/// arms ≤ 2 rad/s, the turn 1.5 rad/s.
///
/// # Errors
/// [`Error::Robot`] if the body lacks a joint of [`LIMBS`].
pub fn body_truth(body: &ArticulatedBody, frames: usize) -> Result<Vec<Vec<f64>>> {
    use std::f64::consts::{FRAC_PI_2, PI, TAU};
    let m = body.model();
    let dof = |n: &str| m.dof_index(n);
    let [tx, ty, tz, rz, ry, rx] = body.base_dofs();
    let (rsf, rsa, rsr, ref_) = (
        dof("r_shoulder_flex")?,
        dof("r_shoulder_abd")?,
        dof("r_shoulder_rot")?,
        dof("r_elbow_flex")?,
    );
    let (lsf, lsa, lsr, lef) = (
        dof("l_shoulder_flex")?,
        dof("l_shoulder_abd")?,
        dof("l_shoulder_rot")?,
        dof("l_elbow_flex")?,
    );
    let leg = |s: &str| -> Result<[usize; 5]> {
        Ok([
            dof(&format!("{s}_hip_flex"))?,
            dof(&format!("{s}_hip_abd"))?,
            dof(&format!("{s}_hip_rot"))?,
            dof(&format!("{s}_knee_flex"))?,
            dof(&format!("{s}_ankle_flex"))?,
        ])
    };
    let (rl, ll) = (leg("r")?, leg("l")?);
    let mut q0 = m.neutral_configuration();
    q0[tx] = 2.8;
    q0[tz] = 0.95;
    Ok((0..frames)
        .map(|k| {
            let f = k as f64;
            let t = f / FRAME_RATE_HZ;
            let mut q = q0.clone();
            q[rz] = PI + FRAC_PI_2 * ramp(f, 55.0, 100.0) - PI / 3.0 * ramp(f, 150.0, 178.0);
            q[ty] = 0.05 * (TAU * t / 3.6).sin();
            q[tz] = 0.95 - 0.01 * (1.0 - (TAU * t / 1.2).cos());
            q[ry] = 0.05 * (TAU * t / 2.4).sin();
            q[rx] = 0.04 * (TAU * t / 3.6).sin();
            // Right arm: a reach, then a slower wave.
            let reach = bump(f, 10.0, 70.0);
            let wave = bump(f, 110.0, 170.0);
            q[rsf] = 0.2 + 1.2 * reach + 0.7 * wave;
            q[rsa] = 0.25 + 0.45 * (PI * t / 2.5).sin().powi(2);
            q[rsr] = 0.4 * (TAU * t / 3.0).sin();
            q[ref_] = 0.3 + 1.1 * reach + 0.6 * (1.0 - (TAU * t / 2.0).cos()) * 0.5;
            // Left arm: a small swing in view, then hidden behind the trunk it is
            // raised sideways (away from the camera), twisted and bent.
            let hidden = bump(f, 100.0, 175.0);
            q[lsf] = 0.1 + 0.4 * bump(f, 0.0, 60.0);
            q[lsa] = 0.2 + 0.2 * (PI * t / 2.0).sin().powi(2) + 0.8 * hidden;
            q[lsr] = -0.3 * (TAU * t / 3.2).sin() - 0.6 * hidden;
            q[lef] = 0.25 + 0.5 * bump(f, 5.0, 50.0) + 1.0 * hidden;
            // Legs: a marching step each in view; the hidden left leg is spread and
            // twisted.
            let spread = bump(f, 100.0, 170.0);
            let steps = [
                (rl, bump(f, 75.0, 100.0), 0.0),
                (ll, bump(f, 25.0, 50.0), spread),
            ];
            for (j, s, spread) in steps {
                q[j[0]] = 0.05 + 0.65 * s;
                q[j[1]] = 0.06 + 0.05 * (TAU * t / 3.6).sin() + 0.35 * spread;
                q[j[2]] = 0.15 * (TAU * t / 2.8).sin() - 0.4 * spread;
                q[j[3]] = 0.1 + 1.1 * s + 0.3 * spread;
                q[j[4]] = 0.05 - 0.25 * s;
            }
            m.clamp(&mut q);
            q
        })
        .collect())
}

/// The recorded walk (`datasets/motions/humanoid3d_walk.txt`, DeepMimic; see that
/// folder's README) as a `frames`-frame sequence at [`FRAME_RATE_HZ`] on `body`: the
/// one-cycle clip (1.27 s) looped, its root's horizontal progress removed (walking on a
/// treadmill, so the person stays in view), resampled to 25 Hz and retargeted onto the
/// body (`robot_model::Retargeter`, default settings), then placed 2.8 m in front of
/// the camera walking obliquely towards it (heading 135° from the viewing axis: the
/// legs and arms pass in front of each other every step). Returns the
/// configurations and the retargeting's RMS landmark residual (m).
///
/// # Errors
/// [`Error::Empty`] for zero frames; clip and retargeting errors.
pub fn walk_truth(body: &ArticulatedBody, frames: usize) -> Result<(Vec<Vec<f64>>, f64)> {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    use oac_core::motion_clip::{ClipFrame, ClipOptions, LoopMode, MotionClip};
    if frames == 0 {
        return Err(Error::Empty {
            what: "walk frames",
        });
    }
    let clip = MotionClip::from_json_str(include_str!(
        "../../../datasets/motions/humanoid3d_walk.txt"
    ))?;
    let options = ClipOptions::default();
    let cycle = clip.len() - 1; // the last frame is the next cycle's first
    let values: Vec<_> = clip.frames().iter().map(ClipFrame::to_values).collect();
    // Clip axes: y up; the root position is values[1..4].
    let progress = [
        values[cycle][1] - values[0][1],
        values[cycle][3] - values[0][3],
    ];
    let dt = clip.duration() / cycle as f64;
    let cycles = (frames as f64 / FRAME_RATE_HZ / clip.duration()).ceil() as usize + 1;
    let mut looped = Vec::with_capacity(cycles * cycle + 1);
    for i in 0..=cycles * cycle {
        let mut v = values[i % cycle];
        let u = (i % cycle) as f64 / cycle as f64;
        v[0] = dt;
        v[1] -= progress[0] * u;
        v[3] -= progress[1] * u;
        looped.push(ClipFrame::from_values(i, &v, &options)?);
    }
    let clip = MotionClip::from_frames(LoopMode::None, looped)?.resample(FRAME_RATE_HZ)?;
    let retargeter =
        robot_model::Retargeter::new(body.model(), robot_model::RetargetParams::default())?;
    let result = retargeter.retarget(&clip)?;
    let place = Isometry3::from_parts(
        Translation3::new(2.8, 0.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.75 * std::f64::consts::PI),
    );
    let mut q = result.placed(body.model(), &place)?;
    q.truncate(frames);
    Ok((q, result.rms()))
}

/// Configuration indices of the joints of each of [`LIMBS`].
///
/// # Errors
/// [`Error::Robot`] for a missing joint.
pub fn limb_dofs(body: &ArticulatedBody) -> Result<Vec<Vec<usize>>> {
    LIMBS
        .iter()
        .map(|(_, joints)| {
            joints
                .iter()
                .map(|n| Ok(body.model().dof_index(n)?))
                .collect()
        })
        .collect()
}

/// Marks every link of `model` in the subtree below joint `joint` (the links it
/// moves), indexed like `Model::links`.
///
/// # Errors
/// [`Error::Model`] if the model has no joint `joint`.
pub fn subtree_links(model: &robot_model::Model, joint: &str) -> Result<Vec<bool>> {
    let root = model
        .joints()
        .iter()
        .find(|j| j.name == joint)
        .map(|j| j.child)
        .ok_or_else(|| Error::Model {
            reason: format!("no joint {joint}"),
        })?;
    Ok((0..model.links().len())
        .map(|l| {
            let mut k = l;
            loop {
                if k == root {
                    return true;
                }
                match model.links()[k].parent_joint {
                    Some(j) => k = model.joints()[j].parent,
                    None => return false,
                }
            }
        })
        .collect())
}

/// The error of one estimate against the truth in one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodyError {
    /// Absolute error of every joint of [`LIMBS`], limb by limb (deg).
    pub joint_deg: Vec<f64>,
    /// Mean absolute angle error of each of [`LIMBS`] (deg).
    pub limb_deg: [f64; 4],
    /// Mean absolute error over all 18 joint angles (deg).
    pub joints_deg: f64,
    /// Distance of the base (pelvis) position from the truth (m).
    pub base_m: f64,
}

impl BodyError {
    /// The error of `q` against `truth`.
    pub fn new(body: &ArticulatedBody, limbs: &[Vec<usize>], q: &[f64], truth: &[f64]) -> Self {
        let mut limb_deg = [0.0; 4];
        let mut joint_deg = Vec::with_capacity(18);
        for (e, dofs) in limb_deg.iter_mut().zip(limbs) {
            let start = joint_deg.len();
            joint_deg.extend(dofs.iter().map(|&k| (q[k] - truth[k]).abs().to_degrees()));
            *e = joint_deg[start..].iter().sum::<f64>() / dofs.len().max(1) as f64;
        }
        let joints_deg = joint_deg.iter().sum::<f64>() / joint_deg.len().max(1) as f64;
        let [tx, ty, tz, ..] = body.base_dofs();
        let base_m = ((q[tx] - truth[tx]).powi(2)
            + (q[ty] - truth[ty]).powi(2)
            + (q[tz] - truth[tz]).powi(2))
        .sqrt();
        Self {
            joint_deg,
            limb_deg,
            joints_deg,
            base_m,
        }
    }

    /// Lost: a limb's mean error above [`LOST_THRESHOLD_DEG`] or the base farther than
    /// [`LOST_BASE_M`].
    pub fn lost(&self) -> bool {
        self.base_m > LOST_BASE_M || self.limb_deg.iter().any(|&e| e > LOST_THRESHOLD_DEG)
    }
}

/// One full-body run: both trackers on the same frames.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodyRun {
    /// Per frame: gradient tracking's error.
    pub gn: Vec<BodyError>,
    /// Per frame: the GEPF's best-weighted hypothesis' error.
    pub gepf: Vec<BodyError>,
    /// Per frame: the smallest mean joint error over the GEPF's hypotheses (deg).
    pub gepf_min_joints_deg: Vec<f64>,
    /// Per frame: hypotheses after merging.
    pub gepf_hypotheses: Vec<usize>,
    /// Per frame: visible points on each of [`LIMBS`].
    pub limb_points: Vec<[usize; 4]>,
    /// Per frame: whether a limb is occluded ([`OCCLUDED_FRACTION`]).
    pub occluded: Vec<bool>,
    /// Mean points per frame.
    pub points_mean: f64,
    /// Wall time per frame of gradient tracking (s).
    pub gn_s_per_frame: f64,
    /// Wall time per frame of the GEPF, all particles, all threads (s).
    pub gepf_s_per_frame: f64,
}

impl BodyRun {
    /// Frames in which `errors` count as lost ([`BodyError::lost`]).
    pub fn frames_lost(errors: &[BodyError]) -> usize {
        errors.iter().filter(|e| e.lost()).count()
    }

    /// Mean over frames of the mean joint error (deg).
    pub fn mean_joints_deg(errors: &[BodyError]) -> f64 {
        errors.iter().map(|e| e.joints_deg).sum::<f64>() / errors.len().max(1) as f64
    }

    /// Frames after the last occluded frame until the tracker is not lost in any later
    /// frame; `None` if it is lost in the last frame (never recovers) or no frame is
    /// occluded.
    pub fn frames_to_recovery(&self, errors: &[BodyError]) -> Option<usize> {
        let end = self.occluded.iter().rposition(|&o| o)? + 1;
        let last_lost = errors.iter().rposition(BodyError::lost);
        match last_lost {
            None => Some(0),
            Some(l) if l + 1 == errors.len() => None,
            Some(l) => Some((l + 1).saturating_sub(end)),
        }
    }
}

/// Runs gradient tracking and the GEPF (all 24 DOF free, both started from the true
/// first pose) on the depth frames of the sequence `truth` seen from `config`'s camera.
///
/// # Errors
/// Component errors; [`Error::Empty`] for an empty sequence.
pub fn run_body(
    body: &ArticulatedBody,
    config: &BodyConfig,
    truth: &[Vec<f64>],
    seed: u64,
) -> Result<BodyRun> {
    let first = truth.first().ok_or(Error::Empty {
        what: "body sequence",
    })?;
    let m = body.model();
    let limbs = limb_dofs(body)?;
    let limb_links = LIMBS
        .iter()
        .map(|(_, j)| subtree_links(m, j[0]))
        .collect::<Result<Vec<_>>>()?;
    let camera = DepthSensor::look_at(config.eye, config.target)?;
    let mut sensor = DepthSensor::new(m.clone(), config.depth, camera)?;
    let mut gn = GradientTracker::new(body, config.icp)?;
    let mut pf = Gepf::new(
        body.clone(),
        GepfParams {
            particles: config.particles,
            ..config.gepf
        },
        first,
        item_seed(seed, 1),
    )?;
    let mut gn_q = first.clone();
    let mut state = m.new_state();
    let mut frame = DepthFrame::default();
    let n = truth.len();
    let mut run = BodyRun {
        gn: Vec::with_capacity(n),
        gepf: Vec::with_capacity(n),
        gepf_min_joints_deg: Vec::with_capacity(n),
        gepf_hypotheses: Vec::with_capacity(n),
        limb_points: Vec::with_capacity(n),
        occluded: Vec::with_capacity(n),
        points_mean: 0.0,
        gn_s_per_frame: 0.0,
        gepf_s_per_frame: 0.0,
    };
    let (mut points, mut gn_s, mut pf_s) = (0.0, 0.0, 0.0);
    for (f, q) in truth.iter().enumerate() {
        m.forward(q, &mut state)?;
        sensor.capture(&state, &mut item_rng(seed, 1000 + f as u64), &mut frame)?;
        points += frame.points.len() as f64;
        let mut visible = [0usize; 4];
        for &l in &frame.links {
            for (v, links) in visible.iter_mut().zip(&limb_links) {
                if links[l] {
                    *v += 1;
                }
            }
        }
        run.limb_points.push(visible);
        let t = Instant::now();
        gn.track(body, &frame.points, &mut gn_q)?;
        gn_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let est = pf.step(&frame.points)?;
        pf_s += t.elapsed().as_secs_f64();
        run.gn.push(BodyError::new(body, &limbs, &gn_q, q));
        run.gepf.push(BodyError::new(body, &limbs, &est.best, q));
        run.gepf_min_joints_deg.push(
            pf.hypotheses()
                .iter()
                .map(|h| BodyError::new(body, &limbs, &h.q, q).joints_deg)
                .fold(f64::INFINITY, f64::min),
        );
        run.gepf_hypotheses.push(est.hypotheses);
    }
    let mut best_seen = [0usize; 4];
    for v in &run.limb_points {
        for (b, &x) in best_seen.iter_mut().zip(v) {
            *b = (*b).max(x);
        }
    }
    run.occluded = run
        .limb_points
        .iter()
        .map(|v| {
            v.iter()
                .zip(&best_seen)
                .any(|(&x, &b)| (x as f64) < OCCLUDED_FRACTION * b as f64)
        })
        .collect();
    run.points_mean = points / n as f64;
    run.gn_s_per_frame = gn_s / n as f64;
    run.gepf_s_per_frame = pf_s / n as f64;
    Ok(run)
}
