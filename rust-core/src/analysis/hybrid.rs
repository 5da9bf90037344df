//! Hybrid parameters of ISO 25178-2:2021 §4.3, discretised as surfalize does (so numbers
//! compare):
//! - `Sdq`, the root-mean-square gradient, `√(mean (∂z/∂x)² + mean (∂z/∂y)²)` with forward
//!   differences: each direction averaged over its own `H·(W−1)` and `(H−1)·W` differences,
//!   each divided by its own spacing (Δx between columns, Δy between rows).
//! - `Sdr`, the developed interfacial area ratio, `(A_surface / A_projected − 1)·100 %` over
//!   the `(W−1)·(H−1)` cells of `Δx·Δy` between pixel centres (ISO 25178-2:2021 Annex D, eq. D.15): each
//!   cell ABCD is split into two triangles along both diagonals (ABC + ACD and ABD + BCD) and
//!   the two areas are averaged, which equals half the sum of the four corner triangles spanned
//!   by a cell's x and y edges. Gwyddion instead spreads the area over pixel-centred cells and
//!   divides by `W·H·Δ²`, so its Sdr differs by a discretisation term (its 2.39 % against 2.87 %
//!   on the sine-grating fixture).

use rayon::prelude::*;
use serde_json::{json, Value};

#[derive(Debug, Clone, Copy, PartialEq)]
/// The hybrid parameters of ISO 25178-2.
pub struct HybridParameters {
    /// Root-mean-square gradient (dimensionless).
    pub sdq: f64,
    /// Developed interfacial area ratio, %.
    pub sdr_percent: f64,
}

/// Sdq and Sdr of `z` (mm) on a `width × height` grid of `(Δx, Δy)` = `spacing_mm` (columns,
/// rows).
pub fn hybrid_parameters(
    z: &[f64],
    (width, height): (usize, usize),
    (dx, dy): (f64, f64),
) -> HybridParameters {
    let row = |r: usize| &z[r * width..(r + 1) * width];
    // Per row r: Σ over its x-differences², and Σ over the cells between rows r and r+1 of the
    // differences to the next row² and the corner-triangle areas.
    let (sum_dx2, sum_dy2, area) = (0..height)
        .into_par_iter()
        .map(|r| {
            let this = row(r);
            let dx2: f64 = this.windows(2).map(|p| (p[1] - p[0]).powi(2)).sum();
            if r + 1 == height {
                return (dx2, 0.0, 0.0);
            }
            let next = row(r + 1);
            let dy2: f64 = this.iter().zip(next).map(|(a, b)| (b - a).powi(2)).sum();
            let mut area = 0.0;
            for c in 0..width.saturating_sub(1) {
                // Edges of cell (r, c): x edges on both rows, y edges on both columns; each
                // corner triangle, spanned by (Δx, 0, dzx) and (0, Δy, dzy), has area
                // ½‖(−Δy·dzx, −Δx·dzy, Δx·Δy)‖.
                let (x_top, x_bottom) = (this[c + 1] - this[c], next[c + 1] - next[c]);
                let (y_left, y_right) = (next[c] - this[c], next[c + 1] - this[c + 1]);
                let corner = |dzx: f64, dzy: f64| {
                    ((dy * dzx).powi(2) + (dx * dzy).powi(2) + (dx * dy).powi(2)).sqrt()
                };
                area += 0.25
                    * (corner(x_top, y_left)
                        + corner(x_top, y_right)
                        + corner(x_bottom, y_right)
                        + corner(x_bottom, y_left));
            }
            (dx2, dy2, area)
        })
        // Per row, then summed in row order: the same on any number of threads.
        .collect::<Vec<_>>()
        .into_iter()
        .fold((0.0, 0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2));
    let mean = |sum: f64, count: usize| if count > 0 { sum / count as f64 } else { 0.0 };
    let sdq = (mean(sum_dx2, height * (width - 1)) / (dx * dx)
        + mean(sum_dy2, (height - 1) * width) / (dy * dy))
        .sqrt();
    let projected = ((width - 1) * (height - 1)) as f64 * dx * dy;
    HybridParameters {
        sdq,
        sdr_percent: if projected > 0.0 {
            (area / projected - 1.0) * 100.0
        } else {
            0.0
        },
    }
}

impl HybridParameters {
    pub(crate) fn write_json(&self, out: &mut serde_json::Map<String, Value>) {
        out.insert("Sdq".into(), json!(self.sdq));
        out.insert("Sdr_percent".into(), json!(self.sdr_percent));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tilted_plane_has_its_slope_as_sdq_and_its_secant_as_area() {
        // z = 0.3·x: slope 0.3, area ratio √(1 + 0.09).
        let (w, h, d) = (40, 30, 0.01);
        let z: Vec<f64> = (0..w * h).map(|i| 0.3 * (i % w) as f64 * d).collect();
        let p = hybrid_parameters(&z, (w, h), (d, d));
        assert!((p.sdq - 0.3).abs() < 1e-12);
        assert!((p.sdr_percent - ((1.09f64).sqrt() - 1.0) * 100.0).abs() < 1e-9);
    }

    #[test]
    fn a_plane_on_non_square_pixels_has_its_gradient_and_its_secant_area() {
        // z = 0.3·x − 0.2·y (x, y in mm) on 0.01 × 0.03 mm pixels: the gradient's norm
        // √(0.09 + 0.04) and the area ratio √(1 + 0.13), whatever the spacings.
        let (w, h, (dx, dy)) = (23, 17, (0.01, 0.03));
        let z: Vec<f64> = (0..w * h)
            .map(|i| 0.3 * (i % w) as f64 * dx + 0.2 * (i / w) as f64 * dy)
            .collect();
        let p = hybrid_parameters(&z, (w, h), (dx, dy));
        assert!((p.sdq - 0.13f64.sqrt()).abs() < 1e-12, "{p:?}");
        assert!((p.sdr_percent - (1.13f64.sqrt() - 1.0) * 100.0).abs() < 1e-9);
    }

    #[test]
    fn a_flat_field_has_no_gradient_and_no_developed_area() {
        let p = hybrid_parameters(&vec![0.5; 12 * 9], (12, 9), (0.02, 0.03));
        assert!(p.sdq == 0.0 && p.sdr_percent.abs() < 1e-12, "{p:?}");
    }
}
