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
use microtexture::analysis::{
    analysis_memory, analyze, analyze_height, check_options, AnalysisOptions,
};
use microtexture::budget::{admit, bytes, Estimate, PROCESS_BYTES};
use microtexture::export::{
    claim_analysis_outputs, write_analysis_into, AnalysisExport, ANALYSIS_FILE,
};
use microtexture::formats::source::{
    self, source_files, OpenOptions, Opened, SourceHeader, SourceKind,
};
use microtexture::heightfield::check_pixel_size_mm;

use crate::ui::CliResult;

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
    /// S-filter nesting index λs in mm (ISO 16610-61 Gaussian low-pass; default: the short
    /// limit of the scan's trusted waveband, see --full-band).
    #[arg(long)]
    s_filter_mm: Option<f64>,
    /// L-filter nesting index λc in mm (ISO 16610-61 Gaussian high-pass; default: the long
    /// limit of the scan's trusted waveband, see --full-band).
    #[arg(long)]
    l_filter_mm: Option<f64>,
    /// No default S/L filters: analyse every wavelength, also those outside the waveband the
    /// scan's report states its heights are trustworthy in.
    #[arg(long, conflicts_with_all = ["s_filter_mm", "l_filter_mm", "iso_nesting"])]
    full_band: bool,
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
    let mut options = AnalysisOptions {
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
    // Before any work: the outputs claimed (refused before anything is read), then from the
    // headers the options the field bounds and the run's memory (an instrument file's once it
    // is read, before the analysis).
    let claim = claim_analysis_outputs(&args.out, &export, source_files(&args.input)?)?;
    let input = Input::of(&args.input, args.pixel_size_mm)?;
    let plots = if export.plots { PLOTS_BYTES } else { 0 };
    let admit_for = |options: &AnalysisOptions, size: (usize, usize), spacing_mm: (f64, f64)| {
        check_options(options, spacing_mm, size).map_err(filter_option)?;
        admit(&input.memory(size, options).plus(PROCESS_BYTES + plots))?;
        CliResult::Ok(())
    };
    if let (Some(size), Some(spacing_mm)) = (input.header.size, input.spacing_mm) {
        admit_for(&options, size, spacing_mm)?;
    }
    let open = OpenOptions {
        pixel_size_mm: args.pixel_size_mm,
        ..OpenOptions::default()
    };
    let (kind, opened) = source::open(&args.input, &open)?;
    let height = match &opened {
        Opened::Texture(texture) => texture.height_field(),
        Opened::Height(height) => height,
    };
    // Without explicit filters: the scan's trusted waveband, or the reason it is not used.
    let explicit = args.s_filter_mm.is_some() || args.l_filter_mm.is_some() || args.iso_nesting;
    let note = (!explicit)
        .then(|| default_filters(&args.input, kind, height, args.full_band, &mut options));
    admit_for(
        &options,
        (height.width(), height.height()),
        height.spacing_mm(),
    )?;
    let mut analysis = match opened {
        Opened::Texture(texture) => analyze(&texture, &options)?,
        Opened::Height(height) => analyze_height(&height, &options)?,
    };
    analysis.filters.note = note;
    write_analysis_into(claim, &analysis, &export)?;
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
        if let Some(note) = &analysis.filters.note {
            eprintln!("filters: {note}");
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

/// What `analyze` reads: the source's headers, and its spacing where a header or
/// `--pixel-size-mm` (a height TIFF's) states it.
struct Input {
    header: SourceHeader,
    spacing_mm: Option<(f64, f64)>,
}

impl Input {
    /// The headers of `input`, `--pixel-size-mm` checked: required for a height TIFF, refused
    /// for every other source (they state theirs).
    fn of(input: &Path, pixel_size_mm: Option<f64>) -> Result<Input, Box<dyn std::error::Error>> {
        let header = source::header(input)?;
        let spacing_mm = match (header.kind, pixel_size_mm) {
            (SourceKind::HeightTiff, Some(d)) => {
                let d = check_pixel_size_mm(d).map_err(|e| format!("--pixel-size-mm: {e}"))?;
                Some((d, d))
            }
            (SourceKind::HeightTiff, None) => {
                return Err(format!(
                    "--pixel-size-mm: required for the height TIFF {}",
                    input.display()
                )
                .into())
            }
            (kind, Some(_)) => {
                return Err(format!(
                    "--pixel-size-mm: {} is {}, which states its own pixel size; the option is \
                     for a height TIFF",
                    input.display(),
                    kind.describe()
                )
                .into())
            }
            (_, None) => header.spacing_mm,
        };
        Ok(Input { header, spacing_mm })
    }

    /// The peak memory of opening (a capture: reconstructing) the input and analysing it, for
    /// a `size` field: the opening, then what it opened (a texture, or heights alone) beside
    /// the analysis.
    fn memory(&self, size: (usize, usize), options: &AnalysisOptions) -> Estimate {
        let pixels = size.0.saturating_mul(size.1);
        let analysis = analysis_memory(size, options).bytes;
        let (opening, held) = match self.header.kind {
            SourceKind::TextureFolder | SourceKind::Capture => (
                self.header.open_memory(size, &OpenOptions::default()).bytes,
                SourceHeader::held_bytes(size),
            ),
            SourceKind::HeightTiff | SourceKind::Instrument(_) => (
                bytes(pixels, HEIGHTS_READ_BYTES_PER_PIXEL),
                bytes(pixels, 4.0),
            ),
        };
        Estimate::new(
            format!("analysing {}×{} px", size.0, size.1),
            opening.max(held.saturating_add(analysis)),
        )
    }
}

/// Peak bytes per pixel of reading heights alone (a height TIFF, an instrument file): the
/// file's grid in f64 beside the heights in mm (f32).
const HEIGHTS_READ_BYTES_PER_PIXEL: f64 = 12.0;

/// The plots' rendering and PNG encoding beside the analysis: images of fixed size, measured
/// at 5–6 MiB above the analysis alone on a 0.3 Mpx texture.
const PLOTS_BYTES: u64 = 8 << 20;

/// An analysis option's error in the command line's terms (`--s-filter-mm`, …).
fn filter_option(error: microtexture::Error) -> Box<dyn std::error::Error> {
    crate::ui::option_error(error, &["s_filter_mm", "l_filter_mm", "form"], &[])
}

/// The default S/L filters of an analysis without explicit ones: the scan's trusted waveband
/// set into `options` (none with `full_band`), and the note that says which or why none.
fn default_filters(
    input: &Path,
    kind: SourceKind,
    height: &microtexture::heightfield::HeightField,
    full_band: bool,
    options: &mut AnalysisOptions,
) -> String {
    if full_band {
        return "every wavelength (--full-band): no default S/L filters".to_string();
    }
    let band = source::trusted_waveband(
        input,
        kind,
        (height.width(), height.height()),
        height.pixel_size_mm.max(height.pixel_size_y_mm),
    );
    match band {
        Ok(band) => {
            options.s_filter_mm = Some(band.short_mm);
            options.l_filter_mm = band.long_mm;
            format!(
                "the scan's trusted waveband (its instrument limits): S {} mm, L {}",
                band.short_mm,
                band.long_mm
                    .map_or("none (field too small)".to_string(), |l| format!("{l} mm"))
            )
        }
        Err(reason) => format!("no default S/L filters: {reason}"),
    }
}
