//! Multi-class support vector machines with a Gaussian (RBF) kernel, one-against-one
//! with majority voting (paper 07 §III-A), trained as libsvm trains them.
//!
//! # Binary problems
//!
//! For a pair of classes, C-SVC solves the dual
//!
//! ```text
//! min_α  ½ αᵀ Q α − eᵀ α    s.t.  yᵀ α = 0,  0 ≤ αᵢ ≤ C,    Qᵢⱼ = yᵢ yⱼ K(xᵢ, xⱼ),
//! K(a, b) = exp(−γ ‖a − b‖²)
//! ```
//!
//! by sequential minimal optimisation with libsvm's second-order working-set selection
//! (Fan, Chen & Lin 2005, "WSS2"): `i` maximises `−yᵢ ∇ᵢ` over the indices that may move
//! up, `j` minimises the second-order gain `−(gᵢ + gⱼ)² / (Kᵢᵢ + Kⱼⱼ − 2Kᵢⱼ)` over the
//! indices that may move down; the pair is updated analytically and clipped to the box
//! exactly as libsvm's `Solver::Solve` does. The solver stops when the maximal KKT
//! violation `m(α) − M(α)` falls below `tol` (libsvm's `eps`, default 10⁻³).
//! Shrinking (libsvm's `do_shrinking`) removes bounded variables that are unlikely to
//! move from the active set every `min(l, 1000)` iterations and reconstructs the full
//! gradient before the final check. Kernel rows live in an LRU cache with a memory
//! budget ([`SvmParams::cache_mb`]); each row is computed once per residency from
//! precomputed squared norms (`‖a − b‖² = ‖a‖² + ‖b‖² − 2 a·b`, sequential sums), in
//! parallel for long rows, and stored by default as `f32` like libsvm's `Qfloat`
//! (gradients and the diagonal stay `f64`), so the solver follows libsvm's path: the
//! same iterations and the same stopping point, not merely the same optimum within
//! tolerance; [`Precision::F64`] stores them exactly. The offset `ρ` is libsvm's: the mean of `yᵢ ∇ᵢ` over free variables, else the
//! midpoint of the feasible interval.
//!
//! # Multi-class
//!
//! `k(k−1)/2` binary machines, one per pair `i < j` (class `i` positive), trained in
//! parallel; a sample's class is the one with most votes, ties to the smaller class
//! index (libsvm's rule). Results do not depend on the thread count.

use crate::error::{check_positive, Error, Result};
use rand::seq::SliceRandom;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// libsvm's `TAU`: the curvature used where `Kᵢᵢ + Kⱼⱼ − 2Kᵢⱼ ≤ 0`.
const TAU: f64 = 1e-12;

/// Training settings (validated by [`SvmParams::check`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SvmParams {
    /// Box constraint `C > 0`.
    pub c: f64,
    /// RBF width `γ > 0` of `K(a, b) = exp(−γ ‖a − b‖²)`.
    pub gamma: f64,
    /// Stopping tolerance on the maximal KKT violation (libsvm's `-e`, 10⁻³).
    pub tol: f64,
    /// Shrinking heuristic (libsvm's `-h 1`, on).
    pub shrinking: bool,
    /// Kernel cache budget per binary problem, MB (libsvm's `-m`, 100).
    pub cache_mb: f64,
    /// Iteration cap per binary problem; `None`: libsvm's `max(10⁷, 100 l)`.
    pub max_iterations: Option<usize>,
    /// Storage of the kernel matrix entries.
    pub precision: Precision,
}

/// How kernel-matrix entries `Qᵢⱼ` are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Precision {
    /// `f32`, as libsvm's `Qfloat`: the same optimisation path as libsvm (iterations,
    /// stopping point), half the cache memory; the KKT conditions then hold to the
    /// tolerance plus the `f32` rounding of `Q` (≈ 10⁻⁷ relative).
    F32,
    /// `f64`: the dual optimum to the tolerance without that rounding.
    F64,
}

impl Default for SvmParams {
    fn default() -> Self {
        SvmParams {
            c: 1.0,
            gamma: 1.0,
            tol: 1e-3,
            shrinking: true,
            cache_mb: 100.0,
            max_iterations: None,
            precision: Precision::F32,
        }
    }
}

impl SvmParams {
    /// Checks every setting.
    pub fn check(&self) -> Result<()> {
        let positive = check_positive;
        positive("c", self.c)?;
        positive("gamma", self.gamma)?;
        positive("tol", self.tol)?;
        positive("cache_mb", self.cache_mb)?;
        if self.max_iterations == Some(0) {
            return Err(Error::InvalidParameter {
                name: "max_iterations",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        Ok(())
    }
}

/// A row-major `n × d` sample matrix, validated (finite, consistent sizes).
fn check_samples(x: &[f64], dim: usize, what: &'static str) -> Result<usize> {
    if dim == 0 {
        return Err(Error::Empty {
            what: "feature dimension",
        });
    }
    if x.is_empty() {
        return Err(Error::Empty { what });
    }
    if !x.len().is_multiple_of(dim) {
        return Err(Error::DimensionMismatch {
            what: "sample matrix length (a multiple of the dimension)",
            expected: dim * (x.len() / dim + 1),
            got: x.len(),
        });
    }
    if let Some(v) = x.iter().find(|v| !v.is_finite()) {
        return Err(Error::NonFinite { what, value: *v });
    }
    Ok(x.len() / dim)
}

/// RBF kernel data of a sample set: rows and squared norms.
struct KernelData<'a> {
    x: &'a [f64],
    dim: usize,
    sq: Vec<f64>,
    gamma: f64,
}

impl<'a> KernelData<'a> {
    fn new(x: &'a [f64], dim: usize, gamma: f64) -> Self {
        let sq = x
            .chunks_exact(dim)
            .map(|r| r.iter().map(|v| v * v).sum())
            .collect();
        KernelData { x, dim, sq, gamma }
    }

    fn row(&self, i: usize) -> &[f64] {
        &self.x[i * self.dim..(i + 1) * self.dim]
    }

    fn k(&self, i: usize, j: usize) -> f64 {
        let d: f64 = self
            .row(i)
            .iter()
            .zip(self.row(j))
            .map(|(a, b)| a * b)
            .sum();
        (-self.gamma * (self.sq[i] + self.sq[j] - 2.0 * d)).exp()
    }
}

/// The stored type of kernel-matrix entries ([`Precision`]).
trait QValue: Copy + Default + Send + Sync {
    fn from_f64(x: f64) -> Self;
    fn to_f64(self) -> f64;
}

impl QValue for f32 {
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

impl QValue for f64 {
    fn from_f64(x: f64) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self
    }
}

/// LRU cache of rows of `Q` (`Qᵢⱼ = yᵢ yⱼ K(xᵢ, xⱼ)`), doubly linked by index.
struct QCache<'a, T: QValue> {
    kd: KernelData<'a>,
    y: &'a [f64],
    /// `f32` entries, as libsvm's `Qfloat`: its optimisation path (and so its
    /// iteration counts and stopping point) depends on the rounding.
    rows: Vec<Option<Vec<T>>>,
    prev: Vec<usize>,
    next: Vec<usize>,
    /// Most and least recently used cached rows (`NONE` if empty).
    head: usize,
    tail: usize,
    cached: usize,
    capacity: usize,
    /// Rows computed (a cache statistic).
    computed: usize,
}

const NONE: usize = usize::MAX;

impl<'a, T: QValue> QCache<'a, T> {
    fn new(kd: KernelData<'a>, y: &'a [f64], cache_mb: f64) -> Self {
        let l = y.len();
        let row_bytes = (l * std::mem::size_of::<T>()).max(1) as f64;
        let capacity = ((cache_mb * 1024.0 * 1024.0 / row_bytes) as usize).clamp(2, l.max(2));
        QCache {
            kd,
            y,
            rows: vec![None; l],
            prev: vec![NONE; l],
            next: vec![NONE; l],
            head: NONE,
            tail: NONE,
            cached: 0,
            capacity,
            computed: 0,
        }
    }

    fn unlink(&mut self, i: usize) {
        let (p, n) = (self.prev[i], self.next[i]);
        if p != NONE {
            self.next[p] = n;
        } else {
            self.head = n;
        }
        if n != NONE {
            self.prev[n] = p;
        } else {
            self.tail = p;
        }
        self.prev[i] = NONE;
        self.next[i] = NONE;
    }

    fn push_front(&mut self, i: usize) {
        self.prev[i] = NONE;
        self.next[i] = self.head;
        if self.head != NONE {
            self.prev[self.head] = i;
        }
        self.head = i;
        if self.tail == NONE {
            self.tail = i;
        }
    }

    /// Makes row `i` resident and most recently used.
    fn touch(&mut self, i: usize) {
        if self.rows[i].is_some() {
            self.unlink(i);
            self.push_front(i);
            return;
        }
        let mut buf = if self.cached >= self.capacity {
            let victim = self.tail;
            self.unlink(victim);
            self.cached -= 1;
            self.rows[victim].take().unwrap_or_default()
        } else {
            Vec::new()
        };
        let l = self.y.len();
        buf.resize(l, T::default());
        let (kd, y) = (&self.kd, self.y);
        let yi = y[i];
        let fill = |(k, q): (usize, &mut T)| *q = T::from_f64(yi * y[k] * kd.k(i, k));
        if l >= 4096 {
            buf.par_iter_mut().enumerate().for_each(fill);
        } else {
            buf.iter_mut().enumerate().for_each(fill);
        }
        self.computed += 1;
        self.rows[i] = Some(buf);
        self.cached += 1;
        self.push_front(i);
    }

    /// Rows `i` and `j` (both resident afterwards; the capacity is at least 2).
    fn rows2(&mut self, i: usize, j: usize) -> (&[T], &[T]) {
        self.touch(i);
        self.touch(j);
        let ri = self.rows[i].as_deref().unwrap_or(&[]);
        let rj = self.rows[j].as_deref().unwrap_or(&[]);
        (ri, rj)
    }

    fn row(&mut self, i: usize) -> &[T] {
        self.touch(i);
        self.rows[i].as_deref().unwrap_or(&[])
    }
}

/// Bound status of a dual variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    Lower,
    Upper,
    Free,
}

/// The solution of one binary problem.
#[derive(Debug, Clone, PartialEq)]
pub struct BinarySolution {
    /// Dual variables `αᵢ ∈ [0, C]`, in the problem's sample order.
    pub alpha: Vec<f64>,
    /// Offset: `f(x) = Σ αᵢ yᵢ K(xᵢ, x) − ρ`.
    pub rho: f64,
    /// Dual objective `½ αᵀQα − Σ αᵢ` at the solution.
    pub objective: f64,
    /// Maximal KKT violation `m(α) − M(α)` at the solution (full gradient).
    pub kkt_violation: f64,
    /// SMO iterations.
    pub iterations: usize,
    /// Kernel rows computed (cache misses).
    pub kernel_rows: usize,
}

/// Solves the binary C-SVC dual for samples `x` (row-major, `dim` columns) with labels
/// `y ∈ {+1, −1}` (module docs).
///
/// Errors: empty or non-finite samples, mismatched sizes, labels other than ±1, a
/// single class, bad settings, and [`Error::NotConverged`] at the iteration cap.
pub fn solve_binary(
    x: &[f64],
    dim: usize,
    y: &[f64],
    params: &SvmParams,
) -> Result<BinarySolution> {
    params.check()?;
    match params.precision {
        Precision::F32 => solve::<f32>(x, dim, y, params),
        Precision::F64 => solve::<f64>(x, dim, y, params),
    }
}

fn solve<T: QValue>(
    x: &[f64],
    dim: usize,
    y: &[f64],
    params: &SvmParams,
) -> Result<BinarySolution> {
    let l = check_samples(x, dim, "binary SVM samples")?;
    if y.len() != l {
        return Err(Error::DimensionMismatch {
            what: "labels vs. samples",
            expected: l,
            got: y.len(),
        });
    }
    if let Some(v) = y.iter().find(|v| **v != 1.0 && **v != -1.0) {
        return Err(Error::UnknownLabel {
            label: v.to_string(),
            context: "binary SVM labels must be +1 or -1",
        });
    }
    if y.iter().all(|v| *v == y[0]) {
        return Err(Error::NoExamples {
            class: if y[0] > 0.0 { "-1".into() } else { "+1".into() },
        });
    }
    let c = params.c;
    let kd = KernelData::new(x, dim, params.gamma);
    let qd: Vec<f64> = (0..l).map(|i| kd.k(i, i)).collect();
    let mut q: QCache<'_, T> = QCache::new(kd, y, params.cache_mb);
    let mut alpha = vec![0.0; l];
    let mut status = vec![Status::Lower; l];
    // ∇f(α) = Qα − e, and Ḡ (the part from variables at the upper bound, for shrinking).
    let mut g = vec![-1.0; l];
    let mut g_bar = vec![0.0; l];
    let mut active: Vec<usize> = (0..l).collect();
    let mut unshrink = false;
    let max_iter = params
        .max_iterations
        .unwrap_or_else(|| 10_000_000usize.max(100usize.saturating_mul(l)));
    let eps = params.tol;
    let mut iter = 0usize;
    let mut counter = l.min(1000) + 1;
    let up = |s: Status| s == Status::Upper;
    let low = |s: Status| s == Status::Lower;
    let set_status = |a: f64| {
        if a >= c {
            Status::Upper
        } else if a <= 0.0 {
            Status::Lower
        } else {
            Status::Free
        }
    };
    loop {
        if iter >= max_iter {
            return Err(Error::NotConverged {
                what: "SMO",
                iterations: iter,
            });
        }
        counter -= 1;
        if counter == 0 {
            counter = l.min(1000);
            if params.shrinking {
                shrink(
                    &mut active,
                    &mut unshrink,
                    &mut g,
                    &g_bar,
                    &alpha,
                    &status,
                    y,
                    eps,
                    &mut q,
                );
            }
        }
        let sel = select_working_set(&active, &g, &status, y, &qd, eps, &mut q);
        let (i, j) = match sel {
            Some(p) => p,
            None => {
                if active.len() < l {
                    // Full gradient, all variables, and check again.
                    reconstruct_gradient(&active, &mut g, &g_bar, &alpha, &status, &mut q);
                    active = (0..l).collect();
                    match select_working_set(&active, &g, &status, y, &qd, eps, &mut q) {
                        Some(p) => {
                            counter = 1;
                            p
                        }
                        None => break,
                    }
                } else {
                    break;
                }
            }
        };
        iter += 1;
        let (qi, qj) = q.rows2(i, j);
        let (old_ai, old_aj) = (alpha[i], alpha[j]);
        let (mut ai, mut aj) = (old_ai, old_aj);
        if y[i] != y[j] {
            let mut quad = qd[i] + qd[j] + 2.0 * qi[j].to_f64();
            if quad <= 0.0 {
                quad = TAU;
            }
            let delta = (-g[i] - g[j]) / quad;
            let diff = ai - aj;
            ai += delta;
            aj += delta;
            if diff > 0.0 {
                if aj < 0.0 {
                    aj = 0.0;
                    ai = diff;
                }
            } else if ai < 0.0 {
                ai = 0.0;
                aj = -diff;
            }
            if diff > 0.0 {
                if ai > c {
                    ai = c;
                    aj = c - diff;
                }
            } else if aj > c {
                aj = c;
                ai = c + diff;
            }
        } else {
            let mut quad = qd[i] + qd[j] - 2.0 * qi[j].to_f64();
            if quad <= 0.0 {
                quad = TAU;
            }
            let delta = (g[i] - g[j]) / quad;
            let sum = ai + aj;
            ai -= delta;
            aj += delta;
            if sum > c {
                if ai > c {
                    ai = c;
                    aj = sum - c;
                }
            } else if aj < 0.0 {
                aj = 0.0;
                ai = sum;
            }
            if sum > c {
                if aj > c {
                    aj = c;
                    ai = sum - c;
                }
            } else if ai < 0.0 {
                ai = 0.0;
                aj = sum;
            }
        }
        alpha[i] = ai;
        alpha[j] = aj;
        let (dai, daj) = (ai - old_ai, aj - old_aj);
        for &k in &active {
            g[k] += qi[k].to_f64() * dai + qj[k].to_f64() * daj;
        }
        let (si, sj) = (status[i], status[j]);
        status[i] = set_status(ai);
        status[j] = set_status(aj);
        // Ḡ follows the variables entering or leaving the upper bound.
        for (idx, was) in [(i, si), (j, sj)] {
            let now = status[idx];
            if up(was) != up(now) {
                let row = q.row(idx);
                let sgn = if up(now) { c } else { -c };
                for (gb, &qk) in g_bar.iter_mut().zip(row) {
                    *gb += sgn * qk.to_f64();
                }
            }
        }
    }
    // ρ (libsvm's calculate_rho) and the objective, from the full gradient.
    let (mut ub, mut lb, mut sum_free, mut nr_free) =
        (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0usize);
    for t in 0..l {
        let yg = y[t] * g[t];
        if up(status[t]) {
            if y[t] < 0.0 {
                ub = ub.min(yg);
            } else {
                lb = lb.max(yg);
            }
        } else if low(status[t]) {
            if y[t] > 0.0 {
                ub = ub.min(yg);
            } else {
                lb = lb.max(yg);
            }
        } else {
            nr_free += 1;
            sum_free += yg;
        }
    }
    let rho = if nr_free > 0 {
        sum_free / nr_free as f64
    } else {
        0.5 * (ub + lb)
    };
    let objective = 0.5
        * alpha
            .iter()
            .zip(&g)
            .map(|(a, gi)| a * (gi - 1.0))
            .sum::<f64>();
    let kkt_violation = kkt_gap(&g, &status, y);
    Ok(BinarySolution {
        alpha,
        rho,
        objective,
        kkt_violation,
        iterations: iter,
        kernel_rows: q.computed,
    })
}

/// `m(α) − M(α)`: `max_{I_up} −yᵢ∇ᵢ − min_{I_low} −yᵢ∇ᵢ` (0 at a KKT point).
fn kkt_gap(g: &[f64], status: &[Status], y: &[f64]) -> f64 {
    let (mut m_up, mut m_low) = (f64::NEG_INFINITY, f64::INFINITY);
    for t in 0..g.len() {
        let v = -y[t] * g[t];
        let in_up = (y[t] > 0.0 && status[t] != Status::Upper)
            || (y[t] < 0.0 && status[t] != Status::Lower);
        let in_low = (y[t] > 0.0 && status[t] != Status::Lower)
            || (y[t] < 0.0 && status[t] != Status::Upper);
        if in_up {
            m_up = m_up.max(v);
        }
        if in_low {
            m_low = m_low.min(v);
        }
    }
    (m_up - m_low).max(0.0)
}

/// libsvm's second-order working-set selection over the active set; `None` when the
/// maximal violation is below `eps`.
fn select_working_set<T: QValue>(
    active: &[usize],
    g: &[f64],
    status: &[Status],
    y: &[f64],
    qd: &[f64],
    eps: f64,
    q: &mut QCache<'_, T>,
) -> Option<(usize, usize)> {
    let mut gmax = f64::NEG_INFINITY;
    let mut gmax_idx = NONE;
    for &t in active {
        if y[t] > 0.0 {
            if status[t] != Status::Upper && -g[t] >= gmax {
                gmax = -g[t];
                gmax_idx = t;
            }
        } else if status[t] != Status::Lower && g[t] >= gmax {
            gmax = g[t];
            gmax_idx = t;
        }
    }
    if gmax_idx == NONE {
        return None;
    }
    let i = gmax_idx;
    let qi = q.row(i);
    let mut gmax2 = f64::NEG_INFINITY;
    let mut gmin_idx = NONE;
    let mut obj_diff_min = f64::INFINITY;
    for &j in active {
        if y[j] > 0.0 {
            if status[j] != Status::Lower {
                let grad_diff = gmax + g[j];
                if g[j] >= gmax2 {
                    gmax2 = g[j];
                }
                if grad_diff > 0.0 {
                    let quad = qd[i] + qd[j] - 2.0 * y[i] * qi[j].to_f64();
                    let obj_diff = -(grad_diff * grad_diff) / if quad > 0.0 { quad } else { TAU };
                    if obj_diff <= obj_diff_min {
                        gmin_idx = j;
                        obj_diff_min = obj_diff;
                    }
                }
            }
        } else if status[j] != Status::Upper {
            let grad_diff = gmax - g[j];
            if -g[j] >= gmax2 {
                gmax2 = -g[j];
            }
            if grad_diff > 0.0 {
                let quad = qd[i] + qd[j] + 2.0 * y[i] * qi[j].to_f64();
                let obj_diff = -(grad_diff * grad_diff) / if quad > 0.0 { quad } else { TAU };
                if obj_diff <= obj_diff_min {
                    gmin_idx = j;
                    obj_diff_min = obj_diff;
                }
            }
        }
    }
    if gmax + gmax2 < eps || gmin_idx == NONE {
        return None;
    }
    Some((i, gmin_idx))
}

/// Recomputes `∇ᵢ` of the inactive variables: `Ḡᵢ − 1 + Σ_{free j} Qᵢⱼ αⱼ`.
fn reconstruct_gradient<T: QValue>(
    active: &[usize],
    g: &mut [f64],
    g_bar: &[f64],
    alpha: &[f64],
    status: &[Status],
    q: &mut QCache<'_, T>,
) {
    let l = g.len();
    if active.len() == l {
        return;
    }
    let mut is_active = vec![false; l];
    for &t in active {
        is_active[t] = true;
    }
    for t in 0..l {
        if !is_active[t] {
            g[t] = g_bar[t] - 1.0;
        }
    }
    for j in 0..l {
        if status[j] == Status::Free {
            let row = q.row(j);
            let aj = alpha[j];
            for t in 0..l {
                if !is_active[t] {
                    // Q is symmetric: Q_tj = Q_jt.
                    g[t] += aj * row[t].to_f64();
                }
            }
        }
    }
}

/// libsvm's shrinking: drops bounded variables whose gradient says they stay bounded.
#[allow(clippy::too_many_arguments)]
fn shrink<T: QValue>(
    active: &mut Vec<usize>,
    unshrink: &mut bool,
    g: &mut [f64],
    g_bar: &[f64],
    alpha: &[f64],
    status: &[Status],
    y: &[f64],
    eps: f64,
    q: &mut QCache<'_, T>,
) {
    let (mut gmax1, mut gmax2) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for &t in active.iter() {
        if y[t] > 0.0 {
            if status[t] != Status::Upper {
                gmax1 = gmax1.max(-g[t]);
            }
            if status[t] != Status::Lower {
                gmax2 = gmax2.max(g[t]);
            }
        } else {
            if status[t] != Status::Upper {
                gmax2 = gmax2.max(-g[t]);
            }
            if status[t] != Status::Lower {
                gmax1 = gmax1.max(g[t]);
            }
        }
    }
    if !*unshrink && gmax1 + gmax2 <= eps * 10.0 {
        *unshrink = true;
        reconstruct_gradient(active, g, g_bar, alpha, status, q);
        *active = (0..g.len()).collect();
    }
    let shrunk = |t: usize| match status[t] {
        Status::Upper => {
            if y[t] > 0.0 {
                -g[t] > gmax1
            } else {
                -g[t] > gmax2
            }
        }
        Status::Lower => {
            if y[t] > 0.0 {
                g[t] > gmax2
            } else {
                g[t] > gmax1
            }
        }
        Status::Free => false,
    };
    active.retain(|&t| !shrunk(t));
}

/// One trained binary machine of a pair `(i, j)`, class `i` positive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairMachine {
    /// Positive class.
    pub positive: usize,
    /// Negative class.
    pub negative: usize,
    /// Indices into [`Svm::support_vectors`].
    pub support: Vec<usize>,
    /// `αₖ yₖ` of those support vectors.
    pub coef: Vec<f64>,
    /// Offset `ρ`.
    pub rho: f64,
}

/// A trained multi-class SVM (one-against-one).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SvmData", into = "SvmData")]
pub struct Svm {
    n_classes: usize,
    dim: usize,
    gamma: f64,
    /// Row-major support vectors (the union over all pairs).
    sv: Vec<f64>,
    sv_sq: Vec<f64>,
    pairs: Vec<PairMachine>,
}

#[derive(Serialize, Deserialize)]
struct SvmData {
    n_classes: usize,
    dim: usize,
    gamma: f64,
    support_vectors: Vec<f64>,
    pairs: Vec<PairMachine>,
}

impl From<Svm> for SvmData {
    fn from(s: Svm) -> Self {
        SvmData {
            n_classes: s.n_classes,
            dim: s.dim,
            gamma: s.gamma,
            support_vectors: s.sv,
            pairs: s.pairs,
        }
    }
}

impl TryFrom<SvmData> for Svm {
    type Error = Error;
    fn try_from(d: SvmData) -> Result<Self> {
        if d.n_classes < 2 {
            return Err(Error::InvalidParameter {
                name: "n_classes",
                value: d.n_classes as f64,
                reason: "a classifier needs at least two classes",
            });
        }
        if !(d.gamma > 0.0 && d.gamma.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "gamma",
                value: d.gamma,
                reason: "must be positive and finite",
            });
        }
        let n_sv = check_samples(&d.support_vectors, d.dim, "support vectors")?;
        if d.pairs.len() != d.n_classes * (d.n_classes - 1) / 2 {
            return Err(Error::DimensionMismatch {
                what: "pair machines vs. classes",
                expected: d.n_classes * (d.n_classes - 1) / 2,
                got: d.pairs.len(),
            });
        }
        for p in &d.pairs {
            if p.positive >= d.n_classes || p.negative >= d.n_classes || p.positive >= p.negative {
                return Err(Error::UnknownLabel {
                    label: format!("({}, {})", p.positive, p.negative),
                    context: "pair machine classes",
                });
            }
            if p.support.len() != p.coef.len() {
                return Err(Error::DimensionMismatch {
                    what: "pair support vs. coefficients",
                    expected: p.support.len(),
                    got: p.coef.len(),
                });
            }
            if let Some(&k) = p.support.iter().find(|&&k| k >= n_sv) {
                return Err(Error::DimensionMismatch {
                    what: "support index vs. support vectors",
                    expected: n_sv,
                    got: k,
                });
            }
            if let Some(v) = p.coef.iter().chain([&p.rho]).find(|v| !v.is_finite()) {
                return Err(Error::NonFinite {
                    what: "pair machine",
                    value: *v,
                });
            }
        }
        let sv_sq = d
            .support_vectors
            .chunks_exact(d.dim)
            .map(|r| r.iter().map(|v| v * v).sum())
            .collect();
        Ok(Svm {
            n_classes: d.n_classes,
            dim: d.dim,
            gamma: d.gamma,
            sv: d.support_vectors,
            sv_sq,
            pairs: d.pairs,
        })
    }
}

/// Reusable buffers of [`Svm::predict_with`]: prediction allocates nothing per sample.
#[derive(Debug, Clone, Default)]
pub struct SvmWorkspace {
    kernel: Vec<f64>,
    votes: Vec<usize>,
    decisions: Vec<f64>,
}

impl SvmWorkspace {
    /// An empty workspace.
    pub fn new() -> Self {
        Self::default()
    }
}

/// Training statistics of [`Svm::train_with_report`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrainReport {
    /// Per pair `(i, j)`: SMO iterations, kernel rows computed, final KKT violation,
    /// dual objective.
    pub pairs: Vec<PairReport>,
    /// Distinct support vectors.
    pub n_support: usize,
}

/// One pair's statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairReport {
    /// Positive class.
    pub positive: usize,
    /// Negative class.
    pub negative: usize,
    /// Samples in the binary problem.
    pub samples: usize,
    /// SMO iterations.
    pub iterations: usize,
    /// Kernel rows computed.
    pub kernel_rows: usize,
    /// Maximal KKT violation at the end.
    pub kkt_violation: f64,
    /// Dual objective.
    pub objective: f64,
}

fn check_labels(labels: &[usize], n: usize, n_classes: usize) -> Result<()> {
    if labels.len() != n {
        return Err(Error::DimensionMismatch {
            what: "labels vs. samples",
            expected: n,
            got: labels.len(),
        });
    }
    if n_classes < 2 {
        return Err(Error::InvalidParameter {
            name: "n_classes",
            value: n_classes as f64,
            reason: "a classifier needs at least two classes",
        });
    }
    if let Some(l) = labels.iter().find(|&&l| l >= n_classes) {
        return Err(Error::UnknownLabel {
            label: l.to_string(),
            context: "training label beyond n_classes",
        });
    }
    let mut count = vec![0usize; n_classes];
    for &l in labels {
        count[l] += 1;
    }
    if let Some(c) = count.iter().position(|&c| c == 0) {
        return Err(Error::NoExamples {
            class: c.to_string(),
        });
    }
    Ok(())
}

impl Svm {
    /// Trains the `n_classes(n_classes−1)/2` pair machines on row-major samples `x`
    /// (`dim` columns) with labels `0..n_classes` (module docs).
    ///
    /// Errors: empty or non-finite samples, mismatched sizes, labels out of range, a
    /// class without examples, bad settings, an SMO that does not converge.
    pub fn train(
        x: &[f64],
        dim: usize,
        labels: &[usize],
        n_classes: usize,
        params: &SvmParams,
    ) -> Result<Svm> {
        Ok(Self::train_with_report(x, dim, labels, n_classes, params)?.0)
    }

    /// [`Svm::train`] with per-pair statistics.
    pub fn train_with_report(
        x: &[f64],
        dim: usize,
        labels: &[usize],
        n_classes: usize,
        params: &SvmParams,
    ) -> Result<(Svm, TrainReport)> {
        params.check()?;
        let n = check_samples(x, dim, "training samples")?;
        check_labels(labels, n, n_classes)?;
        let pairs: Vec<(usize, usize)> = (0..n_classes)
            .flat_map(|i| (i + 1..n_classes).map(move |j| (i, j)))
            .collect();
        // Per pair: the indices (class i first, then class j, each in data order).
        let solved = pairs
            .par_iter()
            .map(|&(ci, cj)| {
                let idx: Vec<usize> = (0..n)
                    .filter(|&k| labels[k] == ci)
                    .chain((0..n).filter(|&k| labels[k] == cj))
                    .collect();
                let mut sub = Vec::with_capacity(idx.len() * dim);
                for &k in &idx {
                    sub.extend_from_slice(&x[k * dim..(k + 1) * dim]);
                }
                let y: Vec<f64> = idx
                    .iter()
                    .map(|&k| if labels[k] == ci { 1.0 } else { -1.0 })
                    .collect();
                let sol = solve_binary(&sub, dim, &y, params)?;
                Ok((ci, cj, idx, y, sol))
            })
            .collect::<Result<Vec<_>>>()?;
        // The union of support vectors, in sample order.
        let mut sv_of = vec![NONE; n];
        for (_, _, idx, _, sol) in &solved {
            for (&k, &a) in idx.iter().zip(&sol.alpha) {
                if a > 0.0 {
                    sv_of[k] = 0;
                }
            }
        }
        let mut sv = Vec::new();
        let mut count = 0;
        for (k, s) in sv_of.iter_mut().enumerate() {
            if *s == 0 {
                *s = count;
                count += 1;
                sv.extend_from_slice(&x[k * dim..(k + 1) * dim]);
            }
        }
        let mut machines = Vec::with_capacity(solved.len());
        let mut reports = Vec::with_capacity(solved.len());
        for (ci, cj, idx, y, sol) in solved {
            let mut support = Vec::new();
            let mut coef = Vec::new();
            let mut order: Vec<usize> = (0..idx.len()).filter(|&t| sol.alpha[t] > 0.0).collect();
            order.sort_by_key(|&t| idx[t]);
            for t in order {
                support.push(sv_of[idx[t]]);
                coef.push(sol.alpha[t] * y[t]);
            }
            reports.push(PairReport {
                positive: ci,
                negative: cj,
                samples: idx.len(),
                iterations: sol.iterations,
                kernel_rows: sol.kernel_rows,
                kkt_violation: sol.kkt_violation,
                objective: sol.objective,
            });
            machines.push(PairMachine {
                positive: ci,
                negative: cj,
                support,
                coef,
                rho: sol.rho,
            });
        }
        let svm = Svm::try_from(SvmData {
            n_classes,
            dim,
            gamma: params.gamma,
            support_vectors: sv,
            pairs: machines,
        })?;
        let report = TrainReport {
            pairs: reports,
            n_support: count,
        };
        Ok((svm, report))
    }

    /// Number of classes.
    pub fn n_classes(&self) -> usize {
        self.n_classes
    }

    /// Feature dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The support vectors (row-major, [`Svm::dim`] columns).
    pub fn support_vectors(&self) -> &[f64] {
        &self.sv
    }

    /// The pair machines, ordered `(0,1), (0,2), …, (k−2, k−1)`.
    pub fn pairs(&self) -> &[PairMachine] {
        &self.pairs
    }

    fn check_sample(&self, x: &[f64]) -> Result<()> {
        if x.len() != self.dim {
            return Err(Error::DimensionMismatch {
                what: "sample dimension",
                expected: self.dim,
                got: x.len(),
            });
        }
        if let Some(v) = x.iter().find(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: "sample",
                value: *v,
            });
        }
        Ok(())
    }

    fn fill_decisions(&self, x: &[f64], ws: &mut SvmWorkspace) {
        let n_sv = self.sv_sq.len();
        ws.kernel.resize(n_sv, 0.0);
        let xsq: f64 = x.iter().map(|v| v * v).sum();
        for (k, (row, &s)) in ws
            .kernel
            .iter_mut()
            .zip(self.sv.chunks_exact(self.dim).zip(&self.sv_sq))
        {
            let d: f64 = row.iter().zip(x).map(|(a, b)| a * b).sum();
            *k = (-self.gamma * (s + xsq - 2.0 * d).max(0.0)).exp();
        }
        ws.decisions.clear();
        for p in &self.pairs {
            let mut f = -p.rho;
            for (&s, &c) in p.support.iter().zip(&p.coef) {
                f += c * ws.kernel[s];
            }
            ws.decisions.push(f);
        }
    }

    /// The pair decision values `fᵢⱼ(x)` (positive: class `i`), in [`Svm::pairs`] order.
    pub fn decision_values<'w>(&self, x: &[f64], ws: &'w mut SvmWorkspace) -> Result<&'w [f64]> {
        self.check_sample(x)?;
        self.fill_decisions(x, ws);
        Ok(&ws.decisions)
    }

    /// The class of one sample: most votes, ties to the smaller class index.
    pub fn predict_with(&self, x: &[f64], ws: &mut SvmWorkspace) -> Result<usize> {
        self.check_sample(x)?;
        self.fill_decisions(x, ws);
        ws.votes.clear();
        ws.votes.resize(self.n_classes, 0);
        for (p, &f) in self.pairs.iter().zip(&ws.decisions) {
            if f > 0.0 {
                ws.votes[p.positive] += 1;
            } else {
                ws.votes[p.negative] += 1;
            }
        }
        let mut best = 0;
        for c in 1..self.n_classes {
            if ws.votes[c] > ws.votes[best] {
                best = c;
            }
        }
        Ok(best)
    }

    /// Classes of row-major samples (in parallel; the result does not depend on the
    /// thread count).
    pub fn predict(&self, x: &[f64]) -> Result<Vec<usize>> {
        check_samples(x, self.dim, "samples to classify")?;
        x.par_chunks(self.dim)
            .map_init(SvmWorkspace::new, |ws, row| self.predict_with(row, ws))
            .collect()
    }

    /// Serialises the model as JSON.
    pub fn to_json(&self) -> Result<String> {
        Ok(serde_json::to_string(self)?)
    }

    /// Loads (and validates) a model from JSON.
    pub fn from_json(json: &str) -> Result<Self> {
        Ok(serde_json::from_str(json)?)
    }
}

/// The outcome of [`grid_search`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridSearch {
    /// The best `(C, γ)` (highest cross-validated accuracy; ties to the earlier
    /// candidate in `cs × gammas` order).
    pub best: (f64, f64),
    /// Its accuracy.
    pub best_accuracy: f64,
    /// Every candidate: `(C, γ, accuracy)`.
    pub scores: Vec<(f64, f64, f64)>,
}

/// Stratified `folds`-fold assignment of samples (a seeded shuffle per class, then
/// round robin), as libsvm's `svm_cross_validation` stratifies classification folds.
pub fn stratified_folds(labels: &[usize], folds: usize, seed: u64) -> Result<Vec<usize>> {
    if folds < 2 || folds > labels.len() {
        return Err(Error::InvalidParameter {
            name: "folds",
            value: folds as f64,
            reason: "need 2 ≤ folds ≤ number of samples",
        });
    }
    let n_classes = labels.iter().max().map_or(0, |m| m + 1);
    let mut rng = oac_core::rng_from_seed(seed);
    let mut fold = vec![0usize; labels.len()];
    let mut next = 0usize;
    for c in 0..n_classes {
        let mut idx: Vec<usize> = (0..labels.len()).filter(|&k| labels[k] == c).collect();
        idx.shuffle(&mut rng);
        for k in idx {
            fold[k] = next % folds;
            next += 1;
        }
    }
    Ok(fold)
}

/// Cross-validated accuracy of every `(C, γ)` of `cs × gammas` (stratified folds from
/// `seed`, other settings from `base`), candidates in parallel.
#[allow(clippy::too_many_arguments)]
pub fn grid_search(
    x: &[f64],
    dim: usize,
    labels: &[usize],
    n_classes: usize,
    cs: &[f64],
    gammas: &[f64],
    folds: usize,
    seed: u64,
    base: &SvmParams,
) -> Result<GridSearch> {
    let n = check_samples(x, dim, "training samples")?;
    check_labels(labels, n, n_classes)?;
    if cs.is_empty() || gammas.is_empty() {
        return Err(Error::Empty {
            what: "grid-search candidates",
        });
    }
    let fold = stratified_folds(labels, folds, seed)?;
    let candidates: Vec<(f64, f64)> = cs
        .iter()
        .flat_map(|&c| gammas.iter().map(move |&g| (c, g)))
        .collect();
    let scores = candidates
        .par_iter()
        .map(|&(c, g)| {
            let params = SvmParams {
                c,
                gamma: g,
                ..base.clone()
            };
            let mut correct = 0usize;
            for f in 0..folds {
                let (mut xt, mut yt, mut xv, mut yv) =
                    (Vec::new(), Vec::new(), Vec::new(), Vec::new());
                for k in 0..n {
                    let row = &x[k * dim..(k + 1) * dim];
                    if fold[k] == f {
                        xv.extend_from_slice(row);
                        yv.push(labels[k]);
                    } else {
                        xt.extend_from_slice(row);
                        yt.push(labels[k]);
                    }
                }
                let m = Svm::train(&xt, dim, &yt, n_classes, &params)?;
                let pred = m.predict(&xv)?;
                correct += pred.iter().zip(&yv).filter(|(a, b)| a == b).count();
            }
            Ok((c, g, correct as f64 / n as f64))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut best = 0;
    for (k, s) in scores.iter().enumerate() {
        if s.2 > scores[best].2 {
            best = k;
        }
    }
    Ok(GridSearch {
        best: (scores[best].0, scores[best].1),
        best_accuracy: scores[best].2,
        scores,
    })
}
