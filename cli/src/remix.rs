//! `microtexture remix tile|grow|blend|match`: new textures from reconstruction (or remix)
//! folders (`microtexture::remix`), written as texture folders like `reconstruct`'s outputs.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand, ValueEnum};
use microtexture::export::{write_texture, ExportOptions};
use microtexture::formats::maps::NormalConvention;
use microtexture::remix::blend::{blend, read_weight_map, Attractor, BlendMethod, Mix};
use microtexture::remix::steer::{steer, Targets};
use microtexture::remix::tile::seamless_tile;
use microtexture::remix::{grow, GrowMethod, SizeMm};
use microtexture::{NoProgress, Texture, Timings};

use crate::ui::{option_error, remove_staging_on_interrupt, CliResult};

#[derive(Subcommand)]
pub enum RemixCommand {
    /// A seamless tile (periodic + smooth decomposition), optionally of whole weave repeats.
    Tile {
        /// Reconstruction or remix folder (report.json, height.tiff, normals.tiff, albedo.png),
        /// or an instrument file of square pixels (non-measured points filled).
        input: PathBuf,
        /// Crop to a whole number of the texture's structural periods first (woven, knitted).
        #[arg(long)]
        whole_periods: bool,
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Synthesise a texture of any size from a scan.
    Grow {
        /// Reconstruction or remix folder.
        input: PathBuf,
        /// Output size in mm, WIDTHxHEIGHT (e.g. 20x20).
        #[arg(long)]
        size_mm: SizeMm,
        /// `auto` (the default): chosen by the source's measured structure — `quilting` for a
        /// repeat, or for grains and cells that random phase would turn into noise;
        /// `random-phase` for a Gaussian-like finish (the choice and its numbers are in
        /// report.json's provenance). `random-phase`: keeps the spectrum and the
        /// autocorrelation, seamless, but makes the heights Gaussian (fine stochastic finishes:
        /// bead-blasted, sanded). `quilting`: copies blocks of the source along minimum-error
        /// cuts, keeping cells, yarns and repeats whole. `by-example`: blends jittered cells of
        /// the source pixel by pixel, any size; keeps local structure, softened where cells
        /// overlap.
        #[arg(long, value_enum, default_value = "auto")]
        method: GrowChoice,
        /// Seed of the random choices (the same seed gives the same texture).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Quilting block or by-example cell side, mm (default: from the source's size).
        #[arg(long)]
        patch_mm: Option<f64>,
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Blend two scans of one pixel size (on their common centred window).
    Blend {
        /// Reconstruction or remix folder A (t = 0).
        a: PathBuf,
        /// Reconstruction or remix folder B (t = 1).
        b: PathBuf,
        /// Weight of B everywhere, 0..1.
        #[arg(long, conflicts_with_all = ["mask", "attractor"])]
        t: Option<f64>,
        /// Grey image of B's weight per pixel (black A, white B), the common window's size.
        #[arg(long, conflicts_with = "attractor")]
        mask: Option<PathBuf>,
        /// A point pulling towards B: x,y,radius in mm on the sample plane (origin at the
        /// centre, y up); repeatable.
        #[arg(long, value_parser = parse_attractor)]
        attractor: Vec<Attractor>,
        /// `auto` (histogram if either scan is structured), `spectral` or `histogram`.
        #[arg(long, value_enum, default_value = "auto")]
        method: BlendChoice,
        /// Seed of the shared random phase (spectral blends).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Steer a scan to target roughness: Sq, Ssk, Sku, PSD slope; scale, stretch, rotate.
    Match {
        /// Reconstruction or remix folder.
        input: PathBuf,
        #[command(flatten)]
        targets: TargetArgs,
        #[command(flatten)]
        output: OutputArgs,
    },
}

/// The targets of `remix match` (`microtexture::remix::steer::Targets`).
#[derive(Args)]
pub struct TargetArgs {
    /// Target RMS height Sq, µm.
    #[arg(long)]
    sq_um: Option<f64>,
    /// Target skewness Ssk.
    #[arg(long, allow_hyphen_values = true)]
    ssk: Option<f64>,
    /// Target kurtosis Sku (3 for a Gaussian).
    #[arg(long)]
    sku: Option<f64>,
    /// Target slope of the log–log radial PSD (negative).
    #[arg(long, allow_hyphen_values = true)]
    psd_slope: Option<f64>,
    /// Lateral scale of the features (2: twice as large).
    #[arg(long, default_value_t = 1.0)]
    scale: f64,
    /// Stretch along the lay direction.
    #[arg(long, default_value_t = 1.0)]
    stretch: f64,
    /// Rotation of the features, degrees counter-clockwise.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    rotate_deg: f64,
}

impl From<TargetArgs> for Targets {
    fn from(t: TargetArgs) -> Targets {
        Targets {
            sq_um: t.sq_um,
            ssk: t.ssk,
            sku: t.sku,
            psd_slope: t.psd_slope,
            scale: t.scale,
            stretch: t.stretch,
            rotate_deg: t.rotate_deg,
        }
    }
}

#[derive(Args)]
pub struct OutputArgs {
    /// Output folder (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Normal-map PNG convention: `opengl` (+Y up) or `directx` (Y flipped).
    #[arg(long, default_value = "opengl")]
    normal_convention: NormalConvention,
    /// Replace existing outputs.
    #[arg(long)]
    force: bool,
    /// No summary on stderr.
    #[arg(long)]
    quiet: bool,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum GrowChoice {
    Auto,
    RandomPhase,
    Quilting,
    ByExample,
}

impl From<GrowChoice> for GrowMethod {
    fn from(choice: GrowChoice) -> GrowMethod {
        match choice {
            GrowChoice::Auto => GrowMethod::Auto,
            GrowChoice::RandomPhase => GrowMethod::RandomPhase,
            GrowChoice::Quilting => GrowMethod::Quilting,
            GrowChoice::ByExample => GrowMethod::ByExample,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum BlendChoice {
    Auto,
    Spectral,
    Histogram,
}

fn parse_attractor(text: &str) -> Result<Attractor, String> {
    let numbers: Option<Vec<f64>> = text.split(',').map(|v| v.trim().parse().ok()).collect();
    match numbers.as_deref() {
        Some(&[x_mm, y_mm, radius_mm]) => Ok(Attractor {
            x_mm,
            y_mm,
            radius_mm,
        }),
        _ => Err(format!("`{text}`: expected x,y,radius in mm")),
    }
}

/// The library's parameter names that are this command's options.
const OPTIONS: &[&str] = &[
    "size_mm",
    "patch_mm",
    "t",
    "mask",
    "attractor",
    "sq_um",
    "ssk",
    "sku",
    "psd_slope",
    "scale",
    "stretch",
    "rotate_deg",
];

fn source(path: &Path) -> Result<Texture, Box<dyn std::error::Error>> {
    Ok(crate::ui::open_complete_texture(path)?)
}

pub fn run(command: RemixCommand) -> CliResult {
    remove_staging_on_interrupt()?;
    let mut timings = Timings::default();
    let (texture, output, summary) = match command {
        RemixCommand::Tile {
            input,
            whole_periods,
            output,
        } => {
            let from = source(&input)?;
            let (tile, periods) = timings
                .time("remix", || seamless_tile(&from, whole_periods))
                .map_err(|e| option_error(e, OPTIONS, &[]))?;
            let d = from.pixel_size_mm();
            let period = |p: Option<f64>| p.map_or("none".into(), |p| format!("{:.4} mm", p * d));
            let summary = format!(
                "tile, periods x {} y {}",
                period(periods.x_px),
                period(periods.y_px)
            );
            (tile, output, summary)
        }
        RemixCommand::Grow {
            input,
            size_mm,
            method,
            seed,
            patch_mm,
            output,
        } => {
            let from = source(&input)?;
            let grown = timings
                .time("remix", || {
                    grow(&from, size_mm, method.into(), seed, patch_mm)
                })
                .map_err(|e| option_error(e, OPTIONS, &[]))?;
            let chosen = grown.provenance().parameters["method"]
                .as_str()
                .unwrap_or("?")
                .to_owned();
            let how = match method {
                GrowChoice::Auto => format!("{chosen}, chosen by the source's structure"),
                _ => chosen,
            };
            (grown, output, format!("grown by {how}, seed {seed}"))
        }
        RemixCommand::Blend {
            a,
            b,
            t,
            mask,
            attractor,
            method,
            seed,
            output,
        } => {
            let (a, b) = (source(&a)?, source(&b)?);
            let mix = match (t, mask) {
                (Some(t), _) => Mix::Uniform(t),
                (None, Some(mask)) => {
                    Mix::Map(read_weight_map(&mask).map_err(|e| option_error(e, OPTIONS, &[]))?)
                }
                (None, None) if !attractor.is_empty() => Mix::Attractors(attractor),
                (None, None) => {
                    return Err("give the weight of B: --t, --mask or --attractor".into())
                }
            };
            let method = match method {
                BlendChoice::Auto => None,
                BlendChoice::Spectral => Some(BlendMethod::Spectral),
                BlendChoice::Histogram => Some(BlendMethod::Histogram),
            };
            let (blended, used) = timings
                .time("remix", || blend(&a, &b, &mix, method, seed))
                .map_err(|e| option_error(e, OPTIONS, &[]))?;
            (blended, output, format!("{} blend", used.as_str()))
        }
        RemixCommand::Match {
            input,
            targets,
            output,
        } => {
            let from = source(&input)?;
            let targets = Targets::from(targets);
            let steered = timings
                .time("remix", || steer(&from, &targets))
                .map_err(|e| option_error(e, OPTIONS, &[]))?;
            let parameters = &steered.provenance().parameters;
            let summary = format!(
                "requested {}, achieved {}",
                parameters["requested"], parameters["achieved"]
            );
            (steered, output, summary)
        }
    };
    let export = ExportOptions {
        normal_convention: output.normal_convention,
        replace: output.force,
        ..ExportOptions::default()
    };
    let report = write_texture(&output.out, &texture, &timings, &export, &mut NoProgress)?;
    if !output.quiet {
        let (w, h) = texture.size();
        let d = texture.pixel_size_mm();
        eprintln!(
            "{w}×{h} px ({:.2} × {:.2} mm): {summary}; {:.0} ms; outputs in {}",
            w as f64 * d,
            h as f64 * d,
            report.total_ms,
            output.out.display()
        );
    }
    Ok(())
}
