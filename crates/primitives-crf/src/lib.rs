#![doc = include_str!("../README.md")]

pub mod error;
pub mod hmm;
pub mod labels;
pub mod scoring;
pub mod svm;

pub use error::{Error, Result};
