//! [`Reflectance`]: the per-pixel specular maps a [`super::Texture`] may carry beside its albedo
//! (the diffuse colour) — the reflectance at normal incidence `F₀` and glTF's perceptual
//! roughness `r` of one white GGX lobe per pixel, and, for a measured texture, how far each
//! pixel's own observations determined them. The model, the fit and the fallback where the
//! observations do not determine the lobe are [`crate::reflectance`]'s.
//!
//! Units: `F₀` is a reflectance in 0..=1 (0.04 for common dielectrics); `r` is glTF 2.0's
//! `roughnessFactor` convention, in [`MIN_ROUGHNESS`]..=1, with the GGX width `α = r²`.

use crate::error::{Error, Result};
use crate::grid::Grid;

/// Smallest roughness a map holds: below it the lobe is narrower than any measurement or
/// renderer resolves (three.js clamps at 0.0525, Blender at 0).
pub const MIN_ROUGHNESS: f32 = 0.02;

/// Per-pixel specular maps of a texture (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Reflectance {
    specular: Grid<f32>,
    roughness: Grid<f32>,
    confidence: Option<Grid<f32>>,
}

impl Reflectance {
    /// Joins the maps: `specular` (`F₀`, clamped to 0..=1), `roughness` (clamped to
    /// [`MIN_ROUGHNESS`]..=1) and, for a measured texture, `confidence` (0..=1) — one grid size.
    /// Non-finite values are refused naming the map.
    pub fn new(
        specular: Grid<f32>,
        roughness: Grid<f32>,
        confidence: Option<Grid<f32>>,
    ) -> Result<Reflectance> {
        let size = (specular.width(), specular.height());
        let mut maps = vec![("roughness", &roughness)];
        maps.extend(confidence.as_ref().map(|c| ("reflectance confidence", c)));
        for (name, map) in maps {
            if (map.width(), map.height()) != size {
                return Err(Error::parameter(
                    name,
                    format!(
                        "is {}×{} but the specular map is {}×{}: the reflectance maps share one grid",
                        map.width(),
                        map.height(),
                        size.0,
                        size.1
                    ),
                ));
            }
        }
        let mut all = vec![("specular", &specular), ("roughness", &roughness)];
        all.extend(confidence.as_ref().map(|c| ("reflectance confidence", c)));
        for (name, map) in all {
            if let Some(at) = map.as_slice().iter().position(|v| !v.is_finite()) {
                return Err(Error::parameter(
                    name,
                    format!(
                        "has a non-finite value at column {}, row {}",
                        at % size.0.max(1),
                        at / size.0.max(1)
                    ),
                ));
            }
        }
        Ok(Reflectance {
            specular: specular.map(|&f| f.clamp(0.0, 1.0)),
            roughness: roughness.map(|&r| r.clamp(MIN_ROUGHNESS, 1.0)),
            confidence: confidence.map(|c| c.map(|&v| v.clamp(0.0, 1.0))),
        })
    }

    /// One lobe everywhere (no confidence): `F₀` and roughness as [`Reflectance::new`] clamps
    /// them.
    pub fn uniform(
        (width, height): (usize, usize),
        f0: f32,
        roughness: f32,
    ) -> Result<Reflectance> {
        Reflectance::new(
            Grid::filled(width, height, f0),
            Grid::filled(width, height, roughness),
            None,
        )
    }

    /// `F₀`, the reflectance at normal incidence, 0..=1.
    pub fn specular(&self) -> &Grid<f32> {
        &self.specular
    }

    /// glTF perceptual roughness `r` (`α = r²`).
    pub fn roughness(&self) -> &Grid<f32> {
        &self.roughness
    }

    /// How far each pixel's own observations determined its lobe, 0..=1 (below 0.5 the lobe is
    /// the fallback's; [`crate::reflectance`]); `None` for a texture that was not measured
    /// (remixed, simulated).
    pub fn confidence(&self) -> Option<&Grid<f32>> {
        self.confidence.as_ref()
    }

    /// `(columns, rows)`.
    pub fn size(&self) -> (usize, usize) {
        (self.specular.width(), self.specular.height())
    }

    /// The maps without their confidence (what a remix makes of them).
    pub fn without_confidence(mut self) -> Reflectance {
        self.confidence = None;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_clamped_to_their_ranges_and_sizes_must_agree() {
        let maps = Reflectance::new(
            Grid::from_vec(3, 1, vec![-0.1, 0.5, 1.5]).unwrap(),
            Grid::from_vec(3, 1, vec![0.0, 0.4, 2.0]).unwrap(),
            Some(Grid::from_vec(3, 1, vec![-1.0, 0.3, 9.0]).unwrap()),
        )
        .unwrap();
        assert_eq!(maps.specular().as_slice(), &[0.0, 0.5, 1.0]);
        assert_eq!(maps.roughness().as_slice(), &[MIN_ROUGHNESS, 0.4, 1.0]);
        assert_eq!(maps.confidence().unwrap().as_slice(), &[0.0, 0.3, 1.0]);
        let error = Reflectance::new(Grid::filled(3, 2, 0.0), Grid::filled(2, 3, 0.5), None)
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("roughness") && error.contains("2×3"),
            "{error}"
        );
        let error = Reflectance::new(
            Grid::filled(2, 2, 0.0),
            Grid::from_vec(2, 2, vec![0.5, 0.5, f32::NAN, 0.5]).unwrap(),
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(error.contains("column 0, row 1"), "{error}");
    }
}
