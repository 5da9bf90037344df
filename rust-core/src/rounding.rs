//! Rounding to an integer without a libm call on per-pixel paths.
//!
//! The workspace builds for the baseline x86-64 target, which has no SSE4.1 `roundsd`, so
//! `f64::round` (and `floor`, `trunc`) compile to calls into compiler-builtins' libm; in the
//! write stage's per-pixel loops (16-bit PNG levels, OBJ fixed-point coordinates) and the
//! spectrum's per-bin binning those calls were ≈ 0.9 % of a `reconstruct` run's instructions.
//! [`round`] computes the same value with SSE2 only: the truncating conversion to `i64`
//! (`cvttsd2si`) and one exact subtraction.
//!
//! Exactness: for |x| < 2⁵² the truncation `t` is exact and so is the fraction `x − t` (both
//! have the exponent of `x` or less), so comparing the fraction with ½ decides the rounding
//! exactly as `f64::round` does (halfway cases away from zero); the sign of a zero result is
//! kept by `copysign`. Every f64 with |x| ≥ 2⁵² is already an integer, and NaN and ±∞ are
//! returned unchanged, as by `f64::round`. The test checks bit equality with `f64::round`.

/// Beyond this magnitude every f64 is an integer.
const INTEGRAL_FROM: f64 = 4_503_599_627_370_496.0; // 2^52

/// `x.round()` (halfway cases away from zero), bit for bit, without a libm call.
#[inline]
pub(crate) fn round(x: f64) -> f64 {
    if x.is_nan() || x.abs() >= INTEGRAL_FROM {
        return x;
    }
    let truncated = (x as i64) as f64;
    let fraction = x - truncated;
    if fraction.abs() >= 0.5 {
        truncated + 1f64.copysign(x)
    } else {
        truncated.copysign(x)
    }
}

/// `x.round()` clamped to `0..=65535` as a 16-bit level (NaN → 0), without a branch on the
/// value: the per-sample conversion of 16-bit maps, where `round`'s data-dependent branches
/// mispredict. The saturating truncation to `u32` is exact below 2³², and so is the fraction
/// left, so comparing it with ½ rounds halves away from zero as `round` does for `x ≥ 0`;
/// negative values and NaN truncate to 0 with a fraction that is not ≥ ½.
#[inline]
pub(crate) fn round_to_u16(x: f64) -> u16 {
    let whole = x as u32;
    let up = u32::from(x - f64::from(whole) >= 0.5);
    whole.saturating_add(up).min(u32::from(u16::MAX)) as u16
}

#[cfg(test)]
mod tests {
    use super::{round, round_to_u16};

    fn assert_same(x: f64) {
        assert_eq!(
            round(x).to_bits(),
            x.round().to_bits(),
            "round({x:e}) = {} but f64::round gives {}",
            round(x),
            x.round()
        );
    }

    /// Halves and their neighbours, extremes, specials and values over every magnitude.
    fn test_values() -> Vec<f64> {
        let mut values = vec![
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            0.49999999999999994,
            -0.49999999999999994,
            65_535.499_999_999_99,
            65_535.5,
            4_294_967_295.5,
            4_294_967_296.0,
            4_503_599_627_370_495.5,
            -4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            9_007_199_254_740_993.0,
            1e300,
        ];
        // Every half-integer up to ±70000 and its neighbours 1, 2 and 3 ulps away.
        for k in -140_000i64..=140_000 {
            let half = k as f64 * 0.5;
            let mut up = half;
            let mut down = half;
            values.push(half);
            for _ in 0..3 {
                up = f64::from_bits(if up >= 0.0 {
                    up.to_bits() + 1
                } else {
                    up.to_bits() - 1
                });
                down = f64::from_bits(if down > 0.0 {
                    down.to_bits() - 1
                } else {
                    down.to_bits() + 1
                });
                values.extend([up, down]);
            }
        }
        // Values spread over every magnitude from 2^-60 to 2^70 (a fixed LCG, both signs).
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..200_000 {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let mantissa = (state >> 11) as f64 / (1u64 << 53) as f64;
            let exponent = ((state >> 3) % 130) as i32 - 60;
            let sign = if state & 1 == 0 { 1.0 } else { -1.0 };
            values.push(sign * mantissa * 2f64.powi(exponent));
        }
        values
    }

    #[test]
    fn rounding_equals_f64_round_bit_for_bit_on_halves_neighbours_extremes_and_specials() {
        test_values().into_iter().for_each(assert_same);
    }

    #[test]
    fn the_16_bit_level_is_f64_round_clamped_to_the_range() {
        for x in test_values() {
            let expected = if x.is_nan() {
                0
            } else {
                x.round().clamp(0.0, 65535.0) as u16
            };
            assert_eq!(round_to_u16(x), expected, "{x:e}");
        }
    }
}
