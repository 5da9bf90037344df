//! The documentation as a reader meets it: the README opens with what the product is, a result,
//! installation and the two commands; its Rust and C examples are the programs the build
//! compiles and the tests run (`rust-core/examples/reconstruct.rs`, `tests/c/readme.c`, run by
//! `tests/ffi.rs`); every relative link of every page leads to a file and, with `#…`, to a
//! heading in it; every page of `docs/` is in its index; every fenced block names its language
//! (so `.ci/readme-commands` knows which blocks are commands).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use microtexture_e2e::workspace;

fn read(path: &str) -> String {
    std::fs::read_to_string(workspace().join(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The documentation: the top-level pages, `docs/` and the other READMEs.
fn pages() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for path in entries {
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "md") {
                out.push(path);
            }
        }
    }
    let root = workspace();
    let mut out: Vec<PathBuf> = [
        "README.md",
        "ARCHITECTURE.md",
        "BENCHMARKS.md",
        "CHANGELOG.md",
        "dotnet-shim/README.md",
        "samples/README.md",
        "samples/firmware/README.md",
    ]
    .iter()
    .map(|p| root.join(p))
    .collect();
    walk(&root.join("docs"), &mut out);
    out
}

/// The fenced blocks of `text`: (info string, body).
fn fenced_blocks(text: &str) -> Vec<(String, String)> {
    let mut blocks = Vec::new();
    let mut open: Option<(String, String)> = None;
    for line in text.lines() {
        let trimmed = line.trim_start();
        match &mut open {
            None if trimmed.starts_with("```") => {
                open = Some((trimmed[3..].trim().to_string(), String::new()));
            }
            Some((info, body)) if trimmed == "```" => {
                blocks.push((std::mem::take(info), std::mem::take(body)));
                open = None;
            }
            Some((_, body)) => {
                body.push_str(line);
                body.push('\n');
            }
            None => {}
        }
    }
    assert!(open.is_none(), "a fenced block is never closed");
    blocks
}

/// `text` without its fenced blocks and inline code spans (links there are not links).
fn prose(text: &str) -> String {
    let mut out = String::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if !fenced {
            let mut code = false;
            for c in line.chars() {
                if c == '`' {
                    code = !code;
                } else if !code {
                    out.push(c);
                }
            }
            out.push('\n');
        }
    }
    out
}

/// The anchor GitHub gives a heading: lower case, spaces to hyphens, punctuation dropped.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// The anchors of `text`: its headings' (repeated headings numbered as GitHub numbers them)
/// and its `<a id="…">`s.
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        }
        if fenced {
            continue;
        }
        // Explicit anchors: `<a id="name"></a>`.
        for (at, _) in line.match_indices("<a id=\"") {
            let rest = &line[at + 7..];
            if let Some(end) = rest.find('"') {
                seen.insert(rest[..end].to_string());
            }
        }
        if !line.starts_with('#') {
            continue;
        }
        let base = anchor(line.trim_start_matches('#'));
        let mut name = base.clone();
        let mut n = 0;
        while seen.contains(&name) {
            n += 1;
            name = format!("{base}-{n}");
        }
        seen.insert(name);
    }
    seen
}

/// The targets of `[text](target)` links in `text`'s prose.
fn link_targets(text: &str) -> Vec<String> {
    let prose = prose(text);
    let mut targets = Vec::new();
    let mut rest = prose.as_str();
    while let Some(at) = rest.find("](") {
        let after = &rest[at + 2..];
        let end = after.find(')').unwrap_or(after.len());
        targets.push(after[..end].trim().to_string());
        rest = &after[end..];
    }
    targets
}

#[test]
fn the_readme_opens_with_the_pitch_a_result_install_and_the_two_commands() {
    let readme = read("README.md");
    let lines: Vec<&str> = readme.lines().collect();
    assert!(
        lines.len() <= 250,
        "the README is a front door: {} lines",
        lines.len()
    );
    let first = lines[..60.min(lines.len())].join("\n");
    for needed in [
        "](docs/images/",
        "## Install",
        "cargo run --release -p microtexture-cli -- reconstruct samples/twill --out out/twill\n",
        "cargo test --workspace --release\n",
    ] {
        assert!(
            first.contains(needed),
            "the README's first 60 lines lack `{needed}`"
        );
    }
    let image = first
        .split("](docs/images/")
        .nth(1)
        .and_then(|r| r.split(')').next())
        .unwrap();
    let image = workspace().join("docs/images").join(image);
    let size = std::fs::metadata(&image)
        .unwrap_or_else(|e| panic!("{}: {e}", image.display()))
        .len();
    assert!(size < 400_000, "a small image: {size} bytes");
}

#[test]
fn the_readme_examples_are_the_programs_the_tests_build_and_run() {
    let readme = read("README.md");
    let blocks = fenced_blocks(&readme);
    let one = |language: &str| -> &str {
        let found: Vec<&str> = blocks
            .iter()
            .filter(|(info, _)| info == language)
            .map(|(_, body)| body.as_str())
            .collect();
        assert_eq!(found.len(), 1, "one ```{language} block in the README");
        found[0]
    };
    assert_eq!(
        one("rust"),
        read("rust-core/examples/reconstruct.rs"),
        "the README's Rust example is rust-core/examples/reconstruct.rs, verbatim"
    );
    assert_eq!(
        one("c"),
        read("tests/c/readme.c"),
        "the README's C example is tests/c/readme.c, verbatim"
    );
}

#[test]
fn every_relative_link_leads_to_a_file_and_heading() {
    let root = workspace();
    let mut broken = Vec::new();
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        let here = page.parent().unwrap();
        let name = page.strip_prefix(&root).unwrap().display().to_string();
        for target in link_targets(&text) {
            if target.contains("://") || target.starts_with("mailto:") || target.is_empty() {
                continue;
            }
            let (file, fragment) = match target.split_once('#') {
                Some((file, fragment)) => (file, Some(fragment)),
                None => (target.as_str(), None),
            };
            let linked = if file.is_empty() {
                page.clone()
            } else {
                here.join(file)
            };
            if !linked.exists() {
                broken.push(format!("{name}: `{target}`: no such file"));
                continue;
            }
            if let Some(fragment) = fragment {
                if linked.extension().is_some_and(|e| e == "md") {
                    let headings = anchors(&std::fs::read_to_string(&linked).unwrap());
                    if !headings.contains(fragment) {
                        broken.push(format!("{name}: `{target}`: no such heading"));
                    }
                }
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn every_page_of_the_docs_is_in_their_index() {
    let root = workspace().join("docs");
    let index = read("docs/README.md");
    let linked: BTreeSet<String> = link_targets(&index)
        .into_iter()
        .map(|t| t.split('#').next().unwrap().to_string())
        .collect();
    let missing: Vec<String> = pages()
        .into_iter()
        .filter_map(|p| p.strip_prefix(&root).ok().map(Path::to_path_buf))
        .map(|p| p.display().to_string())
        .filter(|p| p != "README.md" && !linked.contains(p))
        .collect();
    assert!(
        missing.is_empty(),
        "docs/README.md does not list {missing:?}"
    );
}

#[test]
fn every_fenced_block_names_its_language() {
    let root = workspace();
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        for (info, body) in fenced_blocks(&text) {
            assert!(
                !info.is_empty(),
                "{}: a fenced block without a language (sh, text, json, …): {}",
                page.strip_prefix(&root).unwrap().display(),
                body.lines().next().unwrap_or("")
            );
        }
    }
}
