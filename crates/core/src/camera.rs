//! Pinhole cameras with radial distortion, and calibrated stereo rigs.
//!
//! Conventions (CONVENTIONS.md): camera frame x right, y down, z forward (optical
//! axis); pixel `(0, 0)` is the centre of the top-left pixel; lengths in metres.
//! A camera's pose is `world_from_camera` (maps camera coordinates to world); its
//! rotation quaternion must have unit norm (within 1e-9), checked by [`Camera::new`]
//! and on deserialisation, which goes through [`Camera::new`] too.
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
//! # Where the lens model holds
//!
//! The radial map `r ↦ r (1 + k1 r² + k2 r⁴)` is increasing only up to the radius
//! `r_max` ([`Intrinsics::max_radius`]) where its derivative `1 + 3 k1 r² + 5 k2 r⁴`
//! first vanishes (∞ if it never does). Beyond it the polynomial folds back: two
//! rays would be imaged at the same pixel. So [`Intrinsics::distort`] (and every
//! projection through it) fails for normalised radii `r > r_max`, and
//! [`Intrinsics::undistort`] fails for distorted radii beyond
//! `r_max (1 + k1 r_max² + k2 r_max⁴)` ([`Intrinsics::max_distorted_radius`]); within
//! that range it returns the unique root in `[0, r_max]`, found by Newton's method
//! safeguarded by bisection.
//!
//! # Non-finite values
//!
//! Every fallible function here checks its inputs ([`Error::NonFinite`]) and its
//! result: where finite input overflows (a point almost in the camera plane, a pixel
//! near `f64::MAX`), the function fails with [`Error::DegenerateGeometry`] naming the
//! values instead of returning `inf` or NaN.
//!
//! Stereo geometry follows Romero et al. 2008 (paper 06). With a point `P_L` in the
//! left camera frame and `P_R` in the right one, `P_R = R (P_L - t)`, where `R` is
//! the rotation of `right_from_left` and `t` the right camera's centre in the left
//! frame. Then (eqs. 1-2) `P_Rᵀ E P_L = 0` with `E = R [t]ₓ`, and for ideal pixels
//! `p̄` (eqs. 3-6) `p̄_Rᵀ F p̄_L = 0` with `F = K_R⁻ᵀ E K_L⁻¹`; `ū_R = F p̄_L` is the
//! epipolar line in the right image on which the match of `p̄_L` lies (eq. 7).
//!
//! Both triangulations ([`StereoRig::triangulate_dlt`], [`StereoRig::triangulate_midpoint`])
//! share one degeneracy test: the two viewing rays must make a parallax angle of at
//! least [`StereoRig::MIN_PARALLAX_RAD`] (away from both 0 and π), so they agree on
//! which pixel pairs have no usable intersection.

use crate::error::{check_finite, Error, Result};
use nalgebra::{Isometry3, Matrix3, Matrix4, Point2, Point3, Unit, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Iterations allowed to invert the radial distortion: Newton steps, or bisection
/// steps (each halving the bracket) where a Newton step would leave the bracket.
/// Measured: at most 7 for lenses like `(k1, k2) = (-0.25, 0.08)`, about 25 right at
/// `r_max` where the map is flat, 16 for a strong pincushion `(0.2, 0.5)`; 120 leaves
/// room for a run dominated by bisection.
const UNDISTORT_MAX_ITERATIONS: usize = 120;

/// Largest accepted `|‖q‖ - 1|` for the rotation quaternion of a camera pose.
const UNIT_QUATERNION_TOLERANCE: f64 = 1e-9;

/// Pinhole intrinsics `K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]` (pixels) and radial
/// distortion `x_d = x (1 + k1 r² + k2 r⁴)`, `r² = x² + y²`, on normalised coordinates.
///
/// The distortion is only used where it is monotone, `r ≤ r_max`
/// ([`Intrinsics::max_radius`]; see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "IntrinsicsData", into = "IntrinsicsData")]
pub struct Intrinsics {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    k1: f64,
    k2: f64,
    /// Normalised radius where the radial map stops increasing (∞ if never).
    r_max: f64,
    /// Distorted radius at `r_max`: the largest radius the model images (∞ if none).
    rd_max: f64,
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

/// Fails with [`Error::DegenerateGeometry`] naming `result` and the `input` it was
/// computed from when `result` is not finite (finite input that overflowed).
/// Allocates only on failure.
fn finite_result(
    what: &'static str,
    result: &[f64],
    from: &'static str,
    input: &[f64],
) -> Result<()> {
    if result.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::DegenerateGeometry {
            reason: format!("{what} {result:?} computed from {from} {input:?} is not finite"),
        })
    }
}

/// The smallest positive root `s = r²` of `1 + 3 k1 s + 5 k2 s² = 0` (the derivative
/// of `r (1 + k1 r² + k2 r⁴)`), as `r_max = √s`; ∞ when there is none.
fn monotone_radius(k1: f64, k2: f64) -> f64 {
    let (a, b) = (5.0 * k2, 3.0 * k1);
    let s = if a == 0.0 {
        if b < 0.0 {
            -1.0 / b
        } else {
            f64::INFINITY
        }
    } else if b == 0.0 {
        // 1 + a s² = 0.
        if a < 0.0 {
            1.0 / (-a).sqrt()
        } else {
            f64::INFINITY
        }
    } else {
        // Roots of a s² + b s + 1 with discriminant b² (1 - ratio), ratio = 4a / b²,
        // computed without squaring b (which may overflow); the stable pair is
        // q / a and 1 / q with q = -b (1 + √(1 - ratio)) / 2.
        let ratio = 4.0 * (a / b) / b;
        if ratio > 1.0 {
            f64::INFINITY // no real root: the derivative never vanishes
        } else {
            let q = -0.5 * b * (1.0 + (1.0 - ratio).sqrt());
            [q / a, 1.0 / q]
                .into_iter()
                .filter(|s| *s > 0.0 && s.is_finite())
                .fold(f64::INFINITY, f64::min)
        }
    };
    s.sqrt()
}

impl Intrinsics {
    /// Distortion-free intrinsics; focal lengths (pixels) finite and at least
    /// `f64::MIN_POSITIVE` (so that `1/f` is finite), principal point finite.
    pub fn new(fx: f64, fy: f64, cx: f64, cy: f64) -> Result<Self> {
        for (name, f) in [("fx", fx), ("fy", fy)] {
            if !(f.is_finite() && f >= f64::MIN_POSITIVE) {
                return Err(Error::InvalidParameter {
                    name,
                    value: f,
                    reason: "focal length must be finite and positive, at least f64::MIN_POSITIVE (pixels)",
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
            r_max: f64::INFINITY,
            rd_max: f64::INFINITY,
        })
    }

    /// The same intrinsics with radial distortion coefficients `k1`, `k2` (finite).
    ///
    /// Also computes the radius `r_max` up to which the distortion is monotone
    /// ([`Intrinsics::max_radius`]).
    pub fn with_distortion(self, k1: f64, k2: f64) -> Result<Self> {
        let k1 = finite("k1", k1)?;
        let k2 = finite("k2", k2)?;
        let r_max = monotone_radius(k1, k2);
        let rd_max = if r_max.is_finite() {
            let s = r_max * r_max;
            r_max * (1.0 + s * (k1 + k2 * s))
        } else {
            f64::INFINITY
        };
        Ok(Intrinsics {
            k1,
            k2,
            r_max,
            rd_max: if rd_max.is_nan() {
                f64::INFINITY
            } else {
                rd_max
            },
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

    /// `r_max`: the normalised radius up to which `r ↦ r (1 + k1 r² + k2 r⁴)` is
    /// increasing, `√s` for the smallest positive root `s` of
    /// `1 + 3 k1 s + 5 k2 s² = 0`; `f64::INFINITY` when there is no such root
    /// (e.g. `k1, k2 ≥ 0`, or no distortion).
    pub fn max_radius(&self) -> f64 {
        self.r_max
    }

    /// `r_max (1 + k1 r_max² + k2 r_max⁴)`: the largest distorted radius the lens
    /// model images, the domain limit of [`Intrinsics::undistort`]
    /// (`f64::INFINITY` when `r_max` is).
    pub fn max_distorted_radius(&self) -> f64 {
        self.rd_max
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

    /// `1 + k1 r² + k2 r⁴` as a function of `r²`.
    fn radial_factor(&self, r2: f64) -> f64 {
        1.0 + r2 * (self.k1 + self.k2 * r2)
    }

    /// Applies radial distortion to normalised coordinates.
    ///
    /// Errors: non-finite input ([`Error::NonFinite`]); a radius `r` beyond
    /// [`Intrinsics::max_radius`], where the distortion folds back
    /// ([`Error::InvalidParameter`] with `r`); a result that overflows
    /// ([`Error::DegenerateGeometry`]).
    pub fn distort(&self, n: Vector2<f64>) -> Result<Vector2<f64>> {
        check_finite("normalised coordinates", n.as_slice())?;
        if self.is_distortion_free() {
            return Ok(n);
        }
        let r2 = n.norm_squared();
        if r2.sqrt() > self.r_max {
            return Err(Error::InvalidParameter {
                name: "normalised radius",
                value: n.x.hypot(n.y),
                reason: "lies beyond the radius r_max (Intrinsics::max_radius) where the radial distortion stops being monotone",
            });
        }
        let d = n * self.radial_factor(r2);
        finite_result(
            "distorted coordinates",
            d.as_slice(),
            "normalised coordinates",
            n.as_slice(),
        )?;
        Ok(d)
    }

    /// Inverts [`Intrinsics::distort`]: the unique `r ∈ [0, r_max]` with
    /// `r (1 + k1 r² + k2 r⁴) = r_d`, by Newton's method safeguarded by bisection on
    /// the bracket `[0, r_max]` (or, when `r_max = ∞`, on a bracket found by doubling).
    ///
    /// Errors: non-finite input ([`Error::NonFinite`]); a distorted radius beyond
    /// [`Intrinsics::max_distorted_radius`], which no point inside the monotone
    /// region is imaged at ([`Error::InvalidParameter`] with the radius); no
    /// convergence ([`Error::NoConvergence`] with the iterations spent).
    pub fn undistort(&self, d: Vector2<f64>) -> Result<Vector2<f64>> {
        self.undistort_with(d, UNDISTORT_MAX_ITERATIONS)
    }

    fn undistort_with(&self, d: Vector2<f64>, max_iterations: usize) -> Result<Vector2<f64>> {
        check_finite("distorted coordinates", d.as_slice())?;
        if self.is_distortion_free() {
            return Ok(d);
        }
        let rd = d.x.hypot(d.y);
        if rd == 0.0 {
            return Ok(d);
        }
        // A few ulps of slack: the image of a point at exactly r_max may round above
        // rd_max; the bracket [0, r_max] then still converges to r_max.
        if !(rd <= self.rd_max * (1.0 + 4.0 * f64::EPSILON)) {
            // Also catches rd = ∞ (hypot overflow) when rd_max is finite.
            return Err(Error::InvalidParameter {
                name: "distorted radius",
                value: rd,
                reason: "lies beyond the largest radius the radial distortion images (Intrinsics::max_distorted_radius)",
            });
        }
        if !rd.is_finite() {
            return Err(Error::DegenerateGeometry {
                reason: format!(
                    "radius of distorted coordinates ({}, {}) overflows",
                    d.x, d.y
                ),
            });
        }
        let distorted = |r: f64| r * self.radial_factor(r * r);
        let mut iterations = 0;
        let mut hi = self.r_max;
        if !hi.is_finite() {
            // r_max = ∞ means k2 > 0, or k2 = 0 and k1 > 0: the map grows without
            // bound, so doubling finds an upper bracket before overflowing.
            hi = rd;
            while distorted(hi) < rd {
                hi *= 2.0;
                iterations += 1;
                if !hi.is_finite() {
                    return Err(Error::NoConvergence {
                        what: "radial undistortion (bracketing)",
                        iterations,
                        residual: rd,
                    });
                }
            }
        }
        let mut lo = 0.0;
        let mut r = rd.min(hi);
        let mut residual = f64::INFINITY;
        let (a1, a2) = (self.k1.abs(), self.k2.abs());
        for _ in 0..max_iterations {
            iterations += 1;
            let r2 = r * r;
            let g = r * self.radial_factor(r2) - rd;
            residual = g.abs();
            // Rounding error of evaluating the polynomial, a few ulps of its terms.
            let tolerance = 4.0 * f64::EPSILON * r * (1.0 + r2 * (a1 + a2 * r2));
            if g.is_finite() && residual <= tolerance {
                return Ok(d * (r / rd));
            }
            if g < 0.0 {
                lo = r;
            } else {
                hi = r;
            }
            if hi - lo <= 2.0 * f64::EPSILON * hi {
                return Ok(d * (0.5 * (lo + hi) / rd));
            }
            let slope = 1.0 + r2 * (3.0 * self.k1 + 5.0 * self.k2 * r2);
            let newton = r - g / slope;
            r = if slope > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
        }
        Err(Error::NoConvergence {
            what: "radial undistortion",
            iterations,
            residual,
        })
    }

    /// Ideal pixel of normalised coordinates (no distortion).
    ///
    /// Errors: non-finite input, or a pixel that overflows.
    pub fn ideal_pixel(&self, n: Vector2<f64>) -> Result<Point2<f64>> {
        check_finite("normalised coordinates", n.as_slice())?;
        let p = Point2::new(self.fx * n.x + self.cx, self.fy * n.y + self.cy);
        finite_result(
            "ideal pixel",
            p.coords.as_slice(),
            "normalised coordinates",
            n.as_slice(),
        )?;
        Ok(p)
    }

    /// Normalised coordinates of an ideal pixel.
    ///
    /// Errors: non-finite input, or coordinates that overflow.
    pub fn normalized_from_ideal(&self, p: Point2<f64>) -> Result<Vector2<f64>> {
        check_pixel(&p)?;
        let n = Vector2::new((p.x - self.cx) / self.fx, (p.y - self.cy) / self.fy);
        finite_result(
            "normalised coordinates",
            n.as_slice(),
            "pixel",
            p.coords.as_slice(),
        )?;
        Ok(n)
    }

    /// Observed pixel of normalised coordinates (with distortion); fails as
    /// [`Intrinsics::distort`] and [`Intrinsics::ideal_pixel`] do.
    pub fn observed_pixel(&self, n: Vector2<f64>) -> Result<Point2<f64>> {
        self.ideal_pixel(self.distort(n)?)
    }

    /// Undistorted normalised coordinates of an observed pixel; fails as
    /// [`Intrinsics::normalized_from_ideal`] and [`Intrinsics::undistort`] do.
    pub fn normalized_from_observed(&self, p: Point2<f64>) -> Result<Vector2<f64>> {
        self.undistort(self.normalized_from_ideal(p)?)
    }

    /// Ideal pixel of an observed one (removes the distortion).
    pub fn ideal_from_observed(&self, p: Point2<f64>) -> Result<Point2<f64>> {
        self.ideal_pixel(self.normalized_from_observed(p)?)
    }
}

/// A calibrated camera: intrinsics, image size and pose.
///
/// Serialised as `{intrinsics, width, height, world_from_camera}`; deserialisation
/// validates through [`Camera::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CameraData", into = "CameraData")]
pub struct Camera {
    intrinsics: Intrinsics,
    width: u32,
    height: u32,
    world_from_camera: Isometry3<f64>,
}

/// Serialised form of a [`Camera`], validated by [`Camera::new`] on load.
#[derive(Serialize, Deserialize)]
struct CameraData {
    intrinsics: Intrinsics,
    width: u32,
    height: u32,
    world_from_camera: Isometry3<f64>,
}

impl TryFrom<CameraData> for Camera {
    type Error = Error;
    fn try_from(d: CameraData) -> Result<Self> {
        Camera::new(d.intrinsics, d.width, d.height, d.world_from_camera)
    }
}

impl From<Camera> for CameraData {
    fn from(c: Camera) -> Self {
        CameraData {
            intrinsics: c.intrinsics,
            width: c.width,
            height: c.height,
            world_from_camera: c.world_from_camera,
        }
    }
}

impl Camera {
    /// Intrinsic parameters.
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Pose: maps camera-frame coordinates to world coordinates (unit quaternion,
    /// checked by [`Camera::new`]).
    pub fn world_from_camera(&self) -> &Isometry3<f64> {
        &self.world_from_camera
    }

    /// A camera; the image must be non-empty and the pose finite, with a rotation
    /// quaternion of unit norm within 1e-9 ([`Error::InvalidParameter`] with the norm).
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
        let q = world_from_camera.rotation.quaternion();
        check_finite(
            "world_from_camera rotation quaternion (i, j, k, w)",
            q.coords.as_slice(),
        )?;
        check_finite(
            "world_from_camera translation",
            world_from_camera.translation.vector.as_slice(),
        )?;
        let norm = q.norm();
        if !((norm - 1.0).abs() <= UNIT_QUATERNION_TOLERANCE) {
            return Err(Error::InvalidParameter {
                name: "world_from_camera rotation quaternion norm",
                value: norm,
                reason: "a rotation quaternion must have unit norm (within 1e-9)",
            });
        }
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
    ///
    /// Errors: non-finite input, or a result that overflows.
    pub fn camera_from_world(&self, p_world: &Point3<f64>) -> Result<Point3<f64>> {
        check_finite("world point", p_world.coords.as_slice())?;
        let p = self.world_from_camera.inverse_transform_point(p_world);
        finite_result(
            "camera-frame point",
            p.coords.as_slice(),
            "world point",
            p_world.coords.as_slice(),
        )?;
        Ok(p)
    }

    /// Normalised coordinates of a world point; it must lie in front (z > 0).
    ///
    /// Errors: non-finite input ([`Error::NonFinite`]); a point with camera-frame
    /// depth z ≤ 0 ([`Error::BehindCamera`]); coordinates that overflow, for a point
    /// almost in the camera plane ([`Error::DegenerateGeometry`]).
    pub fn normalized(&self, p_world: &Point3<f64>) -> Result<Vector2<f64>> {
        let p = self.camera_from_world(p_world)?;
        if !(p.z > 0.0) {
            return Err(Error::BehindCamera { depth: p.z });
        }
        let n = Vector2::new(p.x / p.z, p.y / p.z);
        finite_result(
            "normalised coordinates",
            n.as_slice(),
            "camera-frame point",
            p.coords.as_slice(),
        )?;
        Ok(n)
    }

    /// Observed (distorted) pixel of a world point. Fails as [`Camera::normalized`]
    /// and [`Intrinsics::observed_pixel`] do — in particular for a point outside the
    /// monotone region of the distortion ([`Intrinsics::max_radius`]).
    pub fn project(&self, p_world: &Point3<f64>) -> Result<Point2<f64>> {
        self.intrinsics.observed_pixel(self.normalized(p_world)?)
    }

    /// Ideal (undistorted) pixel of a world point.
    pub fn project_ideal(&self, p_world: &Point3<f64>) -> Result<Point2<f64>> {
        self.intrinsics.ideal_pixel(self.normalized(p_world)?)
    }

    /// Ideal pixel of an observed one (see [`Intrinsics::ideal_from_observed`]).
    pub fn ideal_from_observed(&self, p: Point2<f64>) -> Result<Point2<f64>> {
        self.intrinsics.ideal_from_observed(p)
    }

    /// `true` when an observed pixel lies on the image (pixel centres at integers,
    /// so the image covers `[-0.5, width - 0.5] × [-0.5, height - 0.5]`); `false`
    /// for non-finite coordinates.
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
        let q = self.world_from_camera * Point3::new(n.x * depth_m, n.y * depth_m, depth_m);
        finite_result(
            "back-projected world point",
            q.coords.as_slice(),
            "pixel",
            p.coords.as_slice(),
        )?;
        Ok(q)
    }

    /// The viewing ray of an observed pixel: world origin and unit direction.
    pub fn ray(&self, p: Point2<f64>) -> Result<(Point3<f64>, Unit<Vector3<f64>>)> {
        let n = self.intrinsics.normalized_from_observed(p)?;
        Ok(self.ray_from_normalized(n))
    }

    /// The viewing ray of finite normalised coordinates. `(x, y, 1)` is scaled by
    /// `1 / max(|x|, |y|, 1)` first, so its norm lies in `[1, √3]` and never overflows.
    fn ray_from_normalized(&self, n: Vector2<f64>) -> (Point3<f64>, Unit<Vector3<f64>>) {
        let m = n.x.abs().max(n.y.abs()).max(1.0);
        let d = self.world_from_camera.rotation * Vector3::new(n.x / m, n.y / m, 1.0 / m);
        (self.centre(), Unit::new_normalize(d))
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

/// The two viewing rays of a pair of ideal pixels, in world coordinates.
struct RayPair {
    /// Left normalised coordinates.
    nl: Vector2<f64>,
    /// Right normalised coordinates.
    nr: Vector2<f64>,
    /// Left ray origin and direction.
    ol: Point3<f64>,
    dl: Unit<Vector3<f64>>,
    /// Right ray origin and direction.
    or: Point3<f64>,
    dr: Unit<Vector3<f64>>,
    /// `|dl × dr| = sin θ`.
    sin: f64,
    /// `dl · dr = cos θ`.
    cos: f64,
}

impl StereoRig {
    /// The smallest parallax angle (rad) between the two viewing rays that the
    /// triangulations accept: rays closer than this to parallel (θ < 1e-7) or to
    /// anti-parallel (π - θ < 1e-7) meet at a point at infinity, or nowhere, as far
    /// as `f64` geometry can tell. For a baseline `b` it corresponds to a depth of
    /// about `b / 1e-7` (10⁶ m for b = 10 cm); callers wanting a stricter bound for
    /// noisy pixels can test [`StereoRig::parallax_angle`] themselves.
    pub const MIN_PARALLAX_RAD: f64 = 1e-7;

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
        check_finite("essential matrix", essential.as_slice())?;
        check_finite("fundamental matrix", fundamental.as_slice())?;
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

    /// `true` when the rig is a rectified, distortion-free pair whose image rows
    /// correspond: equal intrinsics, no lens distortion, parallel camera axes
    /// (`right_from_left` rotation below 1e-9 rad) and the right camera's centre on the
    /// left camera's +x axis (its y and z below 1e-9 of the baseline). A world point
    /// then projects to the same row `v` in both images and to columns
    /// `u_L - u_R = f_x b / Z > 0` (its disparity, `Z` its depth in the left camera).
    pub fn is_rectified(&self) -> bool {
        let (kl, kr) = (&self.left.intrinsics, &self.right.intrinsics);
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0);
        let intrinsics = same(kl.fx, kr.fx)
            && same(kl.fy, kr.fy)
            && same(kl.cx, kr.cx)
            && same(kl.cy, kr.cy)
            && kl.is_distortion_free()
            && kr.is_distortion_free();
        let rl = self.right_from_left();
        // The right centre in the left frame.
        let t = rl.inverse().translation.vector;
        let b = t.norm();
        intrinsics
            && rl.rotation.angle() <= 1e-9
            && t.x > 0.0
            && t.y.abs() <= 1e-9 * b
            && t.z.abs() <= 1e-9 * b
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
    ///
    /// Errors: a non-finite pixel; the left epipole (no line), or a line that overflows.
    pub fn epipolar_line_in_right(&self, p_left: &Point2<f64>) -> Result<Vector3<f64>> {
        check_pixel(p_left)?;
        unit_line(self.fundamental * Vector3::new(p_left.x, p_left.y, 1.0))
    }

    /// The epipolar line `Fᵀ p̄_R` in the left image of an ideal right pixel, scaled as
    /// in [`StereoRig::epipolar_line_in_right`].
    pub fn epipolar_line_in_left(&self, p_right: &Point2<f64>) -> Result<Vector3<f64>> {
        check_pixel(p_right)?;
        unit_line(self.fundamental.transpose() * Vector3::new(p_right.x, p_right.y, 1.0))
    }

    /// Distance (pixels) of the ideal right pixel from the epipolar line of the ideal
    /// left pixel: the matching cost of paper 06, Sec. III-B.1. Fails for non-finite
    /// pixels and where [`StereoRig::epipolar_line_in_right`] or [`line_distance`] do.
    pub fn epipolar_distance(&self, p_left: &Point2<f64>, p_right: &Point2<f64>) -> Result<f64> {
        let l = self.epipolar_line_in_right(p_left)?;
        line_distance(&l, p_right)
    }

    /// Ideal pixels `(left, right)` of a world point.
    pub fn project_ideal(&self, p_world: &Point3<f64>) -> Result<(Point2<f64>, Point2<f64>)> {
        Ok((
            self.left.project_ideal(p_world)?,
            self.right.project_ideal(p_world)?,
        ))
    }

    /// The parallax angle θ ∈ [0, π] (rad) between the viewing rays of a pair of
    /// ideal pixels. The triangulations fail when `min(θ, π - θ)` is below
    /// [`StereoRig::MIN_PARALLAX_RAD`].
    pub fn parallax_angle(&self, p_left: &Point2<f64>, p_right: &Point2<f64>) -> Result<f64> {
        let rays = self.viewing_rays(p_left, p_right)?;
        Ok(rays.sin.atan2(rays.cos))
    }

    /// The viewing rays of a pair of ideal pixels (inputs validated), with the sine
    /// and cosine of their angle.
    fn viewing_rays(&self, p_left: &Point2<f64>, p_right: &Point2<f64>) -> Result<RayPair> {
        let nl = self.left.intrinsics.normalized_from_ideal(*p_left)?;
        let nr = self.right.intrinsics.normalized_from_ideal(*p_right)?;
        let (ol, dl) = self.left.ray_from_normalized(nl);
        let (or, dr) = self.right.ray_from_normalized(nr);
        // |dl × dr| is accurate for small angles, where 1 - (dl·dr)² cancels.
        let sin = dl.cross(&dr).norm();
        let cos = dl.dot(&dr);
        Ok(RayPair {
            nl,
            nr,
            ol,
            dl,
            or,
            dr,
            sin,
            cos,
        })
    }

    /// The viewing rays of a pair of ideal pixels, or [`Error::DegenerateGeometry`]
    /// when their parallax is below [`StereoRig::MIN_PARALLAX_RAD`]: the test both
    /// triangulations share.
    fn rays_with_parallax(&self, p_left: &Point2<f64>, p_right: &Point2<f64>) -> Result<RayPair> {
        let rays = self.viewing_rays(p_left, p_right)?;
        let theta = rays.sin.atan2(rays.cos);
        let parallax = theta.min(std::f64::consts::PI - theta);
        if !(parallax >= Self::MIN_PARALLAX_RAD) {
            return Err(Error::DegenerateGeometry {
                reason: format!(
                    "viewing rays of pixels ({}, {}) and ({}, {}) are parallel: parallax {parallax} rad < {} rad (point at infinity)",
                    p_left.x,
                    p_left.y,
                    p_right.x,
                    p_right.y,
                    Self::MIN_PARALLAX_RAD
                ),
            });
        }
        Ok(rays)
    }

    /// Linear (DLT) triangulation of a pair of ideal pixels to a world point.
    ///
    /// Solves `A X = 0` for the homogeneous point by SVD (Hartley & Zisserman,
    /// Sec. 12.2), in normalised coordinates for conditioning. Fails for non-finite
    /// pixels, for rays with less parallax than [`StereoRig::MIN_PARALLAX_RAD`] (a
    /// point at infinity; the same test as [`StereoRig::triangulate_midpoint`]) and
    /// for a point behind either camera.
    pub fn triangulate_dlt(
        &self,
        p_left: &Point2<f64>,
        p_right: &Point2<f64>,
    ) -> Result<Point3<f64>> {
        let rays = self.rays_with_parallax(p_left, p_right)?;
        let pl = self.left.normalized_projection();
        let pr = self.right.normalized_projection();
        let mut a = Matrix4::zeros();
        for (row, (n, p)) in [(rays.nl, &pl), (rays.nr, &pr)].into_iter().enumerate() {
            // Each row has norm ≥ 1 (a unit rotation row minus a multiple of an
            // orthogonal one), so the division is safe.
            let r0 = p.row(2) * n.x - p.row(0);
            let r1 = p.row(2) * n.y - p.row(1);
            a.set_row(2 * row, &(r0 / r0.norm()));
            a.set_row(2 * row + 1, &(r1 / r1.norm()));
        }
        check_finite("DLT system", a.as_slice())?;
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
        finite_result(
            "DLT point",
            p.coords.as_slice(),
            "homogeneous solution",
            &[x[0], x[1], x[2], w],
        )?;
        self.check_in_front(&p)?;
        Ok(p)
    }

    /// Midpoint triangulation: the point halfway between the closest points of the
    /// two viewing rays of a pair of ideal pixels. Fails for non-finite pixels, for
    /// rays with less parallax than [`StereoRig::MIN_PARALLAX_RAD`] (the same test as
    /// [`StereoRig::triangulate_dlt`]) and for a closest point behind either camera.
    pub fn triangulate_midpoint(
        &self,
        p_left: &Point2<f64>,
        p_right: &Point2<f64>,
    ) -> Result<Point3<f64>> {
        let RayPair {
            ol,
            dl,
            or,
            dr,
            sin,
            cos: b,
            ..
        } = self.rays_with_parallax(p_left, p_right)?;
        // Minimise |ol + s dl - (or + t dr)|² over s, t (unit directions: a = c = 1).
        let w0 = ol - or;
        let d = dl.dot(&w0);
        let e = dr.dot(&w0);
        let denom = sin * sin; // 1 - b², without cancellation
        let s = (b * e - d) / denom;
        let t = (e - b * d) / denom;
        finite_result(
            "ray parameters",
            &[s, t],
            "pixels",
            &[p_left.x, p_left.y, p_right.x, p_right.y],
        )?;
        if !(s > 0.0) || !(t > 0.0) {
            return Err(Error::BehindCamera { depth: s.min(t) });
        }
        let pl = ol + dl.into_inner() * s;
        let pr = or + dr.into_inner() * t;
        let p = nalgebra::center(&pl, &pr);
        finite_result("midpoint", p.coords.as_slice(), "ray parameters", &[s, t])?;
        Ok(p)
    }

    fn check_in_front(&self, p: &Point3<f64>) -> Result<()> {
        for cam in [&self.left, &self.right] {
            let z = cam.camera_from_world(p)?.z;
            if !(z > 0.0) {
                return Err(Error::BehindCamera { depth: z });
            }
        }
        Ok(())
    }
}

fn check_pixel(p: &Point2<f64>) -> Result<()> {
    check_finite("pixel", p.coords.as_slice())
}

/// Scales a homogeneous line so that its normal `(a, b)` has unit length.
fn unit_line(l: Vector3<f64>) -> Result<Vector3<f64>> {
    let no_line = || {
        Error::DegenerateGeometry {
        reason: format!(
            "no epipolar line: the pixel is the epipole or the line overflows (line coefficients {}, {}, {})",
            l.x, l.y, l.z
        ),
    }
    };
    // Scale by the largest coefficient first, so that hypot cannot overflow.
    let m = l.amax();
    if !(m.is_finite() && m > 0.0) {
        return Err(no_line());
    }
    let ls = l / m;
    let n = ls.x.hypot(ls.y);
    if !(n > 1e-300) {
        return Err(no_line());
    }
    let u = ls / n;
    if !u.iter().all(|v| v.is_finite()) {
        return Err(no_line());
    }
    Ok(u)
}

/// Unsigned distance of a pixel from a line scaled by [`StereoRig::epipolar_line_in_right`].
///
/// Errors: non-finite line or pixel ([`Error::NonFinite`]), or a distance that
/// overflows ([`Error::DegenerateGeometry`]).
pub fn line_distance(line: &Vector3<f64>, p: &Point2<f64>) -> Result<f64> {
    check_finite("line", line.as_slice())?;
    check_pixel(p)?;
    let d = (line.x * p.x + line.y * p.y + line.z).abs();
    finite_result("line distance", &[d], "pixel", p.coords.as_slice())?;
    Ok(d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Quaternion, Translation3, UnitQuaternion};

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
    fn only_row_aligned_rigs_are_rectified() {
        assert!(parallel_rig().is_rectified());
        let rig = |k_right: Intrinsics, at: Translation3<f64>, rot: UnitQuaternion<f64>| {
            let left = Camera::new(k(), 640, 480, Isometry3::identity()).unwrap();
            let right = Camera::new(k_right, 640, 480, Isometry3::from_parts(at, rot)).unwrap();
            StereoRig::new(left, right).unwrap().is_rectified()
        };
        let (x, id) = (Translation3::new(0.1, 0.0, 0.0), UnitQuaternion::identity());
        assert!(rig(k(), x, id));
        // The right camera on the left's −x side: disparities would be negative.
        assert!(!rig(k(), Translation3::new(-0.1, 0.0, 0.0), id));
        // 1 mm up, or verged by 1 mrad: rows no longer correspond.
        assert!(!rig(k(), Translation3::new(0.1, 0.001, 0.0), id));
        assert!(!rig(
            k(),
            x,
            UnitQuaternion::from_euler_angles(0.0, 1e-3, 0.0)
        ));
        // Another focal length, principal point or any distortion.
        let k2 = Intrinsics::new(501.0, 500.0, 320.0, 240.0).unwrap();
        assert!(!rig(k2, x, id));
        let k3 = Intrinsics::new(500.0, 500.0, 320.0, 241.0).unwrap();
        assert!(!rig(k3, x, id));
        assert!(!rig(k().with_distortion(-0.1, 0.0).unwrap(), x, id));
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
        // Rays (0.05, 0, 1) and (0, 0, 1): parallax atan(0.05).
        assert_relative_eq!(
            rig.parallax_angle(&pl, &pr).unwrap(),
            0.05f64.atan(),
            epsilon = 1e-15
        );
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
        assert!(Intrinsics::new(1e-310, 1.0, 0.0, 0.0).is_err()); // 1/fx overflows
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
        assert!(matches!(
            rig.triangulate_dlt(&Point2::new(300.0, 200.0), &Point2::new(310.0, 200.0)),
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
            let back = ki.undistort(ki.distort(n).unwrap()).unwrap();
            assert_relative_eq!(back, n, epsilon = 1e-12);
            let px = ki.observed_pixel(n).unwrap();
            assert_relative_eq!(ki.normalized_from_observed(px).unwrap(), n, epsilon = 1e-12);
        }
        // Far outside the monotone region of 1 + k1 r² (k1 < 0) there is no inverse.
        let strong = k().with_distortion(-0.5, 0.0).unwrap();
        assert!(strong.undistort(Vector2::new(5.0, 0.0)).is_err());
    }

    #[test]
    fn monotone_radius_by_hand() {
        // 1 + 3 k1 s + 5 k2 s² with (k1, k2) = (-0.5, 0.1): 1 - 1.5 s + 0.5 s² = 0,
        // s ∈ {1, 2}: r_max = 1, r_d max = 1 · (1 - 0.5 + 0.1) = 0.6.
        let ki = k().with_distortion(-0.5, 0.1).unwrap();
        assert_relative_eq!(ki.max_radius(), 1.0, epsilon = 1e-15);
        assert_relative_eq!(ki.max_distorted_radius(), 0.6, epsilon = 1e-15);
        // k2 = 0: 1 - 1.5 s = 0, s = 2/3; r_d max = √(2/3) (1 - 1/3).
        let ki = k().with_distortion(-0.5, 0.0).unwrap();
        assert_relative_eq!(ki.max_radius(), (2.0f64 / 3.0).sqrt(), epsilon = 1e-15);
        assert_relative_eq!(
            ki.max_distorted_radius(),
            (2.0f64 / 3.0).sqrt() * 2.0 / 3.0,
            epsilon = 1e-15
        );
        // k1 = 0, k2 = -0.2: 1 - s² = 0, s = 1.
        let ki = k().with_distortion(0.0, -0.2).unwrap();
        assert_relative_eq!(ki.max_radius(), 1.0, epsilon = 1e-15);
        // k1 > 0, k2 < 0: one positive root, 1 + 0.3 s - s² = 0, s = (0.3 + √4.09) / 2.
        let ki = k().with_distortion(0.1, -0.2).unwrap();
        assert_relative_eq!(
            ki.max_radius(),
            ((0.3 + 4.09f64.sqrt()) / 2.0).sqrt(),
            epsilon = 1e-15
        );
        // Monotone everywhere: k1, k2 ≥ 0; or k1 < 0 with 9 k1² < 20 k2 (no real root).
        for (k1, k2) in [(0.0, 0.0), (0.1, 0.0), (0.1, 0.01), (-0.1, 0.01)] {
            let ki = k().with_distortion(k1, k2).unwrap();
            assert_eq!(ki.max_radius(), f64::INFINITY, "{k1} {k2}");
            assert_eq!(ki.max_distorted_radius(), f64::INFINITY, "{k1} {k2}");
        }
        // Extreme coefficients: b² would overflow; s ≈ -1/(3 k1) = 1/3e200.
        let ki = k().with_distortion(-1e200, 1e100).unwrap();
        assert_relative_eq!(
            ki.max_radius(),
            (1.0 / 3e200f64).sqrt(),
            max_relative = 1e-14
        );
    }

    #[test]
    fn distortion_fold_back_is_an_error() {
        // k1 = -0.5, k2 = 0.1: monotone up to r_max = 1 (monotone_radius_by_hand). The
        // point at x/z = 1.55 would be imaged at r_d = 1.55 (1 - 0.5·2.4025 + 0.1·2.4025²)
        // ≈ 0.583, the same pixel as a point at r ≈ 0.81: it must not project.
        let ki = k().with_distortion(-0.5, 0.1).unwrap();
        let cam = Camera::new(ki, 640, 480, Isometry3::identity()).unwrap();
        match cam.project(&Point3::new(1.55, 0.0, 1.0)) {
            Err(Error::InvalidParameter { value, .. }) => {
                assert_relative_eq!(value, 1.55, epsilon = 1e-15)
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(ki.distort(Vector2::new(0.0, 1.0 + 1e-9)).is_err());
        assert!(ki.observed_pixel(Vector2::new(-1.2, 0.3)).is_err());
        // Inside: projection and back-projection agree, up to the boundary.
        for x in [0.3, 0.9, 0.999, 1.0] {
            let p = Point3::new(x, 0.0, 1.0);
            let px = cam.project(&p).unwrap();
            let back = cam.back_project(px, 1.0).unwrap();
            // Near r_max the map is flat, so the inverse is only ~√ε accurate there.
            let tol = if x < 0.95 { 1e-12 } else { 1e-6 };
            assert_relative_eq!(back, p, epsilon = tol);
        }
        // r_d = 0.583 has three preimages (≈0.81, ≈1.2, ≈1.55); undistort returns the one
        // in [0, r_max].
        let rd = 1.55 * (1.0 - 0.5 * 1.55f64.powi(2) + 0.1 * 1.55f64.powi(4));
        let r = ki.undistort(Vector2::new(rd, 0.0)).unwrap().x;
        assert!(r > 0.0 && r < 1.0, "r = {r}");
        assert_relative_eq!(
            ki.distort(Vector2::new(r, 0.0)).unwrap().x,
            rd,
            epsilon = 1e-15
        );
        // Beyond r_d max = 0.6 only outer roots exist (r > √2): an error naming r_d.
        match ki.undistort(Vector2::new(0.0, 0.7)) {
            Err(Error::InvalidParameter { value, .. }) => {
                assert_relative_eq!(value, 0.7, epsilon = 1e-15)
            }
            other => panic!("unexpected {other:?}"),
        }
        // Just below r_d max, where the derivative vanishes, Newton alone stalls.
        let r = ki.undistort(Vector2::new(0.6 - 1e-13, 0.0)).unwrap().x;
        assert!(r <= 1.0 && (r - 1.0).abs() < 1e-5, "r = {r}");
    }

    #[test]
    fn undistort_inverts_distort_across_coefficients() {
        for (k1, k2) in [
            (-0.5, 0.1),
            (-0.25, 0.08),
            (-0.1, 0.01), // r_max = ∞ but the factor dips below 1: the bracket is doubled
            (0.3, 0.0),
            (0.2, 0.5),
            (0.1, -0.2),
            (0.0, -0.05),
            (-0.02, 0.0),
        ] {
            let ki = k().with_distortion(k1, k2).unwrap();
            let r_top = ki.max_radius().min(4.0);
            for i in 0..=200 {
                let r = r_top * f64::from(i) / 200.0;
                let n = Vector2::new(0.6 * r, -0.8 * r);
                let back = ki.undistort(ki.distort(n).unwrap()).unwrap();
                // Within 1% of r_max the problem is ill-conditioned (f' → 0).
                let tol = if r < 0.99 * ki.max_radius() {
                    1e-12
                } else {
                    1e-6
                };
                assert!(
                    (back - n).norm() <= tol * (1.0 + r),
                    "k = ({k1}, {k2}), r = {r}: {back:?} vs {n:?}"
                );
            }
        }
    }

    #[test]
    fn undistort_reports_the_iterations_spent() {
        // (k1, k2) = (-0.1, 0.01), r_d = 2: f(2) = 1.52 < 2, so one doubling (hi = 4),
        // then the Newton iterations allowed.
        let ki = k().with_distortion(-0.1, 0.01).unwrap();
        match ki.undistort_with(Vector2::new(2.0, 0.0), 2) {
            Err(Error::NoConvergence { iterations, .. }) => assert_eq!(iterations, 3),
            other => panic!("unexpected {other:?}"),
        }
        // (-0.5, 0.1): r_max = 1 brackets the root; no doubling.
        let ki = k().with_distortion(-0.5, 0.1).unwrap();
        match ki.undistort_with(Vector2::new(0.5, 0.0), 1) {
            Err(Error::NoConvergence { iterations, .. }) => assert_eq!(iterations, 1),
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn non_finite_input_and_results_are_errors() {
        let cam = Camera::new(k(), 640, 480, Isometry3::identity()).unwrap();
        // A NaN world point is NonFinite, not "behind the camera".
        for p in [
            Point3::new(f64::NAN, 0.0, 1.0),
            Point3::new(0.0, 0.0, f64::NAN),
            Point3::new(0.0, f64::INFINITY, 1.0),
        ] {
            assert!(
                matches!(cam.project(&p), Err(Error::NonFinite { .. })),
                "{p:?}"
            );
            assert!(matches!(
                cam.project_ideal(&p),
                Err(Error::NonFinite { .. })
            ));
            assert!(matches!(
                cam.camera_from_world(&p),
                Err(Error::NonFinite { .. })
            ));
        }
        // A point almost in the camera plane: r² = 10¹⁶⁰, k2 r⁴ overflows.
        let distorted = Camera::new(
            k().with_distortion(0.1, 0.01).unwrap(),
            640,
            480,
            Isometry3::identity(),
        )
        .unwrap();
        assert!(matches!(
            distorted.project(&Point3::new(1.0, 0.0, 1e-80)),
            Err(Error::DegenerateGeometry { .. })
        ));
        // x/z overflows.
        assert!(matches!(
            cam.project(&Point3::new(1e300, 0.0, 1e-300)),
            Err(Error::DegenerateGeometry { .. })
        ));
        // Ideal pixel overflows (fx x = 5e308).
        assert!(matches!(
            k().ideal_pixel(Vector2::new(1e306, 0.0)),
            Err(Error::DegenerateGeometry { .. })
        ));
        // (u - cx) / fx overflows.
        let far = Intrinsics::new(1.0, 1.0, -1e308, 0.0).unwrap();
        assert!(matches!(
            far.normalized_from_ideal(Point2::new(f64::MAX, 0.0)),
            Err(Error::DegenerateGeometry { .. })
        ));
        // p - t overflows in camera_from_world.
        let shifted = Camera::new(k(), 640, 480, Isometry3::translation(1e308, 0.0, 0.0)).unwrap();
        assert!(matches!(
            shifted.camera_from_world(&Point3::new(-1e308, 0.0, 0.0)),
            Err(Error::DegenerateGeometry { .. })
        ));
        assert!(matches!(
            cam.back_project(Point2::new(f64::NAN, 1.0), 1.0),
            Err(Error::NonFinite { .. })
        ));
        assert!(matches!(
            cam.ray(Point2::new(1.0, f64::NEG_INFINITY)),
            Err(Error::NonFinite { .. })
        ));
        // A ray through a huge (finite) normalised coordinate is still a unit vector.
        let (_, d) = cam.ray(Point2::new(1e307, 0.0)).unwrap();
        assert_relative_eq!(d.norm(), 1.0, epsilon = 1e-15);
        assert!(d.x > 0.999_999);

        let rig = parallel_rig();
        let nan = Point2::new(f64::NAN, 2.0);
        let ok = Point2::new(1.0, 2.0);
        assert!(matches!(
            rig.epipolar_distance(&ok, &nan),
            Err(Error::NonFinite { .. })
        ));
        assert!(matches!(
            rig.epipolar_distance(&nan, &ok),
            Err(Error::NonFinite { .. })
        ));
        assert!(matches!(
            rig.epipolar_line_in_left(&nan),
            Err(Error::NonFinite { .. })
        ));
        let line = rig.epipolar_line_in_right(&ok).unwrap();
        assert!(matches!(
            line_distance(&line, &Point2::new(0.0, f64::INFINITY)),
            Err(Error::NonFinite { .. })
        ));
        // |a u + b v + c| overflows for a pixel near f64::MAX.
        assert!(matches!(
            line_distance(
                &Vector3::new(0.6, 0.8, 0.0),
                &Point2::new(f64::MAX, f64::MAX)
            ),
            Err(Error::DegenerateGeometry { .. })
        ));
        assert!(matches!(
            rig.triangulate_midpoint(&ok, &nan),
            Err(Error::NonFinite { .. })
        ));
    }

    #[test]
    fn both_triangulations_share_the_parallax_test() {
        // Parallel rig, f = 500 px, b = 0.1 m: near the axis, parallax ≈ disparity / f.
        let rig = parallel_rig();
        let pr = Point2::new(320.0, 240.0);
        // 1e-6 px: θ = 2e-9 rad < 1e-7, a point 5·10⁷ m away: both refuse.
        for disparity in [1e-6, 2e-5, 0.0] {
            let pl = Point2::new(320.0 + disparity, 240.0);
            assert!(
                matches!(
                    rig.triangulate_dlt(&pl, &pr),
                    Err(Error::DegenerateGeometry { .. })
                ),
                "DLT at disparity {disparity}"
            );
            assert!(
                matches!(
                    rig.triangulate_midpoint(&pl, &pr),
                    Err(Error::DegenerateGeometry { .. })
                ),
                "midpoint at disparity {disparity}"
            );
        }
        // 2e-4 px: θ = 4e-7 rad, Z = f b / d = 2.5·10⁵ m: both accept, and agree.
        let pl = Point2::new(320.0 + 2e-4, 240.0);
        let dlt = rig.triangulate_dlt(&pl, &pr).unwrap();
        let mid = rig.triangulate_midpoint(&pl, &pr).unwrap();
        assert_relative_eq!(dlt.z, 2.5e5, max_relative = 1e-6);
        assert_relative_eq!(mid.z, 2.5e5, max_relative = 1e-6);
        assert_relative_eq!(
            rig.parallax_angle(&pl, &pr).unwrap(),
            4e-7,
            max_relative = 1e-6
        );
        // Anti-parallel rays (cameras facing each other, pixel on the baseline) too.
        let facing = Camera::new(
            k(),
            640,
            480,
            Isometry3::from_parts(
                Translation3::new(0.0, 0.0, 1.0),
                UnitQuaternion::from_euler_angles(0.0, std::f64::consts::PI, 0.0),
            ),
        )
        .unwrap();
        let left = Camera::new(k(), 640, 480, Isometry3::identity()).unwrap();
        let rig = StereoRig::new(left, facing).unwrap();
        let c = Point2::new(320.0, 240.0);
        assert!(matches!(
            rig.triangulate_dlt(&c, &c),
            Err(Error::DegenerateGeometry { .. })
        ));
        assert!(matches!(
            rig.triangulate_midpoint(&c, &c),
            Err(Error::DegenerateGeometry { .. })
        ));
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
        let depth = cam.camera_from_world(&p).unwrap().z;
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
        // Deserialised distortion gets its monotone radius too.
        let ki: Intrinsics =
            serde_json::from_str(r#"{"fx":1.0,"fy":1.0,"cx":0.0,"cy":0.0,"k1":-0.5,"k2":0.1}"#)
                .unwrap();
        assert_relative_eq!(ki.max_radius(), 1.0, epsilon = 1e-15);
    }

    #[test]
    fn camera_deserialisation_goes_through_new() {
        let cam = Camera::new(k(), 640, 480, Isometry3::identity()).unwrap();
        // The JSON layout is the plain struct's.
        let json = serde_json::to_value(&cam).unwrap();
        let expected = serde_json::json!({
            "intrinsics": {"fx": 500.0, "fy": 500.0, "cx": 320.0, "cy": 240.0, "k1": 0.0, "k2": 0.0},
            "width": 640,
            "height": 480,
            "world_from_camera": {"rotation": [0.0, 0.0, 0.0, 1.0], "translation": [0.0, 0.0, 0.0]},
        });
        assert_eq!(json, expected);
        let back: Camera = serde_json::from_value(json.clone()).unwrap();
        assert_eq!(back, cam);
        // Width 0 and a non-unit quaternion (norm 2) no longer load.
        let mut empty = json.clone();
        empty["width"] = 0.into();
        assert!(serde_json::from_value::<Camera>(empty).is_err());
        let mut scaled = json.clone();
        scaled["world_from_camera"]["rotation"] = serde_json::json!([0.0, 0.0, 0.0, 2.0]);
        let err = serde_json::from_value::<Camera>(scaled).unwrap_err();
        assert!(err.to_string().contains("norm = 2"), "{err}");
        // Nor in a rig.
        let mut rig = serde_json::to_value(parallel_rig()).unwrap();
        rig["right"]["world_from_camera"]["rotation"] = serde_json::json!([0.0, 0.1, 0.0, 1.0]);
        assert!(serde_json::from_value::<StereoRig>(rig).is_err());
    }

    #[test]
    fn camera_new_rejects_non_unit_quaternions() {
        let pose = |q: Quaternion<f64>| {
            Isometry3::from_parts(Translation3::identity(), UnitQuaternion::new_unchecked(q))
        };
        match Camera::new(k(), 640, 480, pose(Quaternion::new(2.0, 0.0, 0.0, 0.0))) {
            Err(Error::InvalidParameter { value, .. }) => assert_eq!(value, 2.0),
            other => panic!("unexpected {other:?}"),
        }
        // 1 + 1e-8 is outside the 1e-9 tolerance, 1 + 1e-10 inside.
        assert!(Camera::new(
            k(),
            640,
            480,
            pose(Quaternion::new(1.0 + 1e-8, 0.0, 0.0, 0.0))
        )
        .is_err());
        assert!(Camera::new(
            k(),
            640,
            480,
            pose(Quaternion::new(1.0 + 1e-10, 0.0, 0.0, 0.0))
        )
        .is_ok());
        assert!(matches!(
            Camera::new(
                k(),
                640,
                480,
                pose(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0))
            ),
            Err(Error::NonFinite { .. })
        ));
    }
}
