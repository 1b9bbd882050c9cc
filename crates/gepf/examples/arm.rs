//! The §5 arm experiment of Grest & Krüger 2007: gradient tracking against the
//! gradient-enhanced particle filter on synthetic depth data.
//!
//! `cargo run --release -p gepf --example arm -- [depth σ in m] [frames] [weighted|plain] [σ_w in m]`
//! (default 0.15 m, the full 176 frames and eq. 3's Euclidean cost; `weighted` weighs
//! the residuals by the sensor's anisotropic noise).

use gepf::eval::{frames_lost, run_arm, ArmConfig, ArmRun, SEED};
use gepf::ArticulatedBody;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sigma: f64 = std::env::args().nth(1).map_or(Ok(0.15), |s| s.parse())?;
    let mut config = ArmConfig::new(false);
    if let Some(frames) = std::env::args().nth(2) {
        config.frames = frames.parse()?;
    }
    config.noise_weighted = std::env::args().nth(3).is_some_and(|a| a == "weighted");
    if let Some(sw) = std::env::args().nth(4) {
        config.gepf.likelihood_sigma_m = sw.parse()?;
    }
    let body = ArticulatedBody::full_body()?;
    let run = run_arm(&body, &config, sigma, SEED)?;
    println!(
        "{} frames, {:.0} points ({:.0} on the arm), depth noise σ = {sigma} m",
        config.frames, run.points_mean, run.arm_points_mean
    );
    for (name, e) in [
        ("gradient tracking", &run.gn_err_deg),
        ("GEPF, best-weighted", &run.gepf_best_err_deg),
        ("GEPF, best hypothesis", &run.gepf_min_err_deg),
    ] {
        println!(
            "{name:>22}: mean arm-angle error {:5.1}°, {} frames lost",
            ArmRun::mean(e),
            frames_lost(e)
        );
    }
    println!(
        "time per frame: gradient tracking {:.1} ms, GEPF {:.1} ms ({} particles)",
        1e3 * run.gn_s_per_frame,
        1e3 * run.gepf_s_per_frame,
        config.particles
    );
    Ok(())
}
