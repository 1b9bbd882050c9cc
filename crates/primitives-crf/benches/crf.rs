//! Criterion benches of the linear-chain CRF (paper 07): Viterbi and forward-backward on
//! a 1000-item sequence with the paper's 7 primitive labels and 13 dense attributes (12
//! sensor dimensions scaled to [0, 1] plus a bias), and L-BFGS training on small
//! synthetic sets. Ids: `primitives-crf/<op>/<size>`. Run with
//! `cargo bench -p primitives-crf --bench crf`.

use criterion::{criterion_group, criterion_main, Criterion};
use oac_core::rng_from_seed;
use primitives_crf::crf::{Crf, CrfSettings, Item, Sequence, Workspace};
use rand::{Rng, RngExt};
use std::hint::black_box;

const L: usize = 7;
const A: usize = 13;

/// Items of a sticky label chain: attribute values in [0, 1] whose means depend on the
/// label, plus a bias attribute.
fn sequence(rng: &mut impl Rng, t: usize) -> Sequence {
    let mut y = rng.random_range(0..L);
    let mut items = Vec::with_capacity(t);
    let mut labels = Vec::with_capacity(t);
    for _ in 0..t {
        if rng.random::<f64>() < 0.05 {
            y = rng.random_range(0..L);
        }
        let mut item: Item = (0..A - 1)
            .map(|k| {
                let mean = 0.5 + 0.3 * ((y * (k + 1)) as f64).sin();
                (
                    k,
                    (mean + 0.4 * (rng.random::<f64>() - 0.5)).clamp(0.0, 1.0),
                )
            })
            .collect();
        item.push((A - 1, 1.0));
        items.push(item);
        labels.push(y);
    }
    Sequence::labelled(items, labels)
}

fn random_model(seed: u64) -> Crf {
    let mut rng = rng_from_seed(seed);
    let state = (0..A * L).map(|_| rng.random::<f64>() - 0.5).collect();
    let trans = (0..L * L).map(|_| rng.random::<f64>() - 0.5).collect();
    Crf::from_weights(L, A, state, trans).expect("valid sizes and finite weights")
}

fn inference(c: &mut Criterion) {
    let crf = random_model(1);
    let seq = sequence(&mut rng_from_seed(2), 1000);
    let mut ws = Workspace::new();
    let mut path = Vec::with_capacity(1000);
    let mut group = c.benchmark_group("primitives-crf");
    group.sample_size(50);
    group.bench_function("crf_viterbi/t1000_l7", |b| {
        b.iter(|| {
            crf.viterbi(black_box(&seq.items), &mut ws, &mut path)
                .expect("valid items")
        })
    });
    let mut marginals = Vec::new();
    group.bench_function("crf_marginals/t1000_l7", |b| {
        b.iter(|| {
            crf.marginals_into(black_box(&seq.items), &mut ws, &mut marginals)
                .expect("valid items")
        })
    });
    group.finish();
}

fn training(c: &mut Criterion) {
    let mut group = c.benchmark_group("primitives-crf");
    group.sample_size(10);
    for (n, t) in [(20, 30), (50, 200)] {
        let mut rng = rng_from_seed(3);
        let seqs: Vec<Sequence> = (0..n).map(|_| sequence(&mut rng, t)).collect();
        let settings = CrfSettings::default();
        group.bench_function(format!("crf_train/n{n}_t{t}_l7_a13"), |b| {
            b.iter(|| Crf::train(black_box(&seqs), L, A, &settings).expect("trains"))
        });
    }
    group.finish();
}

criterion_group!(benches, inference, training);
criterion_main!(benches);
