use std::path::PathBuf;
use xtask::registry::*;

#[test]
fn selection_by_id_number_and_crate() {
    assert_eq!(select_papers("all").unwrap().len(), PAPERS.len());
    assert_eq!(select_papers("01").unwrap()[0].id, "ude2007");
    assert_eq!(select_papers("ude2007").unwrap()[0].number, "01");
    assert_eq!(select_papers("romero2008").unwrap()[0].krate, "contour-dtw");
    assert_eq!(select_papers("phmm").unwrap().len(), 2);
    assert!(select_papers("99").is_err());
    assert!(select_datasets("nope").is_err());
}

#[test]
fn unimplemented_datasets_say_so() {
    let ctx = EvalContext {
        root: PathBuf::from("/nonexistent"),
        quick: true,
        seed: 1,
        git_commit: "x".into(),
    };
    if let Some(d) = DATASETS.iter().find(|d| d.generate.is_none()) {
        let err = ctx.dataset(d.name).unwrap_err().to_string();
        assert!(err.contains("not implemented yet"), "{err}");
    }
    assert!(ctx.dataset("nope").is_err());
}

#[test]
fn ids_are_unique_and_file_safe() {
    let mut ids: Vec<_> = PAPERS.iter().map(|p| p.id).collect();
    ids.extend(DATASETS.iter().map(|d| d.name));
    let n = ids.len();
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), n);
    assert!(ids
        .iter()
        .all(|s| s.chars().all(|c| c.is_ascii_alphanumeric() || c == '-')));
}
