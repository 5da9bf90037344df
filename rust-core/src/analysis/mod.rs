//! Areal texture analysis of a [`Texture`] per ISO 25178: the S-F-L pipeline ([`filter`]),
//! height ([`height`]), hybrid ([`hybrid`]), spatial ([`spatial`]), functional ([`functional`])
//! and feature ([`features`]) parameters, spectra ([`spectrum`]), and the histogram statistics
//! of the thesis ([`crate::texture::statistics`], unchanged; W. W. Chi, M.S. thesis, Carnegie
//! Mellon University, 2019, `docs/methods/references.md`) — written as `analysis.json` (format
//! [`ANALYSIS_FORMAT`]).
//!
//! Units: heights in the texture are mm; parameters carry their unit in their name (`Sa_um`,
//! `Sal_mm`, `Sdr_percent`, `Vmp_ml_m2`, `Spd_per_mm2`, …). Lateral coordinates follow the
//! project frame: x = columns (right), y = up; angles counter-clockwise from +x.
//!
//! Pipeline: F-operator (default: plane) → S-filter → L-filter (default: neither, as in Gwyddion
//! and surfalize, so numbers compare) → every parameter on the same scale-limited surface. What
//! was applied is part of the result ([`filter::AppliedFilters`]). The histogram statistics are
//! those of `report.json`: of the texture's height as stored and of its grey albedo.
//!
//! **Non-square pixels** (other instruments' files): every length, slope, area and frequency
//! uses the spacing of its own axis, Δx between columns and Δy between rows.
//!
//! **Non-measured points** (NaN heights, as other instruments' files mark them), as ISO 25178-2
//! defines the parameters over the measured points of the definition area: the F-operator is
//! fitted to the measured points; the form-removed heights are then filled by Laplace
//! interpolation ([`crate::fill`]) so that the filters, the FFT-based spectra and ACF, the slopes
//! and the features can run on a full grid; the **height** parameters (Sa, Sq, Sp, Sv, Sz, Ssk,
//! Sku), the material-ratio curve and its functional parameters, and the height statistics are
//! taken over the **measured points only**; the **hybrid** (Sdq, Sdr), **spatial** (Sal, Str, Std),
//! **feature** parameters and the **spectra** over the filled surface. The count, the share and
//! the fill are part of the result ([`NonMeasured`]).

pub mod features;
pub mod filter;
pub mod functional;
pub mod haptic;
pub mod height;
pub mod hybrid;
pub mod spatial;
pub mod spectrum;

use serde_json::{json, Map, Value};

use crate::error::{Error, Result};
use crate::fill::{laplace_fill, Fill};
use crate::heightfield::HeightField;
use crate::progress::Timings;
use crate::texture::statistics::{albedo_grey_statistics, height_statistics, TextureStatistics};
use crate::texture::Texture;
use features::FeatureParameters;
use filter::{AppliedFilters, Form};
use functional::{FunctionalParameters, MaterialRatioCurve};
use height::HeightParameters;
use hybrid::HybridParameters;
use spatial::{Autocorrelation, SpatialParameters};
use spectrum::{AngularSpectrum, RadialPsd, Spectra, SpectrumSummary};

/// The `format` of `analysis.json`.
pub const ANALYSIS_FORMAT: &str = "microtexture-analysis/1";

/// Smallest field analysed, pixels per side (the ACF, the secant and the curvature need a few).
pub const MIN_SIDE_PX: usize = 8;

/// The mean of `z`, the same on any number of threads.
pub(crate) fn mean(z: &[f64]) -> f64 {
    crate::stats::in_blocks(z, |b| b.iter().sum::<f64>())
        .iter()
        .sum::<f64>()
        / z.len().max(1) as f64
}

/// What to remove before analysis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AnalysisOptions {
    /// The F-operator (default: plane).
    pub form: Form,
    /// S-filter nesting index λs, mm (default: none).
    pub s_filter_mm: Option<f64>,
    /// L-filter nesting index λc, mm (default: none).
    pub l_filter_mm: Option<f64>,
    /// Choose λs and λc by [`filter::iso_nesting_indexes`] (not with explicit values).
    pub iso_nesting: bool,
}

/// Every parameter of one scale-limited surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters {
    /// Height parameters.
    pub height: HeightParameters,
    /// Hybrid parameters.
    pub hybrid: HybridParameters,
    /// Spatial parameters.
    pub spatial: SpatialParameters,
    /// Functional parameters.
    pub functional: FunctionalParameters,
    /// Feature parameters.
    pub features: FeatureParameters,
}

/// The spectra of the scale-limited surface and what is read from them.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectrumAnalysis {
    /// The 2D spectra themselves: the PSD and the thesis' FFT magnitude as images
    /// ([`Spectra::psd_image`], [`Spectra::fft_magnitude_image`]), profile spectra
    /// ([`Spectra::profile_psd`]). Two half-plane arrays of complex numbers: 16·(W/2 + 1)·H bytes
    /// each (5 MiB for 640×480, 80 MiB for 5 MP), kept for plots and the haptic card.
    pub spectra: Spectra,
    /// Dominant period and lay, PSD slope.
    pub summary: SpectrumSummary,
    /// The radially averaged PSD.
    pub radial: RadialPsd,
    /// The angular spectrum.
    pub angular: AngularSpectrum,
}

/// The non-measured points of an analysed field and how they were treated (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct NonMeasured {
    /// Non-measured points.
    pub points: usize,
    /// Their share of the grid, 0..1.
    pub share: f64,
    /// The fill of the form-removed heights (`None` when every point is measured).
    pub fill: Option<Fill>,
}

impl NonMeasured {
    /// As written into `analysis.json` (`non_measured`).
    pub fn to_json(&self) -> Value {
        json!({
            "points": self.points,
            "share_percent": 100.0 * self.share,
            "height_and_functional_parameters": "over the measured points",
            "hybrid_spatial_feature_parameters_and_spectra": "over the surface filled after the F-operator",
            "fill": self.fill.map(|f| f.to_json()),
        })
    }
}

/// The result of [`analyze`].
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// Columns of the analysed field.
    pub width: usize,
    /// Rows of the analysed field.
    pub height: usize,
    /// Object-space size of one pixel along x (the spacing of the columns), mm.
    pub pixel_size_mm: f64,
    /// Object-space size of one pixel along y (the spacing of the rows), mm: `pixel_size_mm`
    /// for square pixels.
    pub pixel_size_y_mm: f64,
    /// The non-measured points and their fill.
    pub non_measured: NonMeasured,
    /// The F-operator and S/L filters as applied.
    pub filters: AppliedFilters,
    /// The areal parameters.
    pub parameters: Parameters,
    /// The Abbott–Firestone (material ratio) curve.
    pub material_ratio: MaterialRatioCurve,
    /// The spectra and what is read from them.
    pub spectrum: SpectrumAnalysis,
    /// The thesis' statistics of the height as stored (mm).
    pub height_statistics: TextureStatistics,
    /// The thesis' statistics of the grey albedo (`None` for a height field alone).
    pub albedo_statistics: Option<TextureStatistics>,
    /// Time per stage, ms.
    pub timings: Timings,
}

/// Analyses a texture: its height (parameters, spectra, statistics) and its albedo (statistics).
pub fn analyze(texture: &Texture, options: &AnalysisOptions) -> Result<Analysis> {
    let mut analysis = analyze_height(texture.height_field(), options)?;
    analysis.albedo_statistics = Some(albedo_grey_statistics(texture.albedo().as_slice()));
    Ok(analysis)
}

/// Analyses a height field alone (no albedo statistics).
pub fn analyze_height(height: &HeightField, options: &AnalysisOptions) -> Result<Analysis> {
    let size = (height.width(), height.height());
    if size.0 < MIN_SIDE_PX || size.1 < MIN_SIDE_PX {
        return Err(Error::parameter(
            "height",
            format!(
                "{}×{} px; the analysis needs at least {MIN_SIDE_PX}×{MIN_SIDE_PX}",
                size.0, size.1
            ),
        ));
    }
    if let Some(bad) = height
        .heights_mm
        .as_slice()
        .iter()
        .find(|v| v.is_infinite())
    {
        return Err(Error::parameter(
            "height",
            format!(
                "holds {bad}: every height must be a finite number of mm (NaN marks a \
                 non-measured point)"
            ),
        ));
    }
    height.check_spacing()?;
    let spacing = height.spacing_mm();
    let missing = height.non_measured();
    let filters = resolve_filters(options, spacing, size)?;
    let mut timings = Timings::default();
    let mut z = timings.time("form", || filter::remove_form(height, filters.form))?;
    // Which points are measured, when some are not.
    let measured: Option<Vec<bool>> =
        (missing > 0).then(|| z.iter().map(|v| !v.is_nan()).collect());
    let fill = match missing {
        0 => None,
        _ => Some(timings.time("fill", || laplace_fill(&mut z, size, spacing))?),
    };
    let z = timings.time("filters", || {
        filter::apply_gaussian_filters(z, size, spacing, filters.s_filter_mm, filters.l_filter_mm)
    });
    // The measured points of the scale-limited surface (all of it when every point is).
    let measured_z: Option<Vec<f64>> = measured.as_ref().map(|m| {
        z.iter()
            .zip(m)
            .filter(|(_, &m)| m)
            .map(|(&v, _)| v)
            .collect()
    });
    let z_measured: &[f64] = measured_z.as_deref().unwrap_or(&z);
    let stored_measured: Option<Vec<f32>> = measured.as_ref().map(|_| {
        height
            .heights_mm
            .as_slice()
            .iter()
            .copied()
            .filter(|v| !v.is_nan())
            .collect()
    });
    let stored: &[f32] = stored_measured
        .as_deref()
        .unwrap_or(height.heights_mm.as_slice());
    // Two branches of about equal work at every size: the sequential stages (the flooding of
    // the features, the sort of the material ratio and of the statistics) beside the FFT-bound
    // ones, whose parallel loops the first branch's thread joins once it is done.
    let (mut sequential, mut transforms) = (Timings::default(), Timings::default());
    let (
        (features, material_ratio, height_statistics),
        (height_parameters, hybrid, spectra, summary, radial, angular, spatial),
    ) = rayon::join(
        || {
            let features = sequential.time("features", || {
                features::feature_parameters(&z, size, spacing)
            });
            let material_ratio =
                sequential.time("functional", || MaterialRatioCurve::new(z_measured));
            let height_statistics = sequential.time("statistics", || height_statistics(stored));
            (features, material_ratio, height_statistics)
        },
        || {
            let height_parameters =
                transforms.time("height", || height::height_parameters(z_measured));
            let hybrid = transforms.time("hybrid", || hybrid::hybrid_parameters(&z, size, spacing));
            let (spectra, summary, radial, angular) = transforms.time("spectrum", || {
                let spectra = Spectra::new(&z, size, spacing);
                let radial = spectra.radial_psd();
                let (summary, angular) = (spectra.summary(&radial), spectra.angular_spectrum());
                (spectra, summary, radial, angular)
            });
            let acf = transforms.time("autocorrelation", || Autocorrelation::new(&z, size));
            let spatial = transforms.time("spatial", || {
                spatial::spatial_parameters(&acf, &angular, spacing)
            });
            (
                height_parameters,
                hybrid,
                spectra,
                summary,
                radial,
                angular,
                spatial,
            )
        },
    );
    timings.stages.extend(transforms.stages);
    timings.stages.extend(sequential.stages);
    Ok(Analysis {
        width: size.0,
        height: size.1,
        pixel_size_mm: spacing.0,
        pixel_size_y_mm: spacing.1,
        non_measured: NonMeasured {
            points: missing,
            share: missing as f64 / (size.0 * size.1) as f64,
            fill,
        },
        filters,
        parameters: Parameters {
            height: height_parameters,
            hybrid,
            spatial,
            functional: material_ratio.parameters(),
            features,
        },
        material_ratio,
        spectrum: SpectrumAnalysis {
            spectra,
            summary,
            radial,
            angular,
        },
        height_statistics,
        albedo_statistics: None,
        timings,
    })
}

/// The filters the options ask for on this grid, checked.
fn resolve_filters(
    options: &AnalysisOptions,
    spacing_mm: (f64, f64),
    size: (usize, usize),
) -> Result<AppliedFilters> {
    // A nesting index must span two pixels of the longer spacing.
    let pixel_size_mm = spacing_mm.0.max(spacing_mm.1);
    filter::check_form(options.form)?;
    let (s_filter_mm, l_filter_mm) = if options.iso_nesting {
        if options.s_filter_mm.is_some() || options.l_filter_mm.is_some() {
            return Err(Error::parameter(
                "iso_nesting",
                "chooses the S- and L-filter nesting indexes itself: give either it or \
                 s_filter_mm / l_filter_mm, not both",
            ));
        }
        let (s, l) = filter::iso_nesting_indexes(spacing_mm, size);
        (Some(s), l)
    } else {
        (options.s_filter_mm, options.l_filter_mm)
    };
    let s_filter_mm = s_filter_mm
        .map(|v| filter::check_nesting_index("s_filter_mm", v, pixel_size_mm))
        .transpose()?;
    let l_filter_mm = l_filter_mm
        .map(|v| filter::check_nesting_index("l_filter_mm", v, pixel_size_mm))
        .transpose()?;
    if let (Some(s), Some(l)) = (s_filter_mm, l_filter_mm) {
        if s >= l {
            return Err(Error::parameter(
                "l_filter_mm",
                format!("{l} mm must be longer than the S-filter's {s} mm (s_filter_mm)"),
            ));
        }
    }
    Ok(AppliedFilters {
        form: options.form,
        s_filter_mm,
        l_filter_mm,
        iso_nesting: options.iso_nesting,
    })
}

impl Parameters {
    /// `parameters` of `analysis.json`: every value under its name with its unit; undefined
    /// ones are `null`, with the reason in `undefined`.
    pub fn to_json(&self) -> (Value, Value) {
        let mut values = Map::new();
        self.height.write_json(&mut values);
        self.hybrid.write_json(&mut values);
        let spatial = &self.spatial;
        values.insert("Sal_mm".into(), json!(spatial.sal_mm.ok()));
        values.insert("Str".into(), json!(spatial.str_ratio.ok()));
        values.insert("Std_deg".into(), json!(spatial.std_deg));
        self.functional.write_json(&mut values);
        self.features.write_json(&mut values);
        let mut undefined = Map::new();
        for (name, reason) in [
            ("Sal_mm", spatial.sal_mm.err()),
            ("Str", spatial.str_ratio.err()),
            ("Spc_per_mm", self.features.spc_per_mm.err()),
        ] {
            if let Some(reason) = reason {
                undefined.insert(name.into(), json!(reason));
            }
        }
        (Value::Object(values), Value::Object(undefined))
    }
}

impl Analysis {
    /// `analysis.json` (format [`ANALYSIS_FORMAT`]).
    pub fn to_json(&self) -> Value {
        let (parameters, undefined) = self.parameters.to_json();
        json!({
            "format": ANALYSIS_FORMAT,
            "width": self.width,
            "height": self.height,
            "pixel_size_mm": self.pixel_size_mm,
            "pixel_size_y_mm": self.pixel_size_y_mm,
            "non_measured": self.non_measured.to_json(),
            "filters": self.filters.to_json(),
            "parameters": parameters,
            "undefined": undefined,
            "conventions": {
                "Sku": "kurtosis (3 for a Gaussian surface); Gwyddion reports the excess kurtosis Sku − 3",
                "Std_deg": "direction of the angular spectrum's maximum, counter-clockwise from +x, y up; the lay is perpendicular",
                "acf_threshold_s": spatial::ACF_THRESHOLD,
                "volume_material_ratios_percent": {"p": functional::P_PERCENT, "q": functional::Q_PERCENT},
                "wolf_pruning_percent_of_Sz": features::WOLF_PRUNING_PERCENT,
                "feature_motifs_touching_the_border": "excluded",
            },
            "spectrum": {
                "summary": self.spectrum.summary.to_json(),
                "radial_psd": self.spectrum.radial.to_json(),
                "angular_spectrum": self.spectrum.angular.to_json(),
            },
            "statistics": {
                "height": self.height_statistics.to_json("mm"),
                "albedo_grey": self.albedo_statistics.as_ref().map(|s| s.to_json("linear reflectance")),
            },
            "timings_ms": self.timings.stages.iter().map(|(stage, ms)| (stage.to_string(), json!(ms))).collect::<Map<_, _>>(),
        })
    }
}
