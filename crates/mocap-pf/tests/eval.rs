//! The paper-04 protocol on a short sequence: it runs end to end from an automatic
//! initialisation, reports finite errors and timings, and initialises on the standing
//! person.

#![allow(clippy::unwrap_used)]

use mocap_pf::eval::{run_sequence, sequences, EvalConfig, SEED};
use mocap_pf::UpperBody;
use oac_core::rng::item_seed;

#[test]
fn the_standing_sequence_initialises_and_tracks_the_hands_and_head() {
    let mut config = EvalConfig::new(true);
    config.frames = 30;
    config.filter.particles = 300;
    let body = UpperBody::paper().unwrap();
    let specs = sequences();
    assert_eq!(specs.len(), 8);
    let init = &specs[0];
    assert_eq!(init.name, "init");
    let s = run_sequence(&body, init, &config, &config.filter, item_seed(SEED, 0)).unwrap();
    assert_eq!(s.frames, 30);
    assert_eq!(s.entity_errors_m.len(), 30);
    assert!(s.observed.iter().filter(|o| o.iter().all(|&b| b)).count() >= 25);
    let init_frames = s.init_frames.expect("the standing person is found");
    assert!(init_frames < 25, "initialised after {init_frames} frames");
    let (mean, median, p95) = s.hand_error_summary();
    assert!(median <= p95 && mean.is_finite());
    assert!(median < 0.10, "hand error median {median} m");
    assert!(s.head_error_median() < 0.06);
    assert!(s.timings.frames == 30 && s.timings.per_frame_s() > 0.0);
}
