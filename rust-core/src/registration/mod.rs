//! Registration of two height fields of one sample — scans taken at different times, the
//! sample put back under the microscope a little displaced — by a translation found with
//! sub-pixel phase correlation, and the map of their height difference over the area both
//! cover ([`difference`]).
//!
//! **Sign convention** (project frame: x = columns, right; y = up): the shift `d` of B
//! relative to A is where the surface moved, `B(p + d) = A(p)`: the surface point at position
//! `p` of scan A (mm from A's image centre) lies at `p + d` from B's image centre. A feature
//! that moved right and up in B has `d_x > 0`, `d_y > 0`. [`Registration::shift_px`] is `d` in
//! pixels, [`Registration::shift_mm`] in mm. In the storage order (rows down) B's row index is
//! A's minus `d_y` pixels.
//!
//! **Method.** Each field's least-squares plane is removed (the sample's tilt on the stage is
//! not texture), then it is multiplied by a separable Hann window `sin²(π(i + ½)/N)` per axis —
//! the fields do not tile, and without the window the jumps across their borders correlate
//! with each other at zero shift — and zero-padded to a common FFT size (the smooth length ≥
//! the larger of the two sides; the windowed fields are zero at their borders, so padding adds
//! no edge). A window over each whole field weights different parts of the surface in A and
//! in B, which biases the estimate towards zero shift (0.06–0.13 px at a shift of (12.9, 9.1) px
//! of 160 × 120 px, unit tests); so [`OVERLAP_PASSES`] more passes window the rectangle both
//! fields cover at the estimate so far — the same surface in both, the window moved with it by
//! a fraction of a pixel in B. Phase correlation (C. D. Kuglin and D. C. Hines, "The phase correlation image
//! alignment method", Proc. IEEE Int. Conf. Cybernetics and Society, 1975): the cross-power
//! spectrum `R = F_B·conj(F_A) / |F_B·conj(F_A)|` keeps only the phase, whose inverse DFT is a
//! peak at the shift. Its frequencies are weighted by a Gaussian `exp(−|f|²/(2σ²))` with σ =
//! [`WEIGHT_SIGMA_CYCLES_PER_PX`] (the whitened spectrum's highest frequencies are mostly noise;
//! a real, even, non-negative weight keeps the peak of a pure shift where it is), and the
//! Nyquist row and column are dropped (a real signal's Nyquist bin has no phase for a sub-pixel
//! shift). The integer peak of the inverse FFT is refined by the upsampled cross-correlation of
//! M. Guizar-Sicairos, S. T. Thurman and J. R. Fienup ("Efficient subpixel image registration
//! algorithms", Opt. Lett. 33(2), 2008): the correlation is evaluated by a matrix-multiply DFT
//! of the same spectrum only near the peak, first on a grid of [`REFINE_STEPS_PX`]`[0]` over
//! ±0.75 px, then of [`REFINE_STEPS_PX`]`[1]` around the best point, so the shift is resolved
//! to 0.002 px without a large inverse FFT.
//!
//! **Accuracy** (unit tests and `tests/compare.rs`): on a directly built non-periodic field
//! shifted analytically by (3.37, −1.81) px the error is below [`SHIFT_TOLERANCE_PX`]; on
//! rendered scans reconstructed through the pipeline, likewise.
//!
//! **Pixel sizes** must agree within [`PIXEL_SIZE_TOLERANCE`] (relative): scans of one sample
//! come from one device and setting, and resampling one to the other's pixels would compare a
//! blurred field with a sharp one. Differing sizes are refused naming both values.

pub mod difference;

use rayon::prelude::*;
use realfft::num_complex::Complex;

use crate::error::{Error, Result};
use crate::heightfield::HeightField;
use crate::transform::{signed_frequency_index, smooth_length, RealFft2d};

pub use difference::{
    common_area, difference, difference_at, Difference, DifferenceStatistics, LargestChange,
    Overlap,
};

/// Largest relative difference of the two pixel sizes accepted.
pub const PIXEL_SIZE_TOLERANCE: f64 = 1e-6;

/// σ of the Gaussian weight of the phase-correlation spectrum, cycles per pixel: features
/// of ≥ 4 pixels dominate the estimate, single-pixel noise barely counts.
pub const WEIGHT_SIGMA_CYCLES_PER_PX: f64 = 0.2;

/// Grid steps of the two refinement passes, pixels (module doc).
pub const REFINE_STEPS_PX: [f64; 2] = [0.05, 0.002];

/// Half-widths of the two refinement passes, pixels: 1.5 px around the integer peak (the
/// true peak lies within half a pixel of it, plus a margin), then two coarse steps.
const REFINE_HALF_WIDTHS_PX: [f64; 2] = [0.75, 0.1];

/// The accuracy the tests hold the shift to, pixels (the requirement).
pub const SHIFT_TOLERANCE_PX: f64 = 0.05;

/// Passes after the first with the window over the area both fields cover at the estimate so
/// far (module doc).
pub const OVERLAP_PASSES: usize = 2;

/// Smallest side of a field registered, and of the overlap of two, pixels.
pub const MIN_SIDE_PX: usize = 16;

/// Magnitudes of the cross-power spectrum below this fraction of its largest are dropped
/// (no phase to keep).
const SPECTRUM_FLOOR: f64 = 1e-12;

/// The translation of B relative to A (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Registration {
    /// `d` in pixels, x right, y up: the surface point at `p` in A is at `p + d` in B.
    pub shift_px: [f64; 2],
    /// The common pixel size, mm.
    pub pixel_size_mm: f64,
    /// Height of the weighted phase-correlation peak relative to that of a field with itself:
    /// 1 for identical fields, about 0.1 for unrelated ones (a confidence, not a probability).
    pub peak_correlation: f64,
}

impl Registration {
    /// `d` in mm.
    pub fn shift_mm(&self) -> [f64; 2] {
        self.shift_px.map(|d| d * self.pixel_size_mm)
    }

    /// The offset of storage indices, `(column, row)` of B minus those of A at the same surface
    /// point, for fields of `a_size` and `b_size` (columns, rows): the shift with the rows
    /// running down and the two image centres apart.
    pub fn index_offset(&self, a_size: (usize, usize), b_size: (usize, usize)) -> [f64; 2] {
        [
            self.shift_px[0] + (b_size.0 as f64 - a_size.0 as f64) / 2.0,
            -self.shift_px[1] + (b_size.1 as f64 - a_size.1 as f64) / 2.0,
        ]
    }
}

/// Checks that `a` and `b` can be registered: equal pixel sizes, large enough.
pub fn check_comparable(a: &HeightField, b: &HeightField) -> Result<()> {
    let (pa, pb) = (a.pixel_size_mm, b.pixel_size_mm);
    if (pa - pb).abs() > PIXEL_SIZE_TOLERANCE * pa.max(pb) {
        return Err(Error::parameter(
            "pixel_size_mm",
            format!(
                "the scans have different pixel sizes, {pa} mm (A) and {pb} mm (B); compare \
                 scans taken with the same device and magnification"
            ),
        ));
    }
    for (name, field) in [("A", a), ("B", b)] {
        if field.width() < MIN_SIDE_PX || field.height() < MIN_SIDE_PX {
            return Err(Error::parameter(
                "height",
                format!(
                    "scan {name} is {}×{} px; registration needs at least {MIN_SIDE_PX}×{MIN_SIDE_PX}",
                    field.width(),
                    field.height()
                ),
            ));
        }
        if let Some(bad) = field.heights_mm.as_slice().iter().find(|v| !v.is_finite()) {
            return Err(Error::parameter(
                "height",
                format!("scan {name} holds {bad}: every height must be a finite number of mm"),
            ));
        }
    }
    Ok(())
}

/// The translation of `b` relative to `a` (module doc).
pub fn register(a: &HeightField, b: &HeightField) -> Result<Registration> {
    check_comparable(a, b)?;
    let (sa, sb) = ((a.width(), a.height()), (b.width(), b.height()));
    let (la, lb) = (levelled(a), levelled(b));
    let whole = |(w, h): (usize, usize)| [[0.0, w as f64], [0.0, h as f64]];
    let (mut offset, mut peak) = correlate((&la, sa, whole(sa)), (&lb, sb, whole(sb)));
    for _ in 0..OVERLAP_PASSES {
        // The window of the area both cover at the current estimate, in each one's indices.
        let span =
            |n_a: usize, n_b: usize, t: f64| [(-t).max(0.0), (n_b as f64 - t).min(n_a as f64)];
        let rect_a = [span(sa.0, sb.0, offset[0]), span(sa.1, sb.1, offset[1])];
        if rect_a
            .iter()
            .any(|[low, high]| high - low < MIN_SIDE_PX as f64)
        {
            break;
        }
        let rect_b = [0, 1].map(|i| rect_a[i].map(|v| v + offset[i]));
        (offset, peak) = correlate((&la, sa, rect_a), (&lb, sb, rect_b));
    }
    // The index offset is that of B's storage against A's; the frame's shift follows.
    let centre = [
        (sb.0 as f64 - sa.0 as f64) / 2.0,
        (sb.1 as f64 - sa.1 as f64) / 2.0,
    ];
    Ok(Registration {
        shift_px: [offset[0] - centre[0], -(offset[1] - centre[1])],
        pixel_size_mm: a.pixel_size_mm,
        peak_correlation: peak,
    })
}

/// A field's heights with its least-squares plane removed, row-major f64.
fn levelled(field: &HeightField) -> Vec<f64> {
    let mut levelled = field.clone();
    levelled.remove_plane();
    levelled
        .heights_mm
        .as_slice()
        .iter()
        .map(|&z| z as f64)
        .collect()
}

/// A row-major field of `size`, and the rectangle `[[x0, x1], [y0, y1]]` (continuous pixel
/// indices, edges of pixels) its window covers.
type Windowed<'a> = (&'a [f64], (usize, usize), [[f64; 2]; 2]);

/// One phase correlation of the windowed fields (module doc): the index offset of B against
/// A, refined, and the peak relative to a field's with itself.
fn correlate(a: Windowed<'_>, b: Windowed<'_>) -> ([f64; 2], f64) {
    let (sa, sb) = (a.1, b.1);
    let padded = (smooth_length(sa.0.max(sb.0)), smooth_length(sa.1.max(sb.1)));
    let (fa, fb) = rayon::join(
        || RealFft2d::new(sa, padded).forward(&windowed(a)),
        || RealFft2d::new(sb, padded).forward(&windowed(b)),
    );
    let spectrum = weighted_phase_spectrum(&fa, &fb, padded);
    drop((fa, fb));
    let (pw, ph) = padded;
    let surface = RealFft2d::new(padded, padded).inverse(spectrum.clone());
    let best = surface
        .iter()
        .enumerate()
        .max_by(|x, y| x.1.total_cmp(y.1))
        .map_or(0, |(i, _)| i);
    let mut offset = [
        signed_frequency_index(best % pw, pw),
        signed_frequency_index(best / pw, ph),
    ];
    let correlation = Upsampler::new(&spectrum, padded);
    let mut peak = surface[best];
    for (&step, &half_width) in REFINE_STEPS_PX.iter().zip(&REFINE_HALF_WIDTHS_PX) {
        (offset, peak) = correlation.best_near(offset, step, half_width);
    }
    (offset, peak / correlation.self_peak())
}

/// The field times the Hann window `sin²(π(i + ½ − x0)/(x1 − x0))` per axis over its
/// rectangle, zero outside it.
fn windowed((values, (w, h), [[x0, x1], [y0, y1]]): Windowed<'_>) -> Vec<f64> {
    let hann = |i: usize, low: f64, high: f64| {
        let t = (i as f64 + 0.5 - low) / (high - low);
        if (0.0..=1.0).contains(&t) {
            (std::f64::consts::PI * t).sin().powi(2)
        } else {
            0.0
        }
    };
    let columns: Vec<f64> = (0..w).map(|c| hann(c, x0, x1)).collect();
    let mut out = vec![0.0; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(r, row)| {
        let wr = hann(r, y0, y1);
        for ((o, &z), &wc) in row
            .iter_mut()
            .zip(&values[r * w..(r + 1) * w])
            .zip(&columns)
        {
            *o = z * wr * wc;
        }
    });
    out
}

/// The Gaussian weight of frequency bin `(kx, ky)` of a `pw × ph` transform, 0 on the Nyquist
/// row and column.
fn weight(kx: usize, ky: usize, (pw, ph): (usize, usize)) -> f64 {
    if (pw.is_multiple_of(2) && kx == pw / 2) || (ph.is_multiple_of(2) && ky == ph / 2) {
        return 0.0;
    }
    let fx = kx as f64 / pw as f64;
    let fy = signed_frequency_index(ky, ph) / ph as f64;
    let s = WEIGHT_SIGMA_CYCLES_PER_PX;
    (-(fx * fx + fy * fy) / (2.0 * s * s)).exp()
}

/// `weight · F_B·conj(F_A)/|F_B·conj(F_A)|` on the half plane (column-major, as
/// [`RealFft2d`]).
fn weighted_phase_spectrum(
    fa: &[Complex<f64>],
    fb: &[Complex<f64>],
    padded: (usize, usize),
) -> Vec<Complex<f64>> {
    let ph = padded.1;
    let cross: Vec<Complex<f64>> = fa.par_iter().zip(fb).map(|(a, b)| b * a.conj()).collect();
    let largest = cross.iter().map(|c| c.norm()).fold(0.0, f64::max);
    let floor = SPECTRUM_FLOOR * largest;
    cross
        .into_par_iter()
        .enumerate()
        .map(|(i, c)| {
            let norm = c.norm();
            if norm <= floor {
                Complex::default()
            } else {
                c / norm * weight(i / ph, i % ph, padded)
            }
        })
        .collect()
}

/// Evaluates the inverse DFT of a half-plane spectrum at arbitrary (sub-pixel) offsets: the
/// matrix-multiply DFT of Guizar-Sicairos et al.
struct Upsampler<'a> {
    spectrum: &'a [Complex<f64>],
    padded: (usize, usize),
}

impl<'a> Upsampler<'a> {
    fn new(spectrum: &'a [Complex<f64>], padded: (usize, usize)) -> Upsampler<'a> {
        Upsampler { spectrum, padded }
    }

    /// The weight of column `kx` in the real inverse of a half-plane spectrum (the columns
    /// above `pw/2` are the conjugates of those below).
    fn column_weight(&self, kx: usize) -> f64 {
        let pw = self.padded.0;
        if kx == 0 || (pw.is_multiple_of(2) && kx == pw / 2) {
            1.0
        } else {
            2.0
        }
    }

    /// The correlation at index offsets `us` (columns) × `vs` (rows), row-major by `vs`.
    fn evaluate(&self, us: &[f64], vs: &[f64]) -> Vec<f64> {
        let (pw, ph) = self.padded;
        let half = pw / 2 + 1;
        let tau = std::f64::consts::TAU;
        // T[kx][j] = Σ_ky R(kx, ky)·e^{i2π·ky·v_j/ph}.
        let row_phase: Vec<Complex<f64>> = (0..ph)
            .flat_map(|ky| {
                let k = signed_frequency_index(ky, ph);
                vs.iter()
                    .map(move |v| Complex::from_polar(1.0, tau * k * v / ph as f64))
            })
            .collect();
        let partial: Vec<Vec<Complex<f64>>> = (0..half)
            .into_par_iter()
            .map(|kx| {
                let column = &self.spectrum[kx * ph..(kx + 1) * ph];
                let mut sums = vec![Complex::default(); vs.len()];
                for (ky, r) in column.iter().enumerate() {
                    if *r == Complex::default() {
                        continue;
                    }
                    let phases = &row_phase[ky * vs.len()..(ky + 1) * vs.len()];
                    for (s, p) in sums.iter_mut().zip(phases) {
                        *s += r * p;
                    }
                }
                sums
            })
            .collect();
        let scale = 1.0 / (pw * ph) as f64;
        vs.par_iter()
            .enumerate()
            .flat_map_iter(|(j, _)| {
                let partial = &partial;
                us.iter().map(move |u| {
                    let mut total = 0.0;
                    for (kx, sums) in partial.iter().enumerate() {
                        let phase = Complex::from_polar(1.0, tau * kx as f64 * u / pw as f64);
                        total += self.column_weight(kx) * (sums[j] * phase).re;
                    }
                    total * scale
                })
            })
            .collect::<Vec<f64>>()
    }

    /// The best point of a grid of `step` over ±`half_width` around `centre`, and its value.
    fn best_near(&self, centre: [f64; 2], step: f64, half_width: f64) -> ([f64; 2], f64) {
        let n = (half_width / step).round() as i64;
        let axis = |c: f64| -> Vec<f64> { (-n..=n).map(|i| c + i as f64 * step).collect() };
        let (us, vs) = (axis(centre[0]), axis(centre[1]));
        let values = self.evaluate(&us, &vs);
        let (best, &value) = values
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.total_cmp(y.1))
            .expect("a non-empty grid");
        ([us[best % us.len()], vs[best / us.len()]], value)
    }

    /// The peak a field would have with itself: the sum of the weights of the frequencies kept
    /// (every kept bin of the whitened spectrum has magnitude equal to its weight).
    fn self_peak(&self) -> f64 {
        let (pw, ph) = self.padded;
        let total: f64 = (0..pw / 2 + 1)
            .map(|kx| {
                let column = &self.spectrum[kx * ph..(kx + 1) * ph];
                self.column_weight(kx) * column.iter().map(|r| r.norm()).sum::<f64>()
            })
            .sum();
        total / (pw * ph) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;

    /// A smooth, non-periodic, non-symmetric field of `(x, y)` in pixels: a sum of Gaussian
    /// bumps of random sizes and signs at fixed pseudo-random places, plus an oblique ramp and a
    /// chirp, so no shift or mirror maps it onto itself.
    pub(super) fn bumpy(x: f64, y: f64) -> f64 {
        let mut z = 0.0004 * x - 0.0007 * y + 0.002 * (0.013 * x * x / 40.0 + 0.05 * y).sin();
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..160 {
            let (cx, cy) = (next() * 220.0 - 30.0, next() * 170.0 - 30.0);
            let sigma = 1.5 + 6.0 * next();
            let amplitude = (next() - 0.4) * 0.01;
            let (dx, dy) = (x - cx, y - cy);
            z += amplitude
                * (-(dx * dx + 0.6 * dy * dy + 0.3 * dx * dy) / (2.0 * sigma * sigma)).exp();
        }
        z
    }

    /// The field `bumpy` sampled on a `w × h` grid, the surface moved by `d` (pixels, x right,
    /// y up): B(p + d) = A(p), so B's value at frame position q is A's at q − d.
    pub(super) fn field(w: usize, h: usize, d: [f64; 2]) -> HeightField {
        HeightField::square(
            Grid::from_fn(w, h, |c, r| {
                // Frame position in pixels (y up) of the pixel centre.
                let x = c as f64 + 0.5 - w as f64 / 2.0;
                let y = h as f64 / 2.0 - r as f64 - 0.5;
                bumpy(x - d[0] + 100.0, -(y - d[1]) + 60.0) as f32
            }),
            0.015,
        )
    }

    #[test]
    fn a_non_integer_shift_of_a_non_periodic_field_is_recovered_to_a_twentieth_of_a_pixel() {
        let a = field(160, 120, [0.0, 0.0]);
        for d in [[3.37, -1.81], [-7.5, 4.25], [0.0, 0.0], [12.9, 9.1]] {
            let b = field(160, 120, d);
            let found = register(&a, &b).unwrap();
            let error = [
                (found.shift_px[0] - d[0]).abs(),
                (found.shift_px[1] - d[1]).abs(),
            ];
            println!(
                "shift {d:?}: error {error:.4?} px, peak {:.3}",
                found.peak_correlation
            );
            assert!(
                error[0] < SHIFT_TOLERANCE_PX && error[1] < SHIFT_TOLERANCE_PX,
                "shift {d:?}: found {:?}",
                found.shift_px
            );
            let mm = found.shift_mm();
            assert!((mm[0] - found.shift_px[0] * 0.015).abs() < 1e-12);
            assert!(found.peak_correlation > 0.5, "{found:?}");
        }
    }

    #[test]
    fn fields_of_different_sizes_register_in_the_frame_of_their_centres() {
        // B is a larger crop (its centre elsewhere on the surface is accounted for by the frame).
        let a = field(150, 110, [0.0, 0.0]);
        let b = field(176, 128, [2.6, -3.3]);
        let found = register(&a, &b).unwrap();
        assert!(
            (found.shift_px[0] - 2.6).abs() < SHIFT_TOLERANCE_PX
                && (found.shift_px[1] + 3.3).abs() < SHIFT_TOLERANCE_PX,
            "{found:?}"
        );
    }

    #[test]
    fn unrelated_fields_correlate_weakly() {
        let a = field(128, 96, [0.0, 0.0]);
        let mut b = field(128, 96, [0.0, 0.0]);
        // The same statistics, another place: turned half a turn and moved far.
        b.heights_mm = Grid::from_fn(128, 96, |c, r| {
            bumpy(-(c as f64) + 40.0, r as f64 * 1.3 + 200.0) as f32
        });
        let found = register(&a, &b).unwrap();
        println!("unrelated: peak {:.3}", found.peak_correlation);
        assert!(found.peak_correlation < 0.2, "{found:?}");
    }

    #[test]
    fn different_pixel_sizes_are_refused_naming_both() {
        let a = field(64, 48, [0.0, 0.0]);
        let mut b = a.clone();
        b.pixel_size_mm = 0.02;
        let message = register(&a, &b).unwrap_err().to_string();
        assert!(
            message.contains("0.015 mm") && message.contains("0.02 mm"),
            "{message}"
        );
        let tiny = field(12, 48, [0.0, 0.0]);
        let message = register(&a, &tiny).unwrap_err().to_string();
        assert!(message.contains("12×48"), "{message}");
    }
}
