//! Height fields: heights in millimetres on the pixel grid, positive toward the camera.
//!
//! Plane removal is the least-squares fit `z ≈ a + b·x + c·y` over all pixels (x, y in mm in the
//! frame of [`crate::lights`]), subtracted — the "F-operator" of ISO 25178-2 form removal for a
//! plane.
//!
//! Normals of a height field ([`HeightField::normals`]): `n ∝ (−∂z/∂x, −∂z/∂y, 1)` with y up
//! (against the row index), the derivatives by central differences `(z[c+1] − z[c−1]) / 2Δ`
//! along a row and `(z[r−1] − z[r+1]) / 2Δ` along a column; at the border either one-sided
//! first differences ([`Edges::OneSided`]) or the central difference across the wrap
//! ([`Edges::Periodic`], for a tile that repeats).

use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::lights::SamplePlane;

/// Largest accepted pixel size, mm: a metre per pixel is already no micro-texture, and bounding
/// it keeps every derived length (field size, mesh extent) finite.
pub const MAX_PIXEL_SIZE_MM: f64 = 1000.0;

/// Checks an object-space pixel size — > 0 and at most [`MAX_PIXEL_SIZE_MM`] — the one check of
/// `pixel_size_mm`, wherever one enters (a manifest, a texture, a mesh, a calibration).
pub fn check_pixel_size_mm(pixel_size_mm: f64) -> Result<f64> {
    if pixel_size_mm > 0.0 && pixel_size_mm <= MAX_PIXEL_SIZE_MM {
        Ok(pixel_size_mm)
    } else {
        Err(Error::parameter(
            "pixel_size_mm",
            format!("{pixel_size_mm} mm; must be > 0 and at most {MAX_PIXEL_SIZE_MM} mm"),
        ))
    }
}

/// How [`HeightField::normals`] differentiates at the border.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Edges {
    /// One-sided first differences on the border rows and columns.
    OneSided,
    /// The field repeats: central differences across the wrap.
    Periodic,
}

/// A height map in mm on a regular grid of `pixel_size_mm` spacing; row 0 is the image top.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightField {
    /// Heights, mm, positive toward the camera.
    pub heights_mm: Grid<f32>,
    /// Object-space size of one pixel, mm.
    pub pixel_size_mm: f64,
}

impl HeightField {
    /// Columns.
    pub fn width(&self) -> usize {
        self.heights_mm.width()
    }

    /// Rows.
    pub fn height(&self) -> usize {
        self.heights_mm.height()
    }

    /// Smallest and largest height in mm.
    pub fn range_mm(&self) -> (f32, f32) {
        self.heights_mm
            .as_slice()
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &z| {
                (lo.min(z), hi.max(z))
            })
    }

    /// Mean height in mm.
    pub fn mean_mm(&self) -> f64 {
        let data = self.heights_mm.as_slice();
        data.iter().map(|&z| z as f64).sum::<f64>() / data.len() as f64
    }

    /// The least-squares plane `(a, b, c)` of `z ≈ a + b·x + c·y`, x and y in mm with the
    /// origin at the image centre and y up.
    pub fn fit_plane(&self) -> (f64, f64, f64) {
        let plane = self.plane();
        // Centred coordinates make the normal equations diagonal.
        let (mut sz, mut sxz, mut syz, mut sxx, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for row in 0..self.height() {
            for (col, &z) in self.heights_mm.row(row).iter().enumerate() {
                let ((x, y), z) = (plane.position_mm(col, row), z as f64);
                sz += z;
                sxz += x * z;
                syz += y * z;
                sxx += x * x;
                syy += y * y;
            }
        }
        let n = (self.width() * self.height()) as f64;
        let slope = |s: f64, ss: f64| if ss > 0.0 { s / ss } else { 0.0 };
        (sz / n, slope(sxz, sxx), slope(syz, syy))
    }

    /// Subtracts the least-squares plane (see [`HeightField::fit_plane`]).
    pub fn remove_plane(&mut self) {
        let (a, b, c) = self.fit_plane();
        let (plane, w) = (self.plane(), self.width());
        for (i, z) in self.heights_mm.as_mut_slice().iter_mut().enumerate() {
            let (x, y) = plane.position_mm(i % w, i / w);
            *z -= (a + b * x + c * y) as f32;
        }
    }

    /// The sample plane of this grid (pixel positions in mm).
    pub fn plane(&self) -> SamplePlane {
        SamplePlane {
            width: self.width(),
            height: self.height(),
            pixel_size_mm: self.pixel_size_mm,
        }
    }

    /// Unit normals of the field (module doc).
    pub fn normals(&self, edges: Edges) -> Grid<[f32; 3]> {
        use rayon::prelude::*;
        let (w, h) = (self.width(), self.height());
        let z = |c: usize, r: usize| *self.heights_mm.get(c, r) as f64;
        let step = self.pixel_size_mm;
        // Derivative along one axis at index i of n samples, `at(j)` reading sample j.
        let derivative = |i: usize, n: usize, at: &dyn Fn(usize) -> f64| -> f64 {
            if n < 2 {
                return 0.0;
            }
            match edges {
                Edges::Periodic => (at((i + 1) % n) - at((i + n - 1) % n)) / (2.0 * step),
                Edges::OneSided if i == 0 => (at(1) - at(0)) / step,
                Edges::OneSided if i == n - 1 => (at(n - 1) - at(n - 2)) / step,
                Edges::OneSided => (at(i + 1) - at(i - 1)) / (2.0 * step),
            }
        };
        let mut normals = vec![[0f32; 3]; w * h];
        normals.par_chunks_mut(w).enumerate().for_each(|(r, row)| {
            for (c, n) in row.iter_mut().enumerate() {
                let dz_dx = derivative(c, w, &|j| z(j, r));
                // Rows run down, y up: the derivative along y is minus that along the rows.
                let dz_dy = -derivative(r, h, &|j| z(c, j));
                let norm = (dz_dx * dz_dx + dz_dy * dz_dy + 1.0).sqrt();
                *n = [-dz_dx / norm, -dz_dy / norm, 1.0 / norm].map(|v| v as f32);
            }
        });
        Grid::from_vec(w, h, normals).expect("one normal per pixel")
    }

    /// Root-mean-square height about the mean, in mm.
    pub fn rms_mm(&self) -> f64 {
        let mean = self.mean_mm();
        let data = self.heights_mm.as_slice();
        (data.iter().map(|&z| (z as f64 - mean).powi(2)).sum::<f64>() / data.len() as f64).sqrt()
    }
}

/// Mean angle in degrees between corresponding normals of `estimate` and `truth` over the
/// pixels where `include` is true (all pixels if `None`): the measure of photometric-stereo
/// benchmarks (DiLiGenT), `acos` of the clamped dot product. 0 when no pixel is included.
pub fn mean_angle_deg(
    estimate: &Grid<[f32; 3]>,
    truth: &Grid<[f32; 3]>,
    include: Option<&Grid<bool>>,
) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for (i, (a, b)) in estimate.as_slice().iter().zip(truth.as_slice()).enumerate() {
        if include.is_some_and(|mask| !mask.as_slice()[i]) {
            continue;
        }
        let dot: f64 = (0..3).map(|c| a[c] as f64 * b[c] as f64).sum();
        sum += dot.clamp(-1.0, 1.0).acos().to_degrees();
        count += 1;
    }
    sum / count.max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(w: usize, h: usize, step: f64, z: impl Fn(usize, usize) -> f64) -> HeightField {
        HeightField {
            heights_mm: Grid::from_fn(w, h, |c, r| z(c, r) as f32),
            pixel_size_mm: step,
        }
    }

    #[test]
    fn a_tilted_plane_has_one_normal_up_to_its_one_sided_border() {
        // z = a·x + b·y with y up: row r lies at y = −r·Δ.
        let (a, b, step) = (0.3, -0.7, 0.02);
        let plane = field(7, 5, step, |c, r| {
            a * c as f64 * step + b * -(r as f64) * step
        });
        let norm = (1.0 + a * a + b * b).sqrt();
        let expected = [-a / norm, -b / norm, 1.0 / norm];
        for n in plane.normals(Edges::OneSided).as_slice() {
            for (got, want) in n.iter().zip(expected) {
                assert!((*got as f64 - want).abs() < 1e-5, "{n:?} vs {expected:?}");
            }
        }
    }

    #[test]
    fn periodic_edges_differentiate_across_the_wrap() {
        // A wave that repeats along the rows: the central difference of a sine is exact up to
        // the factor sin(k)/k, at the wrap as inside.
        let (w, amplitude, step) = (12, 0.05, 0.01);
        let k = std::f64::consts::TAU / w as f64;
        let wave = field(w, 3, step, |c, _| amplitude * (k * c as f64).sin());
        let normals = wave.normals(Edges::Periodic);
        for c in 0..w {
            let slope = amplitude * (k * c as f64).cos() * k.sin() / step;
            let n = normals.get(c, 1);
            let want = -slope / (1.0 + slope * slope).sqrt();
            assert!((n[0] as f64 - want).abs() < 1e-5, "column {c}: {n:?}");
            assert!(n[1].abs() < 1e-6);
        }
    }
}
