//! Public API tests of the pointing/grasping generator (`phmm::dataset`).

#![allow(clippy::unwrap_used)] // tests may unwrap (CONVENTIONS.md)

use nalgebra::{Point3, Vector3};
use phmm::dataset::{
    intrinsic_errors, mean_marker_distance, mean_trajectory, random_positions, raster, resample,
    Action, Generator, GeneratorParams, MarkerLayout, Recording,
};
use phmm::Error;

/// Paper 03's intrinsic errors (cm): path spread (Tables 1–2: 1.4 and 1.5), grasp
/// positions (Tab. 3: 0.6), fingertip stops (Tab. 4: 2.0).
const PAPER_PATH_CM: f64 = 1.45;
const PAPER_GRASP_CM: f64 = 0.6;
const PAPER_FINGERTIP_CM: f64 = 2.0;

/// Front edge of the table (world x, m; `docs/herzog-pointing-grasping.md`).
const TABLE_EDGE_X: f64 = 0.30;

fn quiet(mut p: GeneratorParams) -> GeneratorParams {
    p.marker_noise_m = 0.0;
    p
}

fn p(a: [f64; 3]) -> Point3<f64> {
    Point3::from(a)
}

/// Lowest height above the table top of any hand marker while it is over the table.
fn clearance(r: &Recording, table_z: f64) -> f64 {
    let mut c = f64::INFINITY;
    for m in [
        "r_wrist",
        "r_palm",
        "r_knuckles",
        "r_index_tip",
        "r_thumb_tip",
    ] {
        if let Ok(track) = r.marker_track(m) {
            for x in track {
                if x.x > TABLE_EDGE_X {
                    c = c.min(x.z - table_z);
                }
            }
        }
    }
    c
}

#[test]
fn table_parameterisation_covers_80_by_30_cm() {
    let p = GeneratorParams::default();
    let a = p.table_point(0.0, 0.0);
    let b = p.table_point(1.0, 1.0);
    assert!(((b.y - a.y) - 0.80).abs() < 1e-12, "width along y");
    assert!(((b.x - a.x) - 0.30).abs() < 1e-12, "depth along x");
    assert!((a.z - p.table_height_m).abs() < 1e-12);
    // The region starts 25 cm in front of the sternum marker (x = 0.10 m).
    assert!((a.x - 0.35).abs() < 1e-12);
    let uv = p.table_uv(&p.table_point(0.3, 0.8));
    assert!((uv[0] - 0.3).abs() < 1e-12 && (uv[1] - 0.8).abs() < 1e-12);
}

#[test]
fn rasters_have_the_papers_layouts() {
    let r = raster(7, 5).unwrap();
    assert_eq!(r.len(), 35);
    assert_eq!(r[0], [0.0, 0.0]);
    assert_eq!(r[6], [1.0, 0.0]);
    assert_eq!(r[34], [1.0, 1.0]);
    assert_eq!(r[1], [1.0 / 6.0, 0.0]);
    assert_eq!(
        raster(2, 2).unwrap(),
        vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]
    );
    let r33 = raster(3, 3).unwrap();
    assert_eq!(r33[4], [0.5, 0.5]);
    assert_eq!(raster(1, 1).unwrap(), vec![[0.5, 0.5]]);
    assert!(matches!(raster(0, 3), Err(Error::Empty { .. })));
    let mut rng = oac_core::rng::rng_from_seed(1);
    let pos = random_positions(10, &mut rng);
    assert_eq!(pos.len(), 10);
    assert!(pos.iter().flatten().all(|c| (0.0..=1.0).contains(c)));
}

#[test]
fn movements_start_and_end_in_the_base_pose() {
    let g = Generator::new(quiet(GeneratorParams::herzog2007())).unwrap();
    for action in Action::ALL {
        for (i, uv) in raster(3, 3).unwrap().into_iter().enumerate() {
            let r = g.record(action, uv, i as u64).unwrap();
            for name in ["r_index_tip", "r_wrist", "r_palm"] {
                let track = r.marker_track(name).unwrap();
                for x in [track[0], track[track.len() - 1]] {
                    // Hand hanging beside the chair: below the seat-level pelvis, at the
                    // right side, not in front of the body.
                    assert!(x.z < 0.55, "{action:?} {uv:?} {name} too high: {x}");
                    assert!(x.x < 0.25, "{action:?} {uv:?} {name} too far forward: {x}");
                    assert!(
                        x.y < -0.2,
                        "{action:?} {uv:?} {name} not at the right side: {x}"
                    );
                }
                // Start and end poses differ only slightly.
                assert!((track[0] - track[track.len() - 1]).norm() < 0.08);
            }
            // The hand really moved (up to the table).
            let tip = r.marker_track("r_index_tip").unwrap();
            let top = tip.iter().map(|x| x.z).fold(f64::NEG_INFINITY, f64::max);
            assert!(top > 0.75, "{action:?} {uv:?}: hand never above the table");
        }
    }
}

#[test]
fn grasp_reaches_the_object() {
    let params = GeneratorParams::herzog2007();
    let g = Generator::new(params.clone()).unwrap();
    for (i, uv) in raster(3, 3).unwrap().into_iter().enumerate() {
        let r = g.record(Action::Grasping, uv, 100 + i as u64).unwrap();
        assert!(r.fingertip_stop.is_none());
        let object = p(r.table_point) + Vector3::z() * params.object_height_m;
        assert!((p(r.nominal_stop) - object).norm() < 1e-12);
        let stop = p(r.stop_position);
        assert!(
            (stop - object).norm() < 0.02,
            "{uv:?}: palm {stop} vs object {object}"
        );
        // The recorded (noisy) palm marker during the hold is at the object too.
        let palm = r.marker_track("r_palm").unwrap();
        let mid = 0.5 * (r.hold_s[0] + r.hold_s[1]);
        let k = (mid * r.rate_hz).round() as usize;
        assert!(
            (palm[k] - object).norm() < 0.03,
            "{uv:?}: palm marker {}",
            palm[k]
        );
        // Knuckles on the back of the hand, within a hand's breadth.
        let kn = r.marker_track("r_index_tip").unwrap();
        assert!((kn[k] - object).norm() < 0.15);
    }
}

#[test]
fn pointing_stops_above_the_table_on_a_ray_through_the_table_point() {
    let params = GeneratorParams::herzog2007();
    let g = Generator::new(quiet(params.clone())).unwrap();
    let eye = g.eye_point();
    for (i, uv) in raster(3, 3).unwrap().into_iter().enumerate() {
        let r = g.record(Action::Pointing, uv, 200 + i as u64).unwrap();
        let tip = p(r.fingertip_stop.expect("pointing has a fingertip stop"));
        assert_eq!(r.fingertip_stop, Some(r.stop_position));
        let table = p(r.table_point);
        // Above the table, and clearly short of the table point.
        assert!(tip.z > params.table_height_m + 0.04, "{uv:?}: tip {tip}");
        let short = (tip - table).norm();
        assert!((0.08..0.25).contains(&short), "{uv:?}: {short} m short");
        // The eye–fingertip ray passes near the table point.
        let d = (tip - eye).normalize();
        let w = table - eye;
        let miss = (w - d * w.dot(&d)).norm();
        assert!(
            miss < 0.05,
            "{uv:?}: ray misses the table point by {miss} m"
        );
        // The finger points roughly at the table point.
        let k = ((0.5 * (r.hold_s[0] + r.hold_s[1])) * r.rate_hz).round() as usize;
        let wrist = r.marker_track("r_wrist").unwrap();
        let finger = (tip - wrist[k]).normalize();
        let towards = (table - tip).normalize();
        let angle = finger.dot(&towards).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(
            angle < 60.0,
            "{uv:?}: finger {angle}° off the target direction"
        );
    }
}

#[test]
fn the_hand_clears_the_table_edge() {
    let g = Generator::new(quiet(GeneratorParams::herzog2007())).unwrap();
    for action in Action::ALL {
        let recs = g.record_many(action, &raster(3, 3).unwrap(), 3, 5).unwrap();
        for r in &recs {
            let c = clearance(r, 0.75);
            assert!(
                c > 0.0,
                "{action:?} {:?}: hand {c} m below the table top",
                r.table_uv
            );
        }
    }
}

#[test]
fn durations_and_lengths_are_as_configured() {
    let params = GeneratorParams {
        duration_jitter: 0.0,
        ..GeneratorParams::herzog2007()
    };
    let g = Generator::new(params).unwrap();
    let r = g.record(Action::Grasping, [0.5, 0.5], 3).unwrap();
    assert_eq!(r.len(), 51);
    assert!((r.duration_s() - 2.0).abs() < 1e-12);
    assert_eq!(r.markers.dim(), 21);
    assert_eq!(r.marker_names.len(), 7);
    assert!((r.markers.times()[1] - 0.04).abs() < 1e-12);
    assert!(r.hold_s[0] > 0.3 && r.hold_s[1] < 1.7 && r.hold_s[0] < r.hold_s[1]);

    let g = Generator::new(GeneratorParams::herzog2008()).unwrap();
    assert_eq!(g.marker_names(), MarkerLayout::Herzog2008.names());
    let recs = g
        .record_many(Action::Pointing, &[[0.2, 0.7]], 12, 9)
        .unwrap();
    let mut lens = Vec::new();
    for r in &recs {
        // 2 s ± 7 % (σ) at 60 Hz.
        assert!((1.4..=2.6).contains(&r.duration_s()), "{}", r.duration_s());
        assert!((r.rate_hz - 60.0).abs() < 1e-12);
        lens.push(r.len());
        let t = resample(r, 100).unwrap();
        assert_eq!(t.len(), 100);
        assert_eq!(t.dim(), 21);
    }
    lens.sort_unstable();
    assert!(
        lens[0] < lens[lens.len() - 1],
        "durations vary between repetitions"
    );
}

#[test]
fn same_seed_same_data_for_any_thread_count_and_other_seeds_differ() {
    let g = Generator::new(GeneratorParams::herzog2007()).unwrap();
    let uvs = raster(2, 2).unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let four = rayon::ThreadPoolBuilder::new()
        .num_threads(4)
        .build()
        .unwrap();
    let a = one.install(|| g.record_many(Action::Grasping, &uvs, 3, 42).unwrap());
    let b = four.install(|| g.record_many(Action::Grasping, &uvs, 3, 42).unwrap());
    assert_eq!(a, b);
    assert_eq!(a.len(), 12);
    // Position-major order.
    assert_eq!(a[3].table_uv, uvs[1]);
    let c = g.record_many(Action::Grasping, &uvs, 3, 43).unwrap();
    for (x, y) in a.iter().zip(&c) {
        assert_ne!(x.markers, y.markers);
    }
    // Repetitions at one position differ from each other.
    assert_ne!(a[0].markers, a[1].markers);
    // record() is deterministic too.
    let r1 = g.record(Action::Pointing, [0.3, 0.3], 7).unwrap();
    let r2 = g.record(Action::Pointing, [0.3, 0.3], 7).unwrap();
    assert_eq!(r1, r2);
    let json = serde_json::to_string(&r1).unwrap();
    let back: Recording = serde_json::from_str(&json).unwrap();
    assert_eq!(back.markers.len(), r1.markers.len());
}

#[test]
fn marker_noise_has_its_configured_sigma() {
    let sigma = 0.004;
    let noisy = Generator::new(GeneratorParams {
        marker_noise_m: sigma,
        ..GeneratorParams::herzog2008()
    })
    .unwrap();
    let clean = Generator::new(quiet(GeneratorParams::herzog2008())).unwrap();
    let a = noisy
        .record_many(Action::Pointing, &[[0.5, 0.5]], 4, 3)
        .unwrap();
    let b = clean
        .record_many(Action::Pointing, &[[0.5, 0.5]], 4, 3)
        .unwrap();
    let mut sum = 0.0;
    let mut sum2 = 0.0;
    let mut n = 0.0;
    for (x, y) in a.iter().zip(&b) {
        // The noise stream is separate: the movement itself is identical.
        assert_eq!(x.stop_position, y.stop_position);
        for (u, v) in x.markers.values().iter().zip(y.markers.values()) {
            let d = u - v;
            sum += d;
            sum2 += d * d;
            n += 1.0;
        }
    }
    let mean = sum / n;
    let sd = (sum2 / n - mean * mean).sqrt();
    assert!(mean.abs() < 3.0 * sigma / n.sqrt() + 1e-6, "mean {mean}");
    assert!((sd / sigma - 1.0).abs() < 0.05, "sd {sd} vs {sigma}");
}

/// Paper 03's protocol for the intrinsic errors: 10 random positions × 4 repetitions,
/// 50 samples; averaged over 5 independent draws of that protocol.
fn measured(action: Action) -> (f64, f64) {
    let g = Generator::new(GeneratorParams::herzog2007()).unwrap();
    let trials = 5;
    let (mut path, mut stop) = (0.0, 0.0);
    for t in 0..trials {
        let mut rng = oac_core::rng::rng_from_seed(500 + t);
        let pos = random_positions(10, &mut rng);
        let recs = g.record_many(action, &pos, 4, 600 + t).unwrap();
        let e = intrinsic_errors(&recs, 50).unwrap();
        assert_eq!((e.movements, e.groups), (40, 10));
        path += e.path_mean_m;
        stop += e.stop_mean_m;
    }
    let k = 100.0 / trials as f64;
    (path * k, stop * k)
}

#[test]
fn intrinsic_errors_match_paper03() {
    let (gp, gs) = measured(Action::Grasping);
    let (pp, ps) = measured(Action::Pointing);
    println!("grasping: path {gp:.2} cm, grasp positions {gs:.2} cm");
    println!("pointing: path {pp:.2} cm, fingertip stops {ps:.2} cm");
    let within = |x: f64, paper: f64| (x / paper - 1.0).abs() <= 0.25;
    assert!(within(gp, PAPER_PATH_CM), "grasp path {gp}");
    assert!(within(pp, PAPER_PATH_CM), "pointing path {pp}");
    assert!(within(gs, PAPER_GRASP_CM), "grasp positions {gs}");
    assert!(within(ps, PAPER_FINGERTIP_CM), "fingertip stops {ps}");
}

#[test]
fn intrinsic_error_helpers() {
    let g = Generator::new(GeneratorParams::herzog2007()).unwrap();
    let recs = g
        .record_many(Action::Grasping, &[[0.5, 0.5]], 3, 1)
        .unwrap();
    let ts: Vec<_> = recs.iter().map(|r| resample(r, 50).unwrap()).collect();
    let mean = mean_trajectory(&ts).unwrap();
    assert_eq!(mean_marker_distance(&ts[0], &ts[0]).unwrap(), 0.0);
    let d = mean_marker_distance(&ts[0], &mean).unwrap();
    assert!(d > 0.0 && d < 0.1);
    // Identical repetitions have no intrinsic error.
    let same = vec![recs[0].clone(), recs[0].clone()];
    let e = intrinsic_errors(&same, 50).unwrap();
    assert_eq!((e.path_mean_m, e.stop_mean_m), (0.0, 0.0));
    // A position with a single repetition cannot give an intrinsic error.
    assert!(intrinsic_errors(&recs[..1], 50).is_err());
    assert!(matches!(
        intrinsic_errors(&[], 50),
        Err(Error::Empty { .. })
    ));
    assert!(mean_marker_distance(&ts[0], &resample(&recs[1], 40).unwrap()).is_err());
}

#[test]
fn bad_input_gives_errors() {
    let g = Generator::new(GeneratorParams::default()).unwrap();
    for uv in [
        [1.01, 0.5],
        [0.5, -0.01],
        [f64::NAN, 0.5],
        [0.5, f64::INFINITY],
    ] {
        assert!(g.record(Action::Grasping, uv, 0).is_err(), "{uv:?}");
    }
    // Within rounding of the border is fine.
    assert!(g.record(Action::Pointing, [1.0 + 1e-12, -1e-12], 0).is_ok());
    assert!(matches!(
        g.record_many(Action::Pointing, &[[0.5, 0.5]], 0, 1),
        Err(Error::Empty { .. })
    ));
    assert!(matches!(
        g.record_many(Action::Pointing, &[], 3, 1),
        Err(Error::Empty { .. })
    ));
    assert!(g
        .record_many(Action::Pointing, &[[0.5, 0.5], [2.0, 0.5]], 2, 1)
        .is_err());
    let bad = [
        GeneratorParams {
            rate_hz: 0.0,
            ..GeneratorParams::default()
        },
        GeneratorParams {
            duration_s: f64::NAN,
            ..GeneratorParams::default()
        },
        GeneratorParams {
            marker_noise_m: -0.001,
            ..GeneratorParams::default()
        },
        GeneratorParams {
            phase_fractions: [0.3, 0.3, 0.3, 0.3],
            ..GeneratorParams::default()
        },
        GeneratorParams {
            elbow_lead: 1.0,
            ..GeneratorParams::default()
        },
        GeneratorParams {
            rate_hz: 1.0,
            ..GeneratorParams::default()
        },
    ];
    for p in bad {
        assert!(Generator::new(p.clone()).is_err(), "{p:?}");
    }
}

/// `Recording::joints` drives the model through the recorded movement: forward
/// kinematics of every sample reproduces the elbow and wrist markers up to the marker
/// noise (σ = 3 mm per coordinate: mean distance ≈ 4.8 mm), at the same times.
#[test]
fn the_joint_trajectory_reproduces_the_markers() {
    let g = Generator::new(GeneratorParams::default()).unwrap();
    let r = g.record(Action::Pointing, [0.7, 0.4], 11).unwrap();
    let m = g.model();
    assert_eq!(r.joints.dim(), m.dof());
    assert_eq!(r.joints.times(), r.markers.times());
    let mut state = m.new_state();
    for name in ["r_elbow", "r_wrist"] {
        let track = r.marker_track(name).unwrap();
        let point = m.point_index(name).unwrap();
        let mut sum = 0.0;
        for (q, marker) in r.joints.samples().zip(&track) {
            m.check_limits(q).unwrap();
            m.forward(q, &mut state).unwrap();
            sum += (m.point_position(&state, point).unwrap() - marker).norm();
        }
        let mean = sum / track.len() as f64;
        assert!(
            mean > 0.002 && mean < 0.008,
            "{name}: mean distance {mean} m"
        );
    }
}

/// `GeneratorParams::rest_arm_rad` sets where each movement starts and ends (within the
/// base-pose jitter, σ = 0.02 rad) and the idle left arm (exactly); a rest pose
/// outside the joint limits is refused.
#[test]
fn the_rest_pose_is_a_setting() {
    let rest = [0.35, 0.15, 0.0, 1.2, 0.0, 0.0];
    let g = Generator::new(GeneratorParams {
        rest_arm_rad: rest,
        elbow_lift_rad: 0.3,
        shoulder_lift_rad: -0.1,
        ..GeneratorParams::default()
    })
    .unwrap();
    let m = g.model();
    let r = g.record(Action::Pointing, [0.5, 0.5], 3).unwrap();
    let right: Vec<usize> = [
        "r_shoulder_flex",
        "r_shoulder_abd",
        "r_shoulder_rot",
        "r_elbow_flex",
    ]
    .iter()
    .map(|n| m.dof_index(n).unwrap())
    .collect();
    let left: Vec<usize> = [
        "l_shoulder_flex",
        "l_shoulder_abd",
        "l_shoulder_rot",
        "l_elbow_flex",
    ]
    .iter()
    .map(|n| m.dof_index(n).unwrap())
    .collect();
    let first = r.joints.sample(0).unwrap();
    let last = r.joints.sample(r.joints.len() - 1).unwrap();
    for (i, (&kr, &kl)) in right.iter().zip(&left).enumerate() {
        assert!(
            (first[kr] - rest[i]).abs() < 0.08,
            "start {i}: {}",
            first[kr]
        );
        assert!((last[kr] - rest[i]).abs() < 0.08, "end {i}: {}", last[kr]);
        for q in r.joints.samples() {
            assert_eq!(q[kl], rest[i]);
        }
    }
    assert!(Generator::new(GeneratorParams {
        rest_arm_rad: [0.0, 0.0, 0.0, 5.0, 0.0, 0.0],
        ..GeneratorParams::default()
    })
    .is_err());
}
