//! Light models: distant lights (one direction each) and near-field point LEDs on one ring, on
//! several rings at different elevations, or at calibrated positions.
//!
//! Frame (the project's convention, `docs/reference/capture.md`): x = image columns (right), y = image up, z = toward the camera; light
//! directions point from the surface to the light. The sample plane is z = 0 and the optical axis
//! meets it at the image centre, so pixel `(col, row)` of a `W × H` image lies at
//! `x = (col + 0.5 − W/2)·Δ`, `y = (H/2 − row − 0.5)·Δ` millimetres (Δ = pixel size).
//!
//! Each model yields, per pixel and light, an *irradiance vector* `s = E·l`: the unit direction `l`
//! scaled by the relative irradiance `E`, so that the Lambertian image is `I = ρ · max(0, s·n)`
//! (Woodham 1980). Distant lights have `E = 1`. A point LED at `P` seen from surface point `X` has
//! `l = (P − X)/|P − X|` and inverse-square falloff `E = (|P| / |P − X|)²`, normalised to 1 at the
//! image centre, so albedo keeps the same meaning in both models (the LED is taken as isotropic).

use nalgebra::{Matrix3, Vector3};

/// Where the lights are, in the frame above: the one light-model type, from the manifest to the
/// solvers and the renderer. It keeps the form the manifest states (a parametric ring stays a
/// ring), so it writes back unchanged.
#[derive(Debug, Clone, PartialEq)]
pub enum LightModel {
    /// Lights at infinity.
    Distant {
        /// Unit directions from the surface toward each light.
        directions: Vec<Vector3<f64>>,
    },
    /// The parametric near-field LED ring; its LEDs have nominal intensity.
    Ring(Ring),
    /// Several parametric rings (e.g. one high and one low, so the LEDs stand at two
    /// elevations); LEDs numbered ring after ring, each ring's from its `first_azimuth_deg`;
    /// nominal intensity.
    Rings(Vec<Ring>),
    /// Calibrated point LEDs (near field): positions in mm relative to the optical axis at the
    /// sample plane, and each LED's relative intensity (1 = nominal), which scales its
    /// irradiance.
    Points {
        /// LED positions, mm.
        positions_mm: Vec<Vector3<f64>>,
        /// Relative intensity of each LED (1 = nominal).
        intensities: Vec<f64>,
    },
}

/// Point LEDs resolved from a [`LightModel`]: positions (mm) and relative intensities.
#[derive(Debug, Clone, PartialEq)]
pub struct PointLeds {
    /// LED positions, mm.
    pub positions_mm: Vec<Vector3<f64>>,
    /// Relative intensity of each LED (1 = nominal).
    pub intensities: Vec<f64>,
}

/// The parametric LED ring of `capture.json`: `count` LEDs at azimuth
/// `first_azimuth_deg + 360·k/count` (counter-clockwise from +x), `radius_mm` from the optical
/// axis and `height_mm` above the sample plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ring {
    /// Number of LEDs.
    pub count: usize,
    /// Distance of the LEDs from the optical axis, mm.
    pub radius_mm: f64,
    /// Height of the LEDs above the sample plane, mm.
    pub height_mm: f64,
    /// Azimuth of LED 0, degrees counter-clockwise from +x.
    pub first_azimuth_deg: f64,
}

impl Ring {
    /// LED positions in mm, in ring order.
    pub fn positions_mm(&self) -> Vec<Vector3<f64>> {
        (0..self.count).map(|k| self.position_mm(k)).collect()
    }

    /// Position of LED `k` in mm.
    pub fn position_mm(&self, k: usize) -> Vector3<f64> {
        let azimuth = (self.first_azimuth_deg + 360.0 * k as f64 / self.count as f64).to_radians();
        Vector3::new(
            self.radius_mm * azimuth.cos(),
            self.radius_mm * azimuth.sin(),
            self.height_mm,
        )
    }
}

/// Where a pixel centre lies on the sample plane, in mm (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SamplePlane {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Object-space size of one pixel, mm.
    pub pixel_size_mm: f64,
}

impl SamplePlane {
    /// `(x, y)` in mm of the centre of pixel `(col, row)`.
    pub fn position_mm(&self, col: usize, row: usize) -> (f64, f64) {
        (
            (col as f64 + 0.5 - self.width as f64 / 2.0) * self.pixel_size_mm,
            (self.height as f64 / 2.0 - row as f64 - 0.5) * self.pixel_size_mm,
        )
    }
}

impl LightModel {
    /// Number of lights (= images).
    pub fn len(&self) -> usize {
        match self {
            LightModel::Distant { directions } => directions.len(),
            LightModel::Ring(ring) => ring.count,
            LightModel::Rings(rings) => rings.iter().map(|ring| ring.count).sum(),
            LightModel::Points { positions_mm, .. } => positions_mm.len(),
        }
    }

    /// The point LEDs of a near-field model (a ring's at nominal intensity); `None` for
    /// distant lights.
    pub fn point_leds(&self) -> Option<PointLeds> {
        match self {
            LightModel::Distant { .. } => None,
            LightModel::Ring(ring) => Some(PointLeds {
                positions_mm: ring.positions_mm(),
                intensities: vec![1.0; ring.count],
            }),
            LightModel::Rings(rings) => Some(PointLeds {
                positions_mm: rings.iter().flat_map(Ring::positions_mm).collect(),
                intensities: vec![1.0; self.len()],
            }),
            LightModel::Points {
                positions_mm,
                intensities,
            } => Some(PointLeds {
                positions_mm: positions_mm.clone(),
                intensities: intensities.clone(),
            }),
        }
    }

    /// Whether there are no lights.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether the irradiance vectors depend on the pixel.
    pub fn is_near_field(&self) -> bool {
        !matches!(self, LightModel::Distant { .. })
    }

    /// Irradiance vector of light `k` at sample-plane point `(x_mm, y_mm)`.
    #[inline]
    pub fn irradiance(&self, k: usize, x_mm: f64, y_mm: f64) -> Vector3<f64> {
        match self {
            LightModel::Distant { directions } => directions[k],
            LightModel::Ring(ring) => point_irradiance(&ring.position_mm(k), x_mm, y_mm),
            LightModel::Rings(rings) => {
                let (ring, i) = ring_and_index(rings, k);
                point_irradiance(&rings[ring].position_mm(i), x_mm, y_mm)
            }
            LightModel::Points {
                positions_mm,
                intensities,
            } => point_irradiance(&positions_mm[k], x_mm, y_mm) * intensities[k],
        }
    }

    /// Checks that the lights determine a normal at `(x_mm, y_mm)`: at least 3 lights, and the
    /// `K × 3` matrix of irradiance vectors has rank 3 with 2-norm condition number at most
    /// [`MAX_LIGHT_CONDITION`]. Returns the condition number.
    pub fn check_conditioning(&self, x_mm: f64, y_mm: f64) -> Result<f64, String> {
        if self.len() < 3 {
            return Err(format!(
                "{} light(s) given; photometric stereo needs at least 3",
                self.len()
            ));
        }
        let gram: Matrix3<f64> = (0..self.len())
            .map(|k| {
                let s = self.irradiance(k, x_mm, y_mm);
                s * s.transpose()
            })
            .sum();
        // Singular values of L are the square roots of the eigenvalues of LᵀL.
        let eigen = gram.symmetric_eigenvalues();
        let largest = eigen.max().max(0.0).sqrt();
        let smallest = eigen.min().max(0.0).sqrt();
        if smallest <= largest * 1e-9 {
            return Err("the light directions are coplanar (rank < 3)".to_string());
        }
        let condition = largest / smallest;
        if condition > MAX_LIGHT_CONDITION {
            return Err(format!(
                "the light matrix has condition number {condition:.1} (at most {MAX_LIGHT_CONDITION} \
                 is accepted): the directions are nearly coplanar, so noise would be amplified \
                 that many times in the normals"
            ));
        }
        Ok(condition)
    }
}

/// Which ring of `rings` light `k` belongs to, and its index on that ring (LEDs are numbered
/// ring after ring). `k` must be below the total count.
pub fn ring_and_index(rings: &[Ring], k: usize) -> (usize, usize) {
    let mut first = 0;
    for (r, ring) in rings.iter().enumerate() {
        if k < first + ring.count {
            return (r, k - first);
        }
        first += ring.count;
    }
    panic!("light {k} of {first} on the rings")
}

/// Irradiance vector of an isotropic point LED at `position` seen from `(x, y, 0)` on the
/// sample plane (the solver's model).
#[inline]
pub fn point_irradiance(position: &Vector3<f64>, x_mm: f64, y_mm: f64) -> Vector3<f64> {
    point_irradiance_at(position, &Vector3::new(x_mm, y_mm, 0.0))
}

/// Irradiance vector of an isotropic point LED at `position` seen from the 3D point `point`
/// (mm): `l·E` with `l = d/|d|`, `E = |P|²/|d|²`, `d = P − point`.
#[inline]
pub fn point_irradiance_at(position: &Vector3<f64>, point: &Vector3<f64>) -> Vector3<f64> {
    let to_light = position - point;
    let distance_sq = to_light.norm_squared();
    to_light * (position.norm_squared() / (distance_sq * distance_sq.sqrt()))
}

/// Largest accepted 2-norm condition number of the light matrix. Relative noise in the
/// intensities is amplified up to this factor in the scaled normal; 100 rejects only light sets
/// within about a degree of coplanar (8 lights at 5° from the axis still give ≈ 16).
pub const MAX_LIGHT_CONDITION: f64 = 100.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_irradiance_matches_hand_computed_values() {
        // LED 20 mm above (3, 4) mm: at the sample point under it the light comes straight down
        // at distance 20, and |P|² = 9 + 16 + 400 = 425, so E = 425/400.
        let led = Vector3::new(3.0, 4.0, 20.0);
        let s = point_irradiance(&led, 3.0, 4.0);
        assert!((s - Vector3::new(0.0, 0.0, 425.0 / 400.0)).norm() < 1e-12);
        // At the origin the vector is the unit direction to the LED (E = 1 by normalisation).
        let s = point_irradiance(&led, 0.0, 0.0);
        assert!((s - led / 425f64.sqrt()).norm() < 1e-12);
        // At (−3, 4): d = (6, 0, 20), |d|² = 436, so E = 425/436 along d/|d|.
        let s = point_irradiance(&led, -3.0, 4.0);
        let d = Vector3::new(6.0, 0.0, 20.0);
        assert!((s - d / 436f64.sqrt() * (425.0 / 436.0)).norm() < 1e-12);
    }

    #[test]
    fn ring_leds_go_counter_clockwise_from_x_and_pixels_have_y_up() {
        let ring = Ring {
            count: 4,
            radius_mm: 10.0,
            height_mm: 20.0,
            first_azimuth_deg: 0.0,
        };
        let p = ring.positions_mm();
        assert!((p[0] - Vector3::new(10.0, 0.0, 20.0)).norm() < 1e-12);
        assert!(
            (p[1] - Vector3::new(0.0, 10.0, 20.0)).norm() < 1e-12,
            "LED 1 at +y (up)"
        );
        let plane = SamplePlane {
            width: 4,
            height: 2,
            pixel_size_mm: 0.5,
        };
        assert_eq!(
            plane.position_mm(0, 0),
            (-0.75, 0.25),
            "top-left pixel: left and up"
        );
        assert_eq!(plane.position_mm(3, 1), (0.75, -0.25));
    }

    #[test]
    fn conditioning_rejects_coplanar_and_accepts_a_ring() {
        let coplanar = LightModel::Distant {
            directions: vec![
                Vector3::new(0.6, 0.0, 0.8),
                Vector3::new(-0.6, 0.0, 0.8),
                Vector3::z(),
            ],
        };
        assert!(coplanar
            .check_conditioning(0.0, 0.0)
            .unwrap_err()
            .contains("coplanar"));
        let ring = Ring {
            count: 8,
            radius_mm: 10.25,
            height_mm: 20.0,
            first_azimuth_deg: 0.0,
        };
        let model = LightModel::Ring(ring);
        let condition = model.check_conditioning(4.8, 3.6).unwrap();
        assert!(condition > 1.0 && condition < 10.0, "{condition}");
    }
}
