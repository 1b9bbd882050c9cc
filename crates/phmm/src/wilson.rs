//! Wilson & Bobick's linear parametric HMM (PAMI 1999), the baseline of Herzog, Krüger
//! & Grest (papers 02 and 03).
//!
//! # Model
//!
//! A [`LinearPhmm`] is an HMM whose transitions and state covariances are shared by
//! every parameter value `θ ∈ ℝᵈ` and whose state means are *linear* in `θ`:
//!
//! ```text
//! μ_j(θ) = W_j θ + μ̄_j          (W_j is D × d, μ̄_j ∈ ℝᴰ)
//! ```
//!
//! It is stored as the model at `θ = 0` (a plain [`Hmm`] with means `μ̄_j`, covariances
//! `Σ_j` and the transitions) plus the slopes `W_j`; [`LinearPhmm::model_at`] builds the
//! ordinary [`Hmm`] `λ(θ)`. Any transition form works; the baseline of paper 02 uses
//! the same duration form as the exemplar models (20 states, stays 4–6 steps).
//!
//! # Training (known parameters)
//!
//! [`LinearPhmm::train`] runs EM over training sequences `X^k` with known parameters
//! `θ_k`, started from a given [`Hmm`] (typically a global Baum-Welch model of all
//! sequences: its means become `μ̄_j`, `W_j = 0`, so the first E-step uses the global
//! model's responsibilities). With `Ω_k = [θ_k; 1]` and `γ_t^k(j)` the posteriors of
//! sequence `k` under `λ(θ_k)` (computed by [`Hmm::posteriors`]):
//!
//! * means (Wilson & Bobick's closed form, a weighted least-squares fit per state):
//!   `[W_j μ̄_j] = (Σ_{k,t} γ x_t Ω_kᵀ)(Σ_{k,t} γ Ω_k Ω_kᵀ)⁻¹`. It is solved for the
//!   *change* of `[W_j μ̄_j]` from residuals `x_t - μ_j^{old}(θ_k)` (numerically better
//!   than raw second moments) with an SVD pseudo-inverse, so a rank-deficient design
//!   (e.g. a state seen only at one parameter value) keeps the old slopes in the
//!   unidentified directions instead of failing;
//! * covariances `Σ_j = Σ γ (x - μ_j(θ_k))(x - μ_j(θ_k))ᵀ / Σ γ` around the *new*
//!   means, full or diagonal, every eigenvalue (full) or variance (diagonal) raised to
//!   the floor — the constrained maximiser, as in [`crate::hmm::BaumWelch`];
//! * transitions from the statistics pooled over all sequences (exactly as Baum-Welch
//!   would, keeping the structure): `π` and `A` from `γ_0` and the expected transition
//!   counts (general form), `stay`/`next` (left-right), and for the duration form the
//!   distribution of completed stay lengths, recovered from the pseudo-state posteriors:
//!   a chain position `(i, k)`, `k ≥ 2`, has the single predecessor `(i, k-1)`, so the
//!   expected number of exits from `(i, k)` at step `t` is
//!   `γ_t(i, k) - γ_{t+1}(i, k+1)` (and the final stay ends at `T - 1`).
//!
//! Each iteration is an exact EM step, so the total training log-likelihood never
//! decreases (checked in `tests/wilson.rs`).
//!
//! # Recognition (unknown parameter)
//!
//! [`LinearPhmm::recognise`] maximises `ln P(X | λ(θ))` by Wilson & Bobick's EM over
//! `θ`: E-step posteriors `γ_t(j)` under `λ(θ)`, M-step
//!
//! ```text
//! θ ← (Σ_{t,j} γ W_jᵀ Σ_j⁻¹ W_j)⁻¹ Σ_{t,j} γ W_jᵀ Σ_j⁻¹ (x_t - μ̄_j),
//! ```
//!
//! solved for the change of `θ` with a pseudo-inverse (directions no state mean depends
//! on stay where they are). With box constraints (paper 02: `[-ε, 1+ε]ᵈ`) the M-step
//! maximises the same quadratic over the box: the unconstrained solution if it lies
//! inside, else projected coordinate ascent started from the current `θ` — so every
//! iteration still increases the likelihood (generalised EM). EM is local: it is started
//! from the mean training parameter and from a grid over the training range
//! ([`WilsonRecogniseParams::grid`]), and the best likelihood wins.

use crate::error::{Error, Result};
use crate::hmm::{CovarianceKind, FitReport, Hmm, Posteriors, Transitions, Workspace};
use nalgebra::{DMatrix, DVector};
use oac_core::{Gaussian, Regularization};
use serde::{Deserialize, Serialize};

/// Statistic weights below this are treated as "state not visited" in the M-step.
const MIN_WEIGHT: f64 = 1e-10;
/// Singular values below this fraction of the largest are treated as zero.
const RCOND: f64 = 1e-12;
/// Most restart points of the recognition grid.
const MAX_STARTS: usize = 4096;
/// Sweeps of the projected coordinate ascent of the box-constrained M-step.
const MAX_SWEEPS: usize = 200;

fn invalid(name: &'static str, value: f64, reason: &'static str) -> Error {
    Error::InvalidParameter {
        name,
        value,
        reason,
    }
}

/// Checks a parameter vector: length `d`, finite entries.
fn check_theta(theta: &[f64], d: usize, what: &'static str) -> Result<()> {
    if theta.len() != d {
        return Err(Error::DimensionMismatch {
            what,
            expected: d,
            got: theta.len(),
        });
    }
    if let Some(&v) = theta.iter().find(|v| !v.is_finite()) {
        return Err(Error::NonFinite { what, value: v });
    }
    Ok(())
}

fn check_tolerance(tolerance: f64) -> Result<()> {
    if !(tolerance >= 0.0) || !tolerance.is_finite() {
        return Err(invalid("tolerance", tolerance, "must be finite and ≥ 0"));
    }
    Ok(())
}

/// A Gaussian of the same family and covariance as `template` with another mean.
fn with_mean(template: &Gaussian, mean: DVector<f64>) -> Result<Gaussian> {
    Ok(if template.is_diagonal() {
        Gaussian::diagonal(mean, template.covariance().diagonal())?
    } else {
        Gaussian::new(mean, template.covariance().clone())?
    })
}

/// Minimum-norm least-squares solution `X` of `A X = B` (`A` square, symmetric PSD in
/// our uses) by SVD, singular values below `RCOND · σ_max` treated as zero.
fn pinv_solve(a: DMatrix<f64>, b: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let svd = a.svd(true, true);
    let smax = svd.singular_values.max();
    if !smax.is_finite() {
        return Err(Error::NonFinite {
            what: "normal equations",
            value: smax,
        });
    }
    if !(smax > 0.0) {
        return Ok(DMatrix::zeros(svd.singular_values.len(), b.ncols()));
    }
    svd.solve(b, RCOND * smax)
        .map_err(|_| invalid("normal equations", smax, "SVD solve failed"))
}

/// Normalised log-probabilities of non-negative counts (`None` if they sum to 0).
fn log_normalize(counts: &[f64]) -> Option<Vec<f64>> {
    let total: f64 = counts.iter().map(|c| c.max(0.0)).sum();
    if !(total > MIN_WEIGHT) || !total.is_finite() {
        return None;
    }
    Some(counts.iter().map(|c| (c.max(0.0) / total).ln()).collect())
}

/// Settings of [`LinearPhmm::train`] (EM with known parameters).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WilsonParams {
    /// Maximum number of EM iterations (M-steps).
    pub max_iterations: usize,
    /// Stop when the total log-likelihood gains less than `tolerance · |ln L|`.
    pub tolerance: f64,
    /// Family of the re-estimated covariances.
    pub covariance: CovarianceKind,
    /// Absolute variance floor (data units squared), > 0.
    pub variance_floor: f64,
    /// Re-estimate the transitions from the pooled statistics (else they stay those
    /// of the initial model).
    pub update_transitions: bool,
    /// Re-estimate the covariances (else they stay those of the initial model).
    pub update_covariances: bool,
}

impl Default for WilsonParams {
    fn default() -> Self {
        WilsonParams {
            max_iterations: 50,
            tolerance: 1e-6,
            covariance: CovarianceKind::Full,
            variance_floor: 1e-6,
            update_transitions: true,
            update_covariances: true,
        }
    }
}

impl WilsonParams {
    /// Checks the settings: finite non-negative tolerance, finite positive floor.
    pub fn check(&self) -> Result<()> {
        check_tolerance(self.tolerance)?;
        if !(self.variance_floor > 0.0) || !self.variance_floor.is_finite() {
            return Err(invalid(
                "variance_floor",
                self.variance_floor,
                "must be finite and positive",
            ));
        }
        Ok(())
    }
}

/// Settings of [`LinearPhmm::recognise`] (EM over the parameter).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WilsonRecogniseParams {
    /// Maximum number of EM iterations (M-steps) per start.
    pub max_iterations: usize,
    /// Stop a start when the log-likelihood gains less than `tolerance · |ln L|`.
    pub tolerance: f64,
    /// Optional box `[lower, upper]` per parameter dimension (paper 02: `[-ε, 1+ε]`);
    /// starts are clamped into it and every M-step stays inside.
    pub bounds: Option<Vec<[f64; 2]>>,
    /// Restart grid: `grid` points per dimension at the cell centres of the training
    /// parameter range ([`LinearPhmm::param_range`]), `gridᵈ` starts besides the mean
    /// training parameter (0: the mean only). At most 4096 starts in all.
    pub grid: usize,
}

impl Default for WilsonRecogniseParams {
    fn default() -> Self {
        WilsonRecogniseParams {
            max_iterations: 50,
            tolerance: 1e-7,
            bounds: None,
            grid: 3,
        }
    }
}

impl WilsonRecogniseParams {
    /// The defaults with the box `[-ε, 1+ε]ᵈ` of paper 02 (parameters normalised to
    /// the unit cube); `eps` must be finite and ≥ 0.
    pub fn unit_box(param_dim: usize, eps: f64) -> Result<Self> {
        if !(eps >= 0.0) || !eps.is_finite() {
            return Err(invalid("eps", eps, "must be finite and ≥ 0"));
        }
        Ok(WilsonRecogniseParams {
            bounds: Some(vec![[-eps, 1.0 + eps]; param_dim]),
            ..Self::default()
        })
    }

    /// Checks the settings against a parameter dimension `d`: tolerance, bounds (one
    /// finite `lower ≤ upper` pair per dimension), number of starts.
    pub fn check(&self, d: usize) -> Result<()> {
        check_tolerance(self.tolerance)?;
        if let Some(b) = &self.bounds {
            if b.len() != d {
                return Err(Error::DimensionMismatch {
                    what: "recognition bounds vs. parameter dimension",
                    expected: d,
                    got: b.len(),
                });
            }
            for &[lo, hi] in b {
                if !lo.is_finite() || !hi.is_finite() {
                    return Err(Error::NonFinite {
                        what: "recognition bounds",
                        value: if lo.is_finite() { hi } else { lo },
                    });
                }
                if lo > hi {
                    return Err(invalid("bounds", lo, "lower bound above upper bound"));
                }
            }
        }
        let starts = u32::try_from(d)
            .ok()
            .and_then(|e| self.grid.checked_pow(e))
            .filter(|&n| n < MAX_STARTS);
        if self.grid > 0 && starts.is_none() {
            return Err(invalid(
                "grid",
                self.grid as f64,
                "grid^param_dim must stay below 4096 starts",
            ));
        }
        Ok(())
    }
}

/// The outcome of [`LinearPhmm::recognise`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WilsonRecognition {
    /// The recovered parameter `θ̂` (the best start's).
    pub theta: Vec<f64>,
    /// `ln P(X | λ(θ̂))`.
    pub log_likelihood: f64,
    /// M-steps of the best start.
    pub iterations: usize,
    /// `true` if the best start stopped on the tolerance (not on the iteration cap).
    pub converged: bool,
    /// Number of starts tried.
    pub starts: usize,
}

/// Per-state quantities of the recognition M-step: `P_j = Σ_j⁻¹ W_j` and
/// `A_j = W_jᵀ Σ_j⁻¹ W_j`.
struct Precomp {
    p: Vec<DMatrix<f64>>,
    a: Vec<DMatrix<f64>>,
}

/// Wilson & Bobick's linear parametric HMM (module docs).
///
/// Serialised as `{ "base": <Hmm>, "slopes": [...], "param_mean": [...],
/// "param_range": [...] }`; loading re-validates sizes and values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "LinearPhmmData", into = "LinearPhmmData")]
pub struct LinearPhmm {
    /// The model at `θ = 0`: means `μ̄_j`, covariances `Σ_j`, transitions.
    base: Hmm,
    /// `W_j`, `D × d`, one per state.
    slopes: Vec<DMatrix<f64>>,
    /// Mean training parameter (the first recognition start).
    param_mean: Vec<f64>,
    /// Training parameter range `[min, max]` per dimension (the restart grid).
    param_range: Vec<[f64; 2]>,
}

#[derive(Serialize, Deserialize)]
struct LinearPhmmData {
    base: Hmm,
    slopes: Vec<DMatrix<f64>>,
    param_mean: Vec<f64>,
    param_range: Vec<[f64; 2]>,
}

impl TryFrom<LinearPhmmData> for LinearPhmm {
    type Error = Error;
    fn try_from(d: LinearPhmmData) -> Result<Self> {
        LinearPhmm::from_parts(d.base, d.slopes, d.param_mean, d.param_range)
    }
}

impl From<LinearPhmm> for LinearPhmmData {
    fn from(m: LinearPhmm) -> Self {
        LinearPhmmData {
            base: m.base,
            slopes: m.slopes,
            param_mean: m.param_mean,
            param_range: m.param_range,
        }
    }
}

/// Sufficient statistics of one training E-step (`p = d + 1`).
struct Stats {
    /// `Σ γ` per state.
    w: Vec<f64>,
    /// `Σ γ Ω Ωᵀ`, `N · p · p`.
    oo: Vec<f64>,
    /// `Σ γ r Ωᵀ`, `N · D · p` (r = x - old mean).
    ro: Vec<f64>,
    /// `Σ γ r rᵀ` (lower triangle, `N · D · D`) or its diagonal (`N · D`).
    rr: Vec<f64>,
    /// `Σ γ_0` per state.
    start: Vec<f64>,
    /// Expected transitions between original states, `N × N`.
    counts: Vec<f64>,
    /// Expected completed stays of each length `d_min..=d_max` per state (duration
    /// form), `N · (d_max - d_min + 1)`.
    stays: Vec<f64>,
}

impl LinearPhmm {
    /// A model from its parts: `base` is the model at `θ = 0` (means `μ̄_j`,
    /// covariances, transitions), `slopes[j]` is `W_j` (`D × d`, `d ≥ 1`), and
    /// `param_range` the parameter range `[min, max]` per dimension over which
    /// [`LinearPhmm::recognise`] places its restarts (the first start is its centre).
    ///
    /// Errors: a slope count other than the number of states, slopes of different
    /// shapes or with `D` rows other than the observation dimension, non-finite
    /// entries, a range of the wrong length or with `min > max`.
    pub fn new(base: Hmm, slopes: Vec<DMatrix<f64>>, param_range: Vec<[f64; 2]>) -> Result<Self> {
        let mean = param_range.iter().map(|r| 0.5 * (r[0] + r[1])).collect();
        Self::from_parts(base, slopes, mean, param_range)
    }

    fn from_parts(
        base: Hmm,
        slopes: Vec<DMatrix<f64>>,
        param_mean: Vec<f64>,
        param_range: Vec<[f64; 2]>,
    ) -> Result<Self> {
        let (n, dim) = (base.n_states(), base.dim());
        if slopes.len() != n {
            return Err(Error::DimensionMismatch {
                what: "number of slopes vs. number of states",
                expected: n,
                got: slopes.len(),
            });
        }
        let d = slopes.first().map_or(0, |w| w.ncols());
        if d == 0 {
            return Err(Error::Empty {
                what: "parameter dimension",
            });
        }
        for w in &slopes {
            if w.nrows() != dim {
                return Err(Error::DimensionMismatch {
                    what: "slope rows vs. observation dimension",
                    expected: dim,
                    got: w.nrows(),
                });
            }
            if w.ncols() != d {
                return Err(Error::DimensionMismatch {
                    what: "slope columns vs. parameter dimension",
                    expected: d,
                    got: w.ncols(),
                });
            }
            if let Some(&v) = w.iter().find(|v| !v.is_finite()) {
                return Err(Error::NonFinite {
                    what: "slopes",
                    value: v,
                });
            }
        }
        check_theta(&param_mean, d, "mean training parameter")?;
        if param_range.len() != d {
            return Err(Error::DimensionMismatch {
                what: "parameter range vs. parameter dimension",
                expected: d,
                got: param_range.len(),
            });
        }
        for &[lo, hi] in &param_range {
            if !lo.is_finite() || !hi.is_finite() {
                return Err(Error::NonFinite {
                    what: "parameter range",
                    value: if lo.is_finite() { hi } else { lo },
                });
            }
            if lo > hi {
                return Err(invalid("param_range", lo, "lower end above upper end"));
            }
        }
        Ok(LinearPhmm {
            base,
            slopes,
            param_mean,
            param_range,
        })
    }

    /// Trains a model by EM from sequences with known parameters (module docs).
    ///
    /// `init` gives the transitions, the covariances and the offsets `μ̄_j` (its means;
    /// the slopes start at 0) — typically a global Baum-Welch model of all
    /// `sequences`. `sequences[k]` is row-major `T_k × D`, `params[k]` its parameter
    /// `θ_k` (all of one length `d ≥ 1`). Returns the model and the log-likelihoods
    /// (training set total before each M-step and, last, under the returned model).
    ///
    /// Errors: invalid settings; no sequences ([`Error::Empty`]); a parameter count
    /// other than the sequence count, parameters of different lengths
    /// ([`Error::DimensionMismatch`]) or non-finite ([`Error::NonFinite`]); any
    /// sequence [`Hmm::log_likelihood`] rejects.
    pub fn train(
        init: &Hmm,
        sequences: &[&[f64]],
        params: &[Vec<f64>],
        settings: &WilsonParams,
    ) -> Result<(Self, FitReport)> {
        settings.check()?;
        if sequences.is_empty() {
            return Err(Error::Empty {
                what: "training sequences",
            });
        }
        if params.len() != sequences.len() {
            return Err(Error::DimensionMismatch {
                what: "number of training parameters vs. sequences",
                expected: sequences.len(),
                got: params.len(),
            });
        }
        let d = params.first().map_or(0, Vec::len);
        if d == 0 {
            return Err(Error::Empty {
                what: "parameter dimension",
            });
        }
        for p in params {
            check_theta(p, d, "training parameter")?;
        }
        let k = params.len() as f64;
        let param_mean = (0..d)
            .map(|i| params.iter().map(|p| p[i]).sum::<f64>() / k)
            .collect();
        let param_range = (0..d)
            .map(|i| {
                params
                    .iter()
                    .fold([f64::INFINITY, f64::NEG_INFINITY], |r, p| {
                        [r[0].min(p[i]), r[1].max(p[i])]
                    })
            })
            .collect();
        let slopes = vec![DMatrix::zeros(init.dim(), d); init.n_states()];
        let mut model = Self::from_parts(init.clone(), slopes, param_mean, param_range)?;
        let mut ws = Workspace::new();
        let mut lls = Vec::new();
        let mut converged = false;
        let mut iterations = 0;
        loop {
            let (ll, stats) = model.e_step(sequences, params, settings, &mut ws)?;
            if let Some(&prev) = lls.last() {
                let gain: f64 = ll - prev;
                if gain <= settings.tolerance * f64::abs(prev) {
                    converged = true;
                }
            }
            lls.push(ll);
            if converged || iterations >= settings.max_iterations {
                break;
            }
            model = model.m_step(&stats, settings)?;
            iterations += 1;
        }
        Ok((
            model,
            FitReport {
                log_likelihoods: lls,
                iterations,
                converged,
            },
        ))
    }

    fn e_step(
        &self,
        sequences: &[&[f64]],
        params: &[Vec<f64>],
        settings: &WilsonParams,
        ws: &mut Workspace,
    ) -> Result<(f64, Stats)> {
        let (n, dim, d) = (self.n_states(), self.dim(), self.param_dim());
        let p = d + 1;
        // Full second moments only for full covariances.
        let full = settings.covariance == CovarianceKind::Full;
        let durations = match self.base.transitions() {
            Transitions::Durations { d_min, d_max, .. } => Some((*d_min, *d_max)),
            _ => None,
        };
        let n_len = durations.map_or(0, |(lo, hi)| hi - lo + 1);
        let mut st = Stats {
            w: vec![0.0; n],
            oo: vec![0.0; n * p * p],
            ro: vec![0.0; n * dim * p],
            rr: vec![0.0; if full { n * dim * dim } else { n * dim }],
            start: vec![0.0; n],
            counts: vec![0.0; n * n],
            stays: vec![0.0; n * n_len],
        };
        let mut gsum = vec![0.0; n];
        let mut rsum = vec![0.0; n * dim];
        let mut r = vec![0.0; dim];
        let mut omega = vec![1.0; p];
        let mut head = Vec::new();
        let mut tail = Vec::new();
        let mut total = 0.0;
        for (seq, theta) in sequences.iter().zip(params) {
            let model = self.model_at(theta)?;
            let post = model.posteriors(seq, ws)?;
            total += post.log_likelihood;
            omega[..d].copy_from_slice(theta);
            gsum.fill(0.0);
            rsum.fill(0.0);
            let means: Vec<&DVector<f64>> = model.emissions().iter().map(|g| g.mean()).collect();
            for t in 0..post.n_steps {
                let x = &seq[t * dim..(t + 1) * dim];
                for (j, &g) in post.gamma_at(t).iter().enumerate() {
                    if !(g > 0.0) {
                        continue;
                    }
                    gsum[j] += g;
                    for (ri, (&xi, &mi)) in r.iter_mut().zip(x.iter().zip(means[j].iter())) {
                        *ri = xi - mi;
                    }
                    for (a, &ri) in rsum[j * dim..(j + 1) * dim].iter_mut().zip(&r) {
                        *a += g * ri;
                    }
                    if full {
                        let s2 = &mut st.rr[j * dim * dim..(j + 1) * dim * dim];
                        for i in 0..dim {
                            let gi = g * r[i];
                            let row = &mut s2[i * dim..i * dim + i + 1];
                            for (a, &rk) in row.iter_mut().zip(&r[..=i]) {
                                *a += gi * rk;
                            }
                        }
                    } else {
                        let s2 = &mut st.rr[j * dim..(j + 1) * dim];
                        for (a, &ri) in s2.iter_mut().zip(&r) {
                            *a += g * ri * ri;
                        }
                    }
                }
            }
            // Ω is constant over a sequence: Σ_t γ Ω Ωᵀ = (Σ_t γ) Ω Ωᵀ, Σ_t γ r Ωᵀ = (Σ_t γ r) Ωᵀ.
            for j in 0..n {
                let g = gsum[j];
                st.w[j] += g;
                let oo = &mut st.oo[j * p * p..(j + 1) * p * p];
                for a in 0..p {
                    for b in 0..p {
                        oo[a * p + b] += g * omega[a] * omega[b];
                    }
                }
                let ro = &mut st.ro[j * dim * p..(j + 1) * dim * p];
                for i in 0..dim {
                    let ri = rsum[j * dim + i];
                    for b in 0..p {
                        ro[i * p + b] += ri * omega[b];
                    }
                }
            }
            for (a, &g) in st.start.iter_mut().zip(post.gamma_at(0)) {
                *a += g;
            }
            for (a, &c) in st.counts.iter_mut().zip(&post.transition_counts) {
                *a += c;
            }
            if let Some((d_min, d_max)) = durations {
                accumulate_stays(&post, d_min, d_max, &mut head, &mut tail, &mut st.stays);
            }
        }
        Ok((total, st))
    }

    fn m_step(&self, st: &Stats, settings: &WilsonParams) -> Result<Self> {
        let (n, dim, d) = (self.n_states(), self.dim(), self.param_dim());
        let p = d + 1;
        let full_stats = st.rr.len() == n * dim * dim;
        let mut emissions = Vec::with_capacity(n);
        let mut slopes = Vec::with_capacity(n);
        for (j, old) in self.base.emissions().iter().enumerate() {
            let w = st.w[j];
            if !(w >= MIN_WEIGHT) {
                emissions.push(old.clone());
                slopes.push(self.slopes[j].clone());
                continue;
            }
            let oo = DMatrix::from_row_slice(p, p, &st.oo[j * p * p..(j + 1) * p * p]);
            let ro = DMatrix::from_row_slice(dim, p, &st.ro[j * dim * p..(j + 1) * dim * p]);
            // ΔB (D × p) solves ΔB · S_ΩΩ = S_rΩ.
            let delta = pinv_solve(oo.clone(), &ro.transpose())?.transpose();
            let mut slope = self.slopes[j].clone();
            slope += delta.columns(0, d);
            let mean = old.mean() + delta.column(d);
            slopes.push(slope);
            if !settings.update_covariances {
                emissions.push(with_mean(old, mean)?);
                continue;
            }
            let mut rr = DMatrix::zeros(dim, dim);
            if full_stats {
                let s2 = &st.rr[j * dim * dim..(j + 1) * dim * dim];
                for i in 0..dim {
                    for k in 0..=i {
                        rr[(i, k)] = s2[i * dim + k];
                        rr[(k, i)] = s2[i * dim + k];
                    }
                }
            } else {
                for i in 0..dim {
                    rr[(i, i)] = st.rr[j * dim + i];
                }
            }
            // Σ γ e eᵀ with e = r - ΔB Ω: S_rr - ΔB S_rΩᵀ - S_rΩ ΔBᵀ + ΔB S_ΩΩ ΔBᵀ.
            let cross = &delta * ro.transpose();
            let mut cov = rr - &cross - cross.transpose() + &delta * oo * delta.transpose();
            cov = (&cov + cov.transpose()) * (0.5 / w);
            let floor = settings.variance_floor;
            emissions.push(match settings.covariance {
                CovarianceKind::Diagonal => {
                    Gaussian::diagonal(mean, cov.diagonal().map(|v| v.max(floor)))?
                }
                CovarianceKind::Full => {
                    Gaussian::with_regularization(mean, cov, Regularization::EigenFloor(floor))?
                }
            });
        }
        let transitions = if settings.update_transitions {
            self.reestimate_transitions(st)
        } else {
            self.base.transitions().clone()
        };
        Self::from_parts(
            Hmm::new(emissions, transitions)?,
            slopes,
            self.param_mean.clone(),
            self.param_range.clone(),
        )
    }

    fn reestimate_transitions(&self, st: &Stats) -> Transitions {
        let n = self.n_states();
        match self.base.transitions() {
            Transitions::Full { initial, matrix } => Transitions::Full {
                initial: log_normalize(&st.start).unwrap_or_else(|| initial.clone()),
                matrix: matrix
                    .iter()
                    .enumerate()
                    .map(|(i, row)| {
                        log_normalize(&st.counts[i * n..(i + 1) * n]).unwrap_or_else(|| row.clone())
                    })
                    .collect(),
            },
            Transitions::LeftRight { stay, next } => {
                let (mut stay, mut next) = (stay.clone(), next.clone());
                for i in 0..stay.len().min(next.len()) {
                    let c = [st.counts[i * n + i], st.counts[i * n + i + 1]];
                    if let Some(v) = log_normalize(&c) {
                        stay[i] = v[0];
                        next[i] = v[1];
                    }
                }
                Transitions::LeftRight { stay, next }
            }
            Transitions::Durations {
                d_min,
                d_max,
                log_pmf,
            } => {
                let m = d_max - d_min + 1;
                Transitions::Durations {
                    d_min: *d_min,
                    d_max: *d_max,
                    log_pmf: log_pmf
                        .iter()
                        .enumerate()
                        .map(|(i, row)| {
                            log_normalize(&st.stays[i * m..(i + 1) * m])
                                .unwrap_or_else(|| row.clone())
                        })
                        .collect(),
                }
            }
        }
    }

    /// The ordinary HMM `λ(θ)`: means `W_j θ + μ̄_j`, the shared covariances and
    /// transitions.
    ///
    /// Errors: `theta` of the wrong length ([`Error::DimensionMismatch`]) or
    /// non-finite ([`Error::NonFinite`]), or means that overflow.
    pub fn model_at(&self, theta: &[f64]) -> Result<Hmm> {
        check_theta(theta, self.param_dim(), "parameter θ")?;
        let th = DVector::from_column_slice(theta);
        let emissions = self
            .base
            .emissions()
            .iter()
            .zip(&self.slopes)
            .map(|(g, w)| with_mean(g, w * &th + g.mean()))
            .collect::<Result<Vec<_>>>()?;
        self.base.with_emissions(emissions)
    }

    /// `ln P(X | λ(θ))` of a row-major `T × D` sequence. Fails as
    /// [`LinearPhmm::model_at`] and [`Hmm::log_likelihood`] do.
    pub fn log_likelihood(&self, seq: &[f64], theta: &[f64], ws: &mut Workspace) -> Result<f64> {
        self.model_at(theta)?.log_likelihood(seq, ws)
    }

    /// Recovers the parameter of a sequence: EM over `θ` from the mean training
    /// parameter and from the restart grid, each clamped into the bounds; returns the
    /// start with the best likelihood (module docs).
    ///
    /// Errors: invalid settings; a sequence [`Hmm::log_likelihood`] rejects; a
    /// parameter whose model overflows.
    pub fn recognise(
        &self,
        seq: &[f64],
        settings: &WilsonRecogniseParams,
        ws: &mut Workspace,
    ) -> Result<WilsonRecognition> {
        let d = self.param_dim();
        settings.check(d)?;
        let pre = self.precompute()?;
        let mut starts = vec![self.param_mean.clone()];
        if settings.grid > 0 {
            let g = settings.grid;
            let total = g.pow(u32::try_from(d).unwrap_or(u32::MAX).min(63));
            for idx in 0..total {
                let mut rest = idx;
                let start = self
                    .param_range
                    .iter()
                    .map(|&[lo, hi]| {
                        let i = rest % g;
                        rest /= g;
                        lo + (hi - lo) * (i as f64 + 0.5) / g as f64
                    })
                    .collect();
                starts.push(start);
            }
        }
        let mut best: Option<WilsonRecognition> = None;
        let n_starts = starts.len();
        for start in starts {
            let r = self.run_em(seq, start, &pre, settings, ws)?;
            if best
                .as_ref()
                .is_none_or(|b| r.log_likelihood > b.log_likelihood)
            {
                best = Some(r);
            }
        }
        let mut best = best.ok_or(Error::Empty {
            what: "recognition starts",
        })?;
        best.starts = n_starts;
        Ok(best)
    }

    /// EM over `θ` from one start (clamped into the bounds); otherwise as
    /// [`LinearPhmm::recognise`] (`starts = 1`).
    ///
    /// Errors: as [`LinearPhmm::recognise`], and a start of the wrong length or
    /// non-finite.
    pub fn recognise_from(
        &self,
        seq: &[f64],
        start: &[f64],
        settings: &WilsonRecogniseParams,
        ws: &mut Workspace,
    ) -> Result<WilsonRecognition> {
        let d = self.param_dim();
        settings.check(d)?;
        check_theta(start, d, "recognition start")?;
        let pre = self.precompute()?;
        self.run_em(seq, start.to_vec(), &pre, settings, ws)
    }

    fn precompute(&self) -> Result<Precomp> {
        let mut p = Vec::with_capacity(self.n_states());
        let mut a = Vec::with_capacity(self.n_states());
        for (g, w) in self.base.emissions().iter().zip(&self.slopes) {
            let pj = if g.is_diagonal() {
                let mut m = w.clone();
                for (mut row, &v) in m.row_iter_mut().zip(g.covariance().diagonal().iter()) {
                    row /= v;
                }
                m
            } else {
                let chol = g.covariance().clone().cholesky().ok_or(invalid(
                    "covariance",
                    0.0,
                    "not positive definite",
                ))?;
                chol.solve(w)
            };
            a.push(w.transpose() * &pj);
            p.push(pj);
        }
        Ok(Precomp { p, a })
    }

    fn run_em(
        &self,
        seq: &[f64],
        mut theta: Vec<f64>,
        pre: &Precomp,
        settings: &WilsonRecogniseParams,
        ws: &mut Workspace,
    ) -> Result<WilsonRecognition> {
        let (n, dim, d) = (self.n_states(), self.dim(), self.param_dim());
        let bounds = settings.bounds.as_deref();
        if let Some(b) = bounds {
            for (t, &[lo, hi]) in theta.iter_mut().zip(b) {
                *t = t.clamp(lo, hi);
            }
        }
        let mut gsum = vec![0.0; n];
        let mut xsum = vec![0.0; n * dim];
        let mut best: Option<(Vec<f64>, f64)> = None;
        let mut prev: Option<f64> = None;
        let mut iterations = 0;
        let mut converged = false;
        loop {
            let post = self.model_at(&theta)?.posteriors(seq, ws)?;
            let ll = post.log_likelihood;
            if best.as_ref().is_none_or(|b| ll > b.1) {
                best = Some((theta.clone(), ll));
            }
            if let Some(p) = prev {
                if ll - p <= settings.tolerance * p.abs() {
                    converged = true;
                }
            }
            prev = Some(ll);
            if converged || iterations >= settings.max_iterations {
                break;
            }
            // E-step statistics: Σ_t γ_t(j) and Σ_t γ_t(j) x_t.
            gsum.fill(0.0);
            xsum.fill(0.0);
            for t in 0..post.n_steps {
                let x = &seq[t * dim..(t + 1) * dim];
                for (j, &g) in post.gamma_at(t).iter().enumerate() {
                    if !(g > 0.0) {
                        continue;
                    }
                    gsum[j] += g;
                    for (a, &xi) in xsum[j * dim..(j + 1) * dim].iter_mut().zip(x) {
                        *a += g * xi;
                    }
                }
            }
            // Q(θ) = -½ θᵀ L θ + rᵀ θ + const.
            let mut l = DMatrix::zeros(d, d);
            let mut r = DVector::zeros(d);
            for j in 0..n {
                let g = gsum[j];
                if !(g > 0.0) {
                    continue;
                }
                l += &pre.a[j] * g;
                let mean = self.base.emissions()[j].mean();
                let resid = DVector::from_iterator(
                    dim,
                    xsum[j * dim..(j + 1) * dim]
                        .iter()
                        .zip(mean.iter())
                        .map(|(&s, &m)| s - g * m),
                );
                r += pre.p[j].tr_mul(&resid);
            }
            let th = DVector::from_column_slice(&theta);
            let step = pinv_solve(
                l.clone(),
                &DMatrix::from_column_slice(d, 1, (&r - &l * &th).as_slice()),
            )?;
            let mut next: Vec<f64> = th.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            if let Some(b) = bounds {
                let inside = next
                    .iter()
                    .zip(b)
                    .all(|(&v, &[lo, hi])| (lo..=hi).contains(&v));
                if !inside {
                    next = box_qp(&l, &r, theta.clone(), b);
                }
            }
            if let Some(&v) = next.iter().find(|v| !v.is_finite()) {
                return Err(Error::NonFinite {
                    what: "recognised parameter",
                    value: v,
                });
            }
            theta = next;
            iterations += 1;
        }
        let (theta, log_likelihood) = best.ok_or(Error::Empty {
            what: "recognition iterations",
        })?;
        Ok(WilsonRecognition {
            theta,
            log_likelihood,
            iterations,
            converged,
            starts: 1,
        })
    }

    /// The model at `θ = 0`: means `μ̄_j`, covariances `Σ_j`, transitions.
    pub fn base(&self) -> &Hmm {
        &self.base
    }

    /// The slopes `W_j` (`D × d`), one per state.
    pub fn slopes(&self) -> &[DMatrix<f64>] {
        &self.slopes
    }

    /// The offsets `μ̄_j` (the means at `θ = 0`), one per state.
    pub fn offsets(&self) -> Vec<&DVector<f64>> {
        self.base.emissions().iter().map(|g| g.mean()).collect()
    }

    /// The mean training parameter (the first recognition start).
    pub fn param_mean(&self) -> &[f64] {
        &self.param_mean
    }

    /// The training parameter range `[min, max]` per dimension (the restart grid).
    pub fn param_range(&self) -> &[[f64; 2]] {
        &self.param_range
    }

    /// Number of states `N`.
    pub fn n_states(&self) -> usize {
        self.base.n_states()
    }

    /// Observation dimension `D`.
    pub fn dim(&self) -> usize {
        self.base.dim()
    }

    /// Parameter dimension `d`.
    pub fn param_dim(&self) -> usize {
        self.param_range.len()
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

/// Adds the expected completed stays of each length of one sequence (duration form).
///
/// Hidden state `(i, k)` (chain position `k`, 1-based) is `i · d_max + k - 1`. For
/// `k ≥ 2` its only predecessor is `(i, k-1)`, so the exits from `(i, k)` at step
/// `t < T-1` are `γ_t(i, k) - γ_{t+1}(i, k+1)` (`γ_t(i, d_max)` at the chain's end);
/// the last state's stay ends with the sequence, at `(N-1, k)` with `γ_{T-1}`.
fn accumulate_stays(
    post: &Posteriors,
    d_min: usize,
    d_max: usize,
    head: &mut Vec<f64>,
    tail: &mut Vec<f64>,
    stays: &mut [f64],
) {
    let (s, n, t_len) = (post.n_hidden, post.n_states, post.n_steps);
    let m = d_max - d_min + 1;
    if t_len == 0 || post.hidden_gamma.len() != s * t_len || stays.len() != n * m {
        return;
    }
    head.clear();
    head.resize(s, 0.0);
    tail.clear();
    tail.resize(s, 0.0);
    for t in 0..t_len {
        let row = &post.hidden_gamma[t * s..(t + 1) * s];
        if t + 1 < t_len {
            for (a, &g) in head.iter_mut().zip(row) {
                *a += g;
            }
        }
        if t > 0 {
            for (a, &g) in tail.iter_mut().zip(row) {
                *a += g;
            }
        }
    }
    let last = &post.hidden_gamma[(t_len - 1) * s..t_len * s];
    for i in 0..n {
        for k in d_min..=d_max {
            let j = i * d_max + k - 1;
            if j >= s {
                continue;
            }
            let c = if i + 1 < n {
                let cont = if k < d_max && j + 1 < s {
                    tail[j + 1]
                } else {
                    0.0
                };
                head[j] - cont
            } else {
                last[j]
            };
            stays[i * m + k - d_min] += c.max(0.0);
        }
    }
}

/// Maximises `-½ θᵀ L θ + rᵀ θ` over the box by projected coordinate ascent from the
/// feasible `theta` (each coordinate step is exact, so the objective never decreases).
fn box_qp(
    l: &DMatrix<f64>,
    r: &DVector<f64>,
    mut theta: Vec<f64>,
    bounds: &[[f64; 2]],
) -> Vec<f64> {
    let d = theta.len();
    for (t, &[lo, hi]) in theta.iter_mut().zip(bounds) {
        *t = t.clamp(lo, hi);
    }
    for _ in 0..MAX_SWEEPS {
        let mut change: f64 = 0.0;
        for i in 0..d {
            let lii = l[(i, i)];
            if !(lii > 0.0) {
                continue;
            }
            let off: f64 = (0..d)
                .filter(|&k| k != i)
                .map(|k| l[(i, k)] * theta[k])
                .sum();
            let [lo, hi] = bounds[i];
            let v = ((r[i] - off) / lii).clamp(lo, hi);
            change = change.max((v - theta[i]).abs() / (1.0 + v.abs()));
            theta[i] = v;
        }
        if change < 1e-13 {
            break;
        }
    }
    theta
}
