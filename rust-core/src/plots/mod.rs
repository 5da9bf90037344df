//! Plots of an [`Analysis`] as PNG, drawn with `plotters` into memory and encoded by
//! [`crate::formats::maps`]:
//!
//! - [`HISTOGRAMS_FILE`]: the height (µm) and grey albedo histograms side by side, as in the
//!   thesis — the 256 bins of the statistics in `analysis.json` (the height as stored, over its
//!   range; the albedo over 0..1);
//! - [`ABBOTT_FIRESTONE_FILE`]: the material ratio curve with the ISO 13565-2 construction — the
//!   equivalent straight line, the core limits at its 0 % and 100 % heights (Sk between them),
//!   Smr1 and Smr2 where the curve crosses them, and the triangles of the same areas as the
//!   peaks above and the dales below the core, of heights Spk and Svk;
//! - [`RADIAL_PSD_FILE`]: the radial PSD on log–log axes, the fitted band shaded and the fitted
//!   power law drawn across it;
//! - [`PSD_FILE`], [`FFT_MAGNITUDE_FILE`]: the 2D PSD of the periodic component and the thesis'
//!   FFT magnitude of the analysed height, log10 colour scale (viridis, from the 1st percentile
//!   to the maximum of the positive values), zero frequency at the centre, fx right and fy up;
//!   each display pixel shows the largest value of the spectrum samples it covers, so a narrow
//!   peak survives the reduction of a large field;
//! - [`HAPTIC_CARD_FILE`]: the haptic card, its parameters beside the vibration spectrum;
//! - [`TREND_FILE`] ([`trend`]): parameters over a sample's scan dates, a panel each.
//!
//! Text is drawn by `ab_glyph` from a subset of Roboto Regular embedded in the library
//! (`rust-core/fonts/`, Apache-2.0): no system font, freetype or fontconfig is used. Colours are
//! the [`Palette`]'s.

use std::error::Error as StdError;
use std::path::Path;
use std::sync::Once;

use image::ExtendedColorType;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

use crate::analysis::haptic::HapticCard;
use crate::analysis::Analysis;
use crate::error::{Error, Result};
use crate::formats::maps;
use crate::grid::Grid;
use crate::texture::statistics::TextureStatistics;

mod trend;
pub use trend::{trend, Series, TREND_COLUMNS, TREND_FILE, TREND_PANEL_SIZE};

/// The height and albedo histograms.
pub const HISTOGRAMS_FILE: &str = "histograms.png";
/// The Abbott–Firestone curve and its construction.
pub const ABBOTT_FIRESTONE_FILE: &str = "abbott_firestone.png";
/// The radial PSD, log–log.
pub const RADIAL_PSD_FILE: &str = "radial_psd.png";
/// The 2D PSD as an image.
pub const PSD_FILE: &str = "psd.png";
/// The 2D FFT magnitude as an image.
pub const FFT_MAGNITUDE_FILE: &str = "fft_magnitude.png";
/// The haptic card.
pub const HAPTIC_CARD_FILE: &str = "haptic.png";
/// Every plot of an analysis (the haptic card aside).
pub const PLOT_FILES: [&str; 5] = [
    HISTOGRAMS_FILE,
    ABBOTT_FIRESTONE_FILE,
    RADIAL_PSD_FILE,
    PSD_FILE,
    FFT_MAGNITUDE_FILE,
];

/// Pixels of the histograms (two panels).
pub const HISTOGRAMS_SIZE: (u32, u32) = (1200, 500);
/// Pixels of the Abbott–Firestone and radial PSD plots.
pub const PLOT_SIZE: (u32, u32) = (800, 600);
/// Pixels of the spectrum images (with their colour bar).
pub const SPECTRUM_IMAGE_SIZE: (u32, u32) = (760, 640);
/// Width of the colour bar's strip at the right of a spectrum image, pixels.
pub const COLOUR_BAR_WIDTH: u32 = 130;
/// Pixels of the haptic card.
pub const HAPTIC_CARD_SIZE: (u32, u32) = (760, 400);

/// The colours of the plots, sRGB.
pub struct Palette;

impl Palette {
    /// Height histogram bars.
    pub const HEIGHT: [u8; 3] = [31, 119, 180];
    /// Albedo histogram bars.
    pub const ALBEDO: [u8; 3] = [255, 127, 14];
    /// Measured curves: the material ratio curve, the radial PSD, the vibration spectrum.
    pub const CURVE: [u8; 3] = [31, 119, 180];
    /// Fitted lines: the equivalent straight line, the PSD power law.
    pub const FIT: [u8; 3] = [214, 39, 40];
    /// The core limits, Smr1 and Smr2.
    pub const CORE: [u8; 3] = [100, 100, 100];
    /// The Spk and Svk triangles; the fitted band of the PSD (lightened).
    pub const AREA: [u8; 3] = [44, 160, 44];
}

fn colour([r, g, b]: [u8; 3]) -> RGBColor {
    RGBColor(r, g, b)
}

/// The embedded font: Roboto Regular (Google, Apache-2.0), subset to Latin-1, Greek,
/// super- and subscripts and a few signs (`rust-core/fonts/README.md`).
const FONT: &[u8] = include_bytes!("../../fonts/Roboto-Regular-subset.ttf");
const FAMILY: &str = "sans-serif";

fn register_font() {
    static REGISTERED: Once = Once::new();
    REGISTERED.call_once(|| {
        assert!(
            plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok(),
            "the embedded font is a valid TrueType font"
        );
    });
}

type DrawResult<T = ()> = std::result::Result<T, Box<dyn StdError>>;
type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// An 8-bit RGB image drawn in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Row-major RGB samples, top row first.
    pub rgb: Vec<u8>,
}

impl Plot {
    /// Draws plot `file` with `f` on a white canvas of `size`; `f` may return what it learnt of
    /// the layout. Drawing into memory with the embedded font fails only by a bug; the error
    /// names the plot.
    fn draw<T>(
        file: &str,
        size: (u32, u32),
        f: impl FnOnce(&Area<'_>) -> DrawResult<T>,
    ) -> Result<(Plot, T)> {
        register_font();
        let mut rgb = vec![255u8; size.0 as usize * size.1 as usize * 3];
        let failed = |e: &dyn std::fmt::Display| Error::Output {
            path: file.into(),
            message: format!("cannot draw the plot: {e}"),
        };
        let value = {
            let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
            let value = f(&root).map_err(|e| failed(&e))?;
            root.present().map_err(|e| failed(&e))?;
            value
        };
        let plot = Plot {
            width: size.0 as usize,
            height: size.1 as usize,
            rgb,
        };
        Ok((plot, value))
    }

    /// Writes the plot as an 8-bit RGB PNG, atomically.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        maps::write_png(
            path,
            &self.rgb,
            self.width,
            self.height,
            ExtendedColorType::Rgb8,
        )
    }
}

fn font(size: f64) -> TextStyle<'static> {
    (FAMILY, size).into_font().color(&BLACK)
}

/// Where a [`Label`]'s anchor is on its line of text: its left end, centre or right end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Align {
    Left,
    Centre,
    Right,
}

/// A line of text for [`draw_labels`]: its anchor in pixels (the top of the line, at its left
/// end, centre or right end as `align` says), its size in pixels and colour.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Label {
    pub(crate) text: String,
    pub(crate) at: (i32, i32),
    pub(crate) align: Align,
    pub(crate) size: f64,
    pub(crate) rgb: [u8; 3],
}

/// Draws `labels` with the embedded font onto `rgb`, an 8-bit RGB canvas of `size` pixels, row
/// major (the preview's legend). Like the plots, it fails only by a bug.
pub(crate) fn draw_labels(rgb: &mut [u8], size: (u32, u32), labels: &[Label]) -> Result<()> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    register_font();
    let failed = |e: &dyn std::fmt::Display| Error::Output {
        path: "preview.png".into(),
        message: format!("cannot draw the legend: {e}"),
    };
    let root = BitMapBackend::with_buffer(rgb, size).into_drawing_area();
    for label in labels {
        let horizontal = match label.align {
            Align::Left => HPos::Left,
            Align::Centre => HPos::Center,
            Align::Right => HPos::Right,
        };
        let style = (FAMILY, label.size)
            .into_font()
            .color(&colour(label.rgb))
            .pos(Pos::new(horizontal, VPos::Top));
        root.draw(&Text::new(label.text.as_str(), label.at, style))
            .map_err(|e| failed(&e))?;
    }
    root.present().map_err(|e| failed(&e))
}

/// A label: plain decimals (at most 4 places) from 0.001 to 10⁶, otherwise scientific with 3
/// significant digits.
fn number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-3..1e6).contains(&a) {
        let text = format!("{v:.4}");
        let text = text.trim_end_matches('0').trim_end_matches('.');
        if text == "-0" {
            "0".into()
        } else {
            text.into()
        }
    } else {
        let text = format!("{v:.2e}");
        match text.split_once('e') {
            Some((mantissa, exponent)) => {
                let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
                format!("{mantissa}e{exponent}")
            }
            None => text,
        }
    }
}

/// A range that is not empty (plotters needs lo < hi).
fn span(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    }
}

/// The x and y extents of `points`, `None` without any.
fn extents(points: &[(f64, f64)]) -> Option<((f64, f64), (f64, f64))> {
    (!points.is_empty()).then(|| {
        let fold = |v: &dyn Fn(&(f64, f64)) -> f64| {
            points
                .iter()
                .map(v)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x), b.max(x))
                })
        };
        (fold(&|p| p.0), fold(&|p| p.1))
    })
}

/// Sizes of a chart's frame, in pixels and points.
struct ChartFrame {
    caption_pt: f64,
    margin: u32,
    label_areas: (u32, u32),
    /// Tick labels; axis descriptions are one point larger.
    label_pt: f64,
}

/// A chart with logarithmic axes on a plot's drawing area.
type LogLogChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>;

/// A log–log chart over `x` × `y` with the house grid and labels.
fn log_log_chart<'a, 'b>(
    area: &'a Area<'b>,
    caption: &str,
    frame: ChartFrame,
    (x, y): ((f64, f64), (f64, f64)),
    (x_desc, y_desc): (&str, &str),
) -> DrawResult<LogLogChart<'a, 'b>> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, font(frame.caption_pt))
        .margin(frame.margin)
        .x_label_area_size(frame.label_areas.0)
        .y_label_area_size(frame.label_areas.1)
        .build_cartesian_2d((x.0..x.1).log_scale(), (y.0..y.1).log_scale())?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&|v| number(*v))
        .y_label_formatter(&|v| number(*v))
        .label_style(font(frame.label_pt))
        .axis_desc_style(font(frame.label_pt + 1.0))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    Ok(chart)
}

/// [`HISTOGRAMS_FILE`]: the height histogram (µm) beside the albedo's (only the height for a
/// height field alone).
pub fn histograms(analysis: &Analysis) -> Result<Plot> {
    let mut panels = vec![(
        &analysis.height_statistics,
        1e3,
        "height as stored (µm)",
        "Height",
        "µm",
        Palette::HEIGHT,
    )];
    if let Some(albedo) = &analysis.albedo_statistics {
        panels.push((
            albedo,
            1.0,
            "grey albedo (linear reflectance)",
            "Albedo",
            "",
            Palette::ALBEDO,
        ));
    }
    Ok(Plot::draw(HISTOGRAMS_FILE, HISTOGRAMS_SIZE, |root| {
        let areas = root.split_evenly((1, panels.len()));
        for (area, (stats, scale, x_desc, name, unit, bars)) in areas.iter().zip(&panels) {
            histogram_panel(area, stats, *scale, x_desc, name, unit, *bars)?;
        }
        Ok(())
    })?
    .0)
}

fn histogram_panel(
    area: &Area<'_>,
    stats: &TextureStatistics,
    scale: f64,
    x_desc: &str,
    name: &str,
    unit: &str,
    bars: [u8; 3],
) -> DrawResult {
    let (lo, hi) = span(
        stats.histogram_range.0 * scale,
        stats.histogram_range.1 * scale,
    );
    let most = stats.histogram.iter().copied().max().unwrap_or(0).max(1) as f64;
    let caption = format!(
        "{name}: mean {:.4} {unit}, σ {:.4} {unit}, skewness {:.2}, uniformity {:.4}, entropy {:.2} bits",
        stats.mean * scale,
        stats.std_dev * scale,
        stats.skewness,
        stats.uniformity,
        stats.entropy_bits
    );
    let mut chart = ChartBuilder::on(area)
        .caption(caption, font(15.0))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(lo..hi, 0.0..most * 1.05)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc(x_desc)
        .y_desc("pixels per bin")
        .x_label_formatter(&|v| number(*v))
        .y_label_formatter(&|v| number(*v))
        .label_style(font(13.0))
        .axis_desc_style(font(14.0))
        .draw()?;
    let width = (hi - lo) / stats.histogram.len() as f64;
    chart.draw_series(stats.histogram.iter().enumerate().map(|(bin, &count)| {
        let x0 = lo + bin as f64 * width;
        Rectangle::new(
            [(x0, 0.0), (x0 + width, count as f64)],
            colour(bars).filled(),
        )
    }))?;
    Ok(())
}

/// [`ABBOTT_FIRESTONE_FILE`]: the material ratio curve and its Sk / Spk / Svk construction.
pub fn abbott_firestone(analysis: &Analysis) -> Result<Plot> {
    let curve = &analysis.material_ratio;
    let p = &analysis.parameters.functional;
    let (upper, lower) = curve.core_limits_um();
    let (slope, intercept) = curve.core_line;
    let heights = &curve.height_um;
    let top = heights[0].max(upper + p.spk_um);
    let bottom = heights[heights.len() - 1].min(lower - p.svk_um);
    let pad = 0.05 * (top - bottom).max(1e-9);
    let (y0, y1) = span(bottom - pad, top + pad);
    Ok(Plot::draw(ABBOTT_FIRESTONE_FILE, PLOT_SIZE, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption("Abbott–Firestone curve (ISO 25178-2 / 13565-2)", font(18.0))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..100.0, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("material ratio (%)")
            .y_desc("height (µm)")
            .x_label_formatter(&|v| number(*v))
            .y_label_formatter(&|v| number(*v))
            .label_style(font(13.0))
            .axis_desc_style(font(14.0))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        let area = colour(Palette::AREA);
        chart
            .draw_series(std::iter::once(Polygon::new(
                vec![
                    (0.0, upper),
                    (0.0, upper + p.spk_um),
                    (p.smr1_percent, upper),
                ],
                area.mix(0.35).filled(),
            )))?
            .label(format!("Spk = {} µm", number(p.spk_um)))
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 16, y + 5)], area.mix(0.35).filled())
            });
        chart
            .draw_series(std::iter::once(Polygon::new(
                vec![
                    (100.0, lower),
                    (100.0, lower - p.svk_um),
                    (p.smr2_percent, lower),
                ],
                area.mix(0.6).filled(),
            )))?
            .label(format!("Svk = {} µm", number(p.svk_um)))
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 16, y + 5)], area.mix(0.6).filled())
            });
        let core = colour(Palette::CORE);
        let core_lines = [
            vec![(0.0, upper), (100.0, upper)],
            vec![(0.0, lower), (100.0, lower)],
            vec![(p.smr1_percent, y0), (p.smr1_percent, upper)],
            vec![(p.smr2_percent, y0), (p.smr2_percent, lower)],
        ];
        for (i, line) in core_lines.into_iter().enumerate() {
            let series = chart.draw_series(std::iter::once(PathElement::new(
                line,
                core.stroke_width(1),
            )))?;
            if i == 0 {
                series
                    .label(format!(
                        "Sk = {} µm, Smr1 = {:.1} %, Smr2 = {:.1} %",
                        number(p.sk_um),
                        p.smr1_percent,
                        p.smr2_percent
                    ))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], core));
            }
        }
        let fit = colour(Palette::FIT);
        chart
            .draw_series(LineSeries::new(
                [(0.0, intercept), (100.0, slope * 100.0 + intercept)],
                fit.stroke_width(2),
            ))?
            .label("equivalent straight line (40 % secant of least gradient)")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], fit.stroke_width(2)));
        let step = (heights.len() / 1000).max(1);
        let points = curve
            .material_ratio_percent
            .iter()
            .zip(heights)
            .enumerate()
            .filter(|(i, _)| i % step == 0 || *i == heights.len() - 1)
            .map(|(_, (&m, &h))| (m, h));
        let line = colour(Palette::CURVE);
        chart
            .draw_series(LineSeries::new(points, line.stroke_width(2)))?
            .label("material ratio curve")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], line.stroke_width(2))
            });
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(font(13.0))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })?
    .0)
}

/// [`RADIAL_PSD_FILE`]: the radial PSD (log–log), the fitted band and power law.
pub fn radial_psd(analysis: &Analysis) -> Result<Plot> {
    let radial = &analysis.spectrum.radial;
    let summary = &analysis.spectrum.summary;
    let points: Vec<(f64, f64)> = radial
        .frequency_per_mm
        .iter()
        .zip(&radial.psd_mm4)
        .filter(|&(&f, &p)| f > 0.0 && p > 0.0)
        .map(|(&f, &p)| (f, p))
        .collect();
    let ((f0, f1), (p0, p1)) = match extents(&points) {
        Some(((f0, f1), (p0, p1))) => ((f0 / 1.2, f1 * 1.2), (p0 / 3.0, p1 * 3.0)),
        None => ((0.1, 10.0), (1e-12, 1e-6)),
    };
    Ok(Plot::draw(RADIAL_PSD_FILE, PLOT_SIZE, |root| {
        let frame = ChartFrame {
            caption_pt: 18.0,
            margin: 15,
            label_areas: (50, 80),
            label_pt: 13.0,
        };
        let mut chart = log_log_chart(
            root,
            "Radially averaged PSD (periodic component)",
            frame,
            ((f0, f1), (p0, p1)),
            ("spatial frequency |f| (mm⁻¹)", "PSD (mm⁴)"),
        )?;
        let (b0, b1) = summary.fit_band_per_mm;
        let band = colour(Palette::AREA).mix(0.15);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(b0.max(f0), p0), (b1.min(f1), p1)],
                band.filled(),
            )))?
            .label(format!("fitted band {}–{} mm⁻¹", number(b0), number(b1)))
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], band.filled()));
        let line = colour(Palette::CURVE);
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                line.stroke_width(2),
            ))?
            .label("radial PSD")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], line.stroke_width(2))
            });
        if let (Some(slope), Some(c)) = (summary.psd_slope, summary.psd_prefactor_mm4) {
            let fit = colour(Palette::FIT);
            let law = |f: f64| c * f.powf(slope);
            chart
                .draw_series(LineSeries::new(
                    [(b0, law(b0)), (b1, law(b1))],
                    fit.stroke_width(2),
                ))?
                .label(format!(
                    "fit: slope {slope:.2}, Hurst H = {:.2}",
                    summary.hurst_exponent.unwrap_or(f64::NAN)
                ))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], fit.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(font(13.0))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })?
    .0)
}

/// [`PSD_FILE`]: the 2D PSD of the periodic component, log10 colours.
pub fn psd_image(analysis: &Analysis) -> Result<Plot> {
    spectrum_image(
        PSD_FILE,
        &analysis.spectrum.spectra.psd_image(),
        (analysis.pixel_size_mm, analysis.pixel_size_y_mm),
        "2D PSD of the periodic component",
        "log10 PSD (mm⁴)",
    )
}

/// [`FFT_MAGNITUDE_FILE`]: the thesis' FFT magnitude of the analysed height, log10 colours.
pub fn fft_magnitude_image(analysis: &Analysis) -> Result<Plot> {
    spectrum_image(
        FFT_MAGNITUDE_FILE,
        &analysis.spectrum.spectra.fft_magnitude_image(),
        (analysis.pixel_size_mm, analysis.pixel_size_y_mm),
        "2D FFT magnitude of the height",
        "log10 |FFT| (mm)",
    )
}

/// A centred spectrum (zero frequency at `(W/2, H/2)`, +fy up) with its axes in mm⁻¹ and a
/// colour bar of log10 values (module doc).
fn spectrum_image(
    file: &str,
    spectrum: &Grid<f32>,
    (dx, dy): (f64, f64),
    title: &str,
    bar: &str,
) -> Result<Plot> {
    let (w, h) = (spectrum.width(), spectrum.height());
    let logs: Vec<f32> = spectrum
        .as_slice()
        .iter()
        .map(|&v| {
            if v > 0.0 {
                v.log10()
            } else {
                f32::NEG_INFINITY
            }
        })
        .collect();
    let mut finite: Vec<f32> = logs.iter().copied().filter(|v| v.is_finite()).collect();
    let (lo, hi) = if finite.is_empty() {
        (-1.0, 0.0)
    } else {
        let at = (finite.len() - 1) / 100;
        let (_, &mut low, _) = finite.select_nth_unstable_by(at, f32::total_cmp);
        let high = finite.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        span(low as f64, high as f64)
    };
    // Column c shows fx = (c − W/2)/(W·Δx); row r shows fy = (H/2 − r)/(H·Δy); each pixel spans
    // one frequency step, so the axes run from the first pixel's edge to the last one's.
    let (cx, cy) = ((w / 2) as f64, (h / 2) as f64);
    let (dfx, dfy) = (1.0 / (w as f64 * dx), 1.0 / (h as f64 * dy));
    let x_range = ((-cx - 0.5) * dfx, (w as f64 - cx - 0.5) * dfx);
    let y_range = ((cy - h as f64 + 0.5) * dfy, (cy + 0.5) * dfy);
    let (mut plot, (xs, ys)) = Plot::draw(file, SPECTRUM_IMAGE_SIZE, |root| {
        let (main, side) = root.split_horizontally(SPECTRUM_IMAGE_SIZE.0 - COLOUR_BAR_WIDTH);
        let mut chart = ChartBuilder::on(&main)
            .caption(title, font(18.0))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("fx (mm⁻¹)")
            .y_desc("fy (mm⁻¹)")
            .x_label_formatter(&|v| number(*v))
            .y_label_formatter(&|v| number(*v))
            .label_style(font(13.0))
            .axis_desc_style(font(14.0))
            .draw()?;
        let mut colour_bar = ChartBuilder::on(&side)
            .margin_top(55)
            .margin_bottom(65)
            .margin_right(10)
            .y_label_area_size(75)
            .build_cartesian_2d(0.0..1.0, lo..hi)?;
        colour_bar
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(bar)
            .y_label_formatter(&|v| format!("{v:.1}"))
            .label_style(font(13.0))
            .axis_desc_style(font(14.0))
            .draw()?;
        let steps = 256;
        colour_bar.draw_series((0..steps).map(|i| {
            let (a, b) = (i as f64 / steps as f64, (i + 1) as f64 / steps as f64);
            Rectangle::new(
                [(0.0, lo + a * (hi - lo)), (1.0, lo + b * (hi - lo))],
                ViridisRGB.get_color((a + b) / 2.0).filled(),
            )
        }))?;
        Ok(chart.plotting_area().get_pixel_range())
    })?;
    // The image itself, into the plotting area plotters laid out.
    let (x0, x1) = (
        xs.start.max(0) as usize,
        (xs.end.max(0) as usize).min(plot.width),
    );
    let (y0, y1) = (
        ys.start.max(0) as usize,
        (ys.end.max(0) as usize).min(plot.height),
    );
    let (n, m) = (x1.saturating_sub(x0), y1.saturating_sub(y0));
    // Source columns/rows [start, end) behind display column/row i of n.
    let cover = |i: usize, n: usize, size: usize| {
        let start = i * size / n;
        (start, ((i + 1) * size / n).max(start + 1).min(size))
    };
    for py in 0..m {
        let rows = cover(py, m, h);
        for px in 0..n {
            let cols = cover(px, n, w);
            let value = (rows.0..rows.1)
                .flat_map(|r| logs[r * w + cols.0..r * w + cols.1].iter())
                .copied()
                .fold(f32::NEG_INFINITY, f32::max);
            let t = if value.is_finite() {
                ((value as f64 - lo) / (hi - lo)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let RGBColor(r, g, b) = ViridisRGB.get_color(t);
            let at = ((y0 + py) * plot.width + x0 + px) * 3;
            plot.rgb[at..at + 3].copy_from_slice(&[r, g, b]);
        }
    }
    Ok(plot)
}

/// [`HAPTIC_CARD_FILE`]: the card's parameters beside its vibration spectrum (log–log).
pub fn haptic_card(card: &HapticCard) -> Result<Plot> {
    let value = |name: &str| {
        card.parameters
            .iter()
            .find(|(n, _)| *n == name)
            .and_then(|(_, v)| *v)
    };
    let shown = |name: &str, label: &str, unit: &str| match value(name) {
        Some(v) => format!("{label} = {} {unit}", number(v)),
        None => format!("{label}: undefined"),
    };
    let vibration = &card.vibration;
    let lines = [
        shown("Sq_um", "Sq", "µm"),
        shown("Sdq", "Sdq", ""),
        shown("Spd_per_mm2", "Spd", "mm⁻²"),
        shown("Spc_per_mm", "Spc", "mm⁻¹"),
        shown("Str", "Str", ""),
        shown("Std_deg", "Std", "°"),
        shown("dominant_period_mm", "dominant period", "mm"),
        shown("psd_slope", "PSD slope", ""),
        match vibration.peak_frequency_hz {
            Some(f) => format!("vibration peak = {} Hz", number(f)),
            None => "vibration peak: none (flat)".into(),
        },
        format!(
            "RMS displacement = {} µm",
            number(vibration.rms_displacement_um)
        ),
    ];
    let points: Vec<(f64, f64)> = vibration
        .frequency_hz
        .iter()
        .zip(&vibration.psd_mm2_per_hz)
        .filter(|&(&f, &s)| f > 0.0 && s > 0.0)
        .map(|(&f, &s)| (f, s))
        .collect();
    // Seven decades below the peak are plenty; deeper is numerical dust.
    let ((f0, f1), (s0, s1)) = match extents(&points) {
        Some(((f0, f1), (s0, s1))) => ((f0, f1 * 1.1), ((s0 / 2.0).max(s1 * 1e-7), s1 * 3.0)),
        None => ((1.0, 1e3), (1e-12, 1e-6)),
    };
    Ok(Plot::draw(HAPTIC_CARD_FILE, HAPTIC_CARD_SIZE, |root| {
        let (text, chart_area) = root.split_horizontally(290);
        text.draw(&Text::new("Haptic card", (15, 15), font(22.0)))?;
        text.draw(&Text::new(
            format!(
                "sliding at {} mm/s, {}°",
                number(card.options.speed_mm_s),
                number(card.options.direction_deg)
            ),
            (15, 48),
            font(14.0),
        ))?;
        for (i, line) in lines.iter().enumerate() {
            text.draw(&Text::new(
                line.as_str(),
                (15, 85 + 28 * i as i32),
                font(15.0),
            ))?;
        }
        let frame = ChartFrame {
            caption_pt: 16.0,
            margin: 12,
            label_areas: (45, 75),
            label_pt: 12.0,
        };
        let mut chart = log_log_chart(
            &chart_area,
            "vibration under the contact",
            frame,
            ((f0, f1), (s0, s1)),
            ("temporal frequency (Hz)", "PSD (mm²/Hz)"),
        )?;
        chart.draw_series(LineSeries::new(
            points.iter().map(|&(f, s)| (f, s.max(s0))),
            colour(Palette::CURVE).stroke_width(1),
        ))?;
        if let Some(peak) = vibration.peak_frequency_hz {
            chart.draw_series(std::iter::once(Circle::new(
                (peak, s1 / 3.0),
                5,
                colour(Palette::FIT).filled(),
            )))?;
        }
        Ok(())
    })?
    .0)
}
