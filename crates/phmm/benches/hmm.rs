//! Criterion benches of the HMM core at the paper-02 protocol size: 100-sample 21-D
//! sequences (7 markers × 3), 20 states, stays 4–6 steps (120 pseudo-states).
//! Ids: `phmm/<op>/<size>`. Run with `cargo bench -p phmm --bench hmm`.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, DVector};
use oac_core::{rng_from_seed, Gaussian};
use phmm::hmm::{BaumWelch, CovarianceKind, Hmm, Workspace};
use rand::RngExt;
use std::hint::black_box;

const N: usize = 20;
const D: usize = 21;
const T: usize = 100;

/// A 20-state duration model whose means follow a smooth 21-D curve; full covariances
/// with correlations (or their diagonals).
fn model(kind: CovarianceKind) -> Hmm {
    let mut rng = rng_from_seed(1);
    let emissions = (0..N)
        .map(|i| {
            let mean = DVector::from_fn(D, |k, _| (0.1 * i as f64 + 0.3 * k as f64).sin());
            let a = DMatrix::from_fn(D, D, |_, _| 0.02 * (rng.random::<f64>() - 0.5));
            let cov = &a * a.transpose() + DMatrix::identity(D, D) * 1e-3;
            match kind {
                CovarianceKind::Full => Gaussian::new(mean, cov).expect("SPD"),
                CovarianceKind::Diagonal => {
                    Gaussian::diagonal(mean, cov.diagonal()).expect("positive")
                }
            }
        })
        .collect();
    Hmm::left_right_with_durations(emissions, 4, 6).expect("valid model")
}

fn benches(c: &mut Criterion) {
    for (kind, name) in [
        (CovarianceKind::Diagonal, "diag"),
        (CovarianceKind::Full, "full"),
    ] {
        let hmm = model(kind);
        let mut rng = rng_from_seed(2);
        let seqs: Vec<Vec<f64>> = (0..10)
            .map(|_| hmm.sample(T, &mut rng).expect("sample").observations)
            .collect();
        let mut ws = Workspace::new();
        c.bench_function(&format!("phmm/loglik/t100_d21_n20_dur4-6_{name}"), |b| {
            b.iter(|| {
                hmm.log_likelihood(black_box(&seqs[0]), &mut ws)
                    .expect("possible")
            })
        });
        c.bench_function(
            &format!("phmm/forward_backward/t100_d21_n20_dur4-6_{name}"),
            |b| {
                b.iter(|| {
                    hmm.posteriors(black_box(&seqs[0]), &mut ws)
                        .expect("possible")
                })
            },
        );
        c.bench_function(&format!("phmm/viterbi/t100_d21_n20_dur4-6_{name}"), |b| {
            b.iter(|| hmm.viterbi(black_box(&seqs[0]), &mut ws).expect("possible"))
        });
        let refs: Vec<&[f64]> = seqs.iter().map(|s| s.as_slice()).collect();
        let bw = BaumWelch {
            covariance: kind,
            ..Default::default()
        };
        c.bench_function(
            &format!("phmm/baum_welch_iteration/10x_t100_d21_n20_dur4-6_{name}"),
            |b| {
                b.iter(|| {
                    let mut h = hmm.clone();
                    bw.step(&mut h, black_box(&refs), &mut ws).expect("step")
                })
            },
        );
        // Plain left-right (no durations) for comparison.
        let lr = Hmm::left_right(hmm.emissions().to_vec(), &[0.8; N - 1]).expect("valid");
        c.bench_function(&format!("phmm/loglik/t100_d21_n20_lr_{name}"), |b| {
            b.iter(|| lr.log_likelihood(black_box(&seqs[0]), &mut ws).expect("ok"))
        });
    }
}

criterion_group!(hmm_benches, benches);
criterion_main!(hmm_benches);
