//! Blends of two scans A and B with a weight `t` in [0, 1] (0: A, 1: B), uniform or per pixel
//! (a mask, or attractor points that pull towards B), on their common centred window.
//!
//! **Spectral** (stochastic pairs; the spectral interpolation of random-phase textures,
//! Galerne, Gousseau & Morel 2011, §5): both sources' spot moduli `|t̂_A|`, `|t̂_B|`
//! ([`super::random_phase`]) at one FFT size, under one shared random phase `e^{iθ}`. A uniform
//! `t` interpolates the log-PSD: `u = m_t + F⁻¹(|t̂_A|^{1−t} |t̂_B|^t e^{iθ})`,
//! `m_t = (1−t)m_A + t·m_B`. A per-pixel `t` mixes the two shared-phase realisations
//! `R_A = F⁻¹(|t̂_A| e^{iθ})`, `R_B`: `u = m_t + ((1−t)R_A + t·R_B)·σ_t / s_t` with
//! `σ_t = (1−t)σ_A + t·σ_B` and `s_t² = (1−t)²σ_A² + t²σ_B² + 2t(1−t)ρσ_Aσ_B` the variance of
//! the mix, `ρ = Σ|t̂_A||t̂_B| / √(Σ|t̂_A|² Σ|t̂_B|²)` their correlation, so the texture's
//! contrast moves smoothly from A's to B's with no dip where they meet.
//!
//! **Histogram** (structured pairs; the histogram-preserving blending operator of Heitz & Neyret
//! 2018 with the quantile interpolation of the two histograms): `G_A = T_A(A)`, `G_B = T_B(B)`
//! ([`super::histogram`]), `G = ((1−t)G_A + t·G_B) / √((1−t)² + t² + 2t(1−t)ρ)` with `ρ` the
//! correlation of `G_A` and `G_B` — standard normal again — and
//! `u = (1−t)·T_A⁻¹(G) + t·T_B⁻¹(G)`: both structures stay visible, and the histogram moves
//! from A's to B's along the displacement interpolation (at t = 0 A's values, at t = 1 B's, up
//! to the tabulated `T⁻¹`).
//!
//! **Auto** picks histogram when either source is structured (a repeat of autocorrelation
//! ≥ [`super::tile::STRUCTURE_THRESHOLD`], [`super::tile::structural_periods`]), else spectral.

use std::path::Path;

use rayon::prelude::*;
use serde_json::{json, Value};

use super::histogram::GaussianTransform;
use super::random_phase::{fft_size, random_phase_field, spot_spectra, synthesise};
use super::tile::structural_periods;
use super::{check_source, mean_variance, provenance, Planes};
use crate::capture::frame::{Frame, Samples};
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::heightfield::Edges;
use crate::texture::Texture;

/// How two scans are blended (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BlendMethod {
    /// Log-PSD interpolation under a shared random phase (stochastic textures).
    Spectral,
    /// Histogram-preserving mixing (structured textures).
    Histogram,
}

impl BlendMethod {
    /// The name used by the CLI and in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            BlendMethod::Spectral => "spectral",
            BlendMethod::Histogram => "histogram",
        }
    }
}

/// A point that pulls the blend towards B: `t = 1` at it, falling smoothly (smoothstep) to 0 at
/// `radius_mm`; coordinates on the sample plane (origin at the centre, y up), mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attractor {
    /// x, mm.
    pub x_mm: f64,
    /// y, mm.
    pub y_mm: f64,
    /// Reach, mm (> 0).
    pub radius_mm: f64,
}

/// The weight of B.
#[derive(Debug, Clone, PartialEq)]
pub enum Mix {
    /// One `t` everywhere.
    Uniform(f64),
    /// A `t` per pixel of the output (row 0 at the top).
    Map(Grid<f32>),
    /// The largest pull of these attractors.
    Attractors(Vec<Attractor>),
}

/// The grey image at `path` as [`Mix::Map`] weights: its first channel over the format's full
/// scale (8 and 16 bit: 0 black … 1 white; float images as stored). Errors name `mask`.
pub fn read_weight_map(path: &Path) -> Result<Grid<f32>> {
    let frame = Frame::read(path).map_err(|e| Error::parameter("mask", e.to_string()))?;
    let channels = frame.channels;
    let grey: Vec<f32> = match &frame.samples {
        Samples::U8(s) => s
            .iter()
            .step_by(channels)
            .map(|&v| v as f32 / 255.0)
            .collect(),
        Samples::U16(s) => s
            .iter()
            .step_by(channels)
            .map(|&v| v as f32 / 65535.0)
            .collect(),
        Samples::F32(s) => s.iter().step_by(channels).copied().collect(),
    };
    Ok(Grid::from_vec(frame.width, frame.height, grey).expect("one sample per pixel"))
}

/// Blends `a` and `b` (module doc); `method` `None` chooses. Returns the blend and the method
/// used.
pub fn blend(
    a: &Texture,
    b: &Texture,
    mix: &Mix,
    method: Option<BlendMethod>,
    seed: u64,
) -> Result<(Texture, BlendMethod)> {
    check_source("a", a)?;
    check_source("b", b)?;
    let d = a.pixel_size_mm();
    if (b.pixel_size_mm() - d).abs() > 1e-6 * d {
        return Err(Error::parameter(
            "b",
            format!(
                "has {} mm pixels and a has {d} mm; a blend needs one pixel size",
                b.pixel_size_mm()
            ),
        ));
    }
    let size = (a.size().0.min(b.size().0), a.size().1.min(b.size().1));
    crate::budget::admit(&super::remix_memory(
        super::Remix::Blend,
        a.size().0 * a.size().1 + b.size().0 * b.size().1,
        size.0 * size.1,
    ))?;
    let weights = weight_map(mix, size, d)?;
    let method = match method {
        Some(method) => method,
        None if structural_periods(a)?.structured() || structural_periods(b)?.structured() => {
            BlendMethod::Histogram
        }
        None => BlendMethod::Spectral,
    };
    let (pa, pb) = (
        Planes::levelled(a)?.centred_crop(size),
        Planes::levelled(b)?.centred_crop(size),
    );
    let (planes, edges) = match method {
        BlendMethod::Spectral => spectral(&pa, &pb, mix, &weights, seed),
        BlendMethod::Histogram => (histogram(&pa, &pb, &weights), Edges::OneSided),
    };
    let mix_json: Value = match mix {
        Mix::Uniform(t) => json!(t),
        Mix::Map(_) => json!("map"),
        Mix::Attractors(points) => json!(points
            .iter()
            .map(|p| json!({"x_mm": p.x_mm, "y_mm": p.y_mm, "radius_mm": p.radius_mm}))
            .collect::<Vec<_>>()),
    };
    let provenance = provenance(
        "remix blend",
        &[a, b],
        json!({"method": method.as_str(), "t": mix_json, "seed": seed}),
    );
    Ok((planes.into_texture(edges, provenance)?, method))
}

/// `t` per pixel of `size`, checked to lie in [0, 1].
fn weight_map(mix: &Mix, size: (usize, usize), pixel_size_mm: f64) -> Result<Vec<f64>> {
    let (w, h) = size;
    match mix {
        Mix::Uniform(t) if (0.0..=1.0).contains(t) => Ok(vec![*t; w * h]),
        Mix::Uniform(t) => Err(Error::parameter("t", format!("{t}; must be in [0, 1]"))),
        Mix::Map(map) if (map.width(), map.height()) != size => Err(Error::parameter(
            "mask",
            format!(
                "is {}×{} px; the blend's common window is {w}×{h} px",
                map.width(),
                map.height()
            ),
        )),
        Mix::Map(map) => map
            .as_slice()
            .iter()
            .map(|&t| match t as f64 {
                t if (0.0..=1.0).contains(&t) => Ok(t),
                t => Err(Error::parameter(
                    "mask",
                    format!("holds {t}; weights are 0..1"),
                )),
            })
            .collect(),
        Mix::Attractors(points) => {
            if let Some(p) = points
                .iter()
                .find(|p| !(p.x_mm.is_finite() && p.y_mm.is_finite()))
            {
                return Err(Error::parameter(
                    "attractor",
                    format!(
                        "at x {} mm, y {} mm; the position must be finite",
                        p.x_mm, p.y_mm
                    ),
                ));
            }
            if let Some(p) = points
                .iter()
                .find(|p| !(p.radius_mm.is_finite() && p.radius_mm > 0.0))
            {
                return Err(Error::parameter(
                    "attractor",
                    format!("radius {} mm; must be finite and > 0", p.radius_mm),
                ));
            }
            let plane = crate::lights::SamplePlane {
                width: w,
                height: h,
                pixel_size_mm,
            };
            Ok((0..w * h)
                .map(|i| {
                    let (x, y) = plane.position_mm(i % w, i / w);
                    points
                        .iter()
                        .map(|p| {
                            let s = (1.0 - (x - p.x_mm).hypot(y - p.y_mm) / p.radius_mm).max(0.0);
                            s * s * (3.0 - 2.0 * s)
                        })
                        .fold(0.0, f64::max)
                })
                .collect())
        }
    }
}

fn spectral(a: &Planes, b: &Planes, mix: &Mix, weights: &[f64], seed: u64) -> (Planes, Edges) {
    let size = a.size();
    let fft = fft_size(size);
    let phase = random_phase_field(fft, seed);
    let (spots_a, spots_b) = (spot_spectra(a, fft), spot_spectra(b, fft));
    let mut out = Planes::zeroed(size, a.pixel_size_mm);
    for (c, ((sa, ma), (sb, mb))) in spots_a.into_iter().zip(spots_b).enumerate() {
        let (moduli_a, moduli_b): (Vec<f64>, Vec<f64>) = sa
            .iter()
            .zip(&sb)
            .map(|(a, b)| (a.norm() as f64, b.norm() as f64))
            .unzip();
        let realisation = |moduli: &[f64]| {
            let spectrum = moduli
                .iter()
                .zip(&phase)
                .map(|(m, p)| p * *m as f32)
                .collect();
            synthesise(spectrum, 0.0, fft, size)
        };
        out.channels[c] = match mix {
            Mix::Uniform(t) => {
                let spectrum = moduli_a
                    .iter()
                    .zip(&moduli_b)
                    .zip(&phase)
                    .map(|((ma, mb), p)| p * (ma.powf(1.0 - t) * mb.powf(*t)) as f32)
                    .collect();
                synthesise(spectrum, (1.0 - t) * ma + t * mb, fft, size)
            }
            Mix::Map(_) | Mix::Attractors(_) => {
                let (ra, rb) = (realisation(&moduli_a), realisation(&moduli_b));
                let energy = |m: &[f64]| m.iter().map(|v| v * v).sum::<f64>();
                let cross: f64 = moduli_a.iter().zip(&moduli_b).map(|(a, b)| a * b).sum();
                let rho = cross / (energy(&moduli_a) * energy(&moduli_b)).sqrt().max(1e-300);
                let (sigma_a, sigma_b) = (mean_variance(&ra).1.sqrt(), mean_variance(&rb).1.sqrt());
                (0..ra.len())
                    .into_par_iter()
                    .map(|i| {
                        let t = weights[i];
                        let sigma_t = (1.0 - t) * sigma_a + t * sigma_b;
                        let s_t = ((1.0 - t).powi(2) * sigma_a * sigma_a
                            + t * t * sigma_b * sigma_b
                            + 2.0 * t * (1.0 - t) * rho * sigma_a * sigma_b)
                            .sqrt();
                        let gain = if s_t > 0.0 { sigma_t / s_t } else { 0.0 };
                        (1.0 - t) * ma + t * mb + ((1.0 - t) * ra[i] + t * rb[i]) * gain
                    })
                    .collect()
            }
        };
    }
    let edges = match mix {
        Mix::Uniform(_) if fft == size => Edges::Periodic,
        _ => Edges::OneSided,
    };
    (out, edges)
}

fn histogram(a: &Planes, b: &Planes, weights: &[f64]) -> Planes {
    let mut out = Planes::zeroed(a.size(), a.pixel_size_mm);
    for c in 0..4 {
        let (ta, ga) = GaussianTransform::with_scores(&a.channels[c]);
        let (tb, gb) = GaussianTransform::with_scores(&b.channels[c]);
        // Gaussian scores have mean 0 and variance 1 (by construction), so ρ = mean(G_A·G_B).
        let rho = ga.iter().zip(&gb).map(|(x, y)| x * y).sum::<f64>() / ga.len() as f64;
        out.channels[c] = (0..ga.len())
            .into_par_iter()
            .map(|i| {
                let t = weights[i];
                let norm = ((1.0 - t).powi(2) + t * t + 2.0 * t * (1.0 - t) * rho).sqrt();
                let g = ((1.0 - t) * ga[i] + t * gb[i]) / norm.max(1e-12);
                (1.0 - t) * ta.inverse(g) + t * tb.inverse(g)
            })
            .collect();
    }
    out
}
