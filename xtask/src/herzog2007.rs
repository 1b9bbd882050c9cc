//! `cargo xtask eval herzog2007`: Herzog, Krüger & Grest 2007 (paper 03), Tables 1–6
//! (synthesis and recognition of grasping and pointing for every table row, with and
//! without observation noise) and the generator's intrinsic errors. The protocol lives
//! in `phmm::eval2007`; this module only builds the report.

use crate::registry::EvalContext;
use crate::report::{Better, Metric, Report, Table};
use anyhow::Result;
use phmm::dataset::{Action, GeneratorParams};
use phmm::eval2007::{run, Eval2007Config, Eval2007Output, Recog, RowResult, Setting, Stat};
use std::collections::BTreeMap;

/// One row of a paper table: (states, repetitions, exemplars), mean, σ (cm).
type PaperRow = ((usize, usize, usize), f64, f64);

/// Paper 03, Table 1 (synthesis of grasping), Synth. Err. columns.
const TAB1: [PaperRow; 6] = [
    ((16, 6, 6), 2.7, 0.7),
    ((16, 6, 4), 3.2, 0.7),
    ((28, 6, 6), 3.0, 0.6),
    ((40, 6, 6), 3.1, 0.6),
    ((16, 3, 4), 2.7, 0.7),
    ((16, 9, 4), 2.8, 0.7),
];
/// Table 2 (synthesis of pointing; the printed caption repeats "Grasping").
const TAB2: [PaperRow; 6] = [
    ((16, 6, 6), 2.5, 0.5),
    ((16, 6, 4), 2.6, 0.5),
    ((28, 6, 6), 2.6, 0.5),
    ((40, 6, 6), 2.6, 0.5),
    ((16, 3, 4), 2.5, 0.4),
    ((16, 9, 4), 2.4, 0.5),
];
/// Table 3 (recognition of grasping positions).
const TAB3: [PaperRow; 6] = [
    ((16, 6, 6), 3.2, 1.1),
    ((16, 6, 4), 5.0, 1.5),
    ((28, 6, 6), 2.7, 1.1),
    ((40, 6, 6), 2.7, 1.2),
    ((16, 3, 4), 3.0, 1.0),
    ((16, 9, 4), 3.2, 1.1),
];
/// Table 4, upper block (pointed-at table positions).
const TAB4_TABLE: [PaperRow; 6] = [
    ((16, 6, 6), 2.5, 1.0),
    ((16, 6, 4), 3.7, 0.8),
    ((28, 6, 6), 2.5, 0.9),
    ((40, 6, 6), 2.4, 0.9),
    ((16, 3, 4), 2.7, 1.2),
    ((16, 9, 4), 2.3, 0.9),
];
/// Table 4, lower block (fingertip positions).
const TAB4_TIP: [PaperRow; 6] = [
    ((16, 6, 6), 4.2, 1.9),
    ((16, 6, 4), 4.7, 1.4),
    ((28, 6, 6), 4.2, 1.7),
    ((40, 6, 6), 4.0, 1.7),
    ((16, 3, 4), 4.7, 2.1),
    ((16, 9, 4), 4.1, 1.9),
];
/// Table 5 (grasping positions, noise σ = 15 cm).
const TAB5: [PaperRow; 6] = [
    ((16, 6, 6), 4.1, 1.5),
    ((16, 6, 4), 5.7, 1.3),
    ((28, 6, 6), 3.5, 1.3),
    ((40, 6, 6), 3.0, 1.3),
    ((16, 3, 4), 4.5, 1.7),
    ((16, 9, 4), 3.0, 1.2),
];
/// Table 6, upper block (pointed-at table positions, noise σ = 15 cm).
const TAB6_TABLE: [PaperRow; 6] = [
    ((16, 6, 6), 4.0, 0.8),
    ((16, 6, 4), 4.3, 1.0),
    ((28, 6, 6), 3.2, 1.2),
    ((40, 6, 6), 3.2, 1.2),
    ((16, 3, 4), 5.0, 2.0),
    ((16, 9, 4), 4.5, 2.2),
];
/// Table 6, lower block (fingertip positions, noise σ = 15 cm).
const TAB6_TIP: [PaperRow; 6] = [
    ((16, 6, 6), 5.1, 1.2),
    ((16, 6, 4), 5.1, 1.8),
    ((28, 6, 6), 4.9, 1.6),
    ((40, 6, 6), 4.9, 1.6),
    ((16, 3, 4), 6.2, 2.1),
    ((16, 9, 4), 5.3, 3.0),
];

/// The intrinsic-error columns (mean, σ; cm): grasping path (Tab. 1), pointing path
/// (Tab. 2), grasp positions (Tabs. 3, 5), fingertip stops (Tabs. 4, 6).
const INTR_GRASP_PATH: (f64, f64) = (1.4, 0.4);
const INTR_POINT_PATH: (f64, f64) = (1.5, 0.3);
const INTR_GRASP_STOP: (f64, f64) = (0.6, 0.3);
const INTR_FINGERTIP: (f64, f64) = (2.0, 0.9);

/// The paper's noise level of Tables 5 and 6 (m).
const TAB56_SIGMA_M: f64 = 0.15;

fn paper(table: &[PaperRow; 6], s: &Setting) -> Option<(f64, f64)> {
    table
        .iter()
        .find(|r| r.0 == (s.states, s.repetitions, s.exemplars))
        .map(|r| (r.1, r.2))
}

/// A centimetre metric: tolerance 12 % of the value (at least 0.1 cm) for means, 25 %
/// (at least 0.1 cm) for standard deviations, which rest on 10–40 values.
fn cm(value: f64, paper: Option<f64>, std: bool) -> Metric {
    let tol = round2(if std {
        (0.25 * value.abs()).max(0.1)
    } else {
        (0.12 * value.abs()).max(0.1)
    });
    Metric {
        value,
        paper,
        unit: "cm".into(),
        better: Better::Lower,
        tol,
        check: true,
    }
}

/// A difference of the paper's one-decimal numbers, without binary rounding noise.
fn round1(x: f64) -> f64 {
    (10.0 * x).round() / 10.0
}

/// Tolerances rounded up to 0.01 (readable baselines).
fn round2(x: f64) -> f64 {
    (100.0 * x).ceil() / 100.0
}

fn timing(value: f64, unit: &str) -> Metric {
    Metric {
        value,
        paper: None,
        unit: unit.into(),
        better: Better::Lower,
        tol: 0.0,
        check: false,
    }
}

fn insert_stat(
    m: &mut BTreeMap<String, Metric>,
    prefix: &str,
    id: &str,
    stat: &Stat,
    paper: Option<(f64, f64)>,
) {
    m.insert(
        format!("{prefix}_mean_cm_{id}"),
        cm(stat.mean_cm, paper.map(|p| p.0), false),
    );
    m.insert(
        format!("{prefix}_std_cm_{id}"),
        cm(stat.std_cm, paper.map(|p| p.1), true),
    );
}

fn level(row: &RowResult, sigma_m: f64) -> Option<&Recog> {
    row.recog
        .iter()
        .find(|r| (r.sigma_m - sigma_m).abs() < 1e-12)
}

fn sigma_cm(sigma_m: f64) -> u32 {
    (100.0 * sigma_m).round() as u32
}

fn metrics(out: &Eval2007Output, config: &Eval2007Config) -> BTreeMap<String, Metric> {
    let mut m = BTreeMap::new();
    for s in &config.settings {
        let id = s.id();
        if let Some(g) = out.row(s, Action::Grasping) {
            insert_stat(&mut m, "tab1_synth", &id, &g.synth, paper(&TAB1, s));
            insert_stat(&mut m, "tab1_synth_bilinear", &id, &g.synth_bilinear, None);
            if let Some(clean) = level(g, 0.0) {
                insert_stat(&mut m, "tab3_recog", &id, &clean.table, paper(&TAB3, s));
                for &sigma in &config.noise_sigmas_m {
                    let Some(noisy) = level(g, sigma) else {
                        continue;
                    };
                    let inc = noisy.table.mean_cm - clean.table.mean_cm;
                    if (sigma - TAB56_SIGMA_M).abs() < 1e-12 {
                        insert_stat(&mut m, "tab5_recog", &id, &noisy.table, paper(&TAB5, s));
                        let p = paper(&TAB5, s)
                            .zip(paper(&TAB3, s))
                            .map(|(a, b)| round1(a.0 - b.0));
                        m.insert(format!("tab5_increase_cm_{id}"), increase(inc, noisy));
                        if let Some(x) = m.get_mut(&format!("tab5_increase_cm_{id}")) {
                            x.paper = p;
                        }
                    } else {
                        let n = sigma_cm(sigma);
                        m.insert(
                            format!("grasp_recog_noise{n}_mean_cm_{id}"),
                            cm(noisy.table.mean_cm, None, false),
                        );
                        m.insert(
                            format!("grasp_recog_noise{n}_increase_cm_{id}"),
                            increase(inc, noisy),
                        );
                    }
                }
            }
        }
        if let Some(p) = out.row(s, Action::Pointing) {
            insert_stat(&mut m, "tab2_synth", &id, &p.synth, paper(&TAB2, s));
            insert_stat(&mut m, "tab2_synth_bilinear", &id, &p.synth_bilinear, None);
            if let Some(clean) = level(p, 0.0) {
                insert_stat(
                    &mut m,
                    "tab4_table_recog",
                    &id,
                    &clean.table,
                    paper(&TAB4_TABLE, s),
                );
                if let Some(tip) = &clean.fingertip {
                    insert_stat(
                        &mut m,
                        "tab4_fingertip_recog",
                        &id,
                        tip,
                        paper(&TAB4_TIP, s),
                    );
                }
                for &sigma in &config.noise_sigmas_m {
                    let Some(noisy) = level(p, sigma) else {
                        continue;
                    };
                    let inc_table = noisy.table.mean_cm - clean.table.mean_cm;
                    let inc_tip = noisy
                        .fingertip
                        .zip(clean.fingertip)
                        .map(|(a, b)| a.mean_cm - b.mean_cm);
                    if (sigma - TAB56_SIGMA_M).abs() < 1e-12 {
                        insert_stat(
                            &mut m,
                            "tab6_table_recog",
                            &id,
                            &noisy.table,
                            paper(&TAB6_TABLE, s),
                        );
                        let mut x = increase(inc_table, noisy);
                        x.paper = paper(&TAB6_TABLE, s)
                            .zip(paper(&TAB4_TABLE, s))
                            .map(|(a, b)| round1(a.0 - b.0));
                        m.insert(format!("tab6_table_increase_cm_{id}"), x);
                        if let (Some(tip), Some(inc)) = (&noisy.fingertip, inc_tip) {
                            insert_stat(
                                &mut m,
                                "tab6_fingertip_recog",
                                &id,
                                tip,
                                paper(&TAB6_TIP, s),
                            );
                            let mut x = increase(inc, noisy);
                            x.paper = paper(&TAB6_TIP, s)
                                .zip(paper(&TAB4_TIP, s))
                                .map(|(a, b)| round1(a.0 - b.0));
                            m.insert(format!("tab6_fingertip_increase_cm_{id}"), x);
                        }
                    } else {
                        let n = sigma_cm(sigma);
                        m.insert(
                            format!("point_table_recog_noise{n}_mean_cm_{id}"),
                            cm(noisy.table.mean_cm, None, false),
                        );
                        m.insert(
                            format!("point_table_recog_noise{n}_increase_cm_{id}"),
                            increase(inc_table, noisy),
                        );
                        if let (Some(tip), Some(inc)) = (&noisy.fingertip, inc_tip) {
                            m.insert(
                                format!("point_fingertip_recog_noise{n}_mean_cm_{id}"),
                                cm(tip.mean_cm, None, false),
                            );
                            m.insert(
                                format!("point_fingertip_recog_noise{n}_increase_cm_{id}"),
                                increase(inc, noisy),
                            );
                        }
                    }
                }
            }
        }
    }
    let cmv = |x: f64| 100.0 * x;
    if let Some(e) = out.intrinsic_of(Action::Grasping) {
        let p = INTR_GRASP_PATH;
        m.insert(
            "intrinsic_grasp_path_mean_cm".into(),
            cm(cmv(e.path_mean_m), Some(p.0), false),
        );
        m.insert(
            "intrinsic_grasp_path_std_cm".into(),
            cm(cmv(e.path_std_m), Some(p.1), true),
        );
        let p = INTR_GRASP_STOP;
        m.insert(
            "intrinsic_grasp_stop_mean_cm".into(),
            cm(cmv(e.stop_mean_m), Some(p.0), false),
        );
        m.insert(
            "intrinsic_grasp_stop_std_cm".into(),
            cm(cmv(e.stop_std_m), Some(p.1), true),
        );
    }
    if let Some(e) = out.intrinsic_of(Action::Pointing) {
        let p = INTR_POINT_PATH;
        m.insert(
            "intrinsic_point_path_mean_cm".into(),
            cm(cmv(e.path_mean_m), Some(p.0), false),
        );
        m.insert(
            "intrinsic_point_path_std_cm".into(),
            cm(cmv(e.path_std_m), Some(p.1), true),
        );
        let p = INTR_FINGERTIP;
        m.insert(
            "intrinsic_fingertip_stop_mean_cm".into(),
            cm(cmv(e.stop_mean_m), Some(p.0), false),
        );
        m.insert(
            "intrinsic_fingertip_stop_std_cm".into(),
            cm(cmv(e.stop_std_m), Some(p.1), true),
        );
    }
    m.insert(
        format!("class_rate_pct_{}", out.class_setting.id()),
        Metric {
            value: out.class_rate_pct,
            paper: None,
            unit: "%".into(),
            better: Better::Higher,
            tol: 2.5,
            check: true,
        },
    );
    m.insert(
        "loglik_us_t100_n20".into(),
        timing(out.loglik_us_t100_n20, "µs"),
    );
    m.insert(
        "loglik_us_t100_n20_full".into(),
        timing(out.loglik_us_t100_n20_full, "µs"),
    );
    m.insert("recognise_ms".into(), timing(out.recognise_ms, "ms"));
    m.insert("eval_s".into(), timing(out.eval_s, "s"));
    m
}

/// The increase of a noisy recognition error over the noise-free one (cm); its
/// tolerance is relative to the noisy error.
fn increase(value: f64, noisy: &Recog) -> Metric {
    Metric {
        value,
        paper: None,
        unit: "cm".into(),
        better: Better::Lower,
        tol: round2((0.12 * noisy.table.mean_cm.abs()).max(0.2)),
        check: true,
    }
}

/// Header of a table in the paper's layout: St. | Rp. | Ex. then `paper | ours | Δ` for
/// every column.
fn header(cols: &[&str]) -> Vec<String> {
    let mut h = vec!["St.".to_string(), "Rp.".into(), "Ex.".into()];
    for c in cols {
        h.extend([format!("{c}: paper"), "ours".into(), "Δ".into()]);
    }
    h
}

fn cell(value: f64, paper: Option<f64>) -> String {
    Table::cell(
        &Metric {
            value,
            paper,
            unit: "cm".into(),
            better: Better::Lower,
            tol: 0.0,
            check: false,
        },
        1,
    )
}

fn row_head(s: &Setting) -> Vec<String> {
    vec![
        s.states.to_string(),
        s.repetitions.to_string(),
        s.exemplars.to_string(),
    ]
}

/// One block of a table: per setting the error columns (mean, σ) beside the paper's
/// and, if given, the intrinsic columns.
fn block(
    config: &Eval2007Config,
    paper_rows: &[PaperRow; 6],
    value: impl Fn(&Setting) -> Option<Stat>,
    intrinsic: Option<((f64, f64), (f64, f64))>,
) -> Vec<Vec<String>> {
    config
        .settings
        .iter()
        .map(|s| {
            let mut row = row_head(s);
            let p = paper(paper_rows, s);
            let v = value(s);
            row.push(cell(v.map_or(f64::NAN, |x| x.mean_cm), p.map(|p| p.0)));
            row.push(cell(v.map_or(f64::NAN, |x| x.std_cm), p.map(|p| p.1)));
            if let Some((paper_i, ours_i)) = intrinsic {
                row.push(cell(ours_i.0, Some(paper_i.0)));
                row.push(cell(ours_i.1, Some(paper_i.1)));
            }
            row
        })
        .collect()
}

fn tables(out: &Eval2007Output, config: &Eval2007Config) -> Vec<Table> {
    let intr = |a: Action, path: bool| {
        out.intrinsic_of(a).map_or((f64::NAN, f64::NAN), |e| {
            if path {
                (100.0 * e.path_mean_m, 100.0 * e.path_std_m)
            } else {
                (100.0 * e.stop_mean_m, 100.0 * e.stop_std_m)
            }
        })
    };
    let gp = intr(Action::Grasping, true);
    let pp = intr(Action::Pointing, true);
    let gs = intr(Action::Grasping, false);
    let ft = intr(Action::Pointing, false);
    let synth = |a: Action| move |s: &Setting| out.row(s, a).map(|r| r.synth);
    let recog = |a: Action, sigma: f64, tip: bool| {
        move |s: &Setting| {
            out.row(s, a).and_then(|r| level(r, sigma)).and_then(|l| {
                if tip {
                    l.fingertip
                } else {
                    Some(l.table)
                }
            })
        }
    };
    let cols_i = header(&["Err. mean", "Err. σ", "Intr. mean", "Intr. σ"]);
    let cols = header(&["Err. mean", "Err. σ"]);
    let mut t = vec![
        Table {
            caption: "Table 1 — synthesis of grasping (§4.4), cm: paper | ours | Δ".into(),
            header: cols_i.clone(),
            rows: block(config, &TAB1, synth(Action::Grasping), Some((INTR_GRASP_PATH, gp))),
        },
        Table {
            caption: "Table 2 — synthesis of pointing (§4.4), cm: paper | ours | Δ".into(),
            header: cols_i.clone(),
            rows: block(config, &TAB2, synth(Action::Pointing), Some((INTR_POINT_PATH, pp))),
        },
        Table {
            caption: "Table 3 — recognition of grasping positions, cm: paper | ours | Δ".into(),
            header: cols_i.clone(),
            rows: block(
                config,
                &TAB3,
                recog(Action::Grasping, 0.0, false),
                Some((INTR_GRASP_STOP, gs)),
            ),
        },
        Table {
            caption: "Table 4 (upper block) — recognition of pointed-at table positions, cm: paper | ours | Δ".into(),
            header: cols.clone(),
            rows: block(config, &TAB4_TABLE, recog(Action::Pointing, 0.0, false), None),
        },
        Table {
            caption: "Table 4 (lower block) — fingertip positions (synthesized at the recognised parameter), cm: paper | ours | Δ".into(),
            header: cols_i.clone(),
            rows: block(
                config,
                &TAB4_TIP,
                recog(Action::Pointing, 0.0, true),
                Some((INTR_FINGERTIP, ft)),
            ),
        },
    ];
    if config
        .noise_sigmas_m
        .iter()
        .any(|s| (s - TAB56_SIGMA_M).abs() < 1e-12)
    {
        let s = TAB56_SIGMA_M;
        t.push(Table {
            caption: "Table 5 — recognition of grasping positions with noise σ = 15 cm, cm: paper | ours | Δ".into(),
            header: cols_i.clone(),
            rows: block(config, &TAB5, recog(Action::Grasping, s, false), Some((INTR_GRASP_STOP, gs))),
        });
        t.push(Table {
            caption: "Table 6 (upper block) — pointed-at table positions with noise σ = 15 cm, cm: paper | ours | Δ".into(),
            header: cols.clone(),
            rows: block(config, &TAB6_TABLE, recog(Action::Pointing, s, false), None),
        });
        t.push(Table {
            caption: "Table 6 (lower block) — fingertip positions with noise σ = 15 cm, cm: paper | ours | Δ".into(),
            header: cols_i.clone(),
            rows: block(
                config,
                &TAB6_TIP,
                recog(Action::Pointing, s, true),
                Some((INTR_FINGERTIP, ft)),
            ),
        });
    }
    // Increase of the recognition error over the noise-free one, every noise level.
    let mut h = vec!["St.".to_string(), "Rp.".into(), "Ex.".into()];
    for &sigma in &config.noise_sigmas_m {
        let n = sigma_cm(sigma);
        for q in ["grasp", "pointed-at", "fingertip"] {
            h.extend([format!("σ={n} {q}: paper"), "ours".into()]);
        }
    }
    let rows = config
        .settings
        .iter()
        .map(|s| {
            let mut row = row_head(s);
            for &sigma in &config.noise_sigmas_m {
                let inc = |a: Action, tip: bool| {
                    let r = out.row(s, a)?;
                    let (c, n) = (level(r, 0.0)?, level(r, sigma)?);
                    Some(if tip {
                        n.fingertip?.mean_cm - c.fingertip?.mean_cm
                    } else {
                        n.table.mean_cm - c.table.mean_cm
                    })
                };
                let paper_inc = |noisy: &[PaperRow; 6], clean: &[PaperRow; 6]| {
                    ((sigma - TAB56_SIGMA_M).abs() < 1e-12)
                        .then(|| {
                            paper(noisy, s)
                                .zip(paper(clean, s))
                                .map(|(a, b)| round1(a.0 - b.0))
                        })
                        .flatten()
                };
                for (v, p) in [
                    (inc(Action::Grasping, false), paper_inc(&TAB5, &TAB3)),
                    (
                        inc(Action::Pointing, false),
                        paper_inc(&TAB6_TABLE, &TAB4_TABLE),
                    ),
                    (inc(Action::Pointing, true), paper_inc(&TAB6_TIP, &TAB4_TIP)),
                ] {
                    row.push(p.map_or("—".into(), |p| format!("{p:+.1}")));
                    row.push(v.map_or("—".into(), |v| format!("{v:+.2}")));
                }
            }
            row
        })
        .collect();
    t.push(Table {
        caption: "Increase of the mean recognition error over the noise-free error (cm): paper | ours (the paper gives σ = 15 cm only; σ = 5, 10 cm: \"no or only a very minor error increase\")".into(),
        header: h,
        rows,
    });
    t.push(Table {
        caption: "Variant beyond the paper: synthesis by the bilinear cell model of the exemplar grid instead of §4.4's three nearest exemplars (cm)".into(),
        header: vec![
            "St.".into(),
            "Rp.".into(),
            "Ex.".into(),
            "grasp: §4.4".into(),
            "grasp: bilinear".into(),
            "point: §4.4".into(),
            "point: bilinear".into(),
        ],
        rows: config
            .settings
            .iter()
            .map(|s| {
                let mut row = row_head(s);
                for a in [Action::Grasping, Action::Pointing] {
                    let r = out.row(s, a);
                    row.push(r.map_or("—".into(), |r| format!("{:.2}", r.synth.mean_cm)));
                    row.push(r.map_or("—".into(), |r| format!("{:.2}", r.synth_bilinear.mean_cm)));
                }
                row
            })
            .collect(),
    });
    t
}

/// Runs the evaluation and builds the report.
pub fn eval(ctx: &EvalContext) -> Result<Report> {
    let config = Eval2007Config::new(ctx.quick).with_seed(ctx.seed);
    let out = run(&config)?;
    let metrics = metrics(&out, &config);
    let tables = tables(&out, &config);
    let mut notes = vec![
        "Data: the synthetic seated-person generator of phmm::dataset (GeneratorParams::herzog2007(): 25 Hz, paper 03's 7 markers), calibrated to the paper's intrinsic-error columns (docs/herzog-pointing-grasping.md); the paper recorded a real actor with a magnetic tracker, so absolute errors compare only roughly.".into(),
        "Training: 6 exemplar positions raster(3, 2) × 9 repetitions (train seed); tests: 10 uniform random table positions × 4 repetitions (own position and recording seeds, the same positions for both actions); everything resampled to 50 samples. The test data are used for nothing but the errors.".into(),
        "Models: plain left-right HMMs (paper 03 §3). The global model of the synchronised setup has full covariances (trained by Baum-Welch on all exemplars); the exemplar models are its single synchronising EM step with diagonal covariances (3–9 repetitions give too few samples per state for 21 × 21 covariances). With a diagonal global model the global responsibilities align the exemplars by position rather than by phase, and the exemplar models synthesize their own training movements about twice as badly (measured on training data only).".into(),
        "The exemplars keep the global model's transitions: paper 03 §4.2's synchronising M-step re-estimates only the output densities. Interpolating per-exemplar stay probabilities linearly distorts the expected stays (1/(1−a) is far from linear in a) and with it the timing of synthesized movements.".into(),
        "Synthesis (§4.4): the three nearest exemplars (table distance) that are not collinear, affine weights from p − p¹ = [p² − p¹ | p³ − p¹](u, v) (least squares), the sequence of state means expanded by the expected stays and linearly interpolated to 50 samples; error = mean marker distance to each of the position's 4 test repetitions, mean per position, then mean and σ over the positions. The bilinear cell model is reported as a variant.".into(),
        "Recognition (§4.3): maximum of ln P(X | λ^{uv}) by phmm::recognize (outer four exemplars, then the left or right cell for 6 exemplars), recognised position = bilinear interpolation of the exemplars' labelled table positions; error against the true table point (grasping: the object, pointing: the meant position). Fingertip: the index-tip marker at the stop (slowest sample in the middle 30–70 % of the movement) of the movement synthesized at the recognised parameter, against the recording's noise-free fingertip stop.".into(),
        "Noise (Tabs. 5–6): i.i.d. Gaussian noise with σ per coordinate added to the resampled test sequences, the same draws for every table row. The recogniser estimates the noise of each observed sequence (median absolute second difference; ≈ 3 mm without added noise), raises it to at least 2 cm (chosen on held-out training repetitions from 0–4 cm) and widens every exemplar covariance by σ̂²·I, the likelihood of a noisy observation. Without this the noise-free covariances (≈ 1 cm) make the σ = 15 cm likelihood surface meaningless (errors near chance) and sharp spurious peaks trap some noise-free recognitions too (Tab. 3 means of 5–17 cm for the 16-state rows).".into(),
        "Intrinsic errors: phmm::dataset::intrinsic_errors of the 40 test recordings per action (path: mean marker distance of a repetition to its position's mean movement; stop: grasp palm or fingertip stop to the position's mean stop).".into(),
        format!(
            "Timings (not checked): loglik_us_t100_n20 = one forward pass of a 100 × 21 sequence under a 20-state duration model (stays 4–6) with diagonal covariances, as used here ({:.1} µs; full covariances: {:.1} µs); recognise_ms = one full recognition (parameter under both movement types, then the type), single thread.",
            out.loglik_us_t100_n20, out.loglik_us_t100_n20_full
        ),
        format!(
            "Movement-type classification (beyond the paper, which calls it trivial by ML): {:.1} % of the noise-free test recordings under the {} models.",
            out.class_rate_pct,
            out.class_setting.id()
        ),
        "The paper's Table 2 caption repeats \"Synthesis of Grasping\"; its intrinsic column (1.5 cm) and the text make it the pointing table. Increases under noise marked paper are the differences of the paper's Tables 5/6 and 3/4.".into(),
    ];
    if ctx.quick {
        notes.push(format!(
            "--quick: only the {} row, {} test positions and σ = 15 cm; the paper columns refer to the full protocol.",
            config.settings.first().map_or(String::new(), Setting::id),
            config.test_positions
        ));
    }
    Ok(Report {
        paper: "herzog2007".into(),
        title: "Herzog, Krüger, Grest, Exemplar-based parametric HMMs (VMV 2007)".into(),
        quick: ctx.quick,
        seed: ctx.seed,
        git_commit: ctx.git_commit.clone(),
        protocol: serde_json::json!({
            "config": config,
            "generator": GeneratorParams::herzog2007(),
            "test_positions_uv": out.test_uvs,
            "dataset": "generated in memory by phmm::dataset (the `pointing` dataset of `cargo xtask gen` is not written yet)",
            "class_setting": out.class_setting,
        }),
        metrics,
        tables,
        notes,
        wall_time_s: 0.0,
        figures: Vec::new(),
        heatmaps: Vec::new(),
        images: vec![],
    })
}
