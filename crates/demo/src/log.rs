//! Step 5: one MCAP file of the whole run (oac-core's `mcap_io`, JSON messages with
//! JSON schemas), for MCAP viewers (Foxglove, Lichtblick; Rerun reads MCAP too).
//!
//! | topic | schema | what |
//! |---|---|---|
//! | `/camera/left/image`, `/camera/right/image` | `foxglove.RawImage` (`rgb8`) | the cameras' images, every [`McapLog::new`]`(…, image_every)`-th frame |
//! | `/tracked/skeleton` | `oac.MarkerFrame` | the tracker model's points (joints, hands, head; world, m) |
//! | `/tracked/joint_states` | `oac.TrajectorySample` | the tracker's configuration (channel names: its DOF) |
//! | `/tracked/arm` | `oac.MarkerFrame` | the tracked right elbow, wrist and palm, and their truth (`true_*`) |
//! | `/recognition/score` | `oac.TrajectorySample` | per frame: log-likelihood ratio per frame, recognised `u`, `v` |
//! | `/detections` | `oac_demo.Detection` | each detection when reported: frames, recovered `(u, v)` and table point |
//! | `/truth/events` | `oac_demo.PointingTruth` | each pointing movement at its rest frame: table point, frames |
//! | `/robot/joint_states` | `oac.TrajectorySample` | the robot arm's 7 joints per frame (channel names: its joints) |
//! | `/robot/palm` | `oac.MarkerFrame` | the robot's palm and its current goal (world, m) |
//!
//! Time stamps are the frame times (`k / rate` s from the file's origin).

use crate::error::Result;
use crate::pipeline::{DemoRun, FrameRecord};
use crate::robot::ReachLibrary;
use mocap_pf::RgbImage;
use nalgebra::Point3;
use oac_core::{MarkerSet, McapWriter, Trajectory};
use robot_model::Model;
use serde::Serialize;
use std::path::Path;

/// The JSON schema of `foxglove.RawImage` (Foxglove's published schema, abridged to the
/// fields written).
const RAW_IMAGE_SCHEMA: &str = r#"{"title":"foxglove.RawImage","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},"frame_id":{"type":"string"},"width":{"type":"integer"},"height":{"type":"integer"},"encoding":{"type":"string"},"step":{"type":"integer"},"data":{"type":"string","contentEncoding":"base64"}}}"#;

/// The JSON schema of a detection message.
const DETECTION_SCHEMA: &str = r#"{"title":"oac_demo.Detection","type":"object","properties":{"first_frame":{"type":"integer"},"best_frame":{"type":"integer"},"report_frame":{"type":"integer"},"table_uv":{"type":"array","items":{"type":"number"}},"table_point":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"log_ratio_per_frame":{"type":"number"}}}"#;

/// The JSON schema of a pointing movement's truth.
const TRUTH_SCHEMA: &str = r#"{"title":"oac_demo.PointingTruth","type":"object","properties":{"table_uv":{"type":"array","items":{"type":"number"}},"table_point":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"start_frame":{"type":"integer"},"rest_frame":{"type":"integer"},"end_frame":{"type":"integer"}}}"#;

#[derive(Serialize)]
struct Stamp {
    sec: u64,
    nsec: u32,
}

#[derive(Serialize)]
struct RawImage {
    timestamp: Stamp,
    frame_id: &'static str,
    width: usize,
    height: usize,
    encoding: &'static str,
    step: usize,
    data: String,
}

#[derive(Serialize)]
struct Vec3Message {
    x: f64,
    y: f64,
    z: f64,
}

impl From<&Point3<f64>> for Vec3Message {
    fn from(p: &Point3<f64>) -> Self {
        Self {
            x: p.x,
            y: p.y,
            z: p.z,
        }
    }
}

#[derive(Serialize)]
struct DetectionMessage {
    first_frame: usize,
    best_frame: usize,
    report_frame: usize,
    table_uv: [f64; 2],
    table_point: Vec3Message,
    log_ratio_per_frame: f64,
}

#[derive(Serialize)]
struct TruthMessage {
    table_uv: [f64; 2],
    table_point: Vec3Message,
    start_frame: usize,
    rest_frame: usize,
    end_frame: usize,
}

/// Standard base64 (RFC 4648, with padding) of `bytes`.
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for (i, shift) in [18, 12, 6, 0].into_iter().enumerate() {
            if i <= chunk.len() {
                out.push(char::from(ALPHABET[((n >> shift) & 63) as usize]));
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Collects a run frame by frame ([`McapLog::record`], from [`crate::Demo::run`]'s
/// observer) and writes the file at the end ([`McapLog::write`]).
#[derive(Debug)]
pub struct McapLog {
    rate_hz: f64,
    image_every: usize,
    tracker: Model,
    tracker_state: robot_model::State,
    left: Vec<(f64, RawImage)>,
    right: Vec<(f64, RawImage)>,
    skeleton: MarkerSet,
    arm: MarkerSet,
}

impl std::fmt::Debug for RawImage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "RawImage({}×{})", self.width, self.height)
    }
}

impl McapLog {
    /// A log of a run at `rate_hz` whose tracker model is `tracker` (e.g.
    /// `mocap_pf::UpperBody::paper()`'s), keeping every `image_every`-th pair of images
    /// (at least 1; raw RGB in JSON is large: 0.6 MB per pair at 320 × 240).
    ///
    /// # Errors
    /// Core errors for a model without points.
    pub fn new(tracker: &Model, rate_hz: f64, image_every: usize) -> Result<Self> {
        let names: Vec<String> = tracker.points().iter().map(|p| p.name.clone()).collect();
        Ok(Self {
            rate_hz,
            image_every: image_every.max(1),
            tracker_state: tracker.new_state(),
            tracker: tracker.clone(),
            left: Vec::new(),
            right: Vec::new(),
            skeleton: MarkerSet::new(names)?,
            arm: MarkerSet::new(
                [
                    "elbow",
                    "wrist",
                    "palm",
                    "true_elbow",
                    "true_wrist",
                    "true_palm",
                ]
                .map(String::from)
                .to_vec(),
            )?,
        })
    }

    fn image(t: f64, frame_id: &'static str, image: &RgbImage) -> RawImage {
        let (width, height) = image.dimensions();
        RawImage {
            timestamp: Stamp {
                sec: t.floor() as u64,
                nsec: ((t - t.floor()) * 1e9).round().min(999_999_999.0) as u32,
            },
            frame_id,
            width,
            height,
            encoding: "rgb8",
            step: 3 * width,
            data: base64(image.as_slice()),
        }
    }

    /// Records one frame.
    ///
    /// # Errors
    /// Kinematics errors of the tracker model; core errors.
    pub fn record(&mut self, frame: &FrameRecord<'_>) -> Result<()> {
        let t = frame.frame as f64 / self.rate_hz;
        if frame.frame.is_multiple_of(self.image_every) {
            self.left
                .push((t, Self::image(t, "camera_left", frame.left)));
            self.right
                .push((t, Self::image(t, "camera_right", frame.right)));
        }
        self.tracker
            .forward(&frame.output.estimate.mean, &mut self.tracker_state)?;
        let points: Vec<Option<Point3<f64>>> = (0..self.tracker.points().len())
            .map(|i| self.tracker.point_position(&self.tracker_state, i).ok())
            .collect();
        self.skeleton.push_frame(t, &points)?;
        let a = frame.tracked;
        self.arm.push_frame(
            t,
            &[
                Some(a.elbow),
                Some(a.wrist),
                Some(a.palm),
                Some(a.true_elbow),
                Some(a.true_wrist),
                Some(a.true_palm),
            ],
        )?;
        Ok(())
    }

    /// Writes everything to `path` (atomically: the file appears when complete).
    ///
    /// # Errors
    /// I/O and encoding errors; kinematics errors of the robot.
    pub fn write(self, run: &DemoRun, library: &ReachLibrary, path: &Path) -> Result<()> {
        let mut w = McapWriter::create(path)?;
        w.write_messages(
            "/camera/left/image",
            "foxglove.RawImage",
            RAW_IMAGE_SCHEMA,
            &self.left,
        )?;
        w.write_messages(
            "/camera/right/image",
            "foxglove.RawImage",
            RAW_IMAGE_SCHEMA,
            &self.right,
        )?;
        w.write_markers("/tracked/skeleton", &self.skeleton)?;
        w.write_markers("/tracked/arm", &self.arm)?;
        let times: Vec<f64> = (0..run.scene.len())
            .map(|k| k as f64 / self.rate_hz)
            .collect();
        let dof_names = self.tracker.dof_names();
        let estimates = Trajectory::from_samples(times.clone(), &run.estimates)?;
        w.write_trajectory("/tracked/joint_states", &estimates, Some(&dof_names))?;
        let (score_times, scores): (Vec<f64>, Vec<[f64; 3]>) = run
            .scores
            .iter()
            .enumerate()
            .filter_map(|(k, s)| {
                s.map(|s| {
                    (
                        times[k],
                        [
                            s.log_ratio_per_frame(run.window),
                            s.recognition.u,
                            s.recognition.v,
                        ],
                    )
                })
            })
            .unzip();
        if !scores.is_empty() {
            let s = Trajectory::from_samples(score_times, &scores)?;
            w.write_trajectory(
                "/recognition/score",
                &s,
                Some(&["log_ratio_per_frame", "u", "v"]),
            )?;
        }
        let detections: Vec<(f64, DetectionMessage)> = run
            .detections
            .iter()
            .map(|d| {
                (
                    d.report_frame as f64 / self.rate_hz,
                    DetectionMessage {
                        first_frame: d.first_frame,
                        best_frame: d.best_frame,
                        report_frame: d.report_frame,
                        table_uv: d.table_uv,
                        table_point: (&d.table_point).into(),
                        log_ratio_per_frame: d.log_ratio_per_frame,
                    },
                )
            })
            .collect();
        w.write_messages(
            "/detections",
            "oac_demo.Detection",
            DETECTION_SCHEMA,
            &detections,
        )?;
        let truth: Vec<(f64, TruthMessage)> = run
            .scene
            .events
            .iter()
            .map(|e| {
                (
                    e.rest_frame as f64 / self.rate_hz,
                    TruthMessage {
                        table_uv: e.table_uv,
                        table_point: (&e.table_point).into(),
                        start_frame: e.start_frame,
                        rest_frame: e.rest_frame,
                        end_frame: e.end_frame,
                    },
                )
            })
            .collect();
        w.write_messages(
            "/truth/events",
            "oac_demo.PointingTruth",
            TRUTH_SCHEMA,
            &truth,
        )?;
        let joints = run.robot_joints(library.params().home);
        let robot = Trajectory::from_samples(times.clone(), &joints)?;
        let names = library.joint_names();
        w.write_trajectory("/robot/joint_states", &robot, Some(&names))?;
        let mut palm = MarkerSet::new(vec!["palm".into(), "goal".into()])?;
        let mut goal: Option<Point3<f64>> = None;
        for (k, q) in joints.iter().enumerate() {
            if let Some(m) = run.moves.iter().rev().find(|m| m.start_frame <= k) {
                goal = Some(crate::robot::grasp_point(library.params(), m.goal));
            }
            palm.push_frame(times[k], &[Some(library.palm_position(q)?), goal])?;
        }
        w.write_markers("/robot/palm", &palm)?;
        w.finish()?;
        Ok(())
    }
}
