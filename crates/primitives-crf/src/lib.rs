#![doc = include_str!("../README.md")]

/// Errors of `primitives-crf`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An error from `oac-core` (input validation, geometry, files).
    #[error(transparent)]
    Core(#[from] oac_core::Error),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
