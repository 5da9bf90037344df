//! Height fields: heights in millimetres on the pixel grid, positive toward the camera.
//!
//! Plane removal is the least-squares fit `z ≈ a + b·x + c·y` over all pixels (x, y in mm in the
//! frame of [`crate::lights`]), subtracted — the "F-operator" of ISO 25178-2 form removal for a
//! plane.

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

    /// Root-mean-square height about the mean, in mm.
    pub fn rms_mm(&self) -> f64 {
        let mean = self.mean_mm();
        let data = self.heights_mm.as_slice();
        (data.iter().map(|&z| (z as f64 - mean).powi(2)).sum::<f64>() / data.len() as f64).sqrt()
    }
}
