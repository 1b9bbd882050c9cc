//! The 1-D cue study of paper 04 (§III-B, Fig. 1): iterations each likelihood needs to
//! find a static square of 70 px from a given starting distance.
//!
//! Run with `cargo run --release -p mocap-pf --example cue_study`.

use mocap_pf::cue_study::{run_study, Cue, CueStudyParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let params = CueStudyParams::default();
    let distances: Vec<f64> = (0..=20).map(|k| 10.0 * k as f64).collect();
    let points = run_study(&params, &distances, 2007)?;
    print!("{:>12}", "distance px");
    for c in Cue::ALL {
        print!(" {:>10}", c.name());
    }
    println!();
    for p in &points {
        print!("{:>12.0}", p.distance_px);
        for it in p.iterations {
            print!(" {it:>10.1}");
        }
        println!();
    }
    Ok(())
}
