#![doc = include_str!("../README.md")]

pub mod error;
pub mod svm;

pub use error::{Error, Result};
