//! The safety promise, end to end through the `microtexture` binary: every output is claimed
//! before any work and never replaces an input (the library file included); a cut-off longer
//! than the field is refused, not sized into an allocation; the material library's edge cases
//! (a deleted library's log, damage inside a record, names that read as ids, read-only files);
//! non-regular files are never opened as maps; interrupted and killed runs leave nothing the
//! next run keeps.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use microtexture_e2e::twill_sample;

fn microtexture(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_microtexture"))
        .args(args)
        .output()
        .expect("run microtexture")
}

fn ok(args: &[&str]) -> Output {
    let out = microtexture(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs `args`, which must fail with exit 1 and a message holding every one of `needles`.
fn refused(args: &[&str], needles: &[&str]) -> String {
    let out = microtexture(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    for needle in needles {
        assert!(
            stderr.contains(needle),
            "{args:?}: `{needle}` not in {stderr}"
        );
    }
    stderr
}

fn p(path: &Path) -> &str {
    path.to_str().expect("UTF-8 path")
}

/// A reconstruction folder of the shipped sample (maps and report only: fast).
fn texture_folder(dir: &Path, name: &str) -> PathBuf {
    let out = dir.join(name);
    ok(&[
        "reconstruct",
        p(&twill_sample()),
        "--out",
        p(&out),
        "--outputs",
        "maps,diagnostics",
        "--quiet",
    ]);
    out
}

/// The names of `dir`'s hidden entries (locks, staging folders, temporary files).
fn hidden(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with('.'))
                .collect()
        })
        .unwrap_or_default()
}

/// Every file of `dir` with its bytes, for "nothing changed" checks.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

fn library_with(dir: &Path, folders: &[&Path]) -> PathBuf {
    let db = dir.join("swatches.mtlib");
    ok(&["library", "init", p(&db)]);
    for folder in folders {
        ok(&["library", "add", p(&db), p(folder), "--material", "twill"]);
    }
    db
}

#[test]
fn a_thumbnail_never_replaces_an_existing_file_or_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let scan = texture_folder(dir.path(), "scan");
    let db = library_with(dir.path(), &[&scan]);
    let before = std::fs::read(&db).unwrap();
    let existing = dir.path().join("mine.png");
    std::fs::write(&existing, b"not a thumbnail").unwrap();
    refused(
        &[
            "library",
            "show",
            p(&db),
            "scan",
            "--thumbnail",
            p(&existing),
        ],
        &["already exists", "--force"],
    );
    assert_eq!(std::fs::read(&existing).unwrap(), b"not a thumbnail");
    // The library itself, even with --force, and its log beside it.
    for target in [db.clone(), PathBuf::from(format!("{}-wal", db.display()))] {
        refused(
            &[
                "library",
                "show",
                p(&db),
                "scan",
                "--thumbnail",
                p(&target),
                "--force",
            ],
            &["is an input of this run"],
        );
    }
    assert_eq!(std::fs::read(&db).unwrap(), before);
    let listed = ok(&["library", "list", p(&db)]);
    assert!(String::from_utf8_lossy(&listed.stdout).contains("scan"));
    // With --force an earlier thumbnail is replaced by a PNG.
    ok(&[
        "library",
        "show",
        p(&db),
        "scan",
        "--thumbnail",
        p(&existing),
        "--force",
    ]);
    assert!(std::fs::read(&existing).unwrap().starts_with(b"\x89PNG"));
    assert!(hidden(dir.path()).is_empty(), "{:?}", hidden(dir.path()));
}

#[test]
fn a_cut_off_longer_than_the_field_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let scan = texture_folder(dir.path(), "scan");
    let out = dir.path().join("out");
    for value in ["1e12", "1e300", "1000"] {
        refused(
            &[
                "analyze",
                p(&scan),
                "--out",
                p(&out),
                "--s-filter-mm",
                value,
            ],
            &["--s-filter-mm", "longer than the field"],
        );
        refused(
            &[
                "print",
                p(&scan),
                "--out",
                p(&out.join("s.stl")),
                "--nozzle-mm",
                value,
            ],
            &["--nozzle-mm", "longer than the print"],
        );
        refused(
            &[
                "reconstruct",
                p(&twill_sample()),
                "--out",
                p(&out),
                "--l-filter-mm",
                value,
            ],
            &["--l-filter-mm", "longer than the field"],
        );
        assert!(!out.exists(), "no output folder, lock or staging is left");
    }
    // A cut-off as long as the field is accepted (and filters through the DCT, not a kernel
    // longer than the field).
    ok(&[
        "analyze",
        p(&scan),
        "--out",
        p(&out),
        "--l-filter-mm",
        "9.6",
        "--no-plots",
        "--quiet",
    ]);
}

#[test]
fn an_export_never_replaces_the_library_it_reads() {
    let dir = tempfile::tempdir().unwrap();
    let scan = texture_folder(dir.path(), "scan");
    let db = library_with(dir.path(), &[&scan]);
    let before = std::fs::read(&db).unwrap();
    for format in ["--csv", "--json"] {
        refused(
            &["library", "export", p(&db), format, p(&db), "--force"],
            &["is an input of this run"],
        );
        let shm = format!("{}-shm", db.display());
        refused(
            &["library", "export", p(&db), format, &shm, "--force"],
            &["is an input of this run"],
        );
    }
    assert_eq!(std::fs::read(&db).unwrap(), before);
    ok(&["library", "check", p(&db)]);
}

#[test]
fn a_remix_into_its_own_input_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let scan = texture_folder(dir.path(), "scan");
    let before = snapshot(&scan);
    let cases: [&[&str]; 4] = [
        &["remix", "tile", p(&scan)],
        &[
            "remix",
            "grow",
            p(&scan),
            "--size-mm",
            "5x5",
            "--method",
            "random-phase",
        ],
        &["remix", "match", p(&scan), "--sq-um", "2"],
        &["remix", "blend", p(&scan), p(&scan), "--t", "0.5"],
    ];
    for case in cases {
        let mut args = case.to_vec();
        args.extend(["--out", p(&scan), "--force", "--quiet"]);
        refused(&args, &["is an input of this run"]);
        assert_eq!(snapshot(&scan), before, "{args:?} changed the scan");
        assert!(hidden(&scan).is_empty(), "{:?}", hidden(&scan));
    }
}

#[test]
fn a_print_report_never_replaces_the_scans_report() {
    let dir = tempfile::tempdir().unwrap();
    let scan = texture_folder(dir.path(), "scan");
    let before = snapshot(&scan);
    refused(
        &[
            "print",
            p(&scan),
            "--out",
            p(&scan.join("solid.stl")),
            "--report",
            p(&scan.join("report.json")),
            "--force",
            "--quiet",
        ],
        &["report.json", "is an input of this run"],
    );
    assert_eq!(snapshot(&scan), before);
    ok(&[
        "analyze",
        p(&scan),
        "--out",
        p(&dir.path().join("a")),
        "--no-plots",
        "--quiet",
    ]);
}

#[test]
fn init_never_replays_the_log_of_a_deleted_library() {
    let dir = tempfile::tempdir().unwrap();
    let scan = texture_folder(dir.path(), "scan");
    let db = dir.path().join("swatches.mtlib");
    ok(&["library", "init", p(&db)]);
    // A reader keeps the log alive while a record is added, as a process killed with the
    // library open would; the log is then left beside a deleted library.
    let reader = rusqlite::Connection::open(&db).unwrap();
    reader
        .query_row("SELECT COUNT(*) FROM records", [], |r| r.get::<_, i64>(0))
        .unwrap();
    ok(&["library", "add", p(&db), p(&scan), "--material", "twill"]);
    let wal = PathBuf::from(format!("{}-wal", db.display()));
    let log = std::fs::read(&wal).unwrap();
    assert!(log.len() > 32, "the log holds the added record");
    drop(reader);
    for suffix in ["", "-wal", "-shm"] {
        let _ = std::fs::remove_file(format!("{}{suffix}", db.display()));
    }
    std::fs::write(&wal, &log).unwrap();
    ok(&["library", "init", p(&db)]);
    let listed = ok(&["library", "list", p(&db)]);
    assert!(
        String::from_utf8_lossy(&listed.stderr).contains("0 records"),
        "{}",
        String::from_utf8_lossy(&listed.stderr)
    );
}

/// Zeroes 64 bytes of `file` in the middle of the first occurrence of `needle`.
fn zero_inside(file: &Path, needle: &[u8]) {
    let mut bytes = std::fs::read(file).unwrap();
    let at = bytes
        .windows(needle.len())
        .position(|w| w == needle)
        .expect("the needle is in the file");
    bytes[at + needle.len() / 2..at + needle.len() / 2 + 64].fill(0);
    std::fs::write(file, bytes).unwrap();
}

#[test]
fn check_finds_a_record_damaged_inside_its_pages() {
    let dir = tempfile::tempdir().unwrap();
    let scan = texture_folder(dir.path(), "scan");
    let db = library_with(dir.path(), &[&scan]);
    // The thumbnail (an overflow page's bytes) and the analysis text, each damaged in turn.
    let thumbnail = ok(&[
        "library",
        "show",
        p(&db),
        "scan",
        "--thumbnail",
        p(&dir.path().join("t.png")),
    ]);
    assert!(thumbnail.status.success());
    let png = std::fs::read(dir.path().join("t.png")).unwrap();
    let analysis = {
        let connection = rusqlite::Connection::open(&db).unwrap();
        connection
            .query_row("SELECT analysis_json FROM records", [], |r| {
                r.get::<_, String>(0)
            })
            .unwrap()
    };
    for needle in [
        png[600..1400].to_vec(),
        analysis.as_bytes()[2000..3000].to_vec(),
    ] {
        let damaged = dir.path().join("damaged.mtlib");
        std::fs::copy(&db, &damaged).unwrap();
        zero_inside(&damaged, &needle);
        refused(
            &["library", "check", p(&damaged)],
            &["record `scan`", "damaged"],
        );
        std::fs::remove_file(&damaged).unwrap();
    }
    let checked = ok(&["library", "check", p(&db)]);
    assert!(String::from_utf8_lossy(&checked.stderr).contains("every record intact"));
}

/// Holds the claim of `folder` as a running microtexture run would (its lock file, locked).
fn hold_claim(folder: &Path) -> std::fs::File {
    std::fs::create_dir_all(folder).unwrap();
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(folder.join(".microtexture.lock"))
        .unwrap();
    lock.try_lock().unwrap();
    lock
}

#[test]
fn outputs_are_claimed_before_any_work_by_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let scan = texture_folder(dir.path(), "scan");
    let db = library_with(dir.path(), &[&scan]);
    let out = dir.path().join("busy");
    let (stl, csv, png) = (out.join("x.stl"), out.join("x.csv"), out.join("x.png"));
    let commands: Vec<Vec<&str>> = vec![
        vec!["remix", "tile", p(&scan), "--out", p(&out)],
        vec![
            "remix",
            "grow",
            p(&scan),
            "--size-mm",
            "5x5",
            "--method",
            "quilting",
            "--out",
            p(&out),
        ],
        vec!["analyze", p(&scan), "--out", p(&out)],
        vec![
            "library",
            "compare",
            p(&db),
            "scan",
            p(&scan),
            "--out",
            p(&out),
        ],
        vec![
            "library",
            "trend",
            p(&db),
            "--sample",
            "s",
            "--out",
            p(&out),
        ],
        vec!["print", p(&scan), "--out", p(&stl)],
        vec![
            "displace",
            "samples/designs/box.stl",
            "--texture",
            p(&scan),
            "--mapping",
            "box",
            "--tile-mm",
            "5",
            "--out",
            p(&stl),
        ],
        vec!["library", "export", p(&db), "--csv", p(&csv)],
        vec!["library", "show", p(&db), "scan", "--thumbnail", p(&png)],
    ];
    let workspace = microtexture_e2e::workspace();
    {
        let _claim = hold_claim(&out);
        for command in &commands {
            let command: Vec<String> = command
                .iter()
                .map(|a| {
                    if a.starts_with("samples/") {
                        workspace.join(a).display().to_string()
                    } else {
                        a.to_string()
                    }
                })
                .collect();
            let args: Vec<&str> = command.iter().map(String::as_str).collect();
            refused(
                &args,
                &["another microtexture run is writing into this folder"],
            );
        }
    }
    // An existing output is refused before the work: the input, damaged, is never read.
    let broken = dir.path().join("broken");
    std::fs::create_dir(&broken).unwrap();
    for file in ["report.json", "normals.tiff", "albedo.png"] {
        std::fs::copy(scan.join(file), broken.join(file)).unwrap();
    }
    std::fs::write(broken.join("height.tiff"), b"not a TIFF").unwrap();
    let analysed = dir.path().join("analysed");
    std::fs::create_dir(&analysed).unwrap();
    std::fs::write(analysed.join("analysis.json"), "{}").unwrap();
    std::fs::write(analysed.join("report.json"), "{}").unwrap();
    refused(
        &["analyze", p(&broken), "--out", p(&analysed)],
        &["analysis.json: already exists"],
    );
    refused(
        &["remix", "tile", p(&broken), "--out", p(&analysed)],
        &["report.json: already exists"],
    );
}

/// Waits until `dir` holds an entry whose name starts with `prefix` (or `child` ends first,
/// which fails the test): an event, not a time, decides.
fn wait_for_entry(dir: &Path, prefix: &str, child: &mut std::process::Child) {
    loop {
        if hidden(dir).iter().any(|n| n.starts_with(prefix)) {
            return;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "the run ended ({status}) before {prefix}… appeared in {}",
                dir.display()
            );
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn killed_and_interrupted_runs_leave_nothing_the_next_run_keeps() {
    let dir = tempfile::tempdir().unwrap();
    let scan = texture_folder(dir.path(), "scan");
    let db = library_with(dir.path(), &[&scan]);
    let design = microtexture_e2e::workspace().join("samples/designs/box.stl");
    let out = dir.path().join("designs");
    std::fs::create_dir(&out).unwrap();
    let displace = |extra: &[&str]| {
        let mut command = Command::new(env!("CARGO_BIN_EXE_microtexture"));
        command
            .args([
                "displace",
                p(&design),
                "--texture",
                p(&scan),
                "--mapping",
                "box",
            ])
            .args(["--tile-mm", "5", "--max-faces", "2000000", "--quiet"])
            .args(["--out", p(&out.join("box.ply"))])
            .args(extra)
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        command
    };
    // Killed (SIGKILL) while it works: its staging folder is left, and the next run into the
    // folder removes it.
    let mut child = displace(&[]).spawn().unwrap();
    wait_for_entry(&out, ".staging-", &mut child);
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(hidden(&out).iter().any(|n| n.starts_with(".staging-")));
    let done = displace(&["--force"]).output().unwrap();
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    assert!(hidden(&out).is_empty(), "{:?}", hidden(&out));
    // Interrupted (SIGTERM): the handler removes the staging and the lock before exiting.
    let compare_out = dir.path().join("compare");
    std::fs::create_dir(&compare_out).unwrap();
    let mut compare = Command::new(env!("CARGO_BIN_EXE_microtexture"));
    compare
        .args([
            "library",
            "compare",
            p(&db),
            "scan",
            p(&scan),
            "--out",
            p(&compare_out),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    for (mut command, watched) in [(displace(&["--force"]), &out), (compare, &compare_out)] {
        let mut child = command.spawn().unwrap();
        wait_for_entry(watched, ".staging-", &mut child);
        // SAFETY: kill(2) with a child's pid and SIGTERM.
        unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
        let status = child.wait().unwrap();
        let mut stderr = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut stderr)
            .unwrap();
        assert_eq!(status.code(), Some(130), "{stderr}");
        assert!(hidden(watched).is_empty(), "{:?}", hidden(watched));
    }
}

#[test]
fn an_attractor_must_be_finite() {
    let dir = tempfile::tempdir().unwrap();
    let scan = texture_folder(dir.path(), "scan");
    for attractor in ["nan,0,1", "0,inf,1", "0,0,nan", "0,0,-inf"] {
        let out = microtexture(&[
            "remix",
            "blend",
            p(&scan),
            p(&scan),
            &format!("--attractor={attractor}"),
            "--out",
            p(&dir.path().join("blend")),
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("finite"), "{stderr}");
    }
    assert!(!dir.path().join("blend").exists());
}

#[test]
fn a_name_that_reads_as_an_id_is_refused_and_ids_name_records() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (
        texture_folder(dir.path(), "a"),
        texture_folder(dir.path(), "b"),
    );
    // Two different scans: b's albedo is made brighter so its content hash differs.
    let db = library_with(dir.path(), &[&a]);
    ok(&[
        "remix",
        "match",
        p(&a),
        "--sq-um",
        "3",
        "--out",
        p(&b),
        "--force",
        "--quiet",
    ]);
    for name in ["#1", "1", "#0042"] {
        refused(
            &[
                "library",
                "add",
                p(&db),
                p(&b),
                "--material",
                "x",
                "--name",
                name,
            ],
            &["reads as a record id"],
        );
    }
    ok(&[
        "library",
        "add",
        p(&db),
        p(&b),
        "--material",
        "x",
        "--name",
        "b1",
    ]);
    let shown = ok(&["library", "show", p(&db), "#1"]);
    assert!(String::from_utf8_lossy(&shown.stdout).contains("\"name\": \"a\""));
    let shown = ok(&["library", "show", p(&db), "2"]);
    assert!(String::from_utf8_lossy(&shown.stdout).contains("\"name\": \"b1\""));
}

#[cfg(unix)]
#[test]
fn a_fifo_named_like_a_map_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let scan = texture_folder(dir.path(), "scan");
    let db = library_with(dir.path(), &[]);
    std::fs::remove_file(scan.join("height.tiff")).unwrap();
    let name = std::ffi::CString::new(p(&scan.join("height.tiff"))).unwrap();
    // SAFETY: a NUL-terminated path; mkfifo only creates the node.
    assert_eq!(unsafe { libc::mkfifo(name.as_ptr(), 0o644) }, 0);
    // Without a check the open would wait for a writer forever: a watchdog ends the child
    // (and fails the test) only if it never returns.
    let mut child = Command::new(env!("CARGO_BIN_EXE_microtexture"))
        .args(["library", "add", p(&db), p(&scan), "--material", "x"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id() as i32;
    let (done, finished) = std::sync::mpsc::channel::<()>();
    let watchdog = std::thread::spawn(move || {
        if finished.recv_timeout(Duration::from_secs(120)).is_err() {
            // SAFETY: kill(2) with the child's pid.
            unsafe { libc::kill(pid, libc::SIGKILL) };
        }
    });
    let status = child.wait().unwrap();
    let _ = done.send(());
    watchdog.join().unwrap();
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("height.tiff") && stderr.contains("FIFO"),
        "{stderr}"
    );
}

#[cfg(unix)]
#[test]
fn a_read_only_library_can_be_listed_searched_shown_and_exported() {
    use std::os::unix::fs::PermissionsExt;
    use std::os::unix::process::CommandExt;
    let dir = tempfile::tempdir().unwrap();
    let scan = texture_folder(dir.path(), "scan");
    let shelf = dir.path().join("shelf");
    std::fs::create_dir(&shelf).unwrap();
    let db = library_with(&shelf, &[&scan]);
    let exports = dir.path().join("exports");
    std::fs::create_dir(&exports).unwrap();
    // The library and its folder read-only; as root (which ignores permissions) the commands
    // run as `nobody`.
    std::fs::set_permissions(&db, std::fs::Permissions::from_mode(0o444)).unwrap();
    std::fs::set_permissions(&shelf, std::fs::Permissions::from_mode(0o555)).unwrap();
    for open in [dir.path(), &scan] {
        std::fs::set_permissions(open, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    std::fs::set_permissions(&exports, std::fs::Permissions::from_mode(0o777)).unwrap();
    let root = unsafe { libc::geteuid() } == 0;
    let run = |args: &[&str]| {
        let mut command = Command::new(env!("CARGO_BIN_EXE_microtexture"));
        command.args(args);
        if root {
            command.uid(65534).gid(65534);
        }
        command.output().unwrap()
    };
    let listed = run(&["library", "list", p(&db)]);
    assert!(
        listed.status.success() && String::from_utf8_lossy(&listed.stdout).contains("scan"),
        "{}",
        String::from_utf8_lossy(&listed.stderr)
    );
    for args in [
        vec!["library", "show", p(&db), "scan"],
        vec!["library", "search", p(&db), "--like", p(&scan)],
        vec!["library", "check", p(&db)],
    ] {
        let out = run(&args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let csv = exports.join("all.csv");
    let out = run(&["library", "export", p(&db), "--csv", p(&csv)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::read_to_string(&csv).unwrap().contains("scan"));
    let out = run(&["library", "remove", p(&db), "scan"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("damaged"), "{stderr}");
    std::fs::set_permissions(&shelf, std::fs::Permissions::from_mode(0o755)).unwrap();
}
