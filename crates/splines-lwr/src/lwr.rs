//! Synthesis of new movements by locally weighted regression (paper 01, Sec. III-B).
//!
//! For a goal `q`, every example `i` gets the weight `wᵢ = W(‖q - qᵢ‖ / aᵢ)` with the
//! tricube kernel `W(d) = (1 - |d|³)³` for `|d| < 1` (eq. 9), the weighted distance of
//! eq. 7 and, by default, `aᵢ = 2 minⱼ ‖qᵢ - qⱼ‖` (eq. 8). The movement's B-spline
//! coefficients `b` then minimise (eq. 6)
//!
//! ```text
//! C(q) = Σᵢ wᵢ Σⱼ ‖Σₖ bₖ Bₖ(sᵢⱼ) - pᵢⱼ‖²
//!        (+ velocity rows ‖Σₖ bₖ Bₖ'(sᵢⱼ)/Tᵢ - vᵢⱼ‖² and acceleration rows
//!           ‖Σₖ bₖ Bₖ''(sᵢⱼ)/Tᵢ² - aᵢⱼ‖², footnote 3)
//! ```
//!
//! Only the weights depend on `q`, so each example's normal-equation block
//! `Aᵢ = Σⱼ B(sᵢⱼ) B(sᵢⱼ)ᵀ` (banded: B-splines have local support) and right-hand side
//! `rᵢ = Σⱼ B(sᵢⱼ) pᵢⱼᵀ` are computed once at training; a query sums the blocks of the
//! examples with non-zero weight and solves one small banded SPD system shared by all
//! coordinates: `(Σ wᵢ Aᵢ) b = Σ wᵢ rᵢ`.
//!
//! Beyond the paper, [`Method::LocallyLinear`] fits a locally *linear* model
//! `b(q') = b₀ + B₁ (q' - q)` with the same weights (Atkeson, Moore & Schaal 1997) and
//! returns `b₀`, which removes the first-order bias of the locally constant fit where
//! the movements change with the goal. Its normal matrix is
//! `Σᵢ wᵢ (zᵢ zᵢᵀ ⊗ Aᵢ)` with `zᵢ = [1; qᵢ - q]`, again built from the precomputed
//! blocks; unknowns are ordered basis by basis, so it stays banded. A small ridge on the
//! slopes keeps it solvable where the active examples do not span every goal direction
//! (edges, 1-D libraries). [`Method::Blend`] is the computer-graphics baseline of eq. 5:
//! the examples' own spline coefficients blended with the normalised weights.

use crate::banded::{BandedCholesky, BandedSpd};
use crate::bspline::{accumulate_rows, BSpline, KnotVector, RowBlock};
use crate::error::{Error, Result};
use crate::retiming::GoalSpline;
use serde::{Deserialize, Serialize};

/// One example movement of the library.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Example {
    /// The goal it attains (`qᵢ ∈ ℝᵐ`, e.g. the basket position).
    pub goal: Vec<f64>,
    /// Sample times (s), from 0 to the duration.
    pub times: Vec<f64>,
    /// Positions, row-major `samples × dim` (joint angles or Cartesian coordinates).
    pub positions: Vec<f64>,
    /// Velocities (units per second), same layout, used when the library is trained
    /// with velocity rows.
    pub velocities: Option<Vec<f64>>,
    /// Accelerations (units per second²), same layout, used when the library is
    /// trained with acceleration rows.
    #[serde(default)]
    pub accelerations: Option<Vec<f64>>,
    /// Times (s) of task events (e.g. the ball release), each fitted as a function of
    /// the goal like the duration; every example must list the same number.
    pub events: Vec<f64>,
}

impl Example {
    /// Duration `Tᵢ` (s): the last sample time.
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }
}

/// Training settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LwrParams {
    /// `aᵢ = width_factor · minⱼ ‖qᵢ - qⱼ‖` (eq. 8 uses 2).
    pub width_factor: f64,
    /// Weight of the velocity rows (`None`: positions only, as Tab. II; `Some(1.0)`:
    /// positions and velocities, as Tab. I). The rows compare velocities in units per
    /// second with positions in units, so `1.0` weighs a 1 rad/s velocity residual like
    /// a 1 rad position residual (the paper's unweighted criterion).
    pub velocity_weight: Option<f64>,
    /// Weight of the acceleration rows (`None`: not used).
    #[serde(default)]
    pub acceleration_weight: Option<f64>,
    /// Ridge on the slope coefficients of the locally linear fit, relative to the
    /// diagonal of the weighted normal matrix.
    pub slope_ridge: f64,
}

impl Default for LwrParams {
    fn default() -> Self {
        LwrParams {
            width_factor: 2.0,
            velocity_weight: None,
            acceleration_weight: None,
            slope_ridge: 1e-6,
        }
    }
}

/// How a query combines the examples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// Eq. 6: one coefficient set fitted to the weighted neighbours (the paper).
    LocallyConstant,
    /// Locally linear regression, `b₀ + B₁ (q' - q)`, returning `b₀`.
    LocallyLinear,
    /// Eq. 5: blend of the examples' own spline coefficients.
    Blend,
}

/// A synthesized movement: the spline on normalised time `[0, 1]` and its clock.
#[derive(Debug, Clone, PartialEq)]
pub struct Synthesis {
    /// Spline on `[0, 1]` (coefficients `b(q)`).
    pub spline: BSpline,
    /// Duration `T = f_t(q)` (s), eq. 11.
    pub duration: f64,
    /// Event times (s) from their goal functions.
    pub events: Vec<f64>,
}

impl Synthesis {
    /// The movement on real time `[0, T]`: same coefficients on knots scaled by `T`
    /// (eq. 12).
    pub fn retimed(&self) -> Result<BSpline> {
        self.spline.retimed(self.duration)
    }
}

/// Per-query scratch buffers, so queries allocate only their result.
#[derive(Debug, Clone)]
pub struct Workspace {
    weights: Vec<f64>,
    ata: BandedSpd,
    chol: BandedCholesky,
    rhs: Vec<f64>,
    ll_ata: BandedSpd,
    ll_chol: BandedCholesky,
    ll_rhs: Vec<f64>,
    z: Vec<f64>,
}

/// A trained library of example movements. Deserialisation re-validates every size.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "LibraryData")]
pub struct Library {
    knots: KnotVector,
    dim: usize,
    goal_dim: usize,
    goals: Vec<Vec<f64>>,
    widths: Vec<f64>,
    durations: Vec<f64>,
    blocks: Vec<BandedSpd>,
    rhs: Vec<Vec<f64>>,
    own: Vec<Vec<f64>>,
    timing: GoalSpline,
    events: Vec<GoalSpline>,
    params: LwrParams,
}

/// The serialised form of a [`Library`], checked by `TryFrom` on load.
#[derive(Deserialize)]
struct LibraryData {
    knots: KnotVector,
    dim: usize,
    goal_dim: usize,
    goals: Vec<Vec<f64>>,
    widths: Vec<f64>,
    durations: Vec<f64>,
    blocks: Vec<BandedSpd>,
    rhs: Vec<Vec<f64>>,
    own: Vec<Vec<f64>>,
    timing: GoalSpline,
    events: Vec<GoalSpline>,
    params: LwrParams,
}

impl TryFrom<LibraryData> for Library {
    type Error = Error;
    fn try_from(d: LibraryData) -> Result<Self> {
        let n = d.goals.len();
        let nb = d.knots.num_basis();
        let bad = |what: &'static str, expected: usize, got: usize| Error::DimensionMismatch {
            what,
            expected,
            got,
        };
        if n < 2 || d.dim == 0 || d.goal_dim == 0 {
            return Err(Error::Empty {
                what: "library (needs two examples and non-zero dimensions)",
            });
        }
        for (what, len) in [
            ("library widths", d.widths.len()),
            ("library durations", d.durations.len()),
            ("library blocks", d.blocks.len()),
            ("library right-hand sides", d.rhs.len()),
            ("library own coefficients", d.own.len()),
        ] {
            if len != n {
                return Err(bad(what, n, len));
            }
        }
        if let Some(g) = d.goals.iter().find(|g| g.len() != d.goal_dim) {
            return Err(bad("library goal dimension", d.goal_dim, g.len()));
        }
        if let Some(b) = d
            .blocks
            .iter()
            .find(|b| b.n() != nb || b.bandwidth() != d.knots.degree())
        {
            return Err(bad("library block size", nb, b.n()));
        }
        if let Some(r) = d.rhs.iter().chain(&d.own).find(|r| r.len() != nb * d.dim) {
            return Err(bad("library coefficient block", nb * d.dim, r.len()));
        }
        if let Some(w) = d
            .widths
            .iter()
            .chain(&d.durations)
            .find(|w| !(w.is_finite() && **w > 0.0))
        {
            return Err(Error::InvalidParameter {
                name: "width or duration",
                value: *w,
                reason: "kernel widths and durations must be finite and positive",
            });
        }
        if let Some(x) = d.goals.iter().flatten().find(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                what: "library goal",
                value: *x,
            });
        }
        if d.timing.goal_dim() != d.goal_dim || d.events.iter().any(|e| e.goal_dim() != d.goal_dim)
        {
            return Err(bad(
                "library timing function goal dimension",
                d.goal_dim,
                d.timing.goal_dim(),
            ));
        }
        Ok(Library {
            knots: d.knots,
            dim: d.dim,
            goal_dim: d.goal_dim,
            goals: d.goals,
            widths: d.widths,
            durations: d.durations,
            blocks: d.blocks,
            rhs: d.rhs,
            own: d.own,
            timing: d.timing,
            events: d.events,
            params: d.params,
        })
    }
}

/// Tricube kernel, eq. 9.
pub fn tricube(d: f64) -> f64 {
    let a = d.abs();
    if a < 1.0 {
        let t = 1.0 - a * a * a;
        t * t * t
    } else {
        0.0
    }
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

impl Library {
    /// Trains a library on common `knots` (on `[0, 1]`, see [`crate::knots`]).
    pub fn train(examples: &[Example], knots: KnotVector, params: LwrParams) -> Result<Self> {
        if examples.len() < 2 {
            return Err(Error::Empty {
                what: "library (needs at least two examples)",
            });
        }
        if !(params.width_factor.is_finite() && params.width_factor > 0.0) {
            return Err(Error::InvalidParameter {
                name: "width_factor",
                value: params.width_factor,
                reason: "must be finite and positive",
            });
        }
        if !(params.slope_ridge.is_finite() && params.slope_ridge >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "slope_ridge",
                value: params.slope_ridge,
                reason: "must be finite and non-negative",
            });
        }
        for (name, w) in [
            ("velocity_weight", params.velocity_weight),
            ("acceleration_weight", params.acceleration_weight),
        ] {
            if let Some(w) = w {
                if !(w.is_finite() && w > 0.0) {
                    return Err(Error::InvalidParameter {
                        name,
                        value: w,
                        reason: "must be finite and positive",
                    });
                }
            }
        }
        let goal_dim = examples[0].goal.len();
        let n_events = examples[0].events.len();
        let n_samples = examples[0].times.len().max(1);
        let dim = examples[0].positions.len() / n_samples;
        if goal_dim == 0 || dim == 0 {
            return Err(Error::Empty {
                what: "goal or movement dimension",
            });
        }
        let nb = knots.num_basis();
        let bw = knots.degree();
        let mut blocks = Vec::with_capacity(examples.len());
        let mut rhs = Vec::with_capacity(examples.len());
        let mut own = Vec::with_capacity(examples.len());
        for ex in examples {
            if ex.goal.len() != goal_dim {
                return Err(Error::DimensionMismatch {
                    what: "example goal dimension",
                    expected: goal_dim,
                    got: ex.goal.len(),
                });
            }
            if ex.events.len() != n_events {
                return Err(Error::DimensionMismatch {
                    what: "example event count",
                    expected: n_events,
                    got: ex.events.len(),
                });
            }
            let n = ex.times.len();
            if n < 2 || ex.positions.len() != n * dim {
                return Err(Error::DimensionMismatch {
                    what: "example positions (samples x dim)",
                    expected: n.max(2) * dim,
                    got: ex.positions.len(),
                });
            }
            if let Some(x) = ex
                .goal
                .iter()
                .chain(&ex.times)
                .chain(&ex.positions)
                .chain(&ex.events)
                .find(|x| !x.is_finite())
            {
                return Err(Error::NonFinite {
                    what: "example",
                    value: *x,
                });
            }
            let t_end = ex.duration();
            if !(t_end > 0.0) || ex.times[0] != 0.0 {
                return Err(Error::InvalidParameter {
                    name: "times",
                    value: ex.times[0],
                    reason: "sample times must start at 0 and end at a positive duration",
                });
            }
            if let Some(w) = ex.times.windows(2).find(|w| !(w[1] > w[0])) {
                return Err(Error::InvalidParameter {
                    name: "times",
                    value: w[1],
                    reason: "sample times must increase strictly",
                });
            }
            if let Some(e) = ex.events.iter().find(|e| !(**e >= 0.0 && **e <= t_end)) {
                return Err(Error::InvalidParameter {
                    name: "events",
                    value: *e,
                    reason: "event times must lie within the movement [0, T]",
                });
            }
            let s: Vec<f64> = ex
                .times
                .iter()
                .map(|t| (t / t_end).clamp(0.0, 1.0))
                .collect();
            let mut a = BandedSpd::new(nb, bw);
            let mut r = vec![0.0; nb * dim];
            // Position rows, then derivative rows (footnote 3: dʳ/dtʳ = Tᵢ⁻ʳ dʳ/dsʳ),
            // weighted by `velocity_weight` / `acceleration_weight`.
            let positions = RowBlock {
                params: &s,
                targets: &ex.positions,
                order: 0,
                scale: 1.0,
            };
            accumulate_rows(&knots, positions, dim, 1.0, &mut a, &mut r)?;
            let derivative_rows = [
                (
                    1,
                    params.velocity_weight,
                    ex.velocities.as_ref(),
                    "example velocities",
                ),
                (
                    2,
                    params.acceleration_weight,
                    ex.accelerations.as_ref(),
                    "example accelerations",
                ),
            ];
            for (order, weight, data, what) in derivative_rows {
                let Some(w) = weight else { continue };
                let v = data.ok_or(Error::Empty { what })?;
                if v.len() != n * dim {
                    return Err(Error::DimensionMismatch {
                        what,
                        expected: n * dim,
                        got: v.len(),
                    });
                }
                if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                    return Err(Error::NonFinite { what, value: *x });
                }
                let rows = RowBlock {
                    params: &s,
                    targets: v,
                    order,
                    scale: t_end.powi(-(order as i32)),
                };
                accumulate_rows(&knots, rows, dim, w, &mut a, &mut r)?;
            }
            // The example's own spline, from the same data (the eq. 5 baseline).
            let mut own_b = r.clone();
            a.cholesky()?.solve_rows_in_place(&mut own_b, dim)?;
            own.push(own_b);
            blocks.push(a);
            rhs.push(r);
        }
        let goals: Vec<Vec<f64>> = examples.iter().map(|e| e.goal.clone()).collect();
        let widths = goals
            .iter()
            .enumerate()
            .map(|(i, gi)| {
                let nearest = goals
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, gj)| distance(gi, gj))
                    .fold(f64::INFINITY, f64::min);
                if nearest > 0.0 && nearest.is_finite() {
                    Ok(params.width_factor * nearest)
                } else {
                    Err(Error::InvalidParameter {
                        name: "goal",
                        value: gi.first().copied().unwrap_or(f64::NAN),
                        reason: "two examples share the same goal; eq. 8 needs distinct goals",
                    })
                }
            })
            .collect::<Result<Vec<_>>>()?;
        let durations: Vec<f64> = examples.iter().map(Example::duration).collect();
        let timing = GoalSpline::fit_to_density(&goals, &durations)?;
        let events = (0..n_events)
            .map(|e| {
                let v: Vec<f64> = examples.iter().map(|x| x.events[e]).collect();
                GoalSpline::fit_to_density(&goals, &v)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Library {
            knots,
            dim,
            goal_dim,
            goals,
            widths,
            durations,
            blocks,
            rhs,
            own,
            timing,
            events,
            params,
        })
    }

    /// Number of examples.
    pub fn len(&self) -> usize {
        self.goals.len()
    }

    /// `true` when the library is empty (never: training needs two examples).
    pub fn is_empty(&self) -> bool {
        self.goals.is_empty()
    }

    /// Movement dimension (joints or Cartesian coordinates).
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Goal dimension `m`.
    pub fn goal_dim(&self) -> usize {
        self.goal_dim
    }

    /// The common knots.
    pub fn knots(&self) -> &KnotVector {
        &self.knots
    }

    /// The kernel widths `aᵢ` (eq. 8).
    pub fn widths(&self) -> &[f64] {
        &self.widths
    }

    /// The example goals.
    pub fn goals(&self) -> &[Vec<f64>] {
        &self.goals
    }

    /// The example durations `Tᵢ`.
    pub fn durations(&self) -> &[f64] {
        &self.durations
    }

    /// The fitted timing function `f_t` (eq. 10-11).
    pub fn timing(&self) -> &GoalSpline {
        &self.timing
    }

    /// The fitted event-time functions.
    pub fn event_functions(&self) -> &[GoalSpline] {
        &self.events
    }

    /// A scratch workspace for queries.
    pub fn workspace(&self) -> Workspace {
        let nb = self.knots.num_basis();
        let bw = self.knots.degree();
        let m1 = self.goal_dim + 1;
        let ll_bw = bw * m1 + self.goal_dim;
        Workspace {
            weights: vec![0.0; self.len()],
            ata: BandedSpd::new(nb, bw),
            chol: BandedCholesky::workspace(nb, bw),
            rhs: vec![0.0; nb * self.dim],
            ll_ata: BandedSpd::new(nb * m1, ll_bw),
            ll_chol: BandedCholesky::workspace(nb * m1, ll_bw),
            ll_rhs: vec![0.0; nb * m1 * self.dim],
            z: vec![0.0; m1],
        }
    }

    /// Kernel weights `wᵢ(q)` (eq. 7-9) into `out`; returns their sum.
    pub fn weights_into(&self, q: &[f64], out: &mut [f64]) -> Result<f64> {
        if q.len() != self.goal_dim {
            return Err(Error::DimensionMismatch {
                what: "query goal dimension",
                expected: self.goal_dim,
                got: q.len(),
            });
        }
        if let Some(x) = q.iter().find(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                what: "query goal",
                value: *x,
            });
        }
        if out.len() != self.len() {
            return Err(Error::DimensionMismatch {
                what: "weight buffer",
                expected: self.len(),
                got: out.len(),
            });
        }
        let mut sum = 0.0;
        for ((w, g), a) in out.iter_mut().zip(&self.goals).zip(&self.widths) {
            *w = tricube(distance(q, g) / a);
            sum += *w;
        }
        Ok(sum)
    }

    /// Synthesizes the movement for goal `q`.
    pub fn query(&self, q: &[f64], method: Method, ws: &mut Workspace) -> Result<Synthesis> {
        let nb = self.knots.num_basis();
        let m1 = self.goal_dim + 1;
        if ws.ata.n() != nb
            || ws.ata.bandwidth() != self.knots.degree()
            || ws.rhs.len() != nb * self.dim
            || ws.ll_ata.n() != nb * m1
            || ws.ll_rhs.len() != nb * m1 * self.dim
            || ws.z.len() != m1
        {
            return Err(Error::DimensionMismatch {
                what: "query workspace (made by another library)",
                expected: nb * self.dim,
                got: ws.rhs.len(),
            });
        }
        let mut weights = std::mem::take(&mut ws.weights);
        weights.resize(self.len(), 0.0);
        let total = self.weights_into(q, &mut weights);
        let result = total.and_then(|total| {
            if !(total > 0.0) {
                return Err(Error::OutsideSupport { query: q.to_vec() });
            }
            let coefficients = match method {
                Method::LocallyConstant => self.solve_constant(&weights, ws)?,
                Method::LocallyLinear => self.solve_linear(q, &weights, ws)?,
                Method::Blend => self.blend(&weights, total),
            };
            let spline = BSpline::new(self.knots.clone(), self.dim, coefficients)?;
            let duration = self.timing.eval(q)?;
            if !(duration > 0.0) {
                return Err(Error::InvalidParameter {
                    name: "duration",
                    value: duration,
                    reason: "the timing function gives a non-positive duration here",
                });
            }
            let events = self
                .events
                .iter()
                .map(|f| f.eval(q))
                .collect::<Result<Vec<_>>>()?;
            Ok(Synthesis {
                spline,
                duration,
                events,
            })
        });
        ws.weights = weights;
        result
    }

    /// Eq. 6: `(Σ wᵢ Aᵢ) b = Σ wᵢ rᵢ`.
    fn solve_constant(&self, weights: &[f64], ws: &mut Workspace) -> Result<Vec<f64>> {
        ws.ata.clear();
        ws.rhs.iter_mut().for_each(|x| *x = 0.0);
        for ((w, a), r) in weights.iter().zip(&self.blocks).zip(&self.rhs) {
            if *w > 0.0 {
                ws.ata.add_scaled(a, *w)?;
                for (x, y) in ws.rhs.iter_mut().zip(r) {
                    *x += w * y;
                }
            }
        }
        ws.chol.factor_from(&ws.ata)?;
        let mut b = ws.rhs.clone();
        ws.chol.solve_rows_in_place(&mut b, self.dim)?;
        Ok(b)
    }

    /// Locally linear regression around `q`, returning the intercept `b₀`.
    fn solve_linear(&self, q: &[f64], weights: &[f64], ws: &mut Workspace) -> Result<Vec<f64>> {
        let nb = self.knots.num_basis();
        let p = self.knots.degree();
        let m1 = self.goal_dim + 1;
        let dim = self.dim;
        ws.ll_ata.clear();
        ws.ll_rhs.iter_mut().for_each(|x| *x = 0.0);
        let z = &mut ws.z;
        for (i, &w) in weights.iter().enumerate() {
            if w <= 0.0 {
                continue;
            }
            z[0] = 1.0;
            for d in 0..self.goal_dim {
                z[d + 1] = self.goals[i][d] - q[d];
            }
            let a = &self.blocks[i];
            let r = &self.rhs[i];
            for k in 0..nb {
                for l in k.saturating_sub(p)..=k {
                    let akl = a.get(k, l);
                    if akl == 0.0 {
                        continue;
                    }
                    for c in 0..m1 {
                        let dmax = if k == l { c + 1 } else { m1 };
                        for d in 0..dmax {
                            ws.ll_ata.add(k * m1 + c, l * m1 + d, w * z[c] * z[d] * akl);
                        }
                    }
                }
                for (c, zc) in z.iter().enumerate() {
                    let row = (k * m1 + c) * dim;
                    for e in 0..dim {
                        ws.ll_rhs[row + e] += w * zc * r[k * dim + e];
                    }
                }
            }
        }
        // Ridge on the slopes, relative to the intercepts' diagonal.
        if self.params.slope_ridge > 0.0 {
            for k in 0..nb {
                let scale = ws.ll_ata.get(k * m1, k * m1).max(1e-300);
                for c in 1..m1 {
                    let i = k * m1 + c;
                    ws.ll_ata.add(i, i, self.params.slope_ridge * scale);
                }
            }
        }
        ws.ll_chol.factor_from(&ws.ll_ata)?;
        ws.ll_chol.solve_rows_in_place(&mut ws.ll_rhs, dim)?;
        let x = &ws.ll_rhs;
        Ok((0..nb)
            .flat_map(|k| x[k * m1 * dim..k * m1 * dim + dim].iter().copied())
            .collect())
    }

    /// Eq. 5: `Σ ŵᵢ bᵢ` with normalised weights.
    fn blend(&self, weights: &[f64], total: f64) -> Vec<f64> {
        let mut b = vec![0.0; self.own[0].len()];
        for (w, own) in weights.iter().zip(&self.own) {
            if *w > 0.0 {
                for (x, y) in b.iter_mut().zip(own) {
                    *x += w / total * y;
                }
            }
        }
        b
    }

    /// Saves the library as JSON.
    pub fn to_json(&self) -> Result<String> {
        Ok(serde_json::to_string(self)?)
    }

    /// Loads a library saved by [`Library::to_json`].
    pub fn from_json(json: &str) -> Result<Self> {
        Ok(serde_json::from_str(json)?)
    }
}
