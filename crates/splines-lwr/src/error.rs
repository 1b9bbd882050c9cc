//! The error type of `splines-lwr`.

/// Everything that can go wrong in `splines-lwr`; each variant carries the offending
/// value.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A knot vector is not valid (not non-decreasing, wrong multiplicities, too short).
    #[error("invalid knot vector: {reason} (knot {index} = {value})")]
    InvalidKnots {
        /// What is wrong.
        reason: &'static str,
        /// Index of the offending knot.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A parameter lies outside a spline's domain.
    #[error("parameter {t} lies outside the spline domain [{start}, {end}]")]
    OutsideDomain {
        /// The parameter.
        t: f64,
        /// Domain start.
        start: f64,
        /// Domain end.
        end: f64,
    },
    /// A least-squares system is singular: some basis function has no data under it
    /// (the Schoenberg-Whitney condition fails) or the weights vanish.
    #[error("singular least-squares system: {reason}")]
    Singular {
        /// Which system and why, with the values involved.
        reason: String,
    },
    /// A query has no example with non-zero weight.
    #[error("query {query:?} lies outside the library's support (every kernel weight is zero)")]
    OutsideSupport {
        /// The goal asked for.
        query: Vec<f64>,
    },
    /// An invalid scalar parameter.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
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
    /// An input set is empty.
    #[error("{what} is empty")]
    Empty {
        /// What was empty.
        what: &'static str,
    },
    /// A value is NaN or infinite.
    #[error("non-finite value {value} in {what}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// An error from `oac-core`.
    #[error(transparent)]
    Core(#[from] oac_core::Error),
    /// An error from `robot-model` (IK, FK in the throwing simulator).
    #[error(transparent)]
    Robot(#[from] robot_model::Error),
    /// JSON (de)serialisation of a library failed.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
