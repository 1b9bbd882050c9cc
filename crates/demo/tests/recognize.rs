//! Step 3 of the demo (first version): the PHMM of the last part of pointing, its
//! parameter recovery on motion-capture windows, the run logic of the detector, and
//! bad input.

#![allow(clippy::unwrap_used)]

use oac_demo::{
    generator_params, Detection, Detector, Error, PointingRecognizer, PositionRule,
    RecognizerParams, SceneParams, WindowScore,
};
use phmm::dataset::{Action, Generator};
use phmm::recognize::Recognition;

fn recognizer() -> (Generator, PointingRecognizer) {
    let g = Generator::new(generator_params()).unwrap();
    let r = PointingRecognizer::train(&g, &SceneParams::default(), &RecognizerParams::default(), 5)
        .unwrap();
    (g, r)
}

/// A new movement between the raster positions, seen by motion capture (its elbow and
/// wrist markers, [`oac_demo::point_track`]): the window ending two frames into the
/// hold recovers the pointed-at position to a few cm (measured: 3.6 cm mean over these
/// four; 2.8 cm with the palm; paper 02: 2 cm on full movements of all seven markers).
#[test]
fn the_parameter_of_a_motion_capture_window_is_recovered() {
    let (g, r) = recognizer();
    let place = r.world_from_person();
    let mut errors = Vec::new();
    for (i, uv) in [[0.25, 0.75], [0.7, 0.3], [0.5, 0.5], [0.9, 0.9]]
        .iter()
        .enumerate()
    {
        let rec = g.record(Action::Pointing, *uv, 1000 + i as u64).unwrap();
        let (e, wr) = (
            rec.marker_track("r_elbow").unwrap(),
            oac_demo::point_track(&g, &rec, r.params().hand.point_name()).unwrap(),
        );
        let end = (rec.hold_s[0] * rec.rate_hz).round() as usize + 2;
        let window: Vec<[f64; 6]> = (end + 1 - r.history()..=end)
            .map(|t| {
                let (a, b) = (place * e[t], place * wr[t]);
                [a.x, a.y, a.z, b.x, b.y, b.z]
            })
            .collect();
        let got = r.recognise(&window).unwrap().recognition;
        let truth = place * nalgebra::Point3::from(nalgebra::Vector3::from(rec.table_point));
        errors.push((r.table_point(got.u, got.v) - truth).norm());
        // The likelihood the recognition maximises, at its estimate and elsewhere.
        let at = |u: f64, v: f64| r.log_likelihood_at(&window, u, v).unwrap();
        let best = at(got.u.clamp(0.0, 1.0), got.v.clamp(0.0, 1.0));
        if (0.0..=1.0).contains(&got.u) && (0.0..=1.0).contains(&got.v) {
            assert!(
                (best - got.log_likelihood).abs() < 1e-6 * got.log_likelihood.abs().max(1.0),
                "{best} vs {} at {:?}",
                got.log_likelihood,
                (got.u, got.v)
            );
        }
        let corners = [at(0.0, 0.0), at(1.0, 0.0), at(0.0, 1.0), at(1.0, 1.0)];
        assert!(corners.iter().all(|&l| l < best), "{corners:?} vs {best}");
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!(mean < 0.06, "mean position error {mean} m: {errors:?}");
}

#[test]
fn detections_are_reported_when_the_ratio_settles_then_the_detector_rests() {
    let (g, r) = recognizer();
    let p = *r.params();
    let w = p.window as f64;
    let at = |ratio_per_frame: f64, u: f64| {
        Some(WindowScore {
            recognition: Recognition {
                u,
                v: 0.5,
                log_likelihood: ratio_per_frame * w - 7.0,
                evaluations: 1,
            },
            idle_log_likelihood: -7.0,
        })
    };
    let t = p.threshold;
    assert_eq!((p.settle_frames, p.refractory_frames), (3, 60));
    let mut scores = vec![None, at(t - 1.0, 0.1)];
    // Frames 2–6: a run whose best is frame 3; three frames without a better one
    // report it at frame 6.
    scores.extend([
        at(t + 1.0, 0.2),
        at(t + 3.0, 0.3),
        at(t + 2.0, 0.4),
        at(t + 2.5, 0.4),
        at(t + 1.0, 0.4),
    ]);
    // Frames 7–9: still above, then a new run at 12 inside the refractory time.
    scores.extend([at(t + 9.0, 0.9), at(t - 1.0, 0.9), at(t - 1.0, 0.9)]);
    scores.extend([at(t - 1.0, 0.9), at(t - 1.0, 0.9), at(t + 9.0, 0.9)]);
    // Below until the refractory time (66) has passed; a short run at 70–71 ends at 72
    // before it settles; one at 100 falls in the next refractory time (until 132), one
    // at 140–141 is still open at the end.
    scores.resize(70, at(t - 1.0, 0.5));
    scores.extend([at(t + 1.0, 0.6), at(t + 2.0, 0.7), at(t - 1.0, 0.7)]);
    scores.resize(100, at(t - 1.0, 0.5));
    scores.push(at(t + 1.0, 0.8));
    scores.resize(140, at(t - 1.0, 0.5));
    scores.extend([at(t + 1.0, 0.8), at(t + 0.5, 0.6)]);
    let d = r.detect(&scores);
    assert_eq!(d.len(), 3, "{d:?}");
    assert_eq!(
        (d[0].first_frame, d[0].best_frame, d[0].report_frame),
        (2, 3, 6)
    );
    // The position: the mean parameter from the best frame (3) to the report (6).
    assert_eq!(p.position, PositionRule::FromBestToReport);
    let u = (0.3 + 0.4 + 0.4 + 0.4) / 4.0;
    assert!((d[0].table_uv[0] - u).abs() < 1e-12, "{:?}", d[0].table_uv);
    assert!((d[0].table_point - r.table_point(u, 0.5)).norm() < 1e-12);
    assert_eq!(
        (d[1].first_frame, d[1].best_frame, d[1].report_frame),
        (70, 71, 72)
    );
    assert!((d[1].table_uv[0] - 0.7).abs() < 1e-12);
    assert_eq!(
        (d[2].first_frame, d[2].best_frame, d[2].report_frame),
        (140, 140, 141)
    );
    assert!(
        (d[2].table_uv[0] - 0.7).abs() < 1e-12,
        "{:?}",
        d[2].table_uv
    );
    // Frame by frame, the same reports at the same frames.
    let mut detector = Detector::default();
    let online: Vec<(usize, Detection)> = scores
        .iter()
        .enumerate()
        .filter_map(|(k, s)| detector.push(&r, k, s.as_ref()).map(|d| (k, d)))
        .collect();
    assert!(detector.is_open());
    assert_eq!(online.len(), 2);
    assert_eq!((online[0].0, online[1].0), (6, 72));
    assert_eq!(online[0].1, d[0]);
    // The best frame's parameter alone, with the same run logic.
    let best_only = PointingRecognizer::train(
        &g,
        &SceneParams::default(),
        &RecognizerParams {
            position: PositionRule::BestFrame,
            ..p
        },
        5,
    )
    .unwrap();
    let b = best_only.detect(&scores);
    let frames = |d: &[Detection]| -> Vec<(usize, usize, usize)> {
        d.iter()
            .map(|d| (d.first_frame, d.best_frame, d.report_frame))
            .collect()
    };
    assert_eq!(frames(&b), frames(&d));
    assert!(
        (b[0].table_uv[0] - 0.3).abs() < 1e-12,
        "{:?}",
        b[0].table_uv
    );
    assert!((b[1].table_uv[0] - 0.7).abs() < 1e-12);
    assert!((b[2].table_uv[0] - 0.8).abs() < 1e-12);
}

#[test]
fn bad_input_is_an_error() {
    let (g, r) = recognizer();
    assert!(matches!(
        r.recognise(&[[0.0; 6]; 3]),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        r.log_likelihood_at(&[[0.0; 6]; 3], 0.5, 0.5),
        Err(Error::InvalidParameter { .. })
    ));
    let mut window = vec![[0.5; 6]; r.history()];
    window[3][4] = f64::NAN;
    assert!(matches!(
        r.recognise(&window),
        Err(Error::InvalidParameter { value, .. }) if value.is_nan()
    ));
    assert!(matches!(
        r.log_likelihood_at(&window, 0.5, 0.5),
        Err(Error::InvalidParameter { value, .. }) if value.is_nan()
    ));
    window[3][4] = 0.5;
    assert!(r.log_likelihood_at(&window, f64::NAN, 0.5).is_err());
    assert!(r.log_likelihood_at(&window, 0.5, 0.5).is_ok());
    for params in [
        RecognizerParams {
            window: 3,
            ..RecognizerParams::default()
        },
        RecognizerParams {
            train_repetitions: 0,
            ..RecognizerParams::default()
        },
        RecognizerParams {
            floor_sigma_m: 0.0,
            ..RecognizerParams::default()
        },
        RecognizerParams {
            lag: 0,
            ..RecognizerParams::default()
        },
        RecognizerParams {
            displacement_gain: f64::NAN,
            ..RecognizerParams::default()
        },
        RecognizerParams {
            durations: (3, 2),
            ..RecognizerParams::default()
        },
        RecognizerParams {
            threshold: f64::INFINITY,
            ..RecognizerParams::default()
        },
    ] {
        assert!(matches!(
            PointingRecognizer::train(&g, &SceneParams::default(), &params, 1),
            Err(Error::InvalidParameter { .. })
        ));
    }
}

/// On motion-capture data of a scene (the true elbow and hand), every pointing
/// movement's peak log-likelihood ratio against the idle model exceeds every idle
/// window's.
#[test]
fn pointing_outscores_idling_on_motion_capture_data() {
    use oac_demo::{PointingEvent, Scene};
    let (g, r) = recognizer();
    let events = [
        PointingEvent {
            table_uv: [0.2, 0.7],
            seed: 31,
        },
        PointingEvent {
            table_uv: [0.8, 0.4],
            seed: 32,
        },
    ];
    let scene = Scene::build(&g, &events, &SceneParams::default(), 33).unwrap();
    let m = g.model();
    let (pe, pw) = (
        m.point_index("r_elbow").unwrap(),
        m.point_index(r.params().hand.point_name()).unwrap(),
    );
    let mut state = m.new_state();
    let features: Vec<[f64; 6]> = scene
        .configurations
        .iter()
        .map(|q| {
            m.forward(q, &mut state).unwrap();
            let (e, w) = (
                m.point_position(&state, pe).unwrap(),
                m.point_position(&state, pw).unwrap(),
            );
            [e.x, e.y, e.z, w.x, w.y, w.z]
        })
        .collect();
    let scores = r.scores(&features).unwrap();
    let w = r.params().window;
    let ratio = |k: usize| scores[k].map_or(f64::NEG_INFINITY, |s| s.log_ratio_per_frame(w));
    // Idle windows: every frame of the window idle.
    let idle_max = (w..scene.len())
        .filter(|&k| (k + 1 - w..=k).all(|j| scene.is_idle(j)))
        .map(ratio)
        .fold(f64::NEG_INFINITY, f64::max);
    for e in &scene.events {
        let peak = (e.start_frame..=e.end_frame)
            .map(ratio)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(peak > idle_max, "movement peak {peak} vs idle {idle_max}");
    }
}

/// The true elbow, wrist and palm of every frame of `scene` (as a perfect tracker would
/// give).
fn perfect_tracking(g: &Generator, scene: &oac_demo::Scene) -> Vec<oac_demo::TrackedFrame> {
    let m = g.model();
    let point = |name: &str| m.point_index(name).unwrap();
    let (pe, pw, pp) = (point("r_elbow"), point("r_wrist"), point("r_palm"));
    let mut state = m.new_state();
    scene
        .configurations
        .iter()
        .map(|q| {
            m.forward(q, &mut state).unwrap();
            let at = |i: usize| m.point_position(&state, i).unwrap();
            let (e, w, p) = (at(pe), at(pw), at(pp));
            oac_demo::TrackedFrame {
                elbow: e,
                wrist: w,
                true_elbow: e,
                true_wrist: w,
                palm: p,
                palm_blob: Some(p),
                true_palm: p,
            }
        })
        .collect()
}

/// Training on the frames of a training scene (here noise-free, as from a perfect
/// tracker): every raster cell gets its movements, and a movement of another scene is
/// detected once, near its true position.
#[test]
fn training_on_tracked_frames_of_the_training_scene() {
    use oac_demo::{match_detections, PointingEvent, Scene};
    let g = Generator::new(generator_params()).unwrap();
    let sp = SceneParams::default();
    let params = RecognizerParams {
        train_repetitions: 2,
        ..RecognizerParams::default()
    };
    let training = PointingRecognizer::training_scene(&g, &sp, &params, 3).unwrap();
    assert_eq!(training.events.len(), 18);
    // Every other round runs backwards through the raster.
    assert_eq!(training.events[0].table_uv, training.events[17].table_uv);
    let frames = perfect_tracking(&g, &training);
    let r = PointingRecognizer::train_on_tracked(&g, &sp, &params, &training, &frames).unwrap();
    // One frame short, or a lost coordinate: an error, not a model.
    assert!(matches!(
        PointingRecognizer::train_on_tracked(&g, &sp, &params, &training, &frames[1..]),
        Err(Error::InvalidParameter { .. })
    ));
    let mut lost = frames.clone();
    match params.hand {
        oac_demo::HandPoint::Wrist => lost[200].wrist.y = f64::INFINITY,
        oac_demo::HandPoint::Palm => lost[200].palm.y = f64::INFINITY,
    }
    assert!(matches!(
        PointingRecognizer::train_on_tracked(&g, &sp, &params, &training, &lost),
        Err(Error::InvalidParameter { .. })
    ));
    let events = [PointingEvent {
        table_uv: [0.6, 0.4],
        seed: 77,
    }];
    let scene = Scene::build(&g, &events, &sp, 78).unwrap();
    let truth = perfect_tracking(&g, &scene);
    let features: Vec<[f64; 6]> = truth
        .iter()
        .map(|f| oac_demo::tracked_features(f, params.hand))
        .collect();
    let scores = r.scores(&features).unwrap();
    assert!(scores[..r.params().warmup_frames]
        .iter()
        .all(Option::is_none));
    assert!(matches!(
        r.score_at(&features, features.len()),
        Err(Error::InvalidParameter { .. })
    ));
    let o = match_detections(&scene, &r.detect(&scores), r.history());
    assert_eq!(o.detected_rate(), 1.0, "{o:?}");
    assert!(o.false_detections.is_empty());
    let err = o.position_err_mean_m().unwrap();
    assert!(err < 0.06, "position error {err} m");
}

/// The features of a tracked frame: the elbow, then the hand's point of choice.
#[test]
fn tracked_features_take_the_chosen_hand_point() {
    use nalgebra::Point3;
    use oac_demo::{tracked_features, HandPoint, TrackedFrame};
    let p = |x: f64| Point3::new(x, x + 0.1, x + 0.2);
    let f = TrackedFrame {
        elbow: p(1.0),
        wrist: p(2.0),
        true_elbow: p(3.0),
        true_wrist: p(4.0),
        palm: p(5.0),
        palm_blob: Some(p(6.0)),
        true_palm: p(7.0),
    };
    assert_eq!(
        tracked_features(&f, HandPoint::Wrist),
        [1.0, 1.1, 1.2, 2.0, 2.1, 2.2]
    );
    assert_eq!(
        tracked_features(&f, HandPoint::Palm),
        [1.0, 1.1, 1.2, 5.0, 5.1, 5.2]
    );
    assert_eq!(HandPoint::Wrist.point_name(), "r_wrist");
    assert_eq!(RecognizerParams::default().hand, HandPoint::Wrist);
}
