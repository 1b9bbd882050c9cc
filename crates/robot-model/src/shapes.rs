//! Link shapes for vision: collision geometry placed by forward kinematics,
//! closest-point queries and surface sampling.
//!
//! [`BodyShapes::new`] turns every collision shape of every link into a
//! [`BodyShape`]: a [`Primitive`] (ball, cuboid, cylinder, capsule), the matching
//! `parry3d-f64` shape, its pose on the link and its surface area. Then:
//!
//! - [`BodyShapes::place`] writes each shape's world pose for a kinematic [`State`]
//!   into a caller-owned [`ShapePoses`] buffer (no allocation), so one `BodyShapes`
//!   serves any number of particles or threads, each with its own buffer;
//! - [`BodyShapes::closest_point`] maps a world point to the nearest surface point, its
//!   outward normal, signed distance (negative inside), link and shape;
//!   [`BodyShapes::closest_points_into`] does the same for a batch in parallel;
//! - [`BodyShapes::sample_local`] draws area-uniform surface samples in link frames
//!   once, and [`BodyShapes::to_world`] moves them with the body for any state
//!   (sample once, track many frames); [`BodyShapes::sample_surface`] does both.
//!
//! # Frames
//!
//! URDF cylinders and capsules run along their shape frame's **z** axis, parry's along
//! **y**. Each shape therefore has a *local* frame in parry's convention:
//! `link_from_local = link_from_shape · shape_from_local`, where `shape_from_local`
//! is +90° about x (it maps local y onto shape z) for cylinders and capsules and the
//! identity for boxes and spheres. [`Primitive`] parameters, [`BodyShape::parry`] and
//! [`ShapePoses::parry_pose`] are all in this local frame. parry 0.31 speaks glam
//! (`glamx`); [`to_parry_pose`], [`to_parry_vector`] and [`from_parry_vector`] convert
//! at this boundary.
//!
//! # Queries
//!
//! Projections and normals are computed in closed form per primitive (they agree
//! with parry's `PointQuery::project_point`, which the unit tests check) because the
//! queries also need the outward normal of the face the point projects to, which
//! parry does not report for every shape. The normal is the face normal for points on
//! or inside a shape (so it is defined at distance 0) and the direction from the
//! surface point to the query point outside (the distance gradient: at edges and
//! corners of boxes and cylinder rims it bisects the faces).
//!
//! Over several shapes, [`BodyShapes::closest_point`] picks the shape with the
//! smallest *signed* distance: the signed distance of the union of the shapes (exact
//! outside, and the deepest shape inside), which is the surface a camera sees where
//! shapes overlap at joints. Bounding spheres prune shapes that cannot win.
//!
//! # Meshes
//!
//! Mesh geometry is kept by file name only (see [`Geometry::Mesh`]); such shapes are
//! skipped here — neither queried nor sampled — and counted by
//! [`BodyShapes::skipped_meshes`]. A model without (primitive) collision shapes
//! gives `None` from the queries and no samples.

use crate::error::{Error, Result};
use crate::kinematics::State;
use crate::model::{Geometry, Model};
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose3, Rot3, Vector as ParryVector};
use parry3d_f64::shape::SharedShape;
use rand::RngExt;
use rayon::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// A collision primitive in its local frame (parry's convention: centred at the
/// origin, cylinders and capsules along **y**). Lengths in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Primitive {
    /// Sphere.
    Ball {
        /// Radius.
        radius: f64,
    },
    /// Box.
    Cuboid {
        /// Half side lengths along x, y, z.
        half_extents: Vector3<f64>,
    },
    /// Cylinder along y, from `-half_height` to `half_height`.
    Cylinder {
        /// Half of the length.
        half_height: f64,
        /// Radius.
        radius: f64,
    },
    /// Capsule along y: the cap centres are at `y = ±half_height`.
    Capsule {
        /// Half of the distance between the cap centres.
        half_height: f64,
        /// Radius.
        radius: f64,
    },
}

/// A surface point in a shape's local frame: position, outward unit normal and the
/// query point's signed distance to it.
#[derive(Debug, Clone, Copy)]
struct LocalProjection {
    point: Point3<f64>,
    normal: Vector3<f64>,
    distance: f64,
}

/// `+1` for non-negative values, `-1` otherwise (so that 0 maps to a valid side).
#[inline]
fn side(x: f64) -> f64 {
    if x >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// Unit direction of `(x, z)` in the xz-plane and its length (`(1, 0)` at the axis).
#[inline]
fn radial(x: f64, z: f64) -> (f64, f64, f64) {
    let rho = x.hypot(z);
    if rho > 0.0 && rho.is_finite() {
        (x / rho, z / rho, rho)
    } else {
        (1.0, 0.0, rho)
    }
}

impl Primitive {
    /// Surface area (m²), exact: box `2(ab + bc + ca)` for full sides `a, b, c`,
    /// sphere `4πr²`, cylinder `2πrh + 2πr²`, capsule `2πrh + 4πr²` (`h` the length
    /// of the cylindrical part).
    pub fn area(&self) -> f64 {
        match *self {
            Primitive::Ball { radius } => 4.0 * PI * radius * radius,
            Primitive::Cuboid { half_extents: h } => 8.0 * (h.x * h.y + h.y * h.z + h.z * h.x),
            Primitive::Cylinder {
                half_height,
                radius,
            } => 4.0 * PI * radius * half_height + 2.0 * PI * radius * radius,
            Primitive::Capsule {
                half_height,
                radius,
            } => 4.0 * PI * radius * half_height + 4.0 * PI * radius * radius,
        }
    }

    /// Radius of the smallest origin-centred sphere that contains the shape (m).
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Primitive::Ball { radius } => radius,
            Primitive::Cuboid { half_extents } => half_extents.norm(),
            Primitive::Cylinder {
                half_height,
                radius,
            } => half_height.hypot(radius),
            Primitive::Capsule {
                half_height,
                radius,
            } => half_height + radius,
        }
    }

    /// The parry shape (in the same local frame).
    pub fn to_parry(&self) -> SharedShape {
        match *self {
            Primitive::Ball { radius } => SharedShape::ball(radius),
            Primitive::Cuboid { half_extents: h } => SharedShape::cuboid(h.x, h.y, h.z),
            Primitive::Cylinder {
                half_height,
                radius,
            } => SharedShape::cylinder(half_height, radius),
            Primitive::Capsule {
                half_height,
                radius,
            } => SharedShape::capsule_y(half_height, radius),
        }
    }

    /// The primitive of a URDF geometry and the rotation `shape_from_local` that maps
    /// its local (parry) frame into the URDF shape frame; `None` for meshes.
    pub(crate) fn from_geometry(g: &Geometry) -> Option<(Primitive, UnitQuaternion<f64>)> {
        // +90° about x maps parry's y axis onto URDF's z axis.
        let y_to_z = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2);
        match g {
            Geometry::Box { size } => Some((
                Primitive::Cuboid {
                    half_extents: size * 0.5,
                },
                UnitQuaternion::identity(),
            )),
            Geometry::Sphere { radius } => Some((
                Primitive::Ball { radius: *radius },
                UnitQuaternion::identity(),
            )),
            Geometry::Cylinder { radius, length } => Some((
                Primitive::Cylinder {
                    half_height: 0.5 * length,
                    radius: *radius,
                },
                y_to_z,
            )),
            Geometry::Capsule { radius, length } => Some((
                Primitive::Capsule {
                    half_height: 0.5 * length,
                    radius: *radius,
                },
                y_to_z,
            )),
            Geometry::Mesh { .. } => None,
        }
    }

    /// `Err` unless every size is finite and positive (capsule half height may be 0).
    fn check(&self, link: &str) -> Result<()> {
        let bad = |field: &'static str, value: f64| Error::InvalidValue {
            element: link.to_owned(),
            field,
            value,
            reason: "shape sizes must be finite and positive",
        };
        let positive = |field, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(field, v))
            }
        };
        match *self {
            Primitive::Ball { radius } => positive("sphere radius", radius),
            Primitive::Cuboid { half_extents } => half_extents
                .iter()
                .try_for_each(|&x| positive("box size", x)),
            Primitive::Cylinder {
                half_height,
                radius,
            } => {
                positive("cylinder radius", radius)?;
                positive("cylinder length", half_height)
            }
            Primitive::Capsule {
                half_height,
                radius,
            } => {
                positive("capsule radius", radius)?;
                if half_height.is_finite() && half_height >= 0.0 {
                    Ok(())
                } else {
                    Err(bad("capsule length", half_height))
                }
            }
        }
    }

    /// Closest surface point to the local point `p`, with the outward normal and the
    /// signed distance (negative inside). See the module documentation for normals.
    fn project(&self, p: &Point3<f64>) -> LocalProjection {
        match *self {
            Primitive::Ball { radius } => {
                let rho = p.coords.norm();
                let normal = if rho > 0.0 && rho.is_finite() {
                    p.coords / rho
                } else {
                    // At the centre every direction is nearest.
                    Vector3::x()
                };
                LocalProjection {
                    point: Point3::from(normal * radius),
                    normal,
                    distance: rho - radius,
                }
            }
            Primitive::Capsule {
                half_height,
                radius,
            } => {
                let centre = Point3::new(0.0, p.y.clamp(-half_height, half_height), 0.0);
                let v = p - centre;
                let rho = v.norm();
                let normal = if rho > 0.0 && rho.is_finite() {
                    v / rho
                } else {
                    // On the axis: any direction normal to it is nearest.
                    Vector3::x()
                };
                LocalProjection {
                    point: centre + normal * radius,
                    normal,
                    distance: rho - radius,
                }
            }
            Primitive::Cuboid { half_extents: h } => {
                // Excess over each face pair: q_i > 0 outside that slab.
                let q = p.coords.abs() - h;
                let s = Vector3::new(side(p.x), side(p.y), side(p.z));
                // The face whose slab the point exceeds most (nearest face inside);
                // first axis wins ties.
                let i = q.imax();
                let mut face = Vector3::zeros();
                face[i] = s[i];
                let excess = q.map(|x| x.max(0.0));
                if excess == Vector3::zeros() {
                    let mut point = *p;
                    point[i] = s[i] * h[i];
                    LocalProjection {
                        point,
                        normal: face,
                        distance: q[i],
                    }
                } else {
                    let point = Point3::from(p.coords.zip_map(&h, |x, hi| x.clamp(-hi, hi)));
                    let v = excess.component_mul(&s);
                    let distance = v.norm();
                    let normal = if distance > 0.0 && distance.is_finite() {
                        v / distance
                    } else {
                        face
                    };
                    LocalProjection {
                        point,
                        normal,
                        distance,
                    }
                }
            }
            Primitive::Cylinder {
                half_height,
                radius,
            } => {
                let (ux, uz, rho) = radial(p.x, p.z);
                let sy = side(p.y);
                let qy = p.y.abs() - half_height;
                let qr = rho - radius;
                let rim = Point3::new(radius * ux, sy * half_height, radius * uz);
                let on_cap = Point3::new(p.x, sy * half_height, p.z);
                let on_side = Point3::new(radius * ux, p.y, radius * uz);
                let cap_normal = Vector3::new(0.0, sy, 0.0);
                let side_normal = Vector3::new(ux, 0.0, uz);
                if qy > 0.0 && qr > 0.0 {
                    let v = Vector3::new(qr * ux, sy * qy, qr * uz);
                    let distance = qy.hypot(qr);
                    let normal = if distance > 0.0 && distance.is_finite() {
                        v / distance
                    } else {
                        side_normal
                    };
                    LocalProjection {
                        point: rim,
                        normal,
                        distance,
                    }
                } else if qy > 0.0 {
                    LocalProjection {
                        point: on_cap,
                        normal: cap_normal,
                        distance: qy,
                    }
                } else if qr > 0.0 || qr >= qy {
                    // Outside the side, or inside and nearer the side (ties: side).
                    LocalProjection {
                        point: on_side,
                        normal: side_normal,
                        distance: qr,
                    }
                } else {
                    LocalProjection {
                        point: on_cap,
                        normal: cap_normal,
                        distance: qy,
                    }
                }
            }
        }
    }

    /// A surface point and its outward normal from three uniforms in `[0, 1)`, such
    /// that uniform inputs give area-uniform points: `u[0]` picks the face (box), side
    /// or cap by area, `u[1]` and `u[2]` place the point on it.
    fn sample(&self, u: [f64; 3]) -> (Point3<f64>, Vector3<f64>) {
        // Unit vector with polar cosine `c` about ±y and azimuth `phi`.
        let polar = |c: f64, phi: f64| {
            let s = (1.0 - c * c).max(0.0).sqrt();
            Vector3::new(s * phi.cos(), c, s * phi.sin())
        };
        match *self {
            Primitive::Ball { radius } => {
                // Archimedes: the y coordinate of a uniform point is uniform.
                let n = polar(2.0 * u[1] - 1.0, TAU * u[2]);
                (Point3::from(n * radius), n)
            }
            Primitive::Cuboid { half_extents: h } => {
                let face_areas = [h.y * h.z, h.z * h.x, h.x * h.y];
                let total = 2.0 * (face_areas[0] + face_areas[1] + face_areas[2]);
                let mut x = u[0] * total;
                let mut face = 5;
                for k in 0..6 {
                    let a = face_areas[k / 2];
                    if x < a {
                        face = k;
                        break;
                    }
                    x -= a;
                }
                let axis = face / 2;
                let sign = if face % 2 == 0 { 1.0 } else { -1.0 };
                let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
                let mut point = Point3::origin();
                point[axis] = sign * h[axis];
                point[a1] = (2.0 * u[1] - 1.0) * h[a1];
                point[a2] = (2.0 * u[2] - 1.0) * h[a2];
                let mut normal = Vector3::zeros();
                normal[axis] = sign;
                (point, normal)
            }
            Primitive::Cylinder {
                half_height,
                radius,
            } => {
                let side_area = 4.0 * PI * radius * half_height;
                let cap_area = PI * radius * radius;
                let x = u[0] * (side_area + 2.0 * cap_area);
                if x < side_area {
                    let phi = TAU * u[1];
                    let n = Vector3::new(phi.cos(), 0.0, phi.sin());
                    let y = (2.0 * u[2] - 1.0) * half_height;
                    (Point3::new(radius * n.x, y, radius * n.z), n)
                } else {
                    let sy = if x < side_area + cap_area { 1.0 } else { -1.0 };
                    let rho = radius * u[1].sqrt();
                    let phi = TAU * u[2];
                    (
                        Point3::new(rho * phi.cos(), sy * half_height, rho * phi.sin()),
                        Vector3::new(0.0, sy, 0.0),
                    )
                }
            }
            Primitive::Capsule {
                half_height,
                radius,
            } => {
                let side_area = 4.0 * PI * radius * half_height;
                let cap_area = 2.0 * PI * radius * radius;
                let x = u[0] * (side_area + 2.0 * cap_area);
                if x < side_area {
                    let phi = TAU * u[1];
                    let n = Vector3::new(phi.cos(), 0.0, phi.sin());
                    let y = (2.0 * u[2] - 1.0) * half_height;
                    (Point3::new(radius * n.x, y, radius * n.z), n)
                } else {
                    let sy = if x < side_area + cap_area { 1.0 } else { -1.0 };
                    // Hemisphere: the polar cosine of a uniform point is uniform in [0, 1].
                    let mut n = polar(u[1], TAU * u[2]);
                    n.y *= sy;
                    let centre = Point3::new(0.0, sy * half_height, 0.0);
                    (centre + n * radius, n)
                }
            }
        }
    }
}

/// One collision shape of a link, ready for queries.
#[derive(Debug, Clone)]
pub struct BodyShape {
    link: usize,
    collision_index: usize,
    primitive: Primitive,
    link_from_local: Isometry3<f64>,
    local_from_link: Isometry3<f64>,
    parry: SharedShape,
    area: f64,
    bounding_radius: f64,
}

impl BodyShape {
    /// Index of the link it belongs to.
    pub fn link(&self) -> usize {
        self.link
    }

    /// Index of the shape in that link's [`Link::collision`](crate::model::Link::collision)
    /// list.
    pub fn collision_index(&self) -> usize {
        self.collision_index
    }

    /// The primitive, in the shape's local (parry) frame.
    pub fn primitive(&self) -> &Primitive {
        &self.primitive
    }

    /// Pose of the local (parry) frame in the link frame: the URDF shape origin
    /// composed with the y→z axis fix for cylinders and capsules.
    pub fn link_from_local(&self) -> &Isometry3<f64> {
        &self.link_from_local
    }

    /// The parry shape, in the local frame (place it with [`ShapePoses::parry_pose`]).
    pub fn parry(&self) -> &SharedShape {
        &self.parry
    }

    /// Surface area (m²).
    pub fn area(&self) -> f64 {
        self.area
    }

    /// Radius of a sphere about the local origin that contains the shape (m).
    pub fn bounding_radius(&self) -> f64 {
        self.bounding_radius
    }
}

/// World poses of the shapes of a [`BodyShapes`] for one kinematic state, filled by
/// [`BodyShapes::place`]. Make one per thread or particle with
/// [`BodyShapes::new_poses`].
#[derive(Debug, Clone, PartialEq)]
pub struct ShapePoses {
    world_from_local: Vec<Isometry3<f64>>,
}

impl ShapePoses {
    /// `world_from_local` of every shape, in shape order.
    pub fn world_from_local(&self) -> &[Isometry3<f64>] {
        &self.world_from_local
    }

    /// The pose of shape `shape` as a parry pose, for parry's own queries on
    /// [`BodyShape::parry`] (ray casts, distances between shapes, ...).
    pub fn parry_pose(&self, shape: usize) -> Option<Pose3> {
        self.world_from_local.get(shape).map(to_parry_pose)
    }
}

/// The nearest surface point to a query point (see [`BodyShapes::closest_point`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// Link whose shape it lies on.
    pub link: usize,
    /// Shape index in [`BodyShapes::shapes`].
    pub shape: usize,
    /// The surface point (world frame, m).
    pub point: Point3<f64>,
    /// Outward surface normal there (world frame).
    pub normal: Unit<Vector3<f64>>,
    /// Signed distance of the query point to the surface (m): negative inside.
    pub distance: f64,
}

/// A surface sample in its link's frame (see [`BodyShapes::sample_local`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalSample {
    /// Link it moves with.
    pub link: usize,
    /// Shape index in [`BodyShapes::shapes`].
    pub shape: usize,
    /// Position in the link frame (m).
    pub local_point: Point3<f64>,
    /// Outward normal in the link frame.
    pub local_normal: Unit<Vector3<f64>>,
}

/// A surface sample placed in the world (see [`BodyShapes::to_world`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceSample {
    /// Link it moves with.
    pub link: usize,
    /// Shape index in [`BodyShapes::shapes`].
    pub shape: usize,
    /// Position in the world frame (m).
    pub point: Point3<f64>,
    /// Outward normal in the world frame.
    pub normal: Unit<Vector3<f64>>,
    /// Position in the link frame (m).
    pub local_point: Point3<f64>,
}

/// The collision shapes of a model, for closest-point queries and surface sampling
/// (see the module documentation).
#[derive(Debug, Clone)]
pub struct BodyShapes {
    shapes: Vec<BodyShape>,
    link_count: usize,
    skipped_meshes: usize,
    /// `cumulative_area[i]` = area of shapes `0..=i`.
    cumulative_area: Vec<f64>,
    total_area: f64,
}

/// Points per rayon task in batch queries (keeps small batches cheap).
const BATCH_MIN_LEN: usize = 64;

impl BodyShapes {
    /// Collects the collision shapes of every link of `model` (meshes are skipped and
    /// counted). Errors with [`Error::InvalidValue`] on a non-finite or non-positive
    /// size or a non-finite origin (which a validated model never has).
    pub fn new(model: &Model) -> Result<BodyShapes> {
        let mut shapes = Vec::new();
        let mut skipped_meshes = 0;
        for (link, l) in model.links().iter().enumerate() {
            for (collision_index, s) in l.collision.iter().enumerate() {
                let Some((primitive, shape_from_local)) = Primitive::from_geometry(&s.geometry)
                else {
                    skipped_meshes += 1;
                    continue;
                };
                primitive.check(&l.name)?;
                let t = &s.link_from_shape.translation.vector;
                let r = &s.link_from_shape.rotation.coords;
                if let Some(&bad) = t.iter().chain(r.iter()).find(|x| !x.is_finite()) {
                    return Err(Error::InvalidValue {
                        element: l.name.clone(),
                        field: "shape origin",
                        value: bad,
                        reason: "must be finite",
                    });
                }
                let link_from_local = s.link_from_shape
                    * Isometry3::from_parts(Translation3::identity(), shape_from_local);
                shapes.push(BodyShape {
                    link,
                    collision_index,
                    primitive,
                    link_from_local,
                    local_from_link: link_from_local.inverse(),
                    parry: primitive.to_parry(),
                    area: primitive.area(),
                    bounding_radius: primitive.bounding_radius(),
                });
            }
        }
        let mut cumulative_area = Vec::with_capacity(shapes.len());
        let mut total_area = 0.0;
        for s in &shapes {
            total_area += s.area;
            cumulative_area.push(total_area);
        }
        Ok(BodyShapes {
            shapes,
            link_count: model.links().len(),
            skipped_meshes,
            cumulative_area,
            total_area,
        })
    }

    /// Number of links of the model (with or without shapes).
    pub fn link_count(&self) -> usize {
        self.link_count
    }

    /// Number of (primitive) shapes.
    pub fn shape_count(&self) -> usize {
        self.shapes.len()
    }

    /// The shapes, link by link in collision-list order.
    pub fn shapes(&self) -> &[BodyShape] {
        &self.shapes
    }

    /// Number of mesh shapes that were skipped.
    pub fn skipped_meshes(&self) -> usize {
        self.skipped_meshes
    }

    /// Total surface area of all shapes (m²; overlaps counted twice).
    pub fn total_area(&self) -> f64 {
        self.total_area
    }

    /// A pose buffer for [`BodyShapes::place`] (all identity until placed).
    pub fn new_poses(&self) -> ShapePoses {
        ShapePoses {
            world_from_local: vec![Isometry3::identity(); self.shapes.len()],
        }
    }

    /// Writes every shape's world pose for `state` into `poses`. Allocates nothing.
    /// Errors with [`Error::BufferSize`] if `state` is for a model with another
    /// number of links or `poses` was made for other shapes.
    pub fn place(&self, state: &State, poses: &mut ShapePoses) -> Result<()> {
        self.check_state(state)?;
        if poses.world_from_local.len() != self.shapes.len() {
            return Err(Error::BufferSize {
                what: "shape pose buffer",
                expected: self.shapes.len(),
                got: poses.world_from_local.len(),
            });
        }
        let links = state.link_poses();
        for (out, s) in poses.world_from_local.iter_mut().zip(&self.shapes) {
            if let Some(world_from_link) = links.get(s.link) {
                *out = world_from_link * s.link_from_local;
            }
        }
        Ok(())
    }

    /// [`BodyShapes::new_poses`] and [`BodyShapes::place`] in one call (allocates).
    pub fn poses(&self, state: &State) -> Result<ShapePoses> {
        let mut poses = self.new_poses();
        self.place(state, &mut poses)?;
        Ok(poses)
    }

    fn check_state(&self, state: &State) -> Result<()> {
        let got = state.link_poses().len();
        if got != self.link_count {
            return Err(Error::BufferSize {
                what: "kinematic state (made for another model)",
                expected: self.link_count,
                got,
            });
        }
        Ok(())
    }

    /// Nearest surface point of shape `shape` alone (placed by `poses`) to the world
    /// point `p`. `None` for an unknown shape or a non-finite point.
    pub fn closest_point_on_shape(
        &self,
        poses: &ShapePoses,
        shape: usize,
        p: &Point3<f64>,
    ) -> Option<SurfacePoint> {
        if !p.iter().all(|x| x.is_finite()) {
            return None;
        }
        let s = self.shapes.get(shape)?;
        let pose = poses.world_from_local.get(shape)?;
        Some(Self::project_world(s, shape, pose, p))
    }

    #[inline]
    fn project_world(
        s: &BodyShape,
        index: usize,
        world_from_local: &Isometry3<f64>,
        p: &Point3<f64>,
    ) -> SurfacePoint {
        let local = s
            .primitive
            .project(&world_from_local.inverse_transform_point(p));
        SurfacePoint {
            link: s.link,
            shape: index,
            point: world_from_local * local.point,
            // The local normal is unit by construction; rotation keeps it so.
            normal: Unit::new_unchecked(world_from_local.rotation * local.normal),
            distance: local.distance,
        }
    }

    /// Nearest surface point to the world point `p` over all shapes placed by
    /// `poses`: the shape with the smallest signed distance wins (the union's surface;
    /// lowest shape index on ties). `None` when there are no shapes or `p` is not
    /// finite. Allocates nothing.
    pub fn closest_point(&self, poses: &ShapePoses, p: &Point3<f64>) -> Option<SurfacePoint> {
        // Poses made for other shapes (another model) have no meaningful answer.
        if poses.world_from_local.len() != self.shapes.len() || !p.iter().all(|x| x.is_finite()) {
            return None;
        }
        let placed = || self.shapes.iter().zip(&poses.world_from_local).enumerate();
        // The signed distance to a shape is at least `|p - centre| - bounding radius`:
        // a shape can be skipped when `|p - centre| > best + radius`, tested on squares
        // (no square root per shape; the bound is only evaluated where it can prune,
        // with a relative margin of 1e-9 so rounding never skips a tie).
        let centre_sq = |pose: &Isometry3<f64>| (p.coords - pose.translation.vector).norm_squared();
        let beyond = |s: &BodyShape, pose: &Isometry3<f64>, best: f64| {
            let reach = best + s.bounding_radius;
            reach >= 0.0 && centre_sq(pose) > reach * reach * (1.0 + 1e-9) + 1e-18
        };
        // Start from the shape whose centre is nearest (any start is correct; a near
        // one prunes most), then visit only shapes that can beat the best so far.
        let (first, _) = placed().fold((None, f64::INFINITY), |(arg, min), (i, (_, pose))| {
            let b = centre_sq(pose);
            if b < min || arg.is_none() {
                (Some(i), b)
            } else {
                (arg, min)
            }
        });
        let first = first?;
        let mut best = Self::project_world(
            self.shapes.get(first)?,
            first,
            poses.world_from_local.get(first)?,
            p,
        );
        for (i, (s, pose)) in placed() {
            if i == first || beyond(s, pose, best.distance) {
                continue;
            }
            let c = Self::project_world(s, i, pose, p);
            if c.distance < best.distance || (c.distance == best.distance && i < best.shape) {
                best = c;
            }
        }
        Some(best)
    }

    /// [`BodyShapes::closest_point`] of every point, in parallel (rayon), written to
    /// `out` (cleared first; one entry per point, in order). Results do not depend
    /// on the thread count. Allocates only if `out` lacks capacity.
    pub fn closest_points_into(
        &self,
        poses: &ShapePoses,
        points: &[Point3<f64>],
        out: &mut Vec<Option<SurfacePoint>>,
    ) {
        out.clear();
        out.par_extend(
            points
                .par_iter()
                .with_min_len(BATCH_MIN_LEN)
                .map(|p| self.closest_point(poses, p)),
        );
    }

    /// `n` area-uniform surface samples in link frames, drawn with `rng`: a shape is
    /// picked with probability proportional to its area, then a point uniformly on
    /// its surface (faces, caps and sides by their areas). The same generator state
    /// gives the same samples. Empty when `n = 0` or there are no shapes.
    pub fn sample_local<R: rand::Rng + ?Sized>(&self, n: usize, rng: &mut R) -> Vec<LocalSample> {
        if self.shapes.is_empty() {
            return Vec::new();
        }
        (0..n)
            .filter_map(|_| {
                let u: [f64; 4] = [rng.random(), rng.random(), rng.random(), rng.random()];
                self.sample_from_uniforms(u)
            })
            .collect()
    }

    /// `n` deterministic, RNG-free samples from the Halton sequence (bases 2, 3, 5,
    /// 7): spread like [`BodyShapes::sample_local`] but more evenly, and the same on
    /// every call. Empty when `n = 0` or there are no shapes.
    pub fn sample_local_quasi(&self, n: usize) -> Vec<LocalSample> {
        if self.shapes.is_empty() {
            return Vec::new();
        }
        (1..=n as u64)
            .filter_map(|i| {
                let u = [
                    radical_inverse(i, 2),
                    radical_inverse(i, 3),
                    radical_inverse(i, 5),
                    radical_inverse(i, 7),
                ];
                self.sample_from_uniforms(u)
            })
            .collect()
    }

    /// One sample from four uniforms in `[0, 1)` (`None` only without shapes).
    fn sample_from_uniforms(&self, u: [f64; 4]) -> Option<LocalSample> {
        let x = u[0] * self.total_area;
        let last = self.shapes.len().checked_sub(1)?;
        let shape = self.cumulative_area.partition_point(|&c| c <= x).min(last);
        let s = self.shapes.get(shape)?;
        let (p, n) = s.primitive.sample([u[1], u[2], u[3]]);
        Some(LocalSample {
            link: s.link,
            shape,
            local_point: s.link_from_local * p,
            local_normal: Unit::new_normalize(s.link_from_local.rotation * n),
        })
    }

    /// Places link-frame samples in the world for `state` (written to `out`, cleared
    /// first; allocates only if `out` lacks capacity). Errors with
    /// [`Error::BufferSize`] if `state` is for a model with another number of links,
    /// and with [`Error::UnknownLink`] for a sample whose link does not exist.
    pub fn to_world(
        &self,
        state: &State,
        samples: &[LocalSample],
        out: &mut Vec<SurfaceSample>,
    ) -> Result<()> {
        self.check_state(state)?;
        out.clear();
        out.reserve(samples.len());
        let links = state.link_poses();
        for s in samples {
            let world_from_link = links.get(s.link).ok_or_else(|| Error::UnknownLink {
                name: format!("#{}", s.link),
            })?;
            out.push(SurfaceSample {
                link: s.link,
                shape: s.shape,
                point: world_from_link * s.local_point,
                normal: Unit::new_unchecked(world_from_link.rotation * s.local_normal.into_inner()),
                local_point: s.local_point,
            });
        }
        Ok(())
    }

    /// [`BodyShapes::sample_local`] then [`BodyShapes::to_world`]: `n` area-uniform
    /// surface samples for `state`.
    pub fn sample_surface<R: rand::Rng + ?Sized>(
        &self,
        state: &State,
        n: usize,
        rng: &mut R,
    ) -> Result<Vec<SurfaceSample>> {
        self.check_state(state)?;
        let local = self.sample_local(n, rng);
        let mut out = Vec::with_capacity(local.len());
        self.to_world(state, &local, &mut out)?;
        Ok(out)
    }

    /// Removes the samples that lie more than `margin` (m) inside another shape,
    /// for the body placed by `poses`: parts of a shape buried in its neighbour where
    /// shapes overlap at joints, which a camera never sees. Errors with
    /// [`Error::InvalidParameter`] for a negative or non-finite margin and with
    /// [`Error::BufferSize`] if `poses` was made for other shapes.
    pub fn retain_exposed(
        &self,
        poses: &ShapePoses,
        samples: &mut Vec<LocalSample>,
        margin: f64,
    ) -> Result<()> {
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "margin",
                value: margin,
                reason: "must be finite and non-negative",
            });
        }
        if poses.world_from_local.len() != self.shapes.len() {
            return Err(Error::BufferSize {
                what: "shape pose buffer",
                expected: self.shapes.len(),
                got: poses.world_from_local.len(),
            });
        }
        samples.retain(|sample| {
            let (Some(own), Some(own_pose)) = (
                self.shapes.get(sample.shape),
                poses.world_from_local.get(sample.shape),
            ) else {
                return false;
            };
            let p = own_pose * (own.local_from_link * sample.local_point);
            !self
                .shapes
                .iter()
                .zip(&poses.world_from_local)
                .enumerate()
                .any(|(i, (s, pose))| {
                    i != sample.shape
                        && (p.coords - pose.translation.vector).norm() - s.bounding_radius < -margin
                        && Self::project_world(s, i, pose, &p).distance < -margin
                })
        });
        Ok(())
    }
}

/// Van der Corput radical inverse of `i` in base `base`, in `[0, 1)`.
fn radical_inverse(mut i: u64, base: u64) -> f64 {
    let inv = 1.0 / base as f64;
    let mut f = inv;
    let mut r = 0.0;
    while i > 0 {
        r += (i % base) as f64 * f;
        i /= base;
        f *= inv;
    }
    r
}

/// A nalgebra pose as a parry (glam) pose.
pub fn to_parry_pose(iso: &Isometry3<f64>) -> Pose3 {
    let q = iso.rotation.quaternion();
    Pose3::from_parts(
        to_parry_vector(&iso.translation.vector),
        Rot3::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

/// A nalgebra vector as a parry (glam) vector.
pub fn to_parry_vector(v: &Vector3<f64>) -> ParryVector {
    ParryVector::new(v.x, v.y, v.z)
}

/// A parry (glam) vector as a nalgebra vector.
pub fn from_parry_vector(v: ParryVector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn primitives() -> Vec<Primitive> {
        vec![
            Primitive::Ball { radius: 0.3 },
            Primitive::Cuboid {
                half_extents: Vector3::new(0.1, 0.2, 0.3),
            },
            Primitive::Cylinder {
                half_height: 0.25,
                radius: 0.1,
            },
            Primitive::Capsule {
                half_height: 0.2,
                radius: 0.05,
            },
            Primitive::Capsule {
                half_height: 0.0,
                radius: 0.05,
            },
        ]
    }

    /// A deterministic spread of points around the origin (inside and outside).
    fn points() -> Vec<Point3<f64>> {
        (1..2000u64)
            .map(|i| {
                Point3::new(
                    radical_inverse(i, 2) - 0.5,
                    radical_inverse(i, 3) - 0.5,
                    radical_inverse(i, 5) - 0.5,
                ) * 1.2
            })
            .collect()
    }

    #[test]
    fn projections_agree_with_parry() {
        let pose = Isometry3::from_parts(
            Translation3::new(0.3, -0.2, 1.0),
            UnitQuaternion::from_euler_angles(0.3, -0.7, 1.9),
        );
        let ppose = to_parry_pose(&pose);
        for prim in primitives() {
            let shape = prim.to_parry();
            for p in points() {
                let local = prim.project(&pose.inverse_transform_point(&p));
                let ours = pose * local.point;
                let theirs = shape.project_point(&ppose, to_parry_vector(&p.coords), false);
                let theirs = Point3::from(from_parry_vector(theirs.point));
                // Away from ties (equidistant faces) the projections must coincide.
                let gap = (ours - theirs).norm();
                let d_theirs = (p - theirs).norm();
                assert!(
                    gap < 1e-12 || (d_theirs - local.distance.abs()).abs() < 1e-12,
                    "{prim:?} at {p}: ours {ours}, parry {theirs}"
                );
                let inside = shape.contains_point(&ppose, to_parry_vector(&p.coords));
                if local.distance.abs() > 1e-12 {
                    assert_eq!(inside, local.distance < 0.0, "{prim:?} at {p}");
                }
                assert!(((p - ours).norm() - local.distance.abs()).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn normals_are_unit_and_outward() {
        for prim in primitives() {
            for p in points() {
                let pr = prim.project(&p);
                assert!((pr.normal.norm() - 1.0).abs() < 1e-12);
                // p = surface point + distance · normal (signed).
                let back = pr.point + pr.normal * pr.distance;
                assert!((back - p).norm() < 1e-12, "{prim:?} at {p}");
                // A small step along the normal leaves the shape.
                let out = prim.project(&(pr.point + pr.normal * 1e-6));
                assert!(out.distance > 0.0, "{prim:?} at {p}");
            }
        }
    }

    #[test]
    fn degenerate_points_have_normals() {
        // Centres and axes: the normal is still a unit vector and the point on the surface.
        let cases = [
            (Primitive::Ball { radius: 0.3 }, Point3::origin()),
            (
                Primitive::Capsule {
                    half_height: 0.2,
                    radius: 0.05,
                },
                Point3::new(0.0, 0.1, 0.0),
            ),
            (
                Primitive::Cylinder {
                    half_height: 0.25,
                    radius: 0.1,
                },
                Point3::origin(),
            ),
            (
                Primitive::Cuboid {
                    half_extents: Vector3::new(0.1, 0.1, 0.1),
                },
                Point3::origin(),
            ),
        ];
        for (prim, p) in cases {
            let pr = prim.project(&p);
            assert!((pr.normal.norm() - 1.0).abs() < 1e-12, "{prim:?}");
            assert!(pr.distance < 0.0);
            assert!(prim.project(&pr.point).distance.abs() < 1e-12, "{prim:?}");
        }
    }

    #[test]
    fn samples_lie_on_the_surface_with_matching_normals() {
        for prim in primitives() {
            for i in 1..3000u64 {
                let u = [
                    radical_inverse(i, 2),
                    radical_inverse(i, 3),
                    radical_inverse(i, 5),
                ];
                let (p, n) = prim.sample(u);
                let pr = prim.project(&p);
                assert!(pr.distance.abs() < 1e-12, "{prim:?} {u:?}");
                assert!((pr.normal - n).norm() < 1e-9, "{prim:?} {u:?}");
            }
        }
    }

    #[test]
    fn areas_match_closed_forms() {
        // Known answers by hand: unit cube 6, unit sphere 4π, r = 1, length 2
        // cylinder 4π + 2π, capsule 4π + 4π.
        let cube = Primitive::Cuboid {
            half_extents: Vector3::new(0.5, 0.5, 0.5),
        };
        assert!((cube.area() - 6.0).abs() < 1e-12);
        assert!((Primitive::Ball { radius: 1.0 }.area() - 4.0 * PI).abs() < 1e-12);
        let cyl = Primitive::Cylinder {
            half_height: 1.0,
            radius: 1.0,
        };
        assert!((cyl.area() - 6.0 * PI).abs() < 1e-12);
        let cap = Primitive::Capsule {
            half_height: 1.0,
            radius: 1.0,
        };
        assert!((cap.area() - 8.0 * PI).abs() < 1e-12);
    }

    #[test]
    fn pose_conversion_round_trips_points() {
        let pose = Isometry3::from_parts(
            Translation3::new(1.0, 2.0, -3.0),
            UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
        );
        let pp = to_parry_pose(&pose);
        let v = Vector3::new(0.4, -0.5, 0.6);
        let ours = pose * Point3::from(v);
        let theirs = from_parry_vector(pp.transform_point(to_parry_vector(&v)));
        assert!((ours.coords - theirs).norm() < 1e-12);
    }

    #[test]
    fn radical_inverse_known_values() {
        // Van der Corput base 2: 1 → 1/2, 2 → 1/4, 3 → 3/4; base 3: 1 → 1/3, 4 → 4/9.
        assert_eq!(radical_inverse(1, 2), 0.5);
        assert_eq!(radical_inverse(2, 2), 0.25);
        assert_eq!(radical_inverse(3, 2), 0.75);
        assert!((radical_inverse(1, 3) - 1.0 / 3.0).abs() < 1e-15);
        assert!((radical_inverse(4, 3) - 4.0 / 9.0).abs() < 1e-15);
    }
}
