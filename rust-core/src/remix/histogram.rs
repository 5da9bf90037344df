//! Histogram transforms between a channel's values and the standard normal distribution, the
//! "Gaussianisation" of by-example noise and of histogram-preserving blending (E. Heitz and
//! F. Neyret, "High-Performance By-Example Noise using a Histogram-Preserving Blending
//! Operator", Proc. ACM CGIT 1(2), 2018, §3): `T(v) = Φ⁻¹(F(v))` with `F` the empirical CDF by
//! rank (`(rank + ½)/n`), and `T⁻¹(g) = Q(Φ(g))` with `Q` the empirical quantile function,
//! linear between order statistics. A variance-preserving mix of Gaussianised channels stays
//! standard normal, so `T⁻¹` gives it back the source's histogram.
//!
//! `Φ` is computed from `erfc` (W. J. Cody's rational approximations as in Numerical Recipes'
//! `erfcc`, relative error < 1.2·10⁻⁷), `Φ⁻¹` by P. J. Acklam's rational approximation refined
//! by one Halley step (relative error ~10⁻⁹ over the range used).

use rayon::prelude::*;

/// The empirical distribution of one channel.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct GaussianTransform {
    sorted: Vec<f64>,
    /// `T⁻¹` tabulated at [`LUT_SIZE`] points over `±LUT_RANGE`.
    inverse_table: Vec<f64>,
}

/// Entries of the inverse table.
const LUT_SIZE: usize = 4096;
/// The inverse table spans `g` in `±LUT_RANGE` (beyond it, the extreme order statistics).
const LUT_RANGE: f64 = 5.5;

impl GaussianTransform {
    /// The distribution of `values` (not empty) and their Gaussian scores ([`Self::gaussianise`]),
    /// from one sort.
    pub(crate) fn with_scores(values: &[f64]) -> (GaussianTransform, Vec<f64>) {
        assert!(!values.is_empty(), "a distribution of no values");
        let order = rank_order(values);
        let sorted = order.iter().map(|&i| values[i]).collect();
        let mut transform = GaussianTransform {
            sorted,
            inverse_table: Vec::new(),
        };
        transform.inverse_table = (0..LUT_SIZE)
            .map(|i| {
                let g = -LUT_RANGE + 2.0 * LUT_RANGE * i as f64 / (LUT_SIZE - 1) as f64;
                transform.quantile(normal_cdf(g))
            })
            .collect();
        (transform, scores(&order))
    }

    /// The empirical quantile at probability `u`, linear between order statistics placed at
    /// `(i + ½)/n`.
    pub(crate) fn quantile(&self, u: f64) -> f64 {
        let n = self.sorted.len();
        let position = (u * n as f64 - 0.5).clamp(0.0, (n - 1) as f64);
        let i = (position.floor() as usize).min(n - 1);
        let next = (i + 1).min(n - 1);
        let t = position - i as f64;
        self.sorted[i] * (1.0 - t) + self.sorted[next] * t
    }

    /// `T` of every value of `values` by rank: standard-normal scores, same order.
    pub(crate) fn gaussianise(values: &[f64]) -> Vec<f64> {
        scores(&rank_order(values))
    }

    /// `T⁻¹(g)`, from the table (linear between entries).
    pub(crate) fn inverse(&self, g: f64) -> f64 {
        let position = (g + LUT_RANGE) / (2.0 * LUT_RANGE) * (LUT_SIZE - 1) as f64;
        if position.is_nan() {
            return self.sorted[self.sorted.len() / 2];
        }
        let position = position.clamp(0.0, (LUT_SIZE - 1) as f64);
        let i = (position.floor() as usize).min(LUT_SIZE - 2);
        let t = position - i as f64;
        self.inverse_table[i] * (1.0 - t) + self.inverse_table[i + 1] * t
    }
}

/// Indices of `values` in increasing order (ties by index).
fn rank_order(values: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.par_sort_unstable_by(|&a, &b| values[a].total_cmp(&values[b]).then(a.cmp(&b)));
    order
}

/// The standard-normal score `Φ⁻¹((rank + ½)/n)` of each value, given their rank order.
fn scores(order: &[usize]) -> Vec<f64> {
    let n = order.len();
    let mut out = vec![0.0; n];
    for (rank, &i) in order.iter().enumerate() {
        out[i] = normal_quantile((rank as f64 + 0.5) / n as f64);
    }
    out
}

/// The standard normal CDF `Φ(x) = ½ erfc(−x/√2)`.
pub(crate) fn normal_cdf(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

/// `erfc` by Chebyshev fitting (Numerical Recipes §6.2, `erfcc`): relative error < 1.2·10⁻⁷.
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t
        * (-z * z - 1.265_512_23
            + t * (1.000_023_68
                + t * (0.374_091_96
                    + t * (0.096_784_18
                        + t * (-0.186_288_06
                            + t * (0.278_868_07
                                + t * (-1.135_203_98
                                    + t * (1.488_515_87
                                        + t * (-0.822_152_23 + t * 0.170_872_77)))))))))
            .exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// `Φ⁻¹(p)` for p in (0, 1) (module doc).
pub(crate) fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const P_LOW: f64 = 0.02425;
    let p = p.clamp(1e-300, 1.0 - 1e-16);
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    let x = if p < P_LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - P_LOW {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    // One Halley step on Φ(x) − p.
    let e = normal_cdf(x) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (x * x / 2.0).exp();
    x - u / (1.0 + x * u / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_normal_cdf_and_quantile_match_tabulated_values_and_invert_each_other() {
        // Φ(1) = 0.841344746, Φ(−2) = 0.022750132, Φ⁻¹(0.975) = 1.959963985 (standard tables).
        assert!((normal_cdf(1.0) - 0.841_344_746).abs() < 1e-7);
        assert!((normal_cdf(-2.0) - 0.022_750_132).abs() < 1e-8);
        assert!((normal_quantile(0.975) - 1.959_963_985).abs() < 1e-6);
        for p in [1e-6, 0.01, 0.3, 0.5, 0.77, 0.999] {
            assert!(
                (normal_cdf(normal_quantile(p)) - p).abs() < 2e-7 * p.max(1e-3),
                "{p}"
            );
        }
    }

    #[test]
    fn gaussianised_values_keep_their_order_and_the_inverse_restores_the_histogram() {
        // A skewed, non-symmetric sample: exponential-like.
        let values: Vec<f64> = (0..2000)
            .map(|i| {
                (-((i * 7919 % 2000) as f64 + 0.5) / 2000.0)
                    .ln_1p()
                    .abs()
                    .powf(1.3)
            })
            .collect();
        let (transform, g) = GaussianTransform::with_scores(&values);
        assert_eq!(g, GaussianTransform::gaussianise(&values));
        for i in 0..values.len() {
            for j in [(i * 31) % 2000, (i * 17 + 5) % 2000] {
                if values[i] < values[j] {
                    assert!(g[i] < g[j]);
                }
            }
        }
        let (mean, variance) = crate::remix::mean_variance(&g);
        assert!(
            mean.abs() < 1e-9 && (variance - 1.0).abs() < 0.01,
            "{mean} {variance}"
        );
        let restored: Vec<f64> = g.iter().map(|&g| transform.inverse(g)).collect();
        let scale = values.iter().cloned().fold(0.0, f64::max);
        for (r, v) in restored.iter().zip(&values) {
            assert!((r - v).abs() < 1e-3 * scale, "{r} vs {v}");
        }
    }
}
