//! Chooses the filter's settings on **training** sequences (paper 04 protocol, other
//! seeds than the test sequences of `cargo xtask eval azad2007`): the scripted
//! sequences (standing, waving, reaching, fast) and a walk with a turn (`step`),
//! rendered with [`mocap_pf::eval::TRAIN_SEED`]
//! ([`mocap_pf::eval::training_sequences`]); the recorded clips are never used here.
//!
//! Coordinate search: starting from the current defaults, each setting in turn takes
//! the candidate value with the lowest score (mean hand error over every frame of every
//! training sequence, initialisation included, so lost frames count), the others fixed.
//!
//! Run with `cargo run --release -p mocap-pf --example tune` (about 6 minutes).

use mocap_pf::eval::{
    prepare_sequence, track_prepared, training_sequences, EvalConfig, TRAIN_SEED,
};
use mocap_pf::{FilterParams, UpperBody};
use oac_core::rng::item_seed;

type Setter = fn(&mut FilterParams, f64);

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = EvalConfig::new(false);
    let body = UpperBody::paper()?;
    let specs = training_sequences();
    let mut prepared = Vec::new();
    for (k, spec) in specs.iter().enumerate() {
        prepared.push(prepare_sequence(
            &body,
            spec,
            &config,
            item_seed(TRAIN_SEED, k as u64),
            false,
        )?);
    }
    let score = |p: &FilterParams| -> Result<(f64, Vec<String>), Box<dyn std::error::Error>> {
        let mut total = 0.0;
        let mut cells = Vec::new();
        for (k, seq) in prepared.iter().enumerate() {
            let r = track_prepared(
                &body,
                seq,
                &config,
                p,
                item_seed(TRAIN_SEED ^ 0xF11, k as u64),
            )?;
            let mean = r
                .entity_errors_m
                .iter()
                .map(|e| 0.5 * (e[0] + e[1]))
                .sum::<f64>()
                / r.frames as f64;
            total += mean;
            cells.push(format!(
                "{}: {:.1} cm/{} lost",
                seq.name,
                100.0 * mean,
                r.frames_lost
            ));
        }
        Ok((total / prepared.len() as f64, cells))
    };
    // The ray-weighted distance cue (`cues.depth_weight` < 1) was worse on every
    // training run tried (1, 0.5, 0.25, 0.1); it stays at the paper's 1.
    let knobs: Vec<(&str, Setter, Vec<f64>)> = vec![
        (
            "guided_fraction",
            |p, v| p.guided_fraction = v,
            vec![0.0, 0.1, 0.3, 0.5],
        ),
        ("guided_step", |p, v| p.guided_step = v, vec![0.3, 0.6, 1.0]),
        ("sigma_g", |p, v| p.cues.sigma_g = v, vec![0.1, 0.14, 0.2]),
        (
            "sigma_d",
            |p, v| p.cues.sigma_d = v,
            vec![0.02, 0.035, 0.05],
        ),
        (
            "entity_gate_m",
            |p, v| p.entity_gate_m = (v > 0.0).then_some(v),
            vec![0.0, 0.25, 0.4, 0.6],
        ),
        (
            "joint_rad",
            |p, v| p.noise.joint_rad = v,
            vec![0.08, 0.12, 0.18],
        ),
        (
            "base_translation_m",
            |p, v| p.noise.base_translation_m = v,
            vec![0.005, 0.01, 0.02, 0.04],
        ),
        (
            "base_rotation_rad",
            |p, v| p.noise.base_rotation_rad = v,
            vec![0.01, 0.03, 0.06],
        ),
        (
            "velocity_factor",
            |p, v| p.velocity_factor = v,
            vec![0.0, 0.3, 0.5],
        ),
        (
            "base_velocity_factor",
            |p, v| p.base_velocity_factor = v,
            vec![0.0, 0.5, 0.8, 1.0],
        ),
        ("omega", |p, v| p.noise.omega = v, vec![1.5, 3.0, 6.0]),
    ];
    let mut best = config.filter.clone();
    let (mut best_score, cells) = score(&best)?;
    println!("start: {:.2} cm  {}", 100.0 * best_score, cells.join(", "));
    for round in 0..2 {
        for (name, set, values) in &knobs {
            let mut chosen = None;
            for &v in values {
                let mut p = best.clone();
                set(&mut p, v);
                let (s, cells) = score(&p)?;
                println!(
                    "round {round} {name} = {v}: {:.2} cm  {}",
                    100.0 * s,
                    cells.join(", ")
                );
                if s < best_score {
                    best_score = s;
                    chosen = Some(p);
                }
            }
            if let Some(p) = chosen {
                best = p;
            }
        }
    }
    println!(
        "best: {:.2} cm\n{}",
        100.0 * best_score,
        serde_json::to_string_pretty(&best)?
    );
    Ok(())
}
