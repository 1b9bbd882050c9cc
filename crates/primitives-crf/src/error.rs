//! The error type of `primitives-crf`.

/// Everything that can go wrong in `primitives-crf`; each variant carries the offending
/// value.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An input set is empty (no training samples, an empty sequence, ...).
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
    /// An invalid setting (C, gamma, regularisation, window sizes, ...).
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// A label outside the model's label set.
    #[error("unknown label {label} ({context})")]
    UnknownLabel {
        /// The label (its index or name).
        label: String,
        /// Where it was met.
        context: &'static str,
    },
    /// A class without training examples.
    #[error("class {class} has no training examples")]
    NoExamples {
        /// The class (index or name).
        class: String,
    },
    /// An optimiser stopped without converging where convergence is required.
    #[error("{what} did not converge after {iterations} iterations")]
    NotConverged {
        /// Which optimiser.
        what: &'static str,
        /// Iterations spent.
        iterations: usize,
    },
    /// An error from `oac-core` (alignment, trajectories, files).
    #[error(transparent)]
    Core(#[from] oac_core::Error),
    /// JSON (de)serialisation failed.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Checks that a setting is finite and positive.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<()> {
    if !value.is_finite() {
        Err(Error::NonFinite { what: name, value })
    } else if !(value > 0.0) {
        Err(Error::InvalidParameter {
            name,
            value,
            reason: "must be positive",
        })
    } else {
        Ok(())
    }
}
