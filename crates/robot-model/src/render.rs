//! Ray-cast rendering of a body model (and rigid objects around it) into a calibrated
//! camera or stereo rig: per pixel what is seen first, its depth, world point, link,
//! shape and surface normal. contour-dtw renders its hand with it, and the same
//! buffers serve label, depth and shaded images of the upper and full body.
//!
//! # Scene
//!
//! A [`Scene`] is an articulated body: any [`Model`], e.g. a hand
//! (`datasets/models/human_hand.urdf`), the upper or the full body. Its collision
//! shapes ([`BodyShapes`]: boxes, spheres, cylinders, capsules) are placed by a
//! kinematic [`State`]. Rigid [`SceneObject`]s (boxes, cylinders, capsules, spheres
//! with world poses, such as a cup, a box or a sleeve) can occlude the body.
//!
//! # Rendering
//!
//! [`Renderer::render`] casts one ray through the centre of every pixel that can see a
//! shape into a reusable [`ViewBuffers`]. Per pixel it writes:
//!
//! - a label: [`LABEL_BACKGROUND`], [`LABEL_BODY`] or [`LABEL_OBJECT`];
//! - the depth of the first hit and its world point;
//! - the **part**: the link index (into `Model::links`) for body pixels, the object
//!   index (into [`Scene::objects`]) for object pixels;
//! - the **shape**: the shape index (into [`BodyShapes::shapes`]) for body pixels, the
//!   object index for object pixels. With the label this tells body shape `k` from
//!   object `k`;
//! - with [`ViewBuffers::with_normals`], the outward unit **normal** of the hit
//!   surface, in the world frame.
//!
//! Background pixels hold [`NO_PART`] and [`NO_SHAPE`], infinite depth, and NaN points
//! and normals. Conventions follow `oac_core::camera`: camera x right, y down, z forward;
//! pixel `(0, 0)` is the centre of the top-left pixel; a pixel's ray is that of
//! [`Camera::ray`] (observed pixels, so lens distortion is honoured). `depth_m` is the
//! camera-frame **z** of the hit (as in [`Camera::back_project`]), not the distance
//! along the ray.
//!
//! Per view, each shape gets its bounding sphere in the camera frame. Spheres behind
//! the near plane ([`NEAR_M`]) are culled. The others give the exact pixel rectangle
//! of their projection: the tangent cone of the sphere, or with distortion the
//! distorted image of that rectangle's border, sampled, plus one pixel. Only pixels
//! inside these rectangles are cast. Per pixel, shapes are tried in order of their
//! nearest possible depth, and skipped when the ray misses their bounding sphere. The
//! search stops as soon as no remaining shape can be nearer than the best hit. Hits
//! are analytic (quadric roots and slabs in each shape's local frame), in `f64`.
//!
//! Normals are computed once per hit pixel, for the winning shape only, in closed form
//! from the primitive and the hit point `p` in the shape's local frame, then rotated
//! to the world:
//!
//! - sphere: `p / ‖p‖`, the direction from the centre;
//! - capsule: the direction from the nearest point of the axis segment,
//!   `p − (0, clamp(p_y, −h, h), 0)`, normalised;
//! - box: `sign(p_i) e_i` for the axis `i` where `|p_i| − h_i` is largest: the hit lies
//!   on the plane of the slab the ray entered last and inside the other two (on an
//!   edge either face's normal is given);
//! - cylinder: the cap normal `∓y` (against the ray's `y` direction) when the ray
//!   enters the cap slab after the infinite cylinder, else the radial direction
//!   `(p_x, 0, p_z)`, normalised.
//!
//! They are opt-in ([`ViewBuffers::with_normals`]) because they add 15–30 % to the
//! render time of the hand view below (timed interleaved with plain renders on a busy
//! 2-core machine); without them the speed is that of the renderer before normals
//! were added (within 1 %).
//!
//! Measured on the 26-DOF hand 0.5 m from a 640 × 480, f = 500 px camera (14 k hand
//! pixels in a 142 × 207 rectangle; release build, 2 cores): 1.0 ms per view on one
//! thread, 0.65 ms on two, 2.7 / 1.5 ms with radial distortion (one undistortion per
//! pixel). The same pixels cast with parry3d-f64's `RayCast` on
//! `BodyShape::parry()` (same bounding-sphere culling, no depth-ordered early exit)
//! took 2.3 ms on one thread, with the same labels and depths within 5e-13 m. Hence
//! the closed forms.
//!
//! A surface is seen where the ray *enters* a shape beyond the near plane. A shape that
//! contains the camera, or the part of one cut by the near plane, is not drawn. Where
//! shapes overlap (at the joints of a body) the nearest entry wins, which is the
//! surface of their union.
//!
//! Rows are rendered in parallel with rayon. Each pixel is computed independently from
//! the same inputs, so the buffers are bit-identical for any thread count. After the
//! first frame of a given image size nothing is allocated: a render resets only the
//! rectangle the previous one wrote.

use crate::error::{Error, Result};
use crate::kinematics::State;
use crate::model::{Geometry, Model};
use crate::shapes::{BodyShapes, Primitive, ShapePoses};
use nalgebra::{Isometry3, Matrix3, Point2, Point3, Translation3, UnitQuaternion, Vector3};
use oac_core::{Camera, Intrinsics, StereoRig};
use rayon::prelude::*;
use std::path::Path;

/// Label of a pixel that sees nothing.
pub const LABEL_BACKGROUND: u8 = 0;
/// Label of a pixel whose first hit is the body (a shape of the scene's model).
pub const LABEL_BODY: u8 = 1;
/// Label of a pixel whose first hit is a [`SceneObject`].
pub const LABEL_OBJECT: u8 = 2;
/// [`ViewBuffers::part`] of a background pixel.
pub const NO_PART: u32 = u32::MAX;
/// [`ViewBuffers::shape`] of a background pixel.
pub const NO_SHAPE: u32 = u32::MAX;
/// Near plane (m, camera-frame depth): surfaces nearer than this are not drawn.
pub const NEAR_M: f64 = 1e-4;

/// Largest accepted `|‖q‖ - 1|` for the rotation quaternion of an object pose (as
/// `oac_core::Camera`).
const UNIT_QUATERNION_TOLERANCE: f64 = 1e-9;
/// Shapes covering one row that the row keeps in a fixed-size list; a row crossed by
/// more falls back to testing every shape (same result, no allocation).
const ROW_CANDIDATES: usize = 64;
/// Points sampled per edge of a normalised rectangle to bound its distorted image.
const DISTORTED_EDGE_SAMPLES: usize = 16;

/// The shape of a rigid [`SceneObject`], in the object's frame, centred at its origin.
/// Lengths in metres; cylinders and capsules run along the object's **z** axis (as in
/// URDF).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectShape {
    /// A box with full side lengths along x, y, z.
    Box {
        /// Side lengths (m).
        size: Vector3<f64>,
    },
    /// A solid cylinder along z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// A capsule along z: `length` between the centres of its hemispherical caps.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Distance between the cap centres (m, may be 0).
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
}

impl ObjectShape {
    /// The primitive in parry's local convention (cylinders and capsules along y) and
    /// `object_from_local`, after checking every size.
    fn primitive(&self) -> Result<(Primitive, UnitQuaternion<f64>)> {
        let positive = |name: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(value)
            } else {
                Err(Error::InvalidParameter {
                    name,
                    value,
                    reason: "object sizes must be finite and positive (m)",
                })
            }
        };
        let geometry = match *self {
            ObjectShape::Box { size } => {
                for &s in size.iter() {
                    positive("box size", s)?;
                }
                Geometry::Box { size }
            }
            ObjectShape::Cylinder { radius, length } => Geometry::Cylinder {
                radius: positive("cylinder radius", radius)?,
                length: positive("cylinder length", length)?,
            },
            ObjectShape::Capsule { radius, length } => {
                if !(length.is_finite() && length >= 0.0) {
                    return Err(Error::InvalidParameter {
                        name: "capsule length",
                        value: length,
                        reason: "must be finite and non-negative (m)",
                    });
                }
                Geometry::Capsule {
                    radius: positive("capsule radius", radius)?,
                    length,
                }
            }
            ObjectShape::Sphere { radius } => Geometry::Sphere {
                radius: positive("sphere radius", radius)?,
            },
        };
        // The same URDF → parry conversion as the link shapes (z axis → local y).
        Primitive::from_geometry(&geometry).ok_or(Error::InvalidParameter {
            name: "object shape",
            value: f64::NAN,
            reason: "has no primitive",
        })
    }
}

/// Checks that a pose is finite and its rotation quaternion has unit norm.
fn check_pose(what: &'static str, pose: &Isometry3<f64>) -> Result<()> {
    let q = pose.rotation.quaternion().coords;
    let t = pose.translation.vector;
    for (index, &value) in q.iter().chain(t.iter()).enumerate() {
        if !value.is_finite() {
            return Err(Error::NonFinite { what, index, value });
        }
    }
    let norm = q.norm();
    if !((norm - 1.0).abs() <= UNIT_QUATERNION_TOLERANCE) {
        return Err(Error::InvalidParameter {
            name: "object pose rotation quaternion norm",
            value: norm,
            reason: "a rotation quaternion must have unit norm (within 1e-9)",
        });
    }
    Ok(())
}

/// A rigid object of the scene: a shape and its world pose (validated).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    shape: ObjectShape,
    primitive: Primitive,
    object_from_local: Isometry3<f64>,
    world_from_object: Isometry3<f64>,
}

impl SceneObject {
    /// An object of shape `shape` at `world_from_object`.
    ///
    /// Errors: a size that is not finite and positive ([`Error::InvalidParameter`]);
    /// a non-finite pose ([`Error::NonFinite`], index into the quaternion
    /// `(i, j, k, w)` then the translation); a rotation quaternion whose norm is not 1
    /// within 1e-9 ([`Error::InvalidParameter`]).
    pub fn new(shape: ObjectShape, world_from_object: Isometry3<f64>) -> Result<SceneObject> {
        let (primitive, rotation) = shape.primitive()?;
        check_pose(
            "object pose (quaternion i, j, k, w, then translation)",
            &world_from_object,
        )?;
        Ok(SceneObject {
            shape,
            primitive,
            object_from_local: Isometry3::from_parts(Translation3::identity(), rotation),
            world_from_object,
        })
    }

    /// The shape.
    pub fn shape(&self) -> &ObjectShape {
        &self.shape
    }

    /// The pose: object frame to world.
    pub fn world_from_object(&self) -> &Isometry3<f64> {
        &self.world_from_object
    }

    /// Moves the object; fails as [`SceneObject::new`] does for a bad pose (and then
    /// keeps the old one).
    pub fn set_world_from_object(&mut self, world_from_object: Isometry3<f64>) -> Result<()> {
        check_pose(
            "object pose (quaternion i, j, k, w, then translation)",
            &world_from_object,
        )?;
        self.world_from_object = world_from_object;
        Ok(())
    }
}

/// The body model with its collision shapes, and the rigid objects around it.
#[derive(Debug, Clone)]
pub struct Scene {
    model: Model,
    shapes: BodyShapes,
    objects: Vec<SceneObject>,
}

impl Scene {
    /// A scene with the body `model` and no objects. Its collision shapes are what is
    /// rendered; mesh shapes are skipped. Errors as [`BodyShapes::new`] does.
    pub fn new(model: Model) -> Result<Scene> {
        let shapes = BodyShapes::new(&model)?;
        Ok(Scene {
            model,
            shapes,
            objects: Vec::new(),
        })
    }

    /// [`Scene::new`] for the URDF file at `path` (e.g. `datasets/models/human_hand.urdf`).
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Scene> {
        Scene::new(Model::from_urdf_file(path)?)
    }

    /// The body model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The body's collision shapes (their index is [`ViewBuffers::shape`] for body
    /// pixels).
    pub fn shapes(&self) -> &BodyShapes {
        &self.shapes
    }

    /// The objects, in the order added (their index is [`ViewBuffers::part`] and
    /// [`ViewBuffers::shape`] for object pixels).
    pub fn objects(&self) -> &[SceneObject] {
        &self.objects
    }

    /// The objects, to move them ([`SceneObject::set_world_from_object`] validates).
    pub fn objects_mut(&mut self) -> &mut [SceneObject] {
        &mut self.objects
    }

    /// Adds an object; returns its index.
    pub fn add_object(&mut self, object: SceneObject) -> usize {
        self.objects.push(object);
        self.objects.len() - 1
    }

    /// Removes every object.
    pub fn clear_objects(&mut self) {
        self.objects.clear();
    }

    /// A kinematic state buffer for the body (neutral configuration).
    pub fn new_state(&self) -> State {
        self.model.new_state()
    }
}

/// An inclusive pixel rectangle `[x0, x1] × [y0, y1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelRect {
    /// First column.
    pub x0: usize,
    /// Last column (inclusive).
    pub x1: usize,
    /// First row.
    pub y0: usize,
    /// Last row (inclusive).
    pub y1: usize,
}

impl PixelRect {
    fn union(self, other: PixelRect) -> PixelRect {
        PixelRect {
            x0: self.x0.min(other.x0),
            x1: self.x1.max(other.x1),
            y0: self.y0.min(other.y0),
            y1: self.y1.max(other.y1),
        }
    }
}

/// A NaN point or normal: the value of background pixels.
const NAN3: Vector3<f64> = Vector3::new(f64::NAN, f64::NAN, f64::NAN);

/// Per-pixel render output of one view, reused across frames (see the module
/// documentation). Pixel `(x, y)` is entry `y · width + x` of every slice.
#[derive(Debug, Clone, Default)]
pub struct ViewBuffers {
    width: usize,
    height: usize,
    label: Vec<u8>,
    depth_m: Vec<f64>,
    point: Vec<Point3<f64>>,
    part: Vec<u32>,
    shape: Vec<u32>,
    /// Empty unless `normals`.
    normal: Vec<Vector3<f64>>,
    normals: bool,
    /// The rectangle the last render cast (everything outside is background).
    dirty: Option<PixelRect>,
}

impl ViewBuffers {
    /// Empty buffers without normals; the first render sizes them to its camera.
    pub fn new() -> ViewBuffers {
        ViewBuffers::default()
    }

    /// Empty buffers that also receive each pixel's surface normal
    /// ([`ViewBuffers::normal`]). Normals add 15–30 % to the render time of a hand
    /// view, so they are opt-in (module documentation).
    pub fn with_normals() -> ViewBuffers {
        ViewBuffers {
            normals: true,
            ..ViewBuffers::default()
        }
    }

    /// Whether renders fill [`ViewBuffers::normal`] (made by
    /// [`ViewBuffers::with_normals`]).
    pub fn has_normals(&self) -> bool {
        self.normals
    }

    /// Image width (pixels).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Image height (pixels).
    pub fn height(&self) -> usize {
        self.height
    }

    /// Per-pixel label: [`LABEL_BACKGROUND`], [`LABEL_BODY`] or [`LABEL_OBJECT`].
    pub fn label(&self) -> &[u8] {
        &self.label
    }

    /// Per-pixel camera-frame depth (z, m) of the first hit; `+∞` for background.
    pub fn depth_m(&self) -> &[f64] {
        &self.depth_m
    }

    /// Per-pixel world point of the first hit; NaN for background.
    pub fn point(&self) -> &[Point3<f64>] {
        &self.point
    }

    /// Per-pixel part: the link index (into `Model::links`) for body pixels, the
    /// object index (into [`Scene::objects`]) for object pixels, [`NO_PART`] for
    /// background.
    pub fn part(&self) -> &[u32] {
        &self.part
    }

    /// Per-pixel shape: the shape index (into [`BodyShapes::shapes`] of
    /// [`Scene::shapes`]) for body pixels, the object index (into [`Scene::objects`])
    /// for object pixels, [`NO_SHAPE`] for background. Read it with [`Self::label`]
    /// to tell body shape `k` from object `k`.
    pub fn shape(&self) -> &[u32] {
        &self.shape
    }

    /// Per-pixel outward unit normal (world frame) of the surface at the first hit;
    /// NaN for background. See the module documentation for how it is computed. Empty
    /// unless the buffers were made by [`ViewBuffers::with_normals`].
    pub fn normal(&self) -> &[Vector3<f64>] {
        &self.normal
    }

    /// The rectangle the last render cast rays in (`None` when no shape was in
    /// view); every pixel outside it is background.
    pub fn rendered_rect(&self) -> Option<PixelRect> {
        self.dirty
    }

    /// Flat index of pixel `(x, y)`, `None` outside the image.
    pub fn index(&self, x: usize, y: usize) -> Option<usize> {
        (x < self.width && y < self.height).then(|| y * self.width + x)
    }

    /// Number of pixels with label `label`.
    pub fn count(&self, label: u8) -> usize {
        match self.dirty {
            None => 0,
            Some(r) => (r.y0..=r.y1)
                .map(|y| {
                    let row = y * self.width;
                    self.label
                        .get(row + r.x0..=row + r.x1)
                        .map_or(0, |s| s.iter().filter(|&&l| l == label).count())
                })
                .sum(),
        }
    }

    /// Sizes the buffers for a `width × height` image (background everywhere when
    /// the size changes; allocates only then).
    fn resize(&mut self, width: usize, height: usize) -> Result<()> {
        if width == self.width && height == self.height {
            return Ok(());
        }
        let n = width.checked_mul(height).ok_or(Error::InvalidParameter {
            name: "image size (pixels)",
            value: width as f64 * height as f64,
            reason: "width × height overflows",
        })?;
        self.width = width;
        self.height = height;
        self.label = vec![LABEL_BACKGROUND; n];
        self.depth_m = vec![f64::INFINITY; n];
        self.point = vec![Point3::from(NAN3); n];
        self.part = vec![NO_PART; n];
        self.shape = vec![NO_SHAPE; n];
        self.normal = if self.normals {
            vec![NAN3; n]
        } else {
            Vec::new()
        };
        self.dirty = None;
        Ok(())
    }

    /// Resets the rectangle of the previous render to background.
    fn clear_dirty(&mut self) {
        let Some(r) = self.dirty.take() else {
            return;
        };
        for y in r.y0..=r.y1 {
            let span = y * self.width + r.x0..=y * self.width + r.x1;
            if let Some(s) = self.label.get_mut(span.clone()) {
                s.fill(LABEL_BACKGROUND);
            }
            if let Some(s) = self.depth_m.get_mut(span.clone()) {
                s.fill(f64::INFINITY);
            }
            if let Some(s) = self.point.get_mut(span.clone()) {
                s.fill(Point3::from(NAN3));
            }
            if let Some(s) = self.part.get_mut(span.clone()) {
                s.fill(NO_PART);
            }
            if let Some(s) = self.shape.get_mut(span.clone()) {
                s.fill(NO_SHAPE);
            }
            if let Some(s) = self.normal.get_mut(span) {
                s.fill(NAN3);
            }
        }
    }
}

/// A primitive's ray test in its local frame.
#[derive(Debug, Clone, Copy)]
enum Local {
    Ball { r2: f64 },
    Cuboid { h: Vector3<f64> },
    Cylinder { half_height: f64, r2: f64 },
    Capsule { half_height: f64, r2: f64 },
}

impl Local {
    fn new(p: &Primitive) -> Local {
        match *p {
            Primitive::Ball { radius } => Local::Ball {
                r2: radius * radius,
            },
            Primitive::Cuboid { half_extents } => Local::Cuboid { h: half_extents },
            Primitive::Cylinder {
                half_height,
                radius,
            } => Local::Cylinder {
                half_height,
                r2: radius * radius,
            },
            Primitive::Capsule {
                half_height,
                radius,
            } => Local::Capsule {
                half_height,
                r2: radius * radius,
            },
        }
    }

    /// The ray parameter where `o + t d` enters the shape, if beyond [`NEAR_M`].
    #[inline]
    fn enter(&self, o: &Vector3<f64>, d: &Vector3<f64>) -> Option<f64> {
        match *self {
            Local::Ball { r2 } => sphere_entry(o, d, r2),
            Local::Cuboid { h } => {
                let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
                for i in 0..3 {
                    if !slab(o[i], d[i], h[i], &mut t0, &mut t1) {
                        return None;
                    }
                }
                (t0 <= t1 && t0 > NEAR_M).then_some(t0)
            }
            Local::Cylinder { half_height, r2 } => {
                let (mut t0, mut t1) = match cylinder_side(o, d, r2) {
                    Side::Hit(t0, t1) => (t0, t1),
                    Side::Inside => (f64::NEG_INFINITY, f64::INFINITY),
                    Side::Miss => return None,
                };
                if !slab(o.y, d.y, half_height, &mut t0, &mut t1) {
                    return None;
                }
                (t0 <= t1 && t0 > NEAR_M).then_some(t0)
            }
            Local::Capsule { half_height, r2 } => {
                // Union of the side of the finite cylinder and the two cap spheres:
                // from outside, the union is entered at the first component entry.
                let mut best = f64::INFINITY;
                let a = d.x * d.x + d.z * d.z;
                if a > 0.0 {
                    let b = o.x * d.x + o.z * d.z;
                    let c = o.x * o.x + o.z * o.z - r2;
                    let disc = b * b - a * c;
                    if disc >= 0.0 {
                        let t = (-b - disc.sqrt()) / a;
                        if t > NEAR_M && (o.y + t * d.y).abs() <= half_height {
                            best = t;
                        }
                    }
                }
                for cy in [half_height, -half_height] {
                    let oc = Vector3::new(o.x, o.y - cy, o.z);
                    if let Some(t) = sphere_entry(&oc, d, r2) {
                        best = best.min(t);
                    }
                }
                best.is_finite().then_some(best)
            }
        }
    }

    /// The outward unit normal (local frame) where `o + t d` enters the shape, for the
    /// `t` that [`Local::enter`] returned (module documentation).
    #[inline]
    fn normal(&self, o: &Vector3<f64>, d: &Vector3<f64>, t: f64) -> Vector3<f64> {
        match *self {
            Local::Ball { .. } => unit_or(o + d * t, Vector3::z()),
            Local::Capsule { half_height, .. } => {
                let p = o + d * t;
                let axis = Vector3::new(0.0, p.y.clamp(-half_height, half_height), 0.0);
                unit_or(p - axis, Vector3::z())
            }
            Local::Cuboid { h } => {
                // The hit lies on the plane of the slab it entered last (|p_i| = h_i
                // up to rounding) and inside the others: the face is the axis where
                // the point is outermost.
                let p = o + d * t;
                let e = p.abs() - h;
                let (n, i) = if e.x >= e.y && e.x >= e.z {
                    (Vector3::x(), 0)
                } else if e.y >= e.z {
                    (Vector3::y(), 1)
                } else {
                    (Vector3::z(), 2)
                };
                if p[i] < 0.0 {
                    -n
                } else {
                    n
                }
            }
            Local::Cylinder { half_height, r2 } => {
                let side = match cylinder_side(o, d, r2) {
                    Side::Hit(t0, _) => t0,
                    Side::Inside | Side::Miss => f64::NEG_INFINITY,
                };
                if slab_entry(o.y, d.y, half_height) > side {
                    Vector3::new(0.0, if d.y > 0.0 { -1.0 } else { 1.0 }, 0.0)
                } else {
                    let p = o + d * t;
                    unit_or(Vector3::new(p.x, 0.0, p.z), Vector3::x())
                }
            }
        }
    }
}

/// `v / ‖v‖`, or `fallback` when `v` has no direction.
#[inline]
fn unit_or(v: Vector3<f64>, fallback: Vector3<f64>) -> Vector3<f64> {
    let n = v.norm();
    if n > 0.0 && n.is_finite() {
        v / n
    } else {
        fallback
    }
}

/// Where `o + t d` meets the infinite cylinder `x² + z² ≤ r2` (the y axis).
enum Side {
    /// Enters at the first, leaves at the second parameter.
    Hit(f64, f64),
    /// Parallel to the axis, inside the cylinder.
    Inside,
    /// Misses it.
    Miss,
}

/// The ray against the infinite cylinder of squared radius `r2` around the y axis.
#[inline]
fn cylinder_side(o: &Vector3<f64>, d: &Vector3<f64>, r2: f64) -> Side {
    let a = d.x * d.x + d.z * d.z;
    let b = o.x * d.x + o.z * d.z;
    let c = o.x * o.x + o.z * o.z - r2;
    if a > 0.0 {
        let disc = b * b - a * c;
        if !(disc >= 0.0) {
            return Side::Miss;
        }
        let s = disc.sqrt();
        Side::Hit((-b - s) / a, (-b + s) / a)
    } else if c <= 0.0 {
        Side::Inside
    } else {
        Side::Miss
    }
}

/// Entry of `o + t d` into the origin-centred sphere of squared radius `r2`.
#[inline]
fn sphere_entry(o: &Vector3<f64>, d: &Vector3<f64>, r2: f64) -> Option<f64> {
    let a = d.norm_squared();
    let b = o.dot(d);
    let c = o.norm_squared() - r2;
    let disc = b * b - a * c;
    if !(disc >= 0.0) || !(a > 0.0) {
        return None;
    }
    let t = (-b - disc.sqrt()) / a;
    (t > NEAR_M).then_some(t)
}

/// Clips `[t0, t1]` to the slab `|o + t d| ≤ h`; `false` when the ray misses it.
#[inline]
fn slab(o: f64, d: f64, h: f64, t0: &mut f64, t1: &mut f64) -> bool {
    if d == 0.0 {
        return o.abs() <= h;
    }
    let inv = 1.0 / d;
    let (a, b) = ((-h - o) * inv, (h - o) * inv);
    let (a, b) = if a <= b { (a, b) } else { (b, a) };
    *t0 = t0.max(a);
    *t1 = t1.min(b);
    true
}

/// The parameter where `o + t d` enters the slab `|o + t d| ≤ h` (computed as in
/// [`slab`]); `-∞` for a ray parallel to it.
#[inline]
fn slab_entry(o: f64, d: f64, h: f64) -> f64 {
    if d == 0.0 {
        return f64::NEG_INFINITY;
    }
    let inv = 1.0 / d;
    ((-h - o) * inv).min((h - o) * inv)
}

/// One shape prepared for one view.
#[derive(Debug, Clone, Copy)]
struct Prepared {
    local: Local,
    /// Rotation `local_from_camera`.
    rotation: Matrix3<f64>,
    /// Camera centre in the local frame.
    origin: Vector3<f64>,
    /// Rotation `world_from_local` (for normals).
    world_from_local: Matrix3<f64>,
    /// Bounding sphere centre in the camera frame.
    centre: Vector3<f64>,
    /// Squared bounding radius.
    radius2: f64,
    /// Smallest camera-frame depth of the bounding sphere.
    z_min: f64,
    rect: PixelRect,
    label: u8,
    part: u32,
    shape: u32,
    /// Position in the scene's shape list (body shapes, then objects): the tie-break.
    order: usize,
}

impl Prepared {
    /// Nearest entry depth along the camera-frame ray direction `d` (z = 1).
    #[inline]
    fn enter(&self, d: &Vector3<f64>) -> Option<f64> {
        self.local.enter(&self.origin, &(self.rotation * d))
    }

    /// World normal at the entry `t` along the camera-frame direction `d`.
    #[inline]
    fn world_normal(&self, d: &Vector3<f64>, t: f64) -> Vector3<f64> {
        self.world_from_local * self.local.normal(&self.origin, &(self.rotation * d), t)
    }
}

/// The pixel geometry of one camera, copied out for the hot loop.
#[derive(Debug, Clone, Copy)]
struct View {
    intrinsics: Intrinsics,
    ideal: bool,
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    width: usize,
    height: usize,
    world_from_camera: Isometry3<f64>,
}

impl View {
    fn new(camera: &Camera) -> View {
        let k = camera.intrinsics();
        let (fx, fy) = k.focal();
        let (cx, cy) = k.principal_point();
        View {
            intrinsics: *k,
            ideal: k.is_distortion_free(),
            fx,
            fy,
            cx,
            cy,
            width: camera.width() as usize,
            height: camera.height() as usize,
            world_from_camera: *camera.world_from_camera(),
        }
    }

    /// Camera-frame ray direction `(x, y, 1)` through pixel `(u, v)`; `None` where the
    /// lens model images no ray (beyond its monotone region).
    #[inline]
    fn direction(&self, u: f64, v: f64) -> Option<Vector3<f64>> {
        if self.ideal {
            Some(Vector3::new(
                (u - self.cx) / self.fx,
                (v - self.cy) / self.fy,
                1.0,
            ))
        } else {
            self.intrinsics
                .normalized_from_observed(Point2::new(u, v))
                .ok()
                .map(|n| Vector3::new(n.x, n.y, 1.0))
        }
    }

    fn full(&self) -> PixelRect {
        PixelRect {
            x0: 0,
            x1: self.width - 1,
            y0: 0,
            y1: self.height - 1,
        }
    }

    /// Pixel rectangle of the normalised rectangle `[x0, x1] × [y0, y1]` (clamped to
    /// the image), `None` when it misses the image.
    fn pixel_rect(&self, x: (f64, f64), y: (f64, f64)) -> Option<PixelRect> {
        let (mut u0, mut u1, mut v0, mut v1);
        if self.ideal {
            u0 = self.fx * x.0 + self.cx;
            u1 = self.fx * x.1 + self.cx;
            v0 = self.fy * y.0 + self.cy;
            v1 = self.fy * y.1 + self.cy;
        } else {
            // The radial map is a monotone homeomorphism inside r_max, so the image of
            // the rectangle is bounded by the image of its border: sample it, pad.
            (u0, u1, v0, v1) = (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            );
            let n = DISTORTED_EDGE_SAMPLES;
            for i in 0..=n {
                let s = i as f64 / n as f64;
                let xs = x.0 + s * (x.1 - x.0);
                let ys = y.0 + s * (y.1 - y.0);
                for p in [(xs, y.0), (xs, y.1), (x.0, ys), (x.1, ys)] {
                    let Ok(px) = self
                        .intrinsics
                        .observed_pixel(nalgebra::Vector2::new(p.0, p.1))
                    else {
                        return Some(self.full());
                    };
                    u0 = u0.min(px.x);
                    u1 = u1.max(px.x);
                    v0 = v0.min(px.y);
                    v1 = v1.max(px.y);
                }
            }
            (u0, u1, v0, v1) = (u0 - 1.0, u1 + 1.0, v0 - 1.0, v1 + 1.0);
        }
        // Pixel centres at integers: columns ceil(u0) ..= floor(u1), with a hair of
        // slack for rounding.
        let eps = 1e-9;
        let (w, h) = (self.width as f64, self.height as f64);
        let lo = |a: f64| (a - eps).ceil().max(0.0);
        let c0 = lo(u0);
        let r0 = lo(v0);
        let c1 = (u1 + eps).floor().min(w - 1.0);
        let r1 = (v1 + eps).floor().min(h - 1.0);
        if !(c0 <= c1 && r0 <= r1) {
            return None;
        }
        Some(PixelRect {
            x0: c0 as usize,
            x1: c1 as usize,
            y0: r0 as usize,
            y1: r1 as usize,
        })
    }

    /// Exact normalised range of `a / z` over the disc of centre `(a, z)` and radius
    /// `r` with `z > r` (the tangents from the camera centre).
    fn tangent_range(a: f64, z: f64, r: f64) -> (f64, f64) {
        let theta = a.atan2(z);
        let alpha = (r / a.hypot(z)).min(1.0).asin();
        ((theta - alpha).tan(), (theta + alpha).tan())
    }

    /// The pixels that can see the camera-frame sphere (`centre`, `radius`):
    /// `None` when it lies behind the near plane or off the image.
    fn sphere_rect(&self, c: &Vector3<f64>, radius: f64) -> Option<PixelRect> {
        if c.z + radius <= NEAR_M {
            return None;
        }
        if c.z - radius <= NEAR_M {
            // Straddles the camera plane: its projection is unbounded.
            return Some(self.full());
        }
        let x = Self::tangent_range(c.x, c.z, radius);
        let y = Self::tangent_range(c.y, c.z, radius);
        self.pixel_rect(x, y)
    }
}

/// Ray-casting renderer with its per-view scratch (shape poses and prepared
/// shapes); reuse one across frames to avoid allocation. See the module
/// documentation.
#[derive(Debug, Clone)]
pub struct Renderer {
    poses: ShapePoses,
    prepared: Vec<Prepared>,
}

impl Renderer {
    /// A renderer for `scene` (any scene with the same body model can use it).
    pub fn new(scene: &Scene) -> Renderer {
        Renderer {
            poses: scene.shapes.new_poses(),
            prepared: Vec::with_capacity(scene.shapes.shape_count() + scene.objects.len()),
        }
    }

    /// Renders `scene` with the body in kinematic state `state` (from
    /// `scene.model().forward(..)` or `forward_from(..)`) into `out` for `camera`.
    ///
    /// Errors: `state` made for another model ([`Error::BufferSize`]); a non-finite
    /// body shape pose, e.g. from a non-finite `world_from_root` ([`Error::NonFinite`],
    /// index = shape index); an image whose pixel count overflows `usize`
    /// ([`Error::InvalidParameter`]).
    pub fn render(
        &mut self,
        scene: &Scene,
        state: &State,
        camera: &Camera,
        out: &mut ViewBuffers,
    ) -> Result<()> {
        if self.poses.world_from_local().len() != scene.shapes.shape_count() {
            self.poses = scene.shapes.new_poses();
        }
        scene.shapes.place(state, &mut self.poses)?;
        for (shape, pose) in self.poses.world_from_local().iter().enumerate() {
            let q = pose.rotation.quaternion().coords;
            let t = pose.translation.vector;
            if let Some(&value) = q.iter().chain(t.iter()).find(|v| !v.is_finite()) {
                return Err(Error::NonFinite {
                    what: "body shape pose (kinematic state)",
                    index: shape,
                    value,
                });
            }
        }
        let view = View::new(camera);
        out.resize(view.width, view.height)?;
        self.prepare(scene, &view)?;
        out.clear_dirty();
        let Some(rect) = self
            .prepared
            .iter()
            .map(|p| p.rect)
            .reduce(PixelRect::union)
        else {
            return Ok(());
        };
        let w = view.width;
        let span = rect.y0 * w..(rect.y1 + 1) * w;
        let len = out.label.len();
        let bad_span = || Error::BufferSize {
            what: "render buffers",
            expected: (rect.y1 + 1) * w,
            got: len,
        };
        let label = out.label.get_mut(span.clone()).ok_or_else(bad_span)?;
        let depth = out.depth_m.get_mut(span.clone()).ok_or_else(bad_span)?;
        let point = out.point.get_mut(span.clone()).ok_or_else(bad_span)?;
        let part = out.part.get_mut(span.clone()).ok_or_else(bad_span)?;
        let shape = out.shape.get_mut(span.clone()).ok_or_else(bad_span)?;
        let prepared = &self.prepared;
        let row = |i: usize, label, depth, point, part, shape, normal| {
            render_row(
                prepared,
                &view,
                rect.y0 + i,
                RowOut {
                    label,
                    depth,
                    point,
                    part,
                    shape,
                    normal,
                },
            );
        };
        let rows = label
            .par_chunks_mut(w)
            .zip(depth.par_chunks_mut(w))
            .zip(point.par_chunks_mut(w))
            .zip(part.par_chunks_mut(w))
            .zip(shape.par_chunks_mut(w))
            .enumerate();
        if out.normals {
            let normal = out.normal.get_mut(span).ok_or_else(bad_span)?;
            rows.zip(normal.par_chunks_mut(w)).for_each(
                |((i, ((((label, depth), point), part), shape)), normal)| {
                    row(i, label, depth, point, part, shape, Some(normal));
                },
            );
        } else {
            rows.for_each(|(i, ((((label, depth), point), part), shape))| {
                row(i, label, depth, point, part, shape, None);
            });
        }
        out.dirty = Some(rect);
        Ok(())
    }

    /// [`Renderer::render`] into both cameras of `rig`.
    pub fn render_stereo(
        &mut self,
        scene: &Scene,
        state: &State,
        rig: &StereoRig,
        left: &mut ViewBuffers,
        right: &mut ViewBuffers,
    ) -> Result<()> {
        self.render(scene, state, rig.left(), left)?;
        self.render(scene, state, rig.right(), right)
    }

    /// Fills `self.prepared` with the visible shapes of the scene for `view`, in
    /// order of nearest possible depth (ties by shape order).
    fn prepare(&mut self, scene: &Scene, view: &View) -> Result<()> {
        self.prepared.clear();
        let camera_from_world = view.world_from_camera.inverse();
        let index = |name: &'static str, i: usize| {
            u32::try_from(i).map_err(|_| Error::InvalidParameter {
                name,
                value: i as f64,
                reason: "must fit in u32",
            })
        };
        let body = scene
            .shapes
            .shapes()
            .iter()
            .zip(self.poses.world_from_local())
            .enumerate()
            .map(|(k, (s, pose))| {
                let part = index("body link index", s.link())?;
                let shape = index("body shape index", k)?;
                Ok::<_, Error>((*s.primitive(), *pose, LABEL_BODY, part, shape))
            });
        let objects = scene.objects.iter().enumerate().map(|(i, o)| {
            let part = index("object index", i)?;
            Ok((
                o.primitive,
                o.world_from_object * o.object_from_local,
                LABEL_OBJECT,
                part,
                part,
            ))
        });
        for (order, item) in body.chain(objects).enumerate() {
            let (primitive, world_from_local, label, part, shape): (
                Primitive,
                Isometry3<f64>,
                u8,
                u32,
                u32,
            ) = item?;
            let camera_from_local = camera_from_world * world_from_local;
            let centre = camera_from_local.translation.vector;
            // A hair larger than the shape, so that rounding in the culling tests
            // never rejects a ray the exact test would accept (a ball is its own
            // bounding sphere).
            let radius = primitive.bounding_radius() * (1.0 + 1e-9) + 1e-12;
            let Some(rect) = view.sphere_rect(&centre, radius) else {
                continue;
            };
            let local_from_camera = camera_from_local.inverse();
            self.prepared.push(Prepared {
                local: Local::new(&primitive),
                rotation: local_from_camera.rotation.to_rotation_matrix().into_inner(),
                origin: local_from_camera.translation.vector,
                world_from_local: world_from_local.rotation.to_rotation_matrix().into_inner(),
                centre,
                radius2: radius * radius,
                z_min: centre.z - radius,
                rect,
                label,
                part,
                shape,
                order,
            });
        }
        // A total order (depth bound, then shape order), so the unstable sort, which
        // does not allocate, is deterministic.
        self.prepared
            .sort_unstable_by(|a, b| a.z_min.total_cmp(&b.z_min).then(a.order.cmp(&b.order)));
        Ok(())
    }
}

/// One row of the output buffers.
struct RowOut<'a> {
    label: &'a mut [u8],
    depth: &'a mut [f64],
    point: &'a mut [Point3<f64>],
    part: &'a mut [u32],
    shape: &'a mut [u32],
    /// `None` when the buffers take no normals.
    normal: Option<&'a mut [Vector3<f64>]>,
}

/// Casts the rays of row `y`.
fn render_row<'a>(prepared: &'a [Prepared], view: &View, y: usize, mut out: RowOut<'_>) {
    // The shapes whose rectangle covers this row, in depth order.
    let mut list = [0u16; ROW_CANDIDATES];
    let mut n = 0;
    let mut overflow = false;
    let (mut x0, mut x1) = (usize::MAX, 0);
    for (k, p) in prepared.iter().enumerate() {
        if p.rect.y0 <= y && y <= p.rect.y1 {
            x0 = x0.min(p.rect.x0);
            x1 = x1.max(p.rect.x1);
            match (list.get_mut(n), u16::try_from(k)) {
                (Some(slot), Ok(k)) => {
                    *slot = k;
                    n += 1;
                }
                _ => overflow = true,
            }
        }
    }
    if x0 > x1 {
        return;
    }
    let candidates = &list[..n];
    for x in x0..=x1 {
        let Some(d) = view.direction(x as f64, y as f64) else {
            continue;
        };
        let dd = d.norm_squared();
        // The nearest entry so far: (depth, the shape hit).
        let mut best: Option<(f64, &'a Prepared)> = None;
        // `false` stops the search: no later shape can be nearer.
        let mut visit = |p: &'a Prepared| -> bool {
            if best.is_some_and(|(t, _)| t <= p.z_min) {
                return false;
            }
            if x < p.rect.x0 || x > p.rect.x1 {
                return true;
            }
            // Squared distance from the bounding sphere's centre to the ray.
            let cd = p.centre.dot(&d);
            if p.centre.norm_squared() - cd * cd / dd > p.radius2 {
                return true;
            }
            if let Some(t) = p.enter(&d) {
                if best.is_none_or(|(b, _)| t < b) {
                    best = Some((t, p));
                }
            }
            true
        };
        if overflow {
            for p in prepared {
                if p.rect.y0 <= y && y <= p.rect.y1 && !visit(p) {
                    break;
                }
            }
        } else {
            for &k in candidates {
                if let Some(p) = prepared.get(usize::from(k)) {
                    if !visit(p) {
                        break;
                    }
                }
            }
        }
        if let Some((t, p)) = best {
            if let (Some(l), Some(z), Some(q), Some(s), Some(k)) = (
                out.label.get_mut(x),
                out.depth.get_mut(x),
                out.point.get_mut(x),
                out.part.get_mut(x),
                out.shape.get_mut(x),
            ) {
                *l = p.label;
                *z = t;
                *q = view.world_from_camera * Point3::from(d * t);
                *s = p.part;
                *k = p.shape;
            }
            if let Some(nrm) = out.normal.as_mut().and_then(|n| n.get_mut(x)) {
                *nrm = p.world_normal(&d, t);
            }
        }
    }
}
