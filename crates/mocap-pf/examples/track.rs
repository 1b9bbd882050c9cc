//! Tracks one of the evaluation's rendered sequences end to end (paper 04, §V): stereo
//! images → image pipeline → skin blobs → particle filter from an automatic
//! initialisation. Prints every fifth frame's hand and head errors and the blob errors,
//! then the sequence's summary.
//!
//! Run with `cargo run --release -p mocap-pf --example track -- waving`
//! (`init`, `punch`, `waving`, `reaching`, `fast`, `dance`).

use mocap_pf::eval::{run_sequence, sequences, EvalConfig, SEED};
use mocap_pf::UpperBody;
use oac_core::rng::item_seed;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let name = std::env::args().nth(1).unwrap_or_else(|| "waving".into());
    let specs = sequences();
    let (k, spec) = specs
        .iter()
        .enumerate()
        .find(|(_, s)| s.name == name)
        .ok_or_else(|| format!("unknown sequence {name:?}"))?;
    let config = EvalConfig::new(false);
    let body = UpperBody::paper()?;
    let s = run_sequence(
        &body,
        spec,
        &config,
        &config.filter,
        item_seed(SEED, k as u64),
    )?;
    let cm = |v: f64| 100.0 * v;
    for (f, (e, b)) in s.entity_errors_m.iter().zip(&s.blob_errors_m).enumerate() {
        if f % 5 == 0 {
            let blobs: Vec<String> = b
                .iter()
                .map(|v| v.map_or("  –  ".into(), |v| format!("{:5.1}", cm(v))))
                .collect();
            println!(
                "frame {f:3}: left hand {:5.1}, right hand {:5.1}, head {:5.1} cm | blobs {}",
                cm(e[0]),
                cm(e[1]),
                cm(e[2]),
                blobs.join(" ")
            );
        }
    }
    let (mean, median, p95) = s.hand_error_summary();
    println!(
        "{name}: initialised after {:?} frames, {} frames lost; hand error mean {:.1}, median {:.1}, p95 {:.1} cm; head {:.1} cm; arm joints {:.1}°; {:.1} ms per frame",
        s.init_frames,
        s.frames_lost,
        cm(mean),
        cm(median),
        cm(p95),
        cm(s.head_error_median()),
        s.joint_error_median().to_degrees(),
        1000.0 * s.timings.per_frame_s()
    );
    Ok(())
}
