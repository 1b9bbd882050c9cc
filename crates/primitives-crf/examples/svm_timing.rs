//! Times SVM training on a JSON data set `{"x": [...], "y": [...]}` (12 features per
//! row), e.g. to compare with libsvm on the same numbers.
//!
//! Run with `cargo run --release -p primitives-crf --example svm_timing -- FILE [C GAMMA]`,
//! or with `--paper07 FILE [C GAMMA]` to first write `FILE`: the scaled training frames
//! of the first leave-one-person-out fold of `cargo xtask eval martinez2008` (people
//! 1–9 of the generated data). libsvm on the same file, for comparison:
//! `python3 -c "import json,time,numpy as n;from sklearn.svm import SVC;d=json.load(open('FILE'));x=n.array(d['x']).reshape(-1,12);t=time.time();SVC(C=10,gamma=2).fit(x,d['y']);print(time.time()-t)"`.

use primitives_crf::svm::{Svm, SvmParams};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("--paper07") {
        args.remove(1);
        let out = args
            .get(1)
            .ok_or("usage: svm_timing --paper07 FILE [C GAMMA]")?;
        write_paper07(out)?;
    }
    let path = args
        .get(1)
        .ok_or("usage: svm_timing [--paper07] FILE [C GAMMA]")?;
    let c: f64 = args.get(2).map_or(Ok(10.0), |s| s.parse())?;
    let gamma: f64 = args.get(3).map_or(Ok(2.0), |s| s.parse())?;
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path)?)?;
    let x: Vec<f64> = v["x"]
        .as_array()
        .ok_or("x")?
        .iter()
        .filter_map(|a| a.as_f64())
        .collect();
    let y: Vec<usize> = v["y"]
        .as_array()
        .ok_or("y")?
        .iter()
        .filter_map(|a| a.as_u64().map(|u| u as usize))
        .collect();
    let k = y.iter().max().map_or(0, |m| m + 1);
    let params = SvmParams {
        c,
        gamma,
        ..SvmParams::default()
    };
    let t0 = Instant::now();
    let (svm, report) = Svm::train_with_report(&x, 12, &y, k, &params)?;
    let dt = t0.elapsed().as_secs_f64();
    let iters: usize = report.pairs.iter().map(|p| p.iterations).sum();
    println!(
        "{} samples, {k} classes: trained in {dt:.3} s ({} threads), {} support vectors, {iters} SMO iterations",
        y.len(),
        rayon::current_num_threads(),
        report.n_support
    );
    let t0 = Instant::now();
    let pred = svm.predict(&x)?;
    let acc = pred.iter().zip(&y).filter(|(a, b)| a == b).count() as f64 / y.len() as f64;
    println!(
        "training accuracy {:.2} %, prediction {:.1} µs per sample",
        100.0 * acc,
        1e6 * t0.elapsed().as_secs_f64() / y.len() as f64
    );
    Ok(())
}

/// Writes the scaled frames of people 1–9 (the first fold's training set).
fn write_paper07(path: &str) -> Result<(), Box<dyn std::error::Error>> {
    use primitives_crf::dataset::{Generator, GeneratorParams};
    use primitives_crf::eval::{SEED_DATA, SEED_PEOPLE};
    use primitives_crf::features::{Preprocessor, Scaler};
    let g = Generator::new(GeneratorParams::default(), SEED_PEOPLE)?;
    let data: Vec<_> = g
        .dataset(SEED_DATA)?
        .into_iter()
        .filter(|d| d.person != 0)
        .collect();
    let pre = Preprocessor::paper07();
    let feats = data
        .iter()
        .map(|d| pre.process(&d.recording))
        .collect::<Result<Vec<_>, _>>()?;
    let scaler = Scaler::fit(&feats.iter().collect::<Vec<_>>())?;
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for (d, f) in data.iter().zip(&feats) {
        x.extend_from_slice(scaler.transform(f)?.as_slice());
        y.extend(d.primitives.iter().map(|p| p.index()));
    }
    std::fs::write(
        path,
        serde_json::to_string(&serde_json::json!({"x": x, "y": y}))?,
    )?;
    Ok(())
}
