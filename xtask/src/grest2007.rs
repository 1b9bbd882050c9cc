//! `cargo xtask eval grest2007`: Grest & Krüger 2007 (paper 05), the gradient-enhanced
//! particle filter on synthetic depth data: the §5 arm experiment (15 cm depth noise
//! and noise-free), the §6 full-body experiment (24 DOF, the person turns, an arm and a
//! leg are hidden), a recorded walk retargeted onto the same body, and the timings.
//! The protocol lives in `gepf::eval`; this module runs it and builds the report.

use crate::figure::{Figure, Series, Style};
use crate::registry::EvalContext;
use crate::report::{Better, Metric, Report, Table};
use anyhow::Result;
use gepf::eval::{
    body_truth, frames_lost, leg_params, run_arm, run_body, time_per_particle, walk_truth,
    ArmConfig, ArmRun, BodyConfig, BodyError, BodyRun, ARM_FRAMES, ARM_JOINTS, BODY_FRAMES, LIMBS,
    LOST_BASE_M, LOST_THRESHOLD_DEG, OCCLUDED_FRACTION, SEED, WALK_FRAMES,
};
use gepf::{ArticulatedBody, DepthLikelihoodParams, ProjectiveParams};
use oac_core::rng::item_seed;
use std::collections::BTreeMap;

/// The paper's time per particle: 2 s for 10 000 points and 24 DOF (2 GHz Core 2).
const PAPER_S_PER_PARTICLE: f64 = 2.0;
/// The paper's time per particle for 1 000 points and 14 DOF.
const PAPER_S_PER_PARTICLE_14: f64 = 0.2;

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

/// Frames of the §6 sequence timed with the paper's 100 particles in `--quick` runs.
const QUICK_TIMING_FRAMES: usize = 4;

/// The full-body table's row of one tracker.
fn body_row(name: &str, run: &BodyRun, errors: &[BodyError], ms_per_frame: f64) -> Vec<String> {
    let n = errors.len().max(1) as f64;
    let limb = |l: usize| errors.iter().map(|e| e.limb_deg[l]).sum::<f64>() / n;
    let base_cm = 100.0 * errors.iter().map(|e| e.base_m).sum::<f64>() / n;
    let recovery = run
        .frames_to_recovery(errors)
        .map_or_else(|| "never".to_string(), |f| f.to_string());
    vec![
        name.to_string(),
        format!("{:.1}", BodyRun::mean_joints_deg(errors)),
        format!("{:.1}", limb(0)),
        format!("{:.1}", limb(1)),
        format!("{:.1}", limb(2)),
        format!("{:.1}", limb(3)),
        format!("{base_cm:.1}"),
        BodyRun::frames_lost(errors).to_string(),
        recovery,
        format!("{ms_per_frame:.0}"),
    ]
}

/// `[mean, max]` of column `j` of per-frame rows.
fn mean_max<R: AsRef<[f64]>>(rows: &[R], j: usize) -> [f64; 2] {
    let v: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.as_ref().get(j).copied())
        .collect();
    [
        v.iter().sum::<f64>() / v.len().max(1) as f64,
        v.iter().copied().fold(0.0, f64::max),
    ]
}

/// First and last occluded frame of a run (`None`: no occlusion).
fn occlusion_span(run: &BodyRun) -> Option<(usize, usize)> {
    Some((
        run.occluded.iter().position(|&o| o)?,
        run.occluded.iter().rposition(|&o| o)?,
    ))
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
    // A second variant: the particles weighted by the depth-map likelihood.
    let depthlik_config = ArmConfig {
        depth_likelihood: Some(DepthLikelihoodParams::default()),
        ..config.clone()
    };
    let depthlik = run_arm(&body, &depthlik_config, 0.15, item_seed(SEED, 1))?;
    // A third: along the camera's rays in both trackers (projective association and
    // the noise metric) and the depth-map likelihood.
    let ray_config = ArmConfig {
        depth_likelihood: Some(DepthLikelihoodParams::default()),
        projective: Some(ProjectiveParams::default()),
        noise_weighted: true,
        ..config.clone()
    };
    let ray = run_arm(&body, &ray_config, 0.15, item_seed(SEED, 1))?;
    let per_particle_s = time_per_particle(&body, 10_000, &[], 5, item_seed(SEED, 3))?;
    let per_particle_14_s =
        time_per_particle(&body, 1_000, &leg_params(&body)?, 5, item_seed(SEED, 3))?;
    // §6 and the recorded walk: all 24 DOF.
    let body_config = BodyConfig::new(ctx.quick);
    let turn_truth = body_truth(&body, BODY_FRAMES)?;
    let turn = run_body(&body, &body_config, &turn_truth, item_seed(SEED, 4))?;
    let (walk_q, walk_rms_m) = walk_truth(&body, WALK_FRAMES)?;
    let walk = run_body(&body, &body_config, &walk_q, item_seed(SEED, 5))?;
    let full_config = BodyConfig::new(false);
    let fps_100p = if ctx.quick {
        let timed = run_body(
            &body,
            &full_config,
            &turn_truth[..QUICK_TIMING_FRAMES],
            item_seed(SEED, 4),
        )?;
        1.0 / timed.gepf_s_per_frame
    } else {
        1.0 / turn.gepf_s_per_frame
    };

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
        "arm_depthlik_gepf_err_mean_deg".into(),
        error_metric(m(&depthlik.gepf_best_err_deg)),
    );
    metrics.insert(
        "arm_depthlik_gepf_min_err_mean_deg".into(),
        error_metric(m(&depthlik.gepf_min_err_deg)),
    );
    metrics.insert(
        "arm_depthlik_gepf_frames_lost".into(),
        frames_metric(frames_lost(&depthlik.gepf_best_err_deg)),
    );
    metrics.insert(
        "arm_ray_gn_err_mean_deg".into(),
        error_metric(m(&ray.gn_err_deg)),
    );
    metrics.insert(
        "arm_ray_gepf_err_mean_deg".into(),
        error_metric(m(&ray.gepf_best_err_deg)),
    );
    metrics.insert(
        "arm_ray_gepf_min_err_mean_deg".into(),
        error_metric(m(&ray.gepf_min_err_deg)),
    );
    metrics.insert(
        "arm_ray_gn_frames_lost".into(),
        frames_metric(frames_lost(&ray.gn_err_deg)),
    );
    metrics.insert(
        "arm_ray_gepf_frames_lost".into(),
        frames_metric(frames_lost(&ray.gepf_best_err_deg)),
    );
    metrics.insert(
        "ms_per_particle_24dof_10k".into(),
        timing(1e3 * per_particle_s, Some(1e3 * PAPER_S_PER_PARTICLE), "ms"),
    );
    metrics.insert(
        "ms_per_particle_14dof_1k".into(),
        timing(
            1e3 * per_particle_14_s,
            Some(1e3 * PAPER_S_PER_PARTICLE_14),
            "ms",
        ),
    );
    metrics.insert(
        "arm_gepf_ms_per_frame".into(),
        timing(1e3 * noisy.gepf_s_per_frame, None, "ms"),
    );
    for (prefix, run) in [("body", &turn), ("walk", &walk)] {
        metrics.insert(
            format!("{prefix}_gn_err_mean_deg"),
            error_metric(BodyRun::mean_joints_deg(&run.gn)),
        );
        metrics.insert(
            format!("{prefix}_gepf_err_mean_deg"),
            error_metric(BodyRun::mean_joints_deg(&run.gepf)),
        );
        metrics.insert(
            format!("{prefix}_gepf_min_err_mean_deg"),
            error_metric(ArmRun::mean(&run.gepf_min_joints_deg)),
        );
        metrics.insert(
            format!("{prefix}_gn_frames_lost"),
            frames_metric(BodyRun::frames_lost(&run.gn)),
        );
        metrics.insert(
            format!("{prefix}_gepf_frames_lost"),
            frames_metric(BodyRun::frames_lost(&run.gepf)),
        );
        metrics.insert(
            format!("{prefix}_gepf_ms_per_frame"),
            timing(1e3 * run.gepf_s_per_frame, None, "ms"),
        );
    }
    metrics.insert(
        "body_fps_100p".into(),
        Metric {
            value: fps_100p,
            paper: None,
            unit: "frames/s".into(),
            better: Better::Higher,
            tol: 0.0,
            check: false,
        },
    );
    metrics.insert(
        "walk_retarget_rms_cm".into(),
        Metric {
            value: 100.0 * walk_rms_m,
            paper: None,
            unit: "cm".into(),
            better: Better::Lower,
            tol: 0.1,
            check: true,
        },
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
    let mut tables = vec![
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
                row(
                    "σ_depth = 15 cm, GEPF weighted by the depth-map likelihood (variant)",
                    &depthlik,
                ),
                row(
                    "σ_depth = 15 cm, along the rays: projective association and noise-weighted residuals in both trackers, the depth-map likelihood in the GEPF (variant)",
                    &ray,
                ),
            ],
        },
        Table {
            caption: "Time per particle and frame: one gradient tracking (3 ICP rounds) on one core".into(),
            header: vec!["".into(), "paper (2 GHz Core 2), ms".into(), "ours, ms".into(), "speed-up".into()],
            rows: vec![
                vec![
                    "24 DOF, ≈ 10 000 points".into(),
                    format!("{:.0}", 1e3 * PAPER_S_PER_PARTICLE),
                    format!("{:.1}", 1e3 * per_particle_s),
                    format!("{:.0}×", PAPER_S_PER_PARTICLE / per_particle_s),
                ],
                vec![
                    "14 DOF (legs held), ≈ 1 000 points".into(),
                    format!("{:.0}", 1e3 * PAPER_S_PER_PARTICLE_14),
                    format!("{:.2}", 1e3 * per_particle_14_s),
                    format!("{:.0}×", PAPER_S_PER_PARTICLE_14 / per_particle_14_s),
                ],
            ],
        },
        Table {
            caption: "§5 arm sequence, 15 cm depth noise: absolute error per joint (deg), mean / max over the frames".into(),
            header: vec![
                "joint".into(),
                "gradient tracking".into(),
                "GEPF, best-weighted".into(),
            ],
            rows: ARM_JOINTS
                .iter()
                .enumerate()
                .map(|(j, name)| {
                    let [gm, gx] = mean_max(&noisy.gn_joint_err_deg, j);
                    let [pm, px] = mean_max(&noisy.gepf_joint_err_deg, j);
                    vec![
                        name.to_string(),
                        format!("{gm:.1} / {gx:.1}"),
                        format!("{pm:.1} / {px:.1}"),
                    ]
                })
                .collect(),
        },
    ];
    let body_header = vec![
        "sequence, tracker".into(),
        "mean joint error (deg)".into(),
        format!("{} (deg)", LIMBS[0].0),
        format!("{} (deg)", LIMBS[1].0),
        format!("{} (deg)", LIMBS[2].0),
        format!("{} (deg)", LIMBS[3].0),
        "base position (cm)".into(),
        "frames lost".into(),
        "frames to recovery after the occlusion".into(),
        "ms / frame".into(),
    ];
    let mut body_rows = Vec::new();
    for (name, run) in [("§6 turn", &turn), ("recorded walk", &walk)] {
        body_rows.push(body_row(
            &format!("{name}, gradient tracking"),
            run,
            &run.gn,
            1e3 * run.gn_s_per_frame,
        ));
        body_rows.push(body_row(
            &format!("{name}, GEPF best-weighted"),
            run,
            &run.gepf,
            1e3 * run.gepf_s_per_frame,
        ));
        body_rows.push(vec![
            format!("{name}, GEPF best of its hypotheses"),
            format!("{:.1}", ArmRun::mean(&run.gepf_min_joints_deg)),
            String::new(),
            String::new(),
            String::new(),
            String::new(),
            String::new(),
            String::new(),
            String::new(),
            String::new(),
        ]);
    }
    tables.push(Table {
        caption: format!(
            "§6 full body, 24 DOF estimated (all free), {} GEPF particles, ≈ {:.0} points per frame: mean absolute error of the 18 joint angles, per limb, of the base position; a frame is lost when a limb's mean error exceeds {LOST_THRESHOLD_DEG:.0}° or the base is off by more than {:.0} cm",
            body_config.particles,
            turn.points_mean,
            100.0 * LOST_BASE_M
        ),
        header: body_header,
        rows: body_rows,
    });
    let joint_names: Vec<&str> = LIMBS.iter().flat_map(|(_, j)| j.iter().copied()).collect();
    let per_joint =
        |e: &[BodyError]| -> Vec<Vec<f64>> { e.iter().map(|x| x.joint_deg.clone()).collect() };
    let (turn_gn, turn_pf) = (per_joint(&turn.gn), per_joint(&turn.gepf));
    tables.push(Table {
        caption: "§6 turn: absolute error per joint (deg), mean / max over the frames".into(),
        header: vec![
            "joint".into(),
            "gradient tracking".into(),
            "GEPF, best-weighted".into(),
        ],
        rows: joint_names
            .iter()
            .enumerate()
            .map(|(j, name)| {
                let [gm, gx] = mean_max(&turn_gn, j);
                let [pm, px] = mean_max(&turn_pf, j);
                vec![
                    name.to_string(),
                    format!("{gm:.1} / {gx:.1}"),
                    format!("{pm:.1} / {px:.1}"),
                ]
            })
            .collect(),
    });
    tables.push(Table {
        caption: "Full-body speed (24 DOF, ≈ 10 000 points, 100 particles, all threads)".into(),
        header: vec!["".into(), "target (issue #9)".into(), "ours".into()],
        rows: vec![vec![
            "GEPF frames per second".into(),
            "≥ 1".into(),
            format!("{fps_100p:.2}"),
        ]],
    });
    let mut figures = vec![
        Figure {
            name: "fig5-arm-noise".into(),
            title: "Fig. 5: arm-angle error per frame, 15 cm depth noise (clipped at 90°)".into(),
            x_label: "frame (25 Hz)".into(),
            y_label: "mean |error| of the 4 arm angles (deg)".into(),
            series: vec![
                series("gradient tracking", &noisy.gn_err_deg),
                series("GEPF, best-weighted", &noisy.gepf_best_err_deg),
                series("GEPF, best of its hypotheses", &noisy.gepf_min_err_deg),
                series(
                    "GEPF with the depth-map likelihood, best-weighted",
                    &depthlik.gepf_best_err_deg,
                ),
                series(
                    "gradient tracking along the rays (variant)",
                    &ray.gn_err_deg,
                ),
                series(
                    "GEPF along the rays, best-weighted (variant)",
                    &ray.gepf_best_err_deg,
                ),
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
    for (name, title, run) in [
        (
            "fig8-body-turn",
            "§6: full-body error per frame, the person turns (clipped at 90°)",
            &turn,
        ),
        (
            "walk",
            "Recorded walk: full-body error per frame (clipped at 90°)",
            &walk,
        ),
    ] {
        let joints = |e: &[BodyError]| e.iter().map(|x| x.joints_deg).collect::<Vec<_>>();
        let worst = |e: &[BodyError]| {
            e.iter()
                .map(|x| x.limb_deg.iter().copied().fold(0.0, f64::max))
                .collect::<Vec<_>>()
        };
        figures.push(Figure {
            name: name.into(),
            title: title.into(),
            x_label: "frame (25 Hz)".into(),
            y_label: "mean |error| of the 18 joint angles, or of the worst limb's (deg)".into(),
            series: vec![
                series("gradient tracking", &joints(&run.gn)),
                series("GEPF, best-weighted", &joints(&run.gepf)),
                series("GEPF, best of its hypotheses", &run.gepf_min_joints_deg),
                series("gradient tracking, worst limb", &worst(&run.gn)),
                series("GEPF best-weighted, worst limb", &worst(&run.gepf)),
            ],
        });
    }
    let mut notes = vec![
        format!(
            "Summary: with the paper's closest points and residual likelihood the GEPF does not beat gradient tracking on the noisy arm ({:.1}° against {:.1}°); along the camera's rays (variant arm_ray_*) it tracks the arm where gradient tracking fails ({:.1}° with {} of {} frames lost, against {:.1}° with {}). On the §6 turn the GEPF halves gradient tracking's error ({:.1}° against {:.1}°), but gradient tracking does not lose the person for good on this synthetic data, unlike the paper's recording.",
            m(&noisy.gepf_best_err_deg),
            m(&noisy.gn_err_deg),
            m(&ray.gepf_best_err_deg),
            frames_lost(&ray.gepf_best_err_deg),
            config.frames,
            m(&ray.gn_err_deg),
            frames_lost(&ray.gn_err_deg),
            BodyRun::mean_joints_deg(&turn.gepf),
            BodyRun::mean_joints_deg(&turn.gn),
        ),
        format!("§5 protocol: the 24-DOF full body (human_full_body.urdf) 2 m in front of a depth camera at 1.3 m, right arm moving through {ARM_FRAMES} frames (shoulder flexion, abduction, twist, elbow flexion); only the four arm angles are estimated (\"the motion involves four DOF\"), the rest of the body is at its true pose. Both trackers start from the true first pose. Depth data: docs/grest2007-depth-sequences.md."),
        "The paper plots, for the GEPF, the minimum error over all hypotheses (\"the particle with the largest likelihood does not always give the correct pose\"); we report both that and the best-weighted hypothesis, which a user gets.".to_string(),
        "The paper gives its errors only as plots (Figs. 5, 6), so no error metric has a paper value.".to_string(),
        "Variant beyond the paper (arm_weighted_*): the same run with the residuals of the descent and of the likelihood weighted by the sensor's anisotropic noise, r^T R diag(1, 1, σ_lat²/σ_depth²) R^T r (GaussNewton::set_metric); the protocol's rows use eq. 3's Euclidean cost.".to_string(),
        "Variant beyond the paper (last row, arm_depthlik_*): the GEPF's particles weighted by a depth-map likelihood (gepf::likelihood: each hypothesis rendered into a 4 × 4-pixel-cell image of the sensor's camera and compared cell by cell with the binned points, silhouette mismatches and depth errors along the rays) instead of the closest-point residual; the descent is unchanged. Its temperature was chosen on a training variant (the motion played backwards, other noise seeds), not on this run. Gradient tracking is the same as in the first row.".to_string(),
        "Variant beyond the paper (arm_ray_*): both trackers match each point with the model surface seen along its own camera ray (gepf::projective: the hypothesis rendered at half resolution, ray hits or the nearest silhouette pixel within 24 pixels, hidden surfaces beyond a 45 cm depth gate by closest points) and weigh the residuals by the noise as in arm_weighted_*; the GEPF weighs its particles by the depth-map likelihood. Chosen on the training variant (GEPF best-weighted 13.1° and 9.2° on two seeds against gradient tracking's 19.1° and 19.8° there), not on this run.".to_string(),
    ];
    let span = |run: &BodyRun| {
        occlusion_span(run).map_or_else(|| "none".to_string(), |(a, b)| format!("frames {a}–{b}"))
    };
    notes.push(format!(
        "§6 protocol (gepf::eval::body_truth, docs/grest2007-depth-sequences.md): {BODY_FRAMES} frames at 25 Hz; the person stands 2.8 m from the camera, reaches, marches a step with each leg, turns 90° (frames 55–100) so that the left arm and leg are hidden behind the body, moves them while hidden (the arm is raised sideways and bent, the leg spread and twisted), and turns back 60° (frames 150–178). Depth noise σ_depth = 2 cm, σ_lateral = 0.5 cm (stereo with a 25 cm baseline at 2.8 m). Both trackers estimate all 24 DOF from the true first pose. A limb counts as occluded when fewer than {:.0} % of its best-seen number of points are visible: {} in the turn.",
        100.0 * OCCLUDED_FRACTION,
        span(&turn)
    ));
    notes.push(format!(
        "Recorded walk (gepf::eval::walk_truth): datasets/motions/humanoid3d_walk.txt (DeepMimic, from pybullet_data, zlib licence) looped on a treadmill (root progress removed), retargeted onto human_full_body.urdf (RMS landmark residual {:.1} cm) and seen walking obliquely towards the camera; {WALK_FRAMES} frames, same sensor and settings. The far arm is partly hidden in most frames ({}), so its frames-to-recovery column says little.",
        100.0 * walk_rms_m,
        span(&walk)
    ));
    notes.push("The paper reports its §6 result qualitatively (Fig. 8: the GEPF tracks all 180 frames; gradient tracking is correct up to about frame 130 and then loses track for good); it gives no error figures, so the body_* metrics have no paper value.".to_string());
    if ctx.quick {
        notes.push(format!(
            "--quick: arm {} frames, {} points, {} particles (full: {ARM_FRAMES} frames, 10 000 points, 20 particles); full body {} points and {} particles (full: 10 000 and 100); body_fps_100p is timed on the first {QUICK_TIMING_FRAMES} frames with the full settings.",
            config.frames, config.depth.target_points, config.particles,
            body_config.depth.target_points, body_config.particles
        ));
    }
    let protocol = serde_json::json!({
        "seed": SEED,
        "arm": config,
        "body": body_config,
        "body_frames": BODY_FRAMES,
        "walk_frames": WALK_FRAMES,
        "lost_threshold_deg": LOST_THRESHOLD_DEG,
        "lost_base_m": LOST_BASE_M,
        "occluded_fraction": OCCLUDED_FRACTION,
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
