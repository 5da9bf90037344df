//! Non-measured points filled by **Laplace (harmonic) interpolation**: the filled heights solve
//! the discrete Laplace equation `∇²z = 0` at every non-measured point, the measured points held
//! fixed — each filled height is the weighted mean of its four neighbours,
//! `Σ wₙ (z − zₙ) = 0` with `w = 1/Δx²` for the left and right neighbours and `1/Δy²` for
//! those above and below (non-square pixels weigh each axis by its own spacing). A neighbour
//! outside the field is left out (a zero normal derivative at the field's border), so a hole
//! reaching the border is continued level, not pulled toward zero.
//!
//! **Why this fill.** Of every surface through the measured points it has the least
//! gradient energy `∫|∇z|²`: it adds no slope the measurement does not force, so the slope
//! and area parameters (Sdq, Sdr) and the spectrum's short wavelengths are biased the least
//! (nearest-neighbour filling, surfalize's default, adds steps: +43 % Sdq on a confocal
//! bullet land with 11 % non-measured points, against +5 % for Delaunay-linear filling and
//! this one's reference). By the maximum principle it has no peak or pit of its own — every
//! filled height lies between the measured ones around its hole — so the feature parameters
//! count measured peaks only. It needs no triangulation, extrapolates to the border (linear
//! interpolation over a triangulation does not), and has no preferred direction. Gwyddion's
//! "Laplace" interpolation of masked data solves the same equation.
//!
//! **Solver.** Preconditioned conjugate gradients (the system is symmetric positive definite:
//! a graph Laplacian with at least one fixed point per connected hole) with the diagonal as
//! preconditioner, started from a coarse-to-fine guess (each missing point takes the mean of
//! the measured points of the smallest 2ᵏ × 2ᵏ block around it that holds any), until the
//! residual is below [`RELATIVE_TOLERANCE`] of the right-hand side's norm. Sums are folded in
//! fixed blocks, so the result is the same on any number of threads.

use rayon::prelude::*;
use serde_json::{json, Value};

use crate::error::{Error, Result};

/// The conjugate-gradient iteration stops when `‖r‖ ≤ RELATIVE_TOLERANCE · ‖b‖`.
pub const RELATIVE_TOLERANCE: f64 = 1e-10;

/// Most iterations of the solver (the holes of real files converge in a few hundred).
pub const MAX_ITERATIONS: usize = 50_000;

/// The method as written in reports.
pub const METHOD: &str = "Laplace (harmonic) interpolation: each filled height the mean of its 4 \
     neighbours weighted by 1/Δx² and 1/Δy², measured heights fixed, zero normal derivative at \
     the field's border";

/// What a fill did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fill {
    /// Points filled.
    pub points: usize,
    /// Conjugate-gradient iterations taken.
    pub iterations: usize,
    /// Final `‖r‖ / ‖b‖` (0 when nothing was solved).
    pub relative_residual: f64,
}

impl Fill {
    /// As written in reports.
    pub fn to_json(&self) -> Value {
        json!({
            "method": METHOD,
            "points": self.points,
            "iterations": self.iterations,
            "relative_residual": self.relative_residual,
        })
    }
}

/// Unknowns of the system: for each, its neighbours among the unknowns (`u32::MAX`: none) with
/// their weights, the diagonal, and the right-hand side from the measured neighbours.
struct System {
    neighbours: Vec<[u32; 4]>,
    weights: Vec<[f64; 4]>,
    diagonal: Vec<f64>,
    rhs: Vec<f64>,
}

impl System {
    /// `A·x` into `out`.
    fn apply(&self, x: &[f64], out: &mut [f64]) {
        out.par_iter_mut().enumerate().for_each(|(k, o)| {
            let mut v = self.diagonal[k] * x[k];
            for (n, w) in self.neighbours[k].iter().zip(&self.weights[k]) {
                if *n != u32::MAX {
                    v -= w * x[*n as usize];
                }
            }
            *o = v;
        });
    }
}

/// `a·b`, summed in fixed blocks in order (the same on any number of threads).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    const BLOCK: usize = 1 << 14;
    a.par_chunks(BLOCK)
        .zip(b.par_chunks(BLOCK))
        .map(|(x, y)| x.iter().zip(y).map(|(x, y)| x * y).sum::<f64>())
        .collect::<Vec<f64>>()
        .iter()
        .sum()
}

/// Fills the NaN heights of the row-major `width × height` field `z` in place (module doc);
/// `spacing` is `(Δx, Δy)` in any one unit. Errors when no point is measured.
pub fn laplace_fill(
    z: &mut [f64],
    (width, height): (usize, usize),
    spacing: (f64, f64),
) -> Result<Fill> {
    let missing: Vec<usize> = (0..z.len()).filter(|&i| z[i].is_nan()).collect();
    if missing.is_empty() {
        return Ok(Fill {
            points: 0,
            iterations: 0,
            relative_residual: 0.0,
        });
    }
    if missing.len() == z.len() {
        return Err(Error::parameter(
            "height",
            "has no measured point: nothing to fill the non-measured points from",
        ));
    }
    let mut slot = vec![u32::MAX; z.len()];
    for (k, &p) in missing.iter().enumerate() {
        slot[p] = k as u32;
    }
    // Weights relative to the x neighbours' (the system is scale-free).
    let (wx, wy) = (1.0, (spacing.0 / spacing.1).powi(2));
    let mut system = System {
        neighbours: vec![[u32::MAX; 4]; missing.len()],
        weights: vec![[0.0; 4]; missing.len()],
        diagonal: vec![0.0; missing.len()],
        rhs: vec![0.0; missing.len()],
    };
    for (k, &p) in missing.iter().enumerate() {
        let (c, r) = (p % width, p / width);
        let around = [
            (c > 0).then(|| (p - 1, wx)),
            (c + 1 < width).then(|| (p + 1, wx)),
            (r > 0).then(|| (p - width, wy)),
            (r + 1 < height).then(|| (p + width, wy)),
        ];
        for (j, (n, w)) in around.into_iter().flatten().enumerate() {
            system.diagonal[k] += w;
            if slot[n] == u32::MAX {
                system.rhs[k] += w * z[n];
            } else {
                system.neighbours[k][j] = slot[n];
                system.weights[k][j] = w;
            }
        }
    }
    let mut x: Vec<f64> = initial_guess(z, (width, height), &missing);
    // Preconditioned conjugate gradients.
    let mut ax = vec![0.0; x.len()];
    system.apply(&x, &mut ax);
    let mut r: Vec<f64> = system.rhs.iter().zip(&ax).map(|(b, a)| b - a).collect();
    let b_norm = dot(&system.rhs, &system.rhs).sqrt();
    // A right-hand side of zero (every measured neighbour at height 0) has the solution 0.
    let target = RELATIVE_TOLERANCE * if b_norm > 0.0 { b_norm } else { 1.0 };
    let mut zr: Vec<f64> = r.iter().zip(&system.diagonal).map(|(r, d)| r / d).collect();
    let mut p = zr.clone();
    let mut rz = dot(&r, &zr);
    let mut iterations = 0;
    let mut residual = dot(&r, &r).sqrt();
    while residual > target && iterations < MAX_ITERATIONS {
        system.apply(&p, &mut ax);
        let alpha = rz / dot(&p, &ax);
        x.par_iter_mut().zip(&p).for_each(|(x, p)| *x += alpha * p);
        r.par_iter_mut().zip(&ax).for_each(|(r, a)| *r -= alpha * a);
        zr.par_iter_mut()
            .zip(&r)
            .zip(&system.diagonal)
            .for_each(|((z, r), d)| *z = r / d);
        let next = dot(&r, &zr);
        let beta = next / rz;
        rz = next;
        p.par_iter_mut()
            .zip(&zr)
            .for_each(|(p, z)| *p = z + beta * *p);
        iterations += 1;
        residual = dot(&r, &r).sqrt();
    }
    for (k, &p) in missing.iter().enumerate() {
        z[p] = x[k];
    }
    Ok(Fill {
        points: missing.len(),
        iterations,
        relative_residual: if b_norm > 0.0 {
            residual / b_norm
        } else {
            residual
        },
    })
}

/// The coarse-to-fine start (module doc): per level, the mean of the measured points of each
/// 2 × 2 block of the level below, until every block holds one.
fn initial_guess(z: &[f64], (width, height): (usize, usize), missing: &[usize]) -> Vec<f64> {
    // levels[k]: (width, height, values with NaN where no measured point).
    let mut levels = vec![(width, height, z.to_vec())];
    loop {
        let (w, h, values) = levels.last().expect("one level");
        if !values.iter().any(|v| v.is_nan()) || (*w == 1 && *h == 1) {
            break;
        }
        let (cw, ch) = (w.div_ceil(2), h.div_ceil(2));
        let mut coarse = vec![f64::NAN; cw * ch];
        for (i, out) in coarse.iter_mut().enumerate() {
            let (c, r) = (i % cw, i / cw);
            let (mut sum, mut n) = (0.0, 0);
            for rr in 2 * r..(2 * r + 2).min(*h) {
                for cc in 2 * c..(2 * c + 2).min(*w) {
                    let v = values[rr * w + cc];
                    if !v.is_nan() {
                        sum += v;
                        n += 1;
                    }
                }
            }
            if n > 0 {
                *out = sum / n as f64;
            }
        }
        levels.push((cw, ch, coarse));
    }
    // Down the levels, each missing value from the block above it.
    for k in (0..levels.len() - 1).rev() {
        let (above_w, above) = (levels[k + 1].0, levels[k + 1].2.clone());
        let (w, _, values) = &mut levels[k];
        let w = *w;
        for (i, v) in values.iter_mut().enumerate() {
            if v.is_nan() {
                *v = above[(i / w / 2) * above_w + (i % w) / 2];
            }
        }
    }
    missing.iter().map(|&p| levels[0].2[p]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hole_in_a_plane_is_filled_with_the_plane() {
        // A plane is harmonic: the fill reproduces it exactly inside a hole that does not
        // reach the border (a hole reaching the border meets the zero normal derivative).
        let (w, h) = (23, 17);
        let plane = |c: usize, r: usize| 0.3 * c as f64 - 0.7 * r as f64 + 2.0;
        let mut z: Vec<f64> = (0..w * h).map(|i| plane(i % w, i / w)).collect();
        for r in 4..12 {
            for c in 3..(9 + r) {
                z[r * w + c] = f64::NAN;
            }
        }
        let fill = laplace_fill(&mut z, (w, h), (0.01, 0.025)).unwrap();
        assert_eq!(fill.points, (4..12).map(|r| 6 + r).sum::<usize>());
        for (i, v) in z.iter().enumerate() {
            assert!((v - plane(i % w, i / w)).abs() < 1e-8, "{i}: {v}");
        }
    }

    #[test]
    fn filled_points_satisfy_the_anisotropic_mean_and_stay_within_the_measured_range() {
        // A rough non-symmetric field with scattered holes and a hole on the border.
        let (w, h, (dx, dy)) = (31, 19, (0.002, 0.005));
        let mut z: Vec<f64> = (0..w * h)
            .map(|i| ((i * 37 % 101) as f64).sin() + 0.01 * i as f64)
            .collect();
        let holes: Vec<usize> = (0..w * h)
            .filter(|i| i % 7 == 3 || (i % w < 4 && i / w > 10))
            .collect();
        for &i in &holes {
            z[i] = f64::NAN;
        }
        let measured: Vec<f64> = z.iter().copied().filter(|v| !v.is_nan()).collect();
        let (lo, hi) = measured
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        let fill = laplace_fill(&mut z, (w, h), (dx, dy)).unwrap();
        assert!(fill.relative_residual <= RELATIVE_TOLERANCE);
        let (wx, wy) = (1.0 / (dx * dx), 1.0 / (dy * dy));
        for &i in &holes {
            let (c, r) = (i % w, i / w);
            let mut around = Vec::new();
            if c > 0 {
                around.push((z[i - 1], wx));
            }
            if c + 1 < w {
                around.push((z[i + 1], wx));
            }
            if r > 0 {
                around.push((z[i - w], wy));
            }
            if r + 1 < h {
                around.push((z[i + w], wy));
            }
            let mean = around.iter().map(|(v, w)| v * w).sum::<f64>()
                / around.iter().map(|(_, w)| w).sum::<f64>();
            assert!((z[i] - mean).abs() < 1e-7, "{i}: {} vs {mean}", z[i]);
            assert!(z[i] >= lo - 1e-12 && z[i] <= hi + 1e-12);
        }
    }

    #[test]
    fn a_field_without_a_measured_point_is_refused() {
        let mut z = vec![f64::NAN; 12];
        assert!(laplace_fill(&mut z, (4, 3), (1.0, 1.0)).is_err());
        let mut whole = vec![1.0; 12];
        assert_eq!(
            laplace_fill(&mut whole, (4, 3), (1.0, 1.0)).unwrap().points,
            0
        );
    }
}
