//! The memory budget of every command, end to end: each estimates its peak before any work
//! (its refusal under `--max-memory-mib` names the amount), stays under that estimate (the
//! child's peak resident memory, `wait4`) without overestimating it by more than half, and under
//! an address-space limit below its estimate (`ulimit -v`) refuses cleanly before any work,
//! leaving no output, lock or staging. A capture of 8 × 8000² 8-bit images over the budget is
//! refused before anything is decoded, naming what it would need.

#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use microtexture_e2e::{twill_sample, workspace};

/// A run of the binary: exit code, stderr and peak resident memory (MiB); under `RLIMIT_AS`
/// `address_space` bytes when given. The child is reaped by `wait4`, which gives its peak.
#[allow(clippy::zombie_processes)]
fn run(args: &[String], address_space: Option<u64>) -> (i32, String, f64) {
    use std::os::unix::process::CommandExt;
    let mut command = Command::new(env!("CARGO_BIN_EXE_microtexture"));
    command
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    // Always a pre-exec step, so the child is forked rather than spawned sharing this
    // process's memory: a spawned child's peak (`ru_maxrss`) starts from this process's own
    // peak, a forked one's from its resident memory at the fork, which stays small here.
    // SAFETY: setrlimit is async-signal-safe and only sets the child's own limit.
    unsafe {
        command.pre_exec(move || {
            let Some(limit) = address_space else {
                return Ok(());
            };
            let rlimit = libc::rlimit {
                rlim_cur: limit as libc::rlim_t,
                rlim_max: libc::RLIM_INFINITY,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &rlimit) == 0 {
                Ok(())
            } else {
                Err(std::io::Error::last_os_error())
            }
        });
    }
    let mut child = command.spawn().expect("run microtexture");
    let mut stderr = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut stderr, &mut text).unwrap();
        text
    });
    let mut status = 0;
    // SAFETY: a zeroed rusage is valid and wait4 fills it for this child, waited for only here.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    assert!(unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut usage) } > 0);
    let code = if libc::WIFEXITED(status) {
        libc::WEXITSTATUS(status)
    } else {
        128 + libc::WTERMSIG(status)
    };
    (
        code,
        reader.join().unwrap(),
        usage.ru_maxrss as f64 / 1024.0,
    )
}

/// The MiB a refusal names.
fn needed_mib(stderr: &str) -> Option<f64> {
    let at = stderr.find("needs about ")? + "needs about ".len();
    stderr[at..].split_whitespace().next()?.parse().ok()
}

fn s(path: &Path) -> String {
    path.display().to_string()
}

fn hidden(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with('.'))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn every_command_stays_under_its_estimate_and_refuses_below_it_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let texture = dir.path().join("texture");
    let (code, stderr, _) = run(
        &[
            "reconstruct",
            &s(&twill_sample()),
            "--out",
            &s(&texture),
            "--quiet",
        ]
        .map(String::from),
        None,
    );
    assert_eq!(code, 0, "{stderr}");
    let library = dir.path().join("lib.mtlib");
    run(&["library".into(), "init".into(), s(&library)], None);
    let out = |name: &str| s(&dir.path().join("outputs").join(name));
    let design = s(&workspace().join("samples/designs/box.stl"));
    let (capture, t) = (s(&twill_sample()), s(&texture));
    let commands: Vec<Vec<String>> = [
        vec!["reconstruct", &capture, "--out", &out("rec")],
        vec![
            "reconstruct",
            &capture,
            "--reflectance",
            "--out",
            &out("rec-reflectance"),
        ],
        vec!["analyze", &t, "--out", &out("an")],
        vec!["remix", "tile", &t, "--out", &out("tile")],
        vec![
            "remix",
            "grow",
            &t,
            "--method",
            "random-phase",
            "--size-mm",
            "9.6x7.2",
            "--out",
            &out("rp"),
        ],
        vec![
            "remix",
            "grow",
            &t,
            "--method",
            "quilting",
            "--size-mm",
            "9.6x7.2",
            "--out",
            &out("q"),
        ],
        vec![
            "remix",
            "grow",
            &t,
            "--method",
            "by-example",
            "--size-mm",
            "9.6x7.2",
            "--out",
            &out("be"),
        ],
        vec![
            "remix",
            "blend",
            &t,
            &t,
            "--t",
            "0.5",
            "--out",
            &out("blend"),
        ],
        vec!["remix", "match", &t, "--sq-um", "3", "--out", &out("match")],
        vec!["print", &t, "--out", &out("solid.stl")],
        vec![
            "displace",
            &design,
            "--texture",
            &t,
            "--mapping",
            "box",
            "--tile-mm",
            "5",
            "--out",
            &out("box.stl"),
        ],
        vec!["library", "add", &s(&library), &t, "--material", "twill"],
        vec!["library", "search", &s(&library), "--like", &t],
        vec![
            "library",
            "compare",
            &s(&library),
            &t,
            &t,
            "--out",
            &out("compare"),
        ],
    ]
    .into_iter()
    .map(|c| c.into_iter().map(String::from).collect())
    .collect();
    let mut table = String::new();
    let mut outside = Vec::new();
    for command in &commands {
        let mut refusal = command.clone();
        refusal.extend(["--max-memory-mib".into(), "1".into()]);
        let (code, stderr, _) = run(&refusal, None);
        assert_eq!(code, 1, "{command:?}: {stderr}");
        let estimate = needed_mib(&stderr).unwrap_or_else(|| panic!("{command:?}: {stderr}"));
        // Under an address-space limit of 90 % of the estimate: refused before any work.
        let output = command
            .iter()
            .position(|a| a == "--out")
            .map(|at| PathBuf::from(&command[at + 1]));
        let (code, stderr, _) = run(command, Some((estimate * 0.9 * (1 << 20) as f64) as u64));
        assert_eq!(code, 1, "{command:?} under ulimit -v: {stderr}");
        assert!(
            stderr.contains("needs about") && stderr.contains("ulimit -v"),
            "{stderr}"
        );
        if let Some(output) = &output {
            assert!(!output.exists(), "{command:?} left {}", output.display());
            let parent = output.parent().unwrap();
            assert!(
                hidden(parent).is_empty(),
                "{command:?}: {:?}",
                hidden(parent)
            );
        }
        let (code, stderr, peak) = run(command, None);
        assert_eq!(code, 0, "{command:?}: {stderr}");
        table.push_str(&format!(
            "{:<40} estimate {estimate:>5.0} MiB, peak {peak:>5.0} MiB\n",
            command[..2].join(" ")
        ));
        if !(peak <= estimate && estimate <= 1.5 * peak) {
            outside.push(format!(
                "{command:?}: estimate {estimate} MiB, peak {peak} MiB"
            ));
        }
    }
    eprintln!("{table}");
    assert!(outside.is_empty(), "{}\n{table}", outside.join("\n"));
}

#[test]
fn eight_8000_squared_8_bit_images_over_the_budget_are_refused_before_decoding() {
    let dir = tempfile::tempdir().unwrap();
    let capture = dir.path().join("capture");
    std::fs::create_dir(&capture).unwrap();
    let (w, h) = (8000u32, 8000u32);
    let mut names = Vec::new();
    for k in 0..8 {
        // A smooth grey ramp, 64 Mpx once decoded, written row by row: this process stays
        // small, and a child's measured peak starts from its parent's resident memory.
        let name = format!("led_{k}.png");
        let file = std::io::BufWriter::new(std::fs::File::create(capture.join(&name)).unwrap());
        let mut encoder = png::Encoder::new(file, w, h);
        encoder.set_color(png::ColorType::Grayscale);
        encoder.set_depth(png::BitDepth::Eight);
        let mut rows = encoder
            .write_header()
            .unwrap()
            .into_stream_writer()
            .unwrap();
        for y in 0..h {
            let row: Vec<u8> = (0..w)
                .map(|x| ((x / 64 + y / 64 + k * 9) % 200 + 20) as u8)
                .collect();
            std::io::Write::write_all(&mut rows, &row).unwrap();
        }
        rows.finish().unwrap();
        names.push(name);
    }
    let manifest = serde_json::json!({
        "format": "microtexture-capture/1",
        "pixel_size_mm": 0.015,
        "encoding": "srgb",
        "ring": {"count": 8, "radius_mm": 10.25, "height_mm": 20.0, "first_azimuth_deg": 0.0, "images": names},
    });
    std::fs::write(capture.join("capture.json"), manifest.to_string()).unwrap();
    let out = dir.path().join("out");
    let args: Vec<String> = [
        "reconstruct",
        &s(&capture),
        "--out",
        &s(&out),
        "--max-memory-mib",
        "2000",
    ]
    .map(String::from)
    .to_vec();
    let (code, stderr, peak) = run(&args, None);
    assert_eq!(code, 1, "{stderr}");
    let needed = needed_mib(&stderr).unwrap_or_else(|| panic!("{stderr}"));
    // The images alone decode to 488 MiB; the run needs several times that.
    assert!(needed > 2000.0, "{stderr}");
    assert!(stderr.contains("8 images of 8000×8000 px"), "{stderr}");
    // Nothing was decoded: the process stayed far below one decoded image (61 MiB).
    assert!(peak < 40.0, "peak {peak} MiB");
    assert!(!out.exists());
}

#[test]
fn a_design_over_the_face_budget_is_refused_from_its_header_before_it_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let texture = dir.path().join("texture");
    let (code, stderr, _) = run(
        &[
            "reconstruct",
            &s(&twill_sample()),
            "--out",
            &s(&texture),
            "--outputs",
            "maps",
            "--quiet",
        ]
        .map(String::from),
        None,
    );
    assert_eq!(code, 0, "{stderr}");
    // A binary STL stating 10 M facets, 500 MB long (sparse: its facets are never read).
    let design = dir.path().join("huge.stl");
    let faces: u32 = 10_000_000;
    let mut header = vec![0u8; 84];
    header[80..84].copy_from_slice(&faces.to_le_bytes());
    std::fs::write(&design, &header).unwrap();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&design)
        .unwrap()
        .set_len(84 + 50 * faces as u64)
        .unwrap();
    let out = dir.path().join("out.stl");
    let (code, stderr, peak) = run(
        &[
            "displace",
            &s(&design),
            "--texture",
            &s(&texture),
            "--mapping",
            "box",
            "--tile-mm",
            "5",
            "--out",
            &s(&out),
        ]
        .map(String::from),
        None,
    );
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("10000000 faces") && stderr.contains("face budget"),
        "{stderr}"
    );
    assert!(peak < 100.0, "the design was read: peak {peak} MiB");
    assert!(!out.exists());
}
