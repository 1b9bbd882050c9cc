//! Trains the robot's reach library on a grid of table positions and reports the
//! reach error of synthesised movements at random positions of the pointed-at region.
//!
//! `cargo run --release -p oac-demo --example reach -- [grid spacing in m]`

use oac_demo::{ReachLibrary, RobotParams};
use rand::{RngExt, SeedableRng};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let spacing: f64 = std::env::args().nth(1).map_or(Ok(0.05), |s| s.parse())?;
    let params = RobotParams::default();
    let goals = oac_demo::goal_grid(spacing)?;
    let t = std::time::Instant::now();
    let library = ReachLibrary::train(&params, &goals, 8)?;
    println!(
        "{} examples, trained in {:.2} s",
        library.len(),
        t.elapsed().as_secs_f64()
    );
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (mut sum, mut max, n) = (0.0f64, 0.0f64, 200);
    let t = std::time::Instant::now();
    for _ in 0..n {
        let goal = [rng.random_range(1.85..2.15), rng.random_range(-0.25..0.55)];
        let reach = library.plan(goal, 25.0)?;
        sum += reach.error_m;
        max = max.max(reach.error_m);
    }
    println!(
        "reach error over {n} random goals: mean {:.2} cm, max {:.2} cm ({:.2} ms per plan)",
        100.0 * sum / n as f64,
        100.0 * max,
        1e3 * t.elapsed().as_secs_f64() / n as f64
    );
    Ok(())
}
