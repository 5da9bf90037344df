//! The estimators of the metrological characteristics, each from measured height fields of one
//! artefact and its known truth (the module doc of [`super`] states the definitions).
//!
//! Every fit here is an ordinary least-squares fit in f64 along x (image columns, right): the
//! artefacts vary along x only, so each column's mean over the inner rows is one sample of the
//! profile, which averages the height noise of the rows without touching the signal. A border of
//! [`BORDER_PX`] pixels (or one period, whichever is longer, for sinusoids) is left out on every
//! side, where the integration's boundary condition bends the height.

use crate::analysis::filter::{self, Form};
use crate::error::{Error, Result};
use crate::heightfield::HeightField;

/// Pixels left out along every side of a field before a fit: the integration's free boundary
/// bends the height within a few pixels of the border.
pub const BORDER_PX: usize = 8;

/// The measurement noise of two repeated measurements `a`, `b` of one flat, mm: the RMS of
/// their difference after its least-squares plane is removed, over √2 (each measurement carries
/// half the variance of the difference).
pub fn repeated_noise_mm(a: &HeightField, b: &HeightField) -> Result<f64> {
    same_grid(a, b)?;
    let mut difference = a.clone();
    for (d, v) in difference
        .heights_mm
        .as_mut_slice()
        .iter_mut()
        .zip(b.heights_mm.as_slice())
    {
        *d -= v;
    }
    Ok(residual_rms_mm(&difference)? / std::f64::consts::SQRT_2)
}

/// RMS of `field` after its least-squares plane is removed (Sq after the F-operator), mm.
pub fn residual_rms_mm(field: &HeightField) -> Result<f64> {
    let z = filter::remove_form(field, Form::Plane)?;
    Ok((z.iter().map(|v| v * v).sum::<f64>() / z.len().max(1) as f64).sqrt())
}

/// Peak-to-valley of `field` after its least-squares plane is removed (Sz after the
/// F-operator), mm.
pub fn residual_peak_to_valley_mm(field: &HeightField) -> Result<f64> {
    let z = filter::remove_form(field, Form::Plane)?;
    let (lo, hi) = z
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    Ok(hi - lo)
}

/// RMS of `field` within the waveband `(λs, λc)` (plane removed, then the Gaussian S- and
/// L-filters of ISO 16610-61 of [`filter`]), mm.
pub fn band_rms_mm(field: &HeightField, short_mm: f64, long_mm: Option<f64>) -> Result<f64> {
    let size = (field.width(), field.height());
    let z = filter::remove_form(field, Form::Plane)?;
    let z = filter::apply_gaussian_filters(z, size, field.spacing_mm(), Some(short_mm), long_mm);
    Ok((z.iter().map(|v| v * v).sum::<f64>() / z.len().max(1) as f64).sqrt())
}

/// The mean of each column over the inner rows, and the columns' x in mm.
fn column_profile(field: &HeightField) -> Result<(Vec<f64>, Vec<f64>)> {
    let (w, h) = (field.width(), field.height());
    if w <= 2 * BORDER_PX + 8 || h <= 2 * BORDER_PX {
        return Err(Error::parameter(
            "artefact",
            format!(
                "{w}×{h} px is too small: at least {0}×{0} px",
                2 * BORDER_PX + 9
            ),
        ));
    }
    let rows = BORDER_PX..h - BORDER_PX;
    let z = field.heights_mm.as_slice();
    let profile = (0..w)
        .map(|col| rows.clone().map(|row| z[row * w + col] as f64).sum::<f64>() / rows.len() as f64)
        .collect();
    let x = (0..w).map(|col| field.position_mm(col, 0).0).collect();
    Ok((x, profile))
}

/// Least-squares coefficients of `columns` (each a basis function sampled at the points) for
/// `values`, by the normal equations (a handful of unknowns, well conditioned bases).
fn least_squares(columns: &[Vec<f64>], values: &[f64]) -> Option<Vec<f64>> {
    let n = columns.len();
    let normal = nalgebra::DMatrix::from_fn(n, n, |i, j| {
        columns[i].iter().zip(&columns[j]).map(|(a, b)| a * b).sum()
    });
    let rhs = nalgebra::DVector::from_fn(n, |i, _| {
        columns[i].iter().zip(values).map(|(a, b)| a * b).sum()
    });
    normal.lu().solve(&rhs).map(|c| c.iter().copied().collect())
}

/// Amplitude (half the peak-to-valley) of the sinusoid of period `period_mm` along x in
/// `field`, mm: `z(x) ≈ a cos kx + b sin kx + c + d x` fitted by least squares to the column
/// profile (inner rows), on the columns at least one period (and [`BORDER_PX`]) from either
/// border; the amplitude is `√(a² + b²)`.
pub fn sinusoid_amplitude_mm(field: &HeightField, period_mm: f64) -> Result<f64> {
    let (x, profile) = column_profile(field)?;
    let margin = BORDER_PX.max((period_mm / field.pixel_size_mm).ceil() as usize);
    let w = x.len();
    if w <= 2 * margin + 4 {
        return Err(Error::parameter(
            "period_mm",
            format!(
                "{period_mm} mm: the field of {w} px holds too few periods for the fit (a period \
                 is left out at either side)"
            ),
        ));
    }
    let inner = margin..w - margin;
    let k = std::f64::consts::TAU / period_mm;
    let xs = &x[inner.clone()];
    let basis = [
        xs.iter().map(|&x| (k * x).cos()).collect(),
        xs.iter().map(|&x| (k * x).sin()).collect(),
        vec![1.0; xs.len()],
        xs.to_vec(),
    ];
    let c = least_squares(&basis, &profile[inner])
        .ok_or_else(|| Error::parameter("period_mm", "the sinusoid fit is singular"))?;
    Ok(c[0].hypot(c[1]))
}

/// Height of a step along x at `edge_mm` in `field`, mm: `z(x) ≈ c + d x + H·[x > edge]`
/// fitted by least squares to the column profile (inner rows) outside the ramp — the columns
/// within `exclude_mm` of the edge are left out, as ISO 5436-1 leaves out the step's flanks.
pub fn step_height_mm(field: &HeightField, edge_mm: f64, exclude_mm: f64) -> Result<f64> {
    let (x, profile) = column_profile(field)?;
    let w = x.len();
    let kept: Vec<usize> = (BORDER_PX..w - BORDER_PX)
        .filter(|&i| (x[i] - edge_mm).abs() > exclude_mm)
        .collect();
    let left = kept.iter().filter(|&&i| x[i] < edge_mm).count();
    if left < 4 || kept.len() - left < 4 {
        return Err(Error::parameter(
            "step",
            "too few columns on one side of the step outside its flanks",
        ));
    }
    let basis = [
        vec![1.0; kept.len()],
        kept.iter().map(|&i| x[i]).collect(),
        kept.iter()
            .map(|&i| f64::from(u8::from(x[i] > edge_mm)))
            .collect(),
    ];
    let values: Vec<f64> = kept.iter().map(|&i| profile[i]).collect();
    let c = least_squares(&basis, &values)
        .ok_or_else(|| Error::parameter("step", "the step fit is singular"))?;
    Ok(c[2])
}

/// The line `measured ≈ coefficient · true + intercept` through `(true, measured)` pairs by
/// least squares, and the largest deviation of a pair from it (the linearity deviation), in the
/// pairs' unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    /// Slope: the amplification coefficient when the pairs are amplitudes.
    pub coefficient: f64,
    /// Intercept, in the pairs' unit.
    pub intercept: f64,
    /// Largest |measured − line| over the pairs.
    pub max_deviation: f64,
}

/// [`LineFit`] of `pairs` (at least two distinct true values).
pub fn line_fit(pairs: &[(f64, f64)]) -> Result<LineFit> {
    let n = pairs.len() as f64;
    let mean_x = pairs.iter().map(|p| p.0).sum::<f64>() / n;
    let mean_y = pairs.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pairs.iter().map(|p| (p.0 - mean_x).powi(2)).sum();
    let sxy: f64 = pairs.iter().map(|p| (p.0 - mean_x) * (p.1 - mean_y)).sum();
    if pairs.len() < 2 || sxx <= 0.0 {
        return Err(Error::parameter(
            "amplitudes",
            "a line needs at least two distinct true values",
        ));
    }
    let coefficient = sxy / sxx;
    let intercept = mean_y - coefficient * mean_x;
    let max_deviation = pairs
        .iter()
        .map(|p| (p.1 - (coefficient * p.0 + intercept)).abs())
        .fold(0.0, f64::max);
    Ok(LineFit {
        coefficient,
        intercept,
        max_deviation,
    })
}

/// The shortest period transmitted with at least `threshold` of its amplitude, from
/// `(period, transmission)` pairs: walking from the longest period down, the first fall below
/// `threshold` is interpolated linearly in log period between its two pairs. `None` when even
/// the longest period falls below; the shortest period given when none does (the limit is then
/// at most that).
pub fn period_limit(pairs: &[(f64, f64)], threshold: f64) -> Option<(f64, bool)> {
    let mut sorted = pairs.to_vec();
    sorted.sort_by(|a, b| b.0.total_cmp(&a.0));
    if sorted.first()?.1 < threshold {
        return None;
    }
    for pair in sorted.windows(2) {
        let (long, short) = (pair[0], pair[1]);
        if short.1 < threshold {
            let t = (long.1 - threshold) / (long.1 - short.1);
            let log = long.0.ln() + t * (short.0.ln() - long.0.ln());
            return Some((log.exp(), true));
        }
    }
    sorted.last().map(|p| (p.0, false))
}

/// The smallest value of the ISO 25178-3 preferred series at or above `value` (relative margin
/// 10⁻⁹ for rounding).
pub fn preferred_at_or_above(value: f64) -> f64 {
    filter::preferred_series()
        .find(|&v| v >= value * (1.0 - 1e-9))
        .unwrap_or(value)
}

/// The position of `value` in the ISO 25178-3 preferred series (the index of the smallest
/// series value at or above it), for counting series steps between two values.
pub fn preferred_index(value: f64) -> usize {
    filter::preferred_series()
        .position(|v| v >= value * (1.0 - 1e-9))
        .unwrap_or(usize::MAX)
}

fn same_grid(a: &HeightField, b: &HeightField) -> Result<()> {
    if (a.width(), a.height()) != (b.width(), b.height()) || a.spacing_mm() != b.spacing_mm() {
        return Err(Error::parameter(
            "measurements",
            format!(
                "two repeated measurements must share one grid: {}×{} and {}×{}",
                a.width(),
                a.height(),
                b.width(),
                b.height()
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;

    fn field(w: usize, h: usize, px: f64, f: impl Fn(f64, f64) -> f64) -> HeightField {
        let probe = HeightField::square(Grid::filled(w, h, 0.0), px);
        HeightField::square(
            Grid::from_fn(w, h, |c, r| {
                let (x, y) = probe.position_mm(c, r);
                f(x, y) as f32
            }),
            px,
        )
    }

    #[test]
    fn a_tilted_sinusoid_and_a_tilted_step_are_measured_exactly() {
        // Non-symmetric: an offset, a tilt in x and y and a phase.
        let s = field(200, 60, 0.01, |x, y| {
            0.003 * (std::f64::consts::TAU * x / 0.23 + 0.7).sin() + 0.01 + 0.02 * x - 0.03 * y
        });
        let a = sinusoid_amplitude_mm(&s, 0.23).unwrap();
        assert!((a - 0.003).abs() < 1e-3 * 0.003, "{a}");
        let step = field(200, 60, 0.01, |x, y| {
            0.002 * f64::from(u8::from(x > 0.13)) + 0.004 * x + 0.001 * y
        });
        let hgt = step_height_mm(&step, 0.13, 0.05).unwrap();
        assert!((hgt - 0.002).abs() < 1e-6, "{hgt}");
    }

    #[test]
    fn two_flats_differing_by_white_noise_give_its_sigma() {
        let mut rng = crate::rng::Rng::new(3);
        let a = field(120, 90, 0.01, |x, _| 0.001 * x);
        let mut b = a.clone();
        let sigma = 1e-4;
        for v in b.heights_mm.as_mut_slice() {
            *v += (sigma * std::f64::consts::SQRT_2 * rng.normal()) as f32;
        }
        let n = repeated_noise_mm(&a, &b).unwrap();
        assert!((n / sigma - 1.0).abs() < 0.03, "{n}");
    }

    #[test]
    fn the_period_limit_interpolates_the_first_fall_below_the_threshold() {
        let pairs = [
            (1.0, 1.0),
            (0.1, 0.9),
            (0.05, 0.7),
            (0.02, 0.3),
            (0.01, 0.1),
        ];
        let (p, found) = period_limit(&pairs, 0.5).unwrap();
        assert!(found);
        let expected = (0.05f64.ln() + 0.5 * (0.02f64.ln() - 0.05f64.ln())).exp();
        assert!((p - expected).abs() < 1e-12);
        assert_eq!(period_limit(&[(1.0, 0.4)], 0.5), None);
        assert_eq!(
            period_limit(&[(1.0, 0.9), (0.5, 0.6)], 0.5),
            Some((0.5, false))
        );
        assert_eq!(preferred_at_or_above(0.031), 0.05);
        assert_eq!(preferred_at_or_above(0.025), 0.025);
        assert_eq!(preferred_index(0.05) - preferred_index(0.025), 1);
    }

    #[test]
    fn a_line_fit_finds_slope_intercept_and_the_worst_deviation() {
        let fit = line_fit(&[(1.0, 1.1), (2.0, 2.05), (4.0, 4.0), (8.0, 7.9)]).unwrap();
        // By hand: x̄ = 3.75, ȳ = 3.7625, Sxx = 28.75, Sxy = 27.9625.
        assert!((fit.coefficient - 27.9625 / 28.75).abs() < 1e-12, "{fit:?}");
        assert!((fit.intercept - (3.7625 - 3.75 * 27.9625 / 28.75)).abs() < 1e-12);
        // The worst point is (8, 7.9): 7.9 − (8·0.97261 + 0.11522) = −0.01217.
        assert!((fit.max_deviation - 0.012174).abs() < 1e-5, "{fit:?}");
        assert!(line_fit(&[(1.0, 1.0), (1.0, 2.0)]).is_err());
    }
}
