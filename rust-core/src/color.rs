//! Colour science shared by loading, rendering and map files: the sRGB transfer function
//! (IEC 61966-2-1), Rec. 709 luminance (ITU-R BT.709), and the quantisation of linear values
//! to 8- and 16-bit samples — the one place these are defined.

use std::str::FromStr;

/// How stored samples relate to scene radiance (`encoding` of `capture.json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// Camera output with the sRGB transfer curve; linearised before solving.
    Srgb,
    /// Samples proportional to radiance.
    Linear,
}

impl Encoding {
    /// Every encoding, in the order the contract lists them.
    pub const ALL: [Encoding; 2] = [Encoding::Srgb, Encoding::Linear];

    /// The name in `capture.json` and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Encoding::Srgb => "srgb",
            Encoding::Linear => "linear",
        }
    }

    /// A stored sample scaled to [0, 1] → linear intensity.
    #[inline]
    pub fn decode(self, stored: f32) -> f32 {
        match self {
            Encoding::Linear => stored,
            Encoding::Srgb => srgb_to_linear(stored),
        }
    }

    /// Linear intensity → stored value in [0, 1] (clamped).
    #[inline]
    pub fn encode(self, linear: f32) -> f32 {
        match self {
            Encoding::Linear => linear.clamp(0.0, 1.0),
            Encoding::Srgb => linear_to_srgb(linear),
        }
    }

    /// Linear intensity → 8-bit sample (clamped, rounded; NaN → 0): exactly
    /// `round(255 · encode(linear))`, for sRGB from a table instead of a `powf` per sample.
    #[inline]
    pub fn encode_u8(self, linear: f32) -> u8 {
        match self {
            Encoding::Linear => (self.encode(linear) * 255.0).round() as u8,
            Encoding::Srgb => srgb_u8_table().encode(linear),
        }
    }

    /// Linear intensity → 16-bit sample (clamped, rounded).
    #[inline]
    pub fn encode_u16(self, linear: f32) -> u16 {
        (self.encode(linear) * 65535.0).round() as u16
    }
}

impl FromStr for Encoding {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Encoding::ALL
            .into_iter()
            .find(|e| e.as_str() == s)
            .ok_or_else(|| format!("unknown encoding `{s}`: expected `srgb` or `linear`"))
    }
}

/// The sRGB electro-optical transfer function (IEC 61966-2-1), for values in [0, 1].
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// The inverse of [`srgb_to_linear`]; clamps to [0, 1].
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// `round(255 · linear_to_srgb(v))`, the definition [`Encoding::encode_u8`] reproduces.
fn srgb_u8_by_formula(v: f32) -> u8 {
    (linear_to_srgb(v) * 255.0).round() as u8
}

/// Buckets of the coarse table: each spans at most two output levels (the steepest part of the
/// curve, the linear segment, rises 12.92 · 255 / 4096 ≈ 0.8 levels per bucket).
const SRGB_U8_BUCKETS: usize = 4096;

/// 8-bit sRGB quantisation by table. `thresholds[i]` (1 ≤ i ≤ 255) is the smallest `f32` whose
/// [`srgb_u8_by_formula`] is at least `i`, found by bisection over the bit patterns of [0, 1]
/// (the formula is monotone there); a value's level is the `i` with
/// `thresholds[i] ≤ v < thresholds[i + 1]`, searched from its bucket's level, so the result is
/// the formula's exactly.
struct SrgbU8Table {
    thresholds: [f32; 257],
    bucket_levels: Vec<u8>,
}

fn srgb_u8_table() -> &'static SrgbU8Table {
    static TABLE: std::sync::OnceLock<SrgbU8Table> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let mut thresholds = [0f32; 257];
        thresholds[0] = f32::NEG_INFINITY;
        thresholds[256] = f32::INFINITY;
        for (level, threshold) in thresholds.iter_mut().enumerate().take(256).skip(1) {
            // Invariant: formula(lo) < level ≤ formula(hi), over positive f32 bit patterns.
            let (mut lo, mut hi) = (0f32.to_bits(), 1f32.to_bits());
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if usize::from(srgb_u8_by_formula(f32::from_bits(mid))) >= level {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            *threshold = f32::from_bits(hi);
        }
        let bucket_levels = (0..=SRGB_U8_BUCKETS)
            .map(|b| srgb_u8_by_formula(b as f32 / SRGB_U8_BUCKETS as f32))
            .collect();
        SrgbU8Table {
            thresholds,
            bucket_levels,
        }
    })
}

impl SrgbU8Table {
    #[inline]
    fn encode(&self, v: f32) -> u8 {
        // Also NaN, as the formula gives it.
        if v.is_nan() || v <= 0.0 {
            return 0;
        }
        if v >= 1.0 {
            return 255;
        }
        // 0 < v < 1 here: the product truncates alike through i32, whose conversion is one
        // instruction where `as usize` takes a branchy sequence (it was half this function).
        let bucket = (v * SRGB_U8_BUCKETS as f32) as i32 as usize;
        let level = usize::from(self.bucket_levels[bucket]);
        // A bucket spans at most two levels and the product's rounding moves `v` by at most
        // one bucket edge, so the level is at most one step away: two comparisons, no loop
        // (whose branches, taken at random on image data, cost more than the table saves).
        (level + usize::from(v >= self.thresholds[level + 1])
            - usize::from(v < self.thresholds[level])) as u8
    }
}

/// Rec. 709 luminance of linear RGB.
#[inline]
pub fn luminance(rgb: [f32; 3]) -> f32 {
    0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_driven_8_bit_srgb_encoding_equals_the_formula_for_every_tested_value() {
        // Every 97th f32 of [0, 1] and every f32 within 64 ulps of each level's threshold,
        // plus values outside [0, 1] and NaN.
        let one = 1f32.to_bits();
        let near_thresholds = srgb_u8_table().thresholds[1..256]
            .iter()
            .flat_map(|t| t.to_bits().saturating_sub(64)..(t.to_bits() + 64).min(one + 1));
        for bits in (0..=one).step_by(97).chain(near_thresholds) {
            let v = f32::from_bits(bits);
            assert_eq!(Encoding::Srgb.encode_u8(v), srgb_u8_by_formula(v), "{v:e}");
        }
        for v in [
            -1.0,
            -0.0,
            1.0,
            1.5,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ] {
            assert_eq!(Encoding::Srgb.encode_u8(v), srgb_u8_by_formula(v), "{v}");
        }
        // IEC 61966-2-1 at a few levels, from the standard's formula in f64.
        for level in [1u8, 10, 100, 200, 254] {
            let stored = f64::from(level) / 255.0;
            let linear = if stored <= 0.04045 {
                stored / 12.92
            } else {
                ((stored + 0.055) / 1.055).powf(2.4)
            };
            assert_eq!(Encoding::Srgb.encode_u8(linear as f32), level);
        }
    }

    #[test]
    fn srgb_round_trips_and_meets_the_standard_at_its_breakpoint() {
        for i in 0..=255 {
            let v = i as f32 / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(v)) - v).abs() < 1e-5, "{v}");
        }
        // IEC 61966-2-1: the linear segment ends at 0.04045 ↔ 0.0031308.
        assert!((srgb_to_linear(0.04045) - 0.003_130_8).abs() < 1e-6);
        assert_eq!(Encoding::Srgb.encode_u8(1.0), 255);
        assert_eq!(Encoding::Linear.encode_u16(0.5), 32768);
        assert_eq!("linear".parse::<Encoding>(), Ok(Encoding::Linear));
        assert!("sRGB"
            .parse::<Encoding>()
            .unwrap_err()
            .contains("`srgb` or `linear`"));
    }
}
