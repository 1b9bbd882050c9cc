//! `cargo xtask demo`: the report's joint demo end to end (issue #10; `oac-demo`). A
//! seated person points at random table positions; the scene is rendered as stereo
//! images, tracked by mocap-pf, recognised online by the PHMM of the last part of
//! pointing (trained on a tracked training scene of its own seed), and the robot
//! reaches for each recovered position with a movement synthesised by splines-lwr.
//! Prints per event the true and recovered positions, the error, the detection delay
//! and the robot's final distance; writes `docs/results/demo[.quick].{md,json}` and
//! the run's MCAP file (`target/demo/demo[.quick].mcap`). The pipeline lives in
//! `oac-demo`; this module only runs it and builds the report.

use crate::registry::EvalContext;
use crate::report::{progress, Better, Metric, Report, Table};
use anyhow::{Context, Result};
use oac_core::rng::item_seed;
use oac_demo::{random_events, Demo, DemoConfig, FrameRecord, McapLog};
use std::collections::BTreeMap;
use std::time::Instant;

/// Pointing events of the test scene (quick: 3).
const EVENTS: usize = 6;
/// Training rounds of the recogniser in quick mode (the full run: the default 6).
const QUICK_TRAIN_REPETITIONS: usize = 3;
/// Every how many frames the MCAP keeps the camera images.
const IMAGE_EVERY: usize = 5;

fn metric(value: f64, unit: &str, better: Better, tol: f64, check: bool) -> Metric {
    Metric {
        value,
        paper: None,
        unit: unit.into(),
        better,
        tol,
        check,
    }
}

/// Runs the demo (module docs).
pub fn eval(ctx: &EvalContext) -> Result<Report> {
    let mut config = DemoConfig::default();
    if ctx.quick {
        config.recognizer.train_repetitions = QUICK_TRAIN_REPETITIONS;
    }
    let n_events = if ctx.quick { 3 } else { EVENTS };
    let t = Instant::now();
    println!(
        "training: rendering and tracking {} pointing movements for the recogniser …",
        9 * config.recognizer.train_repetitions
    );
    let demo = Demo::train(&config).context("training the demo")?;
    let train_s = t.elapsed().as_secs_f64();

    // The test scene: its own seeds, never seen in training or calibration.
    let scene_seed = item_seed(ctx.seed, 10);
    let events = random_events(n_events, scene_seed);
    let tracker = mocap_pf::UpperBody::paper()?;
    let mut log = McapLog::new(tracker.model(), config.scene.rate_hz, IMAGE_EVERY)?;
    let frames =
        oac_demo::Scene::build(demo.generator(), &events, demo.scene_params(), scene_seed)?.len();
    let bar = progress(frames as u64, "pipeline");
    let run = demo.run(&events, scene_seed, |f: &FrameRecord<'_>| {
        bar.inc(1);
        log.record(f)
    })?;
    bar.finish_and_clear();
    let dir = ctx.root.join("target").join("demo");
    std::fs::create_dir_all(&dir)?;
    let mcap = dir.join(if ctx.quick {
        "demo.quick.mcap"
    } else {
        "demo.mcap"
    });
    log.write(&run, demo.library(), &mcap)
        .with_context(|| format!("writing {}", mcap.display()))?;
    let mcap_mb = std::fs::metadata(&mcap).map_or(0.0, |m| m.len() as f64 / 1e6);

    let outcome = &run.outcome;
    let mut rows = Vec::new();
    for (i, e) in outcome.events.iter().enumerate() {
        let t = e.truth.table_point;
        let mut row = vec![
            format!("{}", i + 1),
            format!("({:.2}, {:.2})", e.truth.table_uv[0], e.truth.table_uv[1]),
            format!("({:.3}, {:.3})", t.x, t.y),
        ];
        match e.detection.map(|k| (k, &run.detections[k])) {
            Some((k, d)) => {
                let m = run.moves.iter().find(|m| m.detection == k);
                row.extend([
                    format!("({:.3}, {:.3})", d.table_point.x, d.table_point.y),
                    format!("{:.1}", 100.0 * e.position_err_m.unwrap_or(f64::NAN)),
                    format!("{:+}", e.delay_frames.unwrap_or(0)),
                    m.map_or("—".into(), |m| {
                        format!(
                            "{:.2}{}",
                            100.0 * m.reach.error_m,
                            if m.clamped { " (goal clamped)" } else { "" }
                        )
                    }),
                ]);
            }
            None => row.extend(["missed".into(), "—".into(), "—".into(), "—".into()]),
        }
        rows.push(row);
    }
    for &k in &outcome.false_detections {
        let d = &run.detections[k];
        rows.push(vec![
            "false".into(),
            "—".into(),
            "—".into(),
            format!("({:.3}, {:.3})", d.table_point.x, d.table_point.y),
            "—".into(),
            format!("frame {}", d.report_frame),
            "—".into(),
        ]);
    }
    let table = Table {
        caption: format!(
            "Pointing events of the test scene ({} frames at {} Hz; world frame, m; delay: frames from the hand coming to rest to the report)",
            run.scene.len(),
            config.scene.rate_hz
        ),
        header: [
            "event",
            "(u, v)",
            "true point",
            "recovered point",
            "error (cm)",
            "delay (frames)",
            "robot final distance (cm)",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    };

    let median_after_warmup = |err: &dyn Fn(&oac_demo::TrackedFrame) -> f64| {
        let mut e: Vec<f64> = run
            .tracked
            .iter()
            .skip(config.recognizer.warmup_frames)
            .map(err)
            .collect();
        e.sort_by(f64::total_cmp);
        e.get(e.len() / 2).copied().unwrap_or(f64::NAN)
    };
    let wrist_median = median_after_warmup(&|f| (f.wrist - f.true_wrist).norm());
    let palm_median = median_after_warmup(&|f| (f.palm - f.true_palm).norm());
    let n = run.scene.len() as f64;
    let mut metrics = BTreeMap::new();
    metrics.insert(
        "pointing_detected_rate".into(),
        metric(
            100.0 * outcome.detected_rate(),
            "%",
            Better::Higher,
            0.0,
            true,
        ),
    );
    metrics.insert(
        "false_detections".into(),
        metric(
            outcome.false_detections.len() as f64,
            "",
            Better::Lower,
            0.0,
            true,
        ),
    );
    metrics.insert(
        "position_err_mean_cm".into(),
        metric(
            100.0 * outcome.position_err_mean_m().unwrap_or(f64::NAN),
            "cm",
            Better::Lower,
            0.5,
            true,
        ),
    );
    metrics.insert(
        "detection_delay_frames_mean".into(),
        metric(
            outcome.delay_mean_frames().unwrap_or(f64::NAN),
            "frames",
            Better::Lower,
            2.0,
            true,
        ),
    );
    metrics.insert(
        "robot_reach_err_mean_cm".into(),
        metric(
            100.0 * run.robot_reach_err_mean_m().unwrap_or(f64::NAN),
            "cm",
            Better::Lower,
            0.2,
            true,
        ),
    );
    metrics.insert(
        "tracked_wrist_err_median_cm".into(),
        metric(100.0 * wrist_median, "cm", Better::Lower, 1.0, true),
    );
    metrics.insert(
        "tracked_palm_err_median_cm".into(),
        metric(100.0 * palm_median, "cm", Better::Lower, 1.0, true),
    );
    metrics.insert(
        "pipeline_fps".into(),
        metric(run.pipeline_fps(), "frames/s", Better::Higher, 0.0, false),
    );
    metrics.insert(
        "tracking_fps".into(),
        metric(n / run.track_s, "frames/s", Better::Higher, 0.0, false),
    );
    metrics.insert(
        "recognition_ms_per_frame".into(),
        metric(1e3 * run.recognise_s / n, "ms", Better::Lower, 0.0, false),
    );
    metrics.insert(
        "rendering_fps".into(),
        metric(n / run.render_s, "frames/s", Better::Higher, 0.0, false),
    );

    let protocol = serde_json::json!({
        "scene_seed": scene_seed,
        "events": events,
        "frames": run.scene.len(),
        "rate_hz": config.scene.rate_hz,
        "recognizer": config.recognizer,
        "training_seed": config.training_seed,
        "training_movements": 9 * config.recognizer.train_repetitions,
        "calibration_scenes": "seeds 11-15 (examples/calibrate.rs: the settings), 11-25 (checked after mocap-pf's fixes; the position rule chosen there); validation 36-45, then 46-55 (for the position rule); not the test scene",
        "robot_examples": demo.library().len(),
        "train_s": train_s,
        "mcap": mcap.strip_prefix(&ctx.root).unwrap_or(&mcap).display().to_string(),
        "mcap_mb": mcap_mb,
        "threads": rayon::current_num_threads(),
    });
    let notes = vec![
        "Nothing downstream of the cameras sees the truth: the person is tracked from the rendered images, the PHMM is trained on a tracked training scene of its own seed, the threshold and the detector's timing were chosen on five further training scenes (seeds 11-15), its position rule on fifteen (seeds 11-25).".into(),
        "pipeline_fps counts tracking, recognition and the robot's planning, not the rendering (the cameras' part); rendering_fps is given apart.".into(),
        "The robot's final distance is that of the synthesised movement's last palm position (forward kinematics) from the recovered position's grasp point.".into(),
        "Pointing at table positions next to the resting hand (small u, large v) moves the wrist by only about 5 cm; those movements score lowest (ratio 6-15 per frame on the calibration scenes 11-25, the other movements 20-190; idle windows up to 2.3).".into(),
    ];
    Ok(Report {
        paper: "demo".into(),
        title: "The report's joint demo: a person points at the table, the robot reaches there (issue #10)".into(),
        quick: ctx.quick,
        seed: ctx.seed,
        git_commit: ctx.git_commit.clone(),
        protocol,
        metrics,
        tables: vec![table],
        notes,
        wall_time_s: 0.0,
        figures: vec![],
        heatmaps: vec![],
        images: vec![],
    })
}
