//! The evaluation protocol of paper 04 (Azad et al. 2007, §V), called by
//! `cargo xtask eval azad2007`.
//!
//! **Sequences** ([`SequenceSpec`]): rendered by [`crate::sim`] from scripted motions
//! ([`crate::motion::ScriptedMotion`]) and recorded clips
//! ([`crate::motion::RecordedMotion`]), each with its own seed. Every sequence starts
//! with **no initial pose**: the filter is spread over its prior
//! ([`crate::filter::ParticleFilter::initialise`]), as in §V / Fig. 4.
//!
//! **Per frame:** render the stereo pair; run the image pipeline on both images; track,
//! match and triangulate the skin blobs (`c_1, c_2, c_3`); one filter step with the
//! edge cue on both gradient maps and the distance cue (the paper's final likelihood,
//! §III-D) unless a [`CueSet`] ablation says otherwise. The estimate is the weighted
//! mean configuration.
//!
//! **Errors** against the ground truth of the rendered configuration:
//! - 3-D hand and head errors: `|f_i(ŝ) − f_i(s)|` for the two hands and the head
//!   ([`crate::model::UpperBody::entities`]);
//! - joint-angle errors: `|ŝ_j − s_j|` over the eight arm joints (3 per shoulder, elbow);
//! - a frame is **lost** when the larger hand error exceeds
//!   [`EvalConfig::lost_threshold_m`];
//! - **frames to initialise**: the first frame from which both hands and the head stay
//!   within [`EvalConfig::init_threshold_m`] for five frames.
//!
//! Errors are summarised over the frames after initialisation (or over all frames if
//! the filter never initialised).

use crate::blobs::StereoBlobParams;
use crate::cues::CueParams;
use crate::error::{Error, Result};
use crate::filter::{CueSet, FilterParams, NoiseParams, Prior};
use crate::image::{FloatImage, GrayImage, Pipeline, PipelineParams, RgbImage, StageTimings};
use crate::model::{CameraView, UpperBody};
use crate::motion::{
    recorded_motion_at_speed, scripted_motion, Placement, RecordedMotion, ScriptedMotion,
};
use crate::online::FrameStep;
use crate::sim::{RoomParams, SimParams, Simulator};
use nalgebra::Point3;
use oac_core::rng::{item_rng, item_seed};
use oac_core::StereoRig;
use serde::Serialize;
use std::time::{Duration, Instant};

/// Base seed of the test sequences (sequence `k` uses `item_seed(SEED, k)`).
pub const SEED: u64 = 20_070_410;

/// Base seed of the training sequences on which the filter's settings were chosen
/// (`examples/tune.rs`): other scripted motions, rooms, sensor noise and filter draws
/// than the test sequences'. Only the scripted sequences are used for training; the
/// recorded clips are test data only.
pub const TRAIN_SEED: u64 = 0x7EA1_2007;

/// What drives a sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Drive {
    /// A scripted motion.
    Scripted(ScriptedMotion),
    /// A recorded clip.
    Recorded(RecordedMotion),
}

/// One test sequence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SequenceSpec {
    /// Name in reports.
    pub name: &'static str,
    /// The motion.
    pub drive: Drive,
    /// Where the person starts.
    pub placement: Placement,
    /// The room.
    pub room: RoomParams,
    /// Playback speed of a recorded clip (1: as recorded; ignored for scripted motions).
    pub speed: f64,
}

/// The protocol's sequences: initialisation (standing), the punch of Fig. 5 and a dance
/// (recorded), waving, reaching to a table and fast arm motion (scripted), and the two
/// recorded clips again at half speed.
pub fn sequences() -> Vec<SequenceSpec> {
    let facing = std::f64::consts::PI;
    let room = |distractors: usize, table: Option<f64>| RoomParams {
        wall_distance_m: 4.2,
        clutter: 5,
        skin_distractors: distractors,
        table_at_m: table,
    };
    let at = |x: f64, y: f64| Placement {
        pelvis: [x, y, 0.93],
        yaw_rad: facing,
    };
    vec![
        SequenceSpec {
            name: "init",
            drive: Drive::Scripted(ScriptedMotion::Stand),
            placement: at(2.4, 0.0),
            room: room(1, None),
            speed: 1.0,
        },
        SequenceSpec {
            // The clip walks 2.1 m diagonally towards the cameras (about 1 m/s) while
            // turning: this start keeps the head and hands at least 8° inside the
            // horizontal field of view (±30.6°) over the whole clip, 1.35–3.3 m away.
            name: "punch",
            drive: Drive::Recorded(RecordedMotion::Punch),
            placement: at(3.3, 1.1),
            room: room(0, None),
            speed: 1.0,
        },
        SequenceSpec {
            name: "waving",
            drive: Drive::Scripted(ScriptedMotion::Waving),
            placement: at(2.4, 0.0),
            room: room(2, None),
            speed: 1.0,
        },
        SequenceSpec {
            name: "reaching",
            drive: Drive::Scripted(ScriptedMotion::Reaching),
            placement: at(2.5, 0.0),
            room: room(1, Some(1.55)),
            speed: 1.0,
        },
        SequenceSpec {
            name: "fast",
            drive: Drive::Scripted(ScriptedMotion::Fast),
            placement: at(2.4, 0.0),
            room: room(0, None),
            speed: 1.0,
        },
        SequenceSpec {
            // The clip steps 1.25 m sideways and turns: this start keeps it at least 9°
            // inside the field of view.
            name: "dance",
            drive: Drive::Recorded(RecordedMotion::Dance),
            placement: at(3.1, 0.8),
            room: room(1, None),
            speed: 1.0,
        },
        SequenceSpec {
            // The recorded clips are athletic: wrists up to 7 m/s in the punch and
            // 9.5 m/s in the dance. At half speed they are demonstrations at a pace
            // the paper's "when moving slowly" covers.
            name: "punch_half",
            drive: Drive::Recorded(RecordedMotion::Punch),
            placement: at(3.3, 1.1),
            room: room(0, None),
            speed: 0.5,
        },
        SequenceSpec {
            name: "dance_half",
            drive: Drive::Recorded(RecordedMotion::Dance),
            placement: at(3.1, 0.8),
            room: room(1, None),
            speed: 0.5,
        },
    ]
}

/// The training sequences on which the filter's settings are chosen
/// (`examples/tune.rs`, rendered with [`TRAIN_SEED`]): the scripted test sequences'
/// specifications (their motions, rooms and noise come out differently from another
/// seed) and `step`, a walk with a turn that stands in for the base motion of the
/// recorded clips, which are never trained on.
pub fn training_sequences() -> Vec<SequenceSpec> {
    let mut specs: Vec<SequenceSpec> = sequences()
        .into_iter()
        .filter(|s| matches!(s.drive, Drive::Scripted(_)))
        .collect();
    specs.push(SequenceSpec {
        // Walks towards the cameras and sideways from 3 m: start to the side it
        // is less likely to walk to.
        name: "step",
        drive: Drive::Scripted(ScriptedMotion::Step),
        placement: Placement {
            pelvis: [3.0, 0.3, 0.93],
            yaw_rad: std::f64::consts::PI,
        },
        room: RoomParams {
            wall_distance_m: 4.2,
            clutter: 5,
            skin_distractors: 1,
            table_at_m: None,
        },
        speed: 1.0,
    });
    specs
}

/// Settings of the evaluation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalConfig {
    /// Frames per sequence (recorded clips: at most their length).
    pub frames: usize,
    /// The filter (particles, cues, noise; the prior is set per sequence around the
    /// first head blob).
    pub filter: FilterParams,
    /// The renderer.
    pub sim: SimParams,
    /// A frame is lost when a hand is farther than this from the truth (m).
    pub lost_threshold_m: f64,
    /// Initialised when both hands and the head are within this (m) for five frames.
    pub init_threshold_m: f64,
    /// The blob stage.
    pub blobs: StereoBlobParams,
    /// Feed the filter's estimate back to the blob stage as the parts' expected
    /// positions in the next frame ([`StereoBlobTracker::set_expected`]; an extension
    /// of the paper, whose blob stage runs on its own).
    pub blob_feedback: bool,
}

impl EvalConfig {
    /// The protocol (`quick`: 40 frames per sequence instead of 100, 500 particles).
    pub fn new(quick: bool) -> Self {
        Self {
            frames: if quick { 40 } else { 100 },
            filter: FilterParams {
                particles: if quick { 500 } else { 1000 },
                // Chosen on the training sequences (`examples/tune.rs`, TRAIN_SEED; re-run
                // with the blob stage's filter feedback, which moved σ_d 0.05 → 0.035
                // and the entity gate 0.4 → 0.25 m):
                // σ_g, σ_d, the joint and base noise, both k_v, ω, the entity gate and
                // the guided proposal; the depth weight stayed at the paper's 1.
                cues: CueParams {
                    sigma_g: 0.1,
                    sigma_d: 0.035,
                    ..CueParams::default()
                },
                cue_set: CueSet::PAPER,
                edge_spacing_px: 3.0,
                region_spacing_px: 4.0,
                velocity_factor: 0.0,
                base_velocity_factor: 0.0,
                noise: NoiseParams {
                    base_translation_m: 0.005,
                    base_rotation_rad: 0.03,
                    joint_rad: 0.08,
                    omega: 3.0,
                    ..NoiseParams::default()
                },
                prior: Prior {
                    base_centre: Point3::new(2.4, 0.0, 0.93),
                    base_half_extent: [0.3, 0.3, 0.05],
                    yaw_rad: std::f64::consts::PI,
                    yaw_half_range_rad: 0.35,
                },
                entity_gate_m: Some(0.25),
                gate_release_frames: 8,
                guided_fraction: 0.3,
                guided_step: 1.0,
            },
            sim: SimParams::default(),
            lost_threshold_m: 0.15,
            init_threshold_m: 0.10,
            blobs: StereoBlobParams::default(),
            blob_feedback: true,
        }
    }
}

/// Time spent per stage over a sequence (Table I).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Timings {
    /// The image pipeline's stages, both images (the work: the sum over the two).
    pub pipeline: StageTimingsSerde,
    /// Wall time of the image pipeline with the two images processed concurrently
    /// (`rayon::join`; on one thread, the same as the work).
    pub pipeline_wall_s: f64,
    /// Skin blobs: extraction, tracking, matching, triangulation.
    pub blobs_s: f64,
    /// The particle filter.
    pub filter_s: f64,
    /// Frames timed.
    pub frames: usize,
}

/// [`StageTimings`] in seconds, for reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageTimingsSerde {
    /// 3 × 3 smoothing.
    pub smoothing_s: f64,
    /// RGB → HSV.
    pub hsv_s: f64,
    /// Segmentation.
    pub segmentation_s: f64,
    /// Binary gradient.
    pub gradient_s: f64,
    /// Spread gradient map.
    pub gradient_map_s: f64,
}

impl StageTimingsSerde {
    fn add(&mut self, t: &StageTimings) {
        let s = |d: Duration| d.as_secs_f64();
        self.smoothing_s += s(t.smoothing);
        self.hsv_s += s(t.hsv);
        self.segmentation_s += s(t.segmentation);
        self.gradient_s += s(t.gradient);
        self.gradient_map_s += s(t.gradient_map);
    }

    /// Sum of the stages (s).
    pub fn total_s(&self) -> f64 {
        self.smoothing_s + self.hsv_s + self.segmentation_s + self.gradient_s + self.gradient_map_s
    }
}

impl Timings {
    /// Tracking time per frame (s) on one core: the pipeline's work on both images,
    /// blobs and filter.
    pub fn per_frame_s(&self) -> f64 {
        (self.pipeline.total_s() + self.blobs_s + self.filter_s) / self.frames.max(1) as f64
    }

    /// Tracking time per frame (s) with the two images' pipelines run concurrently
    /// ([`Timings::pipeline_wall_s`]), blobs and filter.
    pub fn per_frame_parallel_s(&self) -> f64 {
        (self.pipeline_wall_s + self.blobs_s + self.filter_s) / self.frames.max(1) as f64
    }
}

/// The result of one sequence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SequenceResult {
    /// Name.
    pub name: &'static str,
    /// Frames.
    pub frames: usize,
    /// Per frame: left hand, right hand, head errors (m).
    pub entity_errors_m: Vec<[f64; 3]>,
    /// Per frame: median absolute arm-joint error (rad).
    pub joint_errors_rad: Vec<f64>,
    /// Per frame: whether `c_1, c_2, c_3` were observed.
    pub observed: Vec<[bool; 3]>,
    /// Per frame: `c_1, c_2, c_3` from the blob stage (m).
    pub blobs: Vec<[Option<Point3<f64>>; 3]>,
    /// Per frame: the distance of each observed `c_i` from the true `f_i(s)` (m).
    pub blob_errors_m: Vec<[Option<f64>; 3]>,
    /// Per frame: the estimate (the weighted mean configuration).
    pub estimates: Vec<Vec<f64>>,
    /// Frames to initialise (`None`: never).
    pub init_frames: Option<usize>,
    /// Lost frames after initialisation.
    pub frames_lost: usize,
    /// Stage timings.
    pub timings: Timings,
    /// RMS landmark residual of the retargeting (recorded clips; m).
    pub retarget_rms_m: Option<f64>,
}

impl SequenceResult {
    /// The frames the summaries use: after initialisation, or all.
    pub fn summary_frames(&self) -> std::ops::Range<usize> {
        self.init_frames.unwrap_or(0).min(self.frames)..self.frames
    }

    /// Both hands' errors (m) of the summary frames ([`SequenceResult::summary_frames`]).
    pub fn hand_errors(&self) -> Vec<f64> {
        self.entity_errors_m
            .get(self.summary_frames())
            .unwrap_or(&[])
            .iter()
            .flat_map(|f| [f[0], f[1]])
            .collect()
    }

    /// Mean, median and 95th percentile of the hand errors (both hands; m).
    pub fn hand_error_summary(&self) -> (f64, f64, f64) {
        summary(&mut self.hand_errors())
    }

    /// Median head error (m).
    pub fn head_error_median(&self) -> f64 {
        let mut e: Vec<f64> = self.entity_errors_m[self.summary_frames()]
            .iter()
            .map(|f| f[2])
            .collect();
        summary(&mut e).1
    }

    /// Median of the per-frame joint errors (rad).
    pub fn joint_error_median(&self) -> f64 {
        let mut e = self.joint_errors_rad[self.summary_frames()].to_vec();
        summary(&mut e).1
    }
}

/// Mean, median and 95th percentile of `e` (sorted in place); the `p`-quantile is the
/// element at `round((n − 1) p)` of the sorted values. NaN for no values.
pub fn summary(e: &mut [f64]) -> (f64, f64, f64) {
    if e.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    e.sort_by(f64::total_cmp);
    let q = |p: f64| e[((e.len() - 1) as f64 * p).round() as usize];
    (e.iter().sum::<f64>() / e.len() as f64, q(0.5), q(0.95))
}

/// Everything the evaluation measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalOutput {
    /// Per sequence, in [`sequences`] order.
    pub sequences: Vec<SequenceResult>,
    /// Settings.
    pub config: EvalConfig,
    /// Wall time (s).
    pub eval_s: f64,
}

/// The arm joints whose errors are reported.
const ARM_JOINTS: [&str; 8] = [
    "l_shoulder_flex",
    "l_shoulder_abd",
    "l_shoulder_rot",
    "l_elbow_flex",
    "r_shoulder_flex",
    "r_shoulder_abd",
    "r_shoulder_rot",
    "r_elbow_flex",
];

/// The configurations of a sequence.
fn motion(
    body: &UpperBody,
    spec: &SequenceSpec,
    frames: usize,
    rate_hz: f64,
    seed: u64,
) -> Result<(Vec<Vec<f64>>, Option<f64>)> {
    match spec.drive {
        Drive::Scripted(m) => {
            let mut rng = item_rng(seed, 1);
            Ok((
                scripted_motion(body, m, &spec.placement, frames, rate_hz, &mut rng)?,
                None,
            ))
        }
        Drive::Recorded(m) => {
            let (mut qs, rms) =
                recorded_motion_at_speed(body, m, &spec.placement, rate_hz, spec.speed)?;
            qs.truncate(frames);
            Ok((qs, Some(rms)))
        }
    }
}

/// One frame of a prepared sequence: what the filter sees, and the truth.
#[derive(Debug, Clone)]
pub struct PreparedFrame {
    /// The rendered configuration (the ground truth).
    pub truth: Vec<f64>,
    /// The spread gradient maps of the left and right images.
    pub gradient: [FloatImage; 2],
    /// The foreground (shirt) masks of the left and right images (255 = foreground),
    /// for the region cue.
    pub foreground: [GrayImage; 2],
    /// The skin masks of the left and right images (255 = skin), for the blob stage.
    pub skin: [GrayImage; 2],
    /// The left camera's image, if kept ([`prepare_sequence`]).
    pub left_image: Option<RgbImage>,
}

/// A sequence rendered and run through the image pipeline once, so that several
/// filters (settings, cue ablations, thread counts) can track the same images; the blob
/// stage runs with the filter ([`track_prepared`]), which may feed it back.
#[derive(Debug, Clone)]
pub struct PreparedSequence {
    /// Name.
    pub name: &'static str,
    /// The frames.
    pub frames: Vec<PreparedFrame>,
    /// The two cameras.
    pub views: [CameraView; 2],
    /// The stereo rig (for the blob stage).
    pub rig: StereoRig,
    /// Image size `(width, height)`.
    pub size: (usize, usize),
    /// Where the person starts (the filter's prior is centred there).
    pub placement: Placement,
    /// Time of the image pipeline's stages.
    pub timings: Timings,
    /// RMS landmark residual of the retargeting (recorded clips; m).
    pub retarget_rms_m: Option<f64>,
}

/// Renders a sequence and runs the image pipeline (§IV) and the blob stage on every
/// frame; `keep_images` keeps the left images (for overlays).
///
/// # Errors
/// Component errors; [`Error::Empty`] for a sequence without frames.
pub fn prepare_sequence(
    body: &UpperBody,
    spec: &SequenceSpec,
    config: &EvalConfig,
    seed: u64,
    keep_images: bool,
) -> Result<PreparedSequence> {
    let (qs, retarget_rms_m) = motion(body, spec, config.frames, config.sim.rate_hz, seed)?;
    if qs.is_empty() {
        return Err(Error::Empty {
            what: "sequence frames",
        });
    }
    let mut sim = Simulator::new(body, config.sim.clone(), spec.room, item_seed(seed, 2))?;
    let rig = sim.rig().clone();
    let views = [
        CameraView::new(rig.left(), 0.1)?,
        CameraView::new(rig.right(), 0.1)?,
    ];
    let mut pipes = [
        Pipeline::new(PipelineParams::default())?,
        Pipeline::new(PipelineParams::default())?,
    ];
    let (w, h) = (config.sim.width as usize, config.sim.height as usize);
    let (mut left, mut right) = (RgbImage::default(), RgbImage::default());
    let mut timings = Timings::default();
    let mut frames = Vec::with_capacity(qs.len());
    for (k, q) in qs.into_iter().enumerate() {
        sim.render(&q, k as u64, &mut left, &mut right)?;
        let t = Instant::now();
        let [pipe_l, pipe_r] = &mut pipes;
        let (done_l, done_r) = rayon::join(|| pipe_l.process(&left), || pipe_r.process(&right));
        done_l?;
        done_r?;
        timings.pipeline_wall_s += t.elapsed().as_secs_f64();
        for pipe in &pipes {
            timings.pipeline.add(&pipe.timings());
        }
        timings.frames += 1;
        frames.push(PreparedFrame {
            truth: q,
            gradient: [
                pipes[0].gradient_map().clone(),
                pipes[1].gradient_map().clone(),
            ],
            foreground: [pipes[0].foreground().clone(), pipes[1].foreground().clone()],
            skin: [pipes[0].skin().clone(), pipes[1].skin().clone()],
            left_image: keep_images.then(|| left.clone()),
        });
    }
    Ok(PreparedSequence {
        name: spec.name,
        frames,
        views,
        rig,
        size: (w, h),
        placement: spec.placement,
        timings,
        retarget_rms_m,
    })
}

/// Tracks a prepared sequence from an automatic initialisation with the given filter
/// settings (the prior's base centre is moved to the sequence's placement) and scores
/// it: per frame the blob stage on the skin masks (given the parts' expected positions
/// from the last estimate if [`EvalConfig::blob_feedback`]), then one filter step. The
/// result's timings are the preparation's pipeline times plus this run's blob and filter
/// times.
///
/// # Errors
/// Component errors.
pub fn track_prepared(
    body: &UpperBody,
    seq: &PreparedSequence,
    config: &EvalConfig,
    filter_params: &FilterParams,
    seed: u64,
) -> Result<SequenceResult> {
    let mut params = filter_params.clone();
    // The prior: around where the person is expected (the protocol's placement), as a
    // robot would look for a person in front of it; not the true first pose.
    let p = seq.placement.pelvis;
    params.prior.base_centre = Point3::new(p[0], p[1], p[2]);
    let mut step = FrameStep::new(
        body.clone(),
        seq.rig.clone(),
        params,
        config.blobs,
        config.blob_feedback,
        item_seed(seed, 3),
    )?;
    let arm: Vec<usize> = ARM_JOINTS
        .iter()
        .map(|j| body.model().dof_index(j))
        .collect::<std::result::Result<_, _>>()?;
    let mut ws = body.new_workspace();
    let mut timings = seq.timings;
    timings.filter_s = 0.0;
    timings.blobs_s = 0.0;
    let n = seq.frames.len();
    let (mut entity_errors_m, mut joint_errors_rad, mut observed) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    let (mut blob_errors_m, mut estimates) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut blob_points = Vec::with_capacity(n);
    for frame in &seq.frames {
        let out = step.step(
            &seq.views,
            [&frame.gradient[0], &frame.gradient[1]],
            [&frame.foreground[0], &frame.foreground[1]],
            [&frame.skin[0], &frame.skin[1]],
            seq.size,
        )?;
        timings.blobs_s += out.blobs_s;
        timings.filter_s += out.filter_s;
        let q = &frame.truth;
        body.pose(q, &mut ws)?;
        let truth = body.entities(&ws)?;
        let got = out.entities;
        let c = out.blobs;
        entity_errors_m.push([0, 1, 2].map(|i| (got[i] - truth[i]).norm()));
        let mut je: Vec<f64> = arm
            .iter()
            .map(|&j| (out.estimate.mean[j] - q[j]).abs())
            .collect();
        joint_errors_rad.push(summary(&mut je).1);
        observed.push(c.map(|p| p.is_some()));
        blob_points.push(c);
        blob_errors_m.push([0, 1, 2].map(|i| c[i].map(|p| (p - truth[i]).norm())));
        estimates.push(out.estimate.mean);
    }
    let ok: Vec<bool> = entity_errors_m
        .iter()
        .map(|e| e.iter().all(|&v| v <= config.init_threshold_m))
        .collect();
    let init_frames = (0..n).find(|&k| k + 5 <= n && ok[k..k + 5].iter().all(|&b| b));
    let frames_lost = entity_errors_m[init_frames.unwrap_or(0)..]
        .iter()
        .filter(|e| e[0].max(e[1]) > config.lost_threshold_m)
        .count();
    Ok(SequenceResult {
        name: seq.name,
        frames: n,
        entity_errors_m,
        joint_errors_rad,
        observed,
        blobs: blob_points,
        blob_errors_m,
        estimates,
        init_frames,
        frames_lost,
        timings,
        retarget_rms_m: seq.retarget_rms_m,
    })
}

/// Runs one sequence with the given filter settings: [`prepare_sequence`] then
/// [`track_prepared`].
///
/// # Errors
/// Component errors.
pub fn run_sequence(
    body: &UpperBody,
    spec: &SequenceSpec,
    config: &EvalConfig,
    filter_params: &FilterParams,
    seed: u64,
) -> Result<SequenceResult> {
    let seq = prepare_sequence(body, spec, config, seed, false)?;
    track_prepared(body, &seq, config, filter_params, seed)
}

/// Runs the protocol on every sequence.
///
/// # Errors
/// Component errors.
pub fn run(config: &EvalConfig) -> Result<EvalOutput> {
    let start = Instant::now();
    let body = UpperBody::paper()?;
    let mut sequences_out = Vec::new();
    for (k, spec) in sequences().iter().enumerate() {
        sequences_out.push(run_sequence(
            &body,
            spec,
            config,
            &config.filter,
            item_seed(SEED, k as u64),
        )?);
    }
    Ok(EvalOutput {
        sequences: sequences_out,
        config: config.clone(),
        eval_s: start.elapsed().as_secs_f64(),
    })
}
