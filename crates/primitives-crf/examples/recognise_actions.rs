//! Action recognition from motor primitives end to end (paper 07): generate
//! magnetic-tracker demonstrations of four people, pre-process them, train the
//! primitive SVM and a Format-2 CRF on three people, and recognise the fourth person's
//! actions.
//!
//! Run with `cargo run --release -p primitives-crf --example recognise_actions`.

use primitives_crf::crf::{Crf, CrfSettings, Sequence};
use primitives_crf::dataset::{Generator, GeneratorParams};
use primitives_crf::eval::CrfAttributes;
use primitives_crf::features::{Preprocessor, Scaler};
use primitives_crf::labels::{collapse_runs, primitives_to_actions, Primitive};
use primitives_crf::svm::{Svm, SvmParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let g = Generator::new(
        GeneratorParams {
            people: 4,
            ..GeneratorParams::default()
        },
        1,
    )?;
    let data = g.dataset(2)?;
    let pre = Preprocessor::paper07();
    let feats = data
        .iter()
        .map(|d| pre.process(&d.recording))
        .collect::<Result<Vec<_>, _>>()?;
    let train: Vec<usize> = (0..data.len()).filter(|&k| data[k].person != 3).collect();
    let scaler = Scaler::fit(&train.iter().map(|&k| &feats[k]).collect::<Vec<_>>())?;
    // The primitive SVM on every training frame.
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for &k in &train {
        x.extend_from_slice(scaler.transform(&feats[k])?.as_slice());
        y.extend(data[k].primitives.iter().map(|p| p.index()));
    }
    let params = SvmParams {
        c: 10.0,
        gamma: 1.0,
        ..SvmParams::default()
    };
    let svm = Svm::train(&x, 12, &y, 7, &params)?;
    println!("SVM trained on {} frames", y.len());
    // The CRF over SVM decisions and features, primitive labels (Format 2).
    let mut seqs = Vec::new();
    for &k in &train {
        let f = scaler.transform(&feats[k])?;
        let items = CrfAttributes::PAPER.items(&f, &svm.predict(f.as_slice())?)?;
        seqs.push(Sequence::labelled(
            items,
            data[k].primitives.iter().map(|p| p.index()).collect(),
        ));
    }
    let (crf, report) = Crf::train(
        &seqs,
        7,
        CrfAttributes::PAPER.n_attributes(),
        &CrfSettings::default(),
    )?;
    println!("CRF trained in {} L-BFGS iterations", report.iterations);
    // The held-out person's first demonstrations.
    for d in data.iter().filter(|d| d.person == 3).take(10) {
        let k = data.iter().position(|e| std::ptr::eq(e, d)).unwrap_or(0);
        let f = scaler.transform(&feats[k])?;
        let labels: Vec<Primitive> = crf
            .decode(&CrfAttributes::PAPER.items(&f, &svm.predict(f.as_slice())?)?)?
            .into_iter()
            .map(Primitive::from_index)
            .collect::<Result<_, _>>()?;
        let names: Vec<&str> = collapse_runs(&labels).iter().map(|p| p.name()).collect();
        let actions: Vec<&str> = primitives_to_actions(&labels)
            .iter()
            .map(|a| a.label())
            .collect();
        println!(
            "true {}  →  primitives {:?}  →  actions {:?}",
            d.action.label(),
            names,
            actions
        );
    }
    Ok(())
}
