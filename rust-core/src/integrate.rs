//! Integration of a normal field into a height field.
//!
//! Gradients: with `n = (nx, ny, nz)` in the frame of [`crate::lights`] (y up), the surface
//! slopes are `p = ∂z/∂x = −nx/nz` and `q = ∂z/∂y = −ny/nz`; `nz` is clamped to at least
//! [`MIN_NORMAL_Z`] so grazing or flipped normals cannot produce unbounded slopes.
//!
//! [`Integration::Poisson`] (default) is the least-squares integrator of Simchony, Chellappa &
//! Shao ("Direct analytical methods for solving Poisson equations in computer vision problems",
//! IEEE PAMI 12(5), 1990) in its exact discrete form on the pixel graph, which has the Neumann
//! (zero-flux) boundary built in: each pair of 4-neighbours carries a target height difference —
//! `z(i, j+1) − z(i, j) = Δ·(p(i,j) + p(i,j+1))/2` across columns and
//! `z(i+1, j) − z(i, j) = −Δ·(q(i,j) + q(i+1,j))/2` down rows (row i+1 is lower y) — and
//! `Σ_edges (z_b − z_a − g_ab)²` is minimised. Its normal equations are `L z = b` with `L` the
//! grid-graph Laplacian and `b_a = −Σ_{neighbours} g_{a→nb}`; `Σ_a b_a = 0` holds exactly (each
//! edge enters twice with opposite signs), which is the Neumann compatibility condition, so the
//! solution exists and no bowing is introduced. `L` is diagonalised by the 2D DCT-II with
//! eigenvalues `(2 − 2cos(πk/H)) + (2 − 2cos(πl/W))`; the zero mode (the free constant) is set
//! to zero, so the height has mean zero. From normals ([`integrate`]) it runs in f32, the
//! precision of the normals and of the heights it returns (half the memory traffic, twice the
//! SIMD lanes of f64; within 2·10⁻⁶ of the height range of the f64 solve, tested); from slopes
//! ([`poisson`]) and as the preconditioner below, in f64.
//!
//! [`Integration::WeightedPoisson`] minimises `Σ_edges w_ab (z_b − z_a − g_ab)²` instead, with
//! the edge weight `w_ab = max(min(c_a, c_b), MIN_EDGE_WEIGHT)` from the per-pixel confidences
//! `c` of the solve ([`crate::solve::confidence`]): an edge is as trustworthy as its worse end,
//! so a shadowed or specular pixel cannot pull its neighbours, and the floor keeps the pixel
//! graph connected (the system stays positive definite on mean-zero heights). Its normal
//! equations `L_w z = b_w` (weighted Laplacian, `b_a = −Σ w_ab g_{a→b}`, again summing to 0) no
//! longer diagonalise in the DCT basis, so they are solved by conjugate gradients preconditioned
//! with the unweighted DCT solve `L⁺` (the approach of the weighted least-squares integrators
//! surveyed by Quéau, Durou & Aujol, "Normal Integration: A Survey", JMIV 60, 2018): `L⁺` is
//! exact where the weights are uniform — one iteration then — and its spectral equivalence to
//! `L_w` bounds the iterations by the weights' range, not the image size, unlike plain CG or
//! Jacobi. Iteration stops when `‖r‖ ≤ 10⁻⁶‖b_w‖` or after [`MAX_CG_ITERATIONS`].
//!
//! [`Integration::FrankotChellappa`] projects the gradient onto integrable periodic surfaces in
//! the Fourier domain (Frankot & Chellappa, "A method for enforcing integrability in shape from
//! shading algorithms", IEEE PAMI 10(4), 1988): `Z = −i(ωx P + ωr Qr)/(ωx² + ωr²)·Δ` with `Qr`
//! the spectrum of the slope along the row index (`−q`) and `ω` in radians per pixel. It assumes
//! the field tiles; on non-periodic fields it wraps edge discontinuities into the result, so it
//! suits periodic textures and is kept as an option.
//!
//! [`Integration::Bilateral`] is the discontinuity-preserving integrator of Cao, Ikehata, Cao,
//! Aizawa & Kaneko ("Bilateral Normal Integration", ECCV 2022), in [`bilateral`]: the same
//! edge least squares with per-pixel one-sided weights re-estimated from the heights, so a step
//! that the normals cannot describe is cut instead of smeared into its surroundings. Its weighted
//! systems are the ones [`Integration::WeightedPoisson`] solves (the shared [`EdgeSystem`] and
//! its preconditioned conjugate gradients), and it combines the solve's confidences with its own
//! weights.

use rayon::prelude::*;
use realfft::num_complex::Complex;

use crate::grid::Grid;
use crate::integrate::bilateral::bilateral;
use std::sync::Arc;

use crate::transform::{
    for_each_row, signed_frequency_index, transpose_into, Dct, Real, RealFft2d,
};

pub mod bilateral;

/// Smallest `nz` used when converting normals to slopes (slopes up to about 87°).
pub const MIN_NORMAL_Z: f32 = 0.05;

/// Which integrator turns slopes into heights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integration {
    /// Least squares with Neumann boundary, DCT solution (Simchony et al. 1990).
    #[default]
    Poisson,
    /// Least squares weighted by the solver's confidence, Neumann boundary, conjugate
    /// gradients preconditioned by the DCT solution.
    WeightedPoisson,
    /// Periodic Fourier projection (Frankot & Chellappa 1988).
    FrankotChellappa,
    /// Discontinuity-preserving least squares (Cao et al., bilateral normal integration, ECCV
    /// 2022), weighted by the solver's confidence too.
    Bilateral,
}

/// Smallest edge weight of [`Integration::WeightedPoisson`].
pub const MIN_EDGE_WEIGHT: f64 = 0.01;

/// Iteration limit of the weighted solve (reached only for extreme weight contrasts).
pub const MAX_CG_ITERATIONS: usize = 200;

/// Relative residual `‖r‖/‖b‖` at which the weighted solve stops.
const CG_TOLERANCE: f64 = 1e-6;

impl Integration {
    /// The name in options and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Integration::Poisson => "poisson",
            Integration::WeightedPoisson => "weighted-poisson",
            Integration::FrankotChellappa => "frankot-chellappa",
            Integration::Bilateral => "bilateral",
        }
    }
}

impl std::str::FromStr for Integration {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "poisson" => Ok(Integration::Poisson),
            "weighted-poisson" => Ok(Integration::WeightedPoisson),
            "frankot-chellappa" => Ok(Integration::FrankotChellappa),
            "bilateral" => Ok(Integration::Bilateral),
            other => Err(format!(
                "unknown integration method `{other}`: expected `poisson`, `weighted-poisson`, \
                 `frankot-chellappa` or `bilateral`"
            )),
        }
    }
}

/// Slopes `(p, q) = (∂z/∂x, ∂z/∂y)` (y up, dimensionless) of a normal field.
pub fn slopes(normals: &Grid<[f32; 3]>) -> (Grid<f64>, Grid<f64>) {
    (normals.map(|n| slope(n).0), normals.map(|n| slope(n).1))
}

/// `(p, q)` of one normal (module doc).
#[inline]
fn slope(n: &[f32; 3]) -> (f64, f64) {
    let nz = n[2].max(MIN_NORMAL_Z) as f64;
    (-(n[0] as f64) / nz, -(n[1] as f64) / nz)
}

/// Integrates unit normals into heights in mm (mean zero) on a grid of `pixel_size_mm` spacing
/// ([`Integration::WeightedPoisson`] with all weights 1, i.e. [`Integration::Poisson`]).
pub fn integrate(normals: &Grid<[f32; 3]>, pixel_size_mm: f64, method: Integration) -> Grid<f32> {
    integrate_with_confidence(normals, pixel_size_mm, method, None)
}

/// [`integrate`] with per-pixel confidences in 0..=1 (the weights of
/// [`Integration::WeightedPoisson`] and [`Integration::Bilateral`]; the other methods ignore
/// them).
pub fn integrate_with_confidence(
    normals: &Grid<[f32; 3]>,
    pixel_size_mm: f64,
    method: Integration,
    confidence: Option<&Grid<f32>>,
) -> Grid<f32> {
    let heights = match (method, confidence) {
        (Integration::WeightedPoisson, Some(confidence)) => {
            let (p, q) = slopes(normals);
            weighted_poisson(&p, &q, pixel_size_mm, confidence)
        }
        (Integration::Poisson | Integration::WeightedPoisson, _) => {
            return poisson_of_rows(
                normals.width(),
                normals.height(),
                pixel_size_mm as f32,
                |row, p, q| {
                    for ((n, p), q) in normals.row(row).iter().zip(p.iter_mut()).zip(q.iter_mut()) {
                        let nz = n[2].max(MIN_NORMAL_Z);
                        (*p, *q) = (-n[0] / nz, -n[1] / nz);
                    }
                },
            )
        }
        (Integration::FrankotChellappa, _) => {
            let (p, q) = slopes(normals);
            frankot_chellappa(&p, &q, pixel_size_mm)
        }
        (Integration::Bilateral, confidence) => {
            let (p, q) = slopes(normals);
            bilateral(&p, &q, pixel_size_mm, confidence)
        }
    };
    heights.map(|&z| z as f32)
}

/// Least-squares integration of slopes (see the module doc); heights in mm, mean zero.
pub fn poisson(p: &Grid<f64>, q: &Grid<f64>, pixel_size_mm: f64) -> Grid<f64> {
    poisson_of_rows(p.width(), p.height(), pixel_size_mm, |row, p_row, q_row| {
        p_row.copy_from_slice(p.row(row));
        q_row.copy_from_slice(q.row(row));
    })
}

/// [`poisson`] in `T` with the slopes of each row supplied by `slopes_of_row(row, p, q)`, so
/// they need not be stored. Three passes over memory: divergence + row DCT, column DCT +
/// division by the eigenvalues + inverse column DCT, inverse row DCT — each on data in cache.
fn poisson_of_rows<T: Real>(
    w: usize,
    h: usize,
    pixel_size_mm: T,
    slopes_of_row: impl Fn(usize, &mut [T], &mut [T]) + Sync,
) -> Grid<T> {
    let row_dct = Dct::<T>::planned(w);

    // Bands of rows per task, so each row's slopes are computed once (plus one row of overlap
    // on each side of a band) rather than three times.
    const BAND: usize = 16;
    let mut b = Vec::with_capacity(w * h);
    b.resize(w * h, T::zero());
    b.par_chunks_mut(w * BAND)
        .enumerate()
        .for_each(|(band, out)| {
            let first = band * BAND;
            let rows = out.len() / w;
            let (top, bottom) = (first.saturating_sub(1), (first + rows + 1).min(h));
            let mut p = vec![T::zero(); (bottom - top) * w];
            let mut q = vec![T::zero(); (bottom - top) * w];
            for ((row, p_row), q_row) in (top..bottom)
                .zip(p.chunks_exact_mut(w))
                .zip(q.chunks_exact_mut(w))
            {
                slopes_of_row(row, p_row, q_row);
            }
            let slopes_at = |row: usize| {
                let at = (row - top) * w..(row - top + 1) * w;
                (&p[at.clone()], &q[at])
            };
            let mut scratch = row_dct.scratch();
            for (i, out_row) in (first..).zip(out.chunks_exact_mut(w)) {
                let above = (i > 0).then(|| slopes_at(i - 1));
                let below = (i + 1 < h).then(|| slopes_at(i + 1));
                divergence_row(pixel_size_mm, slopes_at(i), above, below, out_row);
                row_dct.forward(out_row, &mut scratch);
            }
        });
    solve_after_row_transforms(b, w, h)
}

/// `L⁺ b` (mean zero) of a right-hand side whose rows are already DCT-transformed.
fn solve_after_row_transforms<T: Real>(mut b: Vec<T>, w: usize, h: usize) -> Grid<T> {
    PoissonSolver::new(w, h).solve_after_row_transforms(&mut b);
    Grid::from_vec(w, h, b).expect("sized")
}

/// The unweighted Neumann solve `L⁺` of a `w × h` grid, planned once — its DCTs, the
/// Laplacian's eigenvalues and a transposition buffer — so that conjugate gradients, which run
/// it as the preconditioner of every iteration, allocate nothing per iteration.
pub(crate) struct PoissonSolver<T: Real = f64> {
    w: usize,
    h: usize,
    row_dct: Arc<Dct<T>>,
    col_dct: Arc<Dct<T>>,
    row_eigen: Vec<T>,
    /// Columns as rows: index (l, k) = column frequency l, row frequency k.
    spectrum: Vec<T>,
}

impl<T: Real> PoissonSolver<T> {
    pub(crate) fn new(w: usize, h: usize) -> Self {
        PoissonSolver {
            w,
            h,
            row_dct: Dct::planned(w),
            col_dct: Dct::planned(h),
            row_eigen: (0..h).map(|k| laplacian_eigenvalue(k, h)).collect(),
            spectrum: {
                let mut v = Vec::with_capacity(w * h);
                v.resize(w * h, T::zero());
                v
            },
        }
    }

    /// `L⁺ r` (mean zero) into `out`.
    pub(crate) fn solve_into(&mut self, r: &[T], out: &mut [T]) {
        out.copy_from_slice(r);
        let row_dct = &self.row_dct;
        for_each_row(
            out,
            self.w,
            || row_dct.scratch(),
            |row, s| row_dct.forward(row, s),
        );
        self.solve_after_row_transforms(out);
    }

    /// `L⁺ b` in place, of `b` whose rows are already DCT-transformed.
    fn solve_after_row_transforms(&mut self, b: &mut [T]) {
        let (w, h) = (self.w, self.h);
        let (row_dct, col_dct, row_eigen) = (&self.row_dct, &self.col_dct, &self.row_eigen);
        transpose_into(b, h, w, &mut self.spectrum);
        self.spectrum.par_chunks_mut(h).enumerate().for_each_init(
            || col_dct.scratch(),
            |scratch, (l, column)| {
                col_dct.forward(column, scratch);
                let column_eigen: T = laplacian_eigenvalue(l, w);
                // Every eigenvalue but the zero mode's is positive; no branch in the loop, so it
                // vectorises.
                for (value, &row_eigen) in column.iter_mut().zip(row_eigen) {
                    *value = *value / (row_eigen + column_eigen);
                }
                if l == 0 {
                    column[0] = T::zero();
                }
                col_dct.inverse(column, scratch);
            },
        );
        transpose_into(&self.spectrum, w, h, b);
        for_each_row(b, w, || row_dct.scratch(), |row, s| row_dct.inverse(row, s));
    }
}

/// Eigenvalue `2 − 2cos(πk/n)` of the Neumann path-graph Laplacian of length n (computed in
/// f64, then rounded to `T`).
fn laplacian_eigenvalue<T: Real>(k: usize, n: usize) -> T {
    let eigen = 2.0 - 2.0 * (std::f64::consts::PI * k as f64 / n as f64).cos();
    T::from_f64(eigen).expect("finite")
}

/// One row of the right-hand side `b_a = −Σ g_{a→nb}` (module doc), from the slopes of the row
/// and of its neighbours above and below (absent at the image border: no edge there).
fn divergence_row<T: Real>(
    pixel_size_mm: T,
    (p, q): (&[T], &[T]),
    above: Option<(&[T], &[T])>,
    below: Option<(&[T], &[T])>,
    out: &mut [T],
) {
    let w = out.len();
    let half = pixel_size_mm / T::from_f64(2.0).expect("two");
    for j in 0..w {
        let mut sum = T::zero();
        if j + 1 < w {
            sum = sum - half * (p[j] + p[j + 1]);
        }
        if j > 0 {
            sum = sum + half * (p[j - 1] + p[j]);
        }
        // Down one row the height changes by −Δ·q̄ (y is up).
        if let Some((_, q_below)) = below {
            sum = sum + half * (q[j] + q_below[j]);
        }
        if let Some((_, q_above)) = above {
            sum = sum - half * (q_above[j] + q[j]);
        }
        out[j] = sum;
    }
}

/// Weighted least-squares integration of slopes with per-pixel confidences (module doc);
/// heights in mm, mean zero.
pub fn weighted_poisson(
    p: &Grid<f64>,
    q: &Grid<f64>,
    pixel_size_mm: f64,
    confidence: &Grid<f32>,
) -> Grid<f64> {
    let (w, h) = (p.width(), p.height());
    assert_eq!(
        (confidence.width(), confidence.height()),
        (w, h),
        "confidence size"
    );
    let c = |col: usize, row: usize| *confidence.get(col, row) as f64;
    let edge = |a: f64, b: f64| a.min(b).clamp(MIN_EDGE_WEIGHT, 1.0);
    let half = pixel_size_mm / 2.0;
    let system = EdgeSystem::from_fn(w, h, |col, row| {
        let across = (col + 1 < w).then(|| {
            (
                edge(c(col, row), c(col + 1, row)),
                half * (p.get(col, row) + p.get(col + 1, row)),
            )
        });
        let down = (row + 1 < h).then(|| {
            (
                edge(c(col, row), c(col, row + 1)),
                -half * (q.get(col, row) + q.get(col, row + 1)),
            )
        });
        (across, down)
    });
    let (mut x, _) = system.solve(vec![0.0; w * h], CG_TOLERANCE);
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    x.iter_mut().for_each(|v| *v -= mean);
    Grid::from_vec(w, h, x).expect("sized")
}

/// The weighted least squares `Σ_edges w_ab (z_b − z_a − g_ab)²` on the 4-neighbour pixel graph
/// (module doc): each edge's weight `w > 0` and target difference `g` (mm). Shared by
/// [`weighted_poisson`] and [`bilateral`](mod@bilateral), which differ only in how they choose
/// them.
pub(crate) struct EdgeSystem {
    w: usize,
    h: usize,
    /// Edge (row, col)–(row, col+1) at index row·w + col (last column unused).
    across: Vec<(f64, f64)>,
    /// Edge (row, col)–(row+1, col) at index row·w + col (last row unused).
    down: Vec<(f64, f64)>,
}

impl EdgeSystem {
    /// The system whose edges to the right of and below pixel `(col, row)` are
    /// `edges(col, row) = (across, down)` as `(weight, target)`, `None` at the border.
    pub(crate) fn from_fn(
        w: usize,
        h: usize,
        edges: impl Fn(usize, usize) -> (Option<(f64, f64)>, Option<(f64, f64)>) + Sync,
    ) -> Self {
        let mut across = vec![(0.0, 0.0); w * h];
        let mut down = vec![(0.0, 0.0); w * h];
        across
            .par_chunks_mut(w)
            .zip(down.par_chunks_mut(w))
            .enumerate()
            .for_each(|(row, (across, down))| {
                for col in 0..w {
                    let (a, d) = edges(col, row);
                    across[col] = a.unwrap_or_default();
                    down[col] = d.unwrap_or_default();
                }
            });
        EdgeSystem { w, h, across, down }
    }

    /// The right-hand side of the normal equations, `b_a = −Σ w_ab g_{a→b}` (sums to zero).
    fn rhs(&self) -> Vec<f64> {
        let (w, h) = (self.w, self.h);
        let mut rhs = vec![0.0; w * h];
        rhs.par_chunks_mut(w).enumerate().for_each(|(row, out)| {
            for (col, value) in out.iter_mut().enumerate() {
                let a = row * w + col;
                let mut sum = 0.0;
                if col + 1 < w {
                    sum -= self.across[a].0 * self.across[a].1;
                }
                if col > 0 {
                    sum += self.across[a - 1].0 * self.across[a - 1].1;
                }
                if row + 1 < h {
                    sum -= self.down[a].0 * self.down[a].1;
                }
                if row > 0 {
                    sum += self.down[a - w].0 * self.down[a - w].1;
                }
                *value = sum;
            }
        });
        rhs
    }

    /// `out = L_w x = Σ_b w_ab (x_a − x_b)` over the neighbours.
    fn apply(&self, x: &[f64], out: &mut [f64]) {
        let (w, h) = (self.w, self.h);
        out.par_chunks_mut(w)
            .enumerate()
            .for_each(|(row, out_row)| {
                for (col, value) in out_row.iter_mut().enumerate() {
                    let a = row * w + col;
                    let mut sum = 0.0;
                    if col + 1 < w {
                        sum += self.across[a].0 * (x[a] - x[a + 1]);
                    }
                    if col > 0 {
                        sum += self.across[a - 1].0 * (x[a] - x[a - 1]);
                    }
                    if row + 1 < h {
                        sum += self.down[a].0 * (x[a] - x[a + w]);
                    }
                    if row > 0 {
                        sum += self.down[a - w].0 * (x[a] - x[a - w]);
                    }
                    *value = sum;
                }
            });
    }

    /// Minimises the energy from the heights `start` by conjugate gradients preconditioned with
    /// the unweighted DCT solve `L⁺` (module doc), to `‖r‖ ≤ tolerance·‖b‖` or
    /// [`MAX_CG_ITERATIONS`]; the heights and the iterations taken.
    pub(crate) fn solve(&self, start: Vec<f64>, tolerance: f64) -> (Vec<f64>, usize) {
        let mut poisson = PoissonSolver::new(self.w, self.h);
        conjugate_gradients(
            |x, out| self.apply(x, out),
            |r, out| poisson.solve_into(r, out),
            &self.rhs(),
            start,
            tolerance,
            MAX_CG_ITERATIONS,
        )
    }
}

/// `Σ a_i b_i`, summed in fixed blocks in a fixed order, so the result does not depend on the
/// thread count (rayon's own `sum` splits by work stealing).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    const BLOCK: usize = 4096;
    let blocks: Vec<f64> = a
        .par_chunks(BLOCK)
        .zip(b.par_chunks(BLOCK))
        .map(|(a, b)| a.iter().zip(b).map(|(x, y)| x * y).sum())
        .collect();
    blocks.iter().sum()
}

/// Preconditioned conjugate gradients (Hestenes & Stiefel 1952; Saad, "Iterative Methods for
/// Sparse Linear Systems", 2nd ed., alg. 9.1) for `A x = b` with `A` symmetric positive
/// (semi-)definite given by `apply(x, out)` and a symmetric positive preconditioner `M⁻¹` by
/// `precondition(r, out)`, from `start`. Stops when `‖r‖ ≤ tolerance·‖b‖`, after `max_iterations`, or
/// on a breakdown (`rᵀM⁻¹r` or `dᵀAd` zero: the residual is already in the null space); returns
/// the solution and the iterations taken.
pub(crate) fn conjugate_gradients(
    apply: impl Fn(&[f64], &mut [f64]),
    mut precondition: impl FnMut(&[f64], &mut [f64]),
    rhs: &[f64],
    start: Vec<f64>,
    tolerance: f64,
    max_iterations: usize,
) -> (Vec<f64>, usize) {
    let n = rhs.len();
    let mut x = start;
    let mut product = vec![0.0; n];
    apply(&x, &mut product);
    let mut residual: Vec<f64> = rhs.iter().zip(&product).map(|(b, ax)| b - ax).collect();
    let bound = tolerance * dot(rhs, rhs).sqrt();
    let mut z = vec![0.0; n];
    precondition(&residual, &mut z);
    let mut direction = z.clone();
    let mut rz = dot(&residual, &z);
    let mut iterations = 0;
    while iterations < max_iterations && dot(&residual, &residual).sqrt() > bound {
        apply(&direction, &mut product);
        let curvature = dot(&direction, &product);
        if rz == 0.0 || curvature == 0.0 {
            break;
        }
        let step = rz / curvature;
        x.par_iter_mut()
            .zip(residual.par_iter_mut())
            .zip(direction.par_iter().zip(&product))
            .for_each(|((x, r), (d, ad))| {
                *x += step * d;
                *r -= step * ad;
            });
        precondition(&residual, &mut z);
        let rz_next = dot(&residual, &z);
        let beta = rz_next / rz;
        rz = rz_next;
        direction
            .par_iter_mut()
            .zip(&z)
            .for_each(|(d, z)| *d = z + beta * *d);
        iterations += 1;
    }
    (x, iterations)
}

/// Frankot–Chellappa integration (see the module doc); heights in mm, mean zero.
pub fn frankot_chellappa(p: &Grid<f64>, q: &Grid<f64>, pixel_size_mm: f64) -> Grid<f64> {
    let (w, h) = (p.width(), p.height());
    let fft = RealFft2d::new((w, h), (w, h));
    let p_hat = fft.forward(p.as_slice());
    // The spectrum of the slope along the row index, −q.
    let mut z_hat = fft.forward(q.as_slice());
    z_hat.par_iter_mut().for_each(|v| *v = -*v);
    let frequency =
        |k: usize, n: usize| 2.0 * std::f64::consts::PI * signed_frequency_index(k, n) / n as f64;
    z_hat
        .par_chunks_mut(h)
        .zip(p_hat.par_chunks(h))
        .enumerate()
        .for_each(|(l, (zc, pc))| {
            let wx = frequency(l, w);
            for (k, (z, p)) in zc.iter_mut().zip(pc).enumerate() {
                let wr = frequency(k, h);
                let denominator = wx * wx + wr * wr;
                *z = if denominator > 0.0 {
                    Complex::new(0.0, -pixel_size_mm) * (p * wx + *z * wr) / denominator
                } else {
                    Complex::default()
                };
            }
        });
    drop(p_hat);
    Grid::from_vec(w, h, fft.inverse(z_hat)).expect("sized")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples `f(x, y)` (mm, y up, origin at the centre) at pixel centres.
    fn sample(w: usize, h: usize, pixel: f64, f: impl Fn(f64, f64) -> f64) -> Grid<f64> {
        Grid::from_fn(w, h, |col, row| {
            let x = (col as f64 + 0.5 - w as f64 / 2.0) * pixel;
            let y = (h as f64 / 2.0 - row as f64 - 0.5) * pixel;
            f(x, y)
        })
    }

    fn rms_difference_after_mean(a: &Grid<f64>, b: &Grid<f64>) -> f64 {
        let n = a.as_slice().len() as f64;
        let mean = |g: &Grid<f64>| g.as_slice().iter().sum::<f64>() / n;
        let (ma, mb) = (mean(a), mean(b));
        let ss: f64 = a
            .as_slice()
            .iter()
            .zip(b.as_slice())
            .map(|(x, y)| (x - ma - (y - mb)).powi(2))
            .sum();
        (ss / n).sqrt()
    }

    #[test]
    fn poisson_is_exact_for_quadratic_surfaces_on_non_square_grids() {
        // The edge-average discretisation is exact for quadratics, so the least-squares solution
        // must reproduce this non-periodic, non-symmetric surface to rounding error.
        let (w, h, pixel) = (67, 41, 0.02);
        let z = |x: f64, y: f64| 0.3 * x * x - 0.2 * x * y + 0.1 * y * y + 0.05 * x - 0.07 * y;
        let p = sample(w, h, pixel, |x, y| 0.6 * x - 0.2 * y + 0.05);
        let q = sample(w, h, pixel, |x, y| -0.2 * x + 0.2 * y - 0.07);
        let truth = sample(w, h, pixel, z);
        let result = poisson(&p, &q, pixel);
        assert!(rms_difference_after_mean(&result, &truth) < 1e-10);
        let mean = result.as_slice().iter().sum::<f64>() / (w * h) as f64;
        assert!(mean.abs() < 1e-12, "mean {mean}");
    }

    #[test]
    fn poisson_recovers_a_curved_non_periodic_surface_without_bowing() {
        let (w, h, pixel) = (160, 120, 0.015);
        let z = |x: f64, y: f64| {
            0.02 * (3.0 * x + 1.0).sin() * (2.0 * y).cos() + 0.01 * x * x * x - 0.004 * y
        };
        let p = sample(w, h, pixel, |x, y| {
            0.06 * (3.0 * x + 1.0).cos() * (2.0 * y).cos() + 0.03 * x * x
        });
        let q = sample(w, h, pixel, |x, y| {
            -0.04 * (3.0 * x + 1.0).sin() * (2.0 * y).sin() - 0.004
        });
        let truth = sample(w, h, pixel, z);
        let result = poisson(&p, &q, pixel);
        let truth_rms = rms_difference_after_mean(&truth, &Grid::filled(w, h, 0.0));
        let error = rms_difference_after_mean(&result, &truth);
        assert!(error < 1e-3 * truth_rms, "error {error} vs rms {truth_rms}");
    }

    #[test]
    fn the_f32_integration_of_normals_matches_the_f64_solve_to_single_precision() {
        // A non-periodic, non-symmetric relief at the capture size, with slopes up to ~0.5.
        let (w, h, pixel) = (640, 480, 0.015);
        let z =
            |x: f64, y: f64| 0.05 * (1.3 * x + 0.4).sin() * (0.9 * y - 0.2).cos() + 0.01 * x * y;
        let heights = sample(w, h, pixel, z);
        let normals = Grid::from_fn(w, h, |col, row| {
            let at = |c: usize, r: usize| *heights.get(c.min(w - 1), r.min(h - 1));
            let p = (at(col + 1, row) - at(col.saturating_sub(1), row)) / (2.0 * pixel);
            let q = (at(col, row.saturating_sub(1)) - at(col, row + 1)) / (2.0 * pixel);
            let norm = (p * p + q * q + 1.0).sqrt();
            [(-p / norm) as f32, (-q / norm) as f32, (1.0 / norm) as f32]
        });
        let single = integrate(&normals, pixel, Integration::Poisson);
        let (p, q) = slopes(&normals);
        let double = poisson(&p, &q, pixel);
        let range = double.as_slice().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = single
            .as_slice()
            .iter()
            .zip(double.as_slice())
            .fold(0.0f64, |m, (a, b)| m.max((*a as f64 - b).abs()));
        assert!(range > 0.01, "relief {range} mm");
        assert!(worst < 2e-6 * range, "{worst} mm of {range} mm");
    }

    #[test]
    fn weighted_poisson_with_uniform_weights_is_the_dct_solution() {
        let (w, h, pixel) = (53, 37, 0.02);
        let p = sample(w, h, pixel, |x, y| 0.4 * x - 0.1 * y * y + 0.02);
        let q = sample(w, h, pixel, |x, y| (3.0 * x).sin() * 0.1 - 0.05 * y);
        let direct = poisson(&p, &q, pixel);
        let weighted = weighted_poisson(&p, &q, pixel, &Grid::filled(w, h, 1.0));
        assert!(rms_difference_after_mean(&direct, &weighted) < 1e-12);
    }

    #[test]
    fn weighted_poisson_ignores_slopes_of_untrusted_pixels() {
        // A non-periodic, non-symmetric surface whose slopes are wrecked in an off-centre
        // block (as a highlight would); confidence 0 there.
        let (w, h, pixel) = (96, 70, 0.01);
        let z = |x: f64, y: f64| 0.02 * (4.0 * x + 0.3).sin() + 0.01 * x * y - 0.003 * y;
        let mut p = sample(w, h, pixel, |x, y| 0.08 * (4.0 * x + 0.3).cos() + 0.01 * y);
        let mut q = sample(w, h, pixel, |x, _| 0.01 * x - 0.003);
        let truth = sample(w, h, pixel, z);
        let mut confidence = Grid::filled(w, h, 1.0f32);
        for row in 10..30 {
            for col in 55..80 {
                p.as_mut_slice()[row * w + col] = 2.0;
                q.as_mut_slice()[row * w + col] = -1.5;
                confidence.as_mut_slice()[row * w + col] = 0.0;
            }
        }
        let plain = rms_difference_after_mean(&poisson(&p, &q, pixel), &truth);
        let weighted =
            rms_difference_after_mean(&weighted_poisson(&p, &q, pixel, &confidence), &truth);
        assert!(
            weighted < 0.05 * plain,
            "weighted {weighted} vs plain {plain}"
        );
    }

    #[test]
    fn frankot_chellappa_recovers_a_periodic_surface_and_poisson_wins_on_a_tilt() {
        let (w, h) = (64, 48);
        let pixel = 0.01;
        let (lx, ly) = (w as f64 * pixel, h as f64 * pixel);
        let (kx, ky) = (
            2.0 * std::f64::consts::PI * 2.0 / lx,
            2.0 * std::f64::consts::PI * 3.0 / ly,
        );
        let truth = sample(w, h, pixel, |x, y| {
            0.01 * (kx * x).sin() * (ky * y + 0.3).cos()
        });
        let p = sample(w, h, pixel, |x, y| {
            0.01 * kx * (kx * x).cos() * (ky * y + 0.3).cos()
        });
        let q = sample(w, h, pixel, |x, y| {
            -0.01 * ky * (kx * x).sin() * (ky * y + 0.3).sin()
        });
        let fc = frankot_chellappa(&p, &q, pixel);
        assert!(
            rms_difference_after_mean(&fc, &truth) < 1e-9,
            "periodic FC error"
        );

        // A tilted plane does not tile: the periodic integrator cannot represent it.
        let tilt_p = Grid::filled(w, h, 0.1);
        let tilt_q = Grid::filled(w, h, 0.0);
        let tilt = sample(w, h, pixel, |x, _| 0.1 * x);
        assert!(rms_difference_after_mean(&poisson(&tilt_p, &tilt_q, pixel), &tilt) < 1e-12);
        let fc_tilt = frankot_chellappa(&tilt_p, &tilt_q, pixel);
        assert!(rms_difference_after_mean(&fc_tilt, &tilt) > 0.1 * 0.1 * lx / 4.0);
    }

    #[test]
    fn conjugate_gradients_match_a_direct_solve_of_a_random_spd_system() {
        // A = Bᵀ B + I with B random 12 × 12: symmetric positive definite, not diagonal.
        let n = 12;
        let mut rng = crate::rng::Rng::new(17);
        let b: Vec<f64> = (0..n * n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let a: Vec<f64> = (0..n * n)
            .map(|ij| {
                let (i, j) = (ij / n, ij % n);
                (0..n).map(|k| b[k * n + i] * b[k * n + j]).sum::<f64>() + f64::from(i == j)
            })
            .collect();
        let rhs: Vec<f64> = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
        // Gaussian elimination with partial pivoting, the independent answer.
        let mut m: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                a[i * n..(i + 1) * n]
                    .iter()
                    .copied()
                    .chain([rhs[i]])
                    .collect()
            })
            .collect();
        for col in 0..n {
            let pivot = (col..n)
                .max_by(|&x, &y| m[x][col].abs().total_cmp(&m[y][col].abs()))
                .unwrap();
            m.swap(col, pivot);
            let (above, below) = m.split_at_mut(col + 1);
            let pivot_row = &above[col];
            for row in below.iter_mut() {
                let f = row[col] / pivot_row[col];
                for (value, pivot) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                    *value -= f * pivot;
                }
            }
        }
        let mut direct = vec![0.0; n];
        for row in (0..n).rev() {
            let s: f64 = (row + 1..n).map(|k| m[row][k] * direct[k]).sum();
            direct[row] = (m[row][n] - s) / m[row][row];
        }
        let apply = |x: &[f64], out: &mut [f64]| {
            for (i, o) in out.iter_mut().enumerate() {
                *o = (0..n).map(|j| a[i * n + j] * x[j]).sum();
            }
        };
        // Jacobi preconditioner, from a non-zero start.
        let jacobi = |r: &[f64], out: &mut [f64]| {
            for (i, o) in out.iter_mut().enumerate() {
                *o = r[i] / a[i * n + i];
            }
        };
        let (x, iterations) = conjugate_gradients(apply, jacobi, &rhs, vec![0.3; n], 1e-12, 100);
        let error = x
            .iter()
            .zip(&direct)
            .map(|(x, d)| (x - d).abs())
            .fold(0.0, f64::max);
        assert!(error < 1e-9, "error {error} after {iterations} iterations");
        // In exact arithmetic CG ends within n steps; allow rounding a few more.
        assert!(iterations <= n + 3, "{iterations} iterations");
    }

    #[test]
    fn slopes_follow_the_frame_and_clamp_grazing_normals() {
        // A surface rising toward +x and +y tilts its normal toward −x and −y.
        let n = [-0.3f32, -0.2, (1.0f32 - 0.13).sqrt()];
        let (p, q) = slopes(&Grid::filled(1, 1, n));
        assert!((p.get(0, 0) - 0.3 / n[2] as f64).abs() < 1e-6);
        assert!((q.get(0, 0) - 0.2 / n[2] as f64).abs() < 1e-6);
        let (p, _) = slopes(&Grid::filled(1, 1, [-1.0, 0.0, 0.0]));
        assert!((p.get(0, 0) - 1.0 / MIN_NORMAL_Z as f64).abs() < 1e-3);
    }
}
