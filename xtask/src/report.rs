//! Evaluation reports: the JSON layout of CONVENTIONS.md, Markdown tables, and the
//! `--check` regression comparison against committed baselines.
//!
//! A report's `metrics` is one flat object; each entry is
//! `{"value", "paper", "unit", "better", "tol", "check"}`. `tol` is absolute, in the
//! metric's unit: `--check` fails when `value` is worse than the baseline's value by
//! more than the *baseline's* `tol` (a run cannot loosen its own tolerance).

use crate::figure::{Figure, HeatMap, RgbImageFig};
use crate::registry::{EvalContext, Paper};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// Which direction of a metric is an improvement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Better {
    /// Smaller is better (errors, times).
    Lower,
    /// Larger is better (accuracies, rates).
    Higher,
}

/// One measured figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metric {
    /// Our value.
    pub value: f64,
    /// The paper's value, if it reports one.
    pub paper: Option<f64>,
    /// Unit as printed (`cm`, `deg`, `%`, `s`, ...).
    pub unit: String,
    /// Improvement direction.
    pub better: Better,
    /// Allowed worsening (absolute, in `unit`) before `--check` fails; must be finite
    /// (JSON has no infinity) — use `check: false` for figures not to compare.
    pub tol: f64,
    /// `false` for figures `--check` ignores (timings on noisy machines).
    #[serde(default = "yes")]
    pub check: bool,
}

fn yes() -> bool {
    true
}

/// A table as the paper prints it; cells are free text (use [`Table::cell`] for
/// `paper | ours | Δ` cells of a metric).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Caption (the paper's table number and title).
    pub caption: String,
    /// Column headers.
    pub header: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<String>>,
}

/// The result of one paper's evaluation: what `docs/results/<paper>.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Paper id (`ude2007`).
    pub paper: String,
    /// Paper title.
    pub title: String,
    /// Quick (CI) or full run.
    pub quick: bool,
    /// Base seed.
    pub seed: u64,
    /// Commit evaluated.
    pub git_commit: String,
    /// Protocol details: seeds, sizes, dataset manifest hashes, ...
    pub protocol: serde_json::Value,
    /// The flat metrics object.
    pub metrics: BTreeMap<String, Metric>,
    /// Tables for the Markdown page (not compared by `--check`).
    #[serde(default)]
    pub tables: Vec<Table>,
    /// Free-text notes: deviations from the paper and why.
    #[serde(default)]
    pub notes: Vec<String>,
    /// Wall time of the evaluation (s).
    #[serde(default)]
    pub wall_time_s: f64,
    /// Figures, written as `fig/<stem>-<name>.png` beside the page (not in the JSON).
    #[serde(skip)]
    pub figures: Vec<Figure>,
    /// Heat maps, written like the figures.
    #[serde(skip)]
    pub heatmaps: Vec<HeatMap>,
    /// RGB pictures (camera images with overlays), written like the figures at their
    /// own size (not in the JSON, so a baseline without them parses).
    #[serde(skip)]
    pub images: Vec<RgbImageFig>,
}

impl Table {
    /// A `paper | ours | Δ` cell for a metric, formatted with `digits` decimals.
    pub fn cell(metric: &Metric, digits: usize) -> String {
        match metric.paper {
            Some(p) => format!(
                "{p:.digits$} | {:.digits$} | {:+.digits$}",
                metric.value,
                metric.value - p
            ),
            None => format!("— | {:.digits$} | —", metric.value),
        }
    }
}

/// One regression found by [`check_against`].
#[derive(Debug, Clone, PartialEq)]
pub struct Regression {
    /// Metric name.
    pub metric: String,
    /// What went wrong.
    pub message: String,
}

/// Compares `new` with the committed `baseline` of the same mode.
///
/// A checked baseline metric regresses when it is missing from `new`, is not finite,
/// or is worse than the baseline by more than the baseline's `tol`.
pub fn check_against(new: &Report, baseline: &Report) -> Vec<Regression> {
    let mut out = Vec::new();
    if new.quick != baseline.quick {
        out.push(Regression {
            metric: "<mode>".into(),
            message: format!(
                "baseline is a {} run, this is a {} run",
                mode(baseline.quick),
                mode(new.quick)
            ),
        });
        return out;
    }
    if new.seed != baseline.seed {
        out.push(Regression {
            metric: "<seed>".into(),
            message: format!(
                "baseline was run with seed {}, this run with seed {}: not comparable",
                baseline.seed, new.seed
            ),
        });
        return out;
    }
    for (name, base) in &baseline.metrics {
        if !base.check {
            continue;
        }
        let Some(m) = new.metrics.get(name) else {
            out.push(Regression {
                metric: name.clone(),
                message: "missing from this run".into(),
            });
            continue;
        };
        let worse_by = match base.better {
            Better::Lower => m.value - base.value,
            Better::Higher => base.value - m.value,
        };
        if !m.value.is_finite() || worse_by > base.tol {
            out.push(Regression {
                metric: name.clone(),
                message: format!(
                    "{} {} vs. baseline {} {} ({} is better, tolerance {})",
                    m.value,
                    m.unit,
                    base.value,
                    base.unit,
                    match base.better {
                        Better::Lower => "lower",
                        Better::Higher => "higher",
                    },
                    base.tol
                ),
            });
        }
    }
    out
}

fn mode(quick: bool) -> &'static str {
    if quick {
        "quick"
    } else {
        "full"
    }
}

/// The Markdown page of a report.
pub fn to_markdown(r: &Report) -> String {
    let mut s = format!("# {} — {}\n\n", r.paper, r.title);
    s += &format!(
        "Generated by `cargo xtask {}{}` (seed {}, commit `{}`, {:.1} s). Do not edit by hand.\n\n",
        // The joint demo has its own command; the papers are evaluations.
        if r.paper == "demo" {
            "demo".to_string()
        } else {
            format!("eval {}", r.paper)
        },
        if r.quick { " --quick" } else { "" },
        r.seed,
        r.git_commit,
        r.wall_time_s
    );
    for t in &r.tables {
        s += &format!("## {}\n\n", t.caption);
        s += &format!("| {} |\n", t.header.join(" | "));
        s += &format!("|{}\n", "---|".repeat(t.header.len()));
        for row in &t.rows {
            s += &format!("| {} |\n", row.join(" | "));
        }
        s += "\n";
    }
    let figs = r
        .figures
        .iter()
        .map(|f| (&f.title, &f.name))
        .chain(r.heatmaps.iter().map(|h| (&h.title, &h.name)))
        .chain(r.images.iter().map(|i| (&i.title, &i.name)));
    for (title, name) in figs {
        s += &format!("![{title}](fig/{}-{name}.png)\n\n", stem(&r.paper, r.quick));
    }
    s += "## Metrics\n\n| metric | paper | ours | Δ | unit | better | tol |\n|---|---|---|---|---|---|---|\n";
    for (name, m) in &r.metrics {
        let (paper, delta) = match m.paper {
            Some(p) => (format!("{p:.4}"), format!("{:+.4}", m.value - p)),
            None => ("—".into(), "—".into()),
        };
        let tol = if m.check {
            format!("{}", m.tol)
        } else {
            "not checked".into()
        };
        s += &format!(
            "| {name} | {paper} | {:.4} | {delta} | {} | {} | {tol} |\n",
            m.value,
            m.unit,
            match m.better {
                Better::Lower => "lower",
                Better::Higher => "higher",
            }
        );
    }
    if !r.notes.is_empty() {
        s += "\n## Notes\n\n";
        for n in &r.notes {
            s += &format!("- {n}\n");
        }
    }
    s += &format!(
        "\n## Protocol\n\n```json\n{}\n```\n",
        serde_json::to_string_pretty(&r.protocol).unwrap_or_default()
    );
    s
}

/// File stem of a report: `<paper>` or `<paper>.quick`.
pub fn stem(paper: &str, quick: bool) -> String {
    if quick {
        format!("{paper}.quick")
    } else {
        paper.to_string()
    }
}

/// What a run of several evaluations came to.
#[derive(Debug, Default)]
pub struct Outcome {
    /// Papers evaluated.
    pub evaluated: usize,
    /// Papers not implemented yet.
    pub not_implemented: usize,
    /// Metrics worse than their baselines.
    pub regressions: usize,
}

/// Runs the selected evaluations, prints their tables, writes their pages and, with
/// `check`, compares them with the committed baselines.
///
/// With `check` the committed baseline is read *before* anything is written, and a
/// missing baseline is an error; without `check` the new report becomes the baseline.
pub fn run_evals(
    papers: &[&Paper],
    ctx: &EvalContext,
    results_dir: &Path,
    check: bool,
) -> Result<Outcome> {
    let mut outcome = Outcome::default();
    for p in papers {
        let Some(eval) = p.eval else {
            println!(
                "{:<16} not implemented yet: crate `{}` is filled by issue #{}; nothing to evaluate.",
                p.id, p.krate, p.issue
            );
            outcome.not_implemented += 1;
            continue;
        };
        let stem = stem(p.id, ctx.quick);
        let json_path = results_dir.join(format!("{stem}.json"));
        let baseline = if check {
            let text = std::fs::read_to_string(&json_path).with_context(|| {
                format!(
                    "--check needs the committed baseline {}; run without --check and commit it",
                    json_path.display()
                )
            })?;
            Some(
                serde_json::from_str::<Report>(&text)
                    .with_context(|| format!("parsing baseline {}", json_path.display()))?,
            )
        } else {
            None
        };
        println!("== {} — {}", p.id, p.title);
        let start = Instant::now();
        let mut report = eval(ctx).with_context(|| format!("evaluating {}", p.id))?;
        report.wall_time_s = start.elapsed().as_secs_f64();
        print!("{}", to_markdown(&report));
        outcome.evaluated += 1;
        if let Some(base) = baseline {
            let regs = check_against(&report, &base);
            for r in &regs {
                println!("REGRESSION {} / {}: {}", p.id, r.metric, r.message);
            }
            if regs.is_empty() {
                println!(
                    "check {}: all metrics within tolerance of the baseline",
                    p.id
                );
            }
            outcome.regressions += regs.len();
            // The committed baseline stays as it is; write this run beside it.
            write_report(&report, results_dir, &format!("{stem}.check"))?;
        } else {
            write_report(&report, results_dir, &stem)?;
        }
    }
    println!(
        "eval: {} evaluated, {} not implemented yet{}",
        outcome.evaluated,
        outcome.not_implemented,
        if check {
            format!(", {} regression(s)", outcome.regressions)
        } else {
            String::new()
        }
    );
    Ok(outcome)
}

/// Writes `<stem>.json` and `<stem>.md`, each through a temporary file and a rename,
/// so an interrupted run never leaves a half-written baseline.
pub fn write_report(r: &Report, dir: &Path, stem: &str) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    if !r.figures.is_empty() || !r.heatmaps.is_empty() || !r.images.is_empty() {
        let fig_dir = dir.join("fig");
        std::fs::create_dir_all(&fig_dir)?;
        for f in &r.figures {
            f.write_png(&fig_dir.join(format!("{stem}-{}.png", f.name)), 900, 560)?;
        }
        for h in &r.heatmaps {
            h.write_png(&fig_dir.join(format!("{stem}-{}.png", h.name)), 1000, 560)?;
        }
        for i in &r.images {
            i.write_png(&fig_dir.join(format!("{stem}-{}.png", i.name)))?;
        }
    }
    let json = serde_json::to_string_pretty(r)? + "\n";
    write_atomic(&dir.join(format!("{stem}.json")), json.as_bytes())?;
    write_atomic(&dir.join(format!("{stem}.md")), to_markdown(r).as_bytes())
}

/// Writes a file via a temporary sibling and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let Some(name) = path.file_name() else {
        bail!("not a file path: {}", path.display());
    };
    let tmp = path.with_file_name(format!(".{}.tmp", name.to_string_lossy()));
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming onto {}", path.display()))
}

/// A progress bar on stderr for a step of `len` items (hidden when stderr is not a
/// terminal, as in CI). Evaluations use it for anything longer than a few seconds.
pub fn progress(len: u64, message: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{msg:>24} [{bar:40}] {pos}/{len} ({elapsed}, eta {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(message.to_string());
    bar
}

/// `git rev-parse HEAD` of the workspace, or `unknown`; with `+dirty` appended when
/// tracked files other than the results themselves (`docs/results/`) differ from it,
/// so a report never names a commit whose code did not make it.
pub fn git_commit(root: &Path) -> String {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .current_dir(root)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let Some(head) = git(&["rev-parse", "HEAD"]) else {
        return "unknown".into();
    };
    let changed = git(&[
        "status",
        "--porcelain",
        "--untracked-files=no",
        "--",
        ".",
        ":(exclude)docs/results",
    ]);
    match changed {
        Some(c) if c.is_empty() => head,
        _ => format!("{head}+dirty"),
    }
}
