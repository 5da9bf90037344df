//! Every option of every command, walked: each value-taking option that a command's `--help`
//! lists is given 0, −1, NaN, ±∞, 1e300, the extremes of the integer and float types and the
//! smallest subnormal (and, for options of two or three numbers, those values in every slot),
//! on top of an invocation that succeeds. No run may end outside exit codes 0–99 (a panic is
//! 101, a signal more) or print a panic. Runs are bounded by `--max-memory-mib` and an
//! address-space and CPU-time limit, so a value that would need the whole machine is refused
//! by the program, or shows here as a failure.

#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use microtexture_e2e::workspace;

const VALUES: &[&str] = &[
    "0",
    "-1",
    "nan",
    "inf",
    "-inf",
    "1e300",
    "1.7976931348623157e308",
    "5e-324",
    "4294967296",
    "18446744073709551615",
    "-9223372036854775808",
];

/// Options whose value is two (`x`-separated) or several (`,`-separated) numbers.
const PAIRS: &[&str] = &[
    "--size-mm",
    "--tile-mm",
    "--sizes",
    "--resolution",
    "--simulate-size",
];
const TUPLES: &[&str] = &[
    "--origin-mm",
    "--attractor",
    "--albedo-rgb",
    "--chrome-ball-at-mm",
    "--move-mm",
    "--dent-at-mm",
    "--mpx",
];

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_microtexture"))
}

fn ok(dir: &Path, args: &[&str]) {
    let out = bin().current_dir(dir).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The value-taking long options `--help` of `command` lists.
fn options_of(command: &[&str]) -> Vec<String> {
    let help = bin().args(command).arg("--help").output().unwrap();
    String::from_utf8_lossy(&help.stdout)
        .lines()
        .filter_map(|line| {
            let word = line
                .split_whitespace()
                .skip_while(|w| w.starts_with('-') && w.len() == 3 && w.ends_with(','))
                .collect::<Vec<_>>();
            match word.as_slice() {
                [option, value, ..] if option.starts_with("--") && value.starts_with('<') => {
                    Some(option.to_string())
                }
                _ => None,
            }
        })
        .collect()
}

/// The values walked for `option`.
fn values_of(option: &str) -> Vec<String> {
    let mut values: Vec<String> = VALUES.iter().map(|v| v.to_string()).collect();
    if PAIRS.contains(&option) {
        values.extend(VALUES.iter().map(|v| format!("{v}x{v}")));
        values.extend(VALUES.iter().map(|v| format!("1x{v}")));
    }
    if TUPLES.contains(&option) {
        values.extend(VALUES.iter().map(|v| format!("{v},{v},{v}")));
        // One slot short: refused by the parser whatever the value, so a few suffice.
        values.extend(VALUES[..3].iter().map(|v| format!("{v},{v}")));
        values.extend(VALUES.iter().map(|v| format!("0,0,{v}")));
    }
    values
}

/// A run's outcome that breaks the promise, if any.
fn breach(dir: &Path, args: &[String]) -> Option<String> {
    use std::os::unix::process::CommandExt;
    let mut command = bin();
    command
        .current_dir(dir)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    // SAFETY: setrlimit is async-signal-safe and sets the child's own limits only.
    unsafe {
        command.pre_exec(|| {
            let limit = |resource, value: u64| {
                let rlimit = libc::rlimit {
                    rlim_cur: value as libc::rlim_t,
                    rlim_max: value as libc::rlim_t,
                };
                libc::setrlimit(resource, &rlimit)
            };
            limit(libc::RLIMIT_AS, 8 << 30);
            // A run that would go on for minutes is a hang here, not a result.
            limit(libc::RLIMIT_CPU, 120);
            Ok(())
        });
    }
    let out = command.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(0..=99) if !stderr.contains("panicked") => None,
        code => Some(format!(
            "{args:?}: exit {code:?} ({}): {}",
            out.status,
            stderr.lines().take(3).collect::<Vec<_>>().join(" | ")
        )),
    }
}

#[test]
fn every_option_of_every_command_survives_every_extreme_value() {
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    // Inputs every command's base invocation succeeds on, small so that every value runs.
    let small = ["--width", "96", "--height", "72"];
    ok(dir, &[&["synth", "--out", "capture"], &small[..]].concat());
    ok(
        dir,
        &[
            "reconstruct",
            "capture",
            "--out",
            "texture",
            "--outputs",
            "maps",
            "--quiet",
        ],
    );
    ok(
        dir,
        &["remix", "tile", "texture", "--out", "texture2", "--quiet"],
    );
    ok(dir, &["library", "init", "lib.mtlib"]);
    ok(
        dir,
        &[
            "library",
            "add",
            "lib.mtlib",
            "texture",
            "--material",
            "m",
            "--sample",
            "s",
            "--date",
            "2026-03-01",
        ],
    );
    // A chrome ball of 200 px (smaller ones blur its highlights below full scale).
    let device = [
        "--width",
        "320",
        "--height",
        "240",
        "--pixel-size-mm",
        "0.015",
        "--chrome-ball-diameter-mm",
        "3",
    ];
    for (i, place) in ["-0.3,0.2", "0.3,-0.2", "0.3,0.2"].iter().enumerate() {
        let name = format!("ball_{i}");
        ok(
            dir,
            &[
                &["synth", "--out", &name],
                &device[..],
                &[&format!("--chrome-ball-at-mm={place}")],
            ]
            .concat(),
        );
    }
    ok(
        dir,
        &[
            &[
                "synth",
                "--out",
                "distant",
                "--lights",
                "distant",
                "--chrome-ball-at-mm=0,0",
            ],
            &device[..],
        ]
        .concat(),
    );
    ok(
        dir,
        &[
            &["synth", "--out", "white", "--surface", "white-card"],
            &device[..],
        ]
        .concat(),
    );
    ok(
        dir,
        &[
            "calibrate",
            "ring",
            "ball_0",
            "ball_1",
            "ball_2",
            "--ball-diameter-mm",
            "3",
            "--pixel-size-mm",
            "0.015",
            "--profile",
            "profile.json",
        ],
    );
    let design = workspace()
        .join("samples/designs/box.stl")
        .display()
        .to_string();
    let budget = ["--max-memory-mib", "2048"];
    let bases: Vec<Vec<String>> = [
        vec!["reconstruct", "capture", "--out", "o", "--force", "--quiet"],
        vec!["analyze", "texture", "--out", "o", "--force", "--quiet"],
        vec![
            "remix", "tile", "texture", "--out", "o", "--force", "--quiet",
        ],
        vec![
            "remix",
            "grow",
            "texture",
            "--size-mm",
            "1x1",
            "--method",
            "random-phase",
            "--out",
            "o",
            "--force",
            "--quiet",
        ],
        vec![
            "remix", "blend", "texture", "texture", "--t", "0.5", "--out", "o", "--force",
            "--quiet",
        ],
        vec![
            "remix", "match", "texture", "--sq-um", "2", "--out", "o", "--force", "--quiet",
        ],
        vec![
            "displace",
            &design,
            "--texture",
            "texture",
            "--mapping",
            "box",
            "--tile-mm",
            "5",
            "--max-faces",
            "5000",
            "--out",
            "o.stl",
            "--force",
            "--quiet",
        ],
        vec!["library", "init", "new.mtlib"],
        vec![
            "library",
            "add",
            "lib.mtlib",
            "texture2",
            "--material",
            "m",
            "--name",
            "again",
        ],
        vec!["library", "list", "lib.mtlib"],
        vec![
            "library",
            "show",
            "lib.mtlib",
            "texture",
            "--thumbnail",
            "t.png",
            "--force",
        ],
        vec!["library", "search", "lib.mtlib", "--like", "texture"],
        vec!["library", "check", "lib.mtlib"],
        vec!["library", "remove", "lib.mtlib", "nothing"],
        vec![
            "library",
            "compare",
            "lib.mtlib",
            "texture",
            "texture",
            "--out",
            "o",
            "--force",
        ],
        vec![
            "library",
            "trend",
            "lib.mtlib",
            "--sample",
            "s",
            "--out",
            "o",
            "--force",
        ],
        vec![
            "library",
            "export",
            "lib.mtlib",
            "--csv",
            "o.csv",
            "--force",
        ],
        vec![
            "synth", "--out", "o", "--width", "48", "--height", "36", "--force",
        ],
        vec!["print", "texture", "--out", "o.stl", "--force", "--quiet"],
        vec!["bench", "--no-python", "--sizes", "32x24", "--repeat", "1"],
        vec!["eval-diligent", "no-such-folder"],
        vec![
            "calibrate",
            "lights",
            "distant",
            "--out",
            "o.json",
            "--force",
        ],
        vec![
            "calibrate",
            "ring",
            "ball_0",
            "ball_1",
            "ball_2",
            "--ball-diameter-mm",
            "3",
            "--pixel-size-mm",
            "0.015",
            "--profile",
            "o.json",
            "--force",
        ],
        vec![
            "calibrate",
            "flat",
            "white",
            "--profile",
            "profile.json",
            "--out",
            "o.json",
            "--force",
        ],
        vec!["devices"],
        vec![
            "scan",
            "--profile",
            "profile.json",
            "--simulate",
            "twill",
            "--simulate-size",
            "48x36",
            "--out",
            "o",
            "--force",
            "--quiet",
        ],
    ]
    .into_iter()
    .map(|b| b.into_iter().map(String::from).collect())
    .collect();
    // Every run in its own copy-free working folder: outputs named by a walked value land there.
    let jobs: Vec<(usize, Vec<String>)> = bases
        .iter()
        .enumerate()
        .flat_map(|(b, base)| {
            let words = base
                .iter()
                .take_while(|w| !w.contains('.') && !w.contains('/'))
                .count();
            let command: Vec<&str> = base[..words.min(2)]
                .iter()
                .map(String::as_str)
                .filter(|w| !w.starts_with('-'))
                .collect();
            let command = if ["remix", "library", "calibrate"].contains(&command[0]) {
                command
            } else {
                command[..1].to_vec()
            };
            options_of(&command)
                .into_iter()
                .flat_map(|option| {
                    values_of(&option)
                        .into_iter()
                        .map(move |value| (option.clone(), value))
                })
                .map(|(option, value)| {
                    // The walked option replaces the base's own value of it.
                    let mut args: Vec<String> = Vec::new();
                    let mut skip = false;
                    for word in base {
                        if skip {
                            skip = false;
                            continue;
                        }
                        if *word == option {
                            skip = true;
                            continue;
                        }
                        args.push(word.clone());
                    }
                    args.push(format!("{option}={value}"));
                    if option != "--max-memory-mib" {
                        args.extend(budget.map(String::from));
                    }
                    (b, args)
                })
                .collect::<Vec<_>>()
        })
        .collect();
    // The bases themselves succeed, so that every walked value reaches the option's use.
    for base in &bases {
        let mut args = base.clone();
        args.extend(budget.map(String::from));
        let out = bin().current_dir(dir).args(&args).output().unwrap();
        let expected_failure =
            base[0] == "eval-diligent" || base.starts_with(&["library".into(), "remove".into()]);
        assert!(
            out.status.success() != expected_failure,
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let next = AtomicUsize::new(0);
    let breaches = Mutex::new(Vec::new());
    // Most runs are short and wait on start-up and files: more workers than cores.
    let walk_dirs: Vec<PathBuf> = (0..4)
        .map(|i| {
            let walk = dir.join(format!("walk-{i}"));
            std::fs::create_dir(&walk).unwrap();
            // The inputs, seen from each worker's folder under the same names.
            for input in [
                "capture",
                "texture",
                "texture2",
                "lib.mtlib",
                "ball_0",
                "ball_1",
                "ball_2",
                "distant",
                "white",
                "profile.json",
            ] {
                std::os::unix::fs::symlink(dir.join(input), walk.join(input)).unwrap();
            }
            walk
        })
        .collect();
    std::thread::scope(|scope| {
        for walk in &walk_dirs {
            scope.spawn(|| loop {
                let at = next.fetch_add(1, Ordering::Relaxed);
                let Some((_, args)) = jobs.get(at) else {
                    return;
                };
                if let Some(found) = breach(walk, args) {
                    breaches.lock().unwrap().push(found);
                }
            });
        }
    });
    let breaches = breaches.into_inner().unwrap();
    eprintln!("walked {} runs of {} commands", jobs.len(), bases.len());
    assert!(jobs.len() > 1500, "{} runs", jobs.len());
    assert!(
        breaches.is_empty(),
        "{} breaches:\n{}",
        breaches.len(),
        breaches.join("\n")
    );
}
