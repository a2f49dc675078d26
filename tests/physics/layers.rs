//! The layers of `src/lib.rs`, held by the code: each module uses only the
//! layers below it, and the physics (`linalg`, `fem`, `aeolian`, `optimise`)
//! knows nothing of the input layer, JSON or files.

use std::path::{Path, PathBuf};

/// Lowest first; a module may use only those before it.
const LAYERS: [&str; 10] = [
    "model",
    "linalg",
    "fem",
    "aeolian",
    "optimise",
    "catalogue",
    "input",
    "plot",
    "operations",
    "service",
];

/// What the physics must not name: the input layer, JSON, the file system.
const FORBIDDEN_IN_PHYSICS: [&str; 7] = [
    "crate::input",
    "serde_json",
    "std::fs",
    "include_str!",
    "include_bytes!",
    "File::open",
    "read_to_string",
];

fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files.extend(rust_files(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            files.push(path);
        }
    }
    files
}

/// The files of a layer: `src/<layer>.rs` and everything under
/// `src/<layer>/` (a module may be either, or both: `operations.rs` with its
/// submodules in `operations/`).
fn layer_files(layer: &str) -> Vec<PathBuf> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    let file = src.join(format!("{layer}.rs"));
    if file.is_file() {
        files.push(file);
    }
    let dir = src.join(layer);
    if dir.is_dir() {
        files.extend(rust_files(&dir));
    }
    files
}

/// Lines of code, comments dropped.
fn code_lines(path: &Path) -> Vec<(usize, String)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.split("//").next().unwrap_or("").to_string()))
        .collect()
}

/// Whether code names the crate's module `module`: `crate::module`, a
/// `path` climbing out of a layer (`super::super::module`), or a
/// `use crate::{…, module, …}` group, which may span lines.
fn names_module(code: &str, module: &str) -> bool {
    if code.contains(&format!("crate::{module}"))
        || code.contains(&format!("super::super::{module}"))
    {
        return true;
    }
    code.split("crate::{").skip(1).any(|group| {
        group
            .split('}')
            .next()
            .unwrap_or("")
            .split(',')
            .any(|item| item.trim().split("::").next() == Some(module))
    })
}

#[test]
fn every_layer_uses_only_the_layers_below_it() {
    let mut violations = Vec::new();
    for (rank, layer) in LAYERS.iter().enumerate() {
        let above = &LAYERS[rank + 1..];
        for file in layer_files(layer) {
            let code: Vec<String> = code_lines(&file).into_iter().map(|(_, l)| l).collect();
            let code = code.join("\n");
            for higher in above {
                if names_module(&code, higher) {
                    violations.push(format!("{}: {layer} uses {higher}", file.display()));
                }
            }
        }
    }
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

#[test]
fn the_physics_reads_no_json_and_no_files() {
    let mut violations = Vec::new();
    for layer in ["linalg", "fem", "aeolian", "optimise"] {
        for file in layer_files(layer) {
            for (n, line) in code_lines(&file) {
                for word in FORBIDDEN_IN_PHYSICS {
                    if line.contains(word) {
                        violations.push(format!("{}:{n}: {word}", file.display()));
                    }
                }
            }
        }
    }
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

#[test]
fn every_layer_has_files() {
    for layer in LAYERS {
        assert!(!layer_files(layer).is_empty(), "no files for layer {layer}");
    }
}

#[test]
fn a_layer_is_its_file_and_its_folder() {
    let files = layer_files("operations");
    for name in ["operations.rs", "text.rs"] {
        assert!(
            files.iter().any(|f| f.ends_with(name)),
            "{name} not in the operations layer: {files:?}"
        );
    }
}
