//! `microtexture analyze`: ISO 25178 parameters, spectra and the thesis' statistics of a
//! reconstruction folder, a capture folder (reconstructed first), a float height TIFF or
//! another instrument's file (X3P, SDF, SUR, PLU, OPD: its spacings and non-measured points
//! from the file), into
//! `analysis.json` (`microtexture::analysis`), with its plots (`microtexture::plots`) and the
//! haptic card (`microtexture::analysis::haptic`).

use std::path::{Path, PathBuf};

use clap::Args;
use microtexture::analysis::filter::Form;
use microtexture::analysis::haptic::{HapticOptions, DEFAULT_SPEED_MM_S};
use microtexture::analysis::{analyze, analyze_height, Analysis, AnalysisOptions};
use microtexture::export::{write_analysis, AnalysisExport, ANALYSIS_FILE};
use microtexture::formats::source::{self, OpenOptions, Opened};

use crate::ui::{remove_staging_on_interrupt, CliResult};

#[derive(Args)]
pub struct AnalyzeArgs {
    /// A reconstruction folder (report.json, height.tiff, …), a capture folder (capture.json;
    /// reconstructed with the default options first), a float height TIFF in mm, or an
    /// instrument file: X3P, SDF, Digital Surf SUR, Sensofar PLU, Veeco/Wyko OPD (pixel sizes
    /// and non-measured points from the file).
    input: PathBuf,
    /// Output folder for analysis.json, the plots and the haptic card (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Pixel size in mm (required for a height TIFF, refused otherwise).
    #[arg(long)]
    pixel_size_mm: Option<f64>,
    /// F-operator: `plane`, `poly:N` (N = 1..10) or `none`.
    #[arg(long, default_value = "plane")]
    form: Form,
    /// S-filter nesting index λs in mm (ISO 16610-61 Gaussian low-pass; default: none).
    #[arg(long)]
    s_filter_mm: Option<f64>,
    /// L-filter nesting index λc in mm (ISO 16610-61 Gaussian high-pass; default: none).
    #[arg(long)]
    l_filter_mm: Option<f64>,
    /// Choose λs and λc from the ISO 25178-3 preferred series for this pixel size and field.
    #[arg(long)]
    iso_nesting: bool,
    /// Sliding speed of the haptic card's contact, mm/s.
    #[arg(long, default_value_t = DEFAULT_SPEED_MM_S)]
    speed_mm_s: f64,
    /// Sliding direction of the haptic card's contact, degrees counter-clockwise from +x (y up).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    direction_deg: f64,
    /// Write analysis.json and haptic.json only, no PNG plots.
    #[arg(long)]
    no_plots: bool,
    /// Replace an existing analysis (and remove its files this run does not write).
    #[arg(long)]
    force: bool,
    /// No summary on stderr.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: AnalyzeArgs) -> CliResult {
    remove_staging_on_interrupt()?;
    let options = AnalysisOptions {
        form: args.form,
        s_filter_mm: args.s_filter_mm,
        l_filter_mm: args.l_filter_mm,
        iso_nesting: args.iso_nesting,
    };
    let export = AnalysisExport {
        plots: !args.no_plots,
        haptic: Some(
            HapticOptions {
                speed_mm_s: args.speed_mm_s,
                direction_deg: args.direction_deg,
            }
            .checked()?,
        ),
        replace: args.force,
    };
    let analysis = analyze_input(&args.input, args.pixel_size_mm, &options)?;
    write_analysis(&args.out, &analysis, &export)?;
    if !args.quiet {
        let p = &analysis.parameters;
        if analysis.pixel_size_y_mm != analysis.pixel_size_mm {
            eprintln!(
                "non-square pixels: {} × {} µm (x × y)",
                analysis.pixel_size_mm * 1e3,
                analysis.pixel_size_y_mm * 1e3
            );
        }
        let missing = &analysis.non_measured;
        if missing.points > 0 {
            eprintln!(
                "{} non-measured points ({:.2} %): height parameters over the measured points, \
                 slopes, spatial, features and spectra on the surface filled by Laplace \
                 interpolation",
                missing.points,
                100.0 * missing.share
            );
        }
        eprintln!(
            "{}×{} px: Sa {:.3} µm, Sq {:.3} µm, Sdq {:.3}, Sal {}, Std {:.1}°, dominant period {:.4} mm; {}",
            analysis.width,
            analysis.height,
            p.height.sa_um,
            p.height.sq_um,
            p.hybrid.sdq,
            p.spatial
                .sal_mm
                .map_or("undefined".into(), |v| format!("{v:.4} mm")),
            p.spatial.std_deg,
            analysis.spectrum.summary.dominant_period_mm,
            args.out.join(ANALYSIS_FILE).display()
        );
    }
    Ok(())
}

fn analyze_input(
    input: &Path,
    pixel_size_mm: Option<f64>,
    options: &AnalysisOptions,
) -> Result<Analysis, Box<dyn std::error::Error>> {
    let open = OpenOptions {
        pixel_size_mm,
        ..OpenOptions::default()
    };
    let (_, opened) = source::open(input, &open).map_err(|e| match e {
        microtexture::Error::Parameter {
            name: "pixel_size_mm",
            message,
        } => format!("--pixel-size-mm: {message}").into(),
        other => Box::new(other) as Box<dyn std::error::Error>,
    })?;
    Ok(match opened {
        Opened::Texture(texture) => analyze(&texture, options)?,
        Opened::Height(height) => analyze_height(&height, options)?,
    })
}
