//! The per-pixel reflectance fit ([`fit`]): after photometric stereo, with each pixel's normal
//! fixed, its grey diffuse `ρ`, `F₀` and roughness `r` of the model of [`super`] by least
//! squares over its unshadowed observations; a confidence; and the fallback where the pixel's
//! own observations do not determine the lobe.
//!
//! **Observations.** A pixel's luminance under light `k` is kept when `s_k·n > 0` (not in
//! attached shadow) and it is at least [`SHADOW_FRACTION`] of the Lambertian prediction of the
//! solver's albedo, `ρ_solve s_k·n` (a cast shadow darkens it far below; a highlight only adds).
//!
//! **Fit.** For each roughness of a grid of [`ROUGHNESS_STEPS`] values from [`MIN_FIT_ROUGHNESS`]
//! to 1, `r` in equal ratios, `(ρ, F₀)` by non-negative linear least squares of the luminances on
//! the diffuse column `max(0, s·n)` and the lobe column (the model's specular term per unit
//! `F₀`); the roughness of least squared residual is refined to the vertex of the parabola
//! through it and its neighbours in `ln r`, and `(ρ, F₀)` solved there. (On the grid the Schlick
//! term's `F₀`-free part `(1 − v·h)⁵`, below 10⁻⁴ of the lobe for lights above 45° elevation, is
//! left out; the final solve includes it.) The colour: per channel, `ρ_c` by least squares of
//! the observations less the fitted lobe on the diffuse column.
//!
//! **Confidence.** The capture's noise variance `σ̂²` is the median over the pixels of the
//! residual `RSS/m(K − 3)`, `m(ν) ≈ ν(1 − 2/(9ν))³` the median of χ²_ν (Wilson & Hilferty 1931),
//! over pixels with at least 5 kept observations. A pixel's lobe is *significant* when it lowers
//! the squared residual of Lambertian least squares on the same observations by at least
//! [`MIN_SIGNIFICANCE`]` σ̂²`, and its roughness determined when the residual has a minimum inside
//! the grid; then the standard deviation of `ln r` is `√(2σ̂²/e'')` with `e''` the curvature of the
//! squared residual in `ln r` (the profile likelihood's), and the confidence is
//! `1 / (1 + (sd(ln r)/`[`ROUGHNESS_PRECISION`]`)²)` — 0.5 at a 10 % standard deviation. Otherwise
//! the confidence is 0.
//!
//! **Material and fallback.** The material's lobe is the least-squares lobe of one `F₀` and one
//! `r` shared by every fitted pixel, each pixel's `ρ` free: at each roughness of the grid,
//! `F₀ = Σ q⊥·y / Σ q⊥·q⊥` with `q⊥` the lobe column made orthogonal to the pixel's diffuse
//! column, the roughness of least summed residual refined as above. (Pooling every pixel, not
//! only those whose highlight stands out, keeps the normals' errors and the noise from biasing
//! `F₀` upward: a pixel selected for its bright highlight is one whose errors made it bright.)
//! A capture shows a lobe of its own when at least [`MIN_MATERIAL_FRACTION`] of the fitted
//! pixels (and 32) have a significant lobe; then a pixel keeps its own lobe when its confidence
//! is at least [`CONFIDENT`], and every other pixel takes the material's, its colour solved
//! with that lobe fixed. When fewer are significant, the capture shows no lobe of its own
//! (isolated significant pixels are taken as outliers) and every pixel takes the solver's shared
//! Blinn–Phong lobe converted ([`super::Lobe::from_blinn_phong`]) if the solver found one, else
//! none (`F₀ = 0`, `r = 1`: matte). Where the fallback's lobe is used, the confidence map holds
//! 0.
//!
//! **Albedo.** Where the final lobe has `F₀ > 0` the texture's albedo becomes the fitted diffuse
//! colour (the solver's albedo may hold the highlights it did not model); elsewhere it stays the
//! solver's.
//!
//! **Cost.** The grid search is vectorised over [`LANES`] pixels (structure of arrays, one row of
//! pixels per task): about `ROUGHNESS_STEPS · K` lobe evaluations per pixel.

use rayon::prelude::*;

use super::kernel::{sources, PixelFit, Profile, Work};
pub use super::kernel::{
    LANES, MIN_FIT_ROUGHNESS, MIN_SIGNIFICANCE, ROUGHNESS_STEPS, SHADOW_FRACTION,
};
use super::model::Lobe;
use super::Emitters;
use crate::capture::Capture;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::solve::Solution;
use crate::stats::median_f32;
use crate::texture::Reflectance;

/// Standard deviation of `ln r` at which the confidence is one half.
pub const ROUGHNESS_PRECISION: f32 = 0.1;
/// Confidence from which a pixel keeps its own lobe.
pub const CONFIDENT: f32 = 0.5;
/// Smallest share of pixels with a significant lobe for a capture to show a lobe of its own.
pub const MIN_MATERIAL_FRACTION: f32 = 0.05;
/// Fewest pixels with a significant lobe for a capture to show a lobe of its own.
const MIN_MATERIAL_PIXELS: usize = 32;
/// The noise is estimated on every this-many-th row, or more often, so that at least
/// [`MIN_SAMPLED_ROWS`] rows are sampled.
const SAMPLE_STEP: usize = 16;
/// Fewest rows the noise is estimated on (all of a shorter capture).
const MIN_SAMPLED_ROWS: usize = 32;

/// Where the lobe of the pixels without their own came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MaterialLobe {
    /// The capture's own: one lobe fitted to every pixel (module doc).
    Measured(Lobe),
    /// Too few confident pixels: the solver's shared Blinn–Phong lobe, converted, everywhere.
    SolverLobe(Lobe),
    /// Too few confident pixels and no solver lobe: matte everywhere.
    Matte,
}

impl MaterialLobe {
    /// The capture-wide lobe.
    pub fn lobe(&self) -> Lobe {
        match self {
            MaterialLobe::Measured(lobe) | MaterialLobe::SolverLobe(lobe) => *lobe,
            MaterialLobe::Matte => Lobe::MATTE,
        }
    }

    /// The name in reports.
    pub fn source(&self) -> &'static str {
        match self {
            MaterialLobe::Measured(_) => "measured",
            MaterialLobe::SolverLobe(_) => "solver",
            MaterialLobe::Matte => "matte",
        }
    }
}

/// What the fit found of the capture as a whole.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitSummary {
    /// The capture's noise `σ̂`, linear luminance (module doc).
    pub noise_sigma: f32,
    /// Pixels with at least 4 kept observations.
    pub fitted_pixels: usize,
    /// Pixels that keep their own lobe.
    pub confident_pixels: usize,
    /// The capture-wide lobe and where it came from.
    pub material: MaterialLobe,
}

/// The fit's result.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// `F₀`, roughness and confidence per pixel.
    pub reflectance: Reflectance,
    /// The albedo to use with them (module doc: the fitted diffuse colour where `F₀ > 0`).
    pub albedo: Grid<[f32; 3]>,
    /// The capture-wide findings.
    pub summary: FitSummary,
}

/// Fits the reflectance of `capture` with the normals and albedo of `solution` (module doc).
pub fn fit(capture: &Capture, solution: &Solution) -> Result<Fitted> {
    let (width, height) = (capture.width(), capture.height());
    if (solution.normals.width(), solution.normals.height()) != (width, height) {
        return Err(Error::parameter(
            "solution",
            format!(
                "is {}×{} but the capture is {width}×{height}",
                solution.normals.width(),
                solution.normals.height()
            ),
        ));
    }
    let emitters = Emitters::new(&capture.manifest().lights);
    let sources = sources(&emitters);
    // The noise from a sample of the rows, so that the full pass knows which lobes are
    // significant.
    let step = (height / MIN_SAMPLED_ROWS).clamp(1, SAMPLE_STEP);
    let sampled: Vec<PixelFit> = (0..height)
        .step_by(step)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map_init(
            || Work::new(emitters.len(), width),
            |work, row| {
                let mut out = vec![PixelFit::default(); width];
                work.fit_row(capture, solution, &sources, row, f32::INFINITY, &mut out);
                out
            },
        )
        .flatten()
        .collect();
    let variance = noise_variance(&sampled);
    drop(sampled);
    let mut pixels = vec![PixelFit::default(); width * height];
    // The rows' profiles summed in row order, so that the material's lobe does not depend on
    // how the rows were shared among threads.
    let profile = pixels
        .par_chunks_mut(width)
        .enumerate()
        .map_init(
            || Work::new(emitters.len(), width),
            |work, (row, out)| work.fit_row(capture, solution, &sources, row, variance, out),
        )
        .collect::<Vec<Profile>>()
        .into_iter()
        .fold(Profile::default(), Profile::add);
    let fitted_pixels = pixels.iter().filter(|p| p.kept >= 4).count();
    let confidence: Vec<f32> = pixels.iter().map(|p| confidence_of(p, variance)).collect();
    let confident: Vec<bool> = confidence.iter().map(|&c| c >= CONFIDENT).collect();
    let confident_pixels = confident.iter().filter(|&&c| c).count();
    let has_own = profile.pixels >= MIN_MATERIAL_PIXELS
        && profile.pixels as f32 >= MIN_MATERIAL_FRACTION * fitted_pixels as f32;
    let material = match profile.lobe() {
        Some(lobe) if has_own => MaterialLobe::Measured(lobe),
        _ => match solution.shared_lobe {
            Some(lobe) => {
                MaterialLobe::SolverLobe(Lobe::from_blinn_phong(lobe.strength, lobe.shininess))
            }
            None => MaterialLobe::Matte,
        },
    };
    let has_own = matches!(material, MaterialLobe::Measured(_));
    // The lobe of every pixel: its own where confident (and the capture has a lobe of its own),
    // else the fallback's.
    let keep_own: Vec<bool> = confident.iter().map(|&c| c && has_own).collect();
    let lobes: Vec<Lobe> = (0..width * height)
        .map(|i| match pixels[i].lobe {
            Some(own) if keep_own[i] => own,
            _ => material.lobe(),
        })
        .collect();
    // The colour of every pixel that took another lobe, with that lobe fixed.
    let mut albedo: Vec<[f32; 3]> = pixels.iter().map(|p| p.albedo).collect();
    albedo.par_chunks_mut(width).enumerate().for_each_init(
        || Work::new(emitters.len(), width),
        |work, (row, out)| {
            let span = row * width..(row + 1) * width;
            let refit: Vec<bool> = span
                .clone()
                .map(|i| !keep_own[i] && lobes[i].f0 > 0.0)
                .collect();
            if refit.contains(&true) {
                work.refit_colour(capture, solution, &sources, row, &lobes[span], &refit, out);
            }
        },
    );
    let solved = solution.albedo.as_slice();
    let albedo = (0..width * height)
        .map(|i| {
            if lobes[i].f0 > 0.0 && pixels[i].kept >= 1 {
                albedo[i]
            } else {
                solved[i]
            }
        })
        .collect();
    let confidence = confidence
        .iter()
        .zip(&keep_own)
        .map(|(&c, &own)| if own { c } else { 0.0 })
        .collect();
    let reflectance = Reflectance::new(
        Grid::from_vec(width, height, lobes.iter().map(|l| l.f0).collect()).expect("size"),
        Grid::from_vec(width, height, lobes.iter().map(|l| l.roughness).collect()).expect("size"),
        Some(Grid::from_vec(width, height, confidence).expect("size")),
    )?;
    Ok(Fitted {
        reflectance,
        albedo: Grid::from_vec(width, height, albedo).expect("size"),
        summary: FitSummary {
            noise_sigma: variance.sqrt(),
            fitted_pixels,
            confident_pixels: if has_own { confident_pixels } else { 0 },
            material,
        },
    })
}

/// `σ̂²` of the module doc (0 without a pixel of 5 kept observations).
fn noise_variance(pixels: &[PixelFit]) -> f32 {
    let mut scaled: Vec<f32> = pixels
        .iter()
        .filter(|p| p.kept >= 5 && p.lobe.is_some())
        .map(|p| {
            let dof = p.kept as f32 - 3.0;
            p.residual / (dof * (1.0 - 2.0 / (9.0 * dof)).powi(3))
        })
        .collect();
    if scaled.is_empty() {
        0.0
    } else {
        median_f32(&mut scaled).max(0.0)
    }
}

/// A pixel's confidence (module doc).
fn confidence_of(pixel: &PixelFit, variance: f32) -> f32 {
    if pixel.lobe.is_none() || pixel.curvature <= 0.0 || variance <= 0.0 {
        return 0.0;
    }
    if pixel.lambertian - pixel.residual < MIN_SIGNIFICANCE * variance {
        return 0.0;
    }
    let sd = (2.0 * variance / pixel.curvature).sqrt();
    let relative = sd / ROUGHNESS_PRECISION;
    1.0 / (1.0 + relative * relative)
}
