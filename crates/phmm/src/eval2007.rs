//! The evaluation protocol of paper 03 (Herzog, Krüger & Grest, VMV 2007, §5), called
//! by `cargo xtask eval herzog2007`.
//!
//! **Data** (per action, grasping and pointing; [`GeneratorParams::herzog2007`]: 25 Hz,
//! the 7 markers of paper 03): training = the six exemplar positions
//! [`raster`]`(3, 2)` (two left, two middle, two right) × 9 repetitions, drawn with
//! [`Eval2007Config::train_seed`]; test = 10 random table positions (drawn from
//! [`Eval2007Config::test_positions_seed`], the same positions for both actions) × 4
//! repetitions ([`Eval2007Config::test_seed`]). Every sequence is resampled linearly to
//! 50 samples (2 s); no further temporal alignment (paper 03 §5). The test data are
//! never used for training or for any choice of the protocol.
//!
//! **Models** (one table row = states `N`, repetitions `R`, exemplars `E`): the first
//! `R` repetitions of each exemplar (E = 6: all six; E = 4: the outer four corners of
//! the 3 × 2 raster) train synchronised exemplar HMMs ([`train_synchronized`]: a global
//! left-right HMM on all of them by Baum-Welch, then one EM step per exemplar from the
//! global model, paper 03 §4.2). The models are *plain* left-right HMMs (paper 03 §3,
//! Fig. 1: self or next transitions) rather than paper 02's explicit-duration chains —
//! 50 samples over up to 40 states leave stays of 1–3 steps, too short for a duration
//! range to matter.
//! - The *global* model has full covariances: it sees every exemplar (36–54
//!   sequences), and its covariances must describe how the whole arm varies across
//!   table positions, or its responsibilities align the exemplars by position instead
//!   of by phase (with a diagonal global model the exemplar models reproduce their own
//!   training movements about twice as badly — measured on training data only).
//! - The *exemplar* models keep the diagonal of the synchronising step's covariances:
//!   with 3–9 repetitions each state sees ≈ 10–30 samples of a 21-D vector, too few
//!   for 21 × 21 covariances. Variance floor [`Eval2007Config::variance_floor_m2`] =
//!   (3.2 mm)², about the markers' noise (3 mm).
//! - The exemplars keep the *global transitions* ([`Eval2007Config::shared_transitions`]):
//!   paper 03 §4.2's M-step re-estimates the output densities only. (Interpolating
//!   per-exemplar stay probabilities linearly also distorts the expected stays,
//!   `1/(1 − a)` being far from linear in `a`, and with them the synthesized timing.)
//!
//! **Synthesis** (Tabs. 1–2, paper 03 §4.4): for a test position `p` (table
//! coordinates, m) the three exemplars with the nearest positions `pⁱ` that are not
//! collinear are chosen, `(u, v)` solve `p − p¹ = [p² − p¹ | p³ − p¹] (u, v)ᵀ` (least
//! squares; in the table plane the system is square), the model
//! `λ¹ + u (λ² − λ¹) + v (λ³ − λ¹)` is formed ([`affine3_weights`]) and its state means
//! are expanded over time by a linear spline ([`synthesize`], 50 samples). The error
//! of a position is the mean over its 4 test repetitions of [`mean_marker_distance`]
//! (the average Euclidean distance over samples and markers); the table gives the mean
//! and σ over the 10 positions. As a variant beyond the paper the same is reported for
//! the bilinear cell model of the exemplar grid ([`ExemplarGrid::model_at`]).
//!
//! **Recognition** (Tabs. 3–4, paper 03 §4.3): the `(u, v)` of each of the 40 test
//! recordings is recovered by [`ExemplarGrid::recognise`] (E = 6: first the four outer
//! exemplars, then the left or the right cell, the recursive left/right choice of
//! paper 03; E = 4: the single cell), and the recognised position is the bilinear
//! interpolation of the exemplars' labelled positions, i.e.
//! [`GeneratorParams::table_point`] of `(u, v)`. Error: distance to the recording's
//! table point (grasping: the object; pointing: the meant pointing position). For
//! pointing the *fingertip* error is also given (Tab. 4, lower block): the movement is
//! synthesized (§4.4) at the recovered parameter, and its index-tip marker at the stop
//! ([`marker_at_stop`]: the slowest sample in the middle of the movement) is compared
//! with the recording's noise-free fingertip stop. Mean and σ over the 40 recordings.
//!
//! Before the search the exemplar covariances are widened by the observation noise
//! ([`Exemplars::recognise`]): `σ̂` is estimated from the observed sequence itself
//! ([`noise_sigma_estimate`]), at least [`Eval2007Config::min_observation_sigma_m`]
//! (2 cm, chosen on held-out *training* repetitions), and `N(μ, Σ + σ̂² I)` is the
//! likelihood of a noisy observation. Without it the σ ≈ 1 cm states of noise-free
//! training data make the likelihood of a σ = 15 cm observation meaningless (errors
//! near chance), and even noise-free observations get trapped by sharp spurious peaks.
//!
//! **Noise** (Tabs. 5–6): the same recognition with i.i.d. Gaussian noise of σ = 5,
//! 10, 15 cm added to every coordinate of the resampled test sequences (the paper's
//! tables show σ = 15 cm); the noise of a test item is the same for every table row.
//!
//! **Intrinsic errors**: [`intrinsic_errors`] of the test recordings (path spread:
//! Tabs. 1–2; grasp positions and fingertip stops: Tabs. 3–4).
//!
//! Work items are parallel (rayon); every random draw comes from a seed fixed by the
//! configuration and the item index, so results do not depend on the thread count.

use crate::dataset::{
    intrinsic_errors, mean_marker_distance, random_positions, raster, resample, Action, Generator,
    GeneratorParams, IntrinsicErrors, Recording,
};
use crate::error::{Error, Result};
use crate::hmm::{BaumWelch, CovarianceKind, Hmm, Workspace};
use crate::interp::{affine3_weights, interpolate};
use crate::recognize::{ExemplarGrid, RecogParams};
use crate::sync::{train_synchronized, SyncParams};
use crate::synthesis::synthesize;
use nalgebra::{Matrix2, Vector2, Vector3};
use oac_core::rng::{item_rng, item_seed, rng_from_seed};
use oac_core::{Gaussian, Trajectory};
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Default base seed of the protocol (the xtask passes its own).
pub const DEFAULT_SEED: u64 = 2007;

/// The marker whose stop is the fingertip position of Tab. 4.
pub const FINGERTIP_MARKER: &str = "r_index_tip";

/// Indices of the outer four exemplars in [`raster`]`(3, 2)` (u fastest): left-near,
/// right-near, left-far, right-far — the grid order of [`ExemplarGrid::new`].
pub const CORNERS_OF_3X2: [usize; 4] = [0, 2, 3, 5];

/// One row of paper 03's tables: states, repetitions per exemplar, exemplars.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Setting {
    /// HMM states `N`.
    pub states: usize,
    /// Repetitions per exemplar used for training `R`.
    pub repetitions: usize,
    /// Exemplars `E` (4: the outer corners of the 3 × 2 raster; 6: all).
    pub exemplars: usize,
}

impl Setting {
    /// A setting.
    pub const fn new(states: usize, repetitions: usize, exemplars: usize) -> Self {
        Setting {
            states,
            repetitions,
            exemplars,
        }
    }

    /// Metric suffix, `s16_r6_e6`.
    pub fn id(&self) -> String {
        format!("s{}_r{}_e{}", self.states, self.repetitions, self.exemplars)
    }
}

/// The rows of paper 03's Tables 1–6, in the paper's order.
pub const PAPER_SETTINGS: [Setting; 6] = [
    Setting::new(16, 6, 6),
    Setting::new(16, 6, 4),
    Setting::new(28, 6, 6),
    Setting::new(40, 6, 6),
    Setting::new(16, 3, 4),
    Setting::new(16, 9, 4),
];

/// Protocol settings (module docs); [`Eval2007Config::new`] gives the paper's protocol
/// or a quick one, [`Eval2007Config::with_seed`] derives every seed from one base seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Eval2007Config {
    /// Quick (CI) run: fewer rows, positions and noise levels.
    pub quick: bool,
    /// Base seed the others are derived from.
    pub seed: u64,
    /// Seed of the training recordings.
    pub train_seed: u64,
    /// Seed of the random test positions.
    pub test_positions_seed: u64,
    /// Seed of the test recordings.
    pub test_seed: u64,
    /// Seed of the observation noise of Tabs. 5–6.
    pub noise_seed: u64,
    /// Table rows evaluated.
    pub settings: Vec<Setting>,
    /// Repetitions recorded per exemplar (≥ every setting's `R`).
    pub train_repetitions: usize,
    /// Random test positions.
    pub test_positions: usize,
    /// Repetitions per test position (≥ 2 for the intrinsic errors).
    pub test_repetitions: usize,
    /// Samples every sequence is resampled to (paper 03: 50).
    pub n_samples: usize,
    /// Nominal duration of a resampled sequence (s; paper 03: 2 s).
    pub duration_s: f64,
    /// Noise levels of Tabs. 5–6 (σ per coordinate, m).
    pub noise_sigmas_m: Vec<f64>,
    /// Variance floor of the HMMs (m²).
    pub variance_floor_m2: f64,
    /// Baum-Welch iterations of the global model.
    pub global_iterations: usize,
    /// Covariances of the global model, whose responsibilities align the exemplars.
    pub global_covariance: CovarianceKind,
    /// Covariances of the exemplar models (the synchronising step's re-estimate).
    pub exemplar_covariance: CovarianceKind,
    /// Exemplars keep the global model's transitions (paper 03 §4.2 re-estimates only
    /// the output densities in the synchronising step); `false` keeps the transitions
    /// that step re-estimates.
    pub shared_transitions: bool,
    /// Recognition settings.
    pub recog: RecogParams,
    /// Widen the models by the estimated observation noise before recognition
    /// ([`Exemplars::recognise`]).
    pub noise_adaptive: bool,
    /// Smallest observation σ the models are widened by (m). Chosen on training data
    /// only: recognition of held-out *training* repetitions (those beyond `R`, and the
    /// middle exemplars for E = 4) with 0, 0.5, 1, 2, 4 cm; 2 cm had the lowest mean
    /// error. It keeps the very sharp likelihood peaks of noise-free data (paper 02
    /// §5.3) from trapping the search.
    pub min_observation_sigma_m: f64,
    /// Sequences timed for `recognise_ms`.
    pub timed_recognitions: usize,
    /// Log-likelihood evaluations timed for `loglik_us_t100_n20`.
    pub timed_logliks: usize,
}

impl Eval2007Config {
    /// The paper's protocol (`quick = false`: all six rows, 10 positions, σ = 5, 10,
    /// 15 cm) or a quick one (the (16, 6, 6) row, 5 positions, σ = 15 cm).
    pub fn new(quick: bool) -> Self {
        let settings = if quick {
            vec![PAPER_SETTINGS[0]]
        } else {
            PAPER_SETTINGS.to_vec()
        };
        let train_repetitions = settings.iter().map(|s| s.repetitions).max().unwrap_or(9);
        Eval2007Config {
            quick,
            seed: DEFAULT_SEED,
            train_seed: 0,
            test_positions_seed: 0,
            test_seed: 0,
            noise_seed: 0,
            settings,
            train_repetitions,
            test_positions: if quick { 5 } else { 10 },
            test_repetitions: 4,
            n_samples: 50,
            duration_s: 2.0,
            noise_sigmas_m: if quick {
                vec![0.15]
            } else {
                vec![0.05, 0.10, 0.15]
            },
            variance_floor_m2: 1e-5,
            global_iterations: 30,
            global_covariance: CovarianceKind::Full,
            exemplar_covariance: CovarianceKind::Diagonal,
            shared_transitions: true,
            recog: RecogParams::default(),
            noise_adaptive: true,
            min_observation_sigma_m: 0.02,
            timed_recognitions: if quick { 4 } else { 20 },
            timed_logliks: if quick { 200 } else { 2000 },
        }
        .with_seed(DEFAULT_SEED)
    }

    /// The same protocol with every seed derived from `seed`: training, test positions,
    /// test recordings and noise use the independent streams `item_seed(seed, 1..=4)`.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self.train_seed = item_seed(seed, 1);
        self.test_positions_seed = item_seed(seed, 2);
        self.test_seed = item_seed(seed, 3);
        self.noise_seed = item_seed(seed, 4);
        self
    }

    /// Checks the settings.
    pub fn check(&self) -> Result<()> {
        let bad = |name: &'static str, value: f64, reason: &'static str| {
            Err(Error::InvalidParameter {
                name,
                value,
                reason,
            })
        };
        if self.settings.is_empty() {
            return Err(Error::Empty {
                what: "table rows (settings)",
            });
        }
        for s in &self.settings {
            if s.exemplars != 4 && s.exemplars != 6 {
                return bad(
                    "exemplars",
                    s.exemplars as f64,
                    "paper 03 uses 4 (outer) or 6 exemplars",
                );
            }
            if s.repetitions == 0 || s.repetitions > self.train_repetitions {
                return bad(
                    "repetitions",
                    s.repetitions as f64,
                    "must be between 1 and the recorded training repetitions",
                );
            }
            if s.states < 2 || s.states > self.n_samples {
                return bad(
                    "states",
                    s.states as f64,
                    "need 2 ≤ N ≤ samples per sequence (left-right path)",
                );
            }
        }
        if self.test_positions == 0 {
            return Err(Error::Empty {
                what: "test positions",
            });
        }
        if self.test_repetitions < 2 {
            return bad(
                "test_repetitions",
                self.test_repetitions as f64,
                "intrinsic errors need at least 2 repetitions per position",
            );
        }
        if self.n_samples < 2 {
            return bad("n_samples", self.n_samples as f64, "need at least 2");
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return bad("duration_s", self.duration_s, "must be finite and positive");
        }
        if !(self.variance_floor_m2.is_finite() && self.variance_floor_m2 > 0.0) {
            return bad(
                "variance_floor_m2",
                self.variance_floor_m2,
                "must be finite and positive",
            );
        }
        if !(self.min_observation_sigma_m.is_finite() && self.min_observation_sigma_m >= 0.0) {
            return bad(
                "min_observation_sigma_m",
                self.min_observation_sigma_m,
                "must be finite and non-negative",
            );
        }
        if let Some(s) = self
            .noise_sigmas_m
            .iter()
            .find(|s| !(s.is_finite() && **s > 0.0))
        {
            return bad(
                "noise_sigmas_m",
                *s,
                "noise levels must be finite and positive",
            );
        }
        let seeds = [
            self.train_seed,
            self.test_positions_seed,
            self.test_seed,
            self.noise_seed,
        ];
        for (i, a) in seeds.iter().enumerate() {
            if seeds[i + 1..].contains(a) {
                return bad(
                    "seeds",
                    *a as f64,
                    "training, test-position, test and noise seeds must differ",
                );
            }
        }
        Ok(())
    }

    /// Time step of a resampled sequence (s).
    pub fn dt_s(&self) -> f64 {
        self.duration_s / (self.n_samples - 1).max(1) as f64
    }
}

/// The recordings of one action.
#[derive(Debug, Clone)]
pub struct ActionData {
    /// The action.
    pub action: Action,
    /// The generator's settings (table geometry).
    pub params: GeneratorParams,
    /// Exemplar positions `(u, v)` ([`raster`]`(3, 2)`).
    pub exemplar_uvs: Vec<[f64; 2]>,
    /// Training recordings, position-major: `i · train_repetitions + r`.
    pub train: Vec<Recording>,
    /// `train`, resampled.
    pub train_seqs: Vec<Trajectory>,
    /// Test positions `(u, v)`.
    pub test_uvs: Vec<[f64; 2]>,
    /// Test recordings, position-major: `j · test_repetitions + r`.
    pub test: Vec<Recording>,
    /// `test`, resampled.
    pub test_seqs: Vec<Trajectory>,
    /// Repetitions per training position.
    pub train_repetitions: usize,
    /// Repetitions per test position.
    pub test_repetitions: usize,
}

/// The random test positions of a configuration.
pub fn test_positions(config: &Eval2007Config) -> Vec<[f64; 2]> {
    random_positions(
        config.test_positions,
        &mut rng_from_seed(config.test_positions_seed),
    )
}

/// Records and resamples the training and test data of `action`.
pub fn generate(config: &Eval2007Config, gen: &Generator, action: Action) -> Result<ActionData> {
    let exemplar_uvs = raster(3, 2)?;
    let test_uvs = test_positions(config);
    let train = gen.record_many(
        action,
        &exemplar_uvs,
        config.train_repetitions,
        config.train_seed,
    )?;
    let test = gen.record_many(action, &test_uvs, config.test_repetitions, config.test_seed)?;
    let rs = |recs: &[Recording]| {
        recs.par_iter()
            .map(|r| resample(r, config.n_samples))
            .collect::<Result<Vec<_>>>()
    };
    Ok(ActionData {
        action,
        params: gen.params().clone(),
        train_seqs: rs(&train)?,
        test_seqs: rs(&test)?,
        exemplar_uvs,
        train,
        test_uvs,
        test,
        train_repetitions: config.train_repetitions,
        test_repetitions: config.test_repetitions,
    })
}

/// The trained, aligned exemplar models of one setting.
#[derive(Debug, Clone)]
pub struct Exemplars {
    /// The setting.
    pub setting: Setting,
    /// Table parameters of the exemplars, in grid order.
    pub uvs: Vec<[f64; 2]>,
    /// Table positions (world x, y; m) of the exemplars, in grid order.
    pub points: Vec<[f64; 2]>,
    /// The aligned models, in grid order.
    pub models: Vec<Hmm>,
    /// The grid for recognition (and bilinear synthesis).
    pub grid: ExemplarGrid,
    /// Samples of a synthesized movement.
    pub n_samples: usize,
    /// Time step of a synthesized movement (s).
    pub dt_s: f64,
    table: GeneratorParams,
}

fn table_xy(p: &GeneratorParams, uv: [f64; 2]) -> [f64; 2] {
    let q = p.table_point(uv[0], uv[1]);
    [q.x, q.y]
}

/// The model with every covariance replaced by its diagonal (floored): the diagonal
/// re-estimate of the same responsibilities.
fn diagonalised(m: &Hmm, config: &Eval2007Config) -> Result<Hmm> {
    let floor = config.variance_floor_m2;
    let emissions = m
        .emissions()
        .iter()
        .map(|g| {
            Gaussian::diagonal(
                g.mean().clone(),
                g.covariance().diagonal().map(|v: f64| v.max(floor)),
            )
        })
        .collect::<std::result::Result<Vec<_>, _>>()?;
    m.with_emissions(emissions)
}

/// Trains the synchronised exemplar models of `setting` on the first `R` repetitions
/// of its exemplars (module docs).
pub fn train(data: &ActionData, setting: &Setting, config: &Eval2007Config) -> Result<Exemplars> {
    let chosen: Vec<usize> = if setting.exemplars == 4 {
        CORNERS_OF_3X2.to_vec()
    } else {
        (0..data.exemplar_uvs.len()).collect()
    };
    if setting.repetitions > data.train_repetitions {
        return Err(Error::InvalidParameter {
            name: "repetitions",
            value: setting.repetitions as f64,
            reason: "more repetitions than recorded",
        });
    }
    let groups: Vec<Vec<&[f64]>> = chosen
        .iter()
        .map(|&i| {
            (0..setting.repetitions)
                .map(|r| data.train_seqs[i * data.train_repetitions + r].values())
                .collect()
        })
        .collect();
    let all: Vec<&[f64]> = groups.iter().flatten().copied().collect();
    let dim = data.train_seqs.first().map_or(0, Trajectory::dim);
    let init = Hmm::left_right_from_segments(
        &all,
        dim,
        setting.states,
        config.global_covariance,
        config.variance_floor_m2,
    )?;
    let params = SyncParams {
        global: BaumWelch {
            max_iterations: config.global_iterations,
            tolerance: 1e-6,
            covariance: config.global_covariance,
            variance_floor: config.variance_floor_m2,
            ..BaumWelch::default()
        },
        extra_iterations: 0,
    };
    let sync = train_synchronized(init, &groups, &params)?;
    let models = sync
        .exemplars
        .iter()
        .map(|m| {
            // Paper 03 §4.2: the synchronising M-step re-estimates the output densities
            // only; the exemplars keep the global model's transitions (module docs).
            let m = if config.shared_transitions {
                m.with_transitions(sync.global.transitions().clone())?
            } else {
                m.clone()
            };
            match (config.global_covariance, config.exemplar_covariance) {
                (CovarianceKind::Full, CovarianceKind::Diagonal) => diagonalised(&m, config),
                _ => Ok(m),
            }
        })
        .collect::<Result<Vec<_>>>()?;
    let uvs: Vec<[f64; 2]> = chosen.iter().map(|&i| data.exemplar_uvs[i]).collect();
    let (us, vs) = if setting.exemplars == 4 {
        (vec![0.0, 1.0], vec![0.0, 1.0])
    } else {
        (vec![0.0, 0.5, 1.0], vec![0.0, 1.0])
    };
    // The grid order (v-major, u fastest) is the raster order of `chosen`.
    for (k, uv) in uvs.iter().enumerate() {
        let expect = [us[k % us.len()], vs[k / us.len()]];
        if (uv[0] - expect[0]).abs() > 1e-12 || (uv[1] - expect[1]).abs() > 1e-12 {
            return Err(Error::InvalidParameter {
                name: "exemplar layout",
                value: k as f64,
                reason: "exemplars are not in the grid order of raster(3, 2)",
            });
        }
    }
    let grid = ExemplarGrid::new(us, vs, models.clone())?;
    Ok(Exemplars {
        setting: *setting,
        points: uvs.iter().map(|uv| table_xy(&data.params, *uv)).collect(),
        uvs,
        models,
        grid,
        n_samples: config.n_samples,
        dt_s: config.dt_s(),
        table: data.params.clone(),
    })
}

/// Paper 03 §4.4's choice for table position `p` (world x, y; m): the indices of the
/// three exemplars with the nearest positions that are not collinear (the two nearest,
/// then the nearest one off their line), and the weights
/// `(1 − u − v, u, v)` with `p − p¹ = [p² − p¹ | p³ − p¹] (u, v)ᵀ` solved by least
/// squares.
pub fn nearest_three(points: &[[f64; 2]], p: [f64; 2]) -> Result<([usize; 3], [f64; 3])> {
    if points.len() < 3 {
        return Err(Error::InvalidParameter {
            name: "exemplars",
            value: points.len() as f64,
            reason: "affine synthesis needs at least 3 exemplars",
        });
    }
    let dist = |q: &[f64; 2]| (q[0] - p[0]).hypot(q[1] - p[1]);
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| {
        dist(&points[a])
            .total_cmp(&dist(&points[b]))
            .then(a.cmp(&b))
    });
    let v =
        |a: usize, b: usize| Vector2::new(points[b][0] - points[a][0], points[b][1] - points[a][1]);
    let (i1, i2) = (order[0], order[1]);
    let e2 = v(i1, i2);
    let i3 = order[2..]
        .iter()
        .copied()
        .find(|&k| {
            let e3 = v(i1, k);
            let cross = e2.x * e3.y - e2.y * e3.x;
            cross.abs() > 1e-6 * e2.norm() * e3.norm()
        })
        .ok_or(Error::InvalidParameter {
            name: "exemplar positions",
            value: points.len() as f64,
            reason: "all exemplar positions are collinear",
        })?;
    let a = Matrix2::from_columns(&[e2, v(i1, i3)]);
    let b = Vector2::new(p[0] - points[i1][0], p[1] - points[i1][1]);
    // Least squares (normal equations); the 2 × 2 system is regular here.
    let ata = a.transpose() * a;
    let x =
        ata.try_inverse()
            .map(|inv| inv * a.transpose() * b)
            .ok_or(Error::InvalidParameter {
                name: "exemplar positions",
                value: 0.0,
                reason: "degenerate exemplar triangle",
            })?;
    Ok(([i1, i2, i3], affine3_weights(x[0], x[1])))
}

/// Robust estimate of the white observation noise σ (m) of a row-major `T × D`
/// sequence: the median absolute second difference over samples and channels,
/// `σ̂ = median|x_{t+1} − 2x_t + x_{t−1}| / (0.6745 · √6)` (MAD of a Gaussian; the
/// second difference of white noise has variance 6σ²). Smooth movements have small
/// second differences almost everywhere, so the median sees the noise.
pub fn noise_sigma_estimate(seq: &[f64], dim: usize) -> f64 {
    if dim == 0 {
        return 0.0;
    }
    let t_len = seq.len() / dim;
    if t_len < 3 {
        return 0.0;
    }
    let mut d2: Vec<f64> = Vec::with_capacity((t_len - 2) * dim);
    for t in 1..t_len - 1 {
        for c in 0..dim {
            let x = |k: usize| seq[k * dim + c];
            d2.push((x(t + 1) - 2.0 * x(t) + x(t - 1)).abs());
        }
    }
    d2.sort_by(f64::total_cmp);
    d2[d2.len() / 2] / (0.6745 * 6f64.sqrt())
}

impl Exemplars {
    /// Recovers `(u, v)` of a resampled sequence ([`ExemplarGrid::recognise`]). With
    /// `noise_adaptive`, the observation noise σ̂ of the sequence is estimated
    /// ([`noise_sigma_estimate`]), raised to at least `min_sigma_m`, and every exemplar
    /// covariance is widened by `σ̂² I` first: the likelihood of a noisy observation `x + n`, `n ~ N(0, σ̂² I)`, under a
    /// Gaussian state is `N(μ, Σ + σ̂² I)`. Nothing about the test data but the
    /// sequence itself is used.
    pub fn recognise(
        &self,
        seq: &[f64],
        params: &RecogParams,
        noise_adaptive: bool,
        min_sigma_m: f64,
    ) -> Result<crate::recognize::Recognition> {
        if !noise_adaptive {
            return self.grid.recognise(seq, params);
        }
        let dim = self.models.first().map_or(0, Hmm::dim);
        let s2 = noise_sigma_estimate(seq, dim).max(min_sigma_m).powi(2);
        let widened = self
            .models
            .iter()
            .map(|m| {
                let em = m
                    .emissions()
                    .iter()
                    .map(|g| {
                        if g.is_diagonal() {
                            Gaussian::diagonal(
                                g.mean().clone(),
                                g.covariance().diagonal().add_scalar(s2),
                            )
                        } else {
                            let n = g.covariance().nrows();
                            Gaussian::new(
                                g.mean().clone(),
                                g.covariance() + nalgebra::DMatrix::identity(n, n) * s2,
                            )
                        }
                    })
                    .collect::<std::result::Result<Vec<_>, _>>()?;
                m.with_emissions(em)
            })
            .collect::<Result<Vec<_>>>()?;
        let (us, vs) = self.grid.axes();
        ExemplarGrid::new(us.to_vec(), vs.to_vec(), widened)?.recognise(seq, params)
    }

    /// The model of paper 03 §4.4 at table parameter `uv`.
    pub fn affine_model(&self, uv: [f64; 2]) -> Result<Hmm> {
        let (idx, w) = nearest_three(&self.points, table_xy(&self.table, uv))?;
        interpolate(&idx.map(|i| &self.models[i]), &w)
    }

    /// The synthesized movement (paper 03 §4.4) at table parameter `uv`.
    pub fn synthesize_affine(&self, uv: [f64; 2]) -> Result<Trajectory> {
        synthesize(&self.affine_model(uv)?, self.n_samples, self.dt_s)
    }

    /// The synthesized movement of the grid's bilinear cell model at `uv` (variant).
    pub fn synthesize_bilinear(&self, uv: [f64; 2]) -> Result<Trajectory> {
        synthesize(
            &self.grid.model_at(uv[0], uv[1])?,
            self.n_samples,
            self.dt_s,
        )
    }

    /// The table point (world, m) of table parameter `uv`: the bilinear interpolation
    /// of the exemplars' labelled positions (exact, as the labels lie on a raster of
    /// the linear table parameterisation).
    pub fn table_point(&self, uv: [f64; 2]) -> [f64; 3] {
        self.table.table_point(uv[0], uv[1]).coords.into()
    }
}

/// Position of marker `m` at the stop of a movement: the slowest sample (central
/// differences) within the middle [`STOP_WINDOW`] of the movement, where the hold of a
/// reach lies. (The farthest point from the start is no stop: for near targets the
/// hand is lifted higher in transit than where it stops.)
pub fn marker_at_stop(traj: &Trajectory, m: usize) -> Result<[f64; 3]> {
    if 3 * m + 3 > traj.dim() {
        return Err(Error::DimensionMismatch {
            what: "marker index vs. trajectory channels",
            expected: 3 * m + 3,
            got: traj.dim(),
        });
    }
    let n = traj.len();
    if n < 3 {
        return Err(Error::InvalidParameter {
            name: "trajectory length",
            value: n as f64,
            reason: "a stop needs at least 3 samples",
        });
    }
    let at = |k: usize| {
        let s = &traj.values()[k * traj.dim()..];
        Vector3::new(s[3 * m], s[3 * m + 1], s[3 * m + 2])
    };
    let lo = ((STOP_WINDOW[0] * (n - 1) as f64).round() as usize).max(1);
    let hi = ((STOP_WINDOW[1] * (n - 1) as f64).round() as usize).min(n - 2);
    let mut best = (f64::INFINITY, at(n / 2));
    for k in lo..=hi.max(lo) {
        let speed = (at(k + 1) - at(k - 1)).norm();
        if speed < best.0 {
            best = (speed, at(k));
        }
    }
    Ok(best.1.into())
}

/// Fraction of a movement (start, end) searched for its stop by [`marker_at_stop`]:
/// the generator's hold lies at 44–56 % of a movement (±jitter).
pub const STOP_WINDOW: [f64; 2] = [0.3, 0.7];

/// Mean and sample standard deviation (cm) of a set of distances (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    /// Mean (cm).
    pub mean_cm: f64,
    /// Sample standard deviation (cm).
    pub std_cm: f64,
    /// Number of values.
    pub n: usize,
}

impl Stat {
    /// Statistics of `values_m` (metres), reported in cm.
    pub fn of_m(values_m: &[f64]) -> Stat {
        let n = values_m.len();
        if n == 0 {
            return Stat {
                mean_cm: f64::NAN,
                std_cm: f64::NAN,
                n,
            };
        }
        let mean = values_m.iter().sum::<f64>() / n as f64;
        let var = if n > 1 {
            values_m.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        Stat {
            mean_cm: 100.0 * mean,
            std_cm: 100.0 * var.sqrt(),
            n,
        }
    }
}

/// Recognition errors of one noise level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recog {
    /// σ of the added noise (m; 0 = noise-free).
    pub sigma_m: f64,
    /// Recognised vs. true table point (grasping: Tab. 3/5; pointing: Tab. 4/6 upper).
    pub table: Stat,
    /// Fingertip at the stop of the movement synthesized at the recognised parameter
    /// vs. the recording's fingertip stop (pointing only; Tab. 4/6 lower block).
    pub fingertip: Option<Stat>,
    /// Recovered `(u, v)` per test recording.
    pub recovered_uv: Vec<[f64; 2]>,
    /// Mean log-likelihood evaluations per recognition.
    pub mean_evaluations: f64,
}

/// The results of one table row for one action.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RowResult {
    /// The row.
    pub setting: Setting,
    /// The action.
    pub action: Action,
    /// Synthesis error of §4.4 (Tabs. 1–2): over positions of the per-position mean.
    pub synth: Stat,
    /// Per-position synthesis errors (cm).
    pub synth_per_position_cm: Vec<f64>,
    /// Synthesis error of the bilinear grid model (variant).
    pub synth_bilinear: Stat,
    /// Noise-free recognition first, then one entry per noise level.
    pub recog: Vec<Recog>,
}

/// Everything the protocol measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Eval2007Output {
    /// Table rows × actions (settings in the configuration's order, grasping first).
    pub rows: Vec<RowResult>,
    /// Intrinsic errors of the test recordings per action.
    pub intrinsic: Vec<(Action, IntrinsicErrors)>,
    /// The random test positions `(u, v)`.
    pub test_uvs: Vec<[f64; 2]>,
    /// Movement-type classification rate (%) of all noise-free test recordings by the
    /// larger maximised likelihood, under the first setting's models.
    pub class_rate_pct: f64,
    /// The setting `class_rate_pct` and `recognise_ms` refer to.
    pub class_setting: Setting,
    /// One log-likelihood of a 100 × 21 sequence under a 20-state duration model
    /// (stays 4–6, diagonal covariances), µs.
    pub loglik_us_t100_n20: f64,
    /// The same with full covariances, µs.
    pub loglik_us_t100_n20_full: f64,
    /// One full recognition (parameter under both types + type), ms, single thread.
    pub recognise_ms: f64,
    /// Wall time of the protocol (s).
    pub eval_s: f64,
}

impl Eval2007Output {
    /// The row of `setting` and `action`.
    pub fn row(&self, setting: &Setting, action: Action) -> Option<&RowResult> {
        self.rows
            .iter()
            .find(|r| r.setting == *setting && r.action == action)
    }

    /// The intrinsic errors of `action`.
    pub fn intrinsic_of(&self, action: Action) -> Option<&IntrinsicErrors> {
        self.intrinsic
            .iter()
            .find(|(a, _)| *a == action)
            .map(|(_, e)| e)
    }
}

fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    (Vector3::from(a) - Vector3::from(b)).norm()
}

/// Synthesis errors (m) per test position of one model family.
fn synthesis_errors(
    data: &ActionData,
    synth: impl Fn([f64; 2]) -> Result<Trajectory> + Sync,
) -> Result<Vec<f64>> {
    data.test_uvs
        .par_iter()
        .enumerate()
        .map(|(j, uv)| {
            let s = synth(*uv)?;
            let reps = &data.test_seqs[j * data.test_repetitions..(j + 1) * data.test_repetitions];
            let mut sum = 0.0;
            for t in reps {
                sum += mean_marker_distance(&s, t)?;
            }
            Ok(sum / reps.len() as f64)
        })
        .collect()
}

/// The test sequence `k` of `data`, with noise `sigma_m` (0: none) from the item's own
/// stream.
fn observed(data: &ActionData, k: usize, sigma_m: f64, noise_seed: u64) -> Vec<f64> {
    let clean = data.test_seqs[k].values();
    if sigma_m == 0.0 {
        return clean.to_vec();
    }
    let mut rng = item_rng(noise_seed, k as u64);
    clean
        .iter()
        .map(|x| {
            let z: f64 = StandardNormal.sample(&mut rng);
            x + sigma_m * z
        })
        .collect()
}

fn recognition(
    data: &ActionData,
    ex: &Exemplars,
    sigma_m: f64,
    noise_seed: u64,
    config: &Eval2007Config,
    fingertip_marker: Option<usize>,
) -> Result<Recog> {
    let items: Vec<(f64, f64, [f64; 2], usize)> = (0..data.test.len())
        .into_par_iter()
        .map(|k| {
            let seq = observed(data, k, sigma_m, noise_seed);
            let r = ex.recognise(
                &seq,
                &config.recog,
                config.noise_adaptive,
                config.min_observation_sigma_m,
            )?;
            let uv = [r.u, r.v];
            let rec = &data.test[k];
            let table = dist3(ex.table_point(uv), rec.table_point);
            let tip = match (fingertip_marker, rec.fingertip_stop) {
                (Some(m), Some(stop)) => {
                    let s = ex.synthesize_affine(uv)?;
                    dist3(marker_at_stop(&s, m)?, stop)
                }
                _ => f64::NAN,
            };
            Ok((table, tip, uv, r.evaluations))
        })
        .collect::<Result<Vec<_>>>()?;
    let table: Vec<f64> = items.iter().map(|i| i.0).collect();
    let tips: Vec<f64> = items
        .iter()
        .map(|i| i.1)
        .filter(|x| x.is_finite())
        .collect();
    Ok(Recog {
        sigma_m,
        table: Stat::of_m(&table),
        fingertip: (!tips.is_empty()).then(|| Stat::of_m(&tips)),
        recovered_uv: items.iter().map(|i| i.2).collect(),
        mean_evaluations: items.iter().map(|i| i.3 as f64).sum::<f64>() / items.len() as f64,
    })
}

fn action_index(a: Action) -> u64 {
    match a {
        Action::Grasping => 0,
        Action::Pointing => 1,
    }
}

fn evaluate_row(config: &Eval2007Config, data: &ActionData, ex: &Exemplars) -> Result<RowResult> {
    let synth = synthesis_errors(data, |uv| ex.synthesize_affine(uv))?;
    let synth_bilinear = synthesis_errors(data, |uv| ex.synthesize_bilinear(uv))?;
    let tip = match data.action {
        Action::Pointing => Some(fingertip_index(data)?),
        Action::Grasping => None,
    };
    let mut levels = vec![0.0];
    levels.extend(config.noise_sigmas_m.iter().copied());
    let recog = levels
        .iter()
        .enumerate()
        .map(|(l, &sigma)| {
            // Noise stream per (action, level): the same draws for every table row.
            let seed = item_seed(
                item_seed(config.noise_seed, action_index(data.action)),
                l as u64,
            );
            recognition(data, ex, sigma, seed, config, tip)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(RowResult {
        setting: ex.setting,
        action: data.action,
        synth: Stat::of_m(&synth),
        synth_per_position_cm: synth.iter().map(|x| 100.0 * x).collect(),
        synth_bilinear: Stat::of_m(&synth_bilinear),
        recog,
    })
}

fn fingertip_index(data: &ActionData) -> Result<usize> {
    data.train
        .first()
        .and_then(|r| r.marker_names.iter().position(|n| n == FINGERTIP_MARKER))
        .ok_or(Error::InvalidParameter {
            name: "marker layout",
            value: f64::NAN,
            reason: "the recordings have no index-tip marker",
        })
}

/// Median per-call time (µs) of `f` over `batches` batches of `calls` calls.
fn time_us(batches: usize, calls: usize, mut f: impl FnMut() -> Result<()>) -> Result<f64> {
    f()?; // warm-up
    let mut per = Vec::with_capacity(batches);
    for _ in 0..batches {
        let t = Instant::now();
        for _ in 0..calls {
            f()?;
        }
        per.push(t.elapsed().as_secs_f64() * 1e6 / calls.max(1) as f64);
    }
    per.sort_by(f64::total_cmp);
    Ok(per[per.len() / 2])
}

/// Times one log-likelihood of a 100-sample, 21-D sequence under a 20-state model with
/// stays of 4–6 steps (paper 02's model size), initialised from the training data.
fn time_loglik(data: &ActionData, config: &Eval2007Config, kind: CovarianceKind) -> Result<f64> {
    let seqs = data
        .train
        .iter()
        .take(12)
        .map(|r| resample(r, 100))
        .collect::<Result<Vec<_>>>()?;
    let refs: Vec<&[f64]> = seqs.iter().map(Trajectory::values).collect();
    let dim = seqs.first().map_or(0, Trajectory::dim);
    let model = Hmm::left_right_with_durations_from_segments(
        &refs,
        dim,
        20,
        4,
        6,
        kind,
        config.variance_floor_m2,
    )?;
    let mut ws = Workspace::new();
    let seq = refs[refs.len() - 1];
    let calls = (config.timed_logliks / 10).max(1);
    time_us(10, calls, || model.log_likelihood(seq, &mut ws).map(|_| ()))
}

/// The movement type of `seq`: the index of the exemplar set (one per type) whose
/// maximised likelihood is largest, each recognised as [`Exemplars::recognise`] does
/// (the parameter and the type: one "full recognition").
pub fn classify_type(types: &[Exemplars], seq: &[f64], config: &Eval2007Config) -> Result<usize> {
    let mut best = (0, f64::NEG_INFINITY);
    for (i, ex) in types.iter().enumerate() {
        let r = ex.recognise(
            seq,
            &config.recog,
            config.noise_adaptive,
            config.min_observation_sigma_m,
        )?;
        if r.log_likelihood > best.1 {
            best = (i, r.log_likelihood);
        }
    }
    Ok(best.0)
}

/// Runs the protocol (module docs).
pub fn run(config: &Eval2007Config) -> Result<Eval2007Output> {
    config.check()?;
    let start = Instant::now();
    let gen = Generator::new(GeneratorParams::herzog2007())?;
    let actions = [Action::Grasping, Action::Pointing];
    let data = actions
        .iter()
        .map(|&a| generate(config, &gen, a))
        .collect::<Result<Vec<_>>>()?;
    let intrinsic = data
        .iter()
        .map(|d| Ok((d.action, intrinsic_errors(&d.test, config.n_samples)?)))
        .collect::<Result<Vec<_>>>()?;
    let jobs: Vec<(usize, usize)> = (0..config.settings.len())
        .flat_map(|s| (0..data.len()).map(move |a| (s, a)))
        .collect();
    let trained = jobs
        .par_iter()
        .map(|&(s, a)| train(&data[a], &config.settings[s], config))
        .collect::<Result<Vec<_>>>()?;
    let rows = jobs
        .par_iter()
        .zip(&trained)
        .map(|(&(_, a), ex)| evaluate_row(config, &data[a], ex))
        .collect::<Result<Vec<_>>>()?;

    // Classification and the recognition timing under the first setting's models.
    let class_setting = config.settings[0];
    let types = &trained[..data.len()];
    let labelled: Vec<(usize, &Trajectory)> = data
        .iter()
        .enumerate()
        .flat_map(|(a, d)| d.test_seqs.iter().map(move |t| (a, t)))
        .collect();
    let correct = labelled
        .par_iter()
        .map(|(a, t)| Ok(usize::from(classify_type(types, t.values(), config)? == *a)))
        .collect::<Result<Vec<_>>>()?
        .iter()
        .sum::<usize>();
    let class_rate_pct = 100.0 * correct as f64 / labelled.len() as f64;
    let timed: Vec<&Trajectory> = labelled
        .iter()
        .map(|x| x.1)
        .step_by((labelled.len() / config.timed_recognitions.max(1)).max(1))
        .take(config.timed_recognitions.max(1))
        .collect();
    let t = Instant::now();
    for seq in &timed {
        classify_type(types, seq.values(), config)?;
    }
    let recognise_ms = t.elapsed().as_secs_f64() * 1e3 / timed.len() as f64;
    let loglik_us_t100_n20 = time_loglik(&data[1], config, CovarianceKind::Diagonal)?;
    let loglik_us_t100_n20_full = time_loglik(&data[1], config, CovarianceKind::Full)?;
    Ok(Eval2007Output {
        rows,
        intrinsic,
        test_uvs: data[0].test_uvs.clone(),
        class_rate_pct,
        class_setting,
        loglik_us_t100_n20,
        loglik_us_t100_n20_full,
        recognise_ms,
        eval_s: start.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_three_skips_collinear_and_reproduces_the_point() {
        // Three on a line (y = 0) and one above.
        let pts = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1.0]];
        let (idx, w) = nearest_three(&pts, [0.9, 0.1]).expect("non-collinear set");
        assert!(idx.contains(&3), "{idx:?}");
        let x: f64 = idx.iter().zip(&w).map(|(&i, w)| w * pts[i][0]).sum();
        let y: f64 = idx.iter().zip(&w).map(|(&i, w)| w * pts[i][1]).sum();
        assert!((x - 0.9).abs() < 1e-12 && (y - 0.1).abs() < 1e-12);
        assert!(nearest_three(&pts[..3], [0.5, 0.5]).is_err());
    }

    #[test]
    fn stats_are_in_cm_with_sample_sigma() {
        let s = Stat::of_m(&[0.01, 0.03]);
        assert!((s.mean_cm - 2.0).abs() < 1e-12);
        assert!((s.std_cm - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn config_checks() {
        assert!(Eval2007Config::new(true).check().is_ok());
        let mut c = Eval2007Config::new(false);
        c.settings.push(Setting::new(16, 12, 6));
        assert!(c.check().is_err());
        let mut c = Eval2007Config::new(false);
        c.test_seed = c.train_seed;
        assert!(c.check().is_err());
    }
}
