//! Interpolation of aligned HMMs (paper 03 eqs. 1-2; paper 02 eq. 1, whose printed form
//! has a typo — both terms use the same exemplar — read as the mathematically
//! consistent `μᵘ = (1-u) μ⁰ + u μ¹`, `Σᵘ = (1-u) Σ⁰ + u Σ¹`).
//!
//! State `i` of the result mixes state `i` of every exemplar with affine weights
//! (`Σ wₖ = 1`): means and covariances are combined linearly, and so are the transition
//! probabilities (stay probabilities, or stay-length distributions of a duration model),
//! clipped to valid probabilities and renormalised. Weights for the usual layouts:
//! [`linear_weights`], [`bilinear_weights`], [`trilinear_weights`] and the 3-exemplar
//! affine form of paper 03 §4.4, [`affine3_weights`].
//!
//! Extrapolation (`φ` slightly outside `[0, 1]`, as recognition allows) gives negative
//! weights, and a covariance combination with negative weights need not be positive
//! definite: its eigenvalues are then floored at [`SPD_FLOOR_FRACTION`] of the smallest
//! exemplar variance, so the result always stays SPD.

use crate::error::{Error, Result};
use crate::hmm::{Hmm, Transitions};
use nalgebra::{DMatrix, DVector};
use oac_core::{Gaussian, Regularization};

/// Eigenvalue floor of an interpolated covariance, as a fraction of the smallest
/// diagonal entry among the exemplars' covariances of that state.
pub const SPD_FLOOR_FRACTION: f64 = 1e-3;

/// Weights `(1-u, u)` for exemplars at `u = 0, 1`.
pub fn linear_weights(u: f64) -> [f64; 2] {
    [1.0 - u, u]
}

/// Bilinear weights for exemplars at the corners `(0,0), (1,0), (0,1), (1,1)` of the
/// `(u, v)` square, in that order.
pub fn bilinear_weights(u: f64, v: f64) -> [f64; 4] {
    [(1.0 - u) * (1.0 - v), u * (1.0 - v), (1.0 - u) * v, u * v]
}

/// Trilinear weights for the corners of the unit cube, index `i + 2j + 4k` for the
/// corner `(i, j, k)`.
pub fn trilinear_weights(u: f64, v: f64, w: f64) -> [f64; 8] {
    let mut out = [0.0; 8];
    for (idx, o) in out.iter_mut().enumerate() {
        let (i, j, k) = (idx & 1, (idx >> 1) & 1, (idx >> 2) & 1);
        let f = |bit: usize, x: f64| if bit == 1 { x } else { 1.0 - x };
        *o = f(i, u) * f(j, v) * f(k, w);
    }
    out
}

/// Weights of paper 03 §4.4: `λ¹ + u (λ² - λ¹) + v (λ³ - λ¹)`.
pub fn affine3_weights(u: f64, v: f64) -> [f64; 3] {
    [1.0 - u - v, u, v]
}

fn clip_renormalise(p: &mut [f64]) {
    for x in p.iter_mut() {
        *x = x.max(0.0);
    }
    let s: f64 = p.iter().sum();
    if s > 0.0 {
        for x in p.iter_mut() {
            *x /= s;
        }
    } else {
        let n = p.len() as f64;
        p.iter_mut().for_each(|x| *x = 1.0 / n);
    }
}

/// Checks that interpolation weights are finite and sum to 1 (an affine combination).
pub(crate) fn check_affine_weights(weights: &[f64]) -> Result<()> {
    if let Some(w) = weights.iter().find(|w| !w.is_finite()) {
        return Err(Error::NonFinite {
            what: "interpolation weight",
            value: *w,
        });
    }
    let sum: f64 = weights.iter().sum();
    if (sum - 1.0).abs() > 1e-9 {
        return Err(Error::InvalidParameter {
            name: "weights",
            value: sum,
            reason: "interpolation weights must sum to 1 (affine combination)",
        });
    }
    Ok(())
}

/// Checks that `models` are aligned: same state count, dimension, covariance kind and
/// transition form.
fn check_aligned(models: &[&Hmm], weights: &[f64]) -> Result<()> {
    let first = models.first().ok_or(Error::Empty {
        what: "exemplar models",
    })?;
    if weights.len() != models.len() {
        return Err(Error::DimensionMismatch {
            what: "interpolation weights vs. models",
            expected: models.len(),
            got: weights.len(),
        });
    }
    check_affine_weights(weights)?;
    for m in models {
        if m.n_states() != first.n_states() {
            return Err(Error::DimensionMismatch {
                what: "states of the exemplar models",
                expected: first.n_states(),
                got: m.n_states(),
            });
        }
        if m.dim() != first.dim() {
            return Err(Error::DimensionMismatch {
                what: "dimension of the exemplar models",
                expected: first.dim(),
                got: m.dim(),
            });
        }
        let same_form = matches!(
            (m.transitions(), first.transitions()),
            (Transitions::Full { .. }, Transitions::Full { .. })
                | (Transitions::LeftRight { .. }, Transitions::LeftRight { .. })
        ) || matches!(
            (m.transitions(), first.transitions()),
            (
                Transitions::Durations { d_min: a, d_max: b, .. },
                Transitions::Durations { d_min: c, d_max: d, .. }
            ) if a == c && b == d
        );
        if !same_form {
            return Err(Error::InvalidParameter {
                name: "transitions",
                value: 0.0,
                reason: "exemplar models must share one transition form (and duration range)",
            });
        }
    }
    Ok(())
}

/// The state-wise affine combination `Σ wₖ λₖ` of aligned models.
pub fn interpolate(models: &[&Hmm], weights: &[f64]) -> Result<Hmm> {
    check_aligned(models, weights)?;
    let first = models[0];
    let n = first.n_states();
    let d = first.dim();
    let mut emissions = Vec::with_capacity(n);
    for i in 0..n {
        let diagonal = models.iter().all(|m| m.emissions()[i].is_diagonal());
        let mut mean = DVector::zeros(d);
        let mut min_var = f64::INFINITY;
        for (m, &w) in models.iter().zip(weights) {
            let g = &m.emissions()[i];
            mean.axpy(w, g.mean(), 1.0);
            min_var = min_var.min(g.covariance().diagonal().min());
        }
        let floor = (SPD_FLOOR_FRACTION * min_var).max(1e-300);
        let g = if diagonal {
            // Only the diagonals: O(d) per exemplar instead of O(d²).
            let mut var: DVector<f64> = DVector::zeros(d);
            for (m, &w) in models.iter().zip(weights) {
                let c = m.emissions()[i].covariance();
                for k in 0..d {
                    var[k] += w * c[(k, k)];
                }
            }
            Gaussian::diagonal(mean, var.map(|v: f64| v.max(floor)))?
        } else {
            let mut cov = DMatrix::zeros(d, d);
            for (m, &w) in models.iter().zip(weights) {
                cov += m.emissions()[i].covariance() * w;
            }
            match Gaussian::new(mean.clone(), cov.clone()) {
                Ok(g) => g,
                Err(oac_core::Error::NotPositiveDefinite { .. }) => {
                    Gaussian::with_regularization(mean, cov, Regularization::EigenFloor(floor))?
                }
                Err(e) => return Err(e.into()),
            }
        };
        emissions.push(g);
    }
    let transitions = match first.transitions() {
        Transitions::LeftRight { stay, .. } => {
            let p: Vec<f64> = (0..stay.len())
                .map(|i| {
                    let s: f64 = models
                        .iter()
                        .zip(weights)
                        .map(|(m, w)| match m.transitions() {
                            Transitions::LeftRight { stay, .. } => w * stay[i].exp(),
                            _ => 0.0,
                        })
                        .sum();
                    s.clamp(1e-9, 1.0 - 1e-9)
                })
                .collect();
            Transitions::left_right(&p)?
        }
        Transitions::Durations {
            d_min,
            d_max,
            log_pmf,
        } => {
            let rows = log_pmf
                .iter()
                .enumerate()
                .map(|(i, row)| {
                    let mut p = vec![0.0; row.len()];
                    for (m, w) in models.iter().zip(weights) {
                        if let Transitions::Durations { log_pmf, .. } = m.transitions() {
                            for (x, l) in p.iter_mut().zip(&log_pmf[i]) {
                                *x += w * l.exp();
                            }
                        }
                    }
                    clip_renormalise(&mut p);
                    p.iter().map(|x| x.ln()).collect::<Vec<f64>>()
                })
                .collect();
            let t = Transitions::Durations {
                d_min: *d_min,
                d_max: *d_max,
                log_pmf: rows,
            };
            t.validate()?;
            t
        }
        Transitions::Full { initial, matrix } => {
            let mut pi = vec![0.0; initial.len()];
            let mut a = vec![vec![0.0; matrix.len()]; matrix.len()];
            for (m, w) in models.iter().zip(weights) {
                if let Transitions::Full { initial, matrix } = m.transitions() {
                    for (x, l) in pi.iter_mut().zip(initial) {
                        *x += w * l.exp();
                    }
                    for (row, mrow) in a.iter_mut().zip(matrix) {
                        for (x, l) in row.iter_mut().zip(mrow) {
                            *x += w * l.exp();
                        }
                    }
                }
            }
            clip_renormalise(&mut pi);
            for row in &mut a {
                clip_renormalise(row);
            }
            Transitions::full(&pi, &a)?
        }
    };
    Hmm::new(emissions, transitions)
}
