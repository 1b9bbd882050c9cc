//! B-splines: clamped knot vectors, basis functions with derivatives, vector-valued
//! splines, knot insertion and banded least-squares fitting.
//!
//! Paper 01 (Ude et al. 2007, eq. 1) writes a movement as `M(t) = Σ_k b_k B_k(t)` in a
//! B-spline basis of "fifth order", i.e. **degree 5** (polynomial pieces of degree 5,
//! six basis functions on the initial clamped knots `{0×6, 1×6}`). Everything here works
//! for degrees `1..=`[`MAX_DEGREE`].
//!
//! Conventions (de Boor, *A Practical Guide to Splines*; Piegl & Tiller, *The NURBS
//! Book*, 2nd ed., ch. 2):
//! - a knot vector `u_0 ≤ … ≤ u_{m}` of degree `p` defines `n = m − p` basis functions
//!   `B_0 … B_{n−1}`; `B_k` is supported on `[u_k, u_{k+p+1})`;
//! - knot vectors are *clamped*: the first and last knots are repeated `p + 1` times,
//!   so the spline starts at its first and ends at its last coefficient; interior knots
//!   have multiplicity at most `p`, so the spline is at least continuous;
//! - on a span `[u_i, u_{i+1})` only `B_{i−p} … B_i` are non-zero. At an interior knot
//!   the span to its right is used (right-continuous derivatives); at the domain end the
//!   last non-empty span (left limit), so the domain is the closed interval.
//! - derivatives are with respect to the parameter `t`, in its units.

use serde::{Deserialize, Serialize};

use crate::banded::BandedSpd;
use crate::error::{Error, Result};

/// Highest supported polynomial degree (basis evaluation uses fixed stack arrays).
pub const MAX_DEGREE: usize = 7;

/// Highest derivative order that [`basis_funs`] and [`BSpline::derivative_into`] return.
pub const MAX_DERIV: usize = 3;

/// Number of basis functions that can be non-zero at a point, at most.
const MAX_ORDER: usize = MAX_DEGREE + 1;

/// Length of an output buffer for [`basis_funs`] that fits every degree and derivative
/// order: `(MAX_DERIV + 1) · (MAX_DEGREE + 1)`.
pub const BASIS_BUF_LEN: usize = (MAX_DERIV + 1) * MAX_ORDER;

/// A validated, clamped knot vector of a given degree.
///
/// Invariants (checked by every constructor and by deserialisation): degree in
/// `1..=`[`MAX_DEGREE`]; at least `2(degree + 1)` knots, all finite and non-decreasing;
/// the first and the last value each repeated exactly `degree + 1` times, first < last;
/// every interior knot strictly inside the domain with multiplicity at most `degree`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "KnotVectorData")]
pub struct KnotVector {
    /// Polynomial degree `p`.
    degree: usize,
    /// All knots, including the `p + 1` repeated end knots.
    knots: Vec<f64>,
}

/// Unvalidated serde image of [`KnotVector`].
#[derive(Deserialize)]
struct KnotVectorData {
    degree: usize,
    knots: Vec<f64>,
}

impl TryFrom<KnotVectorData> for KnotVector {
    type Error = Error;

    fn try_from(raw: KnotVectorData) -> Result<Self> {
        Self::new(raw.degree, raw.knots)
    }
}

/// Checks a degree against `1..=MAX_DEGREE`.
fn check_degree(degree: usize) -> Result<()> {
    if degree == 0 || degree > MAX_DEGREE {
        return Err(Error::InvalidParameter {
            name: "degree",
            value: degree as f64,
            reason: "must lie in 1..=MAX_DEGREE (7)",
        });
    }
    Ok(())
}

/// Checks a positive finite scalar.
fn check_positive(name: &'static str, value: f64) -> Result<()> {
    if !(value > 0.0) || !value.is_finite() {
        return Err(Error::InvalidParameter {
            name,
            value,
            reason: "must be positive and finite",
        });
    }
    Ok(())
}

/// Checks that every value of `values` is finite.
fn check_finite(what: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(Error::NonFinite { what, value }),
        None => Ok(()),
    }
}

impl KnotVector {
    /// A knot vector from all its knots (end knots included); see the type docs for what
    /// is checked. Errors: [`Error::InvalidParameter`] (degree),
    /// [`Error::DimensionMismatch`] (too short), [`Error::NonFinite`],
    /// [`Error::InvalidKnots`] naming the offending knot by its index in `knots`.
    pub fn new(degree: usize, knots: Vec<f64>) -> Result<Self> {
        check_degree(degree)?;
        let p = degree;
        let len = knots.len();
        if len < 2 * (p + 1) {
            return Err(Error::DimensionMismatch {
                what: "knot vector length (at least 2 · (degree + 1))",
                expected: 2 * (p + 1),
                got: len,
            });
        }
        check_finite("knot vector", &knots)?;
        let bad = |reason: &'static str, index: usize| Error::InvalidKnots {
            reason,
            index,
            value: knots[index],
        };
        let (start, end) = (knots[0], knots[len - 1]);
        if !(start < end) {
            return Err(bad(
                "empty domain: the first knot must be below the last",
                len - 1,
            ));
        }
        if let Some(i) = (1..=p).find(|&i| knots[i] != start) {
            return Err(bad(
                "not clamped: the first degree + 1 knots must be equal",
                i,
            ));
        }
        if let Some(i) = (len - p - 1..len).find(|&i| knots[i] != end) {
            return Err(bad(
                "not clamped: the last degree + 1 knots must be equal",
                i,
            ));
        }
        let interior = p + 1..len - p - 1;
        if let Some(i) = interior
            .clone()
            .find(|&i| !(knots[i] > start && knots[i] < end))
        {
            return Err(bad(
                "interior knot must lie strictly inside the domain (an end knot may \
                 appear only degree + 1 times)",
                i,
            ));
        }
        if let Some(i) = interior.clone().find(|&i| knots[i] < knots[i - 1]) {
            return Err(bad("knots must be non-decreasing", i));
        }
        let mut run = 0;
        for i in interior {
            run = if i > p + 1 && knots[i] == knots[i - 1] {
                run + 1
            } else {
                1
            };
            if run > p {
                return Err(bad(
                    "interior knot multiplicity exceeds the degree (the spline would be \
                     discontinuous)",
                    i,
                ));
            }
        }
        Ok(Self { degree, knots })
    }

    /// The clamped knot vector `{start×(p+1), interior…, end×(p+1)}`.
    ///
    /// `interior` must be non-decreasing, strictly inside `(start, end)`, with
    /// multiplicities at most `degree`. An [`Error::InvalidKnots`] index counts in the
    /// full knot vector: interior knot `i` has index `degree + 1 + i`.
    pub fn clamped(degree: usize, start: f64, end: f64, interior: &[f64]) -> Result<Self> {
        check_degree(degree)?;
        check_finite("knot vector domain", &[start, end])?;
        if !(start < end) {
            return Err(Error::InvalidParameter {
                name: "end",
                value: end,
                reason: "the domain end must exceed its start",
            });
        }
        let mut knots = Vec::with_capacity(2 * (degree + 1) + interior.len());
        knots.extend(std::iter::repeat_n(start, degree + 1));
        knots.extend_from_slice(interior);
        knots.extend(std::iter::repeat_n(end, degree + 1));
        Self::new(degree, knots)
    }

    /// The clamped knot vector with `intervals` equal spans on `[start, end]`
    /// (`intervals − 1` simple interior knots).
    pub fn uniform(degree: usize, start: f64, end: f64, intervals: usize) -> Result<Self> {
        if intervals == 0 {
            return Err(Error::InvalidParameter {
                name: "intervals",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        check_degree(degree)?;
        check_finite("knot vector domain", &[start, end])?;
        let width = end - start;
        let mut interior = Vec::new();
        interior
            .try_reserve_exact(intervals - 1)
            .map_err(|_| Error::InvalidParameter {
                name: "intervals",
                value: intervals as f64,
                reason: "too many intervals to allocate",
            })?;
        interior.extend((1..intervals).map(|i| start + width * (i as f64 / intervals as f64)));
        Self::clamped(degree, start, end, &interior)
    }

    /// Polynomial degree `p` (paper 01's "fifth order" is degree 5).
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// All knots, the repeated end knots included.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Number of basis functions, `knots().len() − degree − 1`.
    pub fn num_basis(&self) -> usize {
        self.knots.len() - self.degree - 1
    }

    /// The domain `[start, end]` (first and last knot).
    pub fn domain(&self) -> (f64, f64) {
        (self.knots[0], self.knots[self.knots.len() - 1])
    }

    /// The interior knots (without the `degree + 1` copies of each end).
    pub fn interior(&self) -> &[f64] {
        &self.knots[self.degree + 1..self.knots.len() - self.degree - 1]
    }

    /// How many times `t` occurs in the knot vector (exact comparison).
    pub fn multiplicity(&self, t: f64) -> usize {
        let lo = self.knots.partition_point(|&k| k < t);
        let hi = self.knots.partition_point(|&k| k <= t);
        hi - lo
    }

    /// Distance from `t` to the nearest knot (`0` at a knot; `NaN` for a `NaN` `t`).
    pub fn nearest_knot_distance(&self, t: f64) -> f64 {
        if t.is_nan() {
            return f64::NAN;
        }
        let i = self.knots.partition_point(|&k| k < t);
        let right = self.knots.get(i).map_or(f64::INFINITY, |&k| k - t);
        let left = i
            .checked_sub(1)
            .and_then(|j| self.knots.get(j))
            .map_or(f64::INFINITY, |&k| t - k);
        left.min(right)
    }

    /// The smallest positive distance between two distinct knots (the shortest
    /// non-empty span).
    pub fn min_gap(&self) -> f64 {
        self.knots
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|&d| d > 0.0)
            .fold(f64::INFINITY, f64::min)
    }

    /// Index of the knot vector after inserting `t` once, with the checks of
    /// [`KnotVector::with_knot`].
    fn insertion_index(&self, t: f64) -> Result<usize> {
        check_finite("inserted knot", &[t])?;
        let (start, end) = self.domain();
        if t < start || t > end {
            return Err(Error::OutsideDomain { t, start, end });
        }
        let index = self.knots.partition_point(|&k| k <= t);
        if t == start || t == end {
            return Err(Error::InvalidKnots {
                reason: "a knot at the domain boundary would exceed multiplicity degree + 1",
                index,
                value: t,
            });
        }
        if self.multiplicity(t) >= self.degree {
            return Err(Error::InvalidKnots {
                reason: "inserting this knot would make its multiplicity exceed the degree",
                index,
                value: t,
            });
        }
        Ok(index)
    }

    /// This knot vector with `t` inserted once. Errors: [`Error::OutsideDomain`] outside
    /// `[start, end]`; [`Error::InvalidKnots`] at an end knot or when the multiplicity of
    /// `t` would exceed the degree (the index is where `t` would go);
    /// [`Error::NonFinite`].
    pub fn with_knot(&self, t: f64) -> Result<Self> {
        let index = self.insertion_index(t)?;
        let mut knots = self.knots.clone();
        knots.insert(index, t);
        Ok(Self {
            degree: self.degree,
            knots,
        })
    }

    /// Every knot multiplied by `duration`: paper 01 eq. (12) maps the knots `s_i` on
    /// `[0, 1]` to `T·s_i` on `[0, T]`. A spline keeps its coefficients on the scaled
    /// knots; its value at `T·s` is its old value at `s` and its `r`-th derivative is
    /// divided by `Tʳ`. `duration` must be positive and finite, and the scaled knots
    /// must stay finite and distinct where they were.
    pub fn scaled(&self, duration: f64) -> Result<Self> {
        check_positive("duration", duration)?;
        Self::new(
            self.degree,
            self.knots.iter().map(|&k| k * duration).collect(),
        )
    }

    /// The span index `i` with `u_i ≤ t < u_{i+1}` (The NURBS Book A2.1), so that
    /// `B_{i−p} … B_i` are the basis functions that can be non-zero at `t`. At the domain
    /// end the last non-empty span. Errors: [`Error::NonFinite`], [`Error::OutsideDomain`]
    /// (no tolerance: the domain is the closed interval `[start, end]`).
    pub fn find_span(&self, t: f64) -> Result<usize> {
        if !t.is_finite() {
            return Err(Error::NonFinite {
                what: "spline parameter",
                value: t,
            });
        }
        let (start, end) = self.domain();
        if t < start || t > end {
            return Err(Error::OutsideDomain { t, start, end });
        }
        // knots[0..=p] = start ≤ t, so the partition point is at least p + 1.
        let after = self.knots.partition_point(|&k| k <= t);
        Ok((after - 1).min(self.num_basis() - 1))
    }
}

/// The `degree + 1` basis functions that can be non-zero at `t`, `B_{span−p} … B_span`,
/// and their derivatives up to order `nderiv ≤ `[`MAX_DERIV`] (The NURBS Book A2.2/A2.3,
/// derivatives with respect to `t`). Row `r` of `out` (`out[r·(p+1) .. (r+1)·(p+1)]`)
/// holds the `r`-th derivatives; `out` needs at least `(nderiv + 1)(p + 1)` entries
/// ([`BASIS_BUF_LEN`] always suffices); returns `span`. Orders above the degree are 0.
/// No allocation.
pub fn basis_funs(kv: &KnotVector, t: f64, nderiv: usize, out: &mut [f64]) -> Result<usize> {
    if nderiv > MAX_DERIV {
        return Err(Error::InvalidParameter {
            name: "nderiv",
            value: nderiv as f64,
            reason: "at most MAX_DERIV (3)",
        });
    }
    let need = (nderiv + 1) * (kv.degree + 1);
    if out.len() < need {
        return Err(Error::DimensionMismatch {
            what: "basis function output buffer ((nderiv + 1) · (degree + 1))",
            expected: need,
            got: out.len(),
        });
    }
    let span = kv.find_span(t)?;
    basis_at_span(&kv.knots, kv.degree, span, t, nderiv, out);
    Ok(span)
}

/// [`basis_funs`] on validated input: `p ≤ MAX_DEGREE`, `nderiv ≤ MAX_DERIV`, `span` a
/// non-empty span of `knots` with `p ≤ span`, `out.len() ≥ (nderiv + 1)(p + 1)`.
fn basis_at_span(knots: &[f64], p: usize, span: usize, t: f64, nderiv: usize, out: &mut [f64]) {
    let mut left = [0.0f64; MAX_ORDER];
    let mut right = [0.0f64; MAX_ORDER];
    if nderiv == 0 {
        // A2.2. The denominators right[r+1] + left[j−r] = u_{span+r+1} − u_{span+1−j+r}
        // are at least the span's width, hence positive.
        out[0] = 1.0;
        for j in 1..=p {
            left[j] = t - knots[span + 1 - j];
            right[j] = knots[span + j] - t;
            let mut saved = 0.0;
            for r in 0..j {
                let temp = out[r] / (right[r + 1] + left[j - r]);
                out[r] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            out[j] = saved;
        }
        return;
    }
    // A2.3: ndu holds the basis functions (upper triangle) and knot differences (lower).
    let mut ndu = [[0.0f64; MAX_ORDER]; MAX_ORDER];
    ndu[0][0] = 1.0;
    for j in 1..=p {
        left[j] = t - knots[span + 1 - j];
        right[j] = knots[span + j] - t;
        let mut saved = 0.0;
        for r in 0..j {
            ndu[j][r] = right[r + 1] + left[j - r];
            let temp = ndu[r][j - 1] / ndu[j][r];
            ndu[r][j] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        ndu[j][j] = saved;
    }
    let w = p + 1;
    for j in 0..=p {
        out[j] = ndu[j][p];
    }
    let n = nderiv.min(p);
    let mut a = [[0.0f64; MAX_ORDER]; 2];
    for r in 0..=p {
        let (mut s1, mut s2) = (0, 1);
        a[0][0] = 1.0;
        for k in 1..=n {
            let mut d = 0.0;
            let pk = p - k;
            if r >= k {
                let rk = r - k;
                a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
                d = a[s2][0] * ndu[rk][pk];
            }
            // j1 = 1 if r − k ≥ −1 else k − r; j2 = k − 1 if r − 1 ≤ p − k else p − r.
            let j1 = if r + 1 >= k { 1 } else { k - r };
            let j2 = if r <= pk + 1 { k - 1 } else { p - r };
            for j in j1..=j2 {
                // r − k + j ≥ 0 by the choice of j1.
                let rkj = r + j - k;
                a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][rkj];
                d += a[s2][j] * ndu[rkj][pk];
            }
            if r <= pk {
                a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
                d += a[s2][k] * ndu[r][pk];
            }
            out[k * w + r] = d;
            std::mem::swap(&mut s1, &mut s2);
        }
    }
    // Multiply by p! / (p − k)!.
    let mut fac = p as f64;
    for k in 1..=n {
        for x in &mut out[k * w..(k + 1) * w] {
            *x *= fac;
        }
        fac *= (p - k) as f64;
    }
    for x in &mut out[(n + 1) * w..(nderiv + 1) * w] {
        *x = 0.0;
    }
}

/// A vector-valued B-spline `S(t) = Σ_k b_k B_k(t)` with `b_k ∈ ℝ^dim` (paper 01 eq. 1).
///
/// Coefficients are stored row-major, `num_basis × dim`: `b_k` is
/// `coefficients[k·dim .. (k+1)·dim]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BSplineData")]
pub struct BSpline {
    /// The knot vector (degree and domain).
    knots: KnotVector,
    /// Dimension of the values.
    dim: usize,
    /// `num_basis × dim`, row-major.
    coefficients: Vec<f64>,
}

/// Unvalidated serde image of [`BSpline`].
#[derive(Deserialize)]
struct BSplineData {
    knots: KnotVector,
    dim: usize,
    coefficients: Vec<f64>,
}

impl TryFrom<BSplineData> for BSpline {
    type Error = Error;

    fn try_from(raw: BSplineData) -> Result<Self> {
        Self::new(raw.knots, raw.dim, raw.coefficients)
    }
}

/// Checks a value dimension (at least 1).
fn check_dim(dim: usize) -> Result<()> {
    if dim == 0 {
        return Err(Error::InvalidParameter {
            name: "dim",
            value: 0.0,
            reason: "the value dimension must be at least 1",
        });
    }
    Ok(())
}

/// `rows · dim`, saturating: an overflow becomes `usize::MAX`, which no slice length
/// matches, so a length check reports it as a mismatch.
fn rows_times(rows: usize, dim: usize) -> usize {
    rows.saturating_mul(dim)
}

impl BSpline {
    /// A spline from its knots and `num_basis × dim` row-major coefficients. Errors:
    /// [`Error::InvalidParameter`] for `dim = 0`, [`Error::DimensionMismatch`],
    /// [`Error::NonFinite`].
    pub fn new(knots: KnotVector, dim: usize, coefficients: Vec<f64>) -> Result<Self> {
        check_dim(dim)?;
        let expected = rows_times(knots.num_basis(), dim);
        if coefficients.len() != expected {
            return Err(Error::DimensionMismatch {
                what: "spline coefficients (num_basis · dim)",
                expected,
                got: coefficients.len(),
            });
        }
        check_finite("spline coefficients", &coefficients)?;
        Ok(Self {
            knots,
            dim,
            coefficients,
        })
    }

    /// Dimension of the values.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The knot vector.
    pub fn knots(&self) -> &KnotVector {
        &self.knots
    }

    /// Polynomial degree.
    pub fn degree(&self) -> usize {
        self.knots.degree
    }

    /// The domain `[start, end]`.
    pub fn domain(&self) -> (f64, f64) {
        self.knots.domain()
    }

    /// The coefficients, `num_basis × dim` row-major.
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }

    /// Coefficient `b_k`, or `None` for `k ≥ num_basis`.
    pub fn coefficient(&self, k: usize) -> Option<&[f64]> {
        self.coefficients.get(k * self.dim..(k + 1) * self.dim)
    }

    /// Knots and coefficients, consuming the spline.
    pub fn into_parts(self) -> (KnotVector, usize, Vec<f64>) {
        (self.knots, self.dim, self.coefficients)
    }

    /// `S(t)` into `out` (length `dim`). No allocation.
    pub fn eval_into(&self, t: f64, out: &mut [f64]) -> Result<()> {
        self.derivative_into(t, 0, out)
    }

    /// The `order`-th derivative `S^(order)(t)` (`order ≤ `[`MAX_DERIV`], `0` is the value)
    /// into `out` (length `dim`). No allocation.
    pub fn derivative_into(&self, t: f64, order: usize, out: &mut [f64]) -> Result<()> {
        if out.len() != self.dim {
            return Err(Error::DimensionMismatch {
                what: "spline evaluation output (dim)",
                expected: self.dim,
                got: out.len(),
            });
        }
        let mut buf = [0.0f64; BASIS_BUF_LEN];
        let span = basis_funs(&self.knots, t, order, &mut buf)?;
        let w = self.knots.degree + 1;
        self.combine(span, &buf[order * w..(order + 1) * w], out);
        Ok(())
    }

    /// The value and derivatives up to `nderiv ≤ `[`MAX_DERIV`] at `t`, row-major
    /// `(nderiv + 1) × dim` into `out` (row `r` is `S^(r)(t)`). No allocation.
    pub fn derivatives_into(&self, t: f64, nderiv: usize, out: &mut [f64]) -> Result<()> {
        let expected = rows_times(nderiv.saturating_add(1), self.dim);
        if out.len() != expected {
            return Err(Error::DimensionMismatch {
                what: "spline derivatives output ((nderiv + 1) · dim)",
                expected,
                got: out.len(),
            });
        }
        let mut buf = [0.0f64; BASIS_BUF_LEN];
        let span = basis_funs(&self.knots, t, nderiv, &mut buf)?;
        let w = self.knots.degree + 1;
        for (r, row) in out.chunks_exact_mut(self.dim).enumerate() {
            self.combine(span, &buf[r * w..(r + 1) * w], row);
        }
        Ok(())
    }

    /// `out = Σ_a basis[a] · b_{span−p+a}`.
    fn combine(&self, span: usize, basis: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        let first = span - self.knots.degree;
        let rows = self.coefficients[first * self.dim..].chunks_exact(self.dim);
        for (&b, c) in basis.iter().zip(rows) {
            for (o, &ci) in out.iter_mut().zip(c) {
                *o += b * ci;
            }
        }
    }

    /// `S(t)` as a new vector.
    pub fn eval(&self, t: f64) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.dim];
        self.eval_into(t, &mut out)?;
        Ok(out)
    }

    /// `S^(order)(t)` as a new vector.
    pub fn derivative(&self, t: f64, order: usize) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.dim];
        self.derivative_into(t, order, &mut out)?;
        Ok(out)
    }

    /// Values at `n ≥ 1` equally spaced parameters from start to end (both included;
    /// `n = 1` gives the start), row-major `n × dim`.
    pub fn sample(&self, n: usize) -> Result<Vec<f64>> {
        if n == 0 {
            return Err(Error::Empty {
                what: "sample count",
            });
        }
        let (start, end) = self.domain();
        let too_many = || Error::InvalidParameter {
            name: "n",
            value: n as f64,
            reason: "too many samples to allocate",
        };
        let len = n.checked_mul(self.dim).ok_or_else(too_many)?;
        let mut out = Vec::new();
        out.try_reserve_exact(len).map_err(|_| too_many())?;
        out.resize(len, 0.0);
        let step = if n > 1 {
            (end - start) / (n - 1) as f64
        } else {
            0.0
        };
        for (i, row) in out.chunks_exact_mut(self.dim).enumerate() {
            // The last sample is exactly `end` (no rounding past the domain).
            let t = if i + 1 == n && n > 1 {
                end
            } else {
                start + step * i as f64
            };
            self.eval_into(t, row)?;
        }
        Ok(out)
    }

    /// The same coefficients on knots scaled by `duration` (paper 01 eq. 12): the result
    /// at `T·s` equals this spline at `s`, its `r`-th derivative there is this one's
    /// divided by `Tʳ`.
    pub fn retimed(&self, duration: f64) -> Result<BSpline> {
        Ok(Self {
            knots: self.knots.scaled(duration)?,
            dim: self.dim,
            coefficients: self.coefficients.clone(),
        })
    }

    /// The same curve on the knot vector with `t` inserted once (Boehm's algorithm,
    /// The NURBS Book A5.1): `num_basis + 1` coefficients, identical values everywhere.
    /// Errors as [`KnotVector::with_knot`].
    pub fn with_knot(&self, t: f64) -> Result<BSpline> {
        let index = self.knots.insertion_index(t)?;
        // t lies strictly inside the domain, so its span k = index − 1 satisfies
        // u_k ≤ t < u_{k+1} with p ≤ k < num_basis.
        let k = index - 1;
        let p = self.knots.degree;
        let u = &self.knots.knots;
        let dim = self.dim;
        let nb = self.knots.num_basis();
        let mut q = Vec::with_capacity((nb + 1) * dim);
        for i in 0..=nb {
            if i + p <= k {
                q.extend_from_slice(&self.coefficients[i * dim..(i + 1) * dim]);
            } else if i <= k {
                // u_{i+p} ≥ u_{k+1} > t ≥ u_i: the denominator is positive.
                let alpha = (t - u[i]) / (u[i + p] - u[i]);
                let (prev, cur) = (
                    &self.coefficients[(i - 1) * dim..i * dim],
                    &self.coefficients[i * dim..(i + 1) * dim],
                );
                q.extend(
                    cur.iter()
                        .zip(prev)
                        .map(|(&c, &pv)| alpha * c + (1.0 - alpha) * pv),
                );
            } else {
                q.extend_from_slice(&self.coefficients[(i - 1) * dim..i * dim]);
            }
        }
        let mut knots = u.clone();
        knots.insert(index, t);
        Ok(Self {
            knots: KnotVector { degree: p, knots },
            dim,
            coefficients: q,
        })
    }
}

/// One block of least-squares rows `scale · B^(order)(s_j)ᵀ b ≈ y_j`, `j = 1 … n`:
/// positions (`order = 0`, `scale = 1`) or derivatives (paper 01 footnote 3).
///
/// For the `r`-th time derivative of a movement stored on normalised time `s = t/T`,
/// `dʳ/dtʳ = T⁻ʳ dʳ/dsʳ`, so pass `scale = T⁻ʳ` (the scale is applied as given, not
/// raised to the order).
#[derive(Debug, Clone, Copy)]
pub struct RowBlock<'a> {
    /// Parameters `s_j`, inside the knot vector's domain.
    pub params: &'a [f64],
    /// Targets `y_j`, row-major `n × dim`.
    pub targets: &'a [f64],
    /// Derivative order of the rows, `0..=`[`MAX_DERIV`].
    pub order: usize,
    /// Factor applied to the basis derivatives.
    pub scale: f64,
}

/// Adds `weight · Σ_j a_j a_jᵀ` to `ata` and `weight · Σ_j a_j y_jᵀ` to `atb` for the
/// rows `a_j = scale · B^(order)(s_j)` of `rows`: the normal equations of
/// `min Σ_j weight · ‖a_jᵀ b − y_j‖²`.
///
/// `ata` must be `num_basis × num_basis` with half bandwidth at least the degree; `atb`
/// is `num_basis × dim` row-major. Everything is validated before anything is added,
/// so on error both are unchanged. Errors: [`Error::DimensionMismatch`],
/// [`Error::InvalidParameter`] (`weight` negative or not finite, `scale` not finite,
/// `order`), [`Error::NonFinite`], [`Error::OutsideDomain`].
pub fn accumulate_rows(
    kv: &KnotVector,
    rows: RowBlock<'_>,
    dim: usize,
    weight: f64,
    ata: &mut BandedSpd,
    atb: &mut [f64],
) -> Result<()> {
    check_dim(dim)?;
    if !(weight >= 0.0) || !weight.is_finite() {
        return Err(Error::InvalidParameter {
            name: "weight",
            value: weight,
            reason: "must be non-negative and finite",
        });
    }
    if !rows.scale.is_finite() {
        return Err(Error::InvalidParameter {
            name: "scale",
            value: rows.scale,
            reason: "must be finite",
        });
    }
    if rows.order > MAX_DERIV {
        return Err(Error::InvalidParameter {
            name: "order",
            value: rows.order as f64,
            reason: "at most MAX_DERIV (3)",
        });
    }
    let nb = kv.num_basis();
    if ata.n() != nb {
        return Err(Error::DimensionMismatch {
            what: "normal matrix size (num_basis)",
            expected: nb,
            got: ata.n(),
        });
    }
    if ata.bandwidth() < kv.degree {
        return Err(Error::DimensionMismatch {
            what: "normal matrix half bandwidth (at least the degree)",
            expected: kv.degree,
            got: ata.bandwidth(),
        });
    }
    let expected = rows_times(nb, dim);
    if atb.len() != expected {
        return Err(Error::DimensionMismatch {
            what: "normal right-hand side (num_basis · dim)",
            expected,
            got: atb.len(),
        });
    }
    let expected = rows_times(rows.params.len(), dim);
    if rows.targets.len() != expected {
        return Err(Error::DimensionMismatch {
            what: "fit targets (number of parameters · dim)",
            expected,
            got: rows.targets.len(),
        });
    }
    check_finite("fit targets", rows.targets)?;
    for &s in rows.params {
        kv.find_span(s)?;
    }

    let p = kv.degree;
    let w = p + 1;
    let mut buf = [0.0f64; BASIS_BUF_LEN];
    for (&s, y) in rows.params.iter().zip(rows.targets.chunks_exact(dim)) {
        let span = kv.find_span(s)?;
        basis_at_span(&kv.knots, p, span, s, rows.order, &mut buf);
        let a = &mut buf[rows.order * w..(rows.order + 1) * w];
        for x in a.iter_mut() {
            *x *= rows.scale;
        }
        let first = span - p;
        ata.add_outer(first, a, weight)?;
        for (&ak, rhs) in a.iter().zip(atb[first * dim..].chunks_exact_mut(dim)) {
            let f = weight * ak;
            for (r, &yc) in rhs.iter_mut().zip(y) {
                *r += f * yc;
            }
        }
    }
    Ok(())
}

/// Adds the normal equations of one example to `ata` / `atb` (see [`accumulate_rows`]):
/// position rows `B(s_j)` with targets `p_j` (`points`, row-major `n × dim`) and, if
/// given, derivative rows `scale · B^(order)(s_j)` with targets `v_j`
/// (`derivative_rows = Some((v, order, scale))`, `v` row-major `n × dim` at the same
/// parameters; paper 01 footnote 3). `weight` multiplies every squared residual (the
/// kernel weight `W(d_i)` of eq. 6; precompute with weight 1 and scale the blocks).
/// On error nothing is added.
#[allow(clippy::too_many_arguments)]
pub fn accumulate_normal_equations(
    kv: &KnotVector,
    params: &[f64],
    points: &[f64],
    dim: usize,
    weight: f64,
    derivative_rows: Option<(&[f64], usize, f64)>,
    ata: &mut BandedSpd,
    atb: &mut [f64],
) -> Result<()> {
    let positions = RowBlock {
        params,
        targets: points,
        order: 0,
        scale: 1.0,
    };
    let derivatives = derivative_rows.map(|(targets, order, scale)| RowBlock {
        params,
        targets,
        order,
        scale,
    });
    // Validate the derivative block before adding the positions, so that an error
    // leaves both unchanged.
    if let Some(d) = derivatives {
        if d.order == 0 || d.order > MAX_DERIV {
            return Err(Error::InvalidParameter {
                name: "derivative order",
                value: d.order as f64,
                reason: "must lie in 1..=MAX_DERIV (3)",
            });
        }
        if !d.scale.is_finite() {
            return Err(Error::InvalidParameter {
                name: "scale",
                value: d.scale,
                reason: "must be finite",
            });
        }
        let expected = rows_times(params.len(), dim);
        if d.targets.len() != expected {
            return Err(Error::DimensionMismatch {
                what: "derivative targets (number of parameters · dim)",
                expected,
                got: d.targets.len(),
            });
        }
        check_finite("derivative targets", d.targets)?;
    }
    accumulate_rows(kv, positions, dim, weight, ata, atb)?;
    if let Some(d) = derivatives {
        accumulate_rows(kv, d, dim, weight, ata, atb)?;
    }
    Ok(())
}

/// Solves the normal equations `ata · b = atb` (`atb` row-major `n × dim`) by band
/// Cholesky, factoring `ata` in its own storage; returns `b`, row-major `n × dim`.
///
/// A matrix that is not positive definite gives [`Error::Singular`] naming the basis
/// function (the unknown) whose pivot failed: typically no data, or too little, under
/// its support (the Schoenberg–Whitney condition fails).
pub fn solve_normal_equations(ata: BandedSpd, atb: &[f64], dim: usize) -> Result<Vec<f64>> {
    check_dim(dim)?;
    let expected = rows_times(ata.n(), dim);
    if atb.len() != expected {
        return Err(Error::DimensionMismatch {
            what: "normal right-hand side (num_basis · dim)",
            expected,
            got: atb.len(),
        });
    }
    let n = ata.n();
    let chol = ata
        .into_cholesky_pivot()
        .map_err(|(i, pivot, diagonal)| Error::Singular {
            reason: format!(
                "normal equations ({n} unknowns): basis function {i} has pivot {pivot:e} \
                 (diagonal {diagonal:e}); too little data under its support"
            ),
        })?;
    let mut b = atb.to_vec();
    chol.solve_rows_in_place(&mut b, dim)?;
    Ok(b)
}

/// The least-squares spline on `kv` through `points` (row-major `n × dim`) at
/// parameters `params`: `argmin_b Σ_j ‖S(s_j) − p_j‖²`, by banded normal equations
/// (half bandwidth = degree) and band Cholesky.
///
/// Errors: [`Error::Empty`] without data; [`Error::OutsideDomain`] /
/// [`Error::NonFinite`] for a bad parameter or point; [`Error::DimensionMismatch`];
/// [`Error::Singular`] naming a basis function (and its support) with no parameter
/// where it is non-zero, or when the data cannot determine the coefficients.
pub fn fit(kv: &KnotVector, params: &[f64], points: &[f64], dim: usize) -> Result<BSpline> {
    if params.is_empty() {
        return Err(Error::Empty {
            what: "fit parameters",
        });
    }
    check_dim(dim)?;
    let expected = rows_times(params.len(), dim);
    if points.len() != expected {
        return Err(Error::DimensionMismatch {
            what: "fit points (number of parameters · dim)",
            expected,
            got: points.len(),
        });
    }
    let nb = kv.num_basis();
    let rhs_len = nb.checked_mul(dim).ok_or(Error::InvalidParameter {
        name: "dim",
        value: dim as f64,
        reason: "num_basis · dim must fit in usize",
    })?;
    let mut ata = BandedSpd::new(nb, kv.degree);
    let mut atb = vec![0.0; rhs_len];
    accumulate_normal_equations(kv, params, points, dim, 1.0, None, &mut ata, &mut atb)?;
    if let Some(k) = (0..nb).find(|&k| ata.get(k, k) == 0.0) {
        let p = kv.degree;
        return Err(Error::Singular {
            reason: format!(
                "basis function {k} (support [{}, {}]) has no parameter where it is non-zero",
                kv.knots[k],
                kv.knots[k + p + 1]
            ),
        });
    }
    let coefficients = solve_normal_equations(ata, &atb, dim)?;
    BSpline::new(kv.clone(), dim, coefficients)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Quadratic B-splines on {0,0,0,1,2,3,3,3} at t = 1.5: the span is [1, 2) (index 3)
    /// and B_1, B_2, B_3 = (2−t)²/2, 1 − B_1 − B_3, (t−1)²/2 = 1/8, 3/4, 1/8, with
    /// derivatives −(2−t), 0, (t−1) and second derivatives 1, −2, 1 (hand computation
    /// from the Cox–de Boor recursion).
    #[test]
    fn quadratic_known_values() {
        let kv = KnotVector::new(2, vec![0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 3.0]).expect("valid");
        let mut out = [0.0; BASIS_BUF_LEN];
        let span = basis_funs(&kv, 1.5, 3, &mut out).expect("inside");
        assert_eq!(span, 3);
        let expected = [
            0.125, 0.75, 0.125, // values
            -0.5, 0.0, 0.5, // first derivatives
            1.0, -2.0, 1.0, // second derivatives
            0.0, 0.0, 0.0, // third derivatives vanish for degree 2
        ];
        for (got, want) in out[..12].iter().zip(expected) {
            assert_relative_eq!(*got, want, epsilon = 1e-14);
        }
    }

    #[test]
    fn span_at_ends_and_knots() {
        let kv = KnotVector::uniform(3, 0.0, 1.0, 4).expect("valid");
        assert_eq!(kv.find_span(0.0).expect("in"), 3);
        assert_eq!(kv.find_span(0.25).expect("in"), 4);
        assert_eq!(kv.find_span(1.0).expect("in"), kv.num_basis() - 1);
        assert!(matches!(
            kv.find_span(1.0 + 1e-12),
            Err(Error::OutsideDomain { .. })
        ));
        assert!(matches!(
            kv.find_span(f64::NAN),
            Err(Error::NonFinite { .. })
        ));
    }

    #[test]
    fn validation_names_the_knot() {
        let err = KnotVector::clamped(2, 0.0, 1.0, &[0.5, 0.5, 0.5]).expect_err("mult 3 > 2");
        assert!(
            matches!(err, Error::InvalidKnots { index: 5, .. }),
            "{err:?}"
        );
        let err = KnotVector::clamped(2, 0.0, 1.0, &[0.6, 0.4]).expect_err("decreasing");
        assert!(
            matches!(err, Error::InvalidKnots { index: 4, .. }),
            "{err:?}"
        );
        let err = KnotVector::clamped(2, 0.0, 1.0, &[0.0]).expect_err("at start");
        assert!(
            matches!(err, Error::InvalidKnots { index: 3, .. }),
            "{err:?}"
        );
        let err = KnotVector::new(2, vec![0.0, 0.0, 0.1, 1.0, 1.0, 1.0]).expect_err("unclamped");
        assert!(matches!(err, Error::InvalidKnots { .. }), "{err:?}");
        assert!(KnotVector::new(0, vec![0.0, 1.0]).is_err());
        assert!(KnotVector::new(8, vec![0.0; 18]).is_err());
    }

    #[test]
    fn boehm_insertion_keeps_the_curve() {
        let kv = KnotVector::clamped(3, 0.0, 2.0, &[0.7, 1.3]).expect("valid");
        let coef: Vec<f64> = (0..kv.num_basis() * 2).map(|i| (i as f64).sin()).collect();
        let s = BSpline::new(kv, 2, coef).expect("valid");
        let r = s
            .with_knot(0.7)
            .expect("mult 2 ≤ 3")
            .with_knot(1.0)
            .expect("new");
        assert_eq!(r.knots().num_basis(), s.knots().num_basis() + 2);
        for i in 0..=40 {
            let t = 2.0 * i as f64 / 40.0;
            let (a, b) = (s.eval(t).expect("in"), r.eval(t).expect("in"));
            for (x, y) in a.iter().zip(&b) {
                assert_relative_eq!(*x, *y, epsilon = 1e-13);
            }
        }
    }
}
