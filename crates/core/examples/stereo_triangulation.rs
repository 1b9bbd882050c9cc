//! Triangulation accuracy of a humanoid-head stereo rig under pixel noise.
//!
//! A 9 cm baseline rig with slightly verged cameras (like the heads in papers 04 and
//! 06) observes points 0.5-2 m away; Gaussian noise of σ pixels is added to both
//! images; DLT and midpoint triangulation are compared. Depth error grows roughly
//! as Z² σ / (f b), which the printout shows.
//!
//! `cargo run -p oac-core --example stereo_triangulation`

use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion};
use oac_core::{rng_from_seed, Camera, Intrinsics, StereoRig};
use rand::RngExt;
use rand_distr::{Distribution, Normal};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let k = Intrinsics::new(580.0, 580.0, 320.0, 240.0)?.with_distortion(-0.05, 0.0)?;
    let verge = 0.03; // rad, each camera turned towards the middle
    let left = Camera::new(
        k,
        640,
        480,
        Isometry3::from_parts(
            Translation3::new(-0.045, 0.0, 0.0),
            UnitQuaternion::from_euler_angles(0.0, verge, 0.0),
        ),
    )?;
    let right = Camera::new(
        k,
        640,
        480,
        Isometry3::from_parts(
            Translation3::new(0.045, 0.0, 0.0),
            UnitQuaternion::from_euler_angles(0.0, -verge, 0.0),
        ),
    )?;
    let rig = StereoRig::new(left, right)?;
    println!(
        "baseline {:.3} m\nF =\n{}",
        rig.baseline(),
        rig.fundamental()
    );

    let mut rng = rng_from_seed(1);
    println!("depth_m  sigma_px  dlt_rmse_mm  midpoint_rmse_mm  predicted_depth_sd_mm");
    for depth in [0.5, 1.0, 2.0] {
        for sigma in [0.0f64, 0.5, 1.0] {
            let noise = Normal::new(0.0, sigma)?;
            let (mut se_dlt, mut se_mid, mut n) = (0.0, 0.0, 0);
            for _ in 0..2000 {
                let p = Point3::new(
                    rng.random_range(-0.2..0.2),
                    rng.random_range(-0.15..0.15),
                    depth,
                );
                // Observed pixels (with distortion) plus noise, then undistorted.
                let mut obs = |cam: &Camera| -> Result<Point2<f64>, oac_core::Error> {
                    let q = cam.project(&p)?;
                    let q = Point2::new(q.x + noise.sample(&mut rng), q.y + noise.sample(&mut rng));
                    cam.ideal_from_observed(q)
                };
                let (ql, qr) = (obs(rig.left())?, obs(rig.right())?);
                if let (Ok(a), Ok(b)) = (
                    rig.triangulate_dlt(&ql, &qr),
                    rig.triangulate_midpoint(&ql, &qr),
                ) {
                    se_dlt += (a - p).norm_squared();
                    se_mid += (b - p).norm_squared();
                    n += 1;
                }
            }
            let predicted =
                depth * depth * sigma * std::f64::consts::SQRT_2 / (580.0 * rig.baseline());
            println!(
                "{depth:7.1}  {sigma:8.1}  {:11.3}  {:16.3}  {:21.3}",
                1e3 * (se_dlt / n as f64).sqrt(),
                1e3 * (se_mid / n as f64).sqrt(),
                1e3 * predicted
            );
        }
    }
    Ok(())
}
