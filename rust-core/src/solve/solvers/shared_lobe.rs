//! The `shared-lobe` solver: Lambertian shading plus one Blinn–Phong lobe `k_s·E·max(0, n·ĥ)^α`
//! shared by every pixel of the capture, the lobe estimated once from a sample of the pixels,
//! then each pixel's `g = ρn` fitted with the lobe fixed — the shared-BRDF assumption of
//! Goldman, Curless, Hertzmann & Seitz ("Shape and spatially-varying BRDFs from photometric
//! stereo", ICCV 2005), with the parametric lobe of Blinn (1977) and the shadow rejection of
//! Barsky & Petrou (2003, "The 4-source photometric stereo technique for three-dimensional
//! surfaces in the presence of highlights and shadows", IEEE TPAMI 25(10)).
//!
//! **Per pixel**, in the row's structure-of-arrays block:
//! 1. least squares over every observation (Woodham 1980);
//! 2. shadow weights: an observation is kept where the fitted shading predicts it lit
//!    (`s·g > MIN_SHADING·|g|`) and it is not far darker than predicted
//!    (`I > CAST_SHADOW_RATIO · s·g`, a cast shadow); where fewer than four are kept, all are;
//!    then weighted least squares on the kept ones — the *unshadowed* Lambertian fit;
//! 3. the gate: where the capture's lobe at that fit's normal stays below [`GATE`] of `|g|` on
//!    every kept observation, the highlight cannot move the normal measurably and the pixel
//!    keeps the unshadowed fit; the other pixels of the block are compacted into a block of
//!    their own (padded to whole chunks of lanes) for steps 4–5;
//! 4. the unshadowed fit without each pixel's brightest residual (where six or more are kept):
//!    the start of the lobe fit, off the highlight's pull;
//! 5. [`STEPS`] damped Gauss–Newton steps on `g` with the lobe fixed (three unknowns, as many as
//!    the Lambertian fit), from that start and from `(0, 0, |g|)` (a facet facing the camera,
//!    where a broad lobe's other minimum lies); a step is at most a quarter of `|g|`, and a step
//!    that raises the squared residual is halved instead of taken, so the error never
//!    increases. The pixel keeps the lower of the two fits' errors, and the unshadowed
//!    Lambertian fit instead where that fits better still (a patch without the gloss). The lobe
//!    is then taken off the observations for the albedo, the residual and the confidence.
//!
//! **The lobe** ([`crate::solve`]'s shared-lobe estimate, `estimate_jointly`): the unshadowed
//! observations of every eighth row and column, fitted jointly with their normals by
//! Levenberg–Marquardt; kept only where it explains the sample significantly. It is estimated
//! for near-field LEDs at one elevation (the scanner's ring), where a per-pixel lobe is
//! confounded with `g_z`; with other lights, and where no lobe is found (a matte capture), every
//! pixel takes the unshadowed Lambertian fit.
//!
//! `c^α` is evaluated as `2^(α·log₂ c)` with polynomial `log₂` and `2^x` ([`unit_pow`]), branch
//! free; the fit runs on chunks of [`LANES`] pixels in local lane arrays, accepting or halving
//! a step by selection, so that its loops vectorise.

// Lane-indexed loops over structure-of-arrays rows read clearer than iterators, and are the
// form that vectorises.
#![allow(clippy::needless_range_loop)]

use crate::solve::block::{solve_symmetric, BlockWork, BLOCK, MIN_SCALED_NORMAL};
use crate::solve::lanes::{push_observation, LANES};
use crate::solve::lighting::Lighting;
use crate::solve::method::{Estimates, Method, Pass, Run};
use crate::solve::model::PixelModel;
use crate::solve::shadows::{CAST_SHADOW_RATIO, MIN_SHADING};
use crate::solve::shared_lobe::{self, LobeSample, SharedLobe};
use crate::solve::specular::SAMPLE_STEP;

/// Gauss–Newton steps of each start of a pixel's fixed-lobe fit.
const STEPS: usize = 3;
/// Largest step of the fixed-lobe fit, relative to `|g|`.
const MAX_STEP: f32 = 0.25;
/// Fewest kept observations for the shadow weights to apply (fewer: all are kept).
const MIN_KEPT: f32 = 4.0;
/// Fewest kept observations for the brightest to be left out of the lobe fit's start.
const MIN_KEPT_TO_DROP: usize = 6;
/// The gate of the lobe fit: a pixel is fitted with the lobe where its peak at the unshadowed
/// Lambertian normal reaches this fraction of `|g|` on a kept observation ([`gate`]).
const GATE: f32 = 0.002;

/// The shared-lobe solver (module doc).
pub(crate) struct SharedLobeFit;

/// A thread's work space: the pass's lobe, the samples it collects, the block's half vectors
/// for the gate, and the compacted block of the gated pixels with its per-pixel buffers.
pub(crate) struct Work {
    sampling: bool,
    lobe: Option<SharedLobe>,
    samples: Vec<LobeSample>,
    /// The block's unit half vectors and irradiance norms, for the gate.
    block_half: [Vec<f32>; 3],
    block_irradiance: Vec<f32>,
    /// The block's columns whose highlight matters ([`gate`]).
    active: Vec<usize>,
    /// Those columns' observations, compacted (index `k * active + j`).
    compact: Option<Box<BlockWork>>,
    /// Unit half vectors and irradiance norms `E` of every observation of the compacted block.
    half: [Vec<f32>; 3],
    irradiance: Vec<f32>,
    /// The unshadowed Lambertian `g` and its squared residual.
    lambertian: [Vec<f32>; 4],
    /// The lobe fit's start, and its accepted `g` and error.
    start: [Vec<f32>; 3],
    accepted: [Vec<f32>; 4],
    /// The first start's result and error.
    first: [Vec<f32>; 4],
    /// The light left out of each pixel's start (−1: none), and 1 where the lobe fit won.
    dropped: Vec<f32>,
    lobed: Vec<f32>,
}

impl Method for SharedLobeFit {
    const UNSOLVED: PixelModel = PixelModel::Unshadowed;
    type Work = Work;

    fn work(&self, _: [f32; 3], pass: &Pass) -> Work {
        let (sampling, lobe) = match *pass {
            Pass::SampleOffset => (false, None),
            Pass::SampleLobe(_) => (true, None),
            Pass::Fit(lobe, _) => (false, lobe),
        };
        let buffer = || Vec::new();
        Work {
            sampling,
            lobe,
            samples: Vec::new(),
            block_half: [(); 3].map(|_| buffer()),
            block_irradiance: buffer(),
            active: Vec::new(),
            compact: None,
            half: [(); 3].map(|_| buffer()),
            irradiance: buffer(),
            lambertian: [(); 4].map(|_| buffer()),
            start: [(); 3].map(|_| buffer()),
            accepted: [(); 4].map(|_| buffer()),
            first: [(); 4].map(|_| buffer()),
            dropped: buffer(),
            lobed: buffer(),
        }
    }

    fn estimate(&self, run: &Run<'_>) -> Estimates {
        let shared_lobe = if shared_lobe::applies_to(run.lights()) {
            shared_lobe::estimate_jointly(&run.lobe_samples(self, 0.0))
        } else {
            None
        };
        Estimates {
            shading_offset: None,
            shared_lobe,
        }
    }

    #[inline(always)]
    fn solve_block(&self, block: &mut BlockWork, work: &mut Work, lighting: &Lighting) {
        let w = block.width;
        block.weights.fill(1.0);
        block.solve_least_squares(lighting);
        shadow_weights(block);
        block.solve_weighted();
        block.models[..w].fill(PixelModel::Unshadowed as u8);
        if work.sampling {
            work.size(w, block.count);
            drop_brightest(block, &mut work.dropped);
            collect_samples(block, &mut work.samples);
            return;
        }
        let Some(lobe) = work.lobe else { return };
        gate(block, work, lobe);
        let m = work.active.len();
        if m == 0 {
            return;
        }
        let mut compact = work
            .compact
            .take()
            .unwrap_or_else(|| Box::new(BlockWork::new(lighting, &[], BLOCK)));
        let padded = m.div_ceil(LANES) * LANES;
        compact.set_width(padded);
        work.size(padded, block.count);
        gather(block, &mut compact, work);
        fit_compact(&mut compact, work, lobe);
        scatter(&compact, block, &work.active);
        work.compact = Some(compact);
    }

    fn take_lobe_samples(&self, work: &mut Work) -> Vec<LobeSample> {
        std::mem::take(&mut work.samples)
    }
}

impl Work {
    fn size(&mut self, width: usize, count: usize) {
        for v in self
            .lambertian
            .iter_mut()
            .chain(&mut self.start)
            .chain(&mut self.accepted)
            .chain(&mut self.first)
        {
            v.resize(width, 0.0);
        }
        self.dropped.resize(width, 0.0);
        self.lobed.resize(width, 0.0);
        for v in self.half.iter_mut() {
            v.resize(count * width, 0.0);
        }
        self.irradiance.resize(count * width, 0.0);
    }
}

/// `c^α` for `c ≤ 1` and `α ≥ 0`: `2^(α·log₂ c)`, with `log₂` from the exponent bits and the
/// series `ln m = 2·atanh((m − 1)/(m + 1))` of the mantissa `m ∈ [√½, √2)` to `y⁹`, and `2^x`
/// by a degree-6 Taylor polynomial of `e^{f ln 2}` on `f ∈ [−½, ½]` scaled by the exponent bits.
/// Relative error about `α · 2·10⁻⁷`; results below `2^−126` flush to 0, as does `c ≤ 0`.
#[inline(always)]
pub(crate) fn unit_pow(c: f32, alpha: f32) -> f32 {
    let x = c.max(f32::MIN_POSITIVE);
    let bits = x.to_bits();
    let mut exponent = ((bits >> 23) as i32 - 127) as f32;
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    // Selections as arithmetic, so that the loops calling this vectorise.
    let big = f32::from(u8::from(m > std::f32::consts::SQRT_2));
    m *= 1.0 - 0.5 * big;
    exponent += big;
    let y = (m - 1.0) / (m + 1.0);
    let y2 = y * y;
    let ln_m =
        2.0 * y * (1.0 + y2 * (1.0 / 3.0 + y2 * (1.0 / 5.0 + y2 * (1.0 / 7.0 + y2 * (1.0 / 9.0)))));
    let exact = alpha * (exponent + ln_m * std::f32::consts::LOG2_E);
    let t = exact.max(-126.0);
    // Round to nearest by the 1.5·2²³ shift (exact for |t| < 2²²): the sum's low mantissa bits
    // are the integer, read without a float-to-integer conversion.
    let shifted = t + 12_582_912.0;
    let i = shifted - 12_582_912.0;
    let integer = shifted.to_bits().wrapping_sub(0x4b40_0000) as i32;
    let z = (t - i) * std::f32::consts::LN_2;
    let p = 1.0
        + z * (1.0
            + z * (0.5
                + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z * (1.0 / 120.0 + z * (1.0 / 720.0))))));
    let scale = f32::from_bits((integer.wrapping_add(127) as u32) << 23);
    let kept = f32::from(u8::from((c > 0.0) & (exact > -126.0)));
    p * scale * kept
}

/// Sets the weights of the current `g`'s lit, unshadowed observations to 1 and the others' to 0
/// (all 1 where fewer than [`MIN_KEPT`] pass).
#[inline(always)]
fn shadow_weights(block: &mut BlockWork) {
    let w = block.width;
    let [sx, sy, sz] = &block.s;
    let (gx, gy, gz) = (&block.g[0][..w], &block.g[1][..w], &block.g[2][..w]);
    let [length, kept, ..] = &mut block.sums;
    let (length, kept) = (&mut length[..w], &mut kept[..w]);
    kept.fill(0.0);
    for col in 0..w {
        length[col] = (gx[col] * gx[col] + gy[col] * gy[col] + gz[col] * gz[col]).sqrt();
    }
    for k in 0..block.count {
        let range = k * w..(k + 1) * w;
        let (sx, sy, sz) = (&sx[range.clone()], &sy[range.clone()], &sz[range.clone()]);
        let intensity = &block.intensity[range.clone()];
        let weight = &mut block.weights[range];
        for col in 0..w {
            let predicted = sx[col] * gx[col] + sy[col] * gy[col] + sz[col] * gz[col];
            let lit = (predicted > MIN_SHADING * length[col])
                & (intensity[col] > CAST_SHADOW_RATIO * predicted);
            weight[col] = if lit { 1.0 } else { 0.0 };
            kept[col] += weight[col];
        }
    }
    for k in 0..block.count {
        let weight = &mut block.weights[k * w..(k + 1) * w];
        for col in 0..w {
            if kept[col] < MIN_KEPT {
                weight[col] = 1.0;
            }
        }
    }
}

/// The weighted squared residual `Σ w (I − s·g)²` of every pixel, into `error`.
#[inline(always)]
fn lambertian_error(block: &BlockWork, error: &mut [f32]) {
    let w = block.width;
    let [sx, sy, sz] = &block.s;
    let (gx, gy, gz) = (&block.g[0][..w], &block.g[1][..w], &block.g[2][..w]);
    let error = &mut error[..w];
    error.fill(0.0);
    for k in 0..block.count {
        let range = k * w..(k + 1) * w;
        let (sx, sy, sz) = (&sx[range.clone()], &sy[range.clone()], &sz[range.clone()]);
        let (intensity, weight) = (&block.intensity[range.clone()], &block.weights[range]);
        for col in 0..w {
            let r = intensity[col] - (sx[col] * gx[col] + sy[col] * gy[col] + sz[col] * gz[col]);
            error[col] += weight[col] * r * r;
        }
    }
}

/// Refits `g` without each pixel's largest positive residual where [`MIN_KEPT_TO_DROP`] or more
/// observations are kept, then restores that observation's weight; `dropped` is scratch (the
/// light left out, −1 for none). Lane-wise selections, no branches, so that it vectorises.
#[inline(always)]
fn drop_brightest(block: &mut BlockWork, dropped: &mut [f32]) {
    let w = block.width;
    let dropped = &mut dropped[..w];
    {
        let [sx, sy, sz] = &block.s;
        let (gx, gy, gz) = (&block.g[0][..w], &block.g[1][..w], &block.g[2][..w]);
        let [largest, kept, ..] = &mut block.sums;
        let (largest, kept) = (&mut largest[..w], &mut kept[..w]);
        largest.fill(0.0);
        kept.fill(0.0);
        dropped.fill(-1.0);
        for k in 0..block.count {
            let range = k * w..(k + 1) * w;
            let (sx, sy, sz) = (&sx[range.clone()], &sy[range.clone()], &sz[range.clone()]);
            let (intensity, weight) = (&block.intensity[range.clone()], &block.weights[range]);
            let light = k as f32;
            for col in 0..w {
                let r =
                    intensity[col] - (sx[col] * gx[col] + sy[col] * gy[col] + sz[col] * gz[col]);
                let brighter = (weight[col] > 0.0) & (r > largest[col]);
                largest[col] = if brighter { r } else { largest[col] };
                dropped[col] = if brighter { light } else { dropped[col] };
                kept[col] += weight[col];
            }
        }
        for col in 0..w {
            dropped[col] = if kept[col] >= MIN_KEPT_TO_DROP as f32 {
                dropped[col]
            } else {
                -1.0
            };
        }
    }
    set_dropped_weights(block, dropped, 0.0);
    block.solve_weighted();
    set_dropped_weights(block, dropped, 1.0);
}

/// Sets the weight of each pixel's observation from the light `dropped[col]` to `value`.
#[inline(always)]
fn set_dropped_weights(block: &mut BlockWork, dropped: &[f32], value: f32) {
    let w = block.width;
    for k in 0..block.count {
        let weight = &mut block.weights[k * w..(k + 1) * w];
        let light = k as f32;
        for col in 0..w {
            weight[col] = if dropped[col] == light {
                value
            } else {
                weight[col]
            };
        }
    }
}

/// The sampled columns' kept observations and `g`, for the lobe's estimate.
fn collect_samples(block: &BlockWork, samples: &mut Vec<LobeSample>) {
    let w = block.width;
    for col in (0..w).step_by(SAMPLE_STEP) {
        let g = [block.g[0][col], block.g[1][col], block.g[2][col]];
        if (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt() <= MIN_SCALED_NORMAL {
            continue;
        }
        let mut chunks = Vec::new();
        let mut index = 0;
        for k in 0..block.count {
            let at = k * w + col;
            if block.weights[at] > 0.0 {
                let s = [block.s[0][at], block.s[1][at], block.s[2][at]];
                push_observation(&mut chunks, index, s, block.intensity[at], 0.0);
                index += 1;
            }
        }
        if index >= 5 {
            samples.push(LobeSample { chunks, g });
        }
    }
}

/// The unit half vectors of the lights and the view `(0, 0, 1)`, and the irradiance norms `E`,
/// of every observation of `block`.
#[inline(always)]
fn half_vectors(block: &BlockWork, half: &mut [Vec<f32>; 3], irradiance: &mut Vec<f32>) {
    let cells = block.count * block.width;
    let [sx, sy, sz] = &block.s;
    let [hx, hy, hz] = half;
    for v in [&mut *hx, &mut *hy, &mut *hz, &mut *irradiance] {
        v.resize(cells, 0.0);
    }
    let (hx, hy, hz) = (&mut hx[..cells], &mut hy[..cells], &mut hz[..cells]);
    let (sx, sy, sz) = (&sx[..cells], &sy[..cells], &sz[..cells]);
    let irradiance = &mut irradiance[..cells];
    for i in 0..cells {
        let e = (sx[i] * sx[i] + sy[i] * sy[i] + sz[i] * sz[i]).sqrt();
        let inv = if e > 0.0 { 1.0 / e } else { 0.0 };
        let (lx, ly, lz) = (sx[i] * inv, sy[i] * inv, sz[i] * inv + 1.0);
        let norm = 1.0 / (lx * lx + ly * ly + lz * lz).sqrt();
        hx[i] = lx * norm;
        hy[i] = ly * norm;
        hz[i] = lz * norm;
        irradiance[i] = e;
    }
}

/// Collects in `work.active` the columns of `block` where the lobe at the unshadowed
/// Lambertian normal reaches [`GATE`] of `|g|` on a kept observation (`k_s c^α ≥ GATE·|g|`,
/// tested as `c ≥ (GATE·|g|/k_s)^(1/α)`: one power per pixel). Elsewhere the highlight is
/// below what moves the normal measurably, and the unshadowed fit stands.
#[inline(always)]
fn gate(block: &mut BlockWork, work: &mut Work, lobe: SharedLobe) {
    let w = block.width;
    half_vectors(block, &mut work.block_half, &mut work.block_irradiance);
    let (gx, gy, gz) = (&block.g[0][..w], &block.g[1][..w], &block.g[2][..w]);
    let [inv_len, threshold, hit, ..] = &mut block.sums;
    let (inv_len, threshold, hit) = (&mut inv_len[..w], &mut threshold[..w], &mut hit[..w]);
    let (ratio, exponent) = (
        GATE / lobe.strength.max(f32::MIN_POSITIVE),
        1.0 / lobe.shininess,
    );
    for col in 0..w {
        let l = (gx[col] * gx[col] + gy[col] * gy[col] + gz[col] * gz[col]).sqrt();
        let lit = l > MIN_SCALED_NORMAL;
        inv_len[col] = if lit { 1.0 / l } else { 0.0 };
        threshold[col] = if lit {
            unit_pow(ratio * l, exponent)
        } else {
            2.0
        };
    }
    hit.fill(0.0);
    for k in 0..block.count {
        let range = k * w..(k + 1) * w;
        let hx = &work.block_half[0][range.clone()];
        let hy = &work.block_half[1][range.clone()];
        let hz = &work.block_half[2][range.clone()];
        let weight = &block.weights[range];
        for col in 0..w {
            let c = (gx[col] * hx[col] + gy[col] * hy[col] + gz[col] * hz[col]) * inv_len[col];
            let strong = (weight[col] > 0.0) & (c >= threshold[col]);
            hit[col] = if strong { 1.0 } else { hit[col] };
        }
    }
    work.active.clear();
    work.active.extend((0..w).filter(|&col| hit[col] > 0.0));
}

/// Copies the observations, weights and `g` of the columns `work.active` of `block` into
/// `compact` (and their half vectors and irradiance norms into `work`), one column per pixel,
/// padded with empty columns to `compact`'s width (a multiple of [`LANES`]).
fn gather(block: &BlockWork, compact: &mut BlockWork, work: &mut Work) {
    let (w, m) = (block.width, compact.width);
    for k in 0..block.count {
        // The padding columns: no observations (they solve to g = 0).
        for to in k * m + work.active.len()..(k + 1) * m {
            for axis in 0..3 {
                compact.s[axis][to] = 0.0;
                compact.channels[axis][to] = 0.0;
                work.half[axis][to] = 0.0;
            }
            compact.intensity[to] = 0.0;
            compact.weights[to] = 0.0;
            work.irradiance[to] = 0.0;
        }
        for (j, &col) in work.active.iter().enumerate() {
            let (from, to) = (k * w + col, k * m + j);
            for axis in 0..3 {
                compact.s[axis][to] = block.s[axis][from];
                compact.channels[axis][to] = block.channels[axis][from];
                work.half[axis][to] = work.block_half[axis][from];
            }
            compact.intensity[to] = block.intensity[from];
            compact.weights[to] = block.weights[from];
            work.irradiance[to] = work.block_irradiance[from];
        }
    }
    for axis in 0..3 {
        compact.g[axis][..m].fill(0.0);
        for (j, &col) in work.active.iter().enumerate() {
            compact.g[axis][j] = block.g[axis][col];
        }
    }
}

/// Copies the fitted `g`, models and lobe-free observations of `compact` back to the columns
/// `active` of `block`.
fn scatter(compact: &BlockWork, block: &mut BlockWork, active: &[usize]) {
    let (w, m) = (block.width, compact.width);
    for (j, &col) in active.iter().enumerate() {
        for axis in 0..3 {
            block.g[axis][col] = compact.g[axis][j];
        }
        block.models[col] = compact.models[j];
    }
    for k in 0..block.count {
        for (j, &col) in active.iter().enumerate() {
            let (to, from) = (k * w + col, k * m + j);
            block.intensity[to] = compact.intensity[from];
            for axis in 0..3 {
                block.channels[axis][to] = compact.channels[axis][from];
            }
        }
    }
}

/// The lobe fit of every pixel of the compacted block (steps 3–4 of the module doc): leaves
/// its `g`, model and lobe-free observations in `block`.
#[inline(always)]
fn fit_compact(block: &mut BlockWork, work: &mut Work, lobe: SharedLobe) {
    let w = block.width;
    for axis in 0..3 {
        work.lambertian[axis][..w].copy_from_slice(&block.g[axis][..w]);
    }
    lambertian_error(block, &mut work.lambertian[3]);
    drop_brightest(block, &mut work.dropped);
    for axis in 0..3 {
        work.start[axis][..w].copy_from_slice(&block.g[axis][..w]);
    }
    fit_fixed_lobe(block, work, lobe);
    for v in 0..4 {
        work.first[v][..w].copy_from_slice(&work.accepted[v][..w]);
    }
    // The second start: facing the camera, of the same |g|.
    for col in 0..w {
        let [x, y, z] = [0, 1, 2].map(|axis| work.start[axis][col]);
        block.g[0][col] = 0.0;
        block.g[1][col] = 0.0;
        block.g[2][col] = (x * x + y * y + z * z).sqrt();
    }
    fit_fixed_lobe(block, work, lobe);
    // The least error of the two starts and the Lambertian fit.
    for col in 0..w {
        let (first, second) = (work.first[3][col], work.accepted[3][col]);
        let use_first = first <= second;
        let lambertian_wins = work.lambertian[3][col] <= first.min(second);
        for axis in 0..3 {
            let lobed = if use_first {
                work.first[axis][col]
            } else {
                work.accepted[axis][col]
            };
            block.g[axis][col] = if lambertian_wins {
                work.lambertian[axis][col]
            } else {
                lobed
            };
        }
        work.lobed[col] = if lambertian_wins { 0.0 } else { 1.0 };
        block.models[col] = if lambertian_wins {
            PixelModel::Unshadowed as u8
        } else {
            PixelModel::SpecularLobe as u8
        };
    }
    remove_lobe(block, work, lobe);
}

/// [`LANES`] consecutive values of `v` from `at`.
#[inline(always)]
fn lanes(v: &[f32], at: usize) -> &[f32; LANES] {
    v[at..at + LANES]
        .try_into()
        .expect("a whole chunk of lanes")
}

/// [`STEPS`] monotone damped Gauss–Newton steps of every pixel's `g` from `block.g` with `lobe`
/// fixed, on the kept observations; leaves the best `g` and its squared residual in
/// `work.accepted` (and the `g` in `block.g`). The block's width is a multiple of [`LANES`];
/// each chunk of [`LANES`] pixels runs its steps in local lane arrays, selections instead of
/// branches, so that every loop vectorises.
#[inline(always)]
fn fit_fixed_lobe(block: &mut BlockWork, work: &mut Work, lobe: SharedLobe) {
    let w = block.width;
    debug_assert_eq!(w % LANES, 0);
    let (strength, alpha) = (lobe.strength, lobe.shininess);
    for c0 in (0..w).step_by(LANES) {
        let mut g = [0, 1, 2].map(|axis| *lanes(&block.g[axis], c0));
        let mut p = g;
        let mut pe = [f32::INFINITY; LANES];
        let mut d = [[0f32; LANES]; 3];
        for step in 0..=STEPS {
            let (mut n, mut inv) = ([[0f32; LANES]; 3], [0f32; LANES]);
            for lane in 0..LANES {
                let [x, y, z] = [g[0][lane], g[1][lane], g[2][lane]];
                let l = (x * x + y * y + z * z).sqrt();
                inv[lane] = if l > MIN_SCALED_NORMAL { 1.0 / l } else { 0.0 };
                for axis in 0..3 {
                    n[axis][lane] = g[axis][lane] * inv[lane];
                }
            }
            let (m, b, err) = linearise_chunk(block, work, c0, (&g, &n, &inv), (strength, alpha));
            let last = if step == STEPS { 0.0 } else { 1.0 };
            for lane in 0..LANES {
                // Not worse than the accepted point: accept it and step from it; worse: back to
                // the accepted point with half the step.
                let accept = err[lane] <= pe[lane];
                let gram = [0, 1, 2, 3, 4, 5].map(|i| m[i][lane]);
                let step = solve_symmetric(gram, [b[0][lane], b[1][lane], b[2][lane]]);
                let [x, y, z] = [g[0][lane], g[1][lane], g[2][lane]];
                let length = (x * x + y * y + z * z).sqrt();
                let size = (step[0] * step[0] + step[1] * step[1] + step[2] * step[2]).sqrt();
                let scale = if size > MAX_STEP * length {
                    MAX_STEP * length / size
                } else {
                    1.0
                };
                for axis in 0..3 {
                    d[axis][lane] = if accept {
                        step[axis] * scale
                    } else {
                        0.5 * d[axis][lane]
                    };
                    p[axis][lane] = if accept { g[axis][lane] } else { p[axis][lane] };
                    g[axis][lane] = p[axis][lane] + last * d[axis][lane];
                }
                pe[lane] = if accept { err[lane] } else { pe[lane] };
            }
        }
        for axis in 0..3 {
            work.accepted[axis][c0..c0 + LANES].copy_from_slice(&p[axis]);
            block.g[axis][c0..c0 + LANES].copy_from_slice(&p[axis]);
        }
        work.accepted[3][c0..c0 + LANES].copy_from_slice(&pe);
    }
}

/// The normal equations `(Σ w JᵀJ, Σ w Jᵀr, Σ w r²)` of the fixed-lobe fit of the chunk of
/// [`LANES`] pixels from column `c0` at `g` (unit normals `n`, `1/|g|` in `inv`), lane-wise.
/// Not inlined: its inputs in memory, the loop over the lanes vectorises (SSE2 and AVX2 alike,
/// so that both kernels give the same results).
#[inline(never)]
fn linearise_chunk(
    block: &BlockWork,
    work: &Work,
    c0: usize,
    (g, n, inv): (&[[f32; LANES]; 3], &[[f32; LANES]; 3], &[f32; LANES]),
    (strength, alpha): (f32, f32),
) -> ([[f32; LANES]; 6], [[f32; LANES]; 3], [f32; LANES]) {
    let w = block.width;
    let (mut m, mut b, mut err) = ([[0f32; LANES]; 6], [[0f32; LANES]; 3], [0f32; LANES]);
    for k in 0..block.count {
        let at = k * w + c0;
        let (sx, sy, sz) = (
            lanes(&block.s[0], at),
            lanes(&block.s[1], at),
            lanes(&block.s[2], at),
        );
        let (hx, hy, hz) = (
            lanes(&work.half[0], at),
            lanes(&work.half[1], at),
            lanes(&work.half[2], at),
        );
        let e = lanes(&work.irradiance, at);
        let (intensity, weight) = (lanes(&block.intensity, at), lanes(&block.weights, at));
        for lane in 0..LANES {
            let (nx, ny, nz) = (n[0][lane], n[1][lane], n[2][lane]);
            let c = nx * hx[lane] + ny * hy[lane] + nz * hz[lane];
            // b = E c^α; ∂(k b)/∂g = k α E c^(α−1) (ĥ − c n)/|g| (c^(α−1) once).
            let pw = unit_pow(c, alpha - 1.0);
            let lobe_value = e[lane] * pw * c.max(0.0);
            let slope = strength * alpha * e[lane] * pw * inv[lane];
            let r = intensity[lane]
                - (sx[lane] * g[0][lane] + sy[lane] * g[1][lane] + sz[lane] * g[2][lane])
                - strength * lobe_value;
            let jx = sx[lane] + slope * (hx[lane] - c * nx);
            let jy = sy[lane] + slope * (hy[lane] - c * ny);
            let jz = sz[lane] + slope * (hz[lane] - c * nz);
            let wt = weight[lane];
            err[lane] += wt * r * r;
            let (wx, wy, wz) = (jx * wt, jy * wt, jz * wt);
            m[0][lane] += wx * jx;
            m[1][lane] += wx * jy;
            m[2][lane] += wx * jz;
            m[3][lane] += wy * jy;
            m[4][lane] += wy * jz;
            m[5][lane] += wz * jz;
            b[0][lane] += wx * r;
            b[1][lane] += wy * r;
            b[2][lane] += wz * r;
        }
    }
    (m, b, err)
}

/// Takes the lobe of the final `g` off the observations (luminance and every channel) of the
/// pixels flagged in `work.lobed`, so that the output fit sees their diffuse part.
#[inline(always)]
fn remove_lobe(block: &mut BlockWork, work: &mut Work, lobe: SharedLobe) {
    let w = block.width;
    let (gx, gy, gz) = (&block.g[0][..w], &block.g[1][..w], &block.g[2][..w]);
    let [inv_len, factor, value, ..] = &mut block.sums;
    let (inv_len, factor, value) = (&mut inv_len[..w], &mut factor[..w], &mut value[..w]);
    for col in 0..w {
        let l = (gx[col] * gx[col] + gy[col] * gy[col] + gz[col] * gz[col]).sqrt();
        let lit = l > MIN_SCALED_NORMAL;
        inv_len[col] = if lit { 1.0 / l } else { 0.0 };
        factor[col] = if lit {
            work.lobed[col] * lobe.strength
        } else {
            0.0
        };
    }
    for k in 0..block.count {
        let range = k * w..(k + 1) * w;
        let hx = &work.half[0][range.clone()];
        let hy = &work.half[1][range.clone()];
        let hz = &work.half[2][range.clone()];
        let e = &work.irradiance[range.clone()];
        for col in 0..w {
            let c = (gx[col] * hx[col] + gy[col] * hy[col] + gz[col] * hz[col]) * inv_len[col];
            value[col] = factor[col] * e[col] * unit_pow(c, lobe.shininess);
        }
        for target in std::iter::once(&mut block.intensity).chain(&mut block.channels) {
            let target = &mut target[range.clone()];
            for col in 0..w {
                target[col] -= value[col];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::unit_pow;
    use crate::heightfield::mean_angle_deg;
    use crate::sim::gloss_grid::{render_capture, Highlight, Lobe, TestSurface, GREY};
    use crate::sim::Surface;
    use crate::solve::method::Kernel;
    use crate::solve::model::PixelModel;
    use crate::solve::Solver;

    #[test]
    fn a_highlight_is_fitted_and_both_kernels_agree_bit_for_bit() {
        // Sandpaper under a Blinn–Phong highlight of 0.1 of the albedo at shininess 60, 8-bit
        // sRGB ring images with noise and cast shadows; 150 columns: two full blocks and a
        // ragged one, so the compacted blocks have padding lanes.
        let truth = TestSurface::analytic(Surface::Sandpaper, 5)
            .truth((150, 96), GREY)
            .unwrap();
        let highlight = Highlight {
            lobe: Lobe::BlinnPhong,
            gloss: 0.1,
            shininess: 60.0,
        };
        let capture = render_capture(&truth, &highlight, 11).unwrap();
        let solver = Solver::named("shared-lobe").unwrap();
        let fast = solver.run(&capture, None, Kernel::Fastest);
        let baseline = solver.run(&capture, None, Kernel::Baseline);
        assert_eq!(fast.normals, baseline.normals);
        assert_eq!(fast.albedo, baseline.albedo);
        assert_eq!(fast.model, baseline.model);
        let lobe = fast.shared_lobe.expect("the highlight's lobe is found");
        assert!(
            (lobe.shininess - 60.0).abs() < 12.0,
            "shininess {}",
            lobe.shininess
        );
        // Some pixels take the lobe fit, not every one (a patch the lobe does not fit better
        // keeps the unshadowed fit).
        let lobed = fast
            .model
            .as_slice()
            .iter()
            .filter(|m| **m == PixelModel::SpecularLobe as u8)
            .count();
        let pixels = fast.model.as_slice().len();
        assert!(lobed > 0 && lobed < pixels, "{lobed} of {pixels} lobed");
        let least = Solver::least_squares().run(&capture, None, Kernel::Fastest);
        let inside = crate::grid::Grid::from_fn(150, 96, |c, r| {
            (2..148).contains(&c) && (2..94).contains(&r)
        });
        let error =
            |n: &crate::grid::Grid<[f32; 3]>| mean_angle_deg(n, truth.normals(), Some(&inside));
        let (shared, squares) = (error(&fast.normals), error(&least.normals));
        assert!(
            shared < 1.0 && shared < 0.5 * squares,
            "shared lobe {shared}°, least squares {squares}°"
        );
    }

    #[test]
    fn the_fast_power_follows_powf_over_the_lobes_range() {
        let mut worst = 0f64;
        for i in 1..=2000 {
            let c = i as f32 / 2000.0;
            for alpha in [1.0f32, 2.5, 8.0, 30.0, 60.0, 150.0, 512.0] {
                let exact = (c as f64).powf(alpha as f64);
                if exact < 1e-30 {
                    continue;
                }
                let relative = (unit_pow(c, alpha) as f64 / exact - 1.0).abs();
                worst = worst.max(relative / alpha.max(1.0) as f64);
            }
        }
        assert!(worst < 1e-6, "relative error per unit exponent {worst}");
        assert_eq!(unit_pow(0.0, 60.0), 0.0);
        assert_eq!(unit_pow(-0.5, 60.0), 0.0);
        assert_eq!(unit_pow(1.0, 60.0), 1.0);
        assert_eq!(unit_pow(1e-3, 60.0), 0.0);
    }
}
