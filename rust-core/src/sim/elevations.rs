//! What a second LED elevation buys on glossy materials: rendered near-field captures of the
//! cases of issue 17 (8-bit sRGB, noise σ [`NOISE_SIGMA`], cast shadows, Blinn–Phong highlights
//! of 0.3 of the albedo at shininess 60 and of 0.4 at 40, a coloured and a near-grey material)
//! under the one-ring device ([`HIGH_RING`], 8 LEDs) and the two-ring device ([`HIGH_RING`] +
//! [`LOW_RING`], 16 LEDs; and, to tell the second elevation from the doubled LED count, 16 LEDs
//! on the high ring), reconstructed by the existing solvers and compared with the render's
//! ground truth ([`measure`]; `microtexture eval-diligent --rings`).
//!
//! **Why a second elevation.** With every LED at one zenith angle θ, a highlight term that is
//! about the same in every image adds the same amount to each observation; in the least-squares
//! system `I_k = s_k·b` that is indistinguishable from a larger `b_z` (the `s_k` share their z
//! component), so the normal tilts toward the camera and the heights flatten or bow. LEDs at a
//! second θ break that: a constant offset no longer fits `s_k·b` for both rings. Besides, a
//! Blinn–Phong highlight peaks where `n` is the half vector of `l` and the view, tilted θ/2
//! toward the LED: the high ring (θ = 27°) lights highlights on facets tilted ~13° — the slopes
//! of a micro-texture — while the low ring's (θ = 50°) fall on facets tilted ~25°, which are few,
//! so its images are mostly diffuse.
//!
//! **Geometry.** [`LOW_RING`]: 8 LEDs at radius 12 mm, 10 mm above the sample (elevation 39.8°
//! against the high ring's 62.9°), azimuths offset by 22.5° so the 16 LEDs interleave. The
//! radius clears the field of view (9.6 × 7.2 mm at 640 × 480 and 15 µm/px: corners 6 mm from
//! the axis) and a lens tube, and stays close enough for a strong signal (the LEDs are 15.6 mm
//! from the centre against 22.5 mm for the high ring). Lower (elevation ≲ 30°) would cast long
//! shadows across the relief and light the field very unevenly (1/r² over a 12 mm lever).
//!
//! **Materials.** The relief of [`Surface::Sandpaper`] (non-periodic, non-symmetric grains)
//! with its brightness pattern, recoloured: *coloured* brown `(0.30, 0.15, 0.07)` at 0.6× the
//! grain size, *near-grey* `(0.30, 0.29, 0.27)` at 1×. The highlight strength is relative to
//! the mean grey (Rec. 709) albedo, `k_s = strength·Ȳ`, the lobe white.
//!
//! **Measures.** Mean angle between estimated and true normals without a [`BORDER_PX`] border;
//! height RMSE after removing each field's least-squares plane, against the true RMS relief
//! after the same removal. Heights are integrated by Poisson (least squares) and
//! confidence-weighted Poisson (robust), the solvers' defaults in the tests.

use std::path::Path;

use crate::capture::{Capture, Frame, Samples};
use crate::color::{luminance, Encoding};
use crate::error::Result;
use crate::grid::Grid;
use crate::integrate::Integration;
use crate::lights::{LightModel, Ring};
use crate::maps::BitDepth;
use crate::pipeline::{reconstruct, ReconstructOptions};
use crate::progress::NoProgress;
use crate::sim::capture_folder::CaptureSpec;
use crate::sim::render::{render, RenderOptions, Specular};
use crate::sim::surfaces::{sample_analytic, AnalyticSurface, Surface};
use crate::solve::Solver;
use crate::texture::{Provenance, Texture};

/// The drawn ring of the one-ring scanner: 8 LEDs at radius 10.25 mm, 20 mm above the sample.
pub const HIGH_RING: Ring = Ring {
    count: 8,
    radius_mm: 10.25,
    height_mm: 20.0,
    first_azimuth_deg: 0.0,
};

/// The second, lower and wider ring of the two-ring scanner (see the module doc).
pub const LOW_RING: Ring = Ring {
    count: 8,
    radius_mm: 12.0,
    height_mm: 10.0,
    first_azimuth_deg: 22.5,
};

/// Pixels left out along each side when normals are compared.
pub const BORDER_PX: usize = 2;
/// Sensor noise of the measurement, linear units.
pub const NOISE_SIGMA: f32 = 0.003;

/// The LED geometries compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Device {
    /// [`HIGH_RING`] alone: 8 LEDs at one elevation.
    OneRing,
    /// The control: 16 LEDs on [`HIGH_RING`], so as many images as [`Device::TwoRings`] but
    /// one elevation.
    SixteenOnOneRing,
    /// [`HIGH_RING`] and [`LOW_RING`]: 16 LEDs at two elevations.
    TwoRings,
}

impl Device {
    /// Every device, in table order.
    pub const ALL: [Device; 3] = [Device::OneRing, Device::SixteenOnOneRing, Device::TwoRings];

    /// The device's light model.
    pub fn lights(self) -> LightModel {
        match self {
            Device::OneRing => LightModel::Ring(HIGH_RING),
            Device::SixteenOnOneRing => LightModel::Ring(Ring {
                count: 16,
                ..HIGH_RING
            }),
            Device::TwoRings => LightModel::Rings(vec![HIGH_RING, LOW_RING]),
        }
    }
}

/// A glossy material of the measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Material {
    /// Brown, fine grain: coloured.
    Coloured,
    /// Near-grey grains.
    NearGrey,
}

impl Material {
    /// Both materials.
    pub const ALL: [Material; 2] = [Material::Coloured, Material::NearGrey];

    /// The name in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Material::Coloured => "coloured",
            Material::NearGrey => "near-grey",
        }
    }

    /// Linear RGB albedo (mean).
    pub fn albedo_rgb(self) -> [f64; 3] {
        match self {
            Material::Coloured => [0.30, 0.15, 0.07],
            Material::NearGrey => [0.30, 0.29, 0.27],
        }
    }

    fn feature_scale(self) -> f64 {
        match self {
            Material::Coloured => 0.6,
            Material::NearGrey => 1.0,
        }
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

/// One solver on one rendered case.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// `material/strength@shininess`.
    pub case: String,
    /// The device rendered.
    pub device: Device,
    /// Its number of LEDs.
    pub lights: usize,
    /// The solver measured.
    pub solver: Solver,
    /// Mean normal error, degrees (see the module doc).
    pub mean_angular_error_deg: f64,
    /// Height RMSE after plane removal, mm.
    pub height_rmse_mm: f64,
    /// True RMS relief after plane removal, mm.
    pub true_rms_mm: f64,
}

/// The ground truth of `material` at `size`: the sandpaper relief, recoloured.
fn truth(material: Material, (width, height): (usize, usize)) -> Result<Texture> {
    let spec = CaptureSpec::default();
    let sample = sample_analytic(
        &AnalyticSurface::scaled(Surface::Sandpaper, 5, material.feature_scale())?,
        (width, height),
        spec.pixel_size_mm,
        Provenance::new("synth"),
    )?;
    let grey = |a: &[f32; 3]| f64::from(luminance(*a));
    let albedo = sample.albedo().as_slice();
    let mean = albedo.iter().map(grey).sum::<f64>() / albedo.len() as f64;
    let rgb = material.albedo_rgb();
    let recoloured = albedo
        .iter()
        .map(|a| rgb.map(|c| (c * grey(a) / mean).clamp(0.0, 1.0) as f32))
        .collect();
    Texture::new(
        sample.height_field().clone(),
        sample.normals().clone(),
        Grid::from_vec(width, height, recoloured).expect("one value per pixel"),
        sample.provenance().clone(),
    )
}

/// Renders `material` with `gloss` under `device` at `size` into an in-memory capture,
/// quantised as a camera's 8-bit sRGB output, with its ground truth.
pub fn render_capture(
    material: Material,
    gloss: Gloss,
    device: Device,
    size: (usize, usize),
) -> Result<(Capture, Texture)> {
    let truth = truth(material, size)?;
    let rgb = material.albedo_rgb().map(|c| c as f32);
    let spec = CaptureSpec {
        width: size.0,
        height: size.1,
        lights: device.lights(),
        encoding: Encoding::Srgb,
        bit_depth: BitDepth::Eight,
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
        ..CaptureSpec::default()
    };
    let frames = render(&truth, &spec.lights, &spec.render)
        .iter()
        .map(|image| Frame {
            width: size.0,
            height: size.1,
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
    Ok((Capture::new(manifest, frames, None)?, truth))
}

/// Mean angle between two normal maps in degrees, without a [`BORDER_PX`] border.
fn mean_angle_deg(a: &Grid<[f32; 3]>, b: &Grid<[f32; 3]>) -> f64 {
    let (width, height) = (a.width(), a.height());
    let (mut sum, mut count) = (0.0, 0usize);
    for row in BORDER_PX..height.saturating_sub(BORDER_PX) {
        for col in BORDER_PX..width.saturating_sub(BORDER_PX) {
            let (p, q) = (a.get(col, row), b.get(col, row));
            let dot: f64 = (0..3).map(|c| f64::from(p[c]) * f64::from(q[c])).sum();
            sum += dot.clamp(-1.0, 1.0).acos().to_degrees();
            count += 1;
        }
    }
    sum / count as f64
}

/// Renders `material` with `gloss` under `device` at `size` and reconstructs it with each of
/// `solvers` (least squares integrated by Poisson, the others by confidence-weighted Poisson).
pub fn measure(
    material: Material,
    gloss: Gloss,
    device: Device,
    size: (usize, usize),
    solvers: &[Solver],
) -> Result<Vec<Measurement>> {
    let (capture, truth) = render_capture(material, gloss, device, size)?;
    let mut true_height = truth.height_field().clone();
    true_height.remove_plane();
    solvers
        .iter()
        .map(|&solver| {
            let options = ReconstructOptions {
                solver,
                integration: match solver {
                    Solver::LeastSquares => Integration::Poisson,
                    _ => Integration::WeightedPoisson,
                },
                remove_plane: true,
            };
            let result = reconstruct(&capture, &options, &mut NoProgress)?;
            let heights = result.texture.height_field().heights_mm.as_slice();
            let squared: f64 = heights
                .iter()
                .zip(true_height.heights_mm.as_slice())
                .map(|(a, b)| (f64::from(*a) - f64::from(*b)).powi(2))
                .sum();
            Ok(Measurement {
                case: format!(
                    "{}/{}@{}",
                    material.as_str(),
                    gloss.strength_of_albedo,
                    gloss.shininess
                ),
                device,
                lights: capture.manifest().lights.len(),
                solver,
                mean_angular_error_deg: mean_angle_deg(result.texture.normals(), truth.normals()),
                height_rmse_mm: (squared / heights.len() as f64).sqrt(),
                true_rms_mm: true_height.rms_mm(),
            })
        })
        .collect()
}
