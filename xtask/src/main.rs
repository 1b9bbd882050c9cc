//! `cargo xtask`: oac's task runner (matklad's xtask pattern).
//!
//! - `cargo xtask gen [NAME|all] [--seed N]` writes datasets deterministically into
//!   `datasets/generated/<name>/`, each with a `manifest.json`.
//! - `cargo xtask eval [PAPER|all] [--quick] [--check] [--seed N]` runs the papers'
//!   evaluation protocols, prints each table beside the paper's numbers, writes
//!   `docs/results/<paper>[.quick].{md,json}`, and with `--check` fails when a metric
//!   is worse than the committed baseline of the same mode beyond its tolerance.
//! - `cargo xtask demo [--quick] [--check] [--seed N]` runs the joint demo end to end
//!   (issue #10) and writes `docs/results/demo[.quick].{md,json}` and its MCAP file.
//!
//! Orchestration only: the algorithms and protocols live in the crates.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use xtask::{gen, registry, report};

#[derive(Parser)]
#[command(
    name = "cargo xtask",
    about = "oac task runner: datasets and paper evaluations"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Generate datasets into datasets/generated/.
    Gen {
        /// Dataset name, or `all`.
        #[arg(default_value = "all")]
        name: String,
        /// Base seed (each dataset documents how it derives its train/test seeds).
        #[arg(long, default_value_t = registry::DEFAULT_SEED)]
        seed: u64,
    },
    /// Run paper evaluations and write docs/results/.
    Eval {
        /// Paper id (e.g. `01`, `ude2007`, or the crate name), or `all`.
        #[arg(default_value = "all")]
        paper: String,
        /// Small sizes for CI; compared with the `.quick.json` baselines.
        #[arg(long)]
        quick: bool,
        /// Fail when a metric is worse than the committed baseline beyond its tolerance.
        #[arg(long)]
        check: bool,
        /// Base seed of the evaluation.
        #[arg(long, default_value_t = registry::DEFAULT_SEED)]
        seed: u64,
    },
    /// Run the joint demo end to end (issue #10): prints every pointing event, writes
    /// docs/results/demo[.quick].{md,json} and target/demo/demo[.quick].mcap.
    Demo {
        /// A shorter scene and training (3 events, 27 training movements).
        #[arg(long)]
        quick: bool,
        /// Fail when a metric is worse than the committed baseline beyond its tolerance.
        #[arg(long)]
        check: bool,
        /// Base seed (the test scene's seeds derive from it).
        #[arg(long, default_value_t = registry::DEFAULT_SEED)]
        seed: u64,
    },
    /// List the papers and datasets and whether they are implemented.
    List,
}

/// The workspace root (the parent of this crate's directory).
fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// Runs `papers`' evaluations into `docs/results/` (with `check`, against the committed
/// baselines: an error if a metric regressed).
fn run(
    root: &Path,
    papers: &[&registry::Paper],
    quick: bool,
    check: bool,
    seed: u64,
) -> Result<()> {
    let ctx = registry::EvalContext {
        root: root.to_path_buf(),
        quick,
        seed,
        git_commit: report::git_commit(root),
    };
    let outcome = report::run_evals(papers, &ctx, &root.join("docs").join("results"), check)?;
    if outcome.regressions > 0 {
        bail!(
            "{} metric(s) worse than the committed baseline (see above)",
            outcome.regressions
        );
    }
    Ok(())
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let root = workspace_root();
    match cli.command {
        Command::Gen { name, seed } => {
            let out = root.join("datasets").join("generated");
            let selected = registry::select_datasets(&name)?;
            gen::run(&selected, &out, seed)
        }
        Command::Eval {
            paper,
            quick,
            check,
            seed,
        } => run(&root, &registry::select_papers(&paper)?, quick, check, seed)
            .context("evaluation failed"),
        Command::Demo { quick, check, seed } => {
            run(&root, &[&registry::DEMO], quick, check, seed).context("demo failed")
        }
        Command::List => {
            registry::print_list();
            Ok(())
        }
    }
}
