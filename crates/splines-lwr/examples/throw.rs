//! Design the 45 example throws of the 0.5 m grid, learn a joint-space library, and
//! throw into baskets that are not in the library.
//!
//! `cargo run -p splines-lwr --example throw`

use splines_lwr::eval::{library_example, normalized, Space, ARM_URDF};
use splines_lwr::knots::{common_knots, KnotParams, NormalizedExample};
use splines_lwr::lwr::{Example, Library, LwrParams, Method};
use splines_lwr::sim::{goal_grid, throw_error, ThrowSetup, Thrower};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let setup = ThrowSetup::default();
    let thrower = Thrower::new(robot_model::Model::from_urdf_str(ARM_URDF)?, setup.clone())?;
    let goals = goal_grid(&setup, 0.5);
    let throws = thrower.design_many(&goals)?;
    println!(
        "designed {} throws: durations {:.3}-{:.3} s",
        throws.len(),
        throws
            .iter()
            .map(|t| t.duration)
            .fold(f64::INFINITY, f64::min),
        throws.iter().map(|t| t.duration).fold(0.0, f64::max)
    );

    // Common knots on the joint trajectories (Sec. III-A).
    let normalized: Vec<NormalizedExample> =
        throws.iter().map(|t| normalized(t, Space::Joint)).collect();
    let params = KnotParams {
        tolerance: 1e-5,
        ..KnotParams::default()
    };
    let knots = common_knots(&normalized, 7, &params)?;
    println!("{} common interior knots", knots.knots.interior().len());

    let examples: Vec<Example> = throws
        .iter()
        .map(|t| library_example(t, Space::Joint))
        .collect();
    let library = Library::train(&examples, knots.knots, LwrParams::default())?;
    let mut ws = library.workspace();
    for goal in [[2.63, 1.37], [1.9, 0.45], [4.4, 1.85]] {
        for method in [Method::LocallyConstant, Method::LocallyLinear] {
            let syn = library.query(&goal, method, &mut ws)?;
            let t_release = syn.events[0];
            let s = t_release / syn.duration;
            let q = syn.spline.eval(s)?;
            let qdot: Vec<f64> = syn
                .spline
                .derivative(s, 1)?
                .iter()
                .map(|v| v / syn.duration)
                .collect();
            let (p, v) = thrower.release_state_joint(&q, &qdot)?;
            println!(
                "basket ({:.2}, {:.2}) {method:?}: T = {:.3} s, release at {:.3} s, speed {:.2} m/s, miss {:.2} cm",
                goal[0],
                goal[1],
                syn.duration,
                t_release,
                v[0].hypot(v[1]),
                100.0 * throw_error(&setup, p, v, goal)
            );
        }
    }
    Ok(())
}
