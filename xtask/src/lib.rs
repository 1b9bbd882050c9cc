//! The library behind `cargo xtask`: registries of papers and datasets, dataset
//! generation with manifests, and evaluation reports with baseline checks.
//! Orchestration only; the algorithms live in the crates.

pub mod azad2007;
pub mod demo;
pub mod figure;
pub mod gen;
pub mod grest2007;
pub mod herzog2007;
pub mod herzog2008;
pub mod martinez2008;
pub mod registry;
pub mod report;
pub mod romero2008;
pub mod ude2007;
