//! Calibrated Lambertian photometric stereo by least squares (Woodham 1980, "Photometric method
//! for determining surface orientation from multiple images", Opt. Eng. 19(1)).
//!
//! Per pixel, the K linear luminances `I_k` are modelled as `I_k = s_kᵀ g` with `g = ρ n` and
//! `s_k` the irradiance vector of light k there ([`crate::lights`]). The least-squares `g`
//! minimises `Σ_k (I_k − s_kᵀ g)²`:
//! - distant lights: `g = L⁺ I` with the `3 × K` pseudo-inverse `L⁺ = (LᵀL)⁻¹Lᵀ`, computed once;
//! - near-field LEDs: `s_k` varies per pixel, so the 3 × 3 normal equations `(Σ s sᵀ) g = Σ s I`
//!   are solved per pixel (the light set is checked for conditioning when the capture is built).
//!
//! Then `n = g/|g|` and the grey albedo is `|g|`. The RGB albedo is the per-channel least-squares
//! scale of the Lambertian shading `σ_k = max(0, s_k·n)`: `ρ_c = Σ I_kc σ_k / Σ σ_k²`. The
//! residual is the RMS over lights of `I_k − s_kᵀ g`, in linear intensity units. A pixel with
//! `|g| ≈ 0` (black, or unlit) gets `n = (0, 0, 1)`, albedo 0.
//!
//! The near-field model evaluates the LEDs at the sample plane z = 0: a surface whose mean lies
//! δ above the calibrated plane sees its normals tilted radially in proportion to δ (≈ 0.07° at
//! the corners of a 9.6 mm field for δ = 0.03 mm with the 20 mm ring), which integrates to a dome.
//!
//! The other solvers (listed by [`Solver::all`], named in options and reports) build on this
//! fit: `robust` fits each pixel to the observations it keeps after rejecting shadows and
//! highlights (iteratively reweighted least squares with inlier selection); `dichromatic`
//! solves coloured pixels on the diffuse part of their colour (SUV space, Mallick et al. 2005)
//! and near-grey ones robustly; `auto` solves the near-grey ones with a Blinn–Phong lobe
//! instead, of their own or shared by the capture, and adds the illuminant's colour axis with a
//! lobe to coloured pixels where one is found. Their Lambertian fits take diffuse shading to
//! fall short of the cosine by one offset shared by the capture, estimated from it where the
//! lights identify one ([`ShadingOffset`]). Each solver's file states its method and sources.
//! Every solver reports per pixel how many observations the fit kept, which model solved it
//! ([`PixelModel`]) and a confidence in 0..=1 ([`confidence`]), which the integrator uses as
//! weights.
//!
//! **Structure.** A solver is a `Method` (the seam: its capture-wide estimates, its per-thread
//! work space and its solve of one block of pixels) in a file of its own, registered once; an
//! engine runs every solver alike over the capture's rows, in blocks of a structure-of-arrays
//! work space with the kernels they share (least squares, the robust reweighting, the SUV
//! colour space, the Blinn–Phong lobe fits and the shared lobe's estimate).
//!
//! Arithmetic is f32 in structure-of-arrays rows (one row of pixels per task, lights outermost)
//! so the per-pixel work vectorises; the 3 × 3 systems are solved by the adjugate, which is exact
//! to f32 rounding for the accepted condition numbers (≤ 100, see [`crate::lights`]).

use crate::capture::Capture;
use crate::error::{Error, Result};
use crate::grid::Grid;

use method::Kernel;
use registry::{Registration, DEFAULT, SOLVERS};

mod block;
mod dichromatic;
mod engine;
mod lanes;
mod lighting;
mod method;
mod model;
mod offset;
mod registry;
mod robust;
mod shadows;
mod shared_lobe;
mod solution;
mod solvers;
mod specular;

pub use model::PixelModel;
pub use offset::ShadingOffset;
pub use shared_lobe::SharedLobe;
pub use solution::{confidence, Solution, CONFIDENCE_RESIDUAL};

/// A photometric-stereo solver, by the name options and reports use ([`Solver::named`], or
/// `str::parse`). [`Solver::all`] lists every one, the least-squares baseline first;
/// [`Solver::default`] is the one a reconstruction uses unless told otherwise.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Solver {
    index: usize,
}

impl Solver {
    /// The solver called `name`, if there is one.
    pub fn named(name: &str) -> Option<Solver> {
        SOLVERS
            .iter()
            .position(|r| r.name == name)
            .map(|index| Solver { index })
    }

    /// Every solver, the baseline first.
    pub fn all() -> impl Iterator<Item = Solver> {
        (0..SOLVERS.len()).map(|index| Solver { index })
    }

    /// Least squares over every observation (Woodham 1980): the baseline.
    pub fn least_squares() -> Solver {
        Solver::named("least-squares").expect("least squares is registered")
    }

    /// The name in options and reports.
    pub fn as_str(self) -> &'static str {
        self.registration().name
    }

    /// What it does, in one line.
    pub fn summary(self) -> &'static str {
        self.registration().summary
    }

    fn registration(self) -> &'static Registration {
        &SOLVERS[self.index]
    }

    fn run(self, capture: &Capture, mask: Option<&Grid<bool>>, kernel: Kernel) -> Solution {
        self.registration().method.run(capture, mask, kernel)
    }
}

impl Default for Solver {
    fn default() -> Solver {
        Solver::named(DEFAULT).expect("the default solver is registered")
    }
}

impl std::fmt::Debug for Solver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::fmt::Display for Solver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Solver {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        Solver::named(s).ok_or_else(|| {
            let names: Vec<String> = Solver::all().map(|s| format!("`{s}`")).collect();
            format!("unknown solver `{s}`: expected one of {}", names.join(", "))
        })
    }
}

/// Least-squares (Woodham) solve of every pixel of `capture`.
pub fn least_squares(capture: &Capture) -> Solution {
    Solver::least_squares().run(capture, None, Kernel::Fastest)
}

/// Solves the pixels of `capture` inside `mask` (all pixels if `None`) with `solver`; pixels
/// outside get the normal (0, 0, 1) and zero albedo, residual, kept count and confidence.
pub fn solve(capture: &Capture, solver: Solver, mask: Option<&Grid<bool>>) -> Result<Solution> {
    if let Some(mask) = mask {
        if (mask.width(), mask.height()) != (capture.width(), capture.height()) {
            return Err(Error::parameter(
                "mask",
                format!(
                    "is {}×{} pixels, but the capture is {}×{}",
                    mask.width(),
                    mask.height(),
                    capture.width(),
                    capture.height()
                ),
            ));
        }
    }
    Ok(solver.run(capture, mask, Kernel::Fastest))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::{Frame, Manifest, ManifestFields, Samples};
    use crate::color::Encoding;
    use crate::lights::{LightModel, Ring};
    use crate::sim::{render, sample_surface, RenderOptions, Surface};
    use crate::texture::Texture;

    fn ring_capture(width: usize, height: usize) -> (Capture, Texture) {
        let ring = Ring {
            count: 8,
            radius_mm: 10.25,
            height_mm: 20.0,
            first_azimuth_deg: 22.5,
        };
        let sample = sample_surface(Surface::Sandpaper, width, height, 0.015, 3).unwrap();
        let model = LightModel::Ring(ring);
        let images = render(&sample, &model, &RenderOptions::default());
        let capture = linear_capture(
            model,
            (width, height),
            images
                .iter()
                .map(|image| image.as_slice().iter().flatten().copied().collect())
                .collect(),
            3,
        );
        (capture, sample)
    }

    /// A linear capture at 0.015 mm/px of `frames` (row-major samples of `channels` each,
    /// `size` pixels) under `lights`.
    pub(super) fn linear_capture(
        lights: LightModel,
        (width, height): (usize, usize),
        frames: Vec<Vec<f32>>,
        channels: usize,
    ) -> Capture {
        let fields = ManifestFields {
            pixel_size_mm: 0.015,
            encoding: Encoding::Linear,
            images: (0..frames.len())
                .map(|k| format!("light_{k}.png"))
                .collect(),
            lights,
            dark: None,
            flat_field: None,
        };
        let manifest = Manifest::new(std::path::Path::new("test"), fields).unwrap();
        let frames = frames
            .into_iter()
            .map(|samples| Frame {
                width,
                height,
                channels,
                samples: Samples::F32(samples),
            })
            .collect();
        Capture::new(manifest, frames, None).unwrap()
    }

    #[test]
    fn vector_kernels_agree_bit_for_bit_including_a_ragged_last_block() {
        // 150 columns: two full 64-pixel blocks and a 22-pixel one.
        let (capture, _) = ring_capture(150, 20);
        let (fast, baseline) = (
            Solver::least_squares().run(&capture, None, Kernel::Fastest),
            Solver::least_squares().run(&capture, None, Kernel::Baseline),
        );
        assert_eq!(fast.normals, baseline.normals);
        assert_eq!(fast.albedo, baseline.albedo);
        assert_eq!(fast.residual, baseline.residual);
    }

    #[test]
    fn noise_free_lambertian_ring_images_are_fitted_exactly() {
        let (capture, sample) = ring_capture(150, 20);
        let solution = least_squares(&capture);
        // Rendered at the true height, solved on the plane: the only model error is the relief
        // (±0.05 mm against 20 mm), so normals agree to a few hundredths of a degree.
        let worst = solution
            .normals
            .as_slice()
            .iter()
            .zip(sample.normals().as_slice())
            .map(|(a, b)| {
                (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
                    .min(1.0)
                    .acos()
                    .to_degrees()
            })
            .fold(0f32, f32::max);
        assert!(worst < 0.2, "worst normal error {worst}°");
        for (a, t) in solution
            .albedo
            .as_slice()
            .iter()
            .zip(sample.albedo().as_slice())
        {
            for c in 0..3 {
                assert!((a[c] - t[c]).abs() < 0.01 * t[c] + 1e-4, "{a:?} vs {t:?}");
            }
        }
    }
    #[test]
    fn a_mask_leaves_the_documented_defaults_outside_and_the_same_fit_inside() {
        // An off-centre, ragged region: runs that start and end mid-block, rows without any.
        let (capture, _) = ring_capture(150, 20);
        let mask = Grid::from_fn(150, 20, |col, row| {
            row % 7 != 3 && col > row + 5 && col < 131
        });
        for solver in [Solver::least_squares(), Solver::named("robust").unwrap()] {
            let whole = solve(&capture, solver, None).unwrap();
            let masked = solve(&capture, solver, Some(&mask)).unwrap();
            let default_model = if solver == Solver::least_squares() {
                PixelModel::LeastSquares
            } else {
                PixelModel::Robust
            } as u8;
            for (i, &inside) in mask.as_slice().iter().enumerate() {
                let at = |solution: &Solution| {
                    (
                        solution.normals.as_slice()[i],
                        solution.albedo.as_slice()[i],
                        solution.residual.as_slice()[i],
                        solution.kept.as_slice()[i],
                        solution.confidence.as_slice()[i],
                        solution.model.as_slice()[i],
                    )
                };
                let expected = if inside {
                    at(&whole)
                } else {
                    ([0.0, 0.0, 1.0], [0.0; 3], 0.0, 0, 0.0, default_model)
                };
                assert_eq!(
                    at(&masked),
                    expected,
                    "{solver:?}, pixel {i}, inside {inside}"
                );
            }
        }
    }
}
