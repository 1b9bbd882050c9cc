#![doc = include_str!("../README.md")]

pub mod crf;
pub mod dataset;
pub mod error;
pub mod eval;
pub mod features;
pub mod hmm;
pub mod labels;
pub mod lbfgs;
pub mod scoring;
pub mod svm;

pub use error::{Error, Result};
