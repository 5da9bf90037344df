//! The per-pixel kernels of [`super::fit`]: the lights in the block loader's form, one row's
//! observations loaded as a structure of arrays over [`LANES`] pixels, the grid search of the
//! roughness with `(ρ, F₀)` by two-column non-negative least squares at each step, the final
//! solve with the full Schlick term, the colour solve with a lobe fixed, and the material's
//! profile (the summed residuals of the significant pixels along the roughness grid).

// Lane-indexed loops over structure-of-arrays blocks.
#![allow(clippy::needless_range_loop)]

use super::model::{tan2, Lobe};
use super::Emitters;
use crate::capture::Capture;
use crate::color::luminance;
use crate::solve::Solution;

/// An observation is kept when at least this fraction of the solver's Lambertian prediction.
pub const SHADOW_FRACTION: f32 = 0.5;
/// Roughness values of the grid search.
pub const ROUGHNESS_STEPS: usize = 13;
/// The grid's smallest roughness (`α = 0.01`).
pub const MIN_FIT_ROUGHNESS: f32 = 0.1;
/// Smallest drop of the squared residual, in units of `σ̂²`, for a significant lobe (χ² of 2
/// degrees of freedom exceeds 25 with probability 4·10⁻⁶).
pub const MIN_SIGNIFICANCE: f32 = 25.0;
/// Pixels per vectorised block.
pub const LANES: usize = 8;

/// A light as the block loader evaluates it, f32.
#[derive(Debug, Clone, Copy)]
pub(super) enum Source {
    /// A unit direction.
    Distant([f32; 3]),
    /// A point LED: position (mm) and `|P|²` times its intensity (the irradiance at distance
    /// `d` is `scale/d²`).
    Point { position: [f32; 3], scale: f32 },
}

pub(super) fn sources(emitters: &Emitters) -> Vec<Source> {
    match emitters {
        Emitters::Distant(directions) => directions
            .iter()
            .map(|d| Source::Distant([d.x as f32, d.y as f32, d.z as f32]))
            .collect(),
        Emitters::Points(points) => points
            .iter()
            .map(|(p, intensity)| Source::Point {
                position: [p.x as f32, p.y as f32, p.z as f32],
                scale: (p.norm_squared() * intensity) as f32,
            })
            .collect(),
    }
}

/// One pixel's own fit.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct PixelFit {
    pub(super) lobe: Option<Lobe>,
    pub(super) albedo: [f32; 3],
    /// Squared residual of Lambertian least squares and of the lobe fit.
    pub(super) lambertian: f32,
    pub(super) residual: f32,
    /// Curvature of the squared residual in `ln r` at its minimum (0: none inside the grid).
    pub(super) curvature: f32,
    pub(super) kept: u16,
}

/// The roughness grid and its step in `ln r`.
pub(super) fn grid() -> ([f32; ROUGHNESS_STEPS], f32) {
    let step = -(MIN_FIT_ROUGHNESS.ln()) / (ROUGHNESS_STEPS - 1) as f32;
    let mut values = [0f32; ROUGHNESS_STEPS];
    for (i, v) in values.iter_mut().enumerate() {
        *v = (MIN_FIT_ROUGHNESS.ln() + step * i as f32).exp();
    }
    values[ROUGHNESS_STEPS - 1] = 1.0;
    (values, step)
}

/// The material's profile: over every fitted pixel (each with its own `ρ` free), at each
/// roughness of the grid, the sums `Σ q⊥·y` and `Σ q⊥·q⊥` of the lobe column made orthogonal to
/// the pixel's diffuse column (`q⊥ = q − d (d·q)/(d·d)`) and the summed Lambertian residual — the
/// least squares of one `F₀` shared by the whole capture; and how many pixels showed a
/// significant lobe of their own.
#[derive(Debug, Clone, Default)]
pub(super) struct Profile {
    pub(super) qy: [f64; ROUGHNESS_STEPS],
    pub(super) qq: [f64; ROUGHNESS_STEPS],
    pub(super) lambertian: f64,
    pub(super) pixels: usize,
}

impl Profile {
    pub(super) fn add(mut self, other: Profile) -> Profile {
        for i in 0..ROUGHNESS_STEPS {
            self.qy[i] += other.qy[i];
            self.qq[i] += other.qq[i];
        }
        self.lambertian += other.lambertian;
        self.pixels += other.pixels;
        self
    }

    /// The shared `F₀ = Σq⊥y/Σq⊥q⊥` (non-negative) at roughness step `i`, and the summed squared
    /// residual with it.
    fn at(&self, i: usize) -> (f64, f64) {
        if self.qq[i] <= 0.0 {
            return (0.0, self.lambertian);
        }
        let f0 = (self.qy[i] / self.qq[i]).max(0.0);
        (f0, self.lambertian - f0 * self.qy[i])
    }

    /// The roughness of least summed residual (refined to the parabola's vertex in `ln r`) and
    /// the shared `F₀` there (interpolated in `ln r`); `None` without a positive `F₀`.
    pub(super) fn lobe(&self) -> Option<Lobe> {
        let (values, step) = grid();
        let residual: Vec<f64> = (0..ROUGHNESS_STEPS).map(|i| self.at(i).1).collect();
        let at = (0..ROUGHNESS_STEPS).min_by(|&a, &b| residual[a].total_cmp(&residual[b]))?;
        let mut offset = 0.0;
        if (1..ROUGHNESS_STEPS - 1).contains(&at) {
            let (before, here, after) = (residual[at - 1], residual[at], residual[at + 1]);
            let bend = before - 2.0 * here + after;
            if bend > 0.0 {
                offset = (0.5 * (before - after) / bend).clamp(-0.5, 0.5);
            }
        }
        let roughness = values[at] * (offset as f32 * step).exp();
        let neighbour = if offset < 0.0 {
            at.saturating_sub(1)
        } else {
            (at + 1).min(ROUGHNESS_STEPS - 1)
        };
        let (here, there) = (self.at(at).0, self.at(neighbour).0);
        let f0 = here + offset.abs() * (there - here);
        (f0 > 0.0).then_some(Lobe {
            f0: f0.clamp(0.0, 1.0) as f32,
            roughness,
        })
    }
}

/// One thread's work space: one row's intensities and one block's structure of arrays.
pub(super) struct Work {
    width: usize,
    lights: usize,
    channels: [Vec<f32>; 3],
    luminance: Vec<f32>,
    /// Per light, per lane: masked luminance and diffuse column, mask, `(n·h)²`, `tan²θ_l`,
    /// `E(1 − c₅)/(2 n·v)` and `E c₅/(2 n·v)` (`c₅` Schlick's term).
    y: Vec<[f32; LANES]>,
    d: Vec<[f32; LANES]>,
    m: Vec<[f32; LANES]>,
    nh2: Vec<[f32; LANES]>,
    tan2_l: Vec<[f32; LANES]>,
    lobe_scale: Vec<[f32; LANES]>,
    schlick_scale: Vec<[f32; LANES]>,
}

/// Non-negative least squares of `y` on the columns `d` (diffuse) and `q` (lobe) from their
/// sums: `(ρ, F₀, squared residual)`.
#[inline(always)]
fn nnls2(sdd: f32, sqq: f32, sqd: f32, sdy: f32, sqy: f32, syy: f32) -> (f32, f32, f32) {
    let det = sdd * sqq - sqd * sqd;
    let (mut rho, mut f0) = if det > 1e-12 * sdd * sqq {
        ((sqq * sdy - sqd * sqy) / det, (sdd * sqy - sqd * sdy) / det)
    } else {
        (sdy / sdd, 0.0)
    };
    if f0 < 0.0 {
        f0 = 0.0;
        rho = (sdy / sdd).max(0.0);
    } else if rho < 0.0 {
        rho = 0.0;
        f0 = if sqq > 0.0 { (sqy / sqq).max(0.0) } else { 0.0 };
    }
    let e = syy - 2.0 * rho * sdy - 2.0 * f0 * sqy
        + rho * rho * sdd
        + 2.0 * rho * f0 * sqd
        + f0 * f0 * sqq;
    (rho, f0, e.max(0.0))
}

impl Work {
    pub(super) fn new(lights: usize, width: usize) -> Work {
        let lanes = || vec![[0f32; LANES]; lights];
        Work {
            width,
            lights,
            channels: std::array::from_fn(|_| vec![0f32; lights * width]),
            luminance: vec![0f32; lights * width],
            y: lanes(),
            d: lanes(),
            m: lanes(),
            nh2: lanes(),
            tan2_l: lanes(),
            lobe_scale: lanes(),
            schlick_scale: lanes(),
        }
    }

    fn read_row(&mut self, capture: &Capture, row: usize) {
        let [r, g, b] = &mut self.channels;
        capture.linear_rows(row, 0..self.width, [r, g, b]);
        for i in 0..self.lights * self.width {
            self.luminance[i] = luminance([r[i], g[i], b[i]]);
        }
    }

    /// Fills the block of `lanes` pixels from column `first`: the structure of arrays, and per
    /// lane `(tan²θ_v, kept)`.
    #[allow(clippy::too_many_arguments)]
    fn load_block(
        &mut self,
        solution: &Solution,
        sources: &[Source],
        plane: &crate::lights::SamplePlane,
        row: usize,
        first: usize,
        lanes: usize,
    ) -> ([f32; LANES], [u16; LANES]) {
        // Per lane: the normal, the solver's grey albedo, the position on the sample plane.
        let mut n = [[0f32; LANES]; 3];
        let (mut rho, mut x, mut y) = ([0f32; LANES], [0f32; LANES], [0f32; LANES]);
        let mut tan2_v = [0f32; LANES];
        for j in 0..lanes {
            let col = first + j;
            let normal = *solution.normals.get(col, row);
            let grey = luminance(*solution.albedo.get(col, row));
            if normal[2] > 0.0 && grey > 0.0 && normal.iter().all(|c| c.is_finite()) {
                for c in 0..3 {
                    n[c][j] = normal[c];
                }
                rho[j] = grey;
                tan2_v[j] = tan2(normal[2]);
            }
            let (px, py) = plane.position_mm(col, row);
            (x[j], y[j]) = (px as f32, py as f32);
        }
        let mut kept = [0f32; LANES];
        let lanes_luminance = |k: usize| {
            let mut values = [0f32; LANES];
            let start = k * self.width + first;
            values[..lanes].copy_from_slice(&self.luminance[start..start + lanes]);
            values
        };
        for (k, source) in sources.iter().enumerate() {
            let value = lanes_luminance(k);
            // The unit light direction and the irradiance per lane.
            let (mut l, mut e) = ([[0f32; LANES]; 3], [0f32; LANES]);
            match *source {
                Source::Distant(direction) => {
                    for j in 0..LANES {
                        for c in 0..3 {
                            l[c][j] = direction[c];
                        }
                        e[j] = 1.0;
                    }
                }
                Source::Point { position, scale } => {
                    for j in 0..LANES {
                        let d = [position[0] - x[j], position[1] - y[j], position[2]];
                        let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                        let inverse = 1.0 / d2.sqrt();
                        for c in 0..3 {
                            l[c][j] = d[c] * inverse;
                        }
                        e[j] = scale * inverse * inverse;
                    }
                }
            }
            let (m, yk, dk) = (&mut self.m[k], &mut self.y[k], &mut self.d[k]);
            let (nh2, tl) = (&mut self.nh2[k], &mut self.tan2_l[k]);
            let (ls, ss) = (&mut self.lobe_scale[k], &mut self.schlick_scale[k]);
            for j in 0..LANES {
                let nl = n[0][j] * l[0][j] + n[1][j] * l[1][j] + n[2][j] * l[2][j];
                let diffuse = e[j] * nl;
                let nz = n[2][j];
                // |l + v|² = 2(1 + l_z); n·(l + v) = n·l + n_z.
                let sum2 = 2.0 * (1.0 + l[2][j]);
                let keep = nl > 0.0
                    && nz > 0.0
                    && sum2 > 1e-6
                    && value[j] >= SHADOW_FRACTION * rho[j] * diffuse;
                let mask = if keep { 1.0 } else { 0.0 };
                let nl = nl.max(1e-6);
                let vh = (0.5 * sum2).sqrt();
                let schlick = (1.0 - vh).powi(5);
                let scale = mask * e[j] / (2.0 * nz.max(1e-6));
                m[j] = mask;
                yk[j] = mask * value[j];
                dk[j] = mask * diffuse;
                nh2[j] = (nl + nz) * (nl + nz) / sum2.max(1e-6);
                tl[j] = ((1.0 - nl * nl) / (nl * nl)).max(0.0);
                ls[j] = scale * (1.0 - schlick);
                ss[j] = scale * schlick;
                kept[j] += mask;
            }
        }
        (tan2_v, kept.map(|k| k as u16))
    }

    /// Fits the pixels of `row` into `out`, and returns the profile of those whose lobe is
    /// significant at the noise variance `variance`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn fit_row(
        &mut self,
        capture: &Capture,
        solution: &Solution,
        sources: &[Source],
        row: usize,
        variance: f32,
        out: &mut [PixelFit],
    ) -> Profile {
        let mut profile = Profile::default();
        self.read_row(capture, row);
        let plane = capture.plane();
        let (values, step) = grid();
        let alpha2: [f32; ROUGHNESS_STEPS] = values.map(|r| r.powi(4));
        for first in (0..self.width).step_by(LANES) {
            let lanes = LANES.min(self.width - first);
            let (tan2_v, kept) = self.load_block(solution, sources, &plane, row, first, lanes);
            let (mut sdd, mut sdy, mut syy) = ([0f32; LANES], [0f32; LANES], [0f32; LANES]);
            for k in 0..self.lights {
                for j in 0..LANES {
                    let (d, y) = (self.d[k][j], self.y[k][j]);
                    sdd[j] += d * d;
                    sdy[j] += d * y;
                    syy[j] += y * y;
                }
            }
            // The squared residual at every roughness of the grid.
            let mut errors = [[0f32; LANES]; ROUGHNESS_STEPS];
            // The lobe column orthogonal to the diffuse one: `q⊥·y` and `q⊥·q⊥`.
            let mut qys = [[0f32; LANES]; ROUGHNESS_STEPS];
            let mut qqs = [[0f32; LANES]; ROUGHNESS_STEPS];
            for (i, &a2) in alpha2.iter().enumerate() {
                let mut gv = [0f32; LANES];
                for j in 0..LANES {
                    gv[j] = (1.0 + a2 * tan2_v[j]).sqrt();
                }
                let (mut sqq, mut sqd, mut sqy) = ([0f32; LANES], [0f32; LANES], [0f32; LANES]);
                for k in 0..self.lights {
                    let (nh2, tl, scale) = (&self.nh2[k], &self.tan2_l[k], &self.lobe_scale[k]);
                    let (d, y) = (&self.d[k], &self.y[k]);
                    for j in 0..LANES {
                        let t = nh2[j] * (a2 - 1.0) + 1.0;
                        let gl = (1.0 + a2 * tl[j]).sqrt();
                        let q = scale[j] * a2 / (t * t * (gl + gv[j]));
                        sqq[j] += q * q;
                        sqd[j] += q * d[j];
                        sqy[j] += q * y[j];
                    }
                }
                for j in 0..LANES {
                    if sdd[j] > 0.0 {
                        errors[i][j] = nnls2(sdd[j], sqq[j], sqd[j], sdy[j], sqy[j], syy[j]).2;
                        qys[i][j] = sqy[j] - sqd[j] * sdy[j] / sdd[j];
                        qqs[i][j] = sqq[j] - sqd[j] * sqd[j] / sdd[j];
                    }
                }
            }
            for j in 0..lanes {
                let pixel = &mut out[first + j];
                *pixel = PixelFit {
                    kept: kept[j],
                    albedo: *solution.albedo.get(first + j, row),
                    ..PixelFit::default()
                };
                if kept[j] < 4 || sdd[j] <= 0.0 {
                    continue;
                }
                let at = (0..ROUGHNESS_STEPS)
                    .min_by(|&a, &b| errors[a][j].total_cmp(&errors[b][j]))
                    .expect("a grid");
                let (mut roughness, mut curvature) = (values[at], 0.0);
                if (1..ROUGHNESS_STEPS - 1).contains(&at) {
                    let (before, here, after) =
                        (errors[at - 1][j], errors[at][j], errors[at + 1][j]);
                    let bend = before - 2.0 * here + after;
                    if bend > 0.0 {
                        let offset = (0.5 * (before - after) / bend).clamp(-0.5, 0.5);
                        roughness = values[at] * (offset * step).exp();
                        curvature = bend / (step * step);
                    }
                }
                let lambertian = (syy[j] - sdy[j] * sdy[j] / sdd[j]).max(0.0);
                if lambertian - errors[at][j] >= MIN_SIGNIFICANCE * variance {
                    profile.pixels += 1;
                }
                profile.lambertian += lambertian as f64;
                for i in 0..ROUGHNESS_STEPS {
                    profile.qy[i] += qys[i][j] as f64;
                    profile.qq[i] += qqs[i][j].max(0.0) as f64;
                }
                let (lobe, albedo, residual) = self.solve_lane(j, roughness, tan2_v[j], first + j);
                *pixel = PixelFit {
                    lobe: Some(lobe),
                    albedo,
                    lambertian,
                    residual,
                    curvature,
                    kept: kept[j],
                };
            }
        }
        profile
    }

    /// The lane's `(ρ, F₀)` at `roughness` with the full Schlick term, its squared residual and
    /// its colour.
    fn solve_lane(
        &self,
        j: usize,
        roughness: f32,
        tan2_v: f32,
        col: usize,
    ) -> (Lobe, [f32; 3], f32) {
        let a2 = roughness.powi(4);
        let gv = (1.0 + a2 * tan2_v).sqrt();
        let shape = |k: usize| {
            let t = self.nh2[k][j] * (a2 - 1.0) + 1.0;
            let gl = (1.0 + a2 * self.tan2_l[k][j]).sqrt();
            a2 / (t * t * (gl + gv))
        };
        let mut sums = [0f32; 6];
        for k in 0..self.lights {
            if self.m[k][j] == 0.0 {
                continue;
            }
            let b = shape(k);
            let q = b * self.lobe_scale[k][j];
            let y = self.y[k][j] - b * self.schlick_scale[k][j];
            let d = self.d[k][j];
            let [sdd, sqq, sqd, sdy, sqy, syy] = &mut sums;
            *sdd += d * d;
            *sqq += q * q;
            *sqd += q * d;
            *sdy += d * y;
            *sqy += q * y;
            *syy += y * y;
        }
        let [sdd, sqq, sqd, sdy, sqy, syy] = sums;
        let (rho, f0, _) = nnls2(sdd, sqq, sqd, sdy, sqy, syy);
        let lobe = Lobe {
            f0: f0.min(1.0),
            roughness,
        };
        let (mut residual, mut colour) = (0f32, [0f32; 3]);
        for k in 0..self.lights {
            if self.m[k][j] == 0.0 {
                continue;
            }
            let specular = shape(k) * (lobe.f0 * self.lobe_scale[k][j] + self.schlick_scale[k][j]);
            let d = self.d[k][j];
            let r = self.y[k][j] - rho * d - specular;
            residual += r * r;
            for (c, channel) in self.channels.iter().enumerate() {
                colour[c] += d * (channel[k * self.width + col] - specular);
            }
        }
        (lobe, colour.map(|c| (c / sdd).max(0.0)), residual)
    }

    /// The colours of the pixels of `row` flagged in `refit` with their lobes `lobes` (the
    /// row's) fixed, into `out` (the row's).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn refit_colour(
        &mut self,
        capture: &Capture,
        solution: &Solution,
        sources: &[Source],
        row: usize,
        lobes: &[Lobe],
        refit: &[bool],
        out: &mut [[f32; 3]],
    ) {
        self.read_row(capture, row);
        let plane = capture.plane();
        for first in (0..self.width).step_by(LANES) {
            let lanes = LANES.min(self.width - first);
            if !refit[first..first + lanes].contains(&true) {
                continue;
            }
            let (tan2_v, kept) = self.load_block(solution, sources, &plane, row, first, lanes);
            for j in (0..lanes).filter(|&j| refit[first + j] && kept[j] > 0) {
                let col = first + j;
                let lobe = lobes[col];
                let a2 = lobe.alpha() * lobe.alpha();
                let gv = (1.0 + a2 * tan2_v[j]).sqrt();
                let (mut sdd, mut colour) = (0f32, [0f32; 3]);
                for k in 0..self.lights {
                    if self.m[k][j] == 0.0 {
                        continue;
                    }
                    let t = self.nh2[k][j] * (a2 - 1.0) + 1.0;
                    let gl = (1.0 + a2 * self.tan2_l[k][j]).sqrt();
                    let b = a2 / (t * t * (gl + gv));
                    let specular = b * (lobe.f0 * self.lobe_scale[k][j] + self.schlick_scale[k][j]);
                    let d = self.d[k][j];
                    sdd += d * d;
                    for (c, channel) in self.channels.iter().enumerate() {
                        colour[c] += d * (channel[k * self.width + col] - specular);
                    }
                }
                if sdd > 0.0 {
                    out[col] = colour.map(|c| (c / sdd).max(0.0));
                }
            }
        }
    }
}
