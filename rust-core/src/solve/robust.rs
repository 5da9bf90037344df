//! Robust calibrated photometric stereo: per pixel, shadows and highlights are rejected and
//! the normal is the least-squares fit to the observations that remain.
//!
//! The estimator is iteratively reweighted least squares with the Cauchy penalty
//! `ρ(r) = log(1 + (r/σ)²)` (Holland & Welsch, "Robust regression using iteratively reweighted
//! least-squares", Commun. Statist. 6(9), 1977), with the Lambertian model's own outliers
//! handled explicitly, as in the inlier selection of Wu et al. ("Robust photometric stereo via
//! low-rank matrix completion and recovery", ACCV 2010) and the sparse-error model of Ikehata
//! et al. ("Robust photometric stereo using sparse regression", CVPR 2012):
//!
//! 1. *Dark start.* Observations below [`DARK_FRACTION`] of the pixel's mean intensity are
//!    taken as shadowed and left out of the first fit.
//! 2. *Reweighting* ([`ITERATIONS`] rounds). From the current `g = ρn`, each observation's
//!    residual `r_k = I_k − s_k·g`; an observation whose predicted shading `s_k·n` is below
//!    [`MIN_SHADING`] lies in the attached shadow, where the linear model does not hold
//!    (`I = max(0, s·g)`), and gets weight 0; the others get the Cauchy weight
//!    `1/(1 + (r/σ)²)`. The scale `σ` is the weighted RMS residual of the previous fit, but at
//!    least [`MIN_RELATIVE_SCALE`]·|g| (so an exact fit does not reject noise).
//! 3. *Inliers.* The observations with `|r| ≤ INLIER_CUT·σ` outside the attached shadow are
//!    kept, and least squares on them alone is the result; their number is the pixel's kept
//!    count. If fewer than 3 survive, the reweighting's support is kept instead.
//!
//! Cast shadows (far darker than predicted) and highlights (far brighter) are both large
//! residuals, so both are rejected; a highlight that covers most observations of a pixel
//! cannot be told from the diffuse lobe, which is the method's limit. The light model only
//! enters through the per-pixel irradiance vectors `s_k`, so distant lights and near-field
//! LEDs are handled alike, with any number of lights ≥ 3.

use super::BlockWork;

/// Fraction of the pixel's mean intensity below which an observation is dark at the start.
pub const DARK_FRACTION: f32 = 0.1;
/// Predicted shading `s·n` below which an observation is in the attached shadow.
pub const MIN_SHADING: f32 = 0.02;
/// Reweighting rounds before the inliers are selected.
pub const ITERATIONS: usize = 6;
/// Smallest Cauchy scale, relative to `|g|`.
pub const MIN_RELATIVE_SCALE: f32 = 0.01;
/// Residuals beyond this many scales are outliers.
pub const INLIER_CUT: f32 = 2.5;

impl BlockWork {
    /// The robust `g` and 0/1 weights (inliers) of each pixel of the prepared block.
    #[inline(always)]
    pub(super) fn solve_robust(&mut self) {
        let w = self.width;
        let count = self.count;
        let mean = &mut self.sums[0][..w];
        mean.fill(0.0);
        for k in 0..count {
            for (m, i) in mean.iter_mut().zip(&self.intensity[k * w..(k + 1) * w]) {
                *m += i;
            }
        }
        let inverse_count = 1.0 / count as f32;
        for m in mean.iter_mut() {
            *m *= DARK_FRACTION * inverse_count;
        }
        for k in 0..count {
            let range = k * w..(k + 1) * w;
            for ((weight, i), m) in self.weights[range.clone()]
                .iter_mut()
                .zip(&self.intensity[range])
                .zip(&*mean)
            {
                *weight = if *i > *m { 1.0 } else { 0.0 };
            }
        }
        for round in 0..=ITERATIONS {
            self.solve_weighted();
            self.update_weights(round == ITERATIONS);
        }
        self.solve_weighted();
    }

    /// Residual scale of the current fit and new weights: Cauchy weights, or on the last round
    /// 0/1 inlier flags (falling back to the current support where fewer than 3 are inliers).
    #[inline(always)]
    fn update_weights(&mut self, select_inliers: bool) {
        let w = self.width;
        let [sx, sy, sz] = &self.s;
        let (gx, gy, gz) = (&self.g[0][..w], &self.g[1][..w], &self.g[2][..w]);
        let [squared, total, sigma, length, inliers, _, _, _, _, _, _] = &mut self.sums;
        let (squared, total, sigma) = (&mut squared[..w], &mut total[..w], &mut sigma[..w]);
        let (length, inliers) = (&mut length[..w], &mut inliers[..w]);
        squared.fill(0.0);
        total.fill(0.0);
        inliers.fill(0.0);
        for col in 0..w {
            length[col] = (gx[col] * gx[col] + gy[col] * gy[col] + gz[col] * gz[col]).sqrt();
        }
        for k in 0..self.count {
            let range = k * w..(k + 1) * w;
            let (sx, sy, sz) = (&sx[range.clone()], &sy[range.clone()], &sz[range.clone()]);
            let (intensity, weight) = (&self.intensity[range.clone()], &self.weights[range]);
            for col in 0..w {
                let error =
                    intensity[col] - (sx[col] * gx[col] + sy[col] * gy[col] + sz[col] * gz[col]);
                squared[col] += weight[col] * error * error;
                total[col] += weight[col];
            }
        }
        for col in 0..w {
            let rms = if total[col] > 0.0 {
                (squared[col] / total[col]).sqrt()
            } else {
                0.0
            };
            sigma[col] = rms.max(MIN_RELATIVE_SCALE * length[col]);
        }
        let cut_squared = INLIER_CUT * INLIER_CUT;
        for pass in 0..if select_inliers { 2 } else { 1 } {
            for k in 0..self.count {
                let range = k * w..(k + 1) * w;
                let (sx, sy, sz) = (&sx[range.clone()], &sy[range.clone()], &sz[range.clone()]);
                let (intensity, weight) =
                    (&self.intensity[range.clone()], &mut self.weights[range]);
                for col in 0..w {
                    let predicted = sx[col] * gx[col] + sy[col] * gy[col] + sz[col] * gz[col];
                    let error = (intensity[col] - predicted) / sigma[col];
                    let lit = predicted > MIN_SHADING * length[col];
                    let ratio = error * error;
                    if !select_inliers {
                        weight[col] = if lit { 1.0 / (1.0 + ratio) } else { 0.0 };
                    } else if pass == 0 {
                        inliers[col] += if lit && ratio <= cut_squared {
                            1.0
                        } else {
                            0.0
                        };
                    } else if inliers[col] >= 3.0 {
                        weight[col] = if lit && ratio <= cut_squared {
                            1.0
                        } else {
                            0.0
                        };
                    } else {
                        weight[col] = if weight[col] > 0.0 { 1.0 } else { 0.0 };
                    }
                }
            }
        }
    }
}
