//! The stereo image simulator: the person's colours fall in the pipeline's skin and
//! shirt intervals, the skin blobs triangulate to the model's hands and head, the
//! images do not depend on the thread count, and bad settings are errors.

#![allow(clippy::unwrap_used)]

use mocap_pf::blobs::{StereoBlobParams, StereoBlobTracker};
use mocap_pf::model::UpperBody;
use mocap_pf::motion::{scripted_motion, Placement, ScriptedMotion};
use mocap_pf::sim::{RoomParams, SimParams, Simulator};
use mocap_pf::{Error, Pipeline, PipelineParams, RgbImage};
use oac_core::rng::rng_from_seed;

fn setup(distractors: usize) -> (UpperBody, Vec<Vec<f64>>, Simulator) {
    let body = UpperBody::paper().unwrap();
    let place = Placement {
        pelvis: [2.4, 0.0, 0.93],
        yaw_rad: std::f64::consts::PI,
    };
    let qs = scripted_motion(
        &body,
        ScriptedMotion::Stand,
        &place,
        3,
        25.0,
        &mut rng_from_seed(5),
    )
    .unwrap();
    let room = RoomParams {
        wall_distance_m: 4.2,
        clutter: 4,
        skin_distractors: distractors,
        table_at_m: None,
    };
    let sim = Simulator::new(&body, SimParams::default(), room, 9).unwrap();
    (body, qs, sim)
}

#[test]
fn skin_blobs_of_a_rendered_pair_triangulate_to_the_hands_and_head() {
    let (body, qs, mut sim) = setup(0);
    let (mut l, mut r) = (RgbImage::default(), RgbImage::default());
    sim.render(&qs[0], 0, &mut l, &mut r).unwrap();
    assert_eq!((l.width(), l.height()), (320, 240));
    let mut pipes = [
        Pipeline::new(PipelineParams::default()).unwrap(),
        Pipeline::new(PipelineParams::default()).unwrap(),
    ];
    pipes[0].process(&l).unwrap();
    pipes[1].process(&r).unwrap();
    // The shirt is the largest foreground region; skin covers head and hands.
    assert!(pipes[0].foreground().count_nonzero() > 3000);
    assert!(pipes[0].skin().count_nonzero() > 400);
    let mut blobs = StereoBlobTracker::new(sim.rig().clone(), StereoBlobParams::default()).unwrap();
    let c = blobs
        .update_masks(
            pipes[0].skin().as_slice(),
            pipes[1].skin().as_slice(),
            320,
            240,
        )
        .unwrap();
    let mut ws = body.new_workspace();
    body.pose(&qs[0], &mut ws).unwrap();
    let truth = body.entities(&ws).unwrap();
    for i in 0..3 {
        let p = c[i].unwrap_or_else(|| panic!("entity {i} not found"));
        // Blob centroids are those of the visible skin, the model's points the centroids
        // of the shapes: a few centimetres apart across the view. Along it (x, depth)
        // one pixel of disparity is 16 cm at 2.2 m (f = 270 px, b = 11 cm), and the two
        // views see different parts of a hand.
        let d = p - truth[i];
        assert!(d.y.hypot(d.z) < 0.08, "entity {i}: {p} vs {}", truth[i]);
        assert!(d.x.abs() < 0.5, "entity {i}: {p} vs {}", truth[i]);
    }
}

#[test]
fn images_are_identical_for_any_thread_count_and_differ_by_frame_noise() {
    let (_, qs, _) = setup(1);
    let go = |threads: usize, frame: u64| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let (_, _, mut sim) = setup(1);
            let (mut l, mut r) = (RgbImage::default(), RgbImage::default());
            sim.render(&qs[0], frame, &mut l, &mut r).unwrap();
            (l, r)
        })
    };
    let a = go(1, 0);
    assert_eq!(a, go(2, 0));
    let b = go(2, 1);
    assert_ne!(a.0, b.0, "sensor noise must change from frame to frame");
    // The same scene without noise differs from the noisy one by a few levels only.
    let diff =
        a.0.as_slice()
            .iter()
            .zip(b.0.as_slice())
            .map(|(&x, &y)| (f64::from(x) - f64::from(y)).abs())
            .sum::<f64>()
            / a.0.as_slice().len() as f64;
    assert!(diff > 0.5 && diff < 5.0, "mean difference {diff}");
}

#[test]
fn bad_settings_are_errors() {
    let body = UpperBody::paper().unwrap();
    let room = RoomParams {
        wall_distance_m: 4.0,
        clutter: 0,
        skin_distractors: 0,
        table_at_m: None,
    };
    let bad = |p: SimParams| Simulator::new(&body, p, room, 1).err();
    assert!(matches!(
        bad(SimParams {
            width: 0,
            ..SimParams::default()
        }),
        Some(Error::Degenerate { .. })
    ));
    assert!(matches!(
        bad(SimParams {
            focal_px: -1.0,
            ..SimParams::default()
        }),
        Some(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        bad(SimParams {
            ambient: 2.0,
            ..SimParams::default()
        }),
        Some(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        bad(SimParams {
            light_towards: [0.0; 3],
            ..SimParams::default()
        }),
        Some(Error::Degenerate { .. })
    ));
}
