//! Criterion benches of oac-core's hot paths. Ids: `oac-core/<op>/<size>`.
//!
//! Run with `cargo bench -p oac-core`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::{DMatrix, DVector, Isometry3, Point2, Point3, Translation3, UnitQuaternion};
use oac_core::{
    rng_from_seed, Camera, Dtw, Gaussian, Intrinsics, StepPattern, StereoRig, Trajectory,
};
use rand::RngExt;
use std::hint::black_box;

fn gaussian(c: &mut Criterion) {
    let mut group = c.benchmark_group("oac-core/gaussian_log_pdf");
    for d in [3usize, 12, 48] {
        let mut rng = rng_from_seed(1);
        let a = DMatrix::from_fn(d, d, |_, _| rng.random::<f64>() - 0.5);
        let cov = &a * a.transpose() + DMatrix::identity(d, d) * 0.1;
        let g = Gaussian::new(DVector::zeros(d), cov).expect("SPD by construction");
        let x: Vec<f64> = (0..d).map(|i| i as f64 * 0.01).collect();
        let mut scratch = vec![0.0; d];
        group.bench_with_input(BenchmarkId::from_parameter(d), &d, |b, _| {
            b.iter(|| {
                g.log_pdf_with(black_box(&x), &mut scratch)
                    .expect("valid input")
            })
        });
    }
    group.finish();
}

fn dtw(c: &mut Criterion) {
    let mut group = c.benchmark_group("oac-core/dtw");
    for n in [100usize, 400] {
        let a: Vec<f64> = (0..n).map(|i| (i as f64 * 0.05).sin()).collect();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.05 + 0.3).sin()).collect();
        let mut dtw = Dtw::new(StepPattern::paper06());
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |bench, _| {
            bench.iter(|| {
                dtw.align(n, n, |i, j| (a[i] - b[j]).abs())
                    .expect("finite costs")
                    .cost
            })
        });
    }
    group.finish();
}

fn triangulation(c: &mut Criterion) {
    let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0).expect("valid");
    let left = Camera::new(k, 640, 480, Isometry3::identity()).expect("valid");
    let right = Camera::new(
        k,
        640,
        480,
        Isometry3::from_parts(
            Translation3::new(0.09, 0.0, 0.0),
            UnitQuaternion::from_euler_angles(0.0, -0.05, 0.0),
        ),
    )
    .expect("valid");
    let rig = StereoRig::new(left, right).expect("non-zero baseline");
    let (pl, pr) = rig
        .project_ideal(&Point3::new(0.1, -0.05, 1.2))
        .expect("in front");
    c.bench_function("oac-core/triangulate_dlt/1", |b| {
        b.iter(|| {
            rig.triangulate_dlt(black_box(&pl), black_box(&pr))
                .expect("valid")
        })
    });
    c.bench_function("oac-core/triangulate_midpoint/1", |b| {
        b.iter(|| {
            rig.triangulate_midpoint(black_box(&pl), black_box(&pr))
                .expect("valid")
        })
    });
    c.bench_function("oac-core/epipolar_distance/1", |b| {
        b.iter(|| {
            rig.epipolar_distance(black_box(&pl), black_box(&Point2::new(300.0, 200.0)))
                .expect("not the epipole")
        })
    });
}

fn resample(c: &mut Criterion) {
    let n = 1000;
    let values: Vec<f64> = (0..n * 6).map(|i| (i as f64 * 0.001).cos()).collect();
    let tr = Trajectory::uniform(0.0, 0.01, 6, values).expect("valid");
    c.bench_function("oac-core/resample_linear/1000x6", |b| {
        b.iter(|| tr.resample_linear(black_box(250)).expect("valid"))
    });
}

criterion_group!(benches, gaussian, dtw, triangulation, resample);
criterion_main!(benches);
