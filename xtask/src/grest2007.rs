//! `cargo xtask eval grest2007`: Grest & Krüger 2007 (paper 05), the gradient-enhanced
//! particle filter on synthetic depth data. So far the §5 arm experiment (15 cm depth
//! noise and noise-free) and the per-particle timing; the §6 full-body experiment and
//! the recorded-clip sequence are still to come (issue #9). The protocol lives in
//! `gepf::eval`; this module runs it and builds the report.

use crate::figure::{Figure, Series, Style};
use crate::registry::EvalContext;
use crate::report::{Better, Metric, Report, Table};
use anyhow::Result;
use gepf::eval::{
    frames_lost, run_arm, time_per_particle, ArmConfig, ArmRun, ARM_FRAMES, LOST_THRESHOLD_DEG,
    SEED,
};
use gepf::ArticulatedBody;
use oac_core::rng::item_seed;
use std::collections::BTreeMap;

/// The paper's time per particle: 2 s for 10 000 points and 24 DOF (2 GHz Core 2).
const PAPER_S_PER_PARTICLE: f64 = 2.0;

fn error_metric(value: f64) -> Metric {
    Metric {
        value,
        paper: None,
        unit: "deg".into(),
        better: Better::Lower,
        tol: ((0.25 * value).max(1.0) * 10.0).ceil() / 10.0,
        check: true,
    }
}

fn frames_metric(value: usize) -> Metric {
    let v = value as f64;
    Metric {
        value: v,
        paper: None,
        unit: "frames".into(),
        better: Better::Lower,
        tol: (0.25 * v).max(3.0).ceil(),
        check: true,
    }
}

fn timing(value: f64, paper: Option<f64>, unit: &str) -> Metric {
    Metric {
        value,
        paper,
        unit: unit.into(),
        better: Better::Lower,
        tol: 0.0,
        check: false,
    }
}

fn series(label: &str, errors: &[f64]) -> Series {
    Series {
        label: label.into(),
        points: errors
            .iter()
            .enumerate()
            .map(|(k, &e)| (k as f64, e.min(90.0)))
            .collect(),
        style: Style::Line,
    }
}

/// Runs the evaluation and builds the report.
pub fn eval(ctx: &EvalContext) -> Result<Report> {
    let config = ArmConfig::new(ctx.quick);
    let body = ArticulatedBody::full_body()?;
    let noisy = run_arm(&body, &config, 0.15, item_seed(SEED, 1))?;
    let clean = run_arm(&body, &config, 0.0, item_seed(SEED, 2))?;
    // A variant beyond the paper: residuals weighted by the sensor's anisotropic noise.
    let weighted_config = ArmConfig {
        noise_weighted: true,
        ..config.clone()
    };
    let weighted = run_arm(&body, &weighted_config, 0.15, item_seed(SEED, 1))?;
    let per_particle_s = time_per_particle(&body, 5, item_seed(SEED, 3))?;

    let mut metrics = BTreeMap::new();
    let m = ArmRun::mean;
    metrics.insert(
        "arm_gn_err_mean_deg".into(),
        error_metric(m(&noisy.gn_err_deg)),
    );
    metrics.insert(
        "arm_gepf_err_mean_deg".into(),
        error_metric(m(&noisy.gepf_best_err_deg)),
    );
    metrics.insert(
        "arm_gepf_min_err_mean_deg".into(),
        error_metric(m(&noisy.gepf_min_err_deg)),
    );
    metrics.insert(
        "arm_gn_frames_lost".into(),
        frames_metric(frames_lost(&noisy.gn_err_deg)),
    );
    metrics.insert(
        "arm_gepf_frames_lost".into(),
        frames_metric(frames_lost(&noisy.gepf_best_err_deg)),
    );
    metrics.insert(
        "arm_gepf_min_frames_lost".into(),
        frames_metric(frames_lost(&noisy.gepf_min_err_deg)),
    );
    metrics.insert(
        "arm_noisefree_gn_err_mean_deg".into(),
        error_metric(m(&clean.gn_err_deg)),
    );
    metrics.insert(
        "arm_noisefree_gepf_err_mean_deg".into(),
        error_metric(m(&clean.gepf_best_err_deg)),
    );
    metrics.insert(
        "arm_weighted_gn_err_mean_deg".into(),
        error_metric(m(&weighted.gn_err_deg)),
    );
    metrics.insert(
        "arm_weighted_gepf_err_mean_deg".into(),
        error_metric(m(&weighted.gepf_best_err_deg)),
    );
    metrics.insert(
        "ms_per_particle_24dof_10k".into(),
        timing(1e3 * per_particle_s, Some(1e3 * PAPER_S_PER_PARTICLE), "ms"),
    );
    metrics.insert(
        "arm_gepf_ms_per_frame".into(),
        timing(1e3 * noisy.gepf_s_per_frame, None, "ms"),
    );

    let row = |name: &str, run: &ArmRun| {
        vec![
            name.to_string(),
            format!("{:.0} / {:.0}", run.points_mean, run.arm_points_mean),
            format!(
                "{:.1} ({} lost)",
                m(&run.gn_err_deg),
                frames_lost(&run.gn_err_deg)
            ),
            format!(
                "{:.1} ({} lost)",
                m(&run.gepf_best_err_deg),
                frames_lost(&run.gepf_best_err_deg)
            ),
            format!(
                "{:.1} ({} lost)",
                m(&run.gepf_min_err_deg),
                frames_lost(&run.gepf_min_err_deg)
            ),
            format!("{:.1}", 1e3 * run.gn_s_per_frame),
            format!("{:.1}", 1e3 * run.gepf_s_per_frame),
        ]
    };
    let tables = vec![
        Table {
            caption: format!(
                "§5 arm sequence ({} frames): mean absolute error of the four arm angles (deg) and frames with an error above {LOST_THRESHOLD_DEG:.0}°; GEPF with {} particles",
                config.frames, config.particles
            ),
            header: vec![
                "depth noise".into(),
                "points / on the arm".into(),
                "gradient tracking".into(),
                "GEPF, best-weighted".into(),
                "GEPF, best of its hypotheses (Fig. 5)".into(),
                "ms / frame, gradient tracking".into(),
                "ms / frame, GEPF (all threads)".into(),
            ],
            rows: vec![
                row("σ_depth = 15 cm, σ_lateral = 1 cm", &noisy),
                row("none", &clean),
                row(
                    "σ_depth = 15 cm, residuals weighted by the noise (variant)",
                    &weighted,
                ),
            ],
        },
        Table {
            caption: "Time per particle and frame: one gradient tracking (3 ICP rounds) with all 24 DOF free on ≈ 10 000 points".into(),
            header: vec!["".into(), "paper (2 GHz Core 2)".into(), "ours".into()],
            rows: vec![vec![
                "ms per particle".into(),
                format!("{:.0}", 1e3 * PAPER_S_PER_PARTICLE),
                format!("{:.1}", 1e3 * per_particle_s),
            ]],
        },
    ];
    let figures = vec![
        Figure {
            name: "fig5-arm-noise".into(),
            title: "Fig. 5: arm-angle error per frame, 15 cm depth noise (clipped at 90°)".into(),
            x_label: "frame (25 Hz)".into(),
            y_label: "mean |error| of the 4 arm angles (deg)".into(),
            series: vec![
                series("gradient tracking", &noisy.gn_err_deg),
                series("GEPF, best-weighted", &noisy.gepf_best_err_deg),
                series("GEPF, best of its hypotheses", &noisy.gepf_min_err_deg),
            ],
        },
        Figure {
            name: "fig6-arm-noise-free".into(),
            title: "Fig. 6: arm-angle error per frame without noise".into(),
            x_label: "frame (25 Hz)".into(),
            y_label: "mean |error| of the 4 arm angles (deg)".into(),
            series: vec![
                series("gradient tracking", &clean.gn_err_deg),
                series("GEPF, best-weighted", &clean.gepf_best_err_deg),
            ],
        },
    ];
    let mut notes = vec![
        "Status: issue #9 in progress. This report covers the §5 arm experiment and the per-particle timing; the §6 full-body experiment (turning person, occlusions, 100 particles), the recorded-clip sequence and their metrics (body_*, body_fps_100p) are still to come.".to_string(),
        format!("§5 protocol: the 24-DOF full body (human_full_body.urdf) 2 m in front of a depth camera at 1.3 m, right arm moving through {ARM_FRAMES} frames (shoulder flexion, abduction, twist, elbow flexion); only the four arm angles are estimated (\"the motion involves four DOF\"), the rest of the body is at its true pose. Both trackers start from the true first pose. Depth data: docs/grest2007-depth-sequences.md."),
        "The paper plots, for the GEPF, the minimum error over all hypotheses (\"the particle with the largest likelihood does not always give the correct pose\"); we report both that and the best-weighted hypothesis, which a user gets.".to_string(),
        "The paper gives its errors only as plots (Figs. 5, 6), so no error metric has a paper value.".to_string(),
        "Variant beyond the paper (last row, arm_weighted_*): the same run with the residuals of the descent and of the likelihood weighted by the sensor's anisotropic noise, r^T R diag(1, 1, σ_lat²/σ_depth²) R^T r (GaussNewton::set_metric); the protocol's rows use eq. 3's Euclidean cost.".to_string(),
    ];
    if ctx.quick {
        notes.push(format!(
            "--quick: {} frames, {} points, {} particles (full: {ARM_FRAMES} frames, 10 000 points, 20 particles).",
            config.frames, config.depth.target_points, config.particles
        ));
    }
    let protocol = serde_json::json!({
        "seed": SEED,
        "arm": config,
        "lost_threshold_deg": LOST_THRESHOLD_DEG,
        "arm_points_mean": noisy.arm_points_mean,
        "points_mean": noisy.points_mean,
        "threads": rayon::current_num_threads(),
    });
    Ok(Report {
        paper: "grest2007".into(),
        title: "Grest & Krüger, Gradient-enhanced particle filter for vision-based motion capture (2007)".into(),
        quick: ctx.quick,
        seed: ctx.seed,
        git_commit: ctx.git_commit.clone(),
        protocol,
        metrics,
        tables,
        notes,
        wall_time_s: 0.0,
        figures,
        heatmaps: vec![],
        images: vec![],
    })
}
