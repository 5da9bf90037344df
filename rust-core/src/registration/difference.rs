//! The height difference of two registered fields over the area both cover.
//!
//! **Resampling.** B is sampled at the surface points of A's pixel centres, `B(p + d)`, by
//! Keys' cubic convolution (R. G. Keys, "Cubic convolution interpolation for digital image
//! processing", IEEE Trans. ASSP 29(6), 1981; a = −½, exact for quadratics). The shift is one
//! translation, so the fractional part, and with it the 4 × 4 weights, is the same for every
//! pixel. The **overlap** is the rectangle of A's pixels whose whole 4 × 4 stencil lies in B
//! (nothing extrapolated); fewer than [`super::MIN_SIDE_PX`] pixels a side is refused.
//!
//! **Difference** `Δ = B(p + d) − A(p)`, mm, on the overlap. Photometric stereo measures shape
//! up to a height offset, and the sample's tilt on the stage is placement, not a change of
//! the material: a plane `a + b·x + c·y` (x, y in mm in A's frame) is removed from Δ, fitted
//! robustly — least squares, then again on the pixels within 3·1.4826·MAD of the median
//! residual, [`PLANE_ITERATIONS`] times in all — so a local change (a dent, a worn patch)
//! does not tilt the plane; the plane removed is reported ([`Difference::placement_plane`]).
//! The mean of Δ is then the net height change per area (a dent's lost volume over the area,
//! negative), its sum times the pixel area the volume change.
//!
//! **The largest change** is read from Δ low-passed by a Gaussian of σ =
//! [`LARGEST_CHANGE_SIGMA_PX`] (the ISO 16610-61 Gaussian of [`crate::analysis::filter`],
//! edges reflected): a single pixel's noise is no change of the sample — the largest of
//! 10⁵ noisy pixels lies ~4σ of the noise out, which on rendered scans overstated a 2 µm dent
//! by 0.45 µm — while a feature of radius R loses about 4σ²/R² of its depth (1 % at R = 40
//! px). It is the pixel of largest |Δ| there, and the region of change around it — the
//! 8-connected pixels of the same sign with |Δ| ≥ half of it — with its |Δ|-weighted centroid,
//! area and equivalent radius `√(area/π)` (for a dent, its extent at half depth). The mean,
//! RMS and volume are those of Δ itself.

use std::ops::Range;

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use super::{register, Registration, MIN_SIDE_PX};
use crate::analysis::features::NEIGHBOURS;
use crate::analysis::filter::{gaussian_low_pass, gaussian_sigma};
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::heightfield::HeightField;
use crate::stats::inlier_band;

/// Fits of the robust placement plane (the first plain least squares).
pub const PLANE_ITERATIONS: usize = 4;

/// σ of the low-pass the largest change is read from, pixels (module doc).
pub const LARGEST_CHANGE_SIGMA_PX: f64 = 2.0;

/// Keys' cubic convolution parameter.
const KEYS_A: f64 = -0.5;

/// A's pixels covered by B (module doc).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Overlap {
    /// Columns of A.
    pub columns: Range<usize>,
    /// Rows of A.
    pub rows: Range<usize>,
}

impl Overlap {
    /// Columns and rows.
    pub fn size(&self) -> (usize, usize) {
        (self.columns.len(), self.rows.len())
    }
}

/// The largest change of a difference map (module doc). Positions in mm in A's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LargestChange {
    /// Δ (low-passed, module doc) at the pixel of largest |Δ|, µm (negative: B lower than A).
    pub value_um: f64,
    /// That pixel's centre, mm.
    pub at_mm: [f64; 2],
    /// The |Δ|-weighted centroid of the region of change, mm.
    pub centroid_mm: [f64; 2],
    /// The region's area, mm².
    pub area_mm2: f64,
    /// `√(area/π)`, mm.
    pub equivalent_radius_mm: f64,
}

/// Statistics of a difference map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DifferenceStatistics {
    /// Mean Δ, µm: the net height change per area.
    pub mean_um: f64,
    /// RMS of Δ about zero, µm.
    pub rms_um: f64,
    /// ΣΔ · pixel area, mm³ (negative: material lost).
    pub volume_change_mm3: f64,
    /// The largest change.
    pub largest: LargestChange,
}

/// The difference of two registered fields (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// The translation of B relative to A.
    pub registration: Registration,
    /// A's pixels it covers.
    pub overlap: Overlap,
    /// `B(p + d) − A(p)` minus the placement plane, mm, on the overlap (its own centred frame;
    /// [`Difference::position_mm`] gives positions in A's).
    pub map: HeightField,
    /// The plane `(a mm, b, c)` removed: `a + b·x + c·y`, x and y in mm in A's frame.
    pub placement_plane: (f64, f64, f64),
    /// Its statistics.
    pub statistics: DifferenceStatistics,
    a_size: (usize, usize),
}

impl Difference {
    /// Position in mm in A's frame of the map's pixel `(col, row)`.
    pub fn position_mm(&self, col: usize, row: usize) -> (f64, f64) {
        a_position(
            self.a_size,
            self.map.pixel_size_mm,
            (col + self.overlap.columns.start) as f64,
            (row + self.overlap.rows.start) as f64,
        )
    }
}

/// Frame position (mm) of the fractional pixel `(c, r)` of a field of `size`.
fn a_position(size: (usize, usize), step: f64, c: f64, r: f64) -> (f64, f64) {
    (
        (c + 0.5 - size.0 as f64 / 2.0) * step,
        (size.1 as f64 / 2.0 - r - 0.5) * step,
    )
}

/// Registers `b` to `a` ([`register`]) and maps their difference (module doc).
pub fn difference(a: &HeightField, b: &HeightField) -> Result<Difference> {
    let registration = register(a, b)?;
    difference_at(a, b, registration)
}

/// [`difference`] at a known registration.
pub fn difference_at(
    a: &HeightField,
    b: &HeightField,
    registration: Registration,
) -> Result<Difference> {
    let (sa, sb) = ((a.width(), a.height()), (b.width(), b.height()));
    let offset = registration.index_offset(sa, sb);
    let overlap = overlap(sa, sb, offset)?;
    let resampled = resample(b, &overlap, offset);
    let (w, h) = overlap.size();
    let step = a.pixel_size_mm;
    let mut delta: Vec<f64> = resampled
        .as_slice()
        .iter()
        .enumerate()
        .map(|(i, &zb)| {
            let (c, r) = (overlap.columns.start + i % w, overlap.rows.start + i / w);
            zb as f64 - *a.heights_mm.get(c, r) as f64
        })
        .collect();
    let positions: Vec<(f64, f64)> = (0..w * h)
        .map(|i| {
            a_position(
                sa,
                step,
                (overlap.columns.start + i % w) as f64,
                (overlap.rows.start + i / w) as f64,
            )
        })
        .collect();
    let plane = robust_plane(&delta, &positions);
    for (d, &(x, y)) in delta.iter_mut().zip(&positions) {
        *d -= plane.0 + plane.1 * x + plane.2 * y;
    }
    let n = delta.len() as f64;
    let sum: f64 = delta.iter().sum();
    let rms = (delta.iter().map(|d| d * d).sum::<f64>() / n).sqrt();
    let cutoff_mm = LARGEST_CHANGE_SIGMA_PX * step / gaussian_sigma(1.0);
    let smoothed = gaussian_low_pass(&delta, (w, h), (step, step), cutoff_mm);
    let largest = largest_change(
        &smoothed,
        (w, h),
        |c, r| {
            a_position(
                sa,
                step,
                overlap.columns.start as f64 + c,
                overlap.rows.start as f64 + r,
            )
        },
        step,
    );
    let map = HeightField::square(
        Grid::from_vec(w, h, delta.iter().map(|&d| d as f32).collect())
            .expect("one value per pixel"),
        step,
    );
    Ok(Difference {
        registration,
        overlap,
        map,
        placement_plane: plane,
        statistics: DifferenceStatistics {
            mean_um: sum / n * 1e3,
            rms_um: rms * 1e3,
            volume_change_mm3: sum * step * step,
            largest,
        },
        a_size: sa,
    })
}

/// A's pixels whose 4 × 4 stencil at `offset` (B's indices minus A's) lies in B.
fn overlap(sa: (usize, usize), sb: (usize, usize), offset: [f64; 2]) -> Result<Overlap> {
    let range = |n_a: usize, n_b: usize, t: f64| -> Range<usize> {
        // Stencil of pixel i: floor(i + t) − 1 ..= floor(i + t) + 2, within 0..n_b.
        let base = t.floor() as i64;
        let low = (1 - base).max(0);
        let high = (n_b as i64 - 3 - base).min(n_a as i64 - 1);
        if high < low {
            0..0
        } else {
            low as usize..high as usize + 1
        }
    };
    let overlap = Overlap {
        columns: range(sa.0, sb.0, offset[0]),
        rows: range(sa.1, sb.1, offset[1]),
    };
    let (w, h) = overlap.size();
    if w < MIN_SIDE_PX || h < MIN_SIDE_PX {
        return Err(Error::parameter(
            "shift",
            format!(
                "the scans overlap in {w}×{h} px only (B is shifted by {:.1}, {:.1} px); \
                 the comparison needs at least {MIN_SIDE_PX}×{MIN_SIDE_PX}",
                offset[0], offset[1]
            ),
        ));
    }
    Ok(overlap)
}

/// The largest rectangle of the surface both fields cover in their own pixels, at the shift
/// rounded to whole pixels: `(A's crop, B's crop)`, of one size, neither resampled (so their
/// parameters compare without the interpolation's smoothing, over the same area within half a
/// pixel).
pub fn common_area(
    a: &HeightField,
    b: &HeightField,
    registration: &Registration,
) -> Result<(HeightField, HeightField)> {
    let (sa, sb) = ((a.width(), a.height()), (b.width(), b.height()));
    let offset = registration.index_offset(sa, sb).map(|t| t.round() as i64);
    // A's indices i with 0 ≤ i + t < n_b.
    let span = |n_a: usize, n_b: usize, t: i64| {
        let low = (-t).max(0);
        let high = (n_b as i64 - t).min(n_a as i64);
        (low, (high - low).max(0) as usize)
    };
    let ((c0, w), (r0, h)) = (span(sa.0, sb.0, offset[0]), span(sa.1, sb.1, offset[1]));
    if w < MIN_SIDE_PX || h < MIN_SIDE_PX {
        return Err(Error::parameter(
            "shift",
            format!(
                "the scans have {w}×{h} px in common only; the comparison needs at least \
                 {MIN_SIDE_PX}×{MIN_SIDE_PX}"
            ),
        ));
    }
    let crop = |field: &HeightField, c: i64, r: i64| {
        HeightField::square(
            Grid::from_fn(w, h, |i, j| {
                *field
                    .heights_mm
                    .get((c + i as i64) as usize, (r + j as i64) as usize)
            }),
            field.pixel_size_mm,
        )
    };
    Ok((crop(a, c0, r0), crop(b, c0 + offset[0], r0 + offset[1])))
}

/// Keys' cubic convolution kernel.
fn keys(s: f64) -> f64 {
    let (s, a) = (s.abs(), KEYS_A);
    if s <= 1.0 {
        (a + 2.0) * s * s * s - (a + 3.0) * s * s + 1.0
    } else if s < 2.0 {
        a * s * s * s - 5.0 * a * s * s + 8.0 * a * s - 4.0 * a
    } else {
        0.0
    }
}

/// B at A's overlap pixels shifted by `offset` (module doc).
fn resample(b: &HeightField, overlap: &Overlap, offset: [f64; 2]) -> Grid<f32> {
    let taps = |t: f64| {
        let base = t.floor();
        let f = t - base;
        (base as i64, [-1.0, 0.0, 1.0, 2.0].map(|m: f64| keys(f - m)))
    };
    let ((bx, wx), (by, wy)) = (taps(offset[0]), taps(offset[1]));
    let (w, h) = overlap.size();
    let mut out = vec![0f32; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(j, row)| {
        let r0 = (overlap.rows.start + j) as i64 + by - 1;
        for (i, value) in row.iter_mut().enumerate() {
            let c0 = (overlap.columns.start + i) as i64 + bx - 1;
            let mut total = 0.0;
            for (n, &vy) in wy.iter().enumerate() {
                let source = b.heights_mm.row((r0 + n as i64) as usize);
                for (m, &vx) in wx.iter().enumerate() {
                    total += vy * vx * source[(c0 + m as i64) as usize] as f64;
                }
            }
            *value = total as f32;
        }
    });
    Grid::from_vec(w, h, out).expect("one value per pixel")
}

/// The robust plane of the module doc, `(a, b, c)`.
fn robust_plane(values: &[f64], positions: &[(f64, f64)]) -> (f64, f64, f64) {
    let mut keep = vec![true; values.len()];
    let mut plane = (0.0, 0.0, 0.0);
    for iteration in 0..PLANE_ITERATIONS {
        let (mut m, mut v) = (Matrix3::<f64>::zeros(), Vector3::<f64>::zeros());
        for ((&z, &(x, y)), _) in values.iter().zip(positions).zip(&keep).filter(|(_, &k)| k) {
            let basis = Vector3::new(1.0, x, y);
            m += basis * basis.transpose();
            v += basis * z;
        }
        let Some(solution) = m.lu().solve(&v) else {
            break;
        };
        plane = (solution[0], solution[1], solution[2]);
        if iteration + 1 == PLANE_ITERATIONS {
            break;
        }
        let residuals: Vec<f64> = values
            .iter()
            .zip(positions)
            .map(|(&z, &(x, y))| z - plane.0 - plane.1 * x - plane.2 * y)
            .collect();
        let (centre, band) = inlier_band(&residuals, &keep);
        keep = residuals
            .iter()
            .map(|r| (r - centre).abs() <= band)
            .collect();
        if keep.iter().filter(|&&k| k).count() < 3 {
            break;
        }
    }
    plane
}

/// The largest change of the `w × h` map `delta` (module doc); `position(c, r)` gives the frame
/// position of fractional map pixel `(c, r)`.
fn largest_change(
    delta: &[f64],
    (w, h): (usize, usize),
    position: impl Fn(f64, f64) -> (f64, f64),
    step: f64,
) -> LargestChange {
    let (at, &value) = delta
        .iter()
        .enumerate()
        .max_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))
        .expect("a non-empty overlap");
    let threshold = value.abs() / 2.0;
    let inside = |i: usize| delta[i] * value.signum() >= threshold;
    let mut seen = vec![false; delta.len()];
    let mut stack = vec![at];
    seen[at] = true;
    let (mut count, mut weight, mut cx, mut cy) = (0usize, 0.0, 0.0, 0.0);
    while let Some(i) = stack.pop() {
        let (c, r) = ((i % w) as i64, (i / w) as i64);
        let magnitude = delta[i].abs();
        count += 1;
        weight += magnitude;
        cx += magnitude * c as f64;
        cy += magnitude * r as f64;
        for (dc, dr) in NEIGHBOURS {
            let (nc, nr) = (c + dc, r + dr);
            if nc < 0 || nr < 0 || nc >= w as i64 || nr >= h as i64 {
                continue;
            }
            let j = nr as usize * w + nc as usize;
            if !seen[j] && inside(j) {
                seen[j] = true;
                stack.push(j);
            }
        }
    }
    let at_mm = position((at % w) as f64, (at / w) as f64);
    let centroid = position(cx / weight, cy / weight);
    let area = count as f64 * step * step;
    LargestChange {
        value_um: value * 1e3,
        at_mm: [at_mm.0, at_mm.1],
        centroid_mm: [centroid.0, centroid.1],
        area_mm2: area,
        equivalent_radius_mm: (area / std::f64::consts::PI).sqrt(),
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::field;
    use super::*;

    #[test]
    fn a_shifted_copy_differs_by_little_more_than_interpolation_and_its_overlap_is_the_shift() {
        let a = field(160, 120, [0.0, 0.0]);
        let b = field(160, 120, [3.37, -1.81]);
        let found = difference(&a, &b).unwrap();
        // B's columns = A's + 3.37: A's columns up to 160 − 3 − 3 = 154 have their stencil in B.
        assert_eq!(found.overlap.columns, 0..155);
        // B's rows = A's + 1.81 (y up, rows down): rows 0 ..= 120 − 3 − 1 = 116.
        assert_eq!(found.overlap.rows, 0..117);
        // In whole pixels B is 3 columns right and 2 rows down: 157 × 118 px in common, and
        // there the crops agree to the sub-pixel remainder.
        let (ca, cb) = common_area(&a, &b, &found.registration).unwrap();
        assert_eq!(
            (ca.width(), ca.height(), cb.width(), cb.height()),
            (157, 118, 157, 118)
        );
        assert_eq!(ca.heights_mm.get(0, 0), a.heights_mm.get(0, 0));
        assert_eq!(cb.heights_mm.get(0, 0), b.heights_mm.get(3, 2));
        let relief = a.rms_mm() * 1e3;
        assert!(
            found.statistics.rms_um < 0.01 * relief,
            "{} µm RMS against {relief} µm relief",
            found.statistics.rms_um
        );
    }

    #[test]
    fn a_known_plane_and_dent_are_told_apart() {
        // B = A + a tilted plane + a dent (1 − q)² of depth 0.002 mm, radius 30 px.
        let a = field(160, 120, [0.0, 0.0]);
        let (depth, radius_px, centre) = (0.002, 30.0, [30.0, -15.0]);
        let mut b = a.clone();
        let (w, h) = (160usize, 120usize);
        for r in 0..h {
            for c in 0..w {
                let (x, y) = (c as f64 + 0.5 - 80.0, 60.0 - r as f64 - 0.5);
                let q =
                    ((x - centre[0]).powi(2) + (y - centre[1]).powi(2)) / (radius_px * radius_px);
                let dent = if q < 1.0 {
                    -depth * (1.0 - q).powi(2)
                } else {
                    0.0
                };
                let plane = 0.001 + 0.0004 * x * 0.015 - 0.0002 * y * 0.015;
                b.heights_mm.as_mut_slice()[r * w + c] += (dent + plane) as f32;
            }
        }
        let found = difference_at(
            &a,
            &b,
            Registration {
                shift_px: [0.0, 0.0],
                pixel_size_mm: 0.015,
                peak_correlation: 1.0,
            },
        )
        .unwrap();
        let (p0, p1, p2) = found.placement_plane;
        assert!(
            (p0 - 0.001).abs() < 1e-5 && (p1 - 0.0004).abs() < 1e-5 && (p2 + 0.0002).abs() < 1e-5
        );
        let largest = found.statistics.largest;
        // The low-pass takes 4σ²/R² of the depth (module doc).
        let smoothed = 2.0 * (1.0 - 4.0 * LARGEST_CHANGE_SIGMA_PX.powi(2) / radius_px.powi(2));
        assert!((largest.value_um + smoothed).abs() < 0.01, "{largest:?}");
        let step = 0.015;
        for (got, want) in largest.centroid_mm.iter().zip(centre) {
            assert!((got - want * step).abs() < 0.5 * step, "{largest:?}");
        }
        // Half depth at (1 − q)² = ½: r = R·√(1 − 1/√2).
        let half_radius = radius_px * step * (1.0 - 0.5f64.sqrt()).sqrt();
        assert!(
            (largest.equivalent_radius_mm / half_radius - 1.0).abs() < 0.05,
            "{largest:?}"
        );
        // Volume of the dent: −d·πR²/3.
        let volume = -depth * std::f64::consts::PI * (radius_px * step).powi(2) / 3.0;
        let got = found.statistics.volume_change_mm3;
        assert!((got / volume - 1.0).abs() < 0.05, "{got} vs {volume}");
    }
}
