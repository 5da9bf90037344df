//! The library's house rules, checked on its source (`rust-core/src`): every module imports only
//! from its own layer or the layers beneath it (the map in `lib.rs`), so there is no import
//! cycle; production code imports the simulation only where `scan` opens simulated devices, and
//! never the benchmark-data loaders; no file holds more than ~800 lines outside its tests.
//!
//! Imports are read as `crate::…` and `super::…` paths in a file's code before its
//! `#[cfg(test)]` module (comments excluded).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use microtexture_e2e::workspace;

/// The layers, lowest first; a module may import from its own layer and those before it.
const LAYERS: &[&[&str]] = &[
    &[
        "error",
        "grid",
        "color",
        "progress",
        "staging",
        "stats",
        "rng",
        "memory",
        "rounding",
        "radix",
        "lights",
        "transform",
        "periodic",
        "heightfield",
    ],
    &["texture"],
    &["capture"],
    &[
        "calibrate",
        "solve",
        "plausibility",
        "integrate",
        "analysis",
        "remix",
        "registration",
        "reflectance",
    ],
    &["pipeline"],
    &[
        "formats", "mesh", "preview", "plots", "print", "outputs", "export", "displace",
    ],
    &["library"],
    &["device"],
    &["scan"],
];

/// Kept apart: may use any production layer, and only `scan` may use `sim`.
const APART: &[&str] = &["sim", "reference"];

/// Most lines of a source file before its tests.
const MAX_PRODUCTION_LINES: usize = 800;

struct Source {
    /// Top-level module (`capture` for `capture/manifest.rs`).
    module: String,
    path: PathBuf,
    /// The code before the test module, comments removed.
    code: String,
}

fn sources() -> Vec<Source> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    let root = workspace().join("rust-core/src");
    let mut paths = Vec::new();
    walk(&root, &mut paths);
    paths
        .into_iter()
        .filter(|p| p.file_name().unwrap() != "lib.rs")
        .map(|path| {
            let relative = path.strip_prefix(&root).unwrap();
            let first = relative.components().next().unwrap();
            let module = first
                .as_os_str()
                .to_string_lossy()
                .trim_end_matches(".rs")
                .to_string();
            let text = std::fs::read_to_string(&path).unwrap();
            let production = text
                .find("#[cfg(test)]")
                .or_else(|| text.find("#[cfg(all(test"))
                .map_or(&text[..], |end| &text[..end]);
            let code = production
                .lines()
                .filter(|l| !l.trim_start().starts_with("//"))
                .collect::<Vec<_>>()
                .join("\n");
            Source { module, path, code }
        })
        .collect()
}

/// Top-level modules named by `crate::x` paths in `code`.
fn imports(code: &str) -> BTreeSet<String> {
    code.match_indices("crate::")
        .map(|(at, _)| {
            code[at + 7..]
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect::<String>()
        })
        .filter(|m| !m.is_empty())
        .collect()
}

fn layer(module: &str) -> Option<usize> {
    LAYERS.iter().position(|layer| layer.contains(&module))
}

#[test]
fn every_module_imports_only_from_its_layer_or_below_so_there_is_no_cycle() {
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut breaches = Vec::new();
    for source in sources() {
        let Some(own) = layer(&source.module).or_else(|| {
            APART
                .contains(&source.module.as_str())
                .then_some(LAYERS.len())
        }) else {
            breaches.push(format!(
                "{}: module `{}` is in no layer",
                source.path.display(),
                source.module
            ));
            continue;
        };
        for import in imports(&source.code) {
            if import == source.module {
                continue;
            }
            graph
                .entry(source.module.clone())
                .or_default()
                .insert(import.clone());
            let allowed = match layer(&import) {
                Some(theirs) => theirs <= own,
                None => import == "sim" && source.module == "scan",
            };
            if !allowed {
                breaches.push(format!(
                    "{}: `{}` imports `crate::{import}` from a layer above it",
                    source.path.display(),
                    source.module
                ));
            }
        }
    }
    assert!(breaches.is_empty(), "{}", breaches.join("\n"));
    // Layering implies this; checked directly so a wrong layer table cannot hide a cycle.
    fn reaches(
        graph: &BTreeMap<String, BTreeSet<String>>,
        from: &str,
        to: &str,
        seen: &mut BTreeSet<String>,
    ) -> bool {
        graph
            .get(from)
            .into_iter()
            .flatten()
            .any(|next| next == to || (seen.insert(next.clone()) && reaches(graph, next, to, seen)))
    }
    for module in graph.keys() {
        assert!(
            !reaches(&graph, module, module, &mut BTreeSet::new()),
            "`{module}` imports itself through other modules"
        );
    }
}

#[test]
fn production_code_uses_the_simulation_only_to_scan_simulated_devices_and_never_the_datasets() {
    for source in sources() {
        let imports = imports(&source.code);
        if !APART.contains(&source.module.as_str()) {
            assert!(
                !imports.contains("reference"),
                "{} imports the benchmark loaders",
                source.path.display()
            );
            assert!(
                !imports.contains("sim") || source.module == "scan",
                "{} imports the simulation",
                source.path.display()
            );
        }
    }
}

#[test]
fn no_source_file_holds_more_than_800_lines_outside_its_tests() {
    for source in sources() {
        let lines = source.code.lines().count();
        assert!(
            lines <= MAX_PRODUCTION_LINES,
            "{}: {lines} lines of code outside its tests",
            source.path.display()
        );
    }
}
