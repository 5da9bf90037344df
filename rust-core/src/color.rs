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

    /// Linear intensity → 8-bit sample (clamped, rounded).
    #[inline]
    pub fn encode_u8(self, linear: f32) -> u8 {
        (self.encode(linear) * 255.0).round() as u8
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

/// Rec. 709 luminance of linear RGB.
#[inline]
pub fn luminance(rgb: [f32; 3]) -> f32 {
    0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
}

#[cfg(test)]
mod tests {
    use super::*;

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
