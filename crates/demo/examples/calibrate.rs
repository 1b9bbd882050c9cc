//! Chooses the recogniser's settings on training scenes (never the demo's test scene):
//! trains the recogniser on its tracked training scene (seed 5, as the demo), renders
//! and tracks `n` scenes of four random pointing events each (seeds `first, first + 1,
//! …`), recognises them online, and prints per scene the largest log-likelihood ratio
//! per frame of the idle windows (after the warm-up), every movement's peak, the
//! tracked wrist's error, and the detections at the threshold with their position
//! errors and delays; then over all scenes the gap between idle and pointing.
//!
//! `cargo run --release -p oac-demo --example calibrate -- [first seed] [n] [threshold]`
//!
//! Set `OAC_DEMO_CACHE=<dir>` to keep the tracked frames between runs; for sweeps,
//! `WINDOW`, `HOLD`, `FLOOR`, `STATES`, `DMAX`, `LAG`, `GAIN`, `SETTLE`, `REFRACTORY`,
//! `WARMUP`, `TREPS`, `RASTER` and `PARTICLES` override the settings, and `MOCAP=1`
//! trains on motion capture instead. `HAND=wrist|palm` chooses the hand's point
//! ([`oac_demo::HandPoint`]), `POS=best|report` the position rule
//! ([`oac_demo::PositionRule`]). `FEAT=blob|true` feeds the recogniser (training and
//! scenes) the palm's triangulated skin blob in place of the tracked palm (so with
//! `HAND=palm` only), or the true elbow, wrist and palm in place of the tracked ones
//! (what a perfect tracker would give). `DIAG=1` prints per detection the
//! log-likelihood at the true parameter, at the one found at the best frame and the
//! maximum of a 41 × 41 scan, the reported parameter, and the recognised parameter
//! frame by frame around the hold. `POSWIN=w`
//! (with `POSDMAX`, `POSSTATES`) also trains a second PHMM on `w`-frame windows and
//! prints the position error it gives at each detection's best frame (whatever
//! `POS`). Delete the cache when the tracker changes: its files are keyed by scene and
//! particles only.

use oac_demo::{
    generator_params, random_events, track_scene, PointingRecognizer, RecognizerParams, Scene,
    SceneParams, TrackedFrame, TrackerSetup,
};
use phmm::dataset::Generator;

fn env<T: std::str::FromStr>(name: &str) -> Option<T> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let first: u64 = args.first().map_or(Ok(11), |s| s.parse())?;
    let n: u64 = args.get(1).map_or(Ok(3), |s| s.parse())?;
    let mut rp = RecognizerParams::default();
    if let Some(t) = args.get(2) {
        rp.threshold = t.parse()?;
    }
    rp.window = env("WINDOW").unwrap_or(rp.window);
    rp.hold_frames = env("HOLD").unwrap_or(rp.hold_frames);
    rp.floor_sigma_m = env("FLOOR").unwrap_or(rp.floor_sigma_m);
    rp.states = env("STATES").unwrap_or(rp.states);
    rp.lag = env("LAG").unwrap_or(rp.lag);
    rp.settle_frames = env("SETTLE").unwrap_or(rp.settle_frames);
    rp.refractory_frames = env("REFRACTORY").unwrap_or(rp.refractory_frames);
    rp.warmup_frames = env("WARMUP").unwrap_or(rp.warmup_frames);
    rp.displacement_gain = env("GAIN").unwrap_or(rp.displacement_gain);
    rp.durations.1 = env("DMAX").unwrap_or(rp.durations.1);
    match std::env::var("POS").as_deref() {
        Ok("best") => rp.position = oac_demo::PositionRule::BestFrame,
        Ok("report") => rp.position = oac_demo::PositionRule::FromBestToReport,
        Ok(other) => return Err(format!("POS={other}: best or report").into()),
        Err(_) => {}
    }
    match std::env::var("HAND").as_deref() {
        Ok("wrist") => rp.hand = oac_demo::HandPoint::Wrist,
        Ok("palm") => rp.hand = oac_demo::HandPoint::Palm,
        Ok(other) => return Err(format!("HAND={other}: wrist or palm").into()),
        Err(_) => {}
    }
    let generator = Generator::new(generator_params())?;
    let params = SceneParams::default();
    let mut setup = TrackerSetup::new(&params);
    setup.filter.particles = env("PARTICLES").unwrap_or(setup.filter.particles);
    rp.train_repetitions = env("TREPS").unwrap_or(rp.train_repetitions);
    rp.raster = env("RASTER").unwrap_or(rp.raster);
    let t = std::time::Instant::now();
    let train = |rp: &RecognizerParams| -> Result<PointingRecognizer, Box<dyn std::error::Error>> {
        if std::env::var("MOCAP").is_ok() {
            return Ok(PointingRecognizer::train(&generator, &params, rp, 5)?);
        }
        // The seeds of `PointingRecognizer::train_tracked(…, 5)`.
        let training = PointingRecognizer::training_scene(&generator, &params, rp, 5)?;
        let seed = oac_core::rng::item_seed(5, u64::MAX - 1);
        let frames = tracked_frames(
            &training,
            &generator,
            &setup,
            seed,
            100 * rp.raster + rp.train_repetitions,
        )?;
        let frames = substitute(frames);
        Ok(PointingRecognizer::train_on_tracked(
            &generator, &params, rp, &training, &frames,
        )?)
    };
    let recognizer = train(&rp)?;
    // A second PHMM for the position only (`POSWIN` frames, stays up to `POSDMAX`),
    // evaluated on the window ending at each detection's best frame.
    let position_recognizer = match env::<usize>("POSWIN") {
        Some(w) => Some(train(&RecognizerParams {
            window: w,
            durations: (rp.durations.0, env("POSDMAX").unwrap_or(rp.durations.1)),
            states: env("POSSTATES").unwrap_or(rp.states),
            ..rp
        })?),
        None => None,
    };
    let mut position_errors = vec![];
    println!("trained in {:.1} s", t.elapsed().as_secs_f64());
    println!("{rp:?}, {} particles", setup.filter.particles);
    let (mut idle_max, mut peak_min) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut errors, mut delays, mut missed, mut false_detections) = (vec![], vec![], 0, 0);
    let mut wrist_hold = vec![];
    for seed in first..first + n {
        let scene = Scene::build(&generator, &random_events(4, seed), &params, seed)?;
        let frames = substitute(tracked_frames(&scene, &generator, &setup, seed, 0)?);
        let features: Vec<[f64; 6]> = frames
            .iter()
            .map(|f| oac_demo::tracked_features(f, rp.hand))
            .collect();
        let scores = recognizer.scores(&features)?;
        let ratio =
            |k: usize| scores[k].map_or(f64::NEG_INFINITY, |s| s.log_ratio_per_frame(rp.window));
        let h = recognizer.history();
        let (idle_at, idle) = (h.max(rp.warmup_frames)..scene.len())
            .filter(|&k| (k + 1 - h..=k).all(|j| scene.is_idle(j)))
            .map(|k| (k, ratio(k)))
            .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
        let bounds: Vec<String> = scene
            .events
            .iter()
            .map(|e| format!("{}–{}", e.start_frame, e.end_frame))
            .collect();
        println!(
            "  idle max at frame {idle_at}; movements {}",
            bounds.join(", ")
        );
        idle_max = idle_max.max(idle);
        let peaks: Vec<f64> = scene
            .events
            .iter()
            .map(|e| {
                (e.start_frame..=e.end_frame)
                    .map(ratio)
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        peak_min = peaks.iter().copied().fold(peak_min, f64::min);
        let mut hold_err = vec![];
        for e in &scene.events {
            let (mut sum, mut psum, mut seen) = (0.0, 0.0, 0);
            for f in &frames[e.rest_frame..=e.hold_end_frame] {
                let d = (f.wrist - f.true_wrist).norm();
                wrist_hold.push(d);
                sum += d;
                psum += (f.palm - f.true_palm).norm();
                seen += usize::from(f.palm_blob.is_some());
            }
            let n = (e.hold_end_frame + 1 - e.rest_frame) as f64;
            hold_err.push(format!(
                "({:.2},{:.2}) {:.1} palm {:.1} blob {seen}/{n}",
                e.table_uv[0],
                e.table_uv[1],
                100.0 * sum / n,
                100.0 * psum / n,
            ));
        }
        for (what, pick) in [("hold", true), ("idle", false)] {
            let ks: Vec<usize> = (75..scene.len())
                .filter(|&k| {
                    if pick {
                        scene
                            .events
                            .iter()
                            .any(|e| (e.rest_frame..=e.hold_end_frame).contains(&k))
                    } else {
                        scene.is_idle(k)
                    }
                })
                .collect();
            let m = |f: &dyn Fn(&TrackedFrame) -> nalgebra::Vector3<f64>| {
                ks.iter()
                    .map(|&k| f(&frames[k]))
                    .sum::<nalgebra::Vector3<f64>>()
                    / ks.len() as f64
                    * 100.0
            };
            let we = m(&|f| f.wrist - f.true_wrist);
            let pe = m(&|f| f.palm - f.true_palm);
            let be = m(&|f| f.palm_blob.unwrap_or(f.true_palm) - f.true_palm);
            let (mut pn, mut bn): (Vec<f64>, Vec<f64>) = ks
                .iter()
                .map(|&k| {
                    let f = &frames[k];
                    (
                        (f.palm - f.true_palm).norm() * 100.0,
                        f.palm_blob
                            .map_or(f64::NAN, |b| (b - f.true_palm).norm() * 100.0),
                    )
                })
                .unzip();
            pn.sort_by(f64::total_cmp);
            bn.retain(|x| x.is_finite());
            bn.sort_by(f64::total_cmp);
            println!(
                "  {what}: palm error [{:.1} {:.1} {:.1}] median {:.1}; blob [{:.1} {:.1} {:.1}] median {:.1} ({} of {} seen)",
                pe.x, pe.y, pe.z, pn[pn.len() / 2], be.x, be.y, be.z,
                bn.get(bn.len() / 2).copied().unwrap_or(f64::NAN), bn.len(), ks.len()
            );
            let ee = m(&|f| f.elbow - f.true_elbow);
            println!("  {what}: mean wrist error vector [{:.1} {:.1} {:.1}] cm, elbow [{:.1} {:.1} {:.1}] cm", we.x, we.y, we.z, ee.x, ee.y, ee.z);
        }
        println!(
            "  events (u,v) and mean tracked wrist error in the hold, cm: {}",
            hold_err.join(", ")
        );
        let detections = recognizer.detect(&scores);
        let outcome = oac_demo::match_detections(&scene, &detections, recognizer.history());
        let mut lines = vec![];
        for e in &outcome.events {
            match (e.position_err_m, e.delay_frames) {
                (Some(err), Some(delay)) => {
                    errors.push(err);
                    delays.push(delay as f64);
                    lines.push(format!("{:.1} cm / {delay:+}", 100.0 * err));
                }
                _ => {
                    missed += 1;
                    lines.push("missed".into());
                }
            }
        }
        if let Some(pr) = &position_recognizer {
            for e in &outcome.events {
                let Some(i) = e.detection else { continue };
                let end = detections[i].best_frame;
                let Some(start) = (end + 1).checked_sub(pr.history()) else {
                    continue;
                };
                let r = pr.recognise(&features[start..=end])?.recognition;
                position_errors.push((pr.table_point(r.u, r.v) - e.truth.table_point).norm());
            }
        }
        if std::env::var("DIAG").is_ok() {
            for e in &outcome.events {
                let Some(i) = e.detection else { continue };
                let d = &detections[i];
                let w = &features[d.best_frame + 1 - h..=d.best_frame];
                let [tu, tv] = e.truth.table_uv;
                let at_truth = recognizer.log_likelihood_at(w, tu, tv)?;
                // The search's result at the best frame (the reported position is the
                // mean from there to the report, `PositionRule`).
                let found = scores[d.best_frame]
                    .map(|s| s.recognition)
                    .ok_or("a detection's best frame has a score")?;
                let at_found = recognizer.log_likelihood_at(w, found.u, found.v)?;
                let mut scan = (f64::NEG_INFINITY, 0.0, 0.0);
                for a in 0..=40 {
                    for b in 0..=40 {
                        let (u, v) = (a as f64 / 40.0, b as f64 / 40.0);
                        let l = recognizer.log_likelihood_at(w, u, v)?;
                        if l > scan.0 {
                            scan = (l, u, v);
                        }
                    }
                }
                let aligned = e.truth.rest_frame + rp.hold_frames;
                let line: Vec<String> = (aligned.saturating_sub(6)..=aligned + 10)
                    .filter_map(|k| scores[k].map(|s| (k, s)))
                    .map(|(k, s)| {
                        format!(
                            "{:+}:({:.2},{:.2}){:.0}",
                            k as i64 - aligned as i64,
                            s.recognition.u,
                            s.recognition.v,
                            s.log_ratio_per_frame(rp.window)
                        )
                    })
                    .collect();
                println!(
                    "    best {:+}; {}",
                    d.best_frame as i64 - aligned as i64,
                    line.join(" ")
                );
                println!(
                    "    truth ({tu:.2},{tv:.2}) ll {at_truth:.1}; found at the best frame ({:.2},{:.2}) ll {at_found:.1}; scan max ({:.2},{:.2}) ll {:.1}; reported ({:.2},{:.2})",
                    found.u, found.v, scan.1, scan.2, scan.0, d.table_uv[0], d.table_uv[1]
                );
            }
        }
        let spurious = outcome.false_detections.len();
        for &i in &outcome.false_detections {
            let d = &detections[i];
            println!(
                "  false detection frames {}–{}, ratio {:.1}",
                d.first_frame, d.last_frame, d.log_ratio_per_frame
            );
        }
        false_detections += spurious;
        let p: Vec<String> = peaks.iter().map(|p| format!("{p:.1}")).collect();
        println!(
            "scene {seed}: idle max {idle:.1}, peaks [{}]; detections (error / delay): {}; {spurious} false",
            p.join(", "),
            lines.join(", ")
        );
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    if position_recognizer.is_some() {
        println!(
            "position from the second PHMM: mean {:.1} cm over {} detections",
            100.0 * mean(&position_errors),
            position_errors.len()
        );
    }
    wrist_hold.sort_by(f64::total_cmp);
    println!(
        "over {n} scenes: idle max {idle_max:.1}, smallest movement peak {peak_min:.1} (midpoint {:.1}); \
         at threshold {}: {missed} missed, {false_detections} false, position error mean {:.1} cm, delay mean {:.1} frames; \
         tracked wrist in the holds: median {:.1} cm",
        0.5 * (idle_max + peak_min),
        rp.threshold,
        100.0 * mean(&errors),
        mean(&delays),
        100.0 * wrist_hold.get(wrist_hold.len() / 2).copied().unwrap_or(f64::NAN)
    );
    Ok(())
}

/// `frames` with the recogniser's inputs (the tracked elbow, wrist and palm) replaced
/// as `FEAT` says.
fn substitute(mut frames: Vec<TrackedFrame>) -> Vec<TrackedFrame> {
    let feat = std::env::var("FEAT").unwrap_or_default();
    for f in &mut frames {
        match feat.as_str() {
            "blob" => f.palm = f.palm_blob.unwrap_or(f.palm),
            "true" => {
                (f.elbow, f.wrist, f.palm) = (f.true_elbow, f.true_wrist, f.true_palm);
            }
            _ => {}
        }
    }
    frames
}

/// The tracked frames of `scene`, from the cache when `OAC_DEMO_CACHE` has them.
fn tracked_frames(
    scene: &Scene,
    generator: &Generator,
    setup: &TrackerSetup,
    seed: u64,
    tag: usize,
) -> Result<Vec<TrackedFrame>, Box<dyn std::error::Error>> {
    let cache = std::env::var("OAC_DEMO_CACHE")
        .ok()
        .map(|d| format!("{d}/scene-{seed}-{tag}-{}.json", setup.filter.particles));
    if let Some(bytes) = cache.as_ref().and_then(|c| std::fs::read(c).ok()) {
        return Ok(serde_json::from_slice(&bytes)?);
    }
    let t = track_scene(
        scene,
        generator.model(),
        setup,
        seed,
        |_, _, _, _, _| Ok(()),
    )?;
    println!(
        "  tracked {} frames at {:.0} frames/s",
        scene.len(),
        scene.len() as f64 / t.track_s
    );
    if let Some(c) = &cache {
        std::fs::write(c, serde_json::to_vec(&t.frames)?)?;
    }
    Ok(t.frames)
}
