//! Affine families of aligned HMMs, evaluated in place with analytic gradients.
//!
//! Recognition (paper 02 §4.3, paper 03 §4.3) maximises `ln P(X | λ(φ))` over the
//! parameter `φ` of an interpolated model `λ(φ) = Σₖ wₖ(φ) λₖ` (paper 03 eqs. 1-2).
//! Building that model as a fresh [`Hmm`] for every evaluation allocates and
//! re-derives everything; an [`AffineFamily`] instead keeps the exemplars' parameters
//! in flat arrays and one compiled model that it overwrites for each weight vector `w`
//! — means, variances (floored exactly as [`crate::interp::interpolate`] floors them)
//! and transition probabilities — so an evaluation allocates nothing and costs one
//! forward pass.
//!
//! It also returns the gradient along weight directions `∂w/∂φₚ` by the Fisher
//! identity `∂ ln P / ∂φ = E_{q | X}[∂ ln P(X, q | λ(φ)) / ∂φ]`: one forward-backward
//! pass gives the state posteriors `γₜ(i)` and expected transition counts `ξ`, and
//!
//! ```text
//! ∂ ln P/∂φ = Σₜ Σᵢ γₜ(i) Σⱼ [ rⱼ ∂μᵢⱼ/σ²ᵢⱼ + ½ (rⱼ²/σ²ᵢⱼ − 1) ∂σ²ᵢⱼ/σ²ᵢⱼ ]      (r = xₜ − μᵢ)
//!           + Σ_edges ξₑ ∂ ln aₑ + Σ_end γ_T(j) ∂ ln (final weight of j)
//! ```
//!
//! with `∂ ln aₑ` of the duration hazards `h = p(k)/S(k)`, `S(k) = Σ_{d ≥ k} p(d)`
//! (`∂ ln h = ∂p/p − ∂S/S`, `∂ ln (1−h) = ∂S(k+1)/S(k+1) − ∂S/S`) or of the stay
//! probabilities of the plain left-right form. Entries held at a bound (a floored
//! variance, a clipped probability) have derivative 0 there, as the clipped function
//! has.
//!
//! Families need diagonal covariances and one of the left-right transition forms
//! (with or without durations) — the form the exemplar PHMMs of both papers use.

use super::{
    backward_visit, build_graph, forward, prepare, EmissionEval, FastFactor, Graph, Hmm,
    Transitions, Workspace, LN_2PI,
};
use crate::error::{Error, Result};
use crate::interp::{check_affine_weights, SPD_FLOOR_FRACTION};

/// The transition parameters of the exemplars, as linear probabilities.
#[derive(Debug, Clone)]
enum FamilyTransitions {
    /// Stay probabilities, `K × (N-1)`.
    LeftRight { stay: Vec<f64> },
    /// Duration distributions, `K × N × L` with `L = d_max - d_min + 1`.
    Durations {
        d_min: usize,
        d_max: usize,
        pmf: Vec<f64>,
    },
}

/// An affine family `λ(w) = Σₖ wₖ λₖ` of aligned diagonal-Gaussian left-right HMMs
/// (module docs).
#[derive(Debug, Clone)]
pub struct AffineFamily {
    k: usize,
    n: usize,
    d: usize,
    /// `(k · N + i) · D + j`.
    means: Vec<f64>,
    vars: Vec<f64>,
    /// Per state: the variance floor of [`crate::interp::interpolate`].
    floor: Vec<f64>,
    trans: FamilyTransitions,
    /// The compiled current model (only `in_p`, `final_w` and the emissions are kept
    /// up to date; the family runs forward-backward only, never Viterbi).
    graph: Graph,
    evals: Vec<EmissionEval>,
    /// Current variances after floor and inflation, `N · D`.
    var_cur: Vec<f64>,
    /// Per direction `p`: `∂μ/σ²` and `½ ∂σ²/σ⁴` (`P · N · D`), `-½ Σⱼ ∂σ²/σ²`
    /// (`P · N`), `∂ ln p` per transition slot (`P · n_slots`).
    coef_a: Vec<f64>,
    coef_c: Vec<f64>,
    coef_k: Vec<f64>,
    dlnp: Vec<f64>,
    /// Per slot: the current probability.
    slot_p: Vec<f64>,
    /// Current unnormalised stay-length probabilities and their derivatives.
    pmf_cur: Vec<f64>,
    dpmf: Vec<f64>,
    surv: Vec<f64>,
    dsurv: Vec<f64>,
    gk: Vec<f64>,
}

fn unsupported(reason: &'static str) -> Error {
    Error::InvalidParameter {
        name: "affine family",
        value: 0.0,
        reason,
    }
}

impl AffineFamily {
    /// The family of `models` (aligned: same states, dimension and transition form,
    /// diagonal covariances, left-right transitions with or without durations).
    pub fn new(models: &[&Hmm]) -> Result<Self> {
        let first = *models.first().ok_or(Error::Empty {
            what: "exemplar models",
        })?;
        let (k, n, d) = (models.len(), first.n_states(), first.dim());
        let mut means = Vec::with_capacity(k * n * d);
        let mut vars = Vec::with_capacity(k * n * d);
        let mut floor = vec![f64::INFINITY; n];
        for m in models {
            if m.n_states() != n || m.dim() != d {
                return Err(Error::DimensionMismatch {
                    what: "states × dimension of the exemplar models",
                    expected: n * d,
                    got: m.n_states() * m.dim(),
                });
            }
            for (i, g) in m.emissions().iter().enumerate() {
                if !g.is_diagonal() {
                    return Err(unsupported("needs diagonal covariances"));
                }
                means.extend_from_slice(g.mean().as_slice());
                let c = g.covariance();
                for j in 0..d {
                    vars.push(c[(j, j)]);
                    floor[i] = floor[i].min(c[(j, j)]);
                }
            }
        }
        for f in &mut floor {
            *f = (SPD_FLOOR_FRACTION * *f).max(1e-300);
        }
        let trans = match first.transitions() {
            Transitions::LeftRight { .. } => {
                let mut stay = Vec::with_capacity(k * (n - 1));
                for m in models {
                    match m.transitions() {
                        Transitions::LeftRight { stay: s, .. } => {
                            stay.extend(s.iter().map(|l| l.exp()))
                        }
                        _ => return Err(unsupported("exemplars must share one transition form")),
                    }
                }
                FamilyTransitions::LeftRight { stay }
            }
            Transitions::Durations { d_min, d_max, .. } => {
                let (d_min, d_max) = (*d_min, *d_max);
                let mut pmf = Vec::with_capacity(k * n * (d_max - d_min + 1));
                for m in models {
                    match m.transitions() {
                        Transitions::Durations {
                            d_min: a,
                            d_max: b,
                            log_pmf,
                        } if *a == d_min && *b == d_max => {
                            for row in log_pmf {
                                pmf.extend(row.iter().map(|l| l.exp()));
                            }
                        }
                        _ => {
                            return Err(unsupported(
                                "exemplars must share one transition form and duration range",
                            ))
                        }
                    }
                }
                FamilyTransitions::Durations { d_min, d_max, pmf }
            }
            Transitions::Full { .. } => {
                return Err(unsupported("needs left-right transitions"));
            }
        };
        let graph = first.graph.clone();
        let evals = first.evals.clone();
        let n_slots = graph.n_slots;
        let l = match &trans {
            FamilyTransitions::Durations { d_min, d_max, .. } => d_max - d_min + 1,
            FamilyTransitions::LeftRight { .. } => 0,
        };
        Ok(AffineFamily {
            k,
            n,
            d,
            means,
            vars,
            floor,
            trans,
            graph,
            evals,
            var_cur: vec![0.0; n * d],
            coef_a: Vec::new(),
            coef_c: Vec::new(),
            coef_k: Vec::new(),
            dlnp: Vec::new(),
            slot_p: vec![0.0; n_slots],
            pmf_cur: vec![0.0; n * l],
            dpmf: Vec::new(),
            surv: vec![0.0; l + 1],
            dsurv: Vec::new(),
            gk: vec![0.0; n],
        })
    }

    /// Number of exemplars `K`.
    pub fn len(&self) -> usize {
        self.k
    }

    /// `false`: a family has at least one exemplar.
    pub fn is_empty(&self) -> bool {
        self.k == 0
    }

    /// Number of states `N`.
    pub fn n_states(&self) -> usize {
        self.n
    }

    /// Observation dimension `D`.
    pub fn dim(&self) -> usize {
        self.d
    }

    fn check_weights(&self, weights: &[f64], directions: &[f64], inflation: f64) -> Result<()> {
        if weights.len() != self.k {
            return Err(Error::DimensionMismatch {
                what: "interpolation weights vs. exemplars",
                expected: self.k,
                got: weights.len(),
            });
        }
        if !directions.len().is_multiple_of(self.k) {
            return Err(Error::DimensionMismatch {
                what: "weight directions (a multiple of the exemplar count)",
                expected: self.k * (directions.len() / self.k + 1),
                got: directions.len(),
            });
        }
        if let Some(w) = directions.iter().find(|w| !w.is_finite()) {
            return Err(Error::NonFinite {
                what: "interpolation weight direction",
                value: *w,
            });
        }
        check_affine_weights(weights)?;
        if !(inflation > 0.0) || !inflation.is_finite() {
            return Err(Error::InvalidParameter {
                name: "inflation",
                value: inflation,
                reason: "the covariance factor must be positive and finite",
            });
        }
        Ok(())
    }

    /// Writes the model at `weights` (covariances × `inflation`) into the compiled
    /// model, and with `p > 0` directions the derivative coefficients.
    fn update(&mut self, weights: &[f64], dirs: &[f64], inflation: f64) -> Result<()> {
        let (k, n, d) = (self.k, self.n, self.d);
        let p_dirs = dirs.len() / k;
        let nd = n * d;
        if p_dirs > 0 {
            for v in [&mut self.coef_a, &mut self.coef_c] {
                v.clear();
                v.resize(p_dirs * nd, 0.0);
            }
            self.coef_k.clear();
            self.coef_k.resize(p_dirs * n, 0.0);
        }
        // Emissions.
        for i in 0..n {
            let ev = &mut self.evals[i];
            let FastFactor::Diagonal(inv_sd) = &mut ev.factor else {
                return Err(unsupported("needs diagonal covariances"));
            };
            let mut log_det = 0.0;
            let mut prod = 1.0;
            for j in 0..d {
                let (mut m, mut v) = (0.0, 0.0);
                for (kk, &w) in weights.iter().enumerate() {
                    let at = (kk * n + i) * d + j;
                    m += w * self.means[at];
                    v += w * self.vars[at];
                }
                let floored = v < self.floor[i];
                let var = v.max(self.floor[i]) * inflation;
                ev.mean[j] = m;
                inv_sd[j] = 1.0 / var.sqrt();
                self.var_cur[i * d + j] = var;
                prod *= var;
                if !(1e-200..=1e200).contains(&prod) {
                    log_det += prod.ln();
                    prod = 1.0;
                }
                for p in 0..p_dirs {
                    let dir = &dirs[p * k..(p + 1) * k];
                    let (mut dm, mut dv) = (0.0, 0.0);
                    for (kk, &w) in dir.iter().enumerate() {
                        let at = (kk * n + i) * d + j;
                        dm += w * self.means[at];
                        dv += w * self.vars[at];
                    }
                    let dv = if floored { 0.0 } else { dv * inflation };
                    let at = p * nd + i * d + j;
                    self.coef_a[at] = dm / var;
                    self.coef_c[at] = 0.5 * dv / (var * var);
                    self.coef_k[p * n + i] -= 0.5 * dv / var;
                }
            }
            log_det += prod.ln();
            ev.log_norm = -0.5 * (d as f64 * LN_2PI + log_det);
        }
        // Transitions: probabilities per slot (and their log-derivatives).
        let n_slots = self.graph.n_slots;
        if p_dirs > 0 {
            self.dlnp.clear();
            self.dlnp.resize(p_dirs * n_slots, 0.0);
        }
        match &self.trans {
            FamilyTransitions::LeftRight { stay } => {
                for i in 0..n - 1 {
                    let mut s = 0.0;
                    for (kk, &w) in weights.iter().enumerate() {
                        s += w * stay[kk * (n - 1) + i];
                    }
                    let clamped = !(1e-9..=1.0 - 1e-9).contains(&s);
                    let s = s.clamp(1e-9, 1.0 - 1e-9);
                    self.slot_p[2 * i] = s;
                    self.slot_p[2 * i + 1] = 1.0 - s;
                    if !clamped {
                        for p in 0..p_dirs {
                            let mut ds = 0.0;
                            for (kk, &w) in dirs[p * k..(p + 1) * k].iter().enumerate() {
                                ds += w * stay[kk * (n - 1) + i];
                            }
                            self.dlnp[p * n_slots + 2 * i] = ds / s;
                            self.dlnp[p * n_slots + 2 * i + 1] = -ds / (1.0 - s);
                        }
                    }
                }
                self.slot_p[2 * (n - 1)] = 1.0;
            }
            FamilyTransitions::Durations { d_min, d_max, pmf } => {
                let (d_min, d_max) = (*d_min, *d_max);
                let l = d_max - d_min + 1;
                if p_dirs > 0 {
                    self.dpmf.clear();
                    self.dpmf.resize(p_dirs * l, 0.0);
                    self.dsurv.clear();
                    self.dsurv.resize(p_dirs * (l + 1), 0.0);
                }
                for i in 0..n {
                    let cur = &mut self.pmf_cur[i * l..(i + 1) * l];
                    for (x, c) in cur.iter_mut().enumerate() {
                        let mut v = 0.0;
                        for (kk, &w) in weights.iter().enumerate() {
                            v += w * pmf[(kk * n + i) * l + x];
                        }
                        *c = v.max(0.0);
                        for p in 0..p_dirs {
                            let mut dv = 0.0;
                            if v > 0.0 {
                                for (kk, &w) in dirs[p * k..(p + 1) * k].iter().enumerate() {
                                    dv += w * pmf[(kk * n + i) * l + x];
                                }
                            }
                            self.dpmf[p * l + x] = dv;
                        }
                    }
                    let total: f64 = cur.iter().sum();
                    if !(total > 0.0) {
                        // All clipped: uniform (as `interpolate`), no derivative.
                        cur.fill(1.0);
                        self.dpmf.fill(0.0);
                    }
                    // Survival sums S(x) = Σ_{y ≥ x} p(y), x = 0..=L.
                    self.surv[l] = 0.0;
                    for x in (0..l).rev() {
                        self.surv[x] = self.surv[x + 1] + cur[x];
                    }
                    for p in 0..p_dirs {
                        let ds = &mut self.dsurv[p * (l + 1)..(p + 1) * (l + 1)];
                        ds[l] = 0.0;
                        for x in (0..l).rev() {
                            ds[x] = ds[x + 1] + self.dpmf[p * l + x];
                        }
                    }
                    for kk in 1..=d_max {
                        let j = i * d_max + kk - 1;
                        let (cont, exit) = (2 * j, 2 * j + 1);
                        if kk < d_min {
                            self.slot_p[cont] = 1.0;
                            self.slot_p[exit] = 0.0;
                            continue;
                        }
                        let x = kk - d_min;
                        let surv = self.surv[x];
                        let h = if kk == d_max || surv <= 0.0 {
                            1.0
                        } else {
                            (cur[x] / surv).clamp(0.0, 1.0)
                        };
                        self.slot_p[cont] = if kk < d_max { 1.0 - h } else { 0.0 };
                        self.slot_p[exit] = h;
                        if kk == d_max || surv <= 0.0 {
                            continue;
                        }
                        for p in 0..p_dirs {
                            let ds = &self.dsurv[p * (l + 1)..(p + 1) * (l + 1)];
                            let dl_s = ds[x] / surv;
                            if cur[x] > 0.0 {
                                self.dlnp[p * n_slots + exit] =
                                    self.dpmf[p * l + x] / cur[x] - dl_s;
                            }
                            let rest = self.surv[x + 1];
                            if rest > 0.0 {
                                self.dlnp[p * n_slots + cont] = ds[x + 1] / rest - dl_s;
                            }
                        }
                    }
                }
            }
        }
        // Into the graph; a changed topology (a probability reaching 0 or 1) rebuilds it.
        let g = &mut self.graph;
        let mut same = true;
        for e in 0..g.in_p.len() {
            let p = self.slot_p[g.in_slot[e]];
            if !(p > 0.0) {
                same = false;
                break;
            }
            g.in_p[e] = p;
        }
        // Every edge's slot is positive (checked above); the topology is unchanged iff
        // no other slot is: the positive slots, less the exit slots of the last state
        // (end weights, not edges), number the edges.
        let mut positive = self.slot_p.iter().filter(|&&p| p > 0.0).count();
        if let FamilyTransitions::Durations { d_max, .. } = &self.trans {
            let last = (n - 1) * d_max;
            for j in last..last + d_max {
                let h = self.slot_p[2 * j + 1];
                positive -= usize::from(h > 0.0);
                same &= (h > 0.0) == (g.final_w[j] > 0.0);
                g.final_w[j] = h;
            }
        }
        same &= positive == g.in_p.len();
        if !same {
            self.rebuild()?;
        }
        Ok(())
    }

    /// Rebuilds the compiled graph from the current slot probabilities.
    fn rebuild(&mut self) -> Result<()> {
        let n = self.n;
        let tr = match &self.trans {
            FamilyTransitions::LeftRight { .. } => {
                let stay: Vec<f64> = (0..n - 1).map(|i| self.slot_p[2 * i]).collect();
                Transitions::left_right(&stay)?
            }
            FamilyTransitions::Durations { d_min, d_max, .. } => {
                let l = d_max - d_min + 1;
                let log_pmf = (0..n)
                    .map(|i| {
                        let row = &self.pmf_cur[i * l..(i + 1) * l];
                        let s: f64 = row.iter().sum();
                        row.iter().map(|p| (p / s).ln()).collect()
                    })
                    .collect();
                let t = Transitions::Durations {
                    d_min: *d_min,
                    d_max: *d_max,
                    log_pmf,
                };
                t.validate()?;
                t
            }
        };
        self.graph = build_graph(&tr);
        Ok(())
    }

    /// `ln P(X | λ(w))` with every covariance multiplied by `inflation` (as
    /// [`crate::interp::interpolate`] followed by scaling would give, without building
    /// the model). Errors: mismatched or non-finite weights, weights not summing to 1,
    /// a non-positive inflation, and the errors of [`Hmm::log_likelihood`].
    pub fn log_likelihood(
        &mut self,
        weights: &[f64],
        inflation: f64,
        seq: &[f64],
        ws: &mut Workspace,
    ) -> Result<f64> {
        self.check_weights(weights, &[], inflation)?;
        self.update(weights, &[], inflation)?;
        prepare(&self.graph, &self.evals, seq, ws)?;
        forward(&self.graph, self.n, ws)
    }

    /// `ln P(X | λ(w))` as [`AffineFamily::log_likelihood`], and in `gradient` its
    /// derivatives along the weight directions `directions` (row `p` of length `K` is
    /// `∂w/∂φₚ`; `gradient.len()` rows). Module docs for the formula.
    pub fn log_likelihood_gradient(
        &mut self,
        weights: &[f64],
        directions: &[f64],
        inflation: f64,
        seq: &[f64],
        ws: &mut Workspace,
        gradient: &mut [f64],
    ) -> Result<f64> {
        self.check_weights(weights, directions, inflation)?;
        let p_dirs = directions.len() / self.k;
        if gradient.len() != p_dirs {
            return Err(Error::DimensionMismatch {
                what: "gradient vs. weight directions",
                expected: p_dirs,
                got: gradient.len(),
            });
        }
        self.update(weights, directions, inflation)?;
        let g = &self.graph;
        let (n, d) = (self.n, self.d);
        prepare(g, &self.evals, seq, ws)?;
        let ll = forward(g, n, ws)?;
        // Transition part during the backward pass: Σ_edges ξₑ ∂ ln aₑ.
        gradient.fill(0.0);
        let n_slots = g.n_slots;
        let dlnp = &self.dlnp;
        backward_visit(g, n, ws, |ed, xi| {
            let slot = g.in_slot[ed];
            for (p, gp) in gradient.iter_mut().enumerate() {
                *gp += xi * dlnp[p * n_slots + slot];
            }
        });
        let s = g.n_hidden;
        let t_len = ws.t_len;
        let nd = n * d;
        let gk = &mut self.gk;
        for t in 0..t_len {
            let (lo, hi, klo, khi) = (ws.lo[t], ws.hi[t], ws.klo[t], ws.khi[t]);
            let a = &ws.alpha[t * s..(t + 1) * s];
            let b = &ws.beta[t * s..(t + 1) * s];
            let total: f64 = (lo..=hi).map(|j| a[j] * b[j]).sum();
            if !(total > 0.0) {
                continue;
            }
            let inv = 1.0 / total;
            gk[klo..=khi].fill(0.0);
            for j in lo..=hi {
                gk[g.tie[j]] += a[j] * b[j] * inv;
            }
            let x = &seq[t * d..(t + 1) * d];
            for i in klo..=khi {
                let gi = gk[i];
                if !(gi > 1e-7) {
                    continue;
                }
                let mean = &self.evals[i].mean;
                for (p, gp) in gradient.iter_mut().enumerate() {
                    let ca = &self.coef_a[p * nd + i * d..p * nd + (i + 1) * d];
                    let cc = &self.coef_c[p * nd + i * d..p * nd + (i + 1) * d];
                    let mut acc = self.coef_k[p * n + i];
                    for j in 0..d {
                        let r = x[j] - mean[j];
                        acc += r * (ca[j] + r * cc[j]);
                    }
                    *gp += gi * acc;
                }
            }
            if t + 1 == t_len {
                // End weights (the last state's exit hazard with durations).
                for j in lo..=hi {
                    if g.tie[j] + 1 == n && 2 * j + 1 < n_slots {
                        let gj = a[j] * b[j] * inv;
                        for (p, gp) in gradient.iter_mut().enumerate() {
                            *gp += gj * self.dlnp[p * n_slots + 2 * j + 1];
                        }
                    }
                }
            }
        }
        Ok(ll)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::interp::{bilinear_weights, interpolate};
    use nalgebra::DVector;
    use oac_core::{rng_from_seed, Gaussian};
    use rand::RngExt;

    fn exemplars(durations: bool, seed: u64) -> Vec<Hmm> {
        let mut rng = rng_from_seed(seed);
        (0..4)
            .map(|_| {
                let (n, d) = (5, 3);
                let em = (0..n)
                    .map(|i| {
                        let m = DVector::from_fn(d, |j, _| {
                            i as f64 * 0.3 + j as f64 * 0.1 + 0.05 * rng.random::<f64>()
                        });
                        let v = DVector::from_fn(d, |_, _| 0.01 + 0.02 * rng.random::<f64>());
                        Gaussian::diagonal(m, v).unwrap()
                    })
                    .collect();
                let tr = if durations {
                    let log_pmf = (0..n)
                        .map(|_| {
                            let p: Vec<f64> = (0..3).map(|_| 0.2 + rng.random::<f64>()).collect();
                            let s: f64 = p.iter().sum();
                            p.iter().map(|x| (x / s).ln()).collect()
                        })
                        .collect();
                    Transitions::Durations {
                        d_min: 2,
                        d_max: 4,
                        log_pmf,
                    }
                } else {
                    let stay: Vec<f64> = (0..n - 1)
                        .map(|_| 0.5 + 0.4 * rng.random::<f64>())
                        .collect();
                    Transitions::left_right(&stay).unwrap()
                };
                Hmm::new(em, tr).unwrap()
            })
            .collect()
    }

    fn sequence(hmm: &Hmm, seed: u64) -> Vec<f64> {
        let mut rng = rng_from_seed(seed);
        hmm.sample(16, &mut rng).unwrap().observations
    }

    /// Values equal `interpolate` + `log_likelihood`; gradients equal central
    /// differences, also when extrapolating (negative weights).
    #[test]
    fn value_and_gradient_match_interpolated_models() {
        for durations in [false, true] {
            let ex = exemplars(durations, 7);
            let refs: Vec<&Hmm> = ex.iter().collect();
            let mut fam = AffineFamily::new(&refs).unwrap();
            let seq = sequence(&ex[1], 3);
            let mut ws = Workspace::new();
            for &(s, t, infl) in &[(0.3, 0.6, 1.0), (0.9, 0.1, 2.5), (-0.08, 1.07, 1.0)] {
                let w = bilinear_weights(s, t);
                let m = interpolate(&refs, &w).unwrap();
                let expect = m.log_likelihood(&seq, &mut ws).unwrap();
                let got = fam.log_likelihood(&w, 1.0, &seq, &mut ws).unwrap();
                assert!((expect - got).abs() < 1e-9, "{expect} vs {got}");
                let dirs = [-(1.0 - t), 1.0 - t, -t, t, -(1.0 - s), -s, 1.0 - s, s];
                let mut grad = [0.0; 2];
                let ll = fam
                    .log_likelihood_gradient(&w, &dirs, infl, &seq, &mut ws, &mut grad)
                    .unwrap();
                let f = |fam: &mut AffineFamily, s: f64, t: f64| {
                    fam.log_likelihood(&bilinear_weights(s, t), infl, &seq, &mut Workspace::new())
                        .unwrap()
                };
                assert!((ll - f(&mut fam, s, t)).abs() < 1e-9);
                let h = 1e-6;
                let gs = (f(&mut fam, s + h, t) - f(&mut fam, s - h, t)) / (2.0 * h);
                let gt = (f(&mut fam, s, t + h) - f(&mut fam, s, t - h)) / (2.0 * h);
                for (a, b) in [(grad[0], gs), (grad[1], gt)] {
                    assert!(
                        (a - b).abs() < 1e-5 * (1.0 + b.abs()),
                        "durations {durations}, ({s}, {t}, ×{infl}): analytic {a} vs numeric {b}"
                    );
                }
            }
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let ex = exemplars(true, 1);
        let refs: Vec<&Hmm> = ex.iter().collect();
        let mut fam = AffineFamily::new(&refs).unwrap();
        let seq = sequence(&ex[0], 2);
        let mut ws = Workspace::new();
        assert!(fam.log_likelihood(&[0.5, 0.5], 1.0, &seq, &mut ws).is_err());
        assert!(fam
            .log_likelihood(&[0.5, 0.5, 0.5, 0.5], 1.0, &seq, &mut ws)
            .is_err());
        assert!(fam
            .log_likelihood(&[f64::NAN, 0.0, 0.0, 1.0], 1.0, &seq, &mut ws)
            .is_err());
        assert!(fam.log_likelihood(&[0.25; 4], 0.0, &seq, &mut ws).is_err());
        let mut g = [0.0; 1];
        assert!(fam
            .log_likelihood_gradient(&[0.25; 4], &[1.0; 8], 1.0, &seq, &mut ws, &mut g)
            .is_err());
        assert!(fam
            .log_likelihood(&[0.25; 4], 1.0, &seq[..4], &mut ws)
            .is_err());
        assert!(AffineFamily::new(&[]).is_err());
        // Full covariances are not supported.
        let full = Hmm::left_right_with_durations(
            vec![Gaussian::new(DVector::zeros(1), nalgebra::DMatrix::identity(1, 1)).unwrap(); 2],
            1,
            2,
        )
        .unwrap();
        assert!(AffineFamily::new(&[&full]).is_err());
    }
}
