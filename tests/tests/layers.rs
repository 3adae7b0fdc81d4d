//! mko-core's module structure: each layer uses only the layers below it, a layer folder's
//! `mod.rs` only declares and re-exports (its files import each other by their own paths, never
//! through the re-exports), and no two files of a folder import each other in a circle.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use mko_tests::repo;

/// The layers, lowest first.
const LAYERS: [&str; 11] =
    ["error", "model", "kinematics", "linalg", "problem", "solve", "io", "synth", "trial", "calibrate", "report"];

/// Folders whose `mod.rs` holds the layer's own types (as the model and the kinematics' free
/// functions do): exempt from the declare-and-re-export rule.
const TYPE_FOLDERS: [&str; 2] = ["model", "kinematics"];

fn src() -> PathBuf {
    repo().join("crates/mko-core/src")
}

/// Every source file below `dir`, relative to `src()`.
fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p.strip_prefix(src()).unwrap().to_path_buf());
        }
    }
}

/// Test-only files (unit tests and their helpers) are not part of the layering.
fn is_test(rel: &Path) -> bool {
    let name = rel.file_stem().unwrap().to_str().unwrap();
    name == "testing" || name == "tests" || name.ends_with("_tests")
}

/// The code of `text` without comments (line comments, doc comments).
fn code(text: &str) -> String {
    text.lines().map(|l| l.split("//").next().unwrap()).collect::<Vec<_>>().join("\n")
}

/// The paths `crate::a::b::...` referenced, as their segments.
fn crate_paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for (i, _) in code.match_indices("crate::") {
        if i > 0 && code[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_') {
            continue; // e.g. `mko_crate::`
        }
        let rest = &code[i + "crate::".len()..];
        let mut segs = Vec::new();
        let mut s = rest;
        loop {
            let end = s.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(s.len());
            if end == 0 {
                break;
            }
            segs.push(s[..end].to_string());
            s = &s[end..];
            if let Some(t) = s.strip_prefix("::") {
                s = t;
            } else {
                break;
            }
        }
        if !segs.is_empty() {
            out.push(segs);
        }
    }
    out
}

fn layer_of(rel: &Path) -> &'static str {
    let first = rel.components().next().unwrap().as_os_str().to_str().unwrap();
    let first = first.strip_suffix(".rs").unwrap_or(first);
    LAYERS.iter().find(|l| **l == first).unwrap_or_else(|| panic!("{}: not in a layer", rel.display()))
}

#[test]
fn layers_only_use_the_layers_below() {
    let mut all = Vec::new();
    files(&src(), &mut all);
    let rank = |l: &str| LAYERS.iter().position(|x| *x == l);
    let mut upward = Vec::new();
    let mut checked = 0;
    for rel in all.iter().filter(|r| !is_test(r) && r.as_path() != Path::new("lib.rs")) {
        let layer = layer_of(rel);
        let text = code(&std::fs::read_to_string(src().join(rel)).unwrap());
        for p in crate_paths(&text) {
            let Some(r) = rank(&p[0]) else { continue }; // crate-root re-exports (`crate::Model`)
            checked += 1;
            if r > rank(layer).unwrap() {
                upward.push(format!("{} ({layer}) uses crate::{}", rel.display(), p.join("::")));
            }
        }
    }
    assert!(checked > 100, "only {checked} references found: is the scan broken?");
    assert!(upward.is_empty(), "upward imports:\n{}", upward.join("\n"));
}

#[test]
fn layer_folders_import_by_file_and_without_circles() {
    let mut all = Vec::new();
    files(&src(), &mut all);
    let mut problems = Vec::new();
    let mut folders = 0;
    for folder in LAYERS.iter().filter(|l| src().join(l).is_dir()) {
        folders += 1;
        let members: Vec<PathBuf> = all
            .iter()
            .filter(|r| r.starts_with(folder) && r.components().count() == 2 && !is_test(r))
            .cloned()
            .collect();
        let subs: BTreeSet<String> = members
            .iter()
            .map(|r| r.file_stem().unwrap().to_str().unwrap().to_string())
            .chain(all.iter().filter(|r| r.starts_with(folder) && r.components().count() == 3).map(|r| {
                r.components().nth(1).unwrap().as_os_str().to_str().unwrap().to_string()
                // a sub-folder
            }))
            .filter(|s| s != "mod")
            .collect();
        let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for rel in &members {
            let stem = rel.file_stem().unwrap().to_str().unwrap().to_string();
            let text = std::fs::read_to_string(src().join(rel)).unwrap();
            if stem == "mod" {
                if TYPE_FOLDERS.contains(folder) {
                    continue;
                }
                // declarations, re-exports and attributes only
                for l in code(&text).lines().map(str::trim).filter(|l| !l.is_empty()) {
                    let ok = ["mod ", "pub mod ", "pub(crate) mod ", "pub use ", "pub(crate) use ", "#[cfg(test)]"]
                        .iter()
                        .any(|p| l.starts_with(p));
                    if !ok {
                        problems.push(format!("{folder}/mod.rs defines more than modules and re-exports: `{l}`"));
                    }
                }
                continue;
            }
            let code = code(&text);
            for p in crate_paths(&code) {
                if p[0] != *folder || p.len() < 2 {
                    continue;
                }
                if subs.contains(&p[1]) {
                    if p[1] != stem {
                        edges.entry(stem.clone()).or_default().insert(p[1].clone());
                    }
                } else if !TYPE_FOLDERS.contains(folder) {
                    problems.push(format!(
                        "{} imports crate::{} through {folder}'s re-exports",
                        rel.display(),
                        p.join("::")
                    ));
                }
            }
        }
        // circles among the folder's files
        fn visit(
            n: &str,
            edges: &BTreeMap<String, BTreeSet<String>>,
            state: &mut BTreeMap<String, u8>,
            path: &mut Vec<String>,
            out: &mut Vec<String>,
        ) {
            match state.get(n) {
                Some(2) => return,
                Some(1) => {
                    out.push(format!("circle: {} -> {n}", path.join(" -> ")));
                    return;
                }
                _ => {}
            }
            state.insert(n.to_string(), 1);
            path.push(n.to_string());
            for m in edges.get(n).into_iter().flatten() {
                visit(m, edges, state, path, out);
            }
            path.pop();
            state.insert(n.to_string(), 2);
        }
        let mut state = BTreeMap::new();
        for n in edges.keys() {
            visit(n, &edges, &mut state, &mut Vec::new(), &mut problems);
        }
    }
    assert!(folders >= 6, "only {folders} layer folders found");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
