//! `microtexture eval-diligent`: every solver on benchmark objects with ground truth (DiLiGenT
//! folders, unpacked bunny variants), with all lights and with a ring-like 8-light subset: mean
//! angular error over the mask and solve time, the least-squares time measured in the same run
//! as the baseline of the time ratio. With `--glossy`, also the rendered glossy materials under
//! the near-field ring ([`microtexture::sim::glossy`]): normal error and height RMSE against the
//! true relief; with `--rings`, the same materials under the one-ring and the two-ring device
//! ([`microtexture::sim::elevations`]); with `--relight`, the relighting check
//! ([`microtexture::sim::relighting`]): rendered matte and glossy materials measured under both
//! devices and rendered under held-out LEDs, against the same scan's Lambertian-only material.

use std::path::{Path, PathBuf};

use clap::builder::TypedValueParser;
use clap::Args;
use microtexture::reference::{evaluate, load_bunny, load_diligent, BenchmarkObject};
use microtexture::sim::elevations::{self, Device};
use microtexture::sim::glossy::{self, GlossyMeasurement, Material, GLOSSES};
use microtexture::sim::relighting::{self, CASES};
use microtexture::solve::Solver;
use serde_json::json;

use crate::ui::parse_size;

#[derive(Args)]
pub struct EvalArgs {
    /// Object folders: DiLiGenT (`filenames.txt`, PNGs, `Normal_gt.mat`) or an unpacked bunny
    /// variant (`image000.npy` …, with `lights.npy`, `gt_normal.npy`, `mask.png` one level up).
    #[arg(required_unless_present_any = ["glossy", "rings", "relight"])]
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
    /// Also run the relighting check: matte and glossy materials rendered under the 8-LED ring
    /// and the two-ring device, measured (solve + reflectance fit), and rendered under held-out
    /// LEDs by the measured material and by the scan's Lambertian-only one.
    #[arg(long)]
    relight: bool,
    /// Image size of the `--relight` renders, WxH.
    #[arg(long, default_value = "640x480", value_parser = crate::ui::parse_size)]
    relight_size: (usize, usize),
    /// Solver of the `--relight` scans.
    #[arg(long, default_value = "auto")]
    relight_solver: Solver,
    /// Only the `--relight` cases whose name contains this.
    #[arg(long)]
    relight_case: Option<String>,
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

/// `--relight`: per case and device, the held-out images' RMSE of the measured material and of
/// the Lambertian-only one in units of the noise, and the maps' roughness and peak weight.
fn run_relight(args: &EvalArgs) -> crate::ui::CliResult {
    if args.markdown {
        println!("| material | LEDs | RMSE / σ, measured material | RMSE / σ, Lambertian only | RMSE / σ, truth rendered | RMSE / σ, measured maps on true normals | roughness (truth) | peak weight / Ȳ, mean (truth) | own lobe | fit / solve (ms) |");
        println!("|---|---|---|---|---|---|---|---|---|---|");
    } else if !args.json {
        println!(
            "{:<24} {:>4} {:>10} {:>10} {:>10} {:>10} {:>15} {:>15} {:>6} {:>15}",
            "case",
            "LEDs",
            "material",
            "Lambert",
            "truth",
            "true n",
            "roughness",
            "peak / Ȳ",
            "own",
            "fit/solve ms"
        );
    }
    let wanted = |name: &str| {
        args.relight_case
            .as_ref()
            .is_none_or(|part| name.contains(part.as_str()))
    };
    for case in CASES.iter().filter(|case| wanted(case.name)) {
        for device in [Device::OneRing, Device::TwoRings] {
            let m = relighting::measure(case, device, args.relight_size, args.relight_solver)?;
            let truth_r = m
                .truth
                .map_or("-".to_string(), |l| format!("{:.3}", l.roughness));
            let truth_w = m
                .truth
                .map_or(0.0, |l| l.peak_weight() as f64 / m.mean_grey_albedo);
            if args.json {
                println!(
                    "{}",
                    json!({
                        "case": m.case, "lights": m.lights, "noise_sigma": m.noise_sigma,
                        "material_rmse": m.material_rmse, "lambertian_rmse": m.lambertian_rmse,
                        "material_rmse_noiseless": m.material_rmse_noiseless,
                        "lambertian_rmse_noiseless": m.lambertian_rmse_noiseless,
                        "reference_rmse": m.reference_rmse,
                        "true_normals_rmse": m.true_normals_rmse,
                        "roughness_median": m.roughness_median,
                        "true_roughness": m.truth.map(|l| l.roughness),
                        "truth_is_ggx": m.truth_is_ggx,
                        "peak_weight_mean_of_albedo": m.peak_weight_mean,
                        "peak_weight_median_of_albedo": m.peak_weight_median,
                        "true_peak_weight_of_albedo": truth_w,
                        "confident_share": m.confident_share,
                        "material_lobe": m.material.source(),
                        "fit_ms": m.fit_ms, "solve_ms": m.solve_ms,
                    })
                );
            } else {
                let rough = format!("{:.3} ({truth_r})", m.roughness_median);
                let weight = format!("{:.3} ({truth_w:.3})", m.peak_weight_mean);
                let times = format!("{:.0}/{:.0}", m.fit_ms, m.solve_ms);
                if args.markdown {
                    println!(
                        "| {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {rough} | {weight} | {:.0} % | {times} |",
                        m.case,
                        m.lights,
                        m.material_ratio(),
                        m.lambertian_ratio(),
                        m.reference_ratio(),
                        m.true_normals_ratio(),
                        100.0 * m.confident_share
                    );
                } else {
                    println!(
                        "{:<24} {:>4} {:>10.2} {:>10.2} {:>10.2} {:>10.2} {rough:>15} {weight:>15} {:>5.0}% {times:>15}",
                        m.case,
                        m.lights,
                        m.material_ratio(),
                        m.lambertian_ratio(),
                        m.reference_ratio(),
                        m.true_normals_ratio(),
                        100.0 * m.confident_share
                    );
                }
            }
        }
    }
    if !args.json && !args.markdown {
        println!(
            "RMSE / σ: held-out images (noise σ {}, 8-bit sRGB) against renders of the measured material and of the Lambertian-only one (solver normals and albedo), of the truth through the same renderer (the floor) and of the measured maps on the true normals; roughness: the maps' median (truth: GGX exact, Blinn–Phong its Walter-equivalent); peak weight F₀/(4α²) relative to the mean grey albedo; own: pixels keeping their own lobe",
            relighting::NOISE_SIGMA
        );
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
    if args.relight {
        run_relight(&args)?;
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
