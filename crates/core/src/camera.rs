//! Pinhole cameras with radial distortion, and calibrated stereo rigs.
//!
//! Conventions (CONVENTIONS.md): camera frame x right, y down, z forward (optical
//! axis); pixel `(0, 0)` is the centre of the top-left pixel; lengths in metres.
//! A camera's pose is `world_from_camera` (maps camera coordinates to world).
//!
//! Three kinds of 2-D coordinates appear:
//! - *normalised* coordinates `(x, y) = (X/Z, Y/Z)` of an ideal pinhole at unit focal length;
//! - *ideal pixels* `K (x, y, 1)ᵀ` — where the point would be imaged without lens distortion;
//! - *observed pixels* — ideal pixels after radial distortion, what an image shows.
//!
//! [`Camera::project`] returns observed pixels; [`Camera::ideal_from_observed`]
//! removes the distortion. All [`StereoRig`] methods take **ideal** pixels: the
//! epipolar constraint (paper 06, eqs. 1-7) holds for them only. With zero
//! distortion (`k1 = k2 = 0`) ideal and observed pixels coincide.
//!
//! Stereo geometry follows Romero et al. 2008 (paper 06). With a point `P_L` in the
//! left camera frame and `P_R` in the right one, `P_R = R (P_L - t)`, where `R` is
//! the rotation of `right_from_left` and `t` the right camera's centre in the left
//! frame. Then (eqs. 1-2) `P_Rᵀ E P_L = 0` with `E = R [t]ₓ`, and for ideal pixels
//! `p̄` (eqs. 3-6) `p̄_Rᵀ F p̄_L = 0` with `F = K_R⁻ᵀ E K_L⁻¹`; `ū_R = F p̄_L` is the
//! epipolar line in the right image on which the match of `p̄_L` lies (eq. 7).

use crate::error::{Error, Result};
use nalgebra::{Isometry3, Matrix3, Matrix4, Point2, Point3, Unit, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Newton iterations allowed to invert the radial distortion.
const UNDISTORT_MAX_ITERATIONS: usize = 50;

/// Pinhole intrinsics `K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]` (pixels) and radial
/// distortion `x_d = x (1 + k1 r² + k2 r⁴)`, `r² = x² + y²`, on normalised coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "IntrinsicsData", into = "IntrinsicsData")]
pub struct Intrinsics {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    k1: f64,
    k2: f64,
}

#[derive(Serialize, Deserialize)]
struct IntrinsicsData {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    #[serde(default)]
    k1: f64,
    #[serde(default)]
    k2: f64,
}

impl TryFrom<IntrinsicsData> for Intrinsics {
    type Error = Error;
    fn try_from(d: IntrinsicsData) -> Result<Self> {
        Intrinsics::new(d.fx, d.fy, d.cx, d.cy)?.with_distortion(d.k1, d.k2)
    }
}

impl From<Intrinsics> for IntrinsicsData {
    fn from(k: Intrinsics) -> Self {
        IntrinsicsData {
            fx: k.fx,
            fy: k.fy,
            cx: k.cx,
            cy: k.cy,
            k1: k.k1,
            k2: k.k2,
        }
    }
}

fn finite(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::InvalidParameter {
            name,
            value,
            reason: "must be finite",
        })
    }
}

impl Intrinsics {
    /// Distortion-free intrinsics; focal lengths (pixels) finite and > 0.
    pub fn new(fx: f64, fy: f64, cx: f64, cy: f64) -> Result<Self> {
        for (name, f) in [("fx", fx), ("fy", fy)] {
            if !(f.is_finite() && f > 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: f,
                    reason: "focal length must be finite and positive (pixels)",
                });
            }
        }
        Ok(Intrinsics {
            fx,
            fy,
            cx: finite("cx", cx)?,
            cy: finite("cy", cy)?,
            k1: 0.0,
            k2: 0.0,
        })
    }

    /// The same intrinsics with radial distortion coefficients `k1`, `k2`.
    pub fn with_distortion(self, k1: f64, k2: f64) -> Result<Self> {
        Ok(Intrinsics {
            k1: finite("k1", k1)?,
            k2: finite("k2", k2)?,
            ..self
        })
    }

    /// Focal lengths `(fx, fy)` in pixels.
    pub fn focal(&self) -> (f64, f64) {
        (self.fx, self.fy)
    }

    /// Principal point `(cx, cy)` in pixels.
    pub fn principal_point(&self) -> (f64, f64) {
        (self.cx, self.cy)
    }

    /// Radial distortion `(k1, k2)`.
    pub fn distortion(&self) -> (f64, f64) {
        (self.k1, self.k2)
    }

    /// `true` when `k1 = k2 = 0`.
    pub fn is_distortion_free(&self) -> bool {
        self.k1 == 0.0 && self.k2 == 0.0
    }

    /// The camera matrix `K`.
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    /// `K⁻¹` in closed form.
    pub fn inverse_matrix(&self) -> Matrix3<f64> {
        Matrix3::new(
            1.0 / self.fx,
            0.0,
            -self.cx / self.fx,
            0.0,
            1.0 / self.fy,
            -self.cy / self.fy,
            0.0,
            0.0,
            1.0,
        )
    }

    /// Applies radial distortion to normalised coordinates.
    pub fn distort(&self, n: Vector2<f64>) -> Vector2<f64> {
        let r2 = n.norm_squared();
        n * (1.0 + self.k1 * r2 + self.k2 * r2 * r2)
    }

    /// Inverts [`Intrinsics::distort`] by Newton's method on the radius.
    ///
    /// Fails where the distortion polynomial stops being monotone (the point lies
    /// outside the region the lens model describes) or Newton does not converge.
    pub fn undistort(&self, d: Vector2<f64>) -> Result<Vector2<f64>> {
        if !(d.x.is_finite() && d.y.is_finite()) {
            return Err(Error::NonFinite {
                what: "distorted coordinates",
                index: usize::from(d.x.is_finite()),
                value: if d.x.is_finite() { d.y } else { d.x },
            });
        }
        if self.is_distortion_free() {
            return Ok(d);
        }
        let rd = d.norm();
        if rd == 0.0 {
            return Ok(d);
        }
        // Solve f(r) = r (1 + k1 r² + k2 r⁴) - rd = 0, starting from r = rd.
        let mut r = rd;
        let mut residual = f64::INFINITY;
        for _ in 0..UNDISTORT_MAX_ITERATIONS {
            let r2 = r * r;
            let f = r * (1.0 + self.k1 * r2 + self.k2 * r2 * r2) - rd;
            let df = 1.0 + 3.0 * self.k1 * r2 + 5.0 * self.k2 * r2 * r2;
            residual = f.abs();
            if residual <= 1e-15 * rd.max(1.0) {
                return Ok(d * (r / rd));
            }
            if !(df > 0.0) || !r.is_finite() {
                break;
            }
            r -= f / df;
            if r <= 0.0 {
                break;
            }
        }
        Err(Error::NoConvergence {
            what: "radial undistortion",
            iterations: UNDISTORT_MAX_ITERATIONS,
            residual,
        })
    }

    /// Ideal pixel of normalised coordinates (no distortion).
    pub fn ideal_pixel(&self, n: Vector2<f64>) -> Point2<f64> {
        Point2::new(self.fx * n.x + self.cx, self.fy * n.y + self.cy)
    }

    /// Normalised coordinates of an ideal pixel.
    pub fn normalized_from_ideal(&self, p: Point2<f64>) -> Vector2<f64> {
        Vector2::new((p.x - self.cx) / self.fx, (p.y - self.cy) / self.fy)
    }

    /// Observed pixel of normalised coordinates (with distortion).
    pub fn observed_pixel(&self, n: Vector2<f64>) -> Point2<f64> {
        self.ideal_pixel(self.distort(n))
    }

    /// Undistorted normalised coordinates of an observed pixel.
    pub fn normalized_from_observed(&self, p: Point2<f64>) -> Result<Vector2<f64>> {
        self.undistort(self.normalized_from_ideal(p))
    }

    /// Ideal pixel of an observed one (removes the distortion).
    pub fn ideal_from_observed(&self, p: Point2<f64>) -> Result<Point2<f64>> {
        Ok(self.ideal_pixel(self.normalized_from_observed(p)?))
    }
}

/// A calibrated camera: intrinsics, image size and pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Intrinsic parameters.
    pub intrinsics: Intrinsics,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Pose: maps camera-frame coordinates to world coordinates.
    pub world_from_camera: Isometry3<f64>,
}

impl Camera {
    /// A camera; the pose must be finite and the image non-empty.
    pub fn new(
        intrinsics: Intrinsics,
        width: u32,
        height: u32,
        world_from_camera: Isometry3<f64>,
    ) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(Error::InvalidParameter {
                name: if width == 0 { "width" } else { "height" },
                value: 0.0,
                reason: "image size must be positive",
            });
        }
        let h = world_from_camera.to_homogeneous();
        crate::error::check_finite("world_from_camera", h.as_slice())?;
        Ok(Camera {
            intrinsics,
            width,
            height,
            world_from_camera,
        })
    }

    /// The optical centre in world coordinates.
    pub fn centre(&self) -> Point3<f64> {
        Point3::from(self.world_from_camera.translation.vector)
    }

    /// A world point in camera coordinates.
    pub fn camera_from_world(&self, p_world: &Point3<f64>) -> Point3<f64> {
        self.world_from_camera.inverse_transform_point(p_world)
    }

    /// Normalised coordinates of a world point; it must lie in front (z > 0).
    pub fn normalized(&self, p_world: &Point3<f64>) -> Result<Vector2<f64>> {
        let p = self.camera_from_world(p_world);
        if !(p.z > 0.0) {
            return Err(Error::BehindCamera { depth: p.z });
        }
        Ok(Vector2::new(p.x / p.z, p.y / p.z))
    }

    /// Observed (distorted) pixel of a world point.
    pub fn project(&self, p_world: &Point3<f64>) -> Result<Point2<f64>> {
        Ok(self.intrinsics.observed_pixel(self.normalized(p_world)?))
    }

    /// Ideal (undistorted) pixel of a world point.
    pub fn project_ideal(&self, p_world: &Point3<f64>) -> Result<Point2<f64>> {
        Ok(self.intrinsics.ideal_pixel(self.normalized(p_world)?))
    }

    /// Ideal pixel of an observed one (see [`Intrinsics::ideal_from_observed`]).
    pub fn ideal_from_observed(&self, p: Point2<f64>) -> Result<Point2<f64>> {
        self.intrinsics.ideal_from_observed(p)
    }

    /// `true` when an observed pixel lies on the image (pixel centres at integers,
    /// so the image covers `[-0.5, width - 0.5] × [-0.5, height - 0.5]`).
    pub fn in_image(&self, p: &Point2<f64>) -> bool {
        p.x >= -0.5
            && p.y >= -0.5
            && p.x <= f64::from(self.width) - 0.5
            && p.y <= f64::from(self.height) - 0.5
    }

    /// The world point imaged at an observed pixel at camera-frame depth `depth_m` (> 0).
    pub fn back_project(&self, p: Point2<f64>, depth_m: f64) -> Result<Point3<f64>> {
        if !(depth_m.is_finite() && depth_m > 0.0) {
            return Err(Error::InvalidParameter {
                name: "depth_m",
                value: depth_m,
                reason: "depth must be finite and positive",
            });
        }
        let n = self.intrinsics.normalized_from_observed(p)?;
        Ok(self.world_from_camera * Point3::new(n.x * depth_m, n.y * depth_m, depth_m))
    }

    /// The viewing ray of an observed pixel: world origin and unit direction.
    pub fn ray(&self, p: Point2<f64>) -> Result<(Point3<f64>, Unit<Vector3<f64>>)> {
        let n = self.intrinsics.normalized_from_observed(p)?;
        self.ray_from_normalized(n)
    }

    fn ray_from_normalized(&self, n: Vector2<f64>) -> Result<(Point3<f64>, Unit<Vector3<f64>>)> {
        let d = self.world_from_camera.rotation * Vector3::new(n.x, n.y, 1.0);
        Ok((self.centre(), Unit::new_normalize(d)))
    }

    /// The 3×4 matrix `[R | t]` of `camera_from_world`, for normalised coordinates.
    fn normalized_projection(&self) -> nalgebra::Matrix3x4<f64> {
        let m = self.world_from_camera.inverse().to_homogeneous();
        m.fixed_view::<3, 4>(0, 0).into_owned()
    }
}

/// A calibrated stereo pair with its essential and fundamental matrices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "StereoRigData", into = "StereoRigData")]
pub struct StereoRig {
    left: Camera,
    right: Camera,
    essential: Matrix3<f64>,
    fundamental: Matrix3<f64>,
}

#[derive(Serialize, Deserialize)]
struct StereoRigData {
    left: Camera,
    right: Camera,
}

impl TryFrom<StereoRigData> for StereoRig {
    type Error = Error;
    fn try_from(d: StereoRigData) -> Result<Self> {
        StereoRig::new(d.left, d.right)
    }
}

impl From<StereoRig> for StereoRigData {
    fn from(r: StereoRig) -> Self {
        StereoRigData {
            left: r.left,
            right: r.right,
        }
    }
}

/// The cross-product matrix `[t]ₓ` (paper 06, eq. 2): `[t]ₓ v = t × v`.
pub fn skew(t: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -t.z, t.y, t.z, 0.0, -t.x, -t.y, t.x, 0.0)
}

impl StereoRig {
    /// A rig from two cameras; their centres must not coincide (baseline > 1 µm).
    pub fn new(left: Camera, right: Camera) -> Result<Self> {
        let right_from_left = right.world_from_camera.inverse() * left.world_from_camera;
        let r = right_from_left.rotation.to_rotation_matrix().into_inner();
        // Right centre in the left frame: t = -Rᵀ t_rl.
        let t = -(r.transpose() * right_from_left.translation.vector);
        let baseline = t.norm();
        if !(baseline > 1e-6) {
            return Err(Error::DegenerateGeometry {
                reason: format!("stereo baseline {baseline} m: the camera centres coincide"),
            });
        }
        let essential = r * skew(&t); // eq. 1
        let fundamental = right.intrinsics.inverse_matrix().transpose()
            * essential
            * left.intrinsics.inverse_matrix(); // eq. 5
        Ok(StereoRig {
            left,
            right,
            essential,
            fundamental,
        })
    }

    /// The left camera.
    pub fn left(&self) -> &Camera {
        &self.left
    }

    /// The right camera.
    pub fn right(&self) -> &Camera {
        &self.right
    }

    /// `right_from_left`: maps left-camera coordinates to right-camera coordinates.
    pub fn right_from_left(&self) -> Isometry3<f64> {
        self.right.world_from_camera.inverse() * self.left.world_from_camera
    }

    /// Distance between the optical centres (m).
    pub fn baseline(&self) -> f64 {
        (self.right.centre() - self.left.centre()).norm()
    }

    /// Essential matrix `E = R [t]ₓ` (eq. 1): `P_Rᵀ E P_L = 0`.
    pub fn essential(&self) -> &Matrix3<f64> {
        &self.essential
    }

    /// Fundamental matrix `F = K_R⁻ᵀ E K_L⁻¹` (eq. 5): `p̄_Rᵀ F p̄_L = 0` for ideal pixels.
    pub fn fundamental(&self) -> &Matrix3<f64> {
        &self.fundamental
    }

    /// The epipolar line `ū_R = F p̄_L` (eq. 7) in the right image of an ideal left
    /// pixel, scaled so that `a² + b² = 1`: `a u + b v + c` is then the signed
    /// distance of pixel `(u, v)` from the line.
    pub fn epipolar_line_in_right(&self, p_left: &Point2<f64>) -> Result<Vector3<f64>> {
        unit_line(self.fundamental * Vector3::new(p_left.x, p_left.y, 1.0))
    }

    /// The epipolar line `Fᵀ p̄_R` in the left image of an ideal right pixel, scaled as
    /// in [`StereoRig::epipolar_line_in_right`].
    pub fn epipolar_line_in_left(&self, p_right: &Point2<f64>) -> Result<Vector3<f64>> {
        unit_line(self.fundamental.transpose() * Vector3::new(p_right.x, p_right.y, 1.0))
    }

    /// Distance (pixels) of the ideal right pixel from the epipolar line of the ideal
    /// left pixel: the matching cost of paper 06, Sec. III-B.1.
    pub fn epipolar_distance(&self, p_left: &Point2<f64>, p_right: &Point2<f64>) -> Result<f64> {
        let l = self.epipolar_line_in_right(p_left)?;
        Ok(line_distance(&l, p_right))
    }

    /// Ideal pixels `(left, right)` of a world point.
    pub fn project_ideal(&self, p_world: &Point3<f64>) -> Result<(Point2<f64>, Point2<f64>)> {
        Ok((
            self.left.project_ideal(p_world)?,
            self.right.project_ideal(p_world)?,
        ))
    }

    /// Linear (DLT) triangulation of a pair of ideal pixels to a world point.
    ///
    /// Solves `A X = 0` for the homogeneous point by SVD (Hartley & Zisserman,
    /// Sec. 12.2), in normalised coordinates for conditioning. Fails for a point at
    /// infinity (parallel rays) or one that ends up behind either camera.
    pub fn triangulate_dlt(
        &self,
        p_left: &Point2<f64>,
        p_right: &Point2<f64>,
    ) -> Result<Point3<f64>> {
        check_pixel(p_left)?;
        check_pixel(p_right)?;
        let nl = self.left.intrinsics.normalized_from_ideal(*p_left);
        let nr = self.right.intrinsics.normalized_from_ideal(*p_right);
        let pl = self.left.normalized_projection();
        let pr = self.right.normalized_projection();
        let mut a = Matrix4::zeros();
        for (row, (n, p)) in [(nl, &pl), (nr, &pr)].into_iter().enumerate() {
            let r0 = p.row(2) * n.x - p.row(0);
            let r1 = p.row(2) * n.y - p.row(1);
            a.set_row(2 * row, &(r0 / r0.norm()));
            a.set_row(2 * row + 1, &(r1 / r1.norm()));
        }
        let svd = a.svd(false, true);
        let v_t = svd.v_t.ok_or_else(|| Error::DegenerateGeometry {
            reason: "SVD of the DLT system returned no right singular vectors".into(),
        })?;
        // Sorted descending: the null vector is the last row of Vᵀ.
        let x = v_t.row(3);
        let w = x[3];
        if !(w.abs() > 1e-12 * x.norm()) {
            return Err(Error::DegenerateGeometry {
                reason: format!("DLT triangulation gives a point at infinity (w = {w})"),
            });
        }
        let p = Point3::new(x[0] / w, x[1] / w, x[2] / w);
        self.check_in_front(&p)?;
        Ok(p)
    }

    /// Midpoint triangulation: the point halfway between the closest points of the
    /// two viewing rays of a pair of ideal pixels. Fails for (nearly) parallel rays
    /// and for a closest point behind either camera.
    pub fn triangulate_midpoint(
        &self,
        p_left: &Point2<f64>,
        p_right: &Point2<f64>,
    ) -> Result<Point3<f64>> {
        check_pixel(p_left)?;
        check_pixel(p_right)?;
        let (ol, dl) = self
            .left
            .ray_from_normalized(self.left.intrinsics.normalized_from_ideal(*p_left))?;
        let (or, dr) = self
            .right
            .ray_from_normalized(self.right.intrinsics.normalized_from_ideal(*p_right))?;
        // Minimise |ol + s dl - (or + t dr)|² over s, t (unit directions: a = c = 1).
        let w0 = ol - or;
        let b = dl.dot(&dr);
        let d = dl.dot(&w0);
        let e = dr.dot(&w0);
        let denom = 1.0 - b * b;
        if !(denom > 1e-14) {
            return Err(Error::DegenerateGeometry {
                reason: format!("viewing rays are parallel (1 - cos² = {denom})"),
            });
        }
        let s = (b * e - d) / denom;
        let t = (e - b * d) / denom;
        if !(s > 0.0) || !(t > 0.0) {
            return Err(Error::BehindCamera { depth: s.min(t) });
        }
        let pl = ol + dl.into_inner() * s;
        let pr = or + dr.into_inner() * t;
        Ok(nalgebra::center(&pl, &pr))
    }

    fn check_in_front(&self, p: &Point3<f64>) -> Result<()> {
        for cam in [&self.left, &self.right] {
            let z = cam.camera_from_world(p).z;
            if !(z > 0.0) {
                return Err(Error::BehindCamera { depth: z });
            }
        }
        Ok(())
    }
}

fn check_pixel(p: &Point2<f64>) -> Result<()> {
    crate::error::check_finite("pixel", p.coords.as_slice())
}

/// Scales a homogeneous line so that its normal `(a, b)` has unit length.
fn unit_line(l: Vector3<f64>) -> Result<Vector3<f64>> {
    let n = l.x.hypot(l.y);
    if !(n > 1e-300) || !l.z.is_finite() {
        return Err(Error::DegenerateGeometry {
            reason: format!(
                "no epipolar line: the pixel is the epipole (line coefficients {}, {}, {})",
                l.x, l.y, l.z
            ),
        });
    }
    Ok(l / n)
}

/// Unsigned distance of a pixel from a line scaled by [`StereoRig::epipolar_line_in_right`].
pub fn line_distance(line: &Vector3<f64>, p: &Point2<f64>) -> f64 {
    (line.x * p.x + line.y * p.y + line.z).abs()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Translation3, UnitQuaternion};

    fn k() -> Intrinsics {
        Intrinsics::new(500.0, 500.0, 320.0, 240.0).unwrap()
    }

    /// Parallel rig: right camera 10 cm along the left camera's x axis.
    fn parallel_rig() -> StereoRig {
        let left = Camera::new(k(), 640, 480, Isometry3::identity()).unwrap();
        let right = Camera::new(
            k(),
            640,
            480,
            Isometry3::from_parts(Translation3::new(0.1, 0.0, 0.0), UnitQuaternion::identity()),
        )
        .unwrap();
        StereoRig::new(left, right).unwrap()
    }

    #[test]
    fn parallel_rig_essential_matrix_by_hand() {
        // R = I, t = (0.1, 0, 0): E = [t]ₓ = [[0, 0, 0], [0, 0, -0.1], [0, 0.1, 0]].
        let rig = parallel_rig();
        let e = Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, -0.1, 0.0, 0.1, 0.0);
        assert_relative_eq!(*rig.essential(), e, epsilon = 1e-15);
        assert_relative_eq!(rig.baseline(), 0.1, epsilon = 1e-15);
    }

    #[test]
    fn parallel_rig_epipolar_lines_are_rows() {
        // Same K: F p̄_L ∝ (0, -1, v): the line v' = v; a pixel 3 rows off is 3 px away.
        let rig = parallel_rig();
        let l = rig
            .epipolar_line_in_right(&Point2::new(100.0, 200.0))
            .unwrap();
        assert_relative_eq!(l.x, 0.0, epsilon = 1e-15);
        assert_relative_eq!(l.y.abs(), 1.0, epsilon = 1e-15);
        assert_relative_eq!(-l.z / l.y, 200.0, epsilon = 1e-9);
        let d = rig
            .epipolar_distance(&Point2::new(100.0, 200.0), &Point2::new(7.0, 203.0))
            .unwrap();
        assert_relative_eq!(d, 3.0, epsilon = 1e-9);
    }

    #[test]
    fn disparity_gives_depth_by_hand() {
        // Z = f b / disparity = 500 * 0.1 / 25 = 2 m; X = (u - cx) Z / f.
        let rig = parallel_rig();
        let pl = Point2::new(345.0, 240.0);
        let pr = Point2::new(320.0, 240.0);
        for p in [
            rig.triangulate_dlt(&pl, &pr).unwrap(),
            rig.triangulate_midpoint(&pl, &pr).unwrap(),
        ] {
            assert_relative_eq!(p, Point3::new(0.1, 0.0, 2.0), epsilon = 1e-12);
        }
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        let cam = Camera::new(k(), 640, 480, Isometry3::identity()).unwrap();
        assert!(matches!(
            StereoRig::new(cam.clone(), cam.clone()),
            Err(Error::DegenerateGeometry { .. })
        ));
        assert!(matches!(
            cam.project(&Point3::new(0.0, 0.0, -1.0)),
            Err(Error::BehindCamera { .. })
        ));
        assert!(Intrinsics::new(0.0, 1.0, 0.0, 0.0).is_err());
        assert!(Intrinsics::new(1.0, 1.0, f64::NAN, 0.0).is_err());
        assert!(Camera::new(k(), 0, 480, Isometry3::identity()).is_err());
        let rig = parallel_rig();
        // Same pixel in both: zero disparity, rays parallel.
        let p = Point2::new(300.0, 200.0);
        assert!(rig.triangulate_midpoint(&p, &p).is_err());
        assert!(rig.triangulate_dlt(&p, &p).is_err());
        // Negative disparity: intersection behind the cameras.
        assert!(matches!(
            rig.triangulate_midpoint(&Point2::new(300.0, 200.0), &Point2::new(310.0, 200.0)),
            Err(Error::BehindCamera { .. })
        ));
        assert!(rig
            .triangulate_dlt(&Point2::new(f64::NAN, 0.0), &p)
            .is_err());
    }

    #[test]
    fn distortion_round_trip() {
        let ki = k().with_distortion(-0.25, 0.08).unwrap();
        for &(x, y) in &[(0.0, 0.0), (0.3, -0.2), (-0.5, 0.4), (0.01, 0.6)] {
            let n = Vector2::new(x, y);
            let back = ki.undistort(ki.distort(n)).unwrap();
            assert_relative_eq!(back, n, epsilon = 1e-12);
            let px = ki.observed_pixel(n);
            assert_relative_eq!(ki.normalized_from_observed(px).unwrap(), n, epsilon = 1e-12);
        }
        // Far outside the monotone region of 1 + k1 r² (k1 < 0) there is no inverse.
        let strong = k().with_distortion(-0.5, 0.0).unwrap();
        assert!(strong.undistort(Vector2::new(5.0, 0.0)).is_err());
    }

    #[test]
    fn back_projection_inverts_projection() {
        let pose = Isometry3::from_parts(
            Translation3::new(0.2, -0.1, 0.5),
            UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3),
        );
        let cam = Camera::new(k().with_distortion(-0.1, 0.01).unwrap(), 640, 480, pose).unwrap();
        let p = Point3::new(0.3, 0.1, 2.5);
        let px = cam.project(&p).unwrap();
        let depth = cam.camera_from_world(&p).z;
        assert_relative_eq!(cam.back_project(px, depth).unwrap(), p, epsilon = 1e-10);
        let (o, d) = cam.ray(px).unwrap();
        let along = (p - o).dot(&d);
        assert_relative_eq!(o + d.into_inner() * along, p, epsilon = 1e-10);
        assert!(cam.in_image(&Point2::new(-0.5, 479.5)));
        assert!(!cam.in_image(&Point2::new(640.0, 0.0)));
    }

    #[test]
    fn serde_round_trip_recomputes_matrices() {
        let rig = parallel_rig();
        let json = serde_json::to_string(&rig).unwrap();
        let back: StereoRig = serde_json::from_str(&json).unwrap();
        assert_eq!(back, rig);
        let bad = r#"{"fx":-1.0,"fy":1.0,"cx":0.0,"cy":0.0}"#;
        assert!(serde_json::from_str::<Intrinsics>(bad).is_err());
    }
}
