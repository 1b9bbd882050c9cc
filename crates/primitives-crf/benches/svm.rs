//! Criterion benches of the SVM: training and prediction of 7 classes (the paper's
//! motor primitives) in 12-D features scaled to [0, 1], overlapping clusters.
//! Ids: `primitives-crf/<op>/<size>`. Run with `cargo bench -p primitives-crf --bench svm`.

use criterion::{criterion_group, criterion_main, Criterion};
use oac_core::rng_from_seed;
use primitives_crf::svm::{Svm, SvmParams, SvmWorkspace};
use rand::RngExt;
use rand_distr::{Distribution, Normal};
use std::hint::black_box;

/// `n` samples of 7 classes around random centres in [0.2, 0.8]¹², σ = 0.12.
fn data(n: usize, seed: u64) -> (Vec<f64>, Vec<usize>) {
    let mut rng = rng_from_seed(seed);
    let centres: Vec<f64> = (0..7 * 12)
        .map(|_| 0.2 + 0.6 * rng.random::<f64>())
        .collect();
    let noise = Normal::new(0.0, 0.12).expect("valid σ");
    let (mut x, mut y) = (Vec::with_capacity(n * 12), Vec::with_capacity(n));
    for k in 0..n {
        let c = k % 7;
        for d in 0..12 {
            x.push((centres[c * 12 + d] + noise.sample(&mut rng)).clamp(0.0, 1.0));
        }
        y.push(c);
    }
    (x, y)
}

fn benches(c: &mut Criterion) {
    let params = SvmParams {
        c: 10.0,
        gamma: 2.0,
        ..SvmParams::default()
    };
    let mut g = c.benchmark_group("primitives-crf");
    g.sample_size(10);
    for n in [1000usize, 4000] {
        let (x, y) = data(n, 1);
        g.bench_function(format!("svm_train/n{n}_d12_k7"), |b| {
            b.iter(|| Svm::train(black_box(&x), 12, &y, 7, &params).expect("trained"))
        });
    }
    let (x, y) = data(4000, 1);
    let svm = Svm::train(&x, 12, &y, 7, &params).expect("trained");
    let (xt, _) = data(1000, 2);
    let mut ws = SvmWorkspace::new();
    g.bench_function("svm_predict/frame_n4000_d12_k7", |b| {
        b.iter(|| svm.predict_with(black_box(&xt[..12]), &mut ws).expect("ok"))
    });
    g.bench_function("svm_predict/t1000_n4000_d12_k7", |b| {
        b.iter(|| svm.predict(black_box(&xt)).expect("ok"))
    });
    g.finish();
}

criterion_group!(svm_benches, benches);
criterion_main!(svm_benches);
