//! `microtexture analyze`: ISO 25178 parameters, spectra and the thesis' statistics of a
//! reconstruction folder, a capture folder (reconstructed first) or a float height TIFF, into
//! `analysis.json` (`microtexture::analysis`), with its plots (`microtexture::plots`) and the
//! haptic card (`microtexture::analysis::haptic`).

use std::path::{Path, PathBuf};

use clap::Args;
use microtexture::analysis::filter::Form;
use microtexture::analysis::haptic::{HapticOptions, DEFAULT_SPEED_MM_S};
use microtexture::analysis::{
    analysis_memory, analyze, analyze_height, check_options, Analysis, AnalysisOptions,
};
use microtexture::budget::{admit, bytes, Estimate, PROCESS_BYTES};
use microtexture::capture::{CaptureSize, ReadLimits};
use microtexture::export::{
    claim_analysis_outputs, write_analysis_into, AnalysisExport, ANALYSIS_FILE,
    RESULT_BYTES_PER_PIXEL,
};
use microtexture::formats::maps::{read_tiff_grid, tiff_dimensions};
use microtexture::formats::source::{self, complete_square_height, SourceKind};
use microtexture::formats::texture_folder::{
    read_memory, read_texture, texture_files, texture_pixel_size_mm, texture_size,
    TEXTURE_BYTES_PER_PIXEL,
};
use microtexture::formats::{read_as, InstrumentFormat};
use microtexture::heightfield::{check_pixel_size_mm, HeightField};
use microtexture::pipeline::reconstruction_memory;
use microtexture::{reconstruct, Capture, Manifest, NoProgress, ReconstructOptions};

use crate::ui::CliResult;

#[derive(Args)]
pub struct AnalyzeArgs {
    /// A reconstruction folder (report.json, height.tiff, …), a capture folder (capture.json;
    /// reconstructed with the default options first) or a float height TIFF in mm.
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
    // Before any work: what the input is, the outputs claimed (refused before anything is
    // read), then from the headers the options the field bounds and the run's memory.
    let input = Input::of(&args.input, args.pixel_size_mm)?;
    let claim = claim_analysis_outputs(&args.out, &export, input.files()?)?;
    if let Some((size, pixel_size_mm, capture)) = input.field()? {
        check_options(&options, pixel_size_mm, size).map_err(filter_option)?;
        let plots = if export.plots { PLOTS_BYTES } else { 0 };
        admit(
            &input
                .memory(size, capture.as_ref(), &options)
                .plus(PROCESS_BYTES + plots),
        )?;
    }
    let analysis = input.analyze(&options)?;
    write_analysis_into(claim, &analysis, &export)?;
    if !args.quiet {
        let p = &analysis.parameters;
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

/// What `analyze` reads.
enum Input<'a> {
    /// A reconstruction or remix folder.
    Texture(&'a Path),
    /// A capture folder, reconstructed with the default options first.
    Capture(&'a Path),
    /// A float height TIFF and its pixel size.
    Tiff(&'a Path, f64),
    /// Another instrument's topography file: its size is known once it is read (within the
    /// decode budget, [`ReadLimits`]), so its analysis is admitted after the read.
    Instrument(&'a Path, InstrumentFormat),
}

impl<'a> Input<'a> {
    fn of(
        input: &'a Path,
        pixel_size_mm: Option<f64>,
    ) -> Result<Input<'a>, Box<dyn std::error::Error>> {
        let only_for_tiff = |kind: &str| -> Result<(), Box<dyn std::error::Error>> {
            match pixel_size_mm {
                Some(_) => Err(format!(
                    "--pixel-size-mm: {} is {kind}, which states its own pixel size; the option is for a height TIFF",
                    input.display()
                )
                .into()),
                None => Ok(()),
            }
        };
        let kind = source::identify(input)?;
        if kind != SourceKind::HeightTiff {
            only_for_tiff(&kind.describe())?;
        }
        match kind {
            SourceKind::TextureFolder => return Ok(Input::Texture(input)),
            SourceKind::Capture => return Ok(Input::Capture(input)),
            SourceKind::Instrument(format) => return Ok(Input::Instrument(input, format)),
            SourceKind::HeightTiff => {}
        }
        {
            let pixel_size_mm = pixel_size_mm.ok_or_else(|| {
                format!(
                    "--pixel-size-mm: required for the height TIFF {}",
                    input.display()
                )
            })?;
            let pixel_size_mm =
                check_pixel_size_mm(pixel_size_mm).map_err(|e| format!("--pixel-size-mm: {e}"))?;
            Ok(Input::Tiff(input, pixel_size_mm))
        }
    }

    /// The field's size and pixel size, from headers (a capture's from its manifest and
    /// images' headers; `None` for an instrument file).
    #[allow(clippy::type_complexity)]
    fn field(
        &self,
    ) -> Result<Option<((usize, usize), f64, Option<CaptureSize>)>, Box<dyn std::error::Error>>
    {
        Ok(Some(match self {
            Input::Texture(dir) => (texture_size(dir)?, texture_pixel_size_mm(dir)?, None),
            Input::Capture(dir) => {
                let size = Capture::size_of(dir, None)?;
                ((size.width, size.height), size.pixel_size_mm, Some(size))
            }
            Input::Tiff(path, pixel_size_mm) => (tiff_dimensions(path)?, *pixel_size_mm, None),
            Input::Instrument(..) => return Ok(None),
        }))
    }

    /// The peak memory of reading (or reconstructing) the input and analysing it, for a
    /// `size` field (of a capture of `capture`).
    fn memory(
        &self,
        size: (usize, usize),
        capture: Option<&CaptureSize>,
        options: &AnalysisOptions,
    ) -> Estimate {
        let pixels = size.0 * size.1;
        let analysis = analysis_memory(size, options).bytes;
        let bytes = match (self, capture) {
            (Input::Texture(_), _) => {
                let texture = bytes(pixels, TEXTURE_BYTES_PER_PIXEL);
                read_memory(size).bytes.max(texture + analysis)
            }
            (Input::Capture(_), Some(capture)) => {
                let reconstruction =
                    reconstruction_memory(size, capture.lights, &ReconstructOptions::default());
                let after = bytes(pixels, RESULT_BYTES_PER_PIXEL) + analysis;
                capture
                    .decode_memory()
                    .bytes
                    .max(capture.decoded_bytes + reconstruction.bytes.max(after))
            }
            _ => bytes(pixels, 4.0) + analysis,
        };
        Estimate::new(format!("analysing {}×{} px", size.0, size.1), bytes)
    }

    /// The files read, which no output may replace.
    fn files(&self) -> Result<Vec<PathBuf>, Box<dyn std::error::Error>> {
        Ok(match self {
            Input::Texture(dir) => texture_files(dir).into(),
            Input::Capture(dir) => {
                let (manifest, _) = Manifest::read(dir)?;
                manifest
                    .images
                    .iter()
                    .chain(&manifest.dark)
                    .map(|name| dir.join(name))
                    .chain(std::iter::once(dir.join("capture.json")))
                    .collect()
            }
            Input::Tiff(path, _) | Input::Instrument(path, _) => vec![path.to_path_buf()],
        })
    }

    fn analyze(&self, options: &AnalysisOptions) -> Result<Analysis, Box<dyn std::error::Error>> {
        Ok(match self {
            Input::Texture(dir) => analyze(&read_texture(dir)?, options)?,
            Input::Capture(dir) => {
                let capture = Capture::open(dir)?;
                let reconstruction =
                    reconstruct(&capture, &ReconstructOptions::default(), &mut NoProgress)?;
                drop(capture);
                analyze(&reconstruction.texture, options)?
            }
            Input::Tiff(path, pixel_size_mm) => {
                let height = HeightField {
                    heights_mm: read_tiff_grid(path)?,
                    pixel_size_mm: *pixel_size_mm,
                };
                analyze_height(&height, options)?
            }
            Input::Instrument(path, format) => {
                let topography = read_as(path, *format, &ReadLimits::default())?;
                let height = complete_square_height(path, &topography)?;
                drop(topography);
                let size = (height.width(), height.height());
                check_options(options, height.pixel_size_mm, size).map_err(filter_option)?;
                admit(&self.memory(size, None, options).plus(PROCESS_BYTES))?;
                analyze_height(&height, options)?
            }
        })
    }
}

/// The plots' rendering and PNG encoding beside the analysis: images of fixed size, measured
/// at 5–6 MiB above the analysis alone on a 0.3 Mpx texture.
const PLOTS_BYTES: u64 = 8 << 20;

/// An analysis option's error in the command line's terms (`--s-filter-mm`, …).
fn filter_option(error: microtexture::Error) -> Box<dyn std::error::Error> {
    crate::ui::option_error(error, &["s_filter_mm", "l_filter_mm", "form"], &[])
}
