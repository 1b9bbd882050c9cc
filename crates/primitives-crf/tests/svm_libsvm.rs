//! The SVM against libsvm itself: `tests/fixtures/libsvm_oracle.json` holds libsvm's
//! solutions (scikit-learn 1.9.1's bundled libsvm) of every pair problem of four data
//! sets, written by `tests/fixtures/make_libsvm_fixture.py` (conventions there:
//! class `i` of pair `(i, j)` is +1, `f(x) = Σ αₖyₖ K(xₖ, x) − ρ`). With libsvm's `f32`
//! kernel storage our SMO follows libsvm's path: the same support vectors, the same
//! iteration counts, coefficients and decisions to rounding; the multi-class votes
//! give libsvm's predictions. The `f64` storage is checked against libsvm's tight
//! (tolerance 10⁻¹⁰) solutions, which do not depend on the path.

#![allow(clippy::unwrap_used)]

use primitives_crf::svm::{solve_binary, Precision, Svm, SvmParams, SvmWorkspace};
use serde_json::Value;

fn fixture() -> Value {
    let text = include_str!("fixtures/libsvm_oracle.json");
    serde_json::from_str(text).unwrap()
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn usizes(v: &Value) -> Vec<usize> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap() as usize)
        .collect()
}

fn matrix(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().flat_map(f64s).collect()
}

struct Case {
    name: String,
    dim: usize,
    n_classes: usize,
    x: Vec<f64>,
    y: Vec<usize>,
    x_test: Vec<f64>,
    params: SvmParams,
    json: Value,
}

fn cases() -> Vec<Case> {
    fixture()["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| Case {
            name: c["name"].as_str().unwrap().to_owned(),
            dim: c["dim"].as_u64().unwrap() as usize,
            n_classes: c["n_classes"].as_u64().unwrap() as usize,
            x: matrix(&c["x"]),
            y: usizes(&c["y"]),
            x_test: matrix(&c["x_test"]),
            params: SvmParams {
                c: c["C"].as_f64().unwrap(),
                gamma: c["gamma"].as_f64().unwrap(),
                tol: c["tol"].as_f64().unwrap(),
                shrinking: c["shrinking"].as_bool().unwrap(),
                ..SvmParams::default()
            },
            json: c.clone(),
        })
        .collect()
}

/// The pair problem of `(i, j)` in libsvm's row order.
fn pair_problem(case: &Case, pair: &Value) -> (Vec<usize>, Vec<f64>, Vec<f64>) {
    let idx = usizes(&pair["train_indices"]);
    let i = pair["i"].as_u64().unwrap() as usize;
    let mut x = Vec::new();
    for &k in &idx {
        x.extend_from_slice(&case.x[k * case.dim..(k + 1) * case.dim]);
    }
    let y = idx
        .iter()
        .map(|&k| if case.y[k] == i { 1.0 } else { -1.0 })
        .collect();
    (idx, x, y)
}

#[test]
fn pair_solutions_follow_libsvm() {
    for case in cases() {
        for pair in case.json["pairs"].as_array().unwrap() {
            let (idx, x, y) = pair_problem(&case, pair);
            let sol = solve_binary(&x, case.dim, &y, &case.params).unwrap();
            let name = format!("{} ({}, {})", case.name, pair["i"], pair["j"]);
            // Support vectors: the same samples, same coefficients, same ρ.
            let mut support: Vec<(usize, f64)> = idx
                .iter()
                .zip(&sol.alpha)
                .zip(&y)
                .filter(|((_, a), _)| **a > 0.0)
                .map(|((&k, a), yy)| (k, a * yy))
                .collect();
            support.sort_by_key(|s| s.0);
            let want_sv = usizes(&pair["support"]);
            let want_coef = f64s(&pair["alpha_y"]);
            let got_sv: Vec<usize> = support.iter().map(|s| s.0).collect();
            assert_eq!(got_sv, want_sv, "{name}: support vectors");
            for ((_, c), w) in support.iter().zip(&want_coef) {
                assert!(
                    (c - w).abs() <= 1e-9 * (1.0 + w.abs()),
                    "{name}: coefficient {c} vs libsvm {w}"
                );
            }
            let rho = pair["rho"].as_f64().unwrap();
            assert!(
                (sol.rho - rho).abs() <= 1e-9 * (1.0 + rho.abs()),
                "{name}: ρ {} vs {rho}",
                sol.rho
            );
            assert_eq!(
                sol.iterations as u64,
                pair["n_iter"].as_u64().unwrap(),
                "{name}: iterations"
            );
            let obj = pair["dual_objective_f32_q"].as_f64().unwrap();
            assert!(
                (sol.objective - obj).abs() <= 1e-7 * obj.abs().max(1.0),
                "{name}: objective"
            );
        }
    }
}

#[test]
fn exact_storage_reaches_the_tight_optimum() {
    for case in cases() {
        for pair in case.json["pairs"].as_array().unwrap() {
            let (_, x, y) = pair_problem(&case, pair);
            let tight = &pair["tight"];
            let p = SvmParams {
                tol: tight["tol"].as_f64().unwrap(),
                precision: Precision::F64,
                ..case.params.clone()
            };
            let sol = solve_binary(&x, case.dim, &y, &p).unwrap();
            let obj = tight["dual_objective"].as_f64().unwrap();
            assert!(
                (sol.objective - obj).abs() <= 1e-8 * obj.abs().max(1.0),
                "{} ({}, {}): objective {} vs libsvm {obj}",
                case.name,
                pair["i"],
                pair["j"],
                sol.objective
            );
            // libsvm's tight ρ carries its f32 rounding of Q (≈ 1e-6 here).
            let rho = tight["rho"].as_f64().unwrap();
            assert!(
                (sol.rho - rho).abs() <= 1e-5 * (1.0 + rho.abs()),
                "{} ({}, {}): rho {} vs {rho}",
                case.name,
                pair["i"],
                pair["j"],
                sol.rho
            );
        }
    }
}

#[test]
fn multiclass_decisions_and_votes_equal_libsvm() {
    for case in cases() {
        let svm = Svm::train(&case.x, case.dim, &case.y, case.n_classes, &case.params).unwrap();
        let mc = &case.json["multiclass"];
        assert_eq!(
            svm.predict(&case.x_test).unwrap(),
            usizes(&mc["predict_test"]),
            "{}: test predictions",
            case.name
        );
        assert_eq!(
            svm.predict(&case.x).unwrap(),
            usizes(&mc["predict_train"]),
            "{}: training predictions",
            case.name
        );
        let mut ws = SvmWorkspace::new();
        let want = mc["decision_ovo_test"].as_array().unwrap();
        for (t, row) in case.x_test.chunks_exact(case.dim).zip(want) {
            let got = svm.decision_values(t, &mut ws).unwrap().to_vec();
            for (g, w) in got.iter().zip(f64s(row)) {
                assert!(
                    (g - w).abs() <= 1e-8 * (1.0 + w.abs()),
                    "{}: decision {g} vs libsvm {w}",
                    case.name
                );
            }
        }
    }
}
