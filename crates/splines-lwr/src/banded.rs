//! Symmetric positive definite banded matrices and their band Cholesky factorisation.
//!
//! The normal equations `AᵀA b = Aᵀp` of a least-squares fit in a B-spline basis of
//! degree `p` are banded with half bandwidth `p`: a row of the design matrix `A` has
//! at most `p + 1` consecutive non-zero entries (de Boor, *A Practical Guide to
//! Splines*, ch. XIV). Locally weighted regression (paper 01, eq. 6) sums such
//! matrices, `AᵀWA = Σᵢ wᵢ AᵢᵀAᵢ`, and solves one small banded system per query.
//!
//! Why our own code: nalgebra has no banded type, and faer's sparse Cholesky carries a
//! symbolic analysis and allocations that cost more than the whole solve for these
//! systems (tens of unknowns, bandwidth 5). The band Cholesky here is `O(n·bw²)`, and
//! [`BandedCholesky::factor_from`] together with the `solve_*_in_place` methods allocate
//! nothing once their buffers exist, which is what the query hot path needs.
//!
//! Storage: the lower band, row by row, `bw + 1` entries per row; entry `(i, j)` with
//! `j ≤ i ≤ j + bw` lives at `data[i·(bw+1) + (i − j)]` (the diagonal first). The
//! slots of the first rows that would lie left of column 0 exist and stay zero.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Length of the band storage of an `n × n` matrix with half bandwidth `bw`.
fn storage_len(n: usize, bw: usize) -> Result<usize> {
    bw.checked_add(1)
        .and_then(|w| n.checked_mul(w))
        .ok_or(Error::InvalidParameter {
            name: "n",
            value: n as f64,
            reason: "n · (bandwidth + 1) must fit in usize",
        })
}

/// A symmetric `n × n` matrix whose entries vanish outside the band `|i − j| ≤ bw`,
/// meant to be positive definite (normal equations); only the lower band is stored.
///
/// Every stored entry stands for both `(i, j)` and `(j, i)`: [`BandedSpd::add`]`(i, j, v)`
/// with `i ≠ j` adds `v` to both.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BandedSpdData")]
pub struct BandedSpd {
    /// Number of rows and columns.
    n: usize,
    /// Half bandwidth: entries with `|i − j| > bw` are zero.
    bw: usize,
    /// Lower band, `n · (bw + 1)` entries (see the module docs).
    data: Vec<f64>,
}

/// Unvalidated serde image of [`BandedSpd`].
#[derive(Deserialize)]
struct BandedSpdData {
    n: usize,
    bw: usize,
    data: Vec<f64>,
}

impl TryFrom<BandedSpdData> for BandedSpd {
    type Error = Error;

    fn try_from(raw: BandedSpdData) -> Result<Self> {
        let expected = storage_len(raw.n, raw.bw)?;
        if raw.data.len() != expected {
            return Err(Error::DimensionMismatch {
                what: "banded matrix storage (n · (bw + 1))",
                expected,
                got: raw.data.len(),
            });
        }
        Ok(Self {
            n: raw.n,
            bw: raw.bw,
            data: raw.data,
        })
    }
}

impl BandedSpd {
    /// The `n × n` zero matrix with half bandwidth `bw`.
    ///
    /// # Panics
    /// Like `vec![0.0; len]`, if `n · (bw + 1)` overflows `usize` or cannot be
    /// allocated; [`BandedSpd::try_new`] reports the overflow as an error instead.
    pub fn new(n: usize, bw: usize) -> Self {
        let len = n.saturating_mul(bw.saturating_add(1));
        Self {
            n,
            bw,
            data: vec![0.0; len],
        }
    }

    /// [`BandedSpd::new`] that returns [`Error::InvalidParameter`] when
    /// `n · (bw + 1)` overflows `usize`.
    pub fn try_new(n: usize, bw: usize) -> Result<Self> {
        let len = storage_len(n, bw)?;
        Ok(Self {
            n,
            bw,
            data: vec![0.0; len],
        })
    }

    /// Number of rows (and columns).
    pub fn n(&self) -> usize {
        self.n
    }

    /// Half bandwidth: `a[i][j] = 0` whenever `|i − j| > bandwidth()`.
    pub fn bandwidth(&self) -> usize {
        self.bw
    }

    /// The raw lower-band storage (layout in the module docs).
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// Storage index of `(i, j)` (either order), or `None` outside the matrix or band.
    #[inline]
    fn index(&self, i: usize, j: usize) -> Option<usize> {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        (r < self.n && r - c <= self.bw).then(|| r * (self.bw + 1) + (r - c))
    }

    /// Entry `(i, j)`; zero outside the band and outside the matrix.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.index(i, j)
            .and_then(|k| self.data.get(k))
            .copied()
            .unwrap_or(0.0)
    }

    /// Adds `v` to entry `(i, j)` and, for `i ≠ j`, to its mirror `(j, i)` (they are one
    /// stored value). To add an outer product `w·b bᵀ`, call it for `j ≤ i` only, or
    /// use [`BandedSpd::add_outer`].
    ///
    /// An `(i, j)` outside the band or the matrix cannot be represented: the call is
    /// then a no-op (and a `debug_assert!` failure, since it is a caller's bug).
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let slot = self.index(i, j).and_then(|k| self.data.get_mut(k));
        debug_assert!(
            slot.is_some(),
            "BandedSpd::add({i}, {j}) outside the {n}×{n} matrix with half bandwidth {bw}",
            n = self.n,
            bw = self.bw
        );
        if let Some(x) = slot {
            *x += v;
        }
    }

    /// Adds the rank-one matrix `w · b bᵀ` to the diagonal block that starts at row and
    /// column `first` (rows `first .. first + b.len()`). This is one design-matrix row of
    /// a B-spline fit, whose non-zeros `b` are consecutive.
    ///
    /// Errors with [`Error::DimensionMismatch`] when `b` is longer than `bandwidth() + 1`
    /// or the block does not fit in the matrix; the matrix is then unchanged.
    pub fn add_outer(&mut self, first: usize, b: &[f64], w: f64) -> Result<()> {
        if b.len() > self.bw + 1 {
            return Err(Error::DimensionMismatch {
                what: "outer-product block length (at most bandwidth + 1)",
                expected: self.bw + 1,
                got: b.len(),
            });
        }
        let end = first.saturating_add(b.len());
        if end > self.n {
            return Err(Error::DimensionMismatch {
                what: "outer-product block end row (at most n)",
                expected: self.n,
                got: end,
            });
        }
        let w1 = self.bw + 1;
        for (a, &ba) in b.iter().enumerate() {
            let row = (first + a) * w1;
            let wba = w * ba;
            // Entries (first + a, first + c) for c ≤ a live at row + (a − c).
            for (c, &bc) in b[..=a].iter().enumerate() {
                self.data[row + (a - c)] += wba * bc;
            }
        }
        Ok(())
    }

    /// `self += w · other` (locally weighted regression: `A = Σᵢ wᵢ Aᵢ`). Both must have
    /// the same size and bandwidth, else [`Error::DimensionMismatch`].
    pub fn add_scaled(&mut self, other: &BandedSpd, w: f64) -> Result<()> {
        if other.n != self.n {
            return Err(Error::DimensionMismatch {
                what: "banded matrix size",
                expected: self.n,
                got: other.n,
            });
        }
        if other.bw != self.bw {
            return Err(Error::DimensionMismatch {
                what: "banded matrix bandwidth",
                expected: self.bw,
                got: other.bw,
            });
        }
        for (x, &y) in self.data.iter_mut().zip(&other.data) {
            *x += w * y;
        }
        Ok(())
    }

    /// Sets every entry inside the band to `v` (entries outside the band stay zero).
    pub fn fill(&mut self, v: f64) {
        let w1 = self.bw + 1;
        for (k, x) in self.data.iter_mut().enumerate() {
            let (i, off) = (k / w1, k % w1);
            // Slots left of column 0 in the first rows stay zero.
            *x = if off <= i { v } else { 0.0 };
        }
    }

    /// Sets the matrix to zero, keeping its shape and storage.
    pub fn clear(&mut self) {
        self.data.fill(0.0);
    }

    /// Multiplies every entry by `w`.
    pub fn scale(&mut self, w: f64) {
        for x in &mut self.data {
            *x *= w;
        }
    }

    /// Adds `v` to every diagonal entry (ridge regularisation `A + v·I`).
    pub fn add_diagonal(&mut self, v: f64) {
        for x in self.data.iter_mut().step_by(self.bw + 1) {
            *x += v;
        }
    }

    /// `y = A x` for vectors of length `n`; [`Error::DimensionMismatch`] otherwise.
    pub fn mul_vec_into(&self, x: &[f64], y: &mut [f64]) -> Result<()> {
        for (what, len) in [
            ("banded product input", x.len()),
            ("banded product output", y.len()),
        ] {
            if len != self.n {
                return Err(Error::DimensionMismatch {
                    what,
                    expected: self.n,
                    got: len,
                });
            }
        }
        y.fill(0.0);
        let w1 = self.bw + 1;
        for i in 0..self.n {
            let row = &self.data[i * w1..(i + 1) * w1];
            let diag = row[0];
            y[i] += diag * x[i];
            for j in i.saturating_sub(self.bw)..i {
                let a = row[i - j];
                y[i] += a * x[j];
                y[j] += a * x[i];
            }
        }
        Ok(())
    }

    /// The full symmetric matrix (for tests and debugging).
    pub fn to_dense(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n, self.n, |i, j| self.get(i, j))
    }

    /// The Cholesky factorisation `A = L Lᵀ` of a copy of this matrix (one allocation;
    /// see [`BandedSpd::into_cholesky`] and [`BandedCholesky::factor_from`] for none).
    ///
    /// Errors with [`Error::Singular`] naming the pivot when the matrix is not
    /// (numerically) positive definite; see [`BandedCholesky::factor_from`].
    pub fn cholesky(&self) -> Result<BandedCholesky> {
        self.clone().into_cholesky()
    }

    /// The Cholesky factorisation, computed in this matrix's own storage.
    pub fn into_cholesky(self) -> Result<BandedCholesky> {
        let mut chol = BandedCholesky {
            n: self.n,
            bw: self.bw,
            data: self.data,
            factored: false,
        };
        chol.factor_stored()?;
        Ok(chol)
    }

    /// [`BandedSpd::into_cholesky`] that reports a failure as `(pivot index, pivot,
    /// diagonal entry)`, for callers that name the unknown behind the failure.
    pub(crate) fn into_cholesky_pivot(
        self,
    ) -> std::result::Result<BandedCholesky, (usize, f64, f64)> {
        let mut data = self.data;
        match factor_band(&mut data, self.n, self.bw) {
            Ok(()) => Ok(BandedCholesky {
                n: self.n,
                bw: self.bw,
                data,
                factored: true,
            }),
            Err(p) => Err((p.index, p.pivot, p.diagonal)),
        }
    }
}

/// The band Cholesky factor `L` (lower triangular, same band) of a [`BandedSpd`]
/// matrix `A = L Lᵀ`, with solves for several right-hand sides.
///
/// Reuse one value across queries with [`BandedCholesky::factor_from`]: it refactors a
/// new matrix of the same shape without allocating.
#[derive(Debug, Clone, PartialEq)]
pub struct BandedCholesky {
    n: usize,
    bw: usize,
    /// `L` in the band layout of [`BandedSpd`].
    data: Vec<f64>,
    /// Whether `data` holds a complete factorisation.
    factored: bool,
}

impl BandedCholesky {
    /// An empty workspace for `n × n` matrices with half bandwidth `bw`, to be filled
    /// by [`BandedCholesky::factor_from`]; it cannot solve before that succeeds.
    ///
    /// # Panics
    /// As [`BandedSpd::new`].
    pub fn workspace(n: usize, bw: usize) -> Self {
        let a = BandedSpd::new(n, bw);
        Self {
            n,
            bw,
            data: a.data,
            factored: false,
        }
    }

    /// Factors `a` into this value's storage: no allocation when the shape matches the
    /// previous one.
    ///
    /// A pivot `d_i = a_ii − Σ_k L_ik²` that is not above `16·(bw+1)·ε·a_ii` (all
    /// precision lost to cancellation), or not finite, makes the matrix singular for
    /// our purposes: [`Error::Singular`] names the pivot index and value. After an
    /// error the factor is unusable (solves fail) until the next success.
    pub fn factor_from(&mut self, a: &BandedSpd) -> Result<()> {
        if self.n != a.n || self.bw != a.bw || self.data.len() != a.data.len() {
            self.n = a.n;
            self.bw = a.bw;
            self.data.clear();
            self.data.extend_from_slice(&a.data);
        } else {
            self.data.copy_from_slice(&a.data);
        }
        self.factor_stored()
    }

    /// Factors `self.data` (holding `A`) in place.
    fn factor_stored(&mut self) -> Result<()> {
        self.factored = false;
        match factor_band(&mut self.data, self.n, self.bw) {
            Ok(()) => {
                self.factored = true;
                Ok(())
            }
            Err(p) => Err(Error::Singular {
                reason: format!(
                    "banded Cholesky of a {n}×{n} matrix (half bandwidth {bw}): pivot {i} is \
                     {pivot:e} for diagonal entry {diag:e}, the matrix is not positive definite",
                    n = self.n,
                    bw = self.bw,
                    i = p.index,
                    pivot = p.pivot,
                    diag = p.diagonal
                ),
            }),
        }
    }

    /// Number of rows (and columns).
    pub fn n(&self) -> usize {
        self.n
    }

    /// Half bandwidth.
    pub fn bandwidth(&self) -> usize {
        self.bw
    }

    /// Whether the last factorisation succeeded (solves are possible).
    pub fn is_factored(&self) -> bool {
        self.factored
    }

    /// Entry `(i, j)` of `L`; zero above the diagonal and outside the band.
    pub fn l(&self, i: usize, j: usize) -> f64 {
        if j > i || i >= self.n || i - j > self.bw {
            return 0.0;
        }
        self.data
            .get(i * (self.bw + 1) + (i - j))
            .copied()
            .unwrap_or(0.0)
    }

    /// `L` as a dense lower-triangular matrix (for tests and debugging).
    pub fn l_dense(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n, self.n, |i, j| self.l(i, j))
    }

    /// `ln det A = 2 Σ ln L_ii`; `NaN` when not factored.
    pub fn ln_det(&self) -> f64 {
        if !self.factored {
            return f64::NAN;
        }
        2.0 * self
            .data
            .iter()
            .step_by(self.bw + 1)
            .map(|d| d.ln())
            .sum::<f64>()
    }

    /// Checks that a solve can run on a right-hand side of `len` values in `ncols`
    /// columns.
    fn check_rhs(&self, len: usize, ncols: usize) -> Result<()> {
        if !self.factored {
            return Err(Error::Singular {
                reason: "banded Cholesky: the factorisation failed or was never computed"
                    .to_string(),
            });
        }
        let expected = self.n.saturating_mul(ncols);
        if len != expected {
            return Err(Error::DimensionMismatch {
                what: "right-hand side length (n · ncols)",
                expected,
                got: len,
            });
        }
        Ok(())
    }

    /// Solves `A X = R` in place for a **column-major** `n × ncols` right-hand side
    /// (column `c` is `rhs[c·n .. (c+1)·n]`). No allocation.
    pub fn solve_in_place(&self, rhs: &mut [f64], ncols: usize) -> Result<()> {
        self.check_rhs(rhs.len(), ncols)?;
        if self.n == 0 {
            return Ok(());
        }
        for col in rhs.chunks_exact_mut(self.n) {
            self.solve_rows_unchecked(col, 1);
        }
        Ok(())
    }

    /// Solves `A X = R` in place for a **row-major** `n × ncols` right-hand side (row
    /// `i` is `rhs[i·ncols .. (i+1)·ncols]`; e.g. B-spline coefficients `num_basis × dim`).
    /// No allocation.
    pub fn solve_rows_in_place(&self, rhs: &mut [f64], ncols: usize) -> Result<()> {
        self.check_rhs(rhs.len(), ncols)?;
        if ncols > 0 {
            self.solve_rows_unchecked(rhs, ncols);
        }
        Ok(())
    }

    /// Forward and back substitution on a row-major `n × m` block, `m ≥ 1`,
    /// `rhs.len() == n·m`, `self` factored.
    fn solve_rows_unchecked(&self, rhs: &mut [f64], m: usize) {
        let (n, bw, w1) = (self.n, self.bw, self.bw + 1);
        let l = &self.data;
        // L y = r.
        for i in 0..n {
            let (done, rest) = rhs.split_at_mut(i * m);
            let yi = &mut rest[..m];
            for k in i.saturating_sub(bw)..i {
                let lik = l[i * w1 + (i - k)];
                for (y, &yk) in yi.iter_mut().zip(&done[k * m..(k + 1) * m]) {
                    *y -= lik * yk;
                }
            }
            let inv = 1.0 / l[i * w1];
            for y in yi.iter_mut() {
                *y *= inv;
            }
        }
        // Lᵀ x = y.
        for i in (0..n).rev() {
            let (head, later) = rhs.split_at_mut((i + 1) * m);
            let xi = &mut head[i * m..];
            for k in i + 1..n.min(i + bw + 1) {
                let lki = l[k * w1 + (k - i)];
                let off = (k - i - 1) * m;
                for (x, &xk) in xi.iter_mut().zip(&later[off..off + m]) {
                    *x -= lki * xk;
                }
            }
            let inv = 1.0 / l[i * w1];
            for x in xi.iter_mut() {
                *x *= inv;
            }
        }
    }
}

/// A failed pivot of the band Cholesky factorisation.
struct BadPivot {
    index: usize,
    pivot: f64,
    diagonal: f64,
}

/// Band Cholesky in place (`O(n·bw²)`, row-oriented): on success `data` holds `L`.
fn factor_band(data: &mut [f64], n: usize, bw: usize) -> std::result::Result<(), BadPivot> {
    let w1 = bw + 1;
    // Cancellation in a pivot costs about ε·Σ_k L_ik² ≤ ε·a_ii per term.
    let rel_tol = 16.0 * w1 as f64 * f64::EPSILON;
    for i in 0..n {
        let k0 = i.saturating_sub(bw);
        for j in k0..=i {
            let mut s = data[i * w1 + (i - j)];
            for k in k0..j {
                s -= data[i * w1 + (i - k)] * data[j * w1 + (j - k)];
            }
            if j < i {
                data[i * w1 + (i - j)] = s / data[j * w1];
            } else {
                let diagonal = data[i * w1];
                if !(s > rel_tol * diagonal) || !s.is_finite() {
                    return Err(BadPivot {
                        index: i,
                        pivot: s,
                        diagonal,
                    });
                }
                data[i * w1] = s.sqrt();
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The tridiagonal matrix tridiag(−1, 2, −1) of size 4.
    fn laplacian(n: usize) -> BandedSpd {
        let mut a = BandedSpd::new(n, 1);
        for i in 0..n {
            a.add(i, i, 2.0);
            if i > 0 {
                a.add(i, i - 1, -1.0);
            }
        }
        a
    }

    #[test]
    fn add_is_symmetric_and_ignores_nothing_inside_the_band() {
        let a = laplacian(4);
        assert_eq!(a.get(1, 0), -1.0);
        assert_eq!(a.get(0, 1), -1.0);
        assert_eq!(a.get(0, 2), 0.0);
        assert_eq!(a.get(7, 7), 0.0);
        let d = a.to_dense();
        assert_eq!(d, d.transpose());
    }

    #[test]
    fn laplacian_solve_known_answer() {
        // tridiag(−1, 2, −1) x = (1, 0, 0, 1) has x = (1, 1, 1, 1) (hand computation).
        let chol = laplacian(4).cholesky().expect("SPD");
        let mut rhs = [1.0, 0.0, 0.0, 1.0];
        chol.solve_in_place(&mut rhs, 1).expect("sizes agree");
        for x in rhs {
            assert_relative_eq!(x, 1.0, epsilon = 1e-14);
        }
        // det tridiag(−1, 2, −1)_n = n + 1.
        assert_relative_eq!(chol.ln_det(), 5f64.ln(), epsilon = 1e-14);
    }

    #[test]
    fn zero_pivot_is_singular_with_index() {
        let mut a = laplacian(3);
        a.add(2, 2, -2.0); // row 2 becomes (0, −1, 0): not PD
        let err = a.cholesky().expect_err("not PD");
        match err {
            Error::Singular { reason } => assert!(reason.contains("pivot 2"), "{reason}"),
            other => panic!("unexpected {other:?}"),
        }
        assert_eq!(a.into_cholesky_pivot().err().map(|p| p.0), Some(2));
    }

    #[test]
    fn fill_keeps_slots_left_of_column_zero() {
        let mut a = BandedSpd::new(3, 2);
        a.fill(1.0);
        assert_eq!(a.to_dense(), DMatrix::from_element(3, 3, 1.0));
        assert_eq!(a.as_slice()[1], 0.0);
        assert_eq!(a.as_slice()[2], 0.0);
    }
}
