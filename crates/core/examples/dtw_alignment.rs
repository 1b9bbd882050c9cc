//! DTW and Needleman-Wunsch on small, readable inputs.
//!
//! 1. Two sampled sine waves, one played 30 % slower with a pause: DTW recovers the
//!    time warp; the paper-06 step pattern (alignment steps cost 1.5×) is compared
//!    with the symmetric one.
//! 2. A recognised sequence of motor primitives scored against the ground truth with
//!    Needleman-Wunsch, counting substitutions, insertions and deletions (paper 07).
//!
//! `cargo run -p oac-core --example dtw_alignment`

use oac_core::{needleman_wunsch, Dtw, NwParams, StepPattern};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<f64> = (0..60)
        .map(|i| (i as f64 / 60.0 * std::f64::consts::TAU).sin())
        .collect();
    let mut b: Vec<f64> = (0..78)
        .map(|i| (i as f64 / 78.0 * std::f64::consts::TAU).sin())
        .collect();
    b.splice(30..30, std::iter::repeat_n(b[30], 10)); // a pause mid-movement
    for (name, pattern) in [
        ("symmetric", StepPattern::symmetric()),
        ("paper06 (alignment x1.5)", StepPattern::paper06()),
    ] {
        let mut dtw = Dtw::new(pattern);
        let r = dtw.align(a.len(), b.len(), |i, j| (a[i] - b[j]).abs())?;
        println!(
            "{name:<26} cost {:.3}  path length {}  ends at {:?}",
            r.cost,
            r.path.len(),
            r.path.last()
        );
    }
    let band =
        Dtw::new(StepPattern::symmetric())
            .with_band(Some(3))
            .align(a.len(), b.len(), |i, j| (a[i] - b[j]).abs());
    println!("with a Sakoe-Chiba band of 3: {:?}", band.map(|r| r.cost));

    let truth = ["reach", "grasp", "lift", "move", "place", "release"];
    let recognised = [
        "reach", "grasp", "move", "move", "place", "retract", "release",
    ];
    let nw = needleman_wunsch(
        &truth,
        &recognised,
        |x, y| if x == y { 1.0 } else { -1.0 },
        &NwParams::default(),
    )?;
    println!(
        "NW score {:.1}: {} matches, {} substitutions, {} insertions, {} deletions",
        nw.score, nw.matches, nw.substitutions, nw.insertions, nw.deletions
    );
    Ok(())
}
