//! The demo's steps 1–3 on a scene: render, track, and recognise pointing online;
//! prints the window's log-likelihood per frame around each event, the detections and
//! their errors.
//!
//! `cargo run --release -p oac-demo --example pointing -- [seed] [floor σ m] [threshold]`

use oac_demo::{
    generator_params, track_scene, PointingEvent, PointingRecognizer, RecognizerParams, Scene,
    SceneParams, TrackerSetup,
};
use phmm::dataset::Generator;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seed: u64 = args.first().map_or(Ok(11), |s| s.parse())?;
    let mut rp = RecognizerParams::default();
    if let Some(f) = args.get(1) {
        rp.floor_sigma_m = f.parse()?;
    }
    if let Some(t) = args.get(2) {
        rp.threshold = t.parse()?;
    }
    if let Some(w) = args.get(3) {
        rp.window = w.parse()?;
    }
    if let Some(n) = args.get(4) {
        rp.states = n.parse()?;
    }
    if let Some(d) = args.get(5) {
        rp.durations.1 = d.parse()?;
    }
    let generator = Generator::new(generator_params())?;
    let events: Vec<PointingEvent> = [[0.15, 0.85], [0.85, 0.2], [0.5, 0.5], [0.3, 0.1]]
        .iter()
        .enumerate()
        .map(|(i, &uv)| PointingEvent {
            table_uv: uv,
            seed: seed * 100 + i as u64,
        })
        .collect();
    let params = SceneParams::default();
    let scene = Scene::build(&generator, &events, &params, seed)?;
    let recognizer = PointingRecognizer::train(&generator, &params, &rp, 5)?;
    let tracked = track_scene(
        &scene,
        generator.model(),
        &TrackerSetup::new(&params),
        seed,
        |_, _, _, _| Ok(()),
    )?;
    let features: Vec<[f64; 6]> = tracked
        .frames
        .iter()
        .map(|f| {
            [
                f.elbow.x, f.elbow.y, f.elbow.z, f.wrist.x, f.wrist.y, f.wrist.z,
            ]
        })
        .collect();
    let truth: Vec<[f64; 6]> = tracked
        .frames
        .iter()
        .map(|f| {
            [
                f.true_elbow.x,
                f.true_elbow.y,
                f.true_elbow.z,
                f.true_wrist.x,
                f.true_wrist.y,
                f.true_wrist.z,
            ]
        })
        .collect();
    let t = std::time::Instant::now();
    let scores = recognizer.scores(&features)?;
    let per = t.elapsed().as_secs_f64() / features.len() as f64;
    let truth_scores = recognizer.scores(&truth)?;
    let ll = |s: &Option<oac_demo::WindowScore>| {
        s.map_or(f64::NAN, |r| r.log_ratio_per_frame(rp.window))
    };
    let mut idle_max = f64::NEG_INFINITY;
    for (k, s) in scores.iter().enumerate() {
        if scene.is_idle(k) {
            idle_max = idle_max.max(ll(s));
        }
    }
    for e in &scene.events {
        let row: Vec<String> = (e.rest_frame.saturating_sub(6)..=e.rest_frame + 8)
            .map(|k| format!("{:.0}", ll(&scores[k])))
            .collect();
        let trow: Vec<String> = (e.rest_frame.saturating_sub(6)..=e.rest_frame + 8)
            .map(|k| format!("{:.0}", ll(&truth_scores[k])))
            .collect();
        let max_in = (e.start_frame..=e.end_frame)
            .map(|k| ll(&scores[k]))
            .fold(f64::NEG_INFINITY, f64::max);
        println!("event at rest frame {}: tracked log-ratio/frame {} (max in movement {max_in:.1})\n   truth  log-ratio/frame {}", e.rest_frame, row.join(" "), trow.join(" "));
    }
    println!(
        "max log-ratio/frame in idle frames: {idle_max:.1}; {:.1} ms per recognition",
        1e3 * per
    );
    for d in recognizer.detect(&scores) {
        let near = scene
            .events
            .iter()
            .find(|e| d.first_frame + 10 >= e.start_frame && d.first_frame <= e.end_frame + 5);
        match near {
            Some(e) => println!(
                "detection frames {}–{} (best {}): position error {:.1} cm, delay {} frames",
                d.first_frame,
                d.last_frame,
                d.best_frame,
                100.0 * (d.table_point - e.table_point).norm(),
                d.first_frame as i64 - e.rest_frame as i64
            ),
            None => println!("FALSE detection frames {}–{}", d.first_frame, d.last_frame),
        }
    }
    Ok(())
}
