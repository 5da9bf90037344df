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
//!    kept — except a highlight's tail: an observation brighter than predicted (`r > 0`) whose
//!    light lies within [`HIGHLIGHT_TAIL_DEG`] of the light of a lit observation beyond the cut
//!    on the bright side (`r > INLIER_CUT·σ`). A highlight is a lobe around the mirror
//!    direction, so the lights next to one that lit it brightly see its flank, brighter than the
//!    diffuse model by less than the cut. Least squares on the kept observations alone is the
//!    result (with the capture's shading offset, [`super::offset`]); their number is the
//!    pixel's kept count. Wherever fewer than 3 observations would remain, the current support
//!    is kept.
//!
//! The constants were chosen on the bunny and DiLiGenT measurements (`docs/methods/diligent.md`): a tighter
//! shading floor and the bright start helped most against highlights, the cut of 2σ against
//! cast shadows.
//!
//! Cast shadows (far darker than predicted) and highlights (far brighter) are both large
//! residuals, so both are rejected; a highlight that covers most observations of a pixel
//! cannot be told from the diffuse lobe, which is the method's limit. The light model only
//! enters through the per-pixel irradiance vectors `s_k`, so distant lights and near-field
//! LEDs are handled alike, with any number of lights ≥ 3.

use super::block::BlockWork;
use super::shadows::MIN_SHADING;

/// Fraction of the pixel's mean intensity below which an observation is dark at the start.
pub(crate) const DARK_FRACTION: f32 = 0.1;
/// Quantile of the pixel's intensities above which an observation is left out of the first fit.
pub(crate) const BRIGHT_QUANTILE: f32 = 0.75;
/// Reweighting rounds before the inliers are selected.
pub(crate) const ITERATIONS: usize = 6;
/// Smallest Cauchy scale, relative to `|g|`.
pub(crate) const MIN_RELATIVE_SCALE: f32 = 0.01;
/// Residuals beyond this many scales are outliers.
pub(crate) const INLIER_CUT: f32 = 2.0;
/// Lights closer than this, degrees, share a highlight's lobe (step 3 of the module doc).
/// Measured on DiLiGenT (96 lights) with 10, 15, 20 and 25°: cat 6.42, 6.39, 6.42 and 6.48°
/// (6.62° without), ball 1.98, 1.97, 1.96 and 1.97° (2.03°); the bunny's 50 lights move by at
/// most 0.03°. An 8-LED ring (lights about 20° apart and more) has no such pairs.
pub(crate) const HIGHLIGHT_TAIL_DEG: f32 = 15.0;

/// The ordered pairs `(k, j)`, `k ≠ j`, of lights whose `directions` (any length) are less than
/// [`HIGHLIGHT_TAIL_DEG`] apart.
pub(super) fn highlight_neighbours(directions: &[[f32; 3]]) -> Vec<(usize, usize)> {
    let unit: Vec<[f32; 3]> = directions
        .iter()
        .map(|d| {
            let length = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            d.map(|c| c / length)
        })
        .collect();
    let cos_limit = HIGHLIGHT_TAIL_DEG.to_radians().cos();
    let mut pairs = Vec::new();
    for (k, a) in unit.iter().enumerate() {
        for (j, b) in unit.iter().enumerate() {
            if k != j && a[0] * b[0] + a[1] * b[1] + a[2] * b[2] > cos_limit {
                pairs.push((k, j));
            }
        }
    }
    pairs
}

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
        self.solve_final();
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
                let lit = predicted > MIN_SHADING * length[col];
                // The last round keeps the signed residual (no Cauchy weight follows), and marks
                // an unlit one 0 so that only lit bright outliers pass for highlights.
                ratio[col] = match (select_inliers, lit) {
                    (false, _) => error * error,
                    (true, true) => error,
                    (true, false) => 0.0,
                };
                let accepted_here = lit && error * error <= cut_squared;
                accept[col] = if accepted_here { 1.0 } else { 0.0 };
                accepted[col] += accept[col];
            }
        }
        if select_inliers {
            for &(k, j) in &self.highlight_neighbours {
                let (tail, bright) = (&ratios[k * w..(k + 1) * w], &ratios[j * w..(j + 1) * w]);
                let accept = &mut accepts[k * w..(k + 1) * w];
                // Branch-free, so the loop vectorises: `accept` is 0 or 1.
                for col in 0..w {
                    let flank =
                        (accept[col] > 0.0) & (tail[col] > 0.0) & (bright[col] > INLIER_CUT);
                    let dropped = f32::from(u8::from(flank));
                    accept[col] -= dropped;
                    accepted[col] -= dropped;
                }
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

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::*;
    use crate::lights::LightModel;
    use crate::solve::tests::linear_capture;
    use crate::solve::{solve, Solver};

    #[test]
    fn neighbours_are_the_pairs_of_lights_closer_than_the_tail_angle_whatever_their_lengths() {
        let at = |elevation_deg: f32, length: f32| {
            let e = elevation_deg.to_radians();
            [e.cos() * length, 0.0, e.sin() * length]
        };
        // 10° and 14° apart; every other pair 20° or more.
        let lights = [at(90.0, 1.0), at(80.0, 3.0), at(60.0, 0.5), at(46.0, 2.0)];
        assert_eq!(
            highlight_neighbours(&lights),
            vec![(0, 1), (1, 0), (2, 3), (3, 2)]
        );
    }

    /// Distant lights about 12° apart on five rings (40–80° elevation) and the zenith.
    fn dense_lights() -> Vec<Vector3<f64>> {
        let mut directions = vec![Vector3::z()];
        for (elevation, count) in [(40.0f64, 24), (50.0, 20), (60.0, 15), (70.0, 10), (80.0, 5)] {
            for k in 0..count {
                let azimuth = (k as f64 + 0.5 * (elevation / 10.0 % 2.0)) / count as f64 * 360.0;
                let (e, a) = (elevation.to_radians(), azimuth.to_radians());
                directions.push(Vector3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin()));
            }
        }
        directions
    }

    #[test]
    fn a_highlights_flank_below_the_cut_is_dropped_with_its_peak() {
        // A flat, tilted Lambertian patch (albedo 0.5) with a Gaussian highlight lobe of
        // width 8° around the mirror direction of the view: the light nearest it far brighter
        // than diffuse, its neighbours a few per cent.
        let directions = dense_lights();
        let normal = Vector3::new(0.25, -0.15, 1.0).normalize();
        let mirror = 2.0 * normal.z * normal - Vector3::z();
        let intensity = |l: &Vector3<f64>| {
            let lobe = 0.3 * (-(l.angle(&mirror).to_degrees() / 8.0).powi(2)).exp();
            (0.5 * normal.dot(l)).max(0.0) + lobe
        };
        let (width, height) = (4, 3);
        let frames = directions
            .iter()
            .map(|l| vec![intensity(l) as f32; width * height])
            .collect();
        let lights = LightModel::Distant {
            directions: directions.clone(),
        };
        let capture = linear_capture(lights, (width, height), frames, 1);
        let solution = solve(&capture, Solver::named("robust").unwrap(), None).unwrap();
        let [x, y, z] = solution.normals.as_slice()[0];
        let error = (Vector3::new(x as f64, y as f64, z as f64).dot(&normal))
            .min(1.0)
            .acos()
            .to_degrees();
        // Lit (s·n ≥ 0.2) and within 1 % of the diffuse value: what an exact fit keeps.
        let clean = directions
            .iter()
            .filter(|l| normal.dot(l) >= MIN_SHADING as f64)
            .filter(|l| intensity(l) <= 1.01 * 0.5 * normal.dot(l))
            .count();
        let kept = solution.kept.as_slice()[0] as usize;
        eprintln!("error {error:.4}°, kept {kept} of {} clean", clean);
        assert!(error < 0.05, "normal error {error:.4}°");
        assert!(kept <= clean, "kept {kept} observations, {clean} clean");
    }
}
