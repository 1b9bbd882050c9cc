//! The synthetic depth sensor: point count, points on the surface without noise, and
//! the noise's standard deviations.

#![allow(clippy::unwrap_used)]

use gepf::{DepthFrame, DepthParams, DepthSensor, Error};
use nalgebra::{Isometry3, Point3};
use rand::SeedableRng;
use robot_model::{Model, State};

/// A 2 m × 2 m × 0.1 m slab on a floating base, 2 m in front of the origin along +x:
/// its front face is the plane x = 1.95 m.
fn slab() -> (Model, State) {
    let model = Model::from_urdf_str(
        r#"<robot name="slab">
  <link name="world"/>
  <link name="slab"><collision><geometry><box size="0.1 2 2"/></geometry></collision></link>
  <joint name="base" type="floating"><parent link="world"/><child link="slab"/></joint>
</robot>"#,
    )
    .unwrap();
    let mut q = model.neutral_configuration();
    q[0] = 2.0;
    let mut state = model.new_state();
    model.forward(&q, &mut state).unwrap();
    (model, state)
}

fn camera() -> Isometry3<f64> {
    DepthSensor::look_at(Point3::origin(), Point3::new(1.0, 0.0, 0.0)).unwrap()
}

#[test]
fn subsampling_keeps_about_the_target_and_noise_free_points_lie_on_the_surface() {
    let (model, state) = slab();
    // f = 200 px: the 200 × 200 image sees ±0.975 m at 1.95 m, all of it slab.
    let params = DepthParams {
        width: 200,
        height: 200,
        focal_px: 200.0,
        target_points: 5000,
        depth_sigma_m: 0.0,
        lateral_sigma_m: 0.0,
    };
    let slab_link = model.link_index("slab").unwrap();
    let mut sensor = DepthSensor::new(model, params, camera()).unwrap();
    let mut frame = DepthFrame::default();
    sensor
        .capture(
            &state,
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(4),
            &mut frame,
        )
        .unwrap();
    assert_eq!(frame.body_pixels, 40_000);
    // Each pixel kept with p = 1/8: Binomial(40 000, 1/8), σ = 66; within 4σ of 5000.
    let n = frame.points.len() as f64;
    assert!((n - 5000.0).abs() < 270.0, "{n} points");
    assert!(
        frame.links.iter().all(|&l| l == slab_link),
        "every point on the slab link"
    );
    for p in &frame.points {
        assert!((p.x - 1.95).abs() < 1e-9, "{p}");
    }
    assert!(matches!(
        DepthSensor::new(
            slab().0,
            DepthParams {
                target_points: 0,
                ..DepthParams::default()
            },
            camera()
        ),
        Err(Error::InvalidParameter { .. })
    ));
}

#[test]
fn noise_has_the_configured_depth_and_lateral_sigma() {
    // A one-pixel camera: its ray hits the slab at (1.95, 0, 0), which every capture
    // keeps; 4000 captures sample the noise. Camera frame: x = −world y, y = −world z,
    // z = world x.
    let (model, state) = slab();
    let params = DepthParams {
        width: 1,
        height: 1,
        focal_px: 100.0,
        target_points: 1,
        depth_sigma_m: 0.15,
        lateral_sigma_m: 0.01,
    };
    let mut sensor = DepthSensor::new(model, params, camera()).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let mut frame = DepthFrame::default();
    let (mut xs, mut ys, mut zs) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..4000 {
        sensor.capture(&state, &mut rng, &mut frame).unwrap();
        assert_eq!(frame.points.len(), 1);
        let p = frame.points[0];
        xs.push(-p.y);
        ys.push(-p.z);
        zs.push(p.x);
    }
    let stats = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
        (m, s)
    };
    // The sample σ of 4000 normal draws has a relative standard error of 1.1 %; the
    // mean a standard error of σ/63. Allow 4 standard errors.
    let ((mx, sx), (my, sy), (mz, sz)) = (stats(&xs), stats(&ys), stats(&zs));
    assert!((sz - 0.15).abs() < 0.15 * 0.045, "depth σ {sz}");
    assert!((sx - 0.01).abs() < 0.01 * 0.045, "lateral σ x {sx}");
    assert!((sy - 0.01).abs() < 0.01 * 0.045, "lateral σ y {sy}");
    assert!((mz - 1.95).abs() < 4.0 * 0.15 / 63.0, "mean depth {mz}");
    assert!(mx.abs() < 4.0 * 0.01 / 63.0 && my.abs() < 4.0 * 0.01 / 63.0);
}
