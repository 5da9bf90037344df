//! The reference pages hold what the program does:
//!
//! - `docs/reference/cli.md` is the `--help` of every command and subcommand of the
//!   `microtexture` binary under test, word for word (`REGENERATE=1 cargo test --release -p
//!   microtexture-cli --test reference` rewrites it from the binary);
//! - every field the program writes into `report.json`, `analysis.json` and `haptic.json` —
//!   collected from runs that write each kind of value (every light model, the fitted shading
//!   offset and shared lobe, S- and L-filters, a folder without meshes) — is named in
//!   `docs/reference/outputs.md`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use microtexture_e2e::{twill_sample, workspace};
use serde_json::Value;

fn microtexture() -> Command {
    Command::new(env!("CARGO_BIN_EXE_microtexture"))
}

/// Runs `microtexture ARGS` and returns its standard output; fails on an error.
fn run(args: &[&str]) -> String {
    let output = microtexture()
        .args(args)
        .output()
        .expect("run microtexture");
    assert!(
        output.status.success(),
        "microtexture {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).expect("UTF-8 help")
}

/// The subcommands a help text lists under `Commands:` (without `help`).
fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| l.trim() != "Commands:")
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| *name != "help")
        .map(String::from)
        .collect()
}

/// Where the guide explains a top-level command.
fn guide_of(command: &str) -> Option<(&'static str, &'static str)> {
    Some(match command {
        "reconstruct" => ("Reconstruction and solvers", "../guide/reconstruction.md"),
        "analyze" => ("Texture analysis", "../guide/analysis.md"),
        "remix" => ("Remixing textures", "../guide/remixing.md"),
        "displace" | "print" => ("Displacing and printing", "../guide/displace-and-print.md"),
        "library" => ("The material library", "../guide/library.md"),
        "synth" | "scan" | "devices" => ("Scanning", "../guide/scanning.md"),
        "calibrate" => ("Calibration", "../guide/calibration.md"),
        "gltf" => (
            "Measured materials for rendering",
            "../guide/materials-pbr.md",
        ),
        "bench" => ("Benchmarks", "../../BENCHMARKS.md"),
        "eval-diligent" => ("DiLiGenT and the bunny", "../methods/diligent.md"),
        _ => return None,
    })
}

const CLI_INTRO: &str = "# Command-line reference

Every command of `microtexture` with its options, as `microtexture COMMAND --help` prints them
(this page is generated from the program's help and checked against it by `tests/reference.rs`;
`REGENERATE=1 cargo test --release -p microtexture-cli --test reference` rewrites it). Paths
are relative to the current folder; lengths are in mm, angles in degrees, as the option names
say. Every command exits with status 0 on success and 1 on an error, which it prints to
standard error naming the file, field or option at fault and what was expected; an
interrupted run (Ctrl-C, SIGTERM) exits with 130 and leaves no partial output.

Without installing, `cargo run --release -p microtexture-cli -- COMMAND …` runs the same
program; `cargo install --locked --path cli` installs it.
";

/// The reference page as the binary's help texts make it.
fn cli_reference() -> String {
    let mut page = String::from(CLI_INTRO);
    let mut queue: Vec<Vec<String>> = vec![vec![]];
    while let Some(path) = queue.pop() {
        let mut args: Vec<&str> = path.iter().map(String::as_str).collect();
        args.push("--help");
        let help = run(&args);
        let name = std::iter::once("microtexture")
            .chain(path.iter().map(String::as_str))
            .collect::<Vec<_>>()
            .join(" ");
        let depth = if path.len() <= 1 { "##" } else { "###" };
        page.push_str(&format!("\n{depth} `{name}`\n\n"));
        if path.len() == 1 {
            if let Some((title, link)) = guide_of(&path[0]) {
                page.push_str(&format!("How to use it: [{title}]({link}).\n\n"));
            }
        }
        page.push_str(&format!("```text\n{}\n```\n", help.trim_end()));
        // Depth first, in the order the help lists them.
        for sub in subcommands(&help).into_iter().rev() {
            let mut next = path.clone();
            next.push(sub);
            queue.push(next);
        }
    }
    page
}

#[test]
fn the_cli_reference_is_the_help_of_every_command() {
    let expected = cli_reference();
    let path = workspace().join("docs/reference/cli.md");
    if std::env::var_os("REGENERATE").is_some() {
        std::fs::write(&path, &expected).unwrap();
    }
    let written = std::fs::read_to_string(&path).unwrap_or_default();
    if written != expected {
        let first = written
            .lines()
            .zip(expected.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(written.lines().count().min(expected.lines().count()));
        panic!(
            "docs/reference/cli.md differs from the program's help from line {}: \
             `{}` instead of `{}`; regenerate it with REGENERATE=1 cargo test --release -p \
             microtexture-cli --test reference",
            first + 1,
            written.lines().nth(first).unwrap_or("(end)"),
            expected.lines().nth(first).unwrap_or("(end)")
        );
    }
    for command in [
        "reconstruct",
        "analyze",
        "remix grow",
        "library search",
        "calibrate ring",
    ] {
        assert!(
            expected.contains(&format!("`microtexture {command}`")),
            "{command}"
        );
    }
}

/// The dotted paths of every value in `json` (`a.b`, array elements as `a[].b`).
fn field_paths(json: &Value, prefix: &str, out: &mut BTreeSet<String>) {
    match json {
        Value::Object(map) => {
            for (key, value) in map {
                let path = if prefix.is_empty() {
                    key.clone()
                } else {
                    format!("{prefix}.{key}")
                };
                out.insert(path.clone());
                field_paths(value, &path, out);
            }
        }
        Value::Array(items) => {
            for item in items.iter().filter(|i| i.is_object()) {
                field_paths(item, &format!("{prefix}[]"), out);
            }
        }
        _ => {}
    }
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Fields documented as a group: their own names vary (timing stages, a method's parameters,
/// the reasons of undefined parameters).
const OPEN_FIELDS: &[&str] = &["provenance.parameters.", "timings_ms.", "undefined."];

#[test]
fn every_field_of_the_json_outputs_is_documented() {
    let scratch = tempfile::tempdir().unwrap();
    let dir = |name: &str| -> PathBuf { scratch.path().join(name) };
    let twill = twill_sample();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let reconstruct = |capture: &Path, out: &str, extra: &[&str]| {
        let mut args = vec![
            "reconstruct".to_string(),
            s(capture),
            "--out".into(),
            s(&dir(out)),
            "--quiet".into(),
        ];
        args.extend(extra.iter().map(|a| a.to_string()));
        run(&args.iter().map(String::as_str).collect::<Vec<_>>());
        dir(out).join("report.json")
    };
    let synth = |out: &str, extra: &[&str]| {
        let mut args = vec!["synth", "--out"];
        let target = s(&dir(out));
        args.push(&target);
        args.extend_from_slice(&["--width", "96", "--height", "72"]);
        args.extend_from_slice(extra);
        run(&args);
        dir(out)
    };
    let mut reports = vec![
        reconstruct(&twill, "twill", &[]),
        reconstruct(
            &twill,
            "levelled",
            &[
                "--form",
                "poly:2",
                "--l-filter-mm",
                "2.5",
                "--outputs",
                "maps",
            ],
        ),
    ];
    let rings = synth(
        "rings",
        &[
            "--ring2-radius-mm",
            "12",
            "--ring2-height-mm",
            "10",
            "--specular",
            "0.3",
            "--shininess",
            "60",
        ],
    );
    reports.push(reconstruct(
        &rings,
        "rings-out",
        &["--solver", "robust", "--outputs", "maps"],
    ));
    let grey = synth(
        "grey",
        &[
            "--surface",
            "sandpaper",
            "--specular",
            "0.3",
            "--shininess",
            "60",
            "--albedo-rgb",
            "0.30,0.29,0.27",
        ],
    );
    reports.push(reconstruct(
        &grey,
        "grey-out",
        &["--solver", "auto", "--outputs", "maps"],
    ));
    let distant = synth("distant", &["--lights", "distant"]);
    reports.push(reconstruct(&distant, "distant-out", &["--outputs", "maps"]));
    let points = synth("points", &["--ring-jitter-mm", "0.2"]);
    reports.push(reconstruct(&points, "points-out", &["--outputs", "maps"]));
    run(&[
        "remix",
        "tile",
        &s(&dir("twill")),
        "--out",
        &s(&dir("tile")),
        "--quiet",
    ]);
    reports.push(dir("tile").join("report.json"));
    run(&[
        "analyze",
        &s(&dir("twill")),
        "--out",
        &s(&dir("analysis")),
        "--s-filter-mm",
        "0.05",
        "--l-filter-mm",
        "2.5",
        "--quiet",
    ]);

    let mut fields: BTreeSet<(&str, String)> = BTreeSet::new();
    for report in &reports {
        let mut paths = BTreeSet::new();
        field_paths(&json(report), "", &mut paths);
        // `analysis` is the object of analysis.json, documented there.
        fields.extend(
            paths
                .into_iter()
                .filter(|p| !p.starts_with("analysis."))
                .map(|p| ("report.json", p)),
        );
    }
    for (file, name) in [
        ("analysis.json", "analysis.json"),
        ("haptic.json", "haptic.json"),
    ] {
        let mut paths = BTreeSet::new();
        field_paths(&json(&dir("analysis").join(name)), "", &mut paths);
        fields.extend(paths.into_iter().map(|p| (file, p)));
    }
    assert!(fields.contains(&("report.json", "shading_offset.pixels".into())));
    assert!(fields.contains(&("report.json", "shared_lobe.shininess".into())));
    assert!(fields.contains(&("report.json", "light_model.positions_mm".into())));
    assert!(fields.contains(&("analysis.json", "filters.S.sigma_mm".into())));

    let page = std::fs::read_to_string(workspace().join("docs/reference/outputs.md")).unwrap();
    let missing: Vec<String> = fields
        .iter()
        .filter(|(_, path)| {
            !OPEN_FIELDS
                .iter()
                .any(|open| path.starts_with(open) || path.contains(&format!(".{open}")))
        })
        .filter(|(_, path)| !page.contains(&format!("`{path}`")))
        .map(|(file, path)| format!("{file}: `{path}`"))
        .collect();
    assert!(
        missing.is_empty(),
        "docs/reference/outputs.md does not name {} fields the program writes:\n{}",
        missing.len(),
        missing.join("\n")
    );
}
