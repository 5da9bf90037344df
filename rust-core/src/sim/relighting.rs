//! The relighting check: does the measured material look right under lights the scan never
//! saw? Rendered glossy and matte materials ([`CASES`]) are captured under the 8-LED ring and
//! the two-ring device ([`Device`]), and also rendered under held-out LEDs at other azimuths
//! and elevations ([`held_out_lights`]); each capture is solved, its reflectance fitted
//! ([`crate::reflectance::fit`]), and the material so measured is rendered under the held-out
//! LEDs by the project's own renderer ([`crate::reflectance::render`]) and compared with the
//! held-out images — beside the same scan's Lambertian-only material (the solver's normals and
//! albedo, no specular maps) ([`measure`]; `microtexture eval-diligent --relight`).
//!
//! **Captures** are those of [`super::glossy`]: 8-bit sRGB, noise σ [`NOISE_SIGMA`], cast
//! shadows, the highlight white; the held-out images have the same noise (another seed) and
//! quantisation but no cast shadows (the check is of the reflectance; the renderer casts none).
//! Highlights are GGX ([`super::microfacet`], the model the fit assumes) or Blinn–Phong (one it
//! does not), of peak `gloss · Ȳ` (`Ȳ` the mean grey albedo) and of the width of a Blinn–Phong
//! exponent (GGX `α = √(2/(s + 2))`).
//!
//! **Measures** ([`Relighting`]): over the field without a [`BORDER_PX`]-pixel border, every
//! channel, linear units: the RMS difference between the rendered material and the held-out
//! images, and against the noiseless held-out renders; the median roughness of the maps against
//! the truth's (GGX: exact; Blinn–Phong: the Walter-equivalent width, only indicative); the
//! mean and median peak weight `F₀/(4α²)` relative to `Ȳ`; the share of confident pixels. Two
//! renders attribute the error: the truth itself through the project's renderer (the floor that
//! noise, quantisation and the renderer's differences from the simulator leave) and the measured
//! maps on the truth's normals (the fit's error without the solver's).

use std::time::Instant;

use nalgebra::Vector3;

use crate::color::{luminance, Encoding};
use crate::error::Result;
use crate::grid::Grid;
use crate::heightfield::{Edges, HeightField};
use crate::integrate::{integrate, Integration};
use crate::lights::LightModel;
use crate::reflectance::{self, Lobe, MaterialLobe};
use crate::sim::capture_folder::CaptureSpec;
use crate::sim::elevations::Device;
use crate::sim::glossy::{render_capture, render_capture_of};
use crate::sim::microfacet::Microfacet;
use crate::sim::render::{render, RenderOptions, Specular};
use crate::sim::surfaces::Surface;
use crate::solve::{solve, Solver};
use crate::texture::{Provenance, Reflectance, Texture};

/// Pixels left out along each side when images are compared.
pub const BORDER_PX: usize = 2;
/// Sensor noise of the captures and of the held-out images, linear units.
pub const NOISE_SIGMA: f32 = 0.003;

/// The shape of a rendered highlight.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// GGX with Schlick's Fresnel and Smith masking ([`super::microfacet`]): the fit's model.
    Ggx,
    /// Blinn–Phong: a lobe the fit does not assume.
    BlinnPhong,
}

/// A rendered highlight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Highlight {
    /// Its shape.
    pub shape: Shape,
    /// Peak relative to the mean grey albedo.
    pub gloss: f32,
    /// Width, as a Blinn–Phong exponent.
    pub shininess: f32,
}

/// A material of the check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// The name in reports.
    pub name: &'static str,
    /// The relief.
    pub surface: Surface,
    /// Every length of the relief scaled by this.
    pub feature_scale: f64,
    /// Recoloured to this linear RGB ([`CaptureSpec::albedo_rgb`]), or the surface's own.
    pub albedo_rgb: Option<[f64; 3]>,
    /// The highlight, or none (matte).
    pub highlight: Option<Highlight>,
}

const GREY: [f64; 3] = [0.40, 0.40, 0.40];
const TAN: [f64; 3] = [0.42, 0.22, 0.10];

/// The materials: matte grey and coloured, GGX from gloss 0.1 to 0.3 and shininess 30 to 150,
/// and a Blinn–Phong highlight.
pub const CASES: [Case; 6] = [
    Case {
        name: "abrasive matte",
        surface: Surface::Sandpaper,
        feature_scale: 1.0,
        albedo_rgb: Some(GREY),
        highlight: None,
    },
    Case {
        name: "twill matte",
        surface: Surface::Twill,
        feature_scale: 1.0,
        albedo_rgb: None,
        highlight: None,
    },
    Case {
        name: "abrasive ggx 0.3@30",
        surface: Surface::Sandpaper,
        feature_scale: 1.0,
        albedo_rgb: Some(GREY),
        highlight: Some(Highlight {
            shape: Shape::Ggx,
            gloss: 0.3,
            shininess: 30.0,
        }),
    },
    Case {
        name: "leather ggx 0.1@150",
        surface: Surface::Sandpaper,
        feature_scale: 0.6,
        albedo_rgb: Some(TAN),
        highlight: Some(Highlight {
            shape: Shape::Ggx,
            gloss: 0.1,
            shininess: 150.0,
        }),
    },
    Case {
        name: "jacquard ggx 0.2@60",
        surface: Surface::Jacquard,
        feature_scale: 1.0,
        albedo_rgb: None,
        highlight: Some(Highlight {
            shape: Shape::Ggx,
            gloss: 0.2,
            shininess: 60.0,
        }),
    },
    Case {
        name: "fdm blinn-phong 0.2@60",
        surface: Surface::FdmLayers,
        feature_scale: 1.0,
        albedo_rgb: Some(GREY),
        highlight: Some(Highlight {
            shape: Shape::BlinnPhong,
            gloss: 0.2,
            shininess: 60.0,
        }),
    },
];

/// Azimuth (degrees counter-clockwise from +x) and elevation (degrees above the sample plane)
/// of the held-out LEDs, 22 mm from the field's centre: none at an azimuth or elevation of
/// either ring of [`super::elevations`].
pub const HELD_OUT_DEG: [(f64, f64); 7] = [
    (120.0, 86.0),
    (20.0, 80.0),
    (70.0, 70.0),
    (160.0, 55.0),
    (200.0, 75.0),
    (250.0, 48.0),
    (305.0, 35.0),
];

/// Distance of the held-out LEDs from the field's centre, mm.
pub const HELD_OUT_DISTANCE_MM: f64 = 22.0;

/// The held-out LEDs ([`HELD_OUT_DEG`]) as point lights of nominal intensity.
pub fn held_out_lights() -> LightModel {
    let positions_mm: Vec<Vector3<f64>> = HELD_OUT_DEG
        .iter()
        .map(|&(azimuth, elevation)| {
            let (a, e) = (azimuth.to_radians(), elevation.to_radians());
            HELD_OUT_DISTANCE_MM * Vector3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin())
        })
        .collect();
    LightModel::Points {
        intensities: vec![1.0; positions_mm.len()],
        positions_mm,
    }
}

/// One case under one device.
#[derive(Debug, Clone, PartialEq)]
pub struct Relighting {
    /// The case's name.
    pub case: &'static str,
    /// The capture's lights.
    pub device: Device,
    /// Number of LEDs of the capture.
    pub lights: usize,
    /// The noise of the captures and held-out images.
    pub noise_sigma: f32,
    /// RMS of the measured material's renders against the held-out images, linear units.
    pub material_rmse: f64,
    /// The same for the Lambertian-only material of the scan.
    pub lambertian_rmse: f64,
    /// RMS of the measured material's renders against the noiseless held-out renders.
    pub material_rmse_noiseless: f64,
    /// The same for the Lambertian-only material.
    pub lambertian_rmse_noiseless: f64,
    /// RMS of the truth (its normals, albedo and lobe) rendered by the project's renderer
    /// against the held-out images: what noise, quantisation and the renderer's differences from
    /// the simulator's leave with a perfect measurement — the floor of `material_rmse`.
    pub reference_rmse: f64,
    /// RMS of the measured albedo and maps on the truth's normals against the held-out images:
    /// the fit's error without the solver's normal errors.
    pub true_normals_rmse: f64,
    /// The truth's lobe (GGX, or the Walter-equivalent of a Blinn–Phong one), if any.
    pub truth: Option<Lobe>,
    /// Whether the truth's lobe is GGX (its roughness exact).
    pub truth_is_ggx: bool,
    /// The truth's mean grey albedo `Ȳ`.
    pub mean_grey_albedo: f64,
    /// Median roughness of the maps over the field.
    pub roughness_median: f64,
    /// Mean peak weight `F₀/(4α²)` of the maps over the field, relative to `Ȳ`.
    pub peak_weight_mean: f64,
    /// Median of the same.
    pub peak_weight_median: f64,
    /// Share of the field's pixels whose lobe is their own.
    pub confident_share: f64,
    /// Where the others' lobe came from.
    pub material: MaterialLobe,
    /// Solve time, ms.
    pub solve_ms: f64,
    /// Reflectance fit time, ms.
    pub fit_ms: f64,
}

impl Relighting {
    /// The measured material's RMSE in units of the noise.
    pub fn material_ratio(&self) -> f64 {
        self.material_rmse / self.noise_sigma as f64
    }

    /// The Lambertian-only material's RMSE in units of the noise.
    pub fn lambertian_ratio(&self) -> f64 {
        self.lambertian_rmse / self.noise_sigma as f64
    }

    /// The truth's own RMSE through the project's renderer, in units of the noise.
    pub fn reference_ratio(&self) -> f64 {
        self.reference_rmse / self.noise_sigma as f64
    }

    /// The measured maps' RMSE on the truth's normals, in units of the noise.
    pub fn true_normals_ratio(&self) -> f64 {
        self.true_normals_rmse / self.noise_sigma as f64
    }

    /// `|r − r_true| / r_true` of the median roughness; `None` without a true lobe.
    pub fn roughness_error(&self) -> Option<f64> {
        self.truth.map(|lobe| {
            let truth = lobe.roughness as f64;
            (self.roughness_median - truth).abs() / truth
        })
    }
}

/// The capture of `case` under `device` at `size` (module doc).
pub fn spec(case: &Case, device: Device, size: (usize, usize)) -> Result<CaptureSpec> {
    let mut spec = CaptureSpec {
        surface: case.surface,
        surface_seed: 5,
        feature_scale: case.feature_scale,
        width: size.0,
        height: size.1,
        lights: device.lights(),
        render: RenderOptions {
            cast_shadows: true,
            noise_sigma: NOISE_SIGMA,
            seed: 11,
            ..RenderOptions::default()
        },
        encoding: Encoding::Srgb,
        albedo_rgb: case.albedo_rgb,
        ..CaptureSpec::default()
    };
    if let Some(highlight) = case.highlight {
        let truth = spec.sample()?;
        let weight = highlight.gloss * mean_grey(&truth) as f32;
        add_highlight(&mut spec, highlight.shape, weight, highlight.shininess);
    }
    Ok(spec)
}

fn mean_grey(texture: &Texture) -> f64 {
    let albedo = texture.albedo().as_slice();
    albedo.iter().map(|a| luminance(*a) as f64).sum::<f64>() / albedo.len() as f64
}

/// Renders, solves with `solver`, fits and relights `case` under `device` at `size`.
pub fn measure(
    case: &Case,
    device: Device,
    size: (usize, usize),
    solver: Solver,
) -> Result<Relighting> {
    let spec = spec(case, device, size)?;
    let (capture, truth) = render_capture(&spec)?;
    measure_capture(
        case.name,
        case.highlight,
        device,
        &spec,
        &capture,
        &truth,
        solver,
    )
}

/// The relighting check of any height field — another instrument's topography, say — as the
/// relief of a material of linear RGB albedo `albedo_rgb` with the highlight `highlight`,
/// captured under `device` (noise, quantisation and shadows as [`spec`]'s): its heights are
/// scaled by `pixel_size_mm / height.pixel_size_mm`, so that the slopes, what shading sees,
/// are the file's at the scanner's pixel size; the plane of least squares is removed first.
/// `height` must have square pixels and every point measured (fill it first:
/// [`Texture::filled`]); errors name `height`.
pub fn measure_height_field(
    name: &'static str,
    height: &HeightField,
    albedo_rgb: [f32; 3],
    highlight: Option<Highlight>,
    device: Device,
    solver: Solver,
) -> Result<Relighting> {
    height.require_square(name, "the relighting check")?;
    height.require_measured(name, "the relighting check")?;
    let (width, rows) = (height.heights_mm.width(), height.heights_mm.height());
    let case = Case {
        name,
        surface: Surface::Twill,
        feature_scale: 1.0,
        albedo_rgb: None,
        highlight: None,
    };
    let mut spec = spec(&case, device, (width, rows))?;
    let scale = (spec.pixel_size_mm / height.pixel_size_mm) as f32;
    let mut relief = height.clone();
    relief.remove_plane();
    let relief = HeightField::square(relief.heights_mm.map(|&z| z * scale), spec.pixel_size_mm);
    let normals = relief.normals(Edges::OneSided);
    let truth = Texture::new(
        relief,
        normals,
        Grid::filled(width, rows, albedo_rgb),
        Provenance::new("relighting"),
    )?;
    if let Some(highlight) = highlight {
        let weight = highlight.gloss * mean_grey(&truth) as f32;
        add_highlight(&mut spec, highlight.shape, weight, highlight.shininess);
    }
    let capture = render_capture_of(&spec, &truth)?;
    measure_capture(name, highlight, device, &spec, &capture, &truth, solver)
}

/// Puts the highlight of peak `weight` into `spec`'s rendering.
fn add_highlight(spec: &mut CaptureSpec, shape: Shape, weight: f32, shininess: f32) {
    match shape {
        Shape::Ggx => {
            spec.render.microfacet = Some(Microfacet::equivalent_to_blinn_phong(weight, shininess))
        }
        Shape::BlinnPhong => {
            spec.render.specular = Some(Specular {
                strength: weight,
                shininess,
            })
        }
    }
}

/// Solves with `solver`, fits and relights `capture` of `truth`, rendered with `spec`.
fn measure_capture(
    name: &'static str,
    highlight: Option<Highlight>,
    device: Device,
    spec: &CaptureSpec,
    capture: &crate::capture::Capture,
    truth: &Texture,
    solver: Solver,
) -> Result<Relighting> {
    let size = (capture.width(), capture.height());
    let started = Instant::now();
    let solution = solve(capture, solver, None)?;
    let solve_ms = started.elapsed().as_secs_f64() * 1e3;
    let started = Instant::now();
    let fitted = reflectance::fit(capture, &solution)?;
    let fit_ms = started.elapsed().as_secs_f64() * 1e3;
    let pixel_size_mm = capture.manifest().pixel_size_mm;
    let height = HeightField::square(
        integrate(&solution.normals, pixel_size_mm, Integration::Poisson),
        pixel_size_mm,
    );
    let lambertian = Texture::new(
        height.clone(),
        solution.normals.clone(),
        solution.albedo.clone(),
        Provenance::new("relighting"),
    )?;
    let maps = fitted.reflectance.clone();
    let material = Texture::new(
        height,
        solution.normals.clone(),
        fitted.albedo.clone(),
        Provenance::new("relighting"),
    )?
    .with_reflectance(Some(maps.clone()))?;

    let held = held_out_lights();
    let held_options = RenderOptions {
        cast_shadows: false,
        seed: 101,
        ..spec.render
    };
    let noiseless = render(
        truth,
        &held,
        &RenderOptions {
            noise_sigma: 0.0,
            ..held_options
        },
    );
    let images: Vec<Grid<[f32; 3]>> = render(truth, &held, &held_options)
        .into_iter()
        .map(|image| {
            image.map(|p| {
                p.map(|v| {
                    spec.encoding
                        .decode(spec.encoding.encode_u8(v) as f32 / 255.0)
                })
            })
        })
        .collect();
    let relit = reflectance::render(&material, &held);
    let flat = reflectance::render(&lambertian, &held);
    let ygrey = mean_grey(truth);
    let truth_lobe = highlight.map(|h| {
        let weight = h.gloss * ygrey as f32;
        Lobe::from_blinn_phong(weight, h.shininess)
    });
    let reference = truth.clone().with_reflectance(
        truth_lobe
            .map(|lobe| Reflectance::uniform(size, lobe.f0, lobe.roughness))
            .transpose()?,
    )?;
    let on_true_normals = Texture::new(
        truth.height_field().clone(),
        truth.normals().clone(),
        fitted.albedo.clone(),
        Provenance::new("relighting"),
    )?
    .with_reflectance(Some(maps.clone()))?;
    let reference = reflectance::render(&reference, &held);
    let on_true_normals = reflectance::render(&on_true_normals, &held);
    let (width, height) = size;
    let interior: Vec<usize> = (0..width * height)
        .filter(|i| {
            let (col, row) = (i % width, i / width);
            (BORDER_PX..width.saturating_sub(BORDER_PX)).contains(&col)
                && (BORDER_PX..height.saturating_sub(BORDER_PX)).contains(&row)
        })
        .collect();
    let rmse = |a: &[Grid<[f32; 3]>], b: &[Grid<[f32; 3]>]| {
        let mut sum = 0f64;
        for (x, y) in a.iter().zip(b) {
            for &i in &interior {
                let (p, q) = (x.as_slice()[i], y.as_slice()[i]);
                sum += (0..3)
                    .map(|c| (p[c] as f64 - q[c] as f64).powi(2))
                    .sum::<f64>();
            }
        }
        (sum / (3 * interior.len() * a.len()).max(1) as f64).sqrt()
    };
    let mut roughness: Vec<f64> = interior
        .iter()
        .map(|&i| maps.roughness().as_slice()[i] as f64)
        .collect();
    let mut weights: Vec<f64> = interior
        .iter()
        .map(|&i| {
            Lobe {
                f0: maps.specular().as_slice()[i],
                roughness: maps.roughness().as_slice()[i],
            }
            .peak_weight() as f64
                / ygrey
        })
        .collect();
    let confident = maps.confidence().map_or(0, |c| {
        interior
            .iter()
            .filter(|&&i| c.as_slice()[i] >= reflectance::fit::CONFIDENT)
            .count()
    });
    let weight_mean = weights.iter().sum::<f64>() / weights.len().max(1) as f64;
    Ok(Relighting {
        case: name,
        device,
        lights: capture.manifest().lights.len(),
        noise_sigma: NOISE_SIGMA,
        material_rmse: rmse(&relit, &images),
        lambertian_rmse: rmse(&flat, &images),
        material_rmse_noiseless: rmse(&relit, &noiseless),
        lambertian_rmse_noiseless: rmse(&flat, &noiseless),
        reference_rmse: rmse(&reference, &images),
        true_normals_rmse: rmse(&on_true_normals, &images),
        truth: truth_lobe,
        truth_is_ggx: highlight.is_some_and(|h| h.shape == Shape::Ggx),
        mean_grey_albedo: ygrey,
        roughness_median: crate::stats::median(&mut roughness),
        peak_weight_mean: weight_mean,
        peak_weight_median: crate::stats::median(&mut weights),
        confident_share: confident as f64 / interior.len().max(1) as f64,
        material: fitted.summary.material,
        solve_ms,
        fit_ms,
    })
}
