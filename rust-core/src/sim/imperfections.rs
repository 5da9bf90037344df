//! What a real device adds to the light model: LED brightness differences, the LEDs' emission
//! lobe and lens vignetting — what the flat field corrects.

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::lights::SamplePlane;
use crate::rng::hash_signed;

/// What real LEDs and optics add to the light model — what a flat field
/// ([`crate::capture::flat_field`]) corrects. The default adds nothing.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LedResponse {
    /// LED `k` shines `1 + gain_spread·u_k` times its nominal intensity, `u_k` uniform in
    /// `[−1, 1)` from `seed` and `k`.
    pub gain_spread: f64,
    /// Point LEDs emit `∝ cos^m θ`, θ from their axis (straight down, −z); 0 = isotropic.
    pub lobe_exponent: f64,
    /// The lens passes `1 − vignetting·(r / r_corner)²` of the light at distance r from the
    /// optical axis: `vignetting` is the loss at the image corners.
    pub vignetting: f64,
    /// Seed of the LED gains.
    pub seed: u64,
}

impl LedResponse {
    /// Brightness factor of LED `k`.
    pub fn gain(&self, k: usize) -> f64 {
        1.0 + self.gain_spread * hash_signed(&[self.seed, k as u64, 0x006C_6564])
    }

    /// Emission factor of a point LED at `position` toward `point`.
    pub(crate) fn lobe(&self, position: &Vector3<f64>, point: &Vector3<f64>) -> f64 {
        if self.lobe_exponent == 0.0 {
            return 1.0;
        }
        let to_point = point - position;
        (-to_point.z / to_point.norm())
            .max(0.0)
            .powf(self.lobe_exponent)
    }

    pub(crate) fn vignette(&self, plane: &SamplePlane, x: f64, y: f64) -> f64 {
        let corner = 0.5 * plane.pixel_size_mm * (plane.width as f64).hypot(plane.height as f64);
        1.0 - self.vignetting * (x * x + y * y) / (corner * corner)
    }

    pub(crate) fn validate(&self) -> Result<()> {
        let ok = (0.0..1.0).contains(&self.gain_spread)
            && self.lobe_exponent.is_finite()
            && self.lobe_exponent >= 0.0
            && (0.0..1.0).contains(&self.vignetting);
        if ok {
            Ok(())
        } else {
            Err(Error::parameter(
                "led response",
                format!(
                    "{self:?}: expected gain spread and vignetting in [0, 1), lobe exponent ≥ 0"
                ),
            ))
        }
    }
}
