//! Inverse kinematics: convergence, warm starts, limits, posture, unreachable targets.

#![allow(clippy::unwrap_used)] // tests may unwrap (CONVENTIONS.md)

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use oac_core::rng_from_seed;
use robot_model::{IkParams, IkSolver, IkTarget, Model, Posture};

/// An anthropomorphic 7-DOF arm (3-DOF shoulder, elbow, 3-DOF wrist) with human-like
/// limits; link lengths 0.3 m and 0.25 m, hand 0.08 m.
pub const ARM: &str = r#"
<robot name="arm7">
  <link name="base"/><link name="s1"/><link name="s2"/><link name="upper"/>
  <link name="fore"/><link name="w1"/><link name="w2"/><link name="hand"/>
  <joint name="sh_flex" type="revolute"><parent link="base"/><child link="s1"/>
    <axis xyz="0 1 0"/><limit lower="-1.0" upper="3.0" effort="1" velocity="1"/></joint>
  <joint name="sh_abd" type="revolute"><parent link="s1"/><child link="s2"/>
    <axis xyz="1 0 0"/><limit lower="-2.5" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="sh_rot" type="revolute"><parent link="s2"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="0.0" effort="1" velocity="1"/></joint>
  <joint name="wr_pron" type="revolute"><parent link="fore"/><child link="w1"/>
    <origin xyz="0 0 -0.25"/><axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="wr_flex" type="revolute"><parent link="w1"/><child link="w2"/>
    <axis xyz="0 1 0"/><limit lower="-1.2" upper="1.2" effort="1" velocity="1"/></joint>
  <joint name="wr_dev" type="revolute"><parent link="w2"/><child link="hand"/>
    <axis xyz="1 0 0"/><limit lower="-0.4" upper="0.6" effort="1" velocity="1"/></joint>
</robot>"#;

fn reachable_targets(m: &Model, n: usize, seed: u64) -> Vec<(Vec<f64>, Isometry3<f64>)> {
    let hand = m.link_index("hand").unwrap();
    let mut rng = rng_from_seed(seed);
    let mut s = m.new_state();
    (0..n)
        .map(|_| {
            let q = m.random_configuration(&mut rng);
            m.forward(&q, &mut s).unwrap();
            (q, *s.link_pose(hand).unwrap())
        })
        .collect()
}

#[test]
fn full_pose_targets_converge_from_random_starts_with_restarts() {
    let m = Model::from_urdf_str(ARM).unwrap();
    let hand = m.link_index("hand").unwrap();
    let mut solver = IkSolver::new(&m, IkParams::default()).unwrap();
    let mut rng = rng_from_seed(99);
    let targets = reachable_targets(&m, 300, 1);
    let mut ok = 0;
    let mut s = m.new_state();
    for (_, pose) in &targets {
        let start = m.random_configuration(&mut rng);
        let target = IkTarget::pose(hand, pose);
        let sol = solver
            .solve_with_restarts(&m, &target, &start, 10, &mut rng)
            .unwrap();
        if sol.converged {
            ok += 1;
            // The flag is honest: FK of the solution reaches the target.
            m.forward(&sol.q, &mut s).unwrap();
            let got = s.link_pose(hand).unwrap();
            assert!((got.translation.vector - pose.translation.vector).norm() <= 1e-4);
            assert!((got.rotation * pose.rotation.inverse()).angle() <= 1e-3);
            m.check_limits(&sol.q).unwrap();
        }
    }
    assert!(ok >= 297, "{ok}/300 converged");
}

#[test]
fn warm_starts_converge_in_few_iterations() {
    let m = Model::from_urdf_str(ARM).unwrap();
    let hand = m.link_index("hand").unwrap();
    let mut solver = IkSolver::new(&m, IkParams::default()).unwrap();
    let mut s = m.new_state();
    // A smooth trajectory in joint space; track its hand poses from the previous solution.
    let mut q_prev: Vec<f64> = vec![0.5, -0.4, 0.2, -1.2, 0.3, 0.2, 0.1];
    let mut total = 0;
    for k in 1..=50 {
        let t = k as f64 * 0.02;
        let q_true: Vec<f64> = [0.5, -0.4, 0.2, -1.2, 0.3, 0.2, 0.1]
            .iter()
            .enumerate()
            .map(|(i, v)| v + 0.3 * (t * (1.0 + i as f64 * 0.3)).sin())
            .collect();
        m.forward(&q_true, &mut s).unwrap();
        let target = IkTarget::pose(hand, s.link_pose(hand).unwrap());
        let sol = solver.solve(&m, &target, &q_prev).unwrap();
        assert!(sol.converged, "step {k}: {sol:?}");
        total += sol.iterations;
        q_prev = sol.q;
    }
    assert!(
        total <= 50 * 6,
        "{total} iterations for 50 warm-started solves"
    );
}

#[test]
fn position_only_targets_and_local_points() {
    let m = Model::from_urdf_str(ARM).unwrap();
    let hand = m.link_index("hand").unwrap();
    let tip = Vector3::new(0.0, 0.0, -0.08);
    let mut solver = IkSolver::new(&m, IkParams::default()).unwrap();
    let mut rng = rng_from_seed(4);
    let mut s = m.new_state();
    for _ in 0..100 {
        let q = m.random_configuration(&mut rng);
        m.forward(&q, &mut s).unwrap();
        let goal = s.point_on_link(hand, &tip).unwrap();
        let target = IkTarget::position(hand, tip, goal);
        let sol = solver
            .solve_with_restarts(&m, &target, &m.neutral_configuration(), 10, &mut rng)
            .unwrap();
        assert!(sol.converged && sol.position_error <= 1e-4, "{sol:?}");
        assert_eq!(sol.orientation_error, 0.0);
    }
}

#[test]
fn unreachable_targets_return_the_best_effort_unconverged() {
    let m = Model::from_urdf_str(ARM).unwrap();
    let hand = m.link_index("hand").unwrap();
    let mut solver = IkSolver::new(&m, IkParams::default()).unwrap();
    // 2 m in front (flexion about y turns the hanging arm towards -x); the wrist
    // reaches at most 0.55 m from the shoulder.
    let far = Point3::new(-2.0, 0.0, 0.0);
    let target = IkTarget::position(hand, Vector3::zeros(), far);
    let mut rng = rng_from_seed(1);
    let sol = solver
        .solve_with_restarts(&m, &target, &m.neutral_configuration(), 3, &mut rng)
        .unwrap();
    assert!(!sol.converged);
    // Best effort: the arm stretches towards it (wrist at 0.55 m from the shoulder).
    assert!((sol.position_error - (2.0 - 0.55)).abs() < 0.02, "{sol:?}");
    assert_eq!(sol.attempts, 4);
    m.check_limits(&sol.q).unwrap();
}

#[test]
fn posture_term_moves_the_null_space_without_losing_the_task() {
    let m = Model::from_urdf_str(ARM).unwrap();
    let hand = m.link_index("hand").unwrap();
    let (q_goal, pose) = reachable_targets(&m, 1, 11).remove(0);
    let target = IkTarget::position(
        hand,
        Vector3::zeros(),
        Point3::from(pose.translation.vector),
    );
    let posture: Vec<f64> = vec![0.8, -0.8, 0.5, -1.5, 0.0, 0.0, 0.0];
    let plain = IkSolver::new(&m, IkParams::default())
        .unwrap()
        .solve(&m, &target, &q_goal)
        .unwrap();
    // Starting at a solution, plain IK stays put; with a posture term the redundant
    // joints drift towards the posture while the position stays on target.
    let params = IkParams {
        posture: Some(Posture {
            q: posture.clone(),
            gain: 0.2,
        }),
        max_iterations: 200,
        ..IkParams::default()
    };
    let mut with_posture = IkSolver::new(&m, params).unwrap();
    // Start slightly off so there is something to do.
    let mut start = q_goal.clone();
    start[0] += 0.05;
    let sol = with_posture.solve(&m, &target, &start).unwrap();
    assert!(sol.converged, "{sol:?}");
    let dist = |q: &[f64]| {
        q.iter()
            .zip(&posture)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
    };
    assert!(
        dist(&sol.q) < dist(&plain.q),
        "posture {} vs {}",
        dist(&sol.q),
        dist(&plain.q)
    );
}

#[test]
fn bad_settings_and_targets_are_errors() {
    let m = Model::from_urdf_str(ARM).unwrap();
    let hand = m.link_index("hand").unwrap();
    let bad = IkParams {
        position_tolerance: 0.0,
        ..IkParams::default()
    };
    assert!(IkSolver::new(&m, bad).is_err());
    let bad = IkParams {
        weights: [1.0, 1.0, 1.0, -1.0, 1.0, 1.0],
        ..IkParams::default()
    };
    assert!(IkSolver::new(&m, bad).is_err());
    let bad = IkParams {
        posture: Some(Posture {
            q: vec![0.0; 3],
            gain: 0.5,
        }),
        ..IkParams::default()
    };
    assert!(IkSolver::new(&m, bad).is_err());
    let mut solver = IkSolver::new(&m, IkParams::default()).unwrap();
    let q0 = m.neutral_configuration();
    let nan = IkTarget::position(hand, Vector3::zeros(), Point3::new(f64::NAN, 0.0, 0.0));
    assert!(solver.solve(&m, &nan, &q0).is_err());
    let ok = IkTarget::pose(
        hand,
        &Isometry3::from_parts(
            Vector3::new(0.3, 0.0, -0.3).into(),
            UnitQuaternion::identity(),
        ),
    );
    assert!(solver.solve(&m, &ok, &q0[..3]).is_err());
    let wrong_link = IkTarget { link: 99, ..ok };
    assert!(solver.solve(&m, &wrong_link, &q0).is_err());
}

#[test]
fn uncontrolled_axes_are_left_out_of_the_tolerance() {
    let m = Model::from_urdf_str(ARM).unwrap();
    let hand = m.link_index("hand").unwrap();
    let params = IkParams {
        weights: [1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        ..IkParams::default()
    };
    let mut solver = IkSolver::new(&m, params).unwrap();
    let mut rng = rng_from_seed(8);
    let mut s = m.new_state();
    let mut ok = 0;
    for _ in 0..50 {
        let q = m.random_configuration(&mut rng);
        m.forward(&q, &mut s).unwrap();
        // Move the goal 5 cm in z: unreachable in z, irrelevant with weight 0.
        let goal = s.link_pose(hand).unwrap() * Point3::origin() + Vector3::new(0.0, 0.0, 0.05);
        let target = IkTarget::position(hand, Vector3::zeros(), goal);
        let sol = solver
            .solve_with_restarts(&m, &target, &m.neutral_configuration(), 5, &mut rng)
            .unwrap();
        if sol.converged {
            ok += 1;
            m.forward(&sol.q, &mut s).unwrap();
            let p = s.link_pose(hand).unwrap().translation.vector;
            assert!((p.x - goal.x).hypot(p.y - goal.y) <= 1e-4);
        }
    }
    assert!(ok >= 49, "{ok}/50");
    let bad = IkParams {
        initial_damping: 1e4,
        ..IkParams::default()
    };
    assert!(IkSolver::new(&m, bad).is_err());
}
