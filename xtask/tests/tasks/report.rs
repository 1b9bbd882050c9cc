use anyhow::Result;
use xtask::figure::{Figure, RgbImageFig};
use xtask::registry::{EvalContext, Paper};
use xtask::report::*;

fn metric(value: f64, better: Better, tol: f64) -> Metric {
    Metric {
        value,
        paper: Some(1.0),
        unit: "cm".into(),
        better,
        tol,
        check: true,
    }
}

fn report(metrics: &[(&str, Metric)]) -> Report {
    Report {
        paper: "test".into(),
        title: "test".into(),
        quick: true,
        seed: 1,
        git_commit: "abc".into(),
        protocol: serde_json::json!({"n": 3}),
        metrics: metrics
            .iter()
            .map(|(n, m)| (n.to_string(), m.clone()))
            .collect(),
        tables: vec![],
        notes: vec![],
        wall_time_s: 0.0,
        figures: vec![],
        heatmaps: vec![],
        images: vec![],
    }
}

#[test]
fn check_uses_direction_and_the_baselines_tolerance() {
    let base = report(&[
        ("err", metric(1.0, Better::Lower, 0.1)),
        ("acc", metric(90.0, Better::Higher, 1.0)),
    ]);
    let ok = report(&[
        ("err", metric(1.09, Better::Lower, 10.0)),
        ("acc", metric(89.5, Better::Higher, 0.0)),
    ]);
    assert!(check_against(&ok, &base).is_empty());
    let bad = report(&[
        ("err", metric(1.2, Better::Lower, 0.1)),
        ("acc", metric(95.0, Better::Higher, 1.0)),
    ]);
    let regs = check_against(&bad, &base);
    assert_eq!(regs.len(), 1);
    assert_eq!(regs[0].metric, "err");
    let worse_acc = report(&[
        ("err", metric(0.5, Better::Lower, 0.1)),
        ("acc", metric(88.0, Better::Higher, 1.0)),
    ]);
    assert_eq!(check_against(&worse_acc, &base)[0].metric, "acc");
}

#[test]
fn check_flags_missing_nan_and_mode_mismatch_but_skips_unchecked() {
    let mut timing = metric(1.0, Better::Lower, 0.0);
    timing.check = false;
    let base = report(&[("err", metric(1.0, Better::Lower, 0.1)), ("t", timing)]);
    let missing = report(&[]);
    assert_eq!(check_against(&missing, &base).len(), 1);
    let nan = report(&[("err", metric(f64::NAN, Better::Lower, 0.1))]);
    assert_eq!(check_against(&nan, &base).len(), 1);
    let mut full = report(&[("err", metric(1.0, Better::Lower, 0.1))]);
    full.quick = false;
    assert_eq!(check_against(&full, &base)[0].metric, "<mode>");
    let mut other_seed = report(&[("err", metric(1.0, Better::Lower, 0.1))]);
    other_seed.seed = 2;
    assert_eq!(check_against(&other_seed, &base)[0].metric, "<seed>");
}

#[test]
fn json_layout_round_trips_and_is_flat() {
    let r = report(&[("err", metric(1.5, Better::Lower, 0.1))]);
    let v = serde_json::to_value(&r).unwrap();
    assert_eq!(v["metrics"]["err"]["better"], "lower");
    assert_eq!(v["metrics"]["err"]["paper"], 1.0);
    let back: Report = serde_json::from_value(v).unwrap();
    assert_eq!(back, r);
    let md = to_markdown(&r);
    assert!(md.contains("| err | 1.0000 | 1.5000 | +0.5000 | cm | lower | 0.1 |"));
}

#[test]
fn cells_show_paper_ours_delta() {
    assert_eq!(
        Table::cell(&metric(1.25, Better::Lower, 0.1), 2),
        "1.00 | 1.25 | +0.25"
    );
    let mut m = metric(2.0, Better::Lower, 0.1);
    m.paper = None;
    assert_eq!(Table::cell(&m, 1), "— | 2.0 | —");
}

#[test]
fn check_against_a_written_baseline() {
    fn fake(_: &EvalContext) -> Result<Report> {
        let mut r = report(&[("err", metric(1.0, Better::Lower, 0.1))]);
        r.figures.push(Figure {
            name: "curve".into(),
            title: "curve".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![xtask::figure::Series {
                label: "ours".into(),
                points: vec![(0.0, 1.0), (1.0, 0.5)],
                style: xtask::figure::Style::Line,
            }],
        });
        r.images.push(RgbImageFig {
            name: "overlay".into(),
            title: "overlay".into(),
            width: 4,
            height: 2,
            rgb: vec![128; 24],
            labels: vec![],
        });
        Ok(r)
    }
    let dir = tempfile::tempdir().unwrap();
    let paper = Paper {
        id: "test",
        number: "00",
        title: "test",
        krate: "none",
        issue: 0,
        eval: Some(fake),
    };
    let ctx = EvalContext {
        root: dir.path().into(),
        quick: true,
        seed: 1,
        git_commit: "abc".into(),
    };
    // No baseline yet: --check refuses.
    assert!(run_evals(&[&paper], &ctx, dir.path(), true).is_err());
    let o = run_evals(&[&paper], &ctx, dir.path(), false).unwrap();
    assert_eq!(o.evaluated, 1);
    let page = std::fs::read_to_string(dir.path().join("test.quick.md")).unwrap();
    assert!(page.contains("![curve](fig/test.quick-curve.png)"));
    assert!(dir.path().join("fig/test.quick-curve.png").exists());
    assert!(page.contains("![overlay](fig/test.quick-overlay.png)"));
    assert!(dir.path().join("fig/test.quick-overlay.png").exists());
    assert!(dir.path().join("test.quick.json").exists());
    assert!(dir.path().join("test.quick.md").exists());
    let o = run_evals(&[&paper], &ctx, dir.path(), true).unwrap();
    assert_eq!(o.regressions, 0);
    // A stricter baseline (committed by hand) makes the same run fail.
    let mut strict = report(&[("err", metric(0.5, Better::Lower, 0.1))]);
    strict.quick = true;
    write_report(&strict, dir.path(), "test.quick").unwrap();
    let o = run_evals(&[&paper], &ctx, dir.path(), true).unwrap();
    assert_eq!(o.regressions, 1);
    // The baseline itself is untouched by a --check run.
    let kept: Report =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("test.quick.json")).unwrap())
            .unwrap();
    assert_eq!(kept.metrics["err"].value, 0.5);
}

/// The commit a report names: `+dirty` while tracked files other than the results
/// differ from it; `unknown` outside a repository.
#[test]
fn the_commit_is_marked_dirty_by_code_changes_only() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    let git = |args: &[&str]| {
        let ok = std::process::Command::new("git")
            .args([
                "-c",
                "user.name=t",
                "-c",
                "user.email=t@t",
                "-c",
                "commit.gpgsign=false",
            ])
            .args(args)
            .current_dir(root)
            .output()
            .unwrap()
            .status
            .success();
        assert!(ok, "git {args:?}");
    };
    assert_eq!(git_commit(root), "unknown");
    git(&["init", "-q"]);
    std::fs::create_dir_all(root.join("docs/results")).unwrap();
    std::fs::write(root.join("code.rs"), "fn main() {}").unwrap();
    std::fs::write(root.join("docs/results/x.json"), "{}").unwrap();
    git(&["add", "."]);
    git(&["commit", "-q", "-m", "first"]);
    let head = git_commit(root);
    assert_eq!(head.len(), 40, "{head}");
    std::fs::write(root.join("docs/results/x.json"), "{\"a\": 1}").unwrap();
    assert_eq!(git_commit(root), head);
    std::fs::write(root.join("code.rs"), "fn main() { }").unwrap();
    assert_eq!(git_commit(root), format!("{head}+dirty"));
}
