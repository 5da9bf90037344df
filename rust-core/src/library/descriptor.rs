//! What a library compares scans by: a [`Descriptor`] of the geometry — a robust subset of the
//! ISO 25178 parameters, the radial PSD on fixed frequency bins, the lay-aligned angular
//! spectrum — and, kept apart, the albedo's colour, all read from an
//! [`crate::analysis::Analysis`] of the texture and its albedo.
//!
//! **Parameters** ([`PARAMETERS`]): Sq, Sdq, Sal, Sku, Ssk, Str and the PSD slope — one each of
//! amplitude, slope, lateral scale, tails, asymmetry, isotropy and spectral decay, all invariant
//! under rotation (so not Std) and defined on every texture (Spd is 0 on an FDM print's
//! grooves; Sp, Sv and Sz follow single extreme pixels). The positive scale parameters Sq, Sdq,
//! Sal and Sku are compared as logarithms: they spread over decades between materials and vary
//! by ratios within one (a grit twice as coarse doubles Sq), so equal ratios should count
//! equally; Ssk, Str and the slope are compared as they are.
//!
//! **Radial PSD** on [`PSD_BINS`] bins fixed in mm⁻¹, [`PSD_BINS_PER_DECADE`] per decade from
//! [`PSD_LOWEST_PER_MM`]: the analysis' own bins depend on the field's size and pixel size, so
//! each fixed bin takes `log10(PSD/Sq²)` interpolated linearly in log–log between the analysis'
//! bins — the shape of the spectrum, its level being Sq already. A bin is missing (NaN, skipped
//! by the distance) outside the band the scan resolves: below [`PSD_LOW_CYCLES`] cycles per
//! shorter side (the few longest waves of a field vary from patch to patch) and above half the
//! Nyquist frequency (where the reconstruction's smoothing of the pixel scale dominates).
//!
//! **Angular spectrum**: the analysis' 0.5° bins summed into [`ANGLE_BINS`] bins of
//! 180°/[`ANGLE_BINS`], normalised to mean 1 (its shape: 1 everywhere for an isotropic texture)
//! and shifted circularly so that its largest bin comes first — a rotated scan of the same
//! texture has the same descriptor (exactly for rotations by multiples of the bin width).
//!
//! **Colour**: the mean linear albedo as CIELAB (D65, sRGB primaries; ΔE76 between records)
//! and the grey albedo's contrast (standard deviation over mean).

use crate::analysis::Analysis;
use crate::color::luminance;
use crate::grid::Grid;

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
        name: "Sq",
        unit: "µm",
        logarithmic: true,
    },
    Parameter {
        name: "Sdq",
        unit: "",
        logarithmic: true,
    },
    Parameter {
        name: "Sal",
        unit: "mm",
        logarithmic: true,
    },
    Parameter {
        name: "Sku",
        unit: "",
        logarithmic: true,
    },
    Parameter {
        name: "Ssk",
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
}

/// Values a descriptor stores ([`Descriptor::to_values`]).
pub const DESCRIPTOR_VALUES: usize = 7 + PSD_BINS + ANGLE_BINS + 1 + 3 + 1;

/// Centre of fixed PSD bin `bin` (geometric), mm⁻¹.
pub fn psd_bin_centre_per_mm(bin: usize) -> f64 {
    PSD_LOWEST_PER_MM * 10f64.powf((bin as f64 + 0.5) / PSD_BINS_PER_DECADE as f64)
}

impl Descriptor {
    /// The descriptor of an analysed texture with its linear RGB `albedo`.
    pub fn new(analysis: &Analysis, albedo: &Grid<[f32; 3]>) -> Descriptor {
        let p = &analysis.parameters;
        let spectrum = &analysis.spectrum;
        let parameters = [
            p.height.sq_um,
            p.hybrid.sdq,
            p.spatial.sal_mm.unwrap_or(f64::NAN),
            p.height.sku,
            p.height.ssk,
            p.spatial.str_ratio.unwrap_or(f64::NAN),
            spectrum.summary.psd_slope.unwrap_or(f64::NAN),
        ];
        let sq_mm2 = (p.height.sq_um * 1e-3).powi(2);
        let shorter_side_mm = analysis.width.min(analysis.height) as f64 * analysis.pixel_size_mm;
        let band = (
            PSD_LOW_CYCLES / shorter_side_mm,
            0.25 / analysis.pixel_size_mm,
        );
        let radial: Vec<(f64, f64)> = spectrum
            .radial
            .frequency_per_mm
            .iter()
            .zip(&spectrum.radial.psd_mm4)
            .filter(|(_, &psd)| psd > 0.0 && sq_mm2 > 0.0)
            .map(|(&f, &psd)| (f.log10(), (psd / sq_mm2).log10()))
            .collect();
        let psd_log10 = std::array::from_fn(|bin| {
            let f = psd_bin_centre_per_mm(bin);
            if f < band.0 || f > band.1 {
                return f64::NAN;
            }
            interpolate(&radial, f.log10())
        });
        let (sum, count) =
            albedo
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
            angular: lay_aligned(&spectrum.angular.amplitude),
            dominant_period_mm: spectrum.summary.dominant_period_mm,
            colour_lab: lab(mean_rgb),
            albedo_contrast: grey_contrast(albedo),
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
        values
    }

    /// The descriptor of [`Descriptor::to_values`]; `None` for a wrong count.
    pub fn from_values(values: &[f64]) -> Option<Descriptor> {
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

    #[test]
    fn interpolation_is_linear_inside_and_missing_outside() {
        let points = [(0.0, 1.0), (1.0, 3.0), (3.0, 2.0)];
        assert_eq!(interpolate(&points, 0.5), 2.0);
        assert_eq!(interpolate(&points, 2.0), 2.5);
        assert_eq!(interpolate(&points, 3.0), 2.0);
        assert!(interpolate(&points, -0.1).is_nan() && interpolate(&points, 3.1).is_nan());
    }
}
