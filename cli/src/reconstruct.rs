//! `microtexture reconstruct`: a capture folder (or a folder of images and a device profile)
//! into every output of `microtexture::export`.

use std::path::PathBuf;

use clap::builder::TypedValueParser;
use clap::Args;
use microtexture::capture::{ReadLimits, DEFAULT_DECODE_BUDGET_BYTES};
use microtexture::export::{claim_outputs, reconstruct_into, ExportOptions, MeshFormats};
use microtexture::integrate::Integration;
use microtexture::maps::NormalConvention;
use microtexture::mesh::MeshOptions;
use microtexture::solve::Solver;
use microtexture::{Capture, Encoding, ReconstructOptions, Timings};

use crate::ui::{printable, progress_bar, remove_staging_on_interrupt, CliResult};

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
    /// Photometric stereo: `least-squares` or `robust` (shadows and highlights rejected).
    #[arg(long, default_value = "least-squares")]
    solver: Solver,
    /// Normal integration: `poisson` (least squares, Neumann boundary), `weighted-poisson`
    /// (weighted by the solve's confidence) or `frankot-chellappa` (periodic Fourier).
    #[arg(long, default_value = "poisson")]
    integration: Integration,
    /// Remove the least-squares plane from the height (default: only the mean).
    #[arg(long)]
    remove_plane: bool,
    /// Normal-map PNG convention: `opengl` (+Y up) or `directx` (Y flipped).
    #[arg(long, default_value = "opengl")]
    normal_convention: NormalConvention,
    /// The mesh files to write: `none`, or any of `obj`, `ply`, `stl` separated by commas.
    #[arg(long, default_value_t = MeshFormats::ALL)]
    meshes: MeshFormats,
    /// Use every N-th pixel row and column for the meshes (1 or more).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..).map(|v| v as usize))]
    mesh_step: usize,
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

pub fn run(args: ReconstructArgs) -> CliResult {
    remove_staging_on_interrupt()?;
    let export = ExportOptions {
        normal_convention: args.normal_convention,
        mesh: MeshOptions {
            step: args.mesh_step,
            ..MeshOptions::default()
        },
        mesh_formats: args.meshes,
        replace: args.force,
    };
    let claim = claim_outputs(&args.out, &export)?;
    let bar = progress_bar(args.quiet);
    let mut decode = Timings::default();
    bar.set_message("decode");
    let limits = ReadLimits {
        max_decoded_bytes: args.max_decode_mib << 20,
    };
    let mut capture = decode.time("decode", || {
        Capture::open_limited(&args.capture, args.profile.as_deref(), &limits)
    })?;
    if let Some(encoding) = args.encoding {
        capture.set_encoding(encoding);
    }
    for warning in capture.warnings() {
        bar.suspend(|| eprintln!("warning: {}", printable(warning)));
    }
    let options = ReconstructOptions {
        solver: args.solver,
        integration: args.integration,
        remove_plane: args.remove_plane,
    };
    // Decoding fills the first 10 %, the reconstruction and every output file the rest.
    let mut progress = |fraction: f64, stage: &str| {
        bar.set_position((10.0 + fraction * 90.0) as u64);
        bar.set_message(stage.to_string());
        true
    };
    let (reconstruction, report) =
        reconstruct_into(claim, &capture, &options, &export, &decode, &mut progress)?;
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
