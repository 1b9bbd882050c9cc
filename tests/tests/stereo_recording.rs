//! End to end through oac-core: a hand reaching across a table is filmed by a stereo
//! head, triangulated frame by frame, stored in MCAP with the frames where it left
//! the image marked missing, read back, and compared with the truth.

#![allow(clippy::unwrap_used)] // tests may unwrap (CONVENTIONS.md)

use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector3};
use oac_core::{
    rng_from_seed, Camera, Dtw, Intrinsics, MarkerSet, McapReader, McapWriter, StepPattern,
    StereoRig, Trajectory,
};
use rand_distr::{Distribution, Normal};

/// Minimum-jerk reach from `a` to `b` over `duration_s` (Flash & Hogan 1985).
fn min_jerk(a: Vector3<f64>, b: Vector3<f64>, duration_s: f64, t: f64) -> Vector3<f64> {
    let s = (t / duration_s).clamp(0.0, 1.0);
    a + (b - a) * (10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5))
}

/// A humanoid head 1.4 m above the floor, looking down 35° at a table ahead;
/// 9 cm baseline, 580 px focal length at 640×480, mild barrel distortion.
fn head_rig() -> StereoRig {
    let k = Intrinsics::new(580.0, 580.0, 320.0, 240.0)
        .unwrap()
        .with_distortion(-0.08, 0.01)
        .unwrap();
    // Camera axes in the world (z up, x forward): optical axis ≈ +x tilted down.
    let look = UnitQuaternion::face_towards(
        &Vector3::new(1.0, 0.0, -0.7), // forward and 35° down
        &Vector3::new(0.0, 0.0, -1.0), // camera y (image down) ≈ world down
    );
    let head = Isometry3::from_parts(Translation3::new(0.0, 0.0, 1.4), look);
    let cam =
        |x: f64| Camera::new(k, 640, 480, head * Isometry3::translation(x, 0.0, 0.0)).unwrap();
    StereoRig::new(cam(-0.045), cam(0.045)).unwrap()
}

#[test]
fn reach_is_reconstructed_within_the_stereo_error_budget() {
    let rig = head_rig();
    let fps = 30.0;
    let duration_s = 1.2;
    let start = Vector3::new(0.55, 0.35, 0.8); // on the table, to the left
    let goal = Vector3::new(1.0, -0.7, 0.85); // far right: leaves the image
    let sigma_px = 0.5;
    let noise = Normal::new(0.0, sigma_px).unwrap();
    let mut rng = rng_from_seed(2008);

    let n = (duration_s * fps) as usize + 1;
    let times: Vec<f64> = (0..n).map(|i| i as f64 / fps).collect();
    let mut markers = MarkerSet::new(vec!["hand".into()]).unwrap();
    let mut truth = Vec::new();
    let mut sq_err = 0.0;
    let mut seen = 0;
    for &t in &times {
        let p = Point3::from(min_jerk(start, goal, duration_s, t));
        truth.push([p.x, p.y, p.z]);
        let mut observe = |cam: &Camera| -> Option<Point2<f64>> {
            let q = cam.project(&p).ok()?;
            let q = Point2::new(q.x + noise.sample(&mut rng), q.y + noise.sample(&mut rng));
            cam.in_image(&q)
                .then(|| cam.ideal_from_observed(q).ok())
                .flatten()
        };
        let (l, r) = (observe(rig.left()), observe(rig.right()));
        let estimate = match (l, r) {
            (Some(l), Some(r)) => rig.triangulate_dlt(&l, &r).ok(),
            _ => None,
        };
        if let Some(e) = estimate {
            sq_err += (e - p).norm_squared();
            seen += 1;
        }
        markers.push_frame(t, &[estimate]).unwrap();
    }
    // The far end of the reach is outside the right camera's view.
    assert!(seen > n / 2 && seen < n, "seen {seen} of {n} frames");

    // Error budget: depth σ ≈ Z² σ_px √2 / (f b) at Z ≈ 1.1 m, lateral much smaller.
    let z = 1.15;
    let depth_sd = z * z * sigma_px * std::f64::consts::SQRT_2 / (580.0 * rig.baseline());
    let rmse = (sq_err / seen as f64).sqrt();
    eprintln!("seen {seen}/{n} frames, rmse {rmse:.4} m, depth budget {depth_sd:.4} m");
    assert!(
        rmse < 2.0 * depth_sd,
        "rmse {rmse} m vs. budget {depth_sd} m"
    );
    assert!(
        rmse > 0.2 * depth_sd,
        "rmse {rmse} m implausibly small for σ = {sigma_px} px"
    );

    // Through MCAP and back: identical, including the missing frames.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("reach.mcap");
    let truth_tr = Trajectory::from_samples(times.clone(), &truth).unwrap();
    let mut w = McapWriter::create(&path).unwrap();
    w.write_markers("/markers", &markers).unwrap();
    w.write_trajectory("/truth/hand", &truth_tr, Some(&["x", "y", "z"]))
        .unwrap();
    w.finish().unwrap();
    let r = McapReader::open(&path).unwrap();
    let back = r.read_markers("/markers").unwrap();
    assert_eq!(back, markers);
    assert_eq!(r.read_trajectory("/truth/hand").unwrap(), truth_tr);
    let track = back.track("hand").unwrap();
    assert_eq!(track.iter().filter(|p| p.is_some()).count(), seen);

    // The visible prefix, aligned with the truth by DTW, matches frame for frame
    // (noise is far smaller than the motion between frames in mid-reach).
    let visible = track.iter().take_while(|p| p.is_some()).count();
    let est: Vec<Point3<f64>> = track[..visible].iter().map(|p| p.unwrap()).collect();
    let mut dtw = Dtw::new(StepPattern::paper06());
    let path = dtw
        .align(visible, visible, |i, j| {
            (est[i] - Point3::new(truth[j][0], truth[j][1], truth[j][2])).norm()
        })
        .unwrap();
    let off_diagonal = path.path.iter().filter(|(i, j)| i != j).count();
    eprintln!(
        "DTW: {off_diagonal} of {} cells off the diagonal",
        path.path.len()
    );
    assert!(
        off_diagonal * 5 < path.path.len(),
        "{off_diagonal} of {} path cells off the diagonal",
        path.path.len()
    );

    // Velocities of the truth peak at 1.875 · distance / duration (minimum jerk).
    let v = truth_tr.velocities().unwrap();
    let peak = v
        .samples()
        .map(|s| Vector3::new(s[0], s[1], s[2]).norm())
        .fold(0.0, f64::max);
    let expected = 1.875 * (goal - start).norm() / duration_s;
    assert!(
        (peak - expected).abs() < 0.02 * expected,
        "peak {peak} vs {expected}"
    );
}
