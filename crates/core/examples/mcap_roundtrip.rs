//! Write a short recording (a hand trajectory, two markers with a dropout, and
//! per-frame labels) to an MCAP file, read it back, and show that a truncated copy
//! is rejected rather than read partially.
//!
//! `cargo run -p oac-core --example mcap_roundtrip [-- OUT.mcap]`
//! The file opens in Foxglove or Lichtblick: topics `/hand`, `/markers`, `/labels`.

use nalgebra::Point3;
use oac_core::{LabelSequence, MarkerSet, McapReader, McapWriter, Trajectory};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("oac_example.mcap"));

    // 2 s of a reaching hand at 30 Hz: x forward, z up (metres).
    let n = 60;
    let times: Vec<f64> = (0..n).map(|i| i as f64 / 30.0).collect();
    let samples: Vec<[f64; 3]> = times
        .iter()
        .map(|t| {
            let s = (std::f64::consts::PI * t / 2.0).sin().powi(2); // smooth 0 → 1
            [0.2 + 0.35 * s, -0.1 + 0.05 * s, 1.0 + 0.1 * s]
        })
        .collect();
    let hand = Trajectory::from_samples(times.clone(), &samples)?;

    let mut markers = MarkerSet::new(vec!["wrist".into(), "elbow".into()])?;
    for (i, (t, s)) in times.iter().zip(&samples).enumerate() {
        let wrist = Some(Point3::new(s[0], s[1], s[2]));
        let elbow = (!(20..25).contains(&i)).then(|| Point3::new(0.1, -0.2, 1.1)); // occluded
        markers.push_frame(*t, &[wrist, elbow])?;
    }
    let labels = LabelSequence::new(
        times.clone(),
        times
            .iter()
            .map(|&t| if t < 1.5 { "reach" } else { "hold" }.to_string())
            .collect(),
    )?;

    let mut w = McapWriter::create(&path)?;
    w.write_trajectory("/hand", &hand, Some(&["x", "y", "z"]))?;
    w.write_markers("/markers", &markers)?;
    w.write_labels("/labels", &labels)?;
    w.finish()?;
    let size = std::fs::metadata(&path)?.len();
    println!("wrote {} ({size} bytes)", path.display());

    let r = McapReader::open(&path)?;
    println!("topics: {:?}", r.topics());
    assert_eq!(r.read_trajectory("/hand")?, hand);
    assert_eq!(r.read_markers("/markers")?, markers);
    assert_eq!(r.read_labels("/labels")?, labels);
    let segments: Vec<_> = labels
        .segments()
        .into_iter()
        .map(|(l, a, b)| (l, b - a))
        .collect();
    println!("read back identical data; label segments (label, frames): {segments:?}");

    let bytes = std::fs::read(&path)?;
    match McapReader::from_bytes(&bytes[..bytes.len() - 100]) {
        Ok(_) => println!("unexpected: the truncated file was accepted"),
        Err(e) => println!("truncated copy rejected: {e}"),
    }
    Ok(())
}
