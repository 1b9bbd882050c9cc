//! Step 3 of the pipeline: online recognition that the person points, and where
//! (paper 02 §5.4: "a PHMM is trained for the last part of pointing movements … the
//! position is estimated as the most likely parameter of the PHMM over a recent time
//! window of the elbow and wrist positions, which is recognized as pointing by simple
//! thresholding").
//!
//! **The PHMM** ([`PointingRecognizer::train`]): phmm's generator (the demo's settings)
//! records pointing movements on a 3 × 3 raster of table parameters `(u, v)`
//! ([`RecognizerParams::train_repetitions`] each, their own seeds); from every
//! recording the window of the right elbow and wrist (6-D, world frame as the scene
//! places the person) that ends [`RecognizerParams::hold_frames`] into the hold and
//! is [`RecognizerParams::window`] frames long — the last part of the reach. A
//! left-right duration HMM per raster position, aligned by phmm's synchronised
//! training (paper 02 §4.2), makes the exemplar grid; emission variances are floored at
//! [`RecognizerParams::floor_sigma_m`]², which stands for the tracker's error (the
//! training data are motion capture, the test data tracked).
//!
//! **The idle model**: the absolute likelihood of tracked windows does not tell
//! pointing from idling (the resting hand lies inside the pointed-at region, and the
//! tracker's errors lower every likelihood), so the test is a likelihood ratio against
//! a model of idle windows: one diagonal Gaussian of the elbow and wrist, fitted to the
//! idle frames of a training scene ([`crate::scene::Scene`] with its own seed and
//! events), floored the same way.
//!
//! **Online** ([`PointingRecognizer::detect`]): at every frame the window of the last
//! `window` tracked frames is recognised (phmm's two-stage maximisation of
//! `ln P(X | λ^{uv})`); the frame counts as pointing when the log-likelihood ratio
//! against the idle model, per frame, exceeds [`RecognizerParams::threshold`]. A run of
//! pointing frames is one detection; its position is the recognised parameter of its
//! most likely frame, mapped to the table.

use crate::error::{Error, Result};
use crate::scene::{PointingEvent, Scene, SceneParams};
use nalgebra::{Isometry3, Point3};
use oac_core::rng::item_seed;
use phmm::dataset::{Action, Generator};
use phmm::recognize::{ExemplarGrid, RecogParams, Recognition};
use phmm::{train_synchronized, BaumWelch, CovarianceKind, Hmm, SyncParams};
use serde::{Deserialize, Serialize};

/// Settings of [`PointingRecognizer`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RecognizerParams {
    /// Window length (frames).
    pub window: usize,
    /// The training windows end this many frames after the hand comes to rest.
    pub hold_frames: usize,
    /// HMM states.
    pub states: usize,
    /// Stay of each state, `[min, max]` frames.
    pub durations: (usize, usize),
    /// Training recordings per raster position.
    pub train_repetitions: usize,
    /// Floor of every emission σ (m).
    pub floor_sigma_m: f64,
    /// A frame is pointing when the window's log-likelihood ratio (PHMM against the idle
    /// model) per frame exceeds this.
    pub threshold: f64,
}

impl Default for RecognizerParams {
    /// A 12-frame window (0.48 s at 25 Hz: the second half of the reach) ending 2
    /// frames into the hold; 4 states staying 2–4 frames; 6 recordings per raster
    /// position; σ floor 5 cm (about the tracker's median error); threshold 8 per
    /// frame. The floor and threshold are provisional, read off one training scene
    /// (`--example pointing`, seed 11: idle frames up to 6.2, the four movements'
    /// maxima 4.9, 37.9, 13.8 and 17.5); they are still to be chosen properly on
    /// several training scenes.
    fn default() -> Self {
        Self {
            window: 12,
            hold_frames: 2,
            states: 4,
            durations: (2, 4),
            train_repetitions: 6,
            floor_sigma_m: 0.05,
            threshold: 8.0,
        }
    }
}

/// One detected pointing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// First frame above the threshold.
    pub first_frame: usize,
    /// Last frame above the threshold.
    pub last_frame: usize,
    /// The most likely frame of the run.
    pub best_frame: usize,
    /// Its recognised table parameter.
    pub table_uv: [f64; 2],
    /// The pointed-at table point (world, m).
    pub table_point: Point3<f64>,
    /// Its log-likelihood ratio per frame (PHMM against the idle model).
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

/// Features of one frame: right elbow and wrist (world, m).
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
        let world_from_person = &scene.world_from_person();
        let (d_min, d_max) = params.durations;
        if params.states == 0 || params.states * d_min > params.window || params.window == 0 {
            return Err(Error::InvalidParameter {
                name: "window",
                value: params.window as f64,
                reason: "must hold every state for its shortest stay",
            });
        }
        if params.train_repetitions == 0 {
            return Err(Error::InvalidParameter {
                name: "train_repetitions",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if !(params.floor_sigma_m.is_finite() && params.floor_sigma_m > 0.0) {
            return Err(Error::InvalidParameter {
                name: "floor_sigma_m",
                value: params.floor_sigma_m,
                reason: "must be finite and positive",
            });
        }
        let coords = [0.0, 0.5, 1.0];
        let mut groups: Vec<Vec<Vec<f64>>> = Vec::with_capacity(9);
        let mut k = 0u64;
        for &v in &coords {
            for &u in &coords {
                let mut group = Vec::with_capacity(params.train_repetitions);
                for _ in 0..params.train_repetitions {
                    let rec = generator.record(Action::Pointing, [u, v], item_seed(seed, k))?;
                    k += 1;
                    let elbow = rec.marker_track("r_elbow")?;
                    let wrist = rec.marker_track("r_wrist")?;
                    let rest = (rec.hold_s[0] * rec.rate_hz).round() as usize;
                    let end = (rest + params.hold_frames).min(rec.len() - 1);
                    let start =
                        (end + 1)
                            .checked_sub(params.window)
                            .ok_or(Error::InvalidParameter {
                                name: "window",
                                value: params.window as f64,
                                reason: "longer than the movement before the hold",
                            })?;
                    let mut seq = Vec::with_capacity(params.window * 6);
                    for t in start..=end {
                        let (e, w) = (world_from_person * elbow[t], world_from_person * wrist[t]);
                        seq.extend_from_slice(&[e.x, e.y, e.z, w.x, w.y, w.z]);
                    }
                    group.push(seq);
                }
                groups.push(group);
            }
        }
        let refs: Vec<Vec<&[f64]>> = groups
            .iter()
            .map(|g| g.iter().map(Vec::as_slice).collect())
            .collect();
        let all: Vec<&[f64]> = refs.iter().flatten().copied().collect();
        let floor = params.floor_sigma_m * params.floor_sigma_m;
        let init = Hmm::left_right_with_durations_from_segments(
            &all,
            6,
            params.states,
            d_min,
            d_max,
            CovarianceKind::Diagonal,
            floor,
        )?;
        let sync = SyncParams {
            global: BaumWelch {
                max_iterations: 30,
                covariance: CovarianceKind::Diagonal,
                variance_floor: floor,
                ..BaumWelch::default()
            },
            extra_iterations: 0,
        };
        let s = train_synchronized(init, &refs, &sync)?;
        let grid = ExemplarGrid::new(coords.to_vec(), coords.to_vec(), s.exemplars)?;
        let idle = idle_model(generator, scene, params, item_seed(seed, u64::MAX))?;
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
    /// [`Error::InvalidParameter`] for a window of another length; recognition errors.
    pub fn recognise(&self, window: &[Features]) -> Result<WindowScore> {
        if window.len() != self.params.window {
            return Err(Error::InvalidParameter {
                name: "window length",
                value: window.len() as f64,
                reason: "must equal RecognizerParams::window",
            });
        }
        let seq: Vec<f64> = window.iter().flatten().copied().collect();
        let recognition = self.grid.recognise(&seq, &self.recog)?;
        let idle_log_likelihood = self
            .idle
            .log_likelihood(&seq, &mut phmm::Workspace::new())?;
        Ok(WindowScore {
            recognition,
            idle_log_likelihood,
        })
    }

    /// Per frame of `features` the window's log-likelihood per frame (`None` for the
    /// first `window − 1` frames) and recognised parameter.
    ///
    /// # Errors
    /// As [`PointingRecognizer::recognise`].
    pub fn scores(&self, features: &[Features]) -> Result<Vec<Option<WindowScore>>> {
        let w = self.params.window;
        (0..features.len())
            .map(|t| {
                if t + 1 < w {
                    Ok(None)
                } else {
                    self.recognise(&features[t + 1 - w..=t]).map(Some)
                }
            })
            .collect()
    }

    /// The detections in per-frame `scores` ([`PointingRecognizer::scores`]) at the
    /// threshold (module docs).
    pub fn detect(&self, scores: &[Option<WindowScore>]) -> Vec<Detection> {
        let w = self.params.window;
        let mut out: Vec<Detection> = Vec::new();
        let mut open: Option<Detection> = None;
        for (t, s) in scores.iter().enumerate() {
            let above = s
                .map(|s| (s.recognition, s.log_ratio_per_frame(w)))
                .filter(|(_, lr)| *lr > self.params.threshold);
            match (above, open.as_mut()) {
                (Some((r, lr)), Some(d)) => {
                    d.last_frame = t;
                    if lr > d.log_ratio_per_frame {
                        d.best_frame = t;
                        d.table_uv = [r.u, r.v];
                        d.table_point = self.table_point(r.u, r.v);
                        d.log_ratio_per_frame = lr;
                    }
                }
                (Some((r, lr)), None) => {
                    open = Some(Detection {
                        first_frame: t,
                        last_frame: t,
                        best_frame: t,
                        table_uv: [r.u, r.v],
                        table_point: self.table_point(r.u, r.v),
                        log_ratio_per_frame: lr,
                    });
                }
                (None, _) => {
                    if let Some(d) = open.take() {
                        out.push(d);
                    }
                }
            }
        }
        out.extend(open);
        out
    }
}

/// The idle model: one diagonal Gaussian (a one-state HMM) of the elbow and wrist in
/// the idle frames of a training scene with its own events (module docs).
fn idle_model(
    generator: &Generator,
    scene: &SceneParams,
    params: &RecognizerParams,
    seed: u64,
) -> Result<Hmm> {
    use rand::RngExt;
    let mut rng = oac_core::rng::item_rng(seed, 0);
    let events: Vec<PointingEvent> = (0..4)
        .map(|k| PointingEvent {
            table_uv: [rng.random_range(0.0..1.0), rng.random_range(0.0..1.0)],
            seed: item_seed(seed, 1 + k),
        })
        .collect();
    let training = Scene::build(generator, &events, scene, item_seed(seed, 9))?;
    let m = generator.model();
    let (elbow, wrist) = (m.point_index("r_elbow")?, m.point_index("r_wrist")?);
    let mut state = m.new_state();
    let mut frames = Vec::new();
    for (k, q) in training.configurations.iter().enumerate() {
        if training.is_idle(k) {
            m.forward(q, &mut state)?;
            let (e, w) = (
                m.point_position(&state, elbow)?,
                m.point_position(&state, wrist)?,
            );
            frames.extend_from_slice(&[e.x, e.y, e.z, w.x, w.y, w.z]);
        }
    }
    let floor = params.floor_sigma_m * params.floor_sigma_m;
    Ok(Hmm::left_right_from_segments(
        &[frames.as_slice()],
        6,
        1,
        CovarianceKind::Diagonal,
        floor,
    )?)
}
