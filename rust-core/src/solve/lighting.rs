//! The light model prepared for the solver's per-row evaluation: distant lights' constant
//! irradiance vectors with their pseudo-inverse `L⁺ = (LᵀL)⁻¹Lᵀ` (Woodham 1980), or near-field
//! LEDs' positions with the falloff normalisation of [`crate::lights`], in f32.

use nalgebra::{Dyn, OMatrix, U3};

use crate::lights::LightModel;

/// The light model prepared for per-row evaluation.
pub(super) enum Lighting {
    /// Constant irradiance vectors and the pseudo-inverse `L⁺` (row k holds column k of `L⁺`).
    Distant {
        vectors: Vec<[f32; 3]>,
        pseudo_inverse: Vec<[f32; 3]>,
    },
    /// LED positions (mm) and `|P|²` (the falloff normalisation of [`crate::lights`]) times the
    /// LED's relative intensity.
    Point { positions: Vec<([f32; 3], f32)> },
}

impl Lighting {
    pub(super) fn new(model: &LightModel) -> Self {
        match model {
            LightModel::Distant { directions } => {
                let l = OMatrix::<f64, Dyn, U3>::from_fn(directions.len(), |k, c| directions[k][c]);
                let pinv = (l.transpose() * &l)
                    .try_inverse()
                    .expect("conditioning checked when the capture was built")
                    * l.transpose();
                Lighting::Distant {
                    vectors: directions
                        .iter()
                        .map(|d| [d.x as f32, d.y as f32, d.z as f32])
                        .collect(),
                    pseudo_inverse: (0..directions.len())
                        .map(|k| {
                            [
                                pinv[(0, k)] as f32,
                                pinv[(1, k)] as f32,
                                pinv[(2, k)] as f32,
                            ]
                        })
                        .collect(),
                }
            }
            near_field => {
                let leds = near_field
                    .point_leds()
                    .expect("near-field lights have point LEDs");
                Lighting::Point {
                    positions: leds
                        .positions_mm
                        .iter()
                        .zip(&leds.intensities)
                        .map(|(p, intensity)| {
                            (
                                [p.x as f32, p.y as f32, p.z as f32],
                                (p.norm_squared() * intensity) as f32,
                            )
                        })
                        .collect(),
                }
            }
        }
    }

    pub(super) fn count(&self) -> usize {
        match self {
            Lighting::Distant { vectors, .. } => vectors.len(),
            Lighting::Point { positions } => positions.len(),
        }
    }

    /// Each light's direction (not normalised): the distant vector, or an LED's position seen
    /// from the centre of the field.
    pub(super) fn directions(&self) -> Vec<[f32; 3]> {
        match self {
            Lighting::Distant { vectors, .. } => vectors.clone(),
            Lighting::Point { positions } => positions.iter().map(|(p, _)| *p).collect(),
        }
    }
}
