//! The crate graph of docs/architecture.md, checked on the manifests: dependencies
//! point down only (core ← robot-model ← method crates ← the demo pipeline ← xtask /
//! oac-tests), and no method crate depends on another method crate.

use std::path::Path;

/// Layer of each workspace package: a package may depend only on lower layers.
fn layer(name: &str) -> Option<u8> {
    match name {
        "oac-core" => Some(0),
        "robot-model" => Some(1),
        "splines-lwr" | "phmm" | "mocap-pf" | "gepf" | "contour-dtw" | "primitives-crf" => Some(2),
        // The end-to-end demo composes the method crates (issue #10).
        "oac-demo" => Some(3),
        "xtask" | "oac-tests" => Some(4),
        _ => None,
    }
}

/// Workspace packages named in the dependency sections of a manifest.
fn workspace_deps(manifest: &str) -> Vec<(String, String)> {
    let mut section = String::new();
    let mut out = Vec::new();
    for line in manifest.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            section = line.trim_matches(['[', ']']).to_string();
            // `[dependencies.foo]` / `[target.'cfg(..)'.dev-dependencies.foo]` tables.
            if let Some((table, dep)) = section.rsplit_once('.') {
                if table.ends_with("dependencies") && layer(dep).is_some() {
                    out.push((table.to_string(), dep.to_string()));
                }
            }
            continue;
        }
        let is_dep_section = section.ends_with("dependencies");
        if !is_dep_section || line.starts_with('#') || line.is_empty() {
            continue;
        }
        let key = line
            .split(['=', '.', ' '])
            .next()
            .unwrap_or("")
            .trim()
            .to_string();
        if layer(&key).is_some() {
            out.push((section.clone(), key));
        }
    }
    out
}

fn package_name(manifest: &str) -> String {
    manifest
        .lines()
        .find_map(|l| l.trim().strip_prefix("name = "))
        .map(|s| s.trim_matches('"').to_string())
        .expect("every manifest names its package")
}

#[test]
fn dependencies_point_down_only() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let mut manifests = vec![root.join("xtask/Cargo.toml"), root.join("tests/Cargo.toml")];
    for e in std::fs::read_dir(root.join("crates")).unwrap() {
        manifests.push(e.unwrap().path().join("Cargo.toml"));
    }
    let mut checked = 0;
    for path in manifests {
        let text = std::fs::read_to_string(&path).unwrap();
        let name = package_name(&text);
        let own = layer(&name).unwrap_or_else(|| {
            panic!("{name} has no layer: add it here and to docs/architecture.md")
        });
        for (section, dep) in workspace_deps(&text) {
            let dep_layer = layer(&dep).unwrap();
            assert!(
                dep_layer < own,
                "{name} (layer {own}) depends on {dep} (layer {dep_layer}) in [{section}]: dependencies must point down"
            );
        }
        checked += 1;
    }
    assert_eq!(checked, 11, "expected 9 crates + xtask + oac-tests");
}

#[test]
fn the_parser_sees_dependencies() {
    let m = "[package]\nname = \"phmm\"\n[dependencies]\noac-core.workspace = true\ngepf = { path = \"x\" }\n[dev-dependencies]\nrobot-model.workspace = true\n[dependencies.splines-lwr]\nworkspace = true\n";
    assert_eq!(
        workspace_deps(m),
        vec![
            ("dependencies".to_string(), "oac-core".to_string()),
            ("dependencies".to_string(), "gepf".to_string()),
            ("dev-dependencies".to_string(), "robot-model".to_string()),
            ("dependencies".to_string(), "splines-lwr".to_string()),
        ]
    );
    assert_eq!(package_name(m), "phmm");
}
