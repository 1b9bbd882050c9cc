//! `cargo xtask eval martinez2008`: Martínez & Kragic 2008 (paper 07): the SVM's
//! per-frame primitive accuracy, Tables II–IV (isolated actions by HMM, CRF Format 1
//! and Format 2, leave-one-person-out) and Table V (continuous sequences, F1). The
//! protocol lives in `primitives_crf::eval`; this module only builds the report.

use crate::registry::EvalContext;
use crate::report::{Better, Metric, Report, Table};
use anyhow::Result;
use primitives_crf::eval::{run, Confusion, EvalConfig};
use std::collections::BTreeMap;

/// Table II (HMM), rows g_, r_, pf, ps, m_; columns g_, r_, pf, ps, m_, unrec (%).
const TAB2: [[f64; 6]; 5] = [
    [63.8, 7.5, 2.5, 1.7, 19.1, 5.4],
    [0.0, 98.7, 0.0, 0.0, 1.3, 0.0],
    [2.1, 0.0, 94.6, 0.8, 0.8, 1.7],
    [0.0, 1.7, 4.1, 56.3, 37.5, 0.4],
    [0.0, 3.4, 0.0, 5.8, 90.8, 0.0],
];
/// Table III (CRF, Format 1).
const TAB3: [[f64; 6]; 5] = [
    [95.9, 0.5, 0.5, 2.2, 0.9, 0.0],
    [0.0, 98.3, 0.4, 0.0, 1.3, 0.0],
    [1.7, 1.7, 92.9, 3.7, 0.0, 0.0],
    [2.1, 0.8, 5.0, 59.2, 32.9, 0.0],
    [1.7, 1.3, 0.0, 19.5, 77.1, 0.4],
];
/// Table IV (CRF, Format 2).
const TAB4: [[f64; 6]; 5] = [
    [92.2, 1.8, 0.9, 3.2, 0.9, 0.9],
    [0.0, 95.0, 0.4, 0.0, 2.5, 2.5],
    [2.1, 0.0, 91.9, 3.4, 0.9, 1.7],
    [2.5, 0.0, 3.3, 62.1, 31.3, 0.8],
    [1.3, 0.8, 0.0, 17.5, 79.6, 0.8],
];
/// Table V: F1 of tests 1–4 (%).
const TAB5: [f64; 4] = [92.6, 84.8, 92.8, 85.2];

const ACTIONS: [&str; 5] = ["g", "r", "pf", "ps", "m"];
const COLUMNS: [&str; 6] = ["g_", "r_", "pf", "ps", "m_", "unrec"];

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

fn timing(value: f64) -> Metric {
    Metric {
        value,
        paper: None,
        unit: "s".into(),
        better: Better::Lower,
        tol: 0.0,
        check: false,
    }
}

fn confusion_table(caption: &str, ours: &Confusion, paper: &[[f64; 6]; 5]) -> Table {
    let p = ours.percent();
    let mut header = vec!["true \\ recognised".to_string()];
    header.extend(COLUMNS.iter().map(|c| format!("{c}: paper | ours | Δ")));
    let rows = (0..5)
        .map(|i| {
            let mut row = vec![COLUMNS[i].to_string()];
            for j in 0..6 {
                row.push(Table::cell(
                    &metric(p[i][j], Some(paper[i][j]), "%", Better::Higher, 0.0),
                    1,
                ));
            }
            row
        })
        .collect();
    Table {
        caption: caption.into(),
        header,
        rows,
    }
}

/// The SVM's per-frame confusion on the left-out people (row %); the paper gives none.
fn svm_table(counts: &[[usize; 7]; 7]) -> Table {
    const PRIMITIVES: [&str; 7] = [
        "approach",
        "grasp",
        "rotate",
        "push forward",
        "push side",
        "remove",
        "remove with object",
    ];
    let mut header = vec!["true \\ SVM".to_string()];
    header.extend(PRIMITIVES.iter().map(|p| p.to_string()));
    header.push("frames".into());
    let rows = counts
        .iter()
        .zip(PRIMITIVES)
        .map(|(row, name)| {
            let n: usize = row.iter().sum();
            let mut r = vec![name.to_string()];
            r.extend(
                row.iter()
                    .map(|&c| format!("{:.1}", 100.0 * c as f64 / n.max(1) as f64)),
            );
            r.push(n.to_string());
            r
        })
        .collect();
    Table {
        caption:
            "SVM per-frame primitive confusion on the left-out people (leave-one-person-out), row %"
                .into(),
        header,
        rows,
    }
}

/// `cargo xtask gen primitives`: the eval's recordings as MCAP (`primitives.mcap`: per
/// demonstration `k`, `/demo/<k>/sensors/<name>` with the sensor's pose per frame as
/// position (m) and unit quaternion `x y z qw qx qy qz`, and `/demo/<k>/labels` with
/// the annotated primitive per frame) and `index.json` (person, condition, action,
/// frames and topics per demonstration). Both recordings of the protocol: `data`
/// (`primitives_crf::eval::SEED_DATA`) and `test` (`SEED_TEST`).
pub fn generate_primitives(dir: &std::path::Path, _seed: u64) -> Result<serde_json::Value> {
    use oac_core::{LabelSequence, McapWriter, Trajectory};
    use primitives_crf::dataset::{Generator, GeneratorParams, SENSORS};
    use primitives_crf::eval::{SEED_DATA, SEED_PEOPLE, SEED_TEST};
    let params = GeneratorParams::default();
    let g = Generator::new(params.clone(), SEED_PEOPLE)?;
    let mut w = McapWriter::create(dir.join("primitives.mcap"))?;
    let mut index = Vec::new();
    let channels = ["x", "y", "z", "qw", "qx", "qy", "qz"];
    for (split, seed) in [("data", SEED_DATA), ("test", SEED_TEST)] {
        for (k, d) in g.dataset(seed)?.iter().enumerate() {
            let rec = &d.recording;
            let times = rec.times_s().to_vec();
            let mut topics = Vec::new();
            for (s, name) in SENSORS.iter().enumerate() {
                let mut values = Vec::with_capacity(times.len() * 7);
                for t in 0..rec.len() {
                    let pose = rec
                        .world_from_sensor(t, s)
                        .ok_or_else(|| anyhow::anyhow!("missing pose"))?;
                    let q = pose.rotation.quaternion();
                    values.extend([
                        pose.translation.x,
                        pose.translation.y,
                        pose.translation.z,
                        q.w,
                        q.i,
                        q.j,
                        q.k,
                    ]);
                }
                let topic = format!("/{split}/{k:03}/sensors/{name}");
                w.write_trajectory(
                    &topic,
                    &Trajectory::new(times.clone(), 7, values)?,
                    Some(&channels),
                )?;
                topics.push(topic);
            }
            let labels = LabelSequence::new(
                times.clone(),
                d.primitives.iter().map(|p| p.name().to_owned()).collect(),
            )?;
            let label_topic = format!("/{split}/{k:03}/labels");
            w.write_labels(&label_topic, &labels)?;
            index.push(serde_json::json!({
                "split": split,
                "person": d.person,
                "condition": d.condition,
                "action": d.action.label(),
                "frames": rec.len(),
                "sensor_topics": topics,
                "label_topic": label_topic,
            }));
        }
    }
    w.finish()?;
    std::fs::write(
        dir.join("index.json"),
        serde_json::to_string_pretty(&index)? + "\n",
    )?;
    Ok(serde_json::json!({
        "generator": params,
        "people": g.people(),
        "seeds": {"people": SEED_PEOPLE, "data": SEED_DATA, "test": SEED_TEST},
        "demonstrations": index.len(),
        "docs": "docs/martinez2008-primitives.md",
    }))
}

/// Runs the evaluation and builds the report.
pub fn eval(ctx: &EvalContext) -> Result<Report> {
    let config = EvalConfig::new(ctx.quick);
    let out = run(&config)?;
    let mut metrics = BTreeMap::new();
    metrics.insert(
        "svm_frame_accuracy".into(),
        metric(out.svm_frame_accuracy, None, "%", Better::Higher, 1.0),
    );
    metrics.insert(
        "svm_training_decision_accuracy".into(),
        metric(
            out.svm_training_decision_accuracy,
            None,
            "%",
            Better::Higher,
            1.0,
        ),
    );
    let mut tables = vec![svm_table(&out.svm_frame_confusion)];
    for (name, ours, paper, caption) in [
        ("hmm", &out.hmm, &TAB2, "Table II — HMM (Approach 2), isolated actions, leave-one-person-out, %: paper | ours | Δ"),
        ("crf_f1", &out.crf_f1, &TAB3, "Table III — CRF, Format 1 (action labels), %: paper | ours | Δ"),
        ("crf_f2", &out.crf_f2, &TAB4, "Table IV — CRF, Format 2 (primitive labels, post-processed), %: paper | ours | Δ"),
    ] {
        let p = ours.percent();
        for (i, a) in ACTIONS.iter().enumerate() {
            metrics.insert(
                format!("{name}_{a}"),
                metric(p[i][i], Some(paper[i][i]), "%", Better::Higher, 2.0),
            );
        }
        let paper_mean = (0..5).map(|i| paper[i][i]).sum::<f64>() / 5.0;
        metrics.insert(
            format!("{name}_mean_diag"),
            metric(ours.mean_diagonal(), Some(paper_mean), "%", Better::Higher, 1.5),
        );
        tables.push(confusion_table(caption, ours, paper));
    }
    let mut rows = Vec::new();
    for (k, c) in out.continuous.iter().enumerate() {
        let m = metric(c.f1, Some(TAB5[k]), "%", Better::Higher, 2.0);
        metrics.insert(format!("tab5_test{}_f1", k + 1), m.clone());
        rows.push(vec![
            format!("{}", k + 1),
            if c.with_move { "yes" } else { "no" }.into(),
            if c.repeats { "yes" } else { "no" }.into(),
            Table::cell(&m, 1),
            format!(
                "{} / {} / {} / {}",
                c.counts.correct, c.counts.misclassified, c.counts.insertions, c.counts.deletions
            ),
        ]);
    }
    tables.push(Table {
        caption: "Table V — CRF (Format 2) on continuous sequences, F1 %: paper | ours | Δ".into(),
        header: vec![
            "test".into(),
            "with m_".into(),
            "repeated actions".into(),
            "F1: paper | ours | Δ".into(),
            "correct / misclassified / inserted / deleted".into(),
        ],
        rows,
    });
    metrics.insert("svm_train_s".into(), timing(out.svm_train_s));
    metrics.insert("crf_train_s".into(), timing(out.crf_train_s));
    metrics.insert("eval_s".into(), timing(out.eval_s));
    let grid = out
        .svm_grid
        .iter()
        .map(|k| {
            format!(
                "{} fingers, C = {}, γ = {}: {:.1} %",
                finger_frame_name(k.finger_frame),
                k.c,
                k.gamma,
                100.0 * k.accuracy
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let mut notes = vec![
        "Data: synthetic Nest-of-Birds recordings (primitives_crf::dataset, docs/martinez2008-primitives.md) of 10 simulated people × 12 conditions × 5 actions with per-frame primitive annotation; the paper's recordings are not available, so the comparison is with its reported figures on our data.".into(),
        format!(
            "SVM: RBF, one-against-one, libsvm's SMO (primitives_crf::svm); finger frame ({}), C = {}, γ = {} chosen by person-grouped 3-fold CV on the first fold's training people (every third frame) — {grid}. Per fold it trains on {} frames in {:.1} s (2 threads). On these frames (people 1–9; `cargo run --release -p primitives-crf --example svm_timing -- --paper07 FILE 10 1` writes and times them) libsvm (scikit-learn 1.9.1) needed 8.8 s, we 3.6 s on 2 threads, with the same 12 892 support vectors.",
            finger_frame_name(out.svm_selected.finger_frame),
            out.svm_selected.c,
            out.svm_selected.gamma,
            out.svm_train_frames,
            out.svm_train_s
        ),
        format!(
            "Isolated samples: every demonstration with and without its approach and retreat. The HMM and the CRFs learn from out-of-fold SVM decisions on the training people (inner person-grouped 3-fold CV per fold, every second frame): {:.1} % correct per frame, like the {:.1} % on left-out people, where the SVM's fit of its own training frames would be far better. HMM: composite model (Approach 2), supervised counts, emissions = the confusion of those decisions + 1 pseudo-count; no path = unrec. CRF observations: the SVM's decisions at t−2..t+2 (one-hot; the paper feeds the CRF the SVM's primitive sequence); a transition weight for every label pair; c2 = 1 (CRFsuite's default), at most 300 L-BFGS iterations; Format 1 majority vote (a tie = unrec), Format 2 post-processing by ordered substitutions (primitives_crf::labels); several or no actions left = unrec unless one is the most frequent.",
            out.svm_training_decision_accuracy, out.svm_frame_accuracy
        ),
        "Table V: per test a task of 10 sentences of 3–10 random actions; training 10 realisations per sentence, all from one person (another per test); the test SVM learns from the isolated data of all people, and the training realisations carry cross-fitted decisions (two SVMs, each on every person's other half of the demonstrations), so that training and test decisions err alike; 300 test realisations, every action from a random person of a second recording (own seed); consecutive actions neither withdraw nor re-approach the hand; Needleman-Wunsch (gap 1, mismatch 1) F1 over all test sequences.".into(),
    ];
    if ctx.quick {
        notes.push(format!(
            "--quick: {} people (leave-one-person-out over them), {} continuous test sequences, {} training realisations per sentence; paper columns refer to the full protocol.",
            config.people, config.continuous_tests, config.continuous_train_per_sentence
        ));
    }
    Ok(Report {
        paper: "martinez2008".into(),
        title: "Martínez & Kragic, Modeling and recognition of actions through motor primitives (ICRA 2008)".into(),
        quick: ctx.quick,
        seed: ctx.seed,
        git_commit: ctx.git_commit.clone(),
        protocol: serde_json::json!({
            "config": config,
            "seeds": {
                "people": primitives_crf::eval::SEED_PEOPLE,
                "data": primitives_crf::eval::SEED_DATA,
                "test": primitives_crf::eval::SEED_TEST,
                "tasks": primitives_crf::eval::SEED_TASKS,
            },
            "svm_selected": out.svm_selected,
        }),
        metrics,
        tables,
        notes,
        wall_time_s: 0.0,
        figures: vec![],
        heatmaps: vec![],
        images: vec![],
    })
}

/// How the report names a finger frame.
fn finger_frame_name(f: primitives_crf::features::FingerFrame) -> &'static str {
    match f {
        primitives_crf::features::FingerFrame::Hand => "hand-frame",
        primitives_crf::features::FingerFrame::ChestDifference => "chest-frame difference",
    }
}
