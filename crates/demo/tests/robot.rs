//! Step 4 of the demo: the robot's example reaches and the library that synthesises
//! a reach for a new table position.

#![allow(clippy::unwrap_used)]

use oac_demo::{example_movement, grasp_point, Error, ReachLibrary, RobotParams};
use rand::{RngExt, SeedableRng};

fn grid(spacing: f64) -> Vec<[f64; 2]> {
    oac_demo::goal_grid(spacing).unwrap()
}

#[test]
fn an_example_starts_at_home_and_ends_at_the_grasp_point() {
    let params = RobotParams::default();
    let ex = example_movement(&params, [2.0, 0.1]).unwrap();
    let dim = 7;
    let n = ex.times.len();
    assert_eq!(ex.positions.len(), n * dim);
    assert_eq!(&ex.positions[..dim], &params.home);
    // 100 Hz, duration 0.8 s + distance / 0.5 m/s.
    assert!((ex.times[1] - ex.times[0] - ex.duration() / (n - 1) as f64).abs() < 1e-12);
    assert!(ex.duration() > 0.8 && ex.duration() < 2.5);
    // The last sample puts the palm on the grasp point (IK tolerance 10 µm).
    let model = robot_model::Model::from_urdf_str(oac_demo::robot::ARM_URDF).unwrap();
    let mut state = model.new_state();
    let last = &ex.positions[(n - 1) * dim..];
    model.check_limits(last).unwrap();
    model.forward(last, &mut state).unwrap();
    let palm = params.world_from_base
        * model
            .point_position(&state, model.point_index("palm").unwrap())
            .unwrap();
    assert!((palm - grasp_point(&params, [2.0, 0.1])).norm() < 1e-4);
    // Smooth joints: no joint moves more than 0.05 rad in 10 ms.
    for w in ex.positions.chunks(dim).collect::<Vec<_>>().windows(2) {
        for (a, b) in w[0].iter().zip(w[1]) {
            assert!((b - a).abs() < 0.05);
        }
    }
    // Out of reach, and non-finite.
    assert!(matches!(
        example_movement(&params, [3.0, 0.0]),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        example_movement(&params, [f64::NAN, 0.0]),
        Err(Error::InvalidParameter { .. })
    ));
}

/// On a 5 cm grid of 136 examples (x 1.85–2.20, y −0.25–0.55 m) the synthesised
/// reaches end within 1 cm on average and 2 cm at most of the grasp point at random
/// positions of the pointed-at region (measured by the `reach` example over 200
/// goals: 0.36 cm mean, 0.59 cm max; with 45 examples at 10 cm, 1.5 / 3.1 cm).
#[test]
fn synthesised_reaches_end_at_the_goal() {
    let params = RobotParams::default();
    let library = ReachLibrary::train(&params, &grid(0.05), 8).unwrap();
    assert_eq!(library.len(), 136);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut errors = Vec::new();
    for _ in 0..50 {
        let goal = [rng.random_range(1.85..2.15), rng.random_range(-0.25..0.55)];
        let reach = library.plan(goal, 25.0).unwrap();
        assert_eq!(reach.times.len(), reach.joints.len());
        assert_eq!(reach.times[0], 0.0);
        errors.push(reach.error_m);
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let max = errors.iter().copied().fold(0.0, f64::max);
    assert!(mean < 0.01 && max < 0.02, "mean {mean} m, max {max} m");
    assert!(matches!(
        library.plan([2.0, 0.1], 0.0),
        Err(Error::InvalidParameter { .. })
    ));
    // Far outside the examples' support.
    assert!(library.plan([5.0, 3.0], 25.0).is_err());
}
