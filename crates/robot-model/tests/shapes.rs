//! Public API tests of `robot_model::shapes`: closest points against hand-computed
//! answers, FK placement, surface sampling and its area weighting.

use nalgebra::{Point3, Vector3};
use oac_core::rng_from_seed;
use robot_model::shapes::{BodyShapes, LocalSample, ShapePoses, SurfacePoint};
use robot_model::{Error, Model, State};
use std::f64::consts::{FRAC_PI_2, PI};

/// A 2-link arm (all answers below are computed by hand from this layout, q = 0):
/// - `base`: box 0.4 × 0.2 × 0.1 centred at the origin, plus a mesh (skipped);
/// - `j1` (revolute about z at (0, 0, 2)) → `upper`: cylinder r = 0.5, length 1 along
///   z centred on the joint, so it spans z ∈ [1.5, 2.5];
/// - `j2` (revolute about z at (3, 0, 0) in `upper`) → `fore`: capsule r = 0.2,
///   length 1 turned onto x (pitch π/2), so it spans x ∈ [2.3, 3.7] at y = 0, z = 2;
///   sphere r = 0.3 at (0, 2, 0) in `fore`, i.e. world (3, 2, 2).
///
/// No two shapes overlap in any configuration (the sphere's and capsule's sweeps
/// about j2 stay 0.2 m clear of the cylinder).
const ARM: &str = r#"<?xml version="1.0"?>
<robot name="arm">
  <link name="base">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.2 0.1"/></geometry>
    </collision>
    <collision>
      <geometry><mesh filename="package://arm/meshes/base.stl"/></geometry>
    </collision>
  </link>
  <link name="upper">
    <collision>
      <geometry><cylinder radius="0.5" length="1.0"/></geometry>
    </collision>
  </link>
  <link name="fore">
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.2" length="1.0"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 2 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.3"/></geometry>
    </collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <origin xyz="0 0 2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" effort="10" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="upper"/>
    <child link="fore"/>
    <origin xyz="3 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" effort="10" velocity="1"/>
  </joint>
</robot>
"#;

/// Shape indices in `ARM` (link by link, collision order, meshes skipped).
const BOX: usize = 0;
const CYLINDER: usize = 1;
const CAPSULE: usize = 2;
const SPHERE: usize = 3;

struct Arm {
    model: Model,
    shapes: BodyShapes,
    state: State,
    poses: ShapePoses,
}

impl Arm {
    fn new() -> Arm {
        let model = Model::from_urdf_str(ARM).expect("valid URDF");
        let shapes = BodyShapes::new(&model).expect("valid shapes");
        let state = model.new_state();
        let poses = shapes.poses(&state).expect("state fits");
        Arm {
            model,
            shapes,
            state,
            poses,
        }
    }

    fn set(&mut self, q: &[f64]) {
        self.model.forward(q, &mut self.state).expect("valid q");
        self.shapes
            .place(&self.state, &mut self.poses)
            .expect("buffers fit");
    }

    fn closest(&self, p: [f64; 3]) -> SurfacePoint {
        self.shapes
            .closest_point(&self.poses, &Point3::from(p))
            .expect("the arm has shapes")
    }
}

fn close(a: &Point3<f64>, b: [f64; 3], tol: f64) -> bool {
    (a - Point3::from(b)).norm() < tol
}

fn assert_surface(c: &SurfacePoint, shape: usize, point: [f64; 3], normal: [f64; 3], d: f64) {
    assert_eq!(c.shape, shape, "{c:?}");
    assert!(close(&c.point, point, 1e-12), "point {c:?}, want {point:?}");
    assert!(
        (c.normal.into_inner() - Vector3::from(normal)).norm() < 1e-12,
        "normal {c:?}, want {normal:?}"
    );
    assert!((c.distance - d).abs() < 1e-12, "distance {c:?}, want {d}");
}

#[test]
fn counts_areas_and_skipped_meshes() {
    let arm = Arm::new();
    assert_eq!(arm.shapes.link_count(), 3);
    assert_eq!(arm.shapes.shape_count(), 4);
    assert_eq!(arm.shapes.skipped_meshes(), 1);
    let links: Vec<usize> = arm.shapes.shapes().iter().map(|s| s.link()).collect();
    assert_eq!(links, [0, 1, 2, 2]);
    assert_eq!(arm.shapes.shapes()[SPHERE].collision_index(), 1);
    // Hand-computed areas: box 2(ab + bc + ca), cylinder 2πrh + 2πr²,
    // capsule 2πrh + 4πr², sphere 4πr².
    let areas = [
        2.0 * (0.4 * 0.2 + 0.2 * 0.1 + 0.1 * 0.4),
        2.0 * PI * 0.5 * 1.0 + 2.0 * PI * 0.25,
        2.0 * PI * 0.2 * 1.0 + 4.0 * PI * 0.04,
        4.0 * PI * 0.09,
    ];
    for (s, a) in arm.shapes.shapes().iter().zip(areas) {
        assert!((s.area() - a).abs() < 1e-12, "{} vs {a}", s.area());
    }
    assert!((arm.shapes.total_area() - areas.iter().sum::<f64>()).abs() < 1e-12);
}

#[test]
fn closest_points_outside_match_hand_computation() {
    let arm = Arm::new();
    // Sphere at (3, 2, 2), r = 0.3: straight above.
    assert_surface(
        &arm.closest([3.0, 3.0, 2.0]),
        SPHERE,
        [3.0, 2.3, 2.0],
        [0.0, 1.0, 0.0],
        0.7,
    );
    // Box half sizes (0.2, 0.1, 0.05): in front of the +x face and below the -z face.
    assert_surface(
        &arm.closest([1.0, 0.0, 0.0]),
        BOX,
        [0.2, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        0.8,
    );
    assert_surface(
        &arm.closest([0.0, 0.0, -0.5]),
        BOX,
        [0.0, 0.0, -0.05],
        [0.0, 0.0, -1.0],
        0.45,
    );
    // Box corner region: the normal points from the corner to the query point.
    let c = arm.closest([0.5, 0.4, -0.05]);
    let d = (0.3f64 * 0.3 + 0.3 * 0.3).sqrt();
    let r = 1.0 / 2f64.sqrt();
    assert_surface(&c, BOX, [0.2, 0.1, -0.05], [r, r, 0.0], d);
    // Cylinder along world z (proves the y→z axis fix): side and top.
    assert_surface(
        &arm.closest([-2.0, 0.0, 2.0]),
        CYLINDER,
        [-0.5, 0.0, 2.0],
        [-1.0, 0.0, 0.0],
        1.5,
    );
    assert_surface(
        &arm.closest([0.0, -2.0, 2.2]),
        CYLINDER,
        [0.0, -0.5, 2.2],
        [0.0, -1.0, 0.0],
        1.5,
    );
    assert_surface(
        &arm.closest([0.1, 0.0, 3.0]),
        CYLINDER,
        [0.1, 0.0, 2.5],
        [0.0, 0.0, 1.0],
        0.5,
    );
    // The brief's example on the cylinder alone: (2, 0, 2) → (0.5, 0, 2), +x.
    let c = arm
        .shapes
        .closest_point_on_shape(&arm.poses, CYLINDER, &Point3::new(2.0, 0.0, 2.0))
        .expect("shape exists");
    assert_surface(&c, CYLINDER, [0.5, 0.0, 2.0], [1.0, 0.0, 0.0], 1.5);
    assert_eq!(c.link, 1);
    // Capsule along world x from x = 2.5 to 3.5 (cap centres), r = 0.2.
    assert_surface(
        &arm.closest([3.0, 0.0, 3.0]),
        CAPSULE,
        [3.0, 0.0, 2.2],
        [0.0, 0.0, 1.0],
        0.8,
    );
    assert_surface(
        &arm.closest([4.0, 0.0, 2.0]),
        CAPSULE,
        [3.7, 0.0, 2.0],
        [1.0, 0.0, 0.0],
        0.3,
    );
    assert_eq!(arm.closest([4.0, 0.0, 2.0]).link, 2);
}

#[test]
fn points_inside_have_negative_distance_and_outward_normals() {
    let arm = Arm::new();
    // Box: nearest face +z (0.04 away; +x is 0.05 away).
    assert_surface(
        &arm.closest([0.15, 0.0, 0.01]),
        BOX,
        [0.15, 0.0, 0.05],
        [0.0, 0.0, 1.0],
        -0.04,
    );
    // Cylinder: near the side, near the top.
    assert_surface(
        &arm.closest([0.4, 0.0, 2.0]),
        CYLINDER,
        [0.5, 0.0, 2.0],
        [1.0, 0.0, 0.0],
        -0.1,
    );
    assert_surface(
        &arm.closest([0.0, 0.1, 2.45]),
        CYLINDER,
        [0.0, 0.1, 2.5],
        [0.0, 0.0, 1.0],
        -0.05,
    );
    // Capsule and sphere.
    assert_surface(
        &arm.closest([3.0, 0.0, 2.1]),
        CAPSULE,
        [3.0, 0.0, 2.2],
        [0.0, 0.0, 1.0],
        -0.1,
    );
    assert_surface(
        &arm.closest([3.0, 2.0, 2.1]),
        SPHERE,
        [3.0, 2.0, 2.3],
        [0.0, 0.0, 1.0],
        -0.2,
    );
    // Centre of the sphere: some unit normal, depth = radius, a point on the surface.
    let c = arm.closest([3.0, 2.0, 2.0]);
    assert_eq!(c.shape, SPHERE);
    assert!((c.distance + 0.3).abs() < 1e-12);
    assert!((c.normal.norm() - 1.0).abs() < 1e-12);
    assert!(((c.point - Point3::new(3.0, 2.0, 2.0)).norm() - 0.3).abs() < 1e-12);
}

#[test]
fn points_on_the_surface_have_zero_distance_and_face_normals() {
    let arm = Arm::new();
    assert_surface(
        &arm.closest([0.5, 0.0, 2.0]),
        CYLINDER,
        [0.5, 0.0, 2.0],
        [1.0, 0.0, 0.0],
        0.0,
    );
    assert_surface(
        &arm.closest([0.0, 0.2, 2.5]),
        CYLINDER,
        [0.0, 0.2, 2.5],
        [0.0, 0.0, 1.0],
        0.0,
    );
    assert_surface(
        &arm.closest([0.0, -0.1, 0.0]),
        BOX,
        [0.0, -0.1, 0.0],
        [0.0, -1.0, 0.0],
        0.0,
    );
    assert_surface(
        &arm.closest([3.7, 0.0, 2.0]),
        CAPSULE,
        [3.7, 0.0, 2.0],
        [1.0, 0.0, 0.0],
        0.0,
    );
}

#[test]
fn shapes_follow_the_joints() {
    let mut arm = Arm::new();
    // j1 = π/2 turns everything above the base by 90° about z through (0, 0, 2):
    // (x, y) → (−y, x). The capsule now runs along y at x = 0 from y = 2.3 to 3.7,
    // the sphere sits at (−2, 3, 2).
    arm.set(&[FRAC_PI_2, 0.0]);
    assert_surface(
        &arm.closest([0.0, 3.0, 3.0]),
        CAPSULE,
        [0.0, 3.0, 2.2],
        [0.0, 0.0, 1.0],
        0.8,
    );
    assert_surface(
        &arm.closest([0.0, 4.0, 2.0]),
        CAPSULE,
        [0.0, 3.7, 2.0],
        [0.0, 1.0, 0.0],
        0.3,
    );
    let c = arm.closest([-3.0, 3.0, 2.0]);
    assert_eq!(c.shape, SPHERE);
    assert!(close(&c.point, [-2.3, 3.0, 2.0], 1e-12), "{c:?}");
    // j2 = π/2 as well: the sphere turns by π in total about (0, 3, 2): (0, 1, 2).
    arm.set(&[FRAC_PI_2, FRAC_PI_2]);
    assert_surface(
        &arm.closest([0.0, 1.5, 2.0]),
        SPHERE,
        [0.0, 1.3, 2.0],
        [0.0, 1.0, 0.0],
        0.2,
    );
    // The box on the root does not move.
    assert_surface(
        &arm.closest([1.0, 0.0, 0.0]),
        BOX,
        [0.2, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        0.8,
    );
    // A point fixed to the sphere's link keeps its distance whatever the pose.
    let local = Vector3::new(0.0, 2.5, 0.0); // 0.2 beyond the sphere in `fore`
    for q in [[0.3, -1.2], [-2.0, 2.5], [1.0, 0.7]] {
        arm.set(&q);
        let p = arm.state.point_on_link(2, &local).expect("link exists");
        let c = arm.shapes.closest_point(&arm.poses, &p).expect("shapes");
        assert_eq!(c.shape, SPHERE);
        assert!((c.distance - 0.2).abs() < 1e-12);
        let centre = arm
            .state
            .point_on_link(2, &Vector3::new(0.0, 2.0, 0.0))
            .expect("link exists");
        assert!((c.normal.into_inner() - (p - centre) / 0.5).norm() < 1e-12);
    }
}

#[test]
fn batch_matches_single_queries_for_any_thread_count() {
    let mut arm = Arm::new();
    arm.set(&[0.4, -0.9]);
    let points: Vec<Point3<f64>> = (0..3000)
        .map(|i| {
            let t = i as f64;
            Point3::new(
                4.0 * (0.37 * t).sin(),
                4.0 * (0.23 * t).cos(),
                1.0 + 1.5 * (0.11 * t).sin(),
            )
        })
        .collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let mut out = Vec::new();
        pool.install(|| {
            arm.shapes
                .closest_points_into(&arm.poses, &points, &mut out)
        });
        out
    };
    let one = run(1);
    assert_eq!(one, run(4));
    assert_eq!(one.len(), points.len());
    for (p, c) in points.iter().zip(&one) {
        assert_eq!(*c, arm.shapes.closest_point(&arm.poses, p));
        // The chosen shape is the best one (the pruning must not lose it).
        let best = (0..arm.shapes.shape_count())
            .filter_map(|s| arm.shapes.closest_point_on_shape(&arm.poses, s, p))
            .map(|c| c.distance)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(c.map(|c| c.distance), Some(best));
    }
}

#[test]
fn samples_lie_on_the_surfaces_with_matching_normals() {
    let mut arm = Arm::new();
    let local = arm.shapes.sample_local(5000, &mut rng_from_seed(1));
    assert_eq!(local.len(), 5000);
    let mut world = Vec::new();
    for q in [[0.0, 0.0], [1.1, -2.3], [-3.0, 3.0]] {
        arm.set(&q);
        arm.shapes
            .to_world(&arm.state, &local, &mut world)
            .expect("state fits");
        assert_eq!(world.len(), local.len());
        for (s, l) in world.iter().zip(&local) {
            assert_eq!(
                (s.link, s.shape, s.local_point),
                (l.link, l.shape, l.local_point)
            );
            let c = arm
                .shapes
                .closest_point(&arm.poses, &s.point)
                .expect("shapes");
            assert!(c.distance.abs() < 1e-9, "{s:?} → {c:?}");
            assert_eq!(c.shape, s.shape);
            assert!((c.normal.into_inner() - s.normal.into_inner()).norm() < 1e-9);
            let back = arm
                .state
                .point_on_link(s.link, &s.local_point.coords)
                .expect("link");
            assert!((back - s.point).norm() < 1e-12);
        }
    }
    // sample_surface = sample_local + to_world with the same generator.
    let direct = arm
        .shapes
        .sample_surface(&arm.state, 5000, &mut rng_from_seed(1))
        .expect("state fits");
    assert_eq!(direct, world);
}

#[test]
fn sampling_is_area_weighted_and_uniform() {
    let arm = Arm::new();
    let n = 20_000;
    let samples = arm.shapes.sample_local(n, &mut rng_from_seed(7));
    let total = arm.shapes.total_area();
    let within_3_sigma = |count: usize, of: usize, p: f64| {
        let f = count as f64 / of as f64;
        let sigma = (p * (1.0 - p) / of as f64).sqrt();
        assert!(
            (f - p).abs() < 3.0 * sigma,
            "fraction {f}, expected {p} ± {}",
            3.0 * sigma
        );
    };
    for (i, s) in arm.shapes.shapes().iter().enumerate() {
        let count = samples.iter().filter(|x| x.shape == i).count();
        within_3_sigma(count, n, s.area() / total);
    }
    // Within the cylinder (link frame = shape frame, z axis): caps get
    // 2πr² / (2πrh + 2πr²) = r / (h + r) = 1/3 of its samples.
    let cyl: Vec<&LocalSample> = samples.iter().filter(|x| x.shape == CYLINDER).collect();
    let caps = cyl
        .iter()
        .filter(|x| (x.local_point.z.abs() - 0.5).abs() < 1e-12)
        .count();
    within_3_sigma(caps, cyl.len(), 1.0 / 3.0);
    // Within the box: the two 0.4 × 0.2 faces (normal ±z) hold 0.08 / 0.14 of the area.
    let boxed: Vec<&LocalSample> = samples.iter().filter(|x| x.shape == BOX).collect();
    let z_faces = boxed
        .iter()
        .filter(|x| x.local_normal.z.abs() > 0.5)
        .count();
    within_3_sigma(z_faces, boxed.len(), 0.08 / 0.14);
    // On the sphere, normals are uniform on S²: each axis band [0, 0.5] of a
    // component holds a quarter (Archimedes), the mean is 0.
    let sph: Vec<&LocalSample> = samples.iter().filter(|x| x.shape == SPHERE).collect();
    for axis in 0..3 {
        let band = sph
            .iter()
            .filter(|x| (0.0..0.5).contains(&x.local_normal[axis]))
            .count();
        within_3_sigma(band, sph.len(), 0.25);
    }
    // Capsule hemispheres: 4πr² / (2πrh + 4πr²) = 2r / (h + 2r) = 0.4 / 1.4.
    let cap: Vec<&LocalSample> = samples.iter().filter(|x| x.shape == CAPSULE).collect();
    let ends = cap
        .iter()
        .filter(|x| (x.local_point.x.abs() - 0.5) > 1e-12)
        .count();
    within_3_sigma(ends, cap.len(), 0.4 / 1.4);
}

#[test]
fn sampling_is_deterministic() {
    let arm = Arm::new();
    let a = arm.shapes.sample_local(500, &mut rng_from_seed(42));
    let b = arm.shapes.sample_local(500, &mut rng_from_seed(42));
    let c = arm.shapes.sample_local(500, &mut rng_from_seed(43));
    assert_eq!(a, b);
    assert_ne!(a, c);
    let q1 = arm.shapes.sample_local_quasi(300);
    assert_eq!(q1, arm.shapes.sample_local_quasi(300));
    assert_eq!(q1.len(), 300);
    // Quasi samples lie on the surfaces too.
    let mut world = Vec::new();
    arm.shapes
        .to_world(&arm.state, &q1, &mut world)
        .expect("fits");
    for s in &world {
        let c = arm
            .shapes
            .closest_point(&arm.poses, &s.point)
            .expect("shapes");
        assert!(c.distance.abs() < 1e-9);
    }
    // n = 0 gives nothing.
    assert!(arm.shapes.sample_local(0, &mut rng_from_seed(1)).is_empty());
    assert!(arm.shapes.sample_local_quasi(0).is_empty());
    let none = arm
        .shapes
        .sample_surface(&arm.state, 0, &mut rng_from_seed(1))
        .expect("fits");
    assert!(none.is_empty());
}

#[test]
fn models_without_shapes_give_nothing() {
    let urdf = r#"<robot name="bare">
      <link name="a"/>
      <link name="b">
        <collision><geometry><mesh filename="b.dae" scale="1 1 1"/></geometry></collision>
      </link>
      <joint name="j" type="continuous">
        <parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      </joint>
    </robot>"#;
    let model = Model::from_urdf_str(urdf).expect("valid URDF");
    let shapes = BodyShapes::new(&model).expect("no shapes is fine");
    assert_eq!((shapes.shape_count(), shapes.skipped_meshes()), (0, 1));
    assert_eq!(shapes.total_area(), 0.0);
    let state = model.new_state();
    let poses = shapes.poses(&state).expect("fits");
    assert!(shapes.closest_point(&poses, &Point3::origin()).is_none());
    let mut out = Vec::new();
    shapes.closest_points_into(&poses, &[Point3::origin(); 3], &mut out);
    assert_eq!(out, vec![None; 3]);
    assert!(shapes.sample_local(10, &mut rng_from_seed(1)).is_empty());
    assert!(shapes.sample_local_quasi(10).is_empty());
    let samples = shapes
        .sample_surface(&state, 10, &mut rng_from_seed(1))
        .expect("fits");
    assert!(samples.is_empty());
}

#[test]
fn bad_input_is_an_error_or_none_not_a_panic() {
    let arm = Arm::new();
    // A state of another model.
    let other =
        Model::from_urdf_str(r#"<robot name="one"><link name="a"/></robot>"#).expect("valid URDF");
    let other_state = other.new_state();
    let mut poses = arm.shapes.new_poses();
    assert!(matches!(
        arm.shapes.place(&other_state, &mut poses),
        Err(Error::BufferSize { .. })
    ));
    assert!(matches!(
        arm.shapes
            .sample_surface(&other_state, 3, &mut rng_from_seed(1)),
        Err(Error::BufferSize { .. })
    ));
    // A pose buffer of other shapes.
    let other_shapes = BodyShapes::new(&other).expect("no shapes");
    let mut small = other_shapes.new_poses();
    assert!(matches!(
        arm.shapes.place(&arm.state, &mut small),
        Err(Error::BufferSize { .. })
    ));
    assert!(arm
        .shapes
        .closest_point(&small, &Point3::origin())
        .is_none());
    // Non-finite points and unknown shapes.
    let nan = Point3::new(f64::NAN, 0.0, 0.0);
    assert!(arm.shapes.closest_point(&arm.poses, &nan).is_none());
    let inf = Point3::new(0.0, f64::INFINITY, 0.0);
    assert!(arm.shapes.closest_point(&arm.poses, &inf).is_none());
    assert!(arm
        .shapes
        .closest_point_on_shape(&arm.poses, 99, &Point3::origin())
        .is_none());
    // A bad margin.
    let mut samples = arm.shapes.sample_local(3, &mut rng_from_seed(1));
    assert!(matches!(
        arm.shapes.retain_exposed(&arm.poses, &mut samples, -1.0),
        Err(Error::InvalidParameter { .. })
    ));
}

#[test]
fn buried_samples_are_removed() {
    // Two unit spheres 1 m apart: the part of each inside the other is the cap beyond
    // the bisecting plane, a quarter of its area (Archimedes: (1 − 0.5) / 2).
    let urdf = r#"<robot name="pair"><link name="a">
      <collision><geometry><sphere radius="1"/></geometry></collision>
      <collision><origin xyz="1 0 0"/><geometry><sphere radius="1"/></geometry></collision>
    </link></robot>"#;
    let model = Model::from_urdf_str(urdf).expect("valid URDF");
    let shapes = BodyShapes::new(&model).expect("valid");
    let state = model.new_state();
    let poses = shapes.poses(&state).expect("fits");
    let n = 20_000;
    let mut samples = shapes.sample_local(n, &mut rng_from_seed(3));
    shapes
        .retain_exposed(&poses, &mut samples, 0.0)
        .expect("valid margin");
    let kept = samples.len() as f64 / n as f64;
    let sigma = (0.75f64 * 0.25 / n as f64).sqrt();
    assert!((kept - 0.75).abs() < 3.0 * sigma, "kept {kept}");
    for s in &samples {
        let centre_other = if s.shape == 0 { 1.0 } else { 0.0 };
        let d = (s.local_point - Point3::new(centre_other, 0.0, 0.0)).norm();
        assert!(d >= 1.0, "{s:?} lies inside the other sphere");
    }
}

#[test]
fn pruned_closest_point_equals_the_exhaustive_minimum() {
    // Known answer by exhaustion: the pruned search over all shapes must return the
    // smallest signed distance of `closest_point_on_shape` over every shape (lowest
    // index on ties), for points in, on and around a posed full body.
    let path = format!(
        "{}/../../datasets/models/human_full_body.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    let model = Model::from_urdf_file(path).unwrap();
    let shapes = BodyShapes::new(&model).unwrap();
    let mut rng = rng_from_seed(17);
    use rand::RngExt;
    for _ in 0..5 {
        let q = model.random_configuration(&mut rng);
        let mut state = model.new_state();
        model.forward(&q, &mut state).unwrap();
        let poses = shapes.poses(&state).unwrap();
        let base = state.link_poses()[1].translation.vector;
        for _ in 0..400 {
            let p = Point3::from(
                base + Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.2..1.2),
                ),
            );
            let got = shapes.closest_point(&poses, &p).unwrap();
            let mut best: Option<SurfacePoint> = None;
            for k in 0..shapes.shape_count() {
                let c = shapes.closest_point_on_shape(&poses, k, &p).unwrap();
                if best.is_none_or(|b| c.distance < b.distance) {
                    best = Some(c);
                }
            }
            let best = best.unwrap();
            assert_eq!(got.shape, best.shape, "at {p}");
            assert_eq!(got.distance, best.distance, "at {p}");
        }
    }
}
