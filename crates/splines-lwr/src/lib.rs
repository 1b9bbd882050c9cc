#![doc = include_str!("../README.md")]

pub mod banded;
pub mod bspline;
pub mod error;
pub mod eval;
pub mod knots;
pub mod lwr;
pub mod retiming;
pub mod sim;

pub use error::{Error, Result};
