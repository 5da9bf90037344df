//! Spectra of the scale-limited surface: the 2D power spectral density (PSD) after the
//! periodic + smooth decomposition, its radial and angular averages, the dominant period and
//! direction, the PSD slope and Hurst exponent, and the thesis' 2D FFT magnitude.
//!
//! **Periodic + smooth decomposition** ([`crate::periodic`], Moisan 2011): a field that does not
//! tile has jumps across opposite borders, which the DFT sees as edges — a bright cross along the
//! frequency axes; the PSD is that of the periodic component, `p̂ = û − ŝ`, at the cost of the
//! one 2D FFT of `u`.
//!
//! **Normalisation.** `PSD(f) = g·|p̂(k)|²·Δx·Δy/(W·H)` in mm⁴ (mm² of height per mm⁻² of
//! frequency) at `f = (kx/(W·Δx), −ky/(H·Δy))` (y up; Δx, Δy the spacings of the columns and
//! of the rows, equal for square pixels). Like a window, the decomposition changes
//! the field near its border — `p` holds 94 % of the variance of a 500 × 340 px wave that does
//! not tile, 103 % of a 640 × 480 px twill — so, as window corrections do, the gain
//! `g = Σ|û|² / Σ|p̂|²` restores it: `Σ PSD·Δf_x·Δf_y = mean u²`, the PSD integrates to Sq² of
//! the analysed surface. `g` changes no shape: periods, directions and slopes are those of `p`.
//!
//! **Radial PSD**: the 2D PSD averaged over annuli `|f|` in [`RADIAL_BINS_PER_DECADE`] log-spaced
//! bins per decade from the lowest non-zero frequency to the smaller Nyquist frequency
//! `1/(2·max(Δx, Δy))`, each
//! bin the mean of its samples (normalised by the sample count, which grows with |f|); empty
//! bins are dropped. **PSD slope**: the least-squares line of `log PSD` against `log |f|` over
//! the bins in the fitted band `[FIT_LOW_CYCLES / L, f_Nyquist / FIT_HIGH_NYQUIST_FRACTION]`, `L`
//! the field's shorter side — above its few longest waves and below the pixel-scale roll-off.
//! For a self-affine surface `PSD ∝ |f|^(−2(1+H))`, so the Hurst exponent is `H = −slope/2 − 1`
//! (meaningful for 0 < H < 1).
//!
//! **Angular spectrum**: the mean amplitude `|p̂|` of the samples in each [`ANGLE_STEP_DEG`] bin
//! of direction (bins centred on multiples of the step, folded into 0..180°, angle
//! counter-clockwise from +x with y up), over the disc inside both Nyquist frequencies — so
//! every direction sees the same radii and the square's corners do not favour the diagonals —
//! excluding zero frequency.
//!
//! **Profile PSD along a direction** `u = (cos θ, sin θ)`: the one-sided 1D PSD of the height
//! profiles running along `u`, in mm³ (mm² of height per mm⁻¹). By the projection-slice theorem
//! the 1D spectrum of profiles along `u` is the 2D PSD integrated across `u`: each 2D sample
//! goes to the bin of its projection `|f·u|`, bins of width `δ = 1/(W·Δx|cos θ| + H·Δy|sin θ|)`
//! (one cycle over the field's extent along `u`: `1/(W·Δx)` along x, exactly the DFT's step)
//! centred on multiples of δ, and a bin's PSD is its variance `Σ PSD·Δf_x·Δf_y` over δ. So
//! `Σ P·δ` plus the variance at zero frequency along `u` (texture that varies only across the
//! profiles) is the 2D PSD's integral, Sq².
//!
//! **Dominant period and direction**: the PSD maximum over non-zero frequencies, refined by a
//! parabola through the log PSD at the neighbouring bins along each axis (sub-bin accuracy for a
//! peak between bins); the period is `1/|f|`, the direction that of `f`. The lay (the direction
//! along which the texture is correlated: grooves, yarns) is perpendicular to it.

use rayon::prelude::*;
use realfft::num_complex::Complex;
use serde_json::{json, Value};

use crate::grid::Grid;
use crate::periodic::smooth_component_spectrum;
use crate::rounding::round;
use crate::transform::{signed_frequency_index, RealFft2d};

/// Log-spaced bins per decade of the radial PSD.
pub const RADIAL_BINS_PER_DECADE: usize = 20;
/// Width of the angular spectrum's bins, degrees.
pub const ANGLE_STEP_DEG: f64 = 0.5;
/// The fitted band starts at this many cycles per field (shorter side).
pub const FIT_LOW_CYCLES: f64 = 4.0;
/// The fitted band ends at the Nyquist frequency divided by this.
pub const FIT_HIGH_NYQUIST_FRACTION: f64 = 4.0;

/// The half-plane spectra of a field: the raw FFT and that of its periodic component.
#[derive(Clone, PartialEq)]
pub struct Spectra {
    width: usize,
    height: usize,
    /// `(Δx, Δy)`: the spacing of the columns and of the rows, mm.
    spacing_mm: (f64, f64),
    /// Column-major half plane (see [`RealFft2d`]) of the mean-removed field.
    raw: Vec<Complex<f64>>,
    /// The same for the periodic component.
    periodic: Vec<Complex<f64>>,
    /// `g` of the module doc.
    variance_gain: f64,
}

impl std::fmt::Debug for Spectra {
    /// The size and gain, not the millions of coefficients.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Spectra")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("spacing_mm", &self.spacing_mm)
            .field("variance_gain", &self.variance_gain)
            .finish_non_exhaustive()
    }
}

/// The radially averaged PSD.
#[derive(Debug, Clone, PartialEq)]
pub struct RadialPsd {
    /// Geometric centre of each bin, mm⁻¹.
    pub frequency_per_mm: Vec<f64>,
    /// Mean 2D PSD in the bin, mm⁴.
    pub psd_mm4: Vec<f64>,
    /// Full-plane samples in the bin.
    pub samples: Vec<usize>,
}

/// Mean spectral amplitude per direction.
#[derive(Debug, Clone, PartialEq)]
pub struct AngularSpectrum {
    /// Bin centres, degrees: 0, step, 2·step, … < 180.
    pub angle_deg: Vec<f64>,
    /// Mean |p̂| of the bin's samples (mm, unnormalised DFT amplitude).
    pub amplitude: Vec<f64>,
    /// Number of FFT samples in each bin.
    pub samples: Vec<usize>,
}

/// The one-sided PSD of the profiles along one direction (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct ProfilePsd {
    /// The profiles' direction, degrees counter-clockwise from +x (y up).
    pub direction_deg: f64,
    /// Bin width δ, mm⁻¹.
    pub frequency_step_per_mm: f64,
    /// Bin centres δ, 2δ, …, mm⁻¹ (zero frequency is [`ProfilePsd::zero_frequency_variance_mm2`]).
    pub frequency_per_mm: Vec<f64>,
    /// One-sided PSD at those frequencies, mm³.
    pub psd_mm3: Vec<f64>,
    /// Variance at zero frequency along the direction, mm²: texture across the profiles only.
    pub zero_frequency_variance_mm2: f64,
}

/// What the spectrum says about the texture.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectrumSummary {
    /// Wavelength of the strongest spectral peak, mm.
    pub dominant_period_mm: f64,
    /// Direction of the dominant wave vector, degrees in 0..180 (y up).
    pub dominant_direction_deg: f64,
    /// The lay: perpendicular to the dominant wave vector, degrees in 0..180.
    pub lay_direction_deg: f64,
    /// Slope of log PSD against log |f| over the fitted band (`None`: fewer than 3 bins in it).
    pub psd_slope: Option<f64>,
    /// Hurst exponent from the PSD slope (`None` with it).
    pub hurst_exponent: Option<f64>,
    /// The fitted power law's PSD at 1 mm⁻¹, mm⁴: `PSD(f) ≈ prefactor · (f / 1 mm⁻¹)^slope` over
    /// the band (`None` with the slope).
    pub psd_prefactor_mm4: Option<f64>,
    /// The fitted band, mm⁻¹.
    pub fit_band_per_mm: (f64, f64),
    /// `Σ PSD·Δf²`, mm²: the analysed surface's mean square height.
    pub psd_integral_mm2: f64,
    /// Share of the variance in the periodic component before the gain (module doc).
    pub periodic_variance_fraction: f64,
}

impl Spectra {
    /// The spectra of `z` (mm; the mean is removed here) on pixels of `spacing_mm` = `(Δx, Δy)`
    /// (columns, rows): bin `(kx, ky)` is at `(kx / (W·Δx), ky / (H·Δy))`.
    pub fn new(z: &[f64], (width, height): (usize, usize), spacing_mm: (f64, f64)) -> Spectra {
        let mean = super::mean(z);
        let centred: Vec<f64> = z.par_iter().map(|v| v - mean).collect();
        let fft = RealFft2d::new((width, height), (width, height));
        let raw = fft.forward(&centred);
        let smooth = smooth_component_spectrum(&centred, width, height);
        let periodic: Vec<Complex<f64>> = raw.par_iter().zip(&smooth).map(|(u, s)| u - s).collect();
        let mut spectra = Spectra {
            width,
            height,
            spacing_mm,
            raw,
            periodic,
            variance_gain: 1.0,
        };
        let energy = |spectrum: &[Complex<f64>]| {
            (0..spectra.columns())
                .into_par_iter()
                .map(|kx| {
                    let column = &spectrum[kx * height..(kx + 1) * height];
                    column.iter().map(|v| v.norm_sqr()).sum::<f64>()
                        * spectra.column_weight(kx) as f64
                })
                .collect::<Vec<_>>()
                .iter()
                .sum::<f64>()
        };
        let periodic_energy = energy(&spectra.periodic);
        if periodic_energy > 0.0 {
            spectra.variance_gain = energy(&spectra.raw) / periodic_energy;
        }
        spectra
    }

    fn columns(&self) -> usize {
        self.width / 2 + 1
    }

    /// Full-plane samples a half-plane column stands for (its mirror column is not stored).
    fn column_weight(&self, kx: usize) -> usize {
        if kx == 0 || 2 * kx == self.width {
            1
        } else {
            2
        }
    }

    /// `(fx, fy)` in mm⁻¹ of bin `(kx, ky)`, y up.
    fn frequency(&self, kx: usize, ky: usize) -> (f64, f64) {
        let (dx, dy) = self.spacing_mm;
        (
            kx as f64 / (self.width as f64 * dx),
            -signed_frequency_index(ky, self.height) / (self.height as f64 * dy),
        )
    }

    fn psd_scale(&self) -> f64 {
        self.variance_gain * self.spacing_mm.0 * self.spacing_mm.1
            / (self.width * self.height) as f64
    }

    /// 2D PSD at half-plane bin `(kx, ky)`, mm⁴.
    fn psd(&self, kx: usize, ky: usize) -> f64 {
        self.periodic[kx * self.height + ky].norm_sqr() * self.psd_scale()
    }

    fn frequency_step_squared(&self) -> f64 {
        1.0 / ((self.width * self.height) as f64 * self.spacing_mm.0 * self.spacing_mm.1)
    }

    /// Every half-plane bin with its frequency and full-plane weight, in parallel.
    fn bins(&self) -> impl ParallelIterator<Item = (usize, usize, (f64, f64), usize)> + '_ {
        (0..self.columns())
            .into_par_iter()
            .flat_map_iter(move |kx| {
                (0..self.height)
                    .map(move |ky| (kx, ky, self.frequency(kx, ky), self.column_weight(kx)))
            })
    }

    /// Per bin of `bin_of(|f|, (fx, fy))` (`None`: left out), the weighted sum of `value` and
    /// the full-plane sample count; per column in parallel, summed in column order, so the same
    /// on any number of threads. `column_bins(kx)` gives column kx's `bin_of`, which may keep
    /// state along the column's rows (see [`walk_to_bin`]).
    fn binned<B: FnMut(f64, (f64, f64)) -> Option<usize>>(
        &self,
        bins: usize,
        column_bins: impl Fn(usize) -> B + Sync,
        value: impl Fn(usize, usize) -> f64 + Sync,
    ) -> (Vec<f64>, Vec<usize>) {
        // The row frequencies, once (the divisions were a good part of the binning's time).
        let row_frequency: Vec<f64> = (0..self.height).map(|ky| self.frequency(0, ky).1).collect();
        let columns: Vec<(Vec<f64>, Vec<usize>)> = (0..self.columns())
            .into_par_iter()
            .map(|kx| {
                let (mut sums, mut samples) = (vec![0.0; bins], vec![0usize; bins]);
                let weight = self.column_weight(kx);
                let fx = self.frequency(kx, 0).0;
                let mut bin_of = column_bins(kx);
                for (ky, &fy) in row_frequency.iter().enumerate() {
                    // Not `hypot`: frequencies cannot overflow, and glibc's careful hypot was
                    // 8 % of a 5 MP analysis.
                    if let Some(bin) = bin_of((fx * fx + fy * fy).sqrt(), (fx, fy)) {
                        sums[bin] += value(kx, ky) * weight as f64;
                        samples[bin] += weight;
                    }
                }
                (sums, samples)
            })
            .collect();
        columns.into_iter().fold(
            (vec![0.0; bins], vec![0usize; bins]),
            |(mut a, mut n), (b, m)| {
                a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
                n.iter_mut().zip(m).for_each(|(x, y)| *x += y);
                (a, n)
            },
        )
    }

    /// The radially averaged PSD on log-spaced bins (see the module doc).
    pub fn radial_psd(&self) -> RadialPsd {
        let (lowest, nyquist) = self.frequency_range();
        let binning = &RadialBinning::new(lowest, nyquist);
        let count = binning.count;
        let (sums, samples) = self.binned(
            count,
            |_| {
                let mut hint = 0;
                move |f, _| binning.bin(f, &mut hint)
            },
            |kx, ky| self.psd(kx, ky),
        );
        let per_decade = RADIAL_BINS_PER_DECADE as f64;
        let mut radial = RadialPsd {
            frequency_per_mm: Vec::new(),
            psd_mm4: Vec::new(),
            samples: Vec::new(),
        };
        for (bin, (sum, n)) in sums.into_iter().zip(samples).enumerate() {
            if n > 0 {
                let centre = lowest * 10f64.powf((bin as f64 + 0.5) / per_decade);
                radial.frequency_per_mm.push(centre.min(nyquist));
                radial.psd_mm4.push(sum / n as f64);
                radial.samples.push(n);
            }
        }
        radial
    }

    /// The PSD of the profiles along `direction_deg` (module doc).
    pub fn profile_psd(&self, direction_deg: f64) -> ProfilePsd {
        let (sin, cos) = direction_deg.to_radians().sin_cos();
        let (dx, dy) = self.spacing_mm;
        let extent_mm = self.width as f64 * dx * cos.abs() + self.height as f64 * dy * sin.abs();
        let step = 1.0 / extent_mm;
        // The largest projection, |fx| ≤ 1/(2Δx) and |fy| ≤ 1/(2Δy), in bins (and one to spare).
        let bins = ((cos.abs() * 0.5 / dx + sin.abs() * 0.5 / dy) / step).ceil() as usize + 2;
        let (variance, _) = self.binned(
            bins,
            |_| {
                move |_, (fx, fy)| {
                    Some((round((fx * cos + fy * sin).abs() / step) as usize).min(bins - 1))
                }
            },
            |kx, ky| self.psd(kx, ky),
        );
        let df2 = self.frequency_step_squared();
        let mut profile = ProfilePsd {
            direction_deg,
            frequency_step_per_mm: step,
            frequency_per_mm: Vec::with_capacity(bins - 1),
            psd_mm3: Vec::with_capacity(bins - 1),
            zero_frequency_variance_mm2: variance[0] * df2,
        };
        for (bin, v) in variance.iter().enumerate().skip(1) {
            profile.frequency_per_mm.push(bin as f64 * step);
            profile.psd_mm3.push(v * df2 / step);
        }
        profile
    }

    /// Lowest non-zero frequency and the smaller Nyquist frequency, mm⁻¹.
    fn frequency_range(&self) -> (f64, f64) {
        let (dx, dy) = self.spacing_mm;
        let longest_side = (self.width as f64 * dx).max(self.height as f64 * dy);
        (1.0 / longest_side, 0.5 / dx.max(dy))
    }

    /// The angular spectrum (bins normalised by their sample counts).
    pub fn angular_spectrum(&self) -> AngularSpectrum {
        let binning = &AngularBinning::new(self.frequency_range().1);
        let bins = binning.count;
        let (sums, samples) = self.binned(
            bins,
            |_| {
                let mut hint = 0;
                move |f, (fx, fy)| binning.bin(f, (fx, fy), &mut hint)
            },
            // |c| by norm_sqr().sqrt(), not glibc's careful hypot (no overflow at these magnitudes).
            |kx, ky| self.periodic[kx * self.height + ky].norm_sqr().sqrt(),
        );
        AngularSpectrum {
            angle_deg: (0..bins).map(|b| b as f64 * ANGLE_STEP_DEG).collect(),
            amplitude: sums
                .iter()
                .zip(&samples)
                .map(|(s, &n)| if n > 0 { s / n as f64 } else { 0.0 })
                .collect(),
            samples,
        }
    }

    /// Dominant period, lay direction and PSD slope read from the spectra.
    pub fn summary(&self, radial: &RadialPsd) -> SpectrumSummary {
        let (_, kx, ky) = self
            .bins()
            .filter(|&(kx, ky, _, _)| kx != 0 || ky != 0)
            .map(|(kx, ky, _, _)| (self.psd(kx, ky), kx, ky))
            .reduce(
                || (f64::NEG_INFINITY, 0, 0),
                |a, b| if b.0 > a.0 { b } else { a },
            );
        // Log PSD at a neighbour; the column left of kx = 0 is the conjugate of column 1.
        let log_psd = |kx: i64, ky: i64| {
            let (kx, ky) = if kx < 0 { (-kx, -ky) } else { (kx, ky) };
            let ky = ky.rem_euclid(self.height as i64) as usize;
            let kx = (kx as usize).min(self.columns() - 1);
            self.psd(kx, ky).max(f64::MIN_POSITIVE).ln()
        };
        let vertex = |minus: f64, centre: f64, plus: f64| {
            let curvature = minus - 2.0 * centre + plus;
            if curvature < 0.0 {
                (0.5 * (minus - plus) / curvature).clamp(-0.5, 0.5)
            } else {
                0.0
            }
        };
        let (ix, iy) = (kx as i64, ky as i64);
        let centre = log_psd(ix, iy);
        let kx_refined = kx as f64 + vertex(log_psd(ix - 1, iy), centre, log_psd(ix + 1, iy));
        let ky_refined = signed_frequency_index(ky, self.height)
            + vertex(log_psd(ix, iy - 1), centre, log_psd(ix, iy + 1));
        let (dx, dy) = self.spacing_mm;
        let (fx, fy) = (
            kx_refined / (self.width as f64 * dx),
            -ky_refined / (self.height as f64 * dy),
        );
        let direction = fy.atan2(fx).to_degrees().rem_euclid(180.0);

        let (_, nyquist) = self.frequency_range();
        let shorter_side = (self.width as f64 * dx).min(self.height as f64 * dy);
        let band = (
            FIT_LOW_CYCLES / shorter_side,
            nyquist / FIT_HIGH_NYQUIST_FRACTION,
        );
        let points: Vec<(f64, f64)> = radial
            .frequency_per_mm
            .iter()
            .zip(&radial.psd_mm4)
            .filter(|&(&f, &p)| f >= band.0 && f <= band.1 && p > 0.0)
            .map(|(f, p)| (f.log10(), p.log10()))
            .collect();
        // (slope, intercept) of the least-squares line of log10 PSD against log10 |f|.
        let fit = (points.len() >= 3).then(|| {
            let n = points.len() as f64;
            let (mx, my) = points
                .iter()
                .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
            let (sxy, sxx) = points.iter().fold((0.0, 0.0), |(sxy, sxx), (x, y)| {
                (sxy + (x - mx) * (y - my), sxx + (x - mx).powi(2))
            });
            let slope = sxy / sxx;
            (slope, my - slope * mx)
        });
        let psd_slope = fit.map(|(slope, _)| slope);
        let psd_integral_mm2 = self
            .binned(1, |_| |_, _| Some(0), |kx, ky| self.psd(kx, ky))
            .0[0]
            * self.frequency_step_squared();
        SpectrumSummary {
            dominant_period_mm: 1.0 / fx.hypot(fy),
            dominant_direction_deg: direction,
            lay_direction_deg: (direction + 90.0).rem_euclid(180.0),
            psd_slope,
            hurst_exponent: psd_slope.map(|s| -s / 2.0 - 1.0),
            psd_prefactor_mm4: fit.map(|(_, intercept)| 10f64.powf(intercept)),
            fit_band_per_mm: band,
            psd_integral_mm2,
            periodic_variance_fraction: 1.0 / self.variance_gain,
        }
    }

    /// A full-plane image, zero frequency at the centre, +fx right and +fy up, of `f` of each
    /// bin of the `spectrum` (raw or periodic).
    fn centred_image(
        &self,
        spectrum: &[Complex<f64>],
        f: impl Fn(Complex<f64>) -> f64 + Sync,
    ) -> Grid<f32> {
        let (w, h) = (self.width, self.height);
        let (cx, cy) = (w / 2, h / 2);
        let rows: Vec<Vec<f32>> = (0..h)
            .into_par_iter()
            .map(|row| {
                // Image row `row` shows fy = (cy − row) bins up, i.e. ky = row − cy (row index down).
                let ky_signed = row as i64 - cy as i64;
                (0..w)
                    .map(|col| {
                        let kx_signed = col as i64 - cx as i64;
                        // The left half is the conjugate mirror of the stored right half.
                        let (kx, ky) = if kx_signed >= 0 {
                            (kx_signed, ky_signed)
                        } else {
                            (-kx_signed, -ky_signed)
                        };
                        let ky = ky.rem_euclid(h as i64) as usize;
                        f(spectrum[kx as usize * h + ky]) as f32
                    })
                    .collect()
            })
            .collect();
        Grid::from_vec(w, h, rows.into_iter().flatten().collect()).expect("sized")
    }

    /// The 2D PSD (mm⁴, with the gain) of the periodic component as an image, zero frequency at the centre.
    pub fn psd_image(&self) -> Grid<f32> {
        let scale = self.psd_scale();
        self.centred_image(&self.periodic, |v| v.norm_sqr() * scale)
    }

    /// The thesis' 2D FFT magnitude `|û|` of the mean-removed height (no decomposition), zero
    /// frequency at the centre.
    pub fn fft_magnitude_image(&self) -> Grid<f32> {
        self.centred_image(&self.raw, |v| v.norm())
    }
}

impl RadialPsd {
    /// As written into `analysis.json`.
    pub fn to_json(&self) -> Value {
        json!({
            "frequency_per_mm": self.frequency_per_mm,
            "psd_mm4": self.psd_mm4,
            "samples": self.samples,
        })
    }
}

impl AngularSpectrum {
    /// As written into `analysis.json`.
    pub fn to_json(&self) -> Value {
        json!({
            "angle_deg": self.angle_deg,
            "mean_amplitude": self.amplitude,
            "samples": self.samples,
        })
    }

    /// The angle of the maximum after circular Gaussian smoothing of σ `smoothing_deg`.
    pub fn direction_of_maximum_deg(&self, smoothing_deg: f64) -> f64 {
        let n = self.amplitude.len();
        let sigma_bins = smoothing_deg / ANGLE_STEP_DEG;
        let reach = (4.0 * sigma_bins).ceil() as i64;
        let kernel: Vec<f64> = (-reach..=reach)
            .map(|d| (-0.5 * (d as f64 / sigma_bins).powi(2)).exp())
            .collect();
        let smoothed = |b: usize| {
            kernel
                .iter()
                .zip(-reach..=reach)
                .map(|(k, d)| k * self.amplitude[(b as i64 + d).rem_euclid(n as i64) as usize])
                .sum::<f64>()
        };
        let best = (0..n)
            .map(|b| (smoothed(b), b))
            .fold((f64::NEG_INFINITY, 0), |a, b| if b.0 > a.0 { b } else { a });
        self.angle_deg[best.1]
    }
}

/// A value this close to a bin edge (relative to the value, or absolute below 1) is binned by
/// the exact formula: the walk's comparisons and the formula's `log10`/`atan2` round differently
/// only within ulps of an edge.
const EDGE_MARGIN: f64 = 1e-9;

/// The bin `b` with `edges[b] ≤ v < edges[b + 1]` (`edges` increasing), walked from `hint`:
/// along a column of the spectrum the frequency and the direction change a little from row to
/// row, so the walk takes a step or two where `log10` or `atan2` took tens of nanoseconds.
/// `None` outside the edges or within [`EDGE_MARGIN`] of one, where the caller's exact formula
/// decides.
fn walk_to_bin(edges: &[f64], v: f64, hint: &mut usize) -> Option<usize> {
    let last = edges.len().checked_sub(2)?;
    if !(v >= edges[0] && v < edges[last + 1]) {
        return None;
    }
    let mut b = (*hint).min(last);
    while v < edges[b] {
        b -= 1;
    }
    while v >= edges[b + 1] {
        b += 1;
    }
    *hint = b;
    let margin = EDGE_MARGIN * v.abs().max(1.0);
    (v - edges[b] > margin && edges[b + 1] - v > margin).then_some(b)
}

/// The radial PSD's bins: `⌊log10(f/f_low)·n⌋` for `0 < f ≤ f_Nyquist`, `n` =
/// [`RADIAL_BINS_PER_DECADE`], the last bin holding up to the Nyquist frequency.
struct RadialBinning {
    lowest: f64,
    nyquist: f64,
    count: usize,
    /// `f_low·10^(b/n)`, b = 0..=count.
    edges: Vec<f64>,
}

impl RadialBinning {
    fn new(lowest: f64, nyquist: f64) -> RadialBinning {
        let per_decade = RADIAL_BINS_PER_DECADE as f64;
        let count = ((nyquist / lowest).log10() * per_decade).ceil().max(1.0) as usize;
        let edges = (0..=count)
            .map(|b| lowest * 10f64.powf(b as f64 / per_decade))
            .collect();
        RadialBinning {
            lowest,
            nyquist,
            count,
            edges,
        }
    }

    /// The bin of `f` by the formula.
    fn exact(&self, f: f64) -> Option<usize> {
        let bin_of = |f: f64| ((f / self.lowest).log10() * RADIAL_BINS_PER_DECADE as f64).floor();
        (f > 0.0 && f <= self.nyquist * (1.0 + 1e-12))
            .then(|| (bin_of(f) as usize).min(self.count - 1))
    }

    /// [`RadialBinning::exact`], walked from `hint` away from the edges.
    #[inline]
    fn bin(&self, f: f64, hint: &mut usize) -> Option<usize> {
        if f > self.nyquist {
            return self.exact(f);
        }
        walk_to_bin(&self.edges, f, hint).or_else(|| self.exact(f))
    }
}

/// The angular spectrum's bins: the direction `atan2(fy, fx)` folded into 0..180°, rounded to
/// a multiple of [`ANGLE_STEP_DEG`], over `0 < |f| ≤ disc`.
struct AngularBinning {
    disc: f64,
    count: usize,
    /// `tan` of the bin edges from −90° to 90° (step/2 off the multiples of the step), between
    /// −∞ and ∞: edge `i` bounds the directions of rounded multiple `i − count/2`.
    tangents: Vec<f64>,
}

impl AngularBinning {
    fn new(disc: f64) -> AngularBinning {
        let count = (180.0 / ANGLE_STEP_DEG).round() as usize;
        let half = (count / 2) as f64;
        let tangents = std::iter::once(f64::NEG_INFINITY)
            .chain((0..count).map(|i| {
                ((i as f64 - half + 0.5) * ANGLE_STEP_DEG)
                    .to_radians()
                    .tan()
            }))
            .chain(std::iter::once(f64::INFINITY))
            .collect();
        AngularBinning {
            disc,
            count,
            tangents,
        }
    }

    /// The bin of `(fx, fy)` by the formula.
    fn exact(&self, f: f64, (fx, fy): (f64, f64)) -> Option<usize> {
        (f > 0.0 && f <= self.disc).then(|| {
            let angle = fy.atan2(fx).to_degrees().rem_euclid(180.0);
            round(angle / ANGLE_STEP_DEG) as usize % self.count
        })
    }

    /// [`AngularBinning::exact`], walked along the tangents from `hint` where `fx > 0` (the
    /// half plane's directions lie in −90°..90° there) away from the edges.
    #[inline]
    fn bin(&self, f: f64, (fx, fy): (f64, f64), hint: &mut usize) -> Option<usize> {
        if !(f > 0.0 && f <= self.disc) {
            return None;
        }
        if fx > 0.0 {
            if let Some(i) = walk_to_bin(&self.tangents, fy / fx, hint) {
                let rounded = i as i64 - (self.count / 2) as i64;
                return Some(rounded.rem_euclid(self.count as i64) as usize);
            }
        }
        self.exact(f, (fx, fy))
    }
}

impl SpectrumSummary {
    /// As written into `analysis.json`.
    pub fn to_json(&self) -> Value {
        json!({
            "dominant_period_mm": self.dominant_period_mm,
            "dominant_direction_deg": self.dominant_direction_deg,
            "lay_direction_deg": self.lay_direction_deg,
            "psd_slope": self.psd_slope,
            "hurst_exponent": self.hurst_exponent,
            "psd_fit_prefactor_mm4": self.psd_prefactor_mm4,
            "fit_band_per_mm": [self.fit_band_per_mm.0, self.fit_band_per_mm.1],
            "psd_integral_mm2": self.psd_integral_mm2,
            "periodic_variance_fraction": self.periodic_variance_fraction,
            "decomposition": "periodic + smooth (Moisan 2011); PSD of the periodic component",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_periodic_component_of_a_ramp_has_no_border_cross() {
        // A pure ramp along x is all "smooth": without the decomposition its spectrum is a
        // line along the fx axis; the periodic component leaves (almost) nothing there.
        let (w, h) = (64, 48);
        let z: Vec<f64> = (0..w * h).map(|i| (i % w) as f64 * 1e-3).collect();
        let spectra = Spectra::new(&z, (w, h), (0.01, 0.01));
        let raw: f64 = (1..w / 2).map(|kx| spectra.raw[kx * h].norm_sqr()).sum();
        let periodic: f64 = (1..w / 2)
            .map(|kx| spectra.periodic[kx * h].norm_sqr())
            .sum();
        assert!(periodic < 1e-3 * raw, "{periodic} vs {raw}");
    }

    #[test]
    fn walked_bins_are_the_formulas_bins_at_every_frequency() {
        // Non-square, odd and even sizes; every half-plane frequency of each, binned both ways.
        for (w, h, d) in [
            (64, 48, 0.01),
            (37, 91, 0.015),
            (640, 480, 0.015),
            (5, 3, 1.0),
        ] {
            let spectra = Spectra::new(&vec![0.0; w * h], (w, h), (d, d));
            let (lowest, nyquist) = spectra.frequency_range();
            let (radial, angular) = (
                RadialBinning::new(lowest, nyquist),
                AngularBinning::new(nyquist),
            );
            for kx in 0..spectra.columns() {
                let (mut radial_hint, mut angular_hint) = (0, 0);
                for ky in 0..h {
                    let (fx, fy) = spectra.frequency(kx, ky);
                    let f = (fx * fx + fy * fy).sqrt();
                    assert_eq!(
                        radial.bin(f, &mut radial_hint),
                        radial.exact(f),
                        "{w}×{h} ({kx}, {ky})"
                    );
                    assert_eq!(
                        angular.bin(f, (fx, fy), &mut angular_hint),
                        angular.exact(f, (fx, fy)),
                        "{w}×{h} ({kx}, {ky})"
                    );
                }
            }
        }
        // On an edge, and within ulps of one, the formula decides.
        let edges = [0.0, 1.0, 2.0];
        let mut hint = 0;
        assert_eq!(walk_to_bin(&edges, 1.0, &mut hint), None);
        assert_eq!(walk_to_bin(&edges, 1.0 + 1e-15, &mut hint), None);
        assert_eq!(walk_to_bin(&edges, 1.5, &mut hint), Some(1));
        assert_eq!(walk_to_bin(&edges, 0.5, &mut hint), Some(0));
        assert_eq!(walk_to_bin(&edges, 2.0, &mut hint), None);
    }
}
