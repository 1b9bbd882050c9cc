//! The demo's scripted scene: frame bookkeeping, continuity, placement facing the
//! cameras, the pointing hand's stop relative to the pointed-at table point,
//! determinism and bad input.

#![allow(clippy::unwrap_used)]

use oac_demo::{Error, PointingEvent, Scene, SceneParams};
use phmm::dataset::{Generator, GeneratorParams};

fn generator() -> Generator {
    Generator::new(oac_demo::generator_params()).unwrap()
}

fn events() -> Vec<PointingEvent> {
    vec![
        PointingEvent {
            table_uv: [0.2, 0.8],
            seed: 1,
        },
        PointingEvent {
            table_uv: [0.8, 0.3],
            seed: 2,
        },
        PointingEvent {
            table_uv: [0.5, 0.5],
            seed: 3,
        },
    ]
}

#[test]
fn frames_events_and_continuity() {
    let g = generator();
    let params = SceneParams::default();
    let scene = Scene::build(&g, &events(), &params, 9).unwrap();
    assert_eq!(scene.events.len(), 3);
    // Lead-in 3 s = 75 frames before the first movement.
    assert_eq!(scene.events[0].start_frame, 75);
    let mut last_end = 0;
    for (i, e) in scene.events.iter().enumerate() {
        assert!(e.start_frame < e.rest_frame && e.rest_frame < e.hold_end_frame);
        assert!(e.hold_end_frame < e.end_frame && e.end_frame < scene.len());
        if i > 0 {
            // 2.5 s of idle between movements.
            assert_eq!(e.start_frame, last_end + 1 + 63);
        }
        last_end = e.end_frame;
        assert!(!scene.is_idle(e.rest_frame));
    }
    assert_eq!(scene.len(), last_end + 1 + 38);
    assert!(scene.is_idle(0) && scene.is_idle(scene.len() - 1));
    // Continuous: within the movements no joint moves more than 0.6 rad between
    // frames (phmm's elbow lift peaks at ≈ 12 rad/s, 0.47 rad per frame at 25 Hz); in
    // the idle parts, and at their junctions with the movements, no more than 0.05 rad;
    // the base never more than 1 cm.
    let m = g.model();
    let step =
        |k: usize, j: usize| (scene.configurations[k + 1][j] - scene.configurations[k][j]).abs();
    for k in 0..scene.len() - 1 {
        m.check_limits(&scene.configurations[k + 1]).unwrap();
        let idle = scene.is_idle(k) && scene.is_idle(k + 1);
        for j in 0..m.dof() {
            let bound = match (j < 3, idle) {
                (true, _) => 0.01,
                (false, true) => 0.05,
                (false, false) => 0.6,
            };
            assert!(step(k, j) < bound, "DOF {j} at frame {k}: {}", step(k, j));
        }
    }
    for e in &scene.events {
        for k in [e.start_frame - 1, e.end_frame] {
            for j in 3..m.dof() {
                assert!(
                    step(k, j) < 0.05,
                    "junction at {k}, DOF {j}: {}",
                    step(k, j)
                );
            }
        }
    }
}

#[test]
fn the_person_faces_the_cameras_and_points_at_the_table() {
    let g = generator();
    let scene = Scene::build(&g, &events(), &SceneParams::default(), 9).unwrap();
    let m = g.model();
    let mut state = m.new_state();
    let base: Vec<usize> = ["base_tx", "base_ty", "base_tz", "base_rz"]
        .iter()
        .map(|n| m.dof_index(n).unwrap())
        .collect();
    let tip = m.point_index("r_index_tip").unwrap();
    let head = m.point_index("head").unwrap();
    for e in &scene.events {
        // The pointed-at point lies on the table top between the cameras (x = 0) and
        // the person (x = 2.5 m): mocap-pf's table spans x = 1.55..2.25 m.
        let p = e.table_point;
        assert!(p.x > 1.55 && p.x < 2.25, "{p}");
        assert!(p.y.abs() < 0.6 && (p.z - 0.74).abs() < 1e-9, "{p}");
        let q = &scene.configurations[e.rest_frame];
        m.forward(q, &mut state).unwrap();
        // The pelvis 2.5 m in front of the cameras at the seat's height, facing them
        // (yaw π, turned by at most the trunk's ±0.3 × bearing).
        assert!((q[base[0]] - 2.5).abs() < 1e-9 && q[base[1]].abs() < 1e-9);
        assert!((q[base[2]] - 0.57).abs() < 1e-9);
        let yaw = q[base[3]].rem_euclid(std::f64::consts::TAU);
        assert!((yaw - std::f64::consts::PI).abs() < 0.5, "yaw {yaw}");
        // The fingertip stops short of the table point, on the way from the eye
        // (phmm: 15 cm along the eye ray, scattered by ≈ 2 cm).
        let f = m.point_position(&state, tip).unwrap();
        let eye = m.point_position(&state, head).unwrap();
        let d = (f - p).norm();
        assert!(d > 0.08 && d < 0.25, "fingertip {d} m from the table point");
        let along = (f - p).normalize().dot(&(eye - p).normalize());
        assert!(along > 0.9, "fingertip off the eye ray: cos {along}");
    }
}

#[test]
fn deterministic_and_bad_input() {
    let g = generator();
    let params = SceneParams::default();
    let a = Scene::build(&g, &events(), &params, 4).unwrap();
    let b = Scene::build(&g, &events(), &params, 4).unwrap();
    assert_eq!(a, b);
    let c = Scene::build(&g, &events(), &params, 5).unwrap();
    assert_ne!(a.configurations, c.configurations);
    assert!(matches!(
        Scene::build(&g, &[], &params, 4),
        Err(Error::Empty { .. })
    ));
    let slow = Generator::new(GeneratorParams {
        rate_hz: 60.0,
        ..GeneratorParams::default()
    })
    .unwrap();
    assert!(matches!(
        Scene::build(&slow, &events(), &params, 4),
        Err(Error::InvalidParameter { .. })
    ));
    let bad = SceneParams {
        idle_s: f64::NAN,
        ..params
    };
    assert!(matches!(
        Scene::build(&g, &events(), &bad, 4),
        Err(Error::InvalidParameter { .. })
    ));
    let outside = [PointingEvent {
        table_uv: [1.5, 0.5],
        seed: 1,
    }];
    assert!(Scene::build(&g, &outside, &params, 4).is_err());
}
