//! Exemplar PHMM of pointing movements end to end (paper 02): generate recordings of a
//! seated person pointing at a 3 × 3 raster of table positions, train synchronised
//! exemplar HMMs, synthesize a movement at a new position and recover the pointed-at
//! position of held-out test movements.
//!
//! Run with `cargo run --release -p phmm --example pointing`.

use phmm::dataset::{raster, resample, Action, Generator, GeneratorParams};
use phmm::hmm::{BaumWelch, CovarianceKind, Hmm};
use phmm::recognize::{ExemplarGrid, RecogParams};
use phmm::sync::{train_synchronized, SyncParams};
use phmm::synthesis::synthesize;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let params = GeneratorParams::herzog2008();
    let generator = Generator::new(params.clone())?;
    // 3 × 3 exemplar positions, 10 repetitions each (paper 02's training set).
    let uvs = raster(3, 3)?;
    let train = generator.record_many(Action::Pointing, &uvs, 10, 1)?;
    let seqs: Vec<Vec<f64>> = train
        .iter()
        .map(|r| resample(r, 100).map(|t| t.values().to_vec()))
        .collect::<Result<_, _>>()?;
    let groups: Vec<Vec<&[f64]>> = seqs
        .chunks(10)
        .map(|c| c.iter().map(|s| s.as_slice()).collect())
        .collect();
    let all: Vec<&[f64]> = groups.iter().flatten().copied().collect();
    let dim = seqs[0].len() / 100;
    // 20 states, stays of 4-6 steps, diagonal covariances with a (3 mm)² floor.
    let floor = 9e-6;
    let init = Hmm::left_right_with_durations_from_segments(
        &all,
        dim,
        20,
        4,
        6,
        CovarianceKind::Diagonal,
        floor,
    )?;
    let sync = SyncParams {
        global: BaumWelch {
            covariance: CovarianceKind::Diagonal,
            variance_floor: floor,
            ..BaumWelch::default()
        },
        extra_iterations: 0,
    };
    let t0 = Instant::now();
    let trained = train_synchronized(init, &groups, &sync)?;
    println!(
        "trained 9 aligned exemplar HMMs in {:.2} s",
        t0.elapsed().as_secs_f64()
    );
    let coords = vec![0.0, 0.5, 1.0];
    let grid = ExemplarGrid::new(coords.clone(), coords, trained.exemplars)?;

    // Synthesis at a position between the exemplars.
    let movement = synthesize(&grid.model_at(0.25, 0.75)?, 100, 1.0)?;
    let tip = movement.sample(movement.len() - 1).unwrap_or(&[]);
    println!(
        "synthesized pointing at (u, v) = (0.25, 0.75): {} samples, index tip ends at ({:.3}, {:.3}, {:.3}) m",
        movement.len(),
        tip.get(15).copied().unwrap_or(f64::NAN),
        tip.get(16).copied().unwrap_or(f64::NAN),
        tip.get(17).copied().unwrap_or(f64::NAN),
    );

    // Recognition of held-out movements (own seed).
    let tests = [[0.1, 0.2], [0.4, 0.9], [0.8, 0.5], [0.6, 0.3]];
    let recs = generator.record_many(Action::Pointing, &tests, 1, 2)?;
    let rp = RecogParams::default();
    let mut total_ms = 0.0;
    for r in &recs {
        let seq = resample(r, 100)?.values().to_vec();
        let t0 = Instant::now();
        let rec = grid.recognise(&seq, &rp)?;
        let ms = 1e3 * t0.elapsed().as_secs_f64();
        total_ms += ms;
        let found = params.table_point(rec.u, rec.v);
        let truth = params.table_point(r.table_uv[0], r.table_uv[1]);
        println!(
            "true (u, v) = ({:.2}, {:.2})  recovered ({:.3}, {:.3})  error {:.1} cm  [{} evaluations, {:.1} ms]",
            r.table_uv[0],
            r.table_uv[1],
            rec.u,
            rec.v,
            100.0 * (found - truth).norm(),
            rec.evaluations,
            ms
        );
    }
    println!(
        "mean recognition time {:.1} ms",
        total_ms / recs.len() as f64
    );
    Ok(())
}
