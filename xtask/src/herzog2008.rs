//! `cargo xtask eval herzog2008`: Herzog, Krüger & Grest 2008 (paper 02), §5: synthesis
//! and recognition errors over the 5 × 7 test raster, classification rates, heat maps
//! (Figs. 6-10, 12-15) and the log-likelihood surface (Fig. 11). The protocol lives in
//! `phmm::eval2008`; this module only builds the report.

use crate::figure::HeatMap;
use crate::registry::EvalContext;
use crate::report::{Better, Metric, Report, Table};
use anyhow::Result;
use phmm::eval2008::{run, Eval2008Config};
use std::collections::BTreeMap;

fn metric(value: f64, paper: Option<f64>, unit: &str, better: Better, tol: f64) -> Metric {
    Metric {
        value,
        paper,
        unit: unit.into(),
        better,
        tol,
        check: true,
    }
}

/// `cargo xtask gen pointing`: the recordings of both protocols as MCAP
/// (`pointing.mcap`, one `/markers` stream per recording, markers named as in the
/// model) and `index.json` (per recording: protocol, split, action, table parameter and
/// point, stop positions, hold interval, topic). Paper 02: the 3 × 3 training raster
/// × 10 repetitions and the 7 × 5 test raster × 4 repetitions at 60 Hz (the seeds of
/// `phmm::eval2008`); paper 03: its 6 exemplar positions × 9 repetitions and 10 random
/// test positions × 4 repetitions at 25 Hz (exactly what `phmm::eval2007` records).
pub fn generate_pointing(dir: &std::path::Path, _seed: u64) -> Result<serde_json::Value> {
    use nalgebra::Point3;
    use oac_core::{MarkerSet, McapWriter};
    use phmm::dataset::{raster, Action, Generator, GeneratorParams, Recording};
    let p02 = GeneratorParams::herzog2008();
    let g02 = Generator::new(p02.clone())?;
    let c03 = phmm::eval2007::Eval2007Config::new(false);
    let g03 = Generator::new(GeneratorParams::herzog2007())?;
    // (protocol, split, repetitions, recordings per action)
    let mut sets: Vec<(&str, &str, usize, Vec<Vec<Recording>>)> = Vec::new();
    for (split, uvs, reps, seed) in [
        ("train", raster(3, 3)?, 10, phmm::eval2008::SEED_TRAIN),
        ("test", raster(7, 5)?, 4, phmm::eval2008::SEED_TEST),
    ] {
        let recs = Action::ALL
            .iter()
            .enumerate()
            .map(|(ai, a)| g02.record_many(*a, &uvs, reps, seed + ai as u64))
            .collect::<std::result::Result<Vec<_>, _>>()?;
        sets.push(("herzog2008", split, reps, recs));
    }
    let data03 = Action::ALL
        .iter()
        .map(|a| phmm::eval2007::generate(&c03, &g03, *a))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    sets.push((
        "herzog2007",
        "train",
        c03.train_repetitions,
        data03.iter().map(|d| d.train.clone()).collect(),
    ));
    sets.push((
        "herzog2007",
        "test",
        c03.test_repetitions,
        data03.iter().map(|d| d.test.clone()).collect(),
    ));
    let mut w = McapWriter::create(dir.join("pointing.mcap"))?;
    let mut index = Vec::new();
    let mut count = 0usize;
    for (protocol, split, reps, per_action) in &sets {
        for (action, recs) in Action::ALL.iter().zip(per_action) {
            for (k, r) in recs.iter().enumerate() {
                let mut set = MarkerSet::new(r.marker_names.clone())?;
                let n = r.marker_names.len();
                for (t, frame) in r
                    .markers
                    .times()
                    .iter()
                    .zip(r.markers.values().chunks_exact(3 * n))
                {
                    let pts: Vec<Option<Point3<f64>>> = frame
                        .chunks_exact(3)
                        .map(|c| Some(Point3::new(c[0], c[1], c[2])))
                        .collect();
                    set.push_frame(*t, &pts)?;
                }
                let topic = format!("/{protocol}/{split}/{}/{k:03}/markers", action.name());
                w.write_markers(&topic, &set)?;
                index.push(serde_json::json!({
                    "protocol": protocol,
                    "split": split,
                    "action": action.name(),
                    "repetition": k % reps,
                    "table_uv": r.table_uv,
                    "table_point": r.table_point,
                    "stop_position": r.stop_position,
                    "fingertip_stop": r.fingertip_stop,
                    "hold_s": r.hold_s,
                    "rate_hz": r.rate_hz,
                    "topic": topic,
                }));
                count += 1;
            }
        }
    }
    w.finish()?;
    std::fs::write(
        dir.join("index.json"),
        serde_json::to_string_pretty(&index)? + "\n",
    )?;
    Ok(serde_json::json!({
        "generator_herzog2008": p02,
        "generator_herzog2007": GeneratorParams::herzog2007(),
        "protocol_herzog2007": c03,
        "recordings": count,
        "model": "datasets/models/human_upper_body.urdf",
        "docs": "docs/herzog-pointing-grasping.md",
    }))
}

/// Runs the evaluation and builds the report.
pub fn eval(ctx: &EvalContext) -> Result<Report> {
    let config = Eval2008Config::new(ctx.quick);
    let out = run(&config)?;
    let mut metrics = BTreeMap::new();
    let mut rows = Vec::new();
    for r in &out.results {
        let a = r.action.name();
        let n = r.raster;
        // Paper 02 §5.2-5.3 gives numbers for the 3 × 3 models only: ≈ 1.8 cm synthesis
        // and ≈ 2 cm recognition for ours, ≈ 2.5 cm synthesis and ≈ 2 cm recognition
        // ("slightly" larger than ours) for Wilson & Bobick; 2 × 2 only as figures.
        let (ps, pr) = match (n, r.wilson) {
            (3, false) => (Some(1.8), Some(2.0)),
            (3, true) => (Some(2.5), Some(2.0)),
            _ => (None, None),
        };
        let prefix = if r.wilson { "wilson_" } else { "" };
        let s = 100.0 * r.synth_inner;
        let e = 100.0 * r.recog_inner;
        metrics.insert(
            format!("{prefix}{a}_synth_inner_cm_{n}x{n}"),
            metric(s, ps, "cm", Better::Lower, (0.1 * s).max(0.1)),
        );
        metrics.insert(
            format!("{prefix}{a}_recog_inner_cm_{n}x{n}"),
            metric(e, pr, "cm", Better::Lower, (0.15 * e).max(0.1)),
        );
        rows.push(vec![
            format!(
                "{a}, {}, {n} × {n}",
                if r.wilson {
                    "Wilson & Bobick"
                } else {
                    "exemplar PHMM"
                }
            ),
            Table::cell(&metric(s, ps, "cm", Better::Lower, 0.0), 2),
            Table::cell(&metric(e, pr, "cm", Better::Lower, 0.0), 2),
        ]);
    }
    let mut class_rows = Vec::new();
    for &(n, rate) in &out.class_rates {
        let paper = if n == 2 { 94.0 } else { 93.0 };
        let pct = 100.0 * rate;
        metrics.insert(
            format!("class_rate_{n}x{n}"),
            metric(pct, Some(paper), "%", Better::Higher, 2.0),
        );
        class_rows.push(vec![
            format!("{n} × {n} PHMMs"),
            Table::cell(&metric(pct, Some(paper), "%", Better::Higher, 0.0), 1),
        ]);
    }
    let wr = 100.0 * out.wilson_class_rate_3x3;
    metrics.insert(
        "wilson_class_rate_3x3".into(),
        metric(wr, Some(95.0), "%", Better::Higher, 2.0),
    );
    class_rows.push(vec![
        "Wilson & Bobick, 3 × 3".into(),
        Table::cell(&metric(wr, Some(95.0), "%", Better::Higher, 0.0), 1),
    ]);
    metrics.insert(
        "floor_sigma_mm".into(),
        metric(1e3 * out.floor_sigma_m, None, "mm", Better::Lower, 1e-6),
    );
    for (name, value, unit) in [
        ("recognise_ms", out.recognise_ms, "ms"),
        ("eval_s", out.eval_s, "s"),
    ] {
        metrics.insert(
            name.into(),
            Metric {
                value,
                paper: None,
                unit: unit.into(),
                better: Better::Lower,
                tol: 0.0,
                check: false,
            },
        );
    }
    let mut header = vec!["model".to_string()];
    for col in ["synthesis (inner)", "recognition (inner)"] {
        header.extend([format!("{col}: paper"), "ours".into(), "Δ".into()]);
    }
    let tables = vec![
        Table {
            caption: "Synthesis (eq. 3) and recognition errors over the inner test raster, cm: paper | ours | Δ".into(),
            header,
            rows,
        },
        Table {
            caption: "Classification rate of the test movements (pointing vs. grasping), %".into(),
            header: vec!["models".into(), "paper".into(), "ours".into(), "Δ".into()],
            rows: class_rows,
        },
    ];
    let (na, nd) = out.test_raster;
    let xs: Vec<f64> = (0..na).map(|i| 80.0 * i as f64 / (na - 1) as f64).collect();
    let ys: Vec<f64> = (0..nd).map(|i| 30.0 * i as f64 / (nd - 1) as f64).collect();
    let mut heatmaps = Vec::new();
    for r in &out.results {
        for (kind, values) in [("synth", &r.synth), ("recog", &r.recog)] {
            heatmaps.push(HeatMap {
                name: format!(
                    "{kind}-{}{}-{}x{}",
                    if r.wilson { "wilson-" } else { "" },
                    r.action.name(),
                    r.raster,
                    r.raster
                ),
                title: format!(
                    "{} error of {}, {} × {} PHMM",
                    if kind == "synth" {
                        "Synthesis"
                    } else {
                        "Recognition"
                    },
                    r.action.name(),
                    r.raster,
                    r.raster
                ),
                x_label: "across the table (cm)".into(),
                y_label: "depth (cm)".into(),
                xs: xs.clone(),
                ys: ys.clone(),
                values: values.iter().map(|e| 100.0 * e).collect(),
                value_label: "error (cm)".into(),
            });
        }
    }
    let grid: Vec<f64> = (0..21).map(|i| i as f64 / 20.0).collect();
    for (name, who, surface) in [
        ("fig11-loglik", "exemplar PHMM", &out.loglik_surface),
        (
            "fig11-loglik-wilson",
            "Wilson & Bobick",
            &out.loglik_surface_wilson,
        ),
    ] {
        let finite_min = surface
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(f64::INFINITY, f64::min);
        heatmaps.push(HeatMap {
            name: name.into(),
            title: format!(
                "Fig. 11 — log-likelihood over (u, v) for a pointing movement at (0.5, 0.5), {who} 3 × 3"
            ),
            x_label: "u".into(),
            y_label: "v".into(),
            xs: grid.clone(),
            ys: grid.clone(),
            values: surface
                .iter()
                .map(|x| if x.is_finite() { *x } else { finite_min })
                .collect(),
            value_label: "log-likelihood".into(),
        });
    }
    let mut notes = vec![
        "Data: synthetic seated pointing/grasping motion capture (phmm::dataset, docs/herzog-pointing-grasping.md), calibrated to paper 03's intrinsic errors; the papers' own recordings are not available, so the comparison is with their reported figures on our data.".into(),
        "Models: 20-state left-right HMMs with stays of 4-6 steps and diagonal covariances; the reference of each test position is an 80-state HMM of its 4 test repetitions, re-synthesized (eq. 3).".into(),
        "Wilson & Bobick: the linear PHMM (state means linear in θ = (u, v)), trained by EM with known θ from a global Baum-Welch model, θ recovered by EM within [-ε, 1+ε]² from a 3 × 3 grid of starts (phmm::wilson).".into(),
        format!(
            "Emission σ floor {:.0} mm (both PHMMs), chosen on the training data alone (phmm::eval2008::select_floor: 2 × 2 PHMMs of the training corners recognise the training movements at the five other training positions); validation recognition error / classification per candidate: {}.",
            1e3 * out.floor_sigma_m,
            out.floor_scores
                .iter()
                .map(|c| format!(
                    "{:.0} mm: {:.2} cm / {:.1} %",
                    1e3 * c.sigma_m,
                    100.0 * c.error_m,
                    100.0 * c.class_rate
                ))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        "Recognition: two stages (outer corners, then the cell of the estimate) of projected BFGS on the analytic gradient (phmm::hmm::AffineFamily), covariances inflated ×4 → 1 over the first levels.".into(),
    ];
    if ctx.quick {
        notes.push(format!(
            "--quick: {} training repetitions, a {} × {} test raster with {} repetitions; paper columns refer to the full protocol.",
            config.train_repetitions, na, nd, config.test_repetitions
        ));
    }
    Ok(Report {
        paper: "herzog2008".into(),
        title: "Herzog, Krüger, Grest, Parametric HMMs for recognition and synthesis of movements (tech. report 2008)".into(),
        quick: ctx.quick,
        seed: ctx.seed,
        git_commit: ctx.git_commit.clone(),
        protocol: serde_json::json!({
            "config": config,
            "seeds": {"train": phmm::eval2008::SEED_TRAIN, "test": phmm::eval2008::SEED_TEST},
            "states": phmm::eval2008::STATES,
            "durations": phmm::eval2008::DURATIONS,
            "samples": phmm::eval2008::SAMPLES,
        }),
        metrics,
        tables,
        notes,
        wall_time_s: 0.0,
        figures: vec![],
        heatmaps,
        images: vec![],
    })
}
