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
    /// Per frame: hypotheses after merging.
    pub gepf_hypotheses: Vec<usize>,
    /// Mean points per frame, and mean points on the right arm.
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
    let truth = arm_truth(body, config.frames)?;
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
    let arm_links: Vec<bool> = {
        let root = m
            .joints()
            .iter()
            .find(|j| j.name == ARM_JOINTS[0])
            .map(|j| j.child)
            .ok_or_else(|| Error::Model {
                reason: format!("no joint {}", ARM_JOINTS[0]),
            })?;
        (0..m.links().len())
            .map(|l| {
                let mut k = l;
                loop {
                    if k == root {
                        return true;
                    }
                    match m.links()[k].parent_joint {
                        Some(j) => k = m.joints()[j].parent,
                        None => return false,
                    }
                }
            })
            .collect()
    };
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
    let mut gn_q = truth[0].clone();
    let mut state = m.new_state();
    let mut frame = DepthFrame::default();
    let mut run = ArmRun {
        depth_sigma_m,
        gn_err_deg: Vec::with_capacity(config.frames),
        gepf_best_err_deg: Vec::with_capacity(config.frames),
        gepf_min_err_deg: Vec::with_capacity(config.frames),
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
    }
    let n = config.frames as f64;
    run.points_mean = points / n;
    run.arm_points_mean = arm_points / n;
    run.gn_s_per_frame = gn_s / n;
    run.gepf_s_per_frame = pf_s / n;
    Ok(run)
}

/// Time (s) of one particle's gradient tracking with every DOF of `body` free, on one
/// frame of the arm scene with [`DepthParams::default`] (≈ 10 000 points): the fastest
/// of `repeats` runs (the paper's "2 seconds per particle and approximately 10000 data
/// points", 24 DOF).
///
/// # Errors
/// Component errors.
pub fn time_per_particle(body: &ArticulatedBody, repeats: usize, seed: u64) -> Result<f64> {
    let truth = arm_truth(body, 1)?;
    let m = body.model();
    let camera = DepthSensor::look_at(Point3::new(0.0, 0.0, 1.3), Point3::new(2.0, 0.0, 0.9))?;
    let mut sensor = DepthSensor::new(m.clone(), DepthParams::default(), camera)?;
    let mut state = m.new_state();
    m.forward(&truth[0], &mut state)?;
    let mut frame = DepthFrame::default();
    sensor.capture(&state, &mut item_rng(seed, 7), &mut frame)?;
    let mut tracker = GradientTracker::new(body, IcpParams::default())?;
    let mut best = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let mut q = truth[0].clone();
        let t = Instant::now();
        tracker.track(body, &frame.points, &mut q)?;
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok(best)
}
