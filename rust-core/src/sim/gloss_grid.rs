//! The real-materials grid: test surfaces — analytic micro-textures and measured instrument
//! topographies — × a highlight (Blinn–Phong, or the independent GGX microfacet lobe of
//! [`super::microfacet`]) × its strength × its width × a grey or a coloured albedo, each rendered
//! as a capture of the 8-LED near-field ring (8-bit sRGB, noise σ [`NOISE_SIGMA`], cast shadows),
//! reconstructed, and measured against its truth ([`measure`]).
//!
//! **Measured topographies** ([`TestSurface::topography`]): an instrument's height map is
//! levelled (its least-squares plane removed), its non-measured points filled from the nearest
//! measured one, and *enlarged* to the scanner's pixel: every length, heights included, is
//! multiplied by `pixel / instrument spacing`, so each instrument sample becomes one scanner
//! pixel and every slope is kept. The truth normals are the central-difference normals of the
//! enlarged heights ([`crate::heightfield::HeightField::normals`]); the albedo is uniform.
//!
//! **Highlight strength.** `gloss` is the lobe's peak relative to the material's mean grey
//! (Rec. 709) albedo — "0.1 of the albedo" — for both lobes (for GGX the peak at normal
//! incidence, [`super::microfacet::Microfacet::weight`]); widths are Blinn–Phong exponents, GGX
//! taking the `α` of about the same width ([`super::microfacet::Microfacet::equivalent_to_blinn_phong`]).
//!
//! **Measures** ([`Measurement`]): the mean normal error over the field without a
//! [`BORDER_PX`]-pixel border; the height RMSE after each field's plane is removed, relative to
//! the true RMS after the same removal; and Sq and Sdq of the reconstruction against the truth's,
//! both analysed with the ISO 25178-3 nesting indexes of the field (`analyze --iso-nesting`).

use std::path::Path;

use crate::analysis::{analyze_height, AnalysisOptions};
use crate::capture::{Capture, Frame, Samples};
use crate::color::{luminance, Encoding};
use crate::error::{Error, Result};
use crate::formats::maps::BitDepth;
use crate::grid::Grid;
use crate::heightfield::{mean_angle_deg, Edges, HeightField};
use crate::pipeline::{reconstruct, ReconstructOptions};
use crate::progress::NoProgress;
use crate::sim::capture_folder::CaptureSpec;
use crate::sim::microfacet::Microfacet;
use crate::sim::render::{render, RenderOptions, Specular};
use crate::sim::surfaces::{sample_analytic, AnalyticSurface, Surface};
use crate::solve::Solver;
use crate::texture::{Provenance, Texture};

/// Pixels left out along each side when normals are compared.
pub const BORDER_PX: usize = 2;
/// Sensor noise of the grid's captures, linear units.
pub const NOISE_SIGMA: f32 = 0.003;
/// The scanner's pixel, mm.
pub const PIXEL_MM: f64 = 0.0148;
/// Highlight strengths of the grid, relative to the mean grey albedo.
pub const GLOSSES: [f32; 5] = [0.0, 0.05, 0.1, 0.2, 0.3];
/// Lobe widths of the grid, as Blinn–Phong exponents.
pub const SHININESS: [f32; 3] = [30.0, 60.0, 150.0];
/// The grey albedo (linear RGB).
pub const GREY: [f64; 3] = [0.40, 0.40, 0.40];
/// The coloured albedo (linear RGB): a tan leather.
pub const COLOURED: [f64; 3] = [0.42, 0.22, 0.10];

/// The shape of a highlight.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lobe {
    /// Blinn–Phong, the model the solvers fit.
    BlinnPhong,
    /// GGX with Schlick's Fresnel and Smith masking ([`super::microfacet`]).
    Microfacet,
}

impl Lobe {
    /// Both lobes.
    pub const ALL: [Lobe; 2] = [Lobe::BlinnPhong, Lobe::Microfacet];

    /// The name in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Lobe::BlinnPhong => "blinn-phong",
            Lobe::Microfacet => "ggx",
        }
    }
}

/// A highlight of the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Highlight {
    /// Its shape.
    pub lobe: Lobe,
    /// Peak relative to the mean grey albedo (0: matte).
    pub gloss: f32,
    /// Width as a Blinn–Phong exponent.
    pub shininess: f32,
}

impl Highlight {
    /// No highlight.
    pub const MATTE: Highlight = Highlight {
        lobe: Lobe::BlinnPhong,
        gloss: 0.0,
        shininess: 60.0,
    };

    /// Every highlight of the grid: matte once, then each lobe × gloss × width.
    pub fn all() -> Vec<Highlight> {
        let mut all = vec![Highlight::MATTE];
        for lobe in Lobe::ALL {
            for &gloss in GLOSSES.iter().filter(|&&g| g > 0.0) {
                for shininess in SHININESS {
                    all.push(Highlight {
                        lobe,
                        gloss,
                        shininess,
                    });
                }
            }
        }
        all
    }

    /// `lobe/gloss@shininess`, or `matte`.
    pub fn name(&self) -> String {
        if self.gloss == 0.0 {
            "matte".into()
        } else {
            format!("{}/{}@{}", self.lobe.as_str(), self.gloss, self.shininess)
        }
    }

    /// The render options of a capture of a material of mean grey albedo `grey`.
    pub fn render_options(&self, grey: f32, seed: u64) -> RenderOptions {
        let weight = self.gloss * grey;
        let (specular, microfacet) = match (self.gloss > 0.0, self.lobe) {
            (false, _) => (None, None),
            (true, Lobe::BlinnPhong) => (
                Some(Specular {
                    strength: weight,
                    shininess: self.shininess,
                }),
                None,
            ),
            (true, Lobe::Microfacet) => (
                None,
                Some(Microfacet::equivalent_to_blinn_phong(
                    weight,
                    self.shininess,
                )),
            ),
        };
        RenderOptions {
            cast_shadows: true,
            specular,
            microfacet,
            noise_sigma: NOISE_SIGMA,
            seed,
            ..RenderOptions::default()
        }
    }
}

/// A surface of the grid: its name and true heights (mm) at the scanner's pixel.
#[derive(Debug, Clone)]
pub struct TestSurface {
    /// The name in reports.
    pub name: String,
    /// Analytic surfaces carry their exact normals and albedo pattern.
    analytic: Option<AnalyticSurface>,
    /// Measured ones their enlarged heights.
    heights: Option<HeightField>,
}

impl TestSurface {
    /// An analytic micro-texture (instance `seed`).
    pub fn analytic(surface: Surface, seed: u64) -> TestSurface {
        TestSurface {
            name: surface.as_str().to_string(),
            analytic: Some(AnalyticSurface::new(surface, seed)),
            heights: None,
        }
    }

    /// A measured topography (module doc): `heights_m` in metres, row 0 the top, NaN where not
    /// measured, sampled every `spacing_m` along both axes (resample non-square pixels first);
    /// at most `max_size` pixels are kept, from the top-left corner.
    pub fn topography(
        name: &str,
        heights_m: &Grid<f64>,
        spacing_m: f64,
        max_size: (usize, usize),
    ) -> Result<TestSurface> {
        if !(spacing_m > 0.0 && spacing_m.is_finite()) {
            return Err(Error::parameter(
                "spacing_m",
                format!("{spacing_m}: expected a positive number of metres"),
            ));
        }
        let (width, height) = (
            heights_m.width().min(max_size.0),
            heights_m.height().min(max_size.1),
        );
        if width < 8 || height < 8 {
            return Err(Error::parameter(
                "heights_m",
                format!("{width}×{height}: a test surface needs at least 8×8 samples"),
            ));
        }
        let filled = fill_nearest(heights_m)?;
        let scale = PIXEL_MM / (spacing_m * 1e3);
        let enlarged: Vec<f64> = (0..height)
            .flat_map(|row| (0..width).map(move |col| (row, col)))
            .map(|(row, col)| *filled.get(col, row) * 1e3 * scale)
            .collect();
        let mut field = HeightField::square(
            Grid::from_vec(width, height, enlarged.iter().map(|&v| v as f32).collect())
                .expect("one height per pixel"),
            PIXEL_MM,
        );
        field.remove_plane();
        Ok(TestSurface {
            name: name.to_string(),
            analytic: None,
            heights: Some(field),
        })
    }

    /// The truth at `size` pixels (analytic surfaces; a topography has its own size) in
    /// `albedo` (linear RGB: an analytic surface's pattern recoloured to it, a topography
    /// uniform).
    pub fn truth(&self, size: (usize, usize), albedo: [f64; 3]) -> Result<Texture> {
        let provenance = Provenance::new("gloss-grid");
        if let Some(analytic) = &self.analytic {
            let sample = sample_analytic(analytic, size, PIXEL_MM, provenance.clone())?;
            let grey = |c: &[f32; 3]| luminance(*c) as f64;
            let mean = sample.albedo().as_slice().iter().map(grey).sum::<f64>()
                / sample.albedo().as_slice().len().max(1) as f64;
            let recoloured = sample
                .albedo()
                .map(|c| albedo.map(|a| (a * grey(c) / mean.max(1e-9)) as f32));
            return Texture::new(
                sample.height_field().clone(),
                sample.normals().clone(),
                recoloured,
                provenance,
            );
        }
        let field = self.heights.clone().expect("a test surface has heights");
        let normals = field.normals(Edges::OneSided);
        let (w, h) = (field.width(), field.height());
        let albedo = Grid::filled(w, h, albedo.map(|c| c as f32));
        Texture::new(field, normals, albedo, provenance)
    }
}

/// `heights` with every NaN replaced by the nearest finite sample (by a two-pass chamfer
/// distance transform with 3-4 weights); an error if none is finite.
fn fill_nearest(heights: &Grid<f64>) -> Result<Grid<f64>> {
    let (w, h) = (heights.width(), heights.height());
    let mut distance = vec![u32::MAX; w * h];
    let mut source = vec![usize::MAX; w * h];
    for (i, v) in heights.as_slice().iter().enumerate() {
        if v.is_finite() {
            distance[i] = 0;
            source[i] = i;
        }
    }
    if source.iter().all(|&s| s == usize::MAX) {
        return Err(Error::parameter(
            "heights_m",
            "has no measured (finite) point".to_string(),
        ));
    }
    let mut relax = |i: usize, j: usize, step: u32| {
        if distance[j] != u32::MAX && distance[j] + step < distance[i] {
            distance[i] = distance[j] + step;
            source[i] = source[j];
        }
    };
    for row in 0..h {
        for col in 0..w {
            let i = row * w + col;
            if col > 0 {
                relax(i, i - 1, 3);
            }
            if row > 0 {
                relax(i, i - w, 3);
                if col > 0 {
                    relax(i, i - w - 1, 4);
                }
                if col + 1 < w {
                    relax(i, i - w + 1, 4);
                }
            }
        }
    }
    for row in (0..h).rev() {
        for col in (0..w).rev() {
            let i = row * w + col;
            if col + 1 < w {
                relax(i, i + 1, 3);
            }
            if row + 1 < h {
                relax(i, i + w, 3);
                if col + 1 < w {
                    relax(i, i + w + 1, 4);
                }
                if col > 0 {
                    relax(i, i + w - 1, 4);
                }
            }
        }
    }
    let data = heights.as_slice();
    Ok(Grid::from_fn(w, h, |col, row| data[source[row * w + col]]))
}

/// The mean grey (Rec. 709) albedo of `truth`.
pub fn mean_grey(truth: &Texture) -> f32 {
    let albedo = truth.albedo().as_slice();
    (albedo.iter().map(|c| luminance(*c) as f64).sum::<f64>() / albedo.len().max(1) as f64) as f32
}

/// Renders `truth` with `highlight` as a capture of the default ring (8 LEDs, radius 10.25 mm
/// at 20 mm), quantised to 8-bit sRGB as its files would be.
pub fn render_capture(truth: &Texture, highlight: &Highlight, seed: u64) -> Result<Capture> {
    render_capture_with(truth, highlight.render_options(mean_grey(truth), seed))
}

/// [`render_capture`] with any render options.
pub fn render_capture_with(truth: &Texture, options: RenderOptions) -> Result<Capture> {
    let (width, height) = truth.size();
    let spec = CaptureSpec {
        width,
        height,
        pixel_size_mm: truth.pixel_size_mm(),
        render: options,
        encoding: Encoding::Srgb,
        bit_depth: BitDepth::Eight,
        ..CaptureSpec::default()
    };
    let images = render(truth, &spec.lights, &spec.render);
    let frames = images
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
                    .map(|&v| spec.encoding.encode_u8(v))
                    .collect(),
            ),
        })
        .collect();
    Capture::new(spec.manifest(Path::new("rendered"))?, frames, None)
}

/// One reconstruction of one case, against its truth (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// The solver that ran.
    pub solver: Solver,
    /// Mean normal error, degrees.
    pub normal_error_deg: f64,
    /// Height RMSE after plane removal over the true RMS after the same removal.
    pub height_error: f64,
    /// Sq of the reconstruction over the truth's, after the ISO nesting filters.
    pub sq_ratio: f64,
    /// Sdq of the reconstruction over the truth's, after the same filters.
    pub sdq_ratio: f64,
    /// The solve stage's wall time, ms.
    pub solve_ms: f64,
}

/// Reconstructs `capture` with each of `solvers` (the other options at their defaults) and
/// measures the result against `truth`.
pub fn measure(capture: &Capture, truth: &Texture, solvers: &[Solver]) -> Result<Vec<Measurement>> {
    let (width, height) = truth.size();
    let inside = Grid::from_fn(width, height, |col, row| {
        (BORDER_PX..width.saturating_sub(BORDER_PX)).contains(&col)
            && (BORDER_PX..height.saturating_sub(BORDER_PX)).contains(&row)
    });
    let nesting = AnalysisOptions {
        iso_nesting: true,
        ..AnalysisOptions::default()
    };
    let truth_parameters = analyze_height(truth.height_field(), &nesting)?.parameters;
    let mut true_height = truth.height_field().clone();
    true_height.remove_plane();
    solvers
        .iter()
        .map(|&solver| {
            let options = ReconstructOptions {
                solver,
                ..ReconstructOptions::default()
            };
            let result = reconstruct(capture, &options, &mut NoProgress)?;
            let mut heights = result.texture.height_field().clone();
            let parameters = analyze_height(&heights, &nesting)?.parameters;
            heights.remove_plane();
            let squared: f64 = heights
                .heights_mm
                .as_slice()
                .iter()
                .zip(true_height.heights_mm.as_slice())
                .map(|(a, b)| (*a as f64 - *b as f64).powi(2))
                .sum();
            let rmse = (squared / (width * height).max(1) as f64).sqrt();
            Ok(Measurement {
                solver,
                normal_error_deg: mean_angle_deg(
                    result.texture.normals(),
                    truth.normals(),
                    Some(&inside),
                ),
                height_error: rmse / true_height.rms_mm().max(1e-12),
                sq_ratio: parameters.height.sq_um / truth_parameters.height.sq_um.max(1e-12),
                sdq_ratio: parameters.hybrid.sdq / truth_parameters.hybrid.sdq.max(1e-12),
                solve_ms: result.timings.get("solve"),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_measured_points_take_a_nearest_measured_value() {
        // Random holes in a 23 × 17 grid of distinct values; the filled value must come from a
        // measured point at the least 3-4 chamfer distance (3 per straight, 4 per diagonal
        // step), found here by brute force.
        let (w, h) = (23, 17);
        let mut rng = crate::rng::Rng::new(3);
        let heights = Grid::from_fn(w, h, |c, r| {
            if rng.uniform(0.0, 1.0) < 0.7 {
                f64::NAN
            } else {
                (r * w + c) as f64
            }
        });
        let filled = fill_nearest(&heights).unwrap();
        let measured: Vec<(usize, usize)> = (0..h)
            .flat_map(|r| (0..w).map(move |c| (c, r)))
            .filter(|&(c, r)| heights.get(c, r).is_finite())
            .collect();
        let chamfer = |(a, b): (usize, usize), (c, d): (usize, usize)| {
            let (dx, dy) = (a.abs_diff(c), b.abs_diff(d));
            3 * dx.max(dy) + dx.min(dy)
        };
        for r in 0..h {
            for c in 0..w {
                let value = *filled.get(c, r);
                let nearest = measured.iter().map(|&p| chamfer(p, (c, r))).min().unwrap();
                let source = ((value as usize) % w, (value as usize) / w);
                assert!(heights.get(source.0, source.1).is_finite());
                assert_eq!(chamfer(source, (c, r)), nearest, "pixel ({c}, {r})");
            }
        }
        assert!(fill_nearest(&Grid::filled(3, 3, f64::NAN)).is_err());
    }

    #[test]
    fn a_topography_is_enlarged_with_its_slopes_kept() {
        // A tilt of 0.3 and a bump at the field's centre (so the fitted plane is the tilt
        // alone), sampled every 2 µm: after enlargement to the scanner's pixel every height is
        // scaled by 14.8/2 and the tilt is gone.
        let (w, h) = (41, 31);
        let spacing = 2e-6;
        let bump = |c: usize, r: usize| {
            let (dx, dy) = (c as f64 - 20.0, r as f64 - 15.0);
            1e-6 * (-(dx * dx + dy * dy) / 30.0).exp()
        };
        let heights = Grid::from_fn(w, h, |c, r| 0.3 * spacing * c as f64 + bump(c, r));
        let surface = TestSurface::topography("t", &heights, spacing, (w, h)).unwrap();
        let field = surface.heights.as_ref().unwrap();
        let scale = PIXEL_MM / (spacing * 1e3);
        let (_, bx, by) = field.fit_plane();
        assert!(bx.abs() < 1e-6 && by.abs() < 1e-6);
        // The bump's peak over its far field, enlarged.
        let rise = (field.heights_mm.get(20, 15) - field.heights_mm.get(2, 28)) as f64;
        let expected = (bump(20, 15) - bump(2, 28)) * 1e3 * scale;
        assert!(
            (rise - expected).abs() < 1e-3 * expected,
            "{rise} vs {expected}"
        );
    }
}
