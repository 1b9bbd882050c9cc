//! Criterion benches of splines-lwr on the throwing library (45 examples, 7-DOF joint
//! space). Ids: `splines-lwr/<op>/<size>`. Run with `cargo bench -p splines-lwr`.

use criterion::{criterion_group, criterion_main, Criterion};
use splines_lwr::bspline::fit;
use splines_lwr::eval::{library_example, normalized, Space, ARM_URDF};
use splines_lwr::knots::{common_knots, KnotParams, NormalizedExample};
use splines_lwr::lwr::{Example, Library, LwrParams, Method};
use splines_lwr::sim::{goal_grid, ThrowSetup, Thrower};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let setup = ThrowSetup::default();
    let model = robot_model::Model::from_urdf_str(ARM_URDF).expect("shipped arm loads");
    let thrower = Thrower::new(model, setup.clone()).expect("valid setup");
    let goals = goal_grid(&setup, 0.5);
    let throws = thrower.design_many(&goals).expect("designable throws");
    let normalized: Vec<NormalizedExample> =
        throws.iter().map(|t| normalized(t, Space::Joint)).collect();
    let knots = common_knots(&normalized, 7, &KnotParams::default())
        .expect("knots")
        .knots;
    c.bench_function("splines-lwr/fit/1x7dof", |b| {
        b.iter(|| {
            fit(
                &knots,
                &normalized[0].s,
                black_box(&normalized[0].points),
                7,
            )
            .expect("fit")
        })
    });
    c.bench_function("splines-lwr/common_knots/45x7dof", |b| {
        b.iter(|| common_knots(black_box(&normalized), 7, &KnotParams::default()).expect("knots"))
    });
    let examples: Vec<Example> = throws
        .iter()
        .map(|t| library_example(t, Space::Joint))
        .collect();
    let library = Library::train(&examples, knots, LwrParams::default()).expect("library");
    let mut ws = library.workspace();
    let q = [2.63, 1.37];
    c.bench_function("splines-lwr/query_eq6/45x7dof", |b| {
        b.iter(|| {
            library
                .query(black_box(&q), Method::LocallyConstant, &mut ws)
                .expect("query")
        })
    });
    c.bench_function("splines-lwr/query_loclin/45x7dof", |b| {
        b.iter(|| {
            library
                .query(black_box(&q), Method::LocallyLinear, &mut ws)
                .expect("query")
        })
    });
}

criterion_group!(splines, benches);
criterion_main!(splines);
