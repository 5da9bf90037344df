//! The haptic card: the parameters tactile studies relate to perceived roughness, and the
//! vibration a stylus (or a fingertip's ridge) sliding over the texture would feel, written as
//! `haptic.json` (format [`HAPTIC_FORMAT`]).
//!
//! **Parameters**: Sq (height amplitude: coarse roughness), Sdq (slopes: felt sharpness), Spd
//! and Spc (density and curvature of the peaks that touch the skin), Str and Std (isotropy and
//! lay direction: whether the feel depends on the stroke's direction), the dominant period and
//! the PSD slope — as in `analysis.json`, of the same scale-limited surface.
//!
//! **Vibration spectrum.** A contact sliding at speed `v` (mm/s) along direction `θ` traces the
//! profile `z(s)` along `θ` as the signal `z(v·t)`: a spatial frequency `f_s` (mm⁻¹) arrives as
//! the temporal frequency `f_t = v·f_s` (Hz), and the temporal PSD is `S(f_t) = P(f_t / v) / v`
//! (mm²/Hz), `P` the one-sided PSD of the profiles along `θ` (mm³,
//! [`super::spectrum::Spectra::profile_psd`]). The profile PSD along the sliding direction is
//! used rather than the radial PSD: the radial average is a 2D density (mm⁴) over all
//! directions, while the contact follows one path — for a woven or printed texture, sliding
//! across the yarns and along them are different vibrations — and `P` has the units and the
//! integral of a profile's spectrum: `∫ S df_t = ∫ P df_s`, the variance of the profiles (Sq²
//! less what varies only across the path, reported as `zero_frequency_variance_mm2`). This is
//! the geometric excitation: the skin's or stylus's own dynamics and the contact's size, which
//! low-pass it, are not modelled.

use serde_json::{json, Value};

use super::Analysis;
use crate::error::{Error, Result};

/// The `format` of `haptic.json`.
pub const HAPTIC_FORMAT: &str = "microtexture-haptic/1";
/// The default sliding speed, mm/s: in the middle of the 10–200 mm/s at which people explore
/// textures with a fingertip.
pub const DEFAULT_SPEED_MM_S: f64 = 100.0;
/// Fastest sliding speed accepted, mm/s (10 m/s: far beyond any hand).
pub const MAX_SPEED_MM_S: f64 = 10_000.0;
/// Slowest sliding speed accepted, mm/s (10 µm/s: far below any hand; slower contacts put the
/// whole spectrum below a millihertz, where the card's frequency axis means nothing).
pub const MIN_SPEED_MM_S: f64 = 0.01;

/// How the contact slides.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HapticOptions {
    /// Sliding speed, mm/s (> 0).
    pub speed_mm_s: f64,
    /// Sliding direction, degrees counter-clockwise from +x (y up).
    pub direction_deg: f64,
}

impl Default for HapticOptions {
    fn default() -> Self {
        HapticOptions {
            speed_mm_s: DEFAULT_SPEED_MM_S,
            direction_deg: 0.0,
        }
    }
}

/// The vibration spectrum a sliding contact feels (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Vibration {
    /// Temporal frequencies, Hz (`v·f_s` of the profile PSD's bins).
    pub frequency_hz: Vec<f64>,
    /// One-sided PSD of the height under the contact, mm²/Hz.
    pub psd_mm2_per_hz: Vec<f64>,
    /// Bin width, Hz.
    pub frequency_step_hz: f64,
    /// The frequency of the largest `S`, Hz (`None`: a flat surface).
    pub peak_frequency_hz: Option<f64>,
    /// `√∫ S df`: RMS height the contact rides over, µm.
    pub rms_displacement_um: f64,
    /// Variance that does not vary along the path (no vibration), mm².
    pub zero_frequency_variance_mm2: f64,
}

/// The haptic card of one analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct HapticCard {
    /// How the contact slides.
    pub options: HapticOptions,
    /// Sq, Sdq, Spd, Spc, Str, Std, dominant period and PSD slope, named as in `analysis.json`;
    /// `None` where undefined.
    pub parameters: Vec<(&'static str, Option<f64>)>,
    /// The vibration spectrum.
    pub vibration: Vibration,
}

impl HapticOptions {
    /// The options if the speed is in [[`MIN_SPEED_MM_S`], [`MAX_SPEED_MM_S`]] mm/s and the
    /// direction finite; otherwise an error naming the field.
    pub fn checked(self) -> Result<HapticOptions> {
        let v = self.speed_mm_s;
        if !(MIN_SPEED_MM_S..=MAX_SPEED_MM_S).contains(&v) {
            return Err(Error::parameter(
                "speed_mm_s",
                format!(
                    "{v}: expected a sliding speed of at least {MIN_SPEED_MM_S} and at most \
                     {MAX_SPEED_MM_S} mm/s"
                ),
            ));
        }
        if !self.direction_deg.is_finite() {
            return Err(Error::parameter(
                "direction_deg",
                format!("{}: expected a finite angle in degrees", self.direction_deg),
            ));
        }
        Ok(self)
    }
}

impl HapticCard {
    /// The card of `analysis` for a contact sliding as `options` say (checked by
    /// [`HapticOptions::checked`]).
    pub fn new(analysis: &Analysis, options: &HapticOptions) -> Result<HapticCard> {
        let options = options.checked()?;
        let v = options.speed_mm_s;
        let profile = analysis.spectrum.spectra.profile_psd(options.direction_deg);
        let frequency_hz: Vec<f64> = profile.frequency_per_mm.iter().map(|f| v * f).collect();
        let psd_mm2_per_hz: Vec<f64> = profile.psd_mm3.iter().map(|p| p / v).collect();
        let frequency_step_hz = v * profile.frequency_step_per_mm;
        let peak = psd_mm2_per_hz
            .iter()
            .enumerate()
            .filter(|(_, s)| **s > 0.0)
            .fold(None, |best: Option<(usize, f64)>, (i, &s)| match best {
                Some((_, b)) if b >= s => best,
                _ => Some((i, s)),
            });
        let variance_mm2: f64 = psd_mm2_per_hz.iter().sum::<f64>() * frequency_step_hz;
        let p = &analysis.parameters;
        let summary = &analysis.spectrum.summary;
        Ok(HapticCard {
            options,
            parameters: vec![
                ("Sq_um", Some(p.height.sq_um)),
                ("Sdq", Some(p.hybrid.sdq)),
                ("Spd_per_mm2", Some(p.features.spd_per_mm2)),
                ("Spc_per_mm", p.features.spc_per_mm.ok()),
                ("Str", p.spatial.str_ratio.ok()),
                ("Std_deg", Some(p.spatial.std_deg)),
                ("dominant_period_mm", Some(summary.dominant_period_mm)),
                ("psd_slope", summary.psd_slope),
            ],
            vibration: Vibration {
                peak_frequency_hz: peak.map(|(i, _)| frequency_hz[i]),
                frequency_hz,
                psd_mm2_per_hz,
                frequency_step_hz,
                rms_displacement_um: variance_mm2.sqrt() * 1e3,
                zero_frequency_variance_mm2: profile.zero_frequency_variance_mm2,
            },
        })
    }

    /// `haptic.json` (format [`HAPTIC_FORMAT`]); undefined parameters are `null`, with the
    /// reason from `analysis.json`'s `undefined`.
    pub fn to_json(&self, analysis: &Analysis) -> Value {
        let (_, reasons) = analysis.parameters.to_json();
        let parameters: serde_json::Map<String, Value> = self
            .parameters
            .iter()
            .map(|(name, value)| ((*name).to_owned(), json!(value)))
            .collect();
        let undefined: serde_json::Map<String, Value> = self
            .parameters
            .iter()
            .filter(|(_, value)| value.is_none())
            .map(|(name, _)| {
                let reason = match *name {
                    "psd_slope" => json!("fewer than 3 radial PSD bins in the fitted band"),
                    _ => reasons[*name].clone(),
                };
                ((*name).to_owned(), reason)
            })
            .collect();
        let v = &self.vibration;
        json!({
            "format": HAPTIC_FORMAT,
            "parameters": parameters,
            "undefined": undefined,
            "sliding": {
                "speed_mm_s": self.options.speed_mm_s,
                "direction_deg": self.options.direction_deg,
                "direction": "counter-clockwise from +x, y up",
            },
            "vibration": {
                "model": "S(f_t) = P(f_t / v) / v: P the one-sided PSD of the height profiles along the sliding direction (projection of the 2D PSD of analysis.json's spectrum), f_t = v·f_s",
                "frequency_hz": v.frequency_hz,
                "psd_mm2_per_hz": v.psd_mm2_per_hz,
                "frequency_step_hz": v.frequency_step_hz,
                "peak_frequency_hz": v.peak_frequency_hz,
                "rms_displacement_um": v.rms_displacement_um,
                "zero_frequency_variance_mm2": v.zero_frequency_variance_mm2,
            },
        })
    }
}
