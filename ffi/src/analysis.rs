//! Texture analysis (`microtexture::analysis::analyze`): every ISO 25178
//! parameter and the spectrum's summary into a caller's struct, and `analysis.json` with its
//! plots and haptic card into a folder (`microtexture::export::write_analysis`).

use std::ffi::c_char;

use microtexture_core::analysis::haptic::{HapticOptions, DEFAULT_SPEED_MM_S};
use microtexture_core::analysis::{analyze, AnalysisOptions};
use microtexture_core::export::{write_analysis, AnalysisExport};

use crate::handle::{self, Out};
use crate::shared::{mt_form, to_form, to_nesting_index};
use crate::status::{boundary, mt_status, FfiResult};
use crate::texture::mt_texture;

/// How to analyse; start from `mt_analysis_options_default()`.
#[repr(C)]
pub struct mt_analysis_options {
    /// An `mt_form`.
    pub form: u32,
    /// The polynomial's degree for `MT_FORM_POLYNOMIAL` (1..10); ignored otherwise.
    pub form_degree: u32,
    /// S-filter nesting index λs, mm (ISO 16610-61 Gaussian low-pass); 0 for none.
    pub s_filter_mm: f64,
    /// L-filter nesting index λc, mm (ISO 16610-61 Gaussian high-pass); 0 for none.
    pub l_filter_mm: f64,
    /// 1: choose λs and λc from the ISO 25178-3 preferred series for the pixel size and field
    /// (then both filter fields must be 0); 0: use them as given.
    pub iso_nesting: u8,
}

/// Every parameter of an analysis (units in the names, as in `analysis.json`). Undefined values
/// (Sal, Str or Spc where `analysis.json` gives a reason; the PSD slope and Hurst exponent with
/// too few bins in the fitted band) are NaN.
#[repr(C)]
pub struct mt_analysis {
    /// The S-filter's nesting index as applied, mm; 0 for none.
    pub s_filter_mm: f64,
    /// The L-filter's nesting index as applied, mm; 0 for none.
    pub l_filter_mm: f64,
    /// Arithmetic mean height, µm.
    pub sa_um: f64,
    /// Root-mean-square height, µm.
    pub sq_um: f64,
    /// Skewness.
    pub ssk: f64,
    /// Kurtosis (3 for a Gaussian surface; Gwyddion reports Sku − 3).
    pub sku: f64,
    /// Maximum peak height, µm.
    pub sp_um: f64,
    /// Maximum pit depth, µm.
    pub sv_um: f64,
    /// Maximum height, µm.
    pub sz_um: f64,
    /// Root-mean-square gradient.
    pub sdq: f64,
    /// Developed interfacial area ratio, %.
    pub sdr_percent: f64,
    /// Autocorrelation length (s = 0.2), mm; NaN when undefined.
    pub sal_mm: f64,
    /// Texture aspect ratio; NaN when undefined.
    pub str: f64,
    /// Texture direction, degrees counter-clockwise from +x (y up), 0..180.
    pub std_deg: f64,
    /// Core height, µm.
    pub sk_um: f64,
    /// Reduced peak height, µm.
    pub spk_um: f64,
    /// Reduced dale height, µm.
    pub svk_um: f64,
    /// Material ratio at the top of the core, %.
    pub smr1_percent: f64,
    /// Material ratio at the bottom of the core, %.
    pub smr2_percent: f64,
    /// Peak material volume at p = 10 %, ml/m².
    pub vmp_ml_m2: f64,
    /// Core material volume (p = 10 %, q = 80 %), ml/m².
    pub vmc_ml_m2: f64,
    /// Core void volume (p = 10 %, q = 80 %), ml/m².
    pub vvc_ml_m2: f64,
    /// Dale void volume at q = 80 %, ml/m².
    pub vvv_ml_m2: f64,
    /// Density of peaks, mm⁻².
    pub spd_per_mm2: f64,
    /// Arithmetic mean peak curvature, mm⁻¹; NaN when undefined (no interior hill).
    pub spc_per_mm: f64,
    /// Wavelength of the strongest spectral peak, mm.
    pub dominant_period_mm: f64,
    /// Direction of the dominant wave vector, degrees 0..180.
    pub dominant_direction_deg: f64,
    /// The lay, perpendicular to the dominant wave vector, degrees 0..180.
    pub lay_direction_deg: f64,
    /// Slope of log PSD against log |f| over the fitted band; NaN when undefined.
    pub psd_slope: f64,
    /// Hurst exponent −slope/2 − 1; NaN when undefined.
    pub hurst_exponent: f64,
}

/// What `mt_write_analysis` writes besides `analysis.json`; start from
/// `mt_analysis_export_options_default()`.
#[repr(C)]
pub struct mt_analysis_export_options {
    /// Sliding speed of the haptic card's contact, mm/s (> 0, at most 10 000).
    pub speed_mm_s: f64,
    /// Sliding direction of the haptic card's contact, degrees counter-clockwise from +x.
    pub direction_deg: f64,
    /// 1: the PNG plots and `haptic.png`; 0: only `analysis.json` and `haptic.json`.
    pub plots: u8,
    /// 1: replace an earlier analysis in the folder; 0: fail with `MT_STATUS_OUTPUT_EXISTS`.
    pub replace: u8,
}

/// The defaults of `microtexture analyze`: plane form, no S- or L-filter.
#[unsafe(no_mangle)]
pub extern "C" fn mt_analysis_options_default() -> mt_analysis_options {
    mt_analysis_options {
        form: mt_form::Plane as u32,
        form_degree: 1,
        s_filter_mm: 0.0,
        l_filter_mm: 0.0,
        iso_nesting: 0,
    }
}

/// The defaults of `microtexture analyze`: plots, a contact sliding at 100 mm/s along +x, no
/// replacing.
#[unsafe(no_mangle)]
pub extern "C" fn mt_analysis_export_options_default() -> mt_analysis_export_options {
    mt_analysis_export_options {
        speed_mm_s: DEFAULT_SPEED_MM_S,
        direction_deg: 0.0,
        plots: 1,
        replace: 0,
    }
}

fn to_analysis_options(options: &mt_analysis_options) -> FfiResult<AnalysisOptions> {
    Ok(AnalysisOptions {
        form: to_form(options.form, options.form_degree, "options.form")?,
        s_filter_mm: to_nesting_index(options.s_filter_mm),
        l_filter_mm: to_nesting_index(options.l_filter_mm),
        iso_nesting: handle::flag(options.iso_nesting, "options.iso_nesting")?,
    })
}

/// Analyses `texture` (its height, as stored) as `options` say and writes
/// every parameter into `*out_analysis`: the numbers of `microtexture analyze`'s `analysis.json`.
/// A bad option is `MT_STATUS_INVALID_ARGUMENT` (an unknown `form`, a flag other than 0 or 1) or
/// `MT_STATUS_PARAMETER` (a degree or nesting index out of range, λs ≥ λc), naming the field.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_analyze(
    texture: *const mt_texture,
    options: *const mt_analysis_options,
    out_analysis: *mut mt_analysis,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_analysis, "out_analysis")?;
        let texture = handle::borrow(texture, "texture")?;
        let options = to_analysis_options(handle::input(options, "options")?)?;
        let analysis = analyze(texture, &options)?;
        let p = &analysis.parameters;
        let summary = &analysis.spectrum.summary;
        let (height, hybrid, spatial) = (&p.height, &p.hybrid, &p.spatial);
        let (functional, features) = (&p.functional, &p.features);
        let defined = |value: Option<f64>| value.unwrap_or(f64::NAN);
        out.write(mt_analysis {
            s_filter_mm: analysis.filters.s_filter_mm.unwrap_or(0.0),
            l_filter_mm: analysis.filters.l_filter_mm.unwrap_or(0.0),
            sa_um: height.sa_um,
            sq_um: height.sq_um,
            ssk: height.ssk,
            sku: height.sku,
            sp_um: height.sp_um,
            sv_um: height.sv_um,
            sz_um: height.sz_um,
            sdq: hybrid.sdq,
            sdr_percent: hybrid.sdr_percent,
            sal_mm: defined(spatial.sal_mm.ok()),
            str: defined(spatial.str_ratio.ok()),
            std_deg: spatial.std_deg,
            sk_um: functional.sk_um,
            spk_um: functional.spk_um,
            svk_um: functional.svk_um,
            smr1_percent: functional.smr1_percent,
            smr2_percent: functional.smr2_percent,
            vmp_ml_m2: functional.vmp_ml_m2,
            vmc_ml_m2: functional.vmc_ml_m2,
            vvc_ml_m2: functional.vvc_ml_m2,
            vvv_ml_m2: functional.vvv_ml_m2,
            spd_per_mm2: features.spd_per_mm2,
            spc_per_mm: defined(features.spc_per_mm.ok()),
            dominant_period_mm: summary.dominant_period_mm,
            dominant_direction_deg: summary.dominant_direction_deg,
            lay_direction_deg: summary.lay_direction_deg,
            psd_slope: defined(summary.psd_slope),
            hurst_exponent: defined(summary.hurst_exponent),
        });
        Ok(())
    })
}

/// Analyses `texture` as `options` say and writes `analysis.json` into `folder`
/// (NUL-terminated UTF-8; created if missing) with `haptic.json` and, with
/// `export_options.plots`, the PNG plots and `haptic.png` — what `microtexture analyze` writes.
/// All are staged and moved into place together: a failure leaves no partial output.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_write_analysis(
    texture: *const mt_texture,
    options: *const mt_analysis_options,
    folder: *const c_char,
    export_options: *const mt_analysis_export_options,
) -> mt_status {
    boundary(|| {
        let texture = handle::borrow(texture, "texture")?;
        let options = to_analysis_options(handle::input(options, "options")?)?;
        let folder = handle::path(folder, "folder")?;
        let export = handle::input(export_options, "export_options")?;
        let export = AnalysisExport {
            plots: handle::flag(export.plots, "export_options.plots")?,
            haptic: Some(
                HapticOptions {
                    speed_mm_s: export.speed_mm_s,
                    direction_deg: export.direction_deg,
                }
                .checked()?,
            ),
            replace: handle::flag(export.replace, "export_options.replace")?,
        };
        let analysis = analyze(texture, &options)?;
        write_analysis(&folder, &analysis, &export)?;
        Ok(())
    })
}
