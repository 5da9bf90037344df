//! `microtexture eval-diligent`: every solver on benchmark objects with ground truth (DiLiGenT
//! folders, unpacked bunny variants), with all lights and with a ring-like 8-light subset: mean
//! angular error over the mask and solve time, the least-squares time measured in the same run
//! as the baseline of the time ratio. With `--glossy`, also the rendered glossy materials under
//! the near-field ring ([`microtexture::sim::glossy`]): normal error and height RMSE against the
//! true relief; with `--rings`, the same materials under the one-ring and the two-ring device
//! ([`microtexture::sim::elevations`]).

use std::path::{Path, PathBuf};

use clap::builder::TypedValueParser;
use clap::Args;
use microtexture::reference::{evaluate, load_bunny, load_diligent, BenchmarkObject};
use microtexture::sim::elevations::{self, Device};
use microtexture::sim::glossy::{self, GlossyMeasurement, Material, GLOSSES};
use microtexture::solve::Solver;
use serde_json::json;

use crate::ui::parse_size;

#[derive(Args)]
pub struct EvalArgs {
    /// Object folders: DiLiGenT (`filenames.txt`, PNGs, `Normal_gt.mat`) or an unpacked bunny
    /// variant (`image000.npy` …, with `lights.npy`, `gt_normal.npy`, `mask.png` one level up).
    #[arg(required_unless_present_any = ["glossy", "rings"])]
    objects: Vec<PathBuf>,
    /// Also render the glossy materials of the shiny-materials measurement (brown leather,
    /// near-grey abrasive; two highlights each) under the 8-LED ring and measure every solver
    /// on them.
    #[arg(long)]
    glossy: bool,
    /// Image size of the glossy renders, WxH.
    #[arg(long, default_value = "640x480", value_parser = parse_size)]
    glossy_size: (usize, usize),
    /// Also render glossy materials (brown leather, near-grey abrasive; two highlights each) under one ring
    /// of 8 LEDs and under two rings of 16, and measure each solver on both.
    #[arg(long)]
    rings: bool,
    /// Image size of the `--rings` renders, WxH.
    #[arg(long, default_value = "640x480", value_parser = crate::ui::parse_size)]
    rings_size: (usize, usize),
    /// Size of the ring-like light subset also evaluated (0: none).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u16).range(3..=256).map(usize::from))]
    ring_lights: usize,
    /// Solves per measurement; the fastest is reported.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u16).range(1..=1000).map(usize::from))]
    repeat: usize,
    /// Print one JSON object per measurement instead of the table.
    #[arg(long)]
    json: bool,
    /// Print the table as Markdown (as in docs/methods/).
    #[arg(long)]
    markdown: bool,
}

/// The benchmark object in `dir`: an unpacked bunny variant or a DiLiGenT folder.
pub(crate) fn load(dir: &Path) -> microtexture::Result<BenchmarkObject> {
    if dir.join("image000.npy").is_file() {
        load_bunny(dir, dir.parent().unwrap_or(dir))
    } else {
        load_diligent(dir)
    }
}

/// The glossy renders' table: normal error, height RMSE relative to the true relief.
fn run_glossy(args: &EvalArgs) -> crate::ui::CliResult {
    if args.markdown {
        println!("| material / highlight | solver | mean normal error (°) | height RMSE / true RMS | solve (ms) |");
        println!("|---|---|---|---|---|");
    } else if !args.json {
        println!(
            "{:<24} {:<14} {:>10} {:>12} {:>10}",
            "case", "solver", "error °", "height %", "solve ms"
        );
    }
    for material in Material::ALL {
        for gloss in GLOSSES {
            for m in glossy::evaluate(
                material,
                gloss,
                args.glossy_size,
                &Solver::all().collect::<Vec<_>>(),
            )? {
                let (error, ms, solver) = (m.mean_angular_error_deg, m.solve_ms, m.solver.as_str());
                let percent = 100.0 * m.height_rmse_mm / m.true_rms_mm;
                if args.json {
                    println!(
                        "{}",
                        json!({
                            "case": m.case, "solver": solver, "mean_angular_error_deg": error,
                            "height_rmse_mm": m.height_rmse_mm, "true_rms_mm": m.true_rms_mm,
                            "solve_ms": ms,
                        })
                    );
                } else if args.markdown {
                    println!(
                        "| {} | {solver} | {error:.2} | {percent:.0} % | {ms:.1} |",
                        m.case
                    );
                } else {
                    println!(
                        "{:<24} {solver:<14} {error:>10.2} {percent:>11.0}% {ms:>10.1}",
                        m.case
                    );
                }
            }
        }
    }
    Ok(())
}

/// `--rings`: per case and solver, normal error and height RMSE / true RMS with one ring and
/// with two.
fn run_rings(args: &EvalArgs) -> crate::ui::CliResult {
    if args.markdown {
        println!("| material / highlight | solver | 8 LEDs, one ring: normals (°), height RMSE / true RMS | 16 LEDs, one ring | 16 LEDs, two rings |");
        println!("|---|---|---|---|---|");
    } else if !args.json {
        println!(
            "{:<22} {:<14} {:>16} {:>16} {:>16}",
            "case", "solver", "8 on 1 ring", "16 on 1 ring", "16 on 2 rings"
        );
    }
    for material in Material::ALL {
        for gloss in GLOSSES {
            let mut devices = Vec::new();
            for device in Device::ALL {
                devices.push(elevations::measure(
                    material,
                    gloss,
                    device,
                    args.rings_size,
                    &Solver::all().collect::<Vec<_>>(),
                )?);
            }
            for (s, solver) in Solver::all().enumerate() {
                let row: Vec<&GlossyMeasurement> = devices.iter().map(|d| &d[s]).collect();
                let cell = |m: &GlossyMeasurement| {
                    let percent = 100.0 * m.height_rmse_mm / m.true_rms_mm;
                    format!("{:.2}°, {percent:.0} %", m.mean_angular_error_deg)
                };
                let (case, solver) = (&row[0].case, solver.as_str());
                if args.json {
                    for (m, device) in row.into_iter().zip(Device::ALL) {
                        println!(
                            "{}",
                            json!({
                                "case": m.case, "device": format!("{device:?}"),
                                "lights": m.lights, "solver": solver,
                                "mean_angular_error_deg": m.mean_angular_error_deg,
                                "height_rmse_mm": m.height_rmse_mm, "true_rms_mm": m.true_rms_mm,
                            })
                        );
                    }
                } else if args.markdown {
                    let cells: Vec<String> = row.into_iter().map(cell).collect();
                    println!("| {case} | {solver} | {} |", cells.join(" | "));
                } else {
                    let cells: Vec<String> = row
                        .into_iter()
                        .map(|m| format!("{:>16}", cell(m)))
                        .collect();
                    println!("{case:<22} {solver:<14} {}", cells.join(" "));
                }
            }
        }
    }
    Ok(())
}

/// Bytes per pixel of a rendered evaluation beside its images: the surface, its ground truth
/// and a reconstruction of it.
const RENDERED_BYTES_PER_PIXEL: f64 = 300.0;

pub fn run(args: EvalArgs) -> crate::ui::CliResult {
    use microtexture::budget::{admit, bytes, Estimate, PROCESS_BYTES};
    // The rendered evaluations, before any work: their images (f32 RGB per light) and the rest.
    for (on, (w, h)) in [
        (args.rings, args.rings_size),
        (args.glossy, args.glossy_size),
    ] {
        if on {
            let per_pixel = RENDERED_BYTES_PER_PIXEL + 12.0 * 2.0 * args.ring_lights as f64;
            admit(
                &Estimate::new(
                    format!("rendering and solving {w}×{h} px"),
                    bytes(w * h, per_pixel),
                )
                .plus(PROCESS_BYTES),
            )?;
        }
    }
    if args.rings {
        run_rings(&args)?;
    }
    if args.glossy {
        run_glossy(&args)?;
    }
    if args.objects.is_empty() {
        return Ok(());
    }
    if args.markdown {
        println!(
            "| object | lights | solver | mean error (°) | solve (ms) | time / least squares |"
        );
        println!("|---|---|---|---|---|---|");
    } else if !args.json {
        println!(
            "{:<24} {:>6} {:<14} {:>10} {:>10} {:>8}",
            "object", "lights", "solver", "error °", "solve ms", "× LS"
        );
    }
    for dir in &args.objects {
        let measurements = evaluate(&load(dir)?, args.ring_lights, args.repeat)?;
        let mut baseline_ms = 0.0;
        for m in &measurements {
            if m.solver == Solver::least_squares() {
                baseline_ms = m.solve_ms;
            }
            let ratio = m.solve_ms / baseline_ms;
            let (error, ms, solver) = (m.mean_angular_error_deg, m.solve_ms, m.solver.as_str());
            if args.json {
                println!(
                    "{}",
                    json!({
                        "object": m.object, "lights": m.lights, "solver": solver,
                        "mean_angular_error_deg": error, "solve_ms": ms,
                        "time_over_least_squares": ratio,
                    })
                );
            } else if args.markdown {
                println!(
                    "| {} | {} | {solver} | {error:.2} | {ms:.1} | {ratio:.1} |",
                    m.object, m.lights
                );
            } else {
                println!(
                    "{:<24} {:>6} {solver:<14} {error:>10.2} {ms:>10.1} {ratio:>8.1}",
                    m.object, m.lights
                );
            }
        }
    }
    Ok(())
}
