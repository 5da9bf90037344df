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

/// The largest relative difference of the two spacings still taken as square pixels
/// (instruments round the spacing they print: 6.45000000000095e-07 × 6.45e-07 m is square).
pub const SQUARE_TOLERANCE: f64 = 1e-9;

/// A height map in mm on a regular grid of `pixel_size_mm` × `pixel_size_y_mm` spacing; row 0
/// is the image top.
///
/// **Non-square pixels.** The spacing along x (between columns) and along y (between rows) may
/// differ, as in other instruments' files; the scanner's own fields are square. Everything that
/// measures lengths, slopes or areas uses both ([`HeightField::spacing_mm`]); what needs square
/// pixels refuses others by name ([`HeightField::require_square`]).
///
/// **Non-measured points** are NaN heights, as other instruments' files mark them; the scanner's
/// own fields have none. The analysis skips or fills them ([`crate::fill`]); what needs every
/// point refuses them by name ([`HeightField::require_measured`]).
#[derive(Debug, Clone, PartialEq)]
pub struct HeightField {
    /// Heights, mm, positive toward the camera; NaN where not measured.
    pub heights_mm: Grid<f32>,
    /// Object-space size of one pixel along x (the spacing of the columns), mm.
    pub pixel_size_mm: f64,
    /// Object-space size of one pixel along y (the spacing of the rows), mm: `pixel_size_mm`
    /// for square pixels.
    pub pixel_size_y_mm: f64,
}

impl HeightField {
    /// A field of square pixels of `pixel_size_mm`.
    pub fn square(heights_mm: Grid<f32>, pixel_size_mm: f64) -> HeightField {
        HeightField {
            heights_mm,
            pixel_size_mm,
            pixel_size_y_mm: pixel_size_mm,
        }
    }

    /// `(along x, along y)` spacing, mm.
    pub fn spacing_mm(&self) -> (f64, f64) {
        (self.pixel_size_mm, self.pixel_size_y_mm)
    }

    /// Whether the two spacings agree within [`SQUARE_TOLERANCE`].
    pub fn is_square(&self) -> bool {
        let (dx, dy) = self.spacing_mm();
        (dx - dy).abs() <= SQUARE_TOLERANCE * dx.max(dy)
    }

    /// Number of non-measured (NaN) heights.
    pub fn non_measured(&self) -> usize {
        use rayon::prelude::*;
        self.heights_mm
            .as_slice()
            .par_iter()
            .filter(|v| v.is_nan())
            .count()
    }

    /// Refuses non-square pixels for `what` (e.g. `"remix"`), naming `source` (the file or
    /// folder the field came from) and both spacings.
    pub fn require_square(&self, source: &str, what: &str) -> Result<()> {
        if self.is_square() {
            return Ok(());
        }
        Err(Error::parameter(
            "height",
            format!(
                "{source} has non-square pixels, {} × {} µm (x × y); {what} needs square pixels",
                self.pixel_size_mm * 1e3,
                self.pixel_size_y_mm * 1e3
            ),
        ))
    }

    /// Refuses non-measured points (and infinite heights) for `what`, naming `source`, their
    /// number and share.
    pub fn require_measured(&self, source: &str, what: &str) -> Result<()> {
        let missing = self.non_measured();
        if missing > 0 {
            return Err(Error::parameter(
                "height",
                format!(
                    "{source} has {missing} non-measured points ({:.2} % of the grid); {what} needs \
                     every point measured",
                    100.0 * missing as f64 / self.heights_mm.as_slice().len().max(1) as f64
                ),
            ));
        }
        if let Some(bad) = self.heights_mm.as_slice().iter().find(|v| !v.is_finite()) {
            return Err(Error::parameter(
                "height",
                format!("{source} holds {bad}: every height must be a finite number of mm"),
            ));
        }
        Ok(())
    }

    /// Checks both spacings ([`check_pixel_size_mm`]).
    pub fn check_spacing(&self) -> Result<()> {
        check_pixel_size_mm(self.pixel_size_mm)?;
        check_pixel_size_mm(self.pixel_size_y_mm).map_err(|_| {
            Error::parameter(
                "pixel_size_y_mm",
                format!(
                    "{} mm; must be > 0 and at most {MAX_PIXEL_SIZE_MM} mm",
                    self.pixel_size_y_mm
                ),
            )
        })?;
        Ok(())
    }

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
        // Centred coordinates make the normal equations diagonal.
        let (mut sz, mut sxz, mut syz, mut sxx, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for row in 0..self.height() {
            for (col, &z) in self.heights_mm.row(row).iter().enumerate() {
                let ((x, y), z) = (self.position_mm(col, row), z as f64);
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
        let w = self.width();
        for i in 0..self.heights_mm.as_slice().len() {
            let (x, y) = self.position_mm(i % w, i / w);
            let z = &mut self.heights_mm.as_mut_slice()[i];
            *z -= (a + b * x + c * y) as f32;
        }
    }

    /// `(x, y)` in mm of the centre of pixel `(col, row)`, origin at the field's centre, y up,
    /// with both spacings.
    pub fn position_mm(&self, col: usize, row: usize) -> (f64, f64) {
        (
            (col as f64 + 0.5 - self.width() as f64 / 2.0) * self.pixel_size_mm,
            (self.height() as f64 / 2.0 - row as f64 - 0.5) * self.pixel_size_y_mm,
        )
    }

    /// The sample plane of this grid (pixel positions in mm; square pixels of `pixel_size_mm`,
    /// as the scanner's fields have: [`HeightField::position_mm`] for any field).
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
        // Derivative along one axis at index i of n samples spaced `step`, `at(j)` reading
        // sample j.
        let derivative = |i: usize, n: usize, step: f64, at: &dyn Fn(usize) -> f64| -> f64 {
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
                let dz_dx = derivative(c, w, self.pixel_size_mm, &|j| z(j, r));
                // Rows run down, y up: the derivative along y is minus that along the rows.
                let dz_dy = -derivative(r, h, self.pixel_size_y_mm, &|j| z(c, j));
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
        HeightField::square(Grid::from_fn(w, h, |c, r| z(c, r) as f32), step)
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
