//! The three ratios `microtexture bench` prints in one run, each side measured in that run:
//! on a noisy rendered 640×480 scan, `reconstruct` with every default output against the
//! two-file run (`--outputs height.tiff,normals.tiff`), the two-file run against a whole numpy
//! process (`bench/numpy_reference.py`: start-up, loading, solve, integration, writing height and
//! normals), and random-phase synthesis of 50 × 50 mm against numpy's
//! (`bench/numpy_random_phase.py`).

use std::path::Path;
use std::time::Instant;

use microtexture::remix::random_phase::random_phase;
use microtexture::sim::{self, sample_surface, CaptureSpec, Surface};
use microtexture::Capture;

use crate::bench::{cli_run_with, numpy_baseline};
use crate::bench_remix::{numpy_random_phase, PIXEL_MM};
use crate::ui::CliResult;

/// Sensor noise of the noisy scan (linear units; the default render's is 0.002).
const NOISY: f32 = 0.05;

/// The numpy baseline of random-phase synthesis, beside `script` (the reconstruction's).
const RANDOM_PHASE_SCRIPT: &str = "numpy_random_phase.py";

pub fn ratios(repeat: usize, script: &Path, work: &Path) -> CliResult {
    let capture_dir = work.join("noisy-640x480");
    let mut spec = CaptureSpec::default();
    spec.render.noise_sigma = NOISY;
    sim::write_capture(&spec, &capture_dir, true)?;
    let out = work.join("noisy-out");
    let runs = repeat.clamp(3, 5);
    let (two_files_ms, _, _) = cli_run_with(
        &capture_dir,
        &out,
        runs,
        &["--outputs", "height.tiff,normals.tiff"],
    )?;
    let (default_ms, _, stages) = cli_run_with(&capture_dir, &out, runs, &[])?;
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json"))?)?;
    let capture = Capture::open(&capture_dir)?;
    let heights = vec![0f32; capture.width() * capture.height()];
    let numpy = numpy_baseline(&capture, &heights, script, &work.join("noisy-numpy"), runs);
    let mesh = &report["mesh"];
    println!(
        "noisy 640×480 scan (noise {NOISY}): every default output {default_ms:.0} ms = {:.2}× the \
         two-file run ({two_files_ms:.0} ms); its mesh {} triangles at {:.2} µm \
         (height noise {:.3} µm); stages {}",
        default_ms / two_files_ms,
        mesh["triangles"],
        mesh["max_error_um"].as_f64().unwrap_or(f64::NAN),
        mesh["height_noise_um"].as_f64().unwrap_or(f64::NAN),
        stages
            .iter()
            .map(|(s, ms)| format!("{s} {ms:.0}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    match &numpy {
        Some(b) => println!(
            "  numpy process (height + normals) {:.0} ms = {:.1}× the two-file run",
            b.process_ms,
            b.process_ms / two_files_ms
        ),
        None => println!("  numpy process: not run"),
    }
    // Random-phase synthesis of 50 × 50 mm from a sandpaper scan, both sides best of `runs`.
    let source = sample_surface(Surface::Sandpaper, 640, 480, PIXEL_MM, 0)?;
    let side = (50.0 / PIXEL_MM).round() as usize;
    let mut ours_ms = f64::INFINITY;
    for seed in 0..runs as u64 {
        let start = Instant::now();
        drop(random_phase(&source, (side, side), seed)?);
        ours_ms = ours_ms.min(start.elapsed().as_secs_f64() * 1e3);
    }
    let rpn_script = script.with_file_name(RANDOM_PHASE_SCRIPT);
    match numpy_random_phase(&source, (side, side), runs, &rpn_script) {
        Ok((numpy_ms, _)) => println!(
            "  random-phase 50×50 mm ({side}×{side} px): {ours_ms:.0} ms, numpy {numpy_ms:.0} ms = \
             {:.1}×",
            numpy_ms / ours_ms
        ),
        Err(why) => println!("  random-phase 50×50 mm: {ours_ms:.0} ms; numpy {why}"),
    }
    Ok(())
}
