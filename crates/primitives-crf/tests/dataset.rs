//! The paper-07 generator: determinism, annotation structure, physical plausibility,
//! bad input.

#![allow(clippy::unwrap_used)]

use primitives_crf::dataset::{Condition, Generator, GeneratorParams, SENSORS};
use primitives_crf::labels::{collapse_runs, Action, Primitive};

fn quiet() -> GeneratorParams {
    GeneratorParams {
        noise_m: 0.0,
        finger_noise_m: 0.0,
        noise_rad: 0.0,
        spike_probability: 0.0,
        annotation_jitter_frames: 0,
        ..GeneratorParams::default()
    }
}

#[test]
fn same_seed_same_data_for_any_thread_count() {
    let g = Generator::new(
        GeneratorParams {
            people: 2,
            ..GeneratorParams::default()
        },
        3,
    )
    .unwrap();
    let a = g.dataset(5).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = pool.install(|| g.dataset(5).unwrap());
    assert_eq!(a, b);
    assert_eq!(a.len(), 2 * 12 * 5);
    let c = g.dataset(6).unwrap();
    assert_ne!(a[0].recording, c[0].recording);
}

#[test]
fn annotations_follow_the_action_grammar() {
    let g = Generator::new(GeneratorParams::default(), 1).unwrap();
    for d in g.dataset(2).unwrap() {
        assert_eq!(d.primitives.len(), d.recording.len());
        assert_eq!(d.recording.names(), SENSORS);
        assert_eq!(
            collapse_runs(&d.primitives),
            d.action.primitives(),
            "{:?}",
            d.action
        );
        let secs = d.recording.len() as f64 / 30.0;
        assert!((1.5..8.0).contains(&secs), "{:?} lasts {secs} s", d.action);
    }
}

#[test]
fn movements_are_physically_plausible() {
    let prm = quiet();
    let g = Generator::new(prm.clone(), 4).unwrap();
    let mut peak_speeds = Vec::new();
    for d in g.dataset(9).unwrap() {
        let table = prm.table_heights_m[d.condition.height];
        let hand: Vec<_> = (0..d.recording.len())
            .map(|t| {
                d.recording
                    .world_from_sensor(t, 1)
                    .unwrap()
                    .translation
                    .vector
            })
            .collect();
        let chest: Vec<_> = (0..d.recording.len())
            .map(|t| {
                d.recording
                    .world_from_sensor(t, 0)
                    .unwrap()
                    .translation
                    .vector
            })
            .collect();
        // Starts and ends at rest beside the hip, well below the chest.
        assert!(chest[0].z - hand[0].z > 0.35);
        // The hand reaches the table while in contact with the object.
        for (t, p) in d.primitives.iter().enumerate() {
            if matches!(
                p,
                Primitive::Grasp | Primitive::Rotate | Primitive::PushForward
            ) {
                let h = hand[t].z - table;
                assert!(
                    (-0.01..0.20).contains(&h),
                    "{:?} {:?}: hand {h} m above the table",
                    d.action,
                    p
                );
            }
        }
        // The chest stays at chest height (it leans, it does not sink).
        for c in &chest {
            assert!(c.z > 1.0 && c.z < 1.45, "chest at {}", c.z);
        }
        // Fingers: within a hand's reach of the back of the hand.
        for t in 0..d.recording.len() {
            let h = d
                .recording
                .world_from_sensor(t, 1)
                .unwrap()
                .translation
                .vector;
            for s in [2, 3] {
                let f = d
                    .recording
                    .world_from_sensor(t, s)
                    .unwrap()
                    .translation
                    .vector;
                assert!((f - h).norm() < 0.2);
            }
        }
        let peak = hand
            .windows(2)
            .map(|w| (w[1] - w[0]).norm() * 30.0)
            .fold(0.0, f64::max);
        peak_speeds.push(peak);
    }
    // Reaching peak speeds of adults: about 0.5–2 m/s.
    peak_speeds.sort_by(f64::total_cmp);
    let median = peak_speeds[peak_speeds.len() / 2];
    assert!((0.5..1.8).contains(&median), "median peak speed {median}");
    assert!(peak_speeds[peak_speeds.len() - 1] < 2.5);
}

#[test]
fn pick_up_lifts_and_push_side_slides() {
    let prm = quiet();
    let g = Generator::new(prm.clone(), 5).unwrap();
    let c = Condition {
        height: 0,
        location: 0,
        position: 0,
    };
    for person in 0..prm.people {
        let pick = g.demonstrate(person, c, Action::PickUp, 1).unwrap();
        let top = (0..pick.recording.len())
            .filter(|&t| pick.primitives[t] == Primitive::RemoveWithObject)
            .map(|t| {
                pick.recording
                    .world_from_sensor(t, 1)
                    .unwrap()
                    .translation
                    .z
            })
            .fold(0.0, f64::max);
        assert!(
            top - prm.table_heights_m[0] > 0.12,
            "person {person}: lift to {top}"
        );
        let slide = g.demonstrate(person, c, Action::PushSide, 1).unwrap();
        let zs: Vec<f64> = (0..slide.recording.len())
            .filter(|&t| slide.primitives[t] == Primitive::PushSide)
            .map(|t| {
                slide
                    .recording
                    .world_from_sensor(t, 1)
                    .unwrap()
                    .translation
                    .z
            })
            .collect();
        let spread = zs.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - zs.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(spread < 0.01, "a push stays on the table: {spread}");
    }
}

#[test]
fn bad_input_is_an_error() {
    let g = Generator::new(GeneratorParams::default(), 1).unwrap();
    let c = Condition {
        height: 0,
        location: 0,
        position: 0,
    };
    assert!(g.demonstrate(99, c, Action::PickUp, 0).is_err());
    assert!(g
        .demonstrate(0, Condition { position: 3, ..c }, Action::PickUp, 0)
        .is_err());
    for bad in [
        GeneratorParams {
            people: 0,
            ..GeneratorParams::default()
        },
        GeneratorParams {
            rate_hz: 0.0,
            ..GeneratorParams::default()
        },
        GeneratorParams {
            noise_m: f64::NAN,
            ..GeneratorParams::default()
        },
        GeneratorParams {
            spike_probability: 2.0,
            ..GeneratorParams::default()
        },
    ] {
        assert!(Generator::new(bad, 0).is_err());
    }
}
