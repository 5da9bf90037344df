//! Fast discrete cosine transforms on real FFTs, 2D real FFTs, and the row/column machinery of
//! the spectral integrators and of the areal analysis.
//!
//! DCT-II (unnormalised): `X_k = Σ_n x_n cos(πk(2n+1)/(2N))`, computed with one real FFT of
//! length N after Makhoul's reordering (J. Makhoul, "A fast cosine transform in one and two
//! dimensions", IEEE Trans. ASSP 28(1), 1980): `v_n = x_{2n}`, `v_{N−1−n} = x_{2n+1}`,
//! `X_k = Re(e^{−iπk/(2N)} V_k)`. [`Dct::inverse`] is its exact inverse (a scaled DCT-III), from
//! `V_k = e^{iπk/(2N)} (X_k − i X_{N−k})`. The cost is that of the FFT, so lengths whose factors
//! are small (2, 3, 5, 7) are fast; a large prime factor falls back to Bluestein's algorithm.

use std::any::{Any, TypeId};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use rayon::prelude::*;
use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftNum, FftPlanner};

/// The sample types the transforms run in: f64 by default, f32 where a stage's accuracy allows
/// it (half the memory traffic, twice the SIMD lanes).
pub(crate) trait Real: FftNum + PartialOrd + Default {}
impl Real for f32 {}
impl Real for f64 {}

/// A planned DCT-II of one length and its inverse.
pub(crate) struct Dct<T: Real = f64> {
    len: usize,
    forward: Arc<dyn RealToComplex<T>>,
    backward: Arc<dyn ComplexToReal<T>>,
    /// `e^{−iπk/(2N)}`, k = 0..=N/2.
    twiddles: Vec<Complex<T>>,
}

/// Every planned [`Dct`] of the process, by sample type and length.
type PlanCache = Mutex<HashMap<(TypeId, usize), Arc<dyn Any + Send + Sync>>>;

/// Caller-owned work space of a [`Dct`], so transforms never allocate.
pub(crate) struct DctScratch<T> {
    reordered: Vec<T>,
    spectrum: Vec<Complex<T>>,
    fft: Vec<Complex<T>>,
}

impl<T: Real> Dct<T> {
    /// The DCT of length `len`, planned once per process and shared: planning an FFT costs
    /// about as much as running it on a small image, and scans repeat the same sizes.
    pub(crate) fn planned(len: usize) -> Arc<Dct<T>> {
        static PLANS: OnceLock<PlanCache> = OnceLock::new();
        let mut plans = PLANS
            .get_or_init(|| Mutex::new(HashMap::new()))
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        plans
            .entry((TypeId::of::<T>(), len))
            .or_insert_with(|| Arc::new(Dct::<T>::new(len, &mut RealFftPlanner::new())))
            .clone()
            .downcast()
            .expect("the cache is keyed by the sample type")
    }

    pub(crate) fn new(len: usize, planner: &mut RealFftPlanner<T>) -> Self {
        assert!(len > 0, "DCT length must be positive");
        let real = |v: f64| T::from_f64(v).expect("a finite value");
        Dct {
            len,
            forward: planner.plan_fft_forward(len),
            backward: planner.plan_fft_inverse(len),
            twiddles: (0..=len / 2)
                .map(|k| {
                    let angle = -std::f64::consts::PI * k as f64 / (2 * len) as f64;
                    Complex::new(real(angle.cos()), real(angle.sin()))
                })
                .collect(),
        }
    }

    pub(crate) fn scratch(&self) -> DctScratch<T> {
        DctScratch {
            reordered: vec![T::zero(); self.len],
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
    pub(crate) fn forward(&self, data: &mut [T], scratch: &mut DctScratch<T>) {
        let n = self.len;
        let half = n / 2;
        let (evens, odds) = scratch.reordered.split_at_mut(n.div_ceil(2));
        for (v, &x) in evens.iter_mut().zip(data.iter().step_by(2)) {
            *v = x;
        }
        for (v, &x) in odds.iter_mut().rev().zip(data.iter().skip(1).step_by(2)) {
            *v = x;
        }
        self.forward
            .process_with_scratch(
                &mut scratch.reordered,
                &mut scratch.spectrum,
                &mut scratch.fft,
            )
            .expect("buffer sizes from the plan");
        let rotated = |(t, v): (&Complex<T>, &Complex<T>)| *t * *v;
        let (lower, upper) = data.split_at_mut(half + 1);
        let bins = self.twiddles.iter().zip(&scratch.spectrum);
        for (x, w) in lower.iter_mut().zip(bins.clone().map(rotated)) {
            *x = w.re;
        }
        // Hermitian symmetry V_{N−k} = conj(V_k): X_{N−k} = −Im(e^{−iπk/(2N)} V_k), k ≥ 1.
        for (x, w) in upper.iter_mut().rev().zip(bins.skip(1).map(rotated)) {
            *x = -w.im;
        }
    }

    /// In-place inverse of [`Dct::forward`].
    pub(crate) fn inverse(&self, data: &mut [T], scratch: &mut DctScratch<T>) {
        let n = self.len;
        let half = n / 2;
        let spectrum = &mut scratch.spectrum[..=half];
        let (lower, upper) = data.split_at(half + 1);
        // V_k = e^{iπk/(2N)} (X_k − i X_{N−k}), with X_N taken as 0.
        let uppers = std::iter::once(T::zero()).chain(upper.iter().rev().copied());
        for (((v, t), &x), y) in spectrum
            .iter_mut()
            .zip(&self.twiddles)
            .zip(lower)
            .zip(uppers)
        {
            *v = t.conj() * Complex::new(x, -y);
        }
        if n.is_multiple_of(2) {
            // X_{N/2} pairs with itself: V_{N/2} = e^{iπ/4} (X − i X), which is real.
            let (x, t) = (lower[half], self.twiddles[half].conj());
            spectrum[half] = t * Complex::new(x, -x);
        }
        // Exactly real by construction; clear rounding so the real inverse FFT accepts it.
        spectrum[0].im = T::zero();
        if n.is_multiple_of(2) {
            spectrum[half].im = T::zero();
        }
        self.backward
            .process_with_scratch(
                &mut scratch.spectrum,
                &mut scratch.reordered,
                &mut scratch.fft,
            )
            .expect("buffer sizes from the plan");
        let scale = T::one() / T::from_usize(n).expect("a length");
        let (evens, odds) = scratch.reordered.split_at(n.div_ceil(2));
        for (x, &v) in data.iter_mut().step_by(2).zip(evens) {
            *x = v * scale;
        }
        for (x, &v) in data.iter_mut().skip(1).step_by(2).zip(odds.iter().rev()) {
            *x = v * scale;
        }
    }
}

/// A planned 2D FFT of real row-major `width × height` arrays, zero-padded to `padded_width ×
/// padded_height` (pass the array's own size for none). The spectrum is the half plane of
/// non-negative column frequencies, stored column-major — `padded_width / 2 + 1` columns of
/// `padded_height` bins, bin `(kx, ky)` at `kx · padded_height + ky` — so the column FFTs run on
/// contiguous memory. Unnormalised forward; [`RealFft2d::inverse`] divides by the bin count.
/// In f64 by default; f32 where a stage's accuracy allows it (half the memory traffic, twice the
/// SIMD lanes), e.g. the areal autocorrelation.
pub(crate) struct RealFft2d<T: FftNum = f64> {
    width: usize,
    height: usize,
    padded_width: usize,
    padded_height: usize,
    row_forward: Arc<dyn RealToComplex<T>>,
    row_inverse: Arc<dyn ComplexToReal<T>>,
    column_forward: Arc<dyn Fft<T>>,
    column_inverse: Arc<dyn Fft<T>>,
}

impl<T: FftNum + Default> RealFft2d<T> {
    pub(crate) fn new(
        (width, height): (usize, usize),
        (padded_width, padded_height): (usize, usize),
    ) -> RealFft2d<T> {
        assert!(width > 0 && height > 0 && padded_width >= width && padded_height >= height);
        let mut real_planner = RealFftPlanner::<T>::new();
        let mut planner = FftPlanner::<T>::new();
        RealFft2d {
            width,
            height,
            padded_width,
            padded_height,
            row_forward: real_planner.plan_fft_forward(padded_width),
            row_inverse: real_planner.plan_fft_inverse(padded_width),
            column_forward: planner.plan_fft_forward(padded_height),
            column_inverse: planner.plan_fft_inverse(padded_height),
        }
    }

    /// Columns of the half-plane spectrum (`padded_width / 2 + 1`).
    pub(crate) fn spectrum_columns(&self) -> usize {
        self.padded_width / 2 + 1
    }

    /// The half-plane spectrum of `data` (`width × height`, row-major).
    pub(crate) fn forward(&self, data: &[T]) -> Vec<Complex<T>> {
        let (w, h, half) = (self.width, self.height, self.spectrum_columns());
        assert_eq!(data.len(), w * h);
        let mut rows = vec![Complex::default(); h * half];
        rows.par_chunks_mut(half).enumerate().for_each_init(
            || {
                (
                    self.row_forward.make_input_vec(),
                    self.row_forward.make_scratch_vec(),
                )
            },
            |(input, scratch), (i, out)| {
                // The real FFT uses its input as scratch: the padding is zeroed every time.
                input[..w].copy_from_slice(&data[i * w..(i + 1) * w]);
                input[w..].fill(T::zero());
                self.row_forward
                    .process_with_scratch(input, out, scratch)
                    .expect("planned sizes");
            },
        );
        let transposed = transpose(&rows, h, half);
        drop(rows);
        let ph = self.padded_height;
        let mut columns = if ph == h {
            transposed
        } else {
            let mut padded = vec![Complex::default(); half * ph];
            padded
                .par_chunks_mut(ph)
                .zip(transposed.par_chunks(h))
                .for_each(|(to, from)| to[..h].copy_from_slice(from));
            padded
        };
        columns
            .par_chunks_mut(ph)
            .for_each(|c| self.column_forward.process(c));
        columns
    }

    /// The real `padded_width × padded_height` array (row-major) whose [`RealFft2d::forward`]
    /// is `spectrum`.
    pub(crate) fn inverse(&self, mut spectrum: Vec<Complex<T>>) -> Vec<T> {
        let (ph, half) = (self.padded_height, self.spectrum_columns());
        assert_eq!(spectrum.len(), half * ph);
        spectrum
            .par_chunks_mut(ph)
            .for_each(|c| self.column_inverse.process(c));
        let rows = transpose(&spectrum, half, ph);
        drop(spectrum);
        self.inverse_rows(rows)
    }

    /// Rows `0..rows` of the circular autocorrelation of the zero-padded array whose
    /// [`RealFft2d::forward`] is `spectrum`: the inverse transform of `|spectrum|²` (row `dy`
    /// holds the lags `(dx, dy)`, `dx` in `0..padded_width` circularly), divided by the bin
    /// count. The rows of negative `dy` are those of `−dy` reversed, `c(−dx, −dy) = c(dx, dy)`,
    /// so they are not computed; and the power spectrum is real, so each column's inverse DFT is
    /// the conjugate of a real FFT (half a complex one's work).
    pub(crate) fn autocorrelation_rows(&self, spectrum: Vec<Complex<T>>, rows: usize) -> Vec<T> {
        let (ph, half) = (self.padded_height, self.spectrum_columns());
        assert_eq!(spectrum.len(), half * ph);
        assert!(
            rows <= ph / 2 + 1,
            "rows beyond the real FFT's half spectrum"
        );
        let column_real = RealFftPlanner::<T>::new().plan_fft_forward(ph);
        let mut lagged = vec![Complex::default(); half * rows];
        lagged
            .par_chunks_mut(rows)
            .zip(spectrum.par_chunks(ph))
            .for_each_init(
                || {
                    (
                        column_real.make_input_vec(),
                        column_real.make_output_vec(),
                        column_real.make_scratch_vec(),
                    )
                },
                |(power, transformed, scratch), (out, column)| {
                    for (p, c) in power.iter_mut().zip(column) {
                        *p = c.norm_sqr();
                    }
                    column_real
                        .process_with_scratch(power, transformed, scratch)
                        .expect("planned sizes");
                    // Σ P(ky)·e^{+2πi·ky·dy/ph} of a real P is the conjugate of its forward DFT.
                    for (o, t) in out.iter_mut().zip(transformed.iter()) {
                        *o = t.conj();
                    }
                },
            );
        drop(spectrum);
        let rows = transpose(&lagged, half, rows);
        drop(lagged);
        self.inverse_rows(rows)
    }

    /// The real inverse FFT of each row of `rows` (row-major, [`RealFft2d::spectrum_columns`]
    /// bins per row, the column pass done), divided by the bin count of the 2D transform.
    fn inverse_rows(&self, mut rows: Vec<Complex<T>>) -> Vec<T> {
        let (pw, ph, half) = (
            self.padded_width,
            self.padded_height,
            self.spectrum_columns(),
        );
        let scale = T::one() / T::from_usize(pw * ph).expect("a bin count");
        let mut out = vec![T::zero(); rows.len() / half * pw];
        out.par_chunks_mut(pw)
            .zip(rows.par_chunks_mut(half))
            .for_each_init(
                || self.row_inverse.make_scratch_vec(),
                |scratch, (out, spectrum)| {
                    // Exactly real for a real array's spectrum; clear rounding so the real
                    // inverse FFT accepts it.
                    spectrum[0].im = T::zero();
                    if pw % 2 == 0 {
                        spectrum[half - 1].im = T::zero();
                    }
                    self.row_inverse
                        .process_with_scratch(spectrum, out, scratch)
                        .expect("planned sizes");
                    out.iter_mut().for_each(|v| *v = *v * scale);
                },
            );
        out
    }
}

/// Signed frequency index of bin `k` of an `n`-point DFT: `k` up to `n/2`, then `k − n`.
pub(crate) fn signed_frequency_index(k: usize, n: usize) -> f64 {
    if k <= n / 2 {
        k as f64
    } else {
        k as f64 - n as f64
    }
}

/// The smallest length ≥ `n` whose prime factors are 2, 3, 5 and 7 (fast FFT lengths).
pub(crate) fn smooth_length(n: usize) -> usize {
    (n.max(1)..)
        .find(|&m| {
            let mut r = m;
            for p in [2, 3, 5, 7] {
                while r % p == 0 {
                    r /= p;
                }
            }
            r == 1
        })
        .expect("smooth numbers are unbounded")
}

/// Applies `transform` to every row of a row-major `rows × len` array, in parallel.
pub(crate) fn for_each_row<T: Send, S: Send>(
    data: &mut [T],
    len: usize,
    make_scratch: impl Fn() -> S + Sync + Send,
    transform: impl Fn(&mut [T], &mut S) + Sync + Send,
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
