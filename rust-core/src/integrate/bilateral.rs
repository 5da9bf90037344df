//! Bilateral normal integration: heights that keep the steps the normals cannot describe.
//!
//! Follows Cao, Ikehata, Cao, Aizawa & Kaneko, "Bilateral Normal Integration" (ECCV 2022), in
//! its orthographic form: the microscope's optics are treated as telecentric, so a pixel is
//! `Δ = pixel_size_mm` wide at every height and the slopes `(p, q)` of [`super::slopes`] are
//! the whole of the normal's information (no perspective term).
//!
//! **Energy.** Each pixel `a` asks its one-sided height differences in four directions to match
//! its own slope: toward the next column `z_{a+→} − z_a = Δ p_a`, from the previous column
//! `z_a − z_{a←} = Δ p_a`, and likewise down and up the rows with `−Δ q_a` (row index grows
//! downward, y up). Instead of averaging the two sides, as the Poisson integrator does, BiNI
//! weights them: the forward term by `w_a`, the backward one by `1 − w_a` (per axis), and
//! minimises
//! `E(z) = Σ_a c_a [w_a (D⁺z − g_a)² + (1 − w_a)(D⁻z − g_a)²]` (both axes), with `c_a` the
//! solve's confidence (floored at [`MIN_EDGE_WEIGHT`], 1 without confidences — the per-pixel
//! weighting the paper's least squares admits; §3 of the paper writes the orthographic term as
//! `n_z D z + n_x`, i.e. `n_z²` as that weight, which we replace by the confidence so that at
//! `w = ½` the energy is exactly [`Integration::Poisson`](super::Integration::Poisson)'s, the
//! DCT preconditioner is exact on the first solve, and a smooth surface integrates as before).
//!
//! **Bilateral weights** (paper eq. 10): `w_a = σ_k((D⁻z)² − (D⁺z)²)` with
//! `σ_k(x) = 1/(1 + e^{−kx})` and `k =` [`BILATERAL_K`] `= 2`, the paper's default, on height
//! differences in pixel units (`ΔZ/Δ`, as the paper's orthographic depths): where the forward
//! difference is much larger than the backward one the pixel sits before a step, and its forward
//! term is switched off; on smooth ground both differences agree and `w → ½`. At the image
//! border a pixel has one side only and its weight stays ½ (no comparison to make), so the
//! border edges weigh as in the Poisson integrator.
//!
//! **Iteratively reweighted least squares** (paper §3.3): start from `w = ½` and `z = 0`; solve
//! the weighted least squares for `z`, recompute `w` from `z`, until the relative change of `E`
//! is at most [`ENERGY_TOLERANCE`] `= 10⁻⁴` (the paper's default) or [`MAX_BILATERAL_ITERATIONS`]
//! `= 150` (the paper's default). Each weighted least squares is an edge system: the edge between
//! `a` and its right neighbour `b` carries the two terms that span it, `c_a w_a (d − g_a)²` and
//! `c_b (1 − w_b)(d − g_b)²`, which are one term `W (d − t)²` (plus a constant) with
//! `W = c_a w_a + c_b (1 − w_b)` and `t = (c_a w_a g_a + c_b (1 − w_b) g_b)/W`, so it is solved
//! by the crate's [`EdgeSystem`]: conjugate gradients preconditioned with the DCT Poisson solve
//! (the paper uses Jacobi; the DCT solve is exact at `w = ½` and warm starts make the later
//! solves short), to the relative residual [`BILATERAL_CG_TOLERANCE`] `= 10⁻⁵` — below the
//! energy tolerance, so the outer loop's test is not decided by solver noise. Edge weights are
//! floored at [`MIN_BILATERAL_EDGE_WEIGHT`] `= 10⁻⁴`: a region cut off by steps all round would
//! otherwise float free (a singular system); the floor ties it to its surroundings with a pull
//! too weak to smear a step (10⁻⁴ of an ordinary edge).
//!
//! **Boundary.** Neumann, as the other integrators: no term crosses the image border. Heights in
//! mm with mean zero. Deterministic: every pass is per row, sums are taken per row and added in
//! row order, and the solver is the crate's deterministic conjugate gradients.

use rayon::prelude::*;

use crate::grid::Grid;
use crate::integrate::{EdgeSystem, MIN_EDGE_WEIGHT};

/// Steepness `k` of the sigmoid of the bilateral weights, per squared pixel unit (paper's default).
pub const BILATERAL_K: f64 = 2.0;

/// Reweighting rounds at most (paper's default).
pub const MAX_BILATERAL_ITERATIONS: usize = 150;

/// Relative change of the energy between rounds at which the reweighting stops (paper's default).
pub const ENERGY_TOLERANCE: f64 = 1e-4;

/// Relative residual at which each weighted solve stops.
pub const BILATERAL_CG_TOLERANCE: f64 = 1e-5;

/// Smallest edge weight of a weighted solve (relative to an ordinary edge's 1).
pub const MIN_BILATERAL_EDGE_WEIGHT: f64 = 1e-4;

/// Bilateral integration of slopes `(p, q)` (y up) with optional per-pixel confidences in
/// 0..=1 (module doc); heights in mm, mean zero.
pub fn bilateral(
    p: &Grid<f64>,
    q: &Grid<f64>,
    pixel_size_mm: f64,
    confidence: Option<&Grid<f32>>,
) -> Grid<f64> {
    bilateral_rounds(p, q, pixel_size_mm, confidence).0
}

/// [`bilateral`] and the number of reweighting rounds it took.
pub fn bilateral_rounds(
    p: &Grid<f64>,
    q: &Grid<f64>,
    pixel_size_mm: f64,
    confidence: Option<&Grid<f32>>,
) -> (Grid<f64>, usize) {
    let (w, h) = (p.width(), p.height());
    if let Some(c) = confidence {
        assert_eq!((c.width(), c.height()), (w, h), "confidence size");
    }
    let terms = Terms {
        w,
        h,
        pixel_size_mm,
        across: p.as_slice().iter().map(|p| pixel_size_mm * p).collect(),
        // Down the rows the height changes by −Δ q (y is up).
        down: q.as_slice().iter().map(|q| -pixel_size_mm * q).collect(),
        confidence: match confidence {
            Some(c) => c
                .as_slice()
                .iter()
                .map(|&c| (c as f64).clamp(MIN_EDGE_WEIGHT, 1.0))
                .collect(),
            None => vec![1.0; w * h],
        },
    };
    let mut weights = Weights {
        right: vec![0.5; w * h],
        down: vec![0.5; w * h],
    };
    let mut z = vec![0.0; w * h];
    let mut energy = terms.energy(&z, &weights);
    let mut rounds = 0;
    while rounds < MAX_BILATERAL_ITERATIONS {
        rounds += 1;
        (z, _) = terms
            .system(&weights)
            .solve(std::mem::take(&mut z), BILATERAL_CG_TOLERANCE);
        weights = terms.reweight(&z);
        let next = terms.energy(&z, &weights);
        let converged = (energy - next).abs() <= ENERGY_TOLERANCE * energy;
        energy = next;
        if converged {
            break;
        }
    }
    let mean = z.iter().sum::<f64>() / z.len() as f64;
    z.iter_mut().for_each(|v| *v -= mean);
    (Grid::from_vec(w, h, z).expect("sized"), rounds)
}

/// The per-pixel targets (mm) and confidences of the energy.
struct Terms {
    w: usize,
    h: usize,
    pixel_size_mm: f64,
    /// `Δ p`: target of the differences along the row (toward the next column).
    across: Vec<f64>,
    /// `−Δ q`: target of the differences down the column (toward the next row).
    down: Vec<f64>,
    confidence: Vec<f64>,
}

/// The weights of the forward terms (toward the next column / row); the backward ones are
/// `1 − w`.
struct Weights {
    right: Vec<f64>,
    down: Vec<f64>,
}

/// `(forward, backward)` one-sided differences of `z` at `a` with stride `stride`, each absent
/// past the border.
fn differences(z: &[f64], a: usize, stride: usize, before: bool, after: bool) -> [Option<f64>; 2] {
    [
        after.then(|| z[a + stride] - z[a]),
        before.then(|| z[a] - z[a - stride]),
    ]
}

impl Terms {
    /// The edge least squares of the current weights (module doc).
    fn system(&self, weights: &Weights) -> EdgeSystem {
        let (w, h) = (self.w, self.h);
        let c = &self.confidence;
        let edge = |a: usize, b: usize, forward: f64, backward: f64, g: &[f64]| {
            let (wa, wb) = (c[a] * forward, c[b] * (1.0 - backward));
            let total = wa + wb;
            let target = if total > 0.0 {
                (wa * g[a] + wb * g[b]) / total
            } else {
                (g[a] + g[b]) / 2.0
            };
            (total.max(MIN_BILATERAL_EDGE_WEIGHT), target)
        };
        EdgeSystem::from_fn(w, h, |col, row| {
            let a = row * w + col;
            let across = (col + 1 < w).then(|| {
                edge(
                    a,
                    a + 1,
                    weights.right[a],
                    weights.right[a + 1],
                    &self.across,
                )
            });
            let down = (row + 1 < h)
                .then(|| edge(a, a + w, weights.down[a], weights.down[a + w], &self.down));
            (across, down)
        })
    }

    /// The bilateral weights of heights `z` (paper eq. 10; ½ where a side is missing).
    fn reweight(&self, z: &[f64]) -> Weights {
        let (w, h) = (self.w, self.h);
        let scale = 1.0 / (self.pixel_size_mm * self.pixel_size_mm);
        let weight = |[forward, backward]: [Option<f64>; 2]| match (forward, backward) {
            (Some(f), Some(b)) => sigmoid(BILATERAL_K * (b * b - f * f) * scale),
            _ => 0.5,
        };
        let mut right = vec![0.0; w * h];
        let mut down = vec![0.0; w * h];
        right
            .par_chunks_mut(w)
            .zip(down.par_chunks_mut(w))
            .enumerate()
            .for_each(|(row, (right, down))| {
                for col in 0..w {
                    let a = row * w + col;
                    right[col] = weight(differences(z, a, 1, col > 0, col + 1 < w));
                    down[col] = weight(differences(z, a, w, row > 0, row + 1 < h));
                }
            });
        Weights { right, down }
    }

    /// `E(z)` with `weights` (module doc).
    fn energy(&self, z: &[f64], weights: &Weights) -> f64 {
        let (w, h) = (self.w, self.h);
        let term = |[forward, backward]: [Option<f64>; 2], weight: f64, target: f64| {
            forward.map_or(0.0, |d| weight * (d - target).powi(2))
                + backward.map_or(0.0, |d| (1.0 - weight) * (d - target).powi(2))
        };
        let per_row: Vec<f64> = (0..h)
            .into_par_iter()
            .map(|row| {
                (0..w)
                    .map(|col| {
                        let a = row * w + col;
                        let across = differences(z, a, 1, col > 0, col + 1 < w);
                        let down = differences(z, a, w, row > 0, row + 1 < h);
                        self.confidence[a]
                            * (term(across, weights.right[a], self.across[a])
                                + term(down, weights.down[a], self.down[a]))
                    })
                    .sum()
            })
            .collect();
        per_row.iter().sum()
    }
}

/// `1/(1 + e^{−x})`; 0 or 1 without overflow for large `|x|`.
fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::poisson;

    /// A surface sampled at pixel centres of a `w × h` grid (mm, y up, origin top left), with its
    /// slopes; `f(x, y) = (z, ∂z/∂x, ∂z/∂y)`.
    fn sampled(
        w: usize,
        h: usize,
        pixel: f64,
        f: impl Fn(usize, usize, f64, f64) -> (f64, f64, f64),
    ) -> [Grid<f64>; 3] {
        let at = |col: usize, row: usize| {
            f(
                col,
                row,
                (col as f64 + 0.5) * pixel,
                -(row as f64 + 0.5) * pixel,
            )
        };
        [
            Grid::from_fn(w, h, |c, r| at(c, r).0),
            Grid::from_fn(w, h, |c, r| at(c, r).1),
            Grid::from_fn(w, h, |c, r| at(c, r).2),
        ]
    }

    fn mean_over(z: &Grid<f64>, cols: std::ops::Range<usize>, rows: std::ops::Range<usize>) -> f64 {
        let n = (cols.len() * rows.len()) as f64;
        rows.flat_map(|r| cols.clone().map(move |c| (c, r)))
            .map(|(c, r)| z.get(c, r))
            .sum::<f64>()
            / n
    }

    fn rms_after_mean(a: &Grid<f64>, b: &Grid<f64>) -> f64 {
        let n = a.as_slice().len() as f64;
        let d: Vec<f64> = a
            .as_slice()
            .iter()
            .zip(b.as_slice())
            .map(|(a, b)| a - b)
            .collect();
        let mean = d.iter().sum::<f64>() / n;
        (d.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / n).sqrt()
    }

    /// A gently curved, non-symmetric background (mm) and its slopes.
    fn background(x: f64, y: f64) -> (f64, f64, f64) {
        (
            0.004 * (9.0 * x + 0.4).sin() + 0.003 * x * y,
            0.036 * (9.0 * x + 0.4).cos() + 0.003 * y,
            0.003 * x,
        )
    }

    /// A strip of rows raised by `rise` mm, reached from the ground along a smooth ramp in x and
    /// bounded by cliffs above and below (steps between pixel rows, invisible in the normals).
    fn plateau(rise: f64) -> [Grid<f64>; 3] {
        let (w, h, pixel) = (130, 90, 0.01);
        let (ramp_start, ramp_end) = (0.25, 0.55);
        sampled(w, h, pixel, move |_, row, x, y| {
            let (zb, pb, qb) = background(x, y);
            if !(27..=52).contains(&row) {
                return (zb, pb, qb);
            }
            let t = ((x - ramp_start) / (ramp_end - ramp_start)).clamp(0.0, 1.0);
            let slope = if (0.0..1.0).contains(&t) && x > ramp_start {
                rise * 6.0 * t * (1.0 - t) / (ramp_end - ramp_start)
            } else {
                0.0
            };
            (zb + rise * t * t * (3.0 - 2.0 * t), pb + slope, qb)
        })
    }

    /// [`plateau`] seen through its normals, with walls: the two rows either side of each
    /// cliff carry its central-difference slope (half the local rise per pixel), as a rendered
    /// height field's normals do, and the slopes come through [`slopes`](crate::integrate::slopes),
    /// so walls steeper than its clamp lose part of their height.
    fn walled_plateau(rise: f64) -> [Grid<f64>; 3] {
        let [truth, p, q] = plateau(rise);
        let (w, h, pixel) = (truth.width(), truth.height(), 0.01);
        let normals = Grid::from_fn(w, h, |col, row| {
            let z = |r: usize| *truth.get(col, r);
            // Central differences across each cliff (rows 26|27 and 52|53), y up.
            let q = match row {
                26 | 27 => -(z(27) - z(26)) / (2.0 * pixel),
                52 | 53 => (z(52) - z(53)) / (2.0 * pixel),
                _ => *q.get(col, row),
            } + if matches!(row, 26 | 27 | 52 | 53) {
                *q.get(col, row)
            } else {
                0.0
            };
            let p = *p.get(col, row);
            let norm = (p * p + q * q + 1.0).sqrt();
            [(-p / norm) as f32, (-q / norm) as f32, (1.0 / norm) as f32]
        });
        let (p, q) = crate::integrate::slopes(&normals);
        [truth, p, q]
    }

    #[test]
    fn bilateral_recovers_a_plateau_whose_walls_exceed_the_slope_clamp_where_poisson_falls_short() {
        // 60 pixels of rise: the walls' slopes (30 per pixel) are clamped to 20, so the walls
        // say 40 pixels while the ramp says 60; Poisson compromises, BiNI cuts the walls.
        let [truth, p, q] = walled_plateau(0.6);
        // The plateau's far end against the ground below its lower wall.
        let step = |z: &Grid<f64>| mean_over(z, 80..125, 33..48) - mean_over(z, 80..125, 60..85);
        let true_step = step(&truth);
        let bini = step(&bilateral(&p, &q, 0.01, None));
        let smooth = step(&poisson(&p, &q, 0.01));
        assert!(
            (bini - true_step).abs() < 0.05 * true_step,
            "bilateral step {bini} vs {true_step}"
        );
        assert!(
            smooth < 0.75 * true_step,
            "poisson step {smooth} vs {true_step}"
        );
    }

    #[test]
    fn bilateral_equals_poisson_on_a_smooth_surface() {
        let [truth, p, q] = sampled(97, 71, 0.01, |_, _, x, y| {
            let (zb, pb, qb) = background(x, y);
            (
                zb + 0.02 * (3.0 * y + 0.2).sin() * x,
                pb + 0.02 * (3.0 * y + 0.2).sin(),
                qb + 0.06 * (3.0 * y + 0.2).cos() * x,
            )
        });
        let smooth = poisson(&p, &q, 0.01);
        let bini = bilateral(&p, &q, 0.01, None);
        let relief = rms_after_mean(&truth, &Grid::filled(97, 71, 0.0));
        let difference = rms_after_mean(&bini, &smooth);
        assert!(
            difference < 1e-4 * relief,
            "{difference} vs relief {relief}"
        );
    }
}
