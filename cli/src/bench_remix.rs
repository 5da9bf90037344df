//! `microtexture bench --remix`: random-phase synthesis of a 50 × 50 mm field at the
//! microscope's 0.015 mm/px against a numpy implementation of the same method
//! (`bench/numpy_random_phase.py`) in the same run, and by-example noise evaluated tile by tile
//! over 10 × 10 mm and 100 × 100 mm with the peak memory after each.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use microtexture::progress::peak_resident_memory_mib;
use microtexture::remix::by_example::ByExampleNoise;
use microtexture::remix::random_phase::random_phase;
use microtexture::sim::{sample_surface, Surface};

use crate::ui::CliResult;

pub(crate) const PIXEL_MM: f64 = 0.015;
/// Tiles of the by-example field, px per side.
const TILE_PX: usize = 512;

pub fn remix_bench(repeat: usize, script: &Path, no_python: bool) -> CliResult {
    let source = sample_surface(Surface::Sandpaper, 640, 480, PIXEL_MM, 0)?;
    // By-example first: the process's peak memory is then the tiles', not the random-phase
    // field's.
    let noise = ByExampleNoise::new(&source, None, 1)?;
    for side_mm in [10.0, 100.0] {
        let side = (side_mm / PIXEL_MM).round() as usize;
        let start = Instant::now();
        let (mut sum, mut sum_sq, mut count) = (0.0f64, 0.0f64, 0usize);
        for row in (0..side).step_by(TILE_PX) {
            for col in (0..side).step_by(TILE_PX) {
                let size = (TILE_PX.min(side - col), TILE_PX.min(side - row));
                let tile = noise.evaluate((col as i64, row as i64), size)?;
                for &z in tile.height_field().heights_mm.as_slice() {
                    sum += z as f64;
                    sum_sq += (z as f64).powi(2);
                    count += 1;
                }
            }
        }
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let mean = sum / count as f64;
        println!(
            "by-example {side_mm:.0}×{side_mm:.0} mm ({:.1} Mpx in {TILE_PX}² tiles): {ms:.0} ms, \
             {:.0} ns/px, Sq {:.2} µm; process peak memory {}",
            count as f64 / 1e6,
            ms * 1e6 / count as f64,
            (sum_sq / count as f64 - mean * mean).sqrt() * 1e3,
            peak_resident_memory_mib().map_or("unknown".into(), |m| format!("{m:.0} MiB")),
        );
    }
    let side = (50.0 / PIXEL_MM).round() as usize;
    let size = (side, side);
    let runs = repeat.clamp(1, 3);
    let mut best_ms = f64::INFINITY;
    for seed in 0..runs as u64 {
        let start = Instant::now();
        let out = random_phase(&source, size, seed)?;
        best_ms = best_ms.min(start.elapsed().as_secs_f64() * 1e3);
        drop(out);
    }
    let numpy = if no_python {
        Err("not run (--no-python)".to_string())
    } else {
        numpy_random_phase(&source, size, runs, script)
    };
    println!(
        "random-phase 50×50 mm ({side}×{side} px, height + RGB albedo): {best_ms:.0} ms (best of \
         {runs}); numpy {}",
        match numpy {
            Ok((ms, ratio)) => format!(
                "{ms:.0} ms, {:.1}× ours (its height σ / source σ = {ratio:.3})",
                ms / best_ms
            ),
            Err(why) => why,
        }
    );
    println!(
        "remix: sandpaper source 640×480 px at {PIXEL_MM} mm/px, {} threads; the random-phase \
         field alone is {:.0} MiB of f64 planes, the 100 mm by-example field would be {:.0} MiB",
        rayon::current_num_threads(),
        (side * side * 4 * 8) as f64 / (1 << 20) as f64,
        (100.0 / PIXEL_MM).powi(2) * 4.0 * 8.0 / (1 << 20) as f64,
    );
    Ok(())
}

/// numpy's best time (ms) and its height σ over the source's, or why it did not run.
pub(crate) fn numpy_random_phase(
    source: &microtexture::Texture,
    (w, h): (usize, usize),
    runs: usize,
    script: &Path,
) -> Result<(f64, f64), String> {
    let (sw, sh) = source.size();
    let mut bytes = Vec::with_capacity(sw * sh * 4 * 8);
    for z in source.height_field().heights_mm.as_slice() {
        bytes.extend_from_slice(&(*z as f64).to_le_bytes());
    }
    for c in 0..3 {
        for a in source.albedo().as_slice() {
            bytes.extend_from_slice(&(a[c] as f64).to_le_bytes());
        }
    }
    let path = std::env::temp_dir().join(format!("microtexture-rpn-{}.f64", std::process::id()));
    std::fs::write(&path, bytes).map_err(|e| format!("not run ({e})"))?;
    let output = Command::new("python3")
        .arg(script)
        .arg(&path)
        .args([sw, sh, w, h, 1, runs].map(|v| v.to_string()))
        .output();
    let _ = std::fs::remove_file(&path);
    let output = output.map_err(|e| format!("not run (python3: {e})"))?;
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        let last = stderr.lines().last().unwrap_or("no message");
        return Err(format!("not run ({}: {last})", script.display()));
    }
    let text = String::from_utf8_lossy(&output.stdout);
    let mut fields = text.split_whitespace().map(|v| v.parse::<f64>());
    match (fields.next(), fields.next()) {
        (Some(Ok(ms)), Some(Ok(ratio))) => Ok((ms, ratio)),
        _ => Err(format!("not run (unexpected output `{}`)", text.trim())),
    }
}
