//! Step 4 of the pipeline: the robot reaches for the recognised table position with a
//! movement synthesised from a library of its own example movements (paper 01,
//! `splines-lwr`).
//!
//! **The robot** is `humanoid_arm_7dof.urdf` (a human-sized right arm on a fixed
//! trunk), standing at the table's near edge and facing the person
//! ([`RobotParams::world_from_base`]); as in the report's demo (paper 02 Fig. 16: "a
//! virtual robot arm") it is not in the cameras' images.
//!
//! **Example movements** ([`example_movement`]): from the home posture, the palm moves
//! to the grasp point `g` (the table position, [`RobotParams::grasp_height_m`] above
//! the top) along `p(s) = p₀ + (g − p₀) m(s) + ẑ h sin(π s)`, `m` the minimum-jerk
//! profile `10s³ − 15s⁴ + 6s⁵` and `h` [`RobotParams::lift_m`], so the hand arrives from
//! above; duration `T = 0.8 s + |g − p₀| / 0.5 m/s`. Each sample's joints come from
//! position IK of the palm (robot-model, warm-started from the previous sample, so the
//! redundant seventh DOF moves smoothly) at [`RobotParams::sample_rate_hz`].
//!
//! **The library** ([`ReachLibrary`]) holds such examples on a grid of goals over the
//! pointed-at region, each fitted with quintic B-splines on common uniform knots, and
//! synthesises a movement for a new goal by locally linear regression
//! (`splines_lwr::lwr::Method::LocallyLinear`) with its duration from the goal
//! function. The reach error is the distance of the synthesised movement's final palm
//! position (forward kinematics) from the goal's grasp point.

use crate::error::{Error, Result};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use robot_model::{IkParams, IkSolver, IkTarget, Model};
use splines_lwr::bspline::KnotVector;
use splines_lwr::lwr::{Example, Library, LwrParams, Method};

/// The robot's URDF (`datasets/models/humanoid_arm_7dof.urdf`), embedded.
pub const ARM_URDF: &str = include_str!("../../../datasets/models/humanoid_arm_7dof.urdf");

/// Settings of the robot and its example movements.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotParams {
    /// The arm's trunk (`base` link) in the world.
    pub world_from_base: Isometry3<f64>,
    /// Home posture (the arm's 7 joints, rad): every movement starts here.
    pub home: [f64; 7],
    /// Height of the grasp point above the table top (m).
    pub grasp_height_m: f64,
    /// Table top height (m).
    pub table_height_m: f64,
    /// Height of the lift bump of the palm path (m).
    pub lift_m: f64,
    /// Sampling rate of the example movements (Hz).
    pub sample_rate_hz: f64,
}

impl Default for RobotParams {
    /// The trunk at (1.83, 0.43, 0.50) m facing the person (+x), so that the shoulder
    /// is at (1.83, 0.20, 1.00): over the table's near part, 26 cm above its top, level
    /// with the pointed-at region's near edge (x = 1.85…2.15 m) and off its centre line
    /// towards the far side of the right arm (y = −0.25…0.55 m), where every position
    /// of the region and a 5 cm margin beyond its far edge is in reach; home with the
    /// upper arm a little forward and the forearm horizontal; grasp 5 cm above the top
    /// (the middle of a cup); 10 cm lift; 100 Hz.
    fn default() -> Self {
        Self {
            world_from_base: Isometry3::from_parts(
                Translation3::new(1.83, 0.4266, 0.50),
                UnitQuaternion::identity(),
            ),
            home: [0.3, 0.1, 0.0, 1.3, 0.0, 0.0, 0.0],
            grasp_height_m: 0.05,
            table_height_m: 0.74,
            lift_m: 0.10,
            sample_rate_hz: 100.0,
        }
    }
}

/// The arm model, its palm point and an IK solver.
struct Arm {
    model: Model,
    palm_link: usize,
    palm_offset: Vector3<f64>,
    palm: usize,
    solver: IkSolver,
}

impl Arm {
    fn new() -> Result<Self> {
        let model = Model::from_urdf_str(ARM_URDF)?;
        let palm = model.point_index("palm")?;
        let p = model.points().get(palm).ok_or(Error::Model {
            reason: "no palm point".into(),
        })?;
        let (palm_link, palm_offset) = (p.link, p.offset);
        let solver = IkSolver::new(
            &model,
            IkParams {
                max_iterations: 200,
                position_tolerance: 1e-5,
                posture: None,
                ..IkParams::default()
            },
        )?;
        Ok(Self {
            model,
            palm_link,
            palm_offset,
            palm,
            solver,
        })
    }

    /// Palm position (base frame) at `q`.
    fn palm_at(&self, q: &[f64]) -> Result<Point3<f64>> {
        let mut state = self.model.new_state();
        self.model.forward(q, &mut state)?;
        Ok(self.model.point_position(&state, self.palm)?)
    }
}

/// The grasp point of table position `goal = [x, y]` (world, m).
pub fn grasp_point(params: &RobotParams, goal: [f64; 2]) -> Point3<f64> {
    Point3::new(
        goal[0],
        goal[1],
        params.table_height_m + params.grasp_height_m,
    )
}

/// One example movement to table position `goal` (module docs).
///
/// # Errors
/// [`Error::InvalidParameter`] for a non-finite goal or a sample the IK cannot reach
/// (out of the arm's reach); model errors.
pub fn example_movement(params: &RobotParams, goal: [f64; 2]) -> Result<Example> {
    let mut arm = Arm::new()?;
    example_with(&mut arm, params, goal)
}

fn example_with(arm: &mut Arm, params: &RobotParams, goal: [f64; 2]) -> Result<Example> {
    if let Some(&v) = goal.iter().find(|v| !v.is_finite()) {
        return Err(Error::InvalidParameter {
            name: "goal",
            value: v,
            reason: "must be finite",
        });
    }
    let base_from_world = params.world_from_base.inverse();
    let g = base_from_world * grasp_point(params, goal);
    let p0 = arm.palm_at(&params.home)?;
    let duration = 0.8 + (g - p0).norm() / 0.5;
    let n = (duration * params.sample_rate_hz).ceil() as usize + 1;
    let mut q = params.home.to_vec();
    let mut times = Vec::with_capacity(n);
    let mut positions = Vec::with_capacity(n * 7);
    for i in 0..n {
        let s = i as f64 / (n - 1) as f64;
        let m = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
        let target =
            p0 + (g - p0) * m + Vector3::z() * (params.lift_m * (std::f64::consts::PI * s).sin());
        if i > 0 {
            let sol = arm.solver.solve(
                &arm.model,
                &IkTarget::position(arm.palm_link, arm.palm_offset, target),
                &q,
            )?;
            if !sol.converged {
                return Err(Error::InvalidParameter {
                    name: "goal x",
                    value: goal[0],
                    reason: "the arm cannot reach this table position",
                });
            }
            q = sol.q;
        }
        times.push(s * duration);
        positions.extend_from_slice(&q);
    }
    Ok(Example {
        goal: goal.to_vec(),
        times,
        positions,
        velocities: None,
        accelerations: None,
        events: Vec::new(),
    })
}

/// A synthesised reach.
#[derive(Debug, Clone, PartialEq)]
pub struct Reach {
    /// The goal (table position, world, m).
    pub goal: [f64; 2],
    /// Sample times (s) at the requested rate, from 0 to the duration.
    pub times: Vec<f64>,
    /// The arm's joints at each sample (rad).
    pub joints: Vec<[f64; 7]>,
    /// The palm's final position (world, m).
    pub final_palm: Point3<f64>,
    /// Distance of the final palm position from the goal's grasp point (m).
    pub error_m: f64,
}

/// The library of example reaches (module docs).
pub struct ReachLibrary {
    params: RobotParams,
    library: Library,
    arm: Arm,
}

impl std::fmt::Debug for ReachLibrary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReachLibrary")
            .field("params", &self.params)
            .field("examples", &self.library.len())
            .finish()
    }
}

impl ReachLibrary {
    /// Records an example movement to every goal of `goals` and trains the library on
    /// `interior_knots` uniform interior knots (quintic splines).
    ///
    /// # Errors
    /// As [`example_movement`]; library errors (fewer than two goals, coincident
    /// goals).
    pub fn train(params: &RobotParams, goals: &[[f64; 2]], interior_knots: usize) -> Result<Self> {
        let mut arm = Arm::new()?;
        let examples = goals
            .iter()
            .map(|&g| example_with(&mut arm, params, g))
            .collect::<Result<Vec<_>>>()?;
        let interior: Vec<f64> = (1..=interior_knots)
            .map(|k| k as f64 / (interior_knots + 1) as f64)
            .collect();
        let knots = KnotVector::clamped(5, 0.0, 1.0, &interior)?;
        let library = Library::train(&examples, knots, LwrParams::default())?;
        Ok(Self {
            params: params.clone(),
            library,
            arm,
        })
    }

    /// The settings.
    pub fn params(&self) -> &RobotParams {
        &self.params
    }

    /// Number of examples.
    pub fn len(&self) -> usize {
        self.library.len()
    }

    /// Whether the library is empty (never, once trained).
    pub fn is_empty(&self) -> bool {
        self.library.is_empty()
    }

    /// The arm's joint names, in the order of [`Reach::joints`].
    pub fn joint_names(&self) -> Vec<&str> {
        self.arm.model.dof_names()
    }

    /// The palm's position (world, m) at the arm's joints `q`.
    ///
    /// # Errors
    /// Kinematics errors.
    pub fn palm_position(&self, q: &[f64; 7]) -> Result<Point3<f64>> {
        Ok(self.params.world_from_base * self.arm.palm_at(q)?)
    }

    /// Synthesises the reach to `goal`, sampled at `rate_hz`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-positive rate; library errors (a goal
    /// outside the examples' support); kinematics errors.
    pub fn plan(&self, goal: [f64; 2], rate_hz: f64) -> Result<Reach> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(Error::InvalidParameter {
                name: "rate_hz",
                value: rate_hz,
                reason: "must be finite and positive",
            });
        }
        let mut ws = self.library.workspace();
        let synthesis = self.library.query(&goal, Method::LocallyLinear, &mut ws)?;
        let spline = synthesis.retimed()?;
        let duration = synthesis.duration;
        let n = (duration * rate_hz).ceil() as usize + 1;
        let mut times = Vec::with_capacity(n);
        let mut joints = Vec::with_capacity(n);
        let mut q = [0.0; 7];
        for i in 0..n {
            let t = (i as f64 / rate_hz).min(duration);
            spline.eval_into(t, &mut q)?;
            self.arm.model.clamp(&mut q);
            times.push(t);
            joints.push(q);
        }
        let last = joints.last().copied().unwrap_or(self.params.home);
        let final_palm = self.params.world_from_base * self.arm.palm_at(&last)?;
        Ok(Reach {
            goal,
            times,
            joints,
            final_palm,
            error_m: (final_palm - grasp_point(&self.params, goal)).norm(),
        })
    }
}
