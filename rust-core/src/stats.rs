//! Robust statistics shared by the calibration fits: the median and the 3-sigma band of the
//! median absolute deviation (MAD; 1.4826·MAD estimates σ for Gaussian residuals, Hampel 1974);
//! and [`in_blocks`], the parallel map over fixed blocks whose in-order folds make the analysis'
//! and the texture statistics' sums the same on any number of threads.

/// Elements per block of [`in_blocks`].
const BLOCK: usize = 1 << 14;

/// `f` of each fixed block of `data`, in order, computed in parallel: sums folded from these
/// in order are the same on any number of threads (rayon's own reductions split adaptively,
/// so their floating-point sums are not).
pub(crate) fn in_blocks<T: Sync, A: Send>(
    data: &[T],
    f: impl Fn(&[T]) -> A + Sync + Send,
) -> Vec<A> {
    use rayon::prelude::*;
    data.par_chunks(BLOCK).map(f).collect()
}

/// Median of `values` (sorts them); NaN for an empty slice.
pub(crate) fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// [`median`] of f32 values by selection (linear time; reorders them); NaN for an empty slice.
pub(crate) fn median_f32(values: &mut [f32]) -> f32 {
    let n = values.len();
    if n == 0 {
        return f32::NAN;
    }
    let (below, &mut upper, _) = values.select_nth_unstable_by(n / 2, f32::total_cmp);
    if n % 2 == 1 {
        upper
    } else {
        let lower = below.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        0.5 * (lower + upper)
    }
}

/// `(median, 3·1.4826·MAD)` of the residuals whose `keep` flag is set: points farther than the
/// second value from the first are outliers.
pub(crate) fn inlier_band(residuals: &[f64], keep: &[bool]) -> (f64, f64) {
    let mut kept: Vec<f64> = residuals
        .iter()
        .zip(keep)
        .filter(|(_, &k)| k)
        .map(|(r, _)| *r)
        .collect();
    let centre = median(&mut kept);
    let mut deviations: Vec<f64> = kept.iter().map(|r| (r - centre).abs()).collect();
    (centre, 3.0 * 1.4826 * median(&mut deviations))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_selection_median_is_the_sorting_one() {
        for values in [
            vec![3.0f32, 1.0, 2.0],
            vec![4.0, -1.0, 2.5, 2.5, 9.0, 0.0],
            (0..1001).map(|i| ((i * 7919) % 1009) as f32).collect(),
        ] {
            let mut wide: Vec<f64> = values.iter().map(|&v| v as f64).collect();
            let mut narrow = values.clone();
            assert_eq!(
                median_f32(&mut narrow) as f64,
                median(&mut wide),
                "{values:?}"
            );
        }
        assert!(median_f32(&mut []).is_nan());
    }

    #[test]
    fn band_ignores_a_gross_outlier() {
        let residuals = [1.0, 2.0, 3.0, 4.0, 100.0];
        let (centre, band) = inlier_band(&residuals, &[true; 5]);
        assert_eq!(centre, 3.0);
        // Deviations 2, 1, 0, 1, 97: MAD 1.
        assert!((band - 3.0 * 1.4826).abs() < 1e-12);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
    }
}
