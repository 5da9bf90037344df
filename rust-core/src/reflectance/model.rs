//! The reflectance model of [`super`]: Lambertian diffuse plus one white GGX lobe with
//! Schlick's Fresnel (`F₉₀ = 1`) and the height-correlated Smith masking–shadowing — the
//! dielectric BRDF of glTF 2.0's metallic-roughness material (Appendix B) without its diffuse
//! Fresnel weighting — in the units of the photometric-stereo images (`I = ρ s·n` for a
//! Lambertian surface, [`crate::lights`]).

use crate::texture::reflectance::MIN_ROUGHNESS;

/// One specular lobe: `F₀` and glTF perceptual roughness `r` (`α = r²`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lobe {
    /// Reflectance at normal incidence, 0..=1.
    pub f0: f32,
    /// glTF perceptual roughness, [`MIN_ROUGHNESS`]..=1.
    pub roughness: f32,
}

/// `F₀` of common dielectrics (refractive index 1.5): glTF's default.
pub const DIELECTRIC_F0: f32 = 0.04;

impl Lobe {
    /// No specular reflection at normal incidence, fully rough: a matte surface.
    pub const MATTE: Lobe = Lobe {
        f0: 0.0,
        roughness: 1.0,
    };

    /// GGX `α = r²`.
    pub fn alpha(&self) -> f32 {
        self.roughness * self.roughness
    }

    /// The lobe's peak radiance per unit irradiance — a facet whose normal is the half vector,
    /// lit and seen along it (`n = l = v`, `F = F₀`, `G₂ = 1`): `F₀ / (4α²)`. This is the
    /// meaning of a Blinn–Phong strength `k_s` (`k_s E (n·h)^s` peaks at `k_s E`).
    pub fn peak_weight(&self) -> f32 {
        let alpha = self.alpha();
        self.f0 / (4.0 * alpha * alpha)
    }

    /// The lobe of peak `weight` ([`Lobe::peak_weight`]) and roughness `roughness`.
    pub fn from_peak_weight(weight: f32, roughness: f32) -> Lobe {
        let alpha = roughness * roughness;
        Lobe {
            f0: (4.0 * alpha * alpha * weight).clamp(0.0, 1.0),
            roughness: roughness.clamp(MIN_ROUGHNESS, 1.0),
        }
    }

    /// The GGX lobe of about the width and the same peak as the Blinn–Phong lobe
    /// `strength · E · (n·h)^shininess`: `α = √(2/(shininess + 2))` (Walter, Marschner, Li &
    /// Torrance 2007, §5.2), `F₀ = 4α² · strength`.
    pub fn from_blinn_phong(strength: f32, shininess: f32) -> Lobe {
        let alpha = (2.0 / (shininess.max(0.0) + 2.0)).sqrt();
        Lobe::from_peak_weight(strength, alpha.sqrt())
    }

    /// Specular radiance of irradiance `irradiance` arriving along the unit `l` at the unit
    /// normal `n`, seen along `v = (0, 0, 1)`: `E · π D G₂ F / (4 n·v)`; 0 where the light or
    /// the view is behind the facet.
    pub fn radiance(&self, irradiance: f32, n: [f32; 3], l: [f32; 3]) -> f32 {
        let Some(geometry) = Geometry::new(n, l) else {
            return 0.0;
        };
        let alpha = self.alpha();
        let shape = geometry.shape(alpha * alpha);
        irradiance * shape * (self.f0 + (1.0 - self.f0) * geometry.schlick)
    }
}

/// What the lobe needs of one light at one normal (view `(0, 0, 1)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Geometry {
    /// `(n·h)²`, `h` the unit half vector of `l` and the view.
    pub(crate) nh2: f32,
    /// `tan²` of the light's angle from the normal, `(1 − (n·l)²)/(n·l)²`.
    pub(crate) tan2_l: f32,
    /// `tan²` of the view's angle from the normal.
    pub(crate) tan2_v: f32,
    /// `n·v = n_z`.
    pub(crate) nv: f32,
    /// Schlick's `(1 − v·h)⁵`.
    pub(crate) schlick: f32,
}

impl Geometry {
    /// `None` where `n·l ≤ 0` or `n·v ≤ 0`.
    #[inline]
    pub(crate) fn new(n: [f32; 3], l: [f32; 3]) -> Option<Geometry> {
        let nl = n[0] * l[0] + n[1] * l[1] + n[2] * l[2];
        let nv = n[2];
        if nl <= 0.0 || nv <= 0.0 {
            return None;
        }
        let sum = [l[0], l[1], l[2] + 1.0];
        let length2 = sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2];
        if length2 < 1e-12 {
            return None;
        }
        let inverse = 1.0 / length2.sqrt();
        let nh = ((n[0] * sum[0] + n[1] * sum[1] + n[2] * sum[2]) * inverse).max(0.0);
        let vh = (sum[2] * inverse).clamp(0.0, 1.0);
        Some(Geometry {
            nh2: nh * nh,
            tan2_l: tan2(nl),
            tan2_v: tan2(nv),
            nv,
            schlick: (1.0 - vh).powi(5),
        })
    }

    /// `π D(n·h) G₂ / (4 n·v)` for `α² = alpha2`: the lobe's radiance per unit irradiance and
    /// unit Fresnel factor.
    #[inline]
    pub(crate) fn shape(&self, alpha2: f32) -> f32 {
        lobe_shape(alpha2, self.nh2, self.tan2_l, self.tan2_v, self.nv)
    }
}

/// `tan²θ` from `cos θ > 0`.
#[inline]
pub(crate) fn tan2(cos: f32) -> f32 {
    ((1.0 - cos * cos) / (cos * cos)).max(0.0)
}

/// `π D G₂ / (4 n·v)` with the GGX `D(n·h) = α²/(π((n·h)²(α² − 1) + 1)²)` and the
/// height-correlated `G₂ = 1/(1 + Λ(l) + Λ(v))`, `Λ = (√(1 + α² tan²θ) − 1)/2`.
#[inline(always)]
pub(crate) fn lobe_shape(alpha2: f32, nh2: f32, tan2_l: f32, tan2_v: f32, nv: f32) -> f32 {
    let t = nh2 * (alpha2 - 1.0) + 1.0;
    let pi_d = alpha2 / (t * t);
    let lambda_sum = 0.5 * ((1.0 + alpha2 * tan2_l).sqrt() + (1.0 + alpha2 * tan2_v).sqrt()) - 1.0;
    pi_d / ((1.0 + lambda_sum) * 4.0 * nv)
}

/// `π` times glTF's specular BRDF `F D V` with `V = G₂/(4 (n·l)(n·v))`, at `n·l`: what
/// [`Lobe::radiance`] multiplies by the irradiance `E (n·l)`; for tests against the glTF form.
#[cfg(test)]
pub(crate) fn gltf_brdf_times_pi(lobe: &Lobe, n: [f32; 3], l: [f32; 3]) -> f32 {
    use std::f32::consts::PI;
    let dot = |a: [f32; 3], b: [f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let (nl, nv) = (dot(n, l), n[2]);
    let sum = [l[0], l[1], l[2] + 1.0];
    let length = dot(sum, sum).sqrt();
    let h = sum.map(|c| c / length);
    let (nh, vh) = (dot(n, h), h[2]);
    let alpha2 = lobe.alpha() * lobe.alpha();
    let d = alpha2 / (PI * (nh * nh * (alpha2 - 1.0) + 1.0).powi(2));
    // glTF Appendix B's V_GGX, the height-correlated Smith term over 4 (n·l)(n·v).
    let v = 0.5
        / (nl * (nv * nv * (1.0 - alpha2) + alpha2).sqrt()
            + nv * (nl * nl * (1.0 - alpha2) + alpha2).sqrt());
    let f = lobe.f0 + (1.0 - lobe.f0) * (1.0 - vh).powi(5);
    PI * f * d * v
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(v: [f32; 3]) -> [f32; 3] {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|c| c / n)
    }

    #[test]
    fn the_radiance_is_gltf_s_brdf_times_the_irradiance_and_cosine() {
        let lobe = Lobe {
            f0: 0.05,
            roughness: 0.45,
        };
        for (n, l) in [
            ([0.1, -0.2, 1.0], [0.4, 0.3, 0.8]),
            ([0.0, 0.0, 1.0], [0.6, 0.0, 0.8]),
            ([-0.3, 0.1, 0.9], [-0.5, -0.5, 0.6]),
        ] {
            let (n, l) = (unit(n), unit(l));
            let nl = n[0] * l[0] + n[1] * l[1] + n[2] * l[2];
            let expected = 1.7 * nl * gltf_brdf_times_pi(&lobe, n, l);
            let got = lobe.radiance(1.7, n, l);
            assert!(
                (got - expected).abs() < 1e-5 * expected.max(1e-3),
                "{got} vs {expected}"
            );
        }
    }

    #[test]
    fn the_peak_weight_is_the_radiance_at_normal_incidence() {
        let lobe = Lobe {
            f0: 0.04,
            roughness: 0.5,
        };
        let peak = lobe.radiance(1.0, [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]);
        assert!((peak - lobe.peak_weight()).abs() < 1e-6, "{peak}");
        // F₀/(4α²) with α = 0.25.
        assert!((lobe.peak_weight() - 0.16).abs() < 1e-6);
        let back = Lobe::from_peak_weight(lobe.peak_weight(), 0.5);
        assert!((back.f0 - 0.04).abs() < 1e-7);
    }

    #[test]
    fn blinn_phong_converts_to_the_walter_width_and_the_same_peak() {
        let lobe = Lobe::from_blinn_phong(0.3, 60.0);
        assert!((lobe.alpha() - (2.0f32 / 62.0).sqrt()).abs() < 1e-6);
        assert!((lobe.peak_weight() - 0.3).abs() < 1e-5);
    }

    #[test]
    fn the_radiance_is_the_simulator_s_independent_microfacet_lobe() {
        // `sim::microfacet` evaluates the same BRDF in f64, parametrised by its peak: the two
        // agree wherever the lobe is lit, for the peak F₀/(4α²).
        for (f0, roughness) in [(0.04f32, 0.5f32), (0.01, 0.3), (0.2, 0.8)] {
            let lobe = Lobe { f0, roughness };
            let reference = crate::sim::microfacet::Microfacet {
                weight: lobe.peak_weight(),
                alpha: lobe.alpha(),
                f0,
            };
            for (n, l) in [
                ([0.0, 0.0, 1.0], [0.0, 0.0, 1.0]),
                ([0.15, -0.05, 1.0], [0.5, 0.1, 0.85]),
                ([-0.3, 0.2, 0.9], [-0.7, 0.4, 0.4]),
            ] {
                let (n, l) = (unit(n), unit(l));
                let got = lobe.radiance(1.3, n, l) as f64;
                let expected = reference.radiance(1.3, n.map(f64::from), l.map(f64::from));
                assert!(
                    (got - expected).abs() <= 1e-5 * expected,
                    "F₀ {f0}, r {roughness}: {got} vs {expected}"
                );
            }
        }
    }

    #[test]
    fn nothing_is_reflected_from_behind_the_facet() {
        let lobe = Lobe {
            f0: 0.5,
            roughness: 0.3,
        };
        assert_eq!(
            lobe.radiance(1.0, [0.0, 0.0, 1.0], unit([1.0, 0.0, -0.1])),
            0.0
        );
        assert_eq!(
            lobe.radiance(1.0, unit([1.0, 0.0, -0.1]), [0.0, 0.0, 1.0]),
            0.0
        );
    }
}
