//! Renders the demo's scene and tracks the person from the stereo images (mocap-pf),
//! printing the tracked right elbow's and wrist's errors every 25 frames and the
//! tracking rate.
//!
//! `cargo run --release -p oac-demo --example track -- [seed]`

use oac_demo::{generator_params, track_scene, PointingEvent, Scene, SceneParams, TrackerSetup};
use phmm::dataset::Generator;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seed: u64 = std::env::args().nth(1).map_or(Ok(1), |s| s.parse())?;
    let generator = Generator::new(generator_params())?;
    let events: Vec<PointingEvent> = [[0.1, 0.9], [0.9, 0.2], [0.5, 0.5]]
        .iter()
        .enumerate()
        .map(|(i, &uv)| PointingEvent {
            table_uv: uv,
            seed: seed * 100 + i as u64,
        })
        .collect();
    let params = SceneParams::default();
    let scene = Scene::build(&generator, &events, &params, seed)?;
    let setup = TrackerSetup::new(&params);
    let tracked = track_scene(&scene, generator.model(), &setup, seed, |_, _, _, _, _| {
        Ok(())
    })?;
    let mut wrist: Vec<f64> = Vec::new();
    for (k, f) in tracked.frames.iter().enumerate() {
        let (e, w) = (
            (f.elbow - f.true_elbow).norm(),
            (f.wrist - f.true_wrist).norm(),
        );
        if k >= 50 {
            wrist.push(w);
        }
        if k % 25 == 0 {
            println!(
                "frame {k:4}{}: elbow {:5.1} cm, wrist {:5.1} cm",
                if scene.is_idle(k) {
                    " (idle)"
                } else {
                    "       "
                },
                100.0 * e,
                100.0 * w
            );
        }
    }
    wrist.sort_by(f64::total_cmp);
    println!(
        "{} frames; wrist error from frame 50: median {:.1} cm, 90th percentile {:.1} cm",
        scene.len(),
        100.0 * wrist[wrist.len() / 2],
        100.0 * wrist[wrist.len() * 9 / 10]
    );
    println!(
        "tracking {:.1} frames/s (rendering {:.1} frames/s)",
        scene.len() as f64 / tracked.track_s,
        scene.len() as f64 / tracked.render_s
    );
    Ok(())
}
