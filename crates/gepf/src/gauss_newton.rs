//! Correspondence-based pose estimation (§4.1): the least-squares problem of eq. 3,
//! `min_θ Σ_i |m(θ, p_i) − p̃_i|²`, solved by the damped Gauss-Newton iteration of
//! eq. 4, `θ ← θ ⊕ −(JᵀJ + λI)⁻¹ Jᵀ r` with the residuals of eq. 5 and `λ = 0.1`.
//!
//! A [`Correspondence`] ties a model point, fixed in its link's frame, to an observed
//! point. While the correspondences are fixed (one ICP round, [`crate::icp`]), the
//! normal equations need only each link's **moments**: with the link's points `p_i =
//! R l_i + t` (world) and their observations `p̃_i`, every Jacobian column is affine in
//! `p` ([`crate::body::Column`]), so `JᵀJ`, `Jᵀr` and `Σ |r_i|²` are sums of products
//! that follow exactly from `n`, `Σ l`, `Σ l lᵀ`, `Σ l p̃ᵀ`, `Σ p̃` and `Σ |p̃|²`
//! ([`LinkMoments`]). One Gauss-Newton iteration then costs `O(links · dof²)`, not
//! `O(points · dof²)`: the 30 000 × 24 Jacobian of the paper's §6 is never formed.
//! [`normal_equations_direct`] builds the same sums point by point, for tests.

use crate::body::{ArticulatedBody, BodyWorkspace, Column};
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector, Matrix3, Point3, Vector3};
use serde::{Deserialize, Serialize};

/// A model point on link `link` (link frame) and the observed point it corresponds to
/// (world frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Correspondence {
    /// The link the model point moves with.
    pub link: usize,
    /// The model point in the link's frame (m).
    pub local: Point3<f64>,
    /// The observed point (world frame, m).
    pub observed: Point3<f64>,
}

/// The sums over one link's correspondences that the normal equations need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkMoments {
    /// The link.
    pub link: usize,
    /// Number of correspondences.
    pub n: f64,
    /// `Σ l_i` (link frame).
    pub sum_local: Vector3<f64>,
    /// `Σ l_i l_iᵀ`.
    pub sum_local_outer: Matrix3<f64>,
    /// `Σ l_i p̃_iᵀ`.
    pub sum_local_observed: Matrix3<f64>,
    /// `Σ p̃_i`.
    pub sum_observed: Vector3<f64>,
    /// `Σ |p̃_i|²`.
    pub sum_observed_sq: f64,
    /// `Σ p̃_i p̃_iᵀ` (for a weighted metric, [`GaussNewton::set_metric`]).
    pub sum_observed_outer: Matrix3<f64>,
}

/// The moments of a set of correspondences, per link (links in increasing order).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Moments {
    links: Vec<LinkMoments>,
    count: usize,
}

impl Moments {
    /// Sums `correspondences` per link.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite coordinate, [`Error::OutOfRange`] for a
    /// link beyond `link_count`.
    pub fn new(correspondences: &[Correspondence], link_count: usize) -> Result<Self> {
        let mut per_link: Vec<Option<LinkMoments>> = vec![None; link_count];
        for (i, c) in correspondences.iter().enumerate() {
            if let Some(v) = c
                .local
                .iter()
                .chain(c.observed.iter())
                .copied()
                .find(|v| !v.is_finite())
            {
                return Err(Error::NonFinite {
                    what: "correspondence",
                    index: i,
                    value: v,
                });
            }
            let slot = per_link.get_mut(c.link).ok_or(Error::OutOfRange {
                what: "correspondence link",
                index: c.link,
                len: link_count,
            })?;
            let m = slot.get_or_insert(LinkMoments {
                link: c.link,
                n: 0.0,
                sum_local: Vector3::zeros(),
                sum_local_outer: Matrix3::zeros(),
                sum_local_observed: Matrix3::zeros(),
                sum_observed: Vector3::zeros(),
                sum_observed_sq: 0.0,
                sum_observed_outer: Matrix3::zeros(),
            });
            let (l, o) = (c.local.coords, c.observed.coords);
            m.n += 1.0;
            m.sum_local += l;
            m.sum_local_outer += l * l.transpose();
            m.sum_local_observed += l * o.transpose();
            m.sum_observed += o;
            m.sum_observed_sq += o.norm_squared();
            m.sum_observed_outer += o * o.transpose();
        }
        Ok(Self {
            links: per_link.into_iter().flatten().collect(),
            count: correspondences.len(),
        })
    }

    /// The per-link moments.
    pub fn links(&self) -> &[LinkMoments] {
        &self.links
    }

    /// Number of correspondences.
    pub fn count(&self) -> usize {
        self.count
    }

    /// `Σ_i |m(θ, p_i) − p̃_i|²` (eq. 3) at the pose of `ws`.
    pub fn cost(&self, ws: &BodyWorkspace) -> f64 {
        self.links
            .iter()
            .filter_map(|m| world_moments(m, ws))
            .map(|w| w.s2.trace() - 2.0 * w.c.trace() + w.sum_observed_sq)
            .sum::<f64>()
            .max(0.0)
    }
}

/// One link's sums in the world frame at the current pose.
struct WorldMoments {
    n: f64,
    /// `Σ p_i`.
    s1: Vector3<f64>,
    /// `Σ p_i p_iᵀ`.
    s2: Matrix3<f64>,
    /// `Σ p_i p̃_iᵀ`.
    c: Matrix3<f64>,
    /// `Σ p̃_i`.
    t1: Vector3<f64>,
    sum_observed_sq: f64,
    /// `Σ p̃_i p̃_iᵀ`.
    p2: Matrix3<f64>,
}

fn world_moments(m: &LinkMoments, ws: &BodyWorkspace) -> Option<WorldMoments> {
    let pose = ws.state().link_pose(m.link)?;
    let r = pose.rotation.to_rotation_matrix().into_inner();
    let t = pose.translation.vector;
    let rl = r * m.sum_local;
    Some(WorldMoments {
        n: m.n,
        s1: rl + t * m.n,
        s2: r * m.sum_local_outer * r.transpose()
            + rl * t.transpose()
            + t * rl.transpose()
            + t * t.transpose() * m.n,
        c: r * m.sum_local_observed + t * m.sum_observed.transpose(),
        t1: m.sum_observed,
        sum_observed_sq: m.sum_observed_sq,
        p2: m.sum_observed_outer,
    })
}

/// `Σ_i col_a(p_i)ᵀ M col_b(p_i)` from a link's world moments.
fn pair_sum_metric(w: &WorldMoments, a: &Column, b: &Column, m: &Matrix3<f64>) -> f64 {
    match (a, b) {
        (Column::Constant(u), Column::Constant(v)) => w.n * u.dot(&(m * v)),
        (Column::Constant(u), Column::Rotation { axis, origin })
        | (Column::Rotation { axis, origin }, Column::Constant(u)) => {
            (m * u).dot(&axis.cross(&(w.s1 - origin.coords * w.n)))
        }
        (
            Column::Rotation { axis: a, origin: o },
            Column::Rotation {
                axis: b,
                origin: o2,
            },
        ) => {
            let (o, o2) = (o.coords, o2.coords);
            // Σ (p − o)ᵀ N (p − o') = tr(N Σ (p − o')(p − o)ᵀ), N = [a]×ᵀ M [b]×.
            let n = a.cross_matrix().transpose() * m * b.cross_matrix();
            let outer =
                w.s2 - w.s1 * o.transpose() - o2 * w.s1.transpose() + o2 * o.transpose() * w.n;
            (n * outer).trace()
        }
    }
}

/// `Σ_i col(p_i)ᵀ M (p_i − p̃_i)` from a link's world moments.
fn gradient_sum_metric(w: &WorldMoments, col: &Column, m: &Matrix3<f64>) -> f64 {
    match col {
        Column::Constant(u) => (m * u).dot(&(w.s1 - w.t1)),
        Column::Rotation { axis, origin } => {
            let o = origin.coords;
            // Σ (p − o)ᵀ [a]×ᵀ M (p − p̃) = tr([a]×ᵀ M Σ (p − p̃)(p − o)ᵀ).
            let r_outer = w.s2 - w.s1 * o.transpose() - w.c.transpose() + w.t1 * o.transpose();
            (axis.cross_matrix().transpose() * m * r_outer).trace()
        }
    }
}

/// `Σ_i (p_i − p̃_i)ᵀ M (p_i − p̃_i)` from a link's world moments.
fn cost_metric(w: &WorldMoments, m: &Matrix3<f64>) -> f64 {
    (m * (w.s2 - w.c - w.c.transpose() + w.p2)).trace()
}

/// `Σ_i col_a(p_i) · col_b(p_i)` from a link's world moments.
fn pair_sum(w: &WorldMoments, a: &Column, b: &Column) -> f64 {
    match (a, b) {
        (Column::Constant(u), Column::Constant(v)) => w.n * u.dot(v),
        (Column::Constant(u), Column::Rotation { axis, origin })
        | (Column::Rotation { axis, origin }, Column::Constant(u)) => {
            u.dot(&axis.cross(&(w.s1 - origin.coords * w.n)))
        }
        (
            Column::Rotation { axis: a, origin: o },
            Column::Rotation {
                axis: b,
                origin: o2,
            },
        ) => {
            let (o, o2) = (o.coords, o2.coords);
            // Σ (p − o)·(p − o'), and Σ (p − o')(p − o)ᵀ.
            let dots = w.s2.trace() - o.dot(&w.s1) - o2.dot(&w.s1) + w.n * o.dot(&o2);
            let outer =
                w.s2 - w.s1 * o.transpose() - o2 * w.s1.transpose() + o2 * o.transpose() * w.n;
            a.dot(b) * dots - (a.transpose() * outer * b)[(0, 0)]
        }
    }
}

/// `Σ_i col(p_i) · (p_i − p̃_i)` from a link's world moments.
fn gradient_sum(w: &WorldMoments, col: &Column) -> f64 {
    match col {
        Column::Constant(u) => u.dot(&(w.s1 - w.t1)),
        Column::Rotation { axis, origin } => {
            let o = origin.coords;
            let c = &w.c;
            // Σ p_i × p̃_i from the cross moments.
            let x = Vector3::new(
                c[(1, 2)] - c[(2, 1)],
                c[(2, 0)] - c[(0, 2)],
                c[(0, 1)] - c[(1, 0)],
            );
            -axis.cross(&o).dot(&w.s1) - axis.dot(&(x - o.cross(&w.t1)))
        }
    }
}

/// Scratch of [`normal_equations`]: one link's columns.
#[derive(Debug, Clone, Default)]
pub struct NormalScratch {
    columns: Vec<(usize, Column)>,
}

/// The Gauss-Newton normal equations `H = JᵀJ`, `g = Jᵀr` (eqs. 1, 2, 5) of the
/// correspondences summarised by `moments`, at the pose of `ws`, into `h` (dof × dof)
/// and `g` (dof), from the moments (module docs). Returns the cost `Σ |r_i|²`.
///
/// # Errors
/// [`Error::DimensionMismatch`] for buffers of the wrong size.
pub fn normal_equations(
    body: &ArticulatedBody,
    moments: &Moments,
    ws: &BodyWorkspace,
    metric: Option<&Matrix3<f64>>,
    h: &mut DMatrix<f64>,
    g: &mut DVector<f64>,
    scratch: &mut NormalScratch,
) -> Result<f64> {
    check_buffers(body, h, g)?;
    h.fill(0.0);
    g.fill(0.0);
    let mut cost = 0.0;
    for m in moments.links() {
        let Some(w) = world_moments(m, ws) else {
            continue;
        };
        cost += match metric {
            Some(mm) => cost_metric(&w, mm),
            None => w.s2.trace() - 2.0 * w.c.trace() + w.sum_observed_sq,
        };
        body.link_columns(ws, m.link, &mut scratch.columns)?;
        let cols = &scratch.columns;
        for (i, (pa, ca)) in cols.iter().enumerate() {
            g[*pa] += match metric {
                Some(mm) => gradient_sum_metric(&w, ca, mm),
                None => gradient_sum(&w, ca),
            };
            for (pb, cb) in &cols[i..] {
                let v = match metric {
                    Some(mm) => pair_sum_metric(&w, ca, cb, mm),
                    None => pair_sum(&w, ca, cb),
                };
                h[(*pa, *pb)] += v;
                if pa != pb {
                    h[(*pb, *pa)] += v;
                }
            }
        }
    }
    Ok(cost.max(0.0))
}

/// [`normal_equations`] summed point by point from each correspondence's Jacobian
/// ([`ArticulatedBody::point_jacobian`]): the reference the moment form is tested
/// against. `O(points · dof²)`.
///
/// # Errors
/// As [`normal_equations`]; [`Error::OutOfRange`] for a bad link.
pub fn normal_equations_direct(
    body: &ArticulatedBody,
    correspondences: &[Correspondence],
    ws: &BodyWorkspace,
    metric: Option<&Matrix3<f64>>,
    h: &mut DMatrix<f64>,
    g: &mut DVector<f64>,
) -> Result<f64> {
    let m = metric.copied().unwrap_or_else(Matrix3::identity);
    check_buffers(body, h, g)?;
    h.fill(0.0);
    g.fill(0.0);
    let n = body.dof();
    let mut jac = vec![Vector3::zeros(); n];
    let mut scratch = Vec::new();
    let mut cost = 0.0;
    for c in correspondences {
        let pose = ws.state().link_pose(c.link).ok_or(Error::OutOfRange {
            what: "correspondence link",
            index: c.link,
            len: body.model().links().len(),
        })?;
        let p = pose * c.local;
        let r = p - c.observed;
        cost += r.dot(&(m * r));
        body.point_jacobian(ws, c.link, &p, &mut scratch, &mut jac)?;
        for a in 0..n {
            let mja = m * jac[a];
            g[a] += mja.dot(&r);
            for b in 0..n {
                h[(a, b)] += mja.dot(&jac[b]);
            }
        }
    }
    Ok(cost)
}

fn check_buffers(body: &ArticulatedBody, h: &DMatrix<f64>, g: &DVector<f64>) -> Result<()> {
    let n = body.dof();
    if h.nrows() != n || h.ncols() != n {
        return Err(Error::DimensionMismatch {
            what: "normal matrix (dof × dof)",
            expected: n,
            got: if h.nrows() != n { h.nrows() } else { h.ncols() },
        });
    }
    if g.len() != n {
        return Err(Error::DimensionMismatch {
            what: "gradient (dof)",
            expected: n,
            got: g.len(),
        });
    }
    Ok(())
}

/// The mask of `n` update parameters with the indices `fixed` set.
///
/// # Errors
/// [`Error::OutOfRange`] for an index of `n` or more.
pub fn fixed_mask(n: usize, fixed: &[usize]) -> Result<Vec<bool>> {
    let mut mask = vec![false; n];
    for &k in fixed {
        *mask.get_mut(k).ok_or(Error::OutOfRange {
            what: "fixed update parameter",
            index: k,
            len: n,
        })? = true;
    }
    Ok(mask)
}

/// Settings of [`GaussNewton`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GnParams {
    /// The damping `λ` of eq. 4 (the paper: 0.1).
    pub damping: f64,
    /// At most this many iterations per run.
    pub max_iterations: usize,
    /// Converged when the largest step component is below this (m for translations,
    /// rad for angles).
    pub step_tolerance: f64,
}

impl Default for GnParams {
    fn default() -> Self {
        Self {
            damping: 0.1,
            max_iterations: 20,
            step_tolerance: 1e-5,
        }
    }
}

impl GnParams {
    /// [`Error::InvalidParameter`] unless the damping is finite and ≥ 0, the tolerance
    /// finite and ≥ 0 and at least one iteration is allowed.
    pub fn check(&self) -> Result<()> {
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "damping",
                value: self.damping,
                reason: "must be finite and non-negative",
            });
        }
        if !(self.step_tolerance.is_finite() && self.step_tolerance >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "step_tolerance",
                value: self.step_tolerance,
                reason: "must be finite and non-negative",
            });
        }
        if self.max_iterations == 0 {
            return Err(Error::InvalidParameter {
                name: "max_iterations",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        Ok(())
    }
}

/// What a Gauss-Newton run did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GnReport {
    /// Iterations taken (steps applied).
    pub iterations: usize,
    /// `Σ |r_i|²` before the first step (m²).
    pub initial_cost: f64,
    /// `Σ |r_i|²` at the returned pose (m²).
    pub final_cost: f64,
    /// Whether the step tolerance was reached.
    pub converged: bool,
}

/// The damped Gauss-Newton solver of eq. 4 with its reusable buffers.
#[derive(Debug, Clone)]
pub struct GaussNewton {
    params: GnParams,
    /// Update parameters held fixed ([`GaussNewton::set_fixed`]).
    fixed: Vec<bool>,
    /// The residual metric `M` ([`GaussNewton::set_metric`]; `None`: Euclidean).
    metric: Option<Matrix3<f64>>,
    h: DMatrix<f64>,
    g: DVector<f64>,
    scratch: NormalScratch,
    q_trial: Vec<f64>,
    ws_trial: BodyWorkspace,
}

impl GaussNewton {
    /// A solver for `body`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for bad settings.
    pub fn new(body: &ArticulatedBody, params: GnParams) -> Result<Self> {
        params.check()?;
        let n = body.dof();
        Ok(Self {
            params,
            fixed: vec![false; n],
            metric: None,
            h: DMatrix::zeros(n, n),
            g: DVector::zeros(n),
            scratch: NormalScratch::default(),
            q_trial: vec![0.0; n],
            ws_trial: body.new_workspace(),
        })
    }

    /// The settings.
    pub fn params(&self) -> &GnParams {
        &self.params
    }

    /// Holds the update parameters `fixed` (indices into the update vector, see
    /// [`crate::body`]) at zero: their rows and columns of the normal equations are
    /// replaced by the identity and their gradient by 0, so only the others are
    /// estimated (e.g. the four arm DOFs of the paper's §5 with the body known).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for an index beyond the update length.
    pub fn set_fixed(&mut self, fixed: &[usize]) -> Result<()> {
        self.fixed = fixed_mask(self.fixed.len(), fixed)?;
        Ok(())
    }

    /// Which update parameters are held fixed.
    pub fn fixed(&self) -> &[bool] {
        &self.fixed
    }

    /// Weighs residuals by the symmetric positive semi-definite `metric` `M`: the cost
    /// becomes `Σ r_iᵀ M r_i` (the negative log-likelihood of anisotropic Gaussian
    /// noise with inverse covariance ∝ `M`, e.g. a depth camera's
    /// `R diag(1, 1, σ_lat²/σ_depth²) Rᵀ`); `None` restores eq. 3's Euclidean cost.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite entry, [`Error::InvalidParameter`] for an
    /// asymmetric matrix.
    pub fn set_metric(&mut self, metric: Option<Matrix3<f64>>) -> Result<()> {
        if let Some(m) = &metric {
            if let Some((i, v)) = m.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(Error::NonFinite {
                    what: "residual metric",
                    index: i,
                    value: *v,
                });
            }
            let asym = (m - m.transpose()).amax();
            if asym > 1e-12 * m.amax().max(1.0) {
                return Err(Error::InvalidParameter {
                    name: "residual metric asymmetry",
                    value: asym,
                    reason: "must be symmetric",
                });
            }
        }
        self.metric = metric;
        Ok(())
    }

    /// The residual metric (`None`: Euclidean).
    pub fn metric(&self) -> Option<&Matrix3<f64>> {
        self.metric.as_ref()
    }

    /// Zeroes the fixed parameters' rows, columns and gradient (identity diagonal).
    fn restrict(&mut self) {
        for (k, &f) in self.fixed.iter().enumerate() {
            if f {
                self.h.row_mut(k).fill(0.0);
                self.h.column_mut(k).fill(0.0);
                self.h[(k, k)] = 1.0;
                self.g[k] = 0.0;
            }
        }
    }

    /// Iterates eq. 4 on the correspondences of `moments` from configuration `q`
    /// (updated in place; `ws` holds its pose on return) until the largest step
    /// component is below the tolerance or the iterations run out. A step that would
    /// raise the cost ends the run without being taken (a safeguard the paper does not
    /// need with exact correspondences; with noisy ones it keeps the best pose).
    ///
    /// # Errors
    /// [`Error::Empty`] without correspondences; kinematics errors.
    pub fn solve(
        &mut self,
        body: &ArticulatedBody,
        moments: &Moments,
        q: &mut [f64],
        ws: &mut BodyWorkspace,
    ) -> Result<GnReport> {
        if moments.count() == 0 {
            return Err(Error::Empty {
                what: "correspondences",
            });
        }
        body.pose(q, ws)?;
        let mut cost = normal_equations(
            body,
            moments,
            ws,
            self.metric.as_ref(),
            &mut self.h,
            &mut self.g,
            &mut self.scratch,
        )?;
        let initial_cost = cost;
        let mut report = GnReport {
            iterations: 0,
            initial_cost,
            final_cost: cost,
            converged: false,
        };
        for _ in 0..self.params.max_iterations {
            self.restrict();
            for k in 0..self.h.nrows() {
                self.h[(k, k)] += self.params.damping;
            }
            // H + λI is positive definite for λ > 0; with λ = 0 and a rank-deficient
            // H (unobserved joints), fall back to a tiny damping.
            let chol = self.h.clone().cholesky().or_else(|| {
                let mut h = self.h.clone();
                for k in 0..h.nrows() {
                    h[(k, k)] += 1e-9;
                }
                h.cholesky()
            });
            let Some(chol) = chol else {
                break;
            };
            let step = -chol.solve(&self.g);
            let largest = step.amax();
            self.q_trial.copy_from_slice(q);
            body.apply(&mut self.q_trial, step.as_slice(), ws)?;
            body.pose(&self.q_trial, &mut self.ws_trial)?;
            let trial_cost = normal_equations(
                body,
                moments,
                &self.ws_trial,
                self.metric.as_ref(),
                &mut self.h,
                &mut self.g,
                &mut self.scratch,
            )?;
            if trial_cost > cost {
                break;
            }
            q.copy_from_slice(&self.q_trial);
            std::mem::swap(ws, &mut self.ws_trial);
            cost = trial_cost;
            report.iterations += 1;
            if largest < self.params.step_tolerance {
                report.converged = true;
                break;
            }
        }
        // `h`, `g` may belong to a rejected trial; the caller only needs q, ws, cost.
        report.final_cost = cost;
        Ok(report)
    }
}
