//! The upper-body model of paper 04 (Azad et al. 2007, §I and §III-D) and the
//! projection of its silhouette edges into a camera (the edge cue's `M_g` points).
//!
//! **The model** is `datasets/models/human_upper_body.urdf` (embedded) with the four
//! wrist joints locked at 0: 14 DOF, as the paper counts them (6 for the base, 3 per
//! shoulder, 1 per elbow). Its link shapes are boxes (torso, hands), capsules (upper
//! arms, forearms, neck, shoulder girdle) and a sphere (head). [`UpperBody::pose`] runs
//! the forward kinematics and places the shapes; [`UpperBody::entities`] gives
//! `f_1(s), f_2(s), f_3(s)` of §III-D, the 3-D positions of the left hand, the right hand
//! and the head: the area-weighted centroids of the shapes of the links that carry the
//! points `l_palm`, `r_palm` and `head` (the whole hand with its fingers; head and neck),
//! which is where the centroids of the skin blobs that the stereo tracker triangulates
//! lie. They are added to the model as points `blob_l_palm`, `blob_r_palm`, `blob_head`.
//!
//! **Silhouette edges** ([`UpperBody::project_edges`]). Every shape's occluding outline
//! is projected with an ideal pinhole ([`CameraView`]) and sampled every
//! `spacing_px` pixels:
//! - a capsule (segment `AB`, radius `r`): the two side lines of its projection, the
//!   image segment `ab` offset on each side by the projected radius at each end
//!   (`f·r/z_A`, `f·r/z_B`; the trapezoid of a cone, as the cylinders of the paper's
//!   model). The end caps are not sampled: they lie inside the neighbouring segment
//!   (elbow, shoulder) or are the hand;
//! - a sphere: the circle of radius `f·r/z` about the projected centre (the exact
//!   outline is an ellipse; the error is below 1 % of the radius within 8° of the
//!   optical axis);
//! - a box: the outline of its projection (the boundary of the convex hull of its eight
//!   projected corners), found as the edges between faces towards and away from the eye.
//!
//! Self-occlusion is not resolved (as in Deutscher et al. 2000 and the paper): edges of
//! a limb behind the trunk are still sampled. Shapes with a point behind or too close to
//! the camera (`z < z_min`) are skipped for that view.
//!
//! Everything per particle is allocation-free: a [`ModelWorkspace`] holds the kinematic
//! state, the shape poses and the edge sample buffer.

use crate::cues::{EdgeForm, MapRef};
use crate::error::{Error, Result};
use nalgebra::{Isometry3, Point2, Point3, Vector2, Vector3};
use oac_core::Camera;
use robot_model::{BodyShapes, Model, Primitive, ShapePoses, State};

/// The upper-body URDF (`datasets/models/human_upper_body.urdf`), embedded.
pub const UPPER_BODY_URDF: &str = include_str!("../../../datasets/models/human_upper_body.urdf");

/// The joints the paper's 14-DOF model locks (at 0 rad).
pub const LOCKED_JOINTS: [&str; 4] = ["l_wrist_flex", "l_wrist_dev", "r_wrist_flex", "r_wrist_dev"];

/// Prefix of the points [`UpperBody`] adds for `f_1, f_2, f_3` (e.g. `blob_l_palm`).
pub const BLOB_POINT_PREFIX: &str = "blob_";

/// Smallest bounding radius (m) of the shapes [`UpperBody::paper`] outlines: the palm
/// box (7.2 cm) is outlined, the finger boxes (4.4–4.6 cm) and the thumb (5.4 cm) are not.
pub const PAPER_MIN_OUTLINE_RADIUS_M: f64 = 0.06;

/// The model points of `f_1, f_2, f_3` (§III-D): left hand, right hand, head, in the
/// order of [`crate::blobs::BodyPart`].
/// They are the URDF's `marker_l_palm`, `marker_r_palm` and `marker_head` links, which
/// robot-model turns into attached points without the `marker_` prefix.
pub const ENTITY_POINTS: [&str; 3] = ["l_palm", "r_palm", "head"];

/// An ideal pinhole view of a [`Camera`], precomputed for fast projection.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraView {
    camera_from_world: Isometry3<f64>,
    centre: Point3<f64>,
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    width: f64,
    height: f64,
    z_min: f64,
}

impl CameraView {
    /// The ideal (distortion-free) pinhole of `camera`; points nearer than `z_min` (m,
    /// along the optical axis) count as not visible.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless `z_min` is finite and positive.
    pub fn new(camera: &Camera, z_min: f64) -> Result<Self> {
        if !(z_min.is_finite() && z_min > 0.0) {
            return Err(Error::InvalidParameter {
                name: "z_min",
                value: z_min,
                reason: "must be finite and positive (m)",
            });
        }
        let k = camera.intrinsics();
        let ((fx, fy), (cx, cy)) = (k.focal(), k.principal_point());
        Ok(Self {
            camera_from_world: camera.world_from_camera().inverse(),
            centre: camera.centre(),
            fx,
            fy,
            cx,
            cy,
            width: f64::from(camera.width()),
            height: f64::from(camera.height()),
            z_min,
        })
    }

    /// The camera's centre (world, m).
    pub fn centre(&self) -> Point3<f64> {
        self.centre
    }

    /// Image size `(width, height)` in pixels.
    pub fn size(&self) -> (f64, f64) {
        (self.width, self.height)
    }

    /// The point in the camera frame.
    #[inline]
    pub fn to_camera(&self, p_world: &Point3<f64>) -> Point3<f64> {
        self.camera_from_world * p_world
    }

    /// Pixel of a camera-frame point, `None` nearer than `z_min`.
    #[inline]
    pub fn pixel_of_camera_point(&self, p: &Point3<f64>) -> Option<Point2<f64>> {
        if p.z < self.z_min {
            return None;
        }
        let inv = 1.0 / p.z;
        Some(Point2::new(
            self.cx + self.fx * p.x * inv,
            self.cy + self.fy * p.y * inv,
        ))
    }

    /// Pixel of a world point, `None` nearer than `z_min`.
    #[inline]
    pub fn project(&self, p_world: &Point3<f64>) -> Option<Point2<f64>> {
        self.pixel_of_camera_point(&self.to_camera(p_world))
    }

    /// Projected length (px) of `r` metres at depth `z` (mean of `fx`, `fy`).
    #[inline]
    fn projected_radius(&self, r: f64, z: f64) -> f64 {
        0.5 * (self.fx + self.fy) * r / z
    }
}

/// How one shape's outline is drawn (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Outline {
    Capsule {
        half_height: f64,
        radius: f64,
    },
    Sphere {
        radius: f64,
    },
    Box {
        half_extents: nalgebra::Vector3<f64>,
    },
}

/// The per-particle (per-thread) state of the model: kinematics, shape poses and the
/// projected edge samples.
#[derive(Debug, Clone)]
pub struct ModelWorkspace {
    state: State,
    poses: ShapePoses,
    /// Edge samples of the last [`UpperBody::project_edges`] call.
    edges: Vec<Point2<f64>>,
    /// Scratch: projected box corners and their hull.
    corners: Vec<Point2<f64>>,
    hull: Vec<Point2<f64>>,
}

impl ModelWorkspace {
    /// The edge samples (px) of the last [`UpperBody::project_edges`] call.
    pub fn edges(&self) -> &[Point2<f64>] {
        &self.edges
    }

    /// The kinematic state of the last [`UpperBody::pose`] call.
    pub fn state(&self) -> &State {
        &self.state
    }
}

/// The upper-body model (module docs).
#[derive(Debug, Clone)]
pub struct UpperBody {
    model: Model,
    shapes: BodyShapes,
    /// `(shape index, outline)` of the outlined shapes.
    outlines: Vec<(usize, Outline)>,
    entity_points: [usize; 3],
}

impl UpperBody {
    /// The paper's 14-DOF model: the embedded URDF with [`LOCKED_JOINTS`] locked at 0,
    /// outlining the shapes of at least [`PAPER_MIN_OUTLINE_RADIUS_M`] (trunk, neck,
    /// head, arms and palms; not the fingers and the thumb, which are 2–3 px wide at
    /// 320 × 240 and which the skin blobs cover).
    ///
    /// # Errors
    /// Model errors ([`Error::Robot`]); none for the embedded URDF.
    pub fn paper() -> Result<Self> {
        let full = Model::from_urdf_str(UPPER_BODY_URDF)?;
        let locks: Vec<(&str, f64)> = LOCKED_JOINTS.iter().map(|&j| (j, 0.0)).collect();
        Self::from_model(full.with_locked_joints(&locks)?)?
            .with_min_outline_radius(PAPER_MIN_OUTLINE_RADIUS_M)
    }

    /// Outlines (for edges and regions) only the shapes whose bounding radius
    /// ([`robot_model::BodyShape::bounding_radius`]) is at least `radius_m`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a negative or non-finite radius, [`Error::Empty`]
    /// if no shape is left.
    pub fn with_min_outline_radius(mut self, radius_m: f64) -> Result<Self> {
        if !(radius_m.is_finite() && radius_m >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "radius_m",
                value: radius_m,
                reason: "must be finite and non-negative",
            });
        }
        let shapes = self.shapes.shapes();
        self.outlines.retain(|(k, _)| {
            shapes
                .get(*k)
                .is_some_and(|s| s.bounding_radius() >= radius_m)
        });
        if self.outlines.is_empty() {
            return Err(Error::Empty {
                what: "outlined shapes",
            });
        }
        Ok(self)
    }

    /// How many shapes are outlined.
    pub fn outlined_shapes(&self) -> usize {
        self.outlines.len()
    }

    /// A model with the points of [`ENTITY_POINTS`] and any box, sphere, capsule or
    /// cylinder shapes (cylinders are outlined as capsules of the same radius).
    ///
    /// # Errors
    /// [`Error::Robot`] if a point of [`ENTITY_POINTS`] is missing or the shapes are
    /// invalid; [`Error::Empty`] if the model has no shapes.
    pub fn from_model(model: Model) -> Result<Self> {
        let shapes = BodyShapes::new(&model)?;
        if shapes.shape_count() == 0 {
            return Err(Error::Empty {
                what: "upper-body model shapes",
            });
        }
        let outlines = shapes
            .shapes()
            .iter()
            .enumerate()
            .map(|(k, s)| {
                (
                    k,
                    match *s.primitive() {
                        Primitive::Ball { radius } => Outline::Sphere { radius },
                        Primitive::Cuboid { half_extents } => Outline::Box { half_extents },
                        Primitive::Cylinder {
                            half_height,
                            radius,
                        }
                        | Primitive::Capsule {
                            half_height,
                            radius,
                        } => Outline::Capsule {
                            half_height,
                            radius,
                        },
                    },
                )
            })
            .collect();
        // f_i: the area-weighted centroid of the shapes of the link that carries each
        // entity point (the hand with its fingers; the head with the neck), i.e. the
        // centre of the skin blob the stereo tracker triangulates; the point itself if
        // its link has no shapes.
        let mut model = model;
        let mut entity_points = [0; 3];
        for (slot, name) in entity_points.iter_mut().zip(ENTITY_POINTS) {
            let point = model.point_index(name)?;
            let (link, offset) = {
                let p = &model.points()[point];
                (p.link, p.offset)
            };
            let (mut sum, mut area) = (Vector3::zeros(), 0.0);
            for s in shapes.shapes().iter().filter(|s| s.link() == link) {
                sum += s.link_from_local().translation.vector * s.area();
                area += s.area();
            }
            let centre = if area > 0.0 { sum / area } else { offset };
            *slot = model.add_point(format!("{BLOB_POINT_PREFIX}{name}"), link, centre)?;
        }
        Ok(Self {
            model,
            shapes,
            outlines,
            entity_points,
        })
    }

    /// The kinematic model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The link shapes.
    pub fn shapes(&self) -> &BodyShapes {
        &self.shapes
    }

    /// Degrees of freedom (14 for [`UpperBody::paper`]).
    pub fn dof(&self) -> usize {
        self.model.dof()
    }

    /// A workspace for [`UpperBody::pose`] and [`UpperBody::project_edges`].
    pub fn new_workspace(&self) -> ModelWorkspace {
        ModelWorkspace {
            state: self.model.new_state(),
            poses: self.shapes.new_poses(),
            edges: Vec::new(),
            corners: Vec::with_capacity(8),
            hull: Vec::with_capacity(9),
        }
    }

    /// Forward kinematics of configuration `q` and placement of the shapes.
    ///
    /// # Errors
    /// [`Error::Robot`] for a configuration of the wrong length or with non-finite values.
    pub fn pose(&self, q: &[f64], ws: &mut ModelWorkspace) -> Result<()> {
        self.model.forward(q, &mut ws.state)?;
        self.shapes.place(&ws.state, &mut ws.poses)?;
        Ok(())
    }

    /// `f_1(s), f_2(s), f_3(s)` (§III-D): left hand, right hand and head in the world
    /// frame, for the configuration of the last [`UpperBody::pose`].
    ///
    /// # Errors
    /// [`Error::Robot`] if the workspace belongs to another model.
    pub fn entities(&self, ws: &ModelWorkspace) -> Result<[Point3<f64>; 3]> {
        let mut out = [Point3::origin(); 3];
        for (o, &p) in out.iter_mut().zip(&self.entity_points) {
            *o = self.model.point_position(&ws.state, p)?;
        }
        Ok(out)
    }

    /// `f_i(s)` of entity `i` (0 left hand, 1 right hand, 2 head) for the last
    /// [`UpperBody::pose`] and its world-frame Jacobian (rows 0–2: the point's linear
    /// velocity per unit of each DOF) into `jacobian` (6 × dof, from
    /// [`UpperBody::new_jacobian`]). Allocates nothing.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an entity index above 2; [`Error::Robot`] for a
    /// workspace or buffer of another model.
    pub fn entity_jacobian(
        &self,
        ws: &ModelWorkspace,
        entity: usize,
        jacobian: &mut nalgebra::Matrix6xX<f64>,
    ) -> Result<Point3<f64>> {
        let &point = self
            .entity_points
            .get(entity)
            .ok_or(Error::InvalidParameter {
                name: "entity",
                value: entity as f64,
                reason: "must be 0 (left hand), 1 (right hand) or 2 (head)",
            })?;
        self.model
            .point_jacobian_into(&ws.state, point, robot_model::Frame::World, jacobian)?;
        Ok(self.model.point_position(&ws.state, point)?)
    }

    /// A zeroed Jacobian buffer for [`UpperBody::entity_jacobian`].
    pub fn new_jacobian(&self) -> nalgebra::Matrix6xX<f64> {
        self.model.new_jacobian()
    }

    /// Samples the silhouette edges of the posed model (last [`UpperBody::pose`]) in
    /// `view`, one point every `spacing_px` pixels along every outline (module docs),
    /// into the workspace ([`ModelWorkspace::edges`]); returns their number. Samples
    /// outside the image are kept (the likelihood treats them as off-edge).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless `spacing_px` is finite and ≥ 0.25.
    pub fn project_edges(
        &self,
        view: &CameraView,
        spacing_px: f64,
        ws: &mut ModelWorkspace,
    ) -> Result<usize> {
        check_spacing(spacing_px)?;
        let ModelWorkspace { poses, edges, .. } = ws;
        edges.clear();
        self.for_each_edge_sample(view, spacing_px, poses, |p| edges.push(p));
        Ok(edges.len())
    }

    /// The edge cue's error of `view` for the posed model (last [`UpperBody::pose`]):
    /// [`crate::cues::edge_error`] of the samples [`UpperBody::project_edges`] would
    /// give, computed as they are drawn, without storing them (the filter's hot path;
    /// the same value to the bit).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless `spacing_px` is finite and ≥ 0.25.
    pub fn edge_error(
        &self,
        view: &CameraView,
        spacing_px: f64,
        map: &MapRef<'_>,
        form: EdgeForm,
        ws: &ModelWorkspace,
    ) -> Result<f64> {
        check_spacing(spacing_px)?;
        let (mut sum, mut count) = (0.0f64, 0usize);
        match form {
            EdgeForm::Ssd => self.for_each_edge_sample(view, spacing_px, &ws.poses, |p| {
                let d = 1.0 - f64::from(map.at(&p));
                sum += d * d;
                count += 1;
            }),
            EdgeForm::Sad => self.for_each_edge_sample(view, spacing_px, &ws.poses, |p| {
                sum += f64::from(map.at(&p));
                count += 1;
            }),
        }
        Ok(match (count, form) {
            (0, _) => 1.0,
            (m, EdgeForm::Ssd) => sum / m as f64,
            (m, EdgeForm::Sad) => 1.0 - sum / m as f64,
        })
    }

    /// Calls `out` with every edge sample of the posed shapes in `view` (module docs), in
    /// the order of [`UpperBody::project_edges`].
    #[inline]
    fn for_each_edge_sample(
        &self,
        view: &CameraView,
        spacing_px: f64,
        poses: &ShapePoses,
        mut out: impl FnMut(Point2<f64>),
    ) {
        for &(shape, outline) in &self.outlines {
            let Some(world_from_local) = poses.world_from_local().get(shape) else {
                continue;
            };
            let camera_from_local = view.camera_from_world * world_from_local;
            match outline {
                Outline::Capsule {
                    half_height,
                    radius,
                } => match capsule_image(view, &camera_from_local, half_height, radius) {
                    None => {}
                    Some(CapsuleImage::EndOn { centre, radius }) => {
                        sample_circle(centre, radius, spacing_px, &mut out);
                    }
                    Some(CapsuleImage::Side {
                        pa,
                        pb,
                        normal,
                        ra,
                        rb,
                    }) => {
                        for side in [1.0, -1.0] {
                            let p0 = pa + normal * (side * ra);
                            let p1 = pb + normal * (side * rb);
                            sample_segment(p0, p1, spacing_px, &mut out);
                        }
                    }
                },
                Outline::Sphere { radius } => {
                    let c = camera_from_local * Point3::origin();
                    if let Some(pc) = view.pixel_of_camera_point(&c) {
                        sample_circle(pc, view.projected_radius(radius, c.z), spacing_px, &mut out);
                    }
                }
                Outline::Box { half_extents: h } => {
                    box_silhouette(view, &camera_from_local, &h, spacing_px, &mut out);
                }
            }
        }
    }

    /// Samples the interior of every projected shape (the body regions of the region
    /// cue, eq. 1) on a grid of `spacing_px` pixels into `out` (cleared first); returns
    /// their number. Capsules give rows across the trapezoid of [`Self::project_edges`],
    /// spheres the grid points inside their circle, boxes those inside the hull of their
    /// corners. Overlapping shapes are sampled once each.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless `spacing_px` is finite and ≥ 0.25.
    pub fn project_regions(
        &self,
        view: &CameraView,
        spacing_px: f64,
        ws: &mut ModelWorkspace,
        out: &mut Vec<Point2<f64>>,
    ) -> Result<usize> {
        check_spacing(spacing_px)?;
        out.clear();
        let ModelWorkspace {
            poses,
            corners,
            hull,
            ..
        } = ws;
        for &(shape, outline) in &self.outlines {
            let Some(world_from_local) = poses.world_from_local().get(shape) else {
                continue;
            };
            let camera_from_local = view.camera_from_world * world_from_local;
            match outline {
                Outline::Capsule {
                    half_height,
                    radius,
                } => match capsule_image(view, &camera_from_local, half_height, radius) {
                    None => {}
                    Some(CapsuleImage::EndOn { centre, radius }) => {
                        sample_disc(centre, radius, spacing_px, out);
                    }
                    Some(CapsuleImage::Side {
                        pa,
                        pb,
                        normal,
                        ra,
                        rb,
                    }) => {
                        let d = pb - pa;
                        let steps = ((d.norm() / spacing_px).round() as usize).max(1);
                        for k in 0..steps {
                            let t = (k as f64 + 0.5) / steps as f64;
                            let c = pa + d * t;
                            let r = ra + (rb - ra) * t;
                            let across = ((2.0 * r / spacing_px).round() as usize).max(1);
                            for m in 0..across {
                                let u = -r + (m as f64 + 0.5) * (2.0 * r / across as f64);
                                out.push(c + normal * u);
                            }
                        }
                    }
                },
                Outline::Sphere { radius } => {
                    let c = camera_from_local * Point3::origin();
                    if let Some(pc) = view.pixel_of_camera_point(&c) {
                        sample_disc(pc, view.projected_radius(radius, c.z), spacing_px, out);
                    }
                }
                Outline::Box { half_extents: h } => {
                    if !box_hull(view, &camera_from_local, &h, corners, hull) {
                        continue;
                    }
                    let (mut x0, mut y0, mut x1, mut y1) = (
                        f64::INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::NEG_INFINITY,
                    );
                    for p in hull.iter() {
                        x0 = x0.min(p.x);
                        y0 = y0.min(p.y);
                        x1 = x1.max(p.x);
                        y1 = y1.max(p.y);
                    }
                    let (nx, ny) = (
                        ((x1 - x0) / spacing_px).ceil().max(1.0) as usize,
                        ((y1 - y0) / spacing_px).ceil().max(1.0) as usize,
                    );
                    for iy in 0..ny {
                        for ix in 0..nx {
                            let p = Point2::new(
                                x0 + (ix as f64 + 0.5) * spacing_px,
                                y0 + (iy as f64 + 0.5) * spacing_px,
                            );
                            if inside_convex(hull, &p) {
                                out.push(p);
                            }
                        }
                    }
                }
            }
        }
        Ok(out.len())
    }
}

/// The sample spacing check of [`UpperBody::project_edges`] and its kin.
fn check_spacing(spacing_px: f64) -> Result<()> {
    if spacing_px.is_finite() && spacing_px >= 0.25 {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name: "spacing_px",
            value: spacing_px,
            reason: "must be finite and at least 0.25 px",
        })
    }
}

/// The image of a capsule (module docs).
enum CapsuleImage {
    /// The projected axis `pa → pb`, its unit normal and the projected radii at its ends.
    Side {
        pa: Point2<f64>,
        pb: Point2<f64>,
        normal: Vector2<f64>,
        ra: f64,
        rb: f64,
    },
    /// Seen end-on: the circle of the nearer cap.
    EndOn { centre: Point2<f64>, radius: f64 },
}

/// The image of a capsule whose axis runs along its local y (parry's convention), `None`
/// if an end is nearer than the view's `z_min`.
fn capsule_image(
    view: &CameraView,
    camera_from_local: &Isometry3<f64>,
    half_height: f64,
    radius: f64,
) -> Option<CapsuleImage> {
    let a = camera_from_local * Point3::new(0.0, half_height, 0.0);
    let b = camera_from_local * Point3::new(0.0, -half_height, 0.0);
    let (pa, pb) = (
        view.pixel_of_camera_point(&a)?,
        view.pixel_of_camera_point(&b)?,
    );
    let d = pb - pa;
    let len = d.norm();
    if len < 1e-9 {
        return Some(CapsuleImage::EndOn {
            centre: pa,
            radius: view.projected_radius(radius, a.z.min(b.z)),
        });
    }
    Some(CapsuleImage::Side {
        pa,
        pb,
        normal: Vector2::new(-d.y, d.x) / len,
        ra: view.projected_radius(radius, a.z),
        rb: view.projected_radius(radius, b.z),
    })
}

/// The convex hull of a box's eight projected corners into `hull` (`corners` is
/// scratch); `false` if a corner is nearer than the view's `z_min`.
fn box_hull(
    view: &CameraView,
    camera_from_local: &Isometry3<f64>,
    h: &Vector3<f64>,
    corners: &mut Vec<Point2<f64>>,
    hull: &mut Vec<Point2<f64>>,
) -> bool {
    corners.clear();
    for k in 0..8u8 {
        let s = |bit: u8| if k & bit == 0 { -1.0 } else { 1.0 };
        let p = camera_from_local * Point3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z);
        match view.pixel_of_camera_point(&p) {
            Some(px) => corners.push(px),
            None => return false,
        }
    }
    convex_hull(corners, hull);
    true
}

/// Samples the silhouette of a box (its projected outline, the boundary of the convex
/// hull of its eight projected corners) every `spacing` px into `out`; nothing if a
/// corner is nearer than the view's `z_min` or the eye is inside the box.
///
/// For a convex polyhedron the silhouette edges are exactly the edges between a face
/// that faces the eye and one that faces away; with the box centre `t` and unit axes
/// `r_i` in the camera frame, face `±i` faces the eye iff `±(r_i · t) + h_i < 0`. This
/// needs neither a sort nor a hull (the hull of [`box_hull`] gives the same outline).
fn box_silhouette(
    view: &CameraView,
    camera_from_local: &Isometry3<f64>,
    h: &Vector3<f64>,
    spacing: f64,
    out: &mut impl FnMut(Point2<f64>),
) {
    let r = camera_from_local.rotation.to_rotation_matrix().into_inner();
    let t = camera_from_local.translation.vector;
    let axes = [
        r.column(0).into_owned() * h.x,
        r.column(1).into_owned() * h.y,
        r.column(2).into_owned() * h.z,
    ];
    let mut px = [Point2::origin(); 8];
    for (k, slot) in px.iter_mut().enumerate() {
        let s = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
        let c = Point3::from(t + axes[0] * s(1) + axes[1] * s(2) + axes[2] * s(4));
        match view.pixel_of_camera_point(&c) {
            Some(p) => *slot = p,
            None => return,
        }
    }
    // front[i][0]: face −i faces the eye; front[i][1]: face +i.
    let hs = [h.x, h.y, h.z];
    let mut front = [[false; 2]; 3];
    for i in 0..3 {
        let d = r.column(i).dot(&t);
        front[i] = [d > hs[i], d < -hs[i]];
    }
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for sb in 0..2 {
            for sc in 0..2 {
                if front[b][sb] == front[c][sc] {
                    continue;
                }
                // The edge along axis a at side sb of axis b and sc of axis c.
                let base = (sb << b) | (sc << c);
                sample_segment(px[base], px[base | (1 << a)], spacing, out);
            }
        }
    }
}

/// Grid points every `spacing` px inside a disc (at least its centre).
fn sample_disc(c: Point2<f64>, r: f64, spacing: f64, out: &mut Vec<Point2<f64>>) {
    let n = (r / spacing).floor() as i64;
    let start = out.len();
    for iy in -n..=n {
        for ix in -n..=n {
            let (dx, dy) = (ix as f64 * spacing, iy as f64 * spacing);
            if dx * dx + dy * dy <= r * r {
                out.push(Point2::new(c.x + dx, c.y + dy));
            }
        }
    }
    if out.len() == start {
        out.push(c);
    }
}

/// Whether `p` lies inside (or on) the convex polygon `hull` (either orientation).
fn inside_convex(hull: &[Point2<f64>], p: &Point2<f64>) -> bool {
    let n = hull.len();
    if n < 3 {
        return false;
    }
    let mut sign = 0.0f64;
    for k in 0..n {
        let (a, b) = (hull[k], hull[(k + 1) % n]);
        let c = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
        if c != 0.0 {
            if sign == 0.0 {
                sign = c.signum();
            } else if c.signum() != sign {
                return false;
            }
        }
    }
    true
}

/// Points every `spacing` px along `p0 → p1`, at the centres of equal steps (at least
/// one point).
fn sample_segment(
    p0: Point2<f64>,
    p1: Point2<f64>,
    spacing: f64,
    out: &mut impl FnMut(Point2<f64>),
) {
    let d = p1 - p0;
    // `+ 0.5` and truncation round a non-negative length without a libm call.
    let n = ((d.norm() / spacing + 0.5) as usize).max(1);
    let step = d / n as f64;
    let mut p = p0 + step * 0.5;
    for _ in 0..n {
        out(p);
        p += step;
    }
}

/// Points every `spacing` px round a circle (at least 8).
fn sample_circle(c: Point2<f64>, r: f64, spacing: f64, out: &mut impl FnMut(Point2<f64>)) {
    let n = ((std::f64::consts::TAU * r / spacing + 0.5) as usize).max(8);
    // One sin_cos, then rotation by the step angle (the accumulated rounding error is
    // ~n·1e-16 of r, far below a pixel).
    let (ds, dc) = (std::f64::consts::TAU / n as f64).sin_cos();
    let (mut co, mut s) = (r, 0.0);
    for _ in 0..n {
        out(Point2::new(c.x + co, c.y + s));
        (co, s) = (co * dc - s * ds, co * ds + s * dc);
    }
}

/// The convex hull of `points` (Andrew's monotone chain), without repeating the first
/// point. `points` is sorted in place.
fn convex_hull(points: &mut [Point2<f64>], hull: &mut Vec<Point2<f64>>) {
    hull.clear();
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: Point2<f64>, a: Point2<f64>, b: Point2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let push = |hull: &mut Vec<Point2<f64>>, start: usize, p: Point2<f64>| {
        while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
        {
            hull.pop();
        }
        hull.push(p);
    };
    for &p in points.iter() {
        push(hull, 0, p);
    }
    // The upper chain starts from the lower chain's last point.
    let start = hull.len().saturating_sub(1);
    for &p in points.iter().rev().skip(1) {
        push(hull, start, p);
    }
    hull.pop();
}
