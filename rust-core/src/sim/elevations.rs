//! What a second LED elevation buys on glossy materials: rendered near-field captures of the
//! glossy cases of [`crate::sim::glossy`] (8-bit sRGB, noise σ [`NOISE_SIGMA`], cast shadows, Blinn–Phong highlights
//! of 0.3 of the albedo at shininess 60 and of 0.4 at 40, a coloured and a near-grey material)
//! under the one-ring device ([`HIGH_RING`], 8 LEDs) and the two-ring device ([`HIGH_RING`] +
//! [`LOW_RING`], 16 LEDs; and, to tell the second elevation from the doubled LED count, 16 LEDs
//! on the high ring), reconstructed by the existing solvers and compared with the render's
//! ground truth ([`measure`]; `microtexture eval-diligent --rings`).
//!
//! **Why a second elevation.** With every LED at one zenith angle θ, a highlight term that is
//! about the same in every image adds the same amount to each observation; in the least-squares
//! system `I_k = s_k·b` that is indistinguishable from a larger `b_z` (the `s_k` share their z
//! component), so the normal tilts toward the camera and the heights flatten or bow. LEDs at a
//! second θ break that: a constant offset no longer fits `s_k·b` for both rings. Besides, a
//! Blinn–Phong highlight peaks where `n` is the half vector of `l` and the view, tilted θ/2
//! toward the LED: the high ring (θ = 27°) lights highlights on facets tilted ~13° — the slopes
//! of a micro-texture — while the low ring's (θ = 50°) fall on facets tilted ~25°, which are few,
//! so its images are mostly diffuse.
//!
//! **Geometry.** [`LOW_RING`]: 8 LEDs at radius 12 mm, 10 mm above the sample (elevation 39.8°
//! against the high ring's 62.9°), azimuths offset by 22.5° so the 16 LEDs interleave. The
//! radius clears the field of view (9.6 × 7.2 mm at 640 × 480 and 15 µm/px: corners 6 mm from
//! the axis) and a lens tube, and stays close enough for a strong signal (the LEDs are 15.6 mm
//! from the centre against 22.5 mm for the high ring). Lower (elevation ≲ 30°) would cast long
//! shadows across the relief and light the field very unevenly (1/r² over a 12 mm lever).
//!
//! **Materials and measures** are those of [`super::glossy`] (its materials,
//! [`super::glossy::GLOSSES`], noise, border and integration); only the lights change
//! ([`Device`]).

use crate::error::Result;
use crate::lights::{LightModel, Ring};
use crate::sim::glossy::{self, Gloss, GlossyMeasurement, Material};
use crate::solve::Solver;

/// The drawn ring of the one-ring scanner: 8 LEDs at radius 10.25 mm, 20 mm above the sample.
pub const HIGH_RING: Ring = Ring {
    count: 8,
    radius_mm: 10.25,
    height_mm: 20.0,
    first_azimuth_deg: 0.0,
};

/// The second, lower and wider ring of the two-ring scanner (see the module doc).
pub const LOW_RING: Ring = Ring {
    count: 8,
    radius_mm: 12.0,
    height_mm: 10.0,
    first_azimuth_deg: 22.5,
};

/// The LED geometries compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Device {
    /// [`HIGH_RING`] alone: 8 LEDs at one elevation.
    OneRing,
    /// The control: 16 LEDs on [`HIGH_RING`], so as many images as [`Device::TwoRings`] but
    /// one elevation.
    SixteenOnOneRing,
    /// [`HIGH_RING`] and [`LOW_RING`]: 16 LEDs at two elevations.
    TwoRings,
}

impl Device {
    /// Every device, in table order.
    pub const ALL: [Device; 3] = [Device::OneRing, Device::SixteenOnOneRing, Device::TwoRings];

    /// The device's light model.
    pub fn lights(self) -> LightModel {
        match self {
            Device::OneRing => LightModel::Ring(HIGH_RING),
            Device::SixteenOnOneRing => LightModel::Ring(Ring {
                count: 16,
                ..HIGH_RING
            }),
            Device::TwoRings => LightModel::Rings(vec![HIGH_RING, LOW_RING]),
        }
    }
}

/// Renders `material` with `gloss` under `device` at `size` ([`glossy::spec`] with the device's
/// lights) and reconstructs it with each of `solvers` ([`glossy::evaluate_spec`]).
pub fn measure(
    material: Material,
    gloss: Gloss,
    device: Device,
    size: (usize, usize),
    solvers: &[Solver],
) -> Result<Vec<GlossyMeasurement>> {
    let spec = crate::sim::capture_folder::CaptureSpec {
        lights: device.lights(),
        ..glossy::spec(material, gloss, size)
    };
    glossy::evaluate_spec(&spec, &glossy::case(material, gloss), solvers)
}
