//! By-example noise with histogram-preserving blending (E. Heitz and F. Neyret,
//! "High-Performance By-Example Noise using a Histogram-Preserving Blending Operator",
//! Proc. ACM CGIT 1(2), 2018): an unbounded, aperiodic texture evaluated independently at any
//! pixel, so a 2 m panel is computed region by region without ever being stored whole.
//!
//! **Preparation.** Per channel (height, levelled, and each albedo channel), the source is
//! Gaussianised by rank, `G = T(u)` ([`super::histogram`]).
//!
//! **Evaluation** (§3–4 and the paper's Algorithm 1): the plane is covered by equilateral
//! triangles of side `cell` (pixels; by default the source's shorter side over `2√3`, the
//! paper's scale) — the lattice `s = (x − y/√3, 2y/√3) / cell`; a pixel lies in one triangle with
//! barycentric weights `w₁, w₂, w₃`. Each lattice vertex `v` at `x_v` gets a random centre
//! `c_v` in the source (a hash of the vertex and the seed) at least `cell` + 1 pixels from its
//! border, and the triangle's pixels read the source at `x − x_v + c_v`: every pixel a vertex
//! weighs lies within `cell` of it, so no lookup leaves the source and nothing wraps (the
//! paper wraps a tileable input; a scan does not tile, and its periodic component would
//! change its autocorrelation). The output is `T⁻¹( Σ wᵢ G(x − x_vᵢ + c_vᵢ) / √(Σ wᵢ²) )`: a
//! variance-preserving blend of three Gaussian samples is Gaussian again, so `T⁻¹` restores
//! the source's histogram where a linear blend would wash contrast out. The value at a pixel
//! depends only on its coordinates, the seed and the source, never on the region asked for.
//! Offsets are rounded to whole pixels, so no source value is interpolated.
//!
//! **Sharpened weights** (B. Burley, "On Histogram-Preserving Blending for Randomized Texture
//! Tiling", JCGT 8(4), 2019, §3): the weights are squared ([`BLEND_EXPONENT`]) and renormalised
//! before the blend, so more of each triangle is mostly one sample. The blend decouples slopes
//! from heights — a steep flank of one sample lands on whatever height the mix has — so the
//! blended zones carry more slope than the source: measured on rendered textures with these
//! weights, Sdq +0.9 % (jacquard), +4.7 % (twill), +6.8 % (FDM layers), +7.9 % (sandpaper);
//! higher exponents steepen the transitions instead and do no better.
//!
//! The blend keeps each channel's histogram and, within a triangle, the source's
//! autocorrelation; it does not decorrelate the colour channels first (the paper's optional PCA
//! step), so colours mix per channel.

use std::path::PathBuf;

use rayon::prelude::*;
use serde_json::json;

use super::histogram::GaussianTransform;
use super::{check_output_pixels, check_source, Planes};
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::heightfield::Edges;
use crate::rng::hash;
use crate::texture::{Provenance, Texture};

/// Exponent of the sharpened blend weights (module doc).
pub const BLEND_EXPONENT: i32 = 2;

/// A prepared by-example noise of one source (module doc).
#[derive(Debug, Clone)]
pub struct ByExampleNoise {
    source_size: (usize, usize),
    pixel_size_mm: f64,
    gaussian: [Vec<f32>; 4],
    transforms: [GaussianTransform; 4],
    cell_px: f64,
    seed: u64,
    /// The source's own sources, for the provenance.
    sources: Vec<PathBuf>,
}

impl ByExampleNoise {
    /// Prepares the noise of `texture`: `cell_mm` is the lattice cell (default: the paper's
    /// scale, the shorter side over 2√3), at most half the source's shorter side less 3 px.
    pub fn new(texture: &Texture, cell_mm: Option<f64>, seed: u64) -> Result<ByExampleNoise> {
        check_source("source", texture)?;
        let (w, h) = texture.size();
        let d = texture.pixel_size_mm();
        let shorter = w.min(h) as f64;
        let cell_px = cell_mm.map_or(shorter / (2.0 * 3f64.sqrt()), |mm| mm / d);
        let largest = (shorter - 3.0) / 2.0;
        if !(cell_px >= 4.0 && cell_px <= largest) {
            return Err(Error::parameter(
                "patch_mm",
                format!(
                    "{} mm; the by-example cell must be at least 4 pixels ({} mm) and at most \
                     (the source's shorter side − 3 px) / 2 ({} mm)",
                    cell_px * d,
                    4.0 * d,
                    largest * d
                ),
            ));
        }
        let planes = Planes::levelled(texture)?;
        let prepared = planes
            .channels
            .each_ref()
            .map(|c| GaussianTransform::with_scores(c));
        let gaussian = prepared
            .each_ref()
            .map(|(_, scores)| scores.iter().map(|&g| g as f32).collect());
        let transforms = prepared.map(|(transform, _)| transform);
        Ok(ByExampleNoise {
            source_size: (w, h),
            pixel_size_mm: d,
            gaussian,
            transforms,
            cell_px,
            seed,
            sources: texture.provenance().sources.clone(),
        })
    }

    /// The lattice cell, mm.
    pub fn cell_mm(&self) -> f64 {
        self.cell_px * self.pixel_size_mm
    }

    /// The lookup offset `c_v − x_v` of lattice vertex `(i, j)`, whole pixels (module doc).
    fn offset(&self, (i, j): (i64, i64)) -> (i64, i64) {
        let bits = hash(&[self.seed, i as u64, j as u64]);
        let margin = self.cell_px.ceil() + 1.0;
        let centre = |bits: u64, side: usize| {
            let span = side as f64 - 1.0 - 2.0 * margin;
            margin + (bits as f64 / u32::MAX as f64) * span
        };
        let (cx, cy) = (
            centre(bits >> 32, self.source_size.0),
            centre(bits & 0xFFFF_FFFF, self.source_size.1),
        );
        // The vertex's position: s = (i, j) at (i + j/2, j·√3/2)·cell.
        let (vx, vy) = (
            (i as f64 + j as f64 / 2.0) * self.cell_px,
            j as f64 * 3f64.sqrt() / 2.0 * self.cell_px,
        );
        ((cx - vx).round() as i64, (cy - vy).round() as i64)
    }

    /// The three vertices and weights of the triangle holding pixel `(x, y)` (module doc).
    fn triangle(&self, x: f64, y: f64) -> [((i64, i64), f64); 3] {
        let (u, v) = (x / self.cell_px, y / self.cell_px);
        let skewed = (u - v / 3f64.sqrt(), 2.0 * v / 3f64.sqrt());
        let base = (skewed.0.floor() as i64, skewed.1.floor() as i64);
        let (fx, fy) = (skewed.0 - base.0 as f64, skewed.1 - base.1 as f64);
        let fz = 1.0 - fx - fy;
        if fz > 0.0 {
            [
                (base, fz),
                ((base.0, base.1 + 1), fy),
                ((base.0 + 1, base.1), fx),
            ]
        } else {
            [
                ((base.0 + 1, base.1 + 1), -fz),
                ((base.0 + 1, base.1), 1.0 - fy),
                ((base.0, base.1 + 1), 1.0 - fx),
            ]
        }
    }

    /// Height and albedo channels at output pixel `(x, y)` (module doc).
    fn value(&self, x: i64, y: i64) -> [f64; 4] {
        let (sw, sh) = self.source_size;
        let mut triangle = self.triangle(x as f64, y as f64);
        let total: f64 = triangle
            .iter_mut()
            .map(|t| {
                t.1 = t.1.max(0.0).powi(BLEND_EXPONENT);
                t.1
            })
            .sum();
        triangle.iter_mut().for_each(|t| t.1 /= total);
        let norm = triangle.iter().map(|t| t.1 * t.1).sum::<f64>().sqrt();
        let mut blended = [0.0; 4];
        for &(vertex, weight) in &triangle {
            let (ox, oy) = self.offset(vertex);
            // Within the source by the choice of centres; clamped against rounding only.
            let sx = (x + ox).clamp(0, sw as i64 - 1) as usize;
            let sy = (y + oy).clamp(0, sh as i64 - 1) as usize;
            for (channel, b) in blended.iter_mut().enumerate() {
                *b += weight * self.gaussian[channel][sy * sw + sx] as f64;
            }
        }
        std::array::from_fn(|channel| self.transforms[channel].inverse(blended[channel] / norm))
    }

    /// Height and albedo planes of the `size` region whose top-left pixel is `origin` (pixels
    /// of the unbounded output plane).
    fn planes(&self, origin: (i64, i64), size: (usize, usize)) -> Planes {
        let mut out = Planes::zeroed(size, self.pixel_size_mm);
        let w = size.0;
        let [height, red, green, blue] = &mut out.channels;
        height
            .par_chunks_mut(w)
            .zip(red.par_chunks_mut(w))
            .zip(green.par_chunks_mut(w))
            .zip(blue.par_chunks_mut(w))
            .enumerate()
            .for_each(|(r, (((height, red), green), blue))| {
                let y = origin.1 + r as i64;
                for c in 0..w {
                    let [z, r, g, b] = self.value(origin.0 + c as i64, y);
                    (height[c], red[c], green[c], blue[c]) = (z, r, g, b);
                }
            });
        out
    }

    /// The texture of the `size` region whose top-left pixel is `origin`: the same values
    /// wherever a region starts, normals included (they are taken with a one-pixel margin).
    pub fn evaluate(&self, origin: (i64, i64), size: (usize, usize)) -> Result<Texture> {
        check_output_pixels("size_mm", size)?;
        if size.0 == 0 || size.1 == 0 {
            return Err(Error::parameter("size_mm", "an empty region"));
        }
        let margin = self.planes((origin.0 - 1, origin.1 - 1), (size.0 + 2, size.1 + 2));
        let with_margin = margin.height_field().normals(Edges::OneSided);
        let inner = margin.crop((1, 1), size);
        let (w, h) = size;
        let normals = Grid::from_fn(w, h, |c, r| *with_margin.get(c + 1, r + 1));
        let d = self.pixel_size_mm;
        let provenance = Provenance {
            method: "remix grow".into(),
            sources: self.sources.clone(),
            parameters: json!({
                "method": "by-example",
                "seed": self.seed,
                "cell_mm": self.cell_mm(),
                "origin_mm": [origin.0 as f64 * d, origin.1 as f64 * d],
                "width_mm": w as f64 * d,
                "height_mm": h as f64 * d,
            }),
        };
        inner.into_texture_with_normals(normals, provenance)
    }
}
