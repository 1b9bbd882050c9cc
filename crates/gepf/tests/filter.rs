//! The gradient-enhanced particle filter (§4.3): merging (step 6) and the covariance of
//! eq. 7 on hand-made particle sets, the filter on noise-free depth data, thread-count
//! independence and bad input.

#![allow(clippy::unwrap_used)]

use gepf::filter::{group_covariance, merge};
use gepf::{ArticulatedBody, DepthFrame, DepthParams, DepthSensor, Error, Gepf, GepfParams};
use nalgebra::{DVector, Point3};
use rand::SeedableRng;

#[test]
fn particles_merge_when_every_joint_angle_is_within_d() {
    // Five particles of 4 entries; entries 0-1 play the global pose (not compared),
    // 2-3 the joint angles. d = 4° = 0.0698 rad.
    let d = 4f64.to_radians();
    let qs = vec![
        vec![0.0, 0.0, 0.10, 0.20],
        vec![5.0, -3.0, 0.13, 0.18], // within d of 0 in both joints (global pose ignored)
        vec![0.0, 0.0, 0.10, 0.28],  // 0.08 rad from 0 in joint 3: not merged with 0
        vec![0.0, 0.0, 0.15, 0.27],  // within d of 2 only
        vec![0.0, 0.0, 0.50, 0.50],  // alone
    ];
    let log_w = [-1.0, -0.5, -2.0, -3.0, -0.1];
    let groups = merge(&qs, &log_w, &[2, 3], d);
    // Visiting order by likelihood: 4, 1, 0, 2, 3. Particle 4 is alone; 1 takes 0 (and
    // not 2: 0.10 rad in joint 3); 2 takes 3.
    assert_eq!(groups, vec![(4, vec![4]), (1, vec![1, 0]), (2, vec![2, 3])]);
    // Exactly d apart does not merge ("less than d").
    let groups = merge(&[vec![0.0], vec![d]], &[0.0, 0.0], &[0], d);
    assert_eq!(groups.len(), 2);
}

#[test]
fn eq7_covariance_of_a_hand_made_group() {
    // Known answer: for pre-descent particles z_j⁻ that differ from the kept particle z
    // only in one joint angle, by +a and -a, eq. 7 gives a² in that joint's diagonal
    // entry and zero elsewhere; with +a and +a, also a² (the mean is not subtracted:
    // eq. 7 is about z, not about the group's mean).
    let body = ArticulatedBody::full_body().unwrap();
    let mut kept = body.model().neutral_configuration();
    kept[body.base_dofs()[0]] = 2.0;
    let k = body.model().dof_index("r_knee_flex").unwrap();
    kept[k] = 0.5;
    let param = 6 + body.joint_dofs().iter().position(|&d| d == k).unwrap();
    let a = 0.03;
    let (mut up, mut down) = (kept.clone(), kept.clone());
    up[k] += a;
    down[k] -= a;
    let sigma = group_covariance(&body, &kept, &[&up, &down]).unwrap();
    for r in 0..body.dof() {
        for c in 0..body.dof() {
            let expected = if r == param && c == param { a * a } else { 0.0 };
            assert!(
                (sigma[(r, c)] - expected).abs() < 1e-15,
                "({r}, {c}) = {}",
                sigma[(r, c)]
            );
        }
    }
    let same = group_covariance(&body, &kept, &[&up, &up]).unwrap();
    assert!((same[(param, param)] - a * a).abs() < 1e-15);
    // A base translation of 5 cm in x and a joint of +a together: the off-diagonal
    // entry is their product.
    let mut both = up.clone();
    both[body.base_dofs()[0]] += 0.05;
    let s = group_covariance(&body, &kept, &[&both]).unwrap();
    assert!((s[(0, param)] - 0.05 * a).abs() < 1e-12);
    assert!((s[(0, 0)] - 0.0025).abs() < 1e-12);
    assert!(matches!(
        group_covariance(&body, &kept, &[]),
        Err(Error::Empty { .. })
    ));
}

/// A standing pose at (2, 0, 0.95) facing a depth camera at the origin.
fn scene() -> (ArticulatedBody, Vec<f64>, DepthSensor) {
    let body = ArticulatedBody::full_body().unwrap();
    let mut q = body.model().neutral_configuration();
    let [tx, _, tz, rz, _, _] = body.base_dofs();
    q[tx] = 2.5;
    q[tz] = 0.95;
    q[rz] = std::f64::consts::PI;
    q[body.model().dof_index("r_shoulder_abd").unwrap()] = 0.6;
    q[body.model().dof_index("r_elbow_flex").unwrap()] = 0.9;
    let camera =
        DepthSensor::look_at(Point3::new(0.0, 0.0, 1.2), Point3::new(2.5, 0.0, 0.9)).unwrap();
    let sensor = DepthSensor::new(
        body.model().clone(),
        DepthParams {
            target_points: 3000,
            depth_sigma_m: 0.0,
            lateral_sigma_m: 0.0,
            ..DepthParams::default()
        },
        camera,
    )
    .unwrap();
    (body, q, sensor)
}

fn capture(body: &ArticulatedBody, sensor: &mut DepthSensor, q: &[f64]) -> DepthFrame {
    let mut state = body.model().new_state();
    body.model().forward(q, &mut state).unwrap();
    let mut frame = DepthFrame::default();
    sensor
        .capture(
            &state,
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(1),
            &mut frame,
        )
        .unwrap();
    frame
}

#[test]
fn the_filter_stays_on_a_static_pose_and_does_not_depend_on_the_thread_count() {
    let (body, q, mut sensor) = scene();
    let frame = capture(&body, &mut sensor, &q);
    assert!(frame.points.len() > 2000, "{} points", frame.points.len());
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            // A static scene: no velocity (with k_v = 1 the noise that the descent
            // cannot see, e.g. the twist of a straight leg, would random-walk).
            // Eight ICP rounds per particle and frame instead of the paper's 2-3:
            // point-to-point ICP converges linearly, and the test asks for < 2°.
            let params = GepfParams {
                particles: 8,
                velocity_factor: 0.0,
                icp: gepf::IcpParams {
                    rounds: 8,
                    ..gepf::IcpParams::default()
                },
                ..GepfParams::default()
            };
            let mut pf = Gepf::new(body.clone(), params, &q, 3).unwrap();
            let mut out = Vec::new();
            for _ in 0..10 {
                out.push(pf.step(&frame.points).unwrap());
            }
            (out, pf.hypotheses().len())
        })
    };
    let (one, m1) = run(1);
    let (two, m2) = run(2);
    assert_eq!(one, two, "1 and 2 threads differ");
    assert_eq!(m1, m2);
    let last = one.last().unwrap();
    // Noise-free points of the true pose: the best hypothesis fits them to a few mm and
    // keeps the arm within 2° (the particles start d = 4° around the truth).
    assert!(last.best_mean_sq_residual.sqrt() < 0.01, "{last:?}");
    for name in ["r_shoulder_abd", "r_elbow_flex", "l_knee_flex"] {
        let k = body.model().dof_index(name).unwrap();
        assert!(
            (last.best[k] - q[k]).abs() < 2f64.to_radians(),
            "{name}: {} vs {}",
            last.best[k],
            q[k]
        );
    }
    assert!(last.hypotheses >= 1 && last.hypotheses <= 8);
}

#[test]
fn bad_input_is_an_error() {
    let (body, q, _) = scene();
    assert!(matches!(
        Gepf::new(
            body.clone(),
            GepfParams {
                particles: 0,
                ..GepfParams::default()
            },
            &q,
            1
        ),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        Gepf::new(body.clone(), GepfParams::default(), &q[..5], 1),
        Err(Error::Robot(_))
    ));
    let mut pf = Gepf::new(body, GepfParams::default(), &q, 1).unwrap();
    assert!(matches!(pf.step(&[]), Err(Error::Empty { .. })));
    assert!(matches!(
        pf.step(&[Point3::new(f64::INFINITY, 0.0, 0.0)]),
        Err(Error::NonFinite { .. })
    ));
    // Nothing was consumed: the filter still holds its initial hypothesis.
    assert_eq!(pf.hypotheses().len(), 1);
    let _ = DVector::<f64>::zeros(1);
}

#[test]
fn systematic_resampling_known_answer() {
    use gepf::filter::systematic_resample;
    // Targets (u + i) / n = 0.125, 0.375, 0.625, 0.875 against the cumulative weights
    // 0.5, 0.75, 1.0: indices 0, 0, 1, 2.
    assert_eq!(
        systematic_resample(&[0.5, 0.25, 0.25], 4, 0.5),
        vec![0, 0, 1, 2]
    );
    // Unnormalised weights give the same draw.
    assert_eq!(
        systematic_resample(&[2.0, 1.0, 1.0], 4, 0.5),
        vec![0, 0, 1, 2]
    );
    assert_eq!(systematic_resample(&[0.0, 0.0], 3, 0.2), vec![0, 0, 0]);
    assert!(systematic_resample(&[], 3, 0.2).is_empty());
}

#[test]
fn condensation_baseline_is_thread_independent_and_stays_near_a_static_pose() {
    use gepf::{Condensation, CondensationParams};
    let (body, q, mut sensor) = scene();
    let frame = capture(&body, &mut sensor, &q);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let params = CondensationParams {
                particles: 30,
                velocity_factor: 0.0,
                sigma_rad: 1f64.to_radians(),
                sigma_m: 0.005,
                ..CondensationParams::default()
            };
            let mut pf = Condensation::new(body.clone(), params, &q, 5).unwrap();
            (0..3)
                .map(|_| pf.step(&frame.points).unwrap())
                .collect::<Vec<_>>()
        })
    };
    let one = run(1);
    assert_eq!(one, run(2), "1 and 2 threads differ");
    // Random search around the truth (σ = 1°, 5 mm): the best particle fits the
    // noise-free points within a few cm (the start pose itself fits them exactly).
    let (_, msd) = one.last().unwrap();
    assert!(msd.sqrt() < 0.03, "RMS distance {}", msd.sqrt());
    assert!(matches!(
        Condensation::new(
            body.clone(),
            CondensationParams {
                particles: 0,
                ..CondensationParams::default()
            },
            &q,
            1
        ),
        Err(Error::InvalidParameter { .. })
    ));
    let mut pf = Condensation::new(body, CondensationParams::default(), &q, 1).unwrap();
    assert!(matches!(pf.step(&[]), Err(Error::Empty { .. })));
}
