//! Texture statistics of a map: the histogram-moment descriptors of Gonzalez & Woods
//! ("Digital Image Processing", 3rd ed., §11.3.3, Table 11.2) that the thesis (W. W. Chi, M.S.
//! thesis, Carnegie Mellon University, 2019; `docs/methods/references.md`) reads off height and
//! albedo maps — mean, variance, standard deviation, skewness, uniformity and entropy over a
//! 256-bin histogram.
//!
//! Moments are computed from the values themselves (not from bin centres), in the map's units
//! (mm for height). Uniformity `U = Σ pᵢ²` and entropy `e = −Σ pᵢ log₂ pᵢ` (bits) use 256 equal
//! bins over a stated range: the data's own min..max for height, the fixed 0..1 for albedo, so
//! albedo entropy compares across scans like an 8-bit image's.

use rayon::prelude::*;
use serde_json::{json, Value};

use crate::color::luminance;
use crate::stats::in_blocks;

/// Number of histogram bins.
pub const BINS: usize = 256;

/// Statistics of one map.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureStatistics {
    /// Mean, in the map's unit.
    pub mean: f64,
    /// Variance about the mean, unit².
    pub variance: f64,
    /// Standard deviation, in the map's unit.
    pub std_dev: f64,
    /// Third standardised moment (0 for a symmetric distribution; 0 for a constant map).
    pub skewness: f64,
    /// `Σ pᵢ²` over the bins: 1 for a constant map, `1/256` for a uniform spread.
    pub uniformity: f64,
    /// `−Σ pᵢ log₂ pᵢ` in bits: 0 for a constant map, at most 8.
    pub entropy_bits: f64,
    /// Lower and upper edge of the histogram's range.
    pub histogram_range: (f64, f64),
    /// Counts per bin.
    pub histogram: Vec<u64>,
}

/// How to choose the histogram's range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HistogramRange {
    /// From the smallest to the largest value.
    Data,
    /// A fixed interval; values outside are counted in the end bins.
    Fixed(f64, f64),
}

/// Statistics of `values` (non-finite values are skipped): two passes over fixed blocks in
/// parallel (count, sum and range; then the central moments and the histogram), folded in
/// block order, so the same on any number of threads.
pub fn texture_statistics(values: &[f32], range: HistogramRange) -> TextureStatistics {
    let firsts = in_blocks(values, |block| {
        finite(block).fold(
            (0usize, 0.0, f64::INFINITY, f64::NEG_INFINITY),
            |(n, sum, lo, hi), v| (n + 1, sum + v, lo.min(v), hi.max(v)),
        )
    });
    let (n, sum, data_lo, data_hi) = firsts.iter().fold(
        (0usize, 0.0, f64::INFINITY, f64::NEG_INFINITY),
        |(n, sum, lo, hi), &(bn, bsum, blo, bhi)| (n + bn, sum + bsum, lo.min(blo), hi.max(bhi)),
    );
    let count = n.max(1) as f64;
    let mean = sum / count;
    let (lo, hi) = match range {
        HistogramRange::Fixed(lo, hi) => (lo, hi),
        HistogramRange::Data => (data_lo, data_hi),
    };
    let (lo, hi) = if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (0.0, 0.0)
    };
    let width = hi - lo;
    let seconds = in_blocks(values, |block| {
        let mut histogram = vec![0u64; BINS];
        let (mut m2, mut m3) = (0.0, 0.0);
        for v in finite(block) {
            let d = v - mean;
            m2 += d * d;
            m3 += d * d * d;
            // Above lo the truncating cast is the floor (no libm `floor` call per value); below
            // a fixed range it saturates to bin 0, and above it `min` takes the last bin.
            let bin = if width > 0.0 {
                ((v - lo) / width * BINS as f64) as usize
            } else {
                0
            };
            histogram[bin.min(BINS - 1)] += 1;
        }
        (m2, m3, histogram)
    });
    let mut histogram = vec![0u64; BINS];
    let (mut m2, mut m3) = (0.0, 0.0);
    for (bm2, bm3, block) in seconds {
        m2 += bm2;
        m3 += bm3;
        histogram.iter_mut().zip(block).for_each(|(h, b)| *h += b);
    }
    let variance = m2 / count;
    let std_dev = variance.sqrt();
    let skewness = if std_dev > 0.0 {
        m3 / count / (variance * std_dev)
    } else {
        0.0
    };
    let (uniformity, entropy_bits) =
        histogram
            .iter()
            .filter(|&&c| c > 0)
            .fold((0.0, 0.0), |(u, e), &c| {
                let p = c as f64 / count;
                (u + p * p, e - p * p.log2())
            });
    TextureStatistics {
        mean,
        variance,
        std_dev,
        skewness,
        uniformity,
        entropy_bits,
        histogram_range: (lo, hi),
        histogram,
    }
}

/// The finite values of `block`, widened.
fn finite(block: &[f32]) -> impl Iterator<Item = f64> + '_ {
    block.iter().map(|&v| v as f64).filter(|v| v.is_finite())
}

/// Statistics of a height map in mm, the histogram over the data's own range (as in
/// `report.json`).
pub fn height_statistics(heights_mm: &[f32]) -> TextureStatistics {
    texture_statistics(heights_mm, HistogramRange::Data)
}

/// Statistics of the Rec. 709 grey of a linear RGB albedo, the histogram over the fixed 0..1
/// (as in `report.json`), so entropies compare across scans.
pub fn albedo_grey_statistics(albedo: &[[f32; 3]]) -> TextureStatistics {
    let grey: Vec<f32> = albedo.par_iter().map(|&a| luminance(a)).collect();
    texture_statistics(&grey, HistogramRange::Fixed(0.0, 1.0))
}

impl TextureStatistics {
    /// The statistics as a JSON object, `unit` naming the values' unit.
    pub fn to_json(&self, unit: &str) -> Value {
        json!({
            "unit": unit,
            "mean": self.mean,
            "variance": self.variance,
            "std_dev": self.std_dev,
            "skewness": self.skewness,
            "uniformity": self.uniformity,
            "entropy_bits": self.entropy_bits,
            "histogram_range": [self.histogram_range.0, self.histogram_range.1],
            "histogram": self.histogram,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_map_has_no_spread_and_full_uniformity() {
        let s = texture_statistics(&[0.25; 100], HistogramRange::Data);
        assert_eq!((s.mean, s.variance, s.skewness), (0.25, 0.0, 0.0));
        assert_eq!((s.uniformity, s.entropy_bits), (1.0, 0.0));
    }

    #[test]
    fn uniform_spread_over_all_bins_has_eight_bits_of_entropy() {
        // One value at every bin centre of 0..1: each bin holds 1/256.
        let values: Vec<f32> = (0..BINS).map(|i| (i as f32 + 0.5) / BINS as f32).collect();
        let s = texture_statistics(&values, HistogramRange::Fixed(0.0, 1.0));
        assert!((s.entropy_bits - 8.0).abs() < 1e-12);
        assert!((s.uniformity - 1.0 / 256.0).abs() < 1e-15);
        assert!((s.mean - 0.5).abs() < 1e-6);
        // Variance of a discrete uniform spread: (n² − 1)/(12 n²) for unit range.
        let n = BINS as f64;
        assert!((s.variance - (n * n - 1.0) / (12.0 * n * n)).abs() < 1e-6);
    }

    #[test]
    fn statistics_follow_their_definitions_on_a_skewed_field_with_gaps() {
        // Non-symmetric values with NaN and ±∞ among them (left out), both histogram ranges
        // (values outside the fixed one land in the end bins).
        let values: Vec<f32> = (0..5000)
            .map(|i| match i % 97 {
                0 => f32::NAN,
                1 => f32::INFINITY,
                2 => f32::NEG_INFINITY,
                _ => ((i as f32 * 0.37).sin() + 1.2).powi(3) * 0.1 - 0.05,
            })
            .collect();
        let finite: Vec<f64> = values
            .iter()
            .filter(|v| v.is_finite())
            .map(|&v| v as f64)
            .collect();
        let n = finite.len() as f64;
        let mean = finite.iter().sum::<f64>() / n;
        let moment = |k: i32| finite.iter().map(|v| (v - mean).powi(k)).sum::<f64>() / n;
        let (lo, hi) = finite
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        for (range, (lo, hi)) in [
            (HistogramRange::Data, (lo, hi)),
            (HistogramRange::Fixed(0.0, 0.5), (0.0, 0.5)),
        ] {
            let s = texture_statistics(&values, range);
            assert!((s.mean - mean).abs() < 1e-12);
            assert!((s.variance - moment(2)).abs() < 1e-12);
            assert!((s.skewness - moment(3) / moment(2).powf(1.5)).abs() < 1e-9);
            assert_eq!(s.histogram_range, (lo, hi));
            let mut histogram = vec![0u64; BINS];
            for v in &finite {
                let bin = ((v - lo) / (hi - lo) * BINS as f64)
                    .floor()
                    .clamp(0.0, 255.0);
                histogram[bin as usize] += 1;
            }
            assert_eq!(s.histogram, histogram);
            let p = histogram.iter().filter(|&&c| c > 0).map(|&c| c as f64 / n);
            let entropy = -p.clone().map(|p| p * p.log2()).sum::<f64>();
            assert!((s.entropy_bits - entropy).abs() < 1e-12);
            assert!((s.uniformity - p.map(|p| p * p).sum::<f64>()).abs() < 1e-12);
        }
    }

    #[test]
    fn skewness_sign_follows_the_tail() {
        // Mostly low values with a few high ones: a right tail, positive skewness.
        let mut values = vec![0.0f32; 90];
        values.extend([1.0f32; 10]);
        let s = texture_statistics(&values, HistogramRange::Data);
        // Bernoulli(p = 0.1): skewness (1 − 2p)/sqrt(p(1 − p)).
        assert!((s.skewness - 0.8 / (0.09f64).sqrt()).abs() < 1e-9);
        let negated: Vec<f32> = values.iter().map(|v| -v).collect();
        assert!(
            (texture_statistics(&negated, HistogramRange::Data).skewness + s.skewness).abs() < 1e-9
        );
    }
}
