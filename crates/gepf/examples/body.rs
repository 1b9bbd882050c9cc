//! The §6 full-body experiment of Grest & Krüger 2007 (24 DOF, the person turns and
//! an arm and a leg are hidden), or the recorded walk: gradient tracking against the
//! gradient-enhanced particle filter.
//!
//! `cargo run --release -p gepf --example body -- [turn|walk] [particles] [frames] [every]`
//! (default: the turning sequence, 100 particles, 180 frames; every `every`-th frame's
//! errors are printed, default 10).

use gepf::eval::{body_truth, run_body, walk_truth, BodyConfig, BodyRun, BODY_FRAMES, LIMBS, SEED};
use gepf::ArticulatedBody;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let walk = args.first().is_some_and(|a| a == "walk");
    let mut config = BodyConfig::new(false);
    if let Some(p) = args.get(1) {
        config.particles = p.parse()?;
    }
    let frames: usize = args.get(2).map_or(Ok(BODY_FRAMES), |s| s.parse())?;
    let every: usize = args.get(3).map_or(Ok(10), |s| s.parse())?;
    let body = ArticulatedBody::full_body()?;
    let truth = if walk {
        let (q, rms) = walk_truth(&body, frames)?;
        println!(
            "recorded walk retargeted, RMS landmark residual {:.1} cm",
            100.0 * rms
        );
        q
    } else {
        body_truth(&body, frames)?
    };
    let run = run_body(&body, &config, &truth, SEED)?;
    println!(
        "{} frames, {:.0} points, {} particles",
        truth.len(),
        run.points_mean,
        config.particles
    );
    println!(
        "frame  points per limb (R arm, L arm, R leg, L leg)   GN: limbs (deg) base (cm)   GEPF: limbs (deg) base (cm)  min  hyp"
    );
    for f in (0..truth.len()).step_by(every.max(1)) {
        let (g, p) = (&run.gn[f], &run.gepf[f]);
        let fmt = |e: &gepf::eval::BodyError| {
            format!(
                "{:5.1} {:5.1} {:5.1} {:5.1} {:5.1}{}",
                e.limb_deg[0],
                e.limb_deg[1],
                e.limb_deg[2],
                e.limb_deg[3],
                100.0 * e.base_m,
                if e.lost() { "*" } else { " " }
            )
        };
        println!(
            "{f:5} {:?}{} {}   {}  {:5.1} {:3}",
            run.limb_points[f],
            if run.occluded[f] { " occl" } else { "     " },
            fmt(g),
            fmt(p),
            run.gepf_min_joints_deg[f],
            run.gepf_hypotheses[f]
        );
    }
    for (name, e) in [("gradient tracking", &run.gn), ("GEPF", &run.gepf)] {
        let per_limb: Vec<String> = (0..4)
            .map(|l| {
                let m = e.iter().map(|x| x.limb_deg[l]).sum::<f64>() / e.len() as f64;
                format!("{} {m:.1}°", LIMBS[l].0)
            })
            .collect();
        println!(
            "{name:>18}: mean joint error {:5.1}° ({}), {} frames lost, recovery after occlusion {:?}",
            BodyRun::mean_joints_deg(e),
            per_limb.join(", "),
            BodyRun::frames_lost(e),
            run.frames_to_recovery(e)
        );
    }
    println!(
        "time per frame: gradient tracking {:.1} ms, GEPF {:.0} ms ({:.2} frames/s)",
        1e3 * run.gn_s_per_frame,
        1e3 * run.gepf_s_per_frame,
        1.0 / run.gepf_s_per_frame
    );
    Ok(())
}
