//! The error type of `mocap-pf`.

/// Everything that can go wrong in `mocap-pf`; each variant carries the offending value.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An input set is empty (no particles, no pixels, no frames, ...).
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
    /// Two images (or an image and a buffer) that must have the same size do not.
    #[error("image size mismatch in {what}: expected {expected:?}, got {got:?} (width, height)")]
    ImageSizeMismatch {
        /// Where.
        what: &'static str,
        /// Required `(width, height)`.
        expected: (usize, usize),
        /// Given `(width, height)`.
        got: (usize, usize),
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
    /// Geometry that the operation cannot use (a camera that sees nothing, a zero-size
    /// shape, coincident points, ...).
    #[error("degenerate {what}: {reason}")]
    Degenerate {
        /// Which input.
        what: &'static str,
        /// Why it is degenerate.
        reason: &'static str,
    },
    /// An error from `oac-core` (input validation, geometry, files).
    #[error(transparent)]
    Core(#[from] oac_core::Error),
    /// An error from `robot-model` (URDF, kinematics).
    #[error(transparent)]
    Robot(#[from] robot_model::Error),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
