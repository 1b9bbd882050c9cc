//! The paper's evaluation protocol (Ude et al. 2007, Sec. IV), called by
//! `cargo xtask eval ude2007`.
//!
//! 1. Example throws are designed for the basket positions of the 1.0, 0.5 and 0.25 m
//!    training grids (15 / 45 / 153 examples) by [`crate::sim`], in the Cartesian
//!    throwing plane and, through IK on the 7-DOF arm, in joint space.
//! 2. Per space and grid, common knots are extracted (Sec. III-A) with a tolerance taken
//!    from a measured error budget: the largest tolerance from a ladder for which every
//!    training example, represented by its own spline on those knots and thrown, misses
//!    by at most [`REPRESENTATION_BUDGET_M`] (training data only).
//! 3. Libraries are trained with positions and velocities (Tab. I) and with positions
//!    only (Tab. II); each test goal of the 2.5 cm grid (161 × 81 = 13041; `--quick`:
//!    10 cm, 41 × 21) is synthesized by eq. 6 (the paper) and by locally linear
//!    regression, re-timed by the fitted duration and release-time functions, executed
//!    (joint space: FK of the synthesized joints and the palm Jacobian) and thrown by
//!    eq. 13; the miss distance is [`crate::sim::throw_error`].
//! 4. Averages and maxima over the full and the reduced area (one training-grid side in
//!    from the border), the eq. 5 baseline, and the 1-D "robot" line experiment.

use crate::bspline::KnotVector;
use crate::error::{Error, Result};
use crate::knots::{common_knots, fit_example, KnotParams, NormalizedExample};
use crate::lwr::{Example, Library, LwrParams, Method};
use crate::sim::{goal_grid, in_reduced_area, throw_error, ExampleThrow, ThrowSetup, Thrower};
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// The shipped arm model (`datasets/models/humanoid_arm_7dof.urdf`), embedded so the
/// evaluation runs from any directory.
pub const ARM_URDF: &str = include_str!("../../../datasets/models/humanoid_arm_7dof.urdf");

/// A training example's own spline may cost at most this much miss distance (m): the
/// representation's share of the error budget (the target is ≤ 1 cm on average).
pub const REPRESENTATION_BUDGET_M: f64 = 1e-3;

/// Knot tolerances tried, from coarse to fine, in the units of each space (m or rad).
pub const TOLERANCE_LADDER: [f64; 6] = [1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6];

/// Which data a library is trained on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Space {
    /// Joint angles of the 7-DOF arm.
    Joint,
    /// Palm position in the throwing plane.
    Cartesian,
}

impl Space {
    /// Short name used in metric ids.
    pub fn id(self) -> &'static str {
        match self {
            Space::Joint => "joint",
            Space::Cartesian => "cart",
        }
    }
}

/// Evaluation settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalConfig {
    /// Training grid spacings (m).
    pub grids: Vec<f64>,
    /// Test grid spacing (m).
    pub test_spacing: f64,
    /// Weight of the velocity rows for Tab. I.
    pub velocity_weight: f64,
}

impl EvalConfig {
    /// The paper's protocol (`quick = false`) or a small one for CI.
    pub fn new(quick: bool) -> Self {
        EvalConfig {
            grids: vec![1.0, 0.5, 0.25],
            test_spacing: if quick { 0.1 } else { 0.025 },
            velocity_weight: 1.0,
        }
    }
}

/// Average and maximum miss distance over a set of throws (cm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cell {
    /// Mean miss (cm).
    pub avg_cm: f64,
    /// Largest miss (cm).
    pub max_cm: f64,
    /// Number of throws.
    pub n: usize,
}

fn cell(errors: impl Iterator<Item = f64>) -> Cell {
    let (mut sum, mut max, mut n) = (0.0, 0.0f64, 0);
    for e in errors {
        sum += e;
        max = max.max(e);
        n += 1;
    }
    Cell {
        avg_cm: if n > 0 {
            100.0 * sum / n as f64
        } else {
            f64::NAN
        },
        max_cm: 100.0 * max,
        n,
    }
}

/// One evaluated condition: space × grid × table × method.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Condition {
    /// Training space.
    pub space: Space,
    /// Training grid spacing (m).
    pub grid: f64,
    /// 1: positions and velocities; 2: positions only.
    pub table: u8,
    /// Synthesis method.
    pub method: Method,
    /// Full training area.
    pub full: Cell,
    /// Reduced area.
    pub reduced: Cell,
}

/// A curve: `(x, y)` points.
pub type Curve = Vec<(f64, f64)>;

/// Curves labelled by a goal coordinate (speed profiles by basket distance).
pub type LabelledCurves = Vec<(f64, Curve)>;

/// Fig. 4 data per basket height: the fitted curve and the examples' points.
pub type TimingCurves = Vec<(f64, Curve, Curve)>;

/// Everything the evaluation measured; `xtask` turns it into the report.
#[derive(Debug, Clone, Serialize)]
pub struct EvalOutput {
    /// All evaluated conditions.
    pub conditions: Vec<Condition>,
    /// Eq. 5 baseline, Cartesian space, 0.5 m grid, Tab. II data.
    pub eq5_cart_g50: Condition,
    /// The 1-D line experiment (joint space, 5 examples, tests 1.40 … 2.10 m).
    pub robot_line: Cell,
    /// Mean time of one eq. 6 query (weights, solve, timing functions; no FK) with 45
    /// examples in joint space, sequential on one thread (µs).
    pub query_us_45ex: f64,
    /// The same for the locally linear query (µs).
    pub query_loclin_us_45ex: f64,
    /// How the knots of each (space, grid) were chosen.
    pub knots: Vec<KnotRecord>,
    /// Fig. 3: errors (m) over the test grid, joint space, 0.5 m grid, Tab. I, eq. 6,
    /// row-major over `fig3_ys` × `fig3_xs`.
    pub fig3: Vec<f64>,
    /// Fig. 3 x coordinates.
    pub fig3_xs: Vec<f64>,
    /// Fig. 3 y coordinates.
    pub fig3_ys: Vec<f64>,
    /// Fig. 2: palm speed profiles (t, |v|) of the examples on the 0.5 m grid's middle
    /// row, by basket distance.
    pub fig2: LabelledCurves,
    /// Fig. 6: synthesized palm speed profiles (joint space, 0.5 m grid, eq. 6) for
    /// baskets at 1.40, 1.45, …, 2.10 m on the same row.
    pub fig6: LabelledCurves,
    /// Fig. 4: release times (s) of the fitted release-time function along x for three
    /// heights, and the examples' release times, 0.5 m grid.
    pub fig4: TimingCurves,
    /// Wall time (s).
    pub eval_s: f64,
    /// Settings.
    pub config: EvalConfig,
}

/// A designed throw in normalised time, for knot extraction in `space`.
pub fn normalized(ex: &ExampleThrow, space: Space) -> NormalizedExample {
    NormalizedExample {
        s: ex.times.iter().map(|t| t / ex.duration).collect(),
        points: match space {
            Space::Joint => ex.joints.clone(),
            Space::Cartesian => ex.cartesian.iter().flatten().copied().collect(),
        },
    }
}

/// A designed throw as a library example in `space` (positions, velocities, and the
/// release as event 0).
pub fn library_example(ex: &ExampleThrow, space: Space) -> Example {
    let (positions, velocities) = match space {
        Space::Joint => (ex.joints.clone(), ex.joint_velocity.clone()),
        Space::Cartesian => (
            ex.cartesian.iter().flatten().copied().collect(),
            ex.cartesian_velocity.iter().flatten().copied().collect(),
        ),
    };
    Example {
        goal: ex.goal.to_vec(),
        times: ex.times.clone(),
        positions,
        velocities: Some(velocities),
        accelerations: None,
        events: vec![ex.release_time],
    }
}

fn dim(space: Space) -> usize {
    match space {
        Space::Joint => 7,
        Space::Cartesian => 2,
    }
}

/// Release state `(position, velocity)` in the plane of a spline movement at time
/// `t_release`, for either space.
fn release_state(
    thrower: &Thrower,
    space: Space,
    spline: &crate::bspline::BSpline,
    duration: f64,
    t_release: f64,
    buf: &mut [f64],
) -> Result<([f64; 2], [f64; 2])> {
    let d = dim(space);
    let s = (t_release / duration).clamp(0.0, 1.0);
    let (p, v) = buf.split_at_mut(d);
    spline.eval_into(s, p)?;
    spline.derivative_into(s, 1, &mut v[..d])?;
    for x in v[..d].iter_mut() {
        *x /= duration;
    }
    match space {
        Space::Cartesian => Ok(([p[0], p[1]], [v[0], v[1]])),
        Space::Joint => thrower.release_state_joint(p, &v[..d]),
    }
}

/// How the common knots of one space and grid were chosen.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KnotRecord {
    /// Training space.
    pub space: Space,
    /// Training grid spacing (m).
    pub grid: f64,
    /// The ladder tolerance used (rad or m).
    pub tolerance: f64,
    /// Whether the knot extraction reached it (otherwise `max_interior` stopped it).
    pub reached_tolerance: bool,
    /// The largest representation error at the end of the extraction (rad or m).
    pub max_error: f64,
    /// Interior knots.
    pub interior_knots: usize,
    /// Largest miss of a training example thrown from its own spline on these knots (m).
    pub self_miss_m: f64,
    /// Whether that miss is within [`REPRESENTATION_BUDGET_M`] (otherwise the finest
    /// ladder step was used).
    pub within_budget: bool,
}

/// Knots for one space and grid, with the tolerance from the error budget: the first
/// (coarsest) ladder step whose self-reproduction miss is within the budget, or the
/// finest step when none is (reported as such).
fn knots_with_budget(
    thrower: &Thrower,
    setup: &ThrowSetup,
    examples: &[ExampleThrow],
    space: Space,
    grid: f64,
) -> Result<(KnotVector, KnotRecord)> {
    let data: Vec<NormalizedExample> = examples.iter().map(|e| normalized(e, space)).collect();
    let mut last = None;
    for &tolerance in &TOLERANCE_LADDER {
        let params = KnotParams {
            tolerance,
            ..KnotParams::default()
        };
        let result = common_knots(&data, dim(space), &params)?;
        // Self-reproduction: each example's own spline on these knots, thrown.
        let worst = examples
            .par_iter()
            .zip(&data)
            .map(|(ex, nd)| {
                let spline = fit_example(&result.knots, nd, dim(space))?;
                let mut buf = vec![0.0; 2 * dim(space)];
                let (p, v) = release_state(
                    thrower,
                    space,
                    &spline,
                    ex.duration,
                    ex.release_time,
                    &mut buf,
                )?;
                Ok(throw_error(setup, p, v, ex.goal))
            })
            .collect::<Result<Vec<f64>>>()?
            .into_iter()
            .fold(0.0, f64::max);
        let record = KnotRecord {
            space,
            grid,
            tolerance,
            reached_tolerance: result.reached_tolerance,
            max_error: result.max_error.last().copied().unwrap_or(f64::NAN),
            interior_knots: result.knots.interior().len(),
            self_miss_m: worst,
            within_budget: worst <= REPRESENTATION_BUDGET_M,
        };
        let done = record.within_budget;
        last = Some((result.knots, record));
        if done {
            break;
        }
    }
    last.ok_or(Error::Empty {
        what: "tolerance ladder",
    })
}

/// Runs the whole protocol.
pub fn run(config: &EvalConfig) -> Result<EvalOutput> {
    let start = Instant::now();
    let setup = ThrowSetup::default();
    let model = robot_model::Model::from_urdf_str(ARM_URDF)?;
    let thrower = Thrower::new(model, setup.clone())?;
    let finest = config.grids.iter().copied().fold(f64::INFINITY, f64::min);
    // Every coarser grid's goals are points of the finest grid: design those once.
    let all_goals = goal_grid(&setup, finest);
    let designed: Vec<ExampleThrow> = thrower.design_many(&all_goals)?;
    let pick = |spacing: f64| -> Result<Vec<ExampleThrow>> {
        let goals = goal_grid(&setup, spacing);
        let picked: Vec<ExampleThrow> = designed
            .iter()
            .filter(|e| {
                goals
                    .iter()
                    .any(|g| (g[0] - e.goal[0]).abs() < 1e-9 && (g[1] - e.goal[1]).abs() < 1e-9)
            })
            .cloned()
            .collect();
        if picked.len() != goals.len() {
            return Err(Error::DimensionMismatch {
                what: "training grid (must be a subset of the finest grid)",
                expected: goals.len(),
                got: picked.len(),
            });
        }
        Ok(picked)
    };
    let tests = goal_grid(&setup, config.test_spacing);

    let mut conditions = Vec::new();
    let mut knots_record = Vec::new();
    let mut eq5 = None;
    let mut fig3 = Vec::new();
    let mut fig6 = Vec::new();
    let mut query_us = (f64::NAN, f64::NAN);
    for space in [Space::Joint, Space::Cartesian] {
        for &grid in &config.grids {
            let examples = pick(grid)?;
            let (knots, record) = knots_with_budget(&thrower, &setup, &examples, space, grid)?;
            knots_record.push(record);
            let lib_examples: Vec<Example> =
                examples.iter().map(|e| library_example(e, space)).collect();
            for table in [1u8, 2] {
                let params = LwrParams {
                    velocity_weight: (table == 1).then_some(config.velocity_weight),
                    ..LwrParams::default()
                };
                let library = Library::train(&lib_examples, knots.clone(), params)?;
                let mut methods = vec![Method::LocallyConstant, Method::LocallyLinear];
                if space == Space::Cartesian && table == 2 && (grid - 0.5).abs() < 1e-9 {
                    methods.push(Method::Blend);
                }
                if space == Space::Joint && table == 2 && (grid - 0.5).abs() < 1e-9 {
                    query_us = (
                        time_queries(&library, Method::LocallyConstant, &tests)?,
                        time_queries(&library, Method::LocallyLinear, &tests)?,
                    );
                }
                for method in methods {
                    let errors = evaluate(&thrower, &setup, &library, space, method, &tests)?;
                    if space == Space::Joint
                        && table == 1
                        && method == Method::LocallyConstant
                        && (grid - 0.5).abs() < 1e-9
                    {
                        fig3 = errors.clone();
                        fig6 = speed_profiles(&library, space, &thrower, method)?;
                    }
                    let c = Condition {
                        space,
                        grid,
                        table,
                        method,
                        full: cell(errors.iter().copied()),
                        reduced: cell(
                            tests
                                .iter()
                                .zip(&errors)
                                .filter(|(g, _)| in_reduced_area(&setup, **g, grid))
                                .map(|(_, e)| *e),
                        ),
                    };
                    if method == Method::Blend {
                        eq5 = Some(c);
                    } else {
                        conditions.push(c);
                    }
                }
            }
        }
    }
    let robot_line = robot_line(&thrower, &setup)?;
    let fig2 = pick(0.5)?
        .iter()
        .filter(|e| (e.goal[1] - 1.1).abs() < 1e-9)
        .map(|e| {
            let profile = e
                .times
                .iter()
                .zip(&e.cartesian_velocity)
                .step_by(5)
                .map(|(t, v)| (*t, v[0].hypot(v[1])))
                .collect();
            (e.goal[0], profile)
        })
        .collect();
    let fig4 = timing_figure(&pick(0.5)?, Space::Joint)?;
    let (xs, ys) = grid_axes(&tests);
    Ok(EvalOutput {
        conditions,
        eq5_cart_g50: eq5.ok_or(Error::Empty {
            what: "eq. 5 baseline condition (needs the 0.5 m grid)",
        })?,
        robot_line,
        query_us_45ex: query_us.0,
        query_loclin_us_45ex: query_us.1,
        knots: knots_record,
        fig3,
        fig3_xs: xs,
        fig3_ys: ys,
        fig2,
        fig6,
        fig4,
        eval_s: start.elapsed().as_secs_f64(),
        config: config.clone(),
    })
}

/// Sorted distinct x and y coordinates of a grid listed x-major or y-major.
fn grid_axes(goals: &[[f64; 2]]) -> (Vec<f64>, Vec<f64>) {
    let mut xs: Vec<f64> = goals.iter().map(|g| g[0]).collect();
    let mut ys: Vec<f64> = goals.iter().map(|g| g[1]).collect();
    for v in [&mut xs, &mut ys] {
        v.sort_by(f64::total_cmp);
        v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    }
    (xs, ys)
}

/// Mean wall time (µs) of sequential queries on this thread over (up to 2000 of) the
/// test goals.
fn time_queries(library: &Library, method: Method, tests: &[[f64; 2]]) -> Result<f64> {
    let mut ws = library.workspace();
    let goals = &tests[..tests.len().min(2000)];
    let t0 = Instant::now();
    for g in goals {
        std::hint::black_box(library.query(g, method, &mut ws)?);
    }
    Ok(1e6 * t0.elapsed().as_secs_f64() / goals.len().max(1) as f64)
}

/// Miss distance (m) of each test goal's synthesized throw.
fn evaluate(
    thrower: &Thrower,
    setup: &ThrowSetup,
    library: &Library,
    space: Space,
    method: Method,
    tests: &[[f64; 2]],
) -> Result<Vec<f64>> {
    tests
        .par_iter()
        .map_init(
            || (library.workspace(), vec![0.0; 2 * dim(space)]),
            |(ws, buf), goal| {
                let syn = library.query(goal, method, ws)?;
                let t_release = syn.events.first().copied().ok_or(Error::Empty {
                    what: "release-time function",
                })?;
                let (p, v) =
                    release_state(thrower, space, &syn.spline, syn.duration, t_release, buf)?;
                Ok(throw_error(setup, p, v, *goal))
            },
        )
        .collect()
}

/// Synthesized palm speed profiles for baskets at 1.40 … 2.10 m (Fig. 6).
fn speed_profiles(
    library: &Library,
    space: Space,
    thrower: &Thrower,
    method: Method,
) -> Result<LabelledCurves> {
    let mut ws = library.workspace();
    let mut out = Vec::new();
    for k in 0..15 {
        let x = 1.40 + 0.05 * k as f64;
        let syn = library.query(&[x, 1.1], method, &mut ws)?;
        let mut buf = vec![0.0; 2 * dim(space)];
        let mut profile = Vec::new();
        for j in 0..=100 {
            let t = syn.duration * j as f64 / 100.0;
            let (_, v) = release_state(thrower, space, &syn.spline, syn.duration, t, &mut buf)?;
            profile.push((t, v[0].hypot(v[1])));
        }
        out.push((x, profile));
    }
    Ok(out)
}

/// The fitted release-time function along x at three heights, with the examples'
/// release times (Fig. 4).
fn timing_figure(examples: &[ExampleThrow], space: Space) -> Result<TimingCurves> {
    let lib_examples: Vec<Example> = examples.iter().map(|e| library_example(e, space)).collect();
    let knots = KnotVector::clamped(5, 0.0, 1.0, &[])?;
    let library = Library::train(&lib_examples, knots, LwrParams::default())?;
    let release = library.event_functions().first().ok_or(Error::Empty {
        what: "release-time function",
    })?;
    let mut out = Vec::new();
    for y in [0.1, 1.1, 2.1] {
        let curve = (0..=80)
            .map(|k| {
                let x = 1.2 + 0.05 * k as f64;
                release.eval(&[x, y]).map(|t| (x, t))
            })
            .collect::<Result<Vec<_>>>()?;
        let points = examples
            .iter()
            .filter(|e| (e.goal[1] - y).abs() < 1e-9)
            .map(|e| (e.goal[0], e.release_time))
            .collect();
        out.push((y, curve, points));
    }
    Ok(out)
}

/// The 1-D line experiment (Sec. IV-B): five joint-space examples at 1.37, 1.63, 1.77,
/// 1.98 and 2.18 m on the floor-level line y = 0.1 m, tested every 5 cm from 1.40 to
/// 2.10 m; eq. 6, positions only.
pub fn robot_line(thrower: &Thrower, setup: &ThrowSetup) -> Result<Cell> {
    let y = setup.area_min[1];
    let goals: Vec<[f64; 2]> = [1.37, 1.63, 1.77, 1.98, 2.18]
        .iter()
        .map(|&x| [x, y])
        .collect();
    let examples = thrower.design_many(&goals)?;
    let (knots, _) = knots_with_budget(thrower, setup, &examples, Space::Joint, 0.0)?;
    let lib_examples: Vec<Example> = examples
        .iter()
        .map(|e| {
            let mut ex = library_example(e, Space::Joint);
            ex.goal = vec![e.goal[0]];
            ex
        })
        .collect();
    let library = Library::train(&lib_examples, knots, LwrParams::default())?;
    let mut ws = library.workspace();
    let mut buf = vec![0.0; 14];
    let mut errors = Vec::new();
    for k in 0..=14 {
        let x = 1.40 + 0.05 * k as f64;
        let syn = library.query(&[x], Method::LocallyConstant, &mut ws)?;
        let t_release = syn.events.first().copied().ok_or(Error::Empty {
            what: "release-time function",
        })?;
        let (p, v) = release_state(
            thrower,
            Space::Joint,
            &syn.spline,
            syn.duration,
            t_release,
            &mut buf,
        )?;
        errors.push(throw_error(setup, p, v, [x, y]));
    }
    Ok(cell(errors.into_iter()))
}
