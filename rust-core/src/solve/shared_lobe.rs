//! One Blinn–Phong lobe shared by the near-grey pixels of a capture: its strength `k_s` and
//! exponent `α` estimated from a sample of the pixels, then every pixel's normal fitted with
//! that lobe fixed — the shared-BRDF assumption of Goldman, Curless, Hertzmann & Seitz ("Shape
//! and spatially-varying BRDFs from photometric stereo", ICCV 2005) and Shi et al. 2014, with
//! the parametric lobe of [`super::specular`].
//!
//! **Why.** With every LED at one elevation, a per-pixel lobe strength trades off against
//! `g_z` (see [`super::specular`]): the lobe of a facet facing the camera is about equal in all
//! images. A strength shared across pixels of different albedo and slope is pinned down by the
//! slopes, where the lobe varies over the azimuths, and then removes that confound everywhere.
//! On the rendered near-grey abrasive, the true lobe fixed gives 0.36° where the per-pixel fit
//! gives 5.6° (0.4 @ 40).
//!
//! **Estimation** ([`estimate`]). Over the sampled pixels' unshadowed observations
//! ([`LobeSample`]) and for each exponent of [`EXPONENTS`], alternate [`ROUNDS`] times: the
//! strength by linear least squares with every pixel's `g` eliminated (each pixel's lobe column
//! projected off the span of its irradiance vectors), then each pixel's `g` by Gauss–Newton
//! with that lobe ([`fit_fixed`]), keeping the round with the least total squared residual (the
//! alternation is not monotone: taking the last round instead made the result depend on the
//! number of rounds, 0.62° with 4 and 1.50° with 8 on the abrasive at 0.4 @ 40; keeping the
//! best gives 0.65° and 0.64°). The exponent with the least total squared residual wins,
//! refined to the vertex of the parabola through it and its neighbours in `log α` when that
//! fits better still (the grid's √2 steps alone left 32 for a rendered 40, and 1.9° instead of
//! 0.6°). The lobe is kept when it explains the sample significantly (F statistic of its two parameters
//! over [`MIN_SHARED_F`]) and its peak `k_s` is at least [`MIN_LOBE`] of the
//! median `|g|`.
//!
//! **Per pixel** ([`fit_fixed_from_starts`]: the robust normal and [`STARTS`], each screened by
//! [`SCREEN_STEPS`] Gauss–Newton steps, the best taken to [`STEPS`]). With the lobe fixed the
//! model has the three unknowns of `g` only, like Lambertian least squares on the same
//! observations. The pixel takes the shared lobe unless Lambertian least squares has a
//! significantly smaller squared residual (the F margin of [`super::specular::MIN_LOBE_F`]) or
//! its own lobe fit a far smaller one ([`MIN_OWN_LOBE_F`]), which is what a patch of another
//! material shows; where the highlight is weak the models fit alike, and only the shared lobe is
//! unbiased there (requiring it to beat Lambertian outright left the abrasive at 0.95° and 73 %
//! instead of 0.55° and 25 %, before the best-round rule).
//! Several starts matter: from the robust normal alone, a broad lobe leaves a tenth of the pixels
//! in a wrong local minimum (the true lobe fixed: 4.35° instead of 0.36°).
//!
//! Measured on the renders of `sim::glossy` (640 × 480, one ring): the near-grey abrasive from
//! 2.93° / 290 % (normals / heights after plane removal, per-pixel lobe) to 0.39° / 3 % at
//! 0.3 @ 60, and from 5.58° / 507 % to 0.43° / 6 % at 0.4 @ 40.

// Lane-indexed loops over structure-of-arrays chunks, as in `specular`.
#![allow(clippy::needless_range_loop)]

use rayon::prelude::*;

use crate::lights::LightModel;

use super::lanes::{
    cholesky_solve, irradiance_and_half, lambertian_squared_error, Chunk, LANES, MIN_LOBE,
};

/// A lobe `k_s·E·max(0, n·ĥ)^α` shared by the near-grey pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SharedLobe {
    /// `k_s`, in luminance per unit irradiance.
    pub strength: f32,
    /// `α`.
    pub shininess: f32,
}

/// A sampled pixel: its unshadowed observations and its robust `g`.
#[derive(Clone)]
pub(super) struct LobeSample {
    pub(super) chunks: Vec<Chunk>,
    pub(super) g: [f32; 3],
}

/// Smallest F statistic `(RSS_shared − RSS_own)·(m − 4)/RSS_own` of a pixel's own lobe (free
/// strength, [`super::specular::SHININESS`]) against the shared one for the pixel to leave the
/// shared lobe: the 99.9 % point of F(1, 4) (8 lights, 4 unknowns), where the Lambertian margin
/// is [`super::specular::MIN_LOBE_F`]'s 95 %. At 95 %, noise alone moved 6–8 % of the abrasive's
/// pixels onto their own lobe, which one ring confounds with `g_z`: their normals, tilted away
/// from the centre of the field, bowed the heights to 35 % and 13 % of the relief (0.4 @ 40 and
/// 0.3 @ 60, 640 × 480) instead of 6 % and 3 %.
pub(crate) const MIN_OWN_LOBE_F: f32 = 74.0;

/// Exponents tried, √2 apart.
pub(crate) const EXPONENTS: [f32; 11] = [
    8.0, 11.3, 16.0, 22.6, 32.0, 45.3, 64.0, 90.5, 128.0, 181.0, 256.0,
];
/// Alternations of strength and normals per exponent.
pub(crate) const ROUNDS: usize = 4;
/// Gauss–Newton steps of a fixed-lobe fit.
pub(crate) const STEPS: usize = 6;
/// Of those, the steps after which the starts are compared.
pub(crate) const SCREEN_STEPS: usize = 2;
/// Smallest F statistic of the shared lobe's two parameters over the sample.
pub(crate) const MIN_SHARED_F: f64 = 8.0;
/// Starting normals of a pixel's fixed-lobe fit besides its robust one: facing the camera and
/// tilted 17° along ±x and ±y.
pub(crate) const STARTS: [[f32; 3]; 5] = [
    [0.0, 0.0, 1.0],
    [0.3, 0.0, 0.954],
    [-0.3, 0.0, 0.954],
    [0.0, 0.3, 0.954],
    [0.0, -0.3, 0.954],
];

/// Whether the shared lobe is estimated for `model`: near-field LEDs (the scanner, whose
/// capture is a patch of one material) standing at one elevation as seen from the field's
/// centre (spread at most [`ONE_ELEVATION_DEG`]) — the devices whose per-pixel lobe is
/// confounded with `g_z`. Distant lights are left to the per-pixel lobe: on DiLiGenT's
/// 8-light ring subsets the shared Blinn–Phong lobe made the ball worse (2.07° → 2.29°; the
/// cat 6.91° → 6.80°), and with lights at many elevations the per-pixel lobe is not confounded.
pub(crate) fn applies_to(model: &LightModel) -> bool {
    if !model.is_near_field() {
        return false;
    }
    let elevations: Vec<f64> = (0..model.len())
        .map(|k| {
            let s = model.irradiance(k, 0.0, 0.0);
            (s.z / s.norm()).clamp(-1.0, 1.0).asin().to_degrees()
        })
        .collect();
    let (low, high) = elevations
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), e| {
            (l.min(*e), h.max(*e))
        });
    high - low <= ONE_ELEVATION_DEG
}

/// Largest spread of the lights' elevations that counts as one elevation, degrees.
pub(crate) const ONE_ELEVATION_DEG: f64 = 10.0;

/// The highlight `k_s·E·max(0, n·ĥ)^α` of `lobe` for irradiance vector `s` and normal `n`.
pub(super) fn highlight(s: [f32; 3], n: [f32; 3], lobe: SharedLobe) -> f32 {
    let (e, half) = irradiance_and_half(s);
    let c = half[0] * n[0] + half[1] * n[1] + half[2] * n[2];
    if c > 0.0 {
        lobe.strength * e * c.powf(lobe.shininess)
    } else {
        0.0
    }
}

/// `c = n·ĥ` and the lobe `E·max(0, c)^α` of each lane.
#[inline(always)]
fn lobes(chunk: &Chunk, n: [f32; 3], shininess: f32) -> ([f32; LANES], [f32; LANES]) {
    let (mut c, mut b) = ([0f32; LANES], [0f32; LANES]);
    for lane in 0..LANES {
        let half = chunk.half(lane);
        c[lane] = half[0] * n[0] + half[1] * n[1] + half[2] * n[2];
        b[lane] = if c[lane] > 0.0 {
            chunk.irradiance[lane] * c[lane].powf(shininess)
        } else {
            0.0
        };
    }
    (c, b)
}

/// `g` of the observations `chunks` with `lobe` fixed, by `steps` Gauss–Newton steps from
/// `start`, and its squared residual; `None` if a step's system is singular.
pub(super) fn fit_fixed(
    chunks: &[Chunk],
    start: [f32; 3],
    lobe: SharedLobe,
    steps: usize,
) -> Option<([f32; 3], f32)> {
    let mut g = start;
    let mut step = 0;
    loop {
        let length = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        if length <= 0.0 {
            return None;
        }
        let n = g.map(|c| c / length);
        let (mut a, mut rhs, mut squared) = ([[0f32; 3]; 3], [0f32; 3], 0f32);
        // ∂b/∂g = E·α·c^(α−1)·(ĥ − c·n)/|g| = b·α/c·(ĥ − c·n)/|g|.
        let gain = lobe.strength * lobe.shininess / length;
        for chunk in chunks {
            let (c, b) = lobes(chunk, n, lobe.shininess);
            for lane in 0..LANES {
                let (s, half) = (chunk.vector(lane), chunk.half(lane));
                let r = chunk.intensity[lane]
                    - (s[0] * g[0] + s[1] * g[1] + s[2] * g[2])
                    - lobe.strength * b[lane];
                squared += r * r;
                let slope = if c[lane] > 0.0 {
                    gain * b[lane] / c[lane]
                } else {
                    0.0
                };
                let row = [0, 1, 2].map(|i| s[i] + slope * (half[i] - c[lane] * n[i]));
                for i in 0..3 {
                    for j in i..3 {
                        a[i][j] += row[i] * row[j];
                    }
                    rhs[i] += row[i] * r;
                }
            }
        }
        if step == steps {
            return Some((g, squared));
        }
        let delta = cholesky_solve(&a, rhs)?;
        for c in 0..3 {
            g[c] += delta[c];
        }
        step += 1;
    }
}

/// The fixed-lobe fit from the best of `start` and [`STARTS`] scaled to `|start|`: each
/// screened by [`SCREEN_STEPS`] steps, the one with the least residual then taken to [`STEPS`].
pub(super) fn fit_fixed_from_starts(
    chunks: &[Chunk],
    start: [f32; 3],
    lobe: SharedLobe,
) -> Option<([f32; 3], f32)> {
    let length = (start[0] * start[0] + start[1] * start[1] + start[2] * start[2]).sqrt();
    let (screened, _) = std::iter::once(start)
        .chain(STARTS.iter().map(|n| n.map(|c| c * length)))
        .filter_map(|g| fit_fixed(chunks, g, lobe, SCREEN_STEPS))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    fit_fixed(chunks, screened, lobe, STEPS - SCREEN_STEPS)
}

/// The strength that minimises the squared residual of `samples` with their normals `g` fixed
/// inside the lobe of exponent `shininess`, each pixel's `g` eliminated (at least 0).
fn strength_for(samples: &[LobeSample], normals: &[[f32; 3]], shininess: f32) -> f32 {
    let (mut numerator, mut denominator) = (0f64, 0f64);
    for (sample, g) in samples.iter().zip(normals) {
        if let Some((u, v)) = projection(sample, *g, shininess) {
            numerator += u;
            denominator += v;
        }
    }
    if denominator > 0.0 {
        (numerator / denominator).max(0.0) as f32
    } else {
        0.0
    }
}

/// `(b⊥ᵀI, b⊥ᵀb⊥)` of one sample: its lobe column `b` of exponent `shininess` at the normal of
/// `g`, projected off the span of its irradiance vectors `S` (`b⊥ = b − S (SᵀS)⁻¹ Sᵀb`);
/// `None` if `S` does not have full rank.
fn projection(sample: &LobeSample, g: [f32; 3], shininess: f32) -> Option<(f64, f64)> {
    let length = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    let n = g.map(|c| c / length);
    // Sᵀ S, Sᵀ b and Sᵀ I over the pixel's observations, and bᵀb, bᵀI.
    let (mut a, mut sb, mut si, mut bb, mut bi) =
        ([[0f32; 3]; 3], [0f32; 3], [0f32; 3], 0f32, 0f32);
    for chunk in &sample.chunks {
        let (_, b) = lobes(chunk, n, shininess);
        for lane in 0..LANES {
            let (s, i) = (chunk.vector(lane), chunk.intensity[lane]);
            for r in 0..3 {
                for c in r..3 {
                    a[r][c] += s[r] * s[c];
                }
                sb[r] += s[r] * b[lane];
                si[r] += s[r] * i;
            }
            bb += b[lane] * b[lane];
            bi += b[lane] * i;
        }
    }
    // b⊥ᵀb⊥ = bᵀb − (Sᵀb)ᵀx, b⊥ᵀI = bᵀI − xᵀSᵀI, x = (SᵀS)⁻¹Sᵀb.
    let x = cholesky_solve(&a, sb)?;
    let dot = |u: [f32; 3], v: [f32; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    Some(((bi - dot(x, si)) as f64, (bb - dot(x, sb)) as f64))
}

/// The lobe shared by `samples`, if they support one (see the module doc).
pub(super) fn estimate(samples: &[LobeSample]) -> Option<SharedLobe> {
    if samples.len() < 16 {
        return None;
    }
    let observations: usize = samples
        .iter()
        .map(|s| {
            s.chunks
                .iter()
                .map(|c| c.irradiance.iter().filter(|e| **e > 0.0).count())
                .sum::<usize>()
        })
        .sum();
    let lambertian: f64 = samples
        .iter()
        .filter_map(|s| lambertian_squared_error(&s.chunks).map(f64::from))
        .sum();
    let fit_exponent = |shininess: f32| {
        let mut normals: Vec<[f32; 3]> = samples.iter().map(|s| s.g).collect();
        let mut lobe = SharedLobe {
            strength: 0.0,
            shininess,
        };
        let mut kept = (lobe, f64::INFINITY);
        for round in 0..ROUNDS {
            lobe.strength = strength_for(samples, &normals, shininess);
            let total: f64 = samples
                .par_iter()
                .zip(normals.par_iter_mut())
                .map(|(sample, g)| {
                    let fit = if round == 0 {
                        fit_fixed_from_starts(&sample.chunks, *g, lobe)
                    } else {
                        fit_fixed(&sample.chunks, *g, lobe, STEPS)
                    };
                    match fit {
                        Some((fitted, error)) => {
                            *g = fitted;
                            error as f64
                        }
                        None => f64::INFINITY,
                    }
                })
                .sum();
            if total < kept.1 {
                kept = (lobe, total);
            }
        }
        kept
    };
    let fits: Vec<(SharedLobe, f64)> = EXPONENTS.iter().map(|&a| fit_exponent(a)).collect();
    let at = (0..fits.len()).min_by(|&i, &j| fits[i].1.total_cmp(&fits[j].1))?;
    let mut best = fits[at];
    // Between grid exponents: the vertex of the parabola through the best and its neighbours,
    // in log α (the grid's steps are equal there).
    if (1..fits.len() - 1).contains(&at) {
        let (before, here, after) = (fits[at - 1].1, fits[at].1, fits[at + 1].1);
        let curvature = before - 2.0 * here + after;
        if curvature > 0.0 && curvature.is_finite() {
            let step = (EXPONENTS[at + 1] / EXPONENTS[at]).ln() as f64;
            let offset = 0.5 * step * (before - after) / curvature;
            let refined = fit_exponent((EXPONENTS[at].ln() as f64 + offset).exp() as f32);
            if refined.1 < best.1 {
                best = refined;
            }
        }
    }
    let (lobe, error) = best;
    let spare = observations.saturating_sub(3 * samples.len() + 2) as f64;
    let f = (lambertian - error) / 2.0 / (error / spare.max(1.0));
    let mut lengths: Vec<f32> = samples
        .iter()
        .map(|s| (s.g[0] * s.g[0] + s.g[1] * s.g[1] + s.g[2] * s.g[2]).sqrt())
        .collect();
    let middle = lengths.len() / 2;
    let median = *lengths.select_nth_unstable_by(middle, f32::total_cmp).1;
    (f > MIN_SHARED_F && lobe.strength >= MIN_LOBE * median).then_some(lobe)
}

/// At most this many sampled pixels (evenly spread over the sample) enter [`estimate_jointly`].
pub(crate) const JOINT_MAX_SAMPLES: usize = 768;

/// The sums over the samples of `(u, v) = (b⊥ᵀI, b⊥ᵀb⊥)` ([`projection`]) of the lobe of
/// exponent `shininess` at the normals `normals`.
fn projections(samples: &[LobeSample], normals: &[[f32; 3]], shininess: f32) -> (f64, f64) {
    samples
        .par_iter()
        .zip(normals.par_iter())
        .map(|(sample, g)| projection(sample, *g, shininess).unwrap_or((0.0, 0.0)))
        .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// Iterations of the joint Gauss–Newton of [`estimate_jointly`].
pub(crate) const JOINT_ITERATIONS: usize = 12;

/// One sample's linearisation at `g` for the lobe `(k, ln α)`: `(A, B, C, r_g, r_θ, e)` with
/// `A = J_gᵀJ_g`, `B = J_gᵀJ_θ`, `C = J_θᵀJ_θ`, `r_g = J_gᵀr`, `r_θ = J_θᵀr`, `e = rᵀr`.
#[allow(clippy::type_complexity)]
fn linearise(
    chunks: &[Chunk],
    g: [f32; 3],
    strength: f32,
    shininess: f32,
) -> (
    [[f64; 3]; 3],
    [[f64; 2]; 3],
    [[f64; 2]; 2],
    [f64; 3],
    [f64; 2],
    f64,
) {
    let length = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt().max(1e-12);
    let n = g.map(|c| c / length);
    let (mut a, mut b, mut c, mut rg, mut rt, mut e) = (
        [[0f64; 3]; 3],
        [[0f64; 2]; 3],
        [[0f64; 2]; 2],
        [0f64; 3],
        [0f64; 2],
        0f64,
    );
    for chunk in chunks {
        let (cos, lobe) = lobes(chunk, n, shininess);
        for lane in 0..LANES {
            let (s, half) = (chunk.vector(lane), chunk.half(lane));
            let r = (chunk.intensity[lane]
                - (s[0] * g[0] + s[1] * g[1] + s[2] * g[2])
                - strength * lobe[lane]) as f64;
            let slope = if cos[lane] > 0.0 {
                strength * shininess * lobe[lane] / cos[lane] / length
            } else {
                0.0
            };
            let jg = [0, 1, 2].map(|i| (s[i] + slope * (half[i] - cos[lane] * n[i])) as f64);
            // ∂/∂k = b; ∂/∂ln α = k·b·α·ln c.
            let jt = [
                lobe[lane] as f64,
                if cos[lane] > 0.0 {
                    (strength * lobe[lane] * shininess * cos[lane].ln()) as f64
                } else {
                    0.0
                },
            ];
            for i in 0..3 {
                for j in 0..3 {
                    a[i][j] += jg[i] * jg[j];
                }
                for j in 0..2 {
                    b[i][j] += jg[i] * jt[j];
                }
                rg[i] += jg[i] * r;
            }
            for i in 0..2 {
                for j in 0..2 {
                    c[i][j] += jt[i] * jt[j];
                }
                rt[i] += jt[i] * r;
            }
            e += r * r;
        }
    }
    (a, b, c, rg, rt, e)
}

fn solve3(a: &[[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let m = nalgebra::Matrix3::from_fn(|i, j| a[i][j]);
    m.cholesky().map(|ch| {
        let x = ch.solve(&nalgebra::Vector3::from(b));
        [x[0], x[1], x[2]]
    })
}

/// The shared lobe of the sampled pixels by one least-squares fit of every sample's `g` and the
/// lobe's `(k_s, ln α)` together: Levenberg–Marquardt (damping on the diagonal, ×10 on a
/// rejected step, ÷3 on an accepted one) over at most [`JOINT_MAX_SAMPLES`] samples and
/// [`JOINT_ITERATIONS`] iterations, each step's 3 × 3 blocks of the normals eliminated by the
/// Schur complement so that only the lobe's 2 × 2 system couples them (the bundle-adjustment
/// reduction, Triggs et al. 2000, "Bundle adjustment — a modern synthesis"). It starts from the
/// exponent of `8 · 2^i` (i < 7) whose variable-projection error at the samples' robust normals
/// is least, with its strength. Unlike the alternation of [`estimate`], every step lowers the
/// joint error, and it costs a few milliseconds. The lobe is kept on the F test and peak of
/// [`estimate`].
pub(crate) fn estimate_jointly(all: &[LobeSample]) -> Option<SharedLobe> {
    let stride = all.len().div_ceil(JOINT_MAX_SAMPLES).max(1);
    let samples: Vec<LobeSample> = all.iter().step_by(stride).cloned().collect();
    if samples.len() < 16 {
        return None;
    }
    let observations: usize = samples
        .iter()
        .map(|s| {
            s.chunks
                .iter()
                .map(|c| c.irradiance.iter().filter(|e| **e > 0.0).count())
                .sum::<usize>()
        })
        .sum();
    let lambertian: f64 = samples
        .iter()
        .filter_map(|s| lambertian_squared_error(&s.chunks).map(f64::from))
        .sum();
    let mut normals: Vec<[f32; 3]> = samples.iter().map(|s| s.g).collect();
    // Start: the exponent of the coarse grid whose variable-projection error at the Lambertian
    // normals is least, with its strength.
    let (mut strength, mut shininess) = (0f32, 32f32);
    let mut least = f64::INFINITY;
    for i in 0..7 {
        let a = 8.0 * 2f32.powi(i);
        let (u, v) = projections(&samples, &normals, a);
        if v > 0.0 && u > 0.0 && lambertian - u * u / v < least {
            least = lambertian - u * u / v;
            strength = (u / v) as f32;
            shininess = a;
        }
    }
    if strength <= 0.0 {
        return None;
    }
    let total_error = |normals: &[[f32; 3]], k: f32, a: f32| -> f64 {
        samples
            .par_iter()
            .zip(normals.par_iter())
            .map(|(s, g)| linearise(&s.chunks, *g, k, a).5)
            .sum()
    };
    let mut error = total_error(&normals, strength, shininess);
    let mut damping = 1e-3f64;
    for _ in 0..JOINT_ITERATIONS {
        let parts: Vec<_> = samples
            .par_iter()
            .zip(normals.par_iter())
            .map(|(s, g)| linearise(&s.chunks, *g, strength, shininess))
            .collect();
        // Schur complement on θ = (k, ln α).
        let (mut sm, mut st) = ([[0f64; 2]; 2], [0f64; 2]);
        let mut solved = Vec::with_capacity(parts.len());
        for (a, b, c, rg, rt, _) in &parts {
            let mut a = *a;
            for i in 0..3 {
                a[i][i] *= 1.0 + damping;
            }
            let cols = [
                solve3(&a, [b[0][0], b[1][0], b[2][0]]),
                solve3(&a, [b[0][1], b[1][1], b[2][1]]),
                solve3(&a, *rg),
            ];
            let (Some(x0), Some(x1), Some(xr)) = (cols[0], cols[1], cols[2]) else {
                solved.push(None);
                continue;
            };
            let x = [x0, x1];
            for i in 0..2 {
                for j in 0..2 {
                    sm[i][j] += c[i][j] - (0..3).map(|r| b[r][i] * x[j][r]).sum::<f64>();
                }
                st[i] += rt[i] - (0..3).map(|r| b[r][i] * xr[r]).sum::<f64>();
            }
            solved.push(Some((x, xr)));
        }
        for i in 0..2 {
            sm[i][i] *= 1.0 + damping;
        }
        let det = sm[0][0] * sm[1][1] - sm[0][1] * sm[1][0];
        if det.abs() < 1e-300 {
            break;
        }
        let dt = [
            (sm[1][1] * st[0] - sm[0][1] * st[1]) / det,
            (sm[0][0] * st[1] - sm[1][0] * st[0]) / det,
        ];
        let candidate: Vec<[f32; 3]> = normals
            .iter()
            .zip(&solved)
            .map(|(g, s)| match s {
                Some((x, xr)) => {
                    let d = [0, 1, 2].map(|r| xr[r] - x[0][r] * dt[0] - x[1][r] * dt[1]);
                    [g[0] + d[0] as f32, g[1] + d[1] as f32, g[2] + d[2] as f32]
                }
                None => *g,
            })
            .collect();
        let (k, a) = (
            (strength as f64 + dt[0]).max(0.0) as f32,
            (shininess as f64 * dt[1].clamp(-1.0, 1.0).exp()).clamp(1.0, 2048.0) as f32,
        );
        let new_error = total_error(&candidate, k, a);
        if new_error < error {
            normals = candidate;
            strength = k;
            shininess = a;
            let gain = (error - new_error) / error;
            error = new_error;
            damping = (damping / 3.0).max(1e-6);
            if gain < 1e-6 {
                break;
            }
        } else {
            damping *= 10.0;
        }
    }
    let lobe = SharedLobe {
        strength,
        shininess,
    };
    let spare = observations.saturating_sub(3 * samples.len() + 2) as f64;
    let f = (lambertian - error) / 2.0 / (error / spare.max(1.0));
    let mut lengths: Vec<f32> = samples
        .iter()
        .map(|s| (s.g[0] * s.g[0] + s.g[1] * s.g[1] + s.g[2] * s.g[2]).sqrt())
        .collect();
    let middle = lengths.len() / 2;
    let median = *lengths.select_nth_unstable_by(middle, f32::total_cmp).1;
    (f > MIN_SHARED_F && lobe.strength >= MIN_LOBE * median).then_some(lobe)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lights::Ring;
    use crate::rng::Rng;
    use crate::solve::lanes::chunks_of;
    use crate::solve::specular::tests::{angle_deg, ring_lights as ring};

    /// A pixel of albedo `albedo` and normal `n` under the ring with `lobe`, plus noise `sigma`:
    /// its observations, by an independent evaluation of the model in f64.
    fn observations(
        n: [f32; 3],
        albedo: f32,
        lobe: SharedLobe,
        noise: &mut impl FnMut() -> f32,
    ) -> Vec<([f32; 3], f32)> {
        ring()
            .into_iter()
            .map(|s| {
                let (s64, n64) = (s.map(f64::from), n.map(f64::from));
                let e = (s64[0] * s64[0] + s64[1] * s64[1] + s64[2] * s64[2]).sqrt();
                let h = [s64[0] / e, s64[1] / e, s64[2] / e + 1.0];
                let hn = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
                let c = (h[0] * n64[0] + h[1] * n64[1] + h[2] * n64[2]) / hn;
                let diffuse = albedo as f64 * (s64[0] * n64[0] + s64[1] * n64[1] + s64[2] * n64[2]);
                let specular = lobe.strength as f64 * e * c.max(0.0).powf(lobe.shininess as f64);
                (s, (diffuse + specular) as f32 + noise())
            })
            .collect()
    }

    /// Pixels of albedo 0.2–0.4 and normals tilted up to 20° in any azimuth.
    fn samples(lobe: SharedLobe, sigma: f32) -> (Vec<LobeSample>, Vec<[f32; 3]>) {
        let mut rng = Rng::new(7);
        let mut truths = Vec::new();
        let samples = (0..400)
            .map(|_| {
                let tilt = rng.uniform(0.0, 20.0).to_radians() as f32;
                let azimuth = rng.uniform(0.0, 360.0).to_radians() as f32;
                let n = [
                    tilt.sin() * azimuth.cos(),
                    tilt.sin() * azimuth.sin(),
                    tilt.cos(),
                ];
                let albedo = rng.uniform(0.2, 0.4) as f32;
                let mut noise = || sigma * rng.normal() as f32;
                let obs = observations(n, albedo, lobe, &mut noise);
                // The start: the Lambertian least-squares g, which the lobe biases.
                let chunks = chunks_of(&obs);
                let lambertian = SharedLobe {
                    strength: 0.0,
                    shininess: 1.0,
                };
                let (g, _) = fit_fixed(&chunks, [0.0, 0.0, albedo], lambertian, STEPS).unwrap();
                truths.push(n);
                LobeSample { chunks, g }
            })
            .collect();
        (samples, truths)
    }

    #[test]
    fn a_shared_lobe_is_recovered_from_pixels_of_varying_albedo_and_slope() {
        let truth = SharedLobe {
            strength: 0.1,
            shininess: 45.3,
        };
        let (samples, normals) = samples(truth, 0.0);
        let lobe = estimate(&samples).expect("a lobe");
        assert!(
            (lobe.shininess / 45.3).ln().abs() < 0.05,
            "α {}",
            lobe.shininess
        );
        // ROUNDS alternations leave the strength about 1 % low, and so the normals a tenth of
        // a degree off, where the Lambertian starts are degrees off.
        assert!((lobe.strength - 0.1).abs() < 0.002, "k_s {}", lobe.strength);
        let errors: Vec<f32> = samples
            .iter()
            .zip(&normals)
            .map(|(sample, n)| {
                let (g, _) = fit_fixed_from_starts(&sample.chunks, sample.g, lobe).unwrap();
                angle_deg(g, *n)
            })
            .collect();
        let mean = errors.iter().sum::<f32>() / errors.len() as f32;
        let worst = errors.iter().fold(0f32, |a, b| a.max(*b));
        let start = samples
            .iter()
            .zip(&normals)
            .map(|(sample, n)| angle_deg(sample.g, *n))
            .sum::<f32>()
            / errors.len() as f32;
        assert!(
            mean < 0.15 && worst < 0.5 && mean < 0.1 * start,
            "mean {mean}°, worst {worst}°, Lambertian {start}°"
        );
    }

    #[test]
    fn matte_pixels_have_no_shared_lobe() {
        let matte = SharedLobe {
            strength: 0.0,
            shininess: 1.0,
        };
        let (samples, _) = samples(matte, 0.003);
        assert_eq!(estimate(&samples), None);
    }

    #[test]
    fn the_shared_lobe_applies_to_one_ring_of_leds_only() {
        let one = Ring {
            count: 8,
            radius_mm: 10.25,
            height_mm: 20.0,
            first_azimuth_deg: 0.0,
        };
        assert!(applies_to(&LightModel::Ring(one)));
        let low = Ring {
            radius_mm: 12.0,
            height_mm: 10.0,
            ..one
        };
        assert!(!applies_to(&LightModel::Rings(vec![one, low])));
        let distant = LightModel::Distant {
            directions: ring()
                .iter()
                .map(|s| nalgebra::Vector3::from(s.map(f64::from)).normalize())
                .collect(),
        };
        assert!(!applies_to(&distant));
    }
}
