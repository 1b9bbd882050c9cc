//! Public-API tests of `phmm::hmm`: forward/backward, posteriors and Viterbi against
//! brute-force enumeration of all state paths on tiny models; Baum-Welch monotonicity
//! and parameter recovery; duration bounds; bad input; serde.

#![allow(clippy::unwrap_used)] // tests: a panic is the failure report

use approx::assert_relative_eq;
use nalgebra::{dmatrix, dvector, DMatrix, DVector};
use oac_core::{log_sum_exp, rng_from_seed, Gaussian};
use phmm::hmm::{BaumWelch, CovarianceKind, Hmm, Transitions, Workspace};
use phmm::Error;
use rand::RngExt;

fn diag(mean: &[f64], var: &[f64]) -> Gaussian {
    Gaussian::diagonal(DVector::from_row_slice(mean), DVector::from_row_slice(var)).unwrap()
}

fn full2(m: [f64; 2], c: [[f64; 2]; 2]) -> Gaussian {
    Gaussian::new(
        dvector![m[0], m[1]],
        dmatrix![c[0][0], c[0][1]; c[1][0], c[1][1]],
    )
    .unwrap()
}

/// Brute force over all `N^T` state paths: (log-likelihood, γ (T×N), best path, best
/// log-probability). `log_path` gives the log-probability of the transitions of a
/// path (−∞ if forbidden), without emissions.
fn brute_force(
    hmm: &Hmm,
    seq: &[f64],
    log_path: &dyn Fn(&[usize]) -> f64,
) -> (f64, Vec<f64>, Vec<usize>, f64) {
    let n = hmm.n_states();
    let d = hmm.dim();
    let t_len = seq.len() / d;
    let loge: Vec<Vec<f64>> = (0..t_len)
        .map(|t| {
            hmm.emissions()
                .iter()
                .map(|g| g.log_pdf(&seq[t * d..(t + 1) * d]).unwrap())
                .collect()
        })
        .collect();
    let mut paths = Vec::new();
    let mut logs = Vec::new();
    let total = n.pow(t_len as u32);
    for code in 0..total {
        let mut c = code;
        let path: Vec<usize> = (0..t_len)
            .map(|_| {
                let s = c % n;
                c /= n;
                s
            })
            .collect();
        let lp = log_path(&path);
        if lp == f64::NEG_INFINITY {
            continue;
        }
        let le: f64 = path.iter().enumerate().map(|(t, &s)| loge[t][s]).sum();
        paths.push(path);
        logs.push(lp + le);
    }
    let ll = log_sum_exp(&logs);
    let mut gamma = vec![0.0; t_len * n];
    for (p, &l) in paths.iter().zip(&logs) {
        let w = (l - ll).exp();
        for (t, &s) in p.iter().enumerate() {
            gamma[t * n + s] += w;
        }
    }
    let (bi, &bl) = logs
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.partial_cmp(b.1).unwrap())
        .unwrap();
    (ll, gamma, paths[bi].clone(), bl)
}

fn full_path_prob(tr: &Transitions) -> impl Fn(&[usize]) -> f64 + '_ {
    move |p: &[usize]| match tr {
        Transitions::Full { initial, matrix } => {
            initial[p[0]] + p.windows(2).map(|w| matrix[w[0]][w[1]]).sum::<f64>()
        }
        _ => unreachable!(),
    }
}

fn left_right_path_prob(tr: &Transitions) -> impl Fn(&[usize]) -> f64 + '_ {
    move |p: &[usize]| {
        let Transitions::LeftRight { stay, next } = tr else {
            unreachable!()
        };
        let n = stay.len() + 1;
        if p[0] != 0 || *p.last().unwrap() != n - 1 {
            return f64::NEG_INFINITY;
        }
        let mut l = 0.0;
        for w in p.windows(2) {
            l += if w[1] == w[0] {
                if w[0] == n - 1 {
                    0.0
                } else {
                    stay[w[0]]
                }
            } else if w[1] == w[0] + 1 {
                next[w[0]]
            } else {
                f64::NEG_INFINITY
            };
        }
        l
    }
}

/// Semantics of the duration model (independent of its pseudo-state graph): the path
/// visits 0, 1, …, N-1 in order, every run has a length in [d_min, d_max], and its
/// probability is Π p_i(d_i).
fn duration_path_prob(tr: &Transitions) -> impl Fn(&[usize]) -> f64 + '_ {
    move |p: &[usize]| {
        let Transitions::Durations {
            d_min,
            d_max,
            log_pmf,
        } = tr
        else {
            unreachable!()
        };
        let mut runs: Vec<(usize, usize)> = Vec::new();
        for &s in p {
            match runs.last_mut() {
                Some(r) if r.0 == s => r.1 += 1,
                _ => runs.push((s, 1)),
            }
        }
        if runs.len() != log_pmf.len() || runs.iter().enumerate().any(|(i, r)| r.0 != i) {
            return f64::NEG_INFINITY;
        }
        runs.iter()
            .map(|&(s, len)| {
                if len < *d_min || len > *d_max {
                    f64::NEG_INFINITY
                } else {
                    log_pmf[s][len - d_min]
                }
            })
            .sum()
    }
}

fn check_against_brute_force(hmm: &Hmm, seq: &[f64], log_path: &dyn Fn(&[usize]) -> f64) {
    let (ll, gamma, best, best_lp) = brute_force(hmm, seq, log_path);
    let mut ws = Workspace::new();
    let l = hmm.log_likelihood(seq, &mut ws).unwrap();
    assert_relative_eq!(l, ll, max_relative = 1e-10, epsilon = 1e-10);
    let post = hmm.posteriors(seq, &mut ws).unwrap();
    assert_relative_eq!(
        post.log_likelihood,
        ll,
        max_relative = 1e-10,
        epsilon = 1e-10
    );
    let n = hmm.n_states();
    for t in 0..post.n_steps {
        let g = post.gamma_at(t);
        assert_relative_eq!(g.iter().sum::<f64>(), 1.0, epsilon = 1e-12);
        let h: f64 = post.hidden_gamma[t * post.n_hidden..(t + 1) * post.n_hidden]
            .iter()
            .sum();
        assert_relative_eq!(h, 1.0, epsilon = 1e-12);
        for i in 0..n {
            assert_relative_eq!(g[i], gamma[t * n + i], epsilon = 1e-10);
        }
    }
    // Σ ξ over all pairs = T - 1 transitions.
    let xi: f64 = post.transition_counts.iter().sum();
    assert_relative_eq!(xi, (post.n_steps - 1) as f64, epsilon = 1e-9);
    let v = hmm.viterbi(seq, &mut ws).unwrap();
    assert_eq!(v.states, best);
    assert_relative_eq!(
        v.log_probability,
        best_lp,
        max_relative = 1e-12,
        epsilon = 1e-12
    );
}

#[test]
fn general_model_matches_brute_force() {
    let tr = Transitions::full(
        &[0.5, 0.3, 0.2],
        &[
            vec![0.6, 0.3, 0.1],
            vec![0.2, 0.5, 0.3],
            vec![0.25, 0.25, 0.5],
        ],
    )
    .unwrap();
    let em = vec![
        full2([0.0, 0.0], [[1.0, 0.3], [0.3, 0.5]]),
        full2([1.0, 0.5], [[0.4, -0.1], [-0.1, 0.8]]),
        full2([-0.5, 1.5], [[0.7, 0.0], [0.0, 0.2]]),
    ];
    let hmm = Hmm::new(em, tr.clone()).unwrap();
    let seq = [0.1, 0.0, 0.9, 0.6, -0.4, 1.2, 0.2, 0.3, 1.1, 0.4];
    check_against_brute_force(&hmm, &seq, &full_path_prob(&tr));
    // Transition counts against brute force (expected number of 0 → 1 moves).
    let (ll, ..) = brute_force(&hmm, &seq, &full_path_prob(&tr));
    let d = 2;
    let t_len = 5;
    let mut c01 = 0.0;
    for code in 0..3usize.pow(5) {
        let mut c = code;
        let p: Vec<usize> = (0..t_len)
            .map(|_| {
                let s = c % 3;
                c /= 3;
                s
            })
            .collect();
        let l = full_path_prob(&tr)(&p)
            + p.iter()
                .enumerate()
                .map(|(t, &s)| {
                    hmm.emissions()[s]
                        .log_pdf(&seq[t * d..(t + 1) * d])
                        .unwrap()
                })
                .sum::<f64>();
        let moves = p.windows(2).filter(|w| w[0] == 0 && w[1] == 1).count();
        c01 += moves as f64 * (l - ll).exp();
    }
    let post = hmm.posteriors(&seq, &mut Workspace::new()).unwrap();
    assert_relative_eq!(post.transition_counts[1], c01, epsilon = 1e-10);
}

#[test]
fn left_right_model_matches_brute_force() {
    let em = vec![
        diag(&[0.0, 0.0], &[0.5, 1.0]),
        diag(&[1.0, 1.0], &[0.3, 0.3]),
        diag(&[2.0, 0.5], &[1.0, 0.4]),
    ];
    let hmm = Hmm::left_right(em, &[0.6, 0.3]).unwrap();
    let tr = hmm.transitions().clone();
    for seq in [
        vec![0.1, 0.2, 0.8, 1.1, 1.2, 0.9, 2.1, 0.4, 1.9, 0.6],
        vec![0.0, 0.0, 2.0, 0.5, 2.0, 0.5, 2.0, 0.5],
        vec![0.0, 0.0, 1.0, 1.0, 2.0, 0.5],
    ] {
        check_against_brute_force(&hmm, &seq, &left_right_path_prob(&tr));
    }
    // T = N: exactly one path.
    let v = hmm
        .viterbi(&[0.0, 0.0, 1.0, 1.0, 2.0, 0.5], &mut Workspace::new())
        .unwrap();
    assert_eq!(v.states, vec![0, 1, 2]);
}

#[test]
fn duration_model_matches_brute_force() {
    let em = vec![
        diag(&[0.0], &[0.5]),
        diag(&[1.0], &[0.3]),
        diag(&[2.5], &[1.0]),
    ];
    // Uniform stays 1..=2 (N = 3, T = 5) and a skewed distribution over 2..=3 (N = 2).
    let hmm = Hmm::left_right_with_durations(em.clone(), 1, 2).unwrap();
    let tr = hmm.transitions().clone();
    check_against_brute_force(&hmm, &[0.1, 0.7, 1.2, 2.0, 2.9], &duration_path_prob(&tr));
    check_against_brute_force(&hmm, &[0.1, 0.7, 1.2, 2.0], &duration_path_prob(&tr));
    let tr = Transitions::Durations {
        d_min: 2,
        d_max: 3,
        log_pmf: vec![
            vec![0.2f64.ln(), 0.8f64.ln()],
            vec![0.7f64.ln(), 0.3f64.ln()],
        ],
    };
    let hmm = Hmm::new(em[..2].to_vec(), tr.clone()).unwrap();
    for seq in [
        vec![0.0, 0.3, 0.6, 0.9, 1.1],
        vec![0.0, 0.3, 0.6, 0.9],
        vec![0.0, 0.3, 0.6, 0.9, 1.1, 1.0],
    ] {
        check_against_brute_force(&hmm, &seq, &duration_path_prob(&tr));
    }
    assert_eq!(hmm.state_of_hidden(), &[0, 0, 0, 1, 1, 1]);
    assert_eq!(hmm.n_hidden(), 6);
    assert_relative_eq!(hmm.expected_durations()[0], 2.8, epsilon = 1e-12);
}

#[test]
fn extreme_log_densities_do_not_underflow() {
    // Data 30-300 standard deviations away: log-densities around -1e4 ... -1e5, where
    // unscaled probabilities underflow; compare with log-space brute force.
    let em = vec![
        diag(&[0.0], &[0.01]),
        diag(&[1.0], &[0.01]),
        diag(&[2.0], &[0.01]),
    ];
    let hmm = Hmm::left_right(em, &[0.5, 0.5]).unwrap();
    let tr = hmm.transitions().clone();
    let seq = [3.0, -2.0, 5.0, 0.5, 1.0];
    let (ll, ..) = brute_force(&hmm, &seq, &left_right_path_prob(&tr));
    assert!(ll < -1000.0);
    check_against_brute_force(&hmm, &seq, &left_right_path_prob(&tr));
    // A state that dominates the emissions but is unreachable at t = 0.
    let seq = [2.0, 2.0, 2.0, 2.0, 2.0];
    check_against_brute_force(&hmm, &seq, &left_right_path_prob(&tr));
}

fn sampled_set(hmm: &Hmm, count: usize, len: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = rng_from_seed(seed);
    (0..count)
        .map(|_| hmm.sample(len, &mut rng).unwrap().observations)
        .collect()
}

fn assert_monotone(lls: &[f64]) {
    for w in lls.windows(2) {
        assert!(
            w[1] >= w[0] - 1e-9 * w[0].abs(),
            "log-likelihood decreased: {} -> {}",
            w[0],
            w[1]
        );
    }
}

#[test]
fn baum_welch_never_decreases_the_likelihood() {
    let truth = Hmm::left_right(
        vec![
            full2([0.0, 0.0], [[0.1, 0.02], [0.02, 0.05]]),
            full2([1.0, 0.5], [[0.05, 0.0], [0.0, 0.05]]),
            full2([1.5, 1.5], [[0.08, -0.03], [-0.03, 0.1]]),
            full2([0.5, 2.0], [[0.05, 0.01], [0.01, 0.05]]),
        ],
        &[0.7, 0.8, 0.6],
    )
    .unwrap();
    let data = sampled_set(&truth, 12, 16, 1);
    let seqs: Vec<&[f64]> = data.iter().map(|s| s.as_slice()).collect();
    for kind in [CovarianceKind::Full, CovarianceKind::Diagonal] {
        // Left-right.
        let mut hmm = Hmm::left_right_from_segments(&seqs, 2, 4, kind, 1e-4).unwrap();
        let bw = BaumWelch {
            max_iterations: 30,
            tolerance: 0.0,
            covariance: kind,
            variance_floor: 1e-4,
            ..Default::default()
        };
        let rep = bw.fit(&mut hmm, &seqs).unwrap();
        assert_eq!(rep.log_likelihoods.len(), rep.iterations + 1);
        assert_monotone(&rep.log_likelihoods);
        assert!(rep.log_likelihoods.last().unwrap() > &rep.log_likelihoods[0]);
        assert!(hmm.is_left_right());
        // Durations (pooled pseudo-state statistics), stays 2..=6.
        let mut hmm =
            Hmm::left_right_with_durations_from_segments(&seqs, 2, 4, 2, 6, kind, 1e-4).unwrap();
        let rep = bw.fit(&mut hmm, &seqs).unwrap();
        assert_monotone(&rep.log_likelihoods);
        assert!(matches!(hmm.transitions(), Transitions::Durations { .. }));
        // General form.
        let mut hmm = Hmm::full_from_segments(&seqs, 2, 4, kind, 1e-4).unwrap();
        let rep = bw.fit(&mut hmm, &seqs).unwrap();
        assert_monotone(&rep.log_likelihoods);
    }
}

#[test]
fn baum_welch_recovers_a_left_right_model() {
    let means = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
    let truth = Hmm::left_right(
        means
            .iter()
            .map(|m| diag(m, &[0.01, 0.02]))
            .collect::<Vec<_>>(),
        &[0.8, 0.75],
    )
    .unwrap();
    // Natural (unconditioned) paths: geometric stays with the true probabilities for
    // the states 0..N-1, a last stay of 1-5 steps (not a parameter of the model: the
    // last state stays with probability 1 and sequences end there).
    let mut rng = rng_from_seed(7);
    let stays = [0.8, 0.75];
    let data: Vec<Vec<f64>> = (0..300)
        .map(|_| {
            let mut path = Vec::new();
            for (i, &p) in stays.iter().enumerate() {
                path.push(i);
                while rng.random::<f64>() < p {
                    path.push(i);
                }
            }
            let last = 1 + (rng.random::<f64>() * 5.0) as usize;
            path.extend(std::iter::repeat_n(2, last));
            path.iter()
                .flat_map(|&s| {
                    truth.emissions()[s]
                        .sample(&mut rng)
                        .unwrap()
                        .as_slice()
                        .to_vec()
                })
                .collect()
        })
        .collect();
    let seqs: Vec<&[f64]> = data.iter().map(|s| s.as_slice()).collect();
    let mut hmm =
        Hmm::left_right_from_segments(&seqs, 2, 3, CovarianceKind::Diagonal, 1e-6).unwrap();
    let bw = BaumWelch {
        covariance: CovarianceKind::Diagonal,
        variance_floor: 1e-6,
        max_iterations: 100,
        ..Default::default()
    };
    let rep = bw.fit(&mut hmm, &seqs).unwrap();
    assert!(rep.converged);
    for (g, m) in hmm.emissions().iter().zip(&means) {
        assert!((g.mean()[0] - m[0]).abs() < 0.02, "{}", g.mean());
        assert!((g.mean()[1] - m[1]).abs() < 0.02, "{}", g.mean());
        assert_relative_eq!(g.covariance()[(0, 0)], 0.01, max_relative = 0.15);
        assert_relative_eq!(g.covariance()[(1, 1)], 0.02, max_relative = 0.15);
    }
    let Transitions::LeftRight { stay, .. } = hmm.transitions() else {
        panic!("not left-right")
    };
    // Standard error of a geometric stay estimate from 300 stays ≈ 0.01.
    assert!((stay[0].exp() - 0.8).abs() < 0.03, "{}", stay[0].exp());
    assert!((stay[1].exp() - 0.75).abs() < 0.03, "{}", stay[1].exp());
}

#[test]
fn fixed_means_stay_fixed() {
    let truth = Hmm::left_right(vec![diag(&[0.0], &[0.1]), diag(&[1.0], &[0.1])], &[0.7]).unwrap();
    let data = sampled_set(&truth, 5, 10, 3);
    let seqs: Vec<&[f64]> = data.iter().map(|s| s.as_slice()).collect();
    let mut hmm =
        Hmm::left_right(vec![diag(&[0.2], &[0.5]), diag(&[0.8], &[0.5])], &[0.5]).unwrap();
    let bw = BaumWelch {
        update_means: false,
        covariance: CovarianceKind::Diagonal,
        max_iterations: 5,
        ..Default::default()
    };
    let rep = bw.fit(&mut hmm, &seqs).unwrap();
    assert_monotone(&rep.log_likelihoods);
    assert_eq!(hmm.emissions()[0].mean()[0], 0.2);
    assert_eq!(hmm.emissions()[1].mean()[0], 0.8);
    assert!(hmm.emissions()[0].covariance()[(0, 0)] < 0.5);
}

fn duration_model(n: usize, dim: usize, d_min: usize, d_max: usize) -> Hmm {
    let em = (0..n)
        .map(|i| {
            let m: Vec<f64> = (0..dim)
                .map(|k| (i as f64) * (1.0 + 0.1 * k as f64))
                .collect();
            diag(&m, &vec![0.04; dim])
        })
        .collect();
    Hmm::left_right_with_durations(em, d_min, d_max).unwrap()
}

#[test]
fn duration_chains_enforce_bounds() {
    let hmm = duration_model(5, 3, 4, 6);
    assert_eq!(hmm.min_len(), 20);
    let mut rng = rng_from_seed(11);
    let mut ws = Workspace::new();
    for len in [20, 23, 25, 30] {
        for _ in 0..20 {
            let s = hmm.sample(len, &mut rng).unwrap();
            let stays = s.stays();
            assert_eq!(stays.len(), 5);
            for (i, &(state, _, l)) in stays.iter().enumerate() {
                assert_eq!(state, i);
                assert!((4..=6).contains(&l), "stay {l}");
            }
            // Viterbi on noisy, badly timed data still respects the bounds.
            let mut x = s.observations.clone();
            for v in &mut x {
                *v += 0.5 * (rng.random::<f64>() - 0.5);
            }
            let v = hmm.viterbi(&x, &mut ws).unwrap();
            for &(_, _, l) in &v.stays() {
                assert!((4..=6).contains(&l), "viterbi stay {l}");
            }
            assert_eq!(v.stays().len(), 5);
        }
    }
    // Too short (< N·d_min) or too long (> N·d_max): impossible.
    let x = vec![0.0; 19 * 3];
    assert!(matches!(
        hmm.log_likelihood(&x, &mut ws),
        Err(Error::ImpossibleSequence { len: 19, .. })
    ));
    assert!(matches!(
        hmm.viterbi(&x, &mut ws),
        Err(Error::ImpossibleSequence { .. })
    ));
    let x = vec![0.0; 31 * 3];
    assert!(matches!(
        hmm.log_likelihood(&x, &mut ws),
        Err(Error::ImpossibleSequence { len: 31, .. })
    ));
    assert!(hmm.log_likelihood(&vec![0.0; 30 * 3], &mut ws).is_ok());
    assert!(matches!(
        hmm.sample(19, &mut rng),
        Err(Error::ImpossibleSequence { .. })
    ));
    // Left-right without durations: at least N samples.
    let lr = Hmm::left_right(vec![diag(&[0.0], &[1.0]); 4], &[0.5; 3]).unwrap();
    assert!(matches!(
        lr.log_likelihood(&[0.0; 3], &mut ws),
        Err(Error::ImpossibleSequence { len: 3, .. })
    ));
    assert!(lr.log_likelihood(&[0.0; 4], &mut ws).is_ok());
}

#[test]
fn paper_sized_duration_model_is_consistent() {
    // 20 states, stays 4-6, 100 × 21 (the paper-02 protocol size).
    let hmm = duration_model(20, 21, 4, 6);
    let mut rng = rng_from_seed(5);
    let s = hmm.sample(100, &mut rng).unwrap();
    let mut ws = Workspace::new();
    let ll = hmm.log_likelihood(&s.observations, &mut ws).unwrap();
    let post = hmm.posteriors(&s.observations, &mut ws).unwrap();
    assert_relative_eq!(ll, post.log_likelihood, max_relative = 1e-12);
    let v = hmm.viterbi(&s.observations, &mut ws).unwrap();
    assert!(v.log_probability <= ll + 1e-9);
    // Viterbi states agree with the sampled states almost everywhere (well separated).
    let agree = v
        .states
        .iter()
        .zip(&s.states)
        .filter(|(a, b)| a == b)
        .count();
    assert!(agree >= 95, "{agree}");
    // Workspace reuse across lengths gives identical results.
    let short = hmm.sample(90, &mut rng).unwrap();
    let a = hmm.log_likelihood(&short.observations, &mut ws).unwrap();
    let b = hmm
        .log_likelihood(&short.observations, &mut Workspace::new())
        .unwrap();
    assert_eq!(a, b);
}

#[test]
fn bad_input_gives_clear_errors() {
    let hmm = Hmm::left_right(vec![diag(&[0.0, 0.0], &[1.0, 1.0]); 2], &[0.5]).unwrap();
    let mut ws = Workspace::new();
    assert!(matches!(
        hmm.log_likelihood(&[], &mut ws),
        Err(Error::Empty { .. })
    ));
    assert!(matches!(
        hmm.log_likelihood(&[0.0; 5], &mut ws),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        hmm.log_likelihood(&[0.0, f64::NAN, 0.0, 0.0], &mut ws),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        hmm.posteriors(&[0.0, f64::INFINITY, 0.0, 0.0], &mut ws),
        Err(Error::NonFinite { .. })
    ));
    // Invalid probabilities.
    assert!(matches!(
        Transitions::left_right(&[1.2]),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        Transitions::left_right(&[f64::NAN]),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        Transitions::full(&[0.5, 0.5], &[vec![0.5, 0.6], vec![0.5, 0.5]]),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        Transitions::full(&[1.0], &[vec![0.5, 0.5]]),
        Err(Error::DimensionMismatch { .. })
    ));
    let bad = Transitions::LeftRight {
        stay: vec![0.1],
        next: vec![f64::NEG_INFINITY],
    };
    assert!(Hmm::new(vec![diag(&[0.0], &[1.0]); 2], bad).is_err());
    assert!(Transitions::durations(3, 0, 2).is_err());
    assert!(Transitions::durations(3, 3, 2).is_err());
    // Emission count and dimension.
    assert!(matches!(
        Hmm::left_right(vec![diag(&[0.0], &[1.0]); 3], &[0.5]),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        Hmm::left_right(
            vec![diag(&[0.0], &[1.0]), diag(&[0.0, 0.0], &[1.0, 1.0])],
            &[0.5]
        ),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        Hmm::left_right(vec![], &[]),
        Err(Error::Empty { .. })
    ));
    // Training: empty set, dimension mismatch, NaN, bad floor, too short.
    let mut h = hmm.clone();
    let bw = BaumWelch::default();
    assert!(matches!(bw.fit(&mut h, &[]), Err(Error::Empty { .. })));
    assert!(matches!(
        bw.fit(&mut h, &[&[0.0, 1.0, 2.0]]),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        bw.fit(&mut h, &[&[0.0, 1.0, f64::NAN, 2.0]]),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        bw.fit(&mut h, &[&[0.0, 1.0]]),
        Err(Error::ImpossibleSequence { .. })
    ));
    let bad_floor = BaumWelch {
        variance_floor: 0.0,
        ..Default::default()
    };
    assert!(matches!(
        bad_floor.fit(&mut h, &[&[0.0; 4]]),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        Hmm::left_right_from_segments(&[], 2, 2, CovarianceKind::Full, 1e-3),
        Err(Error::Empty { .. })
    ));
    assert!(matches!(
        Hmm::left_right_from_segments(&[&[0.0; 6]], 2, 4, CovarianceKind::Full, 1e-3),
        Err(Error::ImpossibleSequence { .. })
    ));
}

#[test]
fn serde_round_trip_validates() {
    let hmm = duration_model(3, 2, 2, 4);
    let json = hmm.to_json().unwrap();
    let back = Hmm::from_json(&json).unwrap();
    assert_eq!(back, hmm);
    let x = hmm.sample(9, &mut rng_from_seed(2)).unwrap().observations;
    let mut ws = Workspace::new();
    assert_eq!(
        back.log_likelihood(&x, &mut ws).unwrap(),
        hmm.log_likelihood(&x, &mut ws).unwrap()
    );
    let full = Hmm::new(
        vec![full2([0.0, 0.0], [[1.0, 0.2], [0.2, 1.0]]); 2],
        Transitions::full(&[0.4, 0.6], &[vec![0.9, 0.1], vec![0.3, 0.7]]).unwrap(),
    )
    .unwrap();
    assert_eq!(Hmm::from_json(&full.to_json().unwrap()).unwrap(), full);
    // A tampered file (probabilities no longer sum to 1) is rejected on load.
    let lr = Hmm::left_right(vec![diag(&[0.0], &[1.0]); 2], &[0.5]).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&lr.to_json().unwrap()).unwrap();
    v["transitions"]["LeftRight"]["stay"][0] = serde_json::json!(-0.1);
    assert!(serde_json::from_value::<Hmm>(v).is_err());
    // A wrong number of emissions as well.
    let mut v: serde_json::Value = serde_json::from_str(&lr.to_json().unwrap()).unwrap();
    v["emissions"].as_array_mut().unwrap().pop();
    assert!(serde_json::from_value::<Hmm>(v).is_err());
}

#[test]
fn sampling_is_deterministic_and_respects_the_end() {
    let hmm = Hmm::left_right(vec![diag(&[0.0], &[1.0]); 3], &[0.9, 0.9]).unwrap();
    let a = hmm.sample(12, &mut rng_from_seed(4)).unwrap();
    let b = hmm.sample(12, &mut rng_from_seed(4)).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.states[0], 0);
    assert_eq!(*a.states.last().unwrap(), 2);
    // Full model: the initial distribution is honoured.
    let full = Hmm::new(
        vec![diag(&[0.0], &[1.0]); 2],
        Transitions::full(&[0.0, 1.0], &[vec![0.5, 0.5], vec![0.5, 0.5]]).unwrap(),
    )
    .unwrap();
    let mut rng = rng_from_seed(9);
    for _ in 0..10 {
        assert_eq!(full.sample(3, &mut rng).unwrap().states[0], 1);
    }
    let _ = DMatrix::<f64>::zeros(1, 1);
}
