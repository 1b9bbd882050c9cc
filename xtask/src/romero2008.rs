//! `cargo xtask eval romero2008`: Romero et al. 2008 (paper 06), DTW vs. affine ICP for
//! stereo hand-contour matching on the four sequences of Fig. 6: fingertip error
//! distributions (Figs. 7–10), match rates, time per frame, and 3-D reconstructions
//! (Figs. 11–13). The protocol lives in `contour_dtw::eval`; this module only builds the
//! report. The paper gives its results as density plots without numbers, so no metric
//! has a paper value.

use crate::figure::{Figure, Series, Style};
use crate::registry::EvalContext;
use crate::report::{Better, Metric, Report, Table};
use anyhow::Result;
use contour_dtw::eval::{run, EvalConfig, MethodResult, SequenceResult};
use std::collections::BTreeMap;

fn metric(value: f64, unit: &str, better: Better, tol: f64) -> Metric {
    Metric {
        value,
        paper: None,
        unit: unit.into(),
        better,
        tol,
        check: true,
    }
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

/// The error density of one method as a line: a histogram of `bin_mm` bins normalised
/// to unit area (1/mm).
fn density(label: &str, errors_m: &[f64], bin_mm: f64, max_mm: f64) -> Series {
    let bins = (max_mm / bin_mm).ceil().max(1.0) as usize;
    let mut counts = vec![0usize; bins];
    for &e in errors_m {
        let k = ((e * 1000.0) / bin_mm) as usize;
        counts[k.min(bins - 1)] += 1;
    }
    let total = errors_m.len().max(1) as f64;
    Series {
        label: label.into(),
        points: counts
            .iter()
            .enumerate()
            .map(|(k, &c)| ((k as f64 + 0.5) * bin_mm, c as f64 / (total * bin_mm)))
            .collect(),
        style: Style::Line,
    }
}

fn summary_cells(m: &MethodResult) -> Vec<String> {
    let (mean, median, p90) = m
        .fingertip_summary()
        .map_or((f64::NAN, f64::NAN, f64::NAN), |(a, b, c)| {
            (a * 1000.0, b * 1000.0, c * 1000.0)
        });
    vec![
        format!("{mean:.1}"),
        format!("{median:.1}"),
        format!("{p90:.1}"),
        format!("{:.1}", 100.0 * m.match_rate()),
        format!("{}", m.fingertips_missed),
        format!("{:.3}", 1000.0 * m.time_per_frame_s()),
    ]
}

fn sequence_figures(s: &SequenceResult, figures: &mut Vec<Figure>) {
    let name = s.kind.name();
    let max_mm = s
        .dtw
        .fingertip_errors_m
        .iter()
        .chain(&s.icp.fingertip_errors_m)
        .fold(0.0f64, |a, &e| a.max(e * 1000.0))
        .clamp(10.0, 200.0);
    figures.push(Figure {
        name: format!("fingertip-error-{name}"),
        title: format!("Fingertip error density, {name} (Figs. 7–10)"),
        x_label: "3-D fingertip error (mm)".into(),
        y_label: "density (1/mm)".into(),
        series: vec![
            density("DTW", &s.dtw.fingertip_errors_m, max_mm / 25.0, max_mm),
            density(
                "ICP (affine)",
                &s.icp.fingertip_errors_m,
                max_mm / 25.0,
                max_mm,
            ),
        ],
    });
    let top = |pts: &[nalgebra::Point3<f64>]| -> Vec<(f64, f64)> {
        pts.iter().map(|p| (100.0 * p.x, 100.0 * p.z)).collect()
    };
    let r = &s.reconstruction;
    figures.push(Figure {
        name: format!("reconstruction-{name}"),
        title: format!(
            "3-D contour, {name}, frame {} (top view; Figs. 11–13)",
            r.frame
        ),
        x_label: "x, left camera (cm)".into(),
        y_label: "depth z (cm)".into(),
        series: vec![
            Series {
                label: "ground truth".into(),
                points: top(&r.truth),
                style: Style::Points,
            },
            Series {
                label: "DTW".into(),
                points: top(&r.dtw),
                style: Style::Points,
            },
            Series {
                label: "ICP (affine)".into(),
                points: top(&r.icp),
                style: Style::Points,
            },
        ],
    });
}

/// Runs the evaluation and builds the report.
pub fn eval(ctx: &EvalContext) -> Result<Report> {
    let config = EvalConfig::new(ctx.quick);
    let out = run(&config)?;
    let mut metrics = BTreeMap::new();
    let mut rows = Vec::new();
    let mut figures = Vec::new();
    let mut diagnosis_rows = Vec::new();
    for s in &out.sequences {
        let name = s.kind.name();
        let d = &s.dtw_diagnosis;
        if d.frames > 0 {
            metrics.insert(
                format!("dtw_{name}_true_start_match_rate"),
                metric(d.true_start_match_rate(), "fraction", Better::Higher, 0.02),
            );
            diagnosis_rows.push(vec![
                name.to_string(),
                format!("{:.1}", 100.0 * s.dtw.match_rate()),
                format!("{:.1}", 100.0 * d.true_start_match_rate()),
            ]);
        }
        for (method, m) in [("dtw", &s.dtw), ("icp", &s.icp)] {
            if let Some((mean, median, p90)) = m.fingertip_summary() {
                for (stat, v, tol) in [
                    ("mean", mean, 1.0),
                    ("median", median, 1.0),
                    ("p90", p90, 2.0),
                ] {
                    metrics.insert(
                        format!("{method}_{name}_fingertip_{stat}_mm"),
                        metric(1000.0 * v, "mm", Better::Lower, tol),
                    );
                }
            }
            metrics.insert(
                format!("{method}_{name}_match_rate"),
                metric(m.match_rate(), "fraction", Better::Higher, 0.02),
            );
            let mut row = vec![
                name.to_string(),
                if method == "dtw" {
                    "DTW"
                } else {
                    "ICP (affine)"
                }
                .to_string(),
            ];
            row.extend(summary_cells(m));
            rows.push(row);
        }
        sequence_figures(s, &mut figures);
    }
    let dtw_us: f64 = {
        let (t, f) = out.sequences.iter().fold((0.0, 0usize), |(t, f), s| {
            (t + s.dtw.time_s, f + s.dtw.frames)
        });
        1e6 * t / f.max(1) as f64
    };
    metrics.insert("dtw_match_us_300".into(), timing(dtw_us, "µs"));
    metrics.insert(
        "dtw_distance_us_1000".into(),
        timing(out.dtw_distance_us_1000, "µs"),
    );
    metrics.insert("eval_s".into(), timing(out.eval_s, "s"));
    let tables = vec![Table {
        caption: "Per sequence: 3-D fingertip error (mm), correctly matched contour points (%), fingertips without reconstruction, matching time per frame (ms)".into(),
        header: vec![
            "sequence".into(),
            "method".into(),
            "fingertip mean".into(),
            "median".into(),
            "90th pct".into(),
            "match rate %".into(),
            "tips missed".into(),
            "ms / frame".into(),
        ],
        rows,
    }, Table {
        caption: "Diagnosis of the DTW (contour_dtw::eval::DtwDiagnosis): match rate of the tracker (start from the previous frame) and of the same DP started in every frame from a correct pair (by the ground truth). Where the two agree, the wrong matches are the optimum of the eq. 9 objective (the epipolar ambiguity of Fig. 2), not a failure of the start-pair selection".into(),
        header: vec![
            "sequence".into(),
            "DTW match rate %, tracked start".into(),
            "from a true start pair".into(),
        ],
        rows: diagnosis_rows,
    }];
    let mut notes = vec![
        "Data: synthetic stereo hand sequences (contour_dtw::sim, docs/romero2008-hand-sequences.md): the articulated hand of datasets/models/human_hand.urdf ray-cast into a calibrated stereo head, contours by border following, every contour pixel with its true 3-D surface point. The paper's sequences and hand-marked ground truth are not available; it reports only density plots (Figs. 7–10), so no metric has a paper value and the comparison is with the paper's finding: ICP as good or slightly better on waving, DTW clearly better on the three object sequences.".into(),
        format!(
            "Protocol (contour_dtw::eval): contours resampled to {} points; DTW with steps (0,1), (1,0) × 1.5 and (1,1) × 1 on the distance to the epipolar line, the first frame from the minimum-cost start pair and later frames from the previous frame's middle pair; ICP with an affine model from the ellipse initialisation, at most 50 iterations, closest points in 2-D. Fingertips are curvature peaks of the left contour; their error is the distance of their triangulated 3-D point from the true 3-D point of that contour point. A match is correct when the true 3-D points of the two contour points are within {} cm; the match rate counts the left points that have such a partner in the right contour.",
            config.contour_points,
            100.0 * config.match_tolerance_m
        ),
    ];
    if ctx.quick {
        notes.push(format!(
            "--quick: {} frames per sequence (full: 100).",
            config.generator.frames
        ));
    }
    Ok(Report {
        paper: "romero2008".into(),
        title: "Romero, Kragic, Kyrki, Argyros, DTW for binocular hand tracking and reconstruction (ICRA 2008)".into(),
        quick: ctx.quick,
        seed: ctx.seed,
        git_commit: ctx.git_commit.clone(),
        protocol: serde_json::json!({
            "config": config,
            "seed": contour_dtw::eval::SEED,
        }),
        metrics,
        tables,
        notes,
        wall_time_s: 0.0,
        figures,
        heatmaps: vec![],
    })
}
