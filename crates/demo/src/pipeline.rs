//! The whole pipeline online, frame by frame, and its outcome against the scene's
//! truth.
//!
//! [`Demo::run`] renders each frame of a [`Scene`] (the cameras), tracks it
//! ([`crate::track`]), recognises the window of the last tracked frames
//! ([`PointingRecognizer::score_at`]) and feeds the run logic ([`Detector`]). When a
//! detection closes, the robot plans its reach to the recovered table position
//! ([`ReachLibrary::plan`]; a position outside the library's region is clamped into
//! it, [`ROBOT_REGION`]) and executes it from the next frame on (a reach planned while
//! the arm still moves waits for it). Nothing downstream of the cameras sees the truth;
//! it is used only by [`match_detections`] for the report.
//!
//! **Matching** ([`match_detections`]): a detection belongs to the pointing movement
//! whose frames its first window overlaps (its first frame lies in
//! `[start_frame, end_frame + history − 1]`); the first detection of a movement is its
//! detection, and every other one (in no movement, or a second in the same) is a false
//! detection.

use crate::error::{Error, Result};
use crate::recognize::RecognizerParams;
use crate::recognize::{
    tracked_features, Detection, Detector, Features, PointingRecognizer, WindowScore,
};
use crate::robot::{Reach, ReachLibrary, RobotParams};
use crate::scene::{generator_params, EventTruth, PointingEvent, Scene, SceneParams};
use crate::track::{track_scene, TrackedFrame, TrackerSetup};
use mocap_pf::{FrameOutput, RgbImage};
use phmm::dataset::Generator;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The table region the robot's reach library covers (world x range, y range; m),
/// the pointed-at region and a 5 cm margin (see [`crate::robot::RobotParams`]).
pub const ROBOT_REGION: ([f64; 2], [f64; 2]) = ([1.85, 2.20], [-0.25, 0.55]);

/// The goals of the robot's example movements: a grid of `spacing_m` over
/// [`ROBOT_REGION`].
///
/// # Errors
/// [`Error::InvalidParameter`] unless `spacing_m` is finite, positive and at most the
/// region's smaller side.
pub fn goal_grid(spacing_m: f64) -> Result<Vec<[f64; 2]>> {
    let ([x0, x1], [y0, y1]) = ROBOT_REGION;
    if !(spacing_m.is_finite() && spacing_m > 0.0 && spacing_m <= (x1 - x0).min(y1 - y0)) {
        return Err(Error::InvalidParameter {
            name: "spacing_m",
            value: spacing_m,
            reason: "must be finite, positive and at most the region's smaller side",
        });
    }
    let nx = ((x1 - x0) / spacing_m).round() as usize + 1;
    let ny = ((y1 - y0) / spacing_m).round() as usize + 1;
    Ok((0..nx)
        .flat_map(|i| {
            (0..ny).map(move |j| {
                [
                    x0 + (x1 - x0) * i as f64 / (nx - 1) as f64,
                    y0 + (y1 - y0) * j as f64 / (ny - 1) as f64,
                ]
            })
        })
        .collect())
}

/// One movement of the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotMove {
    /// Index of the detection it answers (in [`DemoRun::detections`]).
    pub detection: usize,
    /// Frame at which the arm starts moving.
    pub start_frame: usize,
    /// The goal it was planned for (the recovered position, clamped into
    /// [`ROBOT_REGION`]; world x, y in m).
    pub goal: [f64; 2],
    /// Whether the recovered position had to be clamped.
    pub clamped: bool,
    /// The synthesised reach (sampled at the frame rate); its `error_m` is the final
    /// palm's distance from the goal's grasp point.
    pub reach: Reach,
}

/// The outcome of one pointing movement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EventOutcome {
    /// The truth.
    pub truth: EventTruth,
    /// Index of its detection in the run's detections, if detected.
    pub detection: Option<usize>,
    /// Distance of the recovered table point from the true one (m).
    pub position_err_m: Option<f64>,
    /// Frames from the hand's coming to rest to the detection's report (when the robot
    /// is told; negative: before).
    pub delay_frames: Option<i64>,
}

/// The detections matched against the scene's events (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Per event.
    pub events: Vec<EventOutcome>,
    /// Indices of the false detections.
    pub false_detections: Vec<usize>,
}

impl Outcome {
    /// Fraction of the events detected.
    pub fn detected_rate(&self) -> f64 {
        let n = self.events.iter().filter(|e| e.detection.is_some()).count();
        n as f64 / self.events.len().max(1) as f64
    }

    /// Mean position error of the detected events (m; `None` if none was).
    pub fn position_err_mean_m(&self) -> Option<f64> {
        mean(self.events.iter().filter_map(|e| e.position_err_m))
    }

    /// Mean detection delay of the detected events (frames).
    pub fn delay_mean_frames(&self) -> Option<f64> {
        mean(
            self.events
                .iter()
                .filter_map(|e| e.delay_frames.map(|d| d as f64)),
        )
    }
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| sum / n as f64)
}

/// Matches `detections` with the events of `scene` (module docs); `history` is the
/// recogniser's ([`PointingRecognizer::history`]).
pub fn match_detections(scene: &Scene, detections: &[Detection], history: usize) -> Outcome {
    let mut events: Vec<EventOutcome> = scene
        .events
        .iter()
        .map(|e| EventOutcome {
            truth: *e,
            detection: None,
            position_err_m: None,
            delay_frames: None,
        })
        .collect();
    let mut false_detections = Vec::new();
    for (i, d) in detections.iter().enumerate() {
        let owner = events.iter_mut().find(|e| {
            (e.truth.start_frame..e.truth.end_frame + history.max(1)).contains(&d.first_frame)
        });
        match owner {
            Some(e) if e.detection.is_none() => {
                e.detection = Some(i);
                e.position_err_m = Some((d.table_point - e.truth.table_point).norm());
                e.delay_frames = Some(d.report_frame as i64 - e.truth.rest_frame as i64);
            }
            _ => false_detections.push(i),
        }
    }
    Outcome {
        events,
        false_detections,
    }
}

/// Everything one frame produced, for [`Demo::run`]'s observer (e.g. an MCAP log).
#[derive(Debug)]
pub struct FrameRecord<'a> {
    /// Frame index.
    pub frame: usize,
    /// The left camera's image.
    pub left: &'a RgbImage,
    /// The right camera's image.
    pub right: &'a RgbImage,
    /// The tracker's output.
    pub output: &'a FrameOutput,
    /// The tracked elbow, wrist and palm (and their truth).
    pub tracked: &'a TrackedFrame,
    /// The recogniser's score of the window ending here.
    pub score: Option<&'a WindowScore>,
    /// The detection reported at this frame, if any, and the robot's reach for it.
    pub reported: Option<(&'a Detection, &'a RobotMove)>,
}

/// A whole run.
#[derive(Debug, Clone)]
pub struct DemoRun {
    /// The scene (with its truth).
    pub scene: Scene,
    /// Per frame, the tracked elbow, wrist and palm and their truth.
    pub tracked: Vec<TrackedFrame>,
    /// Per frame, the tracker's configuration estimate.
    pub estimates: Vec<Vec<f64>>,
    /// Per frame, the recogniser's score.
    pub scores: Vec<Option<WindowScore>>,
    /// The recogniser's window (frames; the scores' ratios are per window frame).
    pub window: usize,
    /// The detections, in order.
    pub detections: Vec<Detection>,
    /// The robot's movements, one per detection (in order).
    pub moves: Vec<RobotMove>,
    /// The detections matched with the truth.
    pub outcome: Outcome,
    /// Wall time of tracking (s).
    pub track_s: f64,
    /// Wall time of recognition and detection (s).
    pub recognise_s: f64,
    /// Wall time of the robot's planning (s).
    pub plan_s: f64,
    /// Wall time of rendering (s; the cameras' part, not the pipeline's).
    pub render_s: f64,
}

impl DemoRun {
    /// Frames per second of the pipeline: tracking, recognition and planning, not the
    /// rendering.
    pub fn pipeline_fps(&self) -> f64 {
        self.scene.len() as f64 / (self.track_s + self.recognise_s + self.plan_s)
    }

    /// The robot's arm joints at every frame (rad): home until the first move, then
    /// each move's samples, holding its last until the next.
    pub fn robot_joints(&self, home: [f64; 7]) -> Vec<[f64; 7]> {
        let mut q = home;
        let mut out = Vec::with_capacity(self.scene.len());
        let mut moves = self.moves.iter().peekable();
        let mut current: Option<&RobotMove> = None;
        for k in 0..self.scene.len() {
            if moves.peek().is_some_and(|m| m.start_frame == k) {
                current = moves.next();
            }
            if let Some(m) = current {
                if let Some(s) = m.reach.joints.get(k - m.start_frame) {
                    q = *s;
                }
            }
            out.push(q);
        }
        out
    }

    /// Mean final-palm distance of the robot's moves from their goals (m).
    pub fn robot_reach_err_mean_m(&self) -> Option<f64> {
        mean(self.moves.iter().map(|m| m.reach.error_m))
    }
}

/// What [`Demo::train`] builds.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoConfig {
    /// The scenes.
    pub scene: SceneParams,
    /// The cameras, the room and the tracker.
    pub tracker: TrackerSetup,
    /// The recogniser.
    pub recognizer: RecognizerParams,
    /// The robot.
    pub robot: RobotParams,
    /// Spacing of the robot's example goals ([`goal_grid`], m).
    pub reach_spacing_m: f64,
    /// Interior knots of the example movements' splines.
    pub interior_knots: usize,
    /// Seed of the recogniser's training scene.
    pub training_seed: u64,
}

impl Default for DemoConfig {
    /// The modules' defaults (the tracker's for the default scene); example goals every 5 cm (136 examples), 8 interior
    /// knots; training seed 5 (the recogniser's settings were chosen on scenes 11–15).
    fn default() -> Self {
        let scene = SceneParams::default();
        Self {
            scene,
            tracker: TrackerSetup::new(&scene),
            recognizer: RecognizerParams::default(),
            robot: RobotParams::default(),
            reach_spacing_m: 0.05,
            interior_knots: 8,
            training_seed: 5,
        }
    }
}

/// The trained pipeline.
#[derive(Debug)]
pub struct Demo {
    generator: Generator,
    scene_params: SceneParams,
    setup: TrackerSetup,
    recognizer: PointingRecognizer,
    library: ReachLibrary,
}

impl Demo {
    /// Assembles a pipeline from its parts; `generator` makes the scenes' movements
    /// (at `scene_params.rate_hz`), `setup` renders and tracks them.
    pub fn new(
        generator: Generator,
        scene_params: SceneParams,
        setup: TrackerSetup,
        recognizer: PointingRecognizer,
        library: ReachLibrary,
    ) -> Self {
        Self {
            generator,
            scene_params,
            setup,
            recognizer,
            library,
        }
    }

    /// Trains the pipeline of `config`: the recogniser on its tracked training scene
    /// ([`PointingRecognizer::train_tracked`]; this renders and tracks 54 pointing
    /// movements with the default settings, about two minutes on two cores) and the
    /// robot's reach library.
    ///
    /// # Errors
    /// As the parts'.
    pub fn train(config: &DemoConfig) -> Result<Self> {
        let generator = Generator::new(generator_params())?;
        let setup = config.tracker.clone();
        let recognizer = PointingRecognizer::train_tracked(
            &generator,
            &config.scene,
            &setup,
            &config.recognizer,
            config.training_seed,
        )?;
        let library = ReachLibrary::train(
            &config.robot,
            &goal_grid(config.reach_spacing_m)?,
            config.interior_knots,
        )?;
        Ok(Self::new(
            generator,
            config.scene,
            setup,
            recognizer,
            library,
        ))
    }

    /// The generator of the scenes' movements.
    pub fn generator(&self) -> &Generator {
        &self.generator
    }

    /// The scenes' settings.
    pub fn scene_params(&self) -> &SceneParams {
        &self.scene_params
    }

    /// The cameras and the tracker.
    pub fn setup(&self) -> &TrackerSetup {
        &self.setup
    }

    /// The recogniser.
    pub fn recognizer(&self) -> &PointingRecognizer {
        &self.recognizer
    }

    /// The robot's reach library.
    pub fn library(&self) -> &ReachLibrary {
        &self.library
    }

    /// Builds the scene of `events` (its sway from `seed`), renders and tracks it
    /// (from `seed`), recognises, detects and plans the robot's reaches online (module
    /// docs); `observe` sees every frame.
    ///
    /// # Errors
    /// Scene, tracking, recognition and planning errors; whatever `observe` returns.
    pub fn run<F>(&self, events: &[PointingEvent], seed: u64, mut observe: F) -> Result<DemoRun>
    where
        F: FnMut(&FrameRecord<'_>) -> Result<()>,
    {
        let scene = Scene::build(&self.generator, events, &self.scene_params, seed)?;
        let rate = self.scene_params.rate_hz;
        let mut features: Vec<Features> = Vec::with_capacity(scene.len());
        let mut scores: Vec<Option<WindowScore>> = Vec::with_capacity(scene.len());
        let mut detections: Vec<Detection> = Vec::new();
        let mut moves: Vec<RobotMove> = Vec::new();
        let mut detector = Detector::default();
        let (mut recognise_s, mut plan_s) = (0.0, 0.0);
        let recognizer = &self.recognizer;
        let library = &self.library;
        let tracked = track_scene(
            &scene,
            self.generator.model(),
            &self.setup,
            seed,
            |k, left, right, output, frame| {
                let t = Instant::now();
                features.push(tracked_features(frame, recognizer.params().hand));
                let score = recognizer.score_at(&features, k)?;
                let closed = detector.push(recognizer, k, score.as_ref());
                scores.push(score);
                recognise_s += t.elapsed().as_secs_f64();
                let mut reported = None;
                if let Some(d) = closed {
                    let t = Instant::now();
                    let ([x0, x1], [y0, y1]) = ROBOT_REGION;
                    let goal = [d.table_point.x.clamp(x0, x1), d.table_point.y.clamp(y0, y1)];
                    let reach = library.plan(goal, rate)?;
                    let free = moves
                        .last()
                        .map_or(0, |m| m.start_frame + m.reach.joints.len());
                    moves.push(RobotMove {
                        detection: detections.len(),
                        start_frame: (k + 1).max(free),
                        goal,
                        clamped: goal != [d.table_point.x, d.table_point.y],
                        reach,
                    });
                    detections.push(d);
                    plan_s += t.elapsed().as_secs_f64();
                    reported = detections.last().zip(moves.last());
                }
                observe(&FrameRecord {
                    frame: k,
                    left,
                    right,
                    output,
                    tracked: frame,
                    score: scores.last().and_then(Option::as_ref),
                    reported,
                })
            },
        )?;
        if let Some(d) = detector.finish(recognizer) {
            // A run still open at the end: reported, but the scene ends before the robot
            // could move.
            detections.push(d);
        }
        let outcome = match_detections(&scene, &detections, recognizer.history());
        Ok(DemoRun {
            scene,
            tracked: tracked.frames,
            estimates: tracked.estimates,
            scores,
            window: recognizer.params().window,
            detections,
            moves,
            outcome,
            track_s: tracked.track_s,
            recognise_s,
            plan_s,
            render_s: tracked.render_s,
        })
    }
}
