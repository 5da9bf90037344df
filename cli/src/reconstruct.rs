//! `microtexture reconstruct`: a capture folder (or a folder of images and a device profile)
//! into every output of `microtexture::export`.

use std::path::PathBuf;

use clap::Args;
use microtexture::export::{reconstruct_into, ExportOptions};
use microtexture::integrate::Integration;
use microtexture::maps::NormalConvention;
use microtexture::mesh::MeshOptions;
use microtexture::solve::Solver;
use microtexture::{Capture, Encoding, ReconstructOptions, Timings};

use crate::ui::{progress_bar, CliResult};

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
    /// Use every N-th pixel row and column for the meshes.
    #[arg(long, default_value_t = 1)]
    mesh_step: usize,
    /// Override the capture's `encoding` (`srgb` or `linear`).
    #[arg(long)]
    encoding: Option<Encoding>,
    /// Replace existing outputs.
    #[arg(long)]
    force: bool,
    /// No progress or summary on stderr.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: ReconstructArgs) -> CliResult {
    let bar = progress_bar(args.quiet);
    let mut decode = Timings::default();
    bar.set_message("decode");
    let mut capture = decode.time("decode", || match &args.profile {
        Some(profile) => Capture::open_with_profile(&args.capture, profile),
        None => Capture::open(&args.capture),
    })?;
    if let Some(encoding) = args.encoding {
        capture.set_encoding(encoding);
    }
    for warning in capture.warnings() {
        bar.suspend(|| eprintln!("warning: {warning}"));
    }
    let options = ReconstructOptions {
        solver: args.solver,
        integration: args.integration,
        remove_plane: args.remove_plane,
    };
    let export = ExportOptions {
        normal_convention: args.normal_convention,
        mesh: MeshOptions {
            step: args.mesh_step,
            ..MeshOptions::default()
        },
        replace: args.force,
    };
    let mut progress = |fraction: f64, stage: &str| {
        bar.set_position((10.0 + fraction * 60.0) as u64);
        bar.set_message(stage.to_string());
        true
    };
    let (_, report) = reconstruct_into(
        &args.out,
        &capture,
        &options,
        &export,
        &decode,
        &mut progress,
    )?;
    bar.finish_and_clear();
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
