//! Dichromatic photometric stereo: highlights removed by colour, in the SUV colour space of
//! Mallick, Zickler, Kriegman & Belhumeur ("Beyond Lambert: reconstructing specular surfaces
//! using color", CVPR 2005).
//!
//! **Model.** Under the dichromatic reflection model (Shafer 1985) a pixel lit by light k is
//! `I_k = ρ·(s_k·n) + σ_k·c` in linear RGB: a diffuse term of the material's colour `ρ` (RGB
//! albedo) and a specular term of the illuminant's colour `c`, with any strength `σ_k ≥ 0` and
//! any lobe shape. Rotate RGB by an orthonormal `R` whose first row is `ĉ = c/|c|`:
//! `(S, U, V)ᵀ = R·I`. Then `U_k = (r_U·ρ)(s_k·n)` and `V_k = (r_V·ρ)(s_k·n)` hold no specular
//! term, so their magnitude
//!
//! `J_k = √(U_k² + V_k²) = |ρ_UV| · max(0, s_k·n)`
//!
//! is Lambertian with albedo `|ρ_UV|` (the part of the colour perpendicular to the
//! illuminant's) and is solved for `n` like luminance: by [`super::robust`], so cast shadows
//! (`J_k ≈ 0` where the diffuse model predicts light) are still rejected. The near-field light
//! model enters only through `s_k`, exactly as in the other solvers.
//!
//! **Illuminant colour.** From the white-card calibration when the capture's flat field carries
//! it ([`crate::capture::flat_field::FlatField::illuminant_rgb`]: the white card's mean linear
//! RGB, which is the LEDs' colour as this camera sees it); otherwise white `(1, 1, 1)`, which is
//! right when the camera's white balance was set (or locked) on the LEDs — the scanner locks it
//! before a scan. A wrong illuminant leaves a fraction of the highlight in `J`.
//!
//! **Where it cannot work: grey albedo.** When `ρ` is nearly parallel to `c`, `|ρ_UV|` vanishes
//! and `J` is sensor noise rectified by the magnitude. Each pixel's chroma is estimated as
//! `χ = Σ_k J_k / Σ_k |I_k|` — the sine of the angle between its colour and the illuminant's
//! (highlights only lower it, dark observations weigh little). Below [`MIN_CHROMA`] the pixel is
//! solved on its luminance instead: by [`super::robust`] (`dichromatic`) or by
//! the specular-lobe fit of [`super::specular`] (`auto`). The threshold: `J`'s
//! signal is `χ` times the luminance's while the noise per channel is the same, so the normal's
//! noise grows by about `1/χ`; at `χ = 0.1` that is 10× — with σ = 0.003 on an albedo of 0.3
//! about 1° — and below it the rectified noise (`√(π/2)·σ` per observation, a bias toward the
//! brighter lights) dominates, while 0.1 keeps leather, wood, coloured plastics and fabrics
//! (χ = 0.2–0.6) on the colour path. The rendered materials of `sim::glossy` (`rust-core/src/sim/glossy.rs`): brown
//! leather `(0.30, 0.15, 0.07)` has χ = 0.48, the near-grey abrasive `(0.30, 0.29, 0.27)` 0.04
//! (under white light, before highlights, which lower the estimate a little); the tests find
//! every leather pixel on the colour path and no abrasive one.
//!
//! **Saturation.** An observation with a channel at or above [`SATURATED`] (linear) has lost
//! its colour to clipping; its `J` is set to 0, so the robust fit rejects it like a shadow.
//!
//! **What `J` leaves out.** `J` is only the part of the colour perpendicular to the
//! illuminant's, so its noise is that of a darker material; [`super::auto`] also fits the
//! illuminant axis `S`, with a specular lobe, where one is found ([`super::specular`]).
//!
//! **Outputs.** For dichromatic pixels the residual (and so the confidence) is that of the fit
//! to `J`, relative to `|ρ_UV|`; the RGB albedo is the least-squares scale of the fitted shading
//! over the kept observations, as for the other solvers, so it still contains the highlight's
//! share of the kept observations. [`super::Solution::model`] states per pixel which model was
//! used ([`super::PixelModel`]).

use super::block::BlockWork;
use super::model::PixelModel;
use super::shadows::{CAST_SHADOW_RATIO, MIN_SHADING};
use super::specular::LobeWork;
use crate::capture::Capture;

/// Chroma `χ` below which a pixel counts as near-grey and is solved on its luminance (see the
/// module doc for the reasoning).
pub(crate) const MIN_CHROMA: f32 = 0.1;

/// Linear value at or above which a channel is taken as clipped.
pub(crate) const SATURATED: f32 = 0.995;

/// The illuminant colour the solve uses for `capture` (linear RGB, unit length): the white-card
/// calibration's when the capture's flat field has one, else white.
pub(crate) fn illuminant_rgb(capture: &Capture) -> [f32; 3] {
    let rgb = capture
        .manifest()
        .flat_field
        .as_ref()
        .and_then(|field| field.illuminant_rgb)
        .unwrap_or([1.0; 3]);
    let norm = rgb.iter().map(|c| c * c).sum::<f64>().sqrt();
    rgb.map(|c| (c / norm) as f32)
}

/// The SUV rotation: rows `S` (the illuminant's unit colour), `U`, `V` (an orthonormal basis of
/// the plane perpendicular to it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SuvBasis {
    /// The illuminant's unit colour.
    pub s: [f32; 3],
    /// First diffuse axis.
    pub u: [f32; 3],
    /// Second diffuse axis, `s × u`.
    pub v: [f32; 3],
}

fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl SuvBasis {
    /// The basis for a positive illuminant colour `illuminant` (any length). `U` is the
    /// direction of red minus green made perpendicular to `S` (never parallel to a positive
    /// colour), `V = S × U`; `J` does not depend on this choice.
    pub(crate) fn new(illuminant: [f32; 3]) -> SuvBasis {
        let norm = dot(illuminant, illuminant).sqrt();
        let s = illuminant.map(|c| c / norm);
        let along = dot([1.0, -1.0, 0.0], s);
        let u = [1.0 - along * s[0], -1.0 - along * s[1], -along * s[2]];
        let u_norm = dot(u, u).sqrt();
        let u = u.map(|c| c / u_norm);
        let v = [
            s[1] * u[2] - s[2] * u[1],
            s[2] * u[0] - s[0] * u[2],
            s[0] * u[1] - s[1] * u[0],
        ];
        SuvBasis { s, u, v }
    }

    /// `(S, U, V)` of a linear RGB value.
    #[inline(always)]
    pub(crate) fn rotate(&self, rgb: [f32; 3]) -> [f32; 3] {
        [dot(self.s, rgb), dot(self.u, rgb), dot(self.v, rgb)]
    }

    /// The specular-free diffuse magnitude `J = √(U² + V²)` of a linear RGB value.
    #[inline(always)]
    #[cfg(test)]
    pub(crate) fn diffuse_magnitude(&self, rgb: [f32; 3]) -> f32 {
        let [_, u, v] = self.rotate(rgb);
        (u * u + v * v).sqrt()
    }
}

/// Per-thread work space of the dichromatic solvers.
pub(crate) struct ColourWork {
    pub(super) basis: SuvBasis,
    /// `J` of every observation of the block (`k * width + col`); after the solve, the
    /// luminances it was swapped with.
    diffuse: Vec<f32>,
    /// Per pixel: `χ`, and the sums it is made of.
    chroma: Vec<f32>,
    magnitude_sum: Vec<f32>,
    /// Per pixel: `χ ≥ MIN_CHROMA`.
    is_coloured: Vec<bool>,
    /// The grey model's `g` and weights, kept while `J` is solved.
    grey_g: [Vec<f32>; 3],
    grey_weights: Vec<f32>,
}

impl ColourWork {
    pub(super) fn new(illuminant: [f32; 3]) -> ColourWork {
        ColourWork {
            basis: SuvBasis::new(illuminant),
            diffuse: Vec::new(),
            chroma: Vec::new(),
            magnitude_sum: Vec::new(),
            is_coloured: Vec::new(),
            grey_g: [(); 3].map(|_| Vec::new()),
            grey_weights: Vec::new(),
        }
    }
}

impl BlockWork {
    /// The dichromatic model on the prepared block: `g`, weights and the model of every pixel
    /// (see the module doc). Near-grey pixels are solved robustly, or with `lobes` by the
    /// specular-lobe fit of [`super::specular`], which then also fits the coloured pixels'
    /// lobes ([`super::auto`]).
    #[inline(always)]
    pub(super) fn solve_dichromatic(
        &mut self,
        colour: &mut ColourWork,
        mut lobes: Option<&mut LobeWork>,
    ) {
        let (w, count) = (self.width, self.count);
        colour.diffuse.resize(count * w, 0.0);
        colour.chroma.clear();
        colour.chroma.resize(w, 0.0);
        colour.magnitude_sum.clear();
        colour.magnitude_sum.resize(w, 0.0);
        let [red, green, blue] = &self.channels;
        for k in 0..count {
            let range = k * w..(k + 1) * w;
            let (r, g, b) = (
                &red[range.clone()],
                &green[range.clone()],
                &blue[range.clone()],
            );
            let diffuse = &mut colour.diffuse[range];
            for col in 0..w {
                let rgb = [r[col], g[col], b[col]];
                let [s, u, v] = colour.basis.rotate(rgb);
                let j = (u * u + v * v).sqrt();
                colour.chroma[col] += j;
                colour.magnitude_sum[col] += (s * s + j * j).sqrt();
                let clipped = rgb[0].max(rgb[1]).max(rgb[2]) >= SATURATED;
                diffuse[col] = if clipped { 0.0 } else { j };
            }
        }
        let mut coloured = 0;
        for col in 0..w {
            let total = colour.magnitude_sum[col];
            colour.chroma[col] = if total > 0.0 {
                colour.chroma[col] / total
            } else {
                0.0
            };
            coloured += usize::from(colour.chroma[col] >= MIN_CHROMA);
        }
        if coloured < w {
            match lobes.as_deref_mut() {
                Some(lobes) => self.solve_specular(lobes, colour.basis.s),
                None => {
                    self.solve_robust();
                    self.models[..w].fill(PixelModel::Robust as u8);
                }
            }
        }
        if coloured > 0 {
            if coloured < w {
                for (saved, g) in colour.grey_g.iter_mut().zip(&self.g) {
                    saved.clear();
                    saved.extend_from_slice(&g[..w]);
                }
                colour.grey_weights.clear();
                colour.grey_weights.extend_from_slice(&self.weights);
            }
            std::mem::swap(&mut self.intensity, &mut colour.diffuse);
            self.solve_robust();
            self.refit_without_shadows();
            colour.is_coloured.clear();
            colour
                .is_coloured
                .extend(colour.chroma.iter().map(|&chroma| chroma >= MIN_CHROMA));
            for col in 0..w {
                if colour.is_coloured[col] {
                    self.models[col] = PixelModel::Dichromatic as u8;
                }
            }
            if let Some(lobes) = lobes.filter(|lobes| !lobes.sampling) {
                self.fit_coloured_lobes(lobes, colour.basis.s, &colour.is_coloured);
            }
            for col in 0..w {
                if colour.is_coloured[col] {
                    continue;
                }
                // Near-grey: back to the grey model's fit and its luminances.
                for (g, saved) in self.g.iter_mut().zip(&colour.grey_g) {
                    g[col] = saved[col];
                }
                for k in 0..count {
                    let at = k * w + col;
                    self.weights[at] = colour.grey_weights[at];
                    self.intensity[at] = colour.diffuse[at];
                }
            }
        }
    }

    /// Least squares on every observation the robust fit predicts lit and that is not in cast
    /// shadow (`s·n > MIN_SHADING·|g|` and `J > CAST_SHADOW_RATIO·s·g`): without highlights
    /// there is nothing else to reject, and the robust fit's inlier cut would drop good
    /// observations to noise. A pixel with fewer than 3 such observations keeps the robust fit.
    fn refit_without_shadows(&mut self) {
        let (w, count) = (self.width, self.count);
        let [sx, sy, sz] = &self.s;
        let [lit, length, ..] = &mut self.sums;
        lit[..w].fill(0.0);
        for (col, length) in length[..w].iter_mut().enumerate() {
            *length =
                (self.g[0][col].powi(2) + self.g[1][col].powi(2) + self.g[2][col].powi(2)).sqrt();
        }
        let accept = |at: usize, col: usize, length: f32| {
            let predicted =
                sx[at] * self.g[0][col] + sy[at] * self.g[1][col] + sz[at] * self.g[2][col];
            predicted > MIN_SHADING * length && self.intensity[at] > CAST_SHADOW_RATIO * predicted
        };
        for k in 0..count {
            for col in 0..w {
                lit[col] += if accept(k * w + col, col, length[col]) {
                    1.0
                } else {
                    0.0
                };
            }
        }
        let mut weights = std::mem::take(&mut self.weights);
        for k in 0..count {
            for col in 0..w {
                if lit[col] >= 3.0 {
                    let at = k * w + col;
                    weights[at] = if accept(at, col, length[col]) {
                        1.0
                    } else {
                        0.0
                    };
                }
            }
        }
        self.weights = weights;
        self.solve_final();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suv_removes_an_illuminant_coloured_highlight_from_a_pixel() {
        // A warm LED and a brown material: diffuse ρ·shading plus a highlight of the LED's
        // colour; J must equal J of the diffuse part alone, whatever the highlight's strength.
        let illuminant = [1.0, 0.9, 0.7];
        let basis = SuvBasis::new(illuminant);
        let (albedo, shading) = ([0.35f32, 0.18, 0.08], 0.6f32);
        let diffuse = albedo.map(|c| c * shading);
        let expected = basis.diffuse_magnitude(diffuse);
        // J of the diffuse part by hand: |d|² minus its projection on the illuminant's colour.
        let norm = dot(illuminant, illuminant).sqrt();
        let along = dot(diffuse, illuminant) / norm;
        let by_hand = (dot(diffuse, diffuse) - along * along).sqrt();
        assert!((expected - by_hand).abs() < 1e-6, "{expected} vs {by_hand}");
        for strength in [0.05f32, 0.3, 2.0] {
            let pixel = [0, 1, 2].map(|c| diffuse[c] + strength * illuminant[c]);
            let j = basis.diffuse_magnitude(pixel);
            assert!(
                (j - expected).abs() < 1e-6,
                "strength {strength}: {j} vs {expected}"
            );
            // The luminance, by contrast, carries the highlight.
            assert!(basis.rotate(pixel)[0] > basis.rotate(diffuse)[0] + 0.04 * strength);
        }
        // A highlight of another colour (white under the warm LED) is not removed.
        let white = [0, 1, 2].map(|c| diffuse[c] + 0.3);
        assert!((basis.diffuse_magnitude(white) - expected).abs() > 0.01);
    }

    #[test]
    fn the_suv_basis_is_orthonormal_with_s_along_the_illuminant() {
        for illuminant in [[1.0, 1.0, 1.0], [1.0, 0.9, 0.7], [0.2, 0.5, 1.0]] {
            let basis = SuvBasis::new(illuminant);
            let rows = [basis.s, basis.u, basis.v];
            for (i, a) in rows.iter().enumerate() {
                for (j, b) in rows.iter().enumerate() {
                    let expected = if i == j { 1.0 } else { 0.0 };
                    assert!(
                        (dot(*a, *b) - expected).abs() < 1e-6,
                        "{illuminant:?} {i} {j}"
                    );
                }
            }
            let n = dot(illuminant, illuminant).sqrt();
            assert!((dot(basis.s, illuminant) - n).abs() < 1e-5);
        }
    }
}
