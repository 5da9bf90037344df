//! `microtexture bench`: per-stage times of the reconstruction on synthetic ring captures, next
//! to a numpy/scipy implementation of the same algorithm timed in the same run.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use clap::builder::TypedValueParser;
use clap::Args;
use microtexture::color::luminance;
use microtexture::integrate::{integrate, Integration};
use microtexture::progress::process_cpu_ms;
use microtexture::sim::{self, CaptureSpec, RenderOptions, Specular};
use microtexture::solve::{least_squares, solve, Solver};
use microtexture::Capture;
use serde_json::{json, Value};

use crate::ui::{parse_size, CliResult};

#[derive(Args)]
pub struct BenchArgs {
    /// Image sizes to time, WIDTHxHEIGHT, comma-separated.
    #[arg(long, default_value = "640x480,2592x1944", value_delimiter = ',')]
    sizes: Vec<String>,
    /// Runs per stage; the best is reported (1 to 1000).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u16).range(1..=1000).map(usize::from))]
    repeat: usize,
    /// The numpy reference script (default: bench/numpy_reference.py of the source tree the
    /// command runs in, found from the current folder upwards).
    #[arg(long)]
    python_script: Option<PathBuf>,
    /// Skip the numpy baseline.
    #[arg(long)]
    no_python: bool,
    /// Print one JSON object per size instead of the table.
    #[arg(long)]
    json: bool,
    /// Time a simulated scan (8 LEDs + dark, 640×480, default settle/average) instead: the
    /// processing it adds beyond the camera's exposures, against the reconstruction.
    #[arg(long)]
    scan: bool,
    /// Time the full ISO 25178 analysis of the twill's height field at each size instead, per
    /// stage, against surfalize (if `import surfalize` works) on the same field in the same run.
    #[arg(long)]
    analysis: bool,
    /// Time remixing instead: random-phase synthesis of 50 × 50 mm against numpy's
    /// (bench/numpy_random_phase.py) in the same run, and by-example noise over 10 and 100 mm in
    /// tiles with the peak memory.
    #[arg(long)]
    remix: bool,
    /// Time every photometric-stereo solver instead on this benchmark object over its mask (a
    /// DiLiGenT folder: 96 lights, 612×512; or an unpacked bunny variant): wall and CPU time,
    /// best of --repeat, and the mean normal error.
    #[arg(long, value_name = "DIR")]
    solvers: Option<PathBuf>,
    /// Time the material library instead: k-nearest-neighbour search among 100 000 records
    /// against a naive per-record JSON-decoding search in the same run, and adding a 640×480
    /// scan.
    #[arg(long)]
    library: bool,
    /// Measure every command's memory estimate against its peak resident memory instead, at
    /// the sizes of --mpx, with its refusal under an address-space limit of 90 % of the estimate.
    #[arg(long)]
    memory: bool,
    /// Sizes of --memory, Mpx (0.01 to 256), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.1,1,4,16,64")]
    mpx: Vec<f64>,
    /// Time the reflectance fit instead: on rendered 640 × 480 captures of 8 LEDs (a glossy and
    /// a matte material), against the default solver's solve of the same capture in the same
    /// run (best of --repeat each).
    #[arg(long)]
    reflectance: bool,
    /// Time displacement instead: the shipped twill's texture onto a generated cylinder and box
    /// (refined to the texture's pixel or the face budget), per stage, against a naive
    /// numpy/trimesh displacement (bench/numpy_displace.py) in the same run.
    #[arg(long)]
    displace: bool,
    /// Run every benchmark above instead (--solvers too when given) and print them as one
    /// Markdown document headed by the machine and the commit: BENCHMARKS.md.
    #[arg(long)]
    markdown: bool,
}

/// One row of results.
struct Row {
    size: String,
    solve_ms: f64,
    integrate_ms: f64,
    /// `--integration bilateral` on the same normals, one run (it iterates, so it is not on the
    /// plain path's budget).
    bilateral_ms: f64,
    numpy: Option<Baseline>,
    cli_ms: f64,
    cli_peak_mib: f64,
    /// The CLI run's stages as its report.json times them, ms.
    cli_stages: Vec<(String, f64)>,
    /// The gloss-aware solve beside least squares on the same captures.
    lobe: LobeTimes,
}

/// The `shared-lobe` solve beside least squares, best of --repeat each, on the benchmark
/// capture and on the same capture rendered with a Blinn–Phong highlight (the lobe fit runs
/// only where a lobe is found, so the matte capture alone would not time it).
struct LobeTimes {
    matte: SolveTimes,
    glossy: SolveTimes,
}

/// The highlight of the glossy capture: about 0.1 of the twill's albedo at Blinn–Phong
/// shininess 60.
const GLOSSY: Specular = Specular {
    strength: 0.05,
    shininess: 60.0,
};

/// Solve times of one capture, ms: least squares, the shared-lobe solve, and that solve's
/// capture-wide estimate (its sampling pass and lobe fit; the rest is the per-pixel pass).
#[derive(Clone, Copy)]
struct SolveTimes {
    least: f64,
    shared: f64,
    estimate: f64,
}

impl SolveTimes {
    fn ratio(&self) -> f64 {
        self.shared / self.least
    }
}

/// The solve times of `capture`, best of `repeat` each, interleaved (the estimate's of the
/// fastest shared-lobe run).
fn lobe_times(capture: &Capture, repeat: usize) -> Result<SolveTimes, Box<dyn std::error::Error>> {
    let lobe: Solver = "shared-lobe".parse()?;
    let mut times = SolveTimes {
        least: f64::INFINITY,
        shared: f64::INFINITY,
        estimate: 0.0,
    };
    for _ in 0..repeat.max(1) {
        times.least = times.least.min(best_of(1, || {
            least_squares(capture);
        }));
        let start = Instant::now();
        let solution = solve(capture, lobe, None)?;
        let ms = start.elapsed().as_secs_f64() * 1e3;
        if ms < times.shared {
            times.shared = ms;
            times.estimate = solution.estimate_ms;
        }
    }
    Ok(times)
}

/// The numpy run: its time and how far its height field is from ours.
pub(crate) struct Baseline {
    pub(crate) ms: f64,
    /// Wall time of a whole `numpy_reference.py` process, best of up to 3 like the CLI's:
    /// start-up, loading the luminances, solve, integrate and writing height and normals.
    pub(crate) process_ms: f64,
    /// max |z_rust − z_numpy| / (max z − min z).
    pub(crate) height_disagreement: f64,
}

pub fn run(args: BenchArgs) -> CliResult {
    if args.markdown {
        let common = crate::bench_markdown::Common {
            sizes: args.sizes.clone(),
            repeat: args.repeat,
            no_python: args.no_python,
        };
        return crate::bench_markdown::markdown(&common, args.solvers.as_deref());
    }
    if args.scan {
        return scan_bench(args.repeat);
    }
    if args.analysis {
        return analysis_bench(&args);
    }
    if args.library {
        return crate::bench_library::library_bench(args.repeat);
    }
    if args.memory {
        if let Some(bad) = args.mpx.iter().find(|m| !(0.01..=256.0).contains(*m)) {
            return Err(format!("--mpx: {bad}; expected sizes of 0.01 to 256 Mpx").into());
        }
        #[cfg(unix)]
        return crate::bench_memory::memory_bench(&args.mpx, working_tree_script(BOX_DESIGN));
        #[cfg(not(unix))]
        return Err("--memory measures child processes with wait4: Unix only".into());
    }
    if args.reflectance {
        return reflectance_bench(&args);
    }
    if args.displace {
        let script = args
            .python_script
            .clone()
            .or_else(|| working_tree_script(DISPLACE_SCRIPT))
            .unwrap_or_else(|| PathBuf::from(DISPLACE_SCRIPT));
        let twill = working_tree_script(TWILL).ok_or_else(|| {
            format!("no {TWILL} in the current folder or above it: run from the source tree")
        })?;
        return crate::bench_displace::displace_bench(&twill, &script, args.no_python);
    }
    if let Some(dir) = &args.solvers {
        return solvers_bench(dir, &args);
    }
    if args.remix {
        let script = match (&args.python_script, args.no_python) {
            (Some(script), _) => script.clone(),
            _ => working_tree_script(RANDOM_PHASE_SCRIPT)
                .unwrap_or_else(|| PathBuf::from(RANDOM_PHASE_SCRIPT)),
        };
        return crate::bench_remix::remix_bench(args.repeat, &script, args.no_python);
    }
    let script = match (&args.python_script, args.no_python) {
        (_, true) => None,
        (Some(script), false) => Some(script.clone()),
        (None, false) => {
            let found = working_tree_script(REFERENCE_SCRIPT);
            if found.is_none() {
                eprintln!(
                    "note: numpy baseline skipped: no {REFERENCE_SCRIPT} in the current folder or \
                     above it (run from the source tree, or pass --python-script PATH or --no-python)"
                );
            }
            found
        }
    };
    let work = std::env::temp_dir().join(format!("microtexture-bench-{}", std::process::id()));
    std::fs::create_dir_all(&work)?;
    let result = run_sizes(&args, script.as_deref(), &work);
    let _ = std::fs::remove_dir_all(&work);
    result
}

/// The numpy reference, relative to the source tree's root.
const REFERENCE_SCRIPT: &str = "bench/numpy_reference.py";
/// The numpy/trimesh baseline of `bench --displace`.
const DISPLACE_SCRIPT: &str = "bench/numpy_displace.py";
/// The shipped capture `bench --displace` reconstructs.
const TWILL: &str = "samples/twill";
/// The design `bench --memory` displaces.
const BOX_DESIGN: &str = "samples/designs/box.stl";
/// The numpy baseline of `bench --remix`.
const RANDOM_PHASE_SCRIPT: &str = "bench/numpy_random_phase.py";

/// `path` of the working tree: in the current folder or the nearest one above it that has it
/// (the binary may be installed, or built into a target folder elsewhere).
fn working_tree_script(path: &str) -> Option<PathBuf> {
    let here = std::env::current_dir().ok()?;
    here.ancestors()
        .map(|dir| dir.join(path))
        .find(|path| path.exists())
}

/// `script`: the numpy reference to run, `None` to skip it.
fn run_sizes(args: &BenchArgs, script: Option<&Path>, work: &Path) -> CliResult {
    if !args.json {
        println!(
            "{:>10} {:>9} {:>11} {:>10} {:>9} {:>7} {:>9} {:>8} {:>9}",
            "size",
            "solve ms",
            "integr. ms",
            "solve+int",
            "numpy ms",
            "ratio",
            "numpy Δz",
            "CLI ms",
            "CLI peak"
        );
    }
    for size in &args.sizes {
        let row = measure(args, size, script, work)?;
        let rust_ms = row.solve_ms + row.integrate_ms;
        if args.json {
            println!(
                "{}",
                json!({
                    "size": row.size, "solve_ms": row.solve_ms, "integrate_ms": row.integrate_ms,
                    "bilateral_integrate_ms": row.bilateral_ms,
                    "numpy_ms": row.numpy.as_ref().map(|b| b.ms),
                    "ratio": row.numpy.as_ref().map(|b| b.ms / rust_ms),
                    "numpy_height_disagreement": row.numpy.as_ref().map(|b| b.height_disagreement),
                    "cli_ms": row.cli_ms, "cli_peak_mib": row.cli_peak_mib,
                    "cli_stages_ms": row.cli_stages.iter().map(|(s, ms)| (s.clone(), json!(ms))).collect::<serde_json::Map<_, _>>(),
                    "numpy_process_ms": row.numpy.as_ref().map(|b| b.process_ms),
                    "process_ratio": row.numpy.as_ref().map(|b| b.process_ms / row.cli_ms),
                    "threads": rayon::current_num_threads(),
                    "least_squares_solve_ms": row.lobe.matte.least,
                    "shared_lobe_solve_ms": row.lobe.matte.shared,
                    "shared_lobe_estimate_ms": row.lobe.matte.estimate,
                    "glossy_least_squares_solve_ms": row.lobe.glossy.least,
                    "glossy_shared_lobe_solve_ms": row.lobe.glossy.shared,
                    "glossy_shared_lobe_estimate_ms": row.lobe.glossy.estimate,
                })
            );
            continue;
        }
        let (numpy_ms, ratio, disagreement) = match &row.numpy {
            Some(b) => (
                format!("{:.1}", b.ms),
                format!("{:.1}×", b.ms / rust_ms),
                format!("{:.0e}", b.height_disagreement),
            ),
            None => ("-".into(), "-".into(), "-".into()),
        };
        println!(
            "{:>10} {:>9.1} {:>11.1} {:>10.1} {:>9} {:>7} {:>9} {:>8.0} {:>5.0} MiB",
            row.size,
            row.solve_ms,
            row.integrate_ms,
            rust_ms,
            numpy_ms,
            ratio,
            disagreement,
            row.cli_ms,
            row.cli_peak_mib
        );
        let stages: Vec<String> = row
            .cli_stages
            .iter()
            .map(|(stage, ms)| format!("{stage} {ms:.0}"))
            .collect();
        println!("{:>10}   CLI stages ms: {}", "", stages.join(", "));
        let (matte, glossy) = (row.lobe.matte, row.lobe.glossy);
        println!(
            "{:>10}   solve: least-squares {:.1} ms, shared-lobe {:.1} ms ({:.2}×; estimate {:.1} \
             ms); with a Blinn–Phong highlight ({} at {}): least-squares {:.1} ms, shared-lobe \
             {:.1} ms ({:.2}×; estimate {:.1} ms)",
            "",
            matte.least,
            matte.shared,
            matte.ratio(),
            matte.estimate,
            GLOSSY.strength,
            GLOSSY.shininess,
            glossy.least,
            glossy.shared,
            glossy.ratio(),
            glossy.estimate,
        );
        println!(
            "{:>10}   bilateral integration (--integration bilateral, one run): {:.0} ms",
            "", row.bilateral_ms
        );
        if let Some(b) = &row.numpy {
            println!(
                "{:>10}   whole process: numpy (height + normals only) {:.0} ms, CLI (every default output) {:.0} ms: {:.1}×",
                "",
                b.process_ms,
                row.cli_ms,
                b.process_ms / row.cli_ms
            );
        }
    }
    if let Some(script) = script.filter(|_| !args.json) {
        crate::bench_ratios::ratios(args.repeat, script, work)?;
    }
    if !args.json {
        println!(
            "solve+int: photometric stereo + Poisson/DCT integration of 8 ring images, best of {r}, \
             {t} threads. numpy: bench/numpy_reference.py on the same linear luminances, best of {r}; \
             numpy Δz: max height difference from ours / height range. CLI: `microtexture \
             reconstruct` wall time incl. decoding and writing every output, and its peak memory; \
             whole process: both programs' wall time, best of {w}.",
            r = args.repeat,
            w = args.repeat.clamp(1, 3),
            t = rayon::current_num_threads()
        );
    }
    Ok(())
}

fn measure(
    args: &BenchArgs,
    size: &str,
    script: Option<&Path>,
    work: &Path,
) -> Result<Row, Box<dyn std::error::Error>> {
    let (width, height) = parse_size(size)?;
    admit_rendering(width, height)?;
    let capture_dir = work.join(format!("capture-{width}x{height}"));
    let spec = CaptureSpec {
        width,
        height,
        ..CaptureSpec::default()
    };
    sim::write_capture(&spec, &capture_dir, true)?;
    let capture = Capture::open(&capture_dir)?;

    let solve_ms = best_of(args.repeat, || {
        least_squares(&capture);
    });
    let matte = lobe_times(&capture, args.repeat)?;
    let glossy_dir = work.join(format!("glossy-{width}x{height}"));
    let glossy_spec = CaptureSpec {
        render: RenderOptions {
            specular: Some(GLOSSY),
            ..spec.render
        },
        ..spec.clone()
    };
    sim::write_capture(&glossy_spec, &glossy_dir, true)?;
    let glossy = lobe_times(&Capture::open(&glossy_dir)?, args.repeat)?;
    let normals = least_squares(&capture).normals;
    let pixel = capture.manifest().pixel_size_mm;
    let integrate_ms = best_of(args.repeat, || {
        integrate(&normals, pixel, Integration::Poisson);
    });
    let heights = integrate(&normals, pixel, Integration::Poisson);
    let bilateral_ms = best_of(1, || {
        integrate(&normals, pixel, Integration::Bilateral);
    });
    let numpy = script.and_then(|script| {
        numpy_baseline(
            &capture,
            heights.as_slice(),
            script,
            &work.join(format!("numpy-{width}x{height}")),
            args.repeat,
        )
    });
    let (cli_ms, cli_peak_mib, cli_stages) = cli_run(
        &capture_dir,
        &work.join(format!("out-{width}x{height}")),
        args.repeat,
    )?;
    Ok(Row {
        size: size.to_string(),
        solve_ms,
        integrate_ms,
        bilateral_ms,
        numpy,
        cli_ms,
        cli_peak_mib,
        cli_stages,
        lobe: LobeTimes { matte, glossy },
    })
}

/// `--solvers DIR`: every solver on the benchmark object in `dir`.
fn solvers_bench(dir: &Path, args: &BenchArgs) -> CliResult {
    let object = crate::eval::load(dir)?;
    let lights = object.capture.frames().len();
    let (width, height) = (object.capture.width(), object.capture.height());
    let pixels = object.mask.as_slice().iter().filter(|&&m| m).count();
    if !args.json {
        println!(
            "{} ({lights} lights, {width}×{height}, {pixels} mask pixels), best of {}, {} threads",
            object.name,
            args.repeat.max(1),
            rayon::current_num_threads()
        );
        println!(
            "{:<14} {:>10} {:>10} {:>10}",
            "solver", "wall ms", "CPU ms", "error °"
        );
    }
    for solver in Solver::all() {
        let (mut wall_ms, mut cpu_ms) = (f64::INFINITY, f64::INFINITY);
        let mut normals = None;
        for _ in 0..args.repeat.max(1) {
            let (start, cpu_start) = (Instant::now(), process_cpu_ms());
            let solution = solve(&object.capture, solver, Some(&object.mask))?;
            wall_ms = wall_ms.min(start.elapsed().as_secs_f64() * 1e3);
            if let (Some(end), Some(begin)) = (process_cpu_ms(), cpu_start) {
                cpu_ms = cpu_ms.min(end - begin);
            }
            normals = Some(solution.normals);
        }
        let error = object.mean_angular_error_deg(&normals.expect("solved at least once"));
        let cpu = cpu_ms.is_finite().then_some(cpu_ms);
        if args.json {
            println!(
                "{}",
                json!({
                    "object": object.name, "lights": lights, "mask_pixels": pixels,
                    "solver": solver.as_str(), "wall_ms": wall_ms, "cpu_ms": cpu,
                    "mean_angular_error_deg": error,
                    "threads": rayon::current_num_threads(),
                })
            );
        } else {
            let cpu = cpu.map_or("-".into(), |ms| format!("{ms:.0}"));
            println!(
                "{:<14} {wall_ms:>10.0} {cpu:>10} {error:>10.2}",
                solver.as_str()
            );
        }
    }
    Ok(())
}

/// Bytes per pixel a size of the bench holds in this process at most: the rendered surface and
/// capture, the solve's and the integration's maps, the analysis.
const BENCH_BYTES_PER_PIXEL: f64 = 400.0;

/// Refuses a size of the bench that the memory budget does not allow, before rendering it.
fn admit_rendering(width: usize, height: usize) -> CliResult {
    use microtexture::budget::{admit, bytes, Estimate, PROCESS_BYTES};
    admit(
        &Estimate::new(
            format!("benchmarking {width}×{height} px"),
            bytes(width * height, BENCH_BYTES_PER_PIXEL),
        )
        .plus(PROCESS_BYTES),
    )?;
    Ok(())
}

/// `--reflectance`: the reflectance fit against the default solve, per capture.
fn reflectance_bench(args: &BenchArgs) -> CliResult {
    use microtexture::sim::elevations::Device;
    use microtexture::sim::glossy::render_capture;
    use microtexture::sim::relighting::{self, CASES};
    let solver = Solver::default();
    let size = args
        .sizes
        .first()
        .map(|s| parse_size(s))
        .transpose()?
        .unwrap_or((640, 480));
    if !args.json {
        println!(
            "{:<24} {:>9} {:>14} {:>10} {:>11}",
            "capture",
            "size",
            format!("{} ms", solver.as_str()),
            "fit ms",
            "fit / solve"
        );
    }
    for name in [
        "abrasive ggx 0.3@30",
        "jacquard ggx 0.2@60",
        "abrasive matte",
    ] {
        let case = CASES
            .iter()
            .find(|c| c.name == name)
            .expect("a relighting case");
        let (capture, _) = render_capture(&relighting::spec(case, Device::OneRing, size)?)?;
        let mut solution = None;
        let solve_ms = best_of(args.repeat, || {
            solution = Some(solve(&capture, solver, None).expect("the rendered capture solves"));
        });
        let solution = solution.expect("solved once");
        let fit_ms = best_of(args.repeat, || {
            microtexture::reflectance::fit(&capture, &solution).expect("the fit runs");
        });
        let ratio = fit_ms / solve_ms;
        let size = format!("{}x{}", size.0, size.1);
        if args.json {
            println!(
                "{}",
                json!({"capture": name, "size": size, "lights": capture.frames().len(),
                       "solver": solver.as_str(), "solve_ms": solve_ms, "fit_ms": fit_ms,
                       "fit_over_solve": ratio, "threads": rayon::current_num_threads()})
            );
        } else {
            println!("{name:<24} {size:>9} {solve_ms:>14.1} {fit_ms:>10.1} {ratio:>11.2}");
        }
    }
    if !args.json {
        println!(
            "fit: microtexture::reflectance::fit (per-pixel F₀ and GGX roughness, the fallback and the diffuse colour) after the default solver's solve of the same rendered 8-LED capture, best of {} each, {} threads",
            args.repeat.max(1),
            rayon::current_num_threads()
        );
    }
    Ok(())
}

fn best_of(repeat: usize, mut f: impl FnMut()) -> f64 {
    (0..repeat.max(1))
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64() * 1e3
        })
        .fold(f64::INFINITY, f64::min)
}

/// Writes the capture's linear luminances for the numpy script, runs it, and compares its
/// height field with `heights`; `None` (with a note) when python3/numpy/scipy are missing.
pub(crate) fn numpy_baseline(
    capture: &Capture,
    heights: &[f32],
    script: &Path,
    dir: &Path,
    repeat: usize,
) -> Option<Baseline> {
    let (width, height) = (capture.width(), capture.height());
    let count = capture.frames().len();
    let mut bytes = vec![0u8; count * width * height * 4];
    for row in 0..height {
        let rows = capture.linear_row_rgb(row);
        for k in 0..count {
            for col in 0..width {
                let offset = ((k * height + row) * width + col) * 4;
                bytes[offset..offset + 4]
                    .copy_from_slice(&luminance(rows[k * width + col]).to_le_bytes());
            }
        }
    }
    let ring = match &capture.manifest().lights {
        microtexture::lights::LightModel::Ring(ring) => ring,
        _ => {
            eprintln!("note: numpy baseline skipped: it models only ring captures");
            return None;
        }
    };
    let manifest = json!({
        "width": width, "height": height, "pixel_size_mm": capture.manifest().pixel_size_mm,
        "count": count, "model": "ring", "integration": "poisson",
        "ring": {"count": ring.count, "radius_mm": ring.radius_mm, "height_mm": ring.height_mm,
                 "first_azimuth_deg": ring.first_azimuth_deg},
    });
    let written = std::fs::create_dir_all(dir)
        .and_then(|_| std::fs::write(dir.join("images.f32"), &bytes))
        .and_then(|_| std::fs::write(dir.join("bench.json"), manifest.to_string()));
    if let Err(e) = written {
        eprintln!("note: numpy baseline skipped: {e}");
        return None;
    }
    let out_dir = dir.join("out");
    let output = Command::new("python3")
        .arg(script)
        .arg(dir)
        .arg("--out")
        .arg(&out_dir)
        .arg("--repeat")
        .arg(repeat.to_string())
        .output();
    // Whole processes, as a user would run the numpy pipeline: the best of as many runs as the
    // CLI's (`cli_run`), so both sides of the ratio are measured alike.
    let mut process_ms = f64::INFINITY;
    let mut single = Err(std::io::Error::other("not run"));
    for _ in 0..repeat.clamp(1, 3) {
        let start = Instant::now();
        single = Command::new("python3")
            .arg(script)
            .arg(dir)
            .arg("--out")
            .arg(&out_dir)
            .args(["--repeat", "1"])
            .output();
        process_ms = process_ms.min(start.elapsed().as_secs_f64() * 1e3);
        if !single.as_ref().is_ok_and(|out| out.status.success()) {
            break;
        }
    }
    let output = output
        .and_then(|out| single.map(|single| if single.status.success() { out } else { single }));
    match output {
        Ok(out) if out.status.success() => {
            let timings: Value = serde_json::from_slice(&out.stdout).ok()?;
            let theirs = std::fs::read(out_dir.join("height.f32")).ok()?;
            let (lo, hi) = heights
                .iter()
                .fold((f32::MAX, f32::MIN), |(lo, hi), &z| (lo.min(z), hi.max(z)));
            let max_difference = theirs
                .chunks_exact(4)
                .zip(heights)
                // NaN anywhere must count as disagreement, not vanish in the max.
                .map(|(b, &z)| {
                    let d = (f32::from_le_bytes([b[0], b[1], b[2], b[3]]) - z).abs();
                    if d.is_nan() {
                        f32::INFINITY
                    } else {
                        d
                    }
                })
                .fold(
                    if theirs.len() == heights.len() * 4 {
                        0f32
                    } else {
                        f32::INFINITY
                    },
                    f32::max,
                );
            Some(Baseline {
                ms: timings["solve_ms"].as_f64()? + timings["integrate_ms"].as_f64()?,
                process_ms,
                height_disagreement: (max_difference / (hi - lo)) as f64,
            })
        }
        Ok(out) => {
            let stderr = String::from_utf8_lossy(&out.stderr);
            // A traceback's last line says what is wrong (e.g. No module named 'scipy').
            let reason = stderr.trim().lines().last().unwrap_or("it failed");
            eprintln!(
                "note: numpy baseline skipped ({reason}); pip install numpy scipy, or pass --no-python"
            );
            None
        }
        Err(e) => {
            eprintln!("note: numpy baseline skipped: python3: {e}");
            None
        }
    }
}

/// Runs this executable's `reconstruct` on `capture` with every default output, best of
/// `repeat` (at most 3); returns wall ms, peak memory in MiB and the stages of that run as
/// recorded in its report.
fn cli_run(
    capture: &Path,
    out: &Path,
    repeat: usize,
) -> Result<CliRun, Box<dyn std::error::Error>> {
    cli_run_with(capture, out, repeat, &[])
}

/// [`cli_run`] with `extra` arguments (e.g. `--outputs`), best of `repeat` (at most 5).
pub(crate) fn cli_run_with(
    capture: &Path,
    out: &Path,
    repeat: usize,
    extra: &[&str],
) -> Result<CliRun, Box<dyn std::error::Error>> {
    let mut best = (f64::INFINITY, f64::NAN, Vec::new());
    for _ in 0..repeat.clamp(1, 5) {
        let start = Instant::now();
        let status = Command::new(std::env::current_exe()?)
            .arg("reconstruct")
            .arg(capture)
            .arg("--out")
            .arg(out)
            .args(["--quiet", "--force"])
            .args(extra)
            .status()?;
        let wall = start.elapsed().as_secs_f64() * 1e3;
        if !status.success() {
            return Err(format!("reconstruct of {} failed", capture.display()).into());
        }
        if wall < best.0 {
            let report: Value =
                serde_json::from_str(&std::fs::read_to_string(out.join("report.json"))?)?;
            let stages = report["timings_ms"]
                .as_object()
                .into_iter()
                .flatten()
                .filter(|(stage, _)| *stage != "total")
                .filter_map(|(stage, ms)| Some((stage.clone(), ms.as_f64()?)))
                .collect();
            best = (
                wall,
                report["peak_memory_mib"].as_f64().unwrap_or(f64::NAN),
                stages,
            );
        }
    }
    Ok(best)
}

/// A `reconstruct` run: wall ms, peak memory MiB, and its stages (name, ms).
pub(crate) type CliRun = (f64, f64, Vec<(String, f64)>);

/// Frame interval of a 30 fps USB microscope, for the expected wall time of a real scan.
const REAL_FRAME_MS: f64 = 1000.0 / 30.0;

fn scan_bench(repeat: usize) -> CliResult {
    use microtexture::device::LedRing;
    use microtexture::scan::{scan, simulated_scanner, ScanSettings};
    use microtexture::sim::camera::SimulatedCameraOptions;
    use microtexture::sim::ring::RingFault;
    use microtexture::{reconstruct, Manifest, NoProgress, ReconstructOptions};

    let work = std::env::temp_dir().join(format!("microtexture-scan-bench-{}", std::process::id()));
    let spec = CaptureSpec {
        dark_frame: true,
        ..CaptureSpec::default()
    };
    // The shipped sample's device, as a profile.
    sim::write_capture(&spec, &work.join("template"), true)?;
    let (profile, _) = Manifest::read(&work.join("template"))?;
    let sample =
        sim::sample_surface(spec.surface, spec.width, spec.height, spec.pixel_size_mm, 0).unwrap();
    let settings = ScanSettings {
        replace: true,
        ..ScanSettings::default()
    };
    let (mut best_processing, mut best_camera, mut best_reconstruction) =
        (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut frames = 0;
    let mut breakdown = [0.0; 3];
    for _ in 0..repeat.max(1) {
        let (_ring, port, mut camera) = simulated_scanner(
            &profile,
            &sample,
            RingFault::None,
            SimulatedCameraOptions {
                exposure: std::time::Duration::from_secs_f64(REAL_FRAME_MS / 1e3),
                ..SimulatedCameraOptions::default()
            },
        )?;
        let mut ring = LedRing::over(port, "simulated ring")?;
        let start = Instant::now();
        let done = scan(
            &mut ring,
            &mut camera,
            &profile,
            &settings,
            &work.join("scan"),
            &mut NoProgress,
        )?;
        let wall = start.elapsed().as_secs_f64() * 1e3;
        let camera_ms = camera.busy.as_secs_f64() * 1e3;
        if wall - camera_ms < best_processing {
            breakdown = ["ring", "encode", "write"].map(|stage| done.timings.get(stage));
        }
        best_processing = best_processing.min(wall - camera_ms);
        best_camera = best_camera.min(camera_ms);
        frames = camera.frames_delivered();
        let start = Instant::now();
        reconstruct(
            &done.capture,
            &ReconstructOptions::default(),
            &mut NoProgress,
        )?;
        best_reconstruction = best_reconstruction.min(start.elapsed().as_secs_f64() * 1e3);
    }
    let _ = std::fs::remove_dir_all(&work);
    let exposures = frames as f64 * REAL_FRAME_MS;
    println!(
        "simulated scan, 640×480, 8 LEDs + dark, one frame of exposure lag, default settling (at least {} frame discarded, then until steady) and {} frames averaged ({frames} frames in all), best of {repeat}:",
        settings.settle_frames, settings.average_frames
    );
    println!("  scan processing (ring commands, averaging and PNG encoding not hidden by exposures, staging; camera time excluded): {best_processing:.1} ms");
    println!(
        "    of which ring commands {:.1} ms, averaging and encoding after the last exposure {:.1} ms, the final write {:.1} ms",
        breakdown[0], breakdown[1], breakdown[2]
    );
    println!("  simulated camera ({REAL_FRAME_MS:.1} ms exposure per frame and rendering, excluded): {best_camera:.1} ms");
    println!("  reconstruction (solve + integrate), the baseline: {best_reconstruction:.1} ms; processing / reconstruction = {:.2}", best_processing / best_reconstruction);
    println!("  expected real scan at 30 fps: {frames} frames × {REAL_FRAME_MS:.1} ms = {exposures:.0} ms of exposure + {best_processing:.0} ms + {best_reconstruction:.0} ms ≈ {:.1} s to a height field", (exposures + best_processing + best_reconstruction) / 1e3);
    Ok(())
}

/// surfalize computing the same parameter set on a raw f32 field: prints its best time in ms.
const SURFALIZE_TIMING: &str = r#"
import sys, time, warnings
import numpy as np
from surfalize import Surface
path, width, height, step, repeat = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
z = np.fromfile(path, dtype='<f4').reshape(height, width).astype(float)
warnings.simplefilter('ignore')
best = float('inf')
for _ in range(repeat):
    start = time.perf_counter()
    s = Surface(z, step, step).level()
    for name in ['Sa', 'Sq', 'Ssk', 'Sku', 'Sp', 'Sv', 'Sz', 'Sdq', 'Sdr', 'Sal', 'Str', 'Std', 'Sk', 'Spk', 'Svk', 'Smr1', 'Smr2', 'Vmp', 'Vmc', 'Vvc', 'Vvv', 'Spd', 'Spc']:
        getattr(s, name)()
    best = min(best, time.perf_counter() - start)
print(best * 1e3)
"#;

fn analysis_bench(args: &BenchArgs) -> CliResult {
    use microtexture::analysis::{analyze_height, AnalysisOptions};
    use microtexture::sim::{sample_surface, Surface};

    let work = std::env::temp_dir().join(format!(
        "microtexture-analysis-bench-{}",
        std::process::id()
    ));
    std::fs::create_dir_all(&work)?;
    let surfalize = !args.no_python
        && Command::new("python3")
            .args(["-c", "import surfalize"])
            .output()
            .is_ok_and(|o| o.status.success());
    for size in &args.sizes {
        let (width, height) = parse_size(size)?;
        admit_rendering(width, height)?;
        let texture = sample_surface(Surface::Twill, width, height, 0.015, 0)?;
        let field = texture.height_field();
        let options = AnalysisOptions::default();
        // Best time of each stage and of the whole over the runs.
        let mut stages: Vec<(&'static str, f64)> = Vec::new();
        let mut total_ms = f64::INFINITY;
        for _ in 0..args.repeat.max(1) {
            let start = Instant::now();
            let analysis = analyze_height(field, &options)?;
            total_ms = total_ms.min(start.elapsed().as_secs_f64() * 1e3);
            if stages.is_empty() {
                stages = analysis.timings.stages.clone();
            }
            for (best, (_, ms)) in stages.iter_mut().zip(&analysis.timings.stages) {
                best.1 = best.1.min(*ms);
            }
        }
        let surfalize_ms = if surfalize {
            let raw = work.join(format!("height-{width}x{height}.f32"));
            let bytes: Vec<u8> = field
                .heights_mm
                .as_slice()
                .iter()
                .flat_map(|z| (z * 1e3).to_le_bytes())
                .collect();
            std::fs::write(&raw, bytes)?;
            let output = Command::new("python3")
                .args(["-c", SURFALIZE_TIMING])
                .arg(&raw)
                .args([
                    width.to_string(),
                    height.to_string(),
                    (0.015e3f64).to_string(),
                ])
                .arg(args.repeat.clamp(1, 3).to_string())
                .output()?;
            String::from_utf8_lossy(&output.stdout)
                .trim()
                .parse::<f64>()
                .ok()
        } else {
            None
        };
        let breakdown: Vec<String> = stages
            .iter()
            .map(|(s, ms)| format!("{s} {ms:.1}"))
            .collect();
        println!(
            "{size}: analysis {total_ms:.1} ms (best of {}; stages, best each: {}); surfalize {}",
            args.repeat,
            breakdown.join(", "),
            match surfalize_ms {
                Some(ms) => format!("{ms:.0} ms, {:.1}× ours", ms / total_ms),
                None => "not run (pip install surfalize)".into(),
            }
        );
    }
    let _ = std::fs::remove_dir_all(&work);
    println!(
        "analysis: plane form, every parameter, spectra, ACF and statistics of the twill's height \
         field at 0.015 mm/px, {} threads; surfalize 0.19 on the same µm field: level() then the \
         same parameters (best of up to 3).",
        rayon::current_num_threads()
    );
    Ok(())
}
