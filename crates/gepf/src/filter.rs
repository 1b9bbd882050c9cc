//! The gradient-enhanced particle filter (§4.3, steps 1–7).
//!
//! Per frame, with the observed points of that frame:
//!
//! 1. only in the first frame: `N` particles around the given initial pose, drawn with
//!    the initial covariance (`d²` for every angle, [`GepfParams::initial_base_sigma_m`]²
//!    for the base translation; the paper: "the initial covariance … equal[s] the
//!    distance d");
//! 2. otherwise `N` particles drawn from the `M` hypotheses of the previous frame in
//!    proportion to their weights (systematic resampling);
//! 3. each propagated by the constant-velocity model `f(z) = z + k_v (z − z_prev)`
//!    (`k_v` = [`GepfParams::velocity_factor`], the paper's 1) plus
//!    Gaussian noise with its hypothesis' own covariance `Σ_i` (in the update
//!    parameters of [`crate::body`]);
//! 4. gradient descent per particle: [`IcpParams::rounds`] rounds of closest points and
//!    damped Gauss-Newton ([`crate::icp`]);
//! 5. the likelihood from the residual: `ln w = −r̄² / (2 σ_w²)` with the mean squared
//!    point residual `r̄²` of the last round and [`GepfParams::likelihood_sigma_m`]
//!    (or, beyond the paper, the depth-map likelihood of [`crate::likelihood`], set
//!    with [`Gepf::set_likelihood`]);
//! 6. merging ([`merge`]): in order of likelihood, each particle not yet merged takes
//!    every remaining particle whose **joint angles** all differ from its own by less
//!    than `d` (4°; the global pose is not compared); the most likely particle of each
//!    group is kept, with its own likelihood;
//! 7. the covariance of each group (eq. 7, [`group_covariance`]) from the group's
//!    particles *before* their descent, about the kept particle after it, reduced by
//!    10 % ([`GepfParams::covariance_decay`]); a group of one keeps its parent's
//!    covariance, reduced the same way; both floored at
//!    [`GepfParams::min_sigma_rad`] / [`GepfParams::min_sigma_m`] so that nearby poses
//!    stay tested.
//!
//! Particles are optimised in parallel (rayon); every draw comes from an RNG derived
//! from `(seed, frame, particle)`, so results do not depend on the thread count.

use crate::body::ArticulatedBody;
use crate::error::{Error, Result};
use crate::icp::{check_points, GradientTracker, IcpParams};
use crate::likelihood::{CellObservation, DepthLikelihood};
use nalgebra::{DMatrix, DVector, Point3};
use oac_core::rng::item_rng;
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Settings of [`Gepf`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GepfParams {
    /// Particles drawn per frame, `N` (the paper: 20 for the arm, 100 for the body).
    pub particles: usize,
    /// The gradient descent of each particle.
    pub icp: IcpParams,
    /// Merge distance `d` (rad; the paper: 4°), also the initial angle σ.
    pub merge_distance_rad: f64,
    /// Covariance factor per frame (the paper: reduced by 10 %, i.e. 0.9).
    pub covariance_decay: f64,
    /// Initial σ of the base translation (m).
    pub initial_base_sigma_m: f64,
    /// Floor of every angle's σ (rad).
    pub min_sigma_rad: f64,
    /// Floor of the base translation's σ (m).
    pub min_sigma_m: f64,
    /// σ_w of the likelihood `exp(−r̄² / 2σ_w²)` (m).
    pub likelihood_sigma_m: f64,
    /// `k_v` of the motion model `f(z) = z + k_v (z − z_prev)`: 1 is the paper's
    /// constant velocity, 0 a random walk.
    pub velocity_factor: f64,
}

impl Default for GepfParams {
    fn default() -> Self {
        Self {
            particles: 20,
            icp: IcpParams {
                rounds: 3,
                ..IcpParams::default()
            },
            merge_distance_rad: 4f64.to_radians(),
            covariance_decay: 0.9,
            initial_base_sigma_m: 0.02,
            min_sigma_rad: 0.5f64.to_radians(),
            min_sigma_m: 0.002,
            likelihood_sigma_m: 0.02,
            velocity_factor: 1.0,
        }
    }
}

impl GepfParams {
    /// [`Error::InvalidParameter`] for zero particles or a non-positive / non-finite
    /// distance, decay, σ or floor; the ICP settings' own checks.
    pub fn check(&self) -> Result<()> {
        if self.particles == 0 {
            return Err(Error::InvalidParameter {
                name: "particles",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        for (name, v) in [
            ("merge_distance_rad", self.merge_distance_rad),
            ("initial_base_sigma_m", self.initial_base_sigma_m),
            ("likelihood_sigma_m", self.likelihood_sigma_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and positive",
                });
            }
        }
        for (name, v) in [
            ("min_sigma_rad", self.min_sigma_rad),
            ("min_sigma_m", self.min_sigma_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and non-negative",
                });
            }
        }
        if !(self.velocity_factor.is_finite() && (0.0..=1.0).contains(&self.velocity_factor)) {
            return Err(Error::InvalidParameter {
                name: "velocity_factor",
                value: self.velocity_factor,
                reason: "must lie in [0, 1]",
            });
        }
        if !(self.covariance_decay > 0.0 && self.covariance_decay <= 1.0) {
            return Err(Error::InvalidParameter {
                name: "covariance_decay",
                value: self.covariance_decay,
                reason: "must lie in (0, 1]",
            });
        }
        self.icp.check()
    }
}

/// One hypothesis kept after merging: a pose, the pose of its ancestor one frame
/// earlier (for the constant-velocity model), its covariance and weight.
#[derive(Debug, Clone, PartialEq)]
pub struct Hypothesis {
    /// Configuration (the kept particle after its descent).
    pub q: Vec<f64>,
    /// The configuration it was propagated from (previous frame).
    pub q_prev: Vec<f64>,
    /// Covariance of its propagation noise, in update parameters (dof × dof).
    pub covariance: DMatrix<f64>,
    /// Normalised weight.
    pub weight: f64,
    /// Mean squared point residual of its descent (m²).
    pub mean_sq_residual: f64,
    /// Particles merged into it this frame.
    pub merged: usize,
}

/// The result of one [`Gepf::step`].
#[derive(Debug, Clone, PartialEq)]
pub struct GepfEstimate {
    /// The most likely hypothesis' configuration (what a user gets).
    pub best: Vec<f64>,
    /// Its mean squared residual (m²).
    pub best_mean_sq_residual: f64,
    /// Hypotheses kept after merging (`M ≤ N`).
    pub hypotheses: usize,
}

/// Merges particles (step 6): `joints` are the configuration indices compared, `d` the
/// distance. Returns groups as `(kept particle, members)` with the kept particle first
/// among its members; particles are visited by decreasing `log_w` (ties: lower index
/// first), and each one not yet merged takes every later one within `d` in every
/// compared entry.
pub fn merge(qs: &[Vec<f64>], log_w: &[f64], joints: &[usize], d: f64) -> Vec<(usize, Vec<usize>)> {
    let mut order: Vec<usize> = (0..qs.len().min(log_w.len())).collect();
    order.sort_by(|&a, &b| log_w[b].total_cmp(&log_w[a]).then(a.cmp(&b)));
    let mut taken = vec![false; qs.len()];
    let mut groups = Vec::new();
    for (pos, &rep) in order.iter().enumerate() {
        if taken[rep] {
            continue;
        }
        taken[rep] = true;
        let mut members = vec![rep];
        for &j in &order[pos + 1..] {
            if !taken[j] && joints.iter().all(|&k| (qs[j][k] - qs[rep][k]).abs() < d) {
                taken[j] = true;
                members.push(j);
            }
        }
        groups.push((rep, members));
    }
    groups
}

/// Eq. 7: `Σ = (1/K) Σ_j (z_j⁻ − z)(z_j⁻ − z)ᵀ` over the `K` pre-descent configurations
/// `before` of a merged group about its kept configuration `kept`, with the
/// differences in update parameters ([`ArticulatedBody::difference`]).
///
/// # Errors
/// [`Error::Empty`] for no members; dimension errors.
pub fn group_covariance(
    body: &ArticulatedBody,
    kept: &[f64],
    before: &[&[f64]],
) -> Result<DMatrix<f64>> {
    if before.is_empty() {
        return Err(Error::Empty {
            what: "merged group",
        });
    }
    let n = body.dof();
    let mut sigma = DMatrix::zeros(n, n);
    let mut d = DVector::zeros(n);
    for z in before {
        body.difference(z, kept, d.as_mut_slice())?;
        sigma.ger(1.0, &d, &d, 1.0);
    }
    Ok(sigma / before.len() as f64)
}

/// The gradient-enhanced particle filter (module docs).
#[derive(Debug, Clone)]
pub struct Gepf {
    body: ArticulatedBody,
    params: GepfParams,
    seed: u64,
    frame: u64,
    hypotheses: Vec<Hypothesis>,
    tracker: GradientTracker,
    likelihood: Option<DepthLikelihood>,
    observation: CellObservation,
}

impl Gepf {
    /// A filter for `body` starting at configuration `initial` (the paper gives the
    /// initial pose).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for bad settings; kinematics errors for a bad
    /// initial configuration.
    pub fn new(
        body: ArticulatedBody,
        params: GepfParams,
        initial: &[f64],
        seed: u64,
    ) -> Result<Self> {
        params.check()?;
        body.model().check_configuration(initial)?;
        let tracker = GradientTracker::new(&body, params.icp)?;
        let n = body.dof();
        let mut sigma = DMatrix::zeros(n, n);
        for k in 0..n {
            let s = if k < 3 {
                params.initial_base_sigma_m
            } else {
                params.merge_distance_rad
            };
            sigma[(k, k)] = s * s;
        }
        let hypotheses = vec![Hypothesis {
            q: initial.to_vec(),
            q_prev: initial.to_vec(),
            covariance: sigma,
            weight: 1.0,
            mean_sq_residual: f64::NAN,
            merged: 1,
        }];
        Ok(Self {
            body,
            params,
            seed,
            frame: 0,
            hypotheses,
            tracker,
            likelihood: None,
            observation: CellObservation::default(),
        })
    }

    /// Matches the points of every particle's descent by projective association
    /// ([`GradientTracker::set_projective`]).
    ///
    /// # Errors
    /// As [`GradientTracker::set_projective`].
    pub fn set_projective(
        &mut self,
        association: Option<crate::projective::ProjectiveAssociation>,
    ) -> Result<()> {
        self.tracker.set_projective(association)
    }

    /// Weighs the particles by a depth-map likelihood instead of the residual (step
    /// 5; `None`: the paper's residual likelihood, the default).
    ///
    /// # Errors
    /// [`Error::Model`] if the likelihood was built for a model with another number of
    /// DOF.
    pub fn set_likelihood(&mut self, likelihood: Option<DepthLikelihood>) -> Result<()> {
        if let Some(l) = &likelihood {
            if l.model().dof() != self.body.dof() {
                return Err(Error::Model {
                    reason: format!(
                        "depth likelihood for a model with {} DOF, the body has {}",
                        l.model().dof(),
                        self.body.dof()
                    ),
                });
            }
        }
        self.likelihood = likelihood;
        Ok(())
    }

    /// The body.
    pub fn body(&self) -> &ArticulatedBody {
        &self.body
    }

    /// The settings.
    pub fn params(&self) -> &GepfParams {
        &self.params
    }

    /// Holds update parameters fixed (indices into the update vector, see
    /// [`crate::body`]): no descent ([`GradientTracker::set_fixed`]) and no propagation
    /// noise moves them. Call before the first step.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for an index beyond the update length.
    pub fn set_fixed(&mut self, fixed: &[usize]) -> Result<()> {
        self.tracker.set_fixed(fixed)?;
        for h in &mut self.hypotheses {
            for &k in fixed {
                h.covariance.row_mut(k).fill(0.0);
                h.covariance.column_mut(k).fill(0.0);
            }
        }
        Ok(())
    }

    /// Weighs the residuals of the descent and of the likelihood by `metric`
    /// ([`GradientTracker::set_metric`]).
    ///
    /// # Errors
    /// As [`crate::GaussNewton::set_metric`].
    pub fn set_metric(&mut self, metric: Option<nalgebra::Matrix3<f64>>) -> Result<()> {
        self.tracker.set_metric(metric)
    }

    /// The hypotheses after the last step (before the first: the initial pose).
    pub fn hypotheses(&self) -> &[Hypothesis] {
        &self.hypotheses
    }

    /// One frame (steps 1–7) on the observed `points`.
    ///
    /// # Errors
    /// [`Error::Empty`] / [`Error::NonFinite`] for a bad point cloud; [`Error::Empty`] if
    /// no particle gets a correspondence.
    pub fn step(&mut self, points: &[Point3<f64>]) -> Result<GepfEstimate> {
        check_points(points)?;
        let n = self.params.particles;
        let (seed, frame) = (self.seed, self.frame);
        // 2. Parents by systematic resampling of the weights (frame 0: the initial
        // pose for every particle).
        let parents = systematic_resample(
            &self.hypotheses.iter().map(|h| h.weight).collect::<Vec<_>>(),
            n,
            item_rng(seed ^ 0x5157_E4A7, frame).random::<f64>(),
        );
        // Cholesky factors of the parents' covariances (once per hypothesis).
        let factors: Vec<DMatrix<f64>> = self
            .hypotheses
            .iter()
            .map(|h| cholesky_lower(&h.covariance))
            .collect();
        let body = &self.body;
        let hyps = &self.hypotheses;
        let tracker = &self.tracker;
        let kv = self.params.velocity_factor;
        let likelihood = self.likelihood.as_ref();
        if let Some(l) = likelihood {
            l.observe(points, &mut self.observation);
        }
        let observation = &self.observation;
        let s2 = 2.0 * self.params.likelihood_sigma_m.powi(2);
        // 3.–5. Propagate, descend and weigh, in parallel.
        let results: Vec<Result<Descended>> = parents
            .par_iter()
            .enumerate()
            .map_init(
                || {
                    (
                        tracker.clone(),
                        body.new_workspace(),
                        likelihood.map(DepthLikelihood::scratch),
                    )
                },
                |(tracker, ws, scratch), (i, &p)| {
                    let parent = &hyps[p];
                    let mut rng = item_rng(seed, frame * n as u64 + i as u64);
                    let dof = body.dof();
                    let (lower, upper) = body.limits();
                    let mut q: Vec<f64> = if frame == 0 {
                        parent.q.clone()
                    } else {
                        (0..dof)
                            .map(|k| {
                                (parent.q[k] + kv * (parent.q[k] - parent.q_prev[k]))
                                    .clamp(lower[k], upper[k])
                            })
                            .collect()
                    };
                    body.pose(&q, ws)?;
                    let z = DVector::from_fn(dof, |_, _| StandardNormal.sample(&mut rng));
                    let mut noise = &factors[p] * z;
                    for (v, &f) in noise.iter_mut().zip(tracker.fixed()) {
                        if f {
                            *v = 0.0;
                        }
                    }
                    body.apply(&mut q, noise.as_slice(), ws)?;
                    let before = q.clone();
                    let report = tracker.track_checked(body, points, &mut q)?;
                    let log_w = match (likelihood, scratch.as_mut()) {
                        (Some(l), Some(s)) => l.log_weight(&q, observation, s)?,
                        _ => -report.mean_sq_residual / s2,
                    };
                    Ok(Descended {
                        before,
                        after: q,
                        mean_sq_residual: report.mean_sq_residual,
                        log_w,
                        parent: p,
                    })
                },
            )
            .collect();
        let mut before = Vec::with_capacity(n);
        let mut after = Vec::with_capacity(n);
        let mut msr = Vec::with_capacity(n);
        let mut log_w = Vec::with_capacity(n);
        let mut parent_of = Vec::with_capacity(n);
        for r in results {
            let d = r?;
            before.push(d.before);
            after.push(d.after);
            msr.push(d.mean_sq_residual);
            log_w.push(d.log_w);
            parent_of.push(d.parent);
        }
        // 6. Merge on the joint angles.
        let groups = merge(
            &after,
            &log_w,
            body.joint_dofs(),
            self.params.merge_distance_rad,
        );
        // 7. Covariances and the new hypotheses.
        let decay = self.params.covariance_decay;
        let mut next = Vec::with_capacity(groups.len());
        for (rep, members) in &groups {
            let parent = &hyps[parent_of[*rep]];
            let mut sigma = if members.len() > 1 {
                let pre: Vec<&[f64]> = members.iter().map(|&j| before[j].as_slice()).collect();
                group_covariance(body, &after[*rep], &pre)?
            } else {
                parent.covariance.clone()
            } * decay;
            let fixed = self.tracker.fixed();
            for k in 0..body.dof() {
                if fixed.get(k).copied().unwrap_or(false) {
                    sigma.row_mut(k).fill(0.0);
                    sigma.column_mut(k).fill(0.0);
                    continue;
                }
                let floor = if k < 3 {
                    self.params.min_sigma_m
                } else {
                    self.params.min_sigma_rad
                };
                sigma[(k, k)] = sigma[(k, k)].max(floor * floor);
            }
            next.push(Hypothesis {
                q: after[*rep].clone(),
                q_prev: parent.q.clone(),
                covariance: sigma,
                weight: log_w[*rep],
                mean_sq_residual: msr[*rep],
                merged: members.len(),
            });
        }
        // Normalised weights (log-sum-exp).
        let max = next
            .iter()
            .map(|h| h.weight)
            .fold(f64::NEG_INFINITY, f64::max);
        let total: f64 = next.iter().map(|h| (h.weight - max).exp()).sum();
        for h in &mut next {
            h.weight = (h.weight - max).exp() / total;
        }
        let best = next
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.weight.total_cmp(&b.1.weight).then(b.0.cmp(&a.0)))
            .map(|(_, h)| h.clone())
            .ok_or(Error::Empty {
                what: "hypotheses after merging",
            })?;
        self.hypotheses = next;
        self.frame += 1;
        Ok(GepfEstimate {
            best: best.q,
            best_mean_sq_residual: best.mean_sq_residual,
            hypotheses: self.hypotheses.len(),
        })
    }
}

/// One particle after steps 3–5.
struct Descended {
    /// After propagation, before the descent (`z⁻` of eq. 7).
    before: Vec<f64>,
    /// After the descent.
    after: Vec<f64>,
    mean_sq_residual: f64,
    /// Its log weight (step 5).
    log_w: f64,
    /// Index of the hypothesis it was drawn from.
    parent: usize,
}

/// Systematic resampling: `n` indices into `weights` (normalised or not), offset `u`
/// in `[0, 1)`: index `k` is drawn for every `(u + i) / n` that falls in its share of
/// the cumulative weight. All-zero weights draw index 0 every time.
pub fn systematic_resample(weights: &[f64], n: usize, u: f64) -> Vec<usize> {
    let total: f64 = weights.iter().sum();
    if weights.is_empty() {
        return Vec::new();
    }
    if !(total > 0.0) {
        return vec![0; n];
    }
    let mut out = Vec::with_capacity(n);
    let mut cumulative = weights[0] / total;
    let mut k = 0;
    for i in 0..n {
        let target = (u + i as f64) / n as f64;
        while target > cumulative && k + 1 < weights.len() {
            k += 1;
            cumulative += weights[k] / total;
        }
        out.push(k);
    }
    out
}

/// The lower Cholesky factor of a covariance; a covariance that is not positive
/// definite (a rank-deficient eq. 7) gets a tiny ridge first.
fn cholesky_lower(sigma: &DMatrix<f64>) -> DMatrix<f64> {
    if let Some(c) = sigma.clone().cholesky() {
        return c.l();
    }
    let n = sigma.nrows();
    let scale = (0..n).map(|k| sigma[(k, k)]).fold(0.0, f64::max).max(1e-12);
    let mut ridge = sigma.clone();
    for k in 0..n {
        ridge[(k, k)] += 1e-9 * scale;
    }
    ridge.cholesky().map_or_else(
        || DMatrix::from_diagonal(&sigma.diagonal().map(|v| v.max(0.0).sqrt())),
        |c| c.l(),
    )
}
