//! Image quilting (A. A. Efros and W. T. Freeman, "Image quilting for texture synthesis and
//! transfer", SIGGRAPH 2001): a structured texture (a weave, a print, a knit) is grown by
//! laying square blocks of the source in raster order, each overlapping its left and upper
//! neighbours by `overlap` pixels, chosen among the source blocks whose overlap matches well,
//! and joined along the minimum-error boundary cut through the overlap.
//!
//! **Matching.** A block's error is the sum of squared differences over its overlap with the
//! blocks already laid, of the height (divided by its standard deviation) and of the albedo's
//! luminance (divided by its), so relief and colour count alike — normalised by the energy of
//! both overlaps (`Σ(a − b)² / (Σa² + Σb²)`, features about their means): the plain sum
//! favours blocks whose overlap is flat, which leaves out a sandpaper's sparse tall grains
//! (Sq −18 %, Sku 6.5 for 18 on a rendered one). The candidates are
//! [`CANDIDATES`] source positions drawn by the seeded generator, the [`REFINED`] best of them
//! refined by an exhaustive search ±[`REFINE_RADIUS_PX`] around each; the block is drawn
//! uniformly among the candidates within `1 +` [`TOLERANCE`] of the least error (§2.1 of the
//! paper: "within some error tolerance"), so the output does not copy one path of the source.
//!
//! **Cut** (§2.1): through the left overlap, the vertical path of least cumulative per-pixel
//! error by dynamic programming (each row's pixel within ±1 column of the previous row's); the
//! new block covers the pixels right of it. The same through the top overlap, horizontally; in
//! the corner the new block covers the pixels on its side of both cuts. Heights, albedo —
//! every channel — switch along the same cut, so the surface stays one.

use rayon::prelude::*;
use serde_json::json;

use super::{check_output_pixels, check_source, mean_variance, provenance, Planes};
use crate::color::luminance;
use crate::error::{Error, Result};
use crate::heightfield::Edges;
use crate::rng::Rng;
use crate::texture::Texture;

/// Random source positions tried per block.
pub const CANDIDATES: usize = 1500;
/// Best candidates refined by a local search.
pub const REFINED: usize = 8;
/// Radius of the local search, px.
pub const REFINE_RADIUS_PX: i64 = 2;
/// Relative error tolerance of the block choice.
pub const TOLERANCE: f64 = 0.1;

/// Block geometry of [`quilt`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuiltOptions {
    /// Side of a block, px (at least 8 and at most the source's shorter side).
    pub block_px: usize,
    /// Overlap between neighbouring blocks, px (at least 2 and under half the block).
    pub overlap_px: usize,
}

impl QuiltOptions {
    /// Blocks of about a quarter of the source's shorter side (at least 8 px), overlapping by a
    /// sixth of the block, as in the paper.
    pub fn for_source(texture: &Texture) -> QuiltOptions {
        let (w, h) = texture.size();
        QuiltOptions::with_block(w.min(h) / 4)
    }

    /// Blocks of `block_px` overlapping by a sixth of the block (at least 2 px).
    pub fn with_block(block_px: usize) -> QuiltOptions {
        let block_px = block_px.max(8);
        QuiltOptions {
            block_px,
            overlap_px: (block_px / 6).max(2),
        }
    }
}

/// The matching features of the source: height and luminance, each over its standard deviation.
struct Features {
    width: usize,
    values: Vec<[f32; 2]>,
}

impl Features {
    fn of(planes: &Planes) -> Features {
        let [height, r, g, b] = &planes.channels;
        let lum: Vec<f64> = (0..height.len())
            .map(|i| luminance([r[i] as f32, g[i] as f32, b[i] as f32]) as f64)
            .collect();
        let standardise = |v: &[f64]| {
            let (mean, variance) = mean_variance(v);
            (mean, 1.0 / variance.sqrt().max(1e-12))
        };
        let ((mh, sh), (ml, sl)) = (standardise(height), standardise(&lum));
        Features {
            width: planes.width,
            values: height
                .iter()
                .zip(&lum)
                .map(|(z, l)| [((z - mh) * sh) as f32, ((l - ml) * sl) as f32])
                .collect(),
        }
    }

    fn at(&self, col: usize, row: usize) -> [f32; 2] {
        self.values[row * self.width + col]
    }
}

/// Squared feature difference.
fn difference(a: [f32; 2], b: [f32; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)) as f64
}

/// A quilt of `texture` of `size` pixels (module doc), deterministic in `seed`.
pub fn quilt(
    texture: &Texture,
    size: (usize, usize),
    options: QuiltOptions,
    seed: u64,
) -> Result<Texture> {
    check_source("source", texture)?;
    check_output_pixels("size_mm", size)?;
    let (sw, sh) = texture.size();
    let QuiltOptions {
        block_px: block,
        overlap_px: overlap,
    } = options;
    if block < 8 || block > sw.min(sh) {
        return Err(Error::parameter(
            "patch_mm",
            format!(
                "a block of {block} px; must be at least 8 px and at most the source's shorter \
                 side ({} px)",
                sw.min(sh)
            ),
        ));
    }
    if overlap < 2 || 2 * overlap >= block {
        return Err(Error::parameter(
            "overlap",
            format!("{overlap} px for blocks of {block} px; must be at least 2 and under half"),
        ));
    }
    let source = Planes::levelled(texture)?;
    let features = Features::of(&source);
    let step = block - overlap;
    let blocks = |side: usize| (side.saturating_sub(overlap)).div_ceil(step).max(1);
    let (nx, ny) = (blocks(size.0), blocks(size.1));
    let canvas_size = (nx * step + overlap, ny * step + overlap);
    let mut canvas = Planes::zeroed(canvas_size, source.pixel_size_mm);
    let mut canvas_features = vec![[0f32; 2]; canvas_size.0 * canvas_size.1];
    let mut rng = Rng::new(seed);
    let positions = (sw - block + 1, sh - block + 1);
    for by in 0..ny {
        for bx in 0..nx {
            let at = (bx * step, by * step);
            let overlaps = (bx > 0, by > 0);
            let placed =
                |c: usize, r: usize| canvas_features[(at.1 + r) * canvas_size.0 + at.0 + c];
            // The error of the source block at (sx, sy) over the overlap region.
            let error = |(sx, sy): (usize, usize)| -> f64 {
                let (mut sum, mut energy) = (0.0, 0.0);
                for r in 0..block {
                    let columns = if overlaps.1 && r < overlap {
                        0..block
                    } else if overlaps.0 {
                        0..overlap
                    } else {
                        0..0
                    };
                    for c in columns {
                        let (a, b) = (features.at(sx + c, sy + r), placed(c, r));
                        sum += difference(a, b);
                        energy += difference(a, [0.0; 2]) + difference(b, [0.0; 2]);
                    }
                }
                sum / energy.max(1e-12)
            };
            let choice = if overlaps == (false, false) {
                (
                    rng.next_u64() as usize % positions.0,
                    rng.next_u64() as usize % positions.1,
                )
            } else {
                let drawn: Vec<(usize, usize)> = (0..CANDIDATES)
                    .map(|_| {
                        (
                            rng.next_u64() as usize % positions.0,
                            rng.next_u64() as usize % positions.1,
                        )
                    })
                    .collect();
                let mut scored: Vec<((usize, usize), f64)> =
                    drawn.par_iter().map(|&p| (p, error(p))).collect();
                scored.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
                let mut refined: Vec<((usize, usize), f64)> = scored[..REFINED.min(scored.len())]
                    .par_iter()
                    .flat_map_iter(|&((x, y), _)| {
                        // The window row by row, as one flat range (nested inclusive ranges
                        // trip memcheck's uninitialised-value check on their niche).
                        let side = 2 * REFINE_RADIUS_PX + 1;
                        let (x, y) = (x as i64 - REFINE_RADIUS_PX, y as i64 - REFINE_RADIUS_PX);
                        (0..side * side).map(move |k| (x + k % side, y + k / side))
                    })
                    .filter(|&(x, y)| {
                        x >= 0 && y >= 0 && (x as usize) < positions.0 && (y as usize) < positions.1
                    })
                    .map(|(x, y)| {
                        let p = (x as usize, y as usize);
                        (p, error(p))
                    })
                    .collect();
                refined.extend_from_slice(&scored);
                refined.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
                refined.dedup_by_key(|c| c.0);
                let best = refined[0].1;
                let within = refined
                    .iter()
                    .take_while(|c| c.1 <= best * (1.0 + TOLERANCE) + 1e-12)
                    .count();
                refined[rng.next_u64() as usize % within].0
            };
            let mask = cut_mask(block, overlap, overlaps, |c, r| {
                difference(features.at(choice.0 + c, choice.1 + r), placed(c, r))
            });
            for r in 0..block {
                for c in 0..block {
                    if !mask[r * block + c] {
                        continue;
                    }
                    let to = (at.1 + r) * canvas_size.0 + at.0 + c;
                    let from = (choice.1 + r) * sw + choice.0 + c;
                    for channel in 0..4 {
                        canvas.channels[channel][to] = source.channels[channel][from];
                    }
                    canvas_features[to] = features.values[from];
                }
            }
        }
    }
    let d = source.pixel_size_mm;
    let provenance = provenance(
        "remix grow",
        &[texture],
        json!({
            "method": "quilting",
            "seed": seed,
            "width_mm": size.0 as f64 * d,
            "height_mm": size.1 as f64 * d,
            "block_mm": block as f64 * d,
            "overlap_mm": overlap as f64 * d,
        }),
    );
    canvas
        .crop((0, 0), size)
        .into_texture(Edges::OneSided, provenance)
}

/// Which pixels of a `block × block` block the new block covers: those past the minimum-error
/// cuts through its left (`overlaps.0`) and top (`overlaps.1`) overlaps (module doc); `error`
/// is the per-pixel error at (column, row) of the block.
fn cut_mask(
    block: usize,
    overlap: usize,
    overlaps: (bool, bool),
    error: impl Fn(usize, usize) -> f64,
) -> Vec<bool> {
    let mut mask = vec![true; block * block];
    if overlaps.0 {
        // Vertical cut: for each row, the first column the new block covers.
        let path = min_cut(block, overlap, |along, across| error(across, along));
        for (r, &c) in path.iter().enumerate() {
            for m in &mut mask[r * block..r * block + c] {
                *m = false;
            }
        }
    }
    if overlaps.1 {
        let path = min_cut(block, overlap, &error);
        for (c, &r) in path.iter().enumerate() {
            for row in 0..r {
                mask[row * block + c] = false;
            }
        }
    }
    mask
}

/// The minimum cumulative-error path along `length` steps through a band `width` wide, each step
/// within ±1 of the last (`error(along, across)`); returns, per step, the first index past the
/// path (the cut pixel itself goes to the new block).
fn min_cut(length: usize, width: usize, error: impl Fn(usize, usize) -> f64) -> Vec<usize> {
    let mut cost = vec![0.0; length * width];
    for (j, c) in cost[..width].iter_mut().enumerate() {
        *c = error(0, j);
    }
    for i in 1..length {
        for j in 0..width {
            let previous = (j.saturating_sub(1)..=(j + 1).min(width - 1))
                .map(|k| cost[(i - 1) * width + k])
                .fold(f64::INFINITY, f64::min);
            cost[i * width + j] = error(i, j) + previous;
        }
    }
    let argmin = |i: usize, range: std::ops::RangeInclusive<usize>| {
        range
            .min_by(|&a, &b| cost[i * width + a].total_cmp(&cost[i * width + b]))
            .expect("a non-empty band")
    };
    let mut path = vec![0; length];
    path[length - 1] = argmin(length - 1, 0..=width - 1);
    for i in (0..length - 1).rev() {
        let j = path[i + 1];
        path[i] = argmin(i, j.saturating_sub(1)..=(j + 1).min(width - 1));
    }
    path
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cut_follows_the_cheapest_path_through_the_overlap() {
        // Errors zero along a zig-zag, one elsewhere: the path is that zig-zag.
        let (length, width) = (9, 4);
        let expected = [1usize, 2, 3, 3, 2, 1, 0, 0, 1];
        let path = min_cut(
            length,
            width,
            |i, j| if j == expected[i] { 0.0 } else { 1.0 },
        );
        assert_eq!(path, expected);
    }

    #[test]
    fn the_mask_leaves_the_old_side_of_both_cuts() {
        // Cheapest at column 2 for the vertical cut and at row 1 for the horizontal one.
        let (block, overlap) = (8, 3);
        let error = |c: usize, r: usize| f64::from(u8::from(c != 2) + u8::from(r != 1));
        let mask = cut_mask(block, overlap, (true, true), error);
        for r in 0..block {
            for c in 0..block {
                assert_eq!(mask[r * block + c], c >= 2 && r >= 1, "({c},{r})");
            }
        }
    }
}
