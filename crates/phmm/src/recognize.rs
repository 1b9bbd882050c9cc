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
//! (paper 03's recursive left/right choice).
//!
//! Each stage starts from the best point of a coarse 3 × 3 scan of its cell and climbs
//! within `[-ε, 1+ε]²` of the cell by projected quasi-Newton ascent (BFGS on the
//! analytic gradient of [`AffineFamily`], Armijo backtracking, coordinates at a bound
//! whose gradient points outward held fixed). The first levels inflate every covariance
//! (paper 02 §5.3: the likelihood peak can be very sharp) by `inflation^(1 - l/L)`,
//! `l = 0..L`, a few iterations each; the last level climbs the true likelihood to
//! convergence (the outer stage of a grid with more cells only to 100× the tolerance:
//! it just picks the cell). The margin `ε` applies only to the grid's outer edges: a
//! cell's edge shared with a neighbour is a bound of its climb, since beyond it the
//! neighbour's own bilinear model holds (the one [`ExemplarGrid::model_at`] gives).
//! A climb that ends on such an edge continues in the neighbour (the diagonal one at
//! a corner), and keeps the move while the likelihood grows (each cell once); the
//! reported likelihood is thus always that of `model_at(u, v)`.
//! Models that an [`AffineFamily`] cannot represent (full covariances)
//! are interpolated explicitly and climbed on central-difference gradients. The
//! movement type is the grid (class) with the largest maximised likelihood.

use crate::error::{Error, Result};
use crate::hmm::{AffineFamily, Hmm, Workspace};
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
    /// Covariance inflation factor of the coarse scan and the first level.
    pub inflation: f64,
    /// Levels with inflated covariances (the factor decays geometrically to 1).
    pub inflation_iterations: usize,
    /// Quasi-Newton iterations per inflated level.
    pub inflated_steps: usize,
    /// Quasi-Newton iterations of the final (uninflated) level per stage.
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
            inflated_steps: 3,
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
    /// Likelihood evaluations spent (one with its gradient counts as one).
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

    /// The objective of one cell: the fast in-place family where it applies.
    fn objective(&self, c: Cell) -> Objective<'_> {
        let m = [
            self.model(c.iu0, c.iv0),
            self.model(c.iu1, c.iv0),
            self.model(c.iu0, c.iv1),
            self.model(c.iu1, c.iv1),
        ];
        match AffineFamily::new(&m) {
            Ok(f) => Objective::Family(Box::new(f)),
            Err(_) => Objective::Explicit {
                grid: self,
                cell: c,
            },
        }
    }

    /// Maximises `ln P(X | λ^{uv})` over one cell (local coordinates).
    /// `tol` is the final level's step tolerance.
    fn climb(
        &self,
        c: Cell,
        seq: &[f64],
        p: &RecogParams,
        tol: f64,
        ws: &mut Workspace,
        evals: &mut usize,
    ) -> Result<(f64, f64, f64)> {
        let mut obj = self.objective(c);
        // The margin `ε` only where the cell's side is the grid's: inside the grid the
        // neighbouring cell's own model continues beyond the shared edge.
        let (nu, nv) = (self.us.len(), self.vs.len());
        let lo = [
            if c.iu0 == 0 { -p.eps } else { 0.0 },
            if c.iv0 == 0 { -p.eps } else { 0.0 },
        ];
        let hi = [
            if c.iu1 + 1 == nu { 1.0 + p.eps } else { 1.0 },
            if c.iv1 + 1 == nv { 1.0 + p.eps } else { 1.0 },
        ];
        // Coarse start: the best of a 3 × 3 scan with inflated covariances.
        let mut x = [0.5, 0.5];
        let mut best = f64::NEG_INFINITY;
        for a in [0.0, 0.5, 1.0] {
            for b in [0.0, 0.5, 1.0] {
                *evals += 1;
                let l = obj.value(a, b, p.inflation, seq, ws)?;
                if l > best {
                    (x, best) = ([a, b], l);
                }
            }
        }
        let levels = p.inflation_iterations;
        for level in 0..=levels {
            let (infl, iters, tol) = if level < levels {
                let e = 1.0 - level as f64 / levels as f64;
                (p.inflation.powf(e), p.inflated_steps, 10.0 * p.tolerance)
            } else {
                (1.0, p.max_iterations, tol)
            };
            x = ascend(&mut obj, x, infl, iters, tol, (lo, hi), seq, ws, evals)?;
        }
        *evals += 1;
        let l = obj.value(x[0], x[1], 1.0, seq, ws)?;
        Ok((x[0], x[1], l))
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
        let refine = nu > 2 || nv > 2;
        // The outer stage only has to pick the cell when a refinement follows.
        let outer_tol = if refine {
            (100.0 * params.tolerance).min(0.01)
        } else {
            params.tolerance
        };
        let (s, t, mut l) = self.climb(outer, seq, params, outer_tol, &mut ws, &mut evals)?;
        let (mut u, mut v) = self.global(outer, s, t);
        if refine {
            let (iu, iv) = self.cell_of(u, v);
            let mut cell = Cell::new(iu, iv, iu + 1, iv + 1);
            let (s2, t2, l2) =
                self.climb(cell, seq, params, params.tolerance, &mut ws, &mut evals)?;
            (u, v) = self.global(cell, s2, t2);
            l = l2;
            // A climb that ends on an edge shared with a neighbouring cell continues
            // there while the likelihood grows (module docs).
            let mut visited = vec![cell];
            let (mut s, mut t) = (s2, t2);
            loop {
                let step = |x: f64, i0: usize, i1: usize, n: usize| -> isize {
                    if x <= 0.0 && i0 > 0 {
                        -1
                    } else if x >= 1.0 && i1 + 1 < n {
                        1
                    } else {
                        0
                    }
                };
                let (du, dv) = (
                    step(s, cell.iu0, cell.iu1, nu),
                    step(t, cell.iv0, cell.iv1, nv),
                );
                if (du, dv) == (0, 0) {
                    break;
                }
                let (iu, iv) = (
                    cell.iu0.saturating_add_signed(du),
                    cell.iv0.saturating_add_signed(dv),
                );
                let next = Cell::new(iu, iv, iu + 1, iv + 1);
                if visited.contains(&next) {
                    break;
                }
                visited.push(next);
                let (s3, t3, l3) =
                    self.climb(next, seq, params, params.tolerance, &mut ws, &mut evals)?;
                if !(l3 > l) {
                    break;
                }
                (cell, s, t, l) = (next, s3, t3, l3);
                (u, v) = self.global(cell, s, t);
            }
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

/// `ln P(X | λ(s, t))` of one cell, impossible sequences mapping to `-∞`.
enum Objective<'a> {
    /// In place, with analytic gradients.
    Family(Box<AffineFamily>),
    /// Explicit interpolation, central-difference gradients.
    Explicit { grid: &'a ExemplarGrid, cell: Cell },
}

fn possible(r: Result<f64>) -> Result<f64> {
    match r {
        Err(Error::ImpossibleSequence { .. }) => Ok(f64::NEG_INFINITY),
        r => r,
    }
}

impl Objective<'_> {
    fn value(&mut self, s: f64, t: f64, infl: f64, seq: &[f64], ws: &mut Workspace) -> Result<f64> {
        possible(match self {
            Objective::Family(f) => f.log_likelihood(&bilinear_weights(s, t), infl, seq, ws),
            Objective::Explicit { grid, cell } => grid
                .cell_model(*cell, s, t, infl)
                .and_then(|m| m.log_likelihood(seq, ws)),
        })
    }

    /// The value and `(∂/∂s, ∂/∂t)`; a zero gradient where the value is `-∞`.
    fn value_grad(
        &mut self,
        s: f64,
        t: f64,
        infl: f64,
        seq: &[f64],
        ws: &mut Workspace,
    ) -> Result<(f64, [f64; 2])> {
        match self {
            Objective::Family(f) => {
                // ∂w/∂s and ∂w/∂t of the bilinear weights.
                let dirs = [-(1.0 - t), 1.0 - t, -t, t, -(1.0 - s), -s, 1.0 - s, s];
                let mut g = [0.0; 2];
                let w = bilinear_weights(s, t);
                let v = possible(f.log_likelihood_gradient(&w, &dirs, infl, seq, ws, &mut g))?;
                Ok((v, if v.is_finite() { g } else { [0.0; 2] }))
            }
            Objective::Explicit { .. } => {
                let h = 1e-4;
                let v = self.value(s, t, infl, seq, ws)?;
                let gs = (self.value(s + h, t, infl, seq, ws)?
                    - self.value(s - h, t, infl, seq, ws)?)
                    / (2.0 * h);
                let gt = (self.value(s, t + h, infl, seq, ws)?
                    - self.value(s, t - h, infl, seq, ws)?)
                    / (2.0 * h);
                let g = [gs, gt];
                Ok((
                    v,
                    if g.iter().all(|x| x.is_finite()) {
                        g
                    } else {
                        [0.0; 2]
                    },
                ))
            }
        }
    }
}

/// Projected BFGS ascent of `obj` from `x` inside the box `[lo₀, hi₀] × [lo₁, hi₁]`
/// (module docs): at most `iters` iterations, stopping when a step moves less than
/// `tol`.
#[allow(clippy::too_many_arguments)]
fn ascend(
    obj: &mut Objective<'_>,
    mut x: [f64; 2],
    infl: f64,
    iters: usize,
    tol: f64,
    (lo, hi): ([f64; 2], [f64; 2]),
    seq: &[f64],
    ws: &mut Workspace,
    evals: &mut usize,
) -> Result<[f64; 2]> {
    /// Length of the first step (cell units), before curvature is known.
    const FIRST_STEP: f64 = 0.1;
    *evals += 1;
    let (mut f, mut g) = obj.value_grad(x[0], x[1], infl, seq, ws)?;
    if !f.is_finite() {
        return Ok(x);
    }
    // Inverse Hessian of -f (row-major 2 × 2); `None` until the first step.
    let mut h: Option<[f64; 4]> = None;
    for _ in 0..iters {
        // Coordinates at a bound with the gradient pointing outward stay there.
        let free =
            [0, 1].map(|i| !((x[i] <= lo[i] && g[i] < 0.0) || (x[i] >= hi[i] && g[i] > 0.0)));
        let gm = [0, 1].map(|i| if free[i] { g[i] } else { 0.0 });
        let gnorm = gm[0].hypot(gm[1]);
        if !(gnorm > 0.0) {
            break;
        }
        let mut d = match h {
            Some(m) => [m[0] * gm[0] + m[1] * gm[1], m[2] * gm[0] + m[3] * gm[1]],
            None => [FIRST_STEP * gm[0] / gnorm, FIRST_STEP * gm[1] / gnorm],
        };
        for i in 0..2 {
            if !free[i] {
                d[i] = 0.0;
            }
        }
        if !(d[0] * gm[0] + d[1] * gm[1] > 0.0) {
            // Not an ascent direction: restart from the scaled gradient.
            h = None;
            d = [FIRST_STEP * gm[0] / gnorm, FIRST_STEP * gm[1] / gnorm];
        }
        // Armijo backtracking on the projected step.
        let mut alpha = 1.0;
        let mut accepted = None;
        while alpha * d[0].hypot(d[1]) >= 0.1 * tol {
            let xn = [0, 1].map(|i| (x[i] + alpha * d[i]).clamp(lo[i], hi[i]));
            let step = [xn[0] - x[0], xn[1] - x[1]];
            *evals += 1;
            let (fnew, gnew) = obj.value_grad(xn[0], xn[1], infl, seq, ws)?;
            if fnew >= f + 1e-4 * (g[0] * step[0] + g[1] * step[1]) && fnew > f - 1e-12 * f.abs() {
                accepted = Some((xn, step, fnew, gnew));
                break;
            }
            alpha *= 0.5;
        }
        let Some((xn, step, fnew, gnew)) = accepted else {
            break;
        };
        // BFGS update of the inverse Hessian of -f: y = ∇(-f)_new - ∇(-f)_old.
        let y = [g[0] - gnew[0], g[1] - gnew[1]];
        let sy = step[0] * y[0] + step[1] * y[1];
        if sy > 1e-12 * step[0].hypot(step[1]) * y[0].hypot(y[1]) {
            let m = h.unwrap_or_else(|| {
                let c = sy / (y[0] * y[0] + y[1] * y[1]);
                [c, 0.0, 0.0, c]
            });
            let rho = 1.0 / sy;
            // H' = (I - ρ s yᵀ) H (I - ρ y sᵀ) + ρ s sᵀ.
            let a = [
                1.0 - rho * step[0] * y[0],
                -rho * step[0] * y[1],
                -rho * step[1] * y[0],
                1.0 - rho * step[1] * y[1],
            ];
            let ah = [
                a[0] * m[0] + a[1] * m[2],
                a[0] * m[1] + a[1] * m[3],
                a[2] * m[0] + a[3] * m[2],
                a[2] * m[1] + a[3] * m[3],
            ];
            // (A H) Aᵀ, Aᵀ = I - ρ y sᵀ.
            h = Some([
                ah[0] * a[0] + ah[1] * a[1] + rho * step[0] * step[0],
                ah[0] * a[2] + ah[1] * a[3] + rho * step[0] * step[1],
                ah[2] * a[0] + ah[3] * a[1] + rho * step[1] * step[0],
                ah[2] * a[2] + ah[3] * a[3] + rho * step[1] * step[1],
            ]);
        }
        let moved = step[0].hypot(step[1]);
        (x, f, g) = (xn, fnew, gnew);
        if moved < tol {
            break;
        }
    }
    Ok(x)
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
