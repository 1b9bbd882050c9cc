//! Forward kinematics, Jacobians, locking, batch FK and URDF validation.

#![allow(clippy::unwrap_used)] // tests may unwrap (CONVENTIONS.md)

use approx::assert_relative_eq;
use nalgebra::{Isometry3, Point3, Vector3};
use oac_core::rng_from_seed;
use robot_model::{Error, Frame, Model};

mod common;
use common::check_jacobians;

/// Two revolute joints about z, links of 0.5 m and 0.3 m along x: the textbook
/// planar arm, whose tip is at (l1 cos q1 + l2 cos(q1+q2), l1 sin q1 + l2 sin(q1+q2)).
const PLANAR: &str = r#"
<robot name="planar">
  <link name="base"/>
  <link name="upper"/>
  <link name="fore"/>
  <link name="marker_tip"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="2"/>
  </joint>
  <joint name="marker_tip_joint" type="fixed">
    <parent link="fore"/><child link="marker_tip"/>
    <origin xyz="0.3 0 0"/>
  </joint>
</robot>"#;

/// A chain exercising every joint type: floating base, prismatic, continuous, a mimic
/// joint, a fixed offset with rotation, and off-axis joint axes.
const MIXED: &str = r#"
<robot name="mixed">
  <link name="world"/>
  <link name="body"/>
  <link name="slider"/>
  <link name="wheel"/>
  <link name="finger_a"/>
  <link name="finger_b"/>
  <link name="tool"/>
  <joint name="base" type="floating">
    <parent link="world"/><child link="body"/>
    <origin xyz="0.1 0.2 0.9" rpy="0.1 -0.2 0.3"/>
  </joint>
  <joint name="lift" type="prismatic">
    <parent link="body"/><child link="slider"/>
    <origin xyz="0 0.1 0.2" rpy="0 0.5 0"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-0.2" upper="0.4" effort="50" velocity="0.5"/>
  </joint>
  <joint name="spin" type="continuous">
    <parent link="slider"/><child link="wheel"/>
    <origin xyz="0.3 0 0" rpy="1.0 0 0.2"/><axis xyz="1 1 0"/>
  </joint>
  <joint name="fa" type="revolute">
    <parent link="wheel"/><child link="finger_a"/>
    <origin xyz="0.1 0.05 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="fb" type="revolute">
    <parent link="wheel"/><child link="finger_b"/>
    <origin xyz="0.1 -0.05 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
    <mimic joint="fa" multiplier="-1.5" offset="0.1"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="finger_b"/><child link="tool"/>
    <origin xyz="0.05 0.01 0.02" rpy="0.3 0.2 0.1"/>
  </joint>
</robot>"#;

#[test]
fn planar_arm_matches_the_closed_form() {
    let m = Model::from_urdf_str(PLANAR).unwrap();
    assert_eq!(m.dof(), 2);
    assert_eq!(m.dof_names(), vec!["j1", "j2"]);
    let tip = m.point_index("tip").unwrap();
    let mut s = m.new_state();
    for &(q1, q2) in &[(0.0, 0.0), (0.3, -1.1), (2.5, 2.0), (-1.7, 0.4)] {
        m.forward(&[q1, q2], &mut s).unwrap();
        let p = m.point_position(&s, tip).unwrap();
        let expected = Point3::new(
            0.5 * f64::cos(q1) + 0.3 * f64::cos(q1 + q2),
            0.5 * f64::sin(q1) + 0.3 * f64::sin(q1 + q2),
            0.1,
        );
        assert_relative_eq!(p, expected, epsilon = 1e-14);
        // The forearm's orientation is the summed angle about z.
        let fore = m.link_index("fore").unwrap();
        let angle = s.link_pose(fore).unwrap().rotation.angle();
        let wrapped = (q1 + q2).rem_euclid(std::f64::consts::TAU);
        let wrapped = if wrapped > std::f64::consts::PI {
            std::f64::consts::TAU - wrapped
        } else {
            wrapped
        };
        assert_relative_eq!(angle, wrapped, epsilon = 1e-12);
        // Planar Jacobian by hand: ∂x/∂q1 = -y, ∂y/∂q1 = x; ∂/∂q2 from the elbow.
        let mut j = m.new_jacobian();
        m.point_jacobian_into(&s, tip, Frame::World, &mut j)
            .unwrap();
        let (c12, s12) = ((q1 + q2).cos(), (q1 + q2).sin());
        assert_relative_eq!(j[(0, 0)], -expected.y, epsilon = 1e-14);
        assert_relative_eq!(j[(1, 0)], expected.x, epsilon = 1e-14);
        assert_relative_eq!(j[(0, 1)], -0.3 * s12, epsilon = 1e-14);
        assert_relative_eq!(j[(1, 1)], 0.3 * c12, epsilon = 1e-14);
        assert_relative_eq!(j[(5, 0)], 1.0);
        assert_relative_eq!(j[(5, 1)], 1.0);
    }
}

#[test]
fn jacobians_match_finite_differences_for_every_joint_type() {
    let m = Model::from_urdf_str(MIXED).unwrap();
    // floating (6) + lift + spin + fa; fb mimics fa.
    assert_eq!(m.dof(), 9);
    assert_eq!(
        &m.dof_names()[..6],
        &["base_tx", "base_ty", "base_tz", "base_rz", "base_ry", "base_rx"]
    );
    check_jacobians(&m, 7, 20);
    check_jacobians(&Model::from_urdf_str(PLANAR).unwrap(), 8, 20);
}

#[test]
fn mimic_joints_follow_their_source() {
    let m = Model::from_urdf_str(MIXED).unwrap();
    let fb = m.joint_index("fb").unwrap();
    assert!(m.joints()[fb].dof.is_none());
    let mut s = m.new_state();
    let mut q = m.neutral_configuration();
    let fa = m.dof_index("fa").unwrap();
    q[fa] = 0.4;
    m.forward(&q, &mut s).unwrap();
    let wheel = s.link_pose(m.link_index("wheel").unwrap()).unwrap();
    let b = s.link_pose(m.link_index("finger_b").unwrap()).unwrap();
    let rel = wheel.inverse() * b;
    assert_relative_eq!(
        rel.rotation.angle(),
        (-1.5f64 * 0.4 + 0.1).abs(),
        epsilon = 1e-12
    );
    // Strict limits apply to the mimic value too: fa = 1 gives fb = -1.4 (ok), but the
    // limit of fa itself is 1.
    q[fa] = 1.0;
    m.check_limits(&q).unwrap();
    q[fa] = 1.01;
    assert!(
        matches!(m.check_limits(&q), Err(Error::JointOutOfLimit { joint, .. }) if joint == "fa")
    );
    assert!(matches!(m.dof_index("fb"), Err(Error::NotActive { .. })));
}

#[test]
fn locked_joints_give_a_reduced_model_with_the_same_poses() {
    let m = Model::from_urdf_str(MIXED).unwrap();
    let mut rng = rng_from_seed(3);
    let q = m.random_configuration(&mut rng);
    let (lift, fa) = (m.dof_index("lift").unwrap(), m.dof_index("fa").unwrap());
    let r = m
        .with_locked_joints(&[("lift", q[lift]), ("fa", q[fa])])
        .unwrap();
    assert_eq!(r.dof(), m.dof() - 2);
    let qr: Vec<f64> = q
        .iter()
        .enumerate()
        .filter(|(k, _)| *k != lift && *k != fa)
        .map(|(_, v)| *v)
        .collect();
    let (mut s, mut sr) = (m.new_state(), r.new_state());
    m.forward(&q, &mut s).unwrap();
    r.forward(&qr, &mut sr).unwrap();
    for (a, b) in s.link_poses().iter().zip(sr.link_poses()) {
        assert_relative_eq!(a.to_homogeneous(), b.to_homogeneous(), epsilon = 1e-12);
    }
    check_jacobians(&r, 4, 5);
    assert!(matches!(
        m.with_locked_joints(&[("lift", 5.0)]),
        Err(Error::JointOutOfLimit { .. })
    ));
    assert!(matches!(
        m.with_locked_joints(&[("tool_mount", 0.0)]),
        Err(Error::NotActive { .. })
    ));
    assert!(matches!(
        m.with_locked_joints(&[("nope", 0.0)]),
        Err(Error::UnknownJoint { .. })
    ));
}

#[test]
fn batch_fk_equals_sequential_fk_for_any_thread_count() {
    let m = Model::from_urdf_str(MIXED).unwrap();
    let mut rng = rng_from_seed(5);
    let qs: Vec<f64> = (0..200)
        .flat_map(|_| m.random_configuration(&mut rng))
        .collect();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap();
    let a = one.install(|| m.batch_link_poses(&qs)).unwrap();
    let b = three.install(|| m.batch_link_poses(&qs)).unwrap();
    assert_eq!(a, b);
    let mut s = m.new_state();
    for (q, poses) in qs.chunks(m.dof()).zip(&a) {
        m.forward(q, &mut s).unwrap();
        assert_eq!(s.link_poses(), &poses[..]);
    }
    assert!(m.batch_link_poses(&qs[..5]).is_err());
}

#[test]
fn forward_rejects_bad_configurations() {
    let m = Model::from_urdf_str(PLANAR).unwrap();
    let mut s = m.new_state();
    assert!(matches!(
        m.forward(&[0.0], &mut s),
        Err(Error::JointVectorLength {
            expected: 2,
            got: 1
        })
    ));
    assert!(matches!(
        m.forward(&[0.0, f64::NAN], &mut s),
        Err(Error::NonFiniteJoint { joint, .. }) if joint == "j2"
    ));
    let other = Model::from_urdf_str(MIXED).unwrap();
    let mut wrong = other.new_state();
    assert!(matches!(
        m.forward(&[0.0, 0.0], &mut wrong),
        Err(Error::BufferSize { .. })
    ));
    assert!(matches!(
        m.check_limits(&[0.0, 2.6]),
        Err(Error::JointOutOfLimit { joint, value, .. }) if joint == "j2" && value == 2.6
    ));
    let mut out = m.new_jacobian();
    assert!(m
        .jacobian_into(&s, 99, &Vector3::zeros(), Frame::World, &mut out)
        .is_err());
    let base = Isometry3::translation(1.0, 2.0, 3.0);
    m.forward_from(&base, &[0.0, 0.0], &mut s).unwrap();
    let tip = m.point_position(&s, m.point_index("tip").unwrap()).unwrap();
    assert_relative_eq!(tip, Point3::new(1.8, 2.0, 3.1), epsilon = 1e-14);
}

fn err(urdf: &str) -> Error {
    Model::from_urdf_str(urdf).unwrap_err()
}

#[test]
fn malformed_urdf_is_an_error_naming_the_element() {
    let link = |n: &str| format!(r#"<link name="{n}"/>"#);
    let joint = |n: &str, p: &str, c: &str| {
        format!(
            r#"<joint name="{n}" type="revolute"><parent link="{p}"/><child link="{c}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
        )
    };
    let robot = |body: String| format!(r#"<robot name="r">{body}</robot>"#);

    assert!(matches!(err("<robot"), Error::UrdfParse { .. }));
    assert!(matches!(err(&robot(String::new())), Error::NoLinks));
    match err(&robot(format!(
        "{}{}{}",
        link("a"),
        link("b"),
        joint("j", "a", "zz")
    ))) {
        Error::MissingLink { joint, role, link } => {
            assert_eq!((joint.as_str(), role, link.as_str()), ("j", "child", "zz"))
        }
        e => panic!("{e:?}"),
    }
    match err(&robot(format!("{}{}{}", link("a"), link("b"), link("c")))) {
        Error::RootCount { roots } => assert_eq!(roots.len(), 3),
        e => panic!("{e:?}"),
    }
    // a → b → c → b: b has two parents.
    assert!(matches!(
        err(&robot(format!(
            "{}{}{}{}{}{}",
            link("a"),
            link("b"),
            link("c"),
            joint("j1", "a", "b"),
            joint("j2", "b", "c"),
            joint("j3", "c", "b")
        ))),
        Error::MultipleParents { .. }
    ));
    // b ⇄ c cycle beside root a.
    match err(&robot(format!(
        "{}{}{}{}{}",
        link("a"),
        link("b"),
        link("c"),
        joint("j1", "b", "c"),
        joint("j2", "c", "b")
    ))) {
        Error::Cycle { links } => assert_eq!(links, vec!["b".to_string(), "c".to_string()]),
        e => panic!("{e:?}"),
    }
    assert!(matches!(
        err(&robot(format!(
            "{}{}{}",
            link("a"),
            link("a"),
            joint("j", "a", "a")
        ))),
        Error::DuplicateName { what: "link", .. }
    ));
    let zero_axis = robot(format!(
        r#"{}{}<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
        link("a"),
        link("b")
    ));
    assert!(matches!(err(&zero_axis), Error::InvalidAxis { joint, .. } if joint == "j"));
    let no_limit = robot(format!(
        r#"{}{}<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint>"#,
        link("a"),
        link("b")
    ));
    assert!(matches!(err(&no_limit), Error::InvalidValue { element, .. } if element == "j"));
    let inverted = robot(format!(
        r#"{}{}<joint name="j" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>"#,
        link("a"),
        link("b")
    ));
    assert!(matches!(err(&inverted), Error::InvalidValue { .. }));
    let bad_mimic = robot(
        format!(
            r#"{}{}{}<joint name="m" type="revolute"><parent link="a"/><child link="c"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="ghost"/></joint>"#,
            link("a"),
            link("b"),
            link("c")
        ) + "",
    );
    let bad_mimic = bad_mimic.replace("</robot>", &format!("{}</robot>", joint("j", "a", "b")));
    assert!(matches!(err(&bad_mimic), Error::InvalidMimic { joint, .. } if joint == "m"));
    let bad_shape = robot(
        r#"<link name="a"><collision><geometry><sphere radius="-1"/></geometry></collision></link>"#.into(),
    );
    assert!(matches!(err(&bad_shape), Error::InvalidValue { element, .. } if element == "a"));
    let nan_origin = robot(format!(
        r#"{}{}<joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0 NaN 0"/></joint>"#,
        link("a"),
        link("b")
    ));
    assert!(Model::from_urdf_str(&nan_origin).is_err());
    assert!(matches!(
        Model::from_urdf_file("/nonexistent/robot.urdf"),
        Err(Error::Io { .. })
    ));
}

#[test]
fn planar_joints_expand_to_three_dof() {
    let urdf = r#"<robot name="p"><link name="floor"/><link name="puck"/>
      <joint name="slide" type="planar"><parent link="floor"/><child link="puck"/><axis xyz="0 0 1"/></joint>
    </robot>"#;
    let m = Model::from_urdf_str(urdf).unwrap();
    assert_eq!(m.dof_names(), vec!["slide_tu", "slide_tv", "slide_r"]);
    let mut s = m.new_state();
    m.forward(&[0.3, -0.2, 1.0], &mut s).unwrap();
    let p = s.link_pose(m.link_index("puck").unwrap()).unwrap();
    // Motion stays in the plane z = 0 and the rotation is about z.
    assert_relative_eq!(p.translation.z, 0.0, epsilon = 1e-15);
    assert_relative_eq!(
        p.translation.vector.norm(),
        (0.09f64 + 0.04).sqrt(),
        epsilon = 1e-12
    );
    assert_relative_eq!(p.rotation.angle(), 1.0, epsilon = 1e-12);
    check_jacobians(&m, 2, 5);
}

#[test]
fn more_malformed_models_are_named_errors() {
    let rev = |name: &str, p: &str, c: &str, limit: &str| {
        format!(
            r#"<joint name="{name}" type="revolute"><parent link="{p}"/><child link="{c}"/><axis xyz="0 0 1"/>{limit}</joint>"#
        )
    };
    let lim = r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#;
    let robot =
        |body: String| format!(r#"<robot name="r"><link name="a"/><link name="b"/>{body}</robot>"#);
    // Self-loop: b is its own parent; a is the only root and b is unreachable.
    assert!(matches!(
        err(&robot(rev("j", "b", "b", lim))),
        Error::Cycle { .. }
    ));
    // A joint whose child is the root: no link is left without a parent.
    assert!(matches!(
        err(&robot(rev("j1", "a", "b", lim) + &rev("j2", "b", "a", lim))),
        Error::RootCount { roots } if roots.is_empty()
    ));
    // Limits whose range overflows, NaN limits, lower == upper.
    for bad in [
        r#"<limit lower="-1e308" upper="1e308" effort="1" velocity="1"/>"#,
        r#"<limit lower="NaN" upper="1" effort="1" velocity="1"/>"#,
        r#"<limit lower="0.5" upper="0.5" effort="1" velocity="1"/>"#,
    ] {
        assert!(
            matches!(err(&robot(rev("j", "a", "b", bad))), Error::InvalidValue { ref element, .. } if element == "j"),
            "{bad}"
        );
    }
    // A mimic of a mimic.
    let chain = format!(
        r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>{}{}{}</robot>"#,
        rev("j1", "a", "b", lim),
        rev("j2", "b", "c", &format!(r#"{lim}<mimic joint="j1"/>"#)),
        rev("j3", "c", "d", &format!(r#"{lim}<mimic joint="j2"/>"#)),
    );
    assert!(matches!(err(&chain), Error::InvalidMimic { joint, .. } if joint == "j3"));
    // Empty names, negative capsule length, spherical joints.
    assert!(matches!(
        err(r#"<robot name="r"><link name=""/></robot>"#),
        Error::InvalidValue { field: "name", .. }
    ));
    assert!(matches!(
        err(r#"<robot name="r"><link name="a"><collision><geometry><capsule radius="0.1" length="-1"/></geometry></collision></link></robot>"#),
        Error::InvalidValue { element, .. } if element == "a"
    ));
    assert!(matches!(
        err(&robot(r#"<joint name="s" type="spherical"><parent link="a"/><child link="b"/></joint>"#.into())),
        Error::UnsupportedJoint { joint, .. } if joint == "s"
    ));
}

#[test]
fn mimic_followers_limit_their_source() {
    // j2 = 2 j1 with |j2| <= 0.1, so j1 is effectively limited to |j1| <= 0.05.
    let urdf = r#"<robot name="m"><link name="a"/><link name="b"/><link name="c"/>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
        <limit lower="-0.1" upper="0.1" effort="1" velocity="1"/><mimic joint="j1" multiplier="2"/></joint>
    </robot>"#;
    let m = Model::from_urdf_str(urdf).unwrap();
    let l = m.dof_limits(0).unwrap();
    assert_relative_eq!(l.lower, -0.05);
    assert_relative_eq!(l.upper, 0.05);
    let mut q = vec![0.9];
    m.clamp(&mut q);
    assert_eq!(q, vec![0.05]);
    m.check_limits(&q).unwrap();
    assert!(matches!(
        m.with_locked_joints(&[("j1", 0.9)]),
        Err(Error::JointOutOfLimit { .. })
    ));
    assert!(matches!(
        m.with_locked_joints(&[("j1", 0.01), ("j1", 0.02)]),
        Err(Error::DuplicateName { .. })
    ));
    let mut rng = rng_from_seed(1);
    for _ in 0..100 {
        m.check_limits(&m.random_configuration(&mut rng)).unwrap();
    }
}

#[test]
fn states_of_other_models_are_errors_not_panics() {
    let m = Model::from_urdf_str(PLANAR).unwrap();
    let other = Model::from_urdf_str(MIXED).unwrap();
    let s = other.new_state();
    let mut j = m.new_jacobian();
    assert!(matches!(
        m.point_position(&s, 0),
        Err(Error::BufferSize { .. })
    ));
    assert!(matches!(
        m.jacobian_into(&s, 1, &Vector3::zeros(), Frame::World, &mut j),
        Err(Error::BufferSize { .. })
    ));
    assert!(matches!(
        m.point_jacobian_into(&s, 0, Frame::Local, &mut j),
        Err(Error::BufferSize { .. })
    ));
}
