//! Recognition of the parameter and the type of a movement (paper 02 §4.3, paper 03
//! §4.3).
//!
//! Exemplar models lie on a regular grid over the parameter `(u, v)`
//! ([`ExemplarGrid`]); a model for any parameter is the bilinear interpolation of the
//! four exemplars of its grid cell. For an observed sequence `X`, the parameter
//! maximises `f(u, v) = ln P(X | λ^{uv})` in two stages, as the papers do: first over
//! the model interpolated between the four *outer* exemplars (the grid's corners),
//! then over the grid cell that contains the first estimate — for a 3 × 3 grid the four
//! exemplars nearest to it (paper 02), for a 3 × 2 grid the left or right cell
//! (paper 03's recursive left/right choice). Each stage starts from the best point of a
//! coarse 3 × 3 scan of its cell and climbs by gradient ascent (central differences,
//! backtracking) within `[-ε, 1+ε]²` of the cell; the first iterations inflate every
//! covariance (paper 02 §5.3: the likelihood peak can be very sharp), then the factor
//! returns to 1. The movement type is the grid (class) with the largest maximised
//! likelihood.

use crate::error::{Error, Result};
use crate::hmm::{Hmm, Workspace};
use crate::interp::{bilinear_weights, interpolate};
use oac_core::Gaussian;
use serde::{Deserialize, Serialize};

/// Aligned exemplar models on a regular `nu × nv` grid of parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExemplarGrid {
    us: Vec<f64>,
    vs: Vec<f64>,
    /// `models[iv * nu + iu]` sits at `(us[iu], vs[iv])`.
    models: Vec<Hmm>,
}

/// Recognition settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecogParams {
    /// Allowed extrapolation beyond a cell, in cell units (`φ ∈ [-ε, 1+ε]²`).
    pub eps: f64,
    /// Covariance inflation factor of the first iterations.
    pub inflation: f64,
    /// Iterations with inflated covariances (the factor decays geometrically to 1).
    pub inflation_iterations: usize,
    /// Gradient-ascent iterations per stage.
    pub max_iterations: usize,
    /// Stop when a step moves less than this (cell units).
    pub tolerance: f64,
}

impl Default for RecogParams {
    fn default() -> Self {
        RecogParams {
            eps: 0.1,
            inflation: 4.0,
            inflation_iterations: 3,
            max_iterations: 30,
            tolerance: 1e-4,
        }
    }
}

/// A recovered parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Recognition {
    /// Parameter `u`.
    pub u: f64,
    /// Parameter `v`.
    pub v: f64,
    /// `ln P(X | λ^{uv})` at the estimate (covariances not inflated).
    pub log_likelihood: f64,
    /// Log-likelihood evaluations spent.
    pub evaluations: usize,
}

fn increasing(name: &'static str, xs: &[f64]) -> Result<()> {
    if xs.len() < 2 {
        return Err(Error::InvalidParameter {
            name,
            value: xs.len() as f64,
            reason: "a grid needs at least two coordinates per axis",
        });
    }
    if let Some(w) = xs
        .windows(2)
        .find(|w| !(w[1] > w[0]) || !w[0].is_finite() || !w[1].is_finite())
    {
        return Err(Error::InvalidParameter {
            name,
            value: w[1],
            reason: "grid coordinates must be finite and strictly increasing",
        });
    }
    Ok(())
}

impl ExemplarGrid {
    /// A grid of exemplars: `models[iv * us.len() + iu]` at `(us[iu], vs[iv])`.
    pub fn new(us: Vec<f64>, vs: Vec<f64>, models: Vec<Hmm>) -> Result<Self> {
        increasing("us", &us)?;
        increasing("vs", &vs)?;
        if models.len() != us.len() * vs.len() {
            return Err(Error::DimensionMismatch {
                what: "exemplar models vs. grid size",
                expected: us.len() * vs.len(),
                got: models.len(),
            });
        }
        // Alignment is checked by interpolating once.
        let refs: Vec<&Hmm> = models.iter().collect();
        let w = vec![1.0 / refs.len() as f64; refs.len()];
        interpolate(&refs, &w)?;
        Ok(ExemplarGrid { us, vs, models })
    }

    /// The grid coordinates `(us, vs)`.
    pub fn axes(&self) -> (&[f64], &[f64]) {
        (&self.us, &self.vs)
    }

    /// The exemplar models.
    pub fn models(&self) -> &[Hmm] {
        &self.models
    }

    fn model(&self, iu: usize, iv: usize) -> &Hmm {
        &self.models[iv * self.us.len() + iu]
    }

    /// The cell `(iu, iv)` (lower-left corner indices) containing `(u, v)`, clamped
    /// to the grid.
    fn cell_of(&self, u: f64, v: f64) -> (usize, usize) {
        let find = |xs: &[f64], x: f64| xs.partition_point(|&c| c <= x).clamp(1, xs.len() - 1) - 1;
        (find(&self.us, u), find(&self.vs, v))
    }

    /// The bilinear model of the cell with corner exemplars `(iu0, iv0)`–`(iu1, iv1)` at
    /// local coordinates `(s, t)`, covariances scaled by `inflation`.
    fn cell_model(&self, c: Cell, s: f64, t: f64, inflation: f64) -> Result<Hmm> {
        let m = [
            self.model(c.iu0, c.iv0),
            self.model(c.iu1, c.iv0),
            self.model(c.iu0, c.iv1),
            self.model(c.iu1, c.iv1),
        ];
        let hmm = interpolate(&m, &bilinear_weights(s, t))?;
        if inflation == 1.0 {
            return Ok(hmm);
        }
        let inflated = hmm
            .emissions()
            .iter()
            .map(|g| {
                if g.is_diagonal() {
                    Gaussian::diagonal(g.mean().clone(), g.covariance().diagonal() * inflation)
                } else {
                    Gaussian::new(g.mean().clone(), g.covariance() * inflation)
                }
            })
            .collect::<std::result::Result<Vec<_>, _>>()?;
        hmm.with_emissions(inflated)
    }

    /// The interpolated model at `(u, v)` (bilinear in the cell containing it; outside
    /// the grid, linear extrapolation from the nearest cell).
    pub fn model_at(&self, u: f64, v: f64) -> Result<Hmm> {
        if !(u.is_finite() && v.is_finite()) {
            return Err(Error::NonFinite {
                what: "parameter",
                value: if u.is_finite() { v } else { u },
            });
        }
        let (iu, iv) = self.cell_of(u, v);
        let c = Cell::new(iu, iv, iu + 1, iv + 1);
        let (s, t) = self.local(c, u, v);
        self.cell_model(c, s, t, 1.0)
    }

    fn local(&self, c: Cell, u: f64, v: f64) -> (f64, f64) {
        (
            (u - self.us[c.iu0]) / (self.us[c.iu1] - self.us[c.iu0]),
            (v - self.vs[c.iv0]) / (self.vs[c.iv1] - self.vs[c.iv0]),
        )
    }

    fn global(&self, c: Cell, s: f64, t: f64) -> (f64, f64) {
        (
            self.us[c.iu0] + s * (self.us[c.iu1] - self.us[c.iu0]),
            self.vs[c.iv0] + t * (self.vs[c.iv1] - self.vs[c.iv0]),
        )
    }

    /// Maximises `ln P(X | λ^{uv})` over one cell (local coordinates).
    fn climb(
        &self,
        c: Cell,
        seq: &[f64],
        p: &RecogParams,
        ws: &mut Workspace,
        evals: &mut usize,
    ) -> Result<(f64, f64, f64)> {
        let lo = -p.eps;
        let hi = 1.0 + p.eps;
        let mut f = |s: f64, t: f64, infl: f64, ws: &mut Workspace| -> Result<f64> {
            *evals += 1;
            let m = self.cell_model(c, s.clamp(lo, hi), t.clamp(lo, hi), infl)?;
            match m.log_likelihood(seq, ws) {
                Ok(l) => Ok(l),
                Err(Error::ImpossibleSequence { .. }) => Ok(f64::NEG_INFINITY),
                Err(e) => Err(e),
            }
        };
        // Coarse start: the best of a 3 × 3 scan with inflated covariances.
        let (mut s, mut t, mut best) = (0.5, 0.5, f64::NEG_INFINITY);
        for a in [0.0, 0.5, 1.0] {
            for b in [0.0, 0.5, 1.0] {
                let l = f(a, b, p.inflation, ws)?;
                if l > best {
                    (s, t, best) = (a, b, l);
                }
            }
        }
        let mut step = 0.25;
        for it in 0..p.max_iterations {
            let infl = if it < p.inflation_iterations {
                p.inflation
                    .powf(1.0 - it as f64 / p.inflation_iterations as f64)
            } else {
                1.0
            };
            let fc = f(s, t, infl, ws)?;
            let h = 1e-4;
            let gs = (f(s + h, t, infl, ws)? - f(s - h, t, infl, ws)?) / (2.0 * h);
            let gt = (f(s, t + h, infl, ws)? - f(s, t - h, infl, ws)?) / (2.0 * h);
            let norm = gs.hypot(gt);
            if !(norm > 0.0) || !norm.is_finite() {
                break;
            }
            // Backtracking along the normalised gradient.
            let mut moved = false;
            let mut a = step;
            while a >= p.tolerance {
                let (ns, nt) = (
                    (s + a * gs / norm).clamp(lo, hi),
                    (t + a * gt / norm).clamp(lo, hi),
                );
                if f(ns, nt, infl, ws)? > fc {
                    let d = (ns - s).hypot(nt - t);
                    (s, t) = (ns, nt);
                    step = (2.0 * a).min(0.5);
                    moved = d >= p.tolerance;
                    break;
                }
                a *= 0.5;
            }
            if !moved && it >= p.inflation_iterations {
                break;
            }
        }
        let l = f(s, t, 1.0, ws)?;
        Ok((s, t, l))
    }

    /// Recovers the parameter of `seq` (module docs).
    pub fn recognise(&self, seq: &[f64], params: &RecogParams) -> Result<Recognition> {
        if !(params.eps.is_finite()
            && params.eps >= 0.0
            && params.inflation >= 1.0
            && params.tolerance > 0.0)
        {
            return Err(Error::InvalidParameter {
                name: "recognition parameters",
                value: params.eps,
                reason: "need eps >= 0, inflation >= 1 and tolerance > 0",
            });
        }
        let mut ws = Workspace::new();
        let mut evals = 0;
        let (nu, nv) = (self.us.len(), self.vs.len());
        let outer = Cell::new(0, 0, nu - 1, nv - 1);
        let (s, t, mut l) = self.climb(outer, seq, params, &mut ws, &mut evals)?;
        let (mut u, mut v) = self.global(outer, s, t);
        if nu > 2 || nv > 2 {
            let (iu, iv) = self.cell_of(u, v);
            let cell = Cell::new(iu, iv, iu + 1, iv + 1);
            let (s2, t2, l2) = self.climb(cell, seq, params, &mut ws, &mut evals)?;
            (u, v) = self.global(cell, s2, t2);
            l = l2;
        }
        Ok(Recognition {
            u,
            v,
            log_likelihood: l,
            evaluations: evals,
        })
    }
}

/// Corner indices of a (possibly multi-cell) interpolation cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Cell {
    iu0: usize,
    iv0: usize,
    iu1: usize,
    iv1: usize,
}

impl Cell {
    fn new(iu0: usize, iv0: usize, iu1: usize, iv1: usize) -> Self {
        Cell { iu0, iv0, iu1, iv1 }
    }
}

/// Classification: the index of the grid (movement type) whose maximised likelihood is
/// largest, and every type's recognition.
pub fn classify(
    grids: &[&ExemplarGrid],
    seq: &[f64],
    params: &RecogParams,
) -> Result<(usize, Vec<Recognition>)> {
    if grids.is_empty() {
        return Err(Error::Empty {
            what: "movement types",
        });
    }
    let recs = grids
        .iter()
        .map(|g| g.recognise(seq, params))
        .collect::<Result<Vec<_>>>()?;
    let best = recs
        .iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |(bi, bl), (i, r)| {
            if r.log_likelihood > bl {
                (i, r.log_likelihood)
            } else {
                (bi, bl)
            }
        })
        .0;
    Ok((best, recs))
}
