//! Helpers shared by the likelihood and projective-association tests: a standing
//! pose 2.5 m in front of a depth camera at 1.2 m, the sensor, one capture.

#![allow(clippy::unwrap_used, dead_code)]

use gepf::{ArticulatedBody, DepthFrame, DepthParams, DepthSensor};
use nalgebra::Point3;
use rand::SeedableRng;

/// The full body standing 2.5 m in front of the camera, facing it, with the named
/// joints set.
pub fn pose(body: &ArticulatedBody, joints: &[(&str, f64)]) -> Vec<f64> {
    let m = body.model();
    let mut q = m.neutral_configuration();
    let [tx, _, tz, rz, _, _] = body.base_dofs();
    q[tx] = 2.5;
    q[tz] = 0.95;
    q[rz] = std::f64::consts::PI;
    for (name, v) in joints {
        q[m.dof_index(name).unwrap()] = *v;
    }
    q
}

/// A sensor at (0, 0, 1.2) m looking at (2.5, 0, 0.9) m with ≈ 5 000 points.
pub fn sensor(body: &ArticulatedBody, depth_sigma_m: f64, lateral_sigma_m: f64) -> DepthSensor {
    let camera =
        DepthSensor::look_at(Point3::new(0.0, 0.0, 1.2), Point3::new(2.5, 0.0, 0.9)).unwrap();
    DepthSensor::new(
        body.model().clone(),
        DepthParams {
            target_points: 5000,
            depth_sigma_m,
            lateral_sigma_m,
            ..DepthParams::default()
        },
        camera,
    )
    .unwrap()
}

/// One frame of `sensor` seeing `q`, drawn from `seed`.
pub fn capture(
    body: &ArticulatedBody,
    sensor: &mut DepthSensor,
    q: &[f64],
    seed: u64,
) -> DepthFrame {
    let mut state = body.model().new_state();
    body.model().forward(q, &mut state).unwrap();
    let mut frame = DepthFrame::default();
    sensor
        .capture(
            &state,
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(seed),
            &mut frame,
        )
        .unwrap();
    frame
}
