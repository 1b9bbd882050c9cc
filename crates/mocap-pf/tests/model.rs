//! The upper-body model: the paper's 14 DOF, the entity points, and the projection of
//! known shapes' silhouette edges (hand-computed pinhole geometry).

#![allow(clippy::unwrap_used)]

use mocap_pf::model::{CameraView, UpperBody};
use mocap_pf::Error;
use nalgebra::{Isometry3, Point2};
use oac_core::{Camera, Intrinsics};
use robot_model::Model;

/// A 640 × 480 camera with f = 500 px at the world origin, looking along the world z
/// (camera frame = world frame).
fn camera() -> Camera {
    let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0).unwrap();
    Camera::new(k, 640, 480, Isometry3::identity()).unwrap()
}

/// A model of one link with one shape (URDF `geometry`) on a floating base, plus the
/// three entity points the model needs.
fn single_shape(geometry: &str, rpy: &str) -> UpperBody {
    let urdf = format!(
        r#"<robot name="t">
  <link name="world"/>
  <link name="body"><collision><origin xyz="0 0 0" rpy="{rpy}"/><geometry>{geometry}</geometry></collision></link>
  <joint name="base" type="floating"><parent link="world"/><child link="body"/></joint>
  <link name="marker_l_palm"/><joint name="j1" type="fixed"><parent link="body"/><child link="marker_l_palm"/><origin xyz="0.1 0 0"/></joint>
  <link name="marker_r_palm"/><joint name="j2" type="fixed"><parent link="body"/><child link="marker_r_palm"/><origin xyz="-0.1 0 0"/></joint>
  <link name="marker_head"/><joint name="j3" type="fixed"><parent link="body"/><child link="marker_head"/><origin xyz="0 -0.2 0"/></joint>
</robot>"#
    );
    UpperBody::from_model(Model::from_urdf_str(&urdf).unwrap()).unwrap()
}

/// Floating-base configuration: translation (x, y, z), no rotation.
fn at(x: f64, y: f64, z: f64) -> Vec<f64> {
    vec![x, y, z, 0.0, 0.0, 0.0]
}

#[test]
fn the_paper_model_has_14_dof_and_its_entities_where_a_body_has_them() {
    let body = UpperBody::paper().unwrap();
    assert_eq!(body.dof(), 14);
    // Trunk (2 boxes, shoulder capsule), neck, head, 2 × (upper arm, forearm, palm):
    // the finger boxes and thumbs are too thin to outline at 320 × 240.
    assert_eq!(body.outlined_shapes(), 11);
    assert_eq!(body.shapes().shape_count(), 17);
    let mut ws = body.new_workspace();
    let q = body.model().neutral_configuration();
    body.pose(&q, &mut ws).unwrap();
    let [left, right, head] = body.entities(&ws).unwrap();
    // Standing neutral pose (docs/models.md): x forward, y left, z up; arms hanging.
    assert!(left.y > 0.15 && right.y < -0.15, "{left} {right}");
    assert!(head.z > left.z + 0.5 && head.z > right.z + 0.5);
    assert!((left.z - right.z).abs() < 1e-9 && (left.x - right.x).abs() < 1e-9);
}

#[test]
fn a_capsule_across_the_view_projects_to_two_parallel_lines() {
    // URDF capsules run along their z: rotate it by 90° about y to lie along the
    // camera's x. Radius 0.1 m, cap centres 1.0 m apart, 2 m in front of the camera.
    let body = single_shape(
        r#"<capsule radius="0.1" length="1.0"/>"#,
        "0 1.5707963267948966 0",
    );
    let view = CameraView::new(&camera(), 0.05).unwrap();
    let mut ws = body.new_workspace();
    body.pose(&at(0.0, 0.0, 2.0), &mut ws).unwrap();
    let n = body.project_edges(&view, 2.0, &mut ws).unwrap();
    // Cap centres at x = ±0.5 m, z = 2 m → u = 320 ± 500·0.5/2 = 195 … 445 (250 px);
    // the sides are f·r/z = 25 px above and below the centre row v = 240.
    assert_eq!(n, 2 * 125, "250 px per side at 2 px spacing");
    for p in ws.edges() {
        assert!(
            (p.y - 240.0).abs() - 25.0 < 1e-9 && (p.y - 240.0).abs() > 25.0 - 1e-9,
            "{p}"
        );
        assert!(p.x > 195.0 && p.x < 445.0, "{p}");
    }
    let above = ws.edges().iter().filter(|p| p.y < 240.0).count();
    assert_eq!(above, 125);
}

#[test]
fn a_receding_capsule_projects_to_a_trapezoid() {
    // Along the optical axis, tilted: from z = 1.5 to z = 2.5 at x = 0.3 m offset
    // in x; the side offsets are f·r/z at each end.
    let body = single_shape(r#"<capsule radius="0.05" length="1.0"/>"#, "0 0 0");
    let view = CameraView::new(&camera(), 0.05).unwrap();
    let mut ws = body.new_workspace();
    body.pose(&at(0.3, 0.0, 2.0), &mut ws).unwrap();
    body.project_edges(&view, 1.0, &mut ws).unwrap();
    // The cap centres project to u = 320 + 500·0.3/z: z = 1.5 → 420, z = 2.5 → 380,
    // both on v = 240, so the side lines are offset in v by ±500·0.05/z: ±16.7 … ±10.
    for p in ws.edges() {
        let t = (420.0 - p.x) / 40.0; // 0 at the near end, 1 at the far end
        assert!((-0.01..=1.01).contains(&t), "{p}");
        let z = 1.5 + t; // u is linear in 1/z, so recover z from u exactly:
        let z_exact = 500.0 * 0.3 / (p.x - 320.0);
        let offset = 25.0 / z_exact;
        assert!(
            ((p.y - 240.0).abs() - offset).abs() < 0.2,
            "{p}: offset {offset} at z {z_exact} (linear guess {z})"
        );
    }
}

#[test]
fn a_sphere_projects_to_a_circle_and_a_box_to_its_hull() {
    let view = CameraView::new(&camera(), 0.05).unwrap();
    let sphere = single_shape(r#"<sphere radius="0.1"/>"#, "0 0 0");
    let mut ws = sphere.new_workspace();
    sphere.pose(&at(0.0, 0.0, 1.0), &mut ws).unwrap();
    let n = sphere.project_edges(&view, 2.0, &mut ws).unwrap();
    // Radius 500·0.1/1 = 50 px: circumference 314 px → 157 samples.
    assert_eq!(n, 157);
    for p in ws.edges() {
        assert!(((p - Point2::new(320.0, 240.0)).norm() - 50.0).abs() < 1e-9);
    }
    // A 0.2 m cube 2 m away, facing the camera: the hull of its 8 corners is the front
    // face's square (near face at z = 1.9 m: 500·0.1/1.9 = 26.3 px half side).
    let cube = single_shape(r#"<box size="0.2 0.2 0.2"/>"#, "0 0 0");
    let mut ws = cube.new_workspace();
    cube.pose(&at(0.0, 0.0, 2.0), &mut ws).unwrap();
    cube.project_edges(&view, 1.0, &mut ws).unwrap();
    let h = 500.0 * 0.1 / 1.9;
    for p in ws.edges() {
        let (dx, dy) = ((p.x - 320.0).abs(), (p.y - 240.0).abs());
        assert!(dx <= h + 1e-9 && dy <= h + 1e-9);
        assert!(
            (dx - h).abs() < 1e-9 || (dy - h).abs() < 1e-9,
            "{p} not on the square"
        );
    }
    assert_eq!(ws.edges().len(), 4 * (2.0 * h).round() as usize);
}

#[test]
fn shapes_behind_the_camera_are_skipped_and_bad_input_is_an_error() {
    let view = CameraView::new(&camera(), 0.05).unwrap();
    let sphere = single_shape(r#"<sphere radius="0.1"/>"#, "0 0 0");
    let mut ws = sphere.new_workspace();
    sphere.pose(&at(0.0, 0.0, -1.0), &mut ws).unwrap();
    assert_eq!(sphere.project_edges(&view, 2.0, &mut ws).unwrap(), 0);
    assert!(matches!(
        sphere.project_edges(&view, 0.0, &mut ws),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        CameraView::new(&camera(), f64::NAN),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        sphere.pose(&[0.0; 3], &mut ws),
        Err(Error::Robot(_))
    ));
    // A model without the entity points is rejected.
    let bare = Model::from_urdf_str(
        r#"<robot name="b"><link name="a"><collision><geometry><sphere radius="0.1"/></geometry></collision></link></robot>"#,
    )
    .unwrap();
    assert!(matches!(UpperBody::from_model(bare), Err(Error::Robot(_))));
}

/// A non-trivial configuration of the paper's model: base moved, yawed, pitched and
/// rolled a little; both arms raised, rotated and bent (every value inside its limits).
fn bent_arms(body: &UpperBody) -> Vec<f64> {
    let mut q = body.model().neutral_configuration();
    q[..6].copy_from_slice(&[1.2, -0.3, 0.95, 0.7, 0.1, -0.05]);
    for (name, v) in [
        ("l_shoulder_flex", 0.6),
        ("l_shoulder_abd", 0.4),
        ("l_shoulder_rot", 0.3),
        ("l_elbow_flex", 1.1),
        ("r_shoulder_flex", 1.2),
        ("r_shoulder_abd", 0.2),
        ("r_shoulder_rot", -0.5),
        ("r_elbow_flex", 0.8),
    ] {
        q[body.model().dof_index(name).unwrap()] = v;
    }
    body.model().check_limits(&q).unwrap();
    q
}

#[test]
fn entity_jacobians_match_finite_differences_of_the_entities() {
    let body = UpperBody::paper().unwrap();
    let q = bent_arms(&body);
    let mut ws = body.new_workspace();
    body.pose(&q, &mut ws).unwrap();
    let entities = body.entities(&ws).unwrap();
    let mut jac = body.new_jacobian();
    assert_eq!((jac.nrows(), jac.ncols()), (6, body.dof()));
    // Known answer: central differences (f(q + h e_k) − f(q − h e_k)) / 2h, h = 1e-6,
    // whose error (truncation O(h²) plus rounding ≈ 1e-16 m / 1e-6) is far below 1e-5.
    let h = 1e-6;
    let mut fd_ws = body.new_workspace();
    let mut entity_at = |q: &[f64], i: usize| {
        body.pose(q, &mut fd_ws).unwrap();
        body.entities(&fd_ws).unwrap()[i]
    };
    for (i, entity) in entities.iter().enumerate() {
        let f = body.entity_jacobian(&ws, i, &mut jac).unwrap();
        assert!((f - entity).norm() < 1e-12, "entity {i}: {f} vs {entity}");
        for k in 0..body.dof() {
            let (mut plus, mut minus) = (q.clone(), q.clone());
            plus[k] += h;
            minus[k] -= h;
            let fd = (entity_at(&plus, i) - entity_at(&minus, i)) / (2.0 * h);
            for r in 0..3 {
                assert!(
                    (jac[(r, k)] - fd[r]).abs() < 1e-5,
                    "entity {i}, dof {k}, row {r}: Jacobian {} vs finite difference {}",
                    jac[(r, k)],
                    fd[r]
                );
            }
        }
    }
    // The comparison is not vacuous: the left hand moves with the left elbow (forearm
    // ≈ 0.25 m plus half the hand: ≥ 5 cm/rad) and not at all with the right arm; the
    // head (on the trunk, neck fixed) moves with the base yaw, not with either arm.
    let col = |jac: &nalgebra::Matrix6xX<f64>, name: &str| {
        let k = body.model().dof_index(name).unwrap();
        jac.fixed_view::<3, 1>(0, k).norm()
    };
    body.entity_jacobian(&ws, 0, &mut jac).unwrap();
    assert!(
        col(&jac, "l_elbow_flex") > 0.05,
        "{}",
        col(&jac, "l_elbow_flex")
    );
    assert_eq!(col(&jac, "r_elbow_flex"), 0.0);
    body.entity_jacobian(&ws, 2, &mut jac).unwrap();
    assert!(jac.fixed_view::<3, 1>(0, 3).norm() > 0.01);
    assert_eq!(col(&jac, "l_shoulder_flex"), 0.0);
    // Entity indices are 0, 1 and 2 only.
    assert!(matches!(
        body.entity_jacobian(&ws, 3, &mut jac),
        Err(Error::InvalidParameter { name: "entity", .. })
    ));
}

/// The convex hull (counter-clockwise, Andrew's monotone chain) of `points`.
fn hull_of(mut points: Vec<Point2<f64>>) -> Vec<Point2<f64>> {
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: Point2<f64>, a: Point2<f64>, b: Point2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut hull: Vec<Point2<f64>> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let ordered: Vec<_> = if pass == 0 {
            points.clone()
        } else {
            points.iter().rev().copied().collect()
        };
        for p in ordered {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Distance from `p` to the segment `a → b`.
fn segment_distance(p: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> f64 {
    let d = b - a;
    let t = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
    (p - (a + d * t)).norm()
}

#[test]
fn a_turned_box_projects_to_the_outline_of_its_corners_hull() {
    // Known answer: the outline of a convex body's projection is the boundary of the
    // convex hull of its projected corners. For boxes turned every which way (and seen
    // from close by, where perspective matters), every sample lies on that boundary, and
    // the samples cover it: their number is the hull's perimeter over the spacing, to
    // within one per outline edge.
    let view = CameraView::new(&camera(), 0.05).unwrap();
    let (hx, hy, hz) = (0.1, 0.16, 0.05);
    let spacing = 1.0;
    for (k, rpy) in [
        [0.0, 0.0, 0.0],
        [0.3, -0.2, 0.1],
        [1.2, 0.7, -0.4],
        [-0.9, 1.4, 2.5],
        [0.0, std::f64::consts::FRAC_PI_2, 0.0],
        [2.8, -0.3, 1.1],
    ]
    .iter()
    .enumerate()
    {
        let cube = single_shape(
            &format!(r#"<box size="{} {} {}"/>"#, 2.0 * hx, 2.0 * hy, 2.0 * hz),
            &format!("{} {} {}", rpy[0], rpy[1], rpy[2]),
        );
        let t = nalgebra::Vector3::new(0.05 * k as f64 - 0.1, 0.03, 0.6 + 0.1 * k as f64);
        let mut ws = cube.new_workspace();
        cube.pose(&at(t.x, t.y, t.z), &mut ws).unwrap();
        cube.project_edges(&view, spacing, &mut ws).unwrap();
        let r = nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        let mut corners = Vec::new();
        for c in 0..8 {
            let s = |bit: usize| if c & bit == 0 { -1.0 } else { 1.0 };
            let p = r * nalgebra::Vector3::new(s(1) * hx, s(2) * hy, s(4) * hz) + t;
            corners.push(Point2::new(
                320.0 + 500.0 * p.x / p.z,
                240.0 + 500.0 * p.y / p.z,
            ));
        }
        let hull = hull_of(corners);
        let ring = || (0..hull.len()).map(|i| (hull[i], hull[(i + 1) % hull.len()]));
        for p in ws.edges() {
            let d = ring()
                .map(|(a, b)| segment_distance(*p, a, b))
                .fold(f64::INFINITY, f64::min);
            assert!(d < 1e-6, "box {k}: sample {p} is {d} px off the hull");
        }
        let perimeter: f64 = ring().map(|(a, b)| (b - a).norm()).sum();
        let n = ws.edges().len() as f64;
        assert!(
            (n - perimeter / spacing).abs() <= hull.len() as f64,
            "box {k}: {n} samples for a {perimeter:.1} px outline"
        );
    }
}

#[test]
fn the_fused_edge_error_equals_the_edge_cue_of_the_projected_samples() {
    use mocap_pf::cues::{edge_error, EdgeForm, MapRef};
    let body = UpperBody::paper().unwrap();
    let q = bent_arms(&body);
    let k = Intrinsics::new(300.0, 300.0, 160.0, 120.0).unwrap();
    // A camera 2.7 m behind the base along the world x, looking along +x (camera x =
    // world −y, camera y = world −z).
    let r = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
        0.0, 0.0, 1.0, //
        -1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0,
    ));
    let pose = Isometry3::from_parts(
        nalgebra::Translation3::new(-1.5, -0.3, 1.2),
        nalgebra::UnitQuaternion::from_rotation_matrix(&r),
    );
    let view = CameraView::new(&Camera::new(k, 320, 240, pose).unwrap(), 0.1).unwrap();
    // A map with values that differ from pixel to pixel.
    let map: Vec<f32> = (0..320 * 240)
        .map(|i| ((i * 7919) % 1000) as f32 / 999.0)
        .collect();
    let map = MapRef::new(&map, 320, 240).unwrap();
    let mut ws = body.new_workspace();
    body.pose(&q, &mut ws).unwrap();
    let n = body.project_edges(&view, 3.0, &mut ws).unwrap();
    assert!(n > 100, "the body is in view ({n} samples)");
    for form in [EdgeForm::Sad, EdgeForm::Ssd] {
        let fused = body.edge_error(&view, 3.0, &map, form, &ws).unwrap();
        let stored = edge_error(&map, ws.edges(), form);
        assert_eq!(fused.to_bits(), stored.to_bits(), "{form:?}");
        assert!(fused > 0.0 && fused < 1.0);
    }
    assert!(matches!(
        body.edge_error(&view, f64::NAN, &map, EdgeForm::Sad, &ws),
        Err(Error::InvalidParameter { .. })
    ));
}
