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
//! tiny within a short distance of `k`, so a knot next to an existing knot — or next to
//! a clamped end, where least-squares fits have their largest errors — adds almost no
//! freedom where the error is. Two rules prevent it: (1) only *local maxima* of each
//! example's error curve are candidates (the paper's "point of maximum error", read as
//! a peak of `e_lij` along the movement), and (2) candidates closer than
//! [`KnotParams::min_gap`] to an interior knot or than [`KnotParams::end_gap`] to
//! either end are skipped; the largest admissible peak is inserted. Default gap: 0.05
//! of the movement both between knots and from the ends (15-35 ms of a 0.3-0.7 s throw,
//! 7-17 samples at 500 Hz, so every span keeps data — Schoenberg-Whitney). Measured on
//! a smooth test family (`tests/lwr.rs`): with gaps of 0.01-0.02 the largest errors sit
//! in the excluded end zones and the knots crawl inwards in steps of exactly the gap,
//! stalling near 2.5e-4 after 20 knots; with 0.05 the error falls below 1e-5 in about a
//! dozen knots.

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
    /// Minimum distance (normalised time) between a new knot and existing interior knots.
    pub min_gap: f64,
    /// Minimum distance (normalised time) between a new knot and the ends 0 and 1.
    pub end_gap: f64,
}

impl Default for KnotParams {
    fn default() -> Self {
        KnotParams {
            degree: 5,
            tolerance: 1e-4,
            max_interior: 40,
            min_gap: 0.05,
            end_gap: 0.05,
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
    for (name, value) in [("min_gap", params.min_gap), ("end_gap", params.end_gap)] {
        if !(value.is_finite() && value > 0.0 && value < 0.5) {
            return Err(Error::InvalidParameter {
                name,
                value,
                reason: "must lie in (0, 0.5)",
            });
        }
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
        // The admissible sample of largest error: away from existing knots by min_gap.
        let interior = kv.interior();
        let admissible = |s: f64| {
            s >= params.end_gap
                && s <= 1.0 - params.end_gap
                && interior.iter().all(|k| (k - s).abs() >= params.min_gap)
        };
        // Only local maxima of an example's error curve are candidates: the shoulder of
        // a peak that sits inside an excluded zone is not a peak itself, so the
        // extraction cannot crawl along it.
        let candidate = errors
            .iter()
            .flat_map(|e| {
                (0..e.len()).filter_map(move |j| {
                    let left = j == 0 || e[j].0 >= e[j - 1].0;
                    let right = j + 1 == e.len() || e[j].0 >= e[j + 1].0;
                    (left && right).then_some(e[j])
                })
            })
            .filter(|(_, s)| admissible(*s))
            .fold(None::<(f64, f64)>, |best, (e2, s)| match best {
                Some((be, bs)) if be > e2 || (be == e2 && bs <= s) => Some((be, bs)),
                _ => Some((e2, s)),
            });
        let Some((_, s)) = candidate else {
            return Ok(KnotResult {
                knots: kv,
                max_error,
                reached_tolerance: false,
            });
        };
        kv = kv.with_knot(s)?;
    }
}
