#![allow(clippy::unwrap_used, missing_docs)]
// SCRATCH review probes — delete before finishing.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use oac_core::rng_from_seed;
use robot_model::{BodyShapes, Frame, IkParams, IkSolver, IkTarget, Model, Posture};
use std::panic::{catch_unwind, AssertUnwindSafe};

fn load(file: &str) -> Model {
    Model::from_urdf_file(format!(
        "{}/../../datasets/models/{file}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

fn probe(label: &str, urdf: &str) {
    let r = catch_unwind(|| Model::from_urdf_str(urdf).map(|m| (m.dof(), m.links().len())));
    match r {
        Ok(Ok(x)) => println!("PROBE {label}: OK {x:?}"),
        Ok(Err(e)) => println!("PROBE {label}: ERR {e}"),
        Err(_) => println!("PROBE {label}: PANIC"),
    }
}

fn rob(body: &str) -> String {
    format!(r#"<robot name="r">{body}</robot>"#)
}

const L: &str = r#"<link name="a"/><link name="b"/>"#;

#[test]
fn urdf_probes() {
    let rev = |extra: &str| {
        rob(&format!(
            r#"{L}<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>{extra}</joint>"#
        ))
    };
    probe(
        "limit lower==upper",
        &rev(r#"<limit lower="0.5" upper="0.5" effort="1" velocity="1"/>"#),
    );
    probe(
        "limit NaN",
        &rev(r#"<limit lower="NaN" upper="1" effort="1" velocity="1"/>"#),
    );
    probe(
        "limit inf both",
        &rev(r#"<limit lower="-inf" upper="inf" effort="1" velocity="1"/>"#),
    );
    probe(
        "limit huge",
        &rev(r#"<limit lower="-1e308" upper="1e308" effort="1" velocity="1"/>"#),
    );
    probe(
        "limit only effort/vel v1.0",
        &rev(r#"<limit effort="1" velocity="1"/>"#),
    );
    probe(
        "all-zero limit",
        &rev(r#"<limit lower="0" upper="0" effort="0" velocity="0"/>"#),
    );
    probe(
        "axis inf",
        &rob(&format!(
            r#"{L}<joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="inf 0 0"/></joint>"#
        )),
    );
    probe(
        "axis huge",
        &rob(&format!(
            r#"{L}<joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="1e200 1e200 0"/></joint>"#
        )),
    );
    probe(
        "axis tiny",
        &rob(&format!(
            r#"{L}<joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="1e-13 0 0"/></joint>"#
        )),
    );
    probe(
        "axis 2 comps",
        &rob(&format!(
            r#"{L}<joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 1"/></joint>"#
        )),
    );
    probe(
        "axis garbage token",
        &rob(&format!(
            r#"{L}<joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 x 1 1"/></joint>"#
        )),
    );
    probe(
        "rpy inf",
        &rob(&format!(
            r#"{L}<joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin rpy="inf 0 0"/></joint>"#
        )),
    );
    probe(
        "rpy huge",
        &rob(&format!(
            r#"{L}<joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin rpy="1e300 0 0"/></joint>"#
        )),
    );
    probe(
        "xyz 1e308 chain",
        &rob(
            r#"<link name="a"/><link name="b"/><link name="c"/><joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin xyz="1e308 0 0"/></joint><joint name="k" type="fixed"><parent link="b"/><child link="c"/><origin xyz="1e308 0 0"/></joint>"#,
        ),
    );
    probe(
        "self loop",
        &rob(
            r#"<link name="a"/><link name="b"/><joint name="j" type="fixed"><parent link="a"/><child link="a"/></joint>"#,
        ),
    );
    probe(
        "self loop only",
        &rob(
            r#"<link name="a"/><joint name="j" type="fixed"><parent link="a"/><child link="a"/></joint>"#,
        ),
    );
    probe(
        "child is root",
        &rob(
            r#"<link name="a"/><link name="b"/><joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint><joint name="k" type="fixed"><parent link="b"/><child link="a"/></joint>"#,
        ),
    );
    probe(
        "empty names",
        &rob(
            r#"<link name=""/><link name="b"/><joint name="" type="fixed"><parent link=""/><child link="b"/></joint>"#,
        ),
    );
    probe("missing link name", &rob(r#"<link/><link name="b"/>"#));
    probe(
        "missing joint type",
        &rob(&format!(
            r#"{L}<joint name="j"><parent link="a"/><child link="b"/></joint>"#
        )),
    );
    probe(
        "missing parent",
        &rob(&format!(
            r#"{L}<joint name="j" type="fixed"><child link="b"/></joint>"#
        )),
    );
    probe(
        "spherical",
        &rob(&format!(
            r#"{L}<joint name="j" type="spherical"><parent link="a"/><child link="b"/></joint>"#
        )),
    );
    probe(
        "bogus type",
        &rob(&format!(
            r#"{L}<joint name="j" type="screw"><parent link="a"/><child link="b"/></joint>"#
        )),
    );
    let mimic3 = rob(
        r#"<link name="a"/><link name="b"/><link name="c"/><link name="d"/>
      <joint name="j1" type="continuous"><parent link="a"/><child link="b"/></joint>
      <joint name="j2" type="continuous"><parent link="a"/><child link="c"/><mimic joint="j1"/></joint>
      <joint name="j3" type="continuous"><parent link="a"/><child link="d"/><mimic joint="j2"/></joint>"#,
    );
    probe("mimic chain", &mimic3);
    probe(
        "mimic self",
        &rob(&format!(
            r#"{L}<joint name="j" type="continuous"><parent link="a"/><child link="b"/><mimic joint="j"/></joint>"#
        )),
    );
    probe(
        "mimic nan mult",
        &rob(r#"<link name="a"/><link name="b"/><link name="c"/>
      <joint name="j1" type="continuous"><parent link="a"/><child link="b"/></joint>
      <joint name="j2" type="continuous"><parent link="a"/><child link="c"/><mimic joint="j1" multiplier="NaN"/></joint>"#),
    );
    probe(
        "mimic of floating",
        &rob(r#"<link name="a"/><link name="b"/><link name="c"/>
      <joint name="f" type="floating"><parent link="a"/><child link="b"/></joint>
      <joint name="j2" type="continuous"><parent link="a"/><child link="c"/><mimic joint="f"/></joint>"#),
    );
    probe(
        "mimic of floating _tx",
        &rob(r#"<link name="a"/><link name="b"/><link name="c"/>
      <joint name="f" type="floating"><parent link="a"/><child link="b"/></joint>
      <joint name="j2" type="prismatic"><parent link="a"/><child link="c"/><limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="f_tx"/></joint>"#),
    );
    let geom = |g: &str| {
        rob(&format!(
            r#"<link name="a"><collision><geometry>{g}</geometry></collision></link>"#
        ))
    };
    probe(
        "capsule neg len",
        &geom(r#"<capsule radius="0.1" length="-1"/>"#),
    );
    probe(
        "capsule zero len",
        &geom(r#"<capsule radius="0.1" length="0"/>"#),
    );
    probe("box zero", &geom(r#"<box size="0 1 1"/>"#));
    probe("box 2 comps", &geom(r#"<box size="1 1"/>"#));
    probe("sphere nan", &geom(r#"<sphere radius="NaN"/>"#));
    probe("sphere huge", &geom(r#"<sphere radius="1e200"/>"#));
    probe("cyl no radius", &geom(r#"<cylinder length="1"/>"#));
    probe("mesh no file", &geom(r#"<mesh/>"#));
    probe(
        "no geometry child",
        &rob(r#"<link name="a"><collision><geometry></geometry></collision></link>"#),
    );
    probe(
        "v1.2 one-sided limit",
        &format!(
            r#"<robot name="r" version="1.2">{L}<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" effort="1" velocity="1"/></joint></robot>"#
        ),
    );
    probe(
        "v1.2 no bounds",
        &format!(
            r#"<robot name="r" version="1.2">{L}<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit effort="1" velocity="1"/></joint></robot>"#
        ),
    );
    probe(
        "v1.1 quat zero",
        &format!(
            r#"<robot name="r" version="1.1">{L}<joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin quat_xyzw="0 0 0 0"/></joint></robot>"#
        ),
    );
    probe(
        "v1.1 quat unnormalised",
        &format!(
            r#"<robot name="r" version="1.1">{L}<joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin quat_xyzw="0 0 2 2"/></joint></robot>"#
        ),
    );
    probe(
        "floating name clash",
        &rob(
            r#"<link name="a"/><link name="b"/><link name="f::tx"/><joint name="f" type="floating"><parent link="a"/><child link="b"/></joint>"#,
        ),
    );
    probe(
        "marker dup",
        &rob(
            r#"<link name="a"/><link name="marker_x"/><link name="b"/><link name="marker_x2"/><joint name="j1" type="fixed"><parent link="a"/><child link="marker_x"/></joint><joint name="j2" type="fixed"><parent link="a"/><child link="b"/></joint><joint name="j3" type="fixed"><parent link="b"/><child link="marker_x2"/></joint>"#,
        ),
    );
}

#[test]
fn huge_limits_random_configuration() {
    let urdf = rob(&format!(
        r#"{L}<joint name="j" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1e308" upper="1e308" effort="1" velocity="1"/></joint>"#
    ));
    let m = Model::from_urdf_str(&urdf).unwrap();
    let r = catch_unwind(AssertUnwindSafe(|| {
        m.random_configuration(&mut rng_from_seed(1))
    }));
    println!(
        "PROBE random_configuration huge limits: {}",
        if r.is_ok() { "ok" } else { "PANIC" }
    );
    // via IK restarts
    let mut ik = IkSolver::new(&m, IkParams::default()).unwrap();
    let t = IkTarget::position(1, Vector3::zeros(), Point3::new(1.0, 0.0, 0.0));
    let r = catch_unwind(AssertUnwindSafe(|| {
        ik.solve_with_restarts(&m, &t, &[0.0], 2, &mut rng_from_seed(1))
    }));
    println!(
        "PROBE ik restarts huge limits: {}",
        if r.is_ok() { "ok" } else { "PANIC" }
    );
}

#[test]
fn foreign_state_probes() {
    let arm = load("humanoid_arm_7dof.urdf");
    let tiny = Model::from_urdf_str(&rob(&format!(
        r#"{L}<joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint>"#
    )))
    .unwrap();
    let s_tiny = tiny.new_state();
    let mut jac = arm.new_jacobian();
    let r = catch_unwind(AssertUnwindSafe(|| {
        arm.jacobian_into(&s_tiny, 5, &Vector3::zeros(), Frame::World, &mut jac)
    }));
    println!(
        "PROBE jacobian_into foreign state: {}",
        match r {
            Ok(Ok(())) => "ok".into(),
            Ok(Err(e)) => format!("ERR {e}"),
            Err(_) => "PANIC".into(),
        }
    );
    let r = catch_unwind(AssertUnwindSafe(|| arm.point_position(&s_tiny, 0)));
    println!(
        "PROBE point_position foreign state: {}",
        match r {
            Ok(Ok(_)) => "ok".into(),
            Ok(Err(e)) => format!("ERR {e}"),
            Err(_) => "PANIC".into(),
        }
    );
    let mut q = vec![0.0; 1];
    tiny.clamp(&mut q);
    // solver of another model with the same dof
}

#[test]
fn ik_zero_weight_never_converges() {
    let m = load("humanoid_arm_7dof.urdf");
    let palm = m.point_index("palm").unwrap();
    let (link, offset) = (m.points()[palm].link, m.points()[palm].offset);
    let mut s = m.new_state();
    let mut rng = rng_from_seed(5);
    let params = IkParams {
        weights: [1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        ..IkParams::default()
    };
    let mut ik = IkSolver::new(&m, params).unwrap();
    let mut ok = 0;
    let mut xy_ok = 0;
    for _ in 0..50 {
        let q = m.random_configuration(&mut rng);
        m.forward(&q, &mut s).unwrap();
        let p = s.point_on_link(link, &offset).unwrap();
        let t = IkTarget::position(link, offset, p + Vector3::new(0.0, 0.0, 0.05));
        let start = m.random_configuration(&mut rng);
        let sol = ik.solve(&m, &t, &start).unwrap();
        if sol.converged {
            ok += 1;
        }
        m.forward(&sol.q, &mut s).unwrap();
        let got = s.point_on_link(link, &offset).unwrap();
        if ((got - t.position).xy()).norm() < 1e-4 {
            xy_ok += 1;
        }
    }
    println!("PROBE zero z-weight: converged {ok}/50, xy within tol {xy_ok}/50");
    // pose target with zero rotation weights
    let params = IkParams {
        weights: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0],
        ..IkParams::default()
    };
    let mut ik = IkSolver::new(&m, params).unwrap();
    let mut ok = 0;
    for _ in 0..50 {
        let q = m.random_configuration(&mut rng);
        m.forward(&q, &mut s).unwrap();
        let mut pose = *s.link_pose(link).unwrap();
        pose.rotation = UnitQuaternion::from_euler_angles(0.5, 0.0, 0.0) * pose.rotation;
        let t = IkTarget::pose(link, &pose);
        let sol = ik.solve(&m, &t, &m.random_configuration(&mut rng)).unwrap();
        if sol.converged {
            ok += 1;
        }
    }
    println!("PROBE zero rot weights, pose target: converged {ok}/50");
}

#[test]
fn ik_near_pi() {
    let m = load("humanoid_arm_7dof.urdf");
    let hand = m.link_index("hand").unwrap();
    let mut s = m.new_state();
    let mut rng = rng_from_seed(9);
    let mut ik = IkSolver::new(&m, IkParams::default()).unwrap();
    let mut ok = 0;
    let n = 200;
    for _ in 0..n {
        let q = m.random_configuration(&mut rng);
        m.forward(&q, &mut s).unwrap();
        let target_pose = *s.link_pose(hand).unwrap();
        // start at a configuration whose hand orientation is ~π away: search
        let mut best = None;
        for _ in 0..200 {
            let q0 = m.random_configuration(&mut rng);
            m.forward(&q0, &mut s).unwrap();
            let a = (s.link_pose(hand).unwrap().rotation * target_pose.rotation.inverse()).angle();
            if a > 3.0 {
                best = Some(q0);
                break;
            }
        }
        let Some(q0) = best else { continue };
        let sol = ik
            .solve_with_restarts(&m, &IkTarget::pose(hand, &target_pose), &q0, 10, &mut rng)
            .unwrap();
        if sol.converged {
            ok += 1;
        }
    }
    println!("PROBE near-pi starts: converged {ok}/{n}");
}

#[test]
fn posture_test_vacuity() {
    // Reproduce tests/ik.rs posture test but with the posture gain tiny (≈ no posture):
    // does the assertion still pass?
    let arm_src =
        std::fs::read_to_string(format!("{}/tests/ik.rs", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let start = arm_src.find("r#\"").unwrap() + 3;
    let end = arm_src[start..].find("\"#").unwrap() + start;
    let m = Model::from_urdf_str(&arm_src[start..end]).unwrap();
    let hand = m.link_index("hand").unwrap();
    let mut rng = rng_from_seed(11);
    let mut s = m.new_state();
    let q_goal = m.random_configuration(&mut rng);
    m.forward(&q_goal, &mut s).unwrap();
    let pose = *s.link_pose(hand).unwrap();
    let target = IkTarget::position(
        hand,
        Vector3::zeros(),
        Point3::from(pose.translation.vector),
    );
    let posture: Vec<f64> = vec![0.8, -0.8, 0.5, -1.5, 0.0, 0.0, 0.0];
    let dist = |q: &[f64]| {
        q.iter()
            .zip(&posture)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
    };
    let mut st = q_goal.clone();
    st[0] += 0.05;
    println!(
        "PROBE posture: dist(q_goal) {} dist(start) {}",
        dist(&q_goal),
        dist(&st)
    );
    for gain in [1e-9, 0.2] {
        let params = IkParams {
            posture: Some(Posture {
                q: posture.clone(),
                gain,
            }),
            max_iterations: 200,
            ..IkParams::default()
        };
        let sol = IkSolver::new(&m, params)
            .unwrap()
            .solve(&m, &target, &st)
            .unwrap();
        println!(
            "PROBE posture gain {gain}: converged {} iters {} dist {}",
            sol.converged,
            sol.iterations,
            dist(&sol.q)
        );
    }
    let plain = IkSolver::new(&m, IkParams::default())
        .unwrap()
        .solve(&m, &target, &st)
        .unwrap();
    println!("PROBE posture none from start: dist {}", dist(&plain.q));
}

#[test]
fn shapes_probes() {
    let body = load("human_full_body.urdf");
    println!("PROBE full body links {}", body.links().len());
    let shapes = BodyShapes::new(&body).unwrap();
    let s = body.new_state();
    let poses = shapes.poses(&s).unwrap();
    // poses from another BodyShapes: silent truncation?
    let arm = load("humanoid_arm_7dof.urdf");
    let ash = BodyShapes::new(&arm).unwrap();
    let ap = ash.poses(&arm.new_state()).unwrap();
    let r = shapes.closest_point(&ap, &Point3::new(0.0, 0.0, 0.5));
    println!(
        "PROBE closest_point with foreign poses ({} vs {} shapes): {:?}",
        ap.world_from_local().len(),
        shapes.shape_count(),
        r.map(|c| (c.shape, c.distance))
    );
    let _ = poses;
    let mut v = ash.sample_local(3, &mut rng_from_seed(1));
    let r = catch_unwind(AssertUnwindSafe(|| {
        shapes.retain_exposed(&poses, &mut v, 0.0)
    }));
    println!(
        "PROBE retain_exposed foreign samples: {:?}",
        r.map(|x| x.is_ok()).map_err(|_| "PANIC")
    );
    // huge sphere
    let m = Model::from_urdf_str(&rob(r#"<link name="a"><collision><geometry><sphere radius="1e200"/></geometry></collision><collision><geometry><box size="1e200 1e200 1e200"/></geometry></collision></link>"#)).unwrap();
    let sh = BodyShapes::new(&m).unwrap();
    let r = catch_unwind(AssertUnwindSafe(|| {
        sh.sample_local(100, &mut rng_from_seed(2))
    }));
    println!(
        "PROBE huge shapes sampling: {:?}",
        r.map(|v| (
            v.len(),
            v.iter()
                .filter(|s| !s.local_point.coords.iter().all(|x| x.is_finite()))
                .count()
        ))
        .map_err(|_| "PANIC")
    );
}

#[test]
fn big_model_timing() {
    let n = 20000;
    let mut body = String::from(r#"<link name="l0"/>"#);
    for i in 1..=n {
        body += &format!(
            r#"<link name="l{i}"/><joint name="j{i}" type="continuous"><parent link="l{}"/><child link="l{i}"/><origin xyz="0.01 0 0"/></joint>"#,
            i - 1
        );
    }
    for i in 0..2000 {
        body += &format!(
            r#"<link name="marker_m{i}"/><joint name="mj{i}" type="fixed"><parent link="l{i}"/><child link="marker_m{i}"/></joint>"#
        );
    }
    let t = std::time::Instant::now();
    let m = Model::from_urdf_str(&rob(&body)).unwrap();
    println!(
        "PROBE big model {} links {} dof loaded in {:?}",
        m.links().len(),
        m.dof(),
        t.elapsed()
    );
    let t = std::time::Instant::now();
    for i in 0..2000 {
        m.dof_index(&format!("j{}", i + 1)).unwrap();
    }
    println!("PROBE 2000 dof_index lookups {:?}", t.elapsed());
}

#[test]
fn with_locked_probes() {
    let m = Model::from_urdf_str(&rob(r#"<link name="a"/><link name="b"/><link name="c"/>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="a"/><child link="c"/><axis xyz="0 0 1"/><limit lower="-0.1" upper="0.1" effort="1" velocity="1"/><mimic joint="j1" multiplier="2"/></joint>"#)).unwrap();
    // lock j1 at 0.9 → j2 = 1.8 outside its limit 0.1
    let r = m.with_locked_joints(&[("j1", 0.9)]);
    println!(
        "PROBE lock source making mimic out of limit: {:?}",
        r.as_ref().map(|m| m.dof()).map_err(|e| e.to_string())
    );
    let r = m.with_locked_joints(&[("j1", 0.1), ("j1", 0.2)]);
    println!(
        "PROBE duplicate lock: {:?}",
        r.map(|m| m.dof()).map_err(|e| e.to_string())
    );
    // check_limits on unlocked: mimic limit honoured?
    println!(
        "PROBE check_limits j1=0.9: {:?}",
        m.check_limits(&[0.9]).map_err(|e| e.to_string())
    );
    // IK with respect_limits does not respect mimic limits
    let mut ik = IkSolver::new(&m, IkParams::default()).unwrap();
    let c = m.link_index("b").unwrap();
    let mut s = m.new_state();
    m.forward(&[0.9], &mut s).unwrap();
    let t = IkTarget::pose(c, s.link_pose(c).unwrap());
    let sol = ik.solve(&m, &t, &[0.0]).unwrap();
    println!(
        "PROBE IK mimic limits: converged {} q {:?} check_limits {:?}",
        sol.converged,
        sol.q,
        m.check_limits(&sol.q).map_err(|e| e.to_string())
    );
    let _ = Isometry3::<f64>::identity();
}
