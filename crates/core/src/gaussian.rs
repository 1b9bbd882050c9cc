//! Multivariate normal distributions and numerically safe log-space sums.
//!
//! [`Gaussian`] stores the mean, the covariance Σ and its lower Cholesky factor
//! `L` (`Σ = L Lᵀ`), so that
//!
//! ```text
//! log N(x; μ, Σ) = -½ (d ln 2π + ln det Σ + ‖L⁻¹ (x - μ)‖²),   ln det Σ = 2 Σᵢ ln Lᵢᵢ
//! ```
//!
//! costs one triangular solve and no allocation when a scratch buffer is passed
//! ([`Gaussian::log_pdf_with`]). The diagonal variant skips the solve entirely.
//!
//! A covariance must be symmetric to a relative tolerance of 1e-9 *per entry*:
//! `|Σᵢⱼ - Σⱼᵢ| ≤ 1e-9 · max(√|Σᵢᵢ| √|Σⱼⱼ|, |Σᵢⱼ|, |Σⱼᵢ|)`, so the test does not depend
//! on the units of the matrix, nor on the scale of other entries; what passes is
//! replaced by its exactly symmetric part `(Σ + Σᵀ)/2`.
//!
//! Inputs are checked to be finite, and so are results: a Mahalanobis distance,
//! log density or sample that overflows for finite but extreme input (say
//! `x - μ ≈ 2·10³⁰⁸`) is an [`Error::NonFinite`], never an `Ok(NaN)` or `Ok(inf)`.

use crate::error::{check_finite, Error, Result};
use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// `ln(2π)`.
const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Relative tolerance on `|Σᵢⱼ - Σⱼᵢ|`, per entry, before a covariance is rejected
/// as asymmetric (see the module docs for the scale it is relative to).
const SYMMETRY_TOLERANCE: f64 = 1e-9;

/// How to make a sample covariance safely positive definite.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Regularization {
    /// Use the matrix as given (it must already be positive definite).
    None,
    /// Add `λ I` (ridge / Tikhonov), λ > 0.
    Ridge(f64),
    /// Raise every eigenvalue below the floor to the floor (> 0), keeping the
    /// eigenvectors: the nearest matrix in the spectral sense with that floor.
    EigenFloor(f64),
}

/// Checks that `cov` is square `d × d`, finite and symmetric, and returns its exactly
/// symmetric part `(Σ + Σᵀ)/2`.
///
/// Symmetry is relative per entry pair: `|aᵢⱼ - aⱼᵢ| ≤ 1e-9 · sᵢⱼ` with
/// `sᵢⱼ = max(√|aᵢᵢ| √|aⱼⱼ|, |aᵢⱼ|, |aⱼᵢ|)`. The geometric mean of the diagonal is the
/// natural scale of a covariance entry (`|σᵢⱼ| ≤ σᵢ σⱼ` for a PSD matrix); the
/// entries themselves take over where the diagonal is zero or tiny, so a zero
/// diagonal neither rejects a symmetric pair nor accepts an asymmetric one. The
/// square roots are taken separately so the product cannot overflow or underflow.
/// The error reports the largest `|aᵢⱼ - aⱼᵢ|` among the pairs that fail.
fn symmetric_part(cov: &DMatrix<f64>, d: usize) -> Result<DMatrix<f64>> {
    if cov.nrows() != d || cov.ncols() != d {
        return Err(Error::DimensionMismatch {
            what: "covariance rows and columns vs. mean dimension",
            expected: d,
            got: if cov.nrows() != d {
                cov.nrows()
            } else {
                cov.ncols()
            },
        });
    }
    check_finite("covariance", cov.as_slice())?;
    let mut asymmetry: Option<f64> = None;
    for j in 0..d {
        let sj = cov[(j, j)].abs().sqrt();
        for i in (j + 1)..d {
            let (a, b) = (cov[(i, j)], cov[(j, i)]);
            let diff = (a - b).abs(); // may be ∞ for huge opposite entries: rejected
            let scale = (cov[(i, i)].abs().sqrt() * sj).max(a.abs()).max(b.abs());
            if diff > SYMMETRY_TOLERANCE * scale {
                asymmetry = Some(asymmetry.map_or(diff, |w| w.max(diff)));
            }
        }
    }
    if let Some(asymmetry) = asymmetry {
        return Err(Error::NotSymmetric {
            what: "covariance",
            asymmetry,
        });
    }
    // Halve before adding, so that two entries near f64::MAX do not overflow.
    Ok(DMatrix::from_fn(d, d, |i, j| {
        0.5 * cov[(i, j)] + 0.5 * cov[(j, i)]
    }))
}

/// Applies a [`Regularization`] to a symmetric covariance matrix.
///
/// Errors: non-square, non-finite or asymmetric input; a non-positive or
/// non-finite regularisation parameter; and, for [`Regularization::None`] and
/// [`Regularization::Ridge`], a result that is still not positive definite
/// ([`Error::NotPositiveDefinite`] with its smallest eigenvalue).
pub fn regularize_covariance(cov: &DMatrix<f64>, reg: Regularization) -> Result<DMatrix<f64>> {
    let d = cov.nrows();
    if d == 0 {
        return Err(Error::Empty { what: "covariance" });
    }
    let mut s = symmetric_part(cov, d)?;
    match reg {
        Regularization::None => {}
        Regularization::Ridge(lambda) => {
            check_positive("ridge lambda", lambda)?;
            for i in 0..d {
                s[(i, i)] += lambda;
            }
        }
        Regularization::EigenFloor(floor) => {
            check_positive("eigenvalue floor", floor)?;
            let eig = s.clone().symmetric_eigen();
            let vals = eig.eigenvalues.map(|l| l.max(floor));
            let v = &eig.eigenvectors;
            s = v * DMatrix::from_diagonal(&vals) * v.transpose();
            s = (&s + s.transpose()) * 0.5;
        }
    }
    Ok(s)
}

fn check_positive(name: &'static str, value: f64) -> Result<()> {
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

/// The Cholesky factor of a symmetric matrix, or the reason it has none.
fn cholesky_lower(s: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    match s.clone().cholesky() {
        Some(c) => {
            let l = c.l();
            // nalgebra accepts tiny positive pivots; insist on a usable factor.
            if l.diagonal().iter().all(|&x| x.is_finite() && x > 0.0) {
                return Ok(l);
            }
            Err(not_pd(s))
        }
        None => Err(not_pd(s)),
    }
}

fn not_pd(s: &DMatrix<f64>) -> Error {
    let min_eigenvalue = s.symmetric_eigenvalues().min();
    Error::NotPositiveDefinite {
        what: "covariance",
        min_eigenvalue,
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum Factor {
    /// Lower Cholesky factor `L`, `Σ = L Lᵀ`.
    Full(DMatrix<f64>),
    /// Standard deviations (square roots of the diagonal).
    Diagonal(DVector<f64>),
}

/// A multivariate normal distribution `N(μ, Σ)` with a full or diagonal covariance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "GaussianData", into = "GaussianData")]
pub struct Gaussian {
    mean: DVector<f64>,
    cov: DMatrix<f64>,
    factor: Factor,
    /// `-½ (d ln 2π + ln det Σ)`.
    log_norm: f64,
}

/// Serialised form: mean, covariance and whether it is diagonal; the factor is
/// recomputed (and the input re-validated) on load.
#[derive(Serialize, Deserialize)]
struct GaussianData {
    mean: Vec<f64>,
    covariance: DMatrix<f64>,
    diagonal: bool,
}

impl TryFrom<GaussianData> for Gaussian {
    type Error = Error;
    fn try_from(d: GaussianData) -> Result<Self> {
        let mean = DVector::from_vec(d.mean);
        if d.diagonal {
            let var = d.covariance.diagonal();
            Gaussian::diagonal(mean, var)
        } else {
            Gaussian::new(mean, d.covariance)
        }
    }
}

impl From<Gaussian> for GaussianData {
    fn from(g: Gaussian) -> Self {
        GaussianData {
            diagonal: g.is_diagonal(),
            mean: g.mean.as_slice().to_vec(),
            covariance: g.cov,
        }
    }
}

impl Gaussian {
    /// A Gaussian with a full covariance, which must be symmetric positive definite.
    pub fn new(mean: DVector<f64>, cov: DMatrix<f64>) -> Result<Self> {
        Self::with_regularization(mean, cov, Regularization::None)
    }

    /// A Gaussian whose covariance is first regularised (see [`regularize_covariance`]).
    pub fn with_regularization(
        mean: DVector<f64>,
        cov: DMatrix<f64>,
        reg: Regularization,
    ) -> Result<Self> {
        let d = mean.len();
        if d == 0 {
            return Err(Error::Empty { what: "mean" });
        }
        check_finite("mean", mean.as_slice())?;
        let _ = symmetric_part(&cov, d)?;
        let cov = regularize_covariance(&cov, reg)?;
        let l = cholesky_lower(&cov)?;
        let log_det = 2.0 * l.diagonal().iter().map(|x| x.ln()).sum::<f64>();
        Ok(Gaussian {
            log_norm: -0.5 * (d as f64 * LN_2PI + log_det),
            mean,
            cov,
            factor: Factor::Full(l),
        })
    }

    /// A Gaussian with diagonal covariance `diag(variances)`; variances finite and > 0.
    pub fn diagonal(mean: DVector<f64>, variances: DVector<f64>) -> Result<Self> {
        let d = mean.len();
        if d == 0 {
            return Err(Error::Empty { what: "mean" });
        }
        if variances.len() != d {
            return Err(Error::DimensionMismatch {
                what: "variances vs. mean dimension",
                expected: d,
                got: variances.len(),
            });
        }
        check_finite("mean", mean.as_slice())?;
        check_finite("variances", variances.as_slice())?;
        if let Some(&v) = variances.iter().find(|&&v| v <= 0.0) {
            return Err(Error::NotPositiveDefinite {
                what: "diagonal covariance",
                min_eigenvalue: v,
            });
        }
        let sd = variances.map(f64::sqrt);
        let log_det = variances.iter().map(|v| v.ln()).sum::<f64>();
        Ok(Gaussian {
            log_norm: -0.5 * (d as f64 * LN_2PI + log_det),
            cov: DMatrix::from_diagonal(&variances),
            mean,
            factor: Factor::Diagonal(sd),
        })
    }

    /// The maximum-likelihood Gaussian of samples (covariance divided by `n`), with
    /// a regularisation (needed when there are fewer samples than dimensions).
    pub fn from_samples<S: AsRef<[f64]>>(samples: &[S], reg: Regularization) -> Result<Self> {
        let first = samples.first().ok_or(Error::Empty { what: "samples" })?;
        let d = first.as_ref().len();
        if d == 0 {
            return Err(Error::Empty {
                what: "sample dimension",
            });
        }
        let mut mean = DVector::zeros(d);
        for s in samples {
            let s = s.as_ref();
            if s.len() != d {
                return Err(Error::DimensionMismatch {
                    what: "sample length",
                    expected: d,
                    got: s.len(),
                });
            }
            check_finite("samples", s)?;
            mean += DVector::from_column_slice(s);
        }
        let n = samples.len() as f64;
        mean /= n;
        let mut cov = DMatrix::zeros(d, d);
        for s in samples {
            let r = DVector::from_column_slice(s.as_ref()) - &mean;
            cov.ger(1.0 / n, &r, &r, 1.0);
        }
        Self::with_regularization(mean, cov, reg)
    }

    /// Dimension `d`.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Mean μ.
    pub fn mean(&self) -> &DVector<f64> {
        &self.mean
    }

    /// Covariance Σ (after any regularisation).
    pub fn covariance(&self) -> &DMatrix<f64> {
        &self.cov
    }

    /// `true` for the diagonal variant.
    pub fn is_diagonal(&self) -> bool {
        matches!(self.factor, Factor::Diagonal(_))
    }

    /// `ln det Σ`.
    pub fn log_det_covariance(&self) -> f64 {
        -2.0 * self.log_norm - self.dim() as f64 * LN_2PI
    }

    /// Squared Mahalanobis distance `(x-μ)ᵀ Σ⁻¹ (x-μ)`, using `scratch` (length `d`)
    /// for the triangular solve, so nothing is allocated. On return `scratch` holds
    /// the whitened residual `L⁻¹ (x - μ)`.
    ///
    /// Errors: wrong lengths ([`Error::DimensionMismatch`]); a non-finite point
    /// ([`Error::NonFinite`] naming it); a distance that overflows for finite input
    /// ([`Error::NonFinite`] naming the first non-finite entry of the whitened
    /// residual, or the distance itself).
    pub fn mahalanobis_sq_with(&self, x: &[f64], scratch: &mut [f64]) -> Result<f64> {
        let d = self.dim();
        if x.len() != d {
            return Err(Error::DimensionMismatch {
                what: "point vs. Gaussian dimension",
                expected: d,
                got: x.len(),
            });
        }
        if scratch.len() != d {
            return Err(Error::DimensionMismatch {
                what: "scratch buffer vs. Gaussian dimension",
                expected: d,
                got: scratch.len(),
            });
        }
        check_finite("point", x)?;
        let mut q = 0.0;
        match &self.factor {
            Factor::Diagonal(sd) => {
                for i in 0..d {
                    let z = (x[i] - self.mean[i]) / sd[i];
                    scratch[i] = z;
                    q += z * z;
                }
            }
            Factor::Full(l) => {
                // Forward substitution L y = x - μ; q = ‖y‖².
                for i in 0..d {
                    let mut r = x[i] - self.mean[i];
                    for k in 0..i {
                        r -= l[(i, k)] * scratch[k];
                    }
                    let y = r / l[(i, i)];
                    scratch[i] = y;
                    q += y * y;
                }
            }
        }
        if !q.is_finite() {
            return Err(
                match scratch
                    .iter()
                    .copied()
                    .enumerate()
                    .find(|(_, v)| !v.is_finite())
                {
                    Some((index, value)) => Error::NonFinite {
                        what: "whitened residual L⁻¹ (x - μ) (overflow)",
                        index,
                        value,
                    },
                    None => Error::NonFinite {
                        what: "squared Mahalanobis distance (overflow)",
                        index: 0,
                        value: q,
                    },
                },
            );
        }
        Ok(q)
    }

    /// `log N(x; μ, Σ)` without allocating (`scratch` has length `d`); fails as
    /// [`Gaussian::mahalanobis_sq_with`] does.
    pub fn log_pdf_with(&self, x: &[f64], scratch: &mut [f64]) -> Result<f64> {
        let l = self.log_norm - 0.5 * self.mahalanobis_sq_with(x, scratch)?;
        // Finite by construction (finite log_norm, finite q ≥ 0); checked all the same.
        if !l.is_finite() {
            return Err(Error::NonFinite {
                what: "log density",
                index: 0,
                value: l,
            });
        }
        Ok(l)
    }

    /// `log N(x; μ, Σ)`. Allocates a scratch vector; use [`Gaussian::log_pdf_with`]
    /// in hot loops. Fails as [`Gaussian::mahalanobis_sq_with`] does.
    pub fn log_pdf(&self, x: &[f64]) -> Result<f64> {
        let mut scratch = vec![0.0; self.dim()];
        self.log_pdf_with(x, &mut scratch)
    }

    /// One draw `μ + L z`, `z ~ N(0, I)`, written into `out` (length `d`).
    ///
    /// Errors: a wrong output length ([`Error::DimensionMismatch`]), or a draw that
    /// is not finite ([`Error::NonFinite`] with its first such entry; `out` then
    /// holds the partial result). For a validated Gaussian this needs `|μᵢ|` within
    /// a rounding step of `f64::MAX`, but it is checked rather than assumed.
    pub fn sample_into<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) -> Result<()> {
        let d = self.dim();
        if out.len() != d {
            return Err(Error::DimensionMismatch {
                what: "sample output vs. Gaussian dimension",
                expected: d,
                got: out.len(),
            });
        }
        match &self.factor {
            Factor::Diagonal(sd) => {
                for i in 0..d {
                    let z: f64 = StandardNormal.sample(rng);
                    out[i] = self.mean[i] + sd[i] * z;
                }
            }
            Factor::Full(l) => {
                out.copy_from_slice(self.mean.as_slice());
                for k in 0..d {
                    let z: f64 = StandardNormal.sample(rng);
                    for i in k..d {
                        out[i] += l[(i, k)] * z;
                    }
                }
            }
        }
        check_finite("sample (overflow)", out)
    }

    /// One draw from the distribution; fails as [`Gaussian::sample_into`] does.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Result<DVector<f64>> {
        let mut out = DVector::zeros(self.dim());
        self.sample_into(rng, out.as_mut_slice())?;
        Ok(out)
    }
}

/// `ln Σ exp(vᵢ)` computed stably by factoring out the maximum.
///
/// The empty sum gives `-∞` (ln 0), as do all-`-∞` inputs; any `+∞` gives `+∞`.
/// NaN inputs give NaN (callers validate their inputs; this is an inner-loop helper).
pub fn log_sum_exp(values: &[f64]) -> f64 {
    let m = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if m.is_infinite() {
        return if values.iter().any(|v| v.is_nan()) {
            f64::NAN
        } else {
            m
        };
    }
    m + values.iter().map(|v| (v - m).exp()).sum::<f64>().ln()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::rng_from_seed;
    use approx::assert_relative_eq;
    use nalgebra::{dmatrix, dvector};

    #[test]
    fn log_pdf_matches_closed_form_2d() {
        // Σ = [[4, 2], [2, 3]], det = 8, Σ⁻¹ = [[3, -2], [-2, 4]] / 8.
        let g = Gaussian::new(dvector![1.0, -1.0], dmatrix![4.0, 2.0; 2.0, 3.0]).unwrap();
        let x = [2.0, 1.0]; // r = (1, 2): rᵀ Σ⁻¹ r = (3 - 8 + 16) / 8 = 11/8
        let expected = -0.5 * (2.0 * LN_2PI + 8f64.ln() + 11.0 / 8.0);
        assert_relative_eq!(g.log_pdf(&x).unwrap(), expected, epsilon = 1e-12);
        assert_relative_eq!(g.log_det_covariance(), 8f64.ln(), epsilon = 1e-12);
    }

    #[test]
    fn diagonal_equals_full_with_diagonal_matrix() {
        let mean = dvector![0.5, 1.0, -2.0];
        let var = dvector![0.1, 2.0, 0.7];
        let d = Gaussian::diagonal(mean.clone(), var.clone()).unwrap();
        let f = Gaussian::new(mean, DMatrix::from_diagonal(&var)).unwrap();
        let x = [0.0, 0.0, 0.0];
        assert_relative_eq!(
            d.log_pdf(&x).unwrap(),
            f.log_pdf(&x).unwrap(),
            epsilon = 1e-12
        );
        assert!(d.is_diagonal() && !f.is_diagonal());
    }

    #[test]
    fn rejects_bad_input_with_the_value() {
        let m = dvector![0.0, 0.0];
        match Gaussian::new(m.clone(), dmatrix![1.0, 2.0; 2.0, 1.0]) {
            Err(Error::NotPositiveDefinite { min_eigenvalue, .. }) => {
                assert_relative_eq!(min_eigenvalue, -1.0, epsilon = 1e-12)
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(matches!(
            Gaussian::new(m.clone(), dmatrix![1.0, 0.5; 0.0, 1.0]),
            Err(Error::NotSymmetric { .. })
        ));
        assert!(matches!(
            Gaussian::new(m.clone(), DMatrix::identity(3, 3)),
            Err(Error::DimensionMismatch { .. })
        ));
        assert!(matches!(
            Gaussian::new(dvector![f64::NAN, 0.0], DMatrix::identity(2, 2)),
            Err(Error::NonFinite { .. })
        ));
        assert!(matches!(
            Gaussian::diagonal(m.clone(), dvector![1.0, 0.0]),
            Err(Error::NotPositiveDefinite { .. })
        ));
        let g = Gaussian::new(m, DMatrix::identity(2, 2)).unwrap();
        assert!(g.log_pdf(&[0.0]).is_err());
        assert!(g.log_pdf(&[0.0, f64::INFINITY]).is_err());
        assert!(
            regularize_covariance(&DMatrix::identity(2, 2), Regularization::Ridge(-1.0)).is_err()
        );
    }

    #[test]
    fn symmetry_is_relative_per_entry() {
        let m = dvector![0.0, 0.0];
        // Tiny scale, 90 % asymmetric: |5e-10 - (-4e-10)| = 9e-10 against a pair scale
        // max(√(1e-10 · 1e-10), 5e-10, 4e-10) = 5e-10. (An absolute 1e-9 let it pass.)
        let tiny = dmatrix![1e-10, 5e-10; -4e-10, 1e-10];
        match Gaussian::new(m.clone(), tiny.clone()) {
            Err(Error::NotSymmetric { asymmetry, .. }) => {
                assert_relative_eq!(asymmetry, 9e-10, max_relative = 1e-12)
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(matches!(
            regularize_covariance(&tiny, Regularization::EigenFloor(1e-12)),
            Err(Error::NotSymmetric { .. })
        ));
        // The same matrix in other units is treated the same.
        assert!(Gaussian::new(m.clone(), tiny * 1e20).is_err());
        // Large scale, rounding-level asymmetry (relative 1e-12): accepted and symmetrised.
        let big = dmatrix![4e6, 2e6 * (1.0 + 1e-12); 2e6, 3e6];
        let g = Gaussian::new(m.clone(), big).unwrap();
        let c = g.covariance();
        assert_eq!(c[(0, 1)], c[(1, 0)]);
        assert_relative_eq!(c[(0, 1)], 2e6, max_relative = 1e-12);
        // Mixed scales: the pair is judged by √(Σ₀₀ Σ₁₁) = 1, not by max |Σ| = 1e6 —
        // a 1e-3 asymmetry in a 1e-3 covariance is 100 %, and is rejected ...
        assert!(matches!(
            Gaussian::new(m.clone(), dmatrix![1e6, 1e-3; 2e-3, 1e-6]),
            Err(Error::NotSymmetric { .. })
        ));
        // ... while rounding-level asymmetry there passes.
        assert!(Gaussian::new(m.clone(), dmatrix![1e6, 1e-3; 1e-3 * (1.0 + 1e-12), 1e-6]).is_ok());
        // Zero diagonals: a symmetric pair is accepted, an asymmetric one is not, however
        // small; and all zeros are symmetric.
        let floor = Regularization::EigenFloor(0.1);
        assert!(regularize_covariance(&dmatrix![0.0, 1.0; 1.0, 0.0], floor).is_ok());
        assert!(matches!(
            regularize_covariance(&dmatrix![0.0, 1e-300; 0.0, 0.0], floor),
            Err(Error::NotSymmetric { .. })
        ));
        assert!(regularize_covariance(&DMatrix::zeros(2, 2), floor).is_ok());
        // Entries near f64::MAX: symmetric accepted without overflow, opposite rejected.
        let huge = f64::MAX / 2.0;
        let s = regularize_covariance(
            &dmatrix![f64::MAX, huge; huge, f64::MAX],
            Regularization::None,
        )
        .unwrap();
        assert_eq!(s[(0, 1)], huge);
        assert!(matches!(
            regularize_covariance(
                &dmatrix![f64::MAX, huge; -huge, f64::MAX],
                Regularization::None
            ),
            Err(Error::NotSymmetric { .. })
        ));
    }

    #[test]
    fn overflowing_densities_are_errors() {
        // Finite input, x - μ = 2e308 overflows: no Ok(NaN) from the triangular solve.
        let g = Gaussian::new(dvector![-1e308, -1e308], dmatrix![1.0, 0.5; 0.5, 1.0]).unwrap();
        let x = [1e308, 1e308];
        let mut scratch = [0.0; 2];
        assert!(matches!(
            g.log_pdf(&x),
            Err(Error::NonFinite { index: 0, .. })
        ));
        assert!(matches!(
            g.mahalanobis_sq_with(&x, &mut scratch),
            Err(Error::NonFinite { .. })
        ));
        let d = Gaussian::diagonal(dvector![-1e308, 0.0], dvector![1.0, 1.0]).unwrap();
        assert!(matches!(
            d.log_pdf(&[1e308, 0.0]),
            Err(Error::NonFinite { index: 0, .. })
        ));
        // A finite whitened residual whose square overflows: z = 1e160 for a subnormal
        // variance (sd = 1e-160).
        let narrow = Gaussian::diagonal(dvector![0.0], dvector![1e-320]).unwrap();
        assert!(matches!(
            narrow.log_pdf(&[1.0]),
            Err(Error::NonFinite { .. })
        ));
        // Within range the answers stay finite: q = 1e300 / 1 at x - μ = 1e150.
        let unit = Gaussian::new(dvector![0.0], DMatrix::identity(1, 1)).unwrap();
        assert_relative_eq!(
            unit.log_pdf(&[1e150]).unwrap(),
            -0.5 * (LN_2PI + 1e300),
            max_relative = 1e-15
        );
    }

    #[test]
    fn samples_are_checked() {
        let g = Gaussian::new(dvector![f64::MAX, -f64::MAX], DMatrix::identity(2, 2)).unwrap();
        let mut rng = rng_from_seed(3);
        for _ in 0..100 {
            let s = g.sample(&mut rng).unwrap();
            assert!(s.iter().all(|v| v.is_finite()));
        }
        let mut out = [0.0; 3];
        assert!(matches!(
            g.sample_into(&mut rng, &mut out),
            Err(Error::DimensionMismatch { .. })
        ));
    }

    #[test]
    fn regularisation_makes_singular_covariances_usable() {
        let singular = dmatrix![1.0, 1.0; 1.0, 1.0]; // eigenvalues 0 and 2
        assert!(Gaussian::new(dvector![0.0, 0.0], singular.clone()).is_err());
        let floored = regularize_covariance(&singular, Regularization::EigenFloor(1e-3)).unwrap();
        let ev = floored.symmetric_eigenvalues();
        assert_relative_eq!(ev.min(), 1e-3, epsilon = 1e-12);
        assert_relative_eq!(ev.max(), 2.0, epsilon = 1e-12);
        let ridged = regularize_covariance(&singular, Regularization::Ridge(0.5)).unwrap();
        assert_relative_eq!(ridged[(0, 0)], 1.5);
        assert_relative_eq!(ridged[(0, 1)], 1.0);
        assert!(Gaussian::with_regularization(
            dvector![0.0, 0.0],
            singular,
            Regularization::Ridge(1e-6)
        )
        .is_ok());
    }

    #[test]
    fn sampling_recovers_mean_and_covariance() {
        let cov = dmatrix![0.04, 0.01, 0.0; 0.01, 0.09, -0.02; 0.0, -0.02, 0.25];
        let g = Gaussian::new(dvector![1.0, 2.0, 3.0], cov.clone()).unwrap();
        let mut rng = rng_from_seed(11);
        let samples: Vec<Vec<f64>> = (0..40_000)
            .map(|_| g.sample(&mut rng).unwrap().as_slice().to_vec())
            .collect();
        let fit = Gaussian::from_samples(&samples, Regularization::None).unwrap();
        // Standard error of a mean ≈ σ/√n ≤ 0.5/200 = 0.0025; allow 4 s.e.
        assert!((fit.mean() - g.mean()).amax() < 0.01);
        // Standard error of a covariance entry ≈ √((σᵢ²σⱼ² + σᵢⱼ²)/n) ≤ 0.0013.
        assert!((fit.covariance() - cov).amax() < 0.006);
    }

    #[test]
    fn from_samples_of_one_point_needs_regularisation() {
        let one = [[1.0, 2.0]];
        assert!(matches!(
            Gaussian::from_samples(&one, Regularization::None),
            Err(Error::NotPositiveDefinite { .. })
        ));
        let g = Gaussian::from_samples(&one, Regularization::Ridge(0.01)).unwrap();
        assert_eq!(g.mean().as_slice(), &[1.0, 2.0]);
        assert!(Gaussian::from_samples::<[f64; 2]>(&[], Regularization::None).is_err());
    }

    #[test]
    fn serde_round_trip_revalidates() {
        let g = Gaussian::new(dvector![1.0, 2.0], dmatrix![2.0, 0.3; 0.3, 1.0]).unwrap();
        let back: Gaussian = serde_json::from_str(&serde_json::to_string(&g).unwrap()).unwrap();
        assert_eq!(back, g);
        let d = Gaussian::diagonal(dvector![1.0], dvector![2.0]).unwrap();
        let back: Gaussian = serde_json::from_str(&serde_json::to_string(&d).unwrap()).unwrap();
        assert!(back.is_diagonal());
    }

    #[test]
    fn log_sum_exp_is_stable() {
        assert_relative_eq!(log_sum_exp(&[0.0, 0.0]), 2f64.ln(), epsilon = 1e-15);
        assert_relative_eq!(
            log_sum_exp(&[-1000.0, -1000.0 + 3f64.ln()]),
            -1000.0 + 4f64.ln(),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            log_sum_exp(&[800.0, 800.0]),
            800.0 + 2f64.ln(),
            epsilon = 1e-12
        );
        assert_eq!(log_sum_exp(&[]), f64::NEG_INFINITY);
        assert_eq!(
            log_sum_exp(&[f64::NEG_INFINITY, f64::NEG_INFINITY]),
            f64::NEG_INFINITY
        );
        assert_eq!(log_sum_exp(&[f64::INFINITY, 0.0]), f64::INFINITY);
        assert!(log_sum_exp(&[1.0, f64::NAN]).is_nan());
    }
}
