//! A specular-aware per-pixel model for near-grey materials, where colour cannot separate the
//! highlight ([`super::dichromatic`]): Lambertian plus a Blinn–Phong lobe (Blinn 1977), fitted
//! jointly with the normal — the parametric end of the per-pixel reflectance fits surveyed by
//! Shi et al. (DiLiGenT, TPAMI 2019), with the shadow handling of [`super::robust`].
//!
//! **Model.** `I_k = s_k·g + k_s·b_k(n)` with `g = ρn`, `b_k = E_k·max(0, n·ĥ_k)^α`, `E_k = |s_k|`
//! the irradiance and `ĥ_k` the half vector of the light direction `s_k/E_k` and the
//! orthographic view `(0, 0, 1)` — the renderer's lobe (`sim::render`). For a fixed
//! `n` inside `b_k` the model is linear in `(g, k_s)`: the fit starts from that linear solve at
//! the robust normal, then takes [`LOBE_ROUNDS`] Gauss–Newton steps on the full model (where
//! `b_k` follows `n = g/|g|`), each a 4 × 4 system over the observations outside shadow; this
//! for each exponent of [`SHININESS`] (powers of two: one squaring each from the last), and the
//! exponent with the least squared residual wins.
//!
//! **Observations.** Those the robust fit predicts lit (`s_k·n > MIN_SHADING·|g|`, as in
//! [`super::robust`]) and not in cast shadow (`I_k > CAST_SHADOW_RATIO · s_k·g`); highlights
//! are kept — the lobe explains them. At least [`MIN_OBSERVATIONS`] are needed (4 unknowns and
//! one to spare), else the robust fit stands.
//!
//! **When the lobe is believed.** When `k_s ≥ 0`, the system is not singular, the lobe explains
//! significantly more than Lambertian least squares on the same observations (F test,
//! [`MIN_LOBE_F`]) and its largest contribution `k_s·max_k b_k` is at least [`MIN_LOBE`] of
//! `|g|`; otherwise the robust fit stands and the pixel is reported as
//! [`super::PixelModel::Robust`].
//!
//! **The single ring's limit.** With every LED at one elevation, a lobe that is about equal in
//! all images (a broad lobe on a surface facing the camera) is, to first order, a larger `g_z`:
//! the columns `s_z` and `b` of the system are nearly parallel there. That leaves `n` right where
//! the surface faces the camera (`g_x, g_y ≈ 0`), but on slopes the two trade off and the fit
//! can only be as good as the lobe's variation over the azimuths. LEDs at a second elevation
//! break the tie (`docs/methods/accuracy.md`); on one ring of near-field LEDs, a lobe shared by the capture's pixels
//! does ([`super::shared_lobe`]): a pixel takes it unless Lambertian least squares fits better
//! by the margin of the F test below, or its own lobe by the far stricter
//! [`super::shared_lobe::MIN_OWN_LOBE_F`].
//!
//! **Coloured pixels** (`auto`). Where the albedo has colour,
//! [`super::dichromatic`] fits `n` to the specular-free diffuse magnitude `J` alone and leaves
//! out the illuminant axis `S` of SUV space, which holds `β²` times `J`'s diffuse signal energy
//! (`β = (ŝ·ρ)/|ρ_UV|`, 1.8 for brown leather) and the whole highlight. `S` cannot simply be added
//! where it looks highlight-free: under the ring the lobe reaches every image (a facet facing
//! the camera sees each LED's highlight at `(n·ĥ)^α ≈ 0.18` for `α = 60`), below any
//! per-observation test yet enough to bias `n` (measured: 1.54° → 2.1° on the brown leather).
//! So `auto` fits both jointly — `J_k = s_k·g` and `S_k = β·s_k·g + k_s·b_k(n)`, unknowns `g`,
//! `β`, `k_s`, over the same observations (the rotation leaves the per-channel noise alike, so
//! the residuals weigh alike) — by Gauss–Newton from the fit on `J`, for each exponent of
//! [`SHININESS`]. The lobe is believed as for a grey pixel: `k_s ≥ 0`, `β > 0`, the F test
//! against the same joint model without the lobe (`2m − 5` degrees of freedom for `m`
//! observations) and a peak of at least [`MIN_LOBE`] of `β·|g|`. Otherwise the fit on `J` stands:
//! an undetected lobe would cost more in `S` than `J`'s noise does. On the renders of
//! `sim::glossy` the brown leather goes from 1.54° to 1.07° (0.3 @ 60) and from 1.55° to 1.16°
//! (0.4 @ 40), where least squares on the same capture rendered without highlights gives 1.07°;
//! on a matte brown capture 1 % of the pixels believe a lobe and the error stays 1.54°.
//!
//! **Outputs.** For a lobe pixel the fitted lobe is subtracted from its observations (luminance,
//! and from each colour channel in the illuminant's colour), so its residual, confidence and
//! RGB albedo are those of the diffuse part; a coloured lobe pixel's residual and confidence are
//! those of its fit to `J`, as for [`super::dichromatic`].

// Lane- and axis-indexed loops over structure-of-arrays chunks read clearer than iterators, and
// are the form that vectorises.
#![allow(clippy::needless_range_loop)]

use super::block::{BlockWork, MIN_SCALED_NORMAL};
use super::lanes::{
    cholesky_solve, irradiance_and_half, lambertian_squared_error, push_observation, Chunk,
    NormalSums, LANES, MIN_LOBE,
};
use super::model::PixelModel;
use super::shadows::{CAST_SHADOW_RATIO, MIN_SHADING};
use super::shared_lobe::{self, LobeSample, SharedLobe, MIN_OWN_LOBE_F};
use crate::color::luminance;

/// Blinn–Phong exponents tried, each the square of the one before.
pub(crate) const SHININESS: [u32; 4] = [16, 32, 64, 128];
/// Gauss–Newton steps after the linear start.
pub(crate) const LOBE_ROUNDS: usize = 3;
/// Fewest observations for the 4-unknown fit.
pub(crate) const MIN_OBSERVATIONS: usize = 5;
/// Smallest F statistic `(RSS_L − RSS_lobe)·(m − 4)/RSS_lobe` of the lobe against Lambertian
/// least squares on the same `m` observations for the lobe to be kept: the 95 % point of F(1, 4)
/// is 7.7 (8 lights, 4 unknowns). Chosen on the renders (`docs/methods/robust-and-shiny.md`): 20 (≈ 99 %) rejects half the
/// true lobes of the near-grey abrasive (3.06° instead of 2.5°), no test lets noise fit lobes on
/// 17 % of a matte grey capture (0.55° instead of 0.36°).
pub(crate) const MIN_LOBE_F: f32 = 8.0;

/// A Gauss–Newton step changes `g` by at most this fraction of `|g|`, and `k_s` by at most this
/// fraction of `|g|`, when the fit has converged: the fit stops there (the normal moves by less
/// than `1e-4` rad ≈ 0.006° per further step).
pub(crate) const LOBE_TOLERANCE: f32 = 1e-4;

/// One pixel's used observations, in chunks of [`LANES`].
struct Pixel<'a> {
    chunks: &'a [Chunk],
}

/// Per-thread work space of the lobe fits: one pixel's observations.
#[derive(Default)]
pub(crate) struct LobeWork {
    chunks: Vec<Chunk>,
    observations: usize,
    /// Whether each of the pixel's observations (all lights) is used.
    used: Vec<bool>,
    /// The fitted highlight of the pixel under each light.
    highlights: Vec<f32>,
    /// The lobe shared by the capture's near-grey pixels, once estimated ([`shared_lobe`]).
    pub(super) shared: Option<SharedLobe>,
    /// While sampling for that estimate: every [`SAMPLE_STEP`]th column's observations,
    /// instead of fitting.
    pub(super) sampling: bool,
    pub(super) samples: Vec<LobeSample>,
}

/// Columns (and rows) between the pixels sampled for the shared lobe.
pub(super) const SAMPLE_STEP: usize = 8;

impl LobeWork {
    /// Empties the work space, keeping its storage.
    fn clear(&mut self) {
        self.chunks.clear();
        self.observations = 0;
    }

    /// Adds the observation of irradiance vector `v` and luminance (or `S`) `i`, with diffuse
    /// magnitude `j` (0 for a grey pixel).
    #[inline(always)]
    fn push(&mut self, v: [f32; 3], i: f32, j: f32) {
        push_observation(&mut self.chunks, self.observations, v, i, j);
        self.observations += 1;
    }

    fn pixel(&self) -> Pixel<'_> {
        Pixel {
            chunks: &self.chunks,
        }
    }
}

/// A fitted lobe: `g`, `k_s`, the exponent's index and the squared residual.
#[derive(Clone, Copy)]
struct Lobe {
    g: [f32; 3],
    strength: f32,
    shininess: usize,
    squared_error: f32,
}

/// A fitted coloured lobe: `g` (in `J`'s units), the colour ratio `β = S/J` of the diffuse
/// part, `k_s` (in `S`'s units), the exponent's index and the squared residual over `J` and `S`.
#[derive(Clone, Copy)]
struct ColouredLobe {
    g: [f32; 3],
    ratio: f32,
    strength: f32,
    shininess: usize,
    squared_error: f32,
}

/// `E·max(0, n·ĥ)^α` with `α = SHININESS[shininess]`, by repeated squaring.
#[inline(always)]
fn lobe_value(e: f32, half: [f32; 3], n: [f32; 3], shininess: usize) -> f32 {
    let mut p = (half[0] * n[0] + half[1] * n[1] + half[2] * n[2]).max(0.0);
    for _ in 0..4 + shininess {
        p *= p;
    }
    e * p
}

/// `k_s·E·max(0, n·ĥ)^α` for irradiance vector `s`, the normal of `g`, strength `strength` and
/// `α = SHININESS[shininess]`.
#[inline(always)]
fn fitted_highlight(s: [f32; 3], g: [f32; 3], strength: f32, shininess: usize) -> f32 {
    let length = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    let (e, half) = irradiance_and_half(s);
    strength * lobe_value(e, half, g.map(|c| c / length), shininess)
}

impl Pixel<'_> {
    /// The lobe fit with exponent index `shininess`, from the normal `start`.
    #[inline(always)]
    fn fit(&self, start: [f32; 3], shininess: usize) -> Option<Lobe> {
        // Start: linear in (g, k_s) with the lobe at the starting normal.
        let mut sums = NormalSums::<4>::new();
        for chunk in self.chunks {
            let (_, b) = chunk.lobes(start, shininess);
            let [sx, sy, sz] = chunk.s;
            sums.add(&[sx, sy, sz, b], &chunk.intensity);
        }
        let (a, rhs, _) = sums.total();
        let x = cholesky_solve(&a, rhs)?;
        let (mut g, mut strength) = ([x[0], x[1], x[2]], x[3]);
        // Gauss–Newton on the full model: b depends on g through n = g/|g|, with
        // ∂b/∂g = E·α·c^(α−1)·(ĥ − c·n)/|g| for c = n·ĥ > 0; stops when a step no longer
        // moves the fit (LOBE_TOLERANCE).
        let alpha = SHININESS[shininess] as f32;
        let mut squared_error;
        let mut round = 0;
        loop {
            if strength < 0.0 {
                return None;
            }
            let length = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            if length <= 0.0 {
                return None;
            }
            let n = g.map(|c| c / length);
            let mut sums = NormalSums::<4>::new();
            // ∂b/∂g's factor E·α·c^(α−1)·k_s/|g| = k_s·b·α/(c·|g|).
            let gain = strength * alpha / length;
            for chunk in self.chunks {
                let (c, b) = chunk.lobes(n, shininess);
                let (mut rows, mut residual) = ([[0f32; LANES]; 4], [0f32; LANES]);
                for lane in 0..LANES {
                    let (s, half, c, b) = (chunk.vector(lane), chunk.half(lane), c[lane], b[lane]);
                    residual[lane] = chunk.intensity[lane]
                        - (s[0] * g[0] + s[1] * g[1] + s[2] * g[2])
                        - strength * b;
                    let slope = if c > 0.0 { gain * b / c } else { 0.0 };
                    for axis in 0..3 {
                        rows[axis][lane] = s[axis] + slope * (half[axis] - c * n[axis]);
                    }
                    rows[3][lane] = b;
                }
                sums.add(&rows, &residual);
            }
            let (a, rhs, squares) = sums.total();
            squared_error = squares;
            if round == LOBE_ROUNDS {
                break; // the residual of the final (g, k_s)
            }
            let step = cholesky_solve(&a, rhs)?;
            let moved = step[0] * step[0] + step[1] * step[1] + step[2] * step[2];
            let tolerance = LOBE_TOLERANCE * length;
            if moved <= tolerance * tolerance && step[3].abs() <= tolerance {
                break; // converged: the residual is that of the current (g, k_s)
            }
            for c in 0..3 {
                g[c] += step[c];
            }
            strength += step[3];
            round += 1;
        }
        Some(Lobe {
            g,
            strength,
            shininess,
            squared_error,
        })
    }
}

impl Pixel<'_> {
    /// The dichromatic fit of a coloured pixel (see the module doc): `J_k = s_k·g` and
    /// `S_k = β·s_k·g + k_s·b_k(n)` by Gauss–Newton from `start` (the fit on `J`), with the lobe
    /// of exponent index `shininess` for `N = 5` unknowns, without it for `N = 4` (the nested
    /// model of the F test).
    #[inline(always)]
    fn coloured_fit<const N: usize>(
        &self,
        start: [f32; 3],
        shininess: usize,
    ) -> Option<ColouredLobe> {
        let with_lobe = N == 5;
        let mut g = start;
        let length = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        let n = g.map(|c| c / length);
        // Start: β (and k_s) linear in S at the starting normal.
        let mut sums = NormalSums::<2>::new();
        for chunk in self.chunks {
            let (_, b) = chunk.lobes(n, shininess);
            let mut shading = [0f32; LANES];
            for (lane, shading) in shading.iter_mut().enumerate() {
                let v = chunk.vector(lane);
                *shading = v[0] * g[0] + v[1] * g[1] + v[2] * g[2];
            }
            let lobe = if with_lobe { b } else { [0.0; LANES] };
            sums.add(&[shading, lobe], &chunk.intensity);
        }
        let (mut a, rhs, _) = sums.total();
        if !with_lobe {
            a[1][1] = 1.0; // the empty lobe column: k_s = 0 and β alone
        }
        let [mut ratio, mut strength] = cholesky_solve(&a, rhs)?;
        let alpha = SHININESS[shininess] as f32;
        let mut squared_error;
        let mut round = 0;
        loop {
            if (with_lobe && strength < 0.0) || ratio <= 0.0 {
                return None;
            }
            let length = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            if length <= 0.0 {
                return None;
            }
            let n = g.map(|c| c / length);
            let mut sums = NormalSums::<N>::new();
            let gain = strength * alpha / length;
            for chunk in self.chunks {
                let (c, b) = if with_lobe {
                    chunk.lobes(n, shininess)
                } else {
                    ([0.0; LANES], [0.0; LANES])
                };
                let mut diffuse_rows = [[0f32; LANES]; N];
                let (mut rows, mut diffuse_residual, mut residual) =
                    ([[0f32; LANES]; N], [0f32; LANES], [0f32; LANES]);
                for lane in 0..LANES {
                    let (s, half, c, b) = (chunk.vector(lane), chunk.half(lane), c[lane], b[lane]);
                    let shading = s[0] * g[0] + s[1] * g[1] + s[2] * g[2];
                    diffuse_residual[lane] = chunk.diffuse[lane] - shading;
                    residual[lane] = chunk.intensity[lane] - ratio * shading - strength * b;
                    let slope = if c > 0.0 { gain * b / c } else { 0.0 };
                    for axis in 0..3 {
                        diffuse_rows[axis][lane] = s[axis];
                        rows[axis][lane] = ratio * s[axis] + slope * (half[axis] - c * n[axis]);
                    }
                    rows[3][lane] = shading;
                    if with_lobe {
                        rows[4][lane] = b;
                    }
                }
                sums.add(&diffuse_rows, &diffuse_residual);
                sums.add(&rows, &residual);
            }
            let (a, rhs, squares) = sums.total();
            squared_error = squares;
            if round == LOBE_ROUNDS {
                break;
            }
            let step = cholesky_solve(&a, rhs)?;
            let moved = step[0] * step[0] + step[1] * step[1] + step[2] * step[2];
            let tolerance = LOBE_TOLERANCE * length;
            let lobe_moved = if with_lobe { step[4].abs() } else { 0.0 };
            if moved <= tolerance * tolerance
                && (step[3] * length).abs() <= tolerance
                && lobe_moved <= tolerance
            {
                break;
            }
            for c in 0..3 {
                g[c] += step[c];
            }
            ratio += step[3];
            if with_lobe {
                strength += step[4];
            }
            round += 1;
        }
        Some(ColouredLobe {
            g,
            ratio,
            strength: if with_lobe { strength } else { 0.0 },
            shininess,
            squared_error,
        })
    }
}

impl BlockWork {
    /// The coloured pixels' lobe fits of `auto`, after the fit on `J`
    /// ([`super::dichromatic`]) set `g` and the 0/1 weights: for each pixel flagged in
    /// `coloured` whose lobe is believed (see the module doc), the joint fit's `g` replaces the
    /// fit on `J`, its lobe is removed from the colour channels, and its model is
    /// [`PixelModel::DichromaticLobe`]. `illuminant` is the unit colour `ŝ`.
    #[inline(always)]
    pub(super) fn fit_coloured_lobes(
        &mut self,
        work: &mut LobeWork,
        illuminant: [f32; 3],
        coloured: &[bool],
    ) {
        let (w, count) = (self.width, self.count);
        for col in 0..w {
            if !coloured[col] {
                continue;
            }
            let g = [self.g[0][col], self.g[1][col], self.g[2][col]];
            let length = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            if length <= MIN_SCALED_NORMAL {
                continue;
            }
            work.clear();
            for k in 0..count {
                let at = k * w + col;
                if self.weights[at] > 0.0 {
                    let v = [self.s[0][at], self.s[1][at], self.s[2][at]];
                    let rgb = [0, 1, 2].map(|c| self.channels[c][at]);
                    let along =
                        illuminant[0] * rgb[0] + illuminant[1] * rgb[1] + illuminant[2] * rgb[2];
                    work.push(v, along, self.intensity[at]);
                }
            }
            let observations = work.observations;
            if observations < MIN_OBSERVATIONS {
                continue;
            }
            let pixel = work.pixel();
            let mut best: Option<ColouredLobe> = None;
            for shininess in 0..SHININESS.len() {
                if let Some(fit) = pixel.coloured_fit::<5>(g, shininess) {
                    if best.is_none_or(|b| fit.squared_error < b.squared_error) {
                        best = Some(fit);
                    }
                }
            }
            let Some(lobe) = best else { continue };
            let matte = pixel
                .coloured_fit::<4>(g, 0)
                .map_or(f32::INFINITY, |fit| fit.squared_error);
            let spare = (2 * observations - 5) as f32;
            if (matte - lobe.squared_error) * spare <= MIN_LOBE_F * lobe.squared_error {
                continue;
            }
            let lobe_length = lobe.g.iter().map(|c| c * c).sum::<f32>().sqrt();
            let peak = self.highlights_of(col, &mut work.highlights, |s| {
                fitted_highlight(s, lobe.g, lobe.strength, lobe.shininess)
            });
            if peak < MIN_LOBE * lobe.ratio * lobe_length {
                continue;
            }
            self.models[col] = PixelModel::DichromaticLobe as u8;
            self.take_lobe_fit(col, lobe.g, &work.highlights, illuminant, None);
        }
    }

    /// Pixel `col`'s highlight `value(s_k)` under every light, into `highlights`; returns the
    /// largest.
    #[inline(always)]
    fn highlights_of(
        &self,
        col: usize,
        highlights: &mut Vec<f32>,
        value: impl Fn([f32; 3]) -> f32,
    ) -> f32 {
        let w = self.width;
        highlights.clear();
        highlights.extend((0..self.count).map(|k| {
            let at = k * w + col;
            value([self.s[0][at], self.s[1][at], self.s[2][at]])
        }));
        highlights.iter().copied().fold(0.0, f32::max)
    }

    /// Takes `g` as pixel `col`'s fit and removes its `highlights` from its colour channels in
    /// the proportions `shares`; for a luminance fit (`used` given) also from its luminances,
    /// with its weights set to the observations the fit used.
    #[inline(always)]
    fn take_lobe_fit(
        &mut self,
        col: usize,
        g: [f32; 3],
        highlights: &[f32],
        shares: [f32; 3],
        used: Option<&[bool]>,
    ) {
        let w = self.width;
        for (k, value) in highlights.iter().enumerate() {
            let at = k * w + col;
            if let Some(used) = used {
                self.weights[at] = if used[k] { 1.0 } else { 0.0 };
                self.intensity[at] -= value;
            }
            for (channel, share) in self.channels.iter_mut().zip(shares) {
                channel[at] -= value * share;
            }
        }
        for (c, component) in self.g.iter_mut().enumerate() {
            component[col] = g[c];
        }
    }

    /// The near-grey model of `auto`: the robust fit, then per pixel the
    /// Lambertian + Blinn–Phong fit where it is believed (see the module doc); sets `g`,
    /// weights and models, and removes the fitted lobe from the lobe pixels' observations.
    #[inline(always)]
    pub(super) fn solve_specular(&mut self, work: &mut LobeWork, illuminant: [f32; 3]) {
        self.solve_robust();
        let (w, count) = (self.width, self.count);
        let per_luminance = illuminant.map(|c| c / luminance(illuminant));
        for col in 0..w {
            self.models[col] = PixelModel::Robust as u8;
            let g = [self.g[0][col], self.g[1][col], self.g[2][col]];
            let length = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            if length <= MIN_SCALED_NORMAL {
                continue;
            }
            let n = g.map(|c| c / length);
            work.clear();
            work.used.resize(count, false);
            for k in 0..count {
                let at = k * w + col;
                let v = [self.s[0][at], self.s[1][at], self.s[2][at]];
                let predicted = v[0] * g[0] + v[1] * g[1] + v[2] * g[2];
                let used = predicted > MIN_SHADING * length
                    && self.intensity[at] > CAST_SHADOW_RATIO * predicted;
                work.used[k] = used;
                if used {
                    work.push(v, self.intensity[at], 0.0);
                }
            }
            let observations = work.observations;
            if observations < MIN_OBSERVATIONS {
                continue;
            }
            if work.sampling {
                if col % SAMPLE_STEP == 0 {
                    let chunks = work.chunks.clone();
                    work.samples.push(LobeSample { chunks, g });
                }
                continue;
            }
            let pixel = work.pixel();
            let mut best: Option<Lobe> = None;
            for shininess in 0..SHININESS.len() {
                if let Some(fit) = pixel.fit(n, shininess) {
                    if best.is_none_or(|b| fit.squared_error < b.squared_error) {
                        best = Some(fit);
                    }
                }
            }
            let lambertian = lambertian_squared_error(&work.chunks).unwrap_or(f32::INFINITY);
            let spare = (observations - 4) as f32;
            if let Some(shared) = work.shared {
                // The shared lobe unless Lambertian least squares (as many unknowns) fits
                // better by the margin of MIN_LOBE_F, or the pixel's own lobe by the stricter
                // F test of MIN_OWN_LOBE_F. Where the highlight is weak the models fit alike,
                // and only the shared lobe is unbiased.
                let fit = shared_lobe::fit_fixed_from_starts(&work.chunks, g, shared);
                let believed = fit.filter(|(_, error)| {
                    let not_worse =
                        |other: f32, margin: f32| (error - other) * spare <= margin * other;
                    not_worse(lambertian, MIN_LOBE_F)
                        && best.is_none_or(|own| not_worse(own.squared_error, MIN_OWN_LOBE_F))
                });
                if let Some((fitted, _)) = believed {
                    let length = fitted.iter().map(|c| c * c).sum::<f32>().sqrt();
                    let n = fitted.map(|c| c / length);
                    self.highlights_of(col, &mut work.highlights, |s| {
                        shared_lobe::highlight(s, n, shared)
                    });
                    self.models[col] = PixelModel::SpecularLobe as u8;
                    let used = Some(&work.used[..]);
                    self.take_lobe_fit(col, fitted, &work.highlights, per_luminance, used);
                    continue;
                }
            }
            let Some(lobe) = best else { continue };
            // The F statistic of the one added parameter against the nested Lambertian fit.
            if (lambertian - lobe.squared_error) * spare <= MIN_LOBE_F * lobe.squared_error {
                continue;
            }
            let lobe_length = lobe.g.iter().map(|c| c * c).sum::<f32>().sqrt();
            let peak = self.highlights_of(col, &mut work.highlights, |s| {
                fitted_highlight(s, lobe.g, lobe.strength, lobe.shininess)
            });
            if peak < MIN_LOBE * lobe_length {
                continue;
            }
            self.models[col] = PixelModel::SpecularLobe as u8;
            let used = Some(&work.used[..]);
            self.take_lobe_fit(col, lobe.g, &work.highlights, per_luminance, used);
        }
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// The renderer's Blinn–Phong lobe, in f64 (`E·max(0, n·ĥ)^α`).
    fn blinn_phong(s: [f32; 3], n: [f32; 3], alpha: u32) -> f32 {
        let s = s.map(f64::from);
        let n = n.map(f64::from);
        let e = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
        let h = [s[0] / e, s[1] / e, s[2] / e + 1.0];
        let hn = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
        let cosine = (h[0] * n[0] + h[1] * n[1] + h[2] * n[2]) / hn;
        (e * cosine.max(0.0).powi(alpha as i32)) as f32
    }

    #[test]
    fn lobes_are_powers_of_the_half_vector_cosine() {
        let s = [0.3f32, -0.2, 0.9];
        let n = [0.1f32, 0.05, 0.99];
        let n = n.map(|c| c / (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt());
        let (e, half) = irradiance_and_half(s);
        for (index, alpha) in SHININESS.into_iter().enumerate() {
            let expected = blinn_phong(s, n, alpha);
            let value = lobe_value(e, half, n, index);
            // f32 powers: the relative rounding grows with the exponent (128 · 2⁻²⁴ ≈ 1e-5).
            assert!(
                (value - expected).abs() <= 1e-4 * expected + 1e-9,
                "{alpha}: {value} vs {expected}"
            );
        }
    }

    /// Eight lights around a ring at 60° elevation.
    pub(in crate::solve) fn ring_lights() -> Vec<[f32; 3]> {
        (0..8)
            .map(|k| {
                let a = (k as f32 * 45.0 + 10.0).to_radians();
                [0.5 * a.cos(), 0.5 * a.sin(), 0.75f32.sqrt()]
            })
            .collect()
    }

    pub(in crate::solve) fn unit(v: [f32; 3]) -> [f32; 3] {
        let norm = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|c| c / norm)
    }

    pub(in crate::solve) fn angle_deg(a: [f32; 3], b: [f32; 3]) -> f32 {
        let (a, b) = (unit(a), unit(b));
        (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
            .min(1.0)
            .acos()
            .to_degrees()
    }

    #[test]
    fn a_pixel_with_an_exact_lobe_is_fitted_exactly() {
        // A tilted normal, albedo 0.4 and a lobe of strength 0.2 at exponent 64: the fit
        // recovers normal and strength.
        let lights = ring_lights();
        let n = unit([0.25f32, -0.1, 1.0]);
        let intensity: Vec<f32> = lights
            .iter()
            .map(|s| 0.4 * (s[0] * n[0] + s[1] * n[1] + s[2] * n[2]) + 0.2 * blinn_phong(*s, n, 64))
            .collect();
        let mut work = LobeWork::default();
        for (s, i) in lights.iter().zip(&intensity) {
            work.push(*s, *i, 0.0);
        }
        let pixel = work.pixel();
        let start = [0.2f32, -0.05, 0.98];
        let lobe = (0..4)
            .filter_map(|shininess| pixel.fit(start, shininess))
            .min_by(|a, b| a.squared_error.total_cmp(&b.squared_error))
            .unwrap();
        assert_eq!(SHININESS[lobe.shininess], 64);
        let angle = angle_deg(lobe.g, n);
        assert!(angle < 0.5, "{angle}°");
        assert!((lobe.strength - 0.2).abs() < 0.02, "k_s {}", lobe.strength);
    }

    #[test]
    fn a_coloured_pixel_with_an_exact_lobe_is_fitted_exactly_and_a_matte_one_by_the_nested_model() {
        // J = a·s·n and S = β·a·s·n + k_s·b(n): a tilted normal, |ρ_UV| = 0.15, β = 1.8 and a
        // lobe of 0.05 at exponent 32, fitted from a start 3° off.
        let lights = ring_lights();
        let n = unit([-0.2f32, 0.3, 1.0]);
        let (a, beta, k_s) = (0.15f32, 1.8f32, 0.05f32);
        let start = unit([-0.17f32, 0.26, 1.0]).map(|c| c * a * 1.02);
        assert!(angle_deg(start, n) > 2.5);
        let fit_all = |lobe: f32| {
            let mut work = LobeWork::default();
            for s in &lights {
                let j = a * (s[0] * n[0] + s[1] * n[1] + s[2] * n[2]);
                work.push(*s, beta * j + lobe * blinn_phong(*s, n, 32), j);
            }
            let pixel = work.pixel();
            let lobes: Vec<_> = (0..SHININESS.len())
                .filter_map(|shininess| pixel.coloured_fit::<5>(start, shininess))
                .collect();
            (lobes, pixel.coloured_fit::<4>(start, 0))
        };
        let (lobes, matte) = fit_all(k_s);
        let best = lobes
            .iter()
            .min_by(|x, y| x.squared_error.total_cmp(&y.squared_error))
            .unwrap();
        assert_eq!(SHININESS[best.shininess], 32);
        assert!(angle_deg(best.g, n) < 0.01, "{}°", angle_deg(best.g, n));
        let length = best.g.iter().map(|c| c * c).sum::<f32>().sqrt();
        assert!((length - a).abs() < 1e-4 * a, "|g| {length}");
        assert!((best.ratio - beta).abs() < 1e-3, "β {}", best.ratio);
        assert!((best.strength - k_s).abs() < 1e-3, "k_s {}", best.strength);
        // Without its lobe the joint model cannot explain the highlight.
        assert!(matte.unwrap().squared_error > 1e4 * best.squared_error.max(1e-12));
        // A matte coloured pixel: the nested model is exact, β recovered.
        let (_, matte) = fit_all(0.0);
        let matte = matte.unwrap();
        assert!(angle_deg(matte.g, n) < 0.01, "{}°", angle_deg(matte.g, n));
        assert!((matte.ratio - beta).abs() < 1e-3, "β {}", matte.ratio);
        assert!(matte.squared_error < 1e-10, "{}", matte.squared_error);
    }
}
