//! The structure-of-arrays kernel of the lobe fits ([`super::specular`]'s per-pixel lobes and
//! [`super::shared_lobe`]'s capture-wide one): a pixel's observations in chunks of [`LANES`]
//! lanes (irradiance vectors, their norms `E`, the unit half vectors `ĥ` of each light and the
//! orthographic view `(0, 0, 1)`, luminances), small normal equations summed lane-wise and solved
//! by Cholesky, and the nested Lambertian fit the lobes are tested against.

// Lane- and axis-indexed loops over structure-of-arrays chunks read clearer than iterators, and
// are the form that vectorises.
#![allow(clippy::needless_range_loop)]

/// Observations a lobe fit sums per step: sums run in this many interleaved lanes (the work
/// space is padded with zero observations, which add nothing), so they vectorise.
pub(super) const LANES: usize = 8;

/// Smallest lobe peak, relative to `|g|`, for the lobe to be kept.
pub(super) const MIN_LOBE: f32 = 0.03;
/// [`LANES`] observations of a pixel: irradiance vectors, their norms `E` and unit half vectors
/// `ĥ` (which do not depend on the normal), and luminances — for a coloured pixel the `S`
/// components, with the diffuse magnitudes `J` beside them; unused lanes are zero.
#[derive(Clone, Copy, Default)]
pub(super) struct Chunk {
    pub(super) s: [[f32; LANES]; 3],
    pub(super) half: [[f32; LANES]; 3],
    pub(super) irradiance: [f32; LANES],
    pub(super) intensity: [f32; LANES],
    pub(super) diffuse: [f32; LANES],
}

impl Chunk {
    #[inline(always)]
    pub(super) fn vector(&self, lane: usize) -> [f32; 3] {
        [self.s[0][lane], self.s[1][lane], self.s[2][lane]]
    }

    #[inline(always)]
    pub(super) fn half(&self, lane: usize) -> [f32; 3] {
        [self.half[0][lane], self.half[1][lane], self.half[2][lane]]
    }

    /// The cosines `c = n·ĥ` and lobe values `b = E·max(0, c)^α` of the lanes; each squaring
    /// runs over all lanes, so that they vectorise.
    #[inline(always)]
    pub(super) fn lobes(&self, n: [f32; 3], shininess: usize) -> ([f32; LANES], [f32; LANES]) {
        let (mut c, mut p) = ([0f32; LANES], [0f32; LANES]);
        for lane in 0..LANES {
            let half = self.half(lane);
            c[lane] = half[0] * n[0] + half[1] * n[1] + half[2] * n[2];
            p[lane] = c[lane].max(0.0);
        }
        for _ in 0..4 + shininess {
            for p in &mut p {
                *p *= *p;
            }
        }
        for lane in 0..LANES {
            p[lane] *= self.irradiance[lane];
        }
        (c, p)
    }
}

/// Adds the observation of irradiance vector `v` and luminance (or `S`) `i`, with diffuse
/// magnitude `j` (0 for a grey pixel), as observation number `index` of `chunks`.
#[inline(always)]
pub(super) fn push_observation(chunks: &mut Vec<Chunk>, index: usize, v: [f32; 3], i: f32, j: f32) {
    let lane = index % LANES;
    if lane == 0 {
        chunks.push(Chunk::default());
    }
    let chunk = chunks.last_mut().expect("pushed above");
    let (e, h) = irradiance_and_half(v);
    for c in 0..3 {
        chunk.s[c][lane] = v[c];
        chunk.half[c][lane] = h[c];
    }
    chunk.irradiance[lane] = e;
    chunk.intensity[lane] = i;
    chunk.diffuse[lane] = j;
}

/// The chunks of observations `(irradiance vector, luminance)`, as a pixel's fit sees them.
#[cfg(test)]
pub(super) fn chunks_of(observations: &[([f32; 3], f32)]) -> Vec<Chunk> {
    let mut chunks = Vec::new();
    for (index, (s, i)) in observations.iter().enumerate() {
        push_observation(&mut chunks, index, *s, *i, 0.0);
    }
    chunks
}

/// `E` and the unit half vector `ĥ` of the irradiance vector `s` and the view `(0, 0, 1)`.
#[inline(always)]
pub(super) fn irradiance_and_half(s: [f32; 3]) -> (f32, [f32; 3]) {
    let e = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
    let h = [s[0] / e, s[1] / e, s[2] / e + 1.0];
    let h_norm = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
    (e, h.map(|c| c / h_norm))
}

/// Solves the symmetric positive-definite `N × N` system `a x = b` (upper triangle of `a` used)
/// by Cholesky; `None` when a pivot falls below `1e-7` of the trace (rank lost).
pub(super) fn cholesky_solve<const N: usize>(a: &[[f32; N]; N], b: [f32; N]) -> Option<[f32; N]> {
    let trace: f32 = (0..N).map(|i| a[i][i]).sum();
    let mut l = [[0f32; N]; N];
    for i in 0..N {
        for j in 0..=i {
            let mut sum = a[j][i];
            for k in 0..j {
                sum -= l[i][k] * l[j][k];
            }
            if i == j {
                if sum <= 1e-7 * trace {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    let mut y = [0f32; N];
    for i in 0..N {
        let mut sum = b[i];
        for k in 0..i {
            sum -= l[i][k] * y[k];
        }
        y[i] = sum / l[i][i];
    }
    let mut x = [0f32; N];
    for i in (0..N).rev() {
        let mut sum = y[i];
        for k in i + 1..N {
            sum -= l[k][i] * x[k];
        }
        x[i] = sum / l[i][i];
    }
    Some(x)
}

/// Lane-wise sums of the normal equations of an `N`-unknown linear least-squares problem:
/// `Σ rowᵀ row` (upper triangle), `Σ row·y` and `Σ y²`.
pub(super) struct NormalSums<const N: usize> {
    a: [[[f32; LANES]; N]; N],
    rhs: [[f32; LANES]; N],
    squares: [f32; LANES],
}

impl<const N: usize> NormalSums<N> {
    pub(super) fn new() -> Self {
        NormalSums {
            a: [[[0.0; LANES]; N]; N],
            rhs: [[0.0; LANES]; N],
            squares: [0.0; LANES],
        }
    }

    /// Adds [`LANES`] observations: rows `rows[i][lane]`, values `y[lane]`.
    #[inline(always)]
    pub(super) fn add(&mut self, rows: &[[f32; LANES]; N], y: &[f32; LANES]) {
        for i in 0..N {
            for j in i..N {
                for lane in 0..LANES {
                    self.a[i][j][lane] += rows[i][lane] * rows[j][lane];
                }
            }
            for lane in 0..LANES {
                self.rhs[i][lane] += rows[i][lane] * y[lane];
            }
        }
        for lane in 0..LANES {
            self.squares[lane] += y[lane] * y[lane];
        }
    }

    /// The lanes' totals: `(Σ rowᵀ row, Σ row·y, Σ y²)`.
    #[inline(always)]
    pub(super) fn total(&self) -> ([[f32; N]; N], [f32; N], f32) {
        let sum = |lanes: &[f32; LANES]| lanes.iter().sum::<f32>();
        let mut a = [[0f32; N]; N];
        for i in 0..N {
            for j in i..N {
                a[i][j] = sum(&self.a[i][j]);
            }
        }
        (a, self.rhs.each_ref().map(sum), sum(&self.squares))
    }
}

/// The squared residual of Lambertian least squares over the observations `chunks` (the lobe
/// fits' nested model); `None` if they do not determine `g`.
#[inline(always)]
pub(super) fn lambertian_squared_error(chunks: &[Chunk]) -> Option<f32> {
    let mut sums = NormalSums::<3>::new();
    for chunk in chunks {
        sums.add(&chunk.s, &chunk.intensity);
    }
    let (a, rhs, _) = sums.total();
    let g = cholesky_solve(&a, rhs)?;
    let mut errors = [0f32; LANES];
    for chunk in chunks {
        for (lane, error) in errors.iter_mut().enumerate() {
            let s = chunk.vector(lane);
            let r = chunk.intensity[lane] - s[0] * g[0] - s[1] * g[1] - s[2] * g[2];
            *error += r * r;
        }
    }
    Some(errors.iter().sum())
}
