//! The plain particle filter baseline (CONDENSATION, Isard & Blake 1998, the paper's
//! [11]) with the same likelihood as [`crate::filter::Gepf`]: `N` particles resampled
//! in proportion to their weights, propagated by the motion model
//! `f(z) = z + k_v (z − z_prev)` with fixed Gaussian noise, and weighted by
//! `exp(−r̄² / 2σ_w²)` of the closest-point residual at the particle's pose — without
//! any gradient descent. The estimate is the best-weighted particle.
//!
//! Every draw comes from an RNG derived from `(seed, frame, particle)`; particles are
//! weighted in parallel (rayon) with results independent of the thread count.

use crate::body::{ArticulatedBody, BodyWorkspace};
use crate::error::{Error, Result};
use crate::icp::check_points;
use nalgebra::Point3;
use oac_core::rng::item_rng;
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Settings of [`Condensation`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CondensationParams {
    /// Particles.
    pub particles: usize,
    /// σ of the propagation noise of every angle (rad).
    pub sigma_rad: f64,
    /// σ of the propagation noise of the base translation (m).
    pub sigma_m: f64,
    /// σ_w of the likelihood (m), as [`crate::filter::GepfParams::likelihood_sigma_m`].
    pub likelihood_sigma_m: f64,
    /// `k_v` of the motion model (1: constant velocity).
    pub velocity_factor: f64,
}

impl Default for CondensationParams {
    fn default() -> Self {
        Self {
            particles: 100,
            sigma_rad: 4f64.to_radians(),
            sigma_m: 0.02,
            likelihood_sigma_m: 0.02,
            velocity_factor: 1.0,
        }
    }
}

impl CondensationParams {
    /// [`Error::InvalidParameter`] for zero particles, a negative or non-finite σ, a
    /// non-positive σ_w or `k_v` outside `[0, 1]`.
    pub fn check(&self) -> Result<()> {
        if self.particles == 0 {
            return Err(Error::InvalidParameter {
                name: "particles",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        for (name, v) in [("sigma_rad", self.sigma_rad), ("sigma_m", self.sigma_m)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and non-negative",
                });
            }
        }
        if !(self.likelihood_sigma_m.is_finite() && self.likelihood_sigma_m > 0.0) {
            return Err(Error::InvalidParameter {
                name: "likelihood_sigma_m",
                value: self.likelihood_sigma_m,
                reason: "must be finite and positive",
            });
        }
        if !(self.velocity_factor.is_finite() && (0.0..=1.0).contains(&self.velocity_factor)) {
            return Err(Error::InvalidParameter {
                name: "velocity_factor",
                value: self.velocity_factor,
                reason: "must lie in [0, 1]",
            });
        }
        Ok(())
    }
}

/// Mean squared distance (m²) of `points` to the model posed in `ws` (closest points
/// on the link shapes, as the correspondences of [`crate::icp`]).
pub fn mean_sq_distance(body: &ArticulatedBody, ws: &BodyWorkspace, points: &[Point3<f64>]) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    for p in points {
        if let Some(s) = body.shapes().closest_point(ws.shape_poses(), p) {
            sum += s.distance * s.distance;
            n += 1;
        }
    }
    if n == 0 {
        f64::INFINITY
    } else {
        sum / n as f64
    }
}

/// One propagated particle: its configuration, its parent's, and its mean squared
/// distance to the points.
type Propagated = (Vec<f64>, Vec<f64>, f64);

/// The CONDENSATION baseline (module docs).
#[derive(Debug, Clone)]
pub struct Condensation {
    body: ArticulatedBody,
    params: CondensationParams,
    seed: u64,
    frame: u64,
    /// Particles (configurations) and the configurations they came from.
    particles: Vec<(Vec<f64>, Vec<f64>)>,
    weights: Vec<f64>,
    fixed: Vec<bool>,
}

impl Condensation {
    /// A filter whose particles all start at `initial`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for bad settings; kinematics errors for a bad
    /// initial configuration.
    pub fn new(
        body: ArticulatedBody,
        params: CondensationParams,
        initial: &[f64],
        seed: u64,
    ) -> Result<Self> {
        params.check()?;
        body.model().check_configuration(initial)?;
        let n = params.particles;
        let dof = body.dof();
        Ok(Self {
            body,
            params,
            seed,
            frame: 0,
            particles: vec![(initial.to_vec(), initial.to_vec()); n],
            weights: vec![1.0 / n as f64; n],
            fixed: vec![false; dof],
        })
    }

    /// Holds update parameters fixed (no propagation noise; indices as in
    /// [`crate::body`]).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for an index beyond the update length.
    pub fn set_fixed(&mut self, fixed: &[usize]) -> Result<()> {
        self.fixed = crate::gauss_newton::fixed_mask(self.fixed.len(), fixed)?;
        Ok(())
    }

    /// One frame on the observed `points`; returns the best-weighted configuration and
    /// its mean squared distance (m²).
    ///
    /// # Errors
    /// [`Error::Empty`] / [`Error::NonFinite`] for a bad point cloud.
    pub fn step(&mut self, points: &[Point3<f64>]) -> Result<(Vec<f64>, f64)> {
        check_points(points)?;
        let n = self.params.particles;
        let (seed, frame) = (self.seed, self.frame);
        let u = item_rng(seed ^ 0xC0DE_5A7E, frame).random::<f64>();
        let parents = crate::filter::systematic_resample(&self.weights, n, u);
        let body = &self.body;
        let (p, fixed, olds) = (&self.params, &self.fixed, &self.particles);
        let results: Vec<Result<Propagated>> = parents
            .par_iter()
            .enumerate()
            .map_init(
                || body.new_workspace(),
                |ws, (i, &parent)| {
                    let (q, q_prev) = &olds[parent];
                    let mut rng = item_rng(seed, frame * n as u64 + i as u64);
                    let (lower, upper) = body.limits();
                    let mut next: Vec<f64> = (0..body.dof())
                        .map(|k| {
                            (q[k] + p.velocity_factor * (q[k] - q_prev[k]))
                                .clamp(lower[k], upper[k])
                        })
                        .collect();
                    body.pose(&next, ws)?;
                    let delta: Vec<f64> = (0..body.dof())
                        .map(|k| {
                            let z: f64 = StandardNormal.sample(&mut rng);
                            let s = if k < 3 { p.sigma_m } else { p.sigma_rad };
                            if fixed[k] {
                                0.0
                            } else {
                                s * z
                            }
                        })
                        .collect();
                    body.apply(&mut next, &delta, ws)?;
                    body.pose(&next, ws)?;
                    let msd = mean_sq_distance(body, ws, points);
                    Ok((next, q.clone(), msd))
                },
            )
            .collect();
        let s2 = 2.0 * self.params.likelihood_sigma_m.powi(2);
        let mut particles = Vec::with_capacity(n);
        let mut log_w = Vec::with_capacity(n);
        let mut msds = Vec::with_capacity(n);
        for r in results {
            let (q, q_prev, msd) = r?;
            log_w.push(-msd / s2);
            msds.push(msd);
            particles.push((q, q_prev));
        }
        let max = log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let w: Vec<f64> = log_w.iter().map(|l| (l - max).exp()).collect();
        let total: f64 = w.iter().sum();
        self.weights = w.iter().map(|v| v / total).collect();
        let best = (0..n)
            .max_by(|&a, &b| self.weights[a].total_cmp(&self.weights[b]).then(b.cmp(&a)))
            .ok_or(Error::Empty { what: "particles" })?;
        self.particles = particles;
        self.frame += 1;
        Ok((self.particles[best].0.clone(), msds[best]))
    }
}
