//! The one-dimensional cue study of paper 04 (Azad et al. 2007, §III-B, Fig. 1): how
//! many particle-filter iterations each likelihood needs to find a static square from a
//! given starting distance.
//!
//! **The toy problem.** A square of edge length `k = 70` px is cut by the x axis; the
//! observation is that cut, a 1-D binary signal (1 on `[c − k/2, c + k/2]`, 0 outside),
//! on a line of [`CueStudyParams::width_px`] pixels. The configuration is the square's
//! midpoint `x` (1-D), and the three cues of the paper are:
//! - `p_g` (edge, §II-A): the gradient of the cut, spread by a Gaussian of
//!   [`CueStudyParams::edge_spread_px`] and remapped to `[0, 1]` (1 on an edge), read at
//!   the two projected edges `x ± k/2`: `ln p_g = −Σ (1 − g_m)² / (2 σ_g² M_g)`;
//! - `p_r` (region, eq. 1): the cut read at the `k` pixels of the projected square:
//!   `ln p_r = −Σ (1 − r_m)² / (2 σ_r² M_r)`;
//! - `p_d` (distance): `ln p_d = −(x − c)² / (2 σ_d²)`, with `c` the observed midpoint.
//!
//! **The filter** (as the paper: "Gaussian noise only, with an amplification factor of
//! ω = 3"): [`CueStudyParams::particles`] particles, all starting at the start point;
//! per iteration: resample by weight (systematic), add Gaussian noise of standard
//! deviation `ω` px, weigh. The paper gives no unit for `ω`; we read it as the noise's
//! standard deviation in pixels. A run has *converged* when the weighted mean lies
//! within [`CueStudyParams::tolerance_px`] of the goal for the first time; a run that
//! has not converged after [`CueStudyParams::max_iterations`] (100, as in Fig. 1)
//! counts as 100.

use crate::error::{Error, Result};
use oac_core::rng::item_rng;
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Which likelihood (Fig. 1's three curves).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Cue {
    /// The edge cue `p_g`.
    Edge,
    /// The region cue `p_r`.
    Region,
    /// The distance cue `p_d`.
    Distance,
}

impl Cue {
    /// All three.
    pub const ALL: [Cue; 3] = [Cue::Edge, Cue::Region, Cue::Distance];

    /// Short name (`edge`, `region`, `distance`).
    pub fn name(self) -> &'static str {
        match self {
            Cue::Edge => "edge",
            Cue::Region => "region",
            Cue::Distance => "distance",
        }
    }
}

/// Settings of the study (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CueStudyParams {
    /// Edge length `k` of the square (px). Paper: 70.
    pub square_px: f64,
    /// Length of the observed line (px).
    pub width_px: usize,
    /// Goal: the square's midpoint (px).
    pub goal_px: f64,
    /// Standard deviation of the Gaussian that spreads the gradient (px).
    pub edge_spread_px: f64,
    /// `σ_g`.
    pub sigma_g: f64,
    /// `σ_r`.
    pub sigma_r: f64,
    /// `σ_d` (px).
    pub sigma_d_px: f64,
    /// `ω`: the noise standard deviation (px). Paper: 3.
    pub omega_px: f64,
    /// Particles.
    pub particles: usize,
    /// Iterations after which a run counts as failed (Fig. 1: 100).
    pub max_iterations: usize,
    /// Distance of the weighted mean from the goal that counts as found (px).
    pub tolerance_px: f64,
    /// Runs per starting distance (their mean is reported).
    pub runs: usize,
}

impl Default for CueStudyParams {
    fn default() -> Self {
        Self {
            square_px: 70.0,
            width_px: 640,
            goal_px: 320.0,
            edge_spread_px: 2.0,
            sigma_g: 0.2,
            sigma_r: 0.2,
            sigma_d_px: 10.0,
            omega_px: 3.0,
            particles: 100,
            max_iterations: 100,
            tolerance_px: 1.0,
            runs: 20,
        }
    }
}

impl CueStudyParams {
    /// Checks the settings.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first bad one; [`Error::Empty`] for zero
    /// particles, runs or iterations.
    pub fn check(&self) -> Result<()> {
        for (what, n) in [
            ("particles", self.particles),
            ("runs", self.runs),
            ("max_iterations", self.max_iterations),
            ("width_px", self.width_px),
        ] {
            if n == 0 {
                return Err(Error::Empty { what });
            }
        }
        for (name, v) in [
            ("square_px", self.square_px),
            ("edge_spread_px", self.edge_spread_px),
            ("sigma_g", self.sigma_g),
            ("sigma_r", self.sigma_r),
            ("sigma_d_px", self.sigma_d_px),
            ("omega_px", self.omega_px),
            ("tolerance_px", self.tolerance_px),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and positive",
                });
            }
        }
        if !(self.goal_px.is_finite() && self.goal_px >= 0.0 && self.goal_px < self.width_px as f64)
        {
            return Err(Error::InvalidParameter {
                name: "goal_px",
                value: self.goal_px,
                reason: "must lie on the line",
            });
        }
        Ok(())
    }
}

/// The observation of the toy problem: the cut and its spread gradient.
#[derive(Debug, Clone, PartialEq)]
pub struct LineObservation {
    /// The binary cut (1 inside the square).
    pub region: Vec<f64>,
    /// The spread gradient, remapped so that an edge pixel reads 1.
    pub gradient: Vec<f64>,
    /// The observed midpoint (px).
    pub midpoint: f64,
}

impl LineObservation {
    /// The observation of a square of `params.square_px` at `params.goal_px`.
    ///
    /// # Errors
    /// As [`CueStudyParams::check`].
    pub fn new(params: &CueStudyParams) -> Result<Self> {
        params.check()?;
        let w = params.width_px;
        let half = 0.5 * params.square_px;
        let (lo, hi) = (params.goal_px - half, params.goal_px + half);
        // Pixel centres at integer coordinates; a pixel is inside if its centre is.
        let region: Vec<f64> = (0..w)
            .map(|x| f64::from(u8::from((x as f64) >= lo && (x as f64) <= hi)))
            .collect();
        // Gradient: 1 at the pixels where the cut changes (both sides of the step).
        let mut raw = vec![0.0; w];
        for x in 0..w.saturating_sub(1) {
            if region[x] != region[x + 1] {
                raw[x] = 1.0;
                raw[x + 1] = 1.0;
            }
        }
        // Spread with a Gaussian and remap so that the response at an edge is 1.
        let s = params.edge_spread_px;
        let r = (3.0 * s).ceil() as i64;
        let kernel: Vec<f64> = (-r..=r)
            .map(|d| (-(d * d) as f64 / (2.0 * s * s)).exp())
            .collect();
        let mut gradient = vec![0.0; w];
        for (x, g) in gradient.iter_mut().enumerate() {
            for (k, kv) in kernel.iter().enumerate() {
                let xi = x as i64 + k as i64 - r;
                if xi >= 0 && (xi as usize) < w {
                    *g += kv * raw[xi as usize];
                }
            }
        }
        // An edge is two marked pixels: the response there is k(0) + k(1).
        let edge_response = kernel[r as usize] + kernel.get(r as usize + 1).copied().unwrap_or(0.0);
        for g in &mut gradient {
            *g = (*g / edge_response).min(1.0);
        }
        Ok(Self {
            region,
            gradient,
            midpoint: params.goal_px,
        })
    }

    fn at(values: &[f64], x: f64) -> f64 {
        let i = (x + 0.5).floor();
        if i >= 0.0 && (i as usize) < values.len() {
            values[i as usize]
        } else {
            0.0
        }
    }

    /// `ln p(z | x)` of the cue (module docs).
    pub fn ln_likelihood(&self, cue: Cue, params: &CueStudyParams, x: f64) -> f64 {
        let half = 0.5 * params.square_px;
        match cue {
            Cue::Edge => {
                let e: f64 = [x - half, x + half]
                    .iter()
                    .map(|&p| (1.0 - Self::at(&self.gradient, p)).powi(2))
                    .sum::<f64>()
                    / 2.0;
                -e / (2.0 * params.sigma_g * params.sigma_g)
            }
            Cue::Region => {
                let m = params.square_px.round().max(1.0) as usize;
                let e: f64 = (0..m)
                    .map(|k| {
                        let p = x - half + (k as f64 + 0.5) * params.square_px / m as f64;
                        (1.0 - Self::at(&self.region, p)).powi(2)
                    })
                    .sum::<f64>()
                    / m as f64;
                -e / (2.0 * params.sigma_r * params.sigma_r)
            }
            Cue::Distance => {
                let d = x - self.midpoint;
                -d * d / (2.0 * params.sigma_d_px * params.sigma_d_px)
            }
        }
    }
}

/// Iterations one run needs from `start_px` (capped at `max_iterations`).
///
/// # Errors
/// As [`CueStudyParams::check`].
pub fn iterations_to_converge(
    params: &CueStudyParams,
    obs: &LineObservation,
    cue: Cue,
    start_px: f64,
    seed: u64,
) -> Result<usize> {
    params.check()?;
    let n = params.particles;
    let mut rng = item_rng(seed, 0);
    let mut x = vec![start_px; n];
    let mut next = vec![0.0; n];
    let mut w = vec![1.0 / n as f64; n];
    let mut lw = vec![0.0; n];
    for iteration in 1..=params.max_iterations {
        // Resample (systematic), then diffuse.
        let u0: f64 = rng.random::<f64>() / n as f64;
        let (mut cumulative, mut parent) = (0.0, 0);
        for (child, slot) in next.iter_mut().enumerate() {
            let target = u0 + child as f64 / n as f64;
            while parent + 1 < n && cumulative + w[parent] < target {
                cumulative += w[parent];
                parent += 1;
            }
            *slot = x[parent];
        }
        for (xi, &parent_x) in x.iter_mut().zip(&next) {
            let z: f64 = StandardNormal.sample(&mut rng);
            *xi = parent_x + params.omega_px * z;
        }
        for (l, &xi) in lw.iter_mut().zip(&x) {
            *l = obs.ln_likelihood(cue, params, xi);
        }
        let max = lw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut total = 0.0;
        for (wi, &l) in w.iter_mut().zip(&lw) {
            *wi = (l - max).exp();
            total += *wi;
        }
        let mut mean = 0.0;
        for (wi, &xi) in w.iter_mut().zip(&x) {
            *wi /= total;
            mean += *wi * xi;
        }
        if (mean - obs.midpoint).abs() <= params.tolerance_px {
            return Ok(iteration);
        }
    }
    Ok(params.max_iterations)
}

/// One point of Fig. 1: the mean iterations of each cue from one starting distance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CueStudyPoint {
    /// Starting distance from the goal (px).
    pub distance_px: f64,
    /// Mean iterations per cue, in [`Cue::ALL`] order.
    pub iterations: [f64; 3],
    /// Fraction of runs that did not converge, per cue.
    pub failed: [f64; 3],
}

/// Fig. 1: for every starting distance, the mean iterations of each cue over
/// `params.runs` runs (run `r` of distance `k` and cue `c` seeded from
/// `(seed, (k · 3 + c) · runs + r)`; half the runs start left of the goal, half right).
/// Runs in parallel; the result does not depend on the thread count.
///
/// # Errors
/// As [`CueStudyParams::check`]; [`Error::NonFinite`] for a non-finite distance.
pub fn run_study(
    params: &CueStudyParams,
    distances_px: &[f64],
    seed: u64,
) -> Result<Vec<CueStudyPoint>> {
    params.check()?;
    if let Some((index, &value)) = distances_px
        .iter()
        .enumerate()
        .find(|(_, d)| !d.is_finite())
    {
        return Err(Error::NonFinite {
            what: "starting distance",
            index,
            value,
        });
    }
    let obs = LineObservation::new(params)?;
    let runs = params.runs;
    distances_px
        .par_iter()
        .enumerate()
        .map(|(k, &d)| {
            let mut iterations = [0.0; 3];
            let mut failed = [0.0; 3];
            for (c, &cue) in Cue::ALL.iter().enumerate() {
                for r in 0..runs {
                    let side = if r % 2 == 0 { 1.0 } else { -1.0 };
                    let item = ((k * 3 + c) * runs + r) as u64;
                    let it = iterations_to_converge(
                        params,
                        &obs,
                        cue,
                        obs.midpoint + side * d,
                        oac_core::rng::item_seed(seed, item),
                    )?;
                    iterations[c] += it as f64 / runs as f64;
                    if it >= params.max_iterations {
                        failed[c] += 1.0 / runs as f64;
                    }
                }
            }
            Ok(CueStudyPoint {
                distance_px: d,
                iterations,
                failed,
            })
        })
        .collect()
}
