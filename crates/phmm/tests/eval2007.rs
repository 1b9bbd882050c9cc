//! The paper-03 protocol (`phmm::eval2007`): the quick run, synthesis at a training
//! position, and the separation of training and test data.

#![allow(clippy::unwrap_used)] // tests may unwrap (CONVENTIONS.md)

use phmm::dataset::{mean_marker_distance, mean_trajectory, Action, Generator, GeneratorParams};
use phmm::eval2007::{generate, run, test_positions, train, Eval2007Config, PAPER_SETTINGS};

#[test]
fn quick_run_completes_with_finite_metrics() {
    let config = Eval2007Config::new(true);
    let out = run(&config).unwrap();
    assert_eq!(out.rows.len(), 2 * config.settings.len());
    for r in &out.rows {
        println!(
            "{:?} {:?}: synth {:.2} ± {:.2} cm, recog {:?}",
            r.setting,
            r.action,
            r.synth.mean_cm,
            r.synth.std_cm,
            r.recog
                .iter()
                .map(|x| (x.sigma_m, x.table.mean_cm, x.fingertip.map(|f| f.mean_cm)))
                .collect::<Vec<_>>()
        );
        assert_eq!(r.synth.n, config.test_positions);
        assert!(r.synth.mean_cm.is_finite() && r.synth.std_cm.is_finite());
        assert!(r.synth_bilinear.mean_cm.is_finite());
        assert_eq!(r.recog.len(), 1 + config.noise_sigmas_m.len());
        for x in &r.recog {
            assert_eq!(x.table.n, config.test_positions * config.test_repetitions);
            assert!(x.table.mean_cm.is_finite() && x.table.std_cm.is_finite());
            assert_eq!(x.fingertip.is_some(), r.action == Action::Pointing);
            if let Some(f) = x.fingertip {
                assert!(f.mean_cm.is_finite() && f.std_cm.is_finite());
            }
        }
        // Sanity bounds far above the paper's ≈ 3 cm, far below chance: synthesis of a
        // reach within 10 cm on average, noise-free recognition within 15 cm.
        assert!(r.synth.mean_cm < 10.0, "{}", r.synth.mean_cm);
        assert!(
            r.recog[0].table.mean_cm < 15.0,
            "{}",
            r.recog[0].table.mean_cm
        );
    }
    for (_, e) in &out.intrinsic {
        assert!(e.path_mean_m.is_finite() && e.stop_mean_m.is_finite());
    }
    assert!((0.0..=100.0).contains(&out.class_rate_pct));
    assert!(out.loglik_us_t100_n20.is_finite() && out.loglik_us_t100_n20 > 0.0);
    assert!(out.recognise_ms.is_finite() && out.recognise_ms > 0.0);
}

#[test]
fn synthesis_at_a_training_position_matches_its_repetitions() {
    // The full protocol's data (9 repetitions); the quick protocol's 6 pointing
    // repetitions of the middle-near exemplar include one with the trunk leaning far
    // forward (a generator outlier, 13 cm from its group's mean movement) that shifts
    // the exemplar's model itself.
    let config = Eval2007Config::new(false);
    let gen = Generator::new(GeneratorParams::herzog2007()).unwrap();
    for action in Action::ALL {
        let data = generate(&config, &gen, action).unwrap();
        let ex = train(&data, &PAPER_SETTINGS[0], &config).unwrap();
        let reps = data.train_repetitions;
        // Mean distance of each exemplar's synthesis to its own repetitions, and to the
        // repetitions of the exemplar farthest away (other side of the table).
        for (i, uv) in data.exemplar_uvs.iter().enumerate() {
            let s = ex.synthesize_affine(*uv).unwrap();
            let far = if uv[0] < 0.5 { i + 2 } else { i - i % 3 };
            // Median over the repetitions, robust to single odd repetitions.
            let median = |k: usize| {
                let mut d: Vec<f64> = (0..reps)
                    .map(|r| mean_marker_distance(&s, &data.train_seqs[k * reps + r]).unwrap())
                    .collect();
                d.sort_by(f64::total_cmp);
                0.5 * (d[(reps - 1) / 2] + d[reps / 2])
            };
            let (own, other) = (median(i), median(far));
            // The repetitions' own spread: median distance to their mean movement.
            let group: Vec<_> = (0..reps)
                .map(|r| data.train_seqs[i * reps + r].clone())
                .collect();
            let mean = mean_trajectory(&group).unwrap();
            let mut d: Vec<f64> = group
                .iter()
                .map(|t| mean_marker_distance(t, &mean).unwrap())
                .collect();
            d.sort_by(f64::total_cmp);
            let spread = 0.5 * (d[(reps - 1) / 2] + d[reps / 2]);
            println!(
                "{action:?} exemplar {i} {uv:?}: own {:.2} cm (spread {:.2}), exemplar {far}: {:.2} cm",
                100.0 * own,
                100.0 * spread,
                100.0 * other
            );
            // A sharp movement with the mean timing is farther from each repetition
            // than their blurred sample mean is (paper 03: synthesis ≈ 2 × intrinsic),
            // but not by much more.
            assert!(
                own < 2.5 * spread,
                "{action:?} {i}: {own} vs spread {spread}"
            );
            if far != i {
                assert!(other > 2.0 * own, "{action:?} {i}: {own} vs {other}");
            }
        }
    }
}

#[test]
fn training_and_test_data_are_independent() {
    let config = Eval2007Config::new(true);
    assert!(config.check().is_ok());
    let seeds = [
        config.train_seed,
        config.test_positions_seed,
        config.test_seed,
        config.noise_seed,
    ];
    for (i, a) in seeds.iter().enumerate() {
        assert!(!seeds[i + 1..].contains(a), "seeds must differ: {seeds:?}");
    }
    // Another base seed moves every stream.
    let other = Eval2007Config::new(true).with_seed(config.seed + 1);
    assert_ne!(other.train_seed, config.train_seed);
    assert_ne!(other.test_seed, config.test_seed);
    // Test positions are random, not the exemplar raster, and the full protocol's
    // first positions are the quick protocol's (one stream).
    let tp = test_positions(&config);
    assert_eq!(tp.len(), config.test_positions);
    let full = test_positions(&Eval2007Config::new(false));
    assert_eq!(&full[..tp.len()], &tp[..]);
    let gen = Generator::new(GeneratorParams::herzog2007()).unwrap();
    let data = generate(&config, &gen, Action::Grasping).unwrap();
    for uv in &data.test_uvs {
        assert!(data
            .exemplar_uvs
            .iter()
            .all(|e| (e[0] - uv[0]).hypot(e[1] - uv[1]) > 1e-6));
    }
    // No test recording equals a training recording.
    for t in &data.test_seqs {
        assert!(data.train_seqs.iter().all(|s| s.values() != t.values()));
    }
}
