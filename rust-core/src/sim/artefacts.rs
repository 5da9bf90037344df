//! Rendered measurement standards for a device profile — a flat, sinusoids of several periods
//! and amplitudes, a step (the ISO 25178-70 kinds: "optical flat", "sinusoidal profile",
//! "step height") — each reconstructed by the default pipeline and measured by
//! [`crate::characteristics::estimate`] into a [`Characterization`].
//!
//! Every artefact varies along x only (image columns, right) and is rendered with the exact
//! height and normal at each pixel centre ([`artefact_truth`]), Lambertian with a uniform grey
//! albedo, under the profile's own lights (ring, LED distance, pixel size), with additive
//! Gaussian noise of `noise_sigma` (linear units, independent per channel and pixel) before the
//! 8-bit quantisation of the profile's encoding ([`render_artefact`]). Lens blur, LED gains
//! (the profile's flat field is taken as corrected) and shadows are not rendered: the
//! characteristics are those of the photometric solve and the integration at this geometry and
//! noise.
//!
//! The run ([`characterize`]): two flats (seeds differ), the sinusoids of the amplification at
//! the preferred period at or above [`AMPLIFICATION_PERIOD_PX`] pixels with slope amplitudes
//! [`AMPLIFICATION_SLOPES`], a raised-cosine step of [`STEP_HEIGHT_UM`] µm over
//! [`STEP_RAMP_PX`] pixels, and the transmission sinusoids at slope amplitude
//! [`TRANSMISSION_SLOPE`] from [`SHORTEST_PERIOD_PX`] pixels to a quarter of the field's width,
//! [`PERIODS_PER_DECADE`] per decade.

use std::f64::consts::{PI, TAU};
use std::path::Path;
use std::time::Instant;

use crate::capture::manifest::lights_summary_json;
use crate::capture::{Capture, Frame, Manifest, Samples};
use crate::characteristics::estimate::{self, line_fit, period_limit};
use crate::characteristics::{Characterization, Transmitted, Waveband, PERIOD_LIMIT_TRANSMISSION};
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::heightfield::HeightField;
use crate::pipeline::{reconstruct, ReconstructOptions};
use crate::progress::{NoProgress, Progress};
use crate::sim::render::{render, RenderOptions};
use crate::texture::{Provenance, Texture};

/// The amplification's period is the preferred value at or above this many pixels: far inside
/// the passband (the transmission there is within 10⁻³ of 1 for the integrator) yet many periods
/// across the field.
pub const AMPLIFICATION_PERIOD_PX: f64 = 32.0;
/// Slope amplitudes `2πA/P` of the amplification's sinusoids, radians (0.7° … 11.5°).
pub const AMPLIFICATION_SLOPES: [f64; 5] = [0.0125, 0.025, 0.05, 0.1, 0.2];
/// Slope amplitude of the transmission sinusoids, radians (2.9°).
pub const TRANSMISSION_SLOPE: f64 = 0.05;
/// Shortest transmission period, pixels (just above the Nyquist period of 2).
pub const SHORTEST_PERIOD_PX: f64 = 2.2;
/// Transmission periods per decade.
pub const PERIODS_PER_DECADE: f64 = 12.0;
/// The step's height, µm.
pub const STEP_HEIGHT_UM: f64 = 5.0;
/// The step's ramp, pixels.
pub const STEP_RAMP_PX: f64 = 10.0;

/// A measurement standard, varying along x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Artefact {
    /// The plane z = 0.
    Flat,
    /// `A sin(2πx/P)`.
    Sinusoid {
        /// Period P, mm.
        period_mm: f64,
        /// Amplitude A, mm.
        amplitude_mm: f64,
    },
    /// A raised-cosine step of `height_mm` centred on x = `edge_mm` over `ramp_mm`.
    Step {
        /// Step height, mm.
        height_mm: f64,
        /// Centre of the ramp, mm.
        edge_mm: f64,
        /// Width of the ramp, mm.
        ramp_mm: f64,
    },
}

impl Artefact {
    /// Height and slope ∂z/∂x at `x`, mm and mm/mm.
    pub fn height_slope(&self, x: f64) -> (f64, f64) {
        match *self {
            Artefact::Flat => (0.0, 0.0),
            Artefact::Sinusoid {
                period_mm,
                amplitude_mm,
            } => {
                let k = TAU / period_mm;
                (
                    amplitude_mm * (k * x).sin(),
                    amplitude_mm * k * (k * x).cos(),
                )
            }
            Artefact::Step {
                height_mm,
                edge_mm,
                ramp_mm,
            } => {
                let t = ((x - edge_mm) / ramp_mm + 0.5).clamp(0.0, 1.0);
                let inside = t > 0.0 && t < 1.0;
                (
                    height_mm * (1.0 - (PI * t).cos()) / 2.0,
                    if inside {
                        height_mm * PI / (2.0 * ramp_mm) * (PI * t).sin()
                    } else {
                        0.0
                    },
                )
            }
        }
    }
}

/// The artefact sampled at the pixel centres of a `size` grid of `pixel_size_mm`: exact heights
/// and normals `(−∂z/∂x, 0, 1)/‖·‖`, albedo `albedo` grey.
pub fn artefact_truth(
    artefact: Artefact,
    size: (usize, usize),
    pixel_size_mm: f64,
    albedo: f32,
) -> Result<Texture> {
    let (w, h) = size;
    let probe = HeightField::square(Grid::filled(w, 1, 0.0), pixel_size_mm);
    let columns: Vec<(f64, f64)> = (0..w)
        .map(|c| artefact.height_slope(probe.position_mm(c, 0).0))
        .collect();
    let heights = Grid::from_fn(w, h, |c, _| columns[c].0 as f32);
    let normals = Grid::from_fn(w, h, |c, _| {
        let p = columns[c].1;
        let norm = (1.0 + p * p).sqrt();
        [(-p / norm) as f32, 0.0, (1.0 / norm) as f32]
    });
    Texture::new(
        HeightField::square(heights, pixel_size_mm),
        normals,
        Grid::filled(w, h, [albedo; 3]),
        Provenance::new("artefact"),
    )
}

/// `truth` rendered under `manifest`'s lights with image noise `noise_sigma` (seeded), stored
/// as 8-bit samples of the manifest's encoding, as a capture of that manifest.
pub fn render_artefact(
    truth: &Texture,
    manifest: &Manifest,
    noise_sigma: f32,
    seed: u64,
) -> Result<Capture> {
    let options = RenderOptions {
        noise_sigma,
        seed,
        ..RenderOptions::default()
    };
    let (width, height) = truth.size();
    let encoding = manifest.encoding;
    let frames = render(truth, &manifest.lights, &options)
        .iter()
        .map(|image| Frame {
            width,
            height,
            channels: 3,
            samples: Samples::U8(
                image
                    .as_slice()
                    .iter()
                    .flatten()
                    .map(|&v| encoding.encode_u8(v))
                    .collect(),
            ),
        })
        .collect();
    Capture::new(manifest.clone(), frames, None)
}

/// What [`characterize`] renders.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CharacterizeOptions {
    /// Columns and rows of every artefact (the camera's resolution).
    pub size: (usize, usize),
    /// Image noise, linear units per channel and pixel.
    pub noise_sigma: f32,
    /// The artefacts' grey albedo, linear.
    pub albedo: f32,
    /// Seed of the first render's noise (each render adds its index).
    pub seed: u64,
}

impl Default for CharacterizeOptions {
    /// 640 × 480, σ = 0.003 (an 8-bit USB camera's frame noise), albedo 0.5, seed 1.
    fn default() -> Self {
        CharacterizeOptions {
            size: (640, 480),
            noise_sigma: 0.003,
            albedo: 0.5,
            seed: 1,
        }
    }
}

impl CharacterizeOptions {
    fn check(&self) -> Result<()> {
        let (w, h) = self.size;
        let least = 2 * estimate::BORDER_PX + 48;
        if w < least || h < 2 * estimate::BORDER_PX + 8 {
            return Err(Error::parameter(
                "size",
                format!(
                    "{w}×{h} px: at least {least}×{} px",
                    2 * estimate::BORDER_PX + 8
                ),
            ));
        }
        if !(self.noise_sigma.is_finite() && (0.0..=0.2).contains(&self.noise_sigma)) {
            return Err(Error::parameter(
                "noise_sigma",
                format!("{}: expected 0 … 0.2 (linear units)", self.noise_sigma),
            ));
        }
        if !(self.albedo.is_finite() && self.albedo > 0.02 && self.albedo <= 1.0) {
            return Err(Error::parameter(
                "albedo",
                format!("{}: expected 0.02 … 1 (linear)", self.albedo),
            ));
        }
        Ok(())
    }
}

/// The transmission periods for a field `width` pixels of `pixel_size_mm` (module doc), mm.
pub fn transmission_periods(width: usize, pixel_size_mm: f64) -> Vec<f64> {
    let shortest = SHORTEST_PERIOD_PX * pixel_size_mm;
    let longest = width as f64 * pixel_size_mm / 4.0;
    let steps = ((longest / shortest).log10() * PERIODS_PER_DECADE).floor() as i32;
    (0..=steps.max(0))
        .map(|i| shortest * 10f64.powf(i as f64 / PERIODS_PER_DECADE))
        .collect()
}

/// Renders `artefact` with `manifest` and `options` (noise seed `seed`) and reconstructs it
/// with the default options; the measured height field.
pub fn measure_artefact(
    artefact: Artefact,
    manifest: &Manifest,
    options: &CharacterizeOptions,
    seed: u64,
) -> Result<HeightField> {
    let truth = artefact_truth(
        artefact,
        options.size,
        manifest.pixel_size_mm,
        options.albedo,
    )?;
    let capture = render_artefact(&truth, manifest, options.noise_sigma, seed)?;
    let result = reconstruct(&capture, &ReconstructOptions::default(), &mut NoProgress)?;
    Ok(result.texture.height_field().clone())
}

/// The characteristics of `profile` (named `name` in the record) on artefacts rendered with
/// `options` (module doc); `progress` hears each artefact.
pub fn characterize(
    profile: &Manifest,
    name: &str,
    options: &CharacterizeOptions,
    progress: &mut dyn Progress,
) -> Result<Characterization> {
    options.check()?;
    let start = Instant::now();
    // The render applies no LED gains, so none is divided out.
    let mut fields = profile.clone().into_fields();
    fields.flat_field = None;
    fields.dark = None;
    let manifest = Manifest::new(Path::new(name), fields)?;
    let px = manifest.pixel_size_mm;
    let (w, _) = options.size;
    let periods = transmission_periods(w, px);
    let total = (2 + AMPLIFICATION_SLOPES.len() + 1 + periods.len()) as f64;
    let mut done = 0.0;
    let mut seed = options.seed;
    let mut run = |artefact: Artefact, stage: &str| -> Result<HeightField> {
        if !progress.report(done / total, stage) {
            return Err(Error::Cancelled);
        }
        done += 1.0;
        seed += 1;
        measure_artefact(artefact, &manifest, options, seed)
    };
    let flat_a = run(Artefact::Flat, "flat")?;
    let flat_b = run(Artefact::Flat, "flat")?;
    let noise_mm = estimate::repeated_noise_mm(&flat_a, &flat_b)?;
    let flat_residual_mm = estimate::residual_rms_mm(&flat_a)?;
    let mut mean = flat_a.clone();
    for (m, b) in mean
        .heights_mm
        .as_mut_slice()
        .iter_mut()
        .zip(flat_b.heights_mm.as_slice())
    {
        *m = (*m + b) / 2.0;
    }
    let flatness_t_mm = estimate::residual_peak_to_valley_mm(&mean)?;
    let flatness_q_mm = estimate::residual_rms_mm(&mean)?;

    let amplification_period = estimate::preferred_at_or_above(AMPLIFICATION_PERIOD_PX * px);
    let mut amplitudes = Vec::new();
    for slope in AMPLIFICATION_SLOPES {
        let amplitude_mm = slope * amplification_period / TAU;
        let measured = run(
            Artefact::Sinusoid {
                period_mm: amplification_period,
                amplitude_mm,
            },
            "amplification",
        )?;
        amplitudes.push(Transmitted {
            period_mm: amplification_period,
            true_mm: amplitude_mm,
            measured_mm: estimate::sinusoid_amplitude_mm(&measured, amplification_period)?,
        });
    }
    let line = line_fit(
        &amplitudes
            .iter()
            .map(|a| (a.true_mm, a.measured_mm))
            .collect::<Vec<_>>(),
    )?;

    let step_height = STEP_HEIGHT_UM * 1e-3;
    let ramp_mm = STEP_RAMP_PX * px;
    let edge_mm = 0.1 * px; // off the centre column: not symmetric about a pixel
    let stepped = run(
        Artefact::Step {
            height_mm: step_height,
            edge_mm,
            ramp_mm,
        },
        "step",
    )?;
    let measured_step = estimate::step_height_mm(
        &stepped,
        edge_mm,
        ramp_mm / 2.0 + estimate::BORDER_PX as f64 * px,
    )?;

    let mut transmission = Vec::new();
    for &period_mm in &periods {
        let amplitude_mm = TRANSMISSION_SLOPE * period_mm / TAU;
        let measured = run(
            Artefact::Sinusoid {
                period_mm,
                amplitude_mm,
            },
            "transmission",
        )?;
        transmission.push(Transmitted {
            period_mm,
            true_mm: amplitude_mm,
            measured_mm: estimate::sinusoid_amplitude_mm(&measured, period_mm)?,
        });
    }
    let pairs: Vec<(f64, f64)> = transmission
        .iter()
        .map(|t| (t.period_mm, t.ratio()))
        .collect();
    let period_limit_mm = period_limit(&pairs, PERIOD_LIMIT_TRANSMISSION);
    let short_mm = period_limit_mm.map_or_else(
        || Waveband::model(px, options.size).short_mm,
        |(p, _)| estimate::preferred_at_or_above(p),
    );
    let waveband = Waveband::with_short(short_mm, px, options.size);
    let difference = {
        let mut d = flat_a.clone();
        for (v, b) in d
            .heights_mm
            .as_mut_slice()
            .iter_mut()
            .zip(flat_b.heights_mm.as_slice())
        {
            *v -= b;
        }
        d
    };
    let noise_in_band_mm = estimate::band_rms_mm(&difference, waveband.short_mm, waveband.long_mm)?
        / std::f64::consts::SQRT_2;
    let defaults = ReconstructOptions::default();
    let _ = progress.report(1.0, "done");
    Ok(Characterization {
        profile: name.to_string(),
        pixel_size_mm: px,
        size: options.size,
        lights: lights_summary_json(&manifest.lights),
        encoding: manifest.encoding.as_str(),
        // The f32 option as the user wrote it (its shortest decimal), not its binary widening.
        noise_sigma: options.noise_sigma.to_string().parse().unwrap_or(f64::NAN),
        albedo: options.albedo as f64,
        pipeline: (
            defaults.solver.as_str().to_string(),
            defaults.integration.as_str().to_string(),
        ),
        noise_mm,
        flat_residual_mm,
        noise_in_band_mm,
        flatness_t_mm,
        flatness_q_mm,
        amplitudes,
        line,
        step_mm: (step_height, measured_step, ramp_mm),
        transmission_slope: TRANSMISSION_SLOPE,
        transmission,
        period_limit_mm,
        waveband,
        elapsed_ms: start.elapsed().as_secs_f64() * 1e3,
    })
}
