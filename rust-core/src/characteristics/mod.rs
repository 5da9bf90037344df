//! The scanner's metrological characteristics as ISO 25178-600:2019 ("Geometrical product
//! specifications — Surface texture: Areal — Part 600: Metrological characteristics for areal
//! topography measuring methods") states them for an areal instrument, and the waveband in which
//! a scan's heights can be trusted.
//!
//! What is computed (the estimators are in [`estimate`]; `sim::artefacts` renders the artefacts
//! with a device profile's geometry and noise and reconstructs them with the default pipeline):
//!
//! * **Measurement noise** `N_M` (ISO 25178-600 §3.1.1; the method of ISO 25178-604:2013 §5.3,
//!   the *subtraction method*): two measurements of one flat, repeated with independent noise;
//!   the RMS of their difference after the least-squares plane is removed, over √2. Stated also
//!   as the flat's residual Sq (one measurement, plane removed) and within the trusted waveband
//!   (S- and L-filtered).
//! * **Flatness deviation** `FLT` (ISO 25178-600 §3.1.6): the peak-to-valley (FLTt) and RMS
//!   (FLTq) of the mean of the two flat measurements after the plane is removed. Noise remains in
//!   it (reduced by √2): a rendered flat has no form error, so what is left is the pipeline's own.
//! * **Amplification coefficient** `α_z` and **linearity deviation** `l_z` (ISO 25178-600
//!   §3.1.3–3.1.4): sinusoids of one period well inside the passband at several amplitudes; the
//!   least-squares line of measured amplitude against the rendered truth — its slope is `α_z`,
//!   the largest deviation of a measured amplitude from the line is `l_z` (µm, and in percent
//!   of the amplitude range). A step of known height (with a ramp: photometric stereo sees height
//!   only through slope) is measured as ISO 5436-1 measures a type A1 step, flanks excluded.
//! * **Lateral period limit** `D_LIM` (ISO 25178-600 §3.1.11): sinusoids along x at periods
//!   from about two pixels to a quarter of the field, at one slope amplitude; the shortest period
//!   transmitted with at least 50 % of its rendered amplitude, interpolated in log period, and the
//!   smallest value of the ISO 25178-3:2012 preferred series of nesting indexes (… 0.02, 0.025,
//!   0.05, 0.08, 0.1, 0.2 … mm; [`crate::analysis::filter::preferred_series`]) at or above it.
//!
//! **The trusted waveband** of a scan ([`InstrumentLimits`], in `report.json`): the short limit
//! is the lateral period limit's nesting index; the long limit is the largest preferred value at
//! most a fifth of the field's shorter side ([`crate::analysis::filter::iso_nesting_indexes`]:
//! the five nesting indexes per evaluation length of ISO 4288, carried over to areas), because
//! photometric stereo integrates slopes, so its height error grows with wavelength. They come
//! from the device's `characterization.json` when one was made for the scan's pixel size and
//! field, else from the [model](model_limits): the short limit at [`MODEL_PERIOD_LIMIT_PX`]
//! pixels — the 50 % transmission of the Poisson integrator's averaged-slope discretisation,
//! `(kΔ/2)/tan(kΔ/2) = ½` at `kΔ = 2.331`, for normals sampled at the pixel centres (a lens that
//! blurs over more than a pixel moves it longer: characterise) — and the measurement noise
//! propagated from the scan's own fit residual ([`model_noise_mm`]).

pub mod estimate;
mod record;

pub use record::{Characterization, Transmitted};

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::analysis::filter;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::lights::LightModel;

/// The `format` of `characterization.json`.
pub const CHARACTERIZATION_FORMAT: &str = "microtexture-characterization/1";
/// The file name `characterize` writes, beside a device profile by default.
pub const CHARACTERIZATION_FILE: &str = "characterization.json";
/// The transmission that defines the lateral period limit (ISO 25178-600: 50 %).
pub const PERIOD_LIMIT_TRANSMISSION: f64 = 0.5;
/// The model's lateral period limit, pixels: where the Poisson integrator's transfer
/// `(kΔ/2)/tan(kΔ/2)` falls to one half (module doc).
pub const MODEL_PERIOD_LIMIT_PX: f64 = 2.695;
/// How far a scan's pixel size may differ from its characterization's, relative.
const PIXEL_SIZE_MATCH: f64 = 0.01;

/// The wavelengths in which heights are trustworthy, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waveband {
    /// Short-wavelength limit: the S-filter nesting index λs.
    pub short_mm: f64,
    /// Long-wavelength limit: the L-filter nesting index λc (`None`: the field is too small for
    /// any preferred value above the short limit).
    pub long_mm: Option<f64>,
}

impl Waveband {
    /// The model's waveband for a field of `size` pixels of `pixel_size_mm` (module doc).
    pub fn model(pixel_size_mm: f64, size: (usize, usize)) -> Waveband {
        let short_mm = estimate::preferred_at_or_above(MODEL_PERIOD_LIMIT_PX * pixel_size_mm);
        Waveband::with_short(short_mm, pixel_size_mm, size)
    }

    /// `short_mm` and the field's long limit (module doc).
    pub fn with_short(short_mm: f64, pixel_size_mm: f64, size: (usize, usize)) -> Waveband {
        let (_, long_mm) = filter::iso_nesting_indexes((pixel_size_mm, pixel_size_mm), size);
        Waveband {
            short_mm,
            long_mm: long_mm.filter(|&l| l > short_mm),
        }
    }

    /// `{"short_mm", "long_mm"}`.
    pub fn to_json(&self) -> Value {
        json!({"short_mm": self.short_mm, "long_mm": self.long_mm})
    }
}

/// A scan's measurement noise and trusted waveband, and where they come from.
#[derive(Debug, Clone, PartialEq)]
pub struct InstrumentLimits {
    /// Measurement noise, mm (`None`: not known, with the reason in `noise_method`).
    pub noise_mm: Option<f64>,
    /// How the noise was determined.
    pub noise_method: String,
    /// The trusted waveband.
    pub waveband: Waveband,
    /// `"characterization"` or `"model"`.
    pub source: &'static str,
    /// The characterization file, when it is the source.
    pub characterization: Option<PathBuf>,
    /// Why the model is used, when it is.
    pub reason: Option<String>,
}

impl InstrumentLimits {
    /// `instrument_limits` of `report.json`.
    pub fn to_json(&self) -> Value {
        json!({
            "source": self.source,
            "characterization": self.characterization.as_ref().map(|p| p.display().to_string()),
            "model_reason": self.reason,
            "measurement_noise_um": self.noise_mm.map(|n| n * 1e3),
            "measurement_noise_method": self.noise_method,
            "waveband": {
                "short_mm": self.waveband.short_mm,
                "long_mm": self.waveband.long_mm,
                "method": match self.source {
                    "characterization" => "short: the lateral period limit of the characterization (ISO 25178-600, 50 % transmission), as an ISO 25178-3 preferred nesting index; long: the largest preferred value at most a fifth of the field's shorter side",
                    _ => "model: short at 2.695 pixels (the Poisson integrator's 50 % transmission) rounded up to an ISO 25178-3 preferred nesting index; long: the largest preferred value at most a fifth of the field's shorter side",
                },
            },
        })
    }

    /// Reads `instrument_limits` back from a `report.json` (`None` when absent or malformed).
    pub fn from_report(report: &Value) -> Option<Waveband> {
        let band = &report["instrument_limits"]["waveband"];
        let short_mm = band["short_mm"].as_f64()?;
        Some(Waveband {
            short_mm,
            long_mm: band["long_mm"].as_f64(),
        })
    }
}

/// What a scan takes from a `characterization.json`: the grid it was made for, its noise and
/// its waveband.
#[derive(Debug, Clone, PartialEq)]
pub struct CharacterizationSummary {
    /// The file read.
    pub path: PathBuf,
    /// Pixel size of the characterised profile, mm.
    pub pixel_size_mm: f64,
    /// Columns and rows of the rendered artefacts.
    pub size: (usize, usize),
    /// Measurement noise, mm.
    pub noise_mm: f64,
    /// The trusted waveband.
    pub waveband: Waveband,
}

impl CharacterizationSummary {
    /// Reads and checks `path` (format, pixel size, size, noise and waveband present).
    pub fn read(path: &Path) -> Result<CharacterizationSummary> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let bad = |message: String| Error::Format {
            path: path.to_owned(),
            message,
        };
        let v: Value = serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
        Self::from_json(&v, path).map_err(bad)
    }

    fn from_json(v: &Value, path: &Path) -> std::result::Result<Self, String> {
        if v["format"] != CHARACTERIZATION_FORMAT {
            return Err(format!(
                "`format` is {}, expected \"{CHARACTERIZATION_FORMAT}\"",
                v["format"]
            ));
        }
        let number = |pointer: &str| {
            v.pointer(pointer)
                .and_then(Value::as_f64)
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or_else(|| format!("`{pointer}` must be a positive number"))
        };
        Ok(CharacterizationSummary {
            path: path.to_owned(),
            pixel_size_mm: number("/profile/pixel_size_mm")?,
            size: (
                number("/profile/width")? as usize,
                number("/profile/height")? as usize,
            ),
            noise_mm: number("/measurement_noise/value_um")? * 1e-3,
            waveband: Waveband {
                short_mm: number("/waveband/short_mm")?,
                long_mm: v.pointer("/waveband/long_mm").and_then(Value::as_f64),
            },
        })
    }

    /// Why this characterization does not describe a scan of `size` pixels of `pixel_size_mm`,
    /// if it does not.
    pub fn mismatch(&self, pixel_size_mm: f64, size: (usize, usize)) -> Option<String> {
        if (pixel_size_mm / self.pixel_size_mm - 1.0).abs() > PIXEL_SIZE_MATCH {
            return Some(format!(
                "{} was made at {} mm/pixel, the scan has {pixel_size_mm} mm/pixel",
                self.path.display(),
                self.pixel_size_mm
            ));
        }
        if size != self.size {
            return Some(format!(
                "{} was made for {}×{} pixels, the scan has {}×{} (the noise of integrated \
                 heights depends on the field)",
                self.path.display(),
                self.size.0,
                self.size.1,
                size.0,
                size.1
            ));
        }
        None
    }
}

/// A scan's limits: from `characterization` when it matches the scan's grid, else from the
/// model (module doc) with `noise_model_mm` as its noise and the reason.
pub fn limits(
    characterization: Option<&CharacterizationSummary>,
    pixel_size_mm: f64,
    size: (usize, usize),
    noise_model_mm: Option<f64>,
) -> InstrumentLimits {
    let reason = match characterization {
        Some(c) => match c.mismatch(pixel_size_mm, size) {
            None => {
                return InstrumentLimits {
                    noise_mm: Some(c.noise_mm),
                    noise_method: "the characterization's measurement noise (ISO 25178-604 \
                                   subtraction method on two rendered flats)"
                        .into(),
                    waveband: c.waveband,
                    source: "characterization",
                    characterization: Some(c.path.clone()),
                    reason: None,
                }
            }
            Some(reason) => reason,
        },
        None => {
            "no characterization.json in the capture folder (`microtexture characterize` writes \
             one beside the device profile; `scan` copies it into its captures)"
                .to_string()
        }
    };
    model_limits(pixel_size_mm, size, noise_model_mm, reason)
}

/// The model's limits (module doc), with `reason` for using it.
pub fn model_limits(
    pixel_size_mm: f64,
    size: (usize, usize),
    noise_model_mm: Option<f64>,
    reason: String,
) -> InstrumentLimits {
    InstrumentLimits {
        noise_mm: noise_model_mm,
        noise_method: match noise_model_mm {
            Some(_) => "model: the image noise from the fit residual, propagated through the \
                        light matrix to slopes and through the Poisson integrator to heights \
                        (plane removed)"
                .into(),
            None => "unknown: no fit residual to estimate the image noise from".into(),
        },
        waveband: Waveband::model(pixel_size_mm, size),
        source: "model",
        characterization: None,
        reason: Some(reason),
    }
}

/// The measurement noise of a scan by propagation, mm: the image noise `σ` from the median
/// per-pixel RMS fit residual `r` of `m` observations and 3 unknowns (`σ² = r²·m/(m − 3)`), the
/// slope noise at the field's centre `σ_p² = σ²·[S⁻¹]_xx/ρ²` (and `_yy` for `q`) with
/// `S = Σ_k s_k s_kᵀ` of the lights' irradiance vectors and `ρ` the mean albedo, and the height
/// noise of the Poisson integrator (its averaged-slope edges, [`crate::integrate`]) on a
/// `W × H` grid in the DCT basis:
/// `var h = Δ²/(WH) · Σ_(u,v) (σ_p² a_u c_u + σ_q² b_v c_v)/(a_u + b_v)²` with
/// `a_u = 4 sin²(πu/2W)`, `c_u = cos²(πu/2W)` (likewise `b_v`, `c_v`), over all modes but the
/// constant and the two lowest (which the plane removal takes). `None` when there are fewer than
/// 4 observations or no residual.
pub fn model_noise_mm(
    residual: &Grid<f32>,
    observations: usize,
    albedo: f64,
    lights: &LightModel,
    pixel_size_mm: f64,
) -> Option<f64> {
    if observations < 4 || residual.as_slice().is_empty() || albedo <= 0.0 {
        return None;
    }
    let mut r: Vec<f32> = residual
        .as_slice()
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    if r.is_empty() {
        return None;
    }
    let middle = r.len() / 2;
    let median = *r.select_nth_unstable_by(middle, f32::total_cmp).1 as f64;
    let m = observations as f64;
    let sigma2 = median * median * m / (m - 3.0);
    let mut s = nalgebra::Matrix3::<f64>::zeros();
    for k in 0..lights.len() {
        let v = lights.irradiance(k, 0.0, 0.0);
        s += v * v.transpose();
    }
    let inverse = s.try_inverse()?;
    let sp2 = sigma2 * inverse[(0, 0)] / (albedo * albedo);
    let sq2 = sigma2 * inverse[(1, 1)] / (albedo * albedo);
    let (w, h) = (residual.width(), residual.height());
    Some(pixel_size_mm * integrated_variance(sp2, sq2, (w, h)).sqrt())
}

/// `var h / Δ²` of [`model_noise_mm`] for slope variances `sp2`, `sq2` on a `w × h` grid.
fn integrated_variance(sp2: f64, sq2: f64, (w, h): (usize, usize)) -> f64 {
    let half_sin2 = |k: usize, n: usize| {
        let s = (std::f64::consts::PI * k as f64 / (2.0 * n as f64)).sin();
        s * s
    };
    let a: Vec<(f64, f64)> = (0..w)
        .map(|u| (4.0 * half_sin2(u, w), 1.0 - half_sin2(u, w)))
        .collect();
    let b: Vec<(f64, f64)> = (0..h)
        .map(|v| (4.0 * half_sin2(v, h), 1.0 - half_sin2(v, h)))
        .collect();
    let mut sum = 0.0;
    for (v, &(bv, cv)) in b.iter().enumerate() {
        for (u, &(au, cu)) in a.iter().enumerate() {
            if u + v <= 1 {
                continue;
            }
            let lambda = au + bv;
            sum += (sp2 * au * cu + sq2 * bv * cv) / (lambda * lambda);
        }
    }
    sum / (w * h) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_model_waveband_is_preferred_values_from_pixel_size_and_field() {
        let band = Waveband::model(0.0148, (640, 480));
        // 2.695 px × 0.0148 mm = 0.040 mm → 0.05 mm; 480 × 0.0148 / 5 = 1.42 mm → 1 mm.
        assert_eq!(band.short_mm, 0.05);
        assert_eq!(band.long_mm, Some(1.0));
    }

    #[test]
    fn a_characterization_of_another_grid_falls_back_to_the_model_with_the_reason() {
        let c = CharacterizationSummary {
            path: "c.json".into(),
            pixel_size_mm: 0.0148,
            size: (640, 480),
            noise_mm: 1e-4,
            waveband: Waveband {
                short_mm: 0.08,
                long_mm: Some(1.0),
            },
        };
        let own = limits(Some(&c), 0.0148, (640, 480), None);
        assert_eq!(own.source, "characterization");
        assert_eq!(own.waveband.short_mm, 0.08);
        let other = limits(Some(&c), 0.0148, (320, 240), Some(2e-4));
        assert_eq!(other.source, "model");
        assert!(other.reason.unwrap().contains("320×240"), "names the grid");
        assert_eq!(other.noise_mm, Some(2e-4));
    }

    #[test]
    fn the_integrated_variance_of_white_slopes_grows_with_the_field_like_its_logarithm() {
        // For white slope noise the height variance grows like ln N / (2π) per unit slope
        // variance and axis (the 2D random walk): doubling the side adds ~ ln 2 / (2π) ≈ 0.11.
        let small = integrated_variance(1.0, 1.0, (64, 64));
        let large = integrated_variance(1.0, 1.0, (128, 128));
        let step = large - small;
        assert!(step > 0.07 && step < 0.16, "{small} {large}");
    }
}
