//! The evaluation protocol of paper 06 (Romero et al. 2008, §IV), called by
//! `cargo xtask eval romero2008`.
//!
//! **Data.** The four synthetic sequences of [`crate::sim`] (waving, pushing, moving and
//! rotating an object; Fig. 6), each with its own seed. Every frame gives the hand's
//! contour in both views with the ground-truth 3-D surface point of every contour pixel.
//!
//! **Per frame**, for both methods:
//! - both contours are resampled by arc length to [`EvalConfig::contour_points`] points
//!   (each keeps the ground truth of its nearest contour pixel) and oriented alike;
//! - **DTW** ([`crate::dtw_match::ContourTracker`]): the paper's matcher, the first
//!   frame of a sequence from the minimum-cost start pair, later frames from the
//!   previous frame's middle pair;
//! - **ICP** ([`crate::affine_icp`]): the affine ICP of the earlier system, every left
//!   point paired with its closest right point after the affine map (at most 50
//!   iterations, the paper's ellipse initialisation);
//! - the pairs are triangulated ([`crate::reconstruct`]).
//!
//! **Metrics.**
//! - *Fingertip error*: fingertips are detected on the left contour (curvature peaks,
//!   [`crate::contour::Contour::fingertips`]); the error of one is the distance between
//!   its reconstruction (its own pair, or the nearest matched neighbour within 3 points)
//!   and the true 3-D point of that contour point (the paper's ground truth: the
//!   correct match, marked by hand). Tips without a reconstruction are counted as missed.
//! - *Match rate*: of the left contour points that have a true partner in the right
//!   contour (a right point whose true 3-D point lies within
//!   [`EvalConfig::match_tolerance_m`]), the fraction whose match is correct (its true
//!   3-D point within the same tolerance). Dropped points count as not matched.
//! - *Time per frame* of each matcher (matching only; contour extraction and
//!   triangulation excluded).
//! - *Diagnosis of the DTW* ([`DtwDiagnosis`]): the match rate of the same matcher
//!   started in every frame from a correct start pair (the two contour points whose true
//!   3-D points are nearest). The DP finds the path of least eq. 9 cost from its start,
//!   so when this rate is no better than the tracker's, the wrong matches are what the
//!   objective prefers (the ambiguity of the epipolar distance, Fig. 2), not a failure
//!   of the start-pair selection.

use crate::affine_icp::{AffineIcp, AffineIcpParams};
use crate::contour::{Contour, FingertipParams, Orientation};
use crate::dtw_match::{ContourMatcher, ContourTracker, CyclicMode, DtwMatchParams, StartPair};
use crate::epipolar::Epipolar;
use crate::error::{Error, Result};
use crate::reconstruct::{fingertip_3d, triangulate_pairs, ContourPoint3};
use crate::render::Contour2d;
use crate::sim::{Generator, GeneratorParams, SequenceKind};
use nalgebra::{Point2, Point3};
use serde::Serialize;
use std::time::Instant;

/// Base seed of the sequences (sequence `k` uses `SEED + k`).
pub const SEED: u64 = 20_080_519;

/// Evaluation settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalConfig {
    /// The sequence generator's settings (frames per sequence, noise, rig).
    pub generator: GeneratorParams,
    /// Points per resampled contour. Default 300.
    pub contour_points: usize,
    /// Largest distance (m) between the true 3-D points of a correct match. Default
    /// 1 cm: about a finger's radius, so a match onto the neighbouring finger or across
    /// the hand is wrong, a match one or two contour points off is right.
    pub match_tolerance_m: f64,
    /// The fingertip detector.
    pub fingertips: FingertipParams,
    /// The DTW matcher.
    pub dtw: DtwMatchParams,
    /// The ICP baseline.
    pub icp: AffineIcpParams,
}

impl EvalConfig {
    /// The protocol (`quick`: 30 frames per sequence instead of 100).
    pub fn new(quick: bool) -> Self {
        let mut generator = GeneratorParams::default();
        if quick {
            generator.frames = 30;
        }
        Self {
            generator,
            contour_points: 300,
            match_tolerance_m: 0.01,
            fingertips: FingertipParams::default(),
            dtw: DtwMatchParams::default(),
            icp: AffineIcpParams::default(),
        }
    }
}

/// What one method achieved on one sequence.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct MethodResult {
    /// Fingertip errors (m), all frames.
    pub fingertip_errors_m: Vec<f64>,
    /// Detected fingertips without a reconstruction.
    pub fingertips_missed: usize,
    /// Left points with a true partner in the right contour.
    pub matchable: usize,
    /// Of those, the correctly matched ones.
    pub correct: usize,
    /// Pairs produced.
    pub pairs: usize,
    /// Total matching time (s).
    pub time_s: f64,
    /// Frames.
    pub frames: usize,
}

impl MethodResult {
    /// `correct / matchable` (0 without matchable points).
    pub fn match_rate(&self) -> f64 {
        if self.matchable == 0 {
            0.0
        } else {
            self.correct as f64 / self.matchable as f64
        }
    }

    /// Mean time per frame (s).
    pub fn time_per_frame_s(&self) -> f64 {
        self.time_s / self.frames.max(1) as f64
    }

    /// The mean, median and 90th percentile of the fingertip errors (m); `None` without
    /// errors.
    pub fn fingertip_summary(&self) -> Option<(f64, f64, f64)> {
        let mut e = self.fingertip_errors_m.clone();
        if e.is_empty() {
            return None;
        }
        e.sort_by(f64::total_cmp);
        let mean = e.iter().sum::<f64>() / e.len() as f64;
        Some((mean, quantile(&e, 0.5), quantile(&e, 0.9)))
    }
}

/// Linear-interpolation quantile of sorted values (`q` in `[0, 1]`).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (x - lo as f64)
}

/// The ground-truth diagnosis of the DTW matches of one sequence (module docs): the
/// same matcher started in every frame from a correct start pair.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct DtwDiagnosis {
    /// Left points with a true partner in the right contour (all frames).
    pub matchable: usize,
    /// Of those, the ones matched correctly from the true start pair.
    pub correct_from_true_start: usize,
    /// Frames.
    pub frames: usize,
}

impl DtwDiagnosis {
    /// `correct_from_true_start / matchable` (0 without matchable points).
    pub fn true_start_match_rate(&self) -> f64 {
        if self.matchable == 0 {
            0.0
        } else {
            self.correct_from_true_start as f64 / self.matchable as f64
        }
    }
}

/// For every point of `left`: whether `right` has a point whose true 3-D point lies
/// within `tol` (m) of its own, i.e. whether it can be matched at all.
pub fn true_partners(left: &Prepared, right: &Prepared, tol: f64) -> Vec<bool> {
    left.truth
        .iter()
        .map(|p| right.truth.iter().any(|q| (p - q).norm() <= tol))
        .collect()
}

/// The pair of contour points whose true 3-D points are nearest each other: a correct
/// start pair (ties: the first in row-major order).
pub fn true_start_pair(left: &Prepared, right: &Prepared) -> (usize, usize) {
    let mut best = (f64::INFINITY, (0, 0));
    for (i, a) in left.truth.iter().enumerate() {
        for (j, b) in right.truth.iter().enumerate() {
            let d = (a - b).norm_squared();
            if d < best.0 {
                best = (d, (i, j));
            }
        }
    }
    best.1
}

/// One frame's 3-D contours in the left camera's frame (x right, y down, z forward; m),
/// for the reconstruction figures (Figs. 11–13).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Reconstruction {
    /// Frame index.
    pub frame: usize,
    /// True 3-D points of the left contour (m).
    pub truth: Vec<Point3<f64>>,
    /// DTW reconstruction, in left-contour order (matched points only).
    pub dtw: Vec<Point3<f64>>,
    /// ICP reconstruction.
    pub icp: Vec<Point3<f64>>,
}

/// The results of one sequence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SequenceResult {
    /// Which sequence.
    pub kind: SequenceKind,
    /// Frames evaluated.
    pub frames: usize,
    /// Frames the generator skipped (no hand in a view).
    pub skipped: usize,
    /// DTW.
    pub dtw: MethodResult,
    /// ICP.
    pub icp: MethodResult,
    /// The ground-truth diagnosis of the DTW matches.
    pub dtw_diagnosis: DtwDiagnosis,
    /// The middle frame's reconstructions.
    pub reconstruction: Reconstruction,
}

/// Everything the evaluation measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalOutput {
    /// Per sequence, in [`SequenceKind::ALL`] order.
    pub sequences: Vec<SequenceResult>,
    /// Median time (µs) of a plain DTW distance of two 1000-sample series (no band,
    /// symmetric steps, cost only) on oac-core's engine.
    pub dtw_distance_us_1000: f64,
    /// Settings.
    pub config: EvalConfig,
    /// Wall time (s).
    pub eval_s: f64,
}

/// Median of 15 timed runs of a plain 1000 × 1000 DTW distance (µs).
fn time_dtw_distance() -> Result<f64> {
    let n = 1000;
    let a: Vec<f64> = (0..n).map(|i| (i as f64 * 0.013).sin()).collect();
    let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.011 + 0.4).sin()).collect();
    let mut dtw = oac_core::Dtw::new(oac_core::StepPattern::symmetric());
    let mut times = Vec::with_capacity(15);
    for _ in 0..15 {
        let t0 = Instant::now();
        let c = dtw.align_cost_only(n, n, |i, j| (a[i] - b[j]).abs())?;
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        std::hint::black_box(c);
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}

/// A contour resampled for matching, with the ground truth of every point.
#[derive(Debug, Clone, PartialEq)]
pub struct Prepared {
    /// The resampled contour, [`Orientation::Positive`].
    pub contour: Contour,
    /// The true 3-D point (world frame, m) of every point: that of its nearest source
    /// pixel.
    pub truth: Vec<Point3<f64>>,
    /// The hand link (index into the model's links) of every point's source pixel.
    pub link: Vec<usize>,
}

/// Resamples a rendered contour to `n` points by arc length, orients it
/// [`Orientation::Positive`], and gives each point the ground truth (3-D point and
/// link) of its nearest source pixel: the first step of the protocol (module docs).
///
/// # Errors
/// [`Error::DimensionMismatch`] if the ground truth does not have one entry per pixel,
/// and the contour's errors (fewer than 3 points, degenerate, `n < 3`).
pub fn prepare(c: &Contour2d, n: usize) -> Result<Prepared> {
    for (what, len) in [
        ("contour ground truth", c.world.len()),
        ("contour links", c.link.len()),
    ] {
        if len != c.points.len() {
            return Err(Error::DimensionMismatch {
                what,
                expected: c.points.len(),
                got: len,
            });
        }
    }
    let raw = Contour::new(c.points.clone())?;
    let positions = raw.resample_positions(n)?;
    let len = c.points.len();
    let mut points: Vec<Point2<f64>> = Vec::with_capacity(n);
    let mut truth = Vec::with_capacity(n);
    let mut link = Vec::with_capacity(n);
    for p in positions {
        points.push(raw.at(p));
        let k = if p.t < 0.5 {
            p.segment
        } else {
            (p.segment + 1) % len
        };
        truth.push(c.world[k]);
        link.push(c.link[k]);
    }
    let mut contour = Contour::new(points)?;
    if contour.orientation() != Orientation::Positive {
        contour = contour.oriented(Orientation::Positive);
        truth[1..].reverse();
        link[1..].reverse();
    }
    Ok(Prepared {
        contour,
        truth,
        link,
    })
}

/// Scores one method's pairs on one frame.
#[allow(clippy::too_many_arguments)]
fn score(
    result: &mut MethodResult,
    rig: &oac_core::StereoRig,
    left: &Prepared,
    right: &Prepared,
    pairs: &[(usize, usize)],
    tips: &[usize],
    tol: f64,
    partner: &[bool],
) -> Result<Vec<ContourPoint3>> {
    let pts = triangulate_pairs(rig, &left.contour, &right.contour, pairs)?;
    result.pairs += pairs.len();
    result.matchable += partner.iter().filter(|&&p| p).count();
    result.correct += pairs
        .iter()
        .filter(|&&(i, j)| partner[i] && (left.truth[i] - right.truth[j]).norm() <= tol)
        .count();
    let n = left.contour.len();
    for &tip in tips {
        match fingertip_3d(&pts, n, tip, 3) {
            Some(p) => result.fingertip_errors_m.push((p - left.truth[tip]).norm()),
            None => result.fingertips_missed += 1,
        }
    }
    result.frames += 1;
    Ok(pts)
}

/// Runs the protocol.
///
/// # Errors
/// Invalid settings ([`Error::InvalidParameter`]) and the components' errors.
pub fn run(config: &EvalConfig) -> Result<EvalOutput> {
    let start = Instant::now();
    if config.contour_points < 3 {
        return Err(Error::InvalidParameter {
            name: "contour_points",
            value: config.contour_points as f64,
            reason: "must be at least 3",
        });
    }
    if !(config.match_tolerance_m > 0.0 && config.match_tolerance_m.is_finite()) {
        return Err(Error::InvalidParameter {
            name: "match_tolerance_m",
            value: config.match_tolerance_m,
            reason: "must be positive and finite",
        });
    }
    config.fingertips.check()?;
    let mut generator = Generator::new(config.generator.clone())?;
    let mut icp = AffineIcp::new(config.icp)?;
    let mut sequences = Vec::new();
    for (k, &kind) in SequenceKind::ALL.iter().enumerate() {
        let seq = generator.sequence(kind, SEED + k as u64)?;
        let epipolar = Epipolar::from_rig(&seq.rig);
        let mut tracker = ContourTracker::new(config.dtw.clone());
        let (mut dtw, mut icp_res) = (MethodResult::default(), MethodResult::default());
        let mut reconstruction = Reconstruction::default();
        let mut diagnosis = DtwDiagnosis::default();
        let mut oracle = ContourMatcher::new(config.dtw.clone());
        let middle = seq.frames.len() / 2;
        for (f, frame) in seq.frames.iter().enumerate() {
            let left = prepare(&frame.left, config.contour_points)?;
            let right = prepare(&frame.right, config.contour_points)?;
            let tips = left.contour.fingertips(&config.fingertips)?;
            let tol = config.match_tolerance_m;
            let partner = true_partners(&left, &right, tol);

            let t0 = Instant::now();
            let m = tracker.track(&epipolar, &left.contour, &right.contour)?;
            dtw.time_s += t0.elapsed().as_secs_f64();
            let dtw_pts = score(
                &mut dtw, &seq.rig, &left, &right, &m.pairs, &tips, tol, &partner,
            )?;
            if config.dtw.cyclic == CyclicMode::StartPair {
                let (i0, j0) = true_start_pair(&left, &right);
                let start = StartPair::Given(i0, j0);
                let d = oracle.match_contours(&epipolar, &left.contour, &right.contour, start)?;
                diagnosis.matchable += partner.iter().filter(|&&p| p).count();
                diagnosis.correct_from_true_start += d
                    .pairs
                    .iter()
                    .filter(|&&(i, j)| partner[i] && (left.truth[i] - right.truth[j]).norm() <= tol)
                    .count();
                diagnosis.frames += 1;
            }

            let t0 = Instant::now();
            let a = icp.align(left.contour.points(), right.contour.points())?;
            icp_res.time_s += t0.elapsed().as_secs_f64();
            let icp_pairs: Vec<(usize, usize)> = a.matches.iter().copied().enumerate().collect();
            let icp_pts = score(
                &mut icp_res,
                &seq.rig,
                &left,
                &right,
                &icp_pairs,
                &tips,
                tol,
                &partner,
            )?;
            if f == middle {
                let camera_from_world = seq.rig.left().world_from_camera().inverse();
                let cam = |p: &Point3<f64>| camera_from_world * p;
                reconstruction = Reconstruction {
                    frame: frame.index,
                    truth: left.truth.iter().map(cam).collect(),
                    dtw: dtw_pts
                        .iter()
                        .filter_map(|p| p.point.as_ref().map(cam))
                        .collect(),
                    icp: icp_pts
                        .iter()
                        .filter_map(|p| p.point.as_ref().map(cam))
                        .collect(),
                };
            }
        }
        sequences.push(SequenceResult {
            kind,
            frames: seq.frames.len(),
            skipped: seq.skipped,
            dtw,
            icp: icp_res,
            dtw_diagnosis: diagnosis,
            reconstruction,
        });
    }
    Ok(EvalOutput {
        sequences,
        dtw_distance_us_1000: time_dtw_distance()?,
        config: config.clone(),
        eval_s: start.elapsed().as_secs_f64(),
    })
}
