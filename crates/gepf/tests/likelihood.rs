//! The depth-map likelihood (`gepf::likelihood`): a hand-computed cost on a rendered
//! pose, the truth preferred over a wrong arm pose on noisy data, its use in the GEPF
//! (thread independence) and bad input.

#![allow(clippy::unwrap_used)]

mod common;

use common::{capture, sensor};

use gepf::{
    ArticulatedBody, CellObservation, DepthLikelihood, DepthLikelihoodParams, Error, Gepf,
    GepfParams,
};
use nalgebra::Point3;

fn pose(body: &ArticulatedBody) -> Vec<f64> {
    common::pose(body, &[("r_shoulder_abd", 0.6), ("r_elbow_flex", 0.9)])
}

/// Known answer by construction: one point on the ray through the centre of every
/// body cell, at the rendered depth, costs nothing; then moving one point's depth by
/// δ costs δ² / 2σ², dropping one costs `mismatch`, and one in a background cell costs
/// `mismatch`.
#[test]
fn cost_of_hand_made_observations() {
    let body = ArticulatedBody::full_body().unwrap();
    let q = pose(&body);
    let s = sensor(&body, 0.0, 0.0);
    let params = DepthLikelihoodParams {
        downsample: 8,
        depth_sigma_m: 0.05,
        mismatch: 3.0,
        depth_cap: 100.0,
        temperature: 2.0,
    };
    let l = DepthLikelihood::new(body.model(), s.camera(), params).unwrap();
    let cam = l.coarse_camera().clone();
    assert_eq!((cam.width(), cam.height()), (64, 64));
    // Render the pose with the same renderer to find the body cells and depths.
    let scene = robot_model::Scene::new(body.model().clone()).unwrap();
    let mut renderer = robot_model::Renderer::new(&scene);
    let mut buffers = robot_model::ViewBuffers::new();
    let mut state = body.model().new_state();
    body.model().forward(&q, &mut state).unwrap();
    renderer.render(&scene, &state, &cam, &mut buffers).unwrap();
    let w = cam.width() as usize;
    let mut points = Vec::new();
    let mut background = None;
    for (i, (&label, &depth)) in buffers.label().iter().zip(buffers.depth_m()).enumerate() {
        let px = nalgebra::Point2::new((i % w) as f64, (i / w) as f64);
        if label == robot_model::render::LABEL_BODY {
            points.push(cam.back_project(px, depth).unwrap());
        } else if background.is_none() {
            background = Some(cam.back_project(px, 3.0).unwrap());
        }
    }
    assert!(points.len() > 100, "{} body cells", points.len());
    let mut obs = CellObservation::default();
    let mut scratch = l.scratch();
    let mut cost = |pts: &[Point3<f64>]| {
        l.observe(pts, &mut obs);
        l.cost(&q, &obs, &mut scratch).unwrap()
    };
    assert!(cost(&points).abs() < 1e-9);
    // Depth moved by δ = 4 cm along the ray: δ² / (2 σ²) = 0.0016 / 0.005 = 0.32.
    let mut moved = points.clone();
    let c = cam.centre();
    moved[10] = c + (moved[10] - c) * (1.0 + 0.04 / cam.camera_from_world(&moved[10]).unwrap().z);
    assert!((cost(&moved) - 0.32).abs() < 1e-9, "{}", cost(&moved));
    // One body cell without a point, one background cell with one.
    assert!((cost(&points[1..]) - 3.0).abs() < 1e-9);
    let mut extra = points.clone();
    extra.push(background.unwrap());
    assert!((cost(&extra) - 3.0).abs() < 1e-9);
    // Two points in a cell, one exact and one 4 cm deeper: their mean depth counts,
    // with weight n = 2.
    let mut two = points.clone();
    two.push(moved[10]);
    // Mean depth off by 2 cm, n = 2: 2 · 0.0004 / 0.005 = 0.16.
    assert!((cost(&two) - 0.16).abs() < 1e-9, "{}", cost(&two));
    // log weight = −cost / temperature.
    l.observe(&moved, &mut obs);
    assert!((l.log_weight(&q, &obs, &mut scratch).unwrap() + 0.16).abs() < 1e-9);
}

/// On the §5 noise (15 cm in depth, 1 cm laterally) the likelihood prefers the true
/// pose to the arm moved by 15° in any of its joints.
#[test]
fn truth_beats_a_wrong_arm_on_noisy_data() {
    let body = ArticulatedBody::full_body().unwrap();
    let q = pose(&body);
    let mut s = sensor(&body, 0.15, 0.01);
    let frame = capture(&body, &mut s, &q, 4);
    let l =
        DepthLikelihood::new(body.model(), s.camera(), DepthLikelihoodParams::default()).unwrap();
    let mut obs = CellObservation::default();
    l.observe(&frame.points, &mut obs);
    let mut scratch = l.scratch();
    let truth = l.cost(&q, &obs, &mut scratch).unwrap();
    for name in [
        "r_shoulder_flex",
        "r_shoulder_abd",
        "r_shoulder_rot",
        "r_elbow_flex",
    ] {
        for sign in [-1.0, 1.0] {
            let mut wrong = q.clone();
            wrong[body.model().dof_index(name).unwrap()] += sign * 15f64.to_radians();
            let c = l.cost(&wrong, &obs, &mut scratch).unwrap();
            assert!(c > truth + 1.0, "{name} {sign}: {c} vs truth {truth}");
        }
    }
}

#[test]
fn the_filter_with_the_depth_likelihood_does_not_depend_on_the_thread_count() {
    let body = ArticulatedBody::full_body().unwrap();
    let q = pose(&body);
    let mut s = sensor(&body, 0.05, 0.005);
    let frames: Vec<_> = (0..3).map(|k| capture(&body, &mut s, &q, k)).collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let params = GepfParams {
                particles: 6,
                ..GepfParams::default()
            };
            let mut pf = Gepf::new(body.clone(), params, &q, 5).unwrap();
            let l = DepthLikelihood::new(
                body.model(),
                s.camera(),
                DepthLikelihoodParams {
                    depth_sigma_m: 0.05,
                    ..DepthLikelihoodParams::default()
                },
            )
            .unwrap();
            pf.set_likelihood(Some(l)).unwrap();
            frames
                .iter()
                .map(|f| pf.step(&f.points).unwrap())
                .collect::<Vec<_>>()
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn bad_input_is_an_error() {
    let body = ArticulatedBody::full_body().unwrap();
    let s = sensor(&body, 0.0, 0.0);
    for params in [
        DepthLikelihoodParams {
            downsample: 0,
            ..DepthLikelihoodParams::default()
        },
        DepthLikelihoodParams {
            depth_sigma_m: 0.0,
            ..DepthLikelihoodParams::default()
        },
        DepthLikelihoodParams {
            temperature: f64::NAN,
            ..DepthLikelihoodParams::default()
        },
        DepthLikelihoodParams {
            mismatch: -1.0,
            ..DepthLikelihoodParams::default()
        },
    ] {
        assert!(matches!(
            DepthLikelihood::new(body.model(), s.camera(), params),
            Err(Error::InvalidParameter { .. })
        ));
    }
    let l =
        DepthLikelihood::new(body.model(), s.camera(), DepthLikelihoodParams::default()).unwrap();
    // An observation binned for another image.
    let other = DepthLikelihood::new(
        body.model(),
        s.camera(),
        DepthLikelihoodParams {
            downsample: 2,
            ..DepthLikelihoodParams::default()
        },
    )
    .unwrap();
    let mut obs = CellObservation::default();
    other.observe(&[Point3::new(2.5, 0.0, 1.0)], &mut obs);
    let q = pose(&body);
    assert!(matches!(
        l.cost(&q, &obs, &mut l.scratch()),
        Err(Error::DimensionMismatch { .. })
    ));
    // A configuration of the wrong length.
    l.observe(&[Point3::new(2.5, 0.0, 1.0)], &mut obs);
    assert!(l.cost(&q[1..], &obs, &mut l.scratch()).is_err());
    // A likelihood of another model in the filter.
    let upper = ArticulatedBody::upper_body().unwrap();
    let lu =
        DepthLikelihood::new(upper.model(), s.camera(), DepthLikelihoodParams::default()).unwrap();
    let mut pf = Gepf::new(body.clone(), GepfParams::default(), &q, 1).unwrap();
    assert!(matches!(
        pf.set_likelihood(Some(lu)),
        Err(Error::Model { .. })
    ));
}
