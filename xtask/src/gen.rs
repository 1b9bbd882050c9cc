//! `cargo xtask gen`: deterministic dataset generation with manifests.
//!
//! Each dataset is generated into a fresh temporary directory beside its target,
//! gets a `manifest.json` (generator, parameters, seed, version, a content hash per
//! file), and only then replaces `datasets/generated/<name>/`, so a failed run never
//! destroys a previous dataset.

use crate::registry::Dataset;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The manifest written beside every generated dataset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Dataset name.
    pub dataset: String,
    /// Generator (crate and function).
    pub generator: String,
    /// Version of the workspace that generated it.
    pub version: String,
    /// Version of the generator (the registry's [`crate::registry::Dataset::version`]).
    pub generator_version: u32,
    /// Base seed.
    pub seed: u64,
    /// Generator parameters as it reports them.
    pub parameters: serde_json::Value,
    /// FNV-1a 64-bit hash (hex) of each file, by path relative to the dataset.
    pub files: BTreeMap<String, String>,
}

/// FNV-1a, 64 bit: a content fingerprint for manifests (not a cryptographic hash).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Hashes every file under `dir` (recursively), keyed by relative path with `/`.
pub fn hash_files(dir: &Path) -> Result<BTreeMap<String, String>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<String, String>) -> Result<()> {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .with_context(|| format!("listing {}", dir.display()))?
            .collect::<std::io::Result<_>>()?;
        entries.sort_by_key(|e| e.file_name());
        for e in entries {
            let p = e.path();
            if p.is_dir() {
                walk(base, &p, out)?;
            } else {
                let rel = p
                    .strip_prefix(base)
                    .unwrap_or(&p)
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect::<Vec<_>>()
                    .join("/");
                if rel == "manifest.json" {
                    continue;
                }
                let bytes =
                    std::fs::read(&p).with_context(|| format!("reading {}", p.display()))?;
                out.insert(rel, format!("{:016x}", fnv1a64(&bytes)));
            }
        }
        Ok(())
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out)?;
    Ok(out)
}

/// Generates the selected datasets into `out_dir/<name>/`.
pub fn run(datasets: &[&Dataset], out_dir: &Path, seed: u64) -> Result<()> {
    let mut generated = 0;
    let bar = crate::report::progress(datasets.len() as u64, "generating datasets");
    for d in datasets {
        bar.inc(1);
        let Some(generate) = d.generate else {
            println!(
                "{:<18} not implemented yet (issue #{}): {}",
                d.name, d.issue, d.description
            );
            continue;
        };
        let manifest = generate_one(d.name, d.version, generate, out_dir, seed)?;
        println!(
            "{:<18} {} file(s) in {}",
            d.name,
            manifest.files.len(),
            out_dir.join(d.name).display()
        );
        generated += 1;
    }
    bar.finish_and_clear();
    println!("gen: {generated} dataset(s) generated");
    Ok(())
}

/// Generates one dataset (see the module doc for the replace-on-success rule).
pub fn generate_one(
    name: &str,
    generator_version: u32,
    generate: crate::registry::GenFn,
    out_dir: &Path,
    seed: u64,
) -> Result<Manifest> {
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let tmp = out_dir.join(format!(".{name}.tmp-{}", std::process::id()));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp)?;
    }
    std::fs::create_dir_all(&tmp)?;
    let result = (|| -> Result<Manifest> {
        let parameters = generate(&tmp, seed).with_context(|| format!("generating {name}"))?;
        let manifest = Manifest {
            dataset: name.to_string(),
            generator: format!("{name} (cargo xtask gen)"),
            version: env!("CARGO_PKG_VERSION").to_string(),
            generator_version,
            seed,
            parameters,
            files: hash_files(&tmp)?,
        };
        let json = serde_json::to_string_pretty(&manifest)? + "\n";
        std::fs::write(tmp.join("manifest.json"), json)?;
        Ok(manifest)
    })();
    match result {
        Ok(manifest) => {
            let target = out_dir.join(name);
            if target.exists() {
                std::fs::remove_dir_all(&target)
                    .with_context(|| format!("removing old {}", target.display()))?;
            }
            std::fs::rename(&tmp, &target)
                .with_context(|| format!("moving dataset into {}", target.display()))?;
            Ok(manifest)
        }
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            Err(e)
        }
    }
}

/// The dataset `name` in `out_dir`, generated now unless a dataset with a valid
/// manifest of the same seed, workspace version and generator version is already
/// there (files re-hashed, so an edited or truncated file triggers regeneration).
/// This is how `cargo xtask eval` generates its default datasets on demand.
pub fn ensure(
    name: &str,
    generator_version: u32,
    generate: crate::registry::GenFn,
    out_dir: &Path,
    seed: u64,
) -> Result<Manifest> {
    let dir = out_dir.join(name);
    if let Ok(text) = std::fs::read_to_string(dir.join("manifest.json")) {
        if let Ok(m) = serde_json::from_str::<Manifest>(&text) {
            let current = m.seed == seed
                && m.generator_version == generator_version
                && m.version == env!("CARGO_PKG_VERSION")
                && hash_files(&dir).is_ok_and(|files| files == m.files);
            if current {
                return Ok(m);
            }
        }
    }
    generate_one(name, generator_version, generate, out_dir, seed)
}

/// A fingerprint of a manifest (FNV-1a of its JSON) for evaluation reports.
pub fn manifest_hash(m: &Manifest) -> Result<String> {
    Ok(format!(
        "{:016x}",
        fnv1a64(serde_json::to_string(m)?.as_bytes())
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
