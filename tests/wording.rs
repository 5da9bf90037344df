//! The product speaks of itself only: its documentation, code comments, command-line help,
//! output and error messages describe what it does, never how it was developed. Every file of
//! the product — all that git tracks but the tests (`tests/`, `ffi/tests/`, the C# tests), the
//! CI scripts (`.ci/`, `.github/`) and the history (`CHANGELOG.md`) — is searched for
//!
//! - references to issues: "issue 15", "issues 11, 12", "#17" (a `#` and 1–4 digits after a
//!   space or bracket; `#3` in backticks, a record id, is not one);
//! - development diary: "this stop", "this session", "this VM", "since then", "target met",
//!   "targets met", "not met";
//! - dated entries: a day and a month ("18 Dec", "(24 December)", "Dec 24"), unless a time of
//!   day follows (a time stamp, as file formats hold them);
//! - the path of the test data beside the clone (`../shared`), outside the tests' own code
//!   (a source file's `#[cfg(test)]` module), the benchmark scripts of `bench/` that CI runs
//!   with it, and the `<!-- needs ../shared -->` markers of `.ci/readme-commands`.

use std::path::{Path, PathBuf};
use std::process::Command;

use microtexture_e2e::workspace;

/// Folders and files that are not the product's (paths relative to the workspace, `/`-separated).
const NOT_PRODUCT: &[&str] = &[
    "tests/",
    "ffi/tests/",
    "dotnet-shim/MicroTexture.Native.Tests/",
    "dotnet-shim/MicroTexture.Grasshopper.Tests/",
    ".ci/",
    ".github/",
    "CHANGELOG.md",
    "Cargo.lock",
];

/// Where `../shared` may be named: scripts CI runs beside the data.
const MAY_NAME_THE_DATA: &[&str] = &["bench/"];

const PHRASES: &[&str] = &[
    "this stop",
    "this session",
    "this vm",
    "since then",
    "target met",
    "targets met",
    "not met",
];

/// Months as a date writes them: abbreviated or in full, capitalised.
const MONTHS: &[&str] = &[
    "Jan",
    "Feb",
    "Mar",
    "Apr",
    "May",
    "Jun",
    "Jul",
    "Aug",
    "Sep",
    "Sept",
    "Oct",
    "Nov",
    "Dec",
    "January",
    "February",
    "March",
    "April",
    "June",
    "July",
    "August",
    "September",
    "October",
    "November",
    "December",
];

/// The files git tracks (or, outside a checkout, every file but build output).
fn tracked_files() -> Vec<PathBuf> {
    let root = workspace();
    let listed = Command::new("git")
        .arg("ls-files")
        .arg("-z")
        .current_dir(&root)
        .output();
    if let Some(out) = listed.ok().filter(|o| o.status.success()) {
        return String::from_utf8_lossy(&out.stdout)
            .split('\0')
            .filter(|name| !name.is_empty())
            .map(PathBuf::from)
            .filter(|name| root.join(name).is_file())
            .collect();
    }
    fn walk(root: &Path, dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy();
            if path.is_dir() {
                if !["target", "out", ".git", "bin", "obj"].contains(&name.as_ref()) {
                    walk(root, &path, out);
                }
            } else {
                out.push(path.strip_prefix(root).unwrap().to_owned());
            }
        }
    }
    let mut out = Vec::new();
    walk(&root, &root, &mut out);
    out
}

/// What is wrong with `line`, if anything: the rule it breaks. `may_name_data`: the line is in
/// test code or a script CI runs with the data.
fn offence(line: &str, may_name_data: bool) -> Option<String> {
    let lower = line.to_lowercase();
    if let Some(found) = issue_reference(&lower) {
        return Some(format!("names an issue ({found})"));
    }
    if let Some(phrase) = PHRASES.iter().find(|p| contains_words(&lower, p)) {
        return Some(format!("development diary (\"{phrase}\")"));
    }
    if let Some(date) = dated(line) {
        return Some(format!("a dated entry ({date})"));
    }
    if !may_name_data && lower.replace(DATA_MARKER, "").contains("../shared") {
        return Some("names the test data's path (../shared)".into());
    }
    None
}

/// The marker of `.ci/readme-commands` before a block that needs the data: syntax, not text.
const DATA_MARKER: &str = "<!-- needs ../shared -->";

/// `phrase` in `text` as whole words.
fn contains_words(text: &str, phrase: &str) -> bool {
    text.match_indices(phrase).any(|(at, _)| {
        let before = text[..at].chars().next_back();
        let after = text[at + phrase.len()..].chars().next();
        !before.is_some_and(char::is_alphanumeric) && !after.is_some_and(char::is_alphanumeric)
    })
}

/// "issue 15", "issues 11, 12", "issue #3" or " #17" in lower-case `text`.
fn issue_reference(text: &str) -> Option<String> {
    for (at, _) in text.match_indices("issue") {
        if text[..at]
            .chars()
            .next_back()
            .is_some_and(char::is_alphanumeric)
        {
            continue;
        }
        let rest = &text[at + "issue".len()..];
        let rest = rest.strip_prefix('s').unwrap_or(rest);
        let rest = rest.trim_start();
        let rest = rest.strip_prefix('#').unwrap_or(rest);
        if rest.starts_with(|c: char| c.is_ascii_digit()) {
            return Some(text[at..].chars().take(16).collect());
        }
    }
    let bytes = text.as_bytes();
    for (at, _) in text.match_indices('#') {
        let before = at.checked_sub(1).map(|i| bytes[i]);
        if !before.is_none_or(|b| b.is_ascii_whitespace() || b == b'(' || b == b'[') {
            continue;
        }
        let digits = bytes[at + 1..]
            .iter()
            .take_while(|b| b.is_ascii_digit())
            .count();
        let after = bytes.get(at + 1 + digits);
        if (1..=4).contains(&digits) && !after.is_some_and(|b| b.is_ascii_alphanumeric()) {
            return Some(text[at..at + 1 + digits].to_string());
        }
    }
    None
}

/// A day and a month in `text` ("18 Dec", "24 December", "Dec 24"), case as written — unless a
/// time of day follows, which makes it a time stamp of the kind files and logs hold
/// (`Mon Apr 19 11:40:13 2021`, a file format's example), not an entry of a diary.
fn dated(text: &str) -> Option<String> {
    let mut words: Vec<(usize, &str)> = Vec::new();
    let mut start = None;
    for (at, c) in text.char_indices().chain([(text.len(), ' ')]) {
        match (c.is_alphanumeric(), start) {
            (true, None) => start = Some(at),
            (false, Some(from)) => {
                words.push((from, &text[from..at]));
                start = None;
            }
            _ => {}
        }
    }
    let is_day = |w: &str| w.len() <= 2 && w.parse::<u32>().is_ok_and(|d| (1..=31).contains(&d));
    let is_month = |w: &str| MONTHS.contains(&w);
    let time_follows = |end: usize| {
        let rest = text[end..].trim_start();
        let hours = rest.chars().take_while(char::is_ascii_digit).count();
        (1..=2).contains(&hours)
            && rest[hours..].starts_with(':')
            && rest[hours + 1..].starts_with(|c: char| c.is_ascii_digit())
    };
    words.windows(2).find_map(|pair| {
        let ((_, first), (at, second)) = (pair[0], pair[1]);
        let date = (is_day(first) && is_month(second)) || (is_month(first) && is_day(second));
        (date && !time_follows(at + second.len())).then(|| format!("{first} {second}"))
    })
}

#[test]
fn the_rules_catch_what_they_are_for_and_nothing_else() {
    for bad in [
        "(see issue 15's bar)",
        "Issues 11, 12: polish",
        "fixes #17.",
        "issue #3",
        "This stop (18 Dec): faster",
        "measured on 24 Dec",
        "(24 December)",
        "Dec 24, on the VM",
        "measured on 23 Dec: 0.62°",
        "the ≥ 10× target is **not met**",
        "since then the run",
        "in this session",
        "data in ../shared/data",
        "Target met.",
    ] {
        assert!(offence(bad, false).is_some(), "not caught: {bad}");
    }
    for fine in [
        "a record's id (`#3`, as `library list` shows)",
        "#[derive(Debug)]",
        "colour \"#000000\"",
        "#include <stdio.h>",
        "--date 2026-03-01",
        "## 2. Refine",
        "the tissue 15 mm",
        "<!-- needs ../shared -->",
        "a block after `<!-- needs ../shared -->` runs with the data",
        "met the 1 µm bound",
        "a dome of 24 decimetres",
        "the date as text (`Mon Apr 19 11:40:13 2021`)",
    ] {
        assert_eq!(offence(fine, false), None, "flagged: {fine}");
    }
    assert_eq!(offence("data in ../shared/data", true), None);
}

#[test]
fn the_product_speaks_of_itself_only() {
    let root = workspace();
    let mut hits = Vec::new();
    for name in tracked_files() {
        let relative = name.to_string_lossy().replace('\\', "/");
        if NOT_PRODUCT.iter().any(|p| relative.starts_with(p)) {
            continue;
        }
        let Ok(text) = std::fs::read_to_string(root.join(&name)) else {
            continue; // not text: images, fonts, archives
        };
        let data_script = MAY_NAME_THE_DATA.iter().any(|p| relative.starts_with(p));
        // A Rust source's tests (its `#[cfg(test)]` module) may name the data.
        let tests_from = relative
            .ends_with(".rs")
            .then(|| text.find("#[cfg(test)]"))
            .flatten()
            .map(|at| text[..at].lines().count());
        for (index, line) in text.lines().enumerate() {
            let in_tests = tests_from.is_some_and(|first| index >= first);
            if let Some(rule) = offence(line, data_script || in_tests) {
                hits.push(format!("{relative}:{}: {rule}: {}", index + 1, line.trim()));
            }
        }
    }
    assert!(
        hits.is_empty(),
        "{} lines speak of the project's development rather than of the product:\n{}",
        hits.len(),
        hits.join("\n")
    );
}
