//! The registries of papers (evaluations) and datasets (generators).
//!
//! A method crate that implements its paper adds its protocol here: an
//! [`EvalFn`] that returns a [`Report`], and the generators its datasets need.

use crate::report::Report;
use anyhow::{bail, Result};
use std::path::{Path, PathBuf};

/// Default base seed of `gen` and `eval`.
pub const DEFAULT_SEED: u64 = 2008;

/// What an evaluation is given.
#[derive(Debug, Clone)]
pub struct EvalContext {
    /// Workspace root.
    pub root: PathBuf,
    /// Small sizes (CI) instead of the paper's.
    pub quick: bool,
    /// Base seed.
    pub seed: u64,
    /// Commit being evaluated (recorded in the report).
    pub git_commit: String,
}

impl EvalContext {
    /// The default dataset `name`, generated on demand into `datasets/generated/`
    /// with this context's seed (see [`crate::gen::ensure`]); returns its directory
    /// and manifest, whose hash the report records.
    pub fn dataset(&self, name: &str) -> Result<(PathBuf, crate::gen::Manifest)> {
        let Some(d) = DATASETS.iter().find(|d| d.name == name) else {
            bail!("no dataset named {name:?}");
        };
        let Some(generate) = d.generate else {
            bail!("dataset {name} is not implemented yet (issue #{})", d.issue);
        };
        let out = self.root.join("datasets").join("generated");
        let manifest = crate::gen::ensure(name, d.version, generate, &out, self.seed)?;
        Ok((out.join(name), manifest))
    }
}

/// An evaluation protocol: runs a paper's experiments and returns its report.
pub type EvalFn = fn(&EvalContext) -> Result<Report>;

/// A dataset generator: writes its files into the given directory and returns the
/// parameters to record in the manifest.
pub type GenFn = fn(dir: &Path, seed: u64) -> Result<serde_json::Value>;

/// One of the report's papers.
pub struct Paper {
    /// Short id, the file stem of `docs/results/` (`ude2007`).
    pub id: &'static str,
    /// The paper's number in the report (`01`), also accepted as a selector.
    pub number: &'static str,
    /// Paper title and venue.
    pub title: &'static str,
    /// The crate implementing it.
    pub krate: &'static str,
    /// The issue that implements it.
    pub issue: u32,
    /// Its protocol, once implemented.
    pub eval: Option<EvalFn>,
}

/// A dataset `cargo xtask gen` can write.
pub struct Dataset {
    /// Directory name under `datasets/generated/`.
    pub name: &'static str,
    /// What it holds.
    pub description: &'static str,
    /// The issue that implements its generator.
    pub issue: u32,
    /// Generator version: bump it whenever the generator's output changes, so cached
    /// datasets in `datasets/generated/` are regenerated.
    pub version: u32,
    /// The generator, once implemented.
    pub generate: Option<GenFn>,
}

/// Every paper of the report, in the report's order.
pub const PAPERS: &[Paper] = &[
    Paper {
        id: "ude2007",
        number: "01",
        title: "Ude et al., Synthesizing goal-directed actions from a library of example movements (Humanoids 2007)",
        krate: "splines-lwr",
        issue: 4,
        eval: Some(crate::ude2007::eval),
    },
    Paper {
        id: "herzog2008",
        number: "02",
        title: "Herzog, Krüger, Grest, Parametric HMMs for recognition and synthesis of movements (tech. report 2008)",
        krate: "phmm",
        issue: 5,
        eval: Some(crate::herzog2008::eval),
    },
    Paper {
        id: "herzog2007",
        number: "03",
        title: "Herzog, Krüger, Grest, Exemplar-based parametric HMMs (VMV 2007)",
        krate: "phmm",
        issue: 5,
        eval: Some(crate::herzog2007::eval),
    },
    Paper {
        id: "azad2007",
        number: "04",
        title: "Azad et al., Stereo-based markerless human motion capture for humanoid robot systems (ICRA 2007)",
        krate: "mocap-pf",
        issue: 8,
        eval: Some(crate::azad2007::eval),
    },
    Paper {
        id: "grest2007",
        number: "05",
        title: "Grest & Krüger, Gradient-enhanced particle filter for vision-based motion capture (2007)",
        krate: "gepf",
        issue: 9,
        eval: Some(crate::grest2007::eval),
    },
    Paper {
        id: "romero2008",
        number: "06",
        title: "Romero, Kragic, Kyrki, Argyros, DTW for binocular hand tracking and reconstruction (ICRA 2008)",
        krate: "contour-dtw",
        issue: 7,
        eval: Some(crate::romero2008::eval),
    },
    Paper {
        id: "martinez2008",
        number: "07",
        title: "Martínez & Kragic, Modeling and recognition of actions through motor primitives (ICRA 2008)",
        krate: "primitives-crf",
        issue: 6,
        eval: Some(crate::martinez2008::eval),
    },
];

/// The report's joint demo (`cargo xtask demo`, not part of `eval all`: it trains on
/// rendered and tracked scenes for minutes).
pub const DEMO: Paper = Paper {
    id: "demo",
    number: "10",
    title:
        "The report's joint demo: a person points at the table, the robot reaches there (issue #10)",
    krate: "oac-demo",
    issue: 10,
    eval: Some(crate::demo::eval),
};

/// Every dataset `gen` knows.
pub const DATASETS: &[Dataset] = &[
    Dataset {
        name: "throwing",
        description: "ball-throwing example movements and goals (paper 01)",
        issue: 4,
        version: 1,
        generate: Some(crate::ude2007::generate_throwing),
    },
    Dataset {
        name: "pointing",
        description: "pointing and grasping arm movements parameterised by table positions (papers 02, 03)",
        issue: 5,
        version: 1,
        generate: Some(crate::herzog2008::generate_pointing),
    },
    Dataset {
        name: "primitives",
        description: "magnetic hand-sensor sequences of manipulation actions with primitive labels (paper 07)",
        issue: 6,
        version: 1,
        generate: Some(crate::martinez2008::generate_primitives),
    },
    Dataset {
        name: "hand-contours",
        description: "stereo hand-contour sequences with ground-truth correspondences (paper 06)",
        issue: 7,
        version: 1,
        generate: Some(crate::romero2008::generate_hand_contours),
    },
    Dataset {
        name: "stereo-upper-body",
        description: "rendered stereo sequences of upper-body motion with ground truth (paper 04)",
        issue: 8,
        version: 1,
        generate: None,
    },
    Dataset {
        name: "depth-body",
        description: "synthetic depth sequences of articulated motion with ground truth (paper 05)",
        issue: 9,
        version: 1,
        generate: None,
    },
];

/// Papers matching `sel`: `all`, an id (`ude2007`), its two-digit number, or a crate name.
pub fn select_papers(sel: &str) -> Result<Vec<&'static Paper>> {
    select(PAPERS, sel, |p| {
        sel == p.id || sel == p.krate || sel == p.number
    })
}

/// Datasets matching `sel`: `all` or a name.
pub fn select_datasets(sel: &str) -> Result<Vec<&'static Dataset>> {
    select(DATASETS, sel, |d| sel == d.name)
}

fn select<T>(all: &'static [T], sel: &str, pred: impl Fn(&T) -> bool) -> Result<Vec<&'static T>> {
    if sel == "all" {
        return Ok(all.iter().collect());
    }
    let found: Vec<_> = all.iter().filter(|x| pred(x)).collect();
    if found.is_empty() {
        bail!("unknown name {sel:?}; `cargo xtask list` shows the papers and datasets");
    }
    Ok(found)
}

/// Prints both registries with their status.
pub fn print_list() {
    println!("papers (cargo xtask eval <id>):");
    for p in PAPERS {
        let status = if p.eval.is_some() {
            "implemented".to_string()
        } else {
            format!("not implemented yet (issue #{})", p.issue)
        };
        println!("  {:<18} {:<15} {status}\n      {}", p.id, p.krate, p.title);
    }
    println!("datasets (cargo xtask gen <name>):");
    for d in DATASETS {
        let status = if d.generate.is_some() {
            "implemented".to_string()
        } else {
            format!("not implemented yet (issue #{})", d.issue)
        };
        println!("  {:<18} {status}\n      {}", d.name, d.description);
    }
}
