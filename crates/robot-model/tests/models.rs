//! The shipped models (datasets/models/): degrees of freedom, markers, anatomy,
//! Jacobians against finite differences, the reduced 14-DOF tracker model, and IK
//! success on the 7-DOF arm.

#![allow(clippy::unwrap_used)] // tests may unwrap (CONVENTIONS.md)

mod common;
use common::{check_jacobians, load};
use oac_core::rng_from_seed;
use robot_model::{IkParams, IkSolver, IkTarget, Model};

#[test]
fn shipped_models_have_the_papers_degrees_of_freedom() {
    assert_eq!(load("humanoid_arm_7dof.urdf").dof(), 7); // paper 01
    let upper = load("human_upper_body.urdf");
    assert_eq!(upper.dof(), 18); // 14 (paper 04) + 4 wrist joints for the generators
    assert_eq!(load("human_full_body.urdf").dof(), 24); // paper 05
    for marker in [
        "sternum",
        "r_shoulder",
        "r_elbow",
        "r_wrist",
        "r_knuckles",
        "r_index_tip",
        "r_thumb_tip",
    ] {
        upper.point_index(marker).unwrap();
    }
}

/// The upper body with its wrists locked: the 14-DOF model of paper 04.
fn tracker_model() -> Model {
    let upper = load("human_upper_body.urdf");
    let wrists: Vec<&str> = upper
        .dof_names()
        .into_iter()
        .filter(|n| n.contains("wrist"))
        .collect();
    assert_eq!(wrists.len(), 4, "{wrists:?}");
    let locks: Vec<(&str, f64)> = wrists.iter().map(|n| (*n, 0.0)).collect();
    upper.with_locked_joints(&locks).unwrap()
}

#[test]
fn reduced_upper_body_has_fourteen_dof() {
    let m = tracker_model();
    assert_eq!(m.dof(), 14);
    let names = m.dof_names();
    assert_eq!(names.iter().filter(|n| n.starts_with("base_")).count(), 6);
    check_jacobians(&m, 21, 3);
}

#[test]
fn jacobians_of_all_shipped_models_match_finite_differences() {
    for (file, seed) in [
        ("humanoid_arm_7dof.urdf", 1),
        ("human_upper_body.urdf", 2),
        ("human_full_body.urdf", 3),
    ] {
        check_jacobians(&load(file), seed, 5);
    }
}

#[test]
fn neutral_pose_is_anatomically_plausible() {
    let m = load("human_full_body.urdf");
    let mut s = m.new_state();
    m.forward(&m.neutral_configuration(), &mut s).unwrap();
    let p = |name: &str| m.point_position(&s, m.point_index(name).unwrap()).unwrap();
    let shoulder_width = (p("r_shoulder") - p("l_shoulder")).norm();
    let upper_arm = (p("r_shoulder") - p("r_elbow")).norm();
    let forearm = (p("r_elbow") - p("r_wrist")).norm();
    let thigh = (p("r_hip") - p("r_knee")).norm();
    let shank = (p("r_knee") - p("r_ankle")).norm();
    // Winter's segment fractions of a 1.75 m body (docs/models.md), ± 3 cm.
    for (got, want) in [
        (shoulder_width, 0.259 * 1.75),
        (upper_arm, 0.186 * 1.75),
        (forearm, 0.146 * 1.75),
        (thigh, 0.245 * 1.75),
        (shank, 0.246 * 1.75),
    ] {
        assert!((got - want).abs() < 0.03, "{got} vs {want}");
    }
    // Standing: head above shoulders above hips above knees above ankles; arms hang.
    assert!(p("head").z > p("r_shoulder").z);
    assert!(p("r_shoulder").z > p("r_hip").z && p("r_hip").z > p("r_knee").z);
    assert!(p("r_knee").z > p("r_ankle").z);
    assert!(p("r_wrist").z < p("r_elbow").z && p("r_elbow").z < p("r_shoulder").z);
    // Right is -y (x forward, y left, z up).
    assert!(p("r_shoulder").y < p("l_shoulder").y);
}

#[test]
fn ik_reaches_99_percent_of_1000_random_reachable_targets_of_the_arm() {
    let m = load("humanoid_arm_7dof.urdf");
    let palm = m.point_index("palm").unwrap();
    let (link, offset) = (m.points()[palm].link, m.points()[palm].offset);
    let mut solver = IkSolver::new(&m, IkParams::default()).unwrap();
    let mut rng = rng_from_seed(2007);
    let mut s = m.new_state();
    let (mut pose_ok, mut pos_ok) = (0, 0);
    let n = 1000;
    for _ in 0..n {
        // Reachable by construction: FK of a random configuration within the limits.
        let q = m.random_configuration(&mut rng);
        m.forward(&q, &mut s).unwrap();
        let world_from_link = *s.link_pose(link).unwrap();
        let start = m.random_configuration(&mut rng);
        let full = IkTarget {
            local_point: offset,
            position: world_from_link * nalgebra::Point3::from(offset),
            ..IkTarget::pose(link, &world_from_link)
        };
        if solver
            .solve_with_restarts(&m, &full, &start, 10, &mut rng)
            .unwrap()
            .converged
        {
            pose_ok += 1;
        }
        let position = IkTarget {
            orientation: None,
            ..full
        };
        if solver
            .solve_with_restarts(&m, &position, &start, 10, &mut rng)
            .unwrap()
            .converged
        {
            pos_ok += 1;
        }
    }
    println!("IK success: full pose {pose_ok}/{n}, position only {pos_ok}/{n}");
    assert!(pose_ok >= 990, "full pose: {pose_ok}/{n}");
    assert!(pos_ok >= 990, "position only: {pos_ok}/{n}");
}
