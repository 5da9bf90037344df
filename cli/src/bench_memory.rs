//! `microtexture bench --memory`: every command's memory estimate against its measured peak
//! resident memory, from 0.1 to 64 Mpx, and its refusal under an address-space limit below the
//! estimate; then the C functions' (through `bench/memory.c`, when a C compiler and the C
//! library beside this executable are found).
//!
//! The estimate is read from the command's own refusal under `--max-memory-mib 1` (its message
//! names the amount); the peak is the child process's maximum resident set (`wait4`; this
//! process stays small, since a child's figure starts from the pages it shared when forked).
//! Each row says whether peak ≤ estimate ≤ 1.5 × peak holds.

use std::path::{Path, PathBuf};
use std::process::Command;

use microtexture::sim::CaptureSpec;

use crate::ui::CliResult;

/// A command of the table: its name and its arguments for the inputs of [`Cases`].
type Case = (&'static str, fn(&Cases) -> Vec<String>);

/// What the cases run on.
struct Cases {
    capture: PathBuf,
    texture: PathBuf,
    work: PathBuf,
    size_mm: String,
    design: Option<PathBuf>,
    library: PathBuf,
}

fn s(v: &Path) -> String {
    v.display().to_string()
}

const CASES: &[Case] = &[
    ("reconstruct", |c| {
        vec![
            "reconstruct".into(),
            s(&c.capture),
            "--out".into(),
            s(&c.work.join("rec")),
            "--force".into(),
            "--quiet".into(),
        ]
    }),
    ("analyze", |c| {
        vec![
            "analyze".into(),
            s(&c.texture),
            "--out".into(),
            s(&c.work.join("an")),
            "--force".into(),
            "--quiet".into(),
        ]
    }),
    ("remix tile", |c| {
        vec![
            "remix".into(),
            "tile".into(),
            s(&c.texture),
            "--out".into(),
            s(&c.work.join("tile")),
            "--force".into(),
            "--quiet".into(),
        ]
    }),
    ("remix grow random-phase", |c| grow(c, "random-phase")),
    ("remix grow quilting", |c| grow(c, "quilting")),
    ("remix grow by-example", |c| grow(c, "by-example")),
    ("remix blend", |c| {
        vec![
            "remix".into(),
            "blend".into(),
            s(&c.texture),
            s(&c.texture),
            "--t".into(),
            "0.5".into(),
            "--out".into(),
            s(&c.work.join("blend")),
            "--force".into(),
            "--quiet".into(),
        ]
    }),
    ("remix match", |c| {
        vec![
            "remix".into(),
            "match".into(),
            s(&c.texture),
            "--sq-um".into(),
            "3".into(),
            "--out".into(),
            s(&c.work.join("match")),
            "--force".into(),
            "--quiet".into(),
        ]
    }),
    ("print", |c| {
        vec![
            "print".into(),
            s(&c.texture),
            "--out".into(),
            s(&c.work.join("solid.stl")),
            "--force".into(),
            "--quiet".into(),
        ]
    }),
    ("displace", |c| match &c.design {
        Some(design) => vec![
            "displace".into(),
            s(design),
            "--texture".into(),
            s(&c.texture),
            "--mapping".into(),
            "box".into(),
            "--tile-mm".into(),
            "5".into(),
            "--out".into(),
            s(&c.work.join("box.stl")),
            "--force".into(),
            "--quiet".into(),
        ],
        None => Vec::new(),
    }),
    ("library add", |c| {
        vec![
            "library".into(),
            "add".into(),
            s(&c.library),
            s(&c.texture),
            "--material".into(),
            "bench".into(),
        ]
    }),
    ("library search", |c| {
        vec![
            "library".into(),
            "search".into(),
            s(&c.library),
            "--like".into(),
            s(&c.texture),
        ]
    }),
    ("library compare", |c| {
        vec![
            "library".into(),
            "compare".into(),
            s(&c.library),
            s(&c.texture),
            s(&c.texture),
            "--out".into(),
            s(&c.work.join("compare")),
            "--force".into(),
        ]
    }),
];

fn grow(c: &Cases, method: &str) -> Vec<String> {
    vec![
        "remix".into(),
        "grow".into(),
        s(&c.texture),
        "--method".into(),
        method.into(),
        "--size-mm".into(),
        c.size_mm.clone(),
        "--out".into(),
        s(&c.work.join(format!("grow-{method}"))),
        "--force".into(),
        "--quiet".into(),
    ]
}

/// One measured run: the estimate (MiB), the peak (MiB), and whether the run succeeded.
struct Measured {
    estimate_mib: Option<u64>,
    peak_mib: f64,
    ok: bool,
    refused_under_limit: Option<bool>,
}

/// Runs this executable with `args`, returning its exit status, stderr and peak resident memory
/// in MiB; with `address_space`, under that `RLIMIT_AS` (bytes). The child is reaped by `wait4`,
/// which gives its peak.
#[allow(clippy::zombie_processes)]
fn run(args: &[String], address_space: Option<u64>) -> std::io::Result<(i32, String, f64)> {
    use std::os::unix::process::CommandExt;
    let mut command = Command::new(std::env::current_exe()?);
    command
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped());
    if let Some(limit) = address_space {
        // SAFETY: setrlimit is async-signal-safe; the child only sets its own limit.
        unsafe {
            command.pre_exec(move || {
                let rlimit = libc::rlimit {
                    rlim_cur: limit as libc::rlim_t,
                    rlim_max: libc::RLIM_INFINITY,
                };
                if libc::setrlimit(libc::RLIMIT_AS, &rlimit) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
    }
    let mut child = command.spawn()?;
    let mut stderr = child.stderr.take().expect("piped");
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = std::io::Read::read_to_string(&mut stderr, &mut text);
        text
    });
    let mut status = 0;
    // SAFETY: an all-zero rusage is valid; wait4 fills it for this child, which is not waited
    // for elsewhere.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut usage) };
    if pid < 0 {
        return Err(std::io::Error::last_os_error());
    }
    let code = if libc::WIFEXITED(status) {
        libc::WEXITSTATUS(status)
    } else {
        128 + libc::WTERMSIG(status)
    };
    let text = reader.join().unwrap_or_default();
    Ok((code, text, usage.ru_maxrss as f64 / 1024.0))
}

/// The MiB a refusal names ("needs about N MiB").
fn needed_mib(stderr: &str) -> Option<u64> {
    let at = stderr.find("needs about ")? + "needs about ".len();
    stderr[at..].split_whitespace().next()?.parse().ok()
}

fn measure(args: &[String], out: Option<&Path>) -> std::io::Result<Measured> {
    let mut refusal = args.to_vec();
    refusal.extend(["--max-memory-mib".into(), "1".into()]);
    let (_, stderr, _) = run(&refusal, None)?;
    let estimate_mib = needed_mib(&stderr);
    let (code, _, peak_mib) = run(args, None)?;
    // Under an address-space limit of 90 % of the estimate: refused before any work, leaving
    // no output, lock or staging folder.
    let refused_under_limit = estimate_mib.map(|mib| {
        if let Some(out) = out {
            let _ = std::fs::remove_dir_all(out);
            let _ = std::fs::remove_file(out);
        }
        let limited = run(args, Some(mib * (1 << 20) / 10 * 9));
        let clean = out.is_none_or(|out| {
            let parent = out.parent().unwrap_or(Path::new("."));
            let hidden = std::fs::read_dir(parent)
                .map(|entries| {
                    entries
                        .flatten()
                        .any(|e| e.file_name().to_string_lossy().starts_with('.'))
                })
                .unwrap_or(false);
            !out.exists() && !hidden
        });
        matches!(limited, Ok((1, ref text, _)) if text.contains("needs about")) && clean
    });
    Ok(Measured {
        estimate_mib,
        peak_mib,
        ok: code == 0,
        refused_under_limit,
    })
}

/// The output (folder or file) a command's arguments name.
fn output_of(args: &[String]) -> Option<PathBuf> {
    let at = args.iter().position(|a| a == "--out")?;
    Some(PathBuf::from(&args[at + 1]))
}

pub fn memory_bench(megapixels: &[f64], design: Option<PathBuf>) -> CliResult {
    let work =
        std::env::temp_dir().join(format!("microtexture-memory-bench-{}", std::process::id()));
    std::fs::create_dir_all(&work)?;
    println!(
        "{:<26} {:>6} {:>12} {:>10} {:>8} {:>6} {:>14}",
        "command", "Mpx", "estimate MiB", "peak MiB", "ratio", "holds", "ulimit -v 90 %"
    );
    let mut rows = Vec::new();
    let mut c_rows: Vec<String> = Vec::new();
    for &mpx in megapixels {
        let width = ((mpx * 1e6 * 4.0 / 3.0).sqrt()).round() as usize;
        let height = (width * 3 / 4).max(8);
        let capture = work.join(format!("capture-{width}x{height}"));
        // Rendered by a child process: a child's peak counts the pages it shared with this one
        // when it was forked, so this process stays small.
        let (code, stderr, _) = run(
            &[
                "synth".into(),
                "--out".into(),
                s(&capture),
                "--width".into(),
                width.to_string(),
                "--height".into(),
                height.to_string(),
                "--noise".into(),
                "0.01".into(),
                "--force".into(),
            ],
            None,
        )?;
        if code != 0 {
            return Err(format!("synth of {width}×{height} failed: {stderr}").into());
        }
        let pixel_size_mm = CaptureSpec::default().pixel_size_mm;
        let texture = work.join(format!("texture-{width}x{height}"));
        let (code, stderr, _) = run(
            &[
                "reconstruct".into(),
                s(&capture),
                "--out".into(),
                s(&texture),
                "--outputs".into(),
                "maps".into(),
                "--quiet".into(),
                "--force".into(),
            ],
            None,
        )?;
        if code != 0 {
            return Err(format!("reconstruct of {width}×{height} failed: {stderr}").into());
        }
        let library = work.join(format!("library-{width}x{height}.mtlib"));
        let _ = std::fs::remove_file(&library);
        run(&["library".into(), "init".into(), s(&library)], None)?;
        let cases = Cases {
            capture,
            texture,
            work: work.join(format!("out-{width}x{height}")),
            size_mm: format!(
                "{:.3}x{:.3}",
                width as f64 * pixel_size_mm,
                height as f64 * pixel_size_mm
            ),
            design: design.clone(),
            library,
        };
        c_rows.extend(c_functions(&cases, (width * height) as f64 / 1e6, &work));
        for (name, args) in CASES {
            let args = args(&cases);
            if args.is_empty() {
                continue;
            }
            let out = output_of(&args).filter(|_| !name.starts_with("library add"));
            let measured = measure(&args, out.as_deref())?;
            let ratio = measured.estimate_mib.map(|e| e as f64 / measured.peak_mib);
            let holds = ratio.is_some_and(|r| (1.0..=1.5).contains(&r)) && measured.ok;
            println!(
                "{name:<26} {:>6.1} {:>12} {:>10.0} {:>8} {:>6} {:>14}",
                (width * height) as f64 / 1e6,
                measured.estimate_mib.map_or("-".into(), |e| e.to_string()),
                measured.peak_mib,
                ratio.map_or("-".into(), |r| format!("{r:.2}")),
                if holds { "yes" } else { "NO" },
                match measured.refused_under_limit {
                    Some(true) => "refused",
                    Some(false) => "NOT refused",
                    None => "-",
                },
            );
            rows.push(holds);
        }
        let _ = std::fs::remove_dir_all(&cases.work);
    }
    if !c_rows.is_empty() {
        println!(
            "\n{:<26} {:>6} {:>12} {:>10} {:>8} {:>6}",
            "C function", "Mpx", "estimate MiB", "rise MiB", "ratio", "holds"
        );
        for row in &c_rows {
            println!("{row}");
        }
        println!(
            "C functions (bench/memory.c against the C library beside this executable): the \
             estimate from the call's refusal under max_memory_mib 1; rise: the process's peak \
             resident memory during the call over its resident memory before it (the call's \
             inputs made before)."
        );
    }
    let _ = std::fs::remove_dir_all(&work);
    println!(
        "estimate: the command's own figure (its refusal under --max-memory-mib 1); peak: the \
         process's maximum resident memory (wait4); holds: peak ≤ estimate ≤ 1.5 × peak; ulimit: \
         the command under RLIMIT_AS at 90 % of its estimate exits 1 naming what it needs and \
         leaves no output, lock or staging. {} of {} rows hold.",
        rows.iter().filter(|&&h| h).count(),
        rows.len()
    );
    Ok(())
}

/// The C functions of the table.
const C_FUNCTIONS: &[&str] = &[
    "mt_capture_open",
    "mt_reconstruct",
    "mt_write_outputs",
    "mt_texture_open",
    "mt_texture_write",
    "mt_analyze",
    "mt_remix_tile",
    "mt_remix_grow",
    "mt_remix_grow_quilting",
    "mt_remix_grow_by_example",
    "mt_remix_blend",
    "mt_remix_match",
    "mt_print_solid",
    "mt_mesh_build",
    "mt_displace",
    "mt_library_add",
    "mt_library_search_folder",
];

/// `bench/memory.c` compiled against the C library beside this executable, once; `None` (with
/// a note) without a C compiler, the source or the library.
fn memory_program(work: &Path) -> Option<PathBuf> {
    static PROGRAM: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();
    PROGRAM
        .get_or_init(|| {
            let exe = std::env::current_exe().ok()?;
            let library = exe.parent()?.to_path_buf();
            let here = std::env::current_dir().ok()?;
            let root = here
                .ancestors()
                .find(|dir| dir.join("bench/memory.c").is_file())?
                .to_path_buf();
            if !library.join("libmicrotexture.so").is_file() {
                eprintln!(
                    "note: C functions skipped: no libmicrotexture.so beside {} (cargo build \
                     --release -p microtexture-ffi)",
                    exe.display()
                );
                return None;
            }
            let program = work.join("memory");
            let compiler = std::env::var("CC").unwrap_or_else(|_| "cc".into());
            let status = Command::new(&compiler)
                .args(["-std=c11", "-O1", "-I"])
                .arg(root.join("include"))
                .arg(root.join("bench/memory.c"))
                .arg("-o")
                .arg(&program)
                .arg(format!("-L{}", library.display()))
                .arg(format!("-Wl,-rpath,{}", library.display()))
                .args(["-lmicrotexture", "-lpthread"])
                .status();
            match status {
                Ok(status) if status.success() => Some(program),
                _ => {
                    eprintln!(
                        "note: C functions skipped: {compiler} could not build bench/memory.c"
                    );
                    None
                }
            }
        })
        .clone()
}

/// The C functions' rows for one size.
fn c_functions(cases: &Cases, mpx: f64, work: &Path) -> Vec<String> {
    let Some(program) = memory_program(work) else {
        return Vec::new();
    };
    let scratch = cases.work.join("c");
    let _ = std::fs::create_dir_all(&scratch);
    C_FUNCTIONS
        .iter()
        .filter_map(|function| {
            let out = Command::new(&program)
                .arg(function)
                .arg(&cases.capture)
                .arg(&cases.texture)
                .arg(&scratch)
                .output()
                .ok()?;
            let _ = std::fs::remove_dir_all(scratch.join(function));
            let text = String::from_utf8_lossy(&out.stdout);
            let fields: Vec<&str> = text.split_whitespace().collect();
            let (estimate, rise) = match fields.as_slice() {
                [_, e, r] if out.status.success() => {
                    (e.parse::<f64>().ok()?, r.parse::<f64>().ok()?)
                }
                _ => {
                    return Some(format!(
                        "{function:<26} {mpx:>6.1} failed: {}",
                        String::from_utf8_lossy(&out.stderr).trim()
                    ))
                }
            };
            let ratio = estimate / rise;
            Some(format!(
                "{function:<26} {mpx:>6.1} {estimate:>12.0} {rise:>10.0} {ratio:>8.2} {:>6}",
                if estimate >= rise && ratio <= 1.5 {
                    "yes"
                } else {
                    "NO"
                }
            ))
        })
        .collect()
}
