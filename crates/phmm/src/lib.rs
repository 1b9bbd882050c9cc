#![doc = include_str!("../README.md")]

pub mod dataset;
pub mod error;
pub mod eval2007;
pub mod eval2008;
pub mod hmm;
pub mod interp;
pub mod recognize;
pub mod sync;
pub mod synthesis;
pub mod wilson;

pub use error::{Error, Result};
pub use hmm::{
    BaumWelch, CovarianceKind, Emission, FitReport, Hmm, Posteriors, Sample, Transitions,
    ViterbiPath, Workspace,
};
pub use interp::interpolate;
pub use sync::{train_exemplar_grid, train_synchronized, SyncParams, Synchronized};
pub use synthesis::synthesize;
