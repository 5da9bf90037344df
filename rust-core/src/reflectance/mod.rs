//! Measured reflectance for rendering: per pixel, a diffuse colour and one white GGX specular
//! lobe — the reflectance at normal incidence `F₀` and glTF's perceptual roughness `r` — fitted
//! to a capture's observations after photometric stereo has solved the normals ([`fit`]), with a
//! confidence and a fallback where the observations do not determine the lobe; and the renderer
//! of such a material under any lights ([`render`]).
//!
//! # Model
//!
//! For light `k` with irradiance vector `s_k = E_k l_k` at the pixel ([`crate::lights`]), unit
//! normal `n`, orthographic view `v = (0, 0, 1)` and half vector `h_k = (l_k + v)/|l_k + v|`, the
//! linear intensity of colour channel `c` is
//!
//! ```text
//! I_kc = ρ_c · max(0, s_k·n) + E_k · π D(n·h_k) G₂(n·l_k, n·v) F(v·h_k) / (4 n·v)
//! D(c) = α² / (π (c² (α² − 1) + 1)²)                      GGX / Trowbridge–Reitz
//! G₂   = 1 / (1 + Λ(n·l) + Λ(n·v)),  Λ(cos θ) = (√(1 + α² tan²θ) − 1) / 2   Smith, height-correlated
//! F(c) = F₀ + (1 − F₀)(1 − c)⁵                               Schlick, F₉₀ = 1
//! α    = r²
//! ```
//!
//! (Trowbridge & Reitz, JOSA 65(5), 1975; Walter, Marschner, Li & Torrance, "Microfacet models
//! for refraction through rough surfaces", EGSR 2007; Heitz, "Understanding the
//! masking-shadowing function in microfacet-based BRDFs", JCGT 3(2), 2014; Schlick, Computer
//! Graphics Forum 13(3), 1994.) This is `E (n·l)` times `π` times glTF 2.0's dielectric BRDF
//! `ρ/π + F D V` (Appendix B, `V = G₂/(4 (n·l)(n·v))`) without the `(1 − F)` weighting of the
//! diffuse term — the form three.js, Blender and Rhino evaluate for direct light — so a renderer
//! given `baseColorFactor = ρ`, `roughnessFactor = r`, `metallicFactor = 0` and
//! `F₀ = 0.04 · specularColorFactor` (`KHR_materials_specular`, `specularFactor = 1`) and a
//! directional light of intensity `π E` draws these intensities. `r` *is* glTF's
//! `roughnessFactor`: no conversion. The lobe's peak radiance per unit irradiance (a facet lit and
//! seen along its normal) is `F₀/(4α²)` ([`Lobe::peak_weight`]), the meaning of a Blinn–Phong
//! strength; a Blinn–Phong lobe of exponent `s` has about the width of `α = √(2/(s + 2))`
//! ([`Lobe::from_blinn_phong`]). The lobe is white: the illuminant's colour, which a
//! white-balanced camera records as grey.
//!
//! # Fit, confidence, fallback
//!
//! See [`fit`]: per pixel, the lobe (`F₀`, `r`) and the grey diffuse `ρ` by least squares over the
//! unshadowed observations with the normal fixed; its confidence from the significance of the
//! lobe against Lambertian shading and the precision of `r`; pixels whose own observations do not
//! determine the lobe take the median lobe of the confident pixels around them, or the
//! material's, or the solver's shared lobe, or none (matte).

pub mod fit;
mod kernel;
mod model;
pub mod render;

pub use fit::{fit, FitSummary, Fitted, MaterialLobe};
pub use model::{Lobe, DIELECTRIC_F0};
pub use render::render;

use nalgebra::Vector3;

use crate::lights::{point_irradiance_at, LightModel};

/// The lights of a [`LightModel`] in the form evaluated per pixel.
#[derive(Debug, Clone)]
pub(crate) enum Emitters {
    /// Unit directions.
    Distant(Vec<Vector3<f64>>),
    /// Point LEDs: position (mm) and relative intensity.
    Points(Vec<(Vector3<f64>, f64)>),
}

impl Emitters {
    pub(crate) fn new(lights: &LightModel) -> Emitters {
        match (lights, lights.point_leds()) {
            (LightModel::Distant { directions }, _) => Emitters::Distant(directions.clone()),
            (_, leds) => {
                let leds = leds.expect("near-field lights have point LEDs");
                Emitters::Points(
                    leds.positions_mm
                        .into_iter()
                        .zip(leds.intensities)
                        .collect(),
                )
            }
        }
    }

    pub(crate) fn len(&self) -> usize {
        match self {
            Emitters::Distant(d) => d.len(),
            Emitters::Points(p) => p.len(),
        }
    }

    /// Irradiance vector of light `k` at the point `(x, y, z)` mm: the model of
    /// [`crate::lights`] (isotropic LEDs with inverse-square falloff, 1 at the image centre).
    #[inline]
    pub(crate) fn irradiance(&self, k: usize, point: &Vector3<f64>) -> [f32; 3] {
        let s = match self {
            Emitters::Distant(directions) => directions[k],
            Emitters::Points(points) => {
                let (position, intensity) = &points[k];
                point_irradiance_at(position, point) * *intensity
            }
        };
        [s.x as f32, s.y as f32, s.z as f32]
    }
}
