//! The scripted motions move the hands the way their names say, at human speeds, within
//! the joint limits.

#![allow(clippy::unwrap_used)]

use mocap_pf::model::UpperBody;
use mocap_pf::motion::{scripted_motion, Placement, ScriptedMotion};
use mocap_pf::Error;
use nalgebra::Point3;
use oac_core::rng::rng_from_seed;

const RATE: f64 = 25.0;

/// Left hand, right hand, head per frame.
fn entities(body: &UpperBody, qs: &[Vec<f64>]) -> Vec<[Point3<f64>; 3]> {
    let mut ws = body.new_workspace();
    qs.iter()
        .map(|q| {
            body.pose(q, &mut ws).unwrap();
            body.entities(&ws).unwrap()
        })
        .collect()
}

fn peak_speed(track: &[Point3<f64>]) -> f64 {
    track
        .windows(2)
        .map(|w| (w[1] - w[0]).norm() * RATE)
        .fold(0.0, f64::max)
}

#[test]
fn scripted_motions_do_what_their_names_say() {
    let body = UpperBody::paper().unwrap();
    let place = Placement {
        pelvis: [2.2, 0.0, 0.93],
        yaw_rad: std::f64::consts::PI,
    };
    for seed in 0..3 {
        for motion in ScriptedMotion::ALL {
            let mut rng = rng_from_seed(seed);
            let qs = scripted_motion(&body, motion, &place, 150, RATE, &mut rng).unwrap();
            assert_eq!(qs.len(), 150);
            for q in &qs {
                body.model().check_limits(q).unwrap();
            }
            let e = entities(&body, &qs);
            let track = |i: usize| e.iter().map(|f| f[i]).collect::<Vec<_>>();
            let (l, r, head) = (track(0), track(1), track(2));
            let name = motion.name();
            match motion {
                ScriptedMotion::Stand => {
                    assert!(peak_speed(&l) < 0.1 && peak_speed(&r) < 0.1, "{name}");
                }
                ScriptedMotion::Waving => {
                    // The right hand ends up above the shoulders (≈ head height) and
                    // swings 10–30 cm sideways at 1–2 m/s.
                    let late = &r[60..];
                    assert!(
                        late.iter().all(|p| p.z > head[0].z - 0.15),
                        "{name}: {:?}",
                        late[0]
                    );
                    let ys: Vec<f64> = late.iter().map(|p| p.y).collect();
                    let span = ys.iter().cloned().fold(f64::MIN, f64::max)
                        - ys.iter().cloned().fold(f64::MAX, f64::min);
                    assert!((0.1..0.35).contains(&span), "{name}: span {span}");
                    assert!(
                        (0.5..2.5).contains(&peak_speed(&r)),
                        "{name}: {}",
                        peak_speed(&r)
                    );
                }
                ScriptedMotion::Reaching => {
                    // Each hand comes ≥ 25 cm towards the cameras (−x for yaw π).
                    for (hand, t) in [(&r, "right"), (&l, "left")] {
                        let forward = hand[0].x - hand.iter().map(|p| p.x).fold(f64::MAX, f64::min);
                        assert!(forward > 0.25, "{name}: {t} hand only {forward} m forward");
                    }
                }
                ScriptedMotion::Fast => {
                    let v = peak_speed(&l).max(peak_speed(&r));
                    assert!((2.0..6.0).contains(&v), "{name}: peak hand speed {v} m/s");
                }
                ScriptedMotion::Step => {
                    // The pelvis walks 0.8–1.4 m at a peak of 0.8–1.5 m/s (the
                    // min-jerk profile's peak is 1.875 × its mean speed) and the yaw
                    // turns by at most 0.6 rad (plus the sway's 2°).
                    let base: Vec<_> = qs
                        .iter()
                        .map(|q| nalgebra::Point3::new(q[0], q[1], q[2]))
                        .collect();
                    let moved = (base[149] - base[0]).norm();
                    assert!((0.75..1.45).contains(&moved), "{name}: walked {moved} m");
                    let v = peak_speed(&base);
                    assert!(
                        (0.75..1.6).contains(&v),
                        "{name}: peak walking speed {v} m/s"
                    );
                    let turn = (qs[149][3] - qs[0][3]).abs();
                    assert!(turn < 0.6 + 0.07, "{name}: turned {turn} rad");
                }
            }
        }
    }
}

#[test]
fn motions_are_deterministic_and_bad_settings_are_errors() {
    let body = UpperBody::paper().unwrap();
    let place = Placement {
        pelvis: [2.2, 0.0, 0.93],
        yaw_rad: std::f64::consts::PI,
    };
    let a = scripted_motion(
        &body,
        ScriptedMotion::Fast,
        &place,
        20,
        RATE,
        &mut rng_from_seed(4),
    )
    .unwrap();
    let b = scripted_motion(
        &body,
        ScriptedMotion::Fast,
        &place,
        20,
        RATE,
        &mut rng_from_seed(4),
    )
    .unwrap();
    assert_eq!(a, b);
    assert!(matches!(
        scripted_motion(
            &body,
            ScriptedMotion::Fast,
            &place,
            0,
            RATE,
            &mut rng_from_seed(4)
        ),
        Err(Error::Empty { .. })
    ));
    assert!(matches!(
        scripted_motion(
            &body,
            ScriptedMotion::Fast,
            &place,
            5,
            0.0,
            &mut rng_from_seed(4)
        ),
        Err(Error::InvalidParameter { .. })
    ));
}

#[test]
fn recorded_clips_retarget_onto_the_tracking_model_in_front_of_the_cameras() {
    use mocap_pf::motion::{recorded_motion, RecordedMotion};
    let body = UpperBody::paper().unwrap();
    let place = Placement {
        pelvis: [2.3, 0.0, 0.93],
        yaw_rad: std::f64::consts::PI,
    };
    let (qs, rms) = recorded_motion(&body, RecordedMotion::Punch, &place, RATE).unwrap();
    assert!(rms < 0.025, "punch retargeted with {rms} m RMS");
    assert!(qs.len() > 25, "{} frames", qs.len());
    for q in &qs {
        body.model().check_limits(q).unwrap();
    }
    let e = entities(&body, &qs);
    // The person starts where placed, moves at most 2.2 m (the clip's root travels 1.7 m, 1.9 m at the model's scale: it steps into the
    // punch), keeps the head up, and punches: one hand moves fast and comes towards the
    // cameras (−x).
    assert!(
        (e[0][2].x - 2.3).abs() < 0.2 && e[0][2].y.abs() < 0.2,
        "start {}",
        e[0][2]
    );
    for f in &e {
        let moved = ((f[2].x - 2.3).powi(2) + f[2].y.powi(2)).sqrt();
        assert!(moved < 2.2 && f[2].z > 1.2, "head at {}", f[2]);
    }
    let hand_speed = peak_speed(&e.iter().map(|f| f[0]).collect::<Vec<_>>())
        .max(peak_speed(&e.iter().map(|f| f[1]).collect::<Vec<_>>()));
    assert!(
        (1.5..10.0).contains(&hand_speed),
        "peak hand speed {hand_speed} m/s"
    );
    let nearest = e
        .iter()
        .flat_map(|f| [f[0].x, f[1].x])
        .fold(f64::MAX, f64::min);
    assert!(
        nearest < e[0][2].x - 0.3,
        "no hand came towards the cameras: {nearest}"
    );
}

#[test]
fn a_recorded_clip_at_half_speed_has_twice_the_frames_and_half_the_hand_speed() {
    use mocap_pf::motion::{recorded_motion, recorded_motion_at_speed, RecordedMotion};
    let body = UpperBody::paper().unwrap();
    let place = Placement {
        pelvis: [2.3, 0.0, 0.93],
        yaw_rad: std::f64::consts::PI,
    };
    let (full, _) = recorded_motion(&body, RecordedMotion::Punch, &place, RATE).unwrap();
    let (half, rms) =
        recorded_motion_at_speed(&body, RecordedMotion::Punch, &place, RATE, 0.5).unwrap();
    assert!(
        rms < 0.025,
        "punch at half speed retargeted with {rms} m RMS"
    );
    // The clip of duration D resampled at r Hz has floor(D r) + 1 frames, so at 2r it
    // has 2 (n − 1) + 1 or 2 (n − 1) + 2 (measured: 54 and 107 frames).
    let n = full.len();
    assert!(
        (2 * n - 1..=2 * n).contains(&half.len()),
        "{n} frames at speed 1, {} at speed 0.5",
        half.len()
    );
    // Both resamplings start at t = 0, the clip's first frame, and the retargeting of
    // frame 0 does not depend on later frames (measured: identical).
    let first = full[0]
        .iter()
        .zip(&half[0])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(first < 1e-9, "first frames differ by {first}");
    // Every motion half as fast: each hand's peak speed at 25 Hz about halves
    // (measured: left 3.93 → 2.24 m/s, ratio 0.57; right 8.39 → 4.23 m/s, ratio 0.50;
    // not exactly 0.5 because the retargeting and the 40 ms differences smooth the
    // short peaks differently).
    let (e_full, e_half) = (entities(&body, &full), entities(&body, &half));
    for (i, hand) in [(0, "left"), (1, "right")] {
        let track = |e: &[[Point3<f64>; 3]]| e.iter().map(|f| f[i]).collect::<Vec<_>>();
        let (v_full, v_half) = (peak_speed(&track(&e_full)), peak_speed(&track(&e_half)));
        let ratio = v_half / v_full;
        assert!(
            (0.35..0.65).contains(&ratio),
            "{hand} hand: peak {v_full} m/s at speed 1, {v_half} m/s at 0.5 (ratio {ratio})"
        );
    }
    for speed in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(
                recorded_motion_at_speed(&body, RecordedMotion::Punch, &place, RATE, speed),
                Err(Error::InvalidParameter { name: "speed", .. })
            ),
            "speed {speed}"
        );
    }
}
