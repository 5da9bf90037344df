//! The library's house rules, checked on its source (`rust-core/src`): every module imports only
//! from its own layer or the layers beneath it (the map in `lib.rs`), so there is no import
//! cycle; production code imports the simulation only where `scan` opens simulated devices, and
//! never the benchmark-data loaders; no file holds more than ~800 lines outside its tests.
//!
//! Within a layer and within a module, files form no circle either: no file of `rust-core/src`
//! or of the C ABI (`ffi/src`) imports itself through other files. A module's own parts — its
//! submodules, which it declares and whose items it re-exports — are not imports of it; every
//! other path is.
//!
//! Imports are read as `crate::…` and `super::…` paths (and `use` groups `crate::{a, b::c}`) in
//! a file's code before its `#[cfg(test)]` module (comments excluded).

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
        "input",
        "budget",
        "stats",
        "rng",
        "memory",
        "rounding",
        "radix",
        "lights",
        "transform",
        "periodic",
        "heightfield",
        "fill",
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
        "characteristics",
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

/// Circles between files known and owed a fix, each as its files sorted: the test fails when one
/// of them no longer exists, so that the list shrinks with the code. A block's solve, the
/// shading offset's estimate and the solution they fill use each other's items.
const KNOWN_FILE_CIRCLES: &[&[&str]] = &[&["solve::block", "solve::offset", "solve::solution"]];

/// The Rust files under `root` by module path (`solve::robust` for `solve/robust.rs`,
/// `integrate` for `integrate.rs` or `integrate/mod.rs`), each with its code before its tests,
/// comments removed; `lib.rs` left out.
fn file_modules(root: &Path) -> BTreeMap<String, (PathBuf, String)> {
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
    let mut paths = Vec::new();
    walk(root, &mut paths);
    paths
        .into_iter()
        .filter(|p| p.strip_prefix(root).unwrap() != Path::new("lib.rs"))
        .map(|path| {
            let relative = path.strip_prefix(root).unwrap().with_extension("");
            let mut parts: Vec<String> = relative
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            if parts.last().is_some_and(|last| last == "mod") {
                parts.pop();
            }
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
            (parts.join("::"), (path, code))
        })
        .collect()
}

/// The paths that start at `at` in `code` (just after `crate::` or `super::`), each prefixed by
/// `prefix`: `a::b::C` gives `prefix::a::b::C`; a group `{a, b::{c, d}}` gives each of its
/// paths.
fn paths_at(code: &str, at: usize, prefix: &str, out: &mut Vec<String>) {
    let rest = &code[at..];
    if let Some(group) = rest.strip_prefix('{') {
        let mut depth = 0usize;
        let mut start = 0;
        for (i, c) in group.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    paths_at_item(code, at + 1 + start, i - start, prefix, out);
                    return;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    paths_at_item(code, at + 1 + start, i - start, prefix, out);
                    start = i + 1;
                }
                _ => {}
            }
        }
        return;
    }
    let path: String = rest
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == ':')
        .collect();
    let path = path.trim_end_matches(':');
    let joined = if prefix.is_empty() {
        path.to_string()
    } else {
        format!("{prefix}::{path}")
    };
    if rest[path.len()..].starts_with("::{") {
        paths_at(code, at + path.len() + 2, &joined, out);
    } else {
        out.push(joined);
    }
}

/// One item of a group, `len` bytes from `at`, whitespace trimmed.
fn paths_at_item(code: &str, at: usize, len: usize, prefix: &str, out: &mut Vec<String>) {
    let item = &code[at..at + len];
    let trimmed = item.trim_start();
    if !trimmed.trim().is_empty() {
        paths_at(code, at + (item.len() - trimmed.len()), prefix, out);
    }
}

/// The files `module`'s code imports, as module paths of `known`: each `crate::` path and
/// `super::` path resolved to the deepest file it names, the module itself and its own parts
/// left out.
fn file_imports(module: &str, code: &str, known: &BTreeSet<String>) -> BTreeSet<String> {
    let own: Vec<&str> = if module.is_empty() {
        Vec::new()
    } else {
        module.split("::").collect()
    };
    let mut paths = Vec::new();
    for (at, _) in code.match_indices("crate::") {
        let before = code[..at].chars().next_back();
        if !before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == '$') {
            paths_at(code, at + "crate::".len(), "", &mut paths);
        }
    }
    for (at, _) in code.match_indices("super::") {
        let before = code[..at].chars().next_back();
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':') {
            continue; // the second `super::` of a chain, read with the first
        }
        let mut ups = 0;
        let mut after = at;
        while code[after..].starts_with("super::") {
            ups += 1;
            after += "super::".len();
        }
        let base = own[..own.len().saturating_sub(ups)].join("::");
        paths_at(code, after, &base, &mut paths);
    }
    let mut files = BTreeSet::new();
    for path in paths {
        let parts: Vec<&str> = path.split("::").collect();
        let Some(file) = (1..=parts.len())
            .rev()
            .map(|n| parts[..n].join("::"))
            .find(|candidate| known.contains(candidate))
        else {
            continue;
        };
        let own_part = file == module || file.starts_with(&format!("{module}::"));
        if !own_part {
            files.insert(file);
        }
    }
    files
}

/// The circles of `graph`: each strongly connected set of two or more files, sorted (Tarjan).
fn circles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct State<'g> {
        graph: &'g BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'g str, usize>,
        low: BTreeMap<&'g str, usize>,
        stack: Vec<&'g str>,
        found: Vec<Vec<String>>,
    }
    fn visit<'g>(state: &mut State<'g>, node: &'g str) {
        let next = state.index.len();
        state.index.insert(node, next);
        state.low.insert(node, next);
        state.stack.push(node);
        for to in state.graph.get(node).into_iter().flatten() {
            let to = to.as_str();
            if !state.index.contains_key(to) {
                visit(state, to);
                let low = state.low[node].min(state.low[to]);
                state.low.insert(node, low);
            } else if state.stack.contains(&to) {
                let low = state.low[node].min(state.index[to]);
                state.low.insert(node, low);
            }
        }
        if state.low[node] == state.index[node] {
            let mut members = Vec::new();
            while let Some(top) = state.stack.pop() {
                members.push(top.to_string());
                if top == node {
                    break;
                }
            }
            if members.len() > 1 {
                members.sort();
                state.found.push(members);
            }
        }
    }
    let mut state = State {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        found: Vec::new(),
    };
    for node in graph.keys() {
        if !state.index.contains_key(node.as_str()) {
            visit(&mut state, node);
        }
    }
    state.found
}

/// The file-level import graph of the crate whose sources are under `root`.
fn file_graph(root: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let files = file_modules(root);
    let known: BTreeSet<String> = files.keys().cloned().collect();
    files
        .iter()
        .map(|(module, (_, code))| (module.clone(), file_imports(module, code, &known)))
        .collect()
}

#[test]
fn the_file_graph_is_read_as_written() {
    let known: BTreeSet<String> = ["a", "a::b", "a::c", "d", "d::e"]
        .into_iter()
        .map(String::from)
        .collect();
    let code = "use crate::d::e::{X, Y};\nuse crate::{d, a::c::{self, Z}};\nuse super::c::W;\n\
                let v = crate::a::b::f(super::super::d::G);\nmacro_rules! m { () => { $crate::d } }";
    let imports = file_imports("a::b", code, &known);
    assert_eq!(
        imports,
        ["a::c", "d", "d::e"]
            .into_iter()
            .map(String::from)
            .collect(),
        "a::b's imports"
    );
    // A module's own parts are not its imports.
    assert!(file_imports("d", "use crate::d::e::X;", &known).is_empty());
    let graph: BTreeMap<String, BTreeSet<String>> = [
        ("a", vec!["b"]),
        ("b", vec!["c"]),
        ("c", vec!["a", "d"]),
        ("d", vec![]),
        ("e", vec!["e"]),
    ]
    .into_iter()
    .map(|(from, to)| (from.into(), to.into_iter().map(String::from).collect()))
    .collect();
    assert_eq!(circles(&graph), vec![vec!["a", "b", "c"]]);
}

#[test]
fn no_file_of_the_library_imports_itself_through_others() {
    let found = circles(&file_graph(&workspace().join("rust-core/src")));
    let known: Vec<Vec<String>> = KNOWN_FILE_CIRCLES
        .iter()
        .map(|circle| circle.iter().map(|m| m.to_string()).collect())
        .collect();
    let new: Vec<_> = found.iter().filter(|c| !known.contains(c)).collect();
    assert!(
        new.is_empty(),
        "import circles between files of rust-core/src (move what both need beneath them): {new:?}"
    );
    for circle in &known {
        assert!(
            found.contains(circle),
            "{circle:?} is no longer a circle: remove it from KNOWN_FILE_CIRCLES"
        );
    }
}

/// The C ABI's files beneath every area: they import one another only.
const FFI_BASE: &[&str] = &["status", "handle", "c_enum", "shared"];

#[test]
fn the_c_abi_files_import_down_from_their_areas_to_the_base_and_never_in_a_circle() {
    let graph = file_graph(&workspace().join("ffi/src"));
    assert!(graph.contains_key("texture") && graph.contains_key("shared"));
    for base in FFI_BASE {
        let above: Vec<_> = graph[*base]
            .iter()
            .filter(|m| !FFI_BASE.contains(&m.as_str()))
            .collect();
        assert!(
            above.is_empty(),
            "ffi/src/{base}.rs is beneath the areas but imports {above:?}"
        );
    }
    let found = circles(&graph);
    assert!(
        found.is_empty(),
        "import circles between files of ffi/src (a function belongs beside the types it takes; \
         a type several areas use, in shared.rs): {found:?}"
    );
}
