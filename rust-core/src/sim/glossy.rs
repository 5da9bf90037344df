//! Glossy materials under the near-field ring, measured against their ground truth: the cases of
//! the shiny-materials measurement (`docs/methods/robust-and-shiny.md`: 8 LEDs, 8-bit sRGB, noise σ 0.003, cast shadows, Blinn–Phong highlights of 0.3 of
//! the albedo at shininess 60 and of 0.4 at 40) on a brown leather-like material and a near-grey
//! abrasive, reconstructed by each solver ([`evaluate`]; `microtexture eval-diligent --glossy`).
//!
//! **Materials.** Both have the relief of [`Surface::Sandpaper`] (non-periodic, non-symmetric
//! grains), recoloured ([`CaptureSpec::albedo_rgb`]): *leather* with grains at 0.6× (a pebbled
//! grain of 0.06–0.2 mm) in brown `(0.30, 0.15, 0.07)`, *abrasive* at 1× in near-grey
//! `(0.30, 0.29, 0.27)` (chroma ≈ 0.04, see [`crate::solve::dichromatic`]).
//!
//! **Highlight strength.** "0.3 of the albedo" is the Blinn–Phong strength relative to the
//! material's mean grey (Rec. 709) albedo: `k_s = 0.3·Ȳ`, so the highlight's peak is 0.3 of
//! the diffuse peak whatever the material's brightness; the lobe is white (the renderer's), which
//! is the illuminant colour of a white-balanced camera.
//!
//! **Measures.** Mean angle between estimated and true normals over the field without a
//! [`BORDER_PX`]-pixel border; height RMSE after removing each field's least-squares plane
//! (integration recovers height up to a constant, and tilt is not texture), against the true RMS
//! relief after the same removal. Heights are integrated by the confidence-weighted Poisson
//! solver for every solver, least squares included.

use std::path::Path;

use crate::analysis::filter::Form;
use crate::capture::{Capture, Frame, Samples};
use crate::color::{luminance, Encoding};
use crate::error::Result;
use crate::formats::maps::BitDepth;
use crate::grid::Grid;
use crate::heightfield::mean_angle_deg;
use crate::integrate::Integration;
use crate::pipeline::{reconstruct, ReconstructOptions};
use crate::progress::NoProgress;
use crate::sim::capture_folder::CaptureSpec;
use crate::sim::render::{render, RenderOptions, Specular};
use crate::sim::surfaces::Surface;
use crate::solve::Solver;
use crate::texture::Texture;

/// Pixels left out along each side when normals are compared.
pub const BORDER_PX: usize = 2;

/// A glossy material of the measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Material {
    /// Brown, pebbled grain: coloured, so colour can separate its highlights.
    Leather,
    /// Near-grey grains: colour cannot.
    Abrasive,
}

impl Material {
    /// Both materials.
    pub const ALL: [Material; 2] = [Material::Leather, Material::Abrasive];

    /// The name in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Material::Leather => "leather",
            Material::Abrasive => "abrasive",
        }
    }

    /// Linear RGB albedo.
    pub fn albedo_rgb(self) -> [f64; 3] {
        match self {
            Material::Leather => [0.30, 0.15, 0.07],
            Material::Abrasive => [0.30, 0.29, 0.27],
        }
    }

    fn feature_scale(self) -> f64 {
        match self {
            Material::Leather => 0.6,
            Material::Abrasive => 1.0,
        }
    }
}

impl std::str::FromStr for Material {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        Material::ALL
            .into_iter()
            .find(|m| m.as_str() == s)
            .ok_or_else(|| format!("unknown material `{s}`: expected `leather` or `abrasive`"))
    }
}

/// A highlight: Blinn–Phong strength relative to the mean grey albedo, and exponent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gloss {
    /// `k_s / Ȳ`.
    pub strength_of_albedo: f32,
    /// Blinn–Phong exponent.
    pub shininess: f32,
}

/// The two highlights of the issue: 0.3 at 60 and 0.4 at 40.
pub const GLOSSES: [Gloss; 2] = [
    Gloss {
        strength_of_albedo: 0.3,
        shininess: 60.0,
    },
    Gloss {
        strength_of_albedo: 0.4,
        shininess: 40.0,
    },
];

/// Sensor noise of the measurement, linear units.
pub const NOISE_SIGMA: f32 = 0.003;

/// The capture of `material` with `gloss` at `width × height`: the default ring and pixel
/// size, 8-bit sRGB, noise [`NOISE_SIGMA`], cast shadows.
pub fn spec(material: Material, gloss: Gloss, (width, height): (usize, usize)) -> CaptureSpec {
    let rgb = material.albedo_rgb().map(|c| c as f32);
    CaptureSpec {
        surface: Surface::Sandpaper,
        surface_seed: 5,
        feature_scale: material.feature_scale(),
        width,
        height,
        render: RenderOptions {
            cast_shadows: true,
            specular: Some(Specular {
                strength: gloss.strength_of_albedo * luminance(rgb),
                shininess: gloss.shininess,
            }),
            noise_sigma: NOISE_SIGMA,
            seed: 11,
            ..RenderOptions::default()
        },
        encoding: Encoding::Srgb,
        bit_depth: BitDepth::Eight,
        albedo_rgb: Some(material.albedo_rgb()),
        ..CaptureSpec::default()
    }
}

/// Renders `spec` into an in-memory capture quantised as its files would be (its encoding, 8
/// bits), with the ground truth.
pub fn render_capture(spec: &CaptureSpec) -> Result<(Capture, Texture)> {
    let truth = spec.sample()?;
    Ok((render_capture_of(spec, &truth)?, truth))
}

/// The capture of `truth` (any texture of `spec`'s size and pixel size) under `spec`'s lights,
/// rendering and encoding, in memory.
pub fn render_capture_of(spec: &CaptureSpec, truth: &Texture) -> Result<Capture> {
    let images = render(truth, &spec.lights, &spec.render);
    let frames = images
        .iter()
        .map(|image| Frame {
            width: spec.width,
            height: spec.height,
            channels: 3,
            samples: Samples::U8(
                image
                    .as_slice()
                    .iter()
                    .flatten()
                    .map(|&v| spec.encoding.encode_u8(v))
                    .collect(),
            ),
        })
        .collect();
    let manifest = spec.manifest(Path::new("rendered"))?;
    Capture::new(manifest, frames, None)
}

/// One solver on one rendered case.
#[derive(Debug, Clone, PartialEq)]
pub struct GlossyMeasurement {
    /// `material/strength@shininess`.
    pub case: String,
    /// The number of LEDs rendered.
    pub lights: usize,
    /// The solver measured.
    pub solver: Solver,
    /// Mean normal error, degrees (see the module doc).
    pub mean_angular_error_deg: f64,
    /// Height RMSE after plane removal, mm.
    pub height_rmse_mm: f64,
    /// True RMS relief after plane removal, mm.
    pub true_rms_mm: f64,
    /// Solve time of the reconstruction, ms.
    pub solve_ms: f64,
}

/// Renders `material` with `gloss` at `size` and reconstructs it with each of `solvers`.
pub fn evaluate(
    material: Material,
    gloss: Gloss,
    size: (usize, usize),
    solvers: &[Solver],
) -> Result<Vec<GlossyMeasurement>> {
    evaluate_spec(
        &spec(material, gloss, size),
        &case(material, gloss),
        solvers,
    )
}

/// The name of a case in reports: `material/strength@shininess`.
pub fn case(material: Material, gloss: Gloss) -> String {
    format!(
        "{}/{}@{}",
        material.as_str(),
        gloss.strength_of_albedo,
        gloss.shininess
    )
}

/// Renders `spec` (e.g. [`spec`] under other lights) and reconstructs it with each of `solvers`,
/// the measurements named `case`.
pub fn evaluate_spec(
    spec: &CaptureSpec,
    case: &str,
    solvers: &[Solver],
) -> Result<Vec<GlossyMeasurement>> {
    let (capture, truth) = render_capture(spec)?;
    let (width, height) = (spec.width, spec.height);
    let interior = |i: usize| {
        let (col, row) = (i % width, i / width);
        (BORDER_PX..width.saturating_sub(BORDER_PX)).contains(&col)
            && (BORDER_PX..height.saturating_sub(BORDER_PX)).contains(&row)
    };
    let inside = Grid::from_vec(width, height, (0..width * height).map(interior).collect())
        .expect("one flag per pixel");
    let mut true_height = truth.height_field().clone();
    true_height.remove_plane();
    solvers
        .iter()
        .map(|&solver| {
            let options = ReconstructOptions {
                solver,
                integration: Integration::WeightedPoisson,
                form: Form::Plane,
                l_filter_mm: None,
                reflectance: false,
            };
            let result = reconstruct(&capture, &options, &mut NoProgress)?;
            let heights = result.texture.height_field().heights_mm.as_slice();
            let squared: f64 = heights
                .iter()
                .zip(true_height.heights_mm.as_slice())
                .map(|(a, b)| (*a as f64 - *b as f64).powi(2))
                .sum();
            Ok(GlossyMeasurement {
                case: case.to_string(),
                lights: capture.manifest().lights.len(),
                solver,
                mean_angular_error_deg: mean_angle_deg(
                    result.texture.normals(),
                    truth.normals(),
                    Some(&inside),
                ),
                height_rmse_mm: (squared / heights.len() as f64).sqrt(),
                true_rms_mm: true_height.rms_mm(),
                solve_ms: result.timings.get("solve"),
            })
        })
        .collect()
}
