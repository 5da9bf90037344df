//! Spatial parameters of ISO 25178-2:2021 §4.2 from the areal autocorrelation function (ACF)
//! and the angular spectrum.
//!
//! **ACF.** `f_ACF(tx, ty) = Σ z(x, y)·z(x + tx, y + ty) / N(tx, ty)` of the mean-removed heights,
//! over every lag of the field, `N` the number of overlapping pixel pairs (the unbiased linear
//! estimator, as surfalize computes it): a zero-padded FFT (to smooth lengths ≥ 2W − 1 and
//! 2H − 1), so the field never wraps around onto itself, then division by `N`; only the lags
//! `ty ≥ 0` are transformed back, `f_ACF(−tx, −ty) = f_ACF(tx, ty)` giving the rest. The FFTs
//! run in f32 (the heights are mean-removed and scaled by their RMS first, so nothing under- or
//! overflows): the error is within [`F32_ACF_RELATIVE_ERROR`]` · f_ACF(0) · WH / N(tx, ty)` —
//! largest only at the longest lags where few pairs overlap, far below what moves the threshold
//! crossings (Sal and Str change by ~1e-8 relative at 5 MP) — and the f32 pass is about twice as
//! fast at 5 MP, where the padded transform is the analysis' largest.
//!
//! **Sal, Str** (threshold `s` = [`ACF_THRESHOLD`], ISO 25178-3): the central lobe is the
//! 4-connected region around zero lag where `f_ACF > s·f_ACF(0)`; its edge, the pixels just
//! outside it. Along the ray from zero lag to each edge pixel (of length `|(tx·Δx, ty·Δy)|`,
//! each lag scaled by its axis' spacing) the decay length is where the ACF
//! — bicubic between lags — last rises above the threshold on the way back from that pixel,
//! linear between samples ¼ lag apart. `Sal` is the shortest decay length, `Str` the shortest over
//! the longest. When the lobe reaches the border of the lag domain the ACF does not decay within
//! the field in some direction: the longest length is then unknown and `Str` undefined (a
//! reason is given); `Sal` stays defined unless no edge exists at all. Gwyddion restricts the
//! lags and interpolates otherwise, so its Sal/Str differ (7.52 µm against 7.06 µm on the
//! sine-grating fixture).
//!
//! **Std** (ISO 25178-2 §4.2.3): the angle of the maximum of the angular amplitude spectrum
//! ([`super::spectrum::AngularSpectrum`], bins normalised by their sample counts), measured
//! counter-clockwise from +x with y up, in 0..180°. A single periodogram's bins scatter by
//! ~10 % (each holds ~100 samples of an exponential-like distribution), enough to move the
//! maximum of a broad lobe by several degrees, so the maximum is taken after circular Gaussian
//! smoothing of σ = [`STD_SMOOTHING_DEG`]; lays more than ~2σ apart stay separate. Std is the
//! direction of the spectrum's maximum — perpendicular to the lay, the direction along which the
//! texture is correlated (grooves running along y give Std = 0°).

use rayon::prelude::*;

use super::spectrum::AngularSpectrum;
use crate::transform::{smooth_length, RealFft2d};

/// The ACF threshold `s` of Sal and Str (ISO 25178-3 default).
pub const ACF_THRESHOLD: f64 = 0.2;

/// Bound on the f32 ACF's error, relative to `f_ACF(0)` and scaled by `WH / N(tx, ty)` (module
/// doc): ~17 f32 ulps, what the padded transforms' rounding stays within.
pub const F32_ACF_RELATIVE_ERROR: f64 = 1e-6;

/// Circular smoothing of the angular spectrum before its maximum is taken for Std, degrees.
pub const STD_SMOOTHING_DEG: f64 = 5.0;

/// Steps along each ray, in lags.
const RAY_STEP_LAGS: f64 = 0.25;

/// Why a spatial parameter has no value.
pub const STR_UNDEFINED: &str =
    "the autocorrelation does not decay below s = 0.2 within the field \
     in at least one direction (the lobe reaches the border of the lag domain), so the slowest \
     decay is not measured";
/// Why Sal is undefined when the autocorrelation does not decay to s within the field.
pub const SAL_UNDEFINED: &str =
    "the autocorrelation stays above s = 0.2 over every lag: the field is shorter than the correlation length";

#[derive(Debug, Clone, PartialEq)]
/// The spatial parameters of ISO 25178-2 (autocorrelation threshold s = 0.2).
pub struct SpatialParameters {
    /// Autocorrelation length, mm (`Err`: why it is undefined).
    pub sal_mm: Result<f64, &'static str>,
    /// Texture aspect ratio (`Err`: why it is undefined).
    pub str_ratio: Result<f64, &'static str>,
    /// Texture direction, degrees in 0..180.
    pub std_deg: f64,
}

/// The unbiased linear ACF of a row-major field, evaluated lazily by lag.
pub struct Autocorrelation {
    width: usize,
    height: usize,
    padded_width: usize,
    /// Circular correlation of the zero-padded field scaled by `1/scale²`, the rows of lags
    /// `dy = 0 .. height` (`height × padded_width`; negative `dy` by symmetry).
    raw: Vec<f32>,
    /// The RMS the heights were divided by before the f32 transforms.
    scale: f64,
}

impl Autocorrelation {
    /// The ACF of `z` (mean removed here).
    pub fn new(z: &[f64], (width, height): (usize, usize)) -> Autocorrelation {
        let mean = super::mean(z);
        let rms =
            (crate::stats::in_blocks(z, |b| b.iter().map(|v| (v - mean).powi(2)).sum::<f64>())
                .iter()
                .sum::<f64>()
                / z.len().max(1) as f64)
                .sqrt();
        // A flat field (RMS 0) has a zero ACF at any scale.
        let scale = if rms > 0.0 { rms } else { 1.0 };
        let centred: Vec<f32> = z.par_iter().map(|v| ((v - mean) / scale) as f32).collect();
        let padded = (smooth_length(2 * width - 1), smooth_length(2 * height - 1));
        let fft = RealFft2d::<f32>::new((width, height), padded);
        let spectrum = fft.forward(&centred);
        drop(centred);
        Autocorrelation {
            width,
            height,
            padded_width: padded.0,
            raw: fft.autocorrelation_rows(spectrum, height),
            scale,
        }
    }

    /// `f_ACF` at lag `(dx, dy)` pixels (columns, rows), |dx| < width, |dy| < height.
    pub fn at(&self, dx: i64, dy: i64) -> f64 {
        let (dx, dy) = if dy < 0 { (-dx, -dy) } else { (dx, dy) };
        let col = dx.rem_euclid(self.padded_width as i64) as usize;
        let row = dy as usize;
        let pairs =
            (self.width - dx.unsigned_abs() as usize) * (self.height - dy.unsigned_abs() as usize);
        self.raw[row * self.padded_width + col] as f64 * self.scale * self.scale / pairs as f64
    }

    /// Bicubic between lags (Keys' cubic convolution, a = −½: exact for quadratics, so the
    /// rounded top of the lobe is not flattened as by bilinear interpolation).
    fn interpolated(&self, dx: f64, dy: f64) -> f64 {
        let (x0, y0) = (dx.floor(), dy.floor());
        let (wx, wy) = (keys_weights(dx - x0), keys_weights(dy - y0));
        let (x0, y0) = (x0 as i64, y0 as i64);
        let max = (self.width as i64 - 1, self.height as i64 - 1);
        let at = |x: i64, y: i64| self.at(x.clamp(-max.0, max.0), y.clamp(-max.1, max.1));
        (0..4)
            .map(|j| {
                wy[j]
                    * (0..4)
                        .map(|i| wx[i] * at(x0 - 1 + i as i64, y0 - 1 + j as i64))
                        .sum::<f64>()
            })
            .sum()
    }

    /// `(shortest, longest, lobe reaches the border)` decay lengths (module doc) with a lag of
    /// one column `spacing.0` long and one of one row `spacing.1` (pass `(1, 1)` for lengths in
    /// lags), or `None` without any edge.
    pub fn decay_lengths(&self, s: f64, spacing: (f64, f64)) -> Option<(f64, f64, bool)> {
        let (lw, lh) = (2 * self.width - 1, 2 * self.height - 1);
        let (cx, cy) = (self.width as i64 - 1, self.height as i64 - 1);
        let threshold = s * self.at(0, 0);
        let value = |i: usize| self.at(i as i64 % lw as i64 - cx, i as i64 / lw as i64 - cy);
        // 0: unvisited, 1: in the lobe, 2: edge.
        let mut state = vec![0u8; lw * lh];
        let mut stack = vec![cy as usize * lw + cx as usize];
        state[stack[0]] = 1;
        let mut edges = Vec::new();
        let mut touches_border = false;
        while let Some(i) = stack.pop() {
            let (c, r) = (i % lw, i / lw);
            touches_border |= c == 0 || r == 0 || c == lw - 1 || r == lh - 1;
            let neighbours = [
                (c > 0).then(|| i - 1),
                (c + 1 < lw).then(|| i + 1),
                (r > 0).then(|| i - lw),
                (r + 1 < lh).then(|| i + lw),
            ];
            for n in neighbours.into_iter().flatten() {
                if state[n] == 0 {
                    if value(n) > threshold {
                        state[n] = 1;
                        stack.push(n);
                    } else {
                        state[n] = 2;
                        edges.push(n);
                    }
                }
            }
        }
        if edges.is_empty() {
            return None;
        }
        let lengths: Vec<f64> = edges
            .par_iter()
            .map(|&i| {
                let (ex, ey) = ((i % lw) as f64 - cx as f64, (i / lw) as f64 - cy as f64);
                let distance = ex.hypot(ey);
                let length = (ex * spacing.0).hypot(ey * spacing.1);
                let steps = (distance / RAY_STEP_LAGS).ceil().max(1.0) as usize;
                let at = |k: usize| {
                    let t = k as f64 / steps as f64;
                    self.interpolated(t * ex, t * ey)
                };
                let (mut k, mut below) = (steps, at(steps));
                while k > 0 {
                    let above = at(k - 1);
                    if above >= threshold {
                        let fraction = (above - threshold) / (above - below);
                        return (k as f64 - 1.0 + fraction) / steps as f64 * length;
                    }
                    (k, below) = (k - 1, above);
                }
                0.0
            })
            .collect();
        let shortest = lengths.iter().copied().fold(f64::INFINITY, f64::min);
        let longest = lengths.iter().copied().fold(0.0, f64::max);
        Some((shortest, longest, touches_border))
    }
}

/// Weights of samples −1, 0, 1, 2 at fraction `t` of Keys' cubic convolution (a = −½).
pub(crate) fn keys_weights(t: f64) -> [f64; 4] {
    let (t2, t3) = (t * t, t * t * t);
    [
        -0.5 * t3 + t2 - 0.5 * t,
        1.5 * t3 - 2.5 * t2 + 1.0,
        -1.5 * t3 + 2.0 * t2 + 0.5 * t,
        0.5 * t3 - 0.5 * t2,
    ]
}

/// Sal, Str and Std of `z` (mm) on pixels of `spacing_mm` = `(Δx, Δy)`, with the angular
/// spectrum.
pub fn spatial_parameters(
    acf: &Autocorrelation,
    angular: &AngularSpectrum,
    spacing_mm: (f64, f64),
) -> SpatialParameters {
    let (sal_mm, str_ratio) = match acf.decay_lengths(ACF_THRESHOLD, spacing_mm) {
        None => (Err(SAL_UNDEFINED), Err(SAL_UNDEFINED)),
        Some((shortest, _, true)) => (Ok(shortest), Err(STR_UNDEFINED)),
        Some((shortest, longest, false)) => (Ok(shortest), Ok(shortest / longest)),
    };
    SpatialParameters {
        sal_mm,
        str_ratio,
        std_deg: angular.direction_of_maximum_deg(STD_SMOOTHING_DEG),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive_acf(z: &[f64], w: usize, h: usize, dx: i64, dy: i64) -> f64 {
        let mean = z.iter().sum::<f64>() / z.len() as f64;
        let (mut sum, mut n) = (0.0, 0);
        for r in 0..h as i64 {
            for c in 0..w as i64 {
                let (r2, c2) = (r + dy, c + dx);
                if (0..h as i64).contains(&r2) && (0..w as i64).contains(&c2) {
                    sum += (z[(r * w as i64 + c) as usize] - mean)
                        * (z[(r2 * w as i64 + c2) as usize] - mean);
                    n += 1;
                }
            }
        }
        sum / n as f64
    }

    #[test]
    fn fft_autocorrelation_matches_the_definition_at_every_lag_of_a_non_square_field() {
        // Padded to 25 × 14 and 24 × 15: odd and even lengths along both axes.
        for (w, h) in [(13, 7), (12, 8)] {
            let z: Vec<f64> = (0..w * h)
                .map(|i| ((i * 37 % 11) as f64).sin() + 0.1 * i as f64)
                .collect();
            let acf = Autocorrelation::new(&z, (w, h));
            let at_zero = naive_acf(&z, w, h, 0, 0);
            for dy in -(h as i64 - 1)..h as i64 {
                for dx in -(w as i64 - 1)..w as i64 {
                    let (fast, slow) = (acf.at(dx, dy), naive_acf(&z, w, h, dx, dy));
                    // The f32 bound of the module doc: 1e-6 of f_ACF(0), times N over the pairs.
                    let pairs = (w - dx.unsigned_abs() as usize) * (h - dy.unsigned_abs() as usize);
                    let bound = F32_ACF_RELATIVE_ERROR * at_zero * (w * h) as f64 / pairs as f64;
                    assert!(
                        (fast - slow).abs() <= bound,
                        "{w}×{h} ({dx},{dy}): {fast} vs {slow}, bound {bound}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_cosine_decays_to_the_threshold_at_the_arccos_of_s_and_never_along_its_crests() {
        // z = cos(2πx/λ): ACF ∝ cos(2π tx/λ), 0.2 at tx = λ·acos(0.2)/2π; constant along y.
        let (w, h, lambda) = (300, 120, 37.0);
        let z: Vec<f64> = (0..w * h)
            .map(|i| (std::f64::consts::TAU * (i % w) as f64 / lambda).cos())
            .collect();
        let acf = Autocorrelation::new(&z, (w, h));
        let (shortest, _, touches) = acf.decay_lengths(ACF_THRESHOLD, (1.0, 1.0)).unwrap();
        let expected = lambda * ACF_THRESHOLD.acos() / std::f64::consts::TAU;
        assert!(
            (shortest - expected).abs() < 0.1,
            "{shortest} vs {expected}"
        );
        assert!(touches, "the lobe runs along the crests to the border");
    }
}
