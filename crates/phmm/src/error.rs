//! The error type of `phmm`.

/// Everything that can go wrong in `phmm`; each variant carries the offending value.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An input set is empty (no training sequences, no states, ...).
    #[error("{what} is empty")]
    Empty {
        /// What was empty.
        what: &'static str,
    },
    /// Sizes that must agree do not.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Where.
        what: &'static str,
        /// Required size.
        expected: usize,
        /// Given size.
        got: usize,
    },
    /// A value is NaN or infinite.
    #[error("non-finite value {value} in {what}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// An invalid parameter (probabilities, durations, state counts, ...).
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// A sequence cannot be produced by the model (too short for the minimum-duration
    /// path of a left-right model, zero probability everywhere, ...).
    #[error("sequence of length {len} has zero probability under the model: {reason}")]
    ImpossibleSequence {
        /// Sequence length.
        len: usize,
        /// Why.
        reason: &'static str,
    },
    /// An error from `oac-core` (Gaussians, trajectories, files).
    #[error(transparent)]
    Core(#[from] oac_core::Error),
    /// An error from `robot-model` (the motion generator).
    #[error(transparent)]
    Robot(#[from] robot_model::Error),
    /// JSON (de)serialisation failed.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
