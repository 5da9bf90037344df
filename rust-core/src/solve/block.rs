//! The solvers' shared work space and kernels: one block of a row of pixels in
//! structure-of-arrays form (lights outermost: index `k * width + col`), loaded with the linear
//! RGB of every light ([`BlockWork::loaded`]), prepared (luminances and, for near-field LEDs, the
//! irradiance vector of every light at every pixel, [`BlockWork::prepare_block`]), solved by a
//! [`super::method::Method`], then fitted into the outputs ([`BlockWork::fit_block`]: normals,
//! RGB albedo, residual, kept count and confidence, as the module doc of [`super`] states).
//!
//! The kernels every solver builds on live here: Lambertian least squares
//! ([`BlockWork::solve_least_squares`]: the pseudo-inverse for distant lights, the weighted 3 × 3
//! normal equations by the adjugate for near-field LEDs, [`BlockWork::solve_weighted`]) and the
//! final fit with the capture's shading offset ([`BlockWork::solve_final`], [`super::offset`]).

use crate::color::luminance;

use super::lighting::Lighting;
use super::solution::confidence;

/// Pixels per block of a row: K lights × BLOCK pixels of work space fit in the L1 cache.
pub(super) const BLOCK: usize = 64;

/// Below this `|g|` a pixel is treated as unlit.
pub(super) const MIN_SCALED_NORMAL: f32 = 1e-9;

/// `x` with `M x = r` for the symmetric `M = [[a b c] [b d e] [c e f]]` given as
/// `[a, b, c, d, e, f]`, by the adjugate; a singular system (relative to the scale of the
/// entries: a rank-deficient kept set) gives 0.
#[inline(always)]
pub(super) fn solve_symmetric([a, b, c, d, e, f]: [f32; 6], [r0, r1, r2]: [f32; 3]) -> [f32; 3] {
    let (c00, c01, c02) = (d * f - e * e, c * e - b * f, b * e - c * d);
    let (c11, c12, c22) = (a * f - c * c, b * c - a * e, a * d - b * b);
    let det = a * c00 + b * c01 + c * c02;
    let inv = if det > 1e-9 * (a + d + f).powi(3) {
        1.0 / det
    } else {
        0.0
    };
    [
        (c00 * r0 + c01 * r1 + c02 * r2) * inv,
        (c01 * r0 + c11 * r1 + c12 * r2) * inv,
        (c02 * r0 + c12 * r1 + c22 * r2) * inv,
    ]
}

/// Where a block's results go.
pub(super) struct BlockOutput<'a> {
    pub(super) normals: &'a mut [[f32; 3]],
    pub(super) albedo: &'a mut [[f32; 3]],
    pub(super) residual: &'a mut [f32],
    pub(super) kept: &'a mut [u16],
    pub(super) confidence: &'a mut [f32],
    pub(super) model: &'a mut [u8],
}

/// Structure-of-arrays work space for one row: index `k * width + col`.
pub(super) struct BlockWork {
    pub(super) width: usize,
    pub(super) count: usize,
    pub(super) distant_vectors: Option<Vec<[f32; 3]>>,
    pub(super) intensity: Vec<f32>,
    /// Weight of every observation in the fit (1 for least squares; see [`robust`]).
    pub(super) weights: Vec<f32>,
    /// One pixel's intensities, for order statistics.
    pub(super) sorted: Vec<f32>,
    /// Every observation's standardised squared residual and 1/0 acceptance in a robust
    /// reweighting round ([`robust`]).
    pub(super) ratios: Vec<f32>,
    pub(super) accepts: Vec<f32>,
    /// Pairs of lights whose directions are close enough to share a highlight ([`robust`]).
    pub(super) highlight_neighbours: Vec<(usize, usize)>,
    /// Irradiance vector components of every light at every pixel of the row.
    pub(super) s: [Vec<f32>; 3],
    /// Their lengths `|s|`, where the shading offset needs them ([`BlockWork::needs_norms`]).
    pub(super) norms: Vec<f32>,
    /// The shading offset `c` of the fits ([`offset`]; 0: Lambertian).
    pub(super) offset: f32,
    /// While sampling for the offset's estimate: the sampled pixels' offsets.
    pub(super) offset_sampling: bool,
    pub(super) offset_samples: Vec<f32>,
    pub(super) g: [Vec<f32>; 3],
    /// Per-pixel normal equations of the near-field solve.
    pub(super) gram: [Vec<f32>; 6],
    pub(super) rhs: [Vec<f32>; 3],
    /// Linear RGB of every light at every pixel, one array per channel.
    pub(super) channels: [Vec<f32>; 3],
    /// Per-pixel sums and values of the fit: squared residual, shading energy, normal, colour,
    /// 1 where the pixel is lit (0 where `|g|` vanished), the total weight, and `|g|`.
    pub(super) sums: [Vec<f32>; 11],
    /// The model that solved each pixel of the block ([`PixelModel`] codes).
    pub(super) models: Vec<u8>,
}

impl BlockWork {
    pub(super) fn new(
        lighting: &Lighting,
        highlight_neighbours: &[(usize, usize)],
        width: usize,
    ) -> Self {
        let count = lighting.count();
        let distant_vectors = match lighting {
            Lighting::Distant { vectors, .. } => Some(vectors.clone()),
            Lighting::Point { .. } => None,
        };
        let mut work = BlockWork {
            width: 0,
            count,
            distant_vectors,
            intensity: Vec::new(),
            weights: Vec::new(),
            sorted: Vec::new(),
            ratios: Vec::new(),
            accepts: Vec::new(),
            highlight_neighbours: highlight_neighbours.to_vec(),
            s: [(); 3].map(|_| Vec::new()),
            norms: Vec::new(),
            offset: 0.0,
            offset_sampling: false,
            offset_samples: Vec::new(),
            g: [(); 3].map(|_| vec![0f32; width]),
            gram: [(); 6].map(|_| vec![0f32; width]),
            rhs: [(); 3].map(|_| vec![0f32; width]),
            channels: [(); 3].map(|_| Vec::new()),
            sums: [(); 11].map(|_| vec![0f32; width]),
            models: vec![0u8; width],
        };
        work.set_width(width);
        work
    }

    /// Sizes the work space for blocks of `width` pixels (the last block of a row may be
    /// narrower); the distant lights' constant vectors are refilled only when it changes.
    pub(super) fn set_width(&mut self, width: usize) {
        if width == self.width {
            return;
        }
        self.width = width;
        let cells = self.count * width;
        self.intensity.resize(cells, 0.0);
        self.weights.resize(cells, 0.0);
        self.ratios.resize(cells, 0.0);
        self.accepts.resize(cells, 0.0);
        for v in self.s.iter_mut().chain(&mut self.channels) {
            v.resize(cells, 0.0);
        }
        self.norms.resize(cells, 0.0);
        if let Some(vectors) = &self.distant_vectors {
            for (k, v) in vectors.iter().enumerate() {
                let range = k * width..(k + 1) * width;
                for (component, value) in self.s.iter_mut().zip(v) {
                    component[range.clone()].fill(*value);
                }
                self.norms[range].fill((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt());
            }
        }
    }

    /// The buffers for a block of `width` linear RGB samples per light.
    pub(super) fn loaded(&mut self, width: usize) -> [&mut [f32]; 3] {
        self.set_width(width);
        let [r, g, b] = &mut self.channels;
        [r, g, b]
    }

    /// Whether the fits use `|s|`: only with a shading offset (with none the terms vanish, so
    /// stale lengths do no harm).
    pub(super) fn needs_norms(&self) -> bool {
        self.offset != 0.0
    }

    /// Luminances of the loaded block and, for near-field LEDs, the irradiance vectors of every
    /// light at every pixel (distant lights' are constant, filled by [`BlockWork::set_width`]).
    #[inline(always)]
    pub(super) fn prepare_block(&mut self, lighting: &Lighting, xs: &[f32], y: f32) {
        let w = self.width;
        let [red, green, blue] = &self.channels;
        for (((i, r), g), b) in self.intensity.iter_mut().zip(red).zip(green).zip(blue) {
            *i = luminance([*r, *g, *b]);
        }
        if let Lighting::Point { positions } = lighting {
            let needs_norms = self.needs_norms();
            let [sx, sy, sz] = &mut self.s;
            let xs = &xs[..w];
            for (k, (p, scale)) in positions.iter().enumerate() {
                let range = k * w..(k + 1) * w;
                let (sx, sy, sz) = (
                    &mut sx[range.clone()],
                    &mut sy[range.clone()],
                    &mut sz[range.clone()],
                );
                let (dy, dz) = (p[1] - y, p[2]);
                for col in 0..w {
                    let dx = p[0] - xs[col];
                    let d2 = dx * dx + dy * dy + dz * dz;
                    let f = scale / (d2 * d2.sqrt());
                    sx[col] = dx * f;
                    sy[col] = dy * f;
                    sz[col] = dz * f;
                }
                if needs_norms {
                    let norms = &mut self.norms[range];
                    for col in 0..w {
                        let dx = p[0] - xs[col];
                        norms[col] = scale / (dx * dx + dy * dy + dz * dz);
                    }
                }
            }
        }
    }

    /// Computes the least-squares `g` of each pixel of the prepared block.
    #[inline(always)]
    pub(super) fn solve_least_squares(&mut self, lighting: &Lighting) {
        let w = self.width;
        match lighting {
            Lighting::Distant { pseudo_inverse, .. } => {
                let [gx, gy, gz] = &mut self.g;
                let (gx, gy, gz) = (&mut gx[..w], &mut gy[..w], &mut gz[..w]);
                gx.fill(0.0);
                gy.fill(0.0);
                gz.fill(0.0);
                for (k, p) in pseudo_inverse.iter().enumerate() {
                    let intensity = &self.intensity[k * w..(k + 1) * w];
                    for col in 0..w {
                        gx[col] += p[0] * intensity[col];
                        gy[col] += p[1] * intensity[col];
                        gz[col] += p[2] * intensity[col];
                    }
                }
            }
            Lighting::Point { .. } => self.solve_weighted(),
        }
    }

    /// `g` of each pixel from the weighted normal equations `(Σ w s sᵀ) g = Σ w s I`, solved by
    /// the adjugate; a singular system gives `g = 0` (unlit).
    #[inline(always)]
    pub(super) fn solve_weighted(&mut self) {
        let w = self.width;
        let [sx, sy, sz] = &self.s;
        let [m0, m1, m2, m3, m4, m5] = &mut self.gram;
        let [b0, b1, b2] = &mut self.rhs;
        // Slices of one length let the compiler drop bounds checks and vectorise.
        let (m0, m1, m2, m3, m4, m5) = (
            &mut m0[..w],
            &mut m1[..w],
            &mut m2[..w],
            &mut m3[..w],
            &mut m4[..w],
            &mut m5[..w],
        );
        let (b0, b1, b2) = (&mut b0[..w], &mut b1[..w], &mut b2[..w]);
        for v in [
            &mut *m0, &mut *m1, &mut *m2, &mut *m3, &mut *m4, &mut *m5, &mut *b0, &mut *b1,
            &mut *b2,
        ] {
            v.fill(0.0);
        }
        // Normal equations Σ w s sᵀ (6 distinct entries) and Σ w s I, per pixel.
        for k in 0..self.count {
            let range = k * w..(k + 1) * w;
            let (sx, sy, sz) = (&sx[range.clone()], &sy[range.clone()], &sz[range.clone()]);
            let (intensity, weight) = (&self.intensity[range.clone()], &self.weights[range]);
            for col in 0..w {
                let (vx, vy, vz) = (sx[col], sy[col], sz[col]);
                let (wx, wy, wz) = (vx * weight[col], vy * weight[col], vz * weight[col]);
                m0[col] += wx * vx;
                m1[col] += wx * vy;
                m2[col] += wx * vz;
                m3[col] += wy * vy;
                m4[col] += wy * vz;
                m5[col] += wz * vz;
                b0[col] += wx * intensity[col];
                b1[col] += wy * intensity[col];
                b2[col] += wz * intensity[col];
            }
        }
        let [gx, gy, gz] = &mut self.g;
        let (gx, gy, gz) = (&mut gx[..w], &mut gy[..w], &mut gz[..w]);
        for col in 0..w {
            let gram = [m0[col], m1[col], m2[col], m3[col], m4[col], m5[col]];
            [gx[col], gy[col], gz[col]] = solve_symmetric(gram, [b0[col], b1[col], b2[col]]);
        }
    }

    /// [`BlockWork::solve_weighted`], then the shading offset's fit where there is one: the
    /// last fit of the robust and dichromatic solvers (their rounds, which only choose the
    /// observations, stay Lambertian).
    #[inline(always)]
    pub(super) fn solve_final(&mut self) {
        self.solve_weighted();
        if self.offset != 0.0 {
            self.shift_by_offset();
        }
    }

    /// Normals, RGB albedo, residual, kept count and confidence from `g` and the observations'
    /// weights (see the module doc): sums run over the observations in proportion to their
    /// weight, so a robust fit's rejected ones (weight 0) do not count. With a shading offset
    /// the shading and the residual are the offset model's ([`offset`]).
    #[inline(always)]
    pub(super) fn fit_block(&mut self, out: BlockOutput) {
        if self.offset != 0.0 {
            self.fit_block_with::<true>(out);
        } else {
            self.fit_block_with::<false>(out);
        }
    }

    #[inline(always)]
    fn fit_block_with<const OFFSET: bool>(&mut self, out: BlockOutput) {
        let (w, c) = (self.width, self.offset);
        let BlockOutput {
            normals,
            albedo,
            residual,
            kept,
            confidence: confidence_out,
            model: _,
        } = out;
        let [sx, sy, sz] = &self.s;
        let (gx, gy, gz) = (&self.g[0][..w], &self.g[1][..w], &self.g[2][..w]);
        let [squared_error, shading_energy, nx, ny, nz, red, green, blue, lit, total_weight, length] =
            &mut self.sums;
        let (lit, total_weight, length) = (&mut lit[..w], &mut total_weight[..w], &mut length[..w]);
        let (squared_error, shading_energy) = (&mut squared_error[..w], &mut shading_energy[..w]);
        let (nx, ny, nz) = (&mut nx[..w], &mut ny[..w], &mut nz[..w]);
        let (red, green, blue) = (&mut red[..w], &mut green[..w], &mut blue[..w]);
        let (normals, albedo, residual) = (&mut normals[..w], &mut albedo[..w], &mut residual[..w]);
        let (kept, confidence_out) = (&mut kept[..w], &mut confidence_out[..w]);
        for v in [
            &mut *squared_error,
            &mut *shading_energy,
            &mut *red,
            &mut *green,
            &mut *blue,
            &mut *total_weight,
        ] {
            v.fill(0.0);
        }
        for col in 0..w {
            length[col] = (gx[col] * gx[col] + gy[col] * gy[col] + gz[col] * gz[col]).sqrt();
            let is_lit = length[col] > MIN_SCALED_NORMAL;
            let inverse = if is_lit { 1.0 / length[col] } else { 0.0 };
            nx[col] = gx[col] * inverse;
            ny[col] = gy[col] * inverse;
            nz[col] = if is_lit { gz[col] * inverse } else { 1.0 };
            lit[col] = if is_lit { 1.0 } else { 0.0 };
        }
        for k in 0..self.count {
            let range = k * w..(k + 1) * w;
            let (sx, sy, sz) = (&sx[range.clone()], &sy[range.clone()], &sz[range.clone()]);
            let intensity = &self.intensity[range.clone()];
            let (weight, norm) = (&self.weights[range.clone()], &self.norms[range.clone()]);
            let [r, g, b] = &self.channels;
            let (r, g, b) = (&r[range.clone()], &g[range.clone()], &b[range]);
            for col in 0..w {
                let (mut predicted, mut cosine) = (
                    sx[col] * gx[col] + sy[col] * gy[col] + sz[col] * gz[col],
                    sx[col] * nx[col] + sy[col] * ny[col] + sz[col] * nz[col],
                );
                if OFFSET {
                    let deficit = c * norm[col];
                    predicted -= deficit * length[col];
                    cosine -= deficit;
                }
                let error = intensity[col] - predicted;
                squared_error[col] += weight[col] * error * error;
                total_weight[col] += weight[col];
                let shading = cosine.max(0.0) * weight[col];
                shading_energy[col] += shading * shading;
                red[col] += r[col] * shading;
                green[col] += g[col] * shading;
                blue[col] += b[col] * shading;
            }
        }
        for col in 0..w {
            let count = total_weight[col];
            residual[col] = if count > 0.0 {
                (squared_error[col] / count).sqrt()
            } else {
                0.0
            };
            normals[col] = [nx[col], ny[col], nz[col]];
            let scale = if shading_energy[col] > 0.0 {
                lit[col] / shading_energy[col]
            } else {
                0.0
            };
            albedo[col] = [red[col] * scale, green[col] * scale, blue[col] * scale];
            kept[col] = (count * lit[col]).round() as u16;
            confidence_out[col] = confidence(count * lit[col], residual[col], length[col]);
        }
    }

    /// Moves each pixel's Lambertian fit `g = u` (just solved from `gram` and `rhs`) to the fit
    /// with the shading offset `c = self.offset`: `g = u + c·t·v` ([`super::offset`]'s module doc). A pixel whose
    /// quadratic has no positive leading coefficient keeps `u`.
    #[inline(always)]
    pub(super) fn shift_by_offset(&mut self) {
        let (w, c) = (self.width, self.offset);
        let [sx, sy, sz] = &self.s;
        let [m0, m1, m2, m3, m4, m5] = &self.gram;
        let [p0, p1, p2] = &mut self.rhs;
        let (p0, p1, p2) = (&mut p0[..w], &mut p1[..w], &mut p2[..w]);
        for v in [&mut *p0, &mut *p1, &mut *p2] {
            v.fill(0.0);
        }
        for k in 0..self.count {
            let range = k * w..(k + 1) * w;
            let (sx, sy, sz) = (&sx[range.clone()], &sy[range.clone()], &sz[range.clone()]);
            let (norm, weight) = (&self.norms[range.clone()], &self.weights[range]);
            for col in 0..w {
                let scale = weight[col] * norm[col];
                p0[col] += scale * sx[col];
                p1[col] += scale * sy[col];
                p2[col] += scale * sz[col];
            }
        }
        let [gx, gy, gz] = &mut self.g;
        for col in 0..w {
            let gram = [m0[col], m1[col], m2[col], m3[col], m4[col], m5[col]];
            let v = solve_symmetric(gram, [p0[col], p1[col], p2[col]]);
            let u = [gx[col], gy[col], gz[col]];
            let uv = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
            let (uu, vv) = (
                u[0] * u[0] + u[1] * u[1] + u[2] * u[2],
                v[0] * v[0] + v[1] * v[1] + v[2] * v[2],
            );
            let lead = 1.0 - c * c * vv;
            let t = (c * uv + (c * c * uv * uv + lead * uu).max(0.0).sqrt()) / lead;
            let step = if lead > 0.01 && t.is_finite() {
                c * t
            } else {
                0.0
            };
            gx[col] += step * v[0];
            gy[col] += step * v[1];
            gz[col] += step * v[2];
        }
    }
}
