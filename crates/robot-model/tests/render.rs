#![allow(clippy::unwrap_used)]
//! Public API tests of `robot_model::render`: projected areas and depths of known
//! shapes, culling, occlusion by objects, shape indices and surface normals against
//! hand-computed values, determinism across threads and reused buffers, bad input.

use nalgebra::{
    Isometry3, Matrix3, Point2, Point3, Rotation3, Translation3, UnitQuaternion, Vector3,
};
use oac_core::{Camera, Intrinsics, StereoRig};
use robot_model::render::{
    ObjectShape, Renderer, Scene, SceneObject, ViewBuffers, LABEL_BACKGROUND, LABEL_BODY,
    LABEL_OBJECT, NO_PART, NO_SHAPE,
};
use robot_model::{BodyShapes, Error, Model, State};

const HAND_URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../datasets/models/human_hand.urdf"
);

fn hand_model() -> Model {
    Model::from_urdf_file(HAND_URDF).unwrap()
}

/// A one-link model whose only collision shape is `geometry` (URDF XML).
fn single_shape_model(geometry: &str) -> Model {
    let urdf = format!(
        r#"<robot name="probe"><link name="body"><collision><origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>{geometry}</geometry></collision></link></robot>"#
    );
    Model::from_urdf_str(&urdf).unwrap()
}

/// The state of a model whose root sits at `world_from_root`, joints at `q` (zeros if
/// `None`).
fn state_at(model: &Model, world_from_root: &Isometry3<f64>, q: Option<&[f64]>) -> State {
    let mut state = model.new_state();
    let zeros = vec![0.0; model.dof()];
    model
        .forward_from(world_from_root, q.unwrap_or(&zeros), &mut state)
        .unwrap();
    state
}

fn intrinsics() -> Intrinsics {
    Intrinsics::new(500.0, 500.0, 320.0, 240.0).unwrap()
}

/// A camera at `centre` looking along world +x (camera x = world -y, y = world -z).
fn camera_looking_along_x(k: Intrinsics, centre: Vector3<f64>) -> Camera {
    let r = Matrix3::from_columns(&[-Vector3::y(), -Vector3::z(), Vector3::x()]);
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Camera::new(
        k,
        640,
        480,
        Isometry3::from_parts(Translation3::from(centre), q),
    )
    .unwrap()
}

/// Stereo rig with a 6 cm baseline at the world origin, looking along +x.
fn rig() -> StereoRig {
    let left = camera_looking_along_x(intrinsics(), Vector3::new(0.0, 0.03, 0.0));
    let right = camera_looking_along_x(intrinsics(), Vector3::new(0.0, -0.03, 0.0));
    StereoRig::new(left, right).unwrap()
}

/// The hand frame with the palm facing the cameras, fingers up, wrist at `x` m in
/// front of them and 9 cm below the optical axis.
fn hand_pose(x: f64) -> Isometry3<f64> {
    let r = Matrix3::from_columns(&[Vector3::z(), -Vector3::y(), Vector3::x()]);
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Isometry3::from_parts(Translation3::new(x, 0.0, -0.09), q)
}

/// A grasp-like configuration: every flexion joint bent by `flex` rad.
fn flexed(model: &Model, flex: f64) -> Vec<f64> {
    model
        .dof_names()
        .iter()
        .map(|n| {
            if n.ends_with("_flex") || n.ends_with("_pip") || n.ends_with("_dip") {
                flex
            } else if n.ends_with("_mcp") || n.ends_with("_ip") {
                0.5 * flex
            } else {
                0.0
            }
        })
        .collect()
}

/// Ray-sphere test by brute force through `Camera::ray` (the reference).
fn ray_hits_sphere(camera: &Camera, px: Point2<f64>, c: &Point3<f64>, r: f64) -> Option<f64> {
    let (o, d) = camera.ray(px).ok()?;
    let oc = o - c;
    let b = oc.dot(&d);
    let disc = b * b - (oc.norm_squared() - r * r);
    (disc >= 0.0).then(|| -b - disc.sqrt())
}

#[test]
fn a_sphere_renders_a_disc_of_its_projected_area_and_depth() {
    let (r, dist) = (0.05, 0.5);
    let model = single_shape_model(&format!(r#"<sphere radius="{r}"/>"#));
    let scene = Scene::new(model.clone()).unwrap();
    // Camera frame = world frame; the sphere on the optical axis.
    let camera = Camera::new(intrinsics(), 640, 480, Isometry3::identity()).unwrap();
    let state = state_at(&model, &Isometry3::translation(0.0, 0.0, dist), None);
    let mut renderer = Renderer::new(&scene);
    let mut view = ViewBuffers::new();
    renderer.render(&scene, &state, &camera, &mut view).unwrap();
    // The silhouette is the circle of the tangent cone, sin(α) = r / d: radius
    // f tan(α) = f r / √(d² - r²) = 50.25 px, area π · 50.25² ≈ 7933 px².
    let radius_px = 500.0 * r / (dist * dist - r * r).sqrt();
    let area = std::f64::consts::PI * radius_px * radius_px;
    let n = view.count(LABEL_BODY) as f64;
    assert!((n - area).abs() / area < 0.02, "{n} px vs {area}");
    assert_eq!(view.count(LABEL_OBJECT), 0);
    // Pixel (320, 240) is the optical axis: depth d - r, world point (0, 0, d - r).
    let i = view.index(320, 240).unwrap();
    assert!((view.depth_m()[i] - (dist - r)).abs() < 1e-12);
    assert!((view.point()[i] - Point3::new(0.0, 0.0, dist - r)).norm() < 1e-12);
    assert_eq!(view.part()[i], 0); // the only link
    assert_eq!(view.shape()[i], 0); // the only shape
    let corner = view.index(0, 0).unwrap();
    assert_eq!(view.label()[corner], LABEL_BACKGROUND);
    assert_eq!(view.part()[corner], NO_PART);
    assert_eq!(view.shape()[corner], NO_SHAPE);
    assert!(view.depth_m()[corner].is_infinite() && view.point()[corner].x.is_nan());
    // Normals only on request.
    assert!(!view.has_normals() && view.normal().is_empty());

    // The same sphere as an object: the same pixels, labelled as an object.
    let mut empty = Scene::new(single_shape_model(r#"<sphere radius="0.01"/>"#)).unwrap();
    empty.add_object(
        SceneObject::new(
            ObjectShape::Sphere { radius: r },
            Isometry3::translation(0.0, 0.0, dist),
        )
        .unwrap(),
    );
    let behind = state_at(empty.model(), &Isometry3::translation(0.0, 0.0, -1.0), None);
    let mut as_object = ViewBuffers::new();
    Renderer::new(&empty)
        .render(&empty, &behind, &camera, &mut as_object)
        .unwrap();
    assert_eq!(as_object.count(LABEL_OBJECT), view.count(LABEL_BODY));
    assert_eq!(as_object.count(LABEL_BODY), 0);
}

#[test]
fn culling_misses_no_pixel_with_or_without_distortion() {
    // Every pixel of the image against a brute-force ray test through Camera::ray:
    // the bounding rectangles must not cut off any part of the silhouette.
    let (r, c) = (0.04, Point3::new(0.18, -0.11, 0.55));
    let model = single_shape_model(&format!(r#"<sphere radius="{r}"/>"#));
    let scene = Scene::new(model.clone()).unwrap();
    let state = state_at(&model, &Isometry3::translation(c.x, c.y, c.z), None);
    for k in [
        intrinsics(),
        intrinsics().with_distortion(-0.25, 0.08).unwrap(),
    ] {
        let camera = Camera::new(k, 640, 480, Isometry3::identity()).unwrap();
        let mut view = ViewBuffers::new();
        Renderer::new(&scene)
            .render(&scene, &state, &camera, &mut view)
            .unwrap();
        let mut hits = 0;
        for y in 0..480 {
            for x in 0..640 {
                let i = view.index(x, y).unwrap();
                let want = ray_hits_sphere(&camera, Point2::new(x as f64, y as f64), &c, r);
                assert_eq!(
                    view.label()[i] == LABEL_BODY,
                    want.is_some(),
                    "pixel ({x}, {y})"
                );
                if want.is_some() {
                    hits += 1;
                    // Depth is camera-frame z of the hit: the hit point's z here.
                    assert!((view.depth_m()[i] - view.point()[i].z).abs() < 1e-12);
                    assert!(((view.point()[i] - c).norm() - r).abs() < 1e-9);
                }
            }
        }
        assert!(hits > 3000, "{hits}");
    }
}

#[test]
fn sphere_normals_point_from_the_centre_to_the_hit() {
    // Camera frame = world frame, sphere of r = 5 cm centred 0.5 m down the axis.
    let (r, dist) = (0.05, 0.5);
    let c = Point3::new(0.0, 0.0, dist);
    let model = single_shape_model(&format!(r#"<sphere radius="{r}"/>"#));
    let scene = Scene::new(model.clone()).unwrap();
    let camera = Camera::new(intrinsics(), 640, 480, Isometry3::identity()).unwrap();
    let state = state_at(&model, &Isometry3::translation(c.x, c.y, c.z), None);
    let mut view = ViewBuffers::with_normals();
    Renderer::new(&scene)
        .render(&scene, &state, &camera, &mut view)
        .unwrap();
    // On the optical axis the ray meets the sphere's pole facing the camera: -z.
    let i = view.index(320, 240).unwrap();
    assert!((view.normal()[i] - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-15);
    // Pixel (345, 240): ray (0.05 t, 0, t). |(0.05 t, 0, t - d)|² = r² gives
    // (1 + 0.05²) t² - 2 d t + d² - r² = 0, entry t = (d - √(d² - (1 + 0.05²)(d² - r²)))
    // / (1 + 0.05²) = 0.455488 m, hit (0.0227744, 0, 0.455488), normal (hit - c) / r =
    // (0.455488, 0, -0.890244).
    let a = 1.0 + 0.05 * 0.05;
    let t = (dist - (dist * dist - a * (dist * dist - r * r)).sqrt()) / a;
    let want = Vector3::new(0.05 * t, 0.0, t - dist) / r;
    assert!((want - Vector3::new(0.455488, 0.0, -0.890244)).norm() < 1e-5);
    let i = view.index(345, 240).unwrap();
    assert!(
        (view.normal()[i] - want).norm() < 1e-12,
        "{}",
        view.normal()[i]
    );
    // Everywhere on the disc: unit, (hit - c) / r, facing the camera.
    let mut hits = 0;
    for (i, n) in view.normal().iter().enumerate() {
        if view.label()[i] != LABEL_BODY {
            assert!(n.iter().all(|v| v.is_nan()));
            continue;
        }
        hits += 1;
        let p = view.point()[i];
        assert!((n.norm() - 1.0).abs() < 1e-12);
        assert!((n - (p - c) / r).norm() < 1e-9, "{n} at {p}");
        assert!(n.dot(&p.coords) <= 0.0);
    }
    assert!(hits > 7000, "{hits}");
}

#[test]
fn box_normals_are_the_faces_seen() {
    // A 10 cm cube 0.5 m down the optical axis, turned 30° about the camera's y axis.
    // With R = rot_y(30°), its -z face has the world normal R (0, 0, -1) = (-sin 30°,
    // 0, -cos 30°) = (-0.5, 0, -0.866) and its +x face R (1, 0, 0) = (cos 30°, 0,
    // -sin 30°) = (0.866, 0, -0.5); both face the camera, the other four do not. In
    // row 240 the -z face runs between the edges at local (-h, ·, -h) and (h, ·, -h),
    // world (-h (cos + sin), ·, 0.5 + h (sin - cos)) and (h (cos - sin), ·, 0.5 - h (sin
    // + cos)), i.e. u = 320 + 500 x / z ∈ [249.1, 341.2]; the +x face runs on to the
    // edge at local (h, ·, h), world (h (cos + sin), ·, 0.5 + h (cos - sin)), u = 385.9.
    let h = 0.05;
    let model = single_shape_model(r#"<box size="0.1 0.1 0.1"/>"#);
    let scene = Scene::new(model.clone()).unwrap();
    let camera = Camera::new(intrinsics(), 640, 480, Isometry3::identity()).unwrap();
    let (s, c) = (0.5, 3f64.sqrt() / 2.0);
    let pose = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 0.5),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_6),
    );
    let state = state_at(&model, &pose, None);
    let mut view = ViewBuffers::with_normals();
    Renderer::new(&scene)
        .render(&scene, &state, &camera, &mut view)
        .unwrap();
    let front = Vector3::new(-s, 0.0, -c);
    let side = Vector3::new(c, 0.0, -s);
    for (u, want) in [
        (260, front),
        (320, front),
        (335, front),
        (350, side),
        (380, side),
    ] {
        let i = view.index(u, 240).unwrap();
        assert_eq!(view.label()[i], LABEL_BODY, "u = {u}");
        assert!(
            (view.normal()[i] - want).norm() < 1e-12,
            "u = {u}: {}",
            view.normal()[i]
        );
    }
    // Every pixel sees one of the two faces, and the face its hit lies on.
    let (mut on_front, mut on_side) = (0, 0);
    for (i, n) in view.normal().iter().enumerate() {
        if view.label()[i] != LABEL_BODY {
            continue;
        }
        let local = pose.inverse_transform_point(&view.point()[i]);
        if (n - front).norm() < 1e-12 {
            on_front += 1;
            assert!((local.z + h).abs() < 1e-9, "{local}");
        } else {
            assert!((n - side).norm() < 1e-12, "{n}");
            on_side += 1;
            assert!((local.x - h).abs() < 1e-9, "{local}");
        }
    }
    // The faces' projected areas: the front one is the larger (about 2:1 here).
    assert!(
        on_front > on_side && on_side > 1000,
        "{on_front} / {on_side}"
    );
}

#[test]
fn cylinder_and_capsule_normals_are_their_surface_normals() {
    // Objects turned so that the camera sees a cylinder's side and a cap, and a
    // capsule's side and caps. The expected normal follows from the hit point in the
    // object frame (axis z): on a cylinder cap ±z, on its side the radial direction;
    // on a capsule the direction from the nearest point of the axis segment.
    let camera = Camera::new(intrinsics(), 640, 480, Isometry3::identity()).unwrap();
    let turn = UnitQuaternion::from_euler_angles(0.7, 0.4, 0.0);
    let (radius, length) = (0.03, 0.1);
    let mut scene = Scene::new(single_shape_model(r#"<sphere radius="0.01"/>"#)).unwrap();
    let cylinder = SceneObject::new(
        ObjectShape::Cylinder { radius, length },
        Isometry3::from_parts(Translation3::new(-0.08, 0.0, 0.5), turn),
    )
    .unwrap();
    let capsule = SceneObject::new(
        ObjectShape::Capsule { radius, length },
        Isometry3::from_parts(Translation3::new(0.08, 0.0, 0.5), turn),
    )
    .unwrap();
    scene.add_object(cylinder.clone());
    scene.add_object(capsule.clone());
    let behind = state_at(scene.model(), &Isometry3::translation(0.0, 0.0, -1.0), None);
    let mut view = ViewBuffers::with_normals();
    Renderer::new(&scene)
        .render(&scene, &behind, &camera, &mut view)
        .unwrap();
    let (mut caps, mut sides, mut capsule_hits) = (0, 0, 0);
    for (i, n) in view.normal().iter().enumerate() {
        if view.label()[i] != LABEL_OBJECT {
            continue;
        }
        let k = view.shape()[i] as usize;
        assert_eq!(view.part()[i] as usize, k);
        let object = [&cylinder, &capsule][k];
        let p = view.point()[i];
        let local = object.world_from_object().inverse_transform_point(&p);
        let local_n = object.world_from_object().inverse_transform_vector(n);
        assert!((n.norm() - 1.0).abs() < 1e-12);
        assert!(n.dot(&p.coords) < 0.0, "facing the camera");
        let half = 0.5 * length;
        if k == 0 {
            let rho = local.x.hypot(local.y);
            let on_cap = (local.z.abs() - half).abs() < 1e-9;
            let on_side = (rho - radius).abs() < 1e-9;
            let cap_n = Vector3::new(0.0, 0.0, local.z.signum());
            let side_n = Vector3::new(local.x / rho, local.y / rho, 0.0);
            // On the rim either normal is right.
            if on_cap && (local_n - cap_n).norm() < 1e-12 {
                caps += 1;
            } else {
                assert!(
                    on_side && (local_n - side_n).norm() < 1e-9,
                    "{local}: {local_n}"
                );
                sides += 1;
            }
        } else {
            capsule_hits += 1;
            let axis = Vector3::new(0.0, 0.0, local.z.clamp(-half, half));
            let want = (local.coords - axis) / radius;
            assert!((local_n - want).norm() < 1e-9, "{local}: {local_n}");
        }
    }
    assert!(
        caps > 200 && sides > 200 && capsule_hits > 1000,
        "{caps} {sides} {capsule_hits}"
    );
}

#[test]
fn shape_indices_tell_body_shapes_from_objects() {
    // One link with two shapes (a ball left, a box right) and one object (a ball in
    // the middle): part 0 for all three, shape 0 and 1 for the body, 0 for the object.
    let urdf = r#"<robot name="two"><link name="body">
        <collision><origin xyz="-0.1 0 0" rpy="0 0 0"/><geometry><sphere radius="0.03"/></geometry></collision>
        <collision><origin xyz="0.1 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.05"/></geometry></collision>
        </link></robot>"#;
    let model = Model::from_urdf_str(urdf).unwrap();
    let mut scene = Scene::new(model.clone()).unwrap();
    scene.add_object(
        SceneObject::new(
            ObjectShape::Sphere { radius: 0.03 },
            Isometry3::translation(0.0, 0.0, 0.5),
        )
        .unwrap(),
    );
    let camera = Camera::new(intrinsics(), 640, 480, Isometry3::identity()).unwrap();
    let state = state_at(&model, &Isometry3::translation(0.0, 0.0, 0.5), None);
    let mut view = ViewBuffers::new();
    Renderer::new(&scene)
        .render(&scene, &state, &camera, &mut view)
        .unwrap();
    // Image columns of the centres: 320 ∓ 500 · 0.1 / 0.5 = 220, 420, and 320.
    for (u, label, part, shape) in [
        (220, LABEL_BODY, 0, 0),
        (420, LABEL_BODY, 0, 1),
        (320, LABEL_OBJECT, 0, 0),
    ] {
        let i = view.index(u, 240).unwrap();
        assert_eq!(
            (view.label()[i], view.part()[i], view.shape()[i]),
            (label, part, shape),
            "u = {u}"
        );
    }
    // On the hand, every body pixel's shape is a shape of its link.
    let hand = hand_model();
    let scene = Scene::new(hand.clone()).unwrap();
    let state = state_at(&hand, &hand_pose(0.5), Some(&flexed(&hand, 0.3)));
    let rig = rig();
    Renderer::new(&scene)
        .render(&scene, &state, rig.left(), &mut view)
        .unwrap();
    let shapes = BodyShapes::new(&hand).unwrap();
    let mut seen = std::collections::HashSet::new();
    for i in 0..view.label().len() {
        if view.label()[i] == LABEL_BODY {
            let s = &shapes.shapes()[view.shape()[i] as usize];
            assert_eq!(s.link(), view.part()[i] as usize);
            seen.insert(view.shape()[i]);
        }
    }
    assert!(seen.len() >= 14, "{} of 16 shapes seen", seen.len());
}

#[test]
fn an_object_between_camera_and_hand_occludes_it() {
    let model = hand_model();
    let mut scene = Scene::new(model.clone()).unwrap();
    let rig = rig();
    let state = state_at(&model, &hand_pose(0.5), Some(&flexed(&model, 0.3)));
    let mut renderer = Renderer::new(&scene);
    let mut free = ViewBuffers::new();
    renderer
        .render(&scene, &state, rig.left(), &mut free)
        .unwrap();
    let n_free = free.count(LABEL_BODY);
    // The hand covers roughly 100 x 200 px at 0.5 m with f = 500 px.
    assert!(n_free > 5000, "{n_free}");
    // A 6 cm cube 20 cm in front of the hand, on the optical axis (over the palm).
    scene.add_object(
        SceneObject::new(
            ObjectShape::Box {
                size: Vector3::new(0.06, 0.06, 0.06),
            },
            Isometry3::translation(0.3, 0.0, 0.0),
        )
        .unwrap(),
    );
    let mut occluded = ViewBuffers::with_normals();
    renderer
        .render(&scene, &state, rig.left(), &mut occluded)
        .unwrap();
    let n_occluded = occluded.count(LABEL_BODY);
    assert!(n_occluded + 2000 < n_free, "{n_occluded} vs {n_free}");
    assert!(occluded.count(LABEL_OBJECT) > 2000);
    for i in 0..free.label().len() {
        let (a, b) = (free.label()[i], occluded.label()[i]);
        match (a, b) {
            // Hand pixels may only turn into nearer object pixels.
            (LABEL_BODY, LABEL_OBJECT) => assert!(occluded.depth_m()[i] < free.depth_m()[i]),
            (LABEL_BODY, LABEL_BODY) => assert_eq!(occluded.depth_m()[i], free.depth_m()[i]),
            (LABEL_BACKGROUND, LABEL_BODY) | (LABEL_BODY, LABEL_BACKGROUND) => {
                panic!("pixel {i}: {a} -> {b}")
            }
            _ => {}
        }
        if b == LABEL_OBJECT {
            // The cube is axis-aligned: its normals are world axes.
            let n = occluded.normal()[i];
            assert!((n.abs().max() - 1.0).abs() < 1e-12 && (n.abs().sum() - 1.0).abs() < 1e-12);
            assert_eq!((occluded.part()[i], occluded.shape()[i]), (0, 0));
        }
    }
}

/// Bit patterns of everything a render writes.
type Fingerprint = (
    Vec<u8>,
    Vec<u64>,
    Vec<[u64; 3]>,
    Vec<u32>,
    Vec<u32>,
    Vec<[u64; 3]>,
);

fn fingerprint(v: &ViewBuffers) -> Fingerprint {
    let bits = |p: &[f64]| [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()];
    (
        v.label().to_vec(),
        v.depth_m().iter().map(|d| d.to_bits()).collect(),
        v.point()
            .iter()
            .map(|p| bits(p.coords.as_slice()))
            .collect(),
        v.part().to_vec(),
        v.shape().to_vec(),
        v.normal().iter().map(|n| bits(n.as_slice())).collect(),
    )
}

#[test]
fn renders_are_identical_across_runs_threads_and_reused_buffers() {
    let model = hand_model();
    let mut scene = Scene::new(model.clone()).unwrap();
    scene.add_object(
        SceneObject::new(
            ObjectShape::Cylinder {
                radius: 0.035,
                length: 0.1,
            },
            Isometry3::translation(0.42, 0.02, 0.0),
        )
        .unwrap(),
    );
    let rig = rig();
    let state = state_at(&model, &hand_pose(0.5), Some(&flexed(&model, 0.6)));
    let render = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut view = ViewBuffers::with_normals();
            Renderer::new(&scene)
                .render(&scene, &state, rig.left(), &mut view)
                .unwrap();
            fingerprint(&view)
        })
    };
    let one = render(1);
    assert_eq!(one, render(1));
    assert_eq!(one, render(2));
    assert_eq!(one, render(3));
    // Reused buffers: render another pose first, then this one; the old pixels are gone.
    let mut renderer = Renderer::new(&scene);
    let mut view = ViewBuffers::with_normals();
    let other = state_at(&model, &hand_pose(0.35), None);
    renderer
        .render(&scene, &other, rig.left(), &mut view)
        .unwrap();
    renderer
        .render(&scene, &state, rig.left(), &mut view)
        .unwrap();
    assert_eq!(fingerprint(&view), one);
    // Without normals everything else is the same, bit for bit.
    let mut plain = ViewBuffers::new();
    renderer
        .render(&scene, &state, rig.left(), &mut plain)
        .unwrap();
    let (label, depth, point, part, shape, normal) = fingerprint(&plain);
    assert!(normal.is_empty());
    assert_eq!(
        (label, depth, point, part, shape),
        (one.0, one.1, one.2, one.3, one.4)
    );
}

#[test]
fn bad_input_is_an_error() {
    let model = hand_model();
    let scene = Scene::new(model.clone()).unwrap();
    let rig = rig();
    let mut renderer = Renderer::new(&scene);
    let mut view = ViewBuffers::new();
    // The hand entirely behind the cameras: nothing to see, nothing rendered.
    let behind = state_at(&model, &hand_pose(-0.5), None);
    renderer
        .render(&scene, &behind, rig.left(), &mut view)
        .unwrap();
    assert_eq!(view.count(LABEL_BODY), 0);
    assert_eq!(view.rendered_rect(), None);

    // Non-finite object poses.
    let box_shape = ObjectShape::Box {
        size: Vector3::new(0.05, 0.05, 0.05),
    };
    let nan_pose = Isometry3::translation(0.3, f64::NAN, 0.0);
    assert!(matches!(
        SceneObject::new(box_shape, nan_pose),
        Err(Error::NonFinite { index: 5, .. })
    ));
    let mut object = SceneObject::new(box_shape, Isometry3::translation(0.3, 0.0, 0.0)).unwrap();
    assert!(matches!(
        object.set_world_from_object(Isometry3::translation(f64::INFINITY, 0.0, 0.0)),
        Err(Error::NonFinite { .. })
    ));
    assert_eq!(object.world_from_object().translation.x, 0.3);
    // A non-unit quaternion and bad sizes.
    let scaled = Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(2.0, 0.0, 0.0, 0.0)),
    );
    assert!(matches!(
        SceneObject::new(box_shape, scaled),
        Err(Error::InvalidParameter { .. })
    ));
    for shape in [
        ObjectShape::Sphere { radius: -0.1 },
        ObjectShape::Cylinder {
            radius: 0.1,
            length: f64::NAN,
        },
        ObjectShape::Capsule {
            radius: 0.0,
            length: 0.1,
        },
        ObjectShape::Box {
            size: Vector3::new(0.1, 0.0, 0.1),
        },
    ] {
        assert!(matches!(
            SceneObject::new(shape, Isometry3::identity()),
            Err(Error::InvalidParameter { .. })
        ));
    }
    // A non-finite hand root pose reaches the renderer through the state.
    let mut state = model.new_state();
    model
        .forward_from(
            &Isometry3::translation(f64::NAN, 0.0, 0.0),
            &vec![0.0; model.dof()],
            &mut state,
        )
        .unwrap();
    assert!(matches!(
        renderer.render(&scene, &state, rig.left(), &mut view),
        Err(Error::NonFinite { .. })
    ));
    // A state of another model.
    let other = single_shape_model(r#"<sphere radius="0.1"/>"#);
    let foreign = other.new_state();
    assert!(matches!(
        renderer.render(&scene, &foreign, rig.left(), &mut view),
        Err(Error::BufferSize { .. })
    ));
}
