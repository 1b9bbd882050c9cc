#![allow(clippy::unwrap_used)]
//! The hand model and the hand contours: URDF, contour topology and orientation, the
//! largest component, occlusion, fingertips on the contour, reused tracer scratch,
//! empty silhouettes. The renderer itself is tested in robot-model (tests/render.rs).

use contour_dtw::render::{
    Contour2d, ContourTracer, ObjectShape, Renderer, Scene, SceneObject, ViewBuffers, LABEL_HAND,
    LABEL_OBJECT,
};
use contour_dtw::Error;
use nalgebra::{
    Isometry3, Matrix3, Point2, Point3, Rotation3, Translation3, UnitQuaternion, Vector3,
};
use oac_core::{Camera, Intrinsics, StereoRig};
use robot_model::{BodyShapes, Model, State};
use std::collections::HashSet;

const HAND_URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../datasets/models/human_hand.urdf"
);
const FINGERS: [&str; 5] = ["thumb", "index", "middle", "ring", "little"];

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

#[test]
fn hand_urdf_loads_with_its_degrees_of_freedom_and_fingertips() {
    let model = hand_model();
    // 6 floating base + 4 thumb (CMC 2, MCP, IP) + 4 fingers x 4 (MCP 2, PIP, DIP).
    assert_eq!(model.dof(), 26);
    let names = model.dof_names();
    assert_eq!(names.iter().filter(|n| n.starts_with("base_")).count(), 6);
    for f in ["index", "middle", "ring", "little"] {
        for j in ["mcp_abd", "mcp_flex", "pip", "dip"] {
            model.dof_index(&format!("{f}_{j}")).unwrap();
        }
    }
    for j in ["thumb_cmc_flex", "thumb_cmc_abd", "thumb_mcp", "thumb_ip"] {
        model.dof_index(j).unwrap();
    }
    // Palm box + 3 capsules per digit.
    assert_eq!(BodyShapes::new(&model).unwrap().shape_count(), 16);
    let state = state_at(&model, &Isometry3::identity(), None);
    let wrist = state.link_pose(model.link_index("palm").unwrap()).unwrap();
    let tip = |f: &str| {
        let i = model.link_index(&format!("tip_{f}")).unwrap();
        assert!(model.links()[i].collision.is_empty());
        state.link_pose(i).unwrap().translation.vector - wrist.translation.vector
    };
    // Buchholz et al. (1992): middle finger 0.990 HL = 0.183 m for HL = 0.185 m.
    let middle = tip("middle").norm();
    assert!(
        (0.17..=0.19).contains(&middle),
        "wrist -> middle tip {middle} m"
    );
    // Straight fingers along x, ordered across y (thumb side +y), the middle longest.
    let ys: Vec<f64> = FINGERS.iter().map(|f| tip(f).y).collect();
    assert!(ys.windows(2).all(|w| w[0] > w[1]), "{ys:?}");
    for f in &FINGERS[1..] {
        assert!(tip(f).z.abs() < 1e-12 && tip(f).x > 0.14 && tip(f).norm() <= middle);
    }
    // Flexion moves the fingertips palmar (-z in the hand frame).
    let q = flexed(&model, 0.4);
    let bent = state_at(&model, &Isometry3::identity(), Some(&q));
    for f in FINGERS {
        let i = model.link_index(&format!("tip_{f}")).unwrap();
        assert!(
            bent.link_pose(i).unwrap().translation.z < tip(f).z - 0.01,
            "{f}"
        );
    }
}

/// Shoelace sum ½ Σ (xᵢ yᵢ₊₁ − xᵢ₊₁ yᵢ) of a closed polygon in pixel coordinates.
fn signed_area(points: &[Point2<f64>]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum::<f64>()
        / 2.0
}

/// Consecutive points (cyclically) are distinct 8-neighbours.
fn assert_closed_8_connected(c: &Contour2d) {
    let n = c.points.len();
    assert!(n >= 3);
    assert_eq!(c.world.len(), n);
    assert_eq!(c.link.len(), n);
    for i in 0..n {
        let d = c.points[(i + 1) % n] - c.points[i];
        assert!(
            d.x.abs() <= 1.0 && d.y.abs() <= 1.0 && d != nalgebra::Vector2::zeros(),
            "step {i}: {d:?}"
        );
    }
}

#[test]
fn the_contour_of_a_box_is_closed_counter_clockwise_and_on_its_surface() {
    let h = Vector3::new(0.05, 0.03, 0.02);
    let model = single_shape_model(&format!(
        r#"<box size="{} {} {}"/>"#,
        2.0 * h.x,
        2.0 * h.y,
        2.0 * h.z
    ));
    let scene = Scene::new(model.clone()).unwrap();
    let camera = Camera::new(intrinsics(), 640, 480, Isometry3::identity()).unwrap();
    let pose = Isometry3::from_parts(
        Translation3::new(0.03, -0.02, 0.45),
        UnitQuaternion::from_euler_angles(0.5, -0.4, 0.3),
    );
    let state = state_at(&model, &pose, None);
    let mut view = ViewBuffers::new();
    Renderer::new(&scene)
        .render(&scene, &state, &camera, &mut view)
        .unwrap();
    let contour = ContourTracer::new().hand_contour(&view).unwrap();
    assert_closed_8_connected(&contour);
    // Counter-clockwise as displayed (y down): negative shoelace sum, whose magnitude
    // is the silhouette area up to half a pixel along the border.
    let area = signed_area(&contour.points);
    let n = view.count(LABEL_HAND) as f64;
    assert!(area < 0.0, "area {area}");
    assert!(
        (-area - n).abs() < contour.points.len() as f64,
        "{area} vs {n} px"
    );
    // Every world point lies on the box surface, on link 0.
    for (p, &link) in contour.world.iter().zip(&contour.link) {
        let local = pose.inverse_transform_point(p);
        let excess = (local.coords.abs() - h).max();
        assert!(excess.abs() < 1e-9, "{local:?}");
        assert_eq!(link, 0);
    }
    // The contour is exactly the set of border pixels (a hand pixel with a background
    // 4-neighbour): the silhouette of a convex box has no holes.
    let is_hand = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && view
                .index(x as usize, y as usize)
                .is_some_and(|i| view.label()[i] == LABEL_HAND)
    };
    let mut border = HashSet::new();
    for y in 0..480i64 {
        for x in 0..640i64 {
            if is_hand(x, y)
                && [(1, 0), (-1, 0), (0, 1), (0, -1)]
                    .iter()
                    .any(|(dx, dy)| !is_hand(x + dx, y + dy))
            {
                border.insert((x, y));
            }
        }
    }
    let traced: HashSet<(i64, i64)> = contour
        .points
        .iter()
        .map(|p| (p.x as i64, p.y as i64))
        .collect();
    assert_eq!(traced, border);
    // It starts at the topmost-leftmost hand pixel and goes down its left side first.
    let top = border.iter().min_by_key(|(x, y)| (*y, *x)).unwrap();
    assert_eq!(
        (contour.points[0].x as i64, contour.points[0].y as i64),
        *top
    );
}

#[test]
fn a_one_pixel_wide_bar_is_traced_there_and_back() {
    // A 2 mm x 5 cm bar 1 m away: one column of 25 pixels (x in 320 ± 0.5). Suzuki-Abe
    // border following lists the pixels of one-pixel-wide parts twice (down the left
    // side, up the right one), all but the two ends.
    let model = single_shape_model(r#"<box size="0.002 0.05 0.002"/>"#);
    let scene = Scene::new(model.clone()).unwrap();
    let camera = Camera::new(intrinsics(), 640, 480, Isometry3::identity()).unwrap();
    let state = state_at(&model, &Isometry3::translation(0.0, 0.0, 1.0), None);
    let mut view = ViewBuffers::new();
    Renderer::new(&scene)
        .render(&scene, &state, &camera, &mut view)
        .unwrap();
    let c = ContourTracer::new().hand_contour(&view).unwrap();
    assert_closed_8_connected(&c);
    let n = view.count(LABEL_HAND);
    assert_eq!(n, 25);
    assert!(c.points.iter().all(|p| p.x == 320.0));
    assert_eq!(c.points.len(), 2 * n - 2);
    assert!(c.points[1].y > c.points[0].y); // down first
    assert_eq!(c.points[n - 1].y, c.points[0].y + (n - 1) as f64); // the bottom end
}

#[test]
fn the_contour_follows_the_largest_component_and_ignores_holes() {
    // One link: a square frame of four bars (0.2 m, bars 2 cm, a 0.16 m hole) and a
    // small separate ball, 1 m away: 100 px square, 10 px bars, a 20 px disc.
    let bars = [
        ("0.2 0.02 0.01", "0 0.09 0"),
        ("0.2 0.02 0.01", "0 -0.09 0"),
        ("0.02 0.2 0.01", "-0.09 0 0"),
        ("0.02 0.2 0.01", "0.09 0 0"),
    ];
    let mut shapes: String = bars
        .iter()
        .map(|(size, xyz)| {
            format!(
                r#"<collision><origin xyz="{xyz}" rpy="0 0 0"/><geometry><box size="{size}"/></geometry></collision>"#
            )
        })
        .collect();
    shapes.push_str(
        r#"<collision><origin xyz="0.3 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>"#,
    );
    let urdf = format!(r#"<robot name="frame"><link name="frame">{shapes}</link></robot>"#);
    let model = Model::from_urdf_str(&urdf).unwrap();
    let scene = Scene::new(model.clone()).unwrap();
    let camera = Camera::new(intrinsics(), 640, 480, Isometry3::identity()).unwrap();
    let state = state_at(&model, &Isometry3::translation(0.0, 0.0, 1.0), None);
    let mut view = ViewBuffers::new();
    Renderer::new(&scene)
        .render(&scene, &state, &camera, &mut view)
        .unwrap();
    // The ball is imaged (at u ≈ 470) but is the smaller component.
    let ball = view.index(470, 240).unwrap();
    assert_eq!(view.label()[ball], LABEL_HAND);
    let c = ContourTracer::new().hand_contour(&view).unwrap();
    assert_closed_8_connected(&c);
    assert!(signed_area(&c.points) < -9000.0); // the outer square, ≈ 100² px
    for p in &c.points {
        // On the frame's outer border (50 px from the centre), not the hole's (40 px).
        let cheb = (p.x - 320.0).abs().max((p.y - 240.0).abs());
        assert!((48.0..=51.0).contains(&cheb), "{p}");
    }
}

#[test]
fn the_contour_of_an_occluded_hand_closes_on_hand_pixels_only() {
    // The renderer's occlusion itself is tested in robot-model (tests/render.rs).
    let model = hand_model();
    let mut scene = Scene::new(model.clone()).unwrap();
    let rig = rig();
    let state = state_at(&model, &hand_pose(0.5), Some(&flexed(&model, 0.3)));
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
    let mut occluded = ViewBuffers::new();
    Renderer::new(&scene)
        .render(&scene, &state, rig.left(), &mut occluded)
        .unwrap();
    assert!(occluded.count(LABEL_OBJECT) > 2000);
    // The contour still closes; no contour pixel is an object pixel.
    let c = ContourTracer::new().hand_contour(&occluded).unwrap();
    assert_closed_8_connected(&c);
    for p in &c.points {
        let i = occluded.index(p.x as usize, p.y as usize).unwrap();
        assert_eq!(occluded.label()[i], LABEL_HAND);
    }
}

#[test]
fn an_empty_silhouette_has_no_contour() {
    let model = hand_model();
    let scene = Scene::new(model.clone()).unwrap();
    let rig = rig();
    let mut tracer = ContourTracer::new();
    // Nothing rendered yet: Empty.
    assert!(matches!(
        tracer.hand_contour(&ViewBuffers::new()),
        Err(Error::Empty { .. })
    ));
    // The hand entirely behind the cameras: nothing to see, the contour is Empty.
    let mut view = ViewBuffers::new();
    let behind = state_at(&model, &hand_pose(-0.5), None);
    Renderer::new(&scene)
        .render(&scene, &behind, rig.left(), &mut view)
        .unwrap();
    assert_eq!(view.count(LABEL_HAND), 0);
    assert!(matches!(
        tracer.hand_contour(&view),
        Err(Error::Empty { .. })
    ));
    // Only an object in view: Empty as well.
    let mut with_ball = scene.clone();
    with_ball.add_object(
        SceneObject::new(
            ObjectShape::Sphere { radius: 0.05 },
            Isometry3::translation(0.5, 0.03, 0.0),
        )
        .unwrap(),
    );
    Renderer::new(&with_ball)
        .render(&with_ball, &behind, rig.left(), &mut view)
        .unwrap();
    assert!(view.count(LABEL_OBJECT) > 1000);
    assert!(matches!(
        tracer.hand_contour(&view),
        Err(Error::Empty { .. })
    ));
}

#[test]
fn stereo_views_see_every_fingertip_on_the_contour() {
    let model = hand_model();
    let scene = Scene::new(model.clone()).unwrap();
    let rig = rig();
    let state = state_at(&model, &hand_pose(0.45), None);
    let (mut left, mut right) = (ViewBuffers::new(), ViewBuffers::new());
    Renderer::new(&scene)
        .render_stereo(&scene, &state, &rig, &mut left, &mut right)
        .unwrap();
    let mut tracer = ContourTracer::new();
    for (camera, view) in [(rig.left(), &left), (rig.right(), &right)] {
        // The middle of each distal capsule is a hand pixel of its own link.
        for f in FINGERS {
            let distal = model.link_index(&format!("{f}_distal")).unwrap();
            let tip = model.link_index(&format!("tip_{f}")).unwrap();
            let a = state.link_pose(distal).unwrap().translation.vector;
            let b = state.link_pose(tip).unwrap().translation.vector;
            let px = camera.project(&Point3::from(0.5 * (a + b))).unwrap();
            let i = view
                .index(px.x.round() as usize, px.y.round() as usize)
                .unwrap();
            assert_eq!(view.label()[i], LABEL_HAND, "{f}");
            assert_eq!(view.part()[i] as usize, distal, "{f}");
        }
        let c = tracer.hand_contour(view).unwrap();
        assert_closed_8_connected(&c);
        assert!(signed_area(&c.points) < 0.0);
        assert!(c.points.len() > 400, "{}", c.points.len());
        // The fingertip regions are on the contour, and its points on the hand links.
        let links: HashSet<usize> = c.link.iter().copied().collect();
        for f in FINGERS {
            assert!(
                links.contains(&model.link_index(&format!("{f}_distal")).unwrap()),
                "{f}"
            );
        }
        for (p, w) in c.points.iter().zip(&c.world) {
            let back = camera.project(w).unwrap();
            assert!((back - p).norm() < 1e-9, "{p} vs {back}");
        }
    }
}

/// Contours traced from reused buffers with a reused tracer equal those from fresh ones
/// while the hand moves, frame after frame: component ids left outside the current
/// render rectangle by an earlier trace are never followed (they once put background pixels into the
/// contour where the silhouette touched the rectangle's edge).
#[test]
fn tracing_reused_buffers_over_a_moving_hand_equals_fresh_buffers() {
    let model = hand_model();
    let scene = Scene::new(model.clone()).unwrap();
    let rig = rig();
    let mut renderer = Renderer::new(&scene);
    let mut reused = ViewBuffers::new();
    // One tracer over all frames: its component ids persist from trace to trace.
    let mut tracer = ContourTracer::new();
    for k in 0..24 {
        let t = k as f64 / 24.0;
        let mut pose = hand_pose(0.45 + 0.1 * t);
        pose.translation.vector.y += 0.06 * (std::f64::consts::TAU * t).sin();
        pose.rotation =
            UnitQuaternion::from_euler_angles(0.4 * (std::f64::consts::TAU * t).cos(), 0.0, 0.0)
                * pose.rotation;
        let state = state_at(&model, &pose, Some(&flexed(&model, 0.3 * t)));
        renderer
            .render(&scene, &state, rig.left(), &mut reused)
            .unwrap();
        let from_reused = tracer.hand_contour(&reused).unwrap();
        let mut fresh = ViewBuffers::new();
        Renderer::new(&scene)
            .render(&scene, &state, rig.left(), &mut fresh)
            .unwrap();
        let from_fresh = ContourTracer::new().hand_contour(&fresh).unwrap();
        assert_eq!(from_reused, from_fresh, "frame {k}");
        assert!(from_reused
            .world
            .iter()
            .all(|p| p.coords.iter().all(|v| v.is_finite())));
    }
}
