//! The paper-06 protocol end to end on short sequences: every sequence is evaluated for
//! both methods, rates are fractions, errors are plausible, bad settings are errors.

#![allow(clippy::unwrap_used)]

use contour_dtw::eval::{prepare, run, true_partners, true_start_pair, EvalConfig, SEED};
use contour_dtw::sim::{Generator, GeneratorParams, SequenceKind};
use contour_dtw::Error;

#[test]
fn short_protocol_runs_for_every_sequence_and_method() {
    let mut config = EvalConfig::new(true);
    config.generator.frames = 4;
    let out = run(&config).unwrap();
    assert_eq!(out.sequences.len(), SequenceKind::ALL.len());
    for s in &out.sequences {
        assert_eq!(s.frames + s.skipped, 4);
        for m in [&s.dtw, &s.icp] {
            assert_eq!(m.frames, s.frames);
            assert!(m.matchable > 0 && m.correct <= m.matchable);
            let rate = m.match_rate();
            assert!(rate > 0.3 && rate <= 1.0, "{:?}: {rate}", s.kind);
            let (mean, median, p90) = m.fingertip_summary().unwrap();
            assert!(
                median <= p90 && mean > 0.0 && mean < 0.3,
                "{:?}: {mean}",
                s.kind
            );
        }
        assert!(!s.reconstruction.truth.is_empty());
        let d = &s.dtw_diagnosis;
        assert_eq!(d.frames, s.frames);
        assert_eq!(d.matchable, s.dtw.matchable);
        assert!(d.true_start_match_rate() > 0.3 && d.true_start_match_rate() <= 1.0);
    }
    assert!(out.dtw_distance_us_1000 > 0.0);
}

#[test]
fn bad_settings_are_errors() {
    let mut config = EvalConfig::new(true);
    config.contour_points = 2;
    assert!(matches!(run(&config), Err(Error::InvalidParameter { .. })));
    let mut config = EvalConfig::new(true);
    config.match_tolerance_m = f64::NAN;
    assert!(matches!(run(&config), Err(Error::InvalidParameter { .. })));
}

#[test]
fn prepared_contours_keep_their_ground_truth_and_the_true_start_pair_is_correct() {
    let params = GeneratorParams {
        frames: 3,
        ..GeneratorParams::default()
    };
    let mut generator = Generator::new(params).unwrap();
    let seq = generator.sequence(SequenceKind::Waving, SEED).unwrap();
    let frame = &seq.frames[1];
    let left = prepare(&frame.left, 200).unwrap();
    let right = prepare(&frame.right, 200).unwrap();
    assert_eq!(left.contour.len(), 200);
    assert_eq!((left.truth.len(), left.link.len()), (200, 200));
    // Every resampled point's truth is one of the source pixels' (the nearest one).
    for (p, (q, link)) in left
        .contour
        .points()
        .iter()
        .zip(left.truth.iter().zip(&left.link))
    {
        let k = frame
            .left
            .world
            .iter()
            .position(|w| w == q)
            .expect("truth from a source pixel");
        assert_eq!(frame.left.link[k], *link);
        let d = (frame.left.points[k] - p).norm();
        assert!(d < 2.5, "{p} is {d} px from pixel {k}");
    }
    // Waving shows the whole hand in both views: nearly every point has a partner.
    let partners = true_partners(&left, &right, 0.01);
    let share = partners.iter().filter(|&&p| p).count() as f64 / 200.0;
    assert!(share > 0.9, "{share}");
    let (i, j) = true_start_pair(&left, &right);
    assert!((left.truth[i] - right.truth[j]).norm() < 0.003);
    // A ground truth that does not cover every pixel is an error.
    let mut broken = frame.left.clone();
    broken.link.pop();
    assert!(matches!(
        prepare(&broken, 200),
        Err(Error::DimensionMismatch { .. })
    ));
}
