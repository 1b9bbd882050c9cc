//! Criterion benches of robot-model on the shipped 7-DOF arm and full-body model.
//! Ids: `robot-model/<op>/<size>`. Run with `cargo bench -p robot-model`.

use criterion::{criterion_group, criterion_main, Criterion};
use oac_core::rng_from_seed;
use robot_model::{Frame, IkParams, IkSolver, IkTarget, Model};
use std::hint::black_box;

fn model(file: &str) -> Model {
    let path = format!(
        "{}/../../datasets/models/{file}",
        env!("CARGO_MANIFEST_DIR")
    );
    Model::from_urdf_file(&path).expect("shipped model loads")
}

fn kinematics(c: &mut Criterion) {
    let arm = model("humanoid_arm_7dof.urdf");
    let hand = arm.point_index("palm").expect("the arm has a palm marker");
    let mut rng = rng_from_seed(1);
    let q = arm.random_configuration(&mut rng);
    let mut state = arm.new_state();
    let mut jac = arm.new_jacobian();
    c.bench_function("robot-model/fk/7dof", |b| {
        b.iter(|| arm.forward(black_box(&q), &mut state).expect("valid q"))
    });
    c.bench_function("robot-model/fk_jacobian/7dof", |b| {
        b.iter(|| {
            arm.forward(black_box(&q), &mut state).expect("valid q");
            arm.point_jacobian_into(&state, hand, Frame::World, &mut jac)
                .expect("valid point");
        })
    });

    // IK from a nearby warm start: the previous frame of a smooth movement (≈ 1° per joint).
    let link = arm.points()[hand].link;
    arm.forward(&q, &mut state).expect("valid q");
    let target = IkTarget::pose(link, state.link_pose(link).expect("link exists"));
    let warm: Vec<f64> = q.iter().map(|v| v + 0.017).collect();
    let mut solver = IkSolver::new(&arm, IkParams::default()).expect("valid params");
    c.bench_function("robot-model/ik_warm_start/7dof", |b| {
        b.iter(|| {
            solver
                .solve(&arm, black_box(&target), &warm)
                .expect("valid input")
        })
    });

    let body = model("human_full_body.urdf");
    let qs: Vec<f64> = (0..1000)
        .flat_map(|_| body.random_configuration(&mut rng))
        .collect();
    c.bench_function("robot-model/batch_fk/full_body_x1000", |b| {
        b.iter(|| body.batch_link_poses(black_box(&qs)).expect("valid batch"))
    });
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
