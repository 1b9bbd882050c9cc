//! Inverse kinematics by damped least squares with adaptive (Levenberg-Marquardt)
//! damping, joint limits, per-axis weights and a null-space posture term.
//!
//! Each iteration solves, for the weighted task Jacobian `J̃ = W^½ J` and error
//! `ẽ = W^½ e` (position error, then orientation error as a rotation vector, in world
//! axes),
//!
//! ```text
//! Δq = J̃ᵀ (J̃ J̃ᵀ + λ² I)⁻¹ ẽ  +  (I - J̃⁺ J̃) k (q_posture - q),   J̃⁺ = J̃ᵀ (J̃ J̃ᵀ + λ² I)⁻¹
//! ```
//!
//! (Wampler 1986; Nakamura 1991 for the null-space term), clamps `q + Δq` into the
//! joint limits, and accepts the step only if the weighted task error decreases — then
//! `λ` shrinks, otherwise it grows (Levenberg-Marquardt). The 6 × 6 system is solved by
//! Cholesky on the stack: an iteration allocates nothing.
//!
//! Unreachable targets return the best configuration found with `converged = false`.

use crate::error::{Error, Result};
use crate::kinematics::{Frame, State};
use crate::model::Model;
use nalgebra::{Isometry3, Matrix6, Matrix6xX, Point3, UnitQuaternion, Vector3, Vector6};

/// What the IK should reach: a point on a link at a world position, and optionally the
/// link's world orientation.
#[derive(Debug, Clone, PartialEq)]
pub struct IkTarget {
    /// Link index.
    pub link: usize,
    /// The controlled point in the link frame (m).
    pub local_point: Vector3<f64>,
    /// Desired world position of that point (m).
    pub position: Point3<f64>,
    /// Desired world orientation of the link (`None`: position only).
    pub orientation: Option<UnitQuaternion<f64>>,
}

impl IkTarget {
    /// Position-only target for a point on a link.
    pub fn position(link: usize, local_point: Vector3<f64>, position: Point3<f64>) -> Self {
        IkTarget {
            link,
            local_point,
            position,
            orientation: None,
        }
    }

    /// Full-pose target: link `link`'s frame at `world_from_link` (the controlled point is
    /// the link origin).
    pub fn pose(link: usize, world_from_link: &Isometry3<f64>) -> Self {
        IkTarget {
            link,
            local_point: Vector3::zeros(),
            position: Point3::from(world_from_link.translation.vector),
            orientation: Some(world_from_link.rotation),
        }
    }
}

/// A null-space posture preference for redundant chains.
#[derive(Debug, Clone, PartialEq)]
pub struct Posture {
    /// Preferred configuration.
    pub q: Vec<f64>,
    /// Gain `k` per iteration (0 < k ≤ 1).
    pub gain: f64,
}

/// Solver settings (checked by [`IkSolver::new`]).
#[derive(Debug, Clone, PartialEq)]
pub struct IkParams {
    /// Iterations per attempt.
    pub max_iterations: usize,
    /// Converged when the position error is at most this (m).
    pub position_tolerance: f64,
    /// ... and the orientation error at most this (rad), for pose targets.
    pub orientation_tolerance: f64,
    /// Initial damping λ (m).
    pub initial_damping: f64,
    /// Smallest damping.
    pub min_damping: f64,
    /// Largest damping: beyond it the attempt counts as stalled.
    pub max_damping: f64,
    /// Weights of the error components `[x, y, z, rx, ry, rz]` (≥ 0). An axis with
    /// weight 0 is not controlled: it is left out of the step and of the tolerance
    /// check (position-only targets drop the rotation axes automatically).
    pub weights: [f64; 6],
    /// Optional posture term.
    pub posture: Option<Posture>,
    /// Clamp into joint limits after every step.
    pub respect_limits: bool,
}

impl Default for IkParams {
    fn default() -> Self {
        IkParams {
            max_iterations: 100,
            position_tolerance: 1e-4,
            orientation_tolerance: 1e-3,
            initial_damping: 1e-2,
            min_damping: 1e-6,
            max_damping: 1e3,
            weights: [1.0; 6],
            posture: None,
            respect_limits: true,
        }
    }
}

/// The outcome of an IK solve.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Best configuration found.
    pub q: Vec<f64>,
    /// Whether both tolerances were met.
    pub converged: bool,
    /// Iterations used (over all attempts).
    pub iterations: usize,
    /// Remaining position error (m).
    pub position_error: f64,
    /// Remaining orientation error (rad; 0 for position-only targets).
    pub orientation_error: f64,
    /// Attempts made (1 + restarts used; the solution may come from any of them).
    pub attempts: usize,
}

/// A reusable IK solver: holds its work buffers, so an iteration allocates nothing
/// ([`IkSolver::solve`] allocates only the returned configuration; each restart of
/// [`IkSolver::solve_with_restarts`] also draws a start configuration).
///
/// The posture term acts while the task is being solved: a solve that starts within
/// tolerance returns at once, so along a warm-started trajectory the posture pulls
/// only when the target moves.
#[derive(Debug, Clone)]
pub struct IkSolver {
    params: IkParams,
    state: State,
    trial: State,
    jac: Matrix6xX<f64>,
    q: Vec<f64>,
    q_trial: Vec<f64>,
    dq: Vec<f64>,
    z: Vec<f64>,
    /// Joints held at a limit in the current step.
    locked: Vec<bool>,
    /// Position limits per configuration entry (±∞ when unbounded).
    lower: Vec<f64>,
    upper: Vec<f64>,
    dof: usize,
}

fn positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name,
            value,
            reason: "must be finite and positive",
        })
    }
}

impl IkSolver {
    /// A solver for `model` with validated settings.
    pub fn new(model: &Model, params: IkParams) -> Result<Self> {
        positive("position_tolerance", params.position_tolerance)?;
        positive("orientation_tolerance", params.orientation_tolerance)?;
        positive("initial_damping", params.initial_damping)?;
        positive("min_damping", params.min_damping)?;
        positive("max_damping", params.max_damping)?;
        if !(params.min_damping <= params.initial_damping
            && params.initial_damping <= params.max_damping)
        {
            return Err(Error::InvalidParameter {
                name: "initial_damping",
                value: params.initial_damping,
                reason: "damping must satisfy min_damping <= initial_damping <= max_damping",
            });
        }
        if params.max_iterations == 0 {
            return Err(Error::InvalidParameter {
                name: "max_iterations",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if let Some(w) = params
            .weights
            .iter()
            .find(|w| !(w.is_finite() && **w >= 0.0))
        {
            return Err(Error::InvalidParameter {
                name: "weights",
                value: *w,
                reason: "weights must be finite and non-negative",
            });
        }
        if let Some(p) = &params.posture {
            model.check_configuration(&p.q)?;
            if !(p.gain > 0.0 && p.gain <= 1.0) {
                return Err(Error::InvalidParameter {
                    name: "posture.gain",
                    value: p.gain,
                    reason: "must lie in (0, 1]",
                });
            }
        }
        let n = model.dof();
        Ok(IkSolver {
            params,
            state: model.new_state(),
            trial: model.new_state(),
            jac: model.new_jacobian(),
            q: vec![0.0; n],
            q_trial: vec![0.0; n],
            dq: vec![0.0; n],
            z: vec![0.0; n],
            locked: vec![false; n],
            lower: (0..n)
                .map(|k| model.dof_limits(k).map_or(f64::NEG_INFINITY, |l| l.lower))
                .collect(),
            upper: (0..n)
                .map(|k| model.dof_limits(k).map_or(f64::INFINITY, |l| l.upper))
                .collect(),
            dof: n,
        })
    }

    /// The settings.
    pub fn params(&self) -> &IkParams {
        &self.params
    }

    /// Weighted error `W^½ e` of `state` for `target`, and the raw position and
    /// orientation error norms.
    fn error(&self, state: &State, target: &IkTarget) -> (Vector6<f64>, f64, f64) {
        let pose = state.link_poses()[target.link];
        let p = pose * Point3::from(target.local_point);
        let ep = target.position - p;
        let er = match target.orientation {
            Some(r) => (r * pose.rotation.inverse()).scaled_axis(),
            None => Vector3::zeros(),
        };
        let w = &self.params.weights;
        let e = Vector6::new(
            w[0].sqrt() * ep.x,
            w[1].sqrt() * ep.y,
            w[2].sqrt() * ep.z,
            w[3].sqrt() * er.x,
            w[4].sqrt() * er.y,
            w[5].sqrt() * er.z,
        );
        // Tolerances apply to the axes that are controlled (weight > 0) only.
        let masked = |v: &Vector3<f64>, o: usize| {
            Vector3::new(
                if w[o] > 0.0 { v.x } else { 0.0 },
                if w[o + 1] > 0.0 { v.y } else { 0.0 },
                if w[o + 2] > 0.0 { v.z } else { 0.0 },
            )
            .norm()
        };
        (e, masked(&ep, 0), masked(&er, 3))
    }

    fn converged(&self, pos: f64, rot: f64, target: &IkTarget) -> bool {
        pos <= self.params.position_tolerance
            && (target.orientation.is_none() || rot <= self.params.orientation_tolerance)
    }

    fn check_target(&self, model: &Model, target: &IkTarget) -> Result<()> {
        if target.link >= model.links().len() {
            return Err(Error::UnknownLink {
                name: format!("#{}", target.link),
            });
        }
        let coords = target
            .local_point
            .iter()
            .chain(target.position.coords.iter())
            .chain(target.orientation.iter().flat_map(|q| q.coords.iter()));
        for &v in coords {
            if !v.is_finite() {
                return Err(Error::InvalidParameter {
                    name: "target",
                    value: v,
                    reason: "target coordinates must be finite",
                });
            }
        }
        Ok(())
    }

    /// Solves from `q0` (a warm start: the previous solution along a trajectory).
    pub fn solve(&mut self, model: &Model, target: &IkTarget, q0: &[f64]) -> Result<IkSolution> {
        if model.dof() != self.dof || model.links().len() != self.state.link_poses().len() {
            return Err(Error::BufferSize {
                what: "IK solver (made for another model)",
                expected: self.dof,
                got: model.dof(),
            });
        }
        model.check_configuration(q0)?;
        self.check_target(model, target)?;
        let (converged, iterations, pos, rot) = self.attempt(model, target, q0)?;
        Ok(IkSolution {
            q: self.q.clone(),
            converged,
            iterations,
            position_error: pos,
            orientation_error: rot,
            attempts: 1,
        })
    }

    /// Solves from `q0`, then, while not converged, from up to `restarts` random
    /// configurations within the limits; returns the first converged solution or the
    /// best one found.
    pub fn solve_with_restarts<R: rand::Rng + ?Sized>(
        &mut self,
        model: &Model,
        target: &IkTarget,
        q0: &[f64],
        restarts: usize,
        rng: &mut R,
    ) -> Result<IkSolution> {
        let mut best = self.solve(model, target, q0)?;
        let mut total = best.iterations;
        let mut attempts = 1;
        for _ in 0..restarts {
            if best.converged {
                break;
            }
            attempts += 1;
            let start = model.random_configuration(rng);
            let (converged, iterations, pos, rot) = self.attempt(model, target, &start)?;
            total += iterations;
            let better = converged || pos + rot < best.position_error + best.orientation_error;
            if better {
                best = IkSolution {
                    q: self.q.clone(),
                    converged,
                    iterations: 0,
                    position_error: pos,
                    orientation_error: rot,
                    attempts: 0,
                };
            }
        }
        best.iterations = total;
        best.attempts = attempts;
        Ok(best)
    }

    /// One damped least-squares descent from `q0`; the result is left in `self.q`.
    fn attempt(
        &mut self,
        model: &Model,
        target: &IkTarget,
        q0: &[f64],
    ) -> Result<(bool, usize, f64, f64)> {
        let n = self.dof;
        self.q.copy_from_slice(q0);
        if self.params.respect_limits {
            model.clamp(&mut self.q);
        }
        model.forward(&self.q, &mut self.state)?;
        let (mut e, mut pos, mut rot) = self.error(&self.state, target);
        let mut cost = e.norm_squared();
        let mut lambda = self.params.initial_damping;
        // Position-only targets drop the orientation rows entirely (weight 0), so the
        // solver does not also try to keep the current orientation.
        let mut sqrt_w: [f64; 6] = self.params.weights.map(f64::sqrt);
        if target.orientation.is_none() {
            sqrt_w[3..].fill(0.0);
        }
        for it in 0..self.params.max_iterations {
            if self.converged(pos, rot, target) {
                return Ok((true, it, pos, rot));
            }
            model.jacobian_into(
                &self.state,
                target.link,
                &target.local_point,
                Frame::World,
                &mut self.jac,
            )?;
            for (r, w) in sqrt_w.iter().enumerate() {
                for k in 0..n {
                    self.jac[(r, k)] *= w;
                }
            }
            // Try steps with increasing damping until the task error decreases.
            let mut accepted = false;
            while lambda <= self.params.max_damping {
                if !self.limited_step(lambda, &e) {
                    lambda *= 10.0;
                    continue;
                }
                for k in 0..n {
                    self.q_trial[k] = self.q[k] + self.dq[k];
                }
                if self.params.respect_limits {
                    model.clamp(&mut self.q_trial);
                }
                model.forward(&self.q_trial, &mut self.trial)?;
                let (e_t, pos_t, rot_t) = self.error(&self.trial, target);
                let cost_t = e_t.norm_squared();
                if cost_t < cost {
                    std::mem::swap(&mut self.q, &mut self.q_trial);
                    std::mem::swap(&mut self.state, &mut self.trial);
                    (e, pos, rot, cost) = (e_t, pos_t, rot_t, cost_t);
                    lambda = (lambda * 0.3).max(self.params.min_damping);
                    accepted = true;
                    break;
                }
                lambda *= 5.0;
            }
            if !accepted {
                // Stalled: no damping decreases the error (a limit or a local minimum).
                let done = self.converged(pos, rot, target);
                return Ok((done, it + 1, pos, rot));
            }
        }
        let done = self.converged(pos, rot, target);
        Ok((done, self.params.max_iterations, pos, rot))
    }

    /// The damped step `self.dq` for damping `lambda` and weighted error `e`, with the
    /// posture term, treating joints that sit on a limit and would be pushed past it
    /// as locked (their columns removed and the step recomputed: an active-set clamp,
    /// so the free joints do the work instead of the step being clipped away).
    /// Returns `false` if the damped system could not be factored.
    fn limited_step(&mut self, lambda: f64, e: &Vector6<f64>) -> bool {
        let n = self.dof;
        self.locked.fill(false);
        loop {
            // A = J̃ J̃ᵀ + λ² I over the free columns.
            let mut a = Matrix6::identity() * (lambda * lambda);
            for r in 0..6 {
                for c in r..6 {
                    let mut s = 0.0;
                    for k in (0..n).filter(|&k| !self.locked[k]) {
                        s += self.jac[(r, k)] * self.jac[(c, k)];
                    }
                    a[(r, c)] += s;
                    if c != r {
                        a[(c, r)] += s;
                    }
                }
            }
            let Some(chol) = a.cholesky() else {
                return false;
            };
            let mut y = chol.solve(e);
            let has_posture = match &self.params.posture {
                Some(p) => {
                    // z = k (q_posture - q) on free joints; Δq = z + J̃ᵀ (y - A⁻¹ J̃ z).
                    let mut jz = Vector6::zeros();
                    for k in 0..n {
                        self.z[k] = if self.locked[k] {
                            0.0
                        } else {
                            p.gain * (p.q[k] - self.q[k])
                        };
                        for r in 0..6 {
                            jz[r] += self.jac[(r, k)] * self.z[k];
                        }
                    }
                    y -= chol.solve(&jz);
                    true
                }
                None => false,
            };
            for k in 0..n {
                self.dq[k] = if self.locked[k] {
                    0.0
                } else {
                    let mut s = 0.0;
                    for r in 0..6 {
                        s += self.jac[(r, k)] * y[r];
                    }
                    s + if has_posture { self.z[k] } else { 0.0 }
                };
            }
            if !self.params.respect_limits {
                return true;
            }
            let mut newly_locked = false;
            for k in 0..n {
                if self.locked[k] {
                    continue;
                }
                let at_lower = self.q[k] <= self.lower[k] && self.dq[k] < 0.0;
                let at_upper = self.q[k] >= self.upper[k] && self.dq[k] > 0.0;
                if at_lower || at_upper {
                    self.locked[k] = true;
                    newly_locked = true;
                }
            }
            if !newly_locked {
                return true;
            }
        }
    }
}
