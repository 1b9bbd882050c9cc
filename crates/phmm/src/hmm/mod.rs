//! Continuous hidden Markov models with one Gaussian per state (Herzog, Krüger & Grest
//! 2007/08, §3 of both papers), in the general form and in the restricted left-right
//! form, with optional explicit state durations (paper 02, Fig. 4).
//!
//! # Models
//!
//! An [`Hmm`] is a list of emission [`Gaussian`]s (one per state `i = 0..N`, full or
//! diagonal covariance) and a [`Transitions`] structure:
//!
//! * [`Transitions::Full`]: initial log-probabilities `π` and an `N × N` matrix of
//!   log-probabilities `a_ij = P(q_{t+1} = j | q_t = i)`. Sequences may end in any state.
//! * [`Transitions::LeftRight`]: `π = (1, 0, …, 0)`; from state `i < N-1` only the self
//!   transition (`stay[i]`) and the transition to `i+1` (`next[i]`); the last state keeps
//!   its self loop with probability 1. **Every sequence must end in the last state**: the
//!   likelihood is `P(X, q_T = N-1 | λ)`, as the papers require ("sequences that start in
//!   the first and end in the last state"). A sequence needs at least `N` samples.
//! * [`Transitions::Durations`]: the left-right model of paper 02, Fig. 4, with explicit
//!   durations. State `i` is replaced by a chain of `d_max` pseudo-states
//!   `(i, 1) … (i, d_max)` sharing the Gaussian of state `i`. Topology (`k` is the
//!   position in the chain, 1-based):
//!   - `(i, k) → (i, k+1)` with probability 1 for `k < d_min` (forced forward);
//!   - for `d_min ≤ k < d_max`: exit `(i, k) → (i+1, 1)` with the hazard
//!     `h_i(k) = p_i(k) / Σ_{d ≥ k} p_i(d)`, else `(i, k) → (i, k+1)`;
//!   - `(i, d_max) → (i+1, 1)` with probability 1;
//!   - sequences start in `(0, 1)` and end in the last state at a chain position
//!     `k ≥ d_min`, where the final stay "exits" with `h_{N-1}(k)`.
//!
//!   So every stay lasts `d ∈ [d_min, d_max]` steps with probability `p_i(d)` (the
//!   stored duration distribution `log_pmf[i]`, uniform by default), including the last
//!   one, and a sequence needs at least `N · d_min` samples. The likelihood of a path is
//!   `Π_i p_i(d_i) Π_t b_{q_t}(x_t)` exactly as for a hidden semi-Markov model.
//!
//! Internally every model is compiled to a sparse graph over *hidden* states (the
//! pseudo-states; for the other forms hidden = state), stored by destination, plus the
//! map hidden → state ([`Hmm::state_of_hidden`]).
//!
//! # Cost
//!
//! All algorithms run over the edges of that graph, restricted at each time step to the
//! hidden states that can be reached from the start *and* can still reach an end state
//! in the remaining steps. For the left-right forms this is `O(N·T)` (two incoming edges
//! per state; `d_max - d_min + 2` per chain with durations), as paper 03 §4.3 states —
//! not `O(N²T)`. Emission log-densities are computed once per (time step, state) — once
//! per *original* state, not per pseudo-state — in a batch per state over the time steps
//! where it is needed, into the [`Workspace`]; nothing is allocated per time step.
//!
//! Forward/backward are scaled (Rabiner 1989): at each step the emission densities are
//! divided by `exp(m_t)` with `m_t = max_i (ln b_i(x_t) + ln max_{pred} α̂)`, so neither
//! the scaled emissions nor the scaled forward variables under- or overflow whatever
//! the log-densities, and `ln P = Σ_t (ln c_t + m_t)`. Viterbi runs in log space.
//!
//! # Training
//!
//! [`BaumWelch`] re-estimates from several sequences at once: Gaussians (full or
//! diagonal, with an absolute variance floor; pseudo-states pool their statistics into
//! the shared Gaussian), and, keeping the structure, the transition parameters (`π` and
//! `A` for the general form, `stay`/`next` for left-right, the duration distributions
//! for the duration form). Initial models come from uniform segmentation
//! ([`Hmm::left_right_from_segments`] and friends).

// The algorithms index several parallel arrays (α, β, tie, final weights) by hidden
// state over the reachable range `lo..=hi`; index loops say that most plainly.
#![allow(clippy::needless_range_loop)]

mod affine;

pub use affine::AffineFamily;

use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};
use oac_core::{Gaussian, Regularization};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

/// A state's output distribution: a single Gaussian with a full or diagonal covariance.
pub type Emission = Gaussian;

/// Probabilities must sum to one within this absolute tolerance.
const PROB_TOLERANCE: f64 = 1e-9;

/// Statistic weights below this are treated as "state not visited" in the M-step.
const MIN_WEIGHT: f64 = 1e-10;

/// The transition structure of an [`Hmm`]; all probabilities are natural logarithms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Transitions {
    /// The general form: initial log-probabilities `π` (length `N`) and the `N × N`
    /// matrix of transition log-probabilities (`matrix[i][j] = ln P(j | i)`). Each row
    /// and `π` must sum to 1. Sequences may end in any state.
    Full {
        /// `ln π_i`.
        initial: Vec<f64>,
        /// `ln a_ij`, one row per source state.
        matrix: Vec<Vec<f64>>,
    },
    /// The restricted left-right form: `π = (1, 0, …, 0)`, state `i < N-1` either stays
    /// (`stay[i] = ln a_ii`) or moves on (`next[i] = ln a_{i,i+1}`), with
    /// `a_ii + a_{i,i+1} = 1`; both vectors have length `N - 1` (the last state stays
    /// with probability 1). Sequences must end in the last state.
    LeftRight {
        /// `ln a_ii` for `i = 0..N-1`.
        stay: Vec<f64>,
        /// `ln a_{i,i+1}` for `i = 0..N-1`.
        next: Vec<f64>,
    },
    /// The left-right form with explicit durations (module docs): every stay in state
    /// `i` lasts `d ∈ [d_min, d_max]` steps with probability `exp(log_pmf[i][d - d_min])`.
    Durations {
        /// Shortest stay (≥ 1).
        d_min: usize,
        /// Longest stay (≥ `d_min`); the number of pseudo-states per state.
        d_max: usize,
        /// `ln p_i(d)` for `d = d_min..=d_max`, one row per state, each summing to 1.
        log_pmf: Vec<Vec<f64>>,
    },
}

fn invalid(name: &'static str, value: f64, reason: &'static str) -> Error {
    Error::InvalidParameter {
        name,
        value,
        reason,
    }
}

/// Natural log of a probability given linearly (checked to lie in `[0, 1]`).
fn ln_prob(name: &'static str, p: f64) -> Result<f64> {
    if !(0.0..=1.0).contains(&p) {
        return Err(invalid(name, p, "a probability must lie in [0, 1]"));
    }
    Ok(p.ln())
}

/// Checks one log-probability vector: entries NaN-free, not +∞, ≤ 0 (up to rounding),
/// and `Σ exp = 1` within [`PROB_TOLERANCE`].
fn check_log_distribution(name: &'static str, logs: &[f64]) -> Result<()> {
    if logs.is_empty() {
        return Err(Error::Empty { what: name });
    }
    let mut sum = 0.0;
    for &l in logs {
        if l.is_nan() || l == f64::INFINITY {
            return Err(Error::NonFinite {
                what: name,
                value: l,
            });
        }
        if l > 1e-12 {
            return Err(invalid(
                name,
                l,
                "a log-probability must be ≤ 0 (probability ≤ 1)",
            ));
        }
        sum += l.exp();
    }
    if (sum - 1.0).abs() > PROB_TOLERANCE {
        return Err(invalid(
            name,
            sum,
            "probabilities must sum to 1 (within 1e-9)",
        ));
    }
    Ok(())
}

impl Transitions {
    /// The general form from *linear* probabilities: `initial` (length `N`) and
    /// `matrix` (`N` rows of length `N`), each summing to 1.
    pub fn full(initial: &[f64], matrix: &[Vec<f64>]) -> Result<Self> {
        let initial = initial
            .iter()
            .map(|&p| ln_prob("initial probability", p))
            .collect::<Result<Vec<_>>>()?;
        let matrix = matrix
            .iter()
            .map(|row| {
                row.iter()
                    .map(|&p| ln_prob("transition probability", p))
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Result<Vec<_>>>()?;
        let t = Transitions::Full { initial, matrix };
        t.validate()?;
        Ok(t)
    }

    /// The left-right form from *linear* self-transition probabilities of the states
    /// `0..N-1` (`stay.len() = N - 1`; the last state stays with probability 1).
    pub fn left_right(stay: &[f64]) -> Result<Self> {
        let mut s = Vec::with_capacity(stay.len());
        let mut n = Vec::with_capacity(stay.len());
        for &p in stay {
            s.push(ln_prob("stay probability", p)?);
            n.push((1.0 - p).ln());
        }
        let t = Transitions::LeftRight { stay: s, next: n };
        t.validate()?;
        Ok(t)
    }

    /// The duration form for `n_states` states with the uniform stay-length
    /// distribution over `[d_min, d_max]`.
    pub fn durations(n_states: usize, d_min: usize, d_max: usize) -> Result<Self> {
        if d_max < d_min {
            return Err(invalid("d_max", d_max as f64, "must be ≥ d_min"));
        }
        let width = d_max - d_min + 1;
        let l = -(width as f64).ln();
        let t = Transitions::Durations {
            d_min,
            d_max,
            log_pmf: vec![vec![l; width]; n_states],
        };
        t.validate()?;
        Ok(t)
    }

    /// Number of (original) states `N`.
    pub fn n_states(&self) -> usize {
        match self {
            Transitions::Full { matrix, .. } => matrix.len(),
            Transitions::LeftRight { stay, .. } => stay.len() + 1,
            Transitions::Durations { log_pmf, .. } => log_pmf.len(),
        }
    }

    /// The shortest sequence with non-zero probability (structurally): 1 for the
    /// general form, `N` for left-right, `N · d_min` with durations.
    pub fn min_len(&self) -> usize {
        match self {
            Transitions::Full { .. } => 1,
            Transitions::LeftRight { .. } => self.n_states(),
            Transitions::Durations { d_min, log_pmf, .. } => d_min * log_pmf.len(),
        }
    }

    /// Checks sizes, signs and normalisation (see the variants).
    pub fn validate(&self) -> Result<()> {
        match self {
            Transitions::Full { initial, matrix } => {
                let n = matrix.len();
                if n == 0 {
                    return Err(Error::Empty {
                        what: "transition matrix",
                    });
                }
                if initial.len() != n {
                    return Err(Error::DimensionMismatch {
                        what: "initial distribution vs. number of states",
                        expected: n,
                        got: initial.len(),
                    });
                }
                check_log_distribution("initial distribution", initial)?;
                for row in matrix {
                    if row.len() != n {
                        return Err(Error::DimensionMismatch {
                            what: "transition matrix row vs. number of states",
                            expected: n,
                            got: row.len(),
                        });
                    }
                    check_log_distribution("transition matrix row", row)?;
                }
            }
            Transitions::LeftRight { stay, next } => {
                if stay.len() != next.len() {
                    return Err(Error::DimensionMismatch {
                        what: "left-right next vs. stay log-probabilities",
                        expected: stay.len(),
                        got: next.len(),
                    });
                }
                for (&s, &n) in stay.iter().zip(next) {
                    check_log_distribution("left-right stay/next pair", &[s, n])?;
                }
            }
            Transitions::Durations {
                d_min,
                d_max,
                log_pmf,
            } => {
                if *d_min == 0 {
                    return Err(invalid("d_min", 0.0, "must be ≥ 1"));
                }
                if d_max < d_min {
                    return Err(invalid("d_max", *d_max as f64, "must be ≥ d_min"));
                }
                if log_pmf.is_empty() {
                    return Err(Error::Empty {
                        what: "duration distributions",
                    });
                }
                let width = d_max - d_min + 1;
                for row in log_pmf {
                    if row.len() != width {
                        return Err(Error::DimensionMismatch {
                            what: "duration distribution length vs. d_max - d_min + 1",
                            expected: width,
                            got: row.len(),
                        });
                    }
                    check_log_distribution("duration distribution", row)?;
                }
            }
        }
        Ok(())
    }
}

/// The compiled sparse graph over hidden states.
#[derive(Debug, Clone, Default)]
struct Graph {
    n_hidden: usize,
    /// Hidden state → emission (original state).
    tie: Vec<usize>,
    /// CSR by destination: in-edges of hidden `j` are `in_start[j]..in_start[j+1]`.
    in_start: Vec<usize>,
    in_from: Vec<usize>,
    in_p: Vec<f64>,
    in_logp: Vec<f64>,
    /// Index of the edge's parameter slot (see `build_graph`).
    in_slot: Vec<usize>,
    n_slots: usize,
    start_p: Vec<f64>,
    start_logp: Vec<f64>,
    /// Final weight of each hidden state (1 where sequences may end freely, the exit
    /// hazard for the last chain of a duration model, 0 elsewhere).
    final_w: Vec<f64>,
    final_logw: Vec<f64>,
    /// Fewest transitions from a hidden state to one with a positive final weight.
    dist_end: Vec<usize>,
    /// Most transitions from a hidden state to an end state (usize::MAX if
    /// unbounded, i.e. the graph has cycles).
    max_dist_end: Vec<usize>,
    /// Smallest / largest successor (usize::MAX / 0 without successors).
    min_succ: Vec<usize>,
    max_succ: Vec<usize>,
    /// `min_succ` and `max_succ` are non-decreasing over the states that have
    /// successors (true for the left-right forms).
    monotone: bool,
    start_lo: usize,
    start_hi: usize,
    min_len: usize,
}

struct Edge {
    from: usize,
    to: usize,
    p: f64,
    slot: usize,
}

/// Builds the hidden graph. Parameter slots: general form `i·N + j`; left-right `2i`
/// (stay) and `2i + 1` (next); durations `2j` (continue in the chain) and `2j + 1`
/// (exit to the next state) for hidden `j = i·d_max + k - 1`.
fn build_graph(tr: &Transitions) -> Graph {
    let n = tr.n_states();
    let mut edges = Vec::new();
    let (s, tie, start_p, final_w, n_slots);
    match tr {
        Transitions::Full { initial, matrix } => {
            s = n;
            tie = (0..n).collect::<Vec<_>>();
            start_p = initial.iter().map(|l| l.exp()).collect::<Vec<_>>();
            final_w = vec![1.0; n];
            n_slots = n * n;
            for (i, row) in matrix.iter().enumerate() {
                for (j, &l) in row.iter().enumerate() {
                    let p = l.exp();
                    if p > 0.0 {
                        edges.push(Edge {
                            from: i,
                            to: j,
                            p,
                            slot: i * n + j,
                        });
                    }
                }
            }
        }
        Transitions::LeftRight { stay, next } => {
            s = n;
            tie = (0..n).collect();
            let mut sp = vec![0.0; n];
            sp[0] = 1.0;
            start_p = sp;
            let mut fw = vec![0.0; n];
            fw[n - 1] = 1.0;
            final_w = fw;
            n_slots = 2 * n;
            for i in 0..n - 1 {
                for (to, l, slot) in [(i, stay[i], 2 * i), (i + 1, next[i], 2 * i + 1)] {
                    let p = l.exp();
                    if p > 0.0 {
                        edges.push(Edge {
                            from: i,
                            to,
                            p,
                            slot,
                        });
                    }
                }
            }
            edges.push(Edge {
                from: n - 1,
                to: n - 1,
                p: 1.0,
                slot: 2 * (n - 1),
            });
        }
        Transitions::Durations {
            d_min,
            d_max,
            log_pmf,
        } => {
            let (d_min, d_max) = (*d_min, *d_max);
            s = n * d_max;
            tie = (0..s).map(|j| j / d_max).collect();
            let mut sp = vec![0.0; s];
            sp[0] = 1.0;
            start_p = sp;
            let mut fw = vec![0.0; s];
            n_slots = 2 * s;
            for (i, row) in log_pmf.iter().enumerate() {
                let pmf: Vec<f64> = row.iter().map(|l| l.exp()).collect();
                for k in 1..=d_max {
                    let j = i * d_max + k - 1;
                    // Hazard of ending the stay after k steps.
                    let h = if k < d_min {
                        0.0
                    } else {
                        let surv: f64 = pmf[k - d_min..].iter().sum();
                        if k == d_max || surv <= 0.0 {
                            1.0
                        } else {
                            (pmf[k - d_min] / surv).clamp(0.0, 1.0)
                        }
                    };
                    if k < d_max && h < 1.0 {
                        edges.push(Edge {
                            from: j,
                            to: j + 1,
                            p: 1.0 - h,
                            slot: 2 * j,
                        });
                    }
                    if h > 0.0 {
                        if i + 1 < n {
                            edges.push(Edge {
                                from: j,
                                to: (i + 1) * d_max,
                                p: h,
                                slot: 2 * j + 1,
                            });
                        } else {
                            fw[j] = h;
                        }
                    }
                }
            }
            final_w = fw;
        }
    }
    edges.sort_by_key(|e| (e.to, e.from));
    let mut in_start = vec![0usize; s + 1];
    for e in &edges {
        in_start[e.to + 1] += 1;
    }
    for j in 0..s {
        in_start[j + 1] += in_start[j];
    }
    let mut min_succ = vec![usize::MAX; s];
    let mut max_succ = vec![0usize; s];
    for e in &edges {
        min_succ[e.from] = min_succ[e.from].min(e.to);
        max_succ[e.from] = max_succ[e.from].max(e.to);
    }
    // Breadth-first search backwards from the end states.
    let mut dist_end = vec![usize::MAX; s];
    let mut queue = std::collections::VecDeque::new();
    for j in 0..s {
        if final_w[j] > 0.0 {
            dist_end[j] = 0;
            queue.push_back(j);
        }
    }
    while let Some(j) = queue.pop_front() {
        for e in &edges[in_start[j]..in_start[j + 1]] {
            if dist_end[e.from] == usize::MAX {
                dist_end[e.from] = dist_end[j] + 1;
                queue.push_back(e.from);
            }
        }
    }
    // Longest paths to the end: only for graphs whose edges all go forward in index
    // order (a DAG, the duration chains); unbounded otherwise.
    let mut max_dist_end = vec![usize::MAX; s];
    if edges.iter().all(|e| e.to > e.from) {
        let mut out: Vec<Vec<usize>> = vec![Vec::new(); s];
        for e in &edges {
            out[e.from].push(e.to);
        }
        for j in (0..s).rev() {
            let mut best: Option<usize> = (final_w[j] > 0.0).then_some(0);
            for &to in &out[j] {
                if max_dist_end[to] != usize::MAX || dist_end[to] != usize::MAX {
                    let v = max_dist_end[to].saturating_add(1);
                    best = Some(best.map_or(v, |b| b.max(v)));
                }
            }
            // States that cannot reach the end keep MAX (they are excluded by dist_end).
            max_dist_end[j] = best.unwrap_or(usize::MAX);
        }
    }
    let with_succ: Vec<usize> = (0..s).filter(|&j| min_succ[j] != usize::MAX).collect();
    let monotone = with_succ
        .windows(2)
        .all(|w| min_succ[w[0]] <= min_succ[w[1]] && max_succ[w[0]] <= max_succ[w[1]]);
    let start_lo = start_p.iter().position(|&p| p > 0.0).unwrap_or(0);
    let start_hi = start_p.iter().rposition(|&p| p > 0.0).unwrap_or(0);
    Graph {
        n_hidden: s,
        start_logp: start_p.iter().map(|p| p.ln()).collect(),
        final_logw: final_w.iter().map(|p| p.ln()).collect(),
        in_from: edges.iter().map(|e| e.from).collect(),
        in_p: edges.iter().map(|e| e.p).collect(),
        in_logp: edges.iter().map(|e| e.p.ln()).collect(),
        in_slot: edges.iter().map(|e| e.slot).collect(),
        in_start,
        n_slots,
        tie,
        start_p,
        final_w,
        dist_end,
        max_dist_end,
        min_succ,
        max_succ,
        monotone,
        start_lo,
        start_hi,
        min_len: tr.min_len(),
    }
}

/// Precomputed evaluation data of one emission (not serialised; rebuilt on load).
#[derive(Debug, Clone)]
struct EmissionEval {
    mean: Vec<f64>,
    factor: FastFactor,
    /// `-½ (d ln 2π + ln det Σ)`.
    log_norm: f64,
}

#[derive(Debug, Clone)]
enum FastFactor {
    /// `1 / σ_i`.
    Diagonal(Vec<f64>),
    /// Lower Cholesky factor packed by rows (`L[i][k]` at `i(i+1)/2 + k`), and `1/L_ii`.
    Full { l: Vec<f64>, inv_diag: Vec<f64> },
}

const LN_2PI: f64 = 1.837_877_066_409_345_5;

impl EmissionEval {
    fn new(g: &Gaussian) -> Result<Self> {
        let d = g.dim();
        let cov = g.covariance();
        let mean = g.mean().as_slice().to_vec();
        if g.is_diagonal() {
            let var: Vec<f64> = (0..d).map(|i| cov[(i, i)]).collect();
            let log_det: f64 = var.iter().map(|v| v.ln()).sum();
            return Ok(EmissionEval {
                mean,
                factor: FastFactor::Diagonal(var.iter().map(|v| 1.0 / v.sqrt()).collect()),
                log_norm: -0.5 * (d as f64 * LN_2PI + log_det),
            });
        }
        let chol = cov.clone().cholesky().ok_or(invalid(
            "emission covariance",
            cov[(0, 0)],
            "Cholesky factorisation failed",
        ))?;
        let lm = chol.l();
        let mut l = Vec::with_capacity(d * (d + 1) / 2);
        let mut inv_diag = Vec::with_capacity(d);
        let mut log_det = 0.0;
        for i in 0..d {
            for k in 0..=i {
                l.push(lm[(i, k)]);
            }
            let lii = lm[(i, i)];
            if !(lii > 0.0) || !lii.is_finite() {
                return Err(invalid(
                    "emission covariance",
                    lii,
                    "Cholesky pivot must be positive",
                ));
            }
            inv_diag.push(1.0 / lii);
            log_det += 2.0 * lii.ln();
        }
        Ok(EmissionEval {
            mean,
            factor: FastFactor::Full { l, inv_diag },
            log_norm: -0.5 * (d as f64 * LN_2PI + log_det),
        })
    }

    /// Log-densities of `x_t`, `t = t0..=t1`, written to `out[t · stride + col]`.
    /// `resid` holds `d · n` and `q` `n` values (`n = t1 - t0 + 1`).
    #[allow(clippy::too_many_arguments)]
    fn eval_block(
        &self,
        seq: &[f64],
        t0: usize,
        t1: usize,
        resid: &mut [f64],
        q: &mut [f64],
        out: &mut [f64],
        stride: usize,
        col: usize,
    ) {
        let d = self.mean.len();
        let n = t1 - t0 + 1;
        let resid = &mut resid[..d * n];
        let q = &mut q[..n];
        // Transpose the residuals so the inner loops run over time (vectorisable).
        for (u, x) in seq[t0 * d..(t1 + 1) * d].chunks_exact(d).enumerate() {
            for (i, (&xi, &mi)) in x.iter().zip(&self.mean).enumerate() {
                resid[i * n + u] = xi - mi;
            }
        }
        q.fill(0.0);
        match &self.factor {
            FastFactor::Diagonal(inv_sd) => {
                for (row, &s) in resid.chunks_exact(n).zip(inv_sd) {
                    for (qu, &r) in q.iter_mut().zip(row) {
                        let y = r * s;
                        *qu += y * y;
                    }
                }
            }
            FastFactor::Full { l, inv_diag } => {
                // Forward substitution L y = r for all time steps at once.
                for (i, &s) in inv_diag.iter().enumerate() {
                    let (done, rest) = resid.split_at_mut(i * n);
                    let row = &mut rest[..n];
                    let li = &l[i * (i + 1) / 2..i * (i + 1) / 2 + i];
                    // Four rows of L per sweep: a quarter of the loads/stores of `row`.
                    let mut lc = li.chunks_exact(4);
                    let mut yc = done.chunks_exact(4 * n);
                    for (l4, y4) in (&mut lc).zip(&mut yc) {
                        let (y0, rest) = y4.split_at(n);
                        let (y1, rest) = rest.split_at(n);
                        let (y2, y3) = rest.split_at(n);
                        let (l0, l1, l2, l3) = (l4[0], l4[1], l4[2], l4[3]);
                        for ((((r, &a), &b), &c), &d) in
                            row.iter_mut().zip(y0).zip(y1).zip(y2).zip(y3)
                        {
                            *r -= (l0 * a + l1 * b) + (l2 * c + l3 * d);
                        }
                    }
                    for (&lik, yk) in lc.remainder().iter().zip(yc.remainder().chunks_exact(n)) {
                        for (r, &y) in row.iter_mut().zip(yk) {
                            *r -= lik * y;
                        }
                    }
                    for (r, qu) in row.iter_mut().zip(q.iter_mut()) {
                        let y = *r * s;
                        *r = y;
                        *qu += y * y;
                    }
                }
            }
        }
        for (u, &qu) in q.iter().enumerate() {
            let v = self.log_norm - 0.5 * qu;
            // Overflowing distances (finite but extreme input) mean density 0.
            out[(t0 + u) * stride + col] = if v.is_nan() { f64::NEG_INFINITY } else { v };
        }
    }
}

/// Reusable buffers for [`Hmm`]'s algorithms: create one per thread and pass it to
/// every call; buffers grow to the largest sequence seen and are never shrunk, so
/// repeated calls do not allocate.
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    t_len: usize,
    lo: Vec<usize>,
    hi: Vec<usize>,
    klo: Vec<usize>,
    khi: Vec<usize>,
    kfirst: Vec<usize>,
    klast: Vec<usize>,
    loge: Vec<f64>,
    e: Vec<f64>,
    c: Vec<f64>,
    alpha: Vec<f64>,
    beta: Vec<f64>,
    maxpred: Vec<f64>,
    gk: Vec<f64>,
    resid: Vec<f64>,
    q: Vec<f64>,
    r: Vec<f64>,
    delta: Vec<f64>,
    back: Vec<usize>,
    final_mass: f64,
}

/// Visits every transition edge `ed` into hidden state `j` at every step with its
/// expected count `ξ_t = α_t(from) · a · b_j(x_{t+1}) · β_{t+1}(j) / c_{t+1}` (scaled
/// forward-backward already run in `ws`; `n` emission columns per step). The one place
/// both posteriors and Baum-Welch accumulate transition statistics.
fn expected_transitions(
    g: &Graph,
    ws: &Workspace,
    t_len: usize,
    n: usize,
    mut visit: impl FnMut(usize, usize, f64),
) {
    let s = g.n_hidden;
    for t in 0..t_len.saturating_sub(1) {
        let a = &ws.alpha[t * s..(t + 1) * s];
        let next = &ws.beta[(t + 1) * s..(t + 2) * s];
        let e = &ws.e[(t + 1) * n..(t + 2) * n];
        let inv_c = 1.0 / ws.c[t + 1];
        for j in ws.lo[t + 1]..=ws.hi[t + 1] {
            let v = e[g.tie[j]] * next[j] * inv_c;
            if v == 0.0 {
                continue;
            }
            for ed in g.in_start[j]..g.in_start[j + 1] {
                visit(ed, j, a[g.in_from[ed]] * g.in_p[ed] * v);
            }
        }
    }
}

fn grow<T: Clone>(v: &mut Vec<T>, n: usize, fill: T) {
    if v.len() < n {
        v.resize(n, fill);
    }
}

impl Workspace {
    /// An empty workspace.
    pub fn new() -> Self {
        Self::default()
    }
}

/// State posteriors of one sequence ([`Hmm::posteriors`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Posteriors {
    /// `ln P(X | λ)` (with the end constraint of the model).
    pub log_likelihood: f64,
    /// Sequence length `T`.
    pub n_steps: usize,
    /// Number of states `N`.
    pub n_states: usize,
    /// Number of hidden states `S` (pseudo-states of a duration model; `N` otherwise).
    pub n_hidden: usize,
    /// `γ_t(i) = P(q_t = i | X)`, `T × N` row-major, original states (pseudo-states of
    /// a duration model summed into their state).
    pub gamma: Vec<f64>,
    /// Posteriors of the hidden states, `T × S` row-major.
    pub hidden_gamma: Vec<f64>,
    /// `Σ_t ξ_t(i, j)`: expected number of transitions `i → j` of the original states,
    /// `N × N` row-major (moves within a duration chain count as `i → i`).
    pub transition_counts: Vec<f64>,
}

impl Posteriors {
    /// `γ_t(·)` over the original states.
    pub fn gamma_at(&self, t: usize) -> &[f64] {
        &self.gamma[t * self.n_states..(t + 1) * self.n_states]
    }
}

/// The most probable hidden path of a sequence ([`Hmm::viterbi`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ViterbiPath {
    /// `ln P(X, Q* | λ)` of the best path (with the end constraint).
    pub log_probability: f64,
    /// Hidden state per time step.
    pub hidden: Vec<usize>,
    /// Original state per time step.
    pub states: Vec<usize>,
}

impl ViterbiPath {
    /// Runs of the state path: `(state, first time step, length)`.
    pub fn stays(&self) -> Vec<(usize, usize, usize)> {
        runs(&self.states)
    }
}

fn runs(states: &[usize]) -> Vec<(usize, usize, usize)> {
    let mut out: Vec<(usize, usize, usize)> = Vec::new();
    for (t, &s) in states.iter().enumerate() {
        match out.last_mut() {
            Some(last) if last.0 == s => last.2 += 1,
            _ => out.push((s, t, 1)),
        }
    }
    out
}

/// A sequence drawn from a model ([`Hmm::sample`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Observations, `T × D` row-major.
    pub observations: Vec<f64>,
    /// Original state per time step.
    pub states: Vec<usize>,
    /// Hidden state per time step.
    pub hidden: Vec<usize>,
}

impl Sample {
    /// Runs of the state path: `(state, first time step, length)`.
    pub fn stays(&self) -> Vec<(usize, usize, usize)> {
        runs(&self.states)
    }
}

/// The covariance family of re-estimated or initial Gaussians.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum CovarianceKind {
    /// Full covariance matrices (floored by eigenvalue: every eigenvalue ≥ the floor).
    #[default]
    Full,
    /// Diagonal covariances (every variance ≥ the floor).
    Diagonal,
}

/// A continuous HMM with one Gaussian per state (module docs).
///
/// Serialised as `{ "emissions": [...], "transitions": {...} }`; loading re-validates
/// everything (as [`Hmm::new`] does).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "HmmData", into = "HmmData")]
pub struct Hmm {
    emissions: Vec<Gaussian>,
    transitions: Transitions,
    graph: Graph,
    evals: Vec<EmissionEval>,
}

impl PartialEq for Hmm {
    fn eq(&self, other: &Self) -> bool {
        self.emissions == other.emissions && self.transitions == other.transitions
    }
}

#[derive(Serialize, Deserialize)]
struct HmmData {
    emissions: Vec<Gaussian>,
    transitions: Transitions,
}

impl TryFrom<HmmData> for Hmm {
    type Error = Error;
    fn try_from(d: HmmData) -> Result<Self> {
        Hmm::new(d.emissions, d.transitions)
    }
}

impl From<Hmm> for HmmData {
    fn from(h: Hmm) -> Self {
        HmmData {
            emissions: h.emissions,
            transitions: h.transitions,
        }
    }
}

/// Checks a row-major `T × D` sequence; returns `T`.
fn check_sequence(seq: &[f64], dim: usize) -> Result<usize> {
    if seq.is_empty() {
        return Err(Error::Empty { what: "sequence" });
    }
    if dim == 0 {
        return Err(Error::Empty {
            what: "observation dimension",
        });
    }
    if !seq.len().is_multiple_of(dim) {
        return Err(Error::DimensionMismatch {
            what: "sequence length (must be a multiple of the observation dimension)",
            expected: dim * (seq.len() / dim + 1),
            got: seq.len(),
        });
    }
    // `0 · v` is NaN exactly for non-finite `v`; the sum vectorises.
    if seq.iter().fold(0.0, |a, &v| a + 0.0 * v) != 0.0 {
        if let Some(&v) = seq.iter().find(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: "sequence",
                value: v,
            });
        }
    }
    Ok(seq.len() / dim)
}

/// `⌊log₂ x⌋ · ln 2` for positive normal `x`: a lower bound of `ln x` within `ln 2`.
fn approx_ln(x: f64) -> f64 {
    let e = ((x.to_bits() >> 52) & 0x7ff) as i64 - 1023;
    e as f64 * std::f64::consts::LN_2
}

impl Hmm {
    /// A model from emissions and transitions; checks that the transitions are valid,
    /// that there is one emission per state and that all emissions have one dimension.
    pub fn new(emissions: Vec<Gaussian>, transitions: Transitions) -> Result<Self> {
        transitions.validate()?;
        let n = transitions.n_states();
        if emissions.is_empty() {
            return Err(Error::Empty { what: "emissions" });
        }
        if emissions.len() != n {
            return Err(Error::DimensionMismatch {
                what: "number of emissions vs. number of states",
                expected: n,
                got: emissions.len(),
            });
        }
        let d = emissions[0].dim();
        if let Some(g) = emissions.iter().find(|g| g.dim() != d) {
            return Err(Error::DimensionMismatch {
                what: "emission dimension",
                expected: d,
                got: g.dim(),
            });
        }
        let evals = emissions
            .iter()
            .map(EmissionEval::new)
            .collect::<Result<Vec<_>>>()?;
        let graph = build_graph(&transitions);
        if graph.dist_end[graph.start_lo..=graph.start_hi]
            .iter()
            .all(|&d| d == usize::MAX)
        {
            return Err(invalid(
                "transitions",
                0.0,
                "no end state can be reached from the start",
            ));
        }
        Ok(Hmm {
            emissions,
            transitions,
            graph,
            evals,
        })
    }

    /// A left-right model with *linear* self-transition probabilities `stay` of the
    /// states `0..N-1` (`stay.len() = emissions.len() - 1`).
    pub fn left_right(emissions: Vec<Gaussian>, stay: &[f64]) -> Result<Self> {
        Self::new(emissions, Transitions::left_right(stay)?)
    }

    /// A left-right model with explicit durations: every stay lasts between `d_min`
    /// and `d_max` steps, uniformly distributed (module docs for the topology).
    pub fn left_right_with_durations(
        emissions: Vec<Gaussian>,
        d_min: usize,
        d_max: usize,
    ) -> Result<Self> {
        let n = emissions.len();
        Self::new(emissions, Transitions::durations(n, d_min, d_max)?)
    }

    /// The same transitions with other emissions (same number of states), e.g. an
    /// interpolated set of Gaussians.
    pub fn with_emissions(&self, emissions: Vec<Gaussian>) -> Result<Self> {
        Self::new(emissions, self.transitions.clone())
    }

    /// The same emissions with other transitions (same number of states).
    pub fn with_transitions(&self, transitions: Transitions) -> Result<Self> {
        Self::new(self.emissions.clone(), transitions)
    }

    /// The emission Gaussians, one per state.
    pub fn emissions(&self) -> &[Gaussian] {
        &self.emissions
    }

    /// The transition structure.
    pub fn transitions(&self) -> &Transitions {
        &self.transitions
    }

    /// Number of states `N`.
    pub fn n_states(&self) -> usize {
        self.emissions.len()
    }

    /// Number of hidden states (`N · d_max` with durations, `N` otherwise).
    pub fn n_hidden(&self) -> usize {
        self.graph.n_hidden
    }

    /// Observation dimension `D`.
    pub fn dim(&self) -> usize {
        self.emissions[0].dim()
    }

    /// The shortest sequence with non-zero probability ([`Transitions::min_len`]).
    pub fn min_len(&self) -> usize {
        self.graph.min_len
    }

    /// The state each hidden state belongs to (identity without durations).
    pub fn state_of_hidden(&self) -> &[usize] {
        &self.graph.tie
    }

    /// `true` for the left-right forms (with or without durations).
    pub fn is_left_right(&self) -> bool {
        !matches!(self.transitions, Transitions::Full { .. })
    }

    /// Initial log-probabilities over the states (`(0, -∞, …)` for left-right forms).
    pub fn initial(&self) -> Vec<f64> {
        match &self.transitions {
            Transitions::Full { initial, .. } => initial.clone(),
            _ => {
                let mut v = vec![f64::NEG_INFINITY; self.n_states()];
                v[0] = 0.0;
                v
            }
        }
    }

    /// Expected stay (in steps) in each state: `1 / (1 - a_ii)` for the general and
    /// left-right forms (`∞` for an absorbing state), the mean of the duration
    /// distribution with durations. The last state of a left-right model has no stay
    /// length of its own (sequences end there); it is given the mean of the others'
    /// (1 for a single state).
    pub fn expected_durations(&self) -> Vec<f64> {
        match &self.transitions {
            Transitions::Full { matrix, .. } => matrix
                .iter()
                .enumerate()
                .map(|(i, row)| 1.0 / (1.0 - row[i].exp()))
                .collect(),
            Transitions::LeftRight { next, .. } => {
                let mut v: Vec<f64> = next.iter().map(|l| 1.0 / l.exp()).collect();
                let last = if v.is_empty() {
                    1.0
                } else {
                    v.iter().sum::<f64>() / v.len() as f64
                };
                v.push(last);
                v
            }
            Transitions::Durations { d_min, log_pmf, .. } => log_pmf
                .iter()
                .map(|row| {
                    row.iter()
                        .enumerate()
                        .map(|(k, l)| (d_min + k) as f64 * l.exp())
                        .sum()
                })
                .collect(),
        }
    }

    /// Serialises the model as JSON.
    pub fn to_json(&self) -> Result<String> {
        Ok(serde_json::to_string(self)?)
    }

    /// Loads (and validates) a model from JSON.
    pub fn from_json(json: &str) -> Result<Self> {
        Ok(serde_json::from_str(json)?)
    }

    /// Validates `seq`, computes the reachable ranges and the emission log-densities.
    fn prepare(&self, seq: &[f64], ws: &mut Workspace) -> Result<usize> {
        prepare(&self.graph, &self.evals, seq, ws)
    }

    /// The scaled forward pass over prepared emissions; returns `ln P(X | λ)`.
    fn forward(&self, ws: &mut Workspace) -> Result<f64> {
        forward(&self.graph, self.n_states(), ws)
    }

    /// The scaled backward pass (after [`Hmm::forward`]).
    fn backward(&self, ws: &mut Workspace) {
        backward(&self.graph, self.n_states(), ws)
    }

    /// `ln P(X | λ)` of a row-major `T × D` sequence by the scaled forward algorithm
    /// (left-right forms: `P(X, sequence ends in the last state | λ)`).
    ///
    /// Errors: an empty or non-finite sequence, a length that is not a multiple of `D`
    /// ([`Error::Empty`], [`Error::NonFinite`], [`Error::DimensionMismatch`]); a
    /// sequence shorter than [`Hmm::min_len`] or of zero probability
    /// ([`Error::ImpossibleSequence`]).
    pub fn log_likelihood(&self, seq: &[f64], ws: &mut Workspace) -> Result<f64> {
        self.prepare(seq, ws)?;
        self.forward(ws)
    }

    /// Forward-backward: the log-likelihood, state and hidden-state posteriors and the
    /// expected transition counts. Fails as [`Hmm::log_likelihood`] does.
    pub fn posteriors(&self, seq: &[f64], ws: &mut Workspace) -> Result<Posteriors> {
        self.prepare(seq, ws)?;
        let ll = self.forward(ws)?;
        self.backward(ws);
        let g = &self.graph;
        let (s, n, t_len) = (g.n_hidden, self.n_states(), ws.t_len);
        let mut gamma = vec![0.0; t_len * n];
        let mut hidden_gamma = vec![0.0; t_len * s];
        let mut counts = vec![0.0; n * n];
        for t in 0..t_len {
            let (lo, hi) = (ws.lo[t], ws.hi[t]);
            let a = &ws.alpha[t * s..(t + 1) * s];
            let b = &ws.beta[t * s..(t + 1) * s];
            let total: f64 = (lo..=hi).map(|j| a[j] * b[j]).sum();
            let inv = if total > 0.0 { 1.0 / total } else { 0.0 };
            for j in lo..=hi {
                let v = a[j] * b[j] * inv;
                hidden_gamma[t * s + j] = v;
                gamma[t * n + g.tie[j]] += v;
            }
        }
        expected_transitions(g, ws, t_len, n, |ed, j, xi| {
            counts[g.tie[g.in_from[ed]] * n + g.tie[j]] += xi;
        });
        Ok(Posteriors {
            log_likelihood: ll,
            n_steps: t_len,
            n_states: n,
            n_hidden: s,
            gamma,
            hidden_gamma,
            transition_counts: counts,
        })
    }

    /// The most probable hidden path (log-space Viterbi; ties go to the lowest
    /// predecessor index, so the result is deterministic). Fails as
    /// [`Hmm::log_likelihood`] does.
    pub fn viterbi(&self, seq: &[f64], ws: &mut Workspace) -> Result<ViterbiPath> {
        let t_len = self.prepare(seq, ws)?;
        let g = &self.graph;
        let (s, k) = (g.n_hidden, self.n_states());
        grow(&mut ws.delta, 2 * s, 0.0);
        grow(&mut ws.back, t_len * s, usize::MAX);
        let (r0, r1) = ws.delta[..2 * s].split_at_mut(s);
        let (mut prev, mut cur) = (r0, r1);
        cur.fill(f64::NEG_INFINITY);
        let loge = &ws.loge;
        for j in ws.lo[0]..=ws.hi[0] {
            cur[j] = g.start_logp[j] + loge[g.tie[j]];
        }
        for t in 1..t_len {
            std::mem::swap(&mut prev, &mut cur);
            cur.fill(f64::NEG_INFINITY);
            let le = &loge[t * k..(t + 1) * k];
            let back = &mut ws.back[t * s..(t + 1) * s];
            for j in ws.lo[t]..=ws.hi[t] {
                let (mut best, mut arg) = (f64::NEG_INFINITY, usize::MAX);
                for ed in g.in_start[j]..g.in_start[j + 1] {
                    let v = prev[g.in_from[ed]] + g.in_logp[ed];
                    if v > best || (v == best && g.in_from[ed] < arg && v > f64::NEG_INFINITY) {
                        best = v;
                        arg = g.in_from[ed];
                    }
                }
                if best > f64::NEG_INFINITY {
                    cur[j] = best + le[g.tie[j]];
                    back[j] = arg;
                }
            }
        }
        let t = t_len - 1;
        let (mut best, mut arg) = (f64::NEG_INFINITY, usize::MAX);
        for j in ws.lo[t]..=ws.hi[t] {
            let v = cur[j] + g.final_logw[j];
            if v > best {
                best = v;
                arg = j;
            }
        }
        if !(best > f64::NEG_INFINITY) || !best.is_finite() {
            return Err(Error::ImpossibleSequence {
                len: t_len,
                reason: "no path of non-zero probability",
            });
        }
        let mut hidden = vec![0usize; t_len];
        hidden[t] = arg;
        for t in (1..t_len).rev() {
            hidden[t - 1] = ws.back[t * s + hidden[t]];
        }
        let states = hidden.iter().map(|&j| g.tie[j]).collect();
        Ok(ViterbiPath {
            log_probability: best,
            hidden,
            states,
        })
    }

    /// Draws a sequence of exactly `len` steps, conditioned on the model's end
    /// constraint (left-right: the path ends in the last state, and with durations the
    /// last stay is complete), so every draw has non-zero probability.
    ///
    /// Errors: `len < min_len()` ([`Error::ImpossibleSequence`]), or a Gaussian draw
    /// that overflows.
    pub fn sample<R: Rng + ?Sized>(&self, len: usize, rng: &mut R) -> Result<Sample> {
        let g = &self.graph;
        let s = g.n_hidden;
        let d = self.dim();
        let impossible = Error::ImpossibleSequence {
            len,
            reason: "no path of this length from the start to an end state",
        };
        if len == 0 || len < g.min_len {
            return Err(impossible);
        }
        // w[t][i] ∝ P(end constraint met | q_t = i), normalised per step.
        let mut w = vec![0.0; len * s];
        w[(len - 1) * s..].copy_from_slice(&g.final_w);
        for t in (0..len - 1).rev() {
            let (rows, next_rows) = w.split_at_mut((t + 1) * s);
            let cur = &mut rows[t * s..];
            for j in 0..s {
                let v = next_rows[j];
                if v > 0.0 {
                    for ed in g.in_start[j]..g.in_start[j + 1] {
                        cur[g.in_from[ed]] += g.in_p[ed] * v;
                    }
                }
            }
            let mx = cur.iter().fold(0.0f64, |a, &b| a.max(b));
            if !(mx > 0.0) {
                return Err(impossible);
            }
            cur.iter_mut().for_each(|v| *v /= mx);
        }
        let mut hidden = Vec::with_capacity(len);
        let weights: Vec<f64> = (0..s).map(|j| g.start_p[j] * w[j]).collect();
        let mut q = categorical(rng, &weights).ok_or(impossible)?;
        hidden.push(q);
        let mut cand = Vec::new();
        let mut cw = Vec::new();
        for t in 1..len {
            cand.clear();
            cw.clear();
            for j in 0..s {
                for ed in g.in_start[j]..g.in_start[j + 1] {
                    if g.in_from[ed] == q {
                        cand.push(j);
                        cw.push(g.in_p[ed] * w[t * s + j]);
                    }
                }
            }
            let pick = categorical(rng, &cw).ok_or(Error::ImpossibleSequence {
                len,
                reason: "no path of this length from the start to an end state",
            })?;
            q = cand[pick];
            hidden.push(q);
        }
        let mut observations = vec![0.0; len * d];
        for (x, &j) in observations.chunks_exact_mut(d).zip(&hidden) {
            self.emissions[g.tie[j]].sample_into(rng, x)?;
        }
        let states = hidden.iter().map(|&j| g.tie[j]).collect();
        Ok(Sample {
            observations,
            states,
            hidden,
        })
    }

    /// A left-right model initialised by uniform segmentation: each sequence is cut
    /// into `n_states` equal parts, state `i` gets the Gaussian (of the given family,
    /// variances floored at `variance_floor`) of all parts `i`, and the stay
    /// probability is `1 - 1/d̄` for the mean part length `d̄` (clamped to ≤ 0.95).
    pub fn left_right_from_segments(
        sequences: &[&[f64]],
        dim: usize,
        n_states: usize,
        covariance: CovarianceKind,
        variance_floor: f64,
    ) -> Result<Self> {
        let (emissions, mean_len) =
            segment_gaussians(sequences, dim, n_states, covariance, variance_floor)?;
        let d_bar = mean_len / n_states as f64;
        let stay = (1.0 - 1.0 / d_bar).clamp(0.0, 0.95);
        Self::left_right(emissions, &vec![stay; n_states - 1])
    }

    /// A duration model initialised by uniform segmentation (Gaussians as in
    /// [`Hmm::left_right_from_segments`]) with uniform stays over `[d_min, d_max]`.
    #[allow(clippy::too_many_arguments)]
    pub fn left_right_with_durations_from_segments(
        sequences: &[&[f64]],
        dim: usize,
        n_states: usize,
        d_min: usize,
        d_max: usize,
        covariance: CovarianceKind,
        variance_floor: f64,
    ) -> Result<Self> {
        let (emissions, _) =
            segment_gaussians(sequences, dim, n_states, covariance, variance_floor)?;
        Self::left_right_with_durations(emissions, d_min, d_max)
    }

    /// A general (ergodic) model initialised by uniform segmentation: Gaussians as in
    /// [`Hmm::left_right_from_segments`]; `π` and `A` from the segment labels' first
    /// states and transitions with a pseudo-count of 0.01 on every entry.
    pub fn full_from_segments(
        sequences: &[&[f64]],
        dim: usize,
        n_states: usize,
        covariance: CovarianceKind,
        variance_floor: f64,
    ) -> Result<Self> {
        let (emissions, _) =
            segment_gaussians(sequences, dim, n_states, covariance, variance_floor)?;
        let n = n_states;
        let mut init = vec![0.01; n];
        let mut a = vec![vec![0.01; n]; n];
        for seq in sequences {
            let t_len = seq.len() / dim;
            let lab = |t: usize| t * n / t_len;
            init[lab(0)] += 1.0;
            for t in 1..t_len {
                a[lab(t - 1)][lab(t)] += 1.0;
            }
        }
        let normalize = |v: &mut Vec<f64>| {
            let s: f64 = v.iter().sum();
            v.iter_mut().for_each(|x| *x /= s);
        };
        normalize(&mut init);
        a.iter_mut().for_each(normalize);
        Self::new(emissions, Transitions::full(&init, &a)?)
    }
}

/// Validates `seq`, computes the reachable ranges and the emission log-densities of the
/// compiled model `(g, evals)`.
fn prepare(g: &Graph, evals: &[EmissionEval], seq: &[f64], ws: &mut Workspace) -> Result<usize> {
    let d = evals.first().map_or(0, |e| e.mean.len());
    let t_len = check_sequence(seq, d)?;
    if t_len < g.min_len {
        return Err(Error::ImpossibleSequence {
            len: t_len,
            reason: "shorter than the shortest path to the last state \
                         (N steps left-right, N·d_min with durations)",
        });
    }
    let (s, k) = (g.n_hidden, evals.len());
    ws.t_len = t_len;
    for v in [&mut ws.lo, &mut ws.hi, &mut ws.klo, &mut ws.khi] {
        grow(v, t_len, 0);
    }
    grow(&mut ws.kfirst, k, 0);
    grow(&mut ws.klast, k, 0);
    grow(&mut ws.loge, t_len * k, f64::NEG_INFINITY);
    grow(&mut ws.e, t_len * k, 0.0);
    grow(&mut ws.c, t_len, 0.0);
    grow(&mut ws.alpha, t_len * s, 0.0);
    grow(&mut ws.maxpred, k, 0.0);
    grow(&mut ws.gk, k, 0.0);
    grow(&mut ws.resid, t_len * d, 0.0);
    grow(&mut ws.q, t_len, 0.0);
    grow(&mut ws.r, d, 0.0);
    let impossible = Error::ImpossibleSequence {
        len: t_len,
        reason: "no hidden state path of this length from the start to an end state",
    };
    for t in 0..t_len {
        let rem = t_len - 1 - t;
        let (mut lo, mut hi) = if t == 0 {
            (g.start_lo, g.start_hi)
        } else {
            let (plo, phi) = (ws.lo[t - 1], ws.hi[t - 1]);
            let (mut lo, mut hi) = (usize::MAX, 0);
            if g.monotone && g.min_succ[plo] != usize::MAX && g.min_succ[phi] != usize::MAX {
                // Successor bounds are non-decreasing: the end points decide.
                lo = g.min_succ[plo];
                hi = g.max_succ[phi];
            } else {
                for j in plo..=phi {
                    if g.min_succ[j] != usize::MAX {
                        lo = lo.min(g.min_succ[j]);
                        hi = hi.max(g.max_succ[j]);
                    }
                }
            }
            if lo == usize::MAX {
                return Err(impossible);
            }
            (lo, hi)
        };
        // Alive: an end state is reachable in exactly `rem` more steps, which needs
        // dist_end ≤ rem ≤ max_dist_end.
        let dead = |j: usize| g.dist_end[j] > rem || g.max_dist_end[j] < rem;
        while lo < hi && dead(lo) {
            lo += 1;
        }
        while hi > lo && dead(hi) {
            hi -= 1;
        }
        if dead(lo) {
            return Err(impossible);
        }
        ws.lo[t] = lo;
        ws.hi[t] = hi;
        // `tie` is non-decreasing by construction (identity or j / d_max).
        ws.klo[t] = g.tie[lo];
        ws.khi[t] = g.tie[hi];
    }
    ws.kfirst[..k].fill(usize::MAX);
    ws.klast[..k].fill(0);
    for t in 0..t_len {
        for kk in ws.klo[t]..=ws.khi[t] {
            ws.kfirst[kk] = ws.kfirst[kk].min(t);
            ws.klast[kk] = ws.klast[kk].max(t);
        }
    }
    for (kk, ev) in evals.iter().enumerate() {
        let (t0, t1) = (ws.kfirst[kk], ws.klast[kk]);
        if t0 <= t1 {
            ev.eval_block(seq, t0, t1, &mut ws.resid, &mut ws.q, &mut ws.loge, k, kk);
        }
    }
    Ok(t_len)
}

/// The scaled forward pass over prepared emissions (`k` states); returns `ln P(X | λ)`.
fn forward(g: &Graph, k: usize, ws: &mut Workspace) -> Result<f64> {
    let (s, t_len) = (g.n_hidden, ws.t_len);
    let mut ll = 0.0;
    let zero_mass = Error::ImpossibleSequence {
        len: t_len,
        reason: "zero probability (all reachable paths have zero density)",
    };
    for t in 0..t_len {
        let (lo, hi, klo, khi) = (ws.lo[t], ws.hi[t], ws.klo[t], ws.khi[t]);
        let (prev_rows, cur_rows) = ws.alpha.split_at_mut(t * s);
        let cur = &mut cur_rows[..s];
        cur.fill(0.0);
        let maxpred = &mut ws.maxpred[..k];
        maxpred[klo..=khi].fill(0.0);
        if t == 0 {
            for j in lo..=hi {
                let p = g.start_p[j];
                cur[j] = p;
                let kk = g.tie[j];
                maxpred[kk] = maxpred[kk].max(p);
            }
        } else {
            let prev = &prev_rows[(t - 1) * s..];
            for j in lo..=hi {
                let (a, b) = (g.in_start[j], g.in_start[j + 1]);
                let mut p = 0.0;
                for (&from, &pe) in g.in_from[a..b].iter().zip(&g.in_p[a..b]) {
                    p += prev[from] * pe;
                }
                cur[j] = p;
                let kk = g.tie[j];
                maxpred[kk] = maxpred[kk].max(p);
            }
        }
        let loge = &ws.loge[t * k..(t + 1) * k];
        let mut m = f64::NEG_INFINITY;
        for kk in klo..=khi {
            if maxpred[kk] > 0.0 && loge[kk] > f64::NEG_INFINITY {
                m = m.max(loge[kk] + approx_ln(maxpred[kk]));
            }
        }
        if m == f64::NEG_INFINITY {
            return Err(zero_mass);
        }
        let e = &mut ws.e[t * k..(t + 1) * k];
        for kk in klo..=khi {
            e[kk] = if maxpred[kk] > 0.0 {
                (loge[kk] - m).min(700.0).exp()
            } else {
                0.0
            };
        }
        let mut c = 0.0;
        for j in lo..=hi {
            let a = cur[j] * e[g.tie[j]];
            cur[j] = a;
            c += a;
        }
        if !(c > 0.0) || !c.is_finite() {
            return Err(zero_mass);
        }
        let inv = 1.0 / c;
        for a in &mut cur[lo..=hi] {
            *a *= inv;
            if *a < f64::MIN_POSITIVE {
                *a = 0.0; // no subnormals: keeps 1/α̂ (and so β̂) finite
            }
        }
        ws.c[t] = c;
        ll += c.ln() + m;
    }
    let t = t_len - 1;
    let last = &ws.alpha[t * s..(t + 1) * s];
    let f: f64 = (ws.lo[t]..=ws.hi[t]).map(|j| last[j] * g.final_w[j]).sum();
    if !(f > 0.0) {
        return Err(zero_mass);
    }
    ws.final_mass = f;
    ll += f.ln();
    if !ll.is_finite() {
        return Err(Error::NonFinite {
            what: "log-likelihood",
            value: ll,
        });
    }
    Ok(ll)
}

/// The scaled backward pass (after [`forward`]).
fn backward(g: &Graph, k: usize, ws: &mut Workspace) {
    backward_visit(g, k, ws, |_, _| {});
}

/// The scaled backward pass, visiting every edge's expected count
/// `ξ = α̂_t(from) · a · b̂_j(x_{t+1}) · β̂_{t+1}(j) / c_{t+1}` on the way (the
/// quantity [`expected_transitions`] visits, without a second pass over the edges).
fn backward_visit(g: &Graph, k: usize, ws: &mut Workspace, mut visit: impl FnMut(usize, f64)) {
    let (s, t_len) = (g.n_hidden, ws.t_len);
    grow(&mut ws.beta, t_len * s, 0.0);
    let t = t_len - 1;
    let last = &mut ws.beta[t * s..(t + 1) * s];
    last.fill(0.0);
    let inv_f = 1.0 / ws.final_mass;
    for j in ws.lo[t]..=ws.hi[t] {
        last[j] = g.final_w[j] * inv_f;
    }
    for t in (0..t_len - 1).rev() {
        let (rows, next_rows) = ws.beta.split_at_mut((t + 1) * s);
        let cur = &mut rows[t * s..];
        let next = &next_rows[..s];
        let alpha = &ws.alpha[t * s..(t + 1) * s];
        cur.fill(0.0);
        let e = &ws.e[(t + 1) * k..(t + 2) * k];
        let inv_c = 1.0 / ws.c[t + 1];
        for j in ws.lo[t + 1]..=ws.hi[t + 1] {
            let v = e[g.tie[j]] * next[j] * inv_c;
            if v == 0.0 {
                continue;
            }
            let (a, b) = (g.in_start[j], g.in_start[j + 1]);
            for (ed, (&from, &pe)) in g.in_from[a..b].iter().zip(&g.in_p[a..b]).enumerate() {
                let pv = pe * v;
                cur[from] += pv;
                visit(a + ed, alpha[from] * pv);
            }
        }
    }
}

/// Draws an index with probability ∝ `weights` (non-negative); `None` if all are 0.
fn categorical<R: Rng + ?Sized>(rng: &mut R, weights: &[f64]) -> Option<usize> {
    let total: f64 = weights.iter().sum();
    if !(total > 0.0) || !total.is_finite() {
        return None;
    }
    let u = rng.random::<f64>() * total;
    let mut acc = 0.0;
    let mut last = None;
    for (i, &w) in weights.iter().enumerate() {
        if w > 0.0 {
            acc += w;
            last = Some(i);
            if u < acc {
                return Some(i);
            }
        }
    }
    last
}

fn check_floor(variance_floor: f64) -> Result<()> {
    if !(variance_floor > 0.0) || !variance_floor.is_finite() {
        return Err(invalid(
            "variance_floor",
            variance_floor,
            "must be finite and positive",
        ));
    }
    Ok(())
}

/// A Gaussian from a mean and a (symmetric) covariance, in the given family, with the
/// floor applied (diagonal: per variance; full: per eigenvalue).
fn floored_gaussian(
    mean: DVector<f64>,
    cov: DMatrix<f64>,
    kind: CovarianceKind,
    floor: f64,
) -> Result<Gaussian> {
    Ok(match kind {
        CovarianceKind::Diagonal => {
            let var = cov.diagonal().map(|v| v.max(floor));
            Gaussian::diagonal(mean, var)?
        }
        CovarianceKind::Full => {
            Gaussian::with_regularization(mean, cov, Regularization::EigenFloor(floor))?
        }
    })
}

/// Uniform segmentation: the Gaussians of part `i` of every sequence, and the mean
/// sequence length.
fn segment_gaussians(
    sequences: &[&[f64]],
    dim: usize,
    n_states: usize,
    kind: CovarianceKind,
    floor: f64,
) -> Result<(Vec<Gaussian>, f64)> {
    check_floor(floor)?;
    if sequences.is_empty() {
        return Err(Error::Empty {
            what: "training sequences",
        });
    }
    if n_states == 0 {
        return Err(Error::Empty { what: "states" });
    }
    let mut total_len = 0usize;
    for seq in sequences {
        let t_len = check_sequence(seq, dim)?;
        if t_len < n_states {
            return Err(Error::ImpossibleSequence {
                len: t_len,
                reason: "shorter than the number of states (uniform segmentation)",
            });
        }
        total_len += t_len;
    }
    let mut out = Vec::with_capacity(n_states);
    for i in 0..n_states {
        let mut mean = DVector::zeros(dim);
        let mut w = 0.0;
        let parts = || {
            sequences.iter().flat_map(move |seq| {
                let t_len = seq.len() / dim;
                let (a, b) = (i * t_len / n_states, (i + 1) * t_len / n_states);
                seq[a * dim..b * dim].chunks_exact(dim)
            })
        };
        for x in parts() {
            mean += DVector::from_column_slice(x);
            w += 1.0;
        }
        mean /= w;
        let mut cov = DMatrix::zeros(dim, dim);
        for x in parts() {
            let r = DVector::from_column_slice(x) - &mean;
            cov.ger(1.0 / w, &r, &r, 1.0);
        }
        out.push(floored_gaussian(mean, cov, kind, floor)?);
    }
    Ok((out, total_len as f64 / sequences.len() as f64))
}

/// Multi-sequence Baum-Welch (EM) re-estimation.
///
/// Each iteration runs forward-backward on every sequence with the current model and
/// re-estimates, keeping the model's structure (zero transitions stay zero; left-right
/// models stay left-right):
/// * Gaussians: `μ_i = Σ γ x / Σ γ`, `Σ_i = Σ γ (x-μ)(x-μ)ᵀ / Σ γ` over all sequences
///   and steps, pooling the pseudo-states of a duration chain into their shared
///   Gaussian; the covariance family is [`BaumWelch::covariance`] and every variance
///   (diagonal) or eigenvalue (full) is raised to [`BaumWelch::variance_floor`] — the
///   constrained maximiser, so the likelihood still never decreases.
/// * Transitions ([`BaumWelch::update_transitions`]): `π` and `A` from `γ_0` and `ξ`
///   (general form), `stay`/`next` (left-right), the duration distributions from the
///   expected number of completed stays of each length (durations).
///
/// States with (numerically) zero posterior weight keep their parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BaumWelch {
    /// Maximum number of EM iterations (M-steps).
    pub max_iterations: usize,
    /// Stop when the total log-likelihood gains less than `tolerance · |ln L|`.
    pub tolerance: f64,
    /// Family of the re-estimated covariances.
    pub covariance: CovarianceKind,
    /// Absolute variance floor (data units squared), > 0.
    pub variance_floor: f64,
    /// Re-estimate the transition parameters.
    pub update_transitions: bool,
    /// Re-estimate the means (else they stay fixed and covariances are taken around
    /// them, as for the exemplar HMMs of paper 03 §4.2).
    pub update_means: bool,
    /// Re-estimate the covariances.
    pub update_covariances: bool,
}

impl Default for BaumWelch {
    fn default() -> Self {
        BaumWelch {
            max_iterations: 50,
            tolerance: 1e-6,
            covariance: CovarianceKind::Full,
            variance_floor: 1e-6,
            update_transitions: true,
            update_means: true,
            update_covariances: true,
        }
    }
}

/// The outcome of [`BaumWelch::fit`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Total log-likelihood of the training set under the model before each M-step,
    /// and, last, under the returned model (so `len() = iterations + 1`).
    pub log_likelihoods: Vec<f64>,
    /// Number of M-steps performed.
    pub iterations: usize,
    /// `true` if the relative gain fell below the tolerance.
    pub converged: bool,
}

/// Sufficient statistics of one E-step.
struct Stats {
    w: Vec<f64>,
    s1: Vec<f64>,
    s2: Vec<f64>,
    slots: Vec<f64>,
    start: Vec<f64>,
    end: Vec<f64>,
    full: bool,
    dim: usize,
}

impl BaumWelch {
    /// Checks the settings.
    pub fn check(&self) -> Result<()> {
        check_floor(self.variance_floor)?;
        if !(self.tolerance >= 0.0) || !self.tolerance.is_finite() {
            return Err(invalid(
                "tolerance",
                self.tolerance,
                "must be finite and ≥ 0",
            ));
        }
        Ok(())
    }

    /// Runs EM from `hmm` until convergence or `max_iterations` M-steps; `hmm` is
    /// replaced by the estimate. On error `hmm` holds the last complete estimate.
    ///
    /// Errors: invalid settings, no sequences, or any sequence that
    /// [`Hmm::log_likelihood`] rejects.
    pub fn fit(&self, hmm: &mut Hmm, sequences: &[&[f64]]) -> Result<FitReport> {
        self.check()?;
        let mut ws = Workspace::new();
        let mut lls = Vec::new();
        let mut converged = false;
        let mut iterations = 0;
        loop {
            let (ll, stats) = self.e_step(hmm, sequences, &mut ws)?;
            if let Some(&prev) = lls.last() {
                let gain: f64 = ll - prev;
                if gain <= self.tolerance * f64::abs(prev) {
                    converged = true;
                }
            }
            lls.push(ll);
            if converged || iterations >= self.max_iterations {
                break;
            }
            *hmm = self.m_step(hmm, &stats)?;
            iterations += 1;
        }
        Ok(FitReport {
            log_likelihoods: lls,
            iterations,
            converged,
        })
    }

    /// One EM iteration: returns the total log-likelihood of `sequences` under the
    /// model *before* the update. Fails as [`BaumWelch::fit`] does.
    pub fn step(&self, hmm: &mut Hmm, sequences: &[&[f64]], ws: &mut Workspace) -> Result<f64> {
        self.check()?;
        let (ll, stats) = self.e_step(hmm, sequences, ws)?;
        *hmm = self.m_step(hmm, &stats)?;
        Ok(ll)
    }

    fn e_step(&self, hmm: &Hmm, sequences: &[&[f64]], ws: &mut Workspace) -> Result<(f64, Stats)> {
        if sequences.is_empty() {
            return Err(Error::Empty {
                what: "training sequences",
            });
        }
        let g = &hmm.graph;
        let (n, s, d) = (hmm.n_states(), g.n_hidden, hmm.dim());
        let full = self.covariance == CovarianceKind::Full;
        let mut st = Stats {
            w: vec![0.0; n],
            s1: vec![0.0; n * d],
            s2: vec![0.0; if full { n * d * d } else { n * d }],
            slots: vec![0.0; g.n_slots],
            start: vec![0.0; s],
            end: vec![0.0; s],
            full,
            dim: d,
        };
        let mut total = 0.0;
        for seq in sequences {
            hmm.prepare(seq, ws)?;
            total += hmm.forward(ws)?;
            hmm.backward(ws);
            self.accumulate(hmm, seq, ws, &mut st);
        }
        Ok((total, st))
    }

    fn accumulate(&self, hmm: &Hmm, seq: &[f64], ws: &mut Workspace, st: &mut Stats) {
        let g = &hmm.graph;
        let (n, s, d, t_len) = (hmm.n_states(), g.n_hidden, hmm.dim(), ws.t_len);
        for t in 0..t_len {
            let (lo, hi, klo, khi) = (ws.lo[t], ws.hi[t], ws.klo[t], ws.khi[t]);
            let a = &ws.alpha[t * s..(t + 1) * s];
            let b = &ws.beta[t * s..(t + 1) * s];
            let total: f64 = (lo..=hi).map(|j| a[j] * b[j]).sum();
            if !(total > 0.0) || !total.is_finite() {
                continue;
            }
            let inv = 1.0 / total;
            let gk = &mut ws.gk[..n];
            gk[klo..=khi].fill(0.0);
            for j in lo..=hi {
                let v = a[j] * b[j] * inv;
                gk[g.tie[j]] += v;
                if t == 0 {
                    st.start[j] += v;
                }
                if t == t_len - 1 && g.final_w[j] > 0.0 {
                    st.end[j] += v;
                }
            }
            let x = &seq[t * d..(t + 1) * d];
            for kk in klo..=khi {
                let w = gk[kk];
                if w <= 0.0 {
                    continue;
                }
                st.w[kk] += w;
                let r = &mut ws.r[..d];
                for (ri, (&xi, &mi)) in r.iter_mut().zip(x.iter().zip(&hmm.evals[kk].mean)) {
                    *ri = xi - mi;
                }
                let s1 = &mut st.s1[kk * d..(kk + 1) * d];
                for (a, &ri) in s1.iter_mut().zip(r.iter()) {
                    *a += w * ri;
                }
                if st.full {
                    let s2 = &mut st.s2[kk * d * d..(kk + 1) * d * d];
                    for i in 0..d {
                        let wi = w * r[i];
                        let row = &mut s2[i * d..i * d + i + 1];
                        for (a, &rk) in row.iter_mut().zip(&r[..=i]) {
                            *a += wi * rk;
                        }
                    }
                } else {
                    let s2 = &mut st.s2[kk * d..(kk + 1) * d];
                    for (a, &ri) in s2.iter_mut().zip(r.iter()) {
                        *a += w * ri * ri;
                    }
                }
            }
        }
        expected_transitions(g, ws, t_len, n, |ed, _, xi| {
            st.slots[g.in_slot[ed]] += xi;
        });
    }

    fn m_step(&self, hmm: &Hmm, st: &Stats) -> Result<Hmm> {
        let (n, d) = (hmm.n_states(), st.dim);
        let mut emissions = Vec::with_capacity(n);
        for (kk, old) in hmm.emissions.iter().enumerate() {
            let w = st.w[kk];
            if w < MIN_WEIGHT {
                emissions.push(old.clone());
                continue;
            }
            let shift = &hmm.evals[kk].mean;
            let delta =
                DVector::from_iterator(d, st.s1[kk * d..(kk + 1) * d].iter().map(|v| v / w));
            let mean = if self.update_means {
                DVector::from_iterator(d, shift.iter().zip(delta.iter()).map(|(a, b)| a + b))
            } else {
                old.mean().clone()
            };
            if !self.update_covariances {
                let g = if old.is_diagonal() {
                    Gaussian::diagonal(mean, old.covariance().diagonal())?
                } else {
                    Gaussian::new(mean, old.covariance().clone())?
                };
                emissions.push(g);
                continue;
            }
            let mut cov = DMatrix::zeros(d, d);
            if st.full {
                let s2 = &st.s2[kk * d * d..(kk + 1) * d * d];
                for i in 0..d {
                    for k in 0..=i {
                        let v = s2[i * d + k] / w;
                        cov[(i, k)] = v;
                        cov[(k, i)] = v;
                    }
                }
            } else {
                for i in 0..d {
                    cov[(i, i)] = st.s2[kk * d + i] / w;
                }
            }
            if self.update_means {
                // Around the new mean: S/w - δ δᵀ (δ = new mean - shift).
                for i in 0..d {
                    for k in 0..d {
                        if st.full || i == k {
                            cov[(i, k)] -= delta[i] * delta[k];
                        }
                    }
                }
            }
            emissions.push(floored_gaussian(
                mean,
                cov,
                self.covariance,
                self.variance_floor,
            )?);
        }
        let transitions = if self.update_transitions {
            reestimate_transitions(hmm, st)
        } else {
            hmm.transitions.clone()
        };
        Hmm::new(emissions, transitions)
    }
}

/// Normalised log-probabilities of counts (`None` if they sum to 0).
fn log_normalize(counts: &[f64]) -> Option<Vec<f64>> {
    let total: f64 = counts.iter().sum();
    if !(total > MIN_WEIGHT) || !total.is_finite() {
        return None;
    }
    Some(counts.iter().map(|c| (c / total).ln()).collect())
}

fn reestimate_transitions(hmm: &Hmm, st: &Stats) -> Transitions {
    match &hmm.transitions {
        Transitions::Full { initial, matrix } => {
            let n = matrix.len();
            let initial = log_normalize(&st.start).unwrap_or_else(|| initial.clone());
            let matrix = (0..n)
                .map(|i| {
                    log_normalize(&st.slots[i * n..(i + 1) * n])
                        .unwrap_or_else(|| matrix[i].clone())
                })
                .collect();
            Transitions::Full { initial, matrix }
        }
        Transitions::LeftRight { stay, next } => {
            let mut stay = stay.clone();
            let mut next = next.clone();
            for i in 0..stay.len() {
                if let Some(v) = log_normalize(&st.slots[2 * i..2 * i + 2]) {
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
            let (d_min, d_max) = (*d_min, *d_max);
            let n = log_pmf.len();
            let log_pmf = (0..n)
                .map(|i| {
                    // Completed stays of length k: exits from (i, k) (or ends there).
                    let counts: Vec<f64> = (d_min..=d_max)
                        .map(|k| {
                            let j = i * d_max + k - 1;
                            if i + 1 < n {
                                st.slots[2 * j + 1]
                            } else {
                                st.end[j]
                            }
                        })
                        .collect();
                    log_normalize(&counts).unwrap_or_else(|| log_pmf[i].clone())
                })
                .collect();
            Transitions::Durations {
                d_min,
                d_max,
                log_pmf,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dvector;

    #[test]
    fn approx_ln_is_a_lower_bound_within_ln2() {
        for &x in &[1.0, 0.5, 0.3, 1e-300, 2.5e-308, 1.7, 1e10] {
            let a = approx_ln(x);
            assert!(
                a <= x.ln() + 1e-12 && a > x.ln() - std::f64::consts::LN_2,
                "{x}"
            );
        }
    }

    fn unit(m: f64) -> Gaussian {
        Gaussian::diagonal(dvector![m], dvector![1.0]).unwrap()
    }

    #[test]
    fn duration_graph_topology() {
        // 2 states, stays 2..=3 (paper 02, Fig. 4): chain (i,1) → (i,2) forced,
        // (i,2) exits with hazard 1/2, (i,3) exits with 1.
        let h = Hmm::left_right_with_durations(vec![unit(0.0), unit(1.0)], 2, 3).unwrap();
        let g = &h.graph;
        assert_eq!(g.n_hidden, 6);
        assert_eq!(g.tie, vec![0, 0, 0, 1, 1, 1]);
        assert_eq!(g.min_len, 4);
        // In-edges of (1,1) = hidden 3: from (0,2) with 1/2 and (0,3) with 1.
        let e: Vec<(usize, f64)> = (g.in_start[3]..g.in_start[4])
            .map(|k| (g.in_from[k], g.in_p[k]))
            .collect();
        assert_eq!(e, vec![(1, 0.5), (2, 1.0)]);
        assert_eq!(g.final_w, vec![0.0, 0.0, 0.0, 0.0, 0.5, 1.0]);
        assert_eq!(g.dist_end, vec![3, 2, 2, 1, 0, 0]);
        assert_eq!(g.max_dist_end, vec![5, 4, 3, 2, 1, 0]);
    }

    #[test]
    fn reachable_ranges_are_tight_for_left_right() {
        let h = Hmm::left_right(vec![unit(0.0), unit(1.0), unit(2.0)], &[0.5, 0.5]).unwrap();
        let mut ws = Workspace::new();
        let seq = [0.0, 0.5, 1.0, 1.5, 2.0];
        h.prepare(&seq, &mut ws).unwrap();
        let ranges: Vec<(usize, usize)> = (0..5).map(|t| (ws.lo[t], ws.hi[t])).collect();
        assert_eq!(ranges, vec![(0, 0), (0, 1), (0, 2), (1, 2), (2, 2)]);
    }
}
