//! What a solve returns ([`Solution`]) and the confidence of a pixel's normal
//! ([`confidence`]), which the weighted integrators use.

use crate::grid::Grid;

use super::block::MIN_SCALED_NORMAL;
use super::offset::ShadingOffset;
use super::shared_lobe::SharedLobe;

/// Per-pixel result of a photometric-stereo solve.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Unit normals in the frame of [`crate::lights`].
    pub normals: Grid<[f32; 3]>,
    /// Linear RGB albedo, relative to unit irradiance.
    pub albedo: Grid<[f32; 3]>,
    /// RMS fit residual of the luminance over the kept observations, linear units.
    pub residual: Grid<f32>,
    /// Number of observations (lights) the fit kept; 0 outside the mask.
    pub kept: Grid<u16>,
    /// Trust in the normal, 0..=1 ([`confidence`]); 0 outside the mask.
    pub confidence: Grid<f32>,
    /// Which model solved each pixel ([`PixelModel`] codes); the solver's own outside the mask.
    pub model: Grid<u8>,
    /// The Blinn–Phong lobe solver found shared by the near-grey pixels, if any.
    pub shared_lobe: Option<SharedLobe>,
    /// The shading offset the Lambertian fits used ([`super::offset`]), if the lights identified one.
    pub shading_offset: Option<ShadingOffset>,
}

/// Relative RMS residual (residual over grey albedo) at which [`confidence`] halves.
pub const CONFIDENCE_RESIDUAL: f32 = 0.05;

/// The confidence of a pixel's normal from its fit: `redundancy · 1/(1 + (e/0.05)²)` with `e`
/// the RMS residual of the kept observations relative to the grey albedo and
/// `redundancy = min(1, (kept − 3)/3)` — a fit of 3 observations is exact whatever the data, so
/// it proves nothing; 3 spare observations make the residual a fair check.
pub fn confidence(kept: f32, rms_residual: f32, grey_albedo: f32) -> f32 {
    let redundancy = ((kept - 3.0) / 3.0).clamp(0.0, 1.0);
    let relative = if grey_albedo > MIN_SCALED_NORMAL {
        rms_residual / (CONFIDENCE_RESIDUAL * grey_albedo)
    } else {
        f32::INFINITY
    };
    redundancy / (1.0 + relative * relative)
}
