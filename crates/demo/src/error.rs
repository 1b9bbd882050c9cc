//! The error type of `oac-demo`.

/// Everything that can go wrong in the demo pipeline; each variant carries the
/// offending value, or wraps the error of the crate it came from.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A setting is out of its range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// An input set is empty.
    #[error("{what} is empty")]
    Empty {
        /// What was empty.
        what: &'static str,
    },
    /// A model lacks a joint the pipeline needs, or two models disagree.
    #[error("model mismatch: {reason}")]
    Model {
        /// Why.
        reason: String,
    },
    /// From `oac-core`.
    #[error(transparent)]
    Core(#[from] oac_core::Error),
    /// From `robot-model`.
    #[error(transparent)]
    Robot(#[from] robot_model::Error),
    /// From `phmm`.
    #[error(transparent)]
    Phmm(#[from] phmm::Error),
    /// From `mocap-pf`.
    #[error(transparent)]
    MocapPf(#[from] mocap_pf::Error),
    /// From `splines-lwr`.
    #[error(transparent)]
    Splines(#[from] splines_lwr::Error),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
