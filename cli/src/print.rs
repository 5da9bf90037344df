//! `microtexture print`: a reconstruction or remixed texture folder into a watertight solid
//! for 3D printing (`microtexture::print`): binary STL or 3MF by the extension of `--out`,
//! with an optional JSON report comparing the solid's roughness with the source's.

use std::path::PathBuf;

use clap::Args;
use microtexture::mesh::AdaptiveOptions;
use microtexture::print::{solid, write_solid, PrintOptions, SolidFormat};
use microtexture::staging::refuse_existing;

use crate::ui::{option_error, printable, progress_bar, remove_staging_on_interrupt, CliResult};

/// The library's parameter names of the print options, as this command's options.
const OPTION_NAMES: &[(&str, &str)] = &[
    ("print scale", "--scale"),
    ("relief exaggeration", "--relief-exaggeration"),
    ("base thickness", "--base-mm"),
    ("smallest printable feature", "--nozzle-mm"),
    ("mesh error", "--mesh-error-um"),
    ("mesh triangle budget", "--mesh-max-triangles"),
];

#[derive(Args)]
pub struct PrintArgs {
    /// A reconstruction or remix output folder (report.json, height.tiff, normals.tiff,
    /// albedo.png), or an instrument file (X3P, SDF, SUR, PLU, OPD; each axis scaled by its
    /// own pixel size, non-measured points filled by Laplace interpolation).
    input: PathBuf,
    /// The solid: `.3mf` or `.stl` (the format follows the extension).
    #[arg(long)]
    out: PathBuf,
    /// Lateral enlargement, print mm per object mm (5 prints 5:1).
    #[arg(long, default_value_t = PrintOptions::default().scale, allow_negative_numbers = true)]
    scale: f64,
    /// Multiplies the relief on top of the lateral scale (1 keeps the true shape).
    #[arg(long, default_value_t = PrintOptions::default().relief_exaggeration, allow_negative_numbers = true)]
    relief_exaggeration: f64,
    /// Base thickness below the lowest point of the relief, print mm.
    #[arg(long, default_value_t = PrintOptions::default().base_mm, allow_negative_numbers = true)]
    base_mm: f64,
    /// Largest vertical deviation of the top from the heights at any pixel centre, µm at print
    /// scale (default 5: 1 µm of the object at 5:1); 0 keeps the full grid.
    #[arg(long, allow_negative_numbers = true)]
    mesh_error_um: Option<f64>,
    /// Most triangles of the adaptive top (it stops there even above the error).
    #[arg(long)]
    mesh_max_triangles: Option<usize>,
    /// Smallest lateral feature the printer forms (nozzle diameter or XY resolution), print
    /// mm: the heights are S-filtered (ISO 16610-61 Gaussian) at that nesting index first.
    #[arg(long, allow_negative_numbers = true)]
    nozzle_mm: Option<f64>,
    /// Also write the report (JSON) here, in the folder of --out.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Replace existing files.
    #[arg(long)]
    force: bool,
    /// No progress or summary on stderr.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: PrintArgs) -> CliResult {
    remove_staging_on_interrupt()?;
    let defaults = PrintOptions::default();
    let error_um = args
        .mesh_error_um
        .or(defaults.adaptive.map(|a| a.max_error_um));
    let adaptive = match error_um {
        Some(0.0) => {
            if args.mesh_max_triangles.is_some() {
                return Err("--mesh-max-triangles applies to adaptive meshes, not to the grid of --mesh-error-um 0".into());
            }
            None
        }
        e => Some(AdaptiveOptions {
            max_error_um: e.unwrap_or_default(),
            max_triangles: args.mesh_max_triangles,
        }),
    };
    let options = PrintOptions {
        scale: args.scale,
        relief_exaggeration: args.relief_exaggeration,
        base_mm: args.base_mm,
        adaptive,
        smallest_feature_mm: args.nozzle_mm,
    };
    // Everything the user can get wrong, before any work.
    options
        .check()
        .map_err(|e| option_error(e, &[], OPTION_NAMES))?;
    SolidFormat::from_path(&args.out)?;
    refuse_existing(&args.out, args.force)?;
    if let Some(report) = &args.report {
        refuse_existing(report, args.force)?;
    }
    let texture = crate::ui::open_complete_texture(&args.input)?;
    let bar = progress_bar(args.quiet);
    let mut progress = |fraction: f64, stage: &str| {
        bar.set_position((fraction * 100.0) as u64);
        bar.set_message(stage.to_string());
        true
    };
    let built = solid(&texture, &options, &mut progress)?;
    write_solid(&args.out, args.report.as_deref(), &built, args.force)?;
    bar.finish_and_clear();
    if !args.quiet {
        let [x, y, z] = built.extents_mm;
        eprintln!(
            "{x:.2} × {y:.2} × {z:.2} mm solid, {} triangles ({} on top, within {:.3} µm of the heights), {:.1} mm³: {}",
            built.mesh.triangles.len(),
            built.top_triangles,
            built.deviation_um,
            built.volume_mm3,
            printable(&args.out.display().to_string())
        );
    }
    Ok(())
}
