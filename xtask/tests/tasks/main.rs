//! Tests of the task runner's library: reports and their checks, figures, dataset
//! generation and the paper registry.
//!
//! One test binary for all of them (one link), and the library itself has no unit
//! tests, so `cargo test` and `cargo xtask` share one compiled xtask library (CI time).
#![allow(clippy::unwrap_used)]

mod azad2007;
mod figure;
mod gen;
mod registry;
mod report;
mod romero2008;
