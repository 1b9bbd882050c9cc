//! The error type of `gepf`.

/// Everything that can go wrong in `gepf`; each variant carries the offending value.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An input set is empty (no points, no particles, no correspondences, ...).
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
    #[error("non-finite value {value} in {what} (index {index})")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Index of the offending element.
        index: usize,
        /// The value.
        value: f64,
    },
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
    /// A model the method cannot use (no floating base, no shapes, ...).
    #[error("unsuitable model: {reason}")]
    Model {
        /// Why.
        reason: String,
    },
    /// An index (link, shape) outside its range.
    #[error("{what} index {index} out of range (< {len})")]
    OutOfRange {
        /// Which index.
        what: &'static str,
        /// The index.
        index: usize,
        /// The number of valid indices.
        len: usize,
    },
    /// An error from `oac-core` (input validation, geometry, files).
    #[error(transparent)]
    Core(#[from] oac_core::Error),
    /// An error from `robot-model` (URDF, kinematics, shapes).
    #[error(transparent)]
    Robot(#[from] robot_model::Error),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
