//! Builds the demo's scripted scene and prints its pointing events: where the person
//! points (table parameter and world point), when the movement starts and when the
//! pointing hand comes to rest.
//!
//! `cargo run --release -p oac-demo --example scene -- [seed]`

use oac_demo::{PointingEvent, Scene, SceneParams};
use phmm::dataset::Generator;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seed: u64 = std::env::args().nth(1).map_or(Ok(1), |s| s.parse())?;
    let generator = Generator::new(oac_demo::generator_params())?;
    let events: Vec<PointingEvent> = [[0.1, 0.9], [0.9, 0.2], [0.5, 0.5], [0.3, 0.1]]
        .iter()
        .enumerate()
        .map(|(i, &uv)| PointingEvent {
            table_uv: uv,
            seed: seed * 100 + i as u64,
        })
        .collect();
    let params = SceneParams::default();
    let scene = Scene::build(&generator, &events, &params, seed)?;
    println!(
        "{} frames at {} Hz ({:.1} s)",
        scene.len(),
        scene.rate_hz,
        scene.len() as f64 / scene.rate_hz
    );
    for (i, e) in scene.events.iter().enumerate() {
        println!(
            "event {i}: uv ({:.2}, {:.2}) → table point ({:.3}, {:.3}, {:.3}) m; frames {}–{}, hand at rest from frame {} to {}",
            e.table_uv[0],
            e.table_uv[1],
            e.table_point.x,
            e.table_point.y,
            e.table_point.z,
            e.start_frame,
            e.end_frame,
            e.rest_frame,
            e.hold_end_frame
        );
    }
    Ok(())
}
