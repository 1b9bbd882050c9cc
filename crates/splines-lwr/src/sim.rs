//! The ball-throwing simulator of Ude et al. 2007, Section IV: example throws designed
//! in Cartesian space from the ballistics of eq. (13), mapped to the joints of the 7-DOF
//! arm (`datasets/models/humanoid_arm_7dof.urdf`) by inverse kinematics, and the throw
//! error of a release state. `docs/ude2007-throwing.md` gives the parameters and why
//! they are plausible.
//!
//! **Frames.** The throwing plane uses x = distance, y = height, as the paper does
//! (`CONVENTIONS.md`); a plane point is `[X, Y]` in metres. The arm's base frame (pelvis:
//! x forward, y left, z up) has its origin at [`ThrowSetup::base`] in the plane, and the
//! hand moves in the base frame's vertical plane through the shoulder centre
//! (`y_base = y_shoulder`): plane `(X, Y)` ↔ base `(X − base_X, y_shoulder, Y − base_Y)`.
//!
//! **A throw** (see [`ThrowPlan`]): the palm starts at rest, runs along a straight
//! wind-up segment that leads tangentially into a circle of [`ThrowSetup::radius`] about
//! the shoulder, swings counter-clockwise (backwards-down → forwards-up: an underarm
//! throw) to the release angle, where its velocity is the ballistic release velocity,
//! and decelerates to rest on the same circle. The release angle is where the circle's
//! tangent points along the ballistic velocity, found by fixed-point iteration. The
//! speed along the path is a quintic smoothstep rising from 0 to the release speed and
//! falling back to 0, so the speed peaks at release with zero tangential acceleration.
//!
//! **Joint space** ([`Thrower`]): every sample's palm position is solved by
//! `robot-model`'s damped least-squares IK (position-only, warm-started from the
//! previous sample advanced by its joint velocity, tolerance 1e-7 m; without the IK's
//! own posture term, which stalls just above that tolerance — the refinement below
//! does its job exactly), then refined to the *posture-optimal* configuration
//! `q*(x) = argmin ½ (q − q_p)ᵀ W (q − q_p)  subject to  palm(q) = x`
//! by Newton's method on its KKT conditions. `q*` depends on the palm position only,
//! not on the path the solver took, so all examples share one redundancy resolution and
//! joint trajectories vary smoothly with the goal. Joint velocities are the exact time
//! derivative of `q*(x(t))` by the implicit-function theorem,
//! `[H Jᵀ; J 0] [q̇; λ̇] = [0; ẋ]` with `H = W + Σ_i λ_i ∇²palm_i`, so they satisfy
//! `J q̇ = ẋ` and are consistent with the positions.

use std::path::Path;

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Point3, Vector3};
use rayon::prelude::*;
use robot_model::{Frame, IkParams, IkSolver, IkTarget, Model, State};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Position tolerance of the damped least-squares IK stage (m).
pub const IK_TOLERANCE: f64 = 1e-7;

/// The posture-optimal refinement stops when the palm is this close to its target (m) ...
const KKT_POSITION_TOL: f64 = 1e-12;
/// ... and the KKT stationarity residual `|W (q − q_p) + Jᵀ λ|_∞` is below this.
const KKT_STATIONARITY_TOL: f64 = 1e-10;
/// Newton iterations of the refinement.
const KKT_MAX_ITERATIONS: usize = 30;
/// Largest Newton step per joint (rad); longer steps are scaled down.
const KKT_MAX_STEP: f64 = 0.5;
/// Fixed-point iterations allowed for the release angle.
const RELEASE_MAX_ITERATIONS: usize = 200;
/// Convergence of the release angle (rad).
const RELEASE_ANGLE_TOL: f64 = 1e-13;
/// Most samples one throw may have (guards against absurd setups).
const MAX_SAMPLES: f64 = 1e7;
/// Most goals [`goal_grid`] returns.
const MAX_GRID_POINTS: f64 = 1e8;
/// Tolerance (m) of [`in_reduced_area`] for goals on the reduced area's border.
const AREA_TOL: f64 = 1e-9;

/// Parameters of the throwing experiment (SI units, angles in radians, plane
/// coordinates `[X = distance, Y = height]`). [`Default`] gives the values of
/// `docs/ude2007-throwing.md`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThrowSetup {
    /// Plane position of the arm's base-frame origin (the pelvis), m. Paper: (−0.5, 0.1).
    pub base: [f64; 2],
    /// Lower left corner of the goal (basket) area, m. Paper: (1.2, 0.1).
    pub area_min: [f64; 2],
    /// Upper right corner of the goal area, m. Paper: 4 m × 2 m → (5.2, 2.1).
    pub area_max: [f64; 2],
    /// Angle below the horizontal at which the ball enters the basket, rad. Paper: 60°.
    pub entry_angle: f64,
    /// Radius of the palm's circular swing about the shoulder centre, m.
    pub radius: f64,
    /// Angle of the start of the circular swing, rad, measured counter-clockwise from
    /// the plane's +X axis about the shoulder (−90° = straight down).
    pub wind_up_angle: f64,
    /// Length of the straight wind-up segment that leads tangentially into the circle
    /// at [`ThrowSetup::wind_up_angle`], m (0: the throw starts on the circle).
    pub linear_length: f64,
    /// Arc after the release over which the palm decelerates to rest on the circle, rad.
    pub follow_through_angle: f64,
    /// Sampling rate of the designed trajectories, Hz (paper: a 500 Hz servo rate).
    pub rate_hz: f64,
    /// Gravitational acceleration, m/s² (eq. 13).
    pub g: f64,
}

impl Default for ThrowSetup {
    fn default() -> Self {
        ThrowSetup {
            base: [-0.5, 0.1],
            area_min: [1.2, 0.1],
            area_max: [5.2, 2.1],
            entry_angle: 60f64.to_radians(),
            radius: 0.5,
            wind_up_angle: (-100f64).to_radians(),
            linear_length: 0.10,
            follow_through_angle: 40f64.to_radians(),
            rate_hz: 500.0,
            g: 9.81,
        }
    }
}

fn invalid(name: &'static str, value: f64, reason: &'static str) -> Error {
    Error::InvalidParameter {
        name,
        value,
        reason,
    }
}

fn finite(what: &'static str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite { what, value })
    }
}

fn finite2(what: &'static str, v: [f64; 2]) -> Result<()> {
    finite(what, v[0])?;
    finite(what, v[1])
}

fn positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(name, value, "must be finite and positive"))
    }
}

impl ThrowSetup {
    /// Checks every field: finite values, a non-empty goal area, an entry angle in
    /// (0, π/2), positive radius, follow-through, rate and `g`, a non-negative linear
    /// wind-up length.
    pub fn validate(&self) -> Result<()> {
        finite2("base", self.base)?;
        finite2("area_min", self.area_min)?;
        finite2("area_max", self.area_max)?;
        for k in 0..2 {
            if !(self.area_min[k] < self.area_max[k]) {
                return Err(invalid(
                    "area_max",
                    self.area_max[k],
                    "the goal area needs area_min < area_max in both coordinates",
                ));
            }
        }
        if !(self.entry_angle > 0.0 && self.entry_angle < std::f64::consts::FRAC_PI_2) {
            return Err(invalid(
                "entry_angle",
                self.entry_angle,
                "must lie in (0, π/2) rad",
            ));
        }
        positive("radius", self.radius)?;
        finite("wind_up_angle", self.wind_up_angle)?;
        if !(self.linear_length.is_finite() && self.linear_length >= 0.0) {
            return Err(invalid(
                "linear_length",
                self.linear_length,
                "must be finite and non-negative",
            ));
        }
        positive("follow_through_angle", self.follow_through_angle)?;
        positive("rate_hz", self.rate_hz)?;
        positive("g", self.g)?;
        Ok(())
    }
}

/// Position of the ball `t` seconds after release by eq. (13) (`g` pointing down −Y).
pub fn ball_position(
    release_position: [f64; 2],
    release_velocity: [f64; 2],
    g: f64,
    t: f64,
) -> [f64; 2] {
    [
        release_position[0] + release_velocity[0] * t,
        release_position[1] + release_velocity[1] * t - 0.5 * g * t * t,
    ]
}

/// The release velocity (m/s, plane) with which a ball released at `release_point`
/// flies by eq. (13) through `goal` while descending at [`ThrowSetup::entry_angle`]
/// below the horizontal.
///
/// With `Δx, Δy` from the release point to the goal and `θ` the entry angle, the flight
/// time to the goal is `τ = √(2 (Δy + Δx tan θ) / g)`, and `v_x = Δx / τ`,
/// `v_y = g τ − v_x tan θ` (then the velocity at the goal is `(v_x, −v_x tan θ)`).
///
/// # Errors
/// Non-finite input, an invalid setup (`g`, entry angle), a goal not ahead of the
/// release point (`Δx ≤ 0`) or so far below it that no such parabola exists
/// (`Δy + Δx tan θ ≤ 0`).
pub fn ballistic_release(
    setup: &ThrowSetup,
    release_point: [f64; 2],
    goal: [f64; 2],
) -> Result<[f64; 2]> {
    finite2("release_point", release_point)?;
    finite2("goal", goal)?;
    positive("g", setup.g)?;
    if !(setup.entry_angle > 0.0 && setup.entry_angle < std::f64::consts::FRAC_PI_2) {
        return Err(invalid(
            "entry_angle",
            setup.entry_angle,
            "must lie in (0, π/2) rad",
        ));
    }
    let dx = goal[0] - release_point[0];
    let dy = goal[1] - release_point[1];
    if !(dx > 0.0) {
        return Err(invalid(
            "goal",
            dx,
            "the goal must lie ahead of the release point (Δx > 0)",
        ));
    }
    let tan = setup.entry_angle.tan();
    let height = dy + dx * tan;
    if !(height > 0.0) {
        return Err(invalid(
            "goal",
            height,
            "the goal lies too far below the release point for the entry angle (Δy + Δx tan θ ≤ 0)",
        ));
    }
    let tau = (2.0 * height / setup.g).sqrt();
    let vx = dx / tau;
    let vy = setup.g * tau - vx * tan;
    finite("release velocity", vx)?;
    finite("release velocity", vy)?;
    Ok([vx, vy])
}

/// Replaces an overflowed (infinite or NaN) miss distance by `f64::MAX`.
fn saturate(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        f64::MAX
    }
}

/// The miss distance (m) of a ball released at `release_position` with
/// `release_velocity` (plane coordinates) for the basket at `goal`.
///
/// Definition (see `docs/ude2007-throwing.md`): the ball flies by eq. (13) with
/// `setup.g`. If it crosses the basket's height `y_goal` while descending at some time
/// `t ≥ 0` (the later root of `y(t) = y_goal`), the error is the horizontal distance
/// `|x(t) − x_goal|` at that crossing. Otherwise (its apex lies below the basket, or it
/// is already below it and falling) the error is the smallest Euclidean distance
/// between the basket and the flight path over `t ≥ 0`, found exactly: the critical
/// points of the squared distance (a quartic in `t`) are the roots of a cubic, each
/// bracketed between the cubic's own critical points and bisected to the last bit.
///
/// Never panics. Returns a finite value for every finite input (a miss too large for
/// `f64` saturates at `f64::MAX`; with `g ≤ 0` only the minimum-distance rule applies)
/// and `f64::INFINITY` if any input, including `setup.g`, is NaN or infinite.
pub fn throw_error(
    setup: &ThrowSetup,
    release_position: [f64; 2],
    release_velocity: [f64; 2],
    goal: [f64; 2],
) -> f64 {
    let inputs = [
        release_position[0],
        release_position[1],
        release_velocity[0],
        release_velocity[1],
        goal[0],
        goal[1],
        setup.g,
    ];
    if inputs.iter().any(|v| !v.is_finite()) {
        return f64::INFINITY;
    }
    let g = setup.g;
    let a = release_position[0] - goal[0];
    let b = release_velocity[0];
    let c = release_position[1] - goal[1];
    let d = release_velocity[1];
    if g > 0.0 {
        // y(t) − y_goal = c + d t − g t²/2 = 0; the later root is the descending one.
        let disc = d * d + 2.0 * g * c;
        if disc >= 0.0 && disc.is_finite() {
            let s = disc.sqrt();
            // Larger root (d + s) / g, written without cancellation for d < 0.
            let t = if d >= 0.0 {
                (d + s) / g
            } else {
                2.0 * c / (s - d)
            };
            if t >= 0.0 && t.is_finite() {
                return saturate((a + b * t).abs());
            }
        }
    }
    saturate(min_distance(a, b, c, d, 0.5 * g))
}

/// Smallest `|(a + b t, c + d t − h t²)|` over `t ≥ 0`.
fn min_distance(a: f64, b: f64, c: f64, d: f64, h: f64) -> f64 {
    let dist = |t: f64| (a + b * t).hypot(c + d * t - h * t * t);
    // Half the derivative of the squared distance: a cubic c3 t³ + c2 t² + c1 t + c0.
    let c3 = 2.0 * h * h;
    let c2 = -3.0 * h * d;
    let c1 = b * b + d * d - 2.0 * h * c;
    let c0 = a * b + c * d;
    let mut best = dist(0.0);
    let mut consider = |t: f64| {
        if t >= 0.0 && t.is_finite() {
            let v = dist(t);
            if v < best || best.is_nan() {
                best = v;
            }
        }
    };
    if c3 == 0.0 || !c3.is_normal() {
        // Straight flight (or gravity too weak to represent): linear derivative.
        if c1 > 0.0 {
            consider(-c0 / c1);
        }
        return best;
    }
    let cubic = |t: f64| ((c3 * t + c2) * t + c1) * t + c0;
    // Cauchy's bound: every real root lies in |t| ≤ bound.
    let bound = 1.0 + (c2.abs().max(c1.abs()).max(c0.abs())) / c3;
    if !bound.is_finite() {
        return best;
    }
    // The cubic is monotone between its critical points (roots of 3c3 t² + 2c2 t + c1).
    let mut breaks = vec![0.0, bound];
    let (qa, qb, qc) = (3.0 * c3, 2.0 * c2, c1);
    let qd = qb * qb - 4.0 * qa * qc;
    if qd >= 0.0 {
        let sq = qd.sqrt();
        let q = -0.5 * (qb + if qb >= 0.0 { sq } else { -sq });
        for r in [q / qa, if q != 0.0 { qc / q } else { 0.0 }] {
            if r > 0.0 && r < bound {
                breaks.push(r);
            }
        }
    }
    breaks.sort_by(f64::total_cmp);
    for w in breaks.windows(2) {
        let (mut lo, mut hi) = (w[0], w[1]);
        let (mut plo, phi) = (cubic(lo), cubic(hi));
        if plo == 0.0 {
            consider(lo);
            continue;
        }
        if phi == 0.0 {
            consider(hi);
            continue;
        }
        if plo.signum() == phi.signum() {
            continue;
        }
        // Bisection to adjacent floating-point numbers (≤ ~2100 halvings for any range).
        for _ in 0..2200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            let pm = cubic(mid);
            if pm == 0.0 {
                lo = mid;
                hi = mid;
                break;
            }
            if pm.signum() == plo.signum() {
                lo = mid;
                plo = pm;
            } else {
                hi = mid;
            }
        }
        consider(lo);
        consider(hi);
    }
    best
}

/// Goals on a grid of side `spacing` (m) over the setup's goal area, both edges
/// included: `n_x = round((max_x − min_x) / spacing) + 1` columns (likewise rows),
/// evenly spread from edge to edge (so a spacing that does not divide the area is
/// adjusted to the nearest that does). Row-major with X varying fastest:
/// `[X_0, Y_0], [X_1, Y_0], …`. The paper's grids: 1.0 m → 5 × 3 = 15, 0.5 → 45,
/// 0.25 → 153, 0.025 → 161 × 81 = 13041.
///
/// Returns an empty grid for a spacing that is not finite and positive, for an invalid
/// area, or for a grid of more than 10⁸ points.
pub fn goal_grid(setup: &ThrowSetup, spacing: f64) -> Vec<[f64; 2]> {
    if !(spacing.is_finite() && spacing > 0.0) {
        return Vec::new();
    }
    let (lo, hi) = (setup.area_min, setup.area_max);
    if lo.iter().chain(hi.iter()).any(|v| !v.is_finite()) || !(lo[0] <= hi[0] && lo[1] <= hi[1]) {
        return Vec::new();
    }
    let counts = [
        ((hi[0] - lo[0]) / spacing).round() + 1.0,
        ((hi[1] - lo[1]) / spacing).round() + 1.0,
    ];
    if !(counts[0] * counts[1] <= MAX_GRID_POINTS) {
        return Vec::new();
    }
    // In range and integral by the check above.
    let (nx, ny) = (counts[0] as usize, counts[1] as usize);
    let coord = |k: usize, n: usize, axis: usize| {
        if n <= 1 {
            lo[axis]
        } else if k + 1 == n {
            hi[axis]
        } else {
            lo[axis] + (hi[axis] - lo[axis]) * (k as f64) / ((n - 1) as f64)
        }
    };
    let mut out = Vec::with_capacity(nx * ny);
    for iy in 0..ny {
        for ix in 0..nx {
            out.push([coord(ix, nx, 0), coord(iy, ny, 1)]);
        }
    }
    out
}

/// Whether `goal` lies in the "reduced area": the goal area shrunk by `spacing` (one
/// training-grid side) along every edge, borders included (within 1 nm). `false` for
/// non-finite input.
pub fn in_reduced_area(setup: &ThrowSetup, goal: [f64; 2], spacing: f64) -> bool {
    if !(spacing.is_finite() && goal[0].is_finite() && goal[1].is_finite()) {
        return false;
    }
    (0..2).all(|k| {
        goal[k] >= setup.area_min[k] + spacing - AREA_TOL
            && goal[k] <= setup.area_max[k] - spacing + AREA_TOL
    })
}

/// Quintic smoothstep `s(u) = 6u⁵ − 15u⁴ + 10u³` on [0, 1]: 0 → 1 with zero first
/// and second derivatives at both ends.
fn smoothstep(u: f64) -> f64 {
    u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
}

/// `s'(u) = 30 u² (1 − u)²`.
fn smoothstep_derivative(u: f64) -> f64 {
    let w = u * (1.0 - u);
    30.0 * w * w
}

/// `∫_0^u s = u⁶ − 3u⁵ + 2.5u⁴` (½ at u = 1).
fn smoothstep_integral(u: f64) -> f64 {
    let u2 = u * u;
    u2 * u2 * (2.5 + u * (-3.0 + u))
}

/// Position, velocity and acceleration of the palm in the plane at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PathPoint {
    /// Position (m).
    pub position: [f64; 2],
    /// Velocity (m/s).
    pub velocity: [f64; 2],
    /// Acceleration (m/s²).
    pub acceleration: [f64; 2],
}

/// The designed Cartesian throw for one goal: geometry, timing and the analytic
/// trajectory ([`ThrowPlan::at`]). Angles are measured counter-clockwise from +X about
/// [`ThrowPlan::centre`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThrowPlan {
    /// The basket (m, plane).
    pub goal: [f64; 2],
    /// Centre of the circular swing: the shoulder (m, plane).
    pub centre: [f64; 2],
    /// Swing radius (m).
    pub radius: f64,
    /// Length of the straight wind-up segment (m).
    pub linear_length: f64,
    /// Angle where the straight segment joins the circle (rad).
    pub wind_up_angle: f64,
    /// Angle of the release point (rad): release direction − 90°.
    pub release_angle: f64,
    /// Angle where the palm comes to rest (rad).
    pub end_angle: f64,
    /// Palm position at release (m).
    pub release_position: [f64; 2],
    /// Ballistic release velocity (m/s), [`ballistic_release`] at `release_position`.
    pub release_velocity: [f64; 2],
    /// `|release_velocity|`, the peak speed (m/s).
    pub release_speed: f64,
    /// Path length from the start to the release (m).
    pub release_path_length: f64,
    /// Total path length (m).
    pub path_length: f64,
    /// Release time `t_r = 2 L_r / v_0` (s).
    pub release_time: f64,
    /// Duration `T = t_r + 2 L_f / v_0` (s).
    pub duration: f64,
    /// Fixed-point iterations the release angle took.
    pub release_iterations: usize,
}

impl ThrowPlan {
    /// Designs the throw to `goal` for a swing about `centre` (the shoulder, plane
    /// coordinates).
    ///
    /// # Errors
    /// Invalid setup or non-finite input; a goal that the ballistic design cannot reach
    /// ([`ballistic_release`]); a release angle that does not converge or lies before
    /// the wind-up start.
    pub fn new(setup: &ThrowSetup, centre: [f64; 2], goal: [f64; 2]) -> Result<Self> {
        setup.validate()?;
        finite2("centre", centre)?;
        finite2("goal", goal)?;
        let r = setup.radius;
        let on_circle = |phi: f64| [centre[0] + r * phi.cos(), centre[1] + r * phi.sin()];
        let release_angle_of = |v: [f64; 2]| v[1].atan2(v[0]) - std::f64::consts::FRAC_PI_2;
        // Fixed point φ = α(P(φ)) − 90°, started from the direction seen from the centre.
        let mut phi = release_angle_of(ballistic_release(setup, centre, goal)?);
        let mut iterations = 0;
        loop {
            if iterations >= RELEASE_MAX_ITERATIONS {
                return Err(invalid(
                    "goal",
                    goal[0],
                    "the release angle did not converge (fixed-point iteration)",
                ));
            }
            iterations += 1;
            let next = release_angle_of(ballistic_release(setup, on_circle(phi), goal)?);
            let step = (next - phi).abs();
            phi = next;
            if step <= RELEASE_ANGLE_TOL {
                break;
            }
        }
        let release_position = on_circle(phi);
        let release_velocity = ballistic_release(setup, release_position, goal)?;
        let v0 = release_velocity[0].hypot(release_velocity[1]);
        let arc = phi - setup.wind_up_angle;
        if !(arc > 0.0) {
            return Err(invalid(
                "goal",
                phi,
                "the release angle lies before the wind-up angle (increase the wind-up)",
            ));
        }
        let release_path_length = setup.linear_length + r * arc;
        let follow = r * setup.follow_through_angle;
        let release_time = 2.0 * release_path_length / v0;
        let duration = release_time + 2.0 * follow / v0;
        positive("release_time", release_time)?;
        positive("duration", duration)?;
        if duration * setup.rate_hz > MAX_SAMPLES {
            return Err(invalid(
                "duration",
                duration,
                "the throw would have more than 10^7 samples",
            ));
        }
        Ok(ThrowPlan {
            goal,
            centre,
            radius: r,
            linear_length: setup.linear_length,
            wind_up_angle: setup.wind_up_angle,
            release_angle: phi,
            end_angle: phi + setup.follow_through_angle,
            release_position,
            release_velocity,
            release_speed: v0,
            release_path_length,
            path_length: release_path_length + follow,
            release_time,
            duration,
            release_iterations: iterations,
        })
    }

    /// Position, unit tangent and curvature vector (κ n, m⁻¹) at path length `s`.
    fn path(&self, s: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let (c, r, phi0) = (self.centre, self.radius, self.wind_up_angle);
        if s < self.linear_length {
            let t0 = [-phi0.sin(), phi0.cos()];
            let back = s - self.linear_length; // ≤ 0
            let p0 = [c[0] + r * phi0.cos(), c[1] + r * phi0.sin()];
            ([p0[0] + back * t0[0], p0[1] + back * t0[1]], t0, [0.0, 0.0])
        } else {
            let phi = phi0 + (s - self.linear_length) / r;
            let (sin, cos) = phi.sin_cos();
            (
                [c[0] + r * cos, c[1] + r * sin],
                [-sin, cos],
                [-cos / r, -sin / r],
            )
        }
    }

    /// Path length, speed and tangential acceleration at time `t` (at rest before 0
    /// and after the duration).
    fn arc_length(&self, t: f64) -> (f64, f64, f64) {
        let v0 = self.release_speed;
        let tr = self.release_time;
        let tf = self.duration - tr;
        if t <= 0.0 {
            (0.0, 0.0, 0.0)
        } else if t < tr {
            let u = t / tr;
            (
                v0 * tr * smoothstep_integral(u),
                v0 * smoothstep(u),
                v0 / tr * smoothstep_derivative(u),
            )
        } else if t < self.duration {
            let w = (self.duration - t) / tf;
            (
                self.path_length - v0 * tf * smoothstep_integral(w),
                v0 * smoothstep(w),
                -v0 / tf * smoothstep_derivative(w),
            )
        } else {
            (self.path_length, 0.0, 0.0)
        }
    }

    /// The palm's position, velocity and acceleration at time `t` (s, from the start of
    /// the throw), analytic. Before 0 and after [`ThrowPlan::duration`] the palm is at
    /// rest at the start or end point.
    pub fn at(&self, t: f64) -> PathPoint {
        let (s, sd, sdd) = self.arc_length(t);
        let (p, tan, kappa) = self.path(s);
        PathPoint {
            position: p,
            velocity: [sd * tan[0], sd * tan[1]],
            acceleration: [
                sdd * tan[0] + sd * sd * kappa[0],
                sdd * tan[1] + sd * sd * kappa[1],
            ],
        }
    }

    /// Sample times at `rate_hz`: `0, Δt, 2Δt, …` up to but excluding the duration `T`,
    /// then `T` itself; a regular sample closer than `10⁻⁶ Δt` to `T` is replaced by
    /// `T`. So the last interval is in `(0, Δt]` (T is generally not a multiple of Δt).
    pub fn sample_times(&self, rate_hz: f64) -> Result<Vec<f64>> {
        positive("rate_hz", rate_hz)?;
        let dt = 1.0 / rate_hz;
        let n = (self.duration / dt).ceil();
        if !(n < MAX_SAMPLES) {
            return Err(invalid(
                "rate_hz",
                rate_hz,
                "the throw would have more than 10^7 samples",
            ));
        }
        let mut times = Vec::with_capacity(n as usize + 2);
        let end = self.duration - 1e-6 * dt;
        let mut k = 0usize;
        loop {
            let t = k as f64 * dt;
            if t >= end {
                break;
            }
            times.push(t);
            k += 1;
        }
        times.push(self.duration);
        Ok(times)
    }
}

/// One designed example throw: the palm's Cartesian trajectory in the plane and the
/// arm's joint trajectory, sampled at the setup's rate from 0 to `duration`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExampleThrow {
    /// The basket (m, plane).
    pub goal: [f64; 2],
    /// Duration `T` (s); the last sample is at `T`.
    pub duration: f64,
    /// Release time `t_r` (s), generally between two samples.
    pub release_time: f64,
    /// Sample times (s).
    pub times: Vec<f64>,
    /// Palm position in the plane per sample (m).
    pub cartesian: Vec<[f64; 2]>,
    /// Palm velocity in the plane per sample (m/s).
    pub cartesian_velocity: Vec<[f64; 2]>,
    /// Joint positions, row-major `samples × dof` (rad), in the model's DOF order.
    pub joints: Vec<f64>,
    /// Joint velocities, same layout (rad/s).
    pub joint_velocity: Vec<f64>,
    /// Designed release position (m, plane).
    pub release_position: [f64; 2],
    /// Designed release velocity (m/s, plane).
    pub release_velocity: [f64; 2],
    /// Joint positions at exactly `release_time` (solved there, not interpolated).
    pub release_joints: Vec<f64>,
    /// Joint velocities at exactly `release_time`.
    pub release_joint_velocity: Vec<f64>,
    /// Largest palm position error of the joint trajectory over all samples (m).
    pub ik_residual: f64,
}

fn hermite(t0: f64, t1: f64, t: f64, p0: f64, m0: f64, p1: f64, m1: f64) -> (f64, f64) {
    let h = t1 - t0;
    if !(h > 0.0) {
        return (p1, m1);
    }
    let s = (t - t0) / h;
    let (s2, s3) = (s * s, s * s * s);
    let p = (2.0 * s3 - 3.0 * s2 + 1.0) * p0
        + (s3 - 2.0 * s2 + s) * h * m0
        + (-2.0 * s3 + 3.0 * s2) * p1
        + (s3 - s2) * h * m1;
    let v = ((6.0 * s2 - 6.0 * s) * p0
        + (3.0 * s2 - 4.0 * s + 1.0) * h * m0
        + (-6.0 * s2 + 6.0 * s) * p1
        + (3.0 * s2 - 2.0 * s) * h * m1)
        / h;
    (p, v)
}

impl ExampleThrow {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether there are no samples (never for a designed throw).
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Degrees of freedom of the joint trajectory.
    pub fn dof(&self) -> usize {
        self.joints.len().checked_div(self.len()).unwrap_or(0)
    }

    /// Joint positions of sample `k` (`None` out of range).
    pub fn joints_of(&self, k: usize) -> Option<&[f64]> {
        let n = self.dof();
        let start = k.checked_mul(n)?;
        self.joints.get(start..start.checked_add(n)?)
    }

    /// Joint velocities of sample `k` (`None` out of range).
    pub fn joint_velocity_of(&self, k: usize) -> Option<&[f64]> {
        let n = self.dof();
        let start = k.checked_mul(n)?;
        self.joint_velocity.get(start..start.checked_add(n)?)
    }

    /// Index of the last sample at or before the release time.
    pub fn release_sample(&self) -> usize {
        self.times
            .partition_point(|&t| t <= self.release_time)
            .saturating_sub(1)
    }

    /// The sample interval `[k, k + 1]` holding `t`.
    fn interval(&self, t: f64) -> Result<usize> {
        let (start, end) = match (self.times.first(), self.times.last()) {
            (Some(&a), Some(&b)) if self.times.len() >= 2 => (a, b),
            _ => {
                return Err(Error::Empty {
                    what: "example throw (fewer than two samples)",
                })
            }
        };
        if !(t >= start && t <= end) {
            return Err(Error::OutsideDomain { t, start, end });
        }
        let k = self.times.partition_point(|&s| s <= t).saturating_sub(1);
        Ok(k.min(self.times.len() - 2))
    }

    /// Joint positions and velocities at time `t` by cubic Hermite interpolation of the
    /// samples (positions and velocities): errors O(Δt⁴) and O(Δt³).
    ///
    /// # Errors
    /// `t` outside `[0, duration]`, or fewer than two samples.
    pub fn joints_at(&self, t: f64) -> Result<(Vec<f64>, Vec<f64>)> {
        let k = self.interval(t)?;
        let n = self.dof();
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
        for j in 0..n {
            let (p, v) = hermite(
                t0,
                t1,
                t,
                self.joints[k * n + j],
                self.joint_velocity[k * n + j],
                self.joints[(k + 1) * n + j],
                self.joint_velocity[(k + 1) * n + j],
            );
            q[j] = p;
            qd[j] = v;
        }
        Ok((q, qd))
    }

    /// Palm position and velocity at time `t` by cubic Hermite interpolation of the
    /// Cartesian samples.
    ///
    /// # Errors
    /// As [`ExampleThrow::joints_at`].
    pub fn cartesian_at(&self, t: f64) -> Result<([f64; 2], [f64; 2])> {
        let k = self.interval(t)?;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let (mut p, mut v) = ([0.0; 2], [0.0; 2]);
        for a in 0..2 {
            (p[a], v[a]) = hermite(
                t0,
                t1,
                t,
                self.cartesian[k][a],
                self.cartesian_velocity[k][a],
                self.cartesian[k + 1][a],
                self.cartesian_velocity[k + 1][a],
            );
        }
        Ok((p, v))
    }
}

/// The arm's posture preference used by [`Thrower::new`], by joint name (rad):
/// `shoulder_flex` 0.2, `shoulder_abd` 0.25, `shoulder_rot` 0.3, `elbow_flex` 1.3,
/// `wrist_pron` 0.3, `wrist_flex` 0.2, `wrist_dev` 0 — a relaxed underarm-toss arm,
/// elbow bent about 75° and slightly out from the trunk, forearm a little pronated.
/// Joints the model lacks are skipped; other joints take their neutral value.
pub fn default_posture(model: &Model) -> Vec<f64> {
    let mut q = model.neutral_configuration();
    for (name, value) in [
        ("shoulder_flex", 0.2),
        ("shoulder_abd", 0.25),
        ("shoulder_rot", 0.3),
        ("elbow_flex", 1.3),
        ("wrist_pron", 0.3),
        ("wrist_flex", 0.2),
        ("wrist_dev", 0.0),
    ] {
        if let Ok(k) = model.dof_index(name) {
            q[k] = value;
        }
    }
    model.clamp(&mut q);
    q
}

/// Why the posture-optimal refinement failed.
enum RefineFailure {
    Singular,
    NotConverged { position: f64, stationarity: f64 },
    Robot(robot_model::Error),
}

impl From<robot_model::Error> for RefineFailure {
    fn from(e: robot_model::Error) -> Self {
        RefineFailure::Robot(e)
    }
}

/// Designs example throws for the 7-DOF arm: the Cartesian plan ([`ThrowPlan`]) and
/// the joint trajectory by IK (see the module documentation). Holds the model, the IK
/// solver and work buffers; clone it for another thread.
#[derive(Debug, Clone)]
pub struct Thrower {
    model: Model,
    setup: ThrowSetup,
    palm: usize,
    palm_link: usize,
    palm_offset: Vector3<f64>,
    /// Shoulder centre in the base frame (m).
    shoulder: Vector3<f64>,
    posture: Vec<f64>,
    weights: Vec<f64>,
    solver: IkSolver,
    state: State,
    jac: Matrix6xX<f64>,
    /// Configuration at the (goal-independent) start point of every throw.
    start_q: Vec<f64>,
}

impl Thrower {
    /// A thrower for `model` (which must have the attached points `palm` and
    /// `shoulder`, as `humanoid_arm_7dof.urdf`) with [`default_posture`] and unit joint
    /// weights.
    ///
    /// # Errors
    /// Invalid setup; missing points; a model whose palm chain is not a serial chain of
    /// revolute or prismatic joints without mimics (checked numerically); a start point
    /// the arm cannot reach within its limits.
    pub fn new(model: Model, setup: ThrowSetup) -> Result<Self> {
        let posture = default_posture(&model);
        let weights = vec![1.0; model.dof()];
        Self::with_posture(model, setup, posture, weights)
    }

    /// [`Thrower::new`] for a URDF file.
    ///
    /// # Errors
    /// The file cannot be read or parsed, and as [`Thrower::new`].
    pub fn from_urdf_file(path: impl AsRef<Path>, setup: ThrowSetup) -> Result<Self> {
        Self::new(Model::from_urdf_file(path)?, setup)
    }

    /// A thrower with an explicit posture `q_p` (within the limits) and positive joint
    /// weights `W` of the redundancy resolution `min ½ (q − q_p)ᵀ W (q − q_p)`.
    ///
    /// # Errors
    /// As [`Thrower::new`], and a posture or weights of the wrong length, outside the
    /// limits, or not positive.
    pub fn with_posture(
        model: Model,
        setup: ThrowSetup,
        posture: Vec<f64>,
        weights: Vec<f64>,
    ) -> Result<Self> {
        setup.validate()?;
        model.check_limits(&posture)?;
        if weights.len() != model.dof() {
            return Err(Error::DimensionMismatch {
                what: "joint weights",
                expected: model.dof(),
                got: weights.len(),
            });
        }
        if let Some(w) = weights.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
            return Err(invalid(
                "weights",
                *w,
                "joint weights must be finite and positive",
            ));
        }
        let palm = model.point_index("palm")?;
        let shoulder_point = model.point_index("shoulder")?;
        let (palm_link, palm_offset) = (model.points()[palm].link, model.points()[palm].offset);
        let mut state = model.new_state();
        model.forward(&posture, &mut state)?;
        let shoulder = model.point_position(&state, shoulder_point)?.coords;
        let solver = IkSolver::new(
            &model,
            IkParams {
                max_iterations: 200,
                position_tolerance: IK_TOLERANCE,
                posture: None,
                ..IkParams::default()
            },
        )?;
        let jac = model.new_jacobian();
        let mut thrower = Thrower {
            model,
            setup,
            palm,
            palm_link,
            palm_offset,
            shoulder,
            posture,
            weights,
            solver,
            state,
            jac,
            start_q: Vec::new(),
        };
        thrower.check_hessian()?;
        // Every throw starts at rest at the same point: solve it once.
        let start = {
            let c = thrower.shoulder_plane();
            let s = &thrower.setup;
            let (r, phi0, l) = (s.radius, s.wind_up_angle, s.linear_length);
            [
                c[0] + r * phi0.cos() + l * phi0.sin(),
                c[1] + r * phi0.sin() - l * phi0.cos(),
            ]
        };
        let q0 = thrower.posture.clone();
        let (q, _) = thrower
            .solve_point(start, [0.0, 0.0], &q0)
            .map_err(|e| prefix(e, "the throws' start point"))?;
        thrower.model.check_limits(&q)?;
        thrower.start_q = q;
        Ok(thrower)
    }

    /// The setup.
    pub fn setup(&self) -> &ThrowSetup {
        &self.setup
    }

    /// The arm model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The posture preference `q_p`.
    pub fn posture(&self) -> &[f64] {
        &self.posture
    }

    /// The joint weights `W` of the redundancy resolution.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The configuration at the start point shared by every throw.
    pub fn start_configuration(&self) -> &[f64] {
        &self.start_q
    }

    /// The shoulder centre (the swing's centre) in the plane (m).
    pub fn shoulder_plane(&self) -> [f64; 2] {
        [
            self.setup.base[0] + self.shoulder.x,
            self.setup.base[1] + self.shoulder.z,
        ]
    }

    /// A plane point as a base-frame point in the hand's plane `y = y_shoulder` (m).
    pub fn plane_to_base(&self, p: [f64; 2]) -> [f64; 3] {
        [
            p[0] - self.setup.base[0],
            self.shoulder.y,
            p[1] - self.setup.base[1],
        ]
    }

    /// A base-frame point projected into the plane (its y is dropped).
    pub fn base_to_plane(&self, p: [f64; 3]) -> [f64; 2] {
        [self.setup.base[0] + p[0], self.setup.base[1] + p[2]]
    }

    /// The Cartesian plan of the throw to `goal`.
    ///
    /// # Errors
    /// As [`ThrowPlan::new`].
    pub fn plan(&self, goal: [f64; 2]) -> Result<ThrowPlan> {
        ThrowPlan::new(&self.setup, self.shoulder_plane(), goal)
    }

    /// Designs the example throw to `goal`: the plan sampled at the setup's rate and
    /// its joint trajectory (each sample: IK warm-started from the previous sample's
    /// solution advanced by its velocity, then the posture-optimal refinement), plus the
    /// joint state exactly at the release time. The result depends on the goal only.
    ///
    /// # Errors
    /// As [`Thrower::plan`]; an IK or refinement failure (naming the sample); a sample
    /// outside the joint limits.
    pub fn design(&mut self, goal: [f64; 2]) -> Result<ExampleThrow> {
        let plan = self.plan(goal)?;
        let times = plan.sample_times(self.setup.rate_hz)?;
        let n = self.model.dof();
        let m = times.len();
        let mut cartesian = Vec::with_capacity(m);
        let mut cartesian_velocity = Vec::with_capacity(m);
        let mut joints = Vec::with_capacity(m * n);
        let mut joint_velocity = Vec::with_capacity(m * n);
        let mut q = self.start_q.clone();
        let mut qd = vec![0.0; n];
        let mut guess = vec![0.0; n];
        let mut t_prev = 0.0;
        let mut residual: f64 = 0.0;
        let mut release_guess = None;
        for (k, &t) in times.iter().enumerate() {
            let pp = plan.at(t);
            for j in 0..n {
                guess[j] = q[j] + qd[j] * (t - t_prev);
            }
            let (q_new, qd_new) =
                self.solve_point(pp.position, pp.velocity, &guess)
                    .map_err(|e| {
                        prefix(
                            e,
                            &format!(
                                "throw to goal ({:.4}, {:.4}) m, sample {k} (t = {t:.5} s)",
                                goal[0], goal[1]
                            ),
                        )
                    })?;
            self.model.check_limits(&q_new)?;
            residual = residual.max(self.palm_error(&q_new, pp.position)?);
            q = q_new;
            qd = qd_new;
            t_prev = t;
            if t <= plan.release_time {
                release_guess = Some((t, q.clone(), qd.clone()));
            }
            cartesian.push(pp.position);
            cartesian_velocity.push(pp.velocity);
            joints.extend_from_slice(&q);
            joint_velocity.extend_from_slice(&qd);
        }
        // The release state, solved exactly at t_r from the sample before it.
        let (t0, q0, qd0) = release_guess.ok_or(Error::Empty {
            what: "samples before the release",
        })?;
        for j in 0..n {
            guess[j] = q0[j] + qd0[j] * (plan.release_time - t0);
        }
        let pr = plan.at(plan.release_time);
        let (release_joints, release_joint_velocity) = self
            .solve_point(pr.position, pr.velocity, &guess)
            .map_err(|e| prefix(e, "the release state"))?;
        self.model.check_limits(&release_joints)?;
        Ok(ExampleThrow {
            goal,
            duration: plan.duration,
            release_time: plan.release_time,
            times,
            cartesian,
            cartesian_velocity,
            joints,
            joint_velocity,
            release_position: plan.release_position,
            release_velocity: plan.release_velocity,
            release_joints,
            release_joint_velocity,
            ik_residual: residual,
        })
    }

    /// Designs the throws to many goals in parallel (rayon, one clone of the thrower per
    /// worker); the result, in the order of `goals`, does not depend on the thread count.
    ///
    /// # Errors
    /// The first goal (in order) whose design fails.
    pub fn design_many(&self, goals: &[[f64; 2]]) -> Result<Vec<ExampleThrow>> {
        goals
            .par_iter()
            .map_init(|| self.clone(), |thrower, &goal| thrower.design(goal))
            .collect()
    }

    /// Joint positions and velocities for the plan's palm state at time `t` exactly
    /// (IK from `q_guess`, then the posture-optimal refinement), e.g. at the release time
    /// of a throw designed by [`Thrower::design`].
    ///
    /// # Errors
    /// Wrong `q_guess` length or non-finite input; IK or refinement failure; limits.
    pub fn joint_state_at(
        &mut self,
        plan: &ThrowPlan,
        t: f64,
        q_guess: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        finite("t", t)?;
        let pp = plan.at(t);
        let (q, qd) = self.solve_point(pp.position, pp.velocity, q_guess)?;
        self.model.check_limits(&q)?;
        Ok((q, qd))
    }

    /// Palm position and velocity in the plane for joint positions `q` and velocities
    /// `qdot`, by forward kinematics and the palm Jacobian (the out-of-plane components
    /// are dropped): the release state of an executed joint trajectory.
    ///
    /// # Errors
    /// Wrong lengths or non-finite values.
    pub fn release_state_joint(&self, q: &[f64], qdot: &[f64]) -> Result<([f64; 2], [f64; 2])> {
        if qdot.len() != self.model.dof() {
            return Err(Error::DimensionMismatch {
                what: "joint velocities",
                expected: self.model.dof(),
                got: qdot.len(),
            });
        }
        if let Some(v) = qdot.iter().find(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: "joint velocities",
                value: *v,
            });
        }
        let mut state = self.model.new_state();
        self.model.forward(q, &mut state)?;
        let p = self.model.point_position(&state, self.palm)?;
        let mut jac = self.model.new_jacobian();
        self.model
            .point_jacobian_into(&state, self.palm, Frame::World, &mut jac)?;
        let mut v = Vector3::zeros();
        for (k, qd) in qdot.iter().enumerate() {
            for r in 0..3 {
                v[r] += jac[(r, k)] * qd;
            }
        }
        Ok((self.base_to_plane([p.x, p.y, p.z]), [v.x, v.z]))
    }

    /// Palm position error (m) of `q` for the plane point `x`.
    fn palm_error(&mut self, q: &[f64], x: [f64; 2]) -> Result<f64> {
        self.model.forward(q, &mut self.state)?;
        let p = self.model.point_position(&self.state, self.palm)?;
        let target = Vector3::from(self.plane_to_base(x));
        Ok((p.coords - target).norm())
    }

    /// IK of the palm for plane position `x`, then the posture-optimal refinement and
    /// the joint velocities for plane velocity `xdot`.
    fn solve_point(
        &mut self,
        x: [f64; 2],
        xdot: [f64; 2],
        q_guess: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        finite2("palm position", x)?;
        finite2("palm velocity", xdot)?;
        let target_base = Vector3::from(self.plane_to_base(x));
        let target =
            IkTarget::position(self.palm_link, self.palm_offset, Point3::from(target_base));
        let sol = self.solver.solve(&self.model, &target, q_guess)?;
        if !sol.converged {
            return Err(Error::Singular {
                reason: format!(
                    "IK did not converge: palm error {:.3e} m after {} iterations",
                    sol.position_error, sol.iterations
                ),
            });
        }
        let mut q = sol.q;
        let xd = Vector3::new(xdot[0], 0.0, xdot[1]);
        match self.refine(&target_base, &xd, &mut q) {
            Ok(qd) => Ok((q, qd)),
            Err(RefineFailure::Robot(e)) => Err(e.into()),
            Err(RefineFailure::Singular) => Err(Error::Singular {
                reason: "posture-optimal refinement: singular KKT matrix".to_owned(),
            }),
            Err(RefineFailure::NotConverged {
                position,
                stationarity,
            }) => Err(Error::Singular {
                reason: format!(
                    "posture-optimal refinement did not converge: palm error {position:.3e} m, stationarity {stationarity:.3e}"
                ),
            }),
        }
    }

    /// Fills `self.jac` at `q` and returns the palm position (base frame).
    fn kinematics(&mut self, q: &[f64]) -> Result<Vector3<f64>, robot_model::Error> {
        self.model.forward(q, &mut self.state)?;
        let p = self.model.point_position(&self.state, self.palm)?;
        self.model
            .point_jacobian_into(&self.state, self.palm, Frame::World, &mut self.jac)?;
        Ok(p.coords)
    }

    /// `Σ_i λ_i ∇² palm_i` from `self.jac`: for a serial chain of revolute and prismatic
    /// joints in DOF order, `∂² p / ∂q_j ∂q_k = ω_min(j,k) × v_max(j,k)` (columns of the
    /// geometric Jacobian: `ω` the joint's world axis, 0 for prismatic joints; `v` the
    /// point's linear velocity column).
    fn lambda_hessian(&self, lambda: &Vector3<f64>) -> DMatrix<f64> {
        let n = self.model.dof();
        let v = |k: usize| Vector3::new(self.jac[(0, k)], self.jac[(1, k)], self.jac[(2, k)]);
        let w = |k: usize| Vector3::new(self.jac[(3, k)], self.jac[(4, k)], self.jac[(5, k)]);
        let mut h = DMatrix::zeros(n, n);
        for j in 0..n {
            for k in j..n {
                // (ω_j × v_k) · λ = ω_j · (v_k × λ).
                let val = w(j).dot(&v(k).cross(lambda));
                h[(j, k)] = val;
                h[(k, j)] = val;
            }
        }
        h
    }

    /// Checks [`Thrower::lambda_hessian`] against central differences of `Jᵀ λ` at the
    /// posture (guards against models outside the formula's assumptions).
    fn check_hessian(&mut self) -> Result<()> {
        let lambda = Vector3::new(0.3, -0.7, 0.5);
        let q0 = self.posture.clone();
        self.kinematics(&q0)?;
        let analytic = self.lambda_hessian(&lambda);
        let n = q0.len();
        let h = 1e-6;
        let mut worst: f64 = 0.0;
        let mut q = q0.clone();
        for k in 0..n {
            let mut grad = [vec![0.0; n], vec![0.0; n]];
            for (side, sign) in [(0, 1.0), (1, -1.0)] {
                q.copy_from_slice(&q0);
                q[k] += sign * h;
                self.kinematics(&q)?;
                for (j, g) in grad[side].iter_mut().enumerate() {
                    *g = (0..3).map(|r| self.jac[(r, j)] * lambda[r]).sum();
                }
            }
            for j in 0..n {
                let fd = (grad[0][j] - grad[1][j]) / (2.0 * h);
                worst = worst.max((fd - analytic[(j, k)]).abs());
            }
        }
        if worst > 1e-6 {
            return Err(invalid(
                "model",
                worst,
                "the palm chain must be serial revolute/prismatic joints without mimics (Hessian check failed)",
            ));
        }
        Ok(())
    }

    /// Newton's method on the KKT conditions of `min ½ (q − q_p)ᵀ W (q − q_p)` subject
    /// to `palm(q) = x`, from `q` (in place); returns `q̇` for the palm velocity `xd`.
    fn refine(
        &mut self,
        x: &Vector3<f64>,
        xd: &Vector3<f64>,
        q: &mut [f64],
    ) -> Result<Vec<f64>, RefineFailure> {
        let n = self.model.dof();
        let mut p = self.kinematics(q)?;
        // λ from least squares: J Jᵀ λ = −J W (q − q_p).
        let mut lambda = {
            let mut jjt = Matrix3::zeros();
            let mut rhs = Vector3::zeros();
            for (k, qk) in q.iter().enumerate() {
                let col = Vector3::new(self.jac[(0, k)], self.jac[(1, k)], self.jac[(2, k)]);
                jjt += col * col.transpose();
                rhs -= col * (self.weights[k] * (qk - self.posture[k]));
            }
            jjt.cholesky().ok_or(RefineFailure::Singular)?.solve(&rhs)
        };
        let mut kkt = DMatrix::zeros(n + 3, n + 3);
        let mut rhs = DVector::zeros(n + 3);
        let mut last = (f64::INFINITY, f64::INFINITY);
        for _ in 0..=KKT_MAX_ITERATIONS {
            // Residuals r1 = W (q − q_p) + Jᵀ λ, r2 = p − x.
            let r2 = p - x;
            let mut stationarity: f64 = 0.0;
            for k in 0..n {
                let mut r = self.weights[k] * (q[k] - self.posture[k]);
                for i in 0..3 {
                    r += self.jac[(i, k)] * lambda[i];
                }
                rhs[k] = -r;
                stationarity = stationarity.max(r.abs());
            }
            for i in 0..3 {
                rhs[n + i] = -r2[i];
            }
            let hl = self.lambda_hessian(&lambda);
            for j in 0..n {
                for k in 0..n {
                    kkt[(j, k)] = hl[(j, k)] + if j == k { self.weights[j] } else { 0.0 };
                }
                for i in 0..3 {
                    kkt[(j, n + i)] = self.jac[(i, j)];
                    kkt[(n + i, j)] = self.jac[(i, j)];
                }
            }
            for i in 0..3 {
                for l in 0..3 {
                    kkt[(n + i, n + l)] = 0.0;
                }
            }
            let lu = kkt.clone().lu();
            let position = r2.norm();
            last = (position, stationarity);
            if position <= KKT_POSITION_TOL && stationarity <= KKT_STATIONARITY_TOL {
                // Implicit-function theorem: [H Jᵀ; J 0] [q̇; λ̇] = [0; ẋ].
                let mut b = DVector::zeros(n + 3);
                for i in 0..3 {
                    b[n + i] = xd[i];
                }
                let sol = lu.solve(&b).ok_or(RefineFailure::Singular)?;
                let qd: Vec<f64> = (0..n).map(|k| sol[k]).collect();
                if qd.iter().any(|v| !v.is_finite()) {
                    return Err(RefineFailure::Singular);
                }
                return Ok(qd);
            }
            let step = lu.solve(&rhs).ok_or(RefineFailure::Singular)?;
            let biggest = (0..n).map(|k| step[k].abs()).fold(0.0, f64::max);
            if !biggest.is_finite() {
                return Err(RefineFailure::Singular);
            }
            let scale = if biggest > KKT_MAX_STEP {
                KKT_MAX_STEP / biggest
            } else {
                1.0
            };
            for k in 0..n {
                q[k] += scale * step[k];
            }
            for i in 0..3 {
                lambda[i] += scale * step[n + i];
            }
            p = self.kinematics(q)?;
        }
        Err(RefineFailure::NotConverged {
            position: last.0,
            stationarity: last.1,
        })
    }
}

/// Puts `context` in front of an error's description (IK and refinement failures).
fn prefix(e: Error, context: &str) -> Error {
    match e {
        Error::Singular { reason } => Error::Singular {
            reason: format!("{context}: {reason}"),
        },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothstep_pieces_agree() {
        // Hand-checked values: s(½) = ½, ∫_0^1 s = ½, s'(½) = 30/16.
        assert!((smoothstep(0.5) - 0.5).abs() < 1e-15);
        assert!((smoothstep_integral(1.0) - 0.5).abs() < 1e-15);
        assert!((smoothstep_derivative(0.5) - 30.0 / 16.0).abs() < 1e-15);
        let h = 1e-6;
        for u in [0.1, 0.37, 0.8] {
            let fd = (smoothstep_integral(u + h) - smoothstep_integral(u - h)) / (2.0 * h);
            assert!((fd - smoothstep(u)).abs() < 1e-8);
            let fd = (smoothstep(u + h) - smoothstep(u - h)) / (2.0 * h);
            assert!((fd - smoothstep_derivative(u)).abs() < 1e-8);
        }
    }

    #[test]
    fn min_distance_of_a_straight_line() {
        // Ball from (−1, 1) moving (1, 0), no gravity: closest to the origin at t = 1.
        assert!((min_distance(-1.0, 1.0, 1.0, 0.0, 0.0) - 1.0).abs() < 1e-15);
    }
}
