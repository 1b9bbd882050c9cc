//! Synchronised (aligned) exemplar HMMs (paper 02 §4.2, paper 03 §4.2).
//!
//! A global left-right HMM is trained on all exemplar movements of one type. Each
//! exemplar HMM then starts from the global model: the first EM step uses the global
//! model's responsibilities `γₜᵏ(i)` on the exemplar's own sequences (eqs. 2-4 of paper
//! 03) — so state `i` keeps meaning the same phase of the movement in every exemplar —
//! and the means stay fixed after that first step (paper 02 §4.2); further steps (if
//! any) re-estimate only covariances and transitions. Paper 03 uses the single step
//! alone ([`SyncParams::extra_iterations`] = 0).

use crate::error::{Error, Result};
use crate::hmm::{BaumWelch, CovarianceKind, Hmm};
use crate::recognize::ExemplarGrid;
use serde::{Deserialize, Serialize};

/// Settings of the synchronised training (default: default Baum-Welch, no extra
/// iterations — paper 03's single synchronising step).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SyncParams {
    /// Baum-Welch settings of the global model.
    pub global: BaumWelch,
    /// EM iterations after the first exemplar step, with the means fixed.
    pub extra_iterations: usize,
}

/// The global model and one aligned model per exemplar group.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Synchronized {
    /// The model of all movements.
    pub global: Hmm,
    /// One model per group, in the order given; state `i` is aligned across them.
    pub exemplars: Vec<Hmm>,
}

/// Trains the global model from `init` on every sequence of every group, then the
/// aligned exemplar models (module docs). `groups[k]` holds exemplar `k`'s sequences
/// (row-major `T × dim` each).
pub fn train_synchronized(
    init: Hmm,
    groups: &[Vec<&[f64]>],
    params: &SyncParams,
) -> Result<Synchronized> {
    if groups.is_empty() || groups.iter().any(|g| g.is_empty()) {
        return Err(Error::Empty {
            what: "exemplar groups (each needs at least one sequence)",
        });
    }
    let all: Vec<&[f64]> = groups.iter().flatten().copied().collect();
    let mut global = init;
    params.global.fit(&mut global, &all)?;
    let mut ws = crate::hmm::Workspace::new();
    let mut exemplars = Vec::with_capacity(groups.len());
    for g in groups {
        let mut model = global.clone();
        // The single synchronising step: responsibilities of the global model.
        params.global.step(&mut model, g, &mut ws)?;
        if params.extra_iterations > 0 {
            let fixed_means = BaumWelch {
                max_iterations: params.extra_iterations,
                update_means: false,
                ..params.global.clone()
            };
            fixed_means.fit(&mut model, g)?;
        }
        exemplars.push(model);
    }
    Ok(Synchronized { global, exemplars })
}

/// The exemplar grid of `groups` with left-right duration HMMs and diagonal Gaussians:
/// the initial model from equal segments of every sequence
/// ([`Hmm::left_right_with_durations_from_segments`], `states` states staying
/// `durations = (min, max)` samples), 30 Baum-Welch iterations of the global model,
/// then the synchronised exemplars ([`train_synchronized`], no extra iterations);
/// variances floored at `variance_floor`. `groups[iv * us.len() + iu]` holds the
/// sequences (row-major `T × dim`) of the grid position `(us[iu], vs[iv])`.
///
/// # Errors
/// As [`Hmm::left_right_with_durations_from_segments`], [`train_synchronized`] and
/// [`ExemplarGrid::new`] (e.g. an empty group, a grid of another size).
pub fn train_exemplar_grid(
    groups: &[Vec<&[f64]>],
    us: Vec<f64>,
    vs: Vec<f64>,
    dim: usize,
    states: usize,
    durations: (usize, usize),
    variance_floor: f64,
) -> Result<ExemplarGrid> {
    let all: Vec<&[f64]> = groups.iter().flatten().copied().collect();
    let init = Hmm::left_right_with_durations_from_segments(
        &all,
        dim,
        states,
        durations.0,
        durations.1,
        CovarianceKind::Diagonal,
        variance_floor,
    )?;
    let params = SyncParams {
        global: BaumWelch {
            max_iterations: 30,
            covariance: CovarianceKind::Diagonal,
            variance_floor,
            ..BaumWelch::default()
        },
        extra_iterations: 0,
    };
    let s = train_synchronized(init, groups, &params)?;
    ExemplarGrid::new(us, vs, s.exemplars)
}
