//! What a synthesis must keep beyond the spectrum: the texture's cells (grains, pebbles, yarn
//! floats), counted as the connected regions of its excursion set, and the choice of
//! [`super::GrowMethod::Auto`] made by a surrogate test on that count.
//!
//! **Cells.** After the least-squares plane, the height `z` with mean `μ` and standard deviation
//! `σ`; the excursion set `{z > μ + ½σ}`; its 4-connected regions of at least
//! [`MIN_CELL_PX`] pixels are the cells; their number over the field's area is the cell density
//! (cells / mm²). A random-phase field (Galerne, Gousseau & Morel 2011) has the source's spectrum
//! — so the same autocorrelation, which cannot tell them apart — but Gaussian statistics: a grain
//! of sandpaper or a pebble of leather, with its flat top and steep edge, breaks into several
//! excursions or merges with its neighbours. The excursion set is the classic higher-order
//! descriptor of random fields (Adler & Taylor 2007: its Euler characteristic depends on more
//! than the spectrum unless the field is Gaussian).
//!
//! **Auto (the default of `remix grow`).** A source with a repeat ([`super::tile::
//! structural_periods`]: weaves, prints) is quilted; otherwise its random-phase surrogate at the
//! source's own size (the surrogate-data test of Theiler et al. 1992) is counted too: when the
//! surrogate's cell density is within [`SURROGATE_TOLERANCE`] of the source's, the source is
//! Gaussian-like and random-phase synthesis (seamless, fastest) keeps what it has; when not,
//! random phase would turn its cells into noise and the source is quilted (Efros & Freeman
//! 2001), which copies its cells whole. The choice and the numbers behind it go into the
//! result's provenance (`report.json`).

use serde_json::{json, Value};

use super::random_phase::random_phase;
use super::tile::structural_periods;
use super::GrowMethod;
use crate::analysis::filter::{remove_form, Form};
use crate::error::Result;
use crate::texture::Texture;

/// Smallest region of the excursion set counted as a cell, pixels (smaller ones are noise).
pub const MIN_CELL_PX: usize = 3;

/// The largest relative difference of cell density for which a random-phase surrogate is taken
/// to keep the source's structure.
pub const SURROGATE_TOLERANCE: f64 = 0.1;

/// Cells per mm² of `texture`'s height (module doc).
pub fn cell_density_per_mm2(texture: &Texture) -> Result<f64> {
    let (w, h) = texture.size();
    let z = remove_form(texture.height_field(), Form::Plane)?;
    let n = z.len().max(1) as f64;
    let mean = z.iter().sum::<f64>() / n;
    let sigma = (z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    let level = mean + 0.5 * sigma;
    let above: Vec<bool> = z.iter().map(|&v| v > level).collect();
    let (dx, dy) = texture.spacing_mm();
    Ok(count_regions(&above, (w, h), MIN_CELL_PX) as f64 / (w as f64 * dx * h as f64 * dy))
}

/// The 4-connected regions of `set` (`w × h`, row-major) with at least `min_px` pixels.
fn count_regions(set: &[bool], (w, h): (usize, usize), min_px: usize) -> usize {
    let mut seen = vec![false; set.len()];
    let mut stack = Vec::new();
    let mut regions = 0;
    for start in 0..set.len() {
        if !set[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let mut size = 0;
        while let Some(i) = stack.pop() {
            size += 1;
            let (c, r) = (i % w, i / w);
            let neighbours = [
                (c > 0).then(|| i - 1),
                (c + 1 < w).then(|| i + 1),
                (r > 0).then(|| i - w),
                (r + 1 < h).then(|| i + w),
            ];
            for j in neighbours.into_iter().flatten() {
                if set[j] && !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
        if size >= min_px {
            regions += 1;
        }
    }
    regions
}

/// The method [`GrowMethod::Auto`] picks for `texture` (never `Auto`), and why, as the
/// provenance's `auto` object (module doc). `seed` seeds the surrogate.
pub fn choose_grow_method(texture: &Texture, seed: u64) -> Result<(GrowMethod, Value)> {
    let periods = structural_periods(texture)?;
    if periods.structured() {
        let d = texture.pixel_size_mm();
        return Ok((
            GrowMethod::Quilting,
            json!({
                "rule": "a repeat: quilting keeps it",
                "repeat_x_mm": periods.x_px.map(|p| p * d),
                "repeat_y_mm": periods.y_px.map(|p| p * d),
            }),
        ));
    }
    let source = cell_density_per_mm2(texture)?;
    let surrogate = cell_density_per_mm2(&random_phase(texture, texture.size(), seed)?)?;
    let difference = if source > 0.0 {
        (surrogate - source).abs() / source
    } else if surrogate > 0.0 {
        f64::INFINITY
    } else {
        0.0
    };
    let (method, rule) = if difference <= SURROGATE_TOLERANCE {
        (
            GrowMethod::RandomPhase,
            "no repeat, and its random-phase surrogate has its cells: random phase keeps them",
        )
    } else {
        (
            GrowMethod::Quilting,
            "no repeat, but random phase changes its cells: quilting copies them whole",
        )
    };
    Ok((
        method,
        json!({
            "rule": rule,
            "cells_per_mm2": source,
            "surrogate_cells_per_mm2": surrogate,
            "tolerance": SURROGATE_TOLERANCE,
        }),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_are_four_connected_and_small_ones_are_left_out() {
        // Two regions of 4 pixels that touch only diagonally (two regions, not one) and a
        // single pixel (noise), on a 6 × 4 field.
        #[rustfmt::skip]
        let set = [
            1, 1, 0, 0, 0, 1,
            1, 1, 0, 1, 0, 0,
            0, 0, 1, 1, 0, 0,
            0, 0, 0, 1, 0, 0,
        ]
        .map(|v| v == 1);
        assert_eq!(count_regions(&set, (6, 4), 3), 2);
        assert_eq!(count_regions(&set, (6, 4), 1), 3);
        assert_eq!(count_regions(&set, (6, 4), 5), 0);
    }
}
