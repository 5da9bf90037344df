//! What a library compares scans by: a [`Descriptor`] of the geometry — seven parameters of
//! amplitude, slope, lateral scale, tails, asymmetry, isotropy and spectral decay, the radial
//! PSD on fixed frequency bins, the lay-aligned angular spectrum — and, kept apart, the
//! albedo's colour, read from an [`crate::analysis::Analysis`] of a texture and from its maps.
//! Every part is built to hold on real scans: spikes and filled non-measured points, a noise
//! floor, near-flat surfaces, a turned sample and a slightly different pixel size.
//!
//! **Robust height parameters** ([`PARAMETERS`]). The height distribution (of the heights with
//! their least-squares plane removed) is described by quantiles, which a few spikes or filled
//! holes do not move, rather than by moments, which they dominate (one spike of 50 Sq in 10⁴
//! pixels adds 0.25 Sq² to the variance and 600 to Sku): amplitude `Sq (robust)` = half the
//! 15.87–84.13 % interquantile range (Sq itself for Gaussian heights); tails = Moors' octile
//! kurtosis `((E7 − E5) + (E3 − E1)) / (E6 − E2)` (1.233 for Gaussian heights; Moors 1988);
//! asymmetry = Bowley's quantile skewness `(Q90 + Q10 − 2·Q50) / (Q90 − Q10)` (in −1..1).
//!
//! **Noise floor.** A photometric-stereo scan measures slopes with white noise; the descriptor
//! estimates its standard deviation per slope component, `σₙ`, from the scan's normals: the
//! slopes `(p, q)` of a surface have no curl (`∂p/∂y = ∂q/∂x`), noise has, so the median
//! absolute discrete curl over `0.6745·√2` is the MAD estimate of white slope noise (whose curl
//! has variance 2σ² on the stencil of [`slope_noise`]), whatever the texture — what a
//! photometric-stereo scan measures and no single surface can explain. What is below it is
//! discounted: the slope amplitude `Sdq (above noise)` is `√(S² − 2σₙ²)` with `S²` the robust
//! variance of `p` plus that of `q` (floored at `σₙ/2`, so a flat scan is "slopes at the noise
//! floor"); the **slope SNR** is that over `√2·σₙ`. Integrated by least squares, white slope
//! noise gives the height PSD `N(f) = σₙ²Δ²/(2πf)²` (its curl-free half), so a fixed PSD bin
//! whose PSD is below `2·N(f)` is missing, and the others take `PSD − N`. A scan whose slope
//! SNR is below [`MIN_SLOPE_SNR`] is near flat: its angular spectrum, Str and PSD slope — the
//! direction and decay of its noise — are missing too, so two near-flat scans are compared by
//! their amplitudes and not by their noise. A texture without the solver's normals (an
//! instrument file, a remix) has its normals from its heights, and a σₙ near 0.
//!
//! **Lateral parameters**: Sal and Str of the analysis and the PSD slope of its spectrum. The
//! positive scale parameters (amplitude, slope, Sal, tails) are compared as logarithms: they
//! spread over decades between materials and vary by ratios within one (a grit twice as
//! coarse doubles Sq), so equal ratios should count equally; asymmetry, Str and the slope are
//! compared as they are.
//!
//! **Radial PSD** on [`PSD_BINS`] bins fixed in mm⁻¹, [`PSD_BINS_PER_DECADE`] per decade from
//! [`PSD_LOWEST_PER_MM`]: the analysis' own bins depend on the field's size and pixel size, so
//! each fixed bin takes `log10((PSD − N)/Sq²)` (Sq of the analysis, to which the PSD
//! integrates), the PSD interpolated linearly in log–log between the analysis' bins — the
//! shape of the spectrum, its level being the amplitude already. Fixed bins make a 10 %
//! change of pixel size a shift of a fraction of a bin, not a relabelling. A bin is missing
//! (NaN, skipped by the distance) outside the band the scan resolves: below [`PSD_LOW_CYCLES`]
//! cycles per shorter side (the few longest waves of a field vary from patch to patch) and
//! above half the Nyquist frequency (where the reconstruction's smoothing of the pixel scale
//! dominates), and below the noise floor.
//!
//! **Angular spectrum**: the analysis' 0.5° bins summed into [`ANGLE_BINS`] bins of
//! 180°/[`ANGLE_BINS`], normalised to mean 1 (its shape: 1 everywhere for an isotropic texture)
//! and shifted circularly so that its largest bin comes first — a rotated scan of the same
//! texture has the same descriptor (exactly for rotations by multiples of the bin width).
//!
//! **Colour**: the mean linear albedo as CIELAB (D65, sRGB primaries; ΔE76 between records)
//! and the grey albedo's contrast (standard deviation over mean).
//!
//! Descriptors stored by earlier versions (moments instead of quantiles, no noise floor) are
//! read with the tails, the asymmetry and the noise floor missing ([`Descriptor::from_values`]).

use crate::analysis::Analysis;
use crate::color::luminance;
use crate::grid::Grid;
use crate::texture::Texture;

/// A parameter of the descriptor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameter {
    /// Its name, as in `analysis.json`.
    pub name: &'static str,
    /// Its unit for explanations ("" for none).
    pub unit: &'static str,
    /// Compared as a logarithm (positive scale parameters; module doc).
    pub logarithmic: bool,
}

/// The parameters compared, in descriptor order.
pub const PARAMETERS: [Parameter; 7] = [
    Parameter {
        name: "Sq (robust)",
        unit: "µm",
        logarithmic: true,
    },
    Parameter {
        name: "Sdq (above noise)",
        unit: "",
        logarithmic: true,
    },
    Parameter {
        name: "Sal",
        unit: "mm",
        logarithmic: true,
    },
    Parameter {
        name: "tails (octile kurtosis)",
        unit: "",
        logarithmic: true,
    },
    Parameter {
        name: "asymmetry (quantile skewness)",
        unit: "",
        logarithmic: false,
    },
    Parameter {
        name: "Str",
        unit: "",
        logarithmic: false,
    },
    Parameter {
        name: "PSD slope",
        unit: "",
        logarithmic: false,
    },
];

/// Fixed radial PSD bins per decade.
pub const PSD_BINS_PER_DECADE: usize = 10;
/// Lower edge of the first fixed PSD bin, mm⁻¹.
pub const PSD_LOWEST_PER_MM: f64 = 0.1;
/// Fixed PSD bins: 0.1 to 25 mm⁻¹ (periods of 10 mm to 40 µm: half the Nyquist frequency of
/// a 0.01 mm pixel; a finer scan's shorter periods are left out, not misplaced).
pub const PSD_BINS: usize = 24;
/// The PSD is compared from this many cycles per shorter field side.
pub const PSD_LOW_CYCLES: f64 = 2.0;
/// Below this slope SNR a scan is near flat (module doc).
pub const MIN_SLOPE_SNR: f64 = 1.0;
/// Bins of the lay-aligned angular spectrum over 0..180° (10° each: a turn by a multiple of
/// 10° is an exact shift).
pub const ANGLE_BINS: usize = 18;

/// The descriptor of one scan (module doc). Undefined values are NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct Descriptor {
    /// [`PARAMETERS`], as the analysis reports them (not logarithms).
    pub parameters: [f64; 7],
    /// `log10(PSD/Sq²)` at the centre of each fixed bin ([`psd_bin_centre_per_mm`]).
    pub psd_log10: [f64; PSD_BINS],
    /// The lay-aligned angular spectrum, mean 1.
    pub angular: [f64; ANGLE_BINS],
    /// The dominant period, mm (for explanations).
    pub dominant_period_mm: f64,
    /// Mean albedo as CIELAB `L*, a*, b*`.
    pub colour_lab: [f64; 3],
    /// Standard deviation over mean of the grey albedo.
    pub albedo_contrast: f64,
    /// The slope noise floor σₙ per slope component (module doc).
    pub slope_noise: f64,
    /// The slope amplitude above the noise over the noise's (module doc).
    pub slope_snr: f64,
}

/// Values a descriptor stores ([`Descriptor::to_values`]).
pub const DESCRIPTOR_VALUES: usize = EARLIER_VALUES + 2;
/// Values of a descriptor stored by earlier versions (without the noise floor).
const EARLIER_VALUES: usize = 7 + PSD_BINS + ANGLE_BINS + 1 + 3 + 1;

/// Centre of fixed PSD bin `bin` (geometric), mm⁻¹.
pub fn psd_bin_centre_per_mm(bin: usize) -> f64 {
    PSD_LOWEST_PER_MM * 10f64.powf((bin as f64 + 0.5) / PSD_BINS_PER_DECADE as f64)
}

impl Descriptor {
    /// The descriptor of `texture` with its `analysis` (the default analysis: plane form, no
    /// S/L filter).
    pub fn new(analysis: &Analysis, texture: &Texture) -> Descriptor {
        let p = &analysis.parameters;
        let spectrum = &analysis.spectrum;
        let quantiles = height_quantiles(texture);
        let slope_noise = slope_noise(texture.normals());
        let (slope_signal, slope_snr) = slope_above_noise(texture.normals(), slope_noise);
        let near_flat = slope_snr.is_nan() || slope_snr < MIN_SLOPE_SNR;
        let gated = |v: Option<f64>| match v {
            Some(v) if !near_flat => v,
            _ => f64::NAN,
        };
        let parameters = [
            quantiles.robust_sq_mm * 1e3,
            slope_signal,
            p.spatial.sal_mm.unwrap_or(f64::NAN),
            quantiles.octile_kurtosis,
            quantiles.quantile_skewness,
            gated(p.spatial.str_ratio.ok()),
            gated(spectrum.summary.psd_slope),
        ];
        let sq_mm2 = (p.height.sq_um * 1e-3).powi(2);
        let step = analysis.pixel_size_mm;
        let shorter_side_mm = analysis.width.min(analysis.height) as f64 * step;
        let band = (PSD_LOW_CYCLES / shorter_side_mm, 0.25 / step);
        let radial: Vec<(f64, f64)> = spectrum
            .radial
            .frequency_per_mm
            .iter()
            .zip(&spectrum.radial.psd_mm4)
            .filter(|(_, &psd)| psd > 0.0 && sq_mm2 > 0.0)
            .map(|(&f, &psd)| (f.log10(), psd.log10()))
            .collect();
        // The height PSD of the integrated slope noise, mm⁴.
        let noise_psd = |f: f64| {
            if slope_noise.is_finite() {
                (slope_noise * step).powi(2) / (2.0 * std::f64::consts::PI * f).powi(2)
            } else {
                0.0
            }
        };
        let psd_log10 = std::array::from_fn(|bin| {
            let f = psd_bin_centre_per_mm(bin);
            if f < band.0 || f > band.1 {
                return f64::NAN;
            }
            let psd = 10f64.powf(interpolate(&radial, f.log10()));
            let noise = noise_psd(f);
            if psd.is_nan() || psd <= 2.0 * noise {
                return f64::NAN;
            }
            ((psd - noise) / sq_mm2).log10()
        });
        let (sum, count) =
            texture
                .albedo()
                .as_slice()
                .iter()
                .fold(([0.0f64; 3], 0usize), |(mut sum, n), rgb| {
                    sum.iter_mut().zip(rgb).for_each(|(s, &c)| *s += c as f64);
                    (sum, n + 1)
                });
        let mean_rgb = sum.map(|s| s / count.max(1) as f64);
        Descriptor {
            parameters,
            psd_log10,
            angular: if near_flat {
                [f64::NAN; ANGLE_BINS]
            } else {
                lay_aligned(&spectrum.angular.amplitude)
            },
            dominant_period_mm: spectrum.summary.dominant_period_mm,
            colour_lab: lab(mean_rgb),
            albedo_contrast: grey_contrast(texture.albedo()),
            slope_noise,
            slope_snr,
        }
    }

    /// The descriptor as [`DESCRIPTOR_VALUES`] numbers, for storage.
    pub fn to_values(&self) -> Vec<f64> {
        let mut values = Vec::with_capacity(DESCRIPTOR_VALUES);
        values.extend(self.parameters);
        values.extend(self.psd_log10);
        values.extend(self.angular);
        values.push(self.dominant_period_mm);
        values.extend(self.colour_lab);
        values.push(self.albedo_contrast);
        values.push(self.slope_noise);
        values.push(self.slope_snr);
        values
    }

    /// The descriptor of [`Descriptor::to_values`]; `None` for a wrong count. The values of
    /// an earlier version's descriptor (module doc) are read with their moments (Sku, Ssk)
    /// and the noise floor missing, and their Sq and Sdq taken for the robust ones.
    pub fn from_values(values: &[f64]) -> Option<Descriptor> {
        if values.len() == EARLIER_VALUES {
            let mut extended = values.to_vec();
            extended[3] = f64::NAN;
            extended[4] = f64::NAN;
            extended.extend([f64::NAN, f64::NAN]);
            return Descriptor::from_values(&extended);
        }
        if values.len() != DESCRIPTOR_VALUES {
            return None;
        }
        let take = |at: usize, n: usize| &values[at..at + n];
        let angular_at = 7 + PSD_BINS;
        let colour_at = angular_at + ANGLE_BINS + 1;
        Some(Descriptor {
            parameters: take(0, 7).try_into().ok()?,
            psd_log10: take(7, PSD_BINS).try_into().ok()?,
            angular: take(angular_at, ANGLE_BINS).try_into().ok()?,
            dominant_period_mm: values[angular_at + ANGLE_BINS],
            colour_lab: take(colour_at, 3).try_into().ok()?,
            albedo_contrast: values[colour_at + 3],
            slope_noise: values[colour_at + 4],
            slope_snr: values[colour_at + 5],
        })
    }

    /// Little-endian f64 bytes of [`Descriptor::to_values`].
    pub fn to_bytes(&self) -> Vec<u8> {
        self.to_values()
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect()
    }

    /// The descriptor of [`Descriptor::to_bytes`]; `None` for a wrong length.
    pub fn from_bytes(bytes: &[u8]) -> Option<Descriptor> {
        if !bytes.len().is_multiple_of(8) {
            return None;
        }
        let values: Vec<f64> = bytes
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
            .collect();
        Descriptor::from_values(&values)
    }
}

/// The quantile statistics of the heights (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
struct HeightQuantiles {
    robust_sq_mm: f64,
    octile_kurtosis: f64,
    quantile_skewness: f64,
}

/// The quantiles of the texture's heights with their least-squares plane removed.
fn height_quantiles(texture: &Texture) -> HeightQuantiles {
    let mut field = texture.height_field().clone();
    field.remove_plane();
    let mut z: Vec<f64> = field
        .heights_mm
        .as_slice()
        .iter()
        .map(|&z| z as f64)
        .filter(|z| z.is_finite())
        .collect();
    z.sort_unstable_by(f64::total_cmp);
    let q = |p: f64| quantile(&z, p);
    let octiles: Vec<f64> = (1..8).map(|k| q(k as f64 / 8.0)).collect();
    let (q10, q50, q90) = (q(0.1), q(0.5), q(0.9));
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::NAN };
    HeightQuantiles {
        robust_sq_mm: (q(0.841_344_7) - q(0.158_655_3)) / 2.0,
        octile_kurtosis: ratio(
            (octiles[6] - octiles[4]) + (octiles[2] - octiles[0]),
            octiles[5] - octiles[1],
        ),
        quantile_skewness: ratio(q90 + q10 - 2.0 * q50, q90 - q10),
    }
}

/// The `p`-quantile of the sorted `values`, linear between order statistics (NaN for none).
fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let at = p.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let low = at.floor() as usize;
    let high = (low + 1).min(sorted.len() - 1);
    sorted[low] + at.fract() * (sorted[high] - sorted[low])
}

/// [`quantile`] of unsorted values, sorting them.
fn quantile_of(values: &mut [f64], p: f64) -> f64 {
    values.sort_unstable_by(f64::total_cmp);
    quantile(values, p)
}

/// The slope fields `(p, q) = (−nx/nz, −ny/nz)` of unit normals; `None` where `nz ≤ 0`.
fn slopes(n: &[f32; 3]) -> Option<(f64, f64)> {
    let nz = n[2] as f64;
    (nz > 1e-6).then(|| (-(n[0] as f64) / nz, -(n[1] as f64) / nz))
}

/// σₙ of the module doc: the MAD of the discrete curl of the slope field over `0.6745·√2`.
/// On each 2 × 2 cell, `∂p/∂y − ∂q/∂x` with the differences averaged across the cell (y up,
/// rows down): zero for the slopes of any surface to second order, `2σ²` in variance for
/// white noise of `σ` per component.
fn slope_noise(normals: &Grid<[f32; 3]>) -> f64 {
    let (w, h) = (normals.width(), normals.height());
    let mut curls = Vec::with_capacity(w * h);
    for r in 0..h.saturating_sub(1) {
        for c in 0..w.saturating_sub(1) {
            let at = |c: usize, r: usize| slopes(normals.get(c, r));
            if let (Some(a), Some(b), Some(d), Some(e)) =
                (at(c, r), at(c + 1, r), at(c, r + 1), at(c + 1, r + 1))
            {
                // (a b / d e): row r above row r + 1, so ∂/∂y is (top − bottom).
                let dp_dy = ((a.0 + b.0) - (d.0 + e.0)) / 2.0;
                let dq_dx = ((b.1 + e.1) - (a.1 + d.1)) / 2.0;
                curls.push((dp_dy - dq_dx).abs());
            }
        }
    }
    quantile_of(&mut curls, 0.5) / (0.674_489_75 * 2f64.sqrt())
}

/// The slope amplitude above the noise `σₙ` and its SNR (module doc).
fn slope_above_noise(normals: &Grid<[f32; 3]>, noise: f64) -> (f64, f64) {
    let (mut p, mut q): (Vec<f64>, Vec<f64>) = normals.as_slice().iter().filter_map(slopes).unzip();
    let robust_variance = |v: &mut Vec<f64>| {
        v.sort_unstable_by(f64::total_cmp);
        ((quantile(v, 0.841_344_7) - quantile(v, 0.158_655_3)) / 2.0).powi(2)
    };
    let total = robust_variance(&mut p) + robust_variance(&mut q);
    let noise = if noise.is_finite() { noise } else { 0.0 };
    let signal = (total - 2.0 * noise * noise)
        .max(0.0)
        .sqrt()
        .max(noise / 2.0);
    let snr = if noise > 0.0 {
        signal / (2f64.sqrt() * noise)
    } else {
        f64::INFINITY
    };
    (signal, snr)
}

/// `y` at `x` on the polyline `points` (sorted by x); NaN outside it.
fn interpolate(points: &[(f64, f64)], x: f64) -> f64 {
    let after = points.partition_point(|&(px, _)| px < x);
    match (after.checked_sub(1).map(|i| points[i]), points.get(after)) {
        (_, Some(&(px, py))) if px == x => py,
        (Some((x0, y0)), Some(&(x1, y1))) => y0 + (y1 - y0) * (x - x0) / (x1 - x0),
        _ => f64::NAN,
    }
}

/// The angular spectrum summed into [`ANGLE_BINS`] bins, mean 1, largest bin first.
fn lay_aligned(amplitude: &[f64]) -> [f64; ANGLE_BINS] {
    let per_bin = (amplitude.len() / ANGLE_BINS).max(1);
    let mut bins = [0.0; ANGLE_BINS];
    for (i, a) in amplitude.iter().enumerate() {
        bins[(i / per_bin).min(ANGLE_BINS - 1)] += a;
    }
    let mean = bins.iter().sum::<f64>() / ANGLE_BINS as f64;
    if mean <= 0.0 {
        return [1.0; ANGLE_BINS];
    }
    let largest = (0..ANGLE_BINS)
        .max_by(|&a, &b| bins[a].total_cmp(&bins[b]))
        .expect("bins");
    std::array::from_fn(|i| bins[(i + largest) % ANGLE_BINS] / mean)
}

/// Standard deviation over mean of the grey albedo.
fn grey_contrast(albedo: &Grid<[f32; 3]>) -> f64 {
    let grey: Vec<f64> = albedo
        .as_slice()
        .iter()
        .map(|&c| luminance(c) as f64)
        .collect();
    let n = grey.len().max(1) as f64;
    let mean = grey.iter().sum::<f64>() / n;
    let variance = grey.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / n;
    variance.sqrt() / mean.max(1e-12)
}

/// CIELAB (D65 white) of a linear sRGB colour (IEC 61966-2-1 primaries; CIE 15:2004).
fn lab([r, g, b]: [f64; 3]) -> [f64; 3] {
    let x = 0.4124 * r + 0.3576 * g + 0.1805 * b;
    let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    let z = 0.0193 * r + 0.1192 * g + 0.9505 * b;
    let f = |t: f64| {
        let delta: f64 = 6.0 / 29.0;
        if t > delta.powi(3) {
            t.cbrt()
        } else {
            t / (3.0 * delta * delta) + 4.0 / 29.0
        }
    };
    let (fx, fy, fz) = (f(x / 0.950_47), f(y), f(z / 1.088_83));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_is_lightness_100_and_mid_grey_is_neutral() {
        let white = lab([1.0, 1.0, 1.0]);
        assert!((white[0] - 100.0).abs() < 0.01, "{white:?}");
        assert!(white[1].abs() < 0.05 && white[2].abs() < 0.05, "{white:?}");
        // 18 % grey is L* ≈ 49.5 (CIE 15 definition).
        let grey = lab([0.18, 0.18, 0.18]);
        assert!((grey[0] - 49.5).abs() < 0.1, "{grey:?}");
    }

    #[test]
    fn the_lay_aligned_spectrum_is_the_same_for_a_rotated_spectrum() {
        let amplitude: Vec<f64> = (0..360)
            .map(|i| 1.0 + (i as f64 * 0.37).sin().abs() + if i == 47 { 9.0 } else { 0.0 })
            .collect();
        let rotated: Vec<f64> = (0..360).map(|i| amplitude[(i + 180) % 360]).collect();
        let (a, b) = (lay_aligned(&amplitude), lay_aligned(&rotated));
        assert!(
            a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12),
            "{a:?} {b:?}"
        );
        let aligned = lay_aligned(&amplitude);
        assert!((aligned.iter().sum::<f64>() / ANGLE_BINS as f64 - 1.0).abs() < 1e-12);
        assert!(aligned.iter().all(|&a| a <= aligned[0]));
    }

    fn texture_of(heights: Grid<f32>, normals: Grid<[f32; 3]>) -> Texture {
        let (w, h) = (heights.width(), heights.height());
        Texture::new(
            crate::heightfield::HeightField::square(heights, 0.015),
            normals,
            Grid::filled(w, h, [0.5; 3]),
            crate::texture::Provenance::new("test"),
        )
        .unwrap()
    }

    /// Standard normal deviates (Box–Muller on the project's generator).
    fn gaussian(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = crate::rng::Rng::new(seed);
        (0..n).map(|_| rng.normal()).collect()
    }

    #[test]
    fn quantile_statistics_of_gaussian_heights_are_their_known_values_and_spikes_move_them_little()
    {
        let (w, h) = (200, 150);
        let z: Vec<f32> = gaussian(w * h, 3)
            .iter()
            .map(|&g| (0.002 * g) as f32)
            .collect();
        let flat = Grid::filled(w, h, [0.0, 0.0, 1.0]);
        let moments_sq = |z: &[f32]| {
            let n = z.len() as f64;
            let mean = z.iter().map(|&v| v as f64).sum::<f64>() / n;
            (z.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / n).sqrt()
        };
        let clean = height_quantiles(&texture_of(
            Grid::from_vec(w, h, z.clone()).unwrap(),
            flat.clone(),
        ));
        // Sq itself; Moors' kurtosis 1.233 and Bowley's skewness 0 for a Gaussian (Moors 1988).
        let sq = moments_sq(&z);
        assert!(
            (clean.robust_sq_mm / sq - 1.0).abs() < 0.02,
            "{clean:?} Sq {sq}"
        );
        assert!((clean.octile_kurtosis - 1.233).abs() < 0.03, "{clean:?}");
        assert!(clean.quantile_skewness.abs() < 0.02, "{clean:?}");
        // One point in 197 (scattered over rows and columns) a spike of 50 Sq: the moments
        // explode, the quantiles do not.
        let spiky: Vec<f32> = z
            .iter()
            .enumerate()
            .map(|(i, &v)| if i % 197 == 7 { 0.1 } else { v })
            .collect();
        let spiky_sq = moments_sq(&spiky);
        let robust = height_quantiles(&texture_of(Grid::from_vec(w, h, spiky).unwrap(), flat));
        assert!(spiky_sq > 1.5 * sq, "the spikes' Sq {spiky_sq}");
        assert!(
            (robust.robust_sq_mm / clean.robust_sq_mm - 1.0).abs() < 0.02,
            "{robust:?}"
        );
        assert!(
            (robust.octile_kurtosis - clean.octile_kurtosis).abs() < 0.03,
            "{robust:?}"
        );
    }

    #[test]
    fn the_noise_floor_of_white_slope_noise_is_its_standard_deviation_and_a_tilt_adds_nothing() {
        let (w, h) = (160, 120);
        let sigma = 0.02;
        let (gp, gq) = (gaussian(w * h, 5), gaussian(w * h, 6));
        // A tilt of 0.3 along x and a smooth bend along y under the noise.
        let normals = Grid::from_fn(w, h, |c, r| {
            let i = r * w + c;
            let p = 0.3 + sigma * gp[i];
            let q = 0.2 * (r as f64 / h as f64 * 3.0).sin() + sigma * gq[i];
            let norm = (1.0 + p * p + q * q).sqrt();
            [(-p / norm) as f32, (-q / norm) as f32, (1.0 / norm) as f32]
        });
        let noise = slope_noise(&normals);
        assert!((noise / sigma - 1.0).abs() < 0.05, "σₙ {noise}");
        // The exact slopes of a textured, non-symmetric surface (z = sin(x)·cos(0.7 y) + 0.01·x²·y
        // over a pixel): no curl, so no noise, though every second difference is large.
        let surface = Grid::from_fn(w, h, |c, r| {
            let (x, y) = (c as f64 * 0.4, -(r as f64) * 0.4);
            let p = x.cos() * (0.7 * y).cos() + 0.02 * x * y;
            let q = -0.7 * x.sin() * (0.7 * y).sin() + 0.01 * x * x;
            let norm = (1.0 + p * p + q * q).sqrt();
            [(-p / norm) as f32, (-q / norm) as f32, (1.0 / norm) as f32]
        });
        let textured = slope_noise(&surface);
        let (signal, _) = slope_above_noise(&surface, textured);
        assert!(
            textured < 0.03 * signal,
            "σₙ {textured} of a noiseless surface, slopes {signal}"
        );
        // Pure noise is near flat: its signal is at the floor.
        let pure = Grid::from_fn(w, h, |c, r| {
            let i = r * w + c;
            let (p, q) = (sigma * gp[i], sigma * gq[i]);
            let norm = (1.0 + p * p + q * q).sqrt();
            [(-p / norm) as f32, (-q / norm) as f32, (1.0 / norm) as f32]
        });
        let (_, snr) = slope_above_noise(&pure, slope_noise(&pure));
        assert!(snr < MIN_SLOPE_SNR, "SNR of noise {snr}");
    }

    #[test]
    fn an_earlier_descriptor_reads_with_its_moments_and_noise_floor_missing() {
        let earlier: Vec<f64> = (0..EARLIER_VALUES).map(|i| i as f64 + 1.0).collect();
        let d = Descriptor::from_values(&earlier).unwrap();
        assert_eq!(d.parameters[0], 1.0);
        assert!(d.parameters[3].is_nan() && d.parameters[4].is_nan());
        assert!(d.slope_noise.is_nan() && d.slope_snr.is_nan());
        assert_eq!(d.to_values().len(), DESCRIPTOR_VALUES);
        assert!(Descriptor::from_values(&earlier[1..]).is_none());
    }

    #[test]
    fn interpolation_is_linear_inside_and_missing_outside() {
        let points = [(0.0, 1.0), (1.0, 3.0), (3.0, 2.0)];
        assert_eq!(interpolate(&points, 0.5), 2.0);
        assert_eq!(interpolate(&points, 2.0), 2.5);
        assert_eq!(interpolate(&points, 3.0), 2.0);
        assert!(interpolate(&points, -0.1).is_nan() && interpolate(&points, 3.1).is_nan());
    }
}
