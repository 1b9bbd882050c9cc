//! The error type of `oac-core`.

use std::path::PathBuf;

/// Everything that can go wrong in `oac-core`.
///
/// Each variant carries the offending value, so a caller can report it without
/// re-deriving it. Method crates wrap this type with
/// `#[error(transparent)] Core(#[from] oac_core::Error)`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A set that must hold at least one element was empty.
    #[error("{what} is empty")]
    Empty {
        /// What was empty.
        what: &'static str,
    },
    /// Two sizes that must agree do not.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Where the mismatch was found.
        what: &'static str,
        /// The size required.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// A value that must be finite was NaN or infinite.
    #[error("non-finite value {value} in {what} at index {index}")]
    NonFinite {
        /// Which input held the value.
        what: &'static str,
        /// Flat index of the value in that input.
        index: usize,
        /// The value itself (NaN or ±inf).
        value: f64,
    },
    /// Time stamps that must increase strictly do not.
    #[error("time stamps must increase strictly: t[{index}] = {value} s follows {previous} s")]
    NonMonotonicTime {
        /// Index of the offending time stamp.
        index: usize,
        /// The time stamp before it.
        previous: f64,
        /// The offending time stamp.
        value: f64,
    },
    /// A scalar parameter lies outside its admissible range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name as in the API.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What the parameter must satisfy.
        reason: &'static str,
    },
    /// An index lies outside `0..len`.
    #[error("{what} index {index} is out of range 0..{len}")]
    IndexOutOfRange {
        /// What was indexed.
        what: &'static str,
        /// The index given.
        index: usize,
        /// The number of elements.
        len: usize,
    },
    /// A query time lies outside the time span of the data.
    #[error("time {t} s lies outside [{start}, {end}] s")]
    TimeOutOfRange {
        /// The query time.
        t: f64,
        /// First time stamp.
        start: f64,
        /// Last time stamp.
        end: f64,
    },
    /// A matrix that must be symmetric is not.
    #[error("{what} is not symmetric: max |A - Aᵀ| = {asymmetry}")]
    NotSymmetric {
        /// Which matrix.
        what: &'static str,
        /// Largest absolute difference among the mirrored entries that fail the check.
        asymmetry: f64,
    },
    /// A matrix that must be symmetric positive definite is not.
    #[error("{what} is not positive definite: smallest eigenvalue {min_eigenvalue}")]
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
        /// Its smallest eigenvalue.
        min_eigenvalue: f64,
    },
    /// Names that must be unique are not.
    #[error("duplicate name {name:?} in {what}")]
    DuplicateName {
        /// Where the names live.
        what: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A named item does not exist.
    #[error("no {what} named {name:?}")]
    UnknownName {
        /// The kind of item looked up.
        what: &'static str,
        /// The name looked up.
        name: String,
    },
    /// A marker needed for a computation is missing in a frame.
    #[error("marker {name:?} is missing in frame {frame}")]
    MissingMarker {
        /// Marker name.
        name: String,
        /// Frame index.
        frame: usize,
    },
    /// Geometry without a unique answer (zero baseline, parallel rays, point at infinity, ...).
    #[error("degenerate geometry: {reason}")]
    DegenerateGeometry {
        /// What made it degenerate, with the values involved.
        reason: String,
    },
    /// A point to be projected does not lie in front of the camera.
    #[error("point at depth {depth} m is not in front of the camera")]
    BehindCamera {
        /// Its z coordinate in the camera frame.
        depth: f64,
    },
    /// An iterative method did not converge.
    #[error("{what} did not converge after {iterations} iterations (residual {residual})")]
    NoConvergence {
        /// Which method.
        what: &'static str,
        /// Iterations spent.
        iterations: usize,
        /// Residual at the end.
        residual: f64,
    },
    /// No admissible alignment path exists (band too narrow, all costs infinite, ...).
    #[error("no admissible alignment path: {reason}")]
    NoPath {
        /// Why, with the sizes involved.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("I/O error on {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP container is corrupt, truncated or not MCAP.
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    /// An MCAP file is well-formed but its content is not what oac writes.
    #[error("malformed MCAP content on topic {topic:?}: {reason}")]
    MalformedContent {
        /// The topic (or "" for the file as a whole).
        topic: String,
        /// What is wrong.
        reason: String,
    },
    /// A topic asked for is not in the file.
    #[error("topic {topic:?} not found (topics present: {present:?})")]
    MissingTopic {
        /// The topic asked for.
        topic: String,
        /// The topics the file holds.
        present: Vec<String>,
    },
    /// JSON (de)serialisation failed.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// A motion clip as a whole is malformed (no frames, unknown loop mode, ...).
    #[error("malformed motion clip: {reason}")]
    MalformedClip {
        /// What is wrong, with the values involved.
        reason: String,
    },
    /// A frame of a motion clip is malformed: wrong number of values, a non-finite
    /// value, a quaternion too far from unit length, or a non-positive frame duration.
    #[error("motion clip frame {frame}, {field}: {reason}")]
    MalformedClipFrame {
        /// Index of the frame in the clip.
        frame: usize,
        /// The field of the frame (`"dt"`, `"root_rotation"`, `"right_knee"`, ...).
        field: &'static str,
        /// What is wrong, with the values involved.
        reason: String,
    },
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Checks that every value is finite; `what` names the input in the error.
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::NonFinite {
            what,
            index,
            value: values[index],
        }),
    }
}

/// Checks that time stamps are finite and strictly increasing.
pub(crate) fn check_times(times: &[f64]) -> Result<()> {
    check_finite("time stamps", times)?;
    for (index, w) in times.windows(2).enumerate() {
        if w[1] <= w[0] {
            return Err(Error::NonMonotonicTime {
                index: index + 1,
                previous: w[0],
                value: w[1],
            });
        }
    }
    Ok(())
}
