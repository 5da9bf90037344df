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
//! 1. *Start.* Observations below [`DARK_FRACTION`] of the pixel's mean intensity (shadows)
//!    and above its [`BRIGHT_QUANTILE`] (the likeliest highlights) are left out of the first
//!    fit, so that the reweighting starts near the diffuse solution.
//! 2. *Reweighting* ([`ITERATIONS`] rounds). From the current `g = ρn`, each observation's
//!    residual `r_k = I_k − s_k·g`; an observation whose predicted shading `s_k·n` is below
//!    [`MIN_SHADING`] lies in or near the attached shadow, where the linear model does not hold
//!    (`I = max(0, s·g)`) and soft shadows and interreflections dominate, and gets weight 0; the
//!    others get the Cauchy weight
//!    `1/(1 + (r/σ)²)`. The scale `σ` is the weighted RMS residual of the previous fit, but at
//!    least [`MIN_RELATIVE_SCALE`]·|g| (so an exact fit does not reject noise).
//! 3. *Inliers.* The observations with `|r| ≤ INLIER_CUT·σ` outside the attached shadow are
//!    kept, and least squares on them alone is the result; their number is the pixel's kept
//!    count. Wherever fewer than 3 observations would remain, the current support is kept.
//!
//! The constants were chosen on the bunny and DiLiGenT measurements (README): a tighter
//! shading floor and the bright start helped most against highlights, the cut of 2σ against
//! cast shadows.
//!
//! Cast shadows (far darker than predicted) and highlights (far brighter) are both large
//! residuals, so both are rejected; a highlight that covers most observations of a pixel
//! cannot be told from the diffuse lobe, which is the method's limit. The light model only
//! enters through the per-pixel irradiance vectors `s_k`, so distant lights and near-field
//! LEDs are handled alike, with any number of lights ≥ 3.

use super::BlockWork;

/// Fraction of the pixel's mean intensity below which an observation is dark at the start.
pub const DARK_FRACTION: f32 = 0.1;
/// Quantile of the pixel's intensities above which an observation is left out of the first fit.
pub const BRIGHT_QUANTILE: f32 = 0.75;
/// Predicted shading `s·n` below which an observation is taken as (near) the attached shadow.
pub const MIN_SHADING: f32 = 0.2;
/// Reweighting rounds before the inliers are selected.
pub const ITERATIONS: usize = 6;
/// Smallest Cauchy scale, relative to `|g|`.
pub const MIN_RELATIVE_SCALE: f32 = 0.01;
/// Residuals beyond this many scales are outliers.
pub const INLIER_CUT: f32 = 2.0;

impl BlockWork {
    /// The robust `g` and 0/1 weights (inliers) of each pixel of the prepared block.
    #[inline(always)]
    pub(super) fn solve_robust(&mut self) {
        let (w, count) = (self.width, self.count);
        let rank = (BRIGHT_QUANTILE * (count - 1) as f32).round() as usize;
        let mut column = std::mem::take(&mut self.sorted);
        column.resize(count, 0.0);
        for col in 0..w {
            for (k, value) in column.iter_mut().enumerate() {
                *value = self.intensity[k * w + col];
            }
            let mean = column.iter().sum::<f32>() / count as f32;
            let bright = *column.select_nth_unstable_by(rank, f32::total_cmp).1;
            for k in 0..count {
                let i = self.intensity[k * w + col];
                self.weights[k * w + col] = if i > DARK_FRACTION * mean && i <= bright {
                    1.0
                } else {
                    0.0
                };
            }
        }
        self.sorted = column;
        for round in 0..=ITERATIONS {
            self.solve_weighted();
            self.update_weights(round == ITERATIONS);
        }
        self.solve_weighted();
    }

    /// Residual scale of the current fit and new weights: Cauchy weights, or on the last round
    /// 0/1 inlier flags. A pixel with fewer than 3 lit observations (or inliers) keeps its
    /// current support instead, so its fit never loses rank.
    #[inline(always)]
    fn update_weights(&mut self, select_inliers: bool) {
        let w = self.width;
        let [sx, sy, sz] = &self.s;
        let (gx, gy, gz) = (&self.g[0][..w], &self.g[1][..w], &self.g[2][..w]);
        let [squared, total, sigma, length, accepted, _, _, _, _, _, _] = &mut self.sums;
        let (squared, total, sigma) = (&mut squared[..w], &mut total[..w], &mut sigma[..w]);
        let (length, accepted) = (&mut length[..w], &mut accepted[..w]);
        squared.fill(0.0);
        total.fill(0.0);
        accepted.fill(0.0);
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
        // Observation k's standardised squared residual, and whether it is accepted: lit, and
        // on the last round also within the inlier cut. One pass over the lights computes both
        // (and counts the accepted per pixel), a second sets the weights from them.
        let cut_squared = if select_inliers {
            INLIER_CUT * INLIER_CUT
        } else {
            f32::INFINITY
        };
        let (ratios, accepts) = (&mut self.ratios, &mut self.accepts);
        for k in 0..self.count {
            let range = k * w..(k + 1) * w;
            let (sx, sy, sz) = (&sx[range.clone()], &sy[range.clone()], &sz[range.clone()]);
            let intensity = &self.intensity[range.clone()];
            let (ratio, accept) = (&mut ratios[range.clone()], &mut accepts[range]);
            for col in 0..w {
                let predicted = sx[col] * gx[col] + sy[col] * gy[col] + sz[col] * gz[col];
                let error = (intensity[col] - predicted) / sigma[col];
                ratio[col] = error * error;
                let accepted_here =
                    predicted > MIN_SHADING * length[col] && ratio[col] <= cut_squared;
                accept[col] = if accepted_here { 1.0 } else { 0.0 };
                accepted[col] += accept[col];
            }
        }
        for k in 0..self.count {
            let range = k * w..(k + 1) * w;
            let (ratio, accept) = (&ratios[range.clone()], &accepts[range.clone()]);
            let weight = &mut self.weights[range];
            for col in 0..w {
                let member = if accepted[col] >= 3.0 {
                    accept[col] > 0.0
                } else {
                    weight[col] > 0.0
                };
                weight[col] = match (member, select_inliers) {
                    (false, _) => 0.0,
                    (true, true) => 1.0,
                    (true, false) => 1.0 / (1.0 + ratio[col]),
                };
            }
        }
    }
}
