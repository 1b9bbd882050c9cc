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

use crate::error::{check_finite, Error, Result};
use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// `ln(2π)`.
const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Relative tolerance on `|Σ - Σᵀ|` before a covariance is rejected as asymmetric.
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

/// Checks that `cov` is square `d × d`, finite and symmetric (to a relative
/// tolerance of 1e-9), and returns its exactly symmetric part `(Σ + Σᵀ)/2`.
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
    let scale = cov.amax().max(f64::MIN_POSITIVE);
    let asymmetry = (cov - cov.transpose()).amax();
    if asymmetry > SYMMETRY_TOLERANCE * scale.max(1.0) {
        return Err(Error::NotSymmetric {
            what: "covariance",
            asymmetry,
        });
    }
    Ok((cov + cov.transpose()) * 0.5)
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
    /// for the triangular solve, so nothing is allocated.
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
        Ok(q)
    }

    /// `log N(x; μ, Σ)` without allocating (`scratch` has length `d`).
    pub fn log_pdf_with(&self, x: &[f64], scratch: &mut [f64]) -> Result<f64> {
        Ok(self.log_norm - 0.5 * self.mahalanobis_sq_with(x, scratch)?)
    }

    /// `log N(x; μ, Σ)`. Allocates a scratch vector for full covariances; use
    /// [`Gaussian::log_pdf_with`] in hot loops.
    pub fn log_pdf(&self, x: &[f64]) -> Result<f64> {
        let mut scratch = vec![0.0; self.dim()];
        self.log_pdf_with(x, &mut scratch)
    }

    /// One draw `μ + L z`, `z ~ N(0, I)`, written into `out` (length `d`).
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
        Ok(())
    }

    /// One draw from the distribution.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> DVector<f64> {
        let mut out = DVector::zeros(self.dim());
        self.sample_into(rng, out.as_mut_slice())
            .expect("output has the Gaussian's dimension by construction");
        out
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
            .map(|_| g.sample(&mut rng).as_slice().to_vec())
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
