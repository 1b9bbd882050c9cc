//! The multi-cue particle filter of paper 04 (Azad et al. 2007, §II, §III-D, §V).
//!
//! **State.** A particle is a configuration `s` of the [`UpperBody`] (14 DOF) and the
//! configuration it came from one frame earlier, for the motion model.
//!
//! **One frame** ([`ParticleFilter::step`]):
//! 0. *Validation gate* (an extension; `None` turns it off): an observed `c_i` far from the
//!    previous estimate's `f_i` is treated as missing for a few frames
//!    ([`FilterParams::entity_gate_m`]).
//! 1. *Resampling* (§II): `N` particles are drawn from the previous generation with
//!    probability proportional to their weights (systematic resampling: one uniform
//!    number per frame, so the draw is deterministic and `O(N)`).
//! 2. *Prediction*: the first-order linear motion model `s' = s + k_v (s − s_prev)`
//!    (separate `k_v` for the base and the arms) plus Gaussian noise `a_t σ_j` per DOF
//!    `j`, clamped to the joint limits. The noise is *adaptive*:
//!    `a_t = clamp(ω e_{t−1}, a_min, a_max)`, where `e_{t−1}` is the edge error of the
//!    previous frame's best particle (`∈ [0, 1]`, [`crate::cues`]) — more noise while the
//!    model does not match the images, less once it does (§II). Optionally (an
//!    extension; 0 turns it off) a fraction of the particles then steps towards the
//!    observed blobs ([`FilterParams::guided_fraction`]).
//! 3. *Weighting* (§III-D): `ln π_i = Σ_views ln p_g + ln p_d (+ Σ_views ln p_r)`, i.e.
//!    the product of the edge cue in both images (implicit stereo), the 3-D distance cue
//!    on the triangulated hands and head (explicit stereo) and, optionally, the region
//!    cue. Weights are normalised in log space (no underflow).
//! 4. *Estimate*: the weighted mean configuration, and the best particle.
//!
//! Particles are predicted and weighted in parallel (rayon). Every random draw of
//! particle `i` in frame `t` comes from `item_rng(seed, t · N + i)`, and the resampling
//! number from `item_rng(seed ^ RESAMPLE, t)`, so the result does not depend on the
//! number of threads.
//!
//! **Initialisation** (§V: no initial pose given): [`ParticleFilter::initialise`] spreads
//! the particles over a [`Prior`] (the base in a box, turned towards the cameras within a
//! yaw range, every joint uniform within its limits); the distance cue then pulls the
//! hands and the head onto the blobs, and the edge cue aligns the limbs.
//!
//! **Recovery.** If every weight of a frame is zero (all log-weights non-finite: e.g. a
//! view sees nothing of any particle and no entity is observed… or non-finite input),
//! the filter re-initialises from its prior instead of producing NaN, and the estimate
//! says so ([`Estimate::reinitialised`]).

use crate::cues::{
    distance_sum, distance_sum_along_rays, region_error, CueParams, EdgeForm, MapRef,
};
use crate::error::{Error, Result};
use crate::model::{CameraView, ModelWorkspace, UpperBody};
use nalgebra::Point3;
use oac_core::rng::item_rng;
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Particles per parallel work item of the prediction and the weighting: each item
/// makes its scratch once (a model workspace allocates), and 1000 particles still give
/// 31 items to balance over the threads.
const BLOCK: usize = 32;

/// Damping `λ` (m) of the guided proposal's least-squares step.
const GUIDE_DAMPING_M: f64 = 0.05;

/// Mixed into the seed of the resampling draws.
const RESAMPLE_KEY: u64 = 0x5EED_0F2E_5A4D_1E00;
/// Mixed into the seed of the initial draws.
const INIT_KEY: u64 = 0x1417_1A11_5EED_0001;

/// Which cues weigh the particles (§III-B, §III-D; the paper's final choice is edges +
/// distance).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct CueSet {
    /// The edge cue `p_g` in every view.
    pub edge: bool,
    /// The region cue `p_r` in every view that has a foreground map.
    pub region: bool,
    /// The 3-D distance cue `p_d`.
    pub distance: bool,
}

impl CueSet {
    /// The paper's final likelihood (§III-D): edges and distances.
    pub const PAPER: CueSet = CueSet {
        edge: true,
        region: false,
        distance: true,
    };
}

/// Standard deviations of the prediction noise at scale 1 (per frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NoiseParams {
    /// Base translation (m).
    pub base_translation_m: f64,
    /// Base rotation (rad, each Euler angle).
    pub base_rotation_rad: f64,
    /// Every other joint (rad).
    pub joint_rad: f64,
    /// `ω`: the noise scale is `ω ×` the best particle's edge error.
    pub omega: f64,
    /// Smallest noise scale.
    pub min_scale: f64,
    /// Largest noise scale.
    pub max_scale: f64,
}

/// Where [`ParticleFilter::initialise`] spreads the particles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Prior {
    /// Centre of the base position box (world, m).
    pub base_centre: Point3<f64>,
    /// Half sizes of the box (m).
    pub base_half_extent: [f64; 3],
    /// Yaw of the base (rad, about the world z) at the centre of the range.
    pub yaw_rad: f64,
    /// Half width of the yaw range (rad).
    pub yaw_half_range_rad: f64,
}

/// Settings of the filter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FilterParams {
    /// Number of particles `N` (the paper: 1000).
    pub particles: usize,
    /// Cue widths and the edge form.
    pub cues: CueParams,
    /// Which cues are used.
    pub cue_set: CueSet,
    /// Spacing of the projected edge samples (px).
    pub edge_spacing_px: f64,
    /// Spacing of the region samples (px), for the region cue.
    pub region_spacing_px: f64,
    /// `k_v` of the first-order motion model for the arm joints (0: noise only, 1:
    /// constant velocity).
    pub velocity_factor: f64,
    /// `k_v` for the six base DOF (a walking person's pelvis moves at a nearly
    /// constant velocity, the arms do not).
    pub base_velocity_factor: f64,
    /// The prediction noise.
    pub noise: NoiseParams,
    /// The initial distribution.
    pub prior: Prior,
    /// Validation gate of the distance cue (m), `None` for none (the paper): once the
    /// estimate has locked onto part `i` (a frame ended with the estimated `f_i` within
    /// a quarter of the gate of the `c_i` it used), an observed `c_i` farther than this from the
    /// previous frame's estimated `f_i` is treated as missing (`c_i = 0`) — a blob that
    /// jumped to a skin-coloured object of the room or was triangulated from a wrong
    /// stereo match. After [`FilterParams::gate_release_frames`] gated frames (frames
    /// with `c_i` missing do not break the run) the gate lets `c_i` through again and
    /// the part is unlocked, so a filter that lost the part can be pulled back; with 0
    /// the gate never drops anything. Before the first lock (initialisation, and after
    /// a re-initialisation) nothing is gated.
    pub entity_gate_m: Option<f64>,
    /// See [`FilterParams::entity_gate_m`].
    pub gate_release_frames: usize,
    /// Guided proposal — an extension, not in the paper (0: the paper's prediction).
    /// This fraction of the particles, after the motion model, steps its base position
    /// towards the observed head `c_3` and each arm's four joints towards the observed
    /// hand by damped least squares on the hand's Jacobian
    /// ([`UpperBody::entity_jacobian`]), so that the prediction reaches fast hands and a
    /// walking person that the noise alone would not. The weights are the likelihood
    /// as before (the proposal density is not divided out, as in annealed and guided
    /// particle filters for articulated tracking).
    pub guided_fraction: f64,
    /// The fraction of the least-squares step a guided particle takes, in `[0, 1]`.
    pub guided_step: f64,
}

impl FilterParams {
    /// Checks every setting.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first bad setting, [`Error::Empty`] for
    /// zero particles or no cue.
    pub fn check(&self) -> Result<()> {
        if self.particles == 0 {
            return Err(Error::Empty { what: "particles" });
        }
        if !(self.cue_set.edge || self.cue_set.region || self.cue_set.distance) {
            return Err(Error::Empty { what: "cue set" });
        }
        self.cues.check()?;
        let n = &self.noise;
        let positive = [
            ("edge_spacing_px", self.edge_spacing_px),
            ("region_spacing_px", self.region_spacing_px),
            ("noise.min_scale", n.min_scale),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and positive",
                });
            }
        }
        let non_negative = [
            ("velocity_factor", self.velocity_factor),
            ("base_velocity_factor", self.base_velocity_factor),
            ("noise.base_translation_m", n.base_translation_m),
            ("noise.base_rotation_rad", n.base_rotation_rad),
            ("noise.joint_rad", n.joint_rad),
            ("noise.omega", n.omega),
            ("prior.yaw_half_range_rad", self.prior.yaw_half_range_rad),
            ("prior.yaw_rad", self.prior.yaw_rad.abs()),
        ]
        .into_iter()
        .chain(
            self.prior
                .base_half_extent
                .iter()
                .map(|&v| ("prior.base_half_extent", v)),
        );
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and non-negative",
                });
            }
        }
        for (name, v) in [
            ("guided_fraction", self.guided_fraction),
            ("guided_step", self.guided_step),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must lie in [0, 1]",
                });
            }
        }
        if let Some(g) = self.entity_gate_m {
            if !(g.is_finite() && g > 0.0) {
                return Err(Error::InvalidParameter {
                    name: "entity_gate_m",
                    value: g,
                    reason: "must be finite and positive",
                });
            }
        }
        if !(n.max_scale.is_finite() && n.max_scale >= n.min_scale) {
            return Err(Error::InvalidParameter {
                name: "noise.max_scale",
                value: n.max_scale,
                reason: "must be finite and at least min_scale",
            });
        }
        for (k, v) in self.prior.base_centre.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    what: "prior.base_centre",
                    index: k,
                    value: *v,
                });
            }
        }
        Ok(())
    }
}

/// One camera's observation: its view and its maps (§IV).
#[derive(Debug, Clone, Copy)]
pub struct ViewObservation<'a> {
    /// The camera.
    pub view: &'a CameraView,
    /// The spread gradient map, in `[0, 1]`.
    pub gradient: MapRef<'a>,
    /// The foreground map in `[0, 1]` (only for the region cue).
    pub foreground: Option<MapRef<'a>>,
}

/// Everything one frame gives the filter.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// The views (implicit stereo: both images of the pair; one view also works).
    pub views: &'a [ViewObservation<'a>],
    /// `c_1, c_2, c_3` (§III-D): the triangulated left hand, right hand and head, `None`
    /// where not found.
    pub entities: [Option<Point3<f64>>; 3],
}

/// The filter's output for one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimate {
    /// The weighted mean configuration.
    pub mean: Vec<f64>,
    /// The particle of largest weight.
    pub best: Vec<f64>,
    /// The best particle's edge error (mean over views; 1 without edge cue).
    pub best_edge_error: f64,
    /// Effective sample size `1 / Σ π_i²`.
    pub effective_sample_size: f64,
    /// The noise scale used for this frame's prediction.
    pub noise_scale: f64,
    /// Whether the filter had to re-initialise (all weights zero).
    pub reinitialised: bool,
    /// Which observed `c_i` the validation gate dropped ([`FilterParams::entity_gate_m`]).
    pub gated: [bool; 3],
}

/// The particle filter (module docs).
#[derive(Debug, Clone)]
pub struct ParticleFilter {
    body: UpperBody,
    params: FilterParams,
    seed: u64,
    dof: usize,
    /// Per-DOF noise standard deviations at scale 1.
    sigma: Vec<f64>,
    /// The DOF indices of each arm (left, right: flexion, abduction, rotation, elbow),
    /// for the guided proposal; `None` if the model lacks them.
    arm_dofs: Option<[[usize; 4]; 2]>,
    /// Per-DOF limits (`-inf, inf` for the base).
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// Particles: current and previous configuration, `N × dof` each.
    s: Vec<f64>,
    s_prev: Vec<f64>,
    /// Resampling scratch.
    s_next: Vec<f64>,
    s_prev_next: Vec<f64>,
    /// Log-weights, normalised weights, and each particle's edge error.
    log_w: Vec<f64>,
    w: Vec<f64>,
    edge_err: Vec<f64>,
    frame: u64,
    noise_scale: f64,
    initialised: bool,
    /// `f_i` of the previous estimate, for the validation gate.
    last_entities: Option<[Point3<f64>; 3]>,
    /// Consecutive gated frames per entity.
    gated_frames: [usize; 3],
    /// Per part: whether the estimate has locked onto `c_i` (the gate applies).
    locked: [bool; 3],
    ws: ModelWorkspace,
}

impl ParticleFilter {
    /// A filter for `body` with the given settings and seed; call
    /// [`ParticleFilter::initialise`] (or [`ParticleFilter::initialise_at`]) before the
    /// first [`ParticleFilter::step`].
    ///
    /// # Errors
    /// Invalid settings ([`FilterParams::check`]).
    pub fn new(body: UpperBody, params: FilterParams, seed: u64) -> Result<Self> {
        params.check()?;
        let dof = body.dof();
        let mut sigma = Vec::with_capacity(dof);
        let (mut lower, mut upper) = (Vec::with_capacity(dof), Vec::with_capacity(dof));
        for k in 0..dof {
            let base_translation = k < 3;
            let base_rotation = (3..6).contains(&k);
            sigma.push(if base_translation {
                params.noise.base_translation_m
            } else if base_rotation {
                params.noise.base_rotation_rad
            } else {
                params.noise.joint_rad
            });
            match body.model().dof_limits(k) {
                Some(l) => {
                    lower.push(l.lower);
                    upper.push(l.upper);
                }
                None => {
                    lower.push(f64::NEG_INFINITY);
                    upper.push(f64::INFINITY);
                }
            }
        }
        let arm = |side: char| -> Option<[usize; 4]> {
            let mut out = [0; 4];
            for (o, j) in out.iter_mut().zip(crate::motion::arm_joints(side)) {
                *o = body.model().dof_index(&j).ok()?;
            }
            Some(out)
        };
        let arm_dofs = arm('l').zip(arm('r')).map(|(l, r)| [l, r]);
        let n = params.particles;
        Ok(Self {
            seed,
            dof,
            sigma,
            arm_dofs,
            lower,
            upper,
            s: vec![0.0; n * dof],
            s_prev: vec![0.0; n * dof],
            s_next: vec![0.0; n * dof],
            s_prev_next: vec![0.0; n * dof],
            log_w: vec![0.0; n],
            w: vec![1.0 / n as f64; n],
            edge_err: vec![1.0; n],
            frame: 0,
            noise_scale: params.noise.max_scale,
            params,
            initialised: false,
            last_entities: None,
            gated_frames: [0; 3],
            locked: [false; 3],
            ws: body.new_workspace(),
            body,
        })
    }

    /// The settings.
    pub fn params(&self) -> &FilterParams {
        &self.params
    }

    /// The model.
    pub fn body(&self) -> &UpperBody {
        &self.body
    }

    /// The particles' configurations (`N × dof`, particle-major).
    pub fn particles(&self) -> &[f64] {
        &self.s
    }

    /// The normalised weights of the last step.
    pub fn weights(&self) -> &[f64] {
        &self.w
    }

    /// Spreads the particles over the prior (module docs), at rest (`s_prev = s`), with
    /// uniform weights and the largest noise scale.
    pub fn initialise(&mut self) {
        let (n, dof) = (self.params.particles, self.dof);
        let prior = self.params.prior;
        let (lower, upper) = (&self.lower, &self.upper);
        let seed = self.seed ^ INIT_KEY;
        let frame = self.frame;
        self.s.par_chunks_mut(dof).enumerate().for_each(|(i, q)| {
            let mut rng = item_rng(seed, frame * n as u64 + i as u64);
            for (k, v) in q.iter_mut().enumerate() {
                let u: f64 = rng.random::<f64>() * 2.0 - 1.0;
                *v = match k {
                    0..=2 => prior.base_centre[k] + u * prior.base_half_extent[k],
                    3 => prior.yaw_rad + u * prior.yaw_half_range_rad,
                    4 | 5 => 0.0,
                    _ => {
                        let (lo, hi) = (lower[k], upper[k]);
                        if lo.is_finite() && hi.is_finite() {
                            lo + 0.5 * (u + 1.0) * (hi - lo)
                        } else {
                            0.0
                        }
                    }
                };
            }
        });
        self.s_prev.copy_from_slice(&self.s);
        self.w.fill(1.0 / n as f64);
        self.noise_scale = self.params.noise.max_scale;
        self.initialised = true;
        self.last_entities = None;
        self.gated_frames = [0; 3];
        self.locked = [false; 3];
    }

    /// Puts every particle at `q` (a known initial pose, at rest).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for a configuration of the wrong length,
    /// [`Error::NonFinite`] for a non-finite value.
    pub fn initialise_at(&mut self, q: &[f64]) -> Result<()> {
        if q.len() != self.dof {
            return Err(Error::DimensionMismatch {
                what: "initial configuration",
                expected: self.dof,
                got: q.len(),
            });
        }
        if let Some((index, &value)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: "initial configuration",
                index,
                value,
            });
        }
        for chunk in self.s.chunks_mut(self.dof) {
            chunk.copy_from_slice(q);
        }
        self.s_prev.copy_from_slice(&self.s);
        self.w.fill(1.0 / self.params.particles as f64);
        self.noise_scale = self.params.noise.min_scale;
        self.initialised = true;
        self.last_entities = None;
        self.gated_frames = [0; 3];
        self.locked = [false; 3];
        Ok(())
    }

    /// Processes one frame (module docs).
    ///
    /// # Errors
    /// [`Error::Empty`] without views when the edge or region cue is on, or before
    /// initialisation; [`Error::NonFinite`] for a non-finite observed entity.
    pub fn step(&mut self, obs: &Observation<'_>) -> Result<Estimate> {
        if !self.initialised {
            return Err(Error::Empty {
                what: "initialised particle set (call initialise first)",
            });
        }
        let cues = self.params.cue_set;
        if (cues.edge || cues.region) && obs.views.is_empty() {
            return Err(Error::Empty {
                what: "views of the observation",
            });
        }
        for (i, c) in obs.entities.iter().enumerate() {
            if let Some(c) = c {
                if let Some(v) = c.iter().find(|v| !v.is_finite()) {
                    return Err(Error::NonFinite {
                        what: "observed entity",
                        index: i,
                        value: *v,
                    });
                }
            }
        }
        let mut gated = [false; 3];
        let mut entities = obs.entities;
        if let (Some(gate), Some(last)) = (self.params.entity_gate_m, self.last_entities) {
            for i in 0..3 {
                match entities[i] {
                    Some(c) if self.locked[i] && (c - last[i]).norm() > gate => {
                        self.gated_frames[i] += 1;
                        if self.gated_frames[i] <= self.params.gate_release_frames {
                            entities[i] = None;
                            gated[i] = true;
                        } else {
                            self.locked[i] = false;
                        }
                    }
                    Some(_) => self.gated_frames[i] = 0,
                    None => {}
                }
            }
        }
        let obs = &Observation {
            views: obs.views,
            entities,
        };
        if self.frame > 0 {
            self.resample();
        }
        let scale = self.noise_scale;
        self.predict(scale, &obs.entities);
        self.weigh(obs);
        let reinitialised = !self.normalise();
        if reinitialised {
            self.initialise();
            self.weigh(obs);
            if !self.normalise() {
                // Still nothing: keep the uniform weights of the prior.
                self.w.fill(1.0 / self.params.particles as f64);
            }
        }
        let mut estimate = self.estimate(scale, reinitialised);
        estimate.gated = gated;
        self.last_entities = match self.body.pose(&estimate.mean, &mut self.ws) {
            Ok(()) => self.body.entities(&self.ws).ok(),
            Err(_) => None,
        };
        if let (Some(gate), Some(f)) = (self.params.entity_gate_m, self.last_entities) {
            for ((locked, c), f) in self.locked.iter_mut().zip(&obs.entities).zip(&f) {
                *locked |= c.is_some_and(|c| (c - f).norm() <= LOCK_FRACTION * gate);
            }
        }
        let n = &self.params.noise;
        self.noise_scale = (n.omega * estimate.best_edge_error).clamp(n.min_scale, n.max_scale);
        self.frame += 1;
        Ok(estimate)
    }

    /// Systematic resampling into the scratch buffers, then swap.
    fn resample(&mut self) {
        let n = self.params.particles;
        let dof = self.dof;
        let u0: f64 = item_rng(self.seed ^ RESAMPLE_KEY, self.frame).random::<f64>() / n as f64;
        let mut cumulative = 0.0;
        let mut parent = 0;
        for child in 0..n {
            let target = u0 + child as f64 / n as f64;
            while parent + 1 < n && cumulative + self.w[parent] < target {
                cumulative += self.w[parent];
                parent += 1;
            }
            let (src, dst) = (
                parent * dof..(parent + 1) * dof,
                child * dof..(child + 1) * dof,
            );
            self.s_next[dst.clone()].copy_from_slice(&self.s[src.clone()]);
            self.s_prev_next[dst].copy_from_slice(&self.s_prev[src]);
        }
        std::mem::swap(&mut self.s, &mut self.s_next);
        std::mem::swap(&mut self.s_prev, &mut self.s_prev_next);
    }

    /// Motion model and adaptive noise (module docs), and the guided proposal of
    /// [`FilterParams::guided_fraction`], in parallel.
    fn predict(&mut self, scale: f64, entities: &[Option<Point3<f64>>; 3]) {
        let n = self.params.particles as u64;
        let dof = self.dof;
        let (kv_arm, kv_base) = (
            self.params.velocity_factor,
            self.params.base_velocity_factor,
        );
        let (seed, frame) = (self.seed, self.frame);
        let (sigma, lower, upper) = (&self.sigma, &self.lower, &self.upper);
        let guided = match self.arm_dofs {
            Some(arms)
                if self.params.guided_fraction > 0.0 && entities.iter().any(Option::is_some) =>
            {
                Some((arms, self.params.guided_fraction, self.params.guided_step))
            }
            _ => None,
        };
        let body = &self.body;
        // Blocks of particles, so that a block's scratch (only for the guided proposal)
        // is made once, not once per rayon split.
        self.s
            .par_chunks_mut(dof * BLOCK)
            .zip(self.s_prev.par_chunks_mut(dof * BLOCK))
            .enumerate()
            .for_each(|(b, (qs, q_prevs))| {
                let mut scratch = None;
                for (j, (q, q_prev)) in qs.chunks_mut(dof).zip(q_prevs.chunks_mut(dof)).enumerate()
                {
                    let i = (b * BLOCK + j) as u64;
                    let mut rng = item_rng(seed, frame * n + i);
                    for k in 0..dof {
                        let z: f64 = StandardNormal.sample(&mut rng);
                        let kv = if k < 6 { kv_base } else { kv_arm };
                        let v = q[k] + kv * (q[k] - q_prev[k]) + scale * sigma[k] * z;
                        q_prev[k] = q[k];
                        q[k] = v.clamp(lower[k], upper[k]);
                    }
                    if let Some((arms, fraction, step)) = guided {
                        if rng.random::<f64>() < fraction {
                            let (ws, jac) = scratch
                                .get_or_insert_with(|| (body.new_workspace(), body.new_jacobian()));
                            guide(body, &arms, entities, step, q, lower, upper, ws, jac);
                        }
                    }
                }
            });
    }

    /// Log-weights of every particle, in parallel.
    fn weigh(&mut self, obs: &Observation<'_>) {
        let dof = self.dof;
        let params = &self.params;
        let body = &self.body;
        self.s
            .par_chunks(dof * BLOCK)
            .zip(
                self.log_w
                    .par_chunks_mut(BLOCK)
                    .zip(self.edge_err.par_chunks_mut(BLOCK)),
            )
            .for_each(|(qs, (log_ws, edge_errs))| {
                let (mut ws, mut regions) = (body.new_workspace(), Vec::new());
                for (q, (log_w, edge_err)) in qs
                    .chunks(dof)
                    .zip(log_ws.iter_mut().zip(edge_errs.iter_mut()))
                {
                    let (lw, e) = log_likelihood(body, params, obs, q, &mut ws, &mut regions);
                    *log_w = lw;
                    *edge_err = e;
                }
            });
    }

    /// Normalises the weights in log space; `false` if every weight is zero.
    fn normalise(&mut self) -> bool {
        let max = self
            .log_w
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(f64::NEG_INFINITY, f64::max);
        if !max.is_finite() {
            return false;
        }
        let mut total = 0.0;
        for (w, &lw) in self.w.iter_mut().zip(&self.log_w) {
            *w = if lw.is_finite() {
                (lw - max).exp()
            } else {
                0.0
            };
            total += *w;
        }
        for w in &mut self.w {
            *w /= total;
        }
        true
    }

    fn estimate(&self, scale: f64, reinitialised: bool) -> Estimate {
        let dof = self.dof;
        let mut mean = vec![0.0; dof];
        let mut best = 0;
        for (i, (&w, q)) in self.w.iter().zip(self.s.chunks(dof)).enumerate() {
            for (m, v) in mean.iter_mut().zip(q) {
                *m += w * v;
            }
            if w > self.w[best] {
                best = i;
            }
        }
        let ess = 1.0 / self.w.iter().map(|w| w * w).sum::<f64>();
        Estimate {
            mean,
            best: self.s[best * dof..(best + 1) * dof].to_vec(),
            best_edge_error: self.edge_err[best],
            effective_sample_size: ess,
            noise_scale: scale,
            reinitialised,
            gated: [false; 3],
        }
    }
}

/// A part is locked (its validation gate applies) once the estimate ends a frame within
/// this fraction of [`FilterParams::entity_gate_m`] of its `c_i`.
const LOCK_FRACTION: f64 = 0.25;

/// The guided proposal of one particle ([`FilterParams::guided_fraction`]): the base
/// translation moves by `step · (c_3 − f_3)`, then each arm's joints by the damped
/// least-squares step `step · Jᵀ (J Jᵀ + λ² I)⁻¹ (c_h − f_h)` on the hand's 3 × 4
/// position Jacobian (a base translation leaves it unchanged), clamped to the limits.
#[allow(clippy::too_many_arguments)]
fn guide(
    body: &UpperBody,
    arms: &[[usize; 4]; 2],
    c: &[Option<Point3<f64>>; 3],
    step: f64,
    q: &mut [f64],
    lower: &[f64],
    upper: &[f64],
    ws: &mut ModelWorkspace,
    jac: &mut nalgebra::Matrix6xX<f64>,
) {
    if body.pose(q, ws).is_err() {
        return;
    }
    let Ok(f) = body.entities(ws) else {
        return;
    };
    let mut shift = nalgebra::Vector3::zeros();
    if let Some(c3) = c[2] {
        shift = (c3 - f[2]) * step;
        for (k, d) in shift.iter().enumerate() {
            q[k] = (q[k] + d).clamp(lower[k], upper[k]);
        }
    }
    for (h, arm) in arms.iter().enumerate() {
        let Some(ch) = c[h] else {
            continue;
        };
        let Ok(fh) = body.entity_jacobian(ws, h, jac) else {
            continue;
        };
        let e = ch - (fh + shift);
        let j = nalgebra::Matrix3x4::from_fn(|r, col| jac[(r, arm[col])]);
        let a =
            j * j.transpose() + nalgebra::Matrix3::identity() * (GUIDE_DAMPING_M * GUIDE_DAMPING_M);
        let Some(inv) = a.try_inverse() else {
            continue;
        };
        let dq = j.transpose() * (inv * e) * step;
        for (col, &k) in arm.iter().enumerate() {
            q[k] = (q[k] + dq[col]).clamp(lower[k], upper[k]);
        }
    }
}

/// `ln p(z | s)` of one configuration (§III-D) and its edge error (mean over views; 1
/// without the edge cue). A configuration the model cannot pose gets `-inf`.
fn log_likelihood(
    body: &UpperBody,
    params: &FilterParams,
    obs: &Observation<'_>,
    q: &[f64],
    ws: &mut ModelWorkspace,
    regions: &mut Vec<nalgebra::Point2<f64>>,
) -> (f64, f64) {
    if body.pose(q, ws).is_err() {
        return (f64::NEG_INFINITY, 1.0);
    }
    let cues = params.cue_set;
    let mut ln = 0.0;
    let mut edge_sum = 0.0;
    if cues.edge || cues.region {
        for v in obs.views {
            if cues.edge {
                let Ok(e) = body.edge_error(
                    v.view,
                    params.edge_spacing_px,
                    &v.gradient,
                    params.cues.edge_form,
                    ws,
                ) else {
                    return (f64::NEG_INFINITY, 1.0);
                };
                edge_sum += e;
                ln += params.cues.ln_edge(e);
            }
            if cues.region {
                if let Some(fg) = &v.foreground {
                    if body
                        .project_regions(v.view, params.region_spacing_px, ws, regions)
                        .is_err()
                    {
                        return (f64::NEG_INFINITY, 1.0);
                    }
                    ln += params.cues.ln_region(region_error(fg, regions));
                }
            }
        }
    }
    if cues.distance {
        match body.entities(ws) {
            Ok(f) => {
                let d = match obs.views.first() {
                    Some(v) if params.cues.depth_weight != 1.0 => distance_sum_along_rays(
                        &f,
                        &obs.entities,
                        &v.view.centre(),
                        params.cues.depth_weight,
                    ),
                    _ => distance_sum(&f, &obs.entities),
                };
                ln += params.cues.ln_distance(d)
            }
            Err(_) => return (f64::NEG_INFINITY, 1.0),
        }
    }
    let edge = if cues.edge && !obs.views.is_empty() {
        edge_sum / obs.views.len() as f64
    } else {
        1.0
    };
    (ln, edge)
}

impl Default for NoiseParams {
    fn default() -> Self {
        Self {
            base_translation_m: 0.015,
            base_rotation_rad: 0.03,
            joint_rad: 0.05,
            omega: 1.5,
            min_scale: 0.1,
            max_scale: 1.5,
        }
    }
}

impl Default for CueParams {
    fn default() -> Self {
        Self {
            sigma_g: 0.2,
            sigma_r: 0.2,
            sigma_d: 0.05,
            edge_form: EdgeForm::Sad,
            depth_weight: 1.0,
        }
    }
}
