//! `microtexture reconstruct`: a capture folder (or a folder of images and a device profile)
//! into every output of `microtexture::export`.

use std::path::PathBuf;

use clap::builder::TypedValueParser;
use clap::Args;
use microtexture::analysis::filter::Form;
use microtexture::budget::{admit, PROCESS_BYTES};
use microtexture::capture::{ReadLimits, DEFAULT_DECODE_BUDGET_BYTES};
use microtexture::export::{
    claim_outputs, reconstruct_into, reconstruction_run_memory, ExportOptions, MeshFormats, Outputs,
};
use microtexture::formats::maps::NormalConvention;
use microtexture::integrate::Integration;
use microtexture::mesh::{AdaptiveOptions, MeshOptions};
use microtexture::solve::Solver;
use microtexture::{Capture, Encoding, ReconstructOptions, Timings};

use crate::ui::{option_error, printable, progress_bar, CliResult};

#[derive(Args)]
pub struct ReconstructArgs {
    /// Capture folder holding capture.json and the images.
    capture: PathBuf,
    /// Device profile (profile.json) describing a folder of images without capture.json.
    #[arg(long)]
    profile: Option<PathBuf>,
    /// Output folder (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Photometric stereo: `least-squares`, `robust` (shadows and highlights rejected),
    /// `dichromatic` (highlights removed by colour, near-grey pixels robust) or `auto`
    /// (dichromatic where coloured, joined by a specular-lobe fit of the illuminant's colour
    /// where one is found; a specular-lobe fit where near-grey).
    #[arg(long, default_value = "least-squares")]
    solver: Solver,
    /// Normal integration: `poisson` (least squares, Neumann boundary), `weighted-poisson`
    /// (weighted by the solve's confidence), `frankot-chellappa` (periodic Fourier) or
    /// `bilateral` (steps cut instead of smeared; weighted by confidence too).
    #[arg(long, default_value = "poisson")]
    integration: Integration,
    /// Remove the least-squares plane from the height (default: only the mean); the same as
    /// `--form plane`.
    #[arg(long, conflicts_with = "form")]
    remove_plane: bool,
    /// F-operator applied to the height, as `analyze --form`: `none` (only the mean), `plane` or
    /// `poly:N` (N = 1..10).
    #[arg(long, default_value = "none")]
    form: Form,
    /// L-filter nesting index λc in mm: remove wavelengths longer than this from the height after
    /// the form (ISO 16610-61 Gaussian, 50 % at λc; default: none).
    #[arg(long, allow_negative_numbers = true)]
    l_filter_mm: Option<f64>,
    /// Fit the reflectance after the solve: per-pixel F₀ and GGX roughness (roughness.png,
    /// specular.png, orm.png, reflectance.tiff) and the albedo as the fitted diffuse colour where
    /// a lobe is found; it takes 10–20 times the default solve (default: no fit, no specular maps).
    #[arg(long)]
    reflectance: bool,
    /// Normal-map PNG convention: `opengl` (+Y up) or `directx` (Y flipped).
    #[arg(long, default_value = "opengl")]
    normal_convention: NormalConvention,
    /// The outputs to write, comma-separated: file names (`height.tiff`, `mesh.stl`, …) or groups
    /// (`all`, `maps`, `diagnostics`, `meshes`, `obj`, `ply`, `stl`, `preview`, `analysis` — the
    /// default analysis in report.json); `-ITEM` leaves one out, and a list that starts with a
    /// removal starts from `all` (e.g. `maps,stl` or `-meshes,-analysis`). report.json is always
    /// written.
    #[arg(long, default_value_t = Outputs::ALL, allow_hyphen_values = true)]
    outputs: Outputs,
    /// The mesh files to write: `none`, or any of `obj`, `ply`, `stl` separated by commas (narrows
    /// `--outputs`).
    #[arg(long, default_value_t = MeshFormats::ALL)]
    meshes: MeshFormats,
    /// Largest vertical deviation of the meshes from the height at any pixel centre, µm
    /// (adaptive meshes; default 1); 0 keeps the full grid.
    #[arg(long, conflicts_with = "mesh_step")]
    mesh_error_um: Option<f64>,
    /// Most triangles of an adaptive mesh (it stops there even above the error).
    #[arg(long, conflicts_with = "mesh_step")]
    mesh_max_triangles: Option<usize>,
    /// Mesh the grid of every N-th pixel row and column (1 or more) instead of adaptively.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..).map(|v| v as usize))]
    mesh_step: Option<usize>,
    /// Override the capture's `encoding` (`srgb` or `linear`).
    #[arg(long)]
    encoding: Option<Encoding>,
    /// Most MiB the capture's images may decode to together (refused before decoding).
    #[arg(long, default_value_t = DEFAULT_DECODE_BUDGET_BYTES >> 20, value_parser = clap::value_parser!(u64).range(1..))]
    max_decode_mib: u64,
    /// Replace existing outputs.
    #[arg(long)]
    force: bool,
    /// No progress or summary on stderr.
    #[arg(long)]
    quiet: bool,
}

/// The adaptive meshing asked for; `None` for the grid (`--mesh-step`, or `--mesh-error-um 0`).
fn mesh_density(args: &ReconstructArgs) -> Result<Option<AdaptiveOptions>, String> {
    if args.mesh_step.is_some() || args.mesh_error_um == Some(0.0) {
        if args.mesh_max_triangles.is_some() {
            return Err(
                "--mesh-max-triangles applies to adaptive meshes, not to the grid of --mesh-error-um 0"
                    .into(),
            );
        }
        return Ok(None);
    }
    let adaptive = AdaptiveOptions {
        max_error_um: args
            .mesh_error_um
            .unwrap_or(AdaptiveOptions::default().max_error_um),
        max_triangles: args.mesh_max_triangles,
        above_noise: args.mesh_error_um.is_none(),
    };
    adaptive.check().map_err(|e| {
        format!(
            "--mesh-error-um {} / --mesh-max-triangles: {e}",
            adaptive.max_error_um
        )
    })?;
    Ok(Some(adaptive))
}

pub fn run(args: ReconstructArgs) -> CliResult {
    let export = ExportOptions {
        normal_convention: args.normal_convention,
        mesh: MeshOptions {
            step: args.mesh_step.unwrap_or(1),
            ..MeshOptions::default()
        },
        adaptive: mesh_density(&args)?,
        outputs: args.outputs.with_meshes_only(args.meshes),
        replace: args.force,
    };
    let options = ReconstructOptions {
        solver: args.solver,
        integration: args.integration,
        form: if args.remove_plane {
            Form::Plane
        } else {
            args.form
        },
        l_filter_mm: args.l_filter_mm,
        reflectance: args.reflectance,
    };
    // Before any work, from the manifest and the images' headers: the decode budget, the
    // options the field bounds, and the run's memory.
    let limits = ReadLimits {
        max_decoded_bytes: args.max_decode_mib.saturating_mul(1 << 20),
    };
    let size = Capture::size_of(&args.capture, args.profile.as_deref())?;
    if size.decoded_bytes > limits.max_decoded_bytes {
        return Err(microtexture::Error::Budget {
            path: args.capture.clone(),
            what: "images",
            needed_bytes: size.decoded_bytes,
            budget_bytes: limits.max_decoded_bytes,
        }
        .into());
    }
    options
        .check(size.pixel_size_mm, (size.width, size.height))
        .map_err(|e| option_error(e, &["form", "l_filter_mm"], &[]))?;
    admit(&reconstruction_run_memory(&size, &options, &export).plus(PROCESS_BYTES))?;
    let claim = claim_outputs(&args.out, &export)?;
    let bar = progress_bar(args.quiet);
    let mut decode = Timings::default();
    bar.set_message("decode");
    let mut capture = decode.time("decode", || {
        Capture::open_limited(&args.capture, args.profile.as_deref(), &limits)
    })?;
    if let Some(encoding) = args.encoding {
        capture.set_encoding(encoding);
    }
    for warning in capture.warnings() {
        bar.suspend(|| eprintln!("warning: {}", printable(warning)));
    }
    // Decoding fills the first 10 %, the reconstruction and every output file the rest.
    let mut progress = |fraction: f64, stage: &str| {
        bar.set_position((10.0 + fraction * 90.0) as u64);
        bar.set_message(stage.to_string());
        true
    };
    let (reconstruction, report) =
        reconstruct_into(claim, &capture, &options, &export, &decode, &mut progress)
            .map_err(|e| option_error(e, &["form", "l_filter_mm"], &[]))?;
    bar.finish_and_clear();
    for warning in reconstruction.diagnostics.plausibility.warnings() {
        eprintln!("warning: {}", printable(&warning));
    }
    if !args.quiet {
        eprintln!(
            "{}×{} px at {} mm/px: height {:.4} … {:.4} mm; {:.0} ms; outputs in {}",
            capture.width(),
            capture.height(),
            capture.manifest().pixel_size_mm,
            report.height_min_mm,
            report.height_max_mm,
            report.total_ms,
            args.out.display()
        );
    }
    Ok(())
}
