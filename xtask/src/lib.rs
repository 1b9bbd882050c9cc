//! The library behind `cargo xtask`: registries of papers and datasets, dataset
//! generation with manifests, and evaluation reports with baseline checks.
//! Orchestration only; the algorithms live in the crates.

pub mod figure;
pub mod gen;
pub mod registry;
pub mod report;
pub mod ude2007;
