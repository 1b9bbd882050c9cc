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
