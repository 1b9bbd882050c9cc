//! `cargo xtask eval azad2007`: Azad et al. 2007 (paper 04), stereo markerless
//! upper-body motion capture with a multi-cue particle filter, on the six rendered
//! sequences of `mocap_pf::eval`: per-sequence 3-D hand and head errors, joint-angle
//! errors, frames lost and frames to initialise; the per-stage times of Table I with
//! N = 1000 on one core and on all cores; the 1-D cue study of Fig. 1; a cue ablation
//! (edge; edge + region; edge + distance) and overlays of the estimate on the left
//! camera's images (Figs. 4 and 5). The protocol lives in `mocap_pf::eval`; this module
//! only runs it and builds the report. The paper shows screenshots, not numbers, for its
//! accuracy, so only the frame rate (15 Hz) has a paper value.

use crate::figure::{Figure, RgbImageFig, Series, Style};
use crate::registry::EvalContext;
use crate::report::{progress, Better, Metric, Report, Table};
use anyhow::{anyhow, bail, Context, Result};
use mocap_pf::cue_study::{run_study, Cue, CueStudyParams};
use mocap_pf::eval::{
    prepare_sequence, sequences, summary, track_prepared, Drive, EvalConfig, PreparedSequence,
    SequenceResult, SequenceSpec, Timings, SEED,
};
use mocap_pf::overlay::{draw_estimate, draw_world_point};
use mocap_pf::{CueSet, FilterParams, UpperBody};
use oac_core::rng::item_seed;
use std::collections::BTreeMap;
use std::time::Instant;

/// The paper's frame rate (Hz): N = 1000, 320 × 240 stereo, a 3 GHz CPU (§V).
const PAPER_FPS: f64 = 15.0;
/// Particles of the timing runs (Table I), in quick mode too.
const TIMING_PARTICLES: usize = 1000;
/// Timing runs per configuration (Table I reports the fastest, stage by stage).
const TIMING_REPEATS: usize = 3;
/// The sequence of the timing runs.
const TIMING_SEQUENCE: &str = "waving";
/// Seed of the cue study (as `examples/cue_study.rs`).
const CUE_STUDY_SEED: u64 = 2007;
/// Starting distances (px) of the cue-study metrics.
const CUE_STUDY_METRIC_PX: [f64; 4] = [20.0, 60.0, 100.0, 150.0];
/// Hand errors above this are clipped in the per-frame figure (cm).
const FIGURE_CLIP_CM: f64 = 60.0;
/// Colour of the projected estimate in the overlays.
const ESTIMATE_COLOUR: [u8; 3] = [255, 230, 0];
/// Colour of the triangulated blobs `c_i` in the overlays.
const BLOB_COLOUR: [u8; 3] = [255, 0, 255];

/// A tolerance rounded up to 0.1 (readable in the JSON and the page).
fn tolerance(tol: f64) -> f64 {
    (10.0 * tol).ceil() / 10.0
}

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

/// An error (cm or deg), lower is better, tolerance max(25 %, 1 unit).
pub fn error_metric(value: f64, unit: &str) -> Metric {
    metric(
        value,
        None,
        unit,
        Better::Lower,
        tolerance((0.25 * value).max(1.0)),
    )
}

/// A frame count, lower is better, tolerance max(25 %, 3 frames).
pub fn frames_metric(value: usize) -> Metric {
    let v = value as f64;
    metric(
        v,
        None,
        "frames",
        Better::Lower,
        tolerance((0.25 * v).max(3.0)),
    )
}

fn timing(value: f64, paper: Option<f64>, unit: &str, better: Better) -> Metric {
    Metric {
        value,
        paper,
        unit: unit.into(),
        better,
        tol: 0.0,
        check: false,
    }
}

/// `value` if finite, else an error naming it (JSON has no NaN; a NaN metric would
/// make the baseline unreadable).
pub fn finite(value: f64, what: &str) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        bail!("{what} is not finite ({value})")
    }
}

/// The median of `values` with the convention of `mocap_pf::eval::summary`; NaN for none.
pub fn median_of(values: &mut [f64]) -> f64 {
    summary(values).1
}

/// Both hands' errors (m) of the frames after initialisation, pooled over sequences.
fn pooled_hand_errors(results: &[SequenceResult]) -> Vec<f64> {
    results
        .iter()
        .flat_map(SequenceResult::hand_errors)
        .collect()
}

/// What drives a sequence, for the tables.
fn drive_name(spec: &SequenceSpec) -> String {
    match spec.drive {
        Drive::Scripted(m) => format!("scripted ({})", m.name()),
        Drive::Recorded(m) => format!("recorded clip ({})", m.name()),
    }
}

/// Milliseconds per frame of `seconds` over `frames`.
fn ms_per_frame(seconds: f64, frames: usize) -> f64 {
    1000.0 * seconds / frames.max(1) as f64
}

/// The per-stage breakdown (ms per stereo pair) of Table I for one timing run.
struct StageRow {
    smoothing: f64,
    hsv: f64,
    segmentation: f64,
    gradient: f64,
    blobs: f64,
    filter: f64,
}

impl StageRow {
    fn of(t: &Timings) -> Self {
        let f = t.frames;
        let p = &t.pipeline;
        Self {
            smoothing: ms_per_frame(p.smoothing_s, f),
            hsv: ms_per_frame(p.hsv_s, f),
            segmentation: ms_per_frame(p.segmentation_s, f),
            gradient: ms_per_frame(p.gradient_s + p.gradient_map_s, f),
            blobs: ms_per_frame(t.blobs_s, f),
            filter: ms_per_frame(t.filter_s, f),
        }
    }

    /// The image pipeline's work on both images (ms per frame).
    fn pipeline(&self) -> f64 {
        self.smoothing + self.hsv + self.segmentation + self.gradient
    }
}

/// Stage by stage, the faster of two timings of the same sequence.
fn fastest(a: &Timings, b: &Timings) -> Timings {
    let (p, q) = (&a.pipeline, &b.pipeline);
    let mut out = *a;
    out.pipeline.smoothing_s = p.smoothing_s.min(q.smoothing_s);
    out.pipeline.hsv_s = p.hsv_s.min(q.hsv_s);
    out.pipeline.segmentation_s = p.segmentation_s.min(q.segmentation_s);
    out.pipeline.gradient_s = p.gradient_s.min(q.gradient_s);
    out.pipeline.gradient_map_s = p.gradient_map_s.min(q.gradient_map_s);
    out.pipeline_wall_s = a.pipeline_wall_s.min(b.pipeline_wall_s);
    out.blobs_s = a.blobs_s.min(b.blobs_s);
    out.filter_s = a.filter_s.min(b.filter_s);
    out
}

/// `count` frames evenly spaced over `first..=last`.
pub fn spread(first: usize, last: usize, count: usize) -> Vec<usize> {
    if count <= 1 || last <= first {
        return vec![first; count.min(1)];
    }
    let mut out: Vec<usize> = (0..count)
        .map(|i| first + ((last - first) as f64 * i as f64 / (count - 1) as f64).round() as usize)
        .collect();
    out.dedup();
    out
}

/// The left images of `frames` with the estimate (yellow: silhouette edges and crosses
/// at the hands and head) and the triangulated blobs `c_i` (magenta crosses), tiled
/// row by row.
fn overlay(
    body: &UpperBody,
    seq: &PreparedSequence,
    result: &SequenceResult,
    frames: &[usize],
    name: &str,
    title: String,
) -> Result<RgbImageFig> {
    let (w, h) = seq.size;
    let n = frames.len().max(1);
    let cols = (n as f64).sqrt().ceil() as usize;
    let rows = n.div_ceil(cols);
    let (width, height) = (cols * w, rows * h);
    let mut rgb = vec![0u8; 3 * width * height];
    let mut labels = Vec::new();
    let mut ws = body.new_workspace();
    let view = &seq.views[0];
    for (i, &f) in frames.iter().enumerate() {
        let frame = seq
            .frames
            .get(f)
            .ok_or_else(|| anyhow!("{}: no frame {f}", seq.name))?;
        let mut image = frame
            .left_image
            .clone()
            .ok_or_else(|| anyhow!("{}: frame {f} was prepared without its image", seq.name))?;
        let q = result
            .estimates
            .get(f)
            .ok_or_else(|| anyhow!("{}: no estimate for frame {f}", seq.name))?;
        draw_estimate(&mut image, body, view, q, &mut ws, ESTIMATE_COLOUR)?;
        let blobs = result
            .blobs
            .get(f)
            .ok_or_else(|| anyhow!("{}: no blobs for frame {f}", seq.name))?;
        for p in blobs.iter().flatten() {
            draw_world_point(&mut image, view, p, 3, BLOB_COLOUR)?;
        }
        let (x0, y0) = ((i % cols) * w, (i / cols) * h);
        for y in 0..h {
            let src = image
                .row(y)
                .ok_or_else(|| anyhow!("{}: image row {y} missing", seq.name))?;
            let start = 3 * ((y0 + y) * width + x0);
            rgb.get_mut(start..start + 3 * w)
                .ok_or_else(|| anyhow!("tile outside the picture"))?
                .copy_from_slice(src);
        }
        labels.push((x0 as i32 + 2, y0 as i32 + 2, format!("frame {f}")));
    }
    Ok(RgbImageFig {
        name: name.into(),
        title,
        width: u32::try_from(width)?,
        height: u32::try_from(height)?,
        rgb,
        labels,
    })
}

/// Runs the evaluation and builds the report.
pub fn eval(ctx: &EvalContext) -> Result<Report> {
    let config = EvalConfig::new(ctx.quick);
    let body = UpperBody::paper()?;
    let specs = sequences();
    let seeds: Vec<u64> = (0..specs.len())
        .map(|k| item_seed(SEED, k as u64))
        .collect();

    // Wall time of each phase, for the protocol.
    let mut phase_s = BTreeMap::new();
    let mut clock = Instant::now();
    let mut lap = |name: &'static str| {
        phase_s.insert(name, clock.elapsed().as_secs_f64());
        clock = Instant::now();
    };

    // Render every sequence and run the image pipeline and the blob stage once; keep
    // the images of the overlay sequences.
    let bar = progress(specs.len() as u64, "rendering sequences");
    let mut prepared = Vec::with_capacity(specs.len());
    for (spec, &seed) in specs.iter().zip(&seeds) {
        let keep = matches!(spec.name, "init" | "punch");
        prepared.push(
            prepare_sequence(&body, spec, &config, seed, keep)
                .with_context(|| format!("preparing {}", spec.name))?,
        );
        bar.inc(1);
    }
    bar.finish_and_clear();
    lap("prepare");

    // The protocol: the paper's likelihood (edges + distances) on every sequence.
    let track_all = |params: &FilterParams, message: &str| -> Result<Vec<SequenceResult>> {
        let bar = progress(prepared.len() as u64, message);
        let out = prepared
            .iter()
            .zip(&seeds)
            .map(|(seq, &seed)| {
                let r = track_prepared(&body, seq, &config, params, seed)
                    .with_context(|| format!("tracking {}", seq.name));
                bar.inc(1);
                r
            })
            .collect();
        bar.finish_and_clear();
        out
    };
    let results = track_all(&config.filter, "tracking")?;
    lap("track");

    let mut metrics = BTreeMap::new();
    let mut notes = Vec::new();
    let mut seq_rows = Vec::new();
    let mut blob_rows = Vec::new();
    let mut hand_series = Vec::new();
    let cm = |m: f64| 100.0 * m;
    for ((spec, r), seq) in specs.iter().zip(&results).zip(&prepared) {
        let name = spec.name;
        let (mean, median, p95) = r.hand_error_summary();
        let head = r.head_error_median();
        let joint = r.joint_error_median().to_degrees();
        for (stat, v) in [("mean", mean), ("median", median), ("p95", p95)] {
            let v = finite(cm(v), &format!("{name} hand error {stat}"))?;
            metrics.insert(format!("{name}_hand_err_{stat}_cm"), error_metric(v, "cm"));
        }
        metrics.insert(
            format!("{name}_head_err_median_cm"),
            error_metric(finite(cm(head), "head error")?, "cm"),
        );
        metrics.insert(
            format!("{name}_joint_err_median_deg"),
            error_metric(finite(joint, "joint error")?, "deg"),
        );
        metrics.insert(format!("{name}_frames_lost"), frames_metric(r.frames_lost));
        let after = r.summary_frames().len();
        seq_rows.push(vec![
            name.to_string(),
            drive_name(spec),
            r.frames.to_string(),
            r.init_frames
                .map_or_else(|| "never".to_string(), |k| k.to_string()),
            format!("{:.1}", cm(mean)),
            format!("{:.1}", cm(median)),
            format!("{:.1}", cm(p95)),
            format!("{:.1}", cm(head)),
            format!("{joint:.1}"),
            format!("{} / {after}", r.frames_lost),
            format!("{:.1}", 1000.0 * r.timings.per_frame_s()),
        ]);
        let mut blob_row = vec![name.to_string()];
        for i in 0..3 {
            let seen = r.observed.iter().filter(|o| o[i]).count();
            blob_row.push(format!(
                "{:.0}",
                100.0 * seen as f64 / r.frames.max(1) as f64
            ));
        }
        for i in 0..3 {
            let mut e: Vec<f64> = r.blob_errors_m.iter().filter_map(|b| b[i]).collect();
            let med = median_of(&mut e);
            blob_row.push(if med.is_finite() {
                format!("{:.1}", cm(med))
            } else {
                "—".into()
            });
        }
        blob_row.push(
            seq.retarget_rms_m
                .map_or_else(|| "—".to_string(), |v| format!("{:.1}", cm(v))),
        );
        blob_rows.push(blob_row);
        hand_series.push(Series {
            label: name.to_string(),
            points: r
                .entity_errors_m
                .iter()
                .enumerate()
                .map(|(k, e)| (k as f64, cm(e[0].max(e[1])).min(FIGURE_CLIP_CM)))
                .collect(),
            style: Style::Line,
        });
    }
    let max_frames = results.iter().map(|r| r.frames).max().unwrap_or(1);
    hand_series.push(Series {
        label: format!("lost above {:.0} cm", cm(config.lost_threshold_m)),
        points: vec![
            (0.0, cm(config.lost_threshold_m)),
            ((max_frames.max(2) - 1) as f64, cm(config.lost_threshold_m)),
        ],
        style: Style::Line,
    });

    // Frames to initialise on the standing person (§V, Fig. 4).
    let (init_result, init_seq) = results
        .iter()
        .zip(&prepared)
        .find(|(r, _)| r.name == "init")
        .ok_or_else(|| anyhow!("no `init` sequence"))?;
    let init_frames = match init_result.init_frames {
        Some(k) => k,
        None => {
            notes.push(format!(
                "The filter never initialised on the `init` sequence: `init_frames` is its length ({} frames).",
                init_result.frames
            ));
            init_result.frames
        }
    };
    metrics.insert("init_frames".into(), frames_metric(init_frames));

    // Table I: N = 1000 on one core and on all cores, on the same prepared sequence.
    let (timing_k, timing_seq) = prepared
        .iter()
        .enumerate()
        .find(|(_, s)| s.name == TIMING_SEQUENCE)
        .ok_or_else(|| anyhow!("no `{TIMING_SEQUENCE}` sequence"))?;
    let mut timing_params = config.filter.clone();
    timing_params.particles = TIMING_PARTICLES;
    let timing_seed = seeds[timing_k];
    let timing_spec = specs
        .get(timing_k)
        .ok_or_else(|| anyhow!("no spec for `{TIMING_SEQUENCE}`"))?;
    let single = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    // The machine's speed varies by up to 2× from minute to minute (shared host), so
    // each figure is the best of TIMING_REPEATS alternating runs, stage by stage; the
    // repeats after the first prepare the sequence again, to re-time the pipeline and
    // the blobs.
    let (mut one_core, mut all_cores): (Option<SequenceResult>, Option<SequenceResult>) =
        (None, None);
    let mut thread_independent = true;
    for repeat in 0..TIMING_REPEATS {
        let again;
        let seq = if repeat == 0 {
            timing_seq
        } else {
            again = prepare_sequence(&body, timing_spec, &config, timing_seed, false)?;
            &again
        };
        let r1 =
            single.install(|| track_prepared(&body, seq, &config, &timing_params, timing_seed))?;
        let rk = track_prepared(&body, seq, &config, &timing_params, timing_seed)?;
        // The filter's draws depend on (seed, frame, particle) only, so both runs must
        // give the same estimates (CONVENTIONS.md: results identical for any thread
        // count).
        thread_independent &= r1.estimates == rk.estimates;
        for (best, r) in [(&mut one_core, r1), (&mut all_cores, rk)] {
            *best = Some(match best.take() {
                None => r,
                Some(mut b) => {
                    b.timings = fastest(&b.timings, &r.timings);
                    b
                }
            });
        }
    }
    let (one_core, all_cores) = one_core
        .zip(all_cores)
        .ok_or_else(|| anyhow!("no timing runs"))?;
    let threads = rayon::current_num_threads();
    if !thread_independent {
        notes.push(format!(
            "WARNING: the `{TIMING_SEQUENCE}` estimates with 1 and {threads} threads differ: the filter's result depends on the thread count."
        ));
    }
    lap("timing_runs");
    let (row1, rowk) = (
        StageRow::of(&one_core.timings),
        StageRow::of(&all_cores.timings),
    );
    let fps1 = 1.0 / one_core.timings.per_frame_s();
    // On all cores the left and right images go through the pipeline concurrently.
    let fpsk = 1.0 / all_cores.timings.per_frame_parallel_s();
    metrics.insert(
        "fps_n1000_1core".into(),
        timing(fps1, Some(PAPER_FPS), "Hz", Better::Higher),
    );
    metrics.insert(
        "fps_n1000_all_cores".into(),
        timing(fpsk, Some(PAPER_FPS), "Hz", Better::Higher),
    );
    metrics.insert(
        "speedup_all_cores".into(),
        timing(fpsk / fps1, None, "×", Better::Higher),
    );
    metrics.insert(
        "filter_ms_n1000_1core".into(),
        timing(row1.filter, None, "ms", Better::Lower),
    );
    metrics.insert(
        "filter_ms_n1000_all_cores".into(),
        timing(rowk.filter, None, "ms", Better::Lower),
    );
    metrics.insert(
        "pipeline_ms_per_pair".into(),
        timing(row1.pipeline(), None, "ms", Better::Lower),
    );
    metrics.insert(
        "blobs_ms_per_pair".into(),
        timing(row1.blobs, None, "ms", Better::Lower),
    );
    let stage = |label: &str, a: f64, b: f64| {
        vec![
            label.to_string(),
            "—".into(),
            format!("{a:.2}"),
            format!("{b:.2}"),
        ]
    };
    let mut table1_rows = vec![
        stage("smoothing (3 × 3 Gaussian)", row1.smoothing, rowk.smoothing),
        stage("RGB → HSV", row1.hsv, rowk.hsv),
        stage(
            "segmentation (skin, shirt)",
            row1.segmentation,
            rowk.segmentation,
        ),
        stage(
            "gradients (binary gradient + gradient map)",
            row1.gradient,
            rowk.gradient,
        ),
        stage(
            "skin blobs (track, match, triangulate)",
            row1.blobs,
            rowk.blobs,
        ),
        stage("particle filter (N = 1000)", row1.filter, rowk.filter),
        stage(
            "image pipeline wall time (left ∥ right on all cores)",
            row1.pipeline(),
            ms_per_frame(all_cores.timings.pipeline_wall_s, all_cores.timings.frames),
        ),
    ];
    table1_rows.push(vec![
        "total".into(),
        format!("{:.1}", 1000.0 / PAPER_FPS),
        format!("{:.2}", 1000.0 * one_core.timings.per_frame_s()),
        format!("{:.2}", 1000.0 * all_cores.timings.per_frame_parallel_s()),
    ]);
    table1_rows.push(vec![
        "frame rate (Hz)".into(),
        format!("{PAPER_FPS:.0}"),
        format!("{fps1:.1}"),
        format!("{fpsk:.1}"),
    ]);

    // Cue ablation: the same observations, three likelihoods, all with the paper's
    // prediction (no guided proposal, which would feed the blobs in even without the
    // distance cue); then the protocol's runs (edge + distance with the guided
    // proposal) for comparison.
    let ablations: [(&str, &str, CueSet); 3] = [
        (
            "edge",
            "edge only",
            CueSet {
                edge: true,
                region: false,
                distance: false,
            },
        ),
        (
            "edge_region",
            "edge + region",
            CueSet {
                edge: true,
                region: true,
                distance: false,
            },
        ),
        ("edge_distance", "edge + distance (paper)", CueSet::PAPER),
    ];
    let mut ablation_results: Vec<(&str, &str, Vec<SequenceResult>)> = Vec::new();
    let guided_label = "edge + distance + guided proposal (the protocol's runs)";
    let ablation_runs = ablations
        .iter()
        .map(|&(key, label, cue_set)| (key, label, Some(cue_set)))
        .chain(std::iter::once((
            "edge_distance_guided",
            guided_label,
            None,
        )));
    for (key, label, cue_set) in ablation_runs {
        let runs = match cue_set {
            Some(cue_set) => {
                let mut params = config.filter.clone();
                params.cue_set = cue_set;
                params.guided_fraction = 0.0;
                track_all(&params, &format!("ablation {label}"))?
            }
            // The protocol's runs: same settings, same seeds, same result.
            None => results.clone(),
        };
        let mut pooled = pooled_hand_errors(&runs);
        let median = finite(
            cm(median_of(&mut pooled)),
            &format!("ablation {label} hand error"),
        )?;
        metrics.insert(
            format!("ablation_{key}_hand_err_median_cm"),
            error_metric(median, "cm"),
        );
        ablation_results.push((key, label, runs));
    }
    let mut ablation_rows = Vec::new();
    for (k, spec) in specs.iter().enumerate() {
        let mut row = vec![spec.name.to_string()];
        for (_, _, runs) in &ablation_results {
            if let Some(r) = runs.get(k) {
                let (_, median, _) = r.hand_error_summary();
                row.push(format!(
                    "{:.1} / {} / {}",
                    cm(median),
                    r.init_frames
                        .map_or_else(|| "never".into(), |v| v.to_string()),
                    r.frames_lost
                ));
            }
        }
        ablation_rows.push(row);
    }
    let mut pooled_row = vec!["all (pooled hand errors)".to_string()];
    for (key, _, _) in &ablation_results {
        let m = &metrics[&format!("ablation_{key}_hand_err_median_cm")];
        pooled_row.push(format!("{:.1}", m.value));
    }
    ablation_rows.push(pooled_row);
    lap("ablation");

    // Fig. 1: the 1-D cue study, as examples/cue_study.rs runs it.
    let study_params = CueStudyParams::default();
    let distances: Vec<f64> = (0..=20).map(|k| 10.0 * k as f64).collect();
    let study = run_study(&study_params, &distances, CUE_STUDY_SEED)?;
    lap("cue_study");
    let mut study_rows = Vec::new();
    for p in &study {
        let mut row = vec![format!("{:.0}", p.distance_px)];
        for (it, failed) in p.iterations.iter().zip(&p.failed) {
            row.push(format!("{it:.1} ({:.0} %)", 100.0 * failed));
        }
        study_rows.push(row);
        if CUE_STUDY_METRIC_PX.contains(&p.distance_px) {
            for (c, &it) in Cue::ALL.iter().zip(&p.iterations) {
                metrics.insert(
                    format!("cue_study_{}_iters_at_{:.0}px", c.name(), p.distance_px),
                    metric(
                        it,
                        None,
                        "iterations",
                        Better::Lower,
                        tolerance((0.3 * it).max(1.0)),
                    ),
                );
            }
        }
    }
    let study_figure = Figure {
        name: "fig1-cue-study".into(),
        title: format!(
            "Fig. 1: iterations to find the square vs. start distance ({} runs, {} particles; {} = not found)",
            study_params.runs, study_params.particles, study_params.max_iterations
        ),
        x_label: "start distance (px)".into(),
        y_label: "iterations".into(),
        series: Cue::ALL
            .iter()
            .enumerate()
            .map(|(c, cue)| Series {
                label: cue.name().into(),
                points: study
                    .iter()
                    .filter_map(|p| p.iterations.get(c).map(|&it| (p.distance_px, it)))
                    .collect(),
                style: Style::Line,
            })
            .collect(),
    };

    // Figs. 4 and 5: overlays on the left camera's images.
    let punch_k = specs
        .iter()
        .position(|s| s.name == "punch")
        .ok_or_else(|| anyhow!("no `punch` sequence"))?;
    let (punch_seq, punch_result) = (&prepared[punch_k], &results[punch_k]);
    let (fig4_count, fig5_count) = if ctx.quick { (2, 2) } else { (6, 4) };
    let init_last = match init_result.init_frames {
        Some(k) => (k + 5).max(10),
        None => init_result.frames,
    }
    .min(init_result.frames.saturating_sub(1));
    let fig4_frames = spread(0, init_last, fig4_count);
    let punch_first = punch_result.init_frames.unwrap_or(0);
    let fig5_frames = spread(
        punch_first.min(punch_result.frames.saturating_sub(1)),
        punch_result.frames.saturating_sub(1),
        fig5_count,
    );
    let images = vec![
        overlay(
            &body,
            init_seq,
            init_result,
            &fig4_frames,
            "fig4-initialisation",
            format!(
                "Fig. 4: automatic initialisation on `init`, left camera, frames {fig4_frames:?} (initialised after {}): estimate in yellow (silhouette edges, crosses at hands and head), triangulated blobs c_i in magenta",
                init_result
                    .init_frames
                    .map_or_else(|| "never".to_string(), |k| format!("{k} frames"))
            ),
        )?,
        overlay(
            &body,
            punch_seq,
            punch_result,
            &fig5_frames,
            "fig5-punch",
            format!(
                "Fig. 5: the punch, left camera with the projected estimate (yellow) and the triangulated blobs (magenta), frames {fig5_frames:?}"
            ),
        )?,
    ];

    lap("overlays");

    let figures = vec![
        Figure {
            name: "hand-error-per-frame".into(),
            title: format!(
                "Larger of the two hand errors per frame (clipped at {FIGURE_CLIP_CM:.0} cm)"
            ),
            x_label: "frame (25 Hz)".into(),
            y_label: "hand error (cm)".into(),
            series: hand_series,
        },
        study_figure,
    ];

    let tables = vec![
        Table {
            caption: format!(
                "Per sequence (N = {}): frames to initialise, 3-D hand errors (both hands, cm) and head error after initialisation, median arm-joint error (deg), frames lost (of those after initialisation), tracking time per frame (ms, all stages, all cores)",
                config.filter.particles
            ),
            header: [
                "sequence",
                "motion",
                "frames",
                "init frames",
                "hand mean",
                "hand median",
                "hand p95",
                "head median",
                "joints median (deg)",
                "lost",
                "ms / frame",
            ]
            .map(String::from)
            .to_vec(),
            rows: seq_rows,
        },
        Table {
            caption: "Table I: processing time per stereo pair (ms), N = 1000, 320 × 240".into(),
            header: vec![
                "stage".into(),
                "paper (3 GHz)".into(),
                "ours, 1 core".into(),
                format!("ours, all cores ({threads})"),
            ],
            rows: table1_rows,
        },
        Table {
            caption: format!(
                "Cue ablation (N = {}): hand error median (cm) / frames to initialise / frames lost, per sequence and cue set — the three cue sets with the paper's prediction (no guided proposal), the last column the protocol's runs; last row: median of the hand errors pooled over the sequences",
                config.filter.particles
            ),
            header: std::iter::once("sequence".to_string())
                .chain(ablation_results.iter().map(|(_, l, _)| l.to_string()))
                .collect(),
            rows: ablation_rows,
        },
        Table {
            caption: format!(
                "Fig. 1: mean iterations (fraction of runs not converged within {}) to find a static {:.0} px square from a start distance, {} runs of {} particles",
                study_params.max_iterations, study_params.square_px, study_params.runs, study_params.particles
            ),
            header: std::iter::once("start distance (px)".to_string())
                .chain(Cue::ALL.iter().map(|c| c.name().to_string()))
                .collect(),
            rows: study_rows,
        },
        Table {
            caption: "Skin blobs: frames with c_i observed (%) and median distance of the triangulated c_i from the true f_i(s) (cm); RMS landmark residual of the retargeting (recorded clips, cm)".into(),
            header: [
                "sequence",
                "left hand seen %",
                "right hand seen %",
                "head seen %",
                "left hand blob err",
                "right hand blob err",
                "head blob err",
                "retarget RMS",
            ]
            .map(String::from)
            .to_vec(),
            rows: blob_rows,
        },
    ];

    let with_distractors: Vec<&str> = specs
        .iter()
        .filter(|s| s.room.skin_distractors > 0)
        .map(|s| s.name)
        .collect();
    let recorded: Vec<&str> = specs
        .iter()
        .filter(|s| matches!(s.drive, Drive::Recorded(_)))
        .map(|s| s.name)
        .collect();
    notes.extend([
        format!(
            "Data: {} rendered stereo sequences (mocap_pf::sim, docs/azad2007-stereo-sequences.md): the 14-DOF upper body in a solid-coloured shirt with skin-coloured head and hands in a cluttered room (skin-coloured distractors in {}), a parallel stereo head (baseline {:.0} cm) at {} × {} and {:.0} Hz, shading and sensor noise. {} are recorded human motion: DeepMimic clips (datasets/motions/) retargeted onto the model by inverse kinematics; the others are scripted.",
            specs.len(),
            with_distractors.join(", "),
            cm(config.sim.baseline_m),
            config.sim.width,
            config.sim.height,
            config.sim.rate_hz,
            recorded.join(" and "),
        ),
        "Every sequence starts without an initial pose: the particles are spread over a prior around where the person is expected (§V), so every error includes the automatic initialisation. Errors are summarised over the frames after initialisation (the first frame from which both hands and the head stay within the init threshold for five frames), or over all frames if the filter never initialised.".to_string(),
        format!(
            "A frame is lost when the larger of the two 3-D hand errors exceeds {:.0} cm (EvalConfig::lost_threshold_m); initialised means both hands and the head within {:.0} cm for five frames (init_threshold_m). Hand and head errors are the distances of the model's f_i(ŝ) (hand and head shape centroids) of the weighted-mean estimate from those of the rendered configuration; the joint error is the per-frame median over the eight arm joints.",
            cm(config.lost_threshold_m),
            cm(config.init_threshold_m)
        ),
        "The paper reports no numeric accuracy (only screenshots, Figs. 4 and 5), so no error metric has a paper value; the only paper figure is the frame rate, 15 Hz with N = 1000 on a 3 GHz CPU. Our copy of the paper has Table I's caption but not its per-stage numbers, so the stage rows have no paper column.".to_string(),
        format!(
            "Table I: the `{TIMING_SEQUENCE}` sequence tracked with N = {TIMING_PARTICLES} (also in --quick) in a one-thread rayon pool and in the default pool ({threads} threads). Every figure is the fastest of {TIMING_REPEATS} alternating runs, stage by stage (the sequence is prepared again for each repeat, to re-time the pipeline and the blobs). The stage rows are the work; with all cores the left and right images go through the pipeline concurrently (`rayon::join`), so that column's total uses the pipeline's wall time (second-last row). The blob stage is single-threaded. Frame rate = 1 / (pipeline + blobs + filter per frame); rendering is not counted. Timings are not checked (machines are noisy)."
        ),
        "Cue ablation: the same prepared observations (images, gradient maps, blobs) and filter seeds for every cue set; edge + distance is the protocol's run. The region cue reads the shirt mask along the model's interior samples (eq. 1).".to_string(),
        format!(
            "Seeds: sequence k uses item_seed(mocap_pf::eval::SEED = {SEED}, k) for its motion, room, sensor noise and filter; the cue study uses seed {CUE_STUDY_SEED}. The --seed option is recorded but does not change the protocol."
        ),
    ]);
    if ctx.quick {
        notes.push(format!(
            "--quick: {} frames per sequence and N = {} (full: 100 frames, N = 1000); Table I still uses N = {TIMING_PARTICLES}; {} overlay frames per figure (full: 6 and 4).",
            config.frames, config.filter.particles, fig4_count
        ));
    }

    let protocol = serde_json::json!({
        "quick": ctx.quick,
        "seed": SEED,
        "sequence_seeds": specs
            .iter()
            .zip(&seeds)
            .map(|(s, &seed)| (s.name, seed))
            .collect::<BTreeMap<_, _>>(),
        "frames": results
            .iter()
            .map(|r| (r.name, r.frames))
            .collect::<BTreeMap<_, _>>(),
        "config": config,
        "sequences": specs,
        "timing": {
            "sequence": TIMING_SEQUENCE,
            "particles": TIMING_PARTICLES,
            "threads_all_cores": threads,
            "estimates_identical_1_vs_all_threads": thread_independent,
        },
        "ablation": ablations
            .iter()
            .map(|(key, _, set)| (*key, *set))
            .collect::<BTreeMap<_, _>>(),
        "cue_study": {
            "params": study_params,
            "distances_px": distances,
            "seed": CUE_STUDY_SEED,
        },
        "phase_wall_s": phase_s,
        "overlay_frames": {
            "fig4_init": fig4_frames,
            "fig5_punch": fig5_frames,
        },
    });

    Ok(Report {
        paper: "azad2007".into(),
        title: "Azad et al., Stereo-based markerless human motion capture for humanoid robot systems (ICRA 2007)".into(),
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
        images,
    })
}
