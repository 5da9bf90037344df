//! [`Characterization`]: the measured characteristics of one device profile and how each was
//! determined, written as `characterization.json` (format
//! [`super::CHARACTERIZATION_FORMAT`]; read back by [`super::CharacterizationSummary`]).

use serde_json::{json, Value};

use super::estimate::{preferred_at_or_above, LineFit};
use super::{Waveband, CHARACTERIZATION_FORMAT, PERIOD_LIMIT_TRANSMISSION};

/// One rendered sinusoid: period, true and measured amplitude, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transmitted {
    /// Period along x, mm.
    pub period_mm: f64,
    /// Rendered amplitude, mm.
    pub true_mm: f64,
    /// Measured amplitude, mm.
    pub measured_mm: f64,
}

impl Transmitted {
    /// Measured over true amplitude.
    pub fn ratio(&self) -> f64 {
        self.measured_mm / self.true_mm
    }
}

/// The characteristics of one profile (module doc of [`super`] for the definitions).
#[derive(Debug, Clone, PartialEq)]
pub struct Characterization {
    /// The profile characterised (its file, as the user named it).
    pub profile: String,
    /// Its pixel size, mm.
    pub pixel_size_mm: f64,
    /// Columns and rows of every rendered artefact.
    pub size: (usize, usize),
    /// The profile's light model, summarised as `report.json` does.
    pub lights: Value,
    /// How the images were stored (the profile's encoding, 8 bits).
    pub encoding: &'static str,
    /// Standard deviation of the additive Gaussian image noise rendered, linear units.
    pub noise_sigma: f64,
    /// The artefacts' uniform grey albedo, linear.
    pub albedo: f64,
    /// The reconstruction that ran: solver and integrator names.
    pub pipeline: (String, String),
    /// Measurement noise by the subtraction method, mm.
    pub noise_mm: f64,
    /// One flat's residual Sq after plane removal, mm.
    pub flat_residual_mm: f64,
    /// The subtraction noise within the waveband, mm.
    pub noise_in_band_mm: f64,
    /// Flatness deviation FLTt (peak-to-valley) of the mean flat, mm.
    pub flatness_t_mm: f64,
    /// Flatness deviation FLTq (RMS) of the mean flat, mm.
    pub flatness_q_mm: f64,
    /// The sinusoids of the amplification: one period, several amplitudes.
    pub amplitudes: Vec<Transmitted>,
    /// Their line, in mm.
    pub line: LineFit,
    /// The step: true and measured height, ramp width, mm.
    pub step_mm: (f64, f64, f64),
    /// Slope amplitude of the transmission sinusoids, radians (`2πA/P`).
    pub transmission_slope: f64,
    /// The sinusoids of the lateral period limit.
    pub transmission: Vec<Transmitted>,
    /// The interpolated 50 % period, mm, and whether the fall below 50 % was seen (else the
    /// limit is at most the shortest period rendered); `None` when even the longest failed.
    pub period_limit_mm: Option<(f64, bool)>,
    /// The trusted waveband.
    pub waveband: Waveband,
    /// Wall time, ms.
    pub elapsed_ms: f64,
}

impl Characterization {
    /// The period limit's preferred nesting index, mm (at or above the interpolated limit).
    pub fn period_limit_nesting_mm(&self) -> Option<f64> {
        self.period_limit_mm.map(|(p, _)| preferred_at_or_above(p))
    }

    /// `characterization.json`.
    pub fn to_json(&self) -> Value {
        let um = |mm: f64| mm * 1e3;
        let range = self
            .amplitudes
            .iter()
            .map(|a| a.true_mm)
            .fold(0.0, f64::max)
            - self
                .amplitudes
                .iter()
                .map(|a| a.true_mm)
                .fold(f64::INFINITY, f64::min);
        let sinusoids = |list: &[Transmitted]| {
            list.iter()
                .map(|t| {
                    json!({
                        "period_mm": t.period_mm,
                        "true_amplitude_um": um(t.true_mm),
                        "measured_amplitude_um": um(t.measured_mm),
                        "transmission": t.ratio(),
                    })
                })
                .collect::<Vec<_>>()
        };
        json!({
            "format": CHARACTERIZATION_FORMAT,
            "standard": "ISO 25178-600:2019 metrological characteristics of an areal topography measuring instrument; noise by ISO 25178-604:2013 §5.3; nesting indexes of ISO 25178-3:2012",
            "profile": {
                "path": self.profile,
                "pixel_size_mm": self.pixel_size_mm,
                "width": self.size.0,
                "height": self.size.1,
                "field_mm": [self.size.0 as f64 * self.pixel_size_mm, self.size.1 as f64 * self.pixel_size_mm],
                "light_model": self.lights,
                "encoding": self.encoding,
                "bit_depth": 8,
            },
            "artefacts": {
                "rendering": "the profile's lights, Lambertian, uniform grey albedo, additive Gaussian noise in linear units before 8-bit quantisation; normals exact at the pixel centres (no lens blur), no shadows",
                "noise_sigma_linear": self.noise_sigma,
                "albedo_linear": self.albedo,
                "reconstruction": {"solver": self.pipeline.0, "integration": self.pipeline.1, "options": "defaults"},
            },
            "measurement_noise": {
                "value_um": um(self.noise_mm),
                "method": "ISO 25178-604 subtraction method: two flats with independent noise, RMS of their difference after the least-squares plane is removed, divided by √2; the whole field",
                "flat_residual_sq_um": um(self.flat_residual_mm),
                "flat_residual_method": "Sq of one flat after the least-squares plane is removed",
                "in_waveband_um": um(self.noise_in_band_mm),
                "in_waveband_method": "the subtraction method after Gaussian S- and L-filters at the waveband's limits (ISO 16610-61)",
            },
            "flatness_deviation": {
                "fltt_um": um(self.flatness_t_mm),
                "fltq_um": um(self.flatness_q_mm),
                "method": "peak-to-valley (FLTt) and RMS (FLTq) of the mean of the two flats after the least-squares plane is removed; their noise, reduced by √2, is included",
            },
            "amplification": {
                "coefficient": self.line.coefficient,
                "intercept_um": um(self.line.intercept),
                "linearity_deviation_um": um(self.line.max_deviation),
                "linearity_deviation_percent_of_range": 100.0 * self.line.max_deviation / range.max(f64::MIN_POSITIVE),
                "period_mm": self.amplitudes.first().map(|a| a.period_mm),
                "sinusoids": sinusoids(&self.amplitudes),
                "method": "sinusoids along x at one period inside the passband and several amplitudes; amplitude by least squares (cosine, sine, offset, tilt) on the column profile; slope and intercept of measured against true amplitude by least squares; the linearity deviation is the largest distance of a measured amplitude from that line",
            },
            "step": {
                "true_height_um": um(self.step_mm.0),
                "measured_height_um": um(self.step_mm.1),
                "ratio": self.step_mm.1 / self.step_mm.0,
                "ramp_mm": self.step_mm.2,
                "method": "a raised-cosine step along x (photometric stereo sees height only through slope); height by least squares of offset, tilt and step on the column profile outside the ramp, as ISO 5436-1 leaves out a type A1 step's flanks",
            },
            "lateral_period_limit": {
                "value_mm": self.period_limit_mm.map(|p| p.0),
                "bounded": self.period_limit_mm.map(|p| p.1),
                "nesting_index_mm": self.period_limit_nesting_mm(),
                "threshold": PERIOD_LIMIT_TRANSMISSION,
                "slope_amplitude_rad": self.transmission_slope,
                "sinusoids": sinusoids(&self.transmission),
                "method": "sinusoids along x from ~2 pixels to a quarter of the field at one slope amplitude; the shortest period transmitted with ≥ 50 % of its amplitude, interpolated in log period; nesting_index_mm is the smallest ISO 25178-3 preferred value at or above it (bounded: false means every period rendered passed, so the limit is at most the shortest)",
            },
            "waveband": {
                "short_mm": self.waveband.short_mm,
                "long_mm": self.waveband.long_mm,
                "method": "short: the lateral period limit's nesting index; long: the largest ISO 25178-3 preferred value at most a fifth of the field's shorter side",
            },
            "elapsed_ms": self.elapsed_ms,
        })
    }
}
