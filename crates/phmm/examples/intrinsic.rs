//! The generator's calibration (docs/herzog-pointing-grasping.md): paper 03's
//! "intrinsic error" columns measured on generated data, as the mean over 20
//! independent draws of paper 03's protocol (10 random table positions × 4
//! repetitions, 25 Hz, 50 samples), and once on paper 02's protocol (the 7 × 5 test
//! raster × 4 repetitions, 60 Hz, 100 samples).
//!
//! Run with `cargo run --release -p phmm --example intrinsic`.

use phmm::dataset::{
    intrinsic_errors, random_positions, raster, Action, Generator, GeneratorParams,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let g03 = Generator::new(GeneratorParams::herzog2007())?;
    let draws = 20;
    println!("paper 03 protocol, mean over {draws} draws (cm): path mean ± σ, stop mean ± σ");
    for (action, paper) in [
        (
            Action::Grasping,
            "paper: path 1.4 ± 0.4, grasp positions 0.6 ± 0.3",
        ),
        (
            Action::Pointing,
            "paper: path 1.5 ± 0.3, fingertip stops 2.0 ± 0.9",
        ),
    ] {
        let mut acc = [0.0; 4];
        for t in 0..draws {
            let mut rng = oac_core::rng::rng_from_seed(1000 + t);
            let pos = random_positions(10, &mut rng);
            let recs = g03.record_many(action, &pos, 4, 2000 + t)?;
            let e = intrinsic_errors(&recs, 50)?;
            for (a, x) in
                acc.iter_mut()
                    .zip([e.path_mean_m, e.path_std_m, e.stop_mean_m, e.stop_std_m])
            {
                *a += 100.0 * x / draws as f64;
            }
        }
        println!(
            "  {:9} path {:.2} ± {:.2}, stop {:.2} ± {:.2}   ({paper})",
            action.name(),
            acc[0],
            acc[1],
            acc[2],
            acc[3]
        );
    }
    let g02 = Generator::new(GeneratorParams::herzog2008())?;
    println!("paper 02 protocol (7 × 5 raster × 4 repetitions, seed 77, cm):");
    for action in Action::ALL {
        let recs = g02.record_many(action, &raster(7, 5)?, 4, 77)?;
        let e = intrinsic_errors(&recs, 100)?;
        println!(
            "  {:9} path {:.2} ± {:.2}, stop {:.2} ± {:.2}",
            action.name(),
            100.0 * e.path_mean_m,
            100.0 * e.path_std_m,
            100.0 * e.stop_mean_m,
            100.0 * e.stop_std_m
        );
    }
    Ok(())
}
