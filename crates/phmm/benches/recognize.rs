//! Criterion benches of recognition at the paper-02 protocol size: a 3 × 3 grid of
//! aligned 20-state exemplar HMMs (stays 4–6, diagonal covariances) trained on
//! generated pointing movements, 100-sample 21-D test sequences.
//! Ids: `phmm/<op>/<size>`. Run with `cargo bench -p phmm --bench recognize`.

use criterion::{criterion_group, criterion_main, Criterion};
use phmm::dataset::{raster, resample, Action, Generator, GeneratorParams};
use phmm::hmm::{AffineFamily, BaumWelch, CovarianceKind, Hmm, Workspace};
use phmm::interp::bilinear_weights;
use phmm::recognize::{ExemplarGrid, RecogParams};
use phmm::sync::{train_synchronized, SyncParams};
use std::hint::black_box;

fn grid(generator: &Generator) -> ExemplarGrid {
    let uvs = raster(3, 3).expect("raster");
    let recs = generator
        .record_many(Action::Pointing, &uvs, 5, 11)
        .expect("recordings");
    let seqs: Vec<Vec<f64>> = recs
        .iter()
        .map(|r| resample(r, 100).expect("resample").values().to_vec())
        .collect();
    let groups: Vec<Vec<&[f64]>> = seqs
        .chunks(5)
        .map(|c| c.iter().map(Vec::as_slice).collect())
        .collect();
    let all: Vec<&[f64]> = groups.iter().flatten().copied().collect();
    let init = Hmm::left_right_with_durations_from_segments(
        &all,
        21,
        20,
        4,
        6,
        CovarianceKind::Diagonal,
        9e-6,
    )
    .expect("init");
    let params = SyncParams {
        global: BaumWelch {
            covariance: CovarianceKind::Diagonal,
            variance_floor: 9e-6,
            ..BaumWelch::default()
        },
        extra_iterations: 0,
    };
    let s = train_synchronized(init, &groups, &params).expect("training");
    ExemplarGrid::new(vec![0.0, 0.5, 1.0], vec![0.0, 0.5, 1.0], s.exemplars).expect("grid")
}

fn benches(c: &mut Criterion) {
    let generator = Generator::new(GeneratorParams::herzog2008()).expect("generator");
    let g = grid(&generator);
    let test = generator
        .record(Action::Pointing, [0.3, 0.6], 99)
        .expect("recording");
    let seq = resample(&test, 100).expect("resample").values().to_vec();
    let corners: Vec<&Hmm> = [0, 1, 3, 4].iter().map(|&k| &g.models()[k]).collect();
    let mut family = AffineFamily::new(&corners).expect("family");
    let mut ws = Workspace::new();
    let w = bilinear_weights(0.6, 0.4);
    c.bench_function("phmm/family_loglik/t100_d21_n20_dur4-6", |b| {
        b.iter(|| {
            family
                .log_likelihood(black_box(&w), 1.0, &seq, &mut ws)
                .expect("possible")
        })
    });
    let dirs = [-0.6, 0.6, -0.4, 0.4, -0.4, -0.6, 0.4, 0.6];
    let mut grad = [0.0; 2];
    c.bench_function("phmm/family_loglik_gradient/t100_d21_n20_dur4-6", |b| {
        b.iter(|| {
            family
                .log_likelihood_gradient(black_box(&w), &dirs, 1.0, &seq, &mut ws, &mut grad)
                .expect("possible")
        })
    });
    c.bench_function(
        "phmm/interpolate_explicit_loglik/t100_d21_n20_dur4-6",
        |b| {
            b.iter(|| {
                phmm::interp::interpolate(&corners, black_box(&w))
                    .expect("aligned")
                    .log_likelihood(&seq, &mut ws)
                    .expect("possible")
            })
        },
    );
    let rp = RecogParams::default();
    c.bench_function("phmm/recognise/grid3x3_t100_d21_n20_dur4-6", |b| {
        b.iter(|| g.recognise(black_box(&seq), &rp).expect("recognised"))
    });
}

criterion_group!(recognize_benches, benches);
criterion_main!(recognize_benches);
