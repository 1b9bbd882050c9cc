//! Common knot points (paper 01, Sec. III-A).
//!
//! All examples are time-scaled to `[0, 1]` (each keeps its duration `Tᵢ`), start with
//! the clamped knots `{0,0,0,0,0,0,1,1,1,1,1,1}` of a quintic, and are fitted by least
//! squares on the current knots. The sample of maximum error over all examples
//! (eq. 2) becomes a new knot (eq. 3), until the largest error falls below a tolerance
//! or a maximum number of knots is reached.
//!
//! **Knot crawl.** After a knot is inserted, the maximum-error sample often sits right
//! beside it, and inserting there again and again clusters knots without reducing the
//! error elsewhere (and eventually leaves spans without data). The reason is the degree:
//! a new knot `k` adds the truncated power `(s - k)⁵₊` to the spline space, which is
//! tiny within a short distance of `k` — so a knot next to an existing knot, or next to
//! a clamped end (where least-squares fits have their largest errors), adds almost no
//! freedom where the error is. The rule used here: candidates are the *local maxima*
//! of each example's error curve, largest first (the paper's "point of maximum error");
//! a candidate that keeps [`KnotParams::min_gap`] from every knot (ends included)
//! becomes the new knot; one that does not bisects the knot span it lies in instead
//! (if that span is at least twice the gap long), which refines exactly where the error
//! is without clustering. Default gap 0.01 of the movement (2.5-6 ms of a 0.25-0.6 s
//! throw, 1-3 samples at 500 Hz; every span keeps data — Schoenberg-Whitney).
//! Measured (`tests/lwr.rs`, the throwing evaluation): with the plain rule and a gap,
//! the knots crawl inwards from the ends in steps of exactly the gap and the error
//! stalls; with span bisection the error falls steadily to the tolerance.

use crate::bspline::{BSpline, KnotVector};
use crate::error::{Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Knot extraction settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KnotParams {
    /// Spline degree (the paper's "fifth order" = 5).
    pub degree: usize,
    /// Stop when the largest error `e_lij` (eq. 2) is at most this (units of the data).
    pub tolerance: f64,
    /// Stop at this many interior knots.
    pub max_interior: usize,
    /// Minimum distance (normalised time) between a new knot and the existing knots,
    /// the ends 0 and 1 included.
    pub min_gap: f64,
}

impl Default for KnotParams {
    fn default() -> Self {
        KnotParams {
            degree: 5,
            tolerance: 1e-4,
            max_interior: 40,
            min_gap: 0.01,
        }
    }
}

/// One example in normalised time: parameters `s ∈ [0, 1]` and row-major points.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalizedExample {
    /// Normalised sample times `sᵢⱼ = tᵢⱼ / Tᵢ`.
    pub s: Vec<f64>,
    /// Points `pᵢⱼ`, row-major `samples × dim`.
    pub points: Vec<f64>,
}

/// The outcome of knot extraction.
#[derive(Debug, Clone, PartialEq)]
pub struct KnotResult {
    /// The common knot vector `K_L`.
    pub knots: KnotVector,
    /// Largest error after each step (index = number of interior knots).
    pub max_error: Vec<f64>,
    /// Whether the tolerance was reached (otherwise `max_interior` or no admissible
    /// candidate stopped it).
    pub reached_tolerance: bool,
}

/// Least-squares spline of one normalised example on `kv`.
pub fn fit_example(kv: &KnotVector, ex: &NormalizedExample, dim: usize) -> Result<BSpline> {
    crate::bspline::fit(kv, &ex.s, &ex.points, dim)
}

/// Extracts common knots for `examples` (all of dimension `dim`), Sec. III-A.
pub fn common_knots(
    examples: &[NormalizedExample],
    dim: usize,
    params: &KnotParams,
) -> Result<KnotResult> {
    if examples.is_empty() {
        return Err(Error::Empty { what: "examples" });
    }
    if !(params.tolerance.is_finite() && params.tolerance >= 0.0) {
        return Err(Error::InvalidParameter {
            name: "tolerance",
            value: params.tolerance,
            reason: "must be finite and non-negative",
        });
    }
    if !(params.min_gap.is_finite() && params.min_gap > 0.0 && params.min_gap < 0.25) {
        return Err(Error::InvalidParameter {
            name: "min_gap",
            value: params.min_gap,
            reason: "must lie in (0, 0.25)",
        });
    }
    for ex in examples {
        if ex.points.len() != ex.s.len() * dim || ex.s.is_empty() {
            return Err(Error::DimensionMismatch {
                what: "normalised example (samples x dim)",
                expected: ex.s.len() * dim,
                got: ex.points.len(),
            });
        }
    }
    let mut kv = KnotVector::clamped(params.degree, 0.0, 1.0, &[])?;
    let mut max_error = Vec::new();
    loop {
        // Fit every example and collect its per-sample errors (eq. 2).
        let errors: Vec<Vec<(f64, f64)>> = examples
            .par_iter()
            .map(|ex| {
                let spline = fit_example(&kv, ex, dim)?;
                let mut out = vec![0.0; dim];
                ex.s.iter()
                    .enumerate()
                    .map(|(j, &s)| {
                        spline.eval_into(s, &mut out)?;
                        let e2: f64 = out
                            .iter()
                            .zip(&ex.points[j * dim..(j + 1) * dim])
                            .map(|(a, b)| (a - b) * (a - b))
                            .sum();
                        Ok((e2, s))
                    })
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Result<Vec<_>>>()?;
        let worst = errors
            .iter()
            .flatten()
            .map(|(e2, _)| *e2)
            .fold(0.0, f64::max)
            .sqrt();
        max_error.push(worst);
        if worst <= params.tolerance {
            return Ok(KnotResult {
                knots: kv,
                max_error,
                reached_tolerance: true,
            });
        }
        if kv.interior().len() >= params.max_interior {
            return Ok(KnotResult {
                knots: kv,
                max_error,
                reached_tolerance: false,
            });
        }
        // Candidates: local maxima of each example's error curve (a peak of `e_lij`
        // along the movement), largest first.
        let mut peaks: Vec<(f64, f64)> = errors
            .iter()
            .flat_map(|e| {
                (0..e.len()).filter_map(move |j| {
                    let left = j == 0 || e[j].0 >= e[j - 1].0;
                    let right = j + 1 == e.len() || e[j].0 >= e[j + 1].0;
                    (left && right).then_some(e[j])
                })
            })
            .collect();
        peaks.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.total_cmp(&b.1)));
        // The largest peak becomes a knot if it keeps `min_gap` from every knot
        // (the ends included); otherwise its knot span is bisected, if that span is
        // at least 2 · min_gap long; otherwise the next peak is tried.
        let distinct: Vec<f64> = {
            let mut k = kv.knots().to_vec();
            k.dedup();
            k
        };
        let choice = peaks.iter().find_map(|&(_, s)| {
            let i = distinct
                .partition_point(|&k| k <= s)
                .clamp(1, distinct.len() - 1);
            let (a, b) = (distinct[i - 1], distinct[i]);
            if s - a >= params.min_gap && b - s >= params.min_gap {
                Some(s)
            } else if b - a >= 2.0 * params.min_gap {
                Some(0.5 * (a + b))
            } else {
                None
            }
        });
        let Some(s) = choice else {
            return Ok(KnotResult {
                knots: kv,
                max_error,
                reached_tolerance: false,
            });
        };
        kv = kv.with_knot(s)?;
    }
}
