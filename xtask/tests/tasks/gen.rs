use anyhow::Result;
use std::path::Path;
use xtask::gen::*;

#[test]
fn fnv_known_answers() {
    // Reference values of FNV-1a 64 (Fowler/Noll/Vo test suite).
    assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
    assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
}

fn toy(dir: &Path, seed: u64) -> Result<serde_json::Value> {
    std::fs::create_dir_all(dir.join("sub"))?;
    std::fs::write(dir.join("a.txt"), format!("seed {seed}"))?;
    std::fs::write(dir.join("sub/b.txt"), "b")?;
    Ok(serde_json::json!({"n": 2}))
}

fn failing(dir: &Path, _: u64) -> Result<serde_json::Value> {
    std::fs::write(dir.join("partial.txt"), "half")?;
    anyhow::bail!("generator failed")
}

#[test]
fn generation_is_deterministic_and_failures_keep_the_old_dataset() {
    let out = tempfile::tempdir().unwrap();
    let m1 = generate_one("toy", 1, toy, out.path(), 3).unwrap();
    let m2 = generate_one("toy", 1, toy, out.path(), 3).unwrap();
    assert_eq!(m1, m2);
    assert_eq!(m1.files.len(), 2);
    assert!(m1.files.contains_key("sub/b.txt"));
    let m3 = generate_one("toy", 1, toy, out.path(), 4).unwrap();
    assert_ne!(m1.files["a.txt"], m3.files["a.txt"]);
    // A failing generator leaves the previous dataset and no temporary directory.
    assert!(generate_one("toy", 1, failing, out.path(), 3).is_err());
    let names: Vec<_> = std::fs::read_dir(out.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(names, vec!["toy".to_string()]);
    assert_eq!(
        std::fs::read_to_string(out.path().join("toy/a.txt")).unwrap(),
        "seed 4"
    );
    assert!(out.path().join("toy/manifest.json").exists());
}

#[test]
fn ensure_reuses_current_datasets_and_regenerates_stale_ones() {
    let out = tempfile::tempdir().unwrap();
    let m = ensure("toy", 1, toy, out.path(), 3).unwrap();
    let a = out.path().join("toy/a.txt");
    // Reused while the content is unchanged (rewriting identical bytes is fine)...
    std::fs::write(out.path().join("toy/sub/b.txt"), "b").unwrap();
    assert_eq!(ensure("toy", 1, toy, out.path(), 3).unwrap(), m);
    // ...an edited file is noticed and regenerated...
    std::fs::write(&a, "edited").unwrap();
    ensure("toy", 1, toy, out.path(), 3).unwrap();
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "seed 3");
    // ...and another seed or generator version regenerates.
    let v2 = ensure("toy", 2, toy, out.path(), 3).unwrap();
    assert_eq!(v2.generator_version, 2);
    let m5 = ensure("toy", 1, toy, out.path(), 5).unwrap();
    assert_eq!(m5.seed, 5);
    assert_ne!(manifest_hash(&m5).unwrap(), manifest_hash(&m).unwrap());
}
