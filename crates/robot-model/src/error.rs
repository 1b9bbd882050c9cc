//! The error type of `robot-model`.

/// Everything that can go wrong in `robot-model`; each variant names the offending
/// element and value.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The URDF text could not be parsed (XML or schema error from `urdf-rs`).
    #[error("URDF parse error: {reason}")]
    UrdfParse {
        /// The parser's message.
        reason: String,
    },
    /// A URDF file could not be read.
    #[error("cannot read URDF {path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The model has no links.
    #[error("the model has no links")]
    NoLinks,
    /// Two links or two joints share a name.
    #[error("duplicate {what} name {name:?}")]
    DuplicateName {
        /// `link`, `joint` or `point`.
        what: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A joint refers to a link that does not exist.
    #[error("joint {joint:?} names {role} link {link:?}, which does not exist")]
    MissingLink {
        /// The joint.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// A link is the child of more than one joint.
    #[error("link {link:?} is the child of both joint {first:?} and joint {second:?}")]
    MultipleParents {
        /// The link.
        link: String,
        /// One parent joint.
        first: String,
        /// Another parent joint.
        second: String,
    },
    /// The tree does not have exactly one root link.
    #[error("a kinematic tree needs exactly one root link; found {roots:?}")]
    RootCount {
        /// The links without a parent joint (empty when every link has one: a cycle).
        roots: Vec<String>,
    },
    /// Some links are not reachable from the root: they form a cycle.
    #[error("links {links:?} form a cycle (not reachable from the root)")]
    Cycle {
        /// The links on or below the cycle.
        links: Vec<String>,
    },
    /// A joint's axis is zero or not finite.
    #[error("joint {joint:?} has an invalid axis {axis:?}")]
    InvalidAxis {
        /// The joint.
        joint: String,
        /// The axis as given.
        axis: [f64; 3],
    },
    /// A number in the model (origin, limit, size, mimic factor) is not valid.
    #[error("{element:?}: invalid {field} = {value} ({reason})")]
    InvalidValue {
        /// The joint or link.
        element: String,
        /// The field.
        field: &'static str,
        /// The value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// A joint type this crate does not support.
    #[error("joint {joint:?} has unsupported type {kind}")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A mimic joint refers to a joint that does not exist or is not an active joint.
    #[error("mimic joint {joint:?} follows {source_joint:?}: {reason}")]
    InvalidMimic {
        /// The mimic joint.
        joint: String,
        /// The joint it follows.
        source_joint: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// No link with this name.
    #[error("no link named {name:?}")]
    UnknownLink {
        /// The name looked up.
        name: String,
    },
    /// No joint with this name.
    #[error("no joint named {name:?}")]
    UnknownJoint {
        /// The name looked up.
        name: String,
    },
    /// A joint that must be active (moving, not a mimic) is not.
    #[error("joint {joint:?} is not an active joint ({reason})")]
    NotActive {
        /// The joint.
        joint: String,
        /// Why (fixed, mimic, ...).
        reason: &'static str,
    },
    /// No attached point with this name.
    #[error("no point named {name:?}")]
    UnknownPoint {
        /// The name looked up.
        name: String,
    },
    /// A joint vector has the wrong length.
    #[error("joint vector has {got} values, the model has {expected} degrees of freedom")]
    JointVectorLength {
        /// Degrees of freedom of the model.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A joint value is NaN or infinite.
    #[error("joint {joint:?} has non-finite value {value}")]
    NonFiniteJoint {
        /// The joint.
        joint: String,
        /// The value.
        value: f64,
    },
    /// A joint value lies outside the joint's limits (strict checking).
    #[error("joint {joint:?} = {value} lies outside its limits [{lower}, {upper}]")]
    JointOutOfLimit {
        /// The joint.
        joint: String,
        /// The value.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A buffer passed in has the wrong size.
    #[error("{what} has {got} entries, expected {expected}")]
    BufferSize {
        /// Which buffer.
        what: &'static str,
        /// Required size.
        expected: usize,
        /// Size given.
        got: usize,
    },
    /// An invalid solver or query parameter.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// A value is NaN or infinite (an object pose, a shape pose from a kinematic
    /// state).
    #[error("non-finite value {value} in {what} (index {index})")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Index of the offending element (see the function's documentation).
        index: usize,
        /// The value.
        value: f64,
    },
    /// An error from `oac-core`.
    #[error(transparent)]
    Core(#[from] oac_core::Error),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
