//! The particle filter on a static pose whose observation is synthesised from the model
//! itself (edge map drawn from the true pose's silhouette edges, entities from its
//! forward kinematics): it converges from a perturbed start, it is deterministic for
//! any thread count, and bad input is handled.

#![allow(clippy::unwrap_used)]

use mocap_pf::cues::MapRef;
use mocap_pf::filter::{
    CueSet, FilterParams, NoiseParams, Observation, ParticleFilter, Prior, ViewObservation,
};
use mocap_pf::model::{CameraView, UpperBody};
use mocap_pf::Error;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion};
use oac_core::{Camera, Intrinsics};

const W: usize = 320;
const H: usize = 240;

/// A camera at `(0, y, 1.4)` looking along the world +x (camera x = −world y, camera
/// y = −world z).
fn camera(y: f64) -> Camera {
    let k = Intrinsics::new(300.0, 300.0, 160.0, 120.0).unwrap();
    let r = Rotation3::from_matrix_unchecked(Matrix3::new(
        0.0, 0.0, 1.0, //
        -1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0,
    ));
    let pose = Isometry3::from_parts(
        Translation3::new(0.0, y, 1.4),
        UnitQuaternion::from_rotation_matrix(&r),
    );
    Camera::new(k, W as u32, H as u32, pose).unwrap()
}

/// The person 2.2 m in front, facing the cameras, arms raised a little.
fn truth(body: &UpperBody) -> Vec<f64> {
    let mut q = body.model().neutral_configuration();
    q[0] = 2.2;
    q[2] = 0.93;
    q[3] = std::f64::consts::PI;
    for (name, v) in [
        ("l_shoulder_abd", 0.5),
        ("r_shoulder_abd", 0.3),
        ("l_elbow_flex", 0.9),
        ("r_shoulder_flex", 0.6),
    ] {
        q[body.model().dof_index(name).unwrap()] = v;
    }
    q
}

/// A spread edge map of the true pose: 1 on the edges, 0.5 next to them.
fn edge_map(body: &UpperBody, view: &CameraView, q: &[f64]) -> Vec<f32> {
    let mut ws = body.new_workspace();
    body.pose(q, &mut ws).unwrap();
    body.project_edges(view, 0.5, &mut ws).unwrap();
    let mut map = vec![0.0f32; W * H];
    for p in ws.edges() {
        let (x, y) = ((p.x + 0.5).floor() as i64, (p.y + 0.5).floor() as i64);
        for dy in -1..=1i64 {
            for dx in -1..=1i64 {
                let (u, v) = (x + dx, y + dy);
                if u >= 0 && v >= 0 && (u as usize) < W && (v as usize) < H {
                    let value = if dx == 0 && dy == 0 { 1.0 } else { 0.5 };
                    let m = &mut map[v as usize * W + u as usize];
                    *m = m.max(value);
                }
            }
        }
    }
    map
}

fn params(particles: usize) -> FilterParams {
    FilterParams {
        particles,
        cues: Default::default(),
        cue_set: CueSet::PAPER,
        edge_spacing_px: 3.0,
        region_spacing_px: 4.0,
        velocity_factor: 0.0,
        base_velocity_factor: 0.0,
        noise: NoiseParams::default(),
        prior: Prior {
            base_centre: Point3::new(2.2, 0.0, 0.93),
            base_half_extent: [0.2, 0.2, 0.05],
            yaw_rad: std::f64::consts::PI,
            yaw_half_range_rad: 0.3,
        },
        entity_gate_m: None,
        gate_release_frames: 0,
        guided_fraction: 0.0,
        guided_step: 0.0,
    }
}

struct Scene {
    body: UpperBody,
    views: [CameraView; 2],
    maps: [Vec<f32>; 2],
    q: Vec<f64>,
    entities: [Point3<f64>; 3],
}

fn scene() -> Scene {
    let body = UpperBody::paper().unwrap();
    let q = truth(&body);
    let views = [
        CameraView::new(&camera(0.055), 0.1).unwrap(),
        CameraView::new(&camera(-0.055), 0.1).unwrap(),
    ];
    let maps = [
        edge_map(&body, &views[0], &q),
        edge_map(&body, &views[1], &q),
    ];
    let mut ws = body.new_workspace();
    body.pose(&q, &mut ws).unwrap();
    let entities = body.entities(&ws).unwrap();
    Scene {
        body,
        views,
        maps,
        q,
        entities,
    }
}

fn run(scene: &Scene, filter: &mut ParticleFilter, frames: usize) -> Vec<f64> {
    let views = [
        ViewObservation {
            view: &scene.views[0],
            gradient: MapRef::new(&scene.maps[0], W, H).unwrap(),
            foreground: None,
        },
        ViewObservation {
            view: &scene.views[1],
            gradient: MapRef::new(&scene.maps[1], W, H).unwrap(),
            foreground: None,
        },
    ];
    let obs = Observation {
        views: &views,
        entities: scene.entities.map(Some),
    };
    let mut last = None;
    for _f in 0..frames {
        let e = filter.step(&obs).unwrap();
        if std::env::var("DIAG").is_ok() {
            eprintln!(
                "frame {_f}: edge {:.3} ess {:.1} scale {:.2} err mean {:.3} best {:.3}",
                e.best_edge_error,
                e.effective_sample_size,
                e.noise_scale,
                hand_error(scene, &e.mean),
                hand_error(scene, &e.best)
            );
        }
        last = Some(e);
    }
    last.unwrap().mean
}

fn hand_error(scene: &Scene, q: &[f64]) -> f64 {
    let mut ws = scene.body.new_workspace();
    scene.body.pose(q, &mut ws).unwrap();
    let e = scene.body.entities(&ws).unwrap();
    (0..3)
        .map(|i| (e[i] - scene.entities[i]).norm())
        .fold(0.0, f64::max)
}

#[test]
fn the_filter_converges_on_a_static_pose_from_a_perturbed_start() {
    let s = scene();
    let mut filter = ParticleFilter::new(s.body.clone(), params(400), 7).unwrap();
    let mut start = s.q.clone();
    start[0] += 0.08;
    start[1] -= 0.06;
    for (k, v) in start.iter_mut().enumerate().skip(6) {
        *v += if k % 2 == 0 { 0.25 } else { -0.25 };
    }
    s.body.model().clamp(&mut start);
    let before = hand_error(&s, &start);
    filter.initialise_at(&start).unwrap();
    let mean = run(&s, &mut filter, 40);
    let after = hand_error(&s, &mean);
    assert!(before > 0.1, "the start is off by {before} m");
    assert!(
        after < 0.04,
        "after 40 frames the worst entity is {after} m off (start {before} m)"
    );
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let s = scene();
    let go = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut f = ParticleFilter::new(s.body.clone(), params(100), 3).unwrap();
            f.initialise();
            run(&s, &mut f, 3)
        })
    };
    assert_eq!(go(1), go(2));
}

#[test]
fn bad_input_is_an_error_and_zero_weights_reinitialise() {
    let s = scene();
    assert!(matches!(
        ParticleFilter::new(s.body.clone(), params(0), 1),
        Err(Error::Empty { .. })
    ));
    let mut p = params(10);
    p.edge_spacing_px = 0.0;
    assert!(matches!(
        ParticleFilter::new(s.body.clone(), p, 1),
        Err(Error::InvalidParameter { .. })
    ));
    let mut f = ParticleFilter::new(s.body.clone(), params(10), 1).unwrap();
    let obs = Observation {
        views: &[],
        entities: [None; 3],
    };
    assert!(matches!(f.step(&obs), Err(Error::Empty { .. }))); // not initialised
    f.initialise();
    assert!(matches!(f.step(&obs), Err(Error::Empty { .. }))); // no views
    assert!(matches!(
        f.initialise_at(&[0.0; 3]),
        Err(Error::DimensionMismatch { .. })
    ));
    // An observed entity with NaN is rejected.
    let map = vec![0.0f32; W * H];
    let views = [ViewObservation {
        view: &s.views[0],
        gradient: MapRef::new(&map, W, H).unwrap(),
        foreground: None,
    }];
    let bad = Observation {
        views: &views,
        entities: [Some(Point3::new(f64::NAN, 0.0, 0.0)), None, None],
    };
    assert!(matches!(f.step(&bad), Err(Error::NonFinite { .. })));
    // Far-off entities make every weight underflow to zero in linear terms; in log
    // space the filter still normalises, and the estimate is finite.
    let far = Observation {
        views: &views,
        entities: [Some(Point3::new(1e150, 0.0, 0.0)), None, None],
    };
    let e = f.step(&far).unwrap();
    assert!(e.mean.iter().all(|v| v.is_finite()));
    // An infinite squared distance gives -inf for every particle: the filter
    // re-initialises from its prior instead of producing NaN.
    let inf = Observation {
        views: &views,
        entities: [Some(Point3::new(1e200, 0.0, 0.0)), None, None],
    };
    let e = f.step(&inf).unwrap();
    assert!(e.reinitialised);
    assert!(e.mean.iter().all(|v| v.is_finite()));
}

/// The left hand `f_1` of a configuration.
fn left_hand(scene: &Scene, q: &[f64]) -> Point3<f64> {
    let mut ws = scene.body.new_workspace();
    scene.body.pose(q, &mut ws).unwrap();
    scene.body.entities(&ws).unwrap()[0]
}

/// Runs a filter started at the true pose on the true edge maps, with `c_1` given per
/// frame by `c1(t)` (the other entities true), and returns the estimates.
fn run_with_c1(
    scene: &Scene,
    params: FilterParams,
    frames: usize,
    c1: impl Fn(usize) -> Option<Point3<f64>>,
) -> Vec<mocap_pf::Estimate> {
    let mut f = ParticleFilter::new(scene.body.clone(), params, 11).unwrap();
    f.initialise_at(&scene.q).unwrap();
    let views = [
        ViewObservation {
            view: &scene.views[0],
            gradient: MapRef::new(&scene.maps[0], W, H).unwrap(),
            foreground: None,
        },
        ViewObservation {
            view: &scene.views[1],
            gradient: MapRef::new(&scene.maps[1], W, H).unwrap(),
            foreground: None,
        },
    ];
    (0..frames)
        .map(|t| {
            let mut entities = scene.entities.map(Some);
            entities[0] = c1(t);
            f.step(&Observation {
                views: &views,
                entities,
            })
            .unwrap()
        })
        .collect()
}

#[test]
fn an_entity_far_from_the_estimate_is_gated_then_let_through() {
    let s = scene();
    // c_1 true, then 1 m to the side (a skin-coloured object, say) in frames 5..10,
    // true in 10..12, and off again in 12..14.
    let off = s.entities[0] + nalgebra::Vector3::new(0.0, 1.0, 0.0);
    let c1 = |t: usize| {
        Some(if (5..10).contains(&t) || (12..14).contains(&t) {
            off
        } else {
            s.entities[0]
        })
    };
    let mut p = params(100);
    p.entity_gate_m = Some(0.3);
    p.gate_release_frames = 3;
    let gated = run_with_c1(&s, p.clone(), 14, c1);
    let err = |e: &mocap_pf::Estimate| (left_hand(&s, &e.mean) - s.entities[0]).norm();
    for (t, e) in gated.iter().enumerate() {
        // Dropped for the first 3 frames of each run of far-off frames, then let
        // through; a frame within the gate resets the count.
        let expect = matches!(t, 5..=7 | 12..=13);
        assert_eq!(e.gated, [expect, false, false], "frame {t}");
        if t < 8 {
            // Measured: at most 3.7 mm while gated (the model is started on the truth).
            assert!(err(e) < 0.01, "frame {t}: left hand {} m off", err(e));
        }
    }
    // Let through, c_1 pulls the hand away (measured: 3.6 mm at frame 7, 17 mm at 9).
    assert!(err(&gated[9]) > err(&gated[7]) + 0.005);
    // Without the gate nothing is dropped and the hand follows the far c_1 at once
    // (measured: 35 mm off at frame 7).
    p.entity_gate_m = None;
    let free = run_with_c1(&s, p, 8, c1);
    assert!(free.iter().all(|e| e.gated == [false; 3]));
    assert!(err(&free[7]) > 0.02, "{}", err(&free[7]));
}

#[test]
fn bad_gate_and_depth_weight_settings_are_rejected() {
    let body = UpperBody::paper().unwrap();
    for g in [-1.0, 0.0, f64::NAN, f64::INFINITY] {
        let mut p = params(10);
        p.entity_gate_m = Some(g);
        assert!(
            matches!(
                ParticleFilter::new(body.clone(), p, 1),
                Err(Error::InvalidParameter {
                    name: "entity_gate_m",
                    ..
                })
            ),
            "gate {g}"
        );
    }
    for w in [0.0, -0.5, f64::NAN, f64::INFINITY] {
        let mut p = params(10);
        p.cues.depth_weight = w;
        assert!(
            matches!(
                ParticleFilter::new(body.clone(), p, 1),
                Err(Error::InvalidParameter {
                    name: "depth_weight",
                    ..
                })
            ),
            "depth weight {w}"
        );
    }
    let mut p = params(10);
    p.entity_gate_m = Some(0.3);
    p.cues.depth_weight = 0.25;
    assert!(ParticleFilter::new(body, p, 1).is_ok());
}

#[test]
fn a_depth_weight_below_one_lets_c_i_pull_less_along_the_viewing_ray() {
    let s = scene();
    // c_1 moved 0.15 m along the ray from the first view's centre (the origin of the
    // depth split) through the true hand: a depth error of the triangulation.
    let centre = s.views[0].centre();
    let ray = (s.entities[0] - centre).normalize();
    let off = s.entities[0] + ray * 0.15;
    let pull = |w: f64| {
        let mut p = params(100);
        p.cues.depth_weight = w;
        let est = run_with_c1(&s, p, 6, |t| Some(if t < 2 { s.entities[0] } else { off }));
        (left_hand(&s, &est[5].mean) - s.entities[0]).dot(&ray)
    };
    let (paper, weak) = (pull(1.0), pull(0.2));
    // With the paper's isotropic d_i the hand follows c_1 along the ray (measured:
    // 13.5 mm after 4 frames); with 0.2 the along-ray term is 25 times weaker and the
    // edge cue holds the hand (measured: -1.5 mm).
    assert!(paper > 0.008, "paper: {paper} m along the ray");
    assert!(
        weak.abs() < 0.005,
        "depth weight 0.2: {weak} m along the ray"
    );
}

/// `c_1` moved 15 cm forward (towards the cameras, −x) and up from the true left hand
/// (elbow at 0.9 rad: the arm reaches it by straightening and raising), in frames ≥ 2.
fn moved_c1(scene: &Scene) -> Point3<f64> {
    scene.entities[0] + nalgebra::Vector3::new(-1.0, 0.0, 1.0).normalize() * 0.15
}

fn guided(particles: usize, fraction: f64) -> FilterParams {
    let mut p = params(particles);
    p.guided_fraction = fraction;
    p.guided_step = 1.0;
    p
}

#[test]
fn the_guided_proposal_pulls_the_hand_onto_a_moved_c_1() {
    let s = scene();
    let target = moved_c1(&s);
    let c1 = |t: usize| Some(if t < 2 { s.entities[0] } else { target });
    let off = |fraction: f64| {
        let est = run_with_c1(&s, guided(100, fraction), 5, c1);
        (left_hand(&s, &est[4].mean) - target).norm()
    };
    // Three frames (2, 3, 4) after the move. Measured (seed 11; seeds 1, 2, 3, 99
    // alike): without guidance the edge cue of the unmoved edge maps holds the hand,
    // 14.5 cm from c_1 (14.0–14.5 cm over the seeds); with half the particles guided it
    // is 2.2 mm away (1.0–2.2 mm).
    let (plain, with_guide) = (off(0.0), off(0.5));
    assert!(plain > 0.1, "unguided: {plain} m from c_1");
    assert!(
        with_guide < 0.5 * plain && with_guide < 0.03,
        "guided {with_guide} m vs unguided {plain} m from c_1"
    );
}

#[test]
fn the_guided_proposal_does_not_depend_on_the_thread_count() {
    let s = scene();
    let target = moved_c1(&s);
    let go = |threads: usize, fraction: f64| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        // 100 particles: four blocks of the prediction to spread over the threads.
        pool.install(|| {
            run_with_c1(&s, guided(100, fraction), 4, |t| {
                Some(if t < 2 { s.entities[0] } else { target })
            })
        })
    };
    let one = go(1, 0.5);
    assert_eq!(one, go(2, 0.5));
    // The guided particles were there: without them the estimates differ.
    assert_ne!(one, go(1, 0.0));
}

#[test]
fn bad_guided_proposal_and_base_velocity_settings_are_rejected() {
    let body = UpperBody::paper().unwrap();
    for v in [-0.1, 1.1, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut p = params(10);
        p.guided_fraction = v;
        assert!(
            matches!(
                ParticleFilter::new(body.clone(), p, 1),
                Err(Error::InvalidParameter {
                    name: "guided_fraction",
                    ..
                })
            ),
            "guided_fraction {v}"
        );
        let mut p = params(10);
        p.guided_step = v;
        assert!(
            matches!(
                ParticleFilter::new(body.clone(), p, 1),
                Err(Error::InvalidParameter {
                    name: "guided_step",
                    ..
                })
            ),
            "guided_step {v}"
        );
    }
    for v in [-0.5, f64::NAN, f64::INFINITY] {
        let mut p = params(10);
        p.base_velocity_factor = v;
        assert!(
            matches!(
                ParticleFilter::new(body.clone(), p, 1),
                Err(Error::InvalidParameter {
                    name: "base_velocity_factor",
                    ..
                })
            ),
            "base_velocity_factor {v}"
        );
    }
    // The ends of [0, 1] are allowed, as is a constant-velocity base.
    for (fraction, step) in [(0.0, 0.0), (1.0, 1.0), (0.0, 1.0), (1.0, 0.0)] {
        let mut p = params(10);
        p.guided_fraction = fraction;
        p.guided_step = step;
        p.base_velocity_factor = 1.0;
        assert!(
            ParticleFilter::new(body.clone(), p, 1).is_ok(),
            "fraction {fraction}, step {step}"
        );
    }
}

/// As [`run_with_c1`], from the configuration `start` instead of the true pose.
fn run_with_c1_from(
    scene: &Scene,
    params: FilterParams,
    start: &[f64],
    frames: usize,
    c1: impl Fn(usize) -> Option<Point3<f64>>,
) -> Vec<mocap_pf::Estimate> {
    let mut f = ParticleFilter::new(scene.body.clone(), params, 11).unwrap();
    f.initialise_at(start).unwrap();
    let views = [
        ViewObservation {
            view: &scene.views[0],
            gradient: MapRef::new(&scene.maps[0], W, H).unwrap(),
            foreground: None,
        },
        ViewObservation {
            view: &scene.views[1],
            gradient: MapRef::new(&scene.maps[1], W, H).unwrap(),
            foreground: None,
        },
    ];
    (0..frames)
        .map(|t| {
            let mut entities = scene.entities.map(Some);
            entities[0] = c1(t);
            f.step(&Observation {
                views: &views,
                entities,
            })
            .unwrap()
        })
        .collect()
}

/// The validation gate applies only once the part is locked. A filter started with
/// the left arm raised forward (shoulder flexion 1.8 rad, elbow straight: `f_1` 0.69 m
/// from the true hand, by forward kinematics) and `c_1` the true hand, with a 0.4 m
/// gate: the estimate stays more than 0.4 m from `c_1` for the first frames (measured:
/// 0.68 m after frame 0, 0.42 m after frame 5), so a gate that always applied would
/// drop `c_1` in frames 1..=3 (`gate_release_frames` = 3) — unlocked, nothing is
/// gated and the distance cue pulls the hand onto `c_1` (measured: 6 cm after 20
/// frames). Once the estimate has ended a frame within 0.25 · 0.4 = 0.1 m of `c_1`
/// the part is locked: `c_1` then jumping 0.6 m to the side (frames 20..) is gated for
/// 3 frames, let through from the 4th (the part is unlocked again), and not gated
/// after.
#[test]
fn the_gate_spares_a_far_start_and_applies_once_the_hand_is_locked() {
    let s = scene();
    let m = s.body.model();
    let mut start = s.q.clone();
    start[m.dof_index("l_shoulder_flex").unwrap()] = 1.8;
    start[m.dof_index("l_elbow_flex").unwrap()] = 0.0;
    let gate = 0.4;
    let d0 = (left_hand(&s, &start) - s.entities[0]).norm();
    assert!(d0 > gate + 0.2, "the start is {d0} m from c_1");
    let mut p = params(100);
    p.entity_gate_m = Some(gate);
    p.gate_release_frames = 3;
    let jump = s.entities[0] + nalgebra::Vector3::new(0.0, 0.6, 0.0);
    let c1 = |t: usize| Some(if t < 20 { s.entities[0] } else { jump });
    let est = run_with_c1_from(&s, p, &start, 27, c1);
    let f1 = |t: usize| left_hand(&s, &est[t].mean);

    // Unlocked: nothing gated although the last estimate was beyond the gate.
    for t in 1..=3 {
        let d = (c1(t).unwrap() - f1(t - 1)).norm();
        assert!(d > gate, "frame {t}: c_1 {d} m from the last f_1");
    }
    for (t, e) in est.iter().enumerate().take(20) {
        assert_eq!(e.gated, [false; 3], "frame {t}");
    }
    let took = (f1(19) - s.entities[0]).norm();
    assert!(took < 0.1, "the hand is {took} m from c_1 after 20 frames");
    assert!(
        (0..20).any(|t| (f1(t) - s.entities[0]).norm() <= 0.25 * gate),
        "never within the lock distance"
    );

    // Locked: the jump is gated for gate_release_frames frames, then let through.
    for t in 20..23 {
        let d = (jump - f1(t - 1)).norm();
        assert!(d > gate, "frame {t}: c_1 {d} m from the last f_1");
    }
    for (t, e) in est.iter().enumerate().skip(20) {
        assert_eq!(e.gated, [(20..23).contains(&t), false, false], "frame {t}");
    }
}
