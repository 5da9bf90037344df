//! Fast discrete cosine transforms on real FFTs, and the 2D row/column machinery of the
//! spectral integrators.
//!
//! DCT-II (unnormalised): `X_k = Σ_n x_n cos(πk(2n+1)/(2N))`, computed with one real FFT of
//! length N after Makhoul's reordering (J. Makhoul, "A fast cosine transform in one and two
//! dimensions", IEEE Trans. ASSP 28(1), 1980): `v_n = x_{2n}`, `v_{N−1−n} = x_{2n+1}`,
//! `X_k = Re(e^{−iπk/(2N)} V_k)`. [`Dct::inverse`] is its exact inverse (a scaled DCT-III), from
//! `V_k = e^{iπk/(2N)} (X_k − i X_{N−k})`. The cost is that of the FFT, so lengths whose factors
//! are small (2, 3, 5, 7) are fast; a large prime factor falls back to Bluestein's algorithm.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use rayon::prelude::*;
use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};

/// A planned DCT-II of one length and its inverse.
pub(crate) struct Dct {
    len: usize,
    forward: Arc<dyn RealToComplex<f64>>,
    backward: Arc<dyn ComplexToReal<f64>>,
    /// `e^{−iπk/(2N)}`, k = 0..=N/2.
    twiddles: Vec<Complex<f64>>,
}

/// Every planned [`Dct`] of the process, by length, with the planner that made them.
type PlanCache = Mutex<(RealFftPlanner<f64>, HashMap<usize, Arc<Dct>>)>;

/// Caller-owned work space of a [`Dct`], so transforms never allocate.
pub(crate) struct DctScratch {
    reordered: Vec<f64>,
    spectrum: Vec<Complex<f64>>,
    fft: Vec<Complex<f64>>,
}

impl Dct {
    /// The DCT of length `len`, planned once per process and shared: planning an FFT costs
    /// about as much as running it on a small image, and scans repeat the same sizes.
    pub(crate) fn planned(len: usize) -> Arc<Dct> {
        static PLANS: OnceLock<PlanCache> = OnceLock::new();
        let mut plans = PLANS
            .get_or_init(|| Mutex::new((RealFftPlanner::new(), HashMap::new())))
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        let (planner, cache) = &mut *plans;
        cache
            .entry(len)
            .or_insert_with(|| Arc::new(Dct::new(len, planner)))
            .clone()
    }

    pub(crate) fn new(len: usize, planner: &mut RealFftPlanner<f64>) -> Self {
        assert!(len > 0, "DCT length must be positive");
        Dct {
            len,
            forward: planner.plan_fft_forward(len),
            backward: planner.plan_fft_inverse(len),
            twiddles: (0..=len / 2)
                .map(|k| {
                    Complex::from_polar(1.0, -std::f64::consts::PI * k as f64 / (2 * len) as f64)
                })
                .collect(),
        }
    }

    pub(crate) fn scratch(&self) -> DctScratch {
        DctScratch {
            reordered: vec![0.0; self.len],
            spectrum: self.forward.make_output_vec(),
            fft: vec![
                Complex::default();
                self.forward
                    .get_scratch_len()
                    .max(self.backward.get_scratch_len())
            ],
        }
    }

    /// In-place DCT-II of `data` (length N).
    pub(crate) fn forward(&self, data: &mut [f64], scratch: &mut DctScratch) {
        let n = self.len;
        let v = &mut scratch.reordered;
        for i in 0..n.div_ceil(2) {
            v[i] = data[2 * i];
        }
        for i in 0..n / 2 {
            v[n - 1 - i] = data[2 * i + 1];
        }
        self.forward
            .process_with_scratch(v, &mut scratch.spectrum, &mut scratch.fft)
            .expect("buffer sizes from the plan");
        for k in 0..=n / 2 {
            let w = self.twiddles[k] * scratch.spectrum[k];
            data[k] = w.re;
            // Hermitian symmetry V_{N−k} = conj(V_k) gives the upper half from the same bin.
            if k > 0 && k < n - k {
                data[n - k] = -w.im;
            }
        }
    }

    /// In-place inverse of [`Dct::forward`].
    pub(crate) fn inverse(&self, data: &mut [f64], scratch: &mut DctScratch) {
        let n = self.len;
        let spectrum = &mut scratch.spectrum;
        for k in 0..=n / 2 {
            let upper = if k == 0 { 0.0 } else { data[n - k] };
            spectrum[k] = self.twiddles[k].conj() * Complex::new(data[k], -upper);
        }
        // Exactly real by construction; clear rounding so the real inverse FFT accepts it.
        spectrum[0].im = 0.0;
        if n.is_multiple_of(2) {
            spectrum[n / 2].im = 0.0;
        }
        let v = &mut scratch.reordered;
        self.backward
            .process_with_scratch(spectrum, v, &mut scratch.fft)
            .expect("buffer sizes from the plan");
        let scale = 1.0 / n as f64;
        for i in 0..n.div_ceil(2) {
            data[2 * i] = v[i] * scale;
        }
        for i in 0..n / 2 {
            data[2 * i + 1] = v[n - 1 - i] * scale;
        }
    }
}

/// Applies `transform` to every row of a row-major `rows × len` array, in parallel.
pub(crate) fn for_each_row<S: Send>(
    data: &mut [f64],
    len: usize,
    make_scratch: impl Fn() -> S + Sync + Send,
    transform: impl Fn(&mut [f64], &mut S) + Sync + Send,
) {
    data.par_chunks_mut(len)
        .for_each_init(&make_scratch, |scratch, row| transform(row, scratch));
}

/// Transpose of a row-major `rows × cols` array, blocked for cache locality, in parallel.
pub(crate) fn transpose<T: Copy + Default + Send + Sync>(
    data: &[T],
    rows: usize,
    cols: usize,
) -> Vec<T> {
    let mut out = vec![T::default(); data.len()];
    transpose_into(data, rows, cols, &mut out);
    out
}

/// [`transpose`] into a caller's buffer of the same length.
pub(crate) fn transpose_into<T: Copy + Send + Sync>(
    data: &[T],
    rows: usize,
    cols: usize,
    out: &mut [T],
) {
    const BLOCK: usize = 32;
    assert_eq!(data.len(), rows * cols);
    assert_eq!(out.len(), data.len());
    out.par_chunks_mut(rows * BLOCK)
        .enumerate()
        .for_each(|(block, chunk)| {
            let col0 = block * BLOCK;
            let block_cols = chunk.len() / rows;
            for row0 in (0..rows).step_by(BLOCK) {
                for c in 0..block_cols {
                    for r in row0..(row0 + BLOCK).min(rows) {
                        chunk[c * rows + r] = data[r * cols + col0 + c];
                    }
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive_dct2(x: &[f64]) -> Vec<f64> {
        let n = x.len();
        (0..n)
            .map(|k| {
                x.iter()
                    .enumerate()
                    .map(|(i, v)| {
                        v * (std::f64::consts::PI * k as f64 * (2 * i + 1) as f64 / (2 * n) as f64)
                            .cos()
                    })
                    .sum()
            })
            .collect()
    }

    fn pseudo_random(n: usize, seed: u64) -> Vec<f64> {
        let mut state = seed;
        (0..n)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect()
    }

    #[test]
    fn dct_matches_the_definition_and_inverts_for_odd_even_and_prime_lengths() {
        let mut planner = RealFftPlanner::new();
        for n in [1, 2, 3, 4, 5, 8, 17, 30, 31, 64, 97] {
            let dct = Dct::new(n, &mut planner);
            let mut scratch = dct.scratch();
            let x = pseudo_random(n, n as u64);
            let mut y = x.clone();
            dct.forward(&mut y, &mut scratch);
            for (a, b) in y.iter().zip(naive_dct2(&x)) {
                assert!((a - b).abs() < 1e-10 * n as f64, "n={n}: {a} vs {b}");
            }
            // Reusing a dirty scratch must not change results (a known pitfall of some DCT
            // crates): transform another vector, then the first again.
            let mut other = pseudo_random(n, 7 * n as u64 + 1);
            dct.forward(&mut other, &mut scratch);
            let mut again = x.clone();
            dct.forward(&mut again, &mut scratch);
            assert_eq!(again, y, "n={n}: forward changed with a reused scratch");
            dct.inverse(&mut y, &mut scratch);
            for (a, b) in y.iter().zip(&x) {
                assert!((a - b).abs() < 1e-12, "n={n}: inverse {a} vs {b}");
            }
        }
    }

    #[test]
    fn transpose_is_exact_for_ragged_blocks() {
        let (rows, cols) = (45, 70);
        let data: Vec<f64> = (0..rows * cols).map(|i| i as f64).collect();
        let t = transpose(&data, rows, cols);
        for r in 0..rows {
            for c in 0..cols {
                assert_eq!(t[c * rows + r], data[r * cols + c]);
            }
        }
        assert_eq!(transpose(&t, cols, rows), data);
    }
}
