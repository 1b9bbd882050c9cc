//! Step 3 of the pipeline: online recognition that the person points, and where
//! (paper 02 §5.4: "a PHMM is trained for the last part of pointing movements … the
//! position is estimated as the most likely parameter of the PHMM over a recent time
//! window of the elbow and wrist positions, which is recognized as pointing by simple
//! thresholding"). The design and its calibration: `docs/demo.md`.
//!
//! **Observations** of a frame: the right elbow and hand (world, m) and the hand's
//! displacement `g · (w_t − w_{t−lag})` ([`RecognizerParams::lag`],
//! [`RecognizerParams::displacement_gain`]): 9-D. The hand is the paper's wrist by
//! default; [`HandPoint::Palm`] takes the palm instead, which the tracker gets closer
//! (1–3 cm in the holds, the wrist 7–8 cm: its model locks the wrist joints that the
//! person flexes to point) but which recognises no better (`docs/demo.md`). A window of
//! [`RecognizerParams::window`] frames needs `window + lag` tracked frames
//! ([`PointingRecognizer::history`]).
//!
//! **The PHMM**: pointing movements at a raster of table parameters `(u, v)`
//! ([`RecognizerParams::raster`]², [`RecognizerParams::train_repetitions`] each); from
//! each, the window that ends [`RecognizerParams::hold_frames`] after the hand comes to
//! rest — the last part of the reach. A left-right duration HMM per raster position,
//! aligned by phmm's synchronised training (paper 02 §4.2), makes the exemplar grid;
//! emission variances are floored at [`RecognizerParams::floor_sigma_m`]².
//! [`PointingRecognizer::train_tracked`] takes the movements from a rendered and
//! tracked training scene (what the recogniser will see, the demo's choice);
//! [`PointingRecognizer::train`] from phmm's motion-capture markers.
//!
//! **The idle model**: the absolute likelihood of tracked windows does not tell
//! pointing from idling (the resting hand lies near the pointed-at region, and the
//! tracker's errors lower every likelihood), so the test is a likelihood ratio against
//! a model of idle windows: one diagonal Gaussian of the observations in the idle
//! frames of the training scene, floored the same way.
//!
//! **Online** ([`PointingRecognizer::score_at`], [`Detector`]): from
//! [`RecognizerParams::warmup_frames`] on, the window of the last frames is recognised
//! at every frame (phmm's two-stage maximisation of `ln P(X | λ^{uv})`); a frame counts
//! as pointing when the log-likelihood ratio against the idle model, per window frame,
//! exceeds [`RecognizerParams::threshold`]; [`Detector`] turns runs of such frames into
//! reported detections, whose position is the mean recognised parameter from the run's
//! best frame to its report ([`PositionRule`]), mapped to the table.

use crate::error::{Error, Result};
use crate::scene::{random_events, PointingEvent, Scene, SceneParams};
use crate::track::{track_scene, TrackedFrame, TrackerSetup};
use nalgebra::{Isometry3, Point3};
use oac_core::rng::item_seed;
use phmm::dataset::{Action, Generator};
use phmm::recognize::{ExemplarGrid, RecogParams, Recognition};
use phmm::{train_exemplar_grid, CovarianceKind, Hmm};
use serde::{Deserialize, Serialize};

/// The point of the hand whose track the recogniser observes, with the elbow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum HandPoint {
    /// The wrist (`r_wrist`), as paper 02 §5.4 says ("the elbow and wrist positions",
    /// from motion capture).
    Wrist,
    /// The palm's centre (`r_palm`, mocap-pf's right-hand entity, which its distance
    /// cue ties to the hand's skin blob).
    Palm,
}

impl HandPoint {
    /// The model point's name (`r_wrist` or `r_palm`).
    pub fn point_name(self) -> &'static str {
        match self {
            HandPoint::Wrist => "r_wrist",
            HandPoint::Palm => "r_palm",
        }
    }
}

/// Which frames of a run give a detection's position ([`Detector`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum PositionRule {
    /// The recognised parameter of the run's best frame (the largest ratio).
    BestFrame,
    /// The mean recognised parameter over the frames from the run's best frame to the
    /// report that are above the threshold (a run that ends by falling below it is
    /// reported at that frame, which does not count); the default. The ratio peaks
    /// while the hand still moves (on scenes 11–25 mostly 1–7 frames before the
    /// training windows' alignment: a window of the reach is the least like idling),
    /// and the parameter recognised there lags the hand's arrival; the frames after it
    /// see the arrival.
    #[default]
    FromBestToReport,
}

/// Settings of [`PointingRecognizer`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RecognizerParams {
    /// The hand's point observed with the elbow.
    pub hand: HandPoint,
    /// Window length (frames).
    pub window: usize,
    /// Lag (frames) of the hand's displacement feature `g · (w_t − w_{t−lag})`.
    pub lag: usize,
    /// Gain `g` of the displacement feature (the σ floor applies to it divided by
    /// `g`).
    pub displacement_gain: f64,
    /// The training windows end this many frames after the hand comes to rest.
    pub hold_frames: usize,
    /// A detection is reported once the ratio has not improved for this many frames
    /// (0 acts as 1: the first frame that does not improve reports).
    pub settle_frames: usize,
    /// The frames of a run that give its position (settings saved before this field
    /// existed load with its default).
    #[serde(default)]
    pub position: PositionRule,
    /// No new detection opens for this many frames after a report.
    pub refractory_frames: usize,
    /// Recognition starts at this frame (the tracker converges from its prior
    /// meanwhile; the scene's lead-in is longer).
    pub warmup_frames: usize,
    /// HMM states.
    pub states: usize,
    /// Stay of each state, `[min, max]` frames.
    pub durations: (usize, usize),
    /// Raster positions per table parameter: exemplars at `(i/(n−1), j/(n−1))`.
    pub raster: usize,
    /// Training recordings per raster position.
    pub train_repetitions: usize,
    /// Floor of every emission σ (m).
    pub floor_sigma_m: f64,
    /// A frame is pointing when the window's log-likelihood ratio (PHMM against the idle
    /// model) per frame exceeds this.
    pub threshold: f64,
}

impl Default for RecognizerParams {
    /// The elbow and the wrist; a 12-frame window (0.48 s at 25 Hz: the second half of
    /// the reach) ending 2 frames into the hold; the wrist's displacement over 4 frames
    /// with gain 4; 4 states staying 2–4 frames; 6 recordings per raster position; σ
    /// floor 3 cm; recognition from frame 60 (2.4 s); reports 3 frames after the run's
    /// best, at the mean parameter from the best frame to the report, then 60 frames
    /// (2.4 s) without new detections; threshold 4 per frame.
    ///
    /// Chosen with [`PointingRecognizer::train_tracked`] (seed 5) on five training
    /// scenes of four random events each (seeds 11–15; `cargo run --release -p
    /// oac-demo --example calibrate -- 11 5`), never on the demo's test scene; the
    /// threshold is the midpoint, rounded, of the idle windows' largest ratio per frame
    /// and the movements' smallest peak there (2.7 and 5.2 at the time). After
    /// mocap-pf's later fixes, over the sixty events of scenes 11–25, idle windows
    /// reach 2.3 and the movements peak at 6.3 and more. A shorter refractory time lets
    /// the return of the arm (no model of its own yet) exceed the threshold. The
    /// position rule was chosen on scenes 11–25 (4.3 → 3.9 cm against the best frame's
    /// parameter alone) and checked on scenes 46–55 (3.9 cm, the best frame's 4.4).
    fn default() -> Self {
        Self {
            hand: HandPoint::Wrist,
            window: 12,
            lag: 4,
            displacement_gain: 4.0,
            hold_frames: 2,
            warmup_frames: 60,
            settle_frames: 3,
            position: PositionRule::FromBestToReport,
            refractory_frames: 60,
            states: 4,
            durations: (2, 4),
            raster: 3,
            train_repetitions: 6,
            floor_sigma_m: 0.03,
            threshold: 4.0,
        }
    }
}

impl RecognizerParams {
    /// [`Error::InvalidParameter`] for a window too short for the states, zero
    /// repetitions, a bad stay range, or a non-positive floor.
    pub fn check(&self) -> Result<()> {
        let (d_min, d_max) = self.durations;
        if self.states == 0 || self.window == 0 || self.states * d_min > self.window {
            return Err(Error::InvalidParameter {
                name: "window",
                value: self.window as f64,
                reason: "must hold every state for its shortest stay",
            });
        }
        if d_min == 0 || d_max < d_min {
            return Err(Error::InvalidParameter {
                name: "durations.1",
                value: d_max as f64,
                reason: "stays need 1 <= min <= max",
            });
        }
        if self.lag == 0 {
            return Err(Error::InvalidParameter {
                name: "lag",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if !(self.displacement_gain.is_finite() && self.displacement_gain > 0.0) {
            return Err(Error::InvalidParameter {
                name: "displacement_gain",
                value: self.displacement_gain,
                reason: "must be finite and positive",
            });
        }
        if self.raster < 2 {
            return Err(Error::InvalidParameter {
                name: "raster",
                value: self.raster as f64,
                reason: "needs at least 2 positions per parameter",
            });
        }
        if self.train_repetitions == 0 {
            return Err(Error::InvalidParameter {
                name: "train_repetitions",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if !(self.floor_sigma_m.is_finite() && self.floor_sigma_m > 0.0) {
            return Err(Error::InvalidParameter {
                name: "floor_sigma_m",
                value: self.floor_sigma_m,
                reason: "must be finite and positive",
            });
        }
        if !self.threshold.is_finite() {
            return Err(Error::InvalidParameter {
                name: "threshold",
                value: self.threshold,
                reason: "must be finite",
            });
        }
        Ok(())
    }
}

impl RecognizerParams {
    /// The raster's coordinates of each table parameter: `i / (raster − 1)`.
    pub fn raster_coords(&self) -> Vec<f64> {
        let last = self.raster.saturating_sub(1).max(1) as f64;
        (0..self.raster).map(|i| i as f64 / last).collect()
    }
}

/// One detected pointing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// First frame above the threshold.
    pub first_frame: usize,
    /// Last frame of the run before the report.
    pub last_frame: usize,
    /// Frame at which it was reported ([`Detector`]).
    pub report_frame: usize,
    /// The run's frame of the largest ratio.
    pub best_frame: usize,
    /// The recognised table parameter ([`RecognizerParams::position`]).
    pub table_uv: [f64; 2],
    /// The pointed-at table point (world, m).
    pub table_point: Point3<f64>,
    /// The best frame's log-likelihood ratio per frame (PHMM against the idle model).
    pub log_ratio_per_frame: f64,
}

/// The score of one window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WindowScore {
    /// The PHMM's recognised parameter and its log-likelihood.
    pub recognition: Recognition,
    /// The idle model's log-likelihood of the window.
    pub idle_log_likelihood: f64,
}

impl WindowScore {
    /// `(ln P(X | λ^{uv}) − ln P(X | idle)) / window`.
    pub fn log_ratio_per_frame(&self, window: usize) -> f64 {
        (self.recognition.log_likelihood - self.idle_log_likelihood) / window.max(1) as f64
    }
}

/// The trained recogniser (module docs).
#[derive(Debug, Clone)]
pub struct PointingRecognizer {
    params: RecognizerParams,
    grid: ExemplarGrid,
    idle: Hmm,
    recog: RecogParams,
    generator_table: [Point3<f64>; 3],
    world_from_person: Isometry3<f64>,
}

/// Features of one frame: right elbow and hand ([`HandPoint`]; world, m).
pub type Features = [f64; 6];

impl PointingRecognizer {
    /// Trains the PHMM on recordings of `generator` placed as `scene` places the person,
    /// and the idle model on the idle frames of a training scene (module docs);
    /// recording `k` draws from `item_seed(seed, k)`, the training scene from
    /// `item_seed(seed, u64::MAX)`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a window too short for the states, or zero
    /// repetitions; generator and training errors.
    pub fn train(
        generator: &Generator,
        scene: &SceneParams,
        params: &RecognizerParams,
        seed: u64,
    ) -> Result<Self> {
        params.check()?;
        let world_from_person = &scene.world_from_person();
        let raster = params.raster_coords();
        let mut groups: Vec<Vec<Vec<Features>>> = Vec::with_capacity(raster.len().pow(2));
        let mut k = 0u64;
        for &v in &raster {
            for &u in &raster {
                let mut group = Vec::with_capacity(params.train_repetitions);
                for _ in 0..params.train_repetitions {
                    let rec = generator.record(Action::Pointing, [u, v], item_seed(seed, k))?;
                    k += 1;
                    let elbow = point_track(generator, &rec, "r_elbow")?;
                    let hand = point_track(generator, &rec, params.hand.point_name())?;
                    let features: Vec<Features> = elbow
                        .iter()
                        .zip(&hand)
                        .map(|(e, w)| features(&(world_from_person * e), &(world_from_person * w)))
                        .collect();
                    let rest = (rec.hold_s[0] * rec.rate_hz).round() as usize;
                    group.push(training_window(&features, rest, params)?.to_vec());
                }
                groups.push(group);
            }
        }
        let idle_scene = Scene::build(
            generator,
            &random_events(4, item_seed(seed, u64::MAX)),
            scene,
            item_seed(seed, u64::MAX - 1),
        )?;
        let m = generator.model();
        let (elbow, hand) = (
            m.point_index("r_elbow")?,
            m.point_index(params.hand.point_name())?,
        );
        let mut state = m.new_state();
        let positions = idle_scene
            .configurations
            .iter()
            .map(|q| {
                m.forward(q, &mut state)?;
                Ok(features(
                    &m.point_position(&state, elbow)?,
                    &m.point_position(&state, hand)?,
                ))
            })
            .collect::<Result<Vec<Features>>>()?;
        let idle = idle_runs(&idle_scene, &positions, 0);
        Self::fit(generator, scene, params, &groups, &idle)
    }

    /// Trains on what the recogniser will see: the [`PointingRecognizer::training_scene`]
    /// of `seed` is rendered and tracked with `setup` like the demo's scenes
    /// ([`crate::track::track_scene`]), then [`PointingRecognizer::train_on_tracked`].
    ///
    /// # Errors
    /// As [`PointingRecognizer::train`]; tracking errors.
    pub fn train_tracked(
        generator: &Generator,
        scene: &SceneParams,
        setup: &TrackerSetup,
        params: &RecognizerParams,
        seed: u64,
    ) -> Result<Self> {
        let training = Self::training_scene(generator, scene, params, seed)?;
        let tracked = track_scene(
            &training,
            generator.model(),
            setup,
            item_seed(seed, u64::MAX - 1),
            |_, _, _, _, _| Ok(()),
        )?;
        Self::train_on_tracked(generator, scene, params, &training, &tracked.frames)
    }

    /// The training scene of [`PointingRecognizer::train_tracked`]: pointing movements
    /// at the 3 × 3 raster positions, [`RecognizerParams::train_repetitions`] rounds
    /// (every other round in reverse order, so that consecutive movements differ),
    /// their seeds and the idle sway's from `seed`, 1.2 s of idle motion between them
    /// and the scene's lead-in and lead-out.
    ///
    /// # Errors
    /// As [`PointingRecognizer::train`].
    pub fn training_scene(
        generator: &Generator,
        scene: &SceneParams,
        params: &RecognizerParams,
        seed: u64,
    ) -> Result<Scene> {
        params.check()?;
        let raster = params.raster_coords();
        let cells = raster.len().pow(2);
        let mut events = Vec::with_capacity(cells * params.train_repetitions);
        for r in 0..params.train_repetitions {
            for &v in &raster {
                for &u in &raster {
                    events.push(PointingEvent {
                        table_uv: [u, v],
                        seed: item_seed(seed, events.len() as u64),
                    });
                }
            }
            if r % 2 == 1 {
                let n = events.len();
                events[n - cells..].reverse();
            }
        }
        let training_params = SceneParams {
            idle_s: TRAINING_IDLE_S,
            ..*scene
        };
        Scene::build(
            generator,
            &events,
            &training_params,
            item_seed(seed, u64::MAX),
        )
    }

    /// Trains on the `tracked` frames of a `training` scene (e.g.
    /// [`PointingRecognizer::training_scene`]): the PHMM's windows are cut from the
    /// tracked elbow and hand at each movement's truth rest frame (its cell is the
    /// raster position nearest its table parameter), and the idle model is fitted to
    /// the tracked idle frames after the first two seconds (the tracker starts from its
    /// prior). The tracker's systematic errors (e.g. of the wrist, whose flexion its
    /// 14-DOF model locks) are then part of the models.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless there is one tracked frame per scene frame,
    /// all finite;
    /// [`Error::Empty`] for a raster cell without movements; as
    /// [`PointingRecognizer::train`].
    pub fn train_on_tracked(
        generator: &Generator,
        scene: &SceneParams,
        params: &RecognizerParams,
        training: &Scene,
        tracked: &[TrackedFrame],
    ) -> Result<Self> {
        params.check()?;
        if tracked.len() != training.len() {
            return Err(Error::InvalidParameter {
                name: "tracked frames",
                value: tracked.len() as f64,
                reason: "must be one per frame of the training scene",
            });
        }
        let features: Vec<Features> = tracked
            .iter()
            .map(|f| tracked_features(f, params.hand))
            .collect();
        check_finite(&features)?;
        let n = params.raster;
        let mut groups: Vec<Vec<Vec<Features>>> = vec![Vec::new(); n * n];
        for e in &training.events {
            let [u, v] = e.table_uv;
            let cell = n * raster_index(v, n) + raster_index(u, n);
            groups[cell].push(training_window(&features, e.rest_frame, params)?.to_vec());
        }
        if groups.iter().any(Vec::is_empty) {
            return Err(Error::Empty {
                what: "training movements of a raster cell",
            });
        }
        let idle = idle_runs(training, &features, 50);
        Self::fit(generator, scene, params, &groups, &idle)
    }

    /// The PHMM of `groups` (the raster's windows of positions, `v` major) and the
    /// idle model of the `idle` runs of positions.
    fn fit(
        generator: &Generator,
        scene: &SceneParams,
        params: &RecognizerParams,
        groups: &[Vec<Vec<Features>>],
        idle: &[&[Features]],
    ) -> Result<Self> {
        let world_from_person = &scene.world_from_person();
        let flat: Vec<Vec<Vec<f64>>> = groups
            .iter()
            .map(|g| g.iter().map(|w| sequence(w, params)).collect())
            .collect();
        let refs: Vec<Vec<&[f64]>> = flat
            .iter()
            .map(|g| g.iter().map(Vec::as_slice).collect())
            .collect();
        let floor = params.floor_sigma_m * params.floor_sigma_m;
        let raster = params.raster_coords();
        let grid = train_exemplar_grid(
            &refs,
            raster.clone(),
            raster,
            DIM,
            params.states,
            params.durations,
            floor,
        )?;
        let idle_flat: Vec<f64> = idle.iter().flat_map(|run| sequence(run, params)).collect();
        if idle_flat.is_empty() {
            return Err(Error::Empty {
                what: "idle training frames",
            });
        }
        let idle = Hmm::left_right_from_segments(
            &[idle_flat.as_slice()],
            DIM,
            1,
            CovarianceKind::Full,
            floor,
        )?;
        let table = |u: f64, v: f64| world_from_person * generator.table_point(u, v);
        Ok(Self {
            params: *params,
            grid,
            idle,
            recog: RecogParams::default(),
            generator_table: [table(0.0, 0.0), table(1.0, 0.0), table(0.0, 1.0)],
            world_from_person: *world_from_person,
        })
    }

    /// Frames of positions each recognition takes: [`RecognizerParams::window`] +
    /// [`RecognizerParams::lag`] (the displacement of the first window frame needs
    /// `lag` before it).
    pub fn history(&self) -> usize {
        self.params.window + self.params.lag
    }

    /// The settings.
    pub fn params(&self) -> &RecognizerParams {
        &self.params
    }

    /// The world table point of parameter `(u, v)` (the generator's table region is a
    /// parallelogram, so the map is affine).
    pub fn table_point(&self, u: f64, v: f64) -> Point3<f64> {
        let [o, a, b] = self.generator_table;
        o + (a - o) * u + (b - o) * v
    }

    /// The placement the recogniser was trained with.
    pub fn world_from_person(&self) -> &Isometry3<f64> {
        &self.world_from_person
    }

    /// Recognises one window of [`RecognizerParams::window`] frames and scores it
    /// under the idle model.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a window of another length or a non-finite
    /// coordinate; recognition errors.
    pub fn recognise(&self, window: &[Features]) -> Result<WindowScore> {
        let seq = self.window_sequence(window)?;
        let recognition = self.grid.recognise(&seq, &self.recog)?;
        let idle_log_likelihood = self
            .idle
            .log_likelihood(&seq, &mut phmm::Workspace::new())?;
        Ok(WindowScore {
            recognition,
            idle_log_likelihood,
        })
    }

    /// `ln P(X | λ^{uv})` of one window ([`PointingRecognizer::history`] frames) under
    /// the PHMM's model at table parameter `(u, v)` (bilinear in its cell, paper 02
    /// §4.3; outside the raster extrapolated from the nearest cell): what
    /// [`PointingRecognizer::recognise`] maximises, for diagnostics.
    ///
    /// # Errors
    /// As [`PointingRecognizer::recognise`]; a non-finite `u` or `v`.
    pub fn log_likelihood_at(&self, window: &[Features], u: f64, v: f64) -> Result<f64> {
        let seq = self.window_sequence(window)?;
        Ok(self
            .grid
            .model_at(u, v)?
            .log_likelihood(&seq, &mut phmm::Workspace::new())?)
    }

    /// The models' observation sequence of one window of [`PointingRecognizer::history`]
    /// frames.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a window of another length or a non-finite
    /// coordinate.
    fn window_sequence(&self, window: &[Features]) -> Result<Vec<f64>> {
        if window.len() != self.history() {
            return Err(Error::InvalidParameter {
                name: "window length",
                value: window.len() as f64,
                reason: "must equal RecognizerParams::window + RecognizerParams::lag",
            });
        }
        check_finite(window)?;
        Ok(sequence(window, &self.params))
    }

    /// Per frame of `features` the window's score
    /// ([`PointingRecognizer::score_at`]).
    ///
    /// # Errors
    /// As [`PointingRecognizer::recognise`].
    pub fn scores(&self, features: &[Features]) -> Result<Vec<Option<WindowScore>>> {
        (0..features.len())
            .map(|t| self.score_at(features, t))
            .collect()
    }

    /// The score of frame `t` of `features` (the tracked frames from the start):
    /// `None` before [`RecognizerParams::warmup_frames`] and while fewer than
    /// [`PointingRecognizer::history`] frames are in.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for `t` beyond `features`; recognition errors.
    pub fn score_at(&self, features: &[Features], t: usize) -> Result<Option<WindowScore>> {
        if t >= features.len() {
            return Err(Error::InvalidParameter {
                name: "frame",
                value: t as f64,
                reason: "beyond the tracked frames",
            });
        }
        let h = self.history();
        if t < self.params.warmup_frames || t + 1 < h {
            return Ok(None);
        }
        self.recognise(&features[t + 1 - h..=t]).map(Some)
    }

    /// The detections in per-frame `scores` ([`PointingRecognizer::scores`]) at the
    /// threshold (module docs; [`Detector`] frame by frame).
    pub fn detect(&self, scores: &[Option<WindowScore>]) -> Vec<Detection> {
        let mut detector = Detector::default();
        let mut out: Vec<Detection> = scores
            .iter()
            .enumerate()
            .filter_map(|(t, s)| detector.push(self, t, s.as_ref()))
            .collect();
        out.extend(detector.finish(self));
        out
    }
}

/// The online run logic. A frame whose window's log-likelihood ratio per frame exceeds
/// [`RecognizerParams::threshold`] opens a run. The detection is reported when the
/// ratio has not risen above the run's best for [`RecognizerParams::settle_frames`]
/// frames, or the run ends, whichever comes first (the robot need not wait for the
/// person to lower the arm); its position follows [`RecognizerParams::position`]. For
/// [`RecognizerParams::refractory_frames`] after a report no new run opens: the hold
/// and the return of the same movement can still exceed the threshold.
#[derive(Debug, Clone, Default)]
pub struct Detector {
    open: Option<OpenRun>,
    quiet_until: usize,
}

/// A run not yet reported.
#[derive(Debug, Clone, Copy)]
struct OpenRun {
    /// The detection so far; its position is the best frame's.
    detection: Detection,
    /// Frames above the threshold since the best.
    since_best: usize,
    /// Sum of the recognised parameters from the best frame on (above the threshold):
    /// `since_best + 1` frames.
    uv_sum: [f64; 2],
}

impl OpenRun {
    fn new(
        t: usize,
        r: &Recognition,
        log_ratio_per_frame: f64,
        recognizer: &PointingRecognizer,
    ) -> Self {
        Self {
            detection: Detection {
                first_frame: t,
                last_frame: t,
                best_frame: t,
                report_frame: t,
                table_uv: [r.u, r.v],
                table_point: recognizer.table_point(r.u, r.v),
                log_ratio_per_frame,
            },
            since_best: 0,
            uv_sum: [r.u, r.v],
        }
    }

    /// The detection as reported at frame `t`.
    fn report(mut self, t: usize, recognizer: &PointingRecognizer) -> Detection {
        let d = &mut self.detection;
        d.report_frame = t;
        if recognizer.params.position == PositionRule::FromBestToReport {
            let n = (self.since_best + 1) as f64;
            let [u, v] = [self.uv_sum[0] / n, self.uv_sum[1] / n];
            d.table_uv = [u, v];
            d.table_point = recognizer.table_point(u, v);
        }
        self.detection
    }
}

impl Detector {
    /// Takes frame `t`'s score (`None`: no window yet); returns the detection reported
    /// at this frame, if any.
    pub fn push(
        &mut self,
        recognizer: &PointingRecognizer,
        t: usize,
        score: Option<&WindowScore>,
    ) -> Option<Detection> {
        let p = &recognizer.params;
        let above = score
            .map(|s| (s.recognition, s.log_ratio_per_frame(p.window)))
            .filter(|(_, lr)| *lr > p.threshold);
        match (above, self.open.as_mut()) {
            (Some((r, lr)), Some(run)) => {
                run.detection.last_frame = t;
                if lr > run.detection.log_ratio_per_frame {
                    let first_frame = run.detection.first_frame;
                    *run = OpenRun::new(t, &r, lr, recognizer);
                    run.detection.first_frame = first_frame;
                    None
                } else {
                    run.since_best += 1;
                    run.uv_sum[0] += r.u;
                    run.uv_sum[1] += r.v;
                    if run.since_best >= p.settle_frames {
                        self.quiet_until = t.saturating_add(p.refractory_frames);
                        self.open.take().map(|run| run.report(t, recognizer))
                    } else {
                        None
                    }
                }
            }
            (Some((r, lr)), None) => {
                if t >= self.quiet_until {
                    self.open = Some(OpenRun::new(t, &r, lr, recognizer));
                }
                None
            }
            (None, Some(_)) => {
                self.quiet_until = t.saturating_add(p.refractory_frames);
                self.open.take().map(|run| run.report(t, recognizer))
            }
            (None, None) => None,
        }
    }

    /// The run still open at the end of the input, if any (reported at its last
    /// frame).
    pub fn finish(self, recognizer: &PointingRecognizer) -> Option<Detection> {
        self.open.map(|run| {
            let last = run.detection.last_frame;
            run.report(last, recognizer)
        })
    }

    /// Whether a run is open.
    pub fn is_open(&self) -> bool {
        self.open.is_some()
    }
}

/// The track of point `name` (person frame, m) in a recording of `generator`: its
/// marker's (noisy) track where the recording has that marker, else the point of the
/// generator's model along the recording's noise-free configurations (the palm, in the
/// layout with knuckle markers).
///
/// # Errors
/// A point the model does not have; kinematics errors.
pub fn point_track(
    generator: &Generator,
    rec: &phmm::dataset::Recording,
    name: &str,
) -> Result<Vec<Point3<f64>>> {
    if rec.marker_names.iter().any(|n| n == name) {
        return Ok(rec.marker_track(name)?);
    }
    let m = generator.model();
    let point = m.point_index(name)?;
    let mut state = m.new_state();
    rec.joints
        .samples()
        .map(|q| {
            m.forward(q, &mut state)?;
            Ok(m.point_position(&state, point)?)
        })
        .collect()
}

/// Idle time between the movements of [`PointingRecognizer::train_tracked`]'s
/// training scene (s).
const TRAINING_IDLE_S: f64 = 1.2;

/// The index of `x` ∈ [0, 1] on a raster of `n` coordinates (the nearest).
fn raster_index(x: f64, n: usize) -> usize {
    let last = n.saturating_sub(1);
    ((x * last as f64).round().clamp(0.0, last as f64)) as usize
}

/// Dimension of the models' observations: elbow, hand and the hand's displacement
/// over [`RecognizerParams::lag`] frames.
const DIM: usize = 9;

/// The models' observation sequence of `positions` (elbow and hand per frame): one
/// `DIM`-vector per frame after the first `lag`.
fn sequence(positions: &[Features], params: &RecognizerParams) -> Vec<f64> {
    let (lag, gain) = (params.lag, params.displacement_gain);
    let mut out = Vec::with_capacity(positions.len().saturating_sub(lag) * DIM);
    for (now, before) in positions.iter().skip(lag).zip(positions) {
        out.extend_from_slice(now);
        out.extend((0..3).map(|i| gain * (now[3 + i] - before[3 + i])));
    }
    out
}

/// The runs of consecutive idle frames of `scene` from frame `from` on, as slices of
/// `positions`.
fn idle_runs<'a>(scene: &Scene, positions: &'a [Features], from: usize) -> Vec<&'a [Features]> {
    let mut runs = Vec::new();
    let mut start = None;
    for k in from..=positions.len() {
        let idle = k < positions.len() && scene.is_idle(k);
        match (idle, start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                runs.push(&positions[s..k]);
                start = None;
            }
            _ => {}
        }
    }
    runs
}

/// [`Error::InvalidParameter`] naming the first non-finite coordinate.
fn check_finite(frames: &[Features]) -> Result<()> {
    match frames.iter().flatten().find(|v| !v.is_finite()) {
        Some(&value) => Err(Error::InvalidParameter {
            name: "tracked elbow/hand coordinate",
            value,
            reason: "must be finite",
        }),
        None => Ok(()),
    }
}

/// The features of one frame.
fn features(elbow: &Point3<f64>, hand: &Point3<f64>) -> Features {
    [elbow.x, elbow.y, elbow.z, hand.x, hand.y, hand.z]
}

/// The recogniser's features of one tracked frame: its tracked right elbow and `hand`
/// point ([`TrackedFrame::wrist`] or [`TrackedFrame::palm`]).
pub fn tracked_features(f: &TrackedFrame, hand: HandPoint) -> Features {
    match hand {
        HandPoint::Wrist => features(&f.elbow, &f.wrist),
        HandPoint::Palm => features(&f.elbow, &f.palm),
    }
}

/// The training window of a movement whose hand comes to rest at frame `rest` of
/// `features`: [`RecognizerParams::window`] frames ending
/// [`RecognizerParams::hold_frames`] after `rest`.
fn training_window<'a>(
    features: &'a [Features],
    rest: usize,
    params: &RecognizerParams,
) -> Result<&'a [Features]> {
    let end = (rest + params.hold_frames).min(features.len().saturating_sub(1));
    let start =
        (end + 1)
            .checked_sub(params.window + params.lag)
            .ok_or(Error::InvalidParameter {
                name: "window",
                value: params.window as f64,
                reason: "longer than the movement before the hold",
            })?;
    Ok(&features[start..=end])
}
