//! Re-timing (paper 01, Sec. III-C): a multivariate tensor-product B-spline
//! `f: ℝᵐ → ℝ` over the goal domain, fitted by regularised least squares to the
//! examples' durations `(qᵢ, Tᵢ)` (eq. 10-11) — and, with the same machinery, to their
//! release times. A synthesized movement keeps its coefficients on knots scaled by
//! `T = f(q)` (eq. 12, [`crate::bspline::BSpline::retimed`]).
//!
//! The paper used one fixed basis for every training density and found that the timing
//! function then limited the precision with dense data. Here the basis follows the data
//! ([`GoalSpline::fit_to_density`]): per goal coordinate, as many basis functions as the
//! examples have distinct values along it (at most [`MAX_BASIS_PER_DIM`]), so a denser
//! library gets a finer timing function.

use crate::bspline::{basis_funs, KnotVector};
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Upper bound on basis functions per goal coordinate.
pub const MAX_BASIS_PER_DIM: usize = 24;

/// Upper bound on the total number of tensor-product basis functions (the fit solves a
/// dense system of this size): per-coordinate counts are reduced, largest first, until
/// the product fits.
pub const MAX_BASIS_TOTAL: usize = 1024;

/// A tensor-product B-spline function of the goal, `f(q) = Σ a_k B_k(q)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalSpline {
    /// One knot vector per goal coordinate.
    knots: Vec<KnotVector>,
    /// Coefficients in row-major order over the per-dimension basis indices
    /// (the last coordinate varies fastest).
    coefficients: Vec<f64>,
}

impl GoalSpline {
    /// Fits `f` to `(goals[i], values[i])` on the given per-coordinate knot vectors,
    /// minimising `Σ (f(qᵢ) - vᵢ)² + λ Σ_k Σ_d (Δ²_d a)_k²` (a second-difference
    /// smoothness penalty along each coordinate; `λ ≥ 0`, relative to the data's
    /// normal-matrix scale), so cells without data stay well defined.
    pub fn fit(
        goals: &[Vec<f64>],
        values: &[f64],
        knots: Vec<KnotVector>,
        lambda: f64,
    ) -> Result<Self> {
        let m = knots.len();
        if goals.is_empty() {
            return Err(Error::Empty { what: "goals" });
        }
        if goals.len() != values.len() {
            return Err(Error::DimensionMismatch {
                what: "values vs. goals",
                expected: goals.len(),
                got: values.len(),
            });
        }
        if m == 0 {
            return Err(Error::Empty {
                what: "goal coordinates",
            });
        }
        if !(lambda.is_finite() && lambda >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "lambda",
                value: lambda,
                reason: "the smoothness weight must be finite and non-negative",
            });
        }
        for (g, v) in goals.iter().zip(values) {
            if g.len() != m {
                return Err(Error::DimensionMismatch {
                    what: "goal dimension",
                    expected: m,
                    got: g.len(),
                });
            }
            if let Some(x) = g.iter().chain(std::iter::once(v)).find(|x| !x.is_finite()) {
                return Err(Error::NonFinite {
                    what: "timing data",
                    value: *x,
                });
            }
        }
        let shape: Vec<usize> = knots.iter().map(KnotVector::num_basis).collect();
        let n: usize = shape.iter().product();
        let mut ata = DMatrix::<f64>::zeros(n, n);
        let mut atb = DVector::<f64>::zeros(n);
        let spline = GoalSpline {
            knots,
            coefficients: vec![0.0; n],
        };
        let mut idx = Vec::new();
        let mut val = Vec::new();
        for (g, &v) in goals.iter().zip(values) {
            spline.nonzero_basis(g, &mut idx, &mut val)?;
            for (a, &ia) in idx.iter().enumerate() {
                atb[ia] += val[a] * v;
                for (b, &ib) in idx.iter().enumerate() {
                    ata[(ia, ib)] += val[a] * val[b];
                }
            }
        }
        // Smoothness: second differences of the coefficients along every coordinate.
        let scale = (0..n).map(|i| ata[(i, i)]).fold(0.0, f64::max).max(1e-300);
        if lambda > 0.0 {
            let mut strides = vec![1usize; m];
            for d in (0..m.saturating_sub(1)).rev() {
                strides[d] = strides[d + 1] * shape[d + 1];
            }
            for d in 0..m {
                for flat in 0..n {
                    let k = (flat / strides[d]) % shape[d];
                    if k + 2 >= shape[d] {
                        continue;
                    }
                    let i = [flat, flat + strides[d], flat + 2 * strides[d]];
                    let c = [1.0, -2.0, 1.0];
                    for a in 0..3 {
                        for b in 0..3 {
                            ata[(i[a], i[b])] += lambda * scale * c[a] * c[b];
                        }
                    }
                }
            }
        }
        // A tiny ridge picks the smallest coefficients where the data leave a direction
        // undetermined (a coordinate all examples share).
        for i in 0..n {
            ata[(i, i)] += 1e-9 * scale;
        }
        let chol = ata.cholesky().ok_or_else(|| Error::Singular {
            reason: format!(
                "goal spline with {n} basis functions on {} examples: add smoothing (lambda > 0) or fewer basis functions",
                goals.len()
            ),
        })?;
        let a = chol.solve(&atb);
        Ok(GoalSpline {
            knots: spline.knots,
            coefficients: a.as_slice().to_vec(),
        })
    }

    /// Fits `f` with a basis that follows the data density: per coordinate, cubic
    /// (or lower degree when there are fewer than 4 distinct values) B-splines on uniform
    /// knots over the goals' range, with as many basis functions as there are distinct
    /// goal values along that coordinate (capped at [`MAX_BASIS_PER_DIM`], and the
    /// product at [`MAX_BASIS_TOTAL`]), and a light smoothness penalty (`1e-6`).
    pub fn fit_to_density(goals: &[Vec<f64>], values: &[f64]) -> Result<Self> {
        let m = goals
            .first()
            .map(Vec::len)
            .ok_or(Error::Empty { what: "goals" })?;
        let mut ranges = Vec::with_capacity(m);
        let mut counts = Vec::with_capacity(m);
        for d in 0..m {
            let mut xs: Vec<f64> = goals.iter().filter_map(|g| g.get(d).copied()).collect();
            if let Some(x) = xs.iter().find(|x| !x.is_finite()) {
                return Err(Error::NonFinite {
                    what: "goal coordinate",
                    value: *x,
                });
            }
            xs.sort_by(f64::total_cmp);
            let (lo, hi) = (xs[0], xs[xs.len() - 1]);
            let tol = 1e-9 * (hi - lo).abs().max(1.0);
            xs.dedup_by(|a, b| (*a - *b).abs() <= tol);
            ranges.push((lo, hi));
            counts.push(xs.len().min(MAX_BASIS_PER_DIM));
        }
        while counts.iter().product::<usize>() > MAX_BASIS_TOTAL {
            let (i, _) = counts
                .iter()
                .enumerate()
                .max_by_key(|(_, c)| **c)
                .expect("m >= 1 coordinates");
            counts[i] -= 1;
        }
        let mut knots = Vec::with_capacity(m);
        for (&(lo, hi), &distinct) in ranges.iter().zip(&counts) {
            let kv = if distinct < 2 || hi <= lo {
                // All examples share this coordinate: a linear basis over a unit range
                // around it, which the smoothness penalty keeps flat.
                KnotVector::uniform(1, lo - 0.5, lo + 0.5, 1)?
            } else {
                let degree = (distinct - 1).clamp(1, 3);
                let intervals = distinct - degree;
                KnotVector::uniform(degree, lo, hi, intervals)?
            };
            knots.push(kv);
        }
        Self::fit(goals, values, knots, 1e-6)
    }

    /// Goal dimension `m`.
    pub fn goal_dim(&self) -> usize {
        self.knots.len()
    }

    /// The per-coordinate knot vectors.
    pub fn knots(&self) -> &[KnotVector] {
        &self.knots
    }

    /// Indices and values of the basis functions that do not vanish at `q`.
    fn nonzero_basis(&self, q: &[f64], idx: &mut Vec<usize>, val: &mut Vec<f64>) -> Result<()> {
        let m = self.knots.len();
        if q.len() != m {
            return Err(Error::DimensionMismatch {
                what: "goal dimension",
                expected: m,
                got: q.len(),
            });
        }
        idx.clear();
        idx.push(0);
        val.clear();
        val.push(1.0);
        let mut buf = [0.0; crate::bspline::MAX_DEGREE + 1];
        for (d, kv) in self.knots.iter().enumerate() {
            let p = kv.degree();
            let (lo, hi) = kv.domain();
            // Outside the training box the function extrapolates with the edge span.
            let x = q[d].clamp(lo, hi);
            let span = basis_funs(kv, x, 0, &mut buf[..p + 1])?;
            let nb = kv.num_basis();
            // Expand in place, back to front: entry e becomes entries e·(p+1) + r.
            let old = idx.len();
            idx.resize(old * (p + 1), 0);
            val.resize(old * (p + 1), 0.0);
            for e in (0..old).rev() {
                let (oi, ov) = (idx[e], val[e]);
                for (r, b) in buf[..=p].iter().enumerate() {
                    idx[e * (p + 1) + r] = oi * nb + (span - p + r);
                    val[e * (p + 1) + r] = ov * b;
                }
            }
        }
        Ok(())
    }

    /// `f(q)`. Goals outside the fitted box are clamped onto it (constant extrapolation
    /// of the edge values along the offending coordinate).
    pub fn eval(&self, q: &[f64]) -> Result<f64> {
        if let Some(x) = q.iter().find(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                what: "goal",
                value: *x,
            });
        }
        let mut idx = Vec::with_capacity(16);
        let mut val = Vec::with_capacity(16);
        self.nonzero_basis(q, &mut idx, &mut val)?;
        Ok(idx
            .iter()
            .zip(&val)
            .map(|(&i, &v)| self.coefficients[i] * v)
            .sum())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(nx: usize, ny: usize) -> Vec<Vec<f64>> {
        let mut g = Vec::new();
        for i in 0..nx {
            for j in 0..ny {
                g.push(vec![
                    1.2 + 4.0 * i as f64 / (nx - 1) as f64,
                    0.1 + 2.0 * j as f64 / (ny - 1) as f64,
                ]);
            }
        }
        g
    }

    #[test]
    fn reproduces_smooth_functions_and_refines_with_density() {
        let f = |q: &[f64]| 0.4 + 0.05 * q[0] + 0.02 * (0.8 * q[0]).sin() * q[1].cos();
        let test: Vec<Vec<f64>> = grid(41, 21);
        let mut errs = Vec::new();
        for (nx, ny) in [(5, 3), (9, 5), (17, 9)] {
            let g = grid(nx, ny);
            let v: Vec<f64> = g.iter().map(|q| f(q)).collect();
            let s = GoalSpline::fit_to_density(&g, &v).unwrap();
            // At the data the fit is close (nearly interpolating).
            for (q, y) in g.iter().zip(&v) {
                assert!((s.eval(q).unwrap() - y).abs() < 2e-3);
            }
            let err = test
                .iter()
                .map(|q| (s.eval(q).unwrap() - f(q)).abs())
                .fold(0.0, f64::max);
            errs.push(err);
        }
        // Denser data, finer basis, smaller error.
        assert!(errs[2] < errs[1] && errs[1] < errs[0], "{errs:?}");
        assert!(errs[2] < 1e-3, "{errs:?}");
    }

    #[test]
    fn linear_functions_are_exact_and_one_dimensional_goals_work() {
        let g: Vec<Vec<f64>> = [1.37, 1.63, 1.77, 1.98, 2.18]
            .iter()
            .map(|&x| vec![x])
            .collect();
        let v: Vec<f64> = g.iter().map(|q| 0.3 + 0.1 * q[0]).collect();
        let s = GoalSpline::fit_to_density(&g, &v).unwrap();
        for x in [1.4, 1.7, 2.1] {
            assert!((s.eval(&[x]).unwrap() - (0.3 + 0.1 * x)).abs() < 1e-6);
        }
        assert!(s.eval(&[1.0, 2.0]).is_err());
        assert!(s.eval(&[f64::NAN]).is_err());
    }

    #[test]
    fn a_coordinate_shared_by_all_examples_is_ignored() {
        let g: Vec<Vec<f64>> = [1.0, 2.0, 3.0, 4.0].iter().map(|&x| vec![x, 0.1]).collect();
        let v: Vec<f64> = g.iter().map(|q| 0.5 * q[0]).collect();
        let s = GoalSpline::fit_to_density(&g, &v).unwrap();
        assert!((s.eval(&[2.5, 0.1]).unwrap() - 1.25).abs() < 1e-6);
        assert!((s.eval(&[2.5, 0.3]).unwrap() - 1.25).abs() < 1e-6);
    }

    #[test]
    fn many_goal_dimensions_stay_within_the_basis_budget() {
        // 3-D goals on a 12 × 12 × 12 grid: the per-coordinate counts are reduced.
        let mut g = Vec::new();
        for i in 0..12 {
            for j in 0..12 {
                for k in 0..12 {
                    g.push(vec![i as f64, j as f64, k as f64]);
                }
            }
        }
        let v: Vec<f64> = g.iter().map(|q| q[0] + 2.0 * q[1] - q[2]).collect();
        let s = GoalSpline::fit_to_density(&g, &v).unwrap();
        let total: usize = s.knots().iter().map(KnotVector::num_basis).product();
        assert!(total <= MAX_BASIS_TOTAL, "{total}");
        assert!((s.eval(&[3.5, 4.5, 5.5]).unwrap() - (3.5 + 9.0 - 5.5)).abs() < 1e-4);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(GoalSpline::fit_to_density(&[], &[]).is_err());
        assert!(GoalSpline::fit_to_density(&[vec![1.0]], &[f64::NAN]).is_err());
        assert!(GoalSpline::fit_to_density(&[vec![1.0], vec![2.0]], &[1.0]).is_err());
    }
}
