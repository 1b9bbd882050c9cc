//! The online tracker (`mocap_pf::online`): fed the rendered stereo pairs of a
//! sequence frame by frame, it gives exactly the estimates of the evaluation's
//! prepared-sequence path (`eval::prepare_sequence` + `eval::track_prepared`), which
//! shares its per-frame step; images of the wrong size are an error.

#![allow(clippy::unwrap_used)]

use mocap_pf::eval::{prepare_sequence, sequences, track_prepared, EvalConfig};
use mocap_pf::sim::Simulator;
use mocap_pf::{OnlineTracker, RgbImage, UpperBody};
use nalgebra::Point3;
use oac_core::rng::item_seed;

#[test]
fn online_tracking_equals_the_prepared_path() {
    let body = UpperBody::paper().unwrap();
    let spec = sequences()
        .into_iter()
        .find(|s| s.name == "waving")
        .unwrap();
    let mut config = EvalConfig::new(true);
    config.frames = 6;
    config.filter.particles = 150;
    let seed = 17;
    let seq = prepare_sequence(&body, &spec, &config, seed, false).unwrap();
    let prepared = track_prepared(&body, &seq, &config, &config.filter, seed).unwrap();
    // The same images, rendered again frame by frame (prepare_sequence's simulator
    // seed), into the online tracker with the same prior and filter seed.
    let mut sim = Simulator::new(&body, config.sim.clone(), spec.room, item_seed(seed, 2)).unwrap();
    let mut params = config.filter.clone();
    let p = spec.placement.pelvis;
    params.prior.base_centre = Point3::new(p[0], p[1], p[2]);
    let mut tracker = OnlineTracker::new(
        body.clone(),
        sim.rig().clone(),
        params,
        config.blobs,
        config.blob_feedback,
        item_seed(seed, 3),
    )
    .unwrap();
    let (mut left, mut right) = (RgbImage::default(), RgbImage::default());
    for (k, frame) in seq.frames.iter().enumerate() {
        sim.render(&frame.truth, k as u64, &mut left, &mut right)
            .unwrap();
        let out = tracker.track(&left, &right).unwrap();
        assert_eq!(out.estimate.mean, prepared.estimates[k], "frame {k}");
        assert_eq!(out.blobs, prepared.blobs[k], "frame {k}");
    }
    // An image of another size.
    let small = RgbImage::new(10, 10, vec![0; 300]).unwrap();
    assert!(tracker.track(&small, &right).is_err());
}
