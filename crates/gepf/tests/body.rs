//! The articulated body of §3: the Jacobian of eqs. 1–2 against finite differences of
//! the forward kinematics for every DOF of both body models, and the damped
//! Gauss-Newton step of eq. 4 on exact correspondences.

#![allow(clippy::unwrap_used)]

use gepf::body::BASE_PARAMS;
use gepf::gauss_newton::{normal_equations, normal_equations_direct, NormalScratch};
use gepf::{ArticulatedBody, Correspondence, Error, GaussNewton, GnParams, Moments};
use nalgebra::{DMatrix, DVector, Point3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A configuration inside the limits, 15 % away from each bound, with the base at
/// (x, y, z) = (2, 0.5, 1) and turned by arbitrary angles.
fn inner_configuration(body: &ArticulatedBody, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let (lower, upper) = body.limits();
    let mut q = vec![0.0; body.dof()];
    for k in 0..body.dof() {
        q[k] = if lower[k].is_finite() && upper[k].is_finite() {
            let span = upper[k] - lower[k];
            lower[k] + span * rng.random_range(0.15..0.85)
        } else {
            rng.random_range(-1.0..1.0)
        };
    }
    let [tx, ty, tz, rz, ry, rx] = body.base_dofs();
    q[tx] = 2.0;
    q[ty] = 0.5;
    q[tz] = 1.0;
    q[rz] = 2.5;
    q[ry] = 0.4;
    q[rx] = -0.3;
    q
}

/// A point on every link with shapes: the centre of its first shape, moved off it.
fn probe_points(body: &ArticulatedBody) -> Vec<(usize, Point3<f64>)> {
    let mut out: Vec<(usize, Point3<f64>)> = Vec::new();
    for s in body.shapes().shapes() {
        if out.iter().any(|(l, _)| *l == s.link()) {
            continue;
        }
        let c = s.link_from_local().translation.vector;
        out.push((s.link(), Point3::from(c + Vector3::new(0.03, -0.02, 0.05))));
    }
    out
}

fn check_jacobian(body: &ArticulatedBody) {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let q = inner_configuration(body, &mut rng);
    let mut ws = body.new_workspace();
    body.pose(&q, &mut ws).unwrap();
    let probes = probe_points(body);
    assert!(probes.len() >= 8, "{} probed links", probes.len());
    let n = body.dof();
    let mut jac = vec![Vector3::zeros(); n];
    let mut scratch = Vec::new();
    let mut ws_fd = body.new_workspace();
    // Known answer: central differences of the forward kinematics through `apply`
    // (the update's own composition), h = 1e-6: truncation O(h²) and rounding ≈ 1e-10
    // m, far below the 1e-6 tolerance.
    let h = 1e-6;
    let mut moving_columns = vec![false; n];
    for (link, local) in &probes {
        let p = ws.state().link_pose(*link).unwrap() * local;
        body.point_jacobian(&ws, *link, &p, &mut scratch, &mut jac)
            .unwrap();
        for k in 0..n {
            let mut at = |sign: f64| {
                let mut delta = vec![0.0; n];
                delta[k] = sign * h;
                let mut qk = q.clone();
                body.apply(&mut qk, &delta, &ws).unwrap();
                body.pose(&qk, &mut ws_fd).unwrap();
                ws_fd.state().link_pose(*link).unwrap() * local
            };
            let fd = (at(1.0) - at(-1.0)) / (2.0 * h);
            assert!(
                (fd - jac[k]).norm() < 1e-6,
                "{}: link {link} parameter {k}: Jacobian {:?}, finite differences {:?}",
                body.model().name(),
                jac[k],
                fd
            );
            moving_columns[k] |= jac[k].norm() > 1e-3;
        }
    }
    // Every parameter moves some probe (no DOF silently dropped from the chains).
    assert!(moving_columns.iter().all(|&m| m), "{moving_columns:?}");
}

#[test]
fn full_body_jacobian_matches_finite_differences_for_every_dof() {
    let body = ArticulatedBody::full_body().unwrap();
    assert_eq!(body.dof(), 24, "the paper's 24 DOF");
    assert_eq!(body.joint_dofs().len() + BASE_PARAMS, 24);
    check_jacobian(&body);
}

#[test]
fn upper_body_jacobian_matches_finite_differences_for_every_dof() {
    let body = ArticulatedBody::upper_body().unwrap();
    check_jacobian(&body);
}

#[test]
fn base_updates_are_world_frame_and_survive_gimbal_lock() {
    let body = ArticulatedBody::full_body().unwrap();
    let mut q = body.model().neutral_configuration();
    let [tx, ty, tz, _rz, ry, _rx] = body.base_dofs();
    q[tx] = 1.0;
    q[ty] = -0.5;
    q[tz] = 0.9;
    // Pitch at +90°: the Euler angles are singular, the relative update is not.
    q[ry] = std::f64::consts::FRAC_PI_2;
    let mut ws = body.new_workspace();
    body.pose(&q, &mut ws).unwrap();
    let base = *ws.state().link_pose(body.base_link()).unwrap();
    let mut delta = vec![0.0; body.dof()];
    delta[..6].copy_from_slice(&[0.1, 0.2, -0.05, 0.3, -0.2, 0.1]);
    body.apply(&mut q, &delta, &ws).unwrap();
    body.pose(&q, &mut ws).unwrap();
    let moved = *ws.state().link_pose(body.base_link()).unwrap();
    let expected_t = base.translation.vector + Vector3::new(0.1, 0.2, -0.05);
    assert!((moved.translation.vector - expected_t).norm() < 1e-12);
    let expected_r =
        nalgebra::UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 0.1)) * base.rotation;
    assert!(moved.rotation.angle_to(&expected_r) < 1e-9);
}

#[test]
fn joint_updates_are_clamped_to_the_limits_and_bad_updates_are_errors() {
    let body = ArticulatedBody::full_body().unwrap();
    let mut q = body.model().neutral_configuration();
    let mut ws = body.new_workspace();
    body.pose(&q, &mut ws).unwrap();
    let k = body.model().dof_index("r_elbow_flex").unwrap();
    let i = body.joint_dofs().iter().position(|&d| d == k).unwrap();
    let mut delta = vec![0.0; body.dof()];
    delta[BASE_PARAMS + i] = 100.0;
    body.apply(&mut q, &delta, &ws).unwrap();
    let (_, upper) = body.limits();
    assert_eq!(q[k], upper[k]);
    delta[0] = f64::NAN;
    assert!(matches!(
        body.apply(&mut q, &delta, &ws),
        Err(Error::NonFinite { index: 0, .. })
    ));
    assert!(matches!(
        body.apply(&mut q, &delta[..3], &ws),
        Err(Error::DimensionMismatch { .. })
    ));
    let bare = robot_model::Model::from_urdf_str(
        r#"<robot name="b"><link name="a"><collision><geometry><sphere radius="0.1"/></geometry></collision></link></robot>"#,
    )
    .unwrap();
    assert!(matches!(
        ArticulatedBody::new(bare),
        Err(Error::Model { .. })
    ));
}

/// Exact correspondences of the model at `q_true`: surface samples of every shape.
fn exact_correspondences(body: &ArticulatedBody, q_true: &[f64], n: usize) -> Vec<Correspondence> {
    let mut ws = body.new_workspace();
    body.pose(q_true, &mut ws).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    body.shapes()
        .sample_local(n, &mut rng)
        .into_iter()
        .map(|s| Correspondence {
            link: s.link,
            local: s.local_point,
            observed: ws.state().link_pose(s.link).unwrap() * s.local_point,
        })
        .collect()
}

#[test]
fn moment_normal_equations_equal_the_point_by_point_sums() {
    let body = ArticulatedBody::full_body().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let q_true = inner_configuration(&body, &mut rng);
    let q = inner_configuration(&body, &mut rng);
    let pairs = exact_correspondences(&body, &q_true, 500);
    let moments = Moments::new(&pairs, body.model().links().len()).unwrap();
    let mut ws = body.new_workspace();
    body.pose(&q, &mut ws).unwrap();
    let n = body.dof();
    // The Euclidean cost of eq. 3 and an anisotropic metric (a depth camera looking
    // along a tilted axis, depth weighted 1/225 of lateral).
    let axis = nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.2, 1.0));
    let r = nalgebra::Rotation3::rotation_between(&Vector3::z(), &axis).unwrap();
    let metric = r.matrix()
        * nalgebra::Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / 225.0))
        * r.matrix().transpose();
    for metric in [None, Some(metric)] {
        let (mut h1, mut g1) = (DMatrix::zeros(n, n), DVector::zeros(n));
        let (mut h2, mut g2) = (DMatrix::zeros(n, n), DVector::zeros(n));
        let c1 = normal_equations(
            &body,
            &moments,
            &ws,
            metric.as_ref(),
            &mut h1,
            &mut g1,
            &mut NormalScratch::default(),
        )
        .unwrap();
        let c2 =
            normal_equations_direct(&body, &pairs, &ws, metric.as_ref(), &mut h2, &mut g2).unwrap();
        assert!(c2 > 0.01, "the poses differ ({c2})");
        let scale = h2.amax();
        assert!((c1 - c2).abs() < 1e-9 * c2, "cost {c1} vs {c2}");
        assert!(
            (&h1 - &h2).amax() < 1e-9 * scale,
            "JᵀJ differs by {}",
            (&h1 - &h2).amax()
        );
        assert!(
            (&g1 - &g2).amax() < 1e-9 * g2.amax(),
            "Jᵀr differs by {}",
            (&g1 - &g2).amax()
        );
    }
    let c2 = normal_equations_direct(
        &body,
        &pairs,
        &ws,
        None,
        &mut DMatrix::zeros(n, n),
        &mut DVector::zeros(n),
    )
    .unwrap();
    assert!((moments.cost(&ws) - c2).abs() < 1e-9 * c2);
}

#[test]
fn gauss_newton_recovers_a_known_pose_from_exact_correspondences() {
    let body = ArticulatedBody::full_body().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let q_true = inner_configuration(&body, &mut rng);
    let pairs = exact_correspondences(&body, &q_true, 2000);
    let moments = Moments::new(&pairs, body.model().links().len()).unwrap();
    // Start 5 cm and 0.1 rad away in every DOF.
    let mut q = q_true.clone();
    for (k, v) in q.iter_mut().enumerate() {
        *v += if k % 2 == 0 { 0.1 } else { -0.1 } * if k < 3 { 0.5 } else { 1.0 };
    }
    let mut ws = body.new_workspace();
    let mut gn = GaussNewton::new(
        &body,
        GnParams {
            max_iterations: 50,
            ..GnParams::default()
        },
    )
    .unwrap();
    let report = gn.solve(&body, &moments, &mut q, &mut ws).unwrap();
    assert!(report.converged, "{report:?}");
    assert!(report.final_cost < 1e-9, "{report:?}");
    // Exact correspondences determine the pose: every DOF back to the truth.
    for k in 0..body.dof() {
        assert!(
            (q[k] - q_true[k]).abs() < 1e-5,
            "dof {k}: {} vs {}",
            q[k],
            q_true[k]
        );
    }
    // No correspondences: an error, not a silent no-op.
    let empty = Moments::new(&[], body.model().links().len()).unwrap();
    assert!(matches!(
        gn.solve(&body, &empty, &mut q, &mut ws),
        Err(Error::Empty { .. })
    ));
    assert!(matches!(
        GaussNewton::new(
            &body,
            GnParams {
                damping: -1.0,
                ..GnParams::default()
            }
        ),
        Err(Error::InvalidParameter { .. })
    ));
}

#[test]
fn the_damping_keeps_an_unobserved_limb_still() {
    // Correspondences on the trunk only: J^T J is singular in every limb joint; the
    // damping (eq. 4) keeps those joints where they are instead of a singular solve.
    let body = ArticulatedBody::full_body().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let q_true = inner_configuration(&body, &mut rng);
    let trunk = body.base_link();
    let pairs: Vec<Correspondence> = exact_correspondences(&body, &q_true, 3000)
        .into_iter()
        .filter(|c| c.link == trunk)
        .collect();
    assert!(pairs.len() > 50);
    let moments = Moments::new(&pairs, body.model().links().len()).unwrap();
    let mut q = q_true.clone();
    q[body.base_dofs()[0]] += 0.05;
    let k = body.model().dof_index("l_knee_flex").unwrap();
    q[k] = q_true[k] + 0.2;
    let mut ws = body.new_workspace();
    let mut gn = GaussNewton::new(&body, GnParams::default()).unwrap();
    gn.solve(&body, &moments, &mut q, &mut ws).unwrap();
    assert!(q.iter().all(|v| v.is_finite()));
    assert!((q[body.base_dofs()[0]] - q_true[body.base_dofs()[0]]).abs() < 1e-4);
    assert!(
        (q[k] - (q_true[k] + 0.2)).abs() < 1e-12,
        "the unobserved knee moved"
    );
}

#[test]
fn fixed_parameters_do_not_move() {
    // The base held fixed (update parameters 0-5), 5 cm off in x: Gauss-Newton leaves
    // its configuration entries exactly as they are and still moves the joints.
    let body = ArticulatedBody::full_body().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let q_true = inner_configuration(&body, &mut rng);
    let pairs = exact_correspondences(&body, &q_true, 2000);
    let moments = Moments::new(&pairs, body.model().links().len()).unwrap();
    let mut q = q_true.clone();
    let tx = body.base_dofs()[0];
    q[tx] += 0.05;
    let k = body.model().dof_index("r_elbow_flex").unwrap();
    q[k] += 0.2;
    let start = q.clone();
    let mut ws = body.new_workspace();
    let mut gn = GaussNewton::new(&body, GnParams::default()).unwrap();
    gn.set_fixed(&[0, 1, 2, 3, 4, 5]).unwrap();
    let report = gn.solve(&body, &moments, &mut q, &mut ws).unwrap();
    assert!(report.final_cost < report.initial_cost);
    for &b in &body.base_dofs() {
        assert_eq!(q[b], start[b], "base entry {b} moved");
    }
    assert!(
        (q[k] - q_true[k]).abs() < 0.5 * 0.2,
        "the elbow moved towards the truth"
    );
    assert!(matches!(
        gn.set_fixed(&[body.dof()]),
        Err(Error::OutOfRange { .. })
    ));
}

#[test]
fn a_bad_residual_metric_is_an_error() {
    let body = ArticulatedBody::full_body().unwrap();
    let mut gn = GaussNewton::new(&body, GnParams::default()).unwrap();
    let mut m = nalgebra::Matrix3::identity();
    m[(0, 1)] = 0.5;
    assert!(matches!(
        gn.set_metric(Some(m)),
        Err(Error::InvalidParameter { .. })
    ));
    m[(0, 1)] = f64::NAN;
    assert!(matches!(
        gn.set_metric(Some(m)),
        Err(Error::NonFinite { .. })
    ));
    assert!(gn.metric().is_none(), "a rejected metric is not kept");
    gn.set_metric(Some(nalgebra::Matrix3::from_diagonal_element(2.0)))
        .unwrap();
    assert!(gn.metric().is_some());
}
