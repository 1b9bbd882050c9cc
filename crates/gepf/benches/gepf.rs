//! Criterion benches of gepf on the 24-DOF full body seen by the synthetic depth sensor
//! (≈ 10 000 points, σ_depth = 15 cm, σ_lateral = 1 cm): closest-point queries
//! (`gepf/closest_points/10000`), one Gauss-Newton step from the link moments
//! (`gepf/gn_step/24dof`), one particle's gradient tracking of three ICP rounds
//! (`gepf/track/24dof_10k`, the paper's "per particle" time) and one GEPF frame with 20
//! particles on all threads (`gepf/filter_step/20`).

use criterion::{criterion_group, criterion_main, Criterion};
use gepf::gauss_newton::{normal_equations, NormalScratch};
use gepf::icp::correspondences;
use gepf::{
    ArticulatedBody, DepthFrame, DepthParams, DepthSensor, Gepf, GepfParams, GradientTracker,
    IcpParams, Moments,
};
use nalgebra::{DMatrix, DVector, Point3};
use rand::SeedableRng;
use std::hint::black_box;

fn scene() -> (ArticulatedBody, Vec<f64>, Vec<Point3<f64>>) {
    let body = ArticulatedBody::full_body().expect("model");
    let m = body.model();
    let mut q = m.neutral_configuration();
    let [tx, _, tz, rz, _, _] = body.base_dofs();
    q[tx] = 2.5;
    q[tz] = 0.95;
    q[rz] = std::f64::consts::PI;
    q[m.dof_index("r_shoulder_abd").expect("dof")] = 0.6;
    q[m.dof_index("r_elbow_flex").expect("dof")] = 0.9;
    q[m.dof_index("l_hip_flex").expect("dof")] = 0.4;
    let camera = DepthSensor::look_at(Point3::new(0.0, 0.0, 1.2), Point3::new(2.5, 0.0, 0.9))
        .expect("camera");
    let mut sensor = DepthSensor::new(m.clone(), DepthParams::default(), camera).expect("sensor");
    let mut state = m.new_state();
    m.forward(&q, &mut state).expect("pose");
    let mut frame = DepthFrame::default();
    sensor
        .capture(
            &state,
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(1),
            &mut frame,
        )
        .expect("capture");
    (body, q, frame.points)
}

fn bench(c: &mut Criterion) {
    let (body, q, points) = scene();
    println!("points per frame: {}", points.len());
    let mut ws = body.new_workspace();
    body.pose(&q, &mut ws).expect("pose");
    let mut pairs = Vec::new();
    c.bench_function("gepf/closest_points/10000", |b| {
        b.iter(|| correspondences(&body, &ws, black_box(&points), f64::INFINITY, &mut pairs))
    });
    correspondences(&body, &ws, &points, f64::INFINITY, &mut pairs);
    let moments = Moments::new(&pairs, body.model().links().len()).expect("moments");
    let n = body.dof();
    let (mut h, mut g) = (DMatrix::zeros(n, n), DVector::zeros(n));
    let mut scratch = NormalScratch::default();
    c.bench_function("gepf/gn_step/24dof", |b| {
        b.iter(|| {
            body.pose(black_box(&q), &mut ws).expect("pose");
            normal_equations(&body, &moments, &ws, None, &mut h, &mut g, &mut scratch)
                .expect("normal");
            let mut a = h.clone();
            for k in 0..n {
                a[(k, k)] += 0.1;
            }
            a.cholesky().expect("pd").solve(&g)
        })
    });
    let mut tracker = GradientTracker::new(&body, IcpParams::default()).expect("tracker");
    let mut q_track = q.clone();
    c.bench_function("gepf/track/24dof_10k", |b| {
        b.iter(|| {
            q_track.copy_from_slice(&q);
            tracker
                .track(&body, black_box(&points), &mut q_track)
                .expect("track")
        })
    });
    let mut group = c.benchmark_group("gepf/filter_step");
    group.sample_size(10);
    let mut pf = Gepf::new(body.clone(), GepfParams::default(), &q, 1).expect("filter");
    group.bench_function("20", |b| {
        b.iter(|| pf.step(black_box(&points)).expect("step"))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
