//! Feature parameters of ISO 25178-2:2021 §5: hills segmented by watershed, pruned by Wolf
//! pruning, counted (`Spd`) and their peaks' curvature averaged (`Spc`).
//!
//! **Segmentation** (§5.3, 8-connected as surfalize): every pixel drains to its lowest
//! 8-neighbour (steepest descent on −z for hills), so each basin is the catchment of one
//! regional extremum. **Wolf pruning** (ISO 25178-3 Table 2, threshold [`WOLF_PRUNING_PERCENT`]
//! of Sz): repeatedly the motif with the smallest local height — from its extremum to its
//! lowest bounding saddle, a saddle between two basins being the lowest, over their common
//! boundary, of the higher of two adjacent pixels — is merged into the neighbour across that
//! saddle, the more extreme peak surviving, until every motif is at least the threshold high.
//! Computed here as a flooding of the basin graph: the saddles between adjacent basins are
//! visited in order of decreasing height (a union-find over basins); at each, the motif whose
//! peak is lower has met its lowest saddle and is merged if its local height is below the
//! threshold, otherwise both motifs are significant — the outcome of Wolf's merges by smallest
//! local height, with the per-pixel work (steepest ascent, saddles) parallel and in scan order.
//! **Edge motifs**: a motif any of whose pixels lies on the field's border is incomplete and
//! excluded (surfalize's and MountainsMap's default).
//!
//! `Spd` = significant hills per unit area `(W−1)·(H−1)·Δx·Δy`, mm⁻². `Spc` = the mean at their
//! peaks of `−½(∂²z/∂x² + ∂²z/∂y²)` by central differences (positive for a convex peak), mm⁻¹;
//! undefined without an interior peak.

use rayon::prelude::*;
use serde_json::{json, Value};

/// The 8-neighbourhood as (column, row) offsets.
pub(crate) const NEIGHBOURS: [(i64, i64); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// Wolf pruning threshold, % of Sz.
pub const WOLF_PRUNING_PERCENT: f64 = 5.0;

/// Why Spd and Spc are undefined when no hill survives pruning away from the border.
pub const SPC_UNDEFINED: &str = "no significant hill away from the border";

#[derive(Debug, Clone, PartialEq)]
/// The feature parameters of ISO 25178-2 (hills after watershed segmentation and pruning).
pub struct FeatureParameters {
    /// Density of peaks, mm⁻².
    pub spd_per_mm2: f64,
    /// Arithmetic mean peak curvature, mm⁻¹.
    pub spc_per_mm: Result<f64, &'static str>,
    /// Significant hills counted (not touching the border).
    pub hills: usize,
}

/// A union-find node per basin: its parent, its peak pixel, and whether it was found
/// significant (a significant motif is never merged into another).
struct Motifs {
    parent: Vec<u32>,
    peak: Vec<u32>,
    significant: Vec<bool>,
}

/// Root of `b` in a union-find forest, halving paths on the way.
fn find(parent: &mut [u32], mut b: u32) -> u32 {
    while parent[b as usize] != b {
        let grandparent = parent[parent[b as usize] as usize];
        parent[b as usize] = grandparent;
        b = grandparent;
    }
    b
}

/// One significant hill: its peak pixel (row-major index) and whether its motif reaches the
/// field's border.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Hill {
    /// Index of the hill's highest pixel, row-major.
    pub peak: usize,
    /// Whether the hill touches the field's border (such motifs are excluded).
    pub touches_border: bool,
}

/// Every significant hill of `z` on a `width × height` grid (module doc), border ones included.
pub fn significant_hills(z: &[f64], (width, height): (usize, usize)) -> Vec<Hill> {
    let threshold = WOLF_PRUNING_PERCENT / 100.0 * sz(z);
    let (basin_of, peaks) = hill_basins(z, (width, height));
    let edges = saddles(z, &basin_of, (width, height));
    let mut motifs = Motifs {
        parent: (0..peaks.len() as u32).collect(),
        significant: vec![false; peaks.len()],
        peak: peaks,
    };
    // Meetings of motifs in order of decreasing saddle height (module doc).
    for (key, saddle) in edges {
        let (a, b) = (
            find(&mut motifs.parent, (key >> 32) as u32),
            find(&mut motifs.parent, key as u32),
        );
        if a == b {
            continue;
        }
        let (sa, sb) = (
            motifs.significant[a as usize],
            motifs.significant[b as usize],
        );
        if sa && sb {
            continue;
        }
        let peak_height = |m: u32| z[motifs.peak[m as usize] as usize];
        // The lower peak's motif (or the undecided one beside a significant motif) has
        // reached its lowest saddle.
        let (elder, younger) = match (sa, sb) {
            (true, false) => (a, b),
            (false, true) => (b, a),
            _ if peak_height(a) >= peak_height(b) => (a, b),
            _ => (b, a),
        };
        if peak_height(younger) - saddle < threshold {
            motifs.parent[younger as usize] = elder;
        } else {
            motifs.significant[younger as usize] = true;
            // The elder's peak is higher still: it has passed its lowest saddle too.
            motifs.significant[elder as usize] = true;
        }
    }
    let motif_of: Vec<u32> = (0..motifs.parent.len() as u32)
        .map(|b| find(&mut motifs.parent, b))
        .collect();
    let mut on_border = vec![false; motifs.parent.len()];
    let border = (0..width)
        .flat_map(|c| [c, (height - 1) * width + c])
        .chain((0..height).flat_map(|r| [r * width, r * width + width - 1]));
    for pixel in border {
        on_border[motif_of[basin_of[pixel] as usize] as usize] = true;
    }
    (0..motifs.parent.len())
        .filter(|&m| motif_of[m] == m as u32)
        .map(|m| Hill {
            peak: motifs.peak[m] as usize,
            touches_border: on_border[m],
        })
        .collect()
}

fn sz(z: &[f64]) -> f64 {
    let (lo, hi) = z
        .par_iter()
        .fold(
            || (f64::INFINITY, f64::NEG_INFINITY),
            |(lo, hi), &v| (lo.min(v), hi.max(v)),
        )
        .reduce(
            || (f64::INFINITY, f64::NEG_INFINITY),
            |a, b| (a.0.min(b.0), a.1.max(b.1)),
        );
    hi - lo
}

/// The steepest-ascent basin of every pixel and each basin's peak pixel: every pixel points to
/// its highest strictly higher 8-neighbour (the first of equals); pixels without one are peaks,
/// and 8-connected peaks (a plateau, necessarily of one height) are one basin's seed.
fn hill_basins(z: &[f64], (width, height): (usize, usize)) -> (Vec<u32>, Vec<u32>) {
    let (w, h) = (width as i64, height as i64);
    let neighbours = move |p: usize| {
        let (c, r) = ((p % width) as i64, (p / width) as i64);
        NEIGHBOURS
            .into_iter()
            .map(move |(dc, dr)| (c + dc, r + dr))
            .filter(move |&(nc, nr)| nc >= 0 && nr >= 0 && nc < w && nr < h)
            .map(move |(nc, nr)| (nr * w + nc) as usize)
    };
    // Interior pixels visit their neighbours at fixed offsets, in the same order, without the
    // bounds checks of the border's (they were most of the features' time).
    let offsets = NEIGHBOURS.map(|(dc, dr)| dr as isize * width as isize + dc as isize);
    let mut parent = vec![0u32; z.len()];
    parent
        .par_chunks_mut(width)
        .enumerate()
        .for_each(|(r, row)| {
            let interior_row = r > 0 && r + 1 < height;
            for (c, up) in row.iter_mut().enumerate() {
                let p = r * width + c;
                let mut best = p;
                if interior_row && c > 0 && c + 1 < width {
                    // Selects rather than branches: which neighbour is highest is data, and
                    // mispredicted branches were most of this loop's time.
                    let mut top = z[p];
                    for offset in offsets {
                        let n = p.wrapping_add_signed(offset);
                        let (v, higher) = (z[n], z[n] > top);
                        best = if higher { n } else { best };
                        top = if higher { v } else { top };
                    }
                } else {
                    for n in neighbours(p) {
                        if z[n] > z[best] {
                            best = n;
                        }
                    }
                }
                *up = best as u32;
            }
        });
    // Join neighbouring peaks: union each with the peaks before it in scan order.
    let is_peak: Vec<bool> = parent
        .par_iter()
        .enumerate()
        .map(|(p, &up)| up == p as u32)
        .collect();
    for p in (0..z.len()).filter(|&p| is_peak[p]) {
        for n in neighbours(p).filter(|&n| n < p && is_peak[n]) {
            let (a, b) = (find(&mut parent, p as u32), find(&mut parent, n as u32));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut basin_of = vec![u32::MAX; z.len()];
    let mut peaks = Vec::new();
    for p in 0..z.len() {
        let root = find(&mut parent, p as u32) as usize;
        if basin_of[root] == u32::MAX {
            basin_of[root] = peaks.len() as u32;
            peaks.push(root as u32);
        }
        basin_of[p] = basin_of[root];
    }
    (basin_of, peaks)
}

/// Saddles between adjacent basins, `(lower id << 32 | higher id, height)`, in order of
/// decreasing height: the highest, over the common boundary, of the lower of two 8-adjacent
/// pixels.
fn saddles(z: &[f64], basin_of: &[u32], (width, height): (usize, usize)) -> Vec<(u64, f64)> {
    // Right, down-left, down, down-right: every adjacent pair once.
    let mut edges: Vec<(u64, f64)> = (0..height)
        .into_par_iter()
        .flat_map_iter(|r| {
            let mut row = Vec::new();
            for c in 0..width {
                let p = r * width + c;
                let forward = [(1i64, 0i64), (-1, 1), (0, 1), (1, 1)];
                for (dc, dr) in forward {
                    let (nc, nr) = (c as i64 + dc, r as i64 + dr);
                    if nc < 0 || nc >= width as i64 || nr >= height as i64 {
                        continue;
                    }
                    let n = nr as usize * width + nc as usize;
                    let (a, b) = (basin_of[p], basin_of[n]);
                    if a != b {
                        let key = (a.min(b) as u64) << 32 | a.max(b) as u64;
                        row.push((key, z[p].min(z[n])));
                    }
                }
            }
            row
        })
        .collect();
    // Grouped by basin pair, each pair keeping its highest edge; then by decreasing height.
    edges.par_sort_unstable_by_key(|e| e.0);
    edges.dedup_by(|later, kept| {
        let same_pair = later.0 == kept.0;
        if same_pair && later.1.total_cmp(&kept.1).is_gt() {
            kept.1 = later.1;
        }
        same_pair
    });
    edges.par_sort_unstable_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    edges
}

/// Spd and Spc of `z` (mm) on a `width × height` grid of `(Δx, Δy)` = `spacing_mm` pixels
/// (columns, rows).
pub fn feature_parameters(
    z: &[f64],
    (width, height): (usize, usize),
    (dx, dy): (f64, f64),
) -> FeatureParameters {
    let peaks: Vec<usize> = significant_hills(z, (width, height))
        .into_iter()
        .filter(|hill| !hill.touches_border)
        .map(|hill| hill.peak)
        .collect();
    let curvatures: Vec<f64> = peaks
        .iter()
        .filter(|&&p| {
            let (c, r) = (p % width, p / width);
            c > 0 && r > 0 && c + 1 < width && r + 1 < height
        })
        .map(|&p| {
            let dxx = (z[p + 1] - 2.0 * z[p] + z[p - 1]) / (dx * dx);
            let dyy = (z[p + width] - 2.0 * z[p] + z[p - width]) / (dy * dy);
            -0.5 * (dxx + dyy)
        })
        .collect();
    let area_mm2 = ((width - 1) * (height - 1)) as f64 * dx * dy;
    FeatureParameters {
        spd_per_mm2: peaks.len() as f64 / area_mm2,
        spc_per_mm: if curvatures.is_empty() {
            Err(SPC_UNDEFINED)
        } else {
            Ok(curvatures.iter().sum::<f64>() / curvatures.len() as f64)
        },
        hills: peaks.len(),
    }
}

impl FeatureParameters {
    pub(crate) fn write_json(&self, out: &mut serde_json::Map<String, Value>) {
        out.insert("Spd_per_mm2".into(), json!(self.spd_per_mm2));
        out.insert("Spc_per_mm".into(), json!(self.spc_per_mm.ok()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gaussian bumps `(column, row, height mm)` of σ = 3 px on a 0-height field.
    fn bumps(w: usize, h: usize, centres: &[(f64, f64, f64)]) -> Vec<f64> {
        (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64, (i / w) as f64);
                centres
                    .iter()
                    .map(|&(cx, cy, a)| a * (-((x - cx).powi(2) + (y - cy).powi(2)) / 18.0).exp())
                    .sum()
            })
            .collect()
    }

    #[test]
    fn wolf_pruning_merges_hills_lower_than_5_percent_of_sz_above_their_saddle() {
        let (w, h) = (90, 40);
        let count = |z: &[f64]| significant_hills(z, (w, h)).len();
        // Far apart: two hills; a bump of 2 % of Sz beside them is pruned.
        let z = bumps(
            w,
            h,
            &[(20.0, 20.0, 1.0), (60.0, 20.0, 1.0), (80.0, 10.0, 0.02)],
        );
        assert_eq!(count(&z), 2);
        // 6.5 px apart the saddle is 1.8 % of Sz below the tops: one hill; 7 px apart it is
        // 6.5 %: two.
        assert_eq!(
            count(&bumps(w, h, &[(40.0, 20.0, 1.0), (46.5, 20.0, 1.0)])),
            1
        );
        assert_eq!(
            count(&bumps(w, h, &[(40.0, 20.0, 1.0), (47.0, 20.0, 1.0)])),
            2
        );
    }

    #[test]
    fn an_egg_crate_counts_its_interior_hills_with_their_curvature() {
        // z = A(cos kx + cos ky), period 20 px, peaks at 10 + 20·i: the cells of the peaks at
        // columns 30, 50, 70 and rows 30, 50 stay inside a 100 × 80 field; the others reach the
        // border and are excluded.
        let (w, h, d, a) = (100, 80, 0.01, 1e-3);
        let k = std::f64::consts::TAU / 20.0;
        let z: Vec<f64> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64 - 10.0, (i / w) as f64 - 10.0);
                a * ((k * x).cos() + (k * y).cos())
            })
            .collect();
        let f = feature_parameters(&z, (w, h), (d, d));
        assert_eq!(f.hills, 6);
        assert!((f.spd_per_mm2 - 6.0 / (99.0 * 79.0 * d * d)).abs() < 1e-9);
        // −½(z_xx + z_yy) at a peak by central differences: A·2(1 − cos k)/Δ².
        let expected = a * 2.0 * (1.0 - k.cos()) / (d * d);
        let spc = f.spc_per_mm.unwrap();
        assert!(
            (spc - expected).abs() < 1e-9 * expected,
            "{spc} vs {expected}"
        );
    }
}
