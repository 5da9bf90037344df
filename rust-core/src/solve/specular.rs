//! A specular-aware per-pixel model for near-grey materials, where colour cannot separate the
//! highlight ([`super::dichromatic`]): Lambertian plus a Blinn–Phong lobe (Blinn 1977), fitted
//! jointly with the normal — the parametric end of the per-pixel reflectance fits surveyed by
//! Shi et al. (DiLiGenT, TPAMI 2019), with the shadow handling of [`super::robust`].
//!
//! **Model.** `I_k = s_k·g + k_s·b_k(n)` with `g = ρn`, `b_k = E_k·max(0, n·ĥ_k)^α`, `E_k = |s_k|`
//! the irradiance and `ĥ_k` the half vector of the light direction `s_k/E_k` and the
//! orthographic view `(0, 0, 1)` — the renderer's lobe ([`crate::sim::render`]). For a fixed
//! `n` inside `b_k` the model is linear in `(g, k_s)`, so the fit alternates: from the robust
//! normal, solve the 4 × 4 normal equations of `(g, k_s)` over the observations outside shadow,
//! update `n = g/|g|`, [`LOBE_ROUNDS`] times, for each exponent of [`SHININESS`] (powers of two:
//! one squaring each from the last); the exponent with the least squared residual wins.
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
//! break the tie (README).
//!
//! **Outputs.** For a lobe pixel the fitted lobe is subtracted from its observations (luminance,
//! and from each colour channel in the illuminant's colour), so its residual, confidence and
//! RGB albedo are those of the diffuse part.

use super::robust::MIN_SHADING;
use super::{BlockWork, PixelModel};
use crate::color::luminance;

/// Blinn–Phong exponents tried, each the square of the one before.
pub const SHININESS: [u32; 4] = [16, 32, 64, 128];
/// Alternations of the linear fit and the normal inside the lobe.
pub const LOBE_ROUNDS: usize = 3;
/// An observation darker than this fraction of its predicted diffuse value is in cast shadow.
pub const CAST_SHADOW_RATIO: f32 = 0.5;
/// Fewest observations for the 4-unknown fit.
pub const MIN_OBSERVATIONS: usize = 5;
/// Smallest lobe peak, relative to `|g|`, for the lobe to be kept.
pub const MIN_LOBE: f32 = 0.03;
/// Smallest F statistic `(RSS_L − RSS_lobe)·(m − 4)/RSS_lobe` of the lobe against Lambertian
/// least squares on the same `m` observations for the lobe to be kept: the 95 % point of F(1, 4)
/// is 7.7 (8 lights, 4 unknowns). Chosen on the renders (README): 20 (≈ 99 %) rejects half the
/// true lobes of the near-grey abrasive (3.06° instead of 2.5°), no test lets noise fit lobes on
/// 17 % of a matte grey capture (0.55° instead of 0.36°).
pub const MIN_LOBE_F: f32 = 8.0;

/// One pixel's observations: irradiance vectors, luminances, and which are used.
struct Pixel<'a> {
    s: [&'a [f32]; 3],
    intensity: &'a [f32],
    used: &'a [bool],
}

/// A fitted lobe: `g`, `k_s`, the exponent's index and the squared residual.
#[derive(Clone, Copy)]
struct Lobe {
    g: [f32; 3],
    strength: f32,
    shininess: usize,
    squared_error: f32,
}

/// `E·max(0, n·ĥ)` of an irradiance vector `s` for the normal `n`.
#[inline(always)]
fn half_cosine(s: [f32; 3], n: [f32; 3]) -> (f32, f32) {
    let e = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
    let l = s.map(|c| c / e);
    let h = [l[0], l[1], l[2] + 1.0];
    let h_norm = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
    let cosine = (h[0] * n[0] + h[1] * n[1] + h[2] * n[2]) / h_norm;
    (e, cosine.max(0.0))
}

/// `E·max(0, n·ĥ)^α` for every exponent of [`SHININESS`], by repeated squaring.
#[inline(always)]
fn lobes(s: [f32; 3], n: [f32; 3]) -> [f32; 4] {
    let (e, c) = half_cosine(s, n);
    let mut p = c * c; // ^2
    p *= p; // ^4
    p *= p; // ^8
    p *= p; // ^16
    let mut out = [0f32; 4];
    for value in &mut out {
        *value = e * p;
        p *= p;
    }
    out
}

/// Solves the symmetric positive-definite `N × N` system `a x = b` (upper triangle of `a` used)
/// by Cholesky; `None` when a pivot falls below `1e-7` of the trace (rank lost).
fn cholesky_solve<const N: usize>(a: &[[f32; N]; N], b: [f32; N]) -> Option<[f32; N]> {
    let trace: f32 = (0..N).map(|i| a[i][i]).sum();
    let mut l = [[0f32; N]; N];
    for i in 0..N {
        for j in 0..=i {
            let mut sum = a[j][i];
            for k in 0..j {
                sum -= l[i][k] * l[j][k];
            }
            if i == j {
                if sum <= 1e-7 * trace {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    let mut y = [0f32; N];
    for i in 0..N {
        let mut sum = b[i];
        for k in 0..i {
            sum -= l[i][k] * y[k];
        }
        y[i] = sum / l[i][i];
    }
    let mut x = [0f32; N];
    for i in (0..N).rev() {
        let mut sum = y[i];
        for k in i + 1..N {
            sum -= l[k][i] * x[k];
        }
        x[i] = sum / l[i][i];
    }
    Some(x)
}

impl Pixel<'_> {
    fn vector(&self, k: usize) -> [f32; 3] {
        [self.s[0][k], self.s[1][k], self.s[2][k]]
    }

    /// The squared residual of Lambertian least squares over the used observations (the
    /// lobe's nested model); `None` if they do not determine `g`.
    fn lambertian_squared_error(&self) -> Option<f32> {
        let used = || (0..self.intensity.len()).filter(|&k| self.used[k]);
        let (mut a, mut rhs) = ([[0f32; 3]; 3], [0f32; 3]);
        for k in used() {
            let s = self.vector(k);
            for i in 0..3 {
                for j in i..3 {
                    a[i][j] += s[i] * s[j];
                }
                rhs[i] += s[i] * self.intensity[k];
            }
        }
        let g = cholesky_solve(&a, rhs)?;
        Some(
            used()
                .map(|k| {
                    let s = self.vector(k);
                    (self.intensity[k] - s[0] * g[0] - s[1] * g[1] - s[2] * g[2]).powi(2)
                })
                .sum(),
        )
    }

    /// The lobe fit with exponent index `shininess`, from the normal `start`.
    fn fit(&self, start: [f32; 3], shininess: usize) -> Option<Lobe> {
        let count = self.intensity.len();
        let mut n = start;
        let mut lobe = None;
        for _ in 0..LOBE_ROUNDS {
            let (mut a, mut rhs) = ([[0f32; 4]; 4], [0f32; 4]);
            for k in (0..count).filter(|&k| self.used[k]) {
                let s = self.vector(k);
                let row = [s[0], s[1], s[2], lobes(s, n)[shininess]];
                for i in 0..4 {
                    for j in i..4 {
                        a[i][j] += row[i] * row[j];
                    }
                    rhs[i] += row[i] * self.intensity[k];
                }
            }
            let x = cholesky_solve(&a, rhs)?;
            let g = [x[0], x[1], x[2]];
            let length = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            if x[3] < 0.0 || length <= 0.0 {
                return None;
            }
            n = g.map(|c| c / length);
            lobe = Some(Lobe {
                g,
                strength: x[3],
                shininess,
                squared_error: 0.0,
            });
        }
        let mut lobe = lobe?;
        // The residual of the final (g, k_s) with the lobe at the final normal.
        lobe.squared_error = (0..count)
            .filter(|&k| self.used[k])
            .map(|k| {
                let s = self.vector(k);
                let predicted = s[0] * lobe.g[0]
                    + s[1] * lobe.g[1]
                    + s[2] * lobe.g[2]
                    + lobe.strength * lobes(s, n)[shininess];
                (self.intensity[k] - predicted).powi(2)
            })
            .sum();
        Some(lobe)
    }
}

impl BlockWork {
    /// The near-grey model of [`super::Solver::Auto`]: the robust fit, then per pixel the
    /// Lambertian + Blinn–Phong fit where it is believed (see the module doc); sets `g`,
    /// weights and models, and removes the fitted lobe from the lobe pixels' observations.
    pub(super) fn solve_specular(&mut self) {
        self.solve_robust();
        let (w, count) = (self.width, self.count);
        let illuminant = self.colour.basis.s;
        let per_luminance = illuminant.map(|c| c / luminance(illuminant));
        let mut s = [(); 3].map(|_| vec![0f32; count]);
        let mut intensity = vec![0f32; count];
        let mut used = vec![false; count];
        for col in 0..w {
            self.models[col] = PixelModel::Robust as u8;
            let g = [self.g[0][col], self.g[1][col], self.g[2][col]];
            let length = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            if length <= super::MIN_SCALED_NORMAL {
                continue;
            }
            let n = g.map(|c| c / length);
            let mut observations = 0;
            for k in 0..count {
                let at = k * w + col;
                let v = [self.s[0][at], self.s[1][at], self.s[2][at]];
                for (component, value) in s.iter_mut().zip(v) {
                    component[k] = value;
                }
                intensity[k] = self.intensity[at];
                let predicted = v[0] * g[0] + v[1] * g[1] + v[2] * g[2];
                used[k] = predicted > MIN_SHADING * length
                    && intensity[k] > CAST_SHADOW_RATIO * predicted;
                observations += usize::from(used[k]);
            }
            if observations < MIN_OBSERVATIONS {
                continue;
            }
            let pixel = Pixel {
                s: [&s[0], &s[1], &s[2]],
                intensity: &intensity,
                used: &used,
            };
            let best = (0..SHININESS.len())
                .filter_map(|shininess| pixel.fit(n, shininess))
                .min_by(|a, b| a.squared_error.total_cmp(&b.squared_error));
            let Some(lobe) = best else { continue };
            // The F statistic of the one added parameter against the nested Lambertian fit.
            let lambertian = pixel.lambertian_squared_error().unwrap_or(f32::INFINITY);
            let spare = (observations - 4) as f32;
            if (lambertian - lobe.squared_error) * spare <= MIN_LOBE_F * lobe.squared_error {
                continue;
            }
            let lobe_length = lobe.g.iter().map(|c| c * c).sum::<f32>().sqrt();
            let fitted_n = lobe.g.map(|c| c / lobe_length);
            let contributions: Vec<f32> = (0..count)
                .map(|k| lobe.strength * lobes(pixel.vector(k), fitted_n)[lobe.shininess])
                .collect();
            let peak = contributions.iter().copied().fold(0.0, f32::max);
            if peak < MIN_LOBE * lobe_length {
                continue;
            }
            self.models[col] = PixelModel::SpecularLobe as u8;
            for (c, g) in self.g.iter_mut().enumerate() {
                g[col] = lobe.g[c];
            }
            for (k, highlight) in contributions.into_iter().enumerate() {
                let at = k * w + col;
                self.weights[at] = if used[k] { 1.0 } else { 0.0 };
                self.intensity[at] -= highlight;
                for (channel, share) in self.channels.iter_mut().zip(per_luminance) {
                    channel[at] -= highlight * share;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lobes_are_powers_of_the_half_vector_cosine() {
        let s = [0.3f32, -0.2, 0.9];
        let n = [0.1f32, 0.05, 0.99];
        let n = n.map(|c| c / (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt());
        let e = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
        let l = s.map(|c| c / e);
        let h = [l[0], l[1], l[2] + 1.0];
        let hn = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
        let cosine = (h[0] * n[0] + h[1] * n[1] + h[2] * n[2]) / hn;
        for (value, alpha) in lobes(s, n).into_iter().zip(SHININESS) {
            let expected = e * cosine.powi(alpha as i32);
            assert!(
                (value - expected).abs() < 1e-5 * expected.max(1e-3),
                "{alpha}"
            );
        }
    }

    #[test]
    fn a_pixel_with_an_exact_lobe_is_fitted_exactly() {
        // Eight lights around a ring at 60° elevation, a tilted normal, albedo 0.4 and a lobe
        // of strength 0.2 at exponent 64: the fit recovers normal and strength.
        let lights: Vec<[f32; 3]> = (0..8)
            .map(|k| {
                let a = (k as f32 * 45.0 + 10.0).to_radians();
                [0.5 * a.cos(), 0.5 * a.sin(), 0.75f32.sqrt()]
            })
            .collect();
        let n = [0.25f32, -0.1, 1.0];
        let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let n = n.map(|c| c / norm);
        let intensity: Vec<f32> = lights
            .iter()
            .map(|s| 0.4 * (s[0] * n[0] + s[1] * n[1] + s[2] * n[2]) + 0.2 * lobes(*s, n)[2])
            .collect();
        let s = [0, 1, 2].map(|c| lights.iter().map(|s| s[c]).collect::<Vec<f32>>());
        let used = vec![true; 8];
        let pixel = Pixel {
            s: [&s[0], &s[1], &s[2]],
            intensity: &intensity,
            used: &used,
        };
        let start = [0.2f32, -0.05, 0.98];
        let lobe = (0..4)
            .filter_map(|shininess| pixel.fit(start, shininess))
            .min_by(|a, b| a.squared_error.total_cmp(&b.squared_error))
            .unwrap();
        assert_eq!(SHININESS[lobe.shininess], 64);
        let length = lobe.g.iter().map(|c| c * c).sum::<f32>().sqrt();
        let angle = (0..3)
            .map(|c| lobe.g[c] / length * n[c])
            .sum::<f32>()
            .min(1.0)
            .acos();
        assert!(angle.to_degrees() < 0.5, "{}°", angle.to_degrees());
        assert!((lobe.strength - 0.2).abs() < 0.02, "k_s {}", lobe.strength);
    }
}
