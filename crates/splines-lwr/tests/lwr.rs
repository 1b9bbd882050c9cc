//! Locally weighted regression: isolation, zero weights, locally linear exactness,
//! re-timing, serde, and common knot extraction.

#![allow(clippy::unwrap_used)] // tests may unwrap (CONVENTIONS.md)

use splines_lwr::bspline::KnotVector;
use splines_lwr::knots::{common_knots, KnotParams, NormalizedExample};
use splines_lwr::lwr::{tricube, Example, Library, LwrParams, Method};
use splines_lwr::Error;

/// A 2-D movement family whose shape depends linearly on a 2-D goal:
/// p(s; q) = [sin(πs)·q₀ + s², cos(πs)·q₁ + s q₀]; duration 0.5 + 0.1 q₀ s.
fn family(goal: [f64; 2], rate: f64) -> Example {
    let duration = 0.5 + 0.1 * goal[0];
    let n = (duration * rate).round() as usize + 1;
    let times: Vec<f64> = (0..n)
        .map(|j| duration * j as f64 / (n - 1) as f64)
        .collect();
    let mut positions = Vec::new();
    let mut velocities = Vec::new();
    let mut accelerations = Vec::new();
    for &t in &times {
        let s = t / duration;
        let pi = std::f64::consts::PI;
        positions.extend([
            (pi * s).sin() * goal[0] + s * s,
            (pi * s).cos() * goal[1] + s * goal[0],
        ]);
        // d/dt = (1/T) d/ds
        velocities.extend([
            (pi * (pi * s).cos() * goal[0] + 2.0 * s) / duration,
            (-pi * (pi * s).sin() * goal[1] + goal[0]) / duration,
        ]);
        accelerations.extend([
            (-pi * pi * (pi * s).sin() * goal[0] + 2.0) / (duration * duration),
            (-pi * pi * (pi * s).cos() * goal[1]) / (duration * duration),
        ]);
    }
    Example {
        goal: goal.to_vec(),
        times,
        positions,
        velocities: Some(velocities),
        accelerations: Some(accelerations),
        events: vec![0.4 * duration],
    }
}

fn grid_examples(spacing: f64) -> Vec<Example> {
    let mut out = Vec::new();
    let nx = (2.0 / spacing).round() as usize + 1;
    let ny = (1.0 / spacing).round() as usize + 1;
    for i in 0..nx {
        for j in 0..ny {
            out.push(family(
                [1.0 + spacing * i as f64, 0.5 + spacing * j as f64],
                200.0,
            ));
        }
    }
    out
}

fn knots() -> KnotVector {
    KnotVector::clamped(5, 0.0, 1.0, &[0.2, 0.4, 0.6, 0.8]).unwrap()
}

fn max_position_error(lib: &Library, method: Method, goal: [f64; 2]) -> f64 {
    let mut ws = lib.workspace();
    let syn = lib.query(&goal, method, &mut ws).unwrap();
    let truth = family(goal, 200.0);
    let mut out = [0.0; 2];
    let mut worst: f64 = 0.0;
    for (j, t) in truth.times.iter().enumerate() {
        syn.spline
            .eval_into(t / truth.duration(), &mut out)
            .unwrap();
        worst =
            worst.max((out[0] - truth.positions[2 * j]).hypot(out[1] - truth.positions[2 * j + 1]));
    }
    worst
}

#[test]
fn tricube_kernel_values() {
    assert_eq!(tricube(0.0), 1.0);
    assert!((tricube(0.5) - 0.669921875).abs() < 1e-15); // (1 - 1/8)^3
    assert_eq!(tricube(1.0), 0.0);
    assert_eq!(tricube(-2.0), 0.0);
}

#[test]
fn an_isolated_example_is_reproduced_exactly_at_its_goal() {
    let ex = grid_examples(0.5);
    // width factor < 1: at qᵢ every other example has d ≥ 1/0.9 > 1, weight 0.
    let params = LwrParams {
        width_factor: 0.9,
        ..LwrParams::default()
    };
    let lib = Library::train(&ex, knots(), params).unwrap();
    let mut ws = lib.workspace();
    let mut w = vec![0.0; lib.len()];
    for (i, e) in ex.iter().enumerate() {
        let sum = lib.weights_into(&e.goal, &mut w).unwrap();
        assert_eq!(sum, 1.0);
        assert_eq!(w[i], 1.0);
        let own = splines_lwr::knots::fit_example(
            &knots(),
            &NormalizedExample {
                s: e.times.iter().map(|t| t / e.duration()).collect(),
                points: e.positions.clone(),
            },
            2,
        )
        .unwrap();
        for method in [
            Method::LocallyConstant,
            Method::LocallyLinear,
            Method::Blend,
        ] {
            let syn = lib.query(&e.goal, method, &mut ws).unwrap();
            for (a, b) in syn.spline.coefficients().iter().zip(own.coefficients()) {
                assert!((a - b).abs() < 1e-9, "{method:?}: {a} vs {b}");
            }
        }
    }
}

#[test]
fn queries_without_support_are_errors() {
    let lib = Library::train(&grid_examples(0.5), knots(), LwrParams::default()).unwrap();
    let mut ws = lib.workspace();
    match lib.query(&[10.0, 10.0], Method::LocallyConstant, &mut ws) {
        Err(Error::OutsideSupport { query }) => assert_eq!(query, vec![10.0, 10.0]),
        other => panic!("{other:?}"),
    }
    assert!(lib.query(&[1.0], Method::LocallyConstant, &mut ws).is_err());
    assert!(lib
        .query(&[f64::NAN, 1.0], Method::LocallyConstant, &mut ws)
        .is_err());
    // The workspace still works after errors.
    lib.query(&[1.6, 0.9], Method::LocallyConstant, &mut ws)
        .unwrap();
}

#[test]
fn locally_linear_removes_the_bias_of_locally_constant_on_linear_families() {
    let lib = Library::train(&grid_examples(0.5), knots(), LwrParams::default()).unwrap();
    // Between examples, in the interior.
    let goal = [1.73, 0.81];
    let constant = max_position_error(&lib, Method::LocallyConstant, goal);
    let linear = max_position_error(&lib, Method::LocallyLinear, goal);
    let blend = max_position_error(&lib, Method::Blend, goal);
    println!("max error: constant {constant:.2e}, linear {linear:.2e}, blend {blend:.2e}");
    // The family is linear in the goal: the locally linear fit is exact up to the
    // spline approximation of the movement itself (and the tiny slope ridge).
    assert!(linear < 2e-3, "{linear}");
    assert!(
        linear < 0.2 * constant,
        "linear {linear} vs constant {constant}"
    );
}

#[test]
fn retiming_follows_the_durations_and_velocities_scale() {
    let ex = grid_examples(0.5);
    let lib = Library::train(&ex, knots(), LwrParams::default()).unwrap();
    let mut ws = lib.workspace();
    for e in &ex {
        let syn = lib.query(&e.goal, Method::LocallyLinear, &mut ws).unwrap();
        assert!(
            (syn.duration - e.duration()).abs() < 1e-4,
            "{} vs {}",
            syn.duration,
            e.duration()
        );
        assert!((syn.events[0] - e.events[0]).abs() < 1e-4);
    }
    // Between examples the duration is interpolated smoothly: T = 0.5 + 0.1 q₀ is linear.
    let syn = lib
        .query(&[1.73, 0.81], Method::LocallyConstant, &mut ws)
        .unwrap();
    assert!((syn.duration - 0.673).abs() < 1e-3, "{}", syn.duration);
}

#[test]
fn velocity_rows_are_used_and_consistent() {
    // 8 Hz: 6-7 samples per example, fewer than the 10 basis functions, so
    // positions alone cannot determine a spline; positions plus velocities can, and the
    // velocity rows must be scaled by 1/T (footnote 3) to reproduce the family.
    let sparse: Vec<Example> = (0..5)
        .flat_map(|i| {
            (0..3).map(move |j| family([1.0 + 0.5 * i as f64, 0.5 + 0.5 * j as f64], 8.0))
        })
        .collect();
    assert!(sparse.iter().all(|e| e.times.len() < knots().num_basis()));
    assert!(matches!(
        Library::train(&sparse, knots(), LwrParams::default()),
        Err(Error::Singular { .. })
    ));
    let with_v = Library::train(
        &sparse,
        knots(),
        LwrParams {
            velocity_weight: Some(1.0),
            ..LwrParams::default()
        },
    )
    .unwrap();
    let goal = [1.73, 0.81];
    let e = max_position_error(&with_v, Method::LocallyLinear, goal);
    assert!(e < 5e-3, "{e}");
    // Velocities of a family played twice as slowly (wrong 1/T scaling) fit worse.
    let mut wrong = sparse.clone();
    for ex in &mut wrong {
        for v in ex.velocities.as_mut().unwrap() {
            *v *= 2.0;
        }
    }
    let bad = Library::train(
        &wrong,
        knots(),
        LwrParams {
            velocity_weight: Some(1.0),
            ..LwrParams::default()
        },
    )
    .unwrap();
    let e_bad = max_position_error(&bad, Method::LocallyLinear, goal);
    assert!(e_bad > 10.0 * e, "{e_bad} vs {e}");

    let ex = grid_examples(0.5);
    let with_a = Library::train(
        &ex,
        knots(),
        LwrParams {
            velocity_weight: Some(1.0),
            acceleration_weight: Some(0.01),
            ..LwrParams::default()
        },
    )
    .unwrap();
    let e = max_position_error(&with_a, Method::LocallyLinear, goal);
    assert!(e < 2e-3, "{e}");
    let mut no_a = ex.clone();
    no_a[2].accelerations = None;
    assert!(Library::train(
        &no_a,
        knots(),
        LwrParams {
            acceleration_weight: Some(1.0),
            ..LwrParams::default()
        }
    )
    .is_err());
    let mut no_v = ex.clone();
    no_v[0].velocities = None;
    assert!(Library::train(
        &no_v,
        knots(),
        LwrParams {
            velocity_weight: Some(1.0),
            ..LwrParams::default()
        }
    )
    .is_err());
}

#[test]
fn foreign_workspaces_and_bad_json_are_errors() {
    let small = Library::train(&grid_examples(1.0), knots(), LwrParams::default()).unwrap();
    let other_knots = KnotVector::clamped(5, 0.0, 1.0, &[0.5]).unwrap();
    let other = Library::train(&grid_examples(1.0), other_knots, LwrParams::default()).unwrap();
    let mut ws = other.workspace();
    assert!(matches!(
        small.query(&[1.5, 1.0], Method::LocallyLinear, &mut ws),
        Err(Error::DimensionMismatch { .. })
    ));
    let mut v: serde_json::Value = serde_json::from_str(&small.to_json().unwrap()).unwrap();
    v["widths"][0] = serde_json::json!(-1.0);
    assert!(Library::from_json(&v.to_string()).is_err());
    let mut v: serde_json::Value = serde_json::from_str(&small.to_json().unwrap()).unwrap();
    v["goals"][0] = serde_json::json!([1.0]);
    assert!(Library::from_json(&v.to_string()).is_err());
    let mut v: serde_json::Value = serde_json::from_str(&small.to_json().unwrap()).unwrap();
    v["blocks"].as_array_mut().unwrap().pop();
    assert!(Library::from_json(&v.to_string()).is_err());
    // Times that do not increase and events outside the movement are rejected.
    let mut ex = grid_examples(1.0);
    ex[0].times[3] = ex[0].times[2];
    assert!(Library::train(&ex, knots(), LwrParams::default()).is_err());
    let mut ex = grid_examples(1.0);
    ex[0].events[0] = 10.0;
    assert!(Library::train(&ex, knots(), LwrParams::default()).is_err());
}

#[test]
fn libraries_round_trip_through_json() {
    let lib = Library::train(&grid_examples(1.0), knots(), LwrParams::default()).unwrap();
    let back = Library::from_json(&lib.to_json().unwrap()).unwrap();
    assert_eq!(back, lib);
    assert!(Library::from_json("{}").is_err());
}

#[test]
fn bad_training_input_is_an_error() {
    let ex = grid_examples(1.0);
    assert!(Library::train(&ex[..1], knots(), LwrParams::default()).is_err());
    let mut dup = ex.clone();
    dup[1].goal = dup[0].goal.clone();
    assert!(Library::train(&dup, knots(), LwrParams::default()).is_err());
    let mut nan = ex.clone();
    nan[0].positions[3] = f64::NAN;
    assert!(Library::train(&nan, knots(), LwrParams::default()).is_err());
    let bad = LwrParams {
        width_factor: 0.0,
        ..LwrParams::default()
    };
    assert!(Library::train(&ex, knots(), bad).is_err());
}

#[test]
fn common_knots_reduce_the_error_and_respect_the_gap() {
    let ex: Vec<NormalizedExample> = grid_examples(1.0)
        .iter()
        .map(|e| NormalizedExample {
            s: e.times.iter().map(|t| t / e.duration()).collect(),
            points: e.positions.clone(),
        })
        .collect();
    let params = KnotParams {
        tolerance: 1e-5,
        max_interior: 20,
        ..KnotParams::default()
    };
    let r = common_knots(&ex, 2, &params).unwrap();
    println!("knots {:?}", r.knots.interior());
    assert_eq!(r.max_error.len(), r.knots.interior().len() + 1);
    // The error falls to the tolerance, far below the clamped quintic's.
    assert!(r.reached_tolerance, "{:?}", r.max_error);
    assert!(
        r.max_error.last().unwrap() < &(0.01 * r.max_error[0]),
        "{:?}",
        r.max_error
    );
    let k = r.knots.knots();
    for w in r.knots.interior().windows(2) {
        assert!(w[1] - w[0] >= params.min_gap - 1e-12, "{k:?}");
    }
    for x in r.knots.interior() {
        assert!(*x >= params.min_gap && *x <= 1.0 - params.min_gap, "{k:?}");
    }
    // A tolerance above the initial error stops at once.
    let loose = KnotParams {
        tolerance: 10.0,
        ..KnotParams::default()
    };
    let r = common_knots(&ex, 2, &loose).unwrap();
    assert!(r.reached_tolerance && r.knots.interior().is_empty());
    assert!(common_knots(&[], 2, &params).is_err());
}
