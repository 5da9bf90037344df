//! The shading offset: one constant `c`, shared by the whole capture, by which diffuse shading
//! falls short of Lambert's cosine, `I_k = ρ·(n·ŝ_k − c)·|s_k|`, i.e. `I_k = s_k·g − c·|g|·|s_k|`
//! with `g = ρn` and `s_k` the irradiance vector of light k at the pixel.
//!
//! **Why.** Lambert's law overstates diffuse reflection toward grazing incidence: light entering
//! a dielectric is Fresnel-reflected more at grazing angles, so a smooth dielectric's diffuse
//! reflection falls off faster than `cos θ` (Wolff, "Diffuse-reflectance model for smooth
//! dielectric surfaces", JOSA A 11(11), 1994; rendered "plastic" materials follow it). The
//! bunny's Lambertian render shows it plainly: with the true normals, `I/(ρ·n·l)` is 0.58 at
//! `n·l` ≈ 0.22, 0.75 at 0.32, 0.87 at 0.47, 0.96 at 0.72 and 1.00 at 0.97, which
//! `(n·l − 0.1)/(0.9·n·l)` follows to within 0.04 — while a fit that takes the law as exact
//! tilts every normal away from the lights that graze it. A black level or ambient light left in
//! the frames shifts the shading the same way, up or down. The offset is that deficit to first
//! order; both signs are allowed.
//!
//! **Identifiability.** Per pixel the offset is a fourth unknown beside `g`, with the column
//! `|s_k|` in the design. With every light at one elevation `|s_k|` is a multiple of `s_k,z`,
//! so an offset cannot be told from a larger `n_z` (the single-ring confound of
//! [`super::shared_lobe`]). [`identifiability`] measures how much of the `|s|` column the `s`
//! columns leave unexplained, `S/q` with `q = Σ w|s|²` and `S` its Schur complement
//! `q − mᵀA⁻¹m` (`A = Σ w s sᵀ`, `m = Σ w |s| s`): 0 for a ring of distant lights, ≤ 5·10⁻⁶
//! for the 8-LED ring at the corners of its field, 0.018–0.027 for the two-ring profile and
//! 0.002–0.02 for the kept observations of DiLiGenT's 96 and the bunny's 50 lights.
//!
//! **Estimation** ([`estimate`]). A `auto` solve of every
//! [`sample_step`]th row, whatever the capture's solver, gives each sampled pixel its inliers and their diffuse
//! part (the colour's, or what the fitted lobe leaves); where they identify the offset (`S/q` ≥
//! [`MIN_IDENTIFIABILITY`], at least four of them) the four-parameter least-squares fit gives
//! the pixel's `c = −a/|g|`. The capture's offset is their median, if at least [`MIN_PIXELS`]
//! pixels gave one. Lights that cannot identify it anywhere in the field (the check at the
//! field's centre and corners with every light) skip the sampling and keep `c = 0`: their
//! solves are unchanged, bit for bit. Why auto: estimated from robust fits, broad highlights
//! read as an offset — 0.03–0.09 on the glossy two-ring renders of `sim::elevations`, which are
//! exactly Lambertian under their lobe — and though that lowered the robust normals' error
//! there, it bowed the heights (35 → 53 % and 48 → 102 % of the relief at 640 × 480).
//!
//! **With the offset fixed** the fit stays three-parameter: for weights `w` the least-squares
//! `g` of `I + c|g||s|` is `g = u + c·t·v` with `u = A⁻¹ Σ w s I` (the Lambertian fit),
//! `v = A⁻¹m` and `t = |g|` the positive root of `(1 − c²|v|²)t² − 2c(u·v)t − |u|² = 0`
//! ([`BlockWork::shift_by_offset`]). It is the last fit of the robust and dichromatic solvers
//! (their reweighting rounds, which only choose the observations, stay Lambertian: letting
//! them use the offset too moved the results below by 0.01–0.07°, either way), and every
//! solver's residual and RGB albedo use it; the lobe fits of [`super::specular`] keep their
//! own model.
//!
//! Measured with the robust solver (`docs/methods/robust-and-shiny.md`): the bunny with cast shadows 2.86° → 0.16°, with
//! highlights 3.73° → 0.28°, DiLiGenT's ball 1.97° → 0.94° and cat 6.39° → 5.84° (estimated
//! offsets 0.106, 0.106, 0.041, 0.041); their 8-light ring subsets cannot identify it and stay
//! as they were.

use nalgebra::{Matrix3, Vector3};

use crate::lights::{LightModel, SamplePlane};

use super::block::{BlockWork, MIN_SCALED_NORMAL};

/// At most every this many rows is sampled for the estimate ([`sample_step`]).
pub(crate) const MAX_SAMPLE_STEP: usize = 16;
/// At least this many rows are sampled, where the capture has them.
pub(crate) const MIN_SAMPLED_ROWS: usize = 32;

/// Smallest `S/q` (module doc) at which a pixel's observations identify the offset.
pub(crate) const MIN_IDENTIFIABILITY: f64 = 1e-3;
/// Fewest sampled pixels whose median is the capture's offset.
pub(crate) const MIN_PIXELS: usize = 100;

/// The step between sampled rows of a capture `height` rows high: [`MAX_SAMPLE_STEP`], or less
/// so that [`MIN_SAMPLED_ROWS`] are sampled (every row of a small capture). Sampling every
/// 16th instead of every 8th row changed no DiLiGenT, bunny or two-ring result by more than
/// 0.01° and took the cat's robust solve from 153 to 134 ms.
pub(crate) fn sample_step(height: usize) -> usize {
    (height / MIN_SAMPLED_ROWS).clamp(1, MAX_SAMPLE_STEP)
}

/// The offset estimated for a capture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadingOffset {
    /// `c`, as a fraction of the albedo (dimensionless; positive: darker than Lambert).
    pub offset: f32,
    /// How many sampled pixels identified it.
    pub pixels: usize,
}

/// `S/q` of the module doc for irradiance vectors `s` with unit weights: the fraction of the
/// `|s|` column that the `s` columns leave unexplained (0 when an offset cannot be told from
/// the normal).
pub(crate) fn identifiability(s: &[[f64; 3]]) -> f64 {
    let mut system = FourParameterFit::default();
    for v in s {
        system.add(1.0, Vector3::from(*v), 0.0);
    }
    system
        .schur()
        .map_or(0.0, |(schur, _)| (schur / system.q).max(0.0))
}

/// The weighted normal equations of `I_k = s_k·g + a·|s_k|` (module doc): `A = Σ w s sᵀ`,
/// `m = Σ w |s| s`, `b = Σ w I s`, `q = Σ w |s|²`, `r = Σ w |s| I`.
#[derive(Default)]
struct FourParameterFit {
    a: Matrix3<f64>,
    m: Vector3<f64>,
    b: Vector3<f64>,
    q: f64,
    r: f64,
    observations: usize,
}

impl FourParameterFit {
    fn add(&mut self, weight: f64, s: Vector3<f64>, intensity: f64) {
        let length = s.norm();
        self.a += weight * s * s.transpose();
        self.m += weight * length * s;
        self.b += weight * intensity * s;
        self.q += weight * length * length;
        self.r += weight * length * intensity;
        self.observations += 1;
    }

    /// The Schur complement `S = q − mᵀA⁻¹m` and `A⁻¹`, unless `A` is singular relative to
    /// the scale of its entries.
    fn schur(&self) -> Option<(f64, Matrix3<f64>)> {
        let scale = self.a.trace();
        if self.a.determinant().abs() <= 1e-12 * scale.powi(3) {
            return None;
        }
        let inverse = self.a.try_inverse()?;
        Some((self.q - self.m.dot(&(inverse * self.m)), inverse))
    }

    /// `c = −a/|g|` of the four-parameter fit, where the observations identify it.
    fn offset(&self) -> Option<f64> {
        if self.observations < 4 || self.q <= 0.0 {
            return None;
        }
        let (schur, inverse) = self.schur()?;
        if schur < MIN_IDENTIFIABILITY * self.q {
            return None;
        }
        let (u, v) = (inverse * self.b, inverse * self.m);
        let shift = (self.r - self.m.dot(&u)) / schur;
        let length = (u - shift * v).norm();
        (length > MIN_SCALED_NORMAL as f64).then(|| -shift / length)
    }
}

/// Whether `lights` identify an offset anywhere on the field of `plane`: at its centre or a
/// corner, with every light.
pub(crate) fn identifiable(lights: &LightModel, plane: &SamplePlane) -> bool {
    let (last_col, last_row) = (
        plane.width.saturating_sub(1),
        plane.height.saturating_sub(1),
    );
    [
        (last_col / 2, last_row / 2),
        (0, 0),
        (last_col, 0),
        (0, last_row),
        (last_col, last_row),
    ]
    .iter()
    .any(|&(col, row)| {
        let (x, y) = plane.position_mm(col, row);
        let s: Vec<[f64; 3]> = (0..lights.len())
            .map(|k| {
                let v = lights.irradiance(k, x, y);
                [v.x, v.y, v.z]
            })
            .collect();
        identifiability(&s) >= MIN_IDENTIFIABILITY
    })
}

/// The median of the sampled pixels' offsets, or `None` with fewer than [`MIN_PIXELS`].
pub(super) fn estimate(mut offsets: Vec<f32>) -> Option<ShadingOffset> {
    if offsets.len() < MIN_PIXELS {
        return None;
    }
    let middle = offsets.len() / 2;
    let offset = *offsets.select_nth_unstable_by(middle, f32::total_cmp).1;
    Some(ShadingOffset {
        offset,
        pixels: offsets.len(),
    })
}

impl BlockWork {
    /// Appends to `offset_samples` the offset of each pixel of the block whose weighted
    /// observations identify it (module doc), from the current weights and intensities.
    pub(super) fn sample_offsets(&mut self) {
        let (w, count) = (self.width, self.count);
        for col in 0..w {
            let mut system = FourParameterFit::default();
            for k in (0..count).map(|k| k * w + col) {
                if self.weights[k] > 0.0 {
                    let s = Vector3::new(self.s[0][k], self.s[1][k], self.s[2][k]).cast::<f64>();
                    system.add(self.weights[k] as f64, s, self.intensity[k] as f64);
                }
            }
            if let Some(offset) = system.offset() {
                self.offset_samples.push(offset as f32);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lights::Ring;
    use crate::sim::elevations::{HIGH_RING, LOW_RING};
    use crate::solve::tests::linear_capture;
    use crate::solve::{solve, Solution, Solver};

    const SIZE: (usize, usize) = (40, 30);

    /// A field of normals that is neither periodic nor symmetric (tilts up to about 30°, every
    /// azimuth) and an albedo that varies across it.
    fn surface(col: usize, row: usize) -> (Vector3<f64>, f64) {
        let (x, y) = (col as f64 / SIZE.0 as f64, row as f64 / SIZE.1 as f64);
        let normal = Vector3::new(
            0.5 * (3.0 * x + 1.3 * y * y).sin() + 0.1,
            0.4 * (2.0 * y - x).cos() - 0.15,
            1.0,
        )
        .normalize();
        (normal, 0.3 + 0.4 * x * (1.0 - 0.5 * y))
    }

    /// `I_k = ρ·max(0, n·ŝ_k − offset)·|s_k|` at every pixel, as a linear grey capture.
    fn render(lights: LightModel, offset: f64) -> crate::Capture {
        let plane = SamplePlane {
            width: SIZE.0,
            height: SIZE.1,
            pixel_size_mm: 0.015,
        };
        let frames = (0..lights.len())
            .map(|k| {
                let mut frame = Vec::new();
                for row in 0..SIZE.1 {
                    for col in 0..SIZE.0 {
                        let (x, y) = plane.position_mm(col, row);
                        let s = lights.irradiance(k, x, y);
                        let (normal, albedo) = surface(col, row);
                        let shading = (normal.dot(&s) / s.norm() - offset).max(0.0);
                        frame.push((albedo * shading * s.norm()) as f32);
                    }
                }
                frame
            })
            .collect();
        linear_capture(lights, SIZE, frames, 1)
    }

    /// Distant lights, 8 at 35° and 8 at 65° elevation, the rings turned against each other.
    fn two_elevations() -> LightModel {
        let mut directions = Vec::new();
        for (elevation, turn) in [(35f64, 0.0), (65.0, 22.5)] {
            for k in 0..8 {
                let (e, a) = (
                    elevation.to_radians(),
                    (turn + 45.0 * k as f64).to_radians(),
                );
                directions.push(Vector3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin()));
            }
        }
        LightModel::Distant { directions }
    }

    fn worst_normal_error_deg(solution: &Solution) -> f64 {
        let mut worst = 0f64;
        for row in 0..SIZE.1 {
            for col in 0..SIZE.0 {
                let n = solution.normals.get(col, row).map(f64::from);
                let (n, truth) = (Vector3::new(n[0], n[1], n[2]), surface(col, row).0);
                // atan2 of sine and cosine: acos near 1 would round f32's ulps to 0.02°.
                let e = n.cross(&truth).norm().atan2(n.dot(&truth)).to_degrees();
                worst = worst.max(e);
            }
        }
        worst
    }

    #[test]
    fn a_rendered_offset_is_estimated_and_the_normals_come_out_exact() {
        let rings = LightModel::Rings(vec![HIGH_RING, LOW_RING]);
        for (lights, offset) in [
            (two_elevations(), 0.08),
            (two_elevations(), -0.05),
            (rings.clone(), 0.08),
            (rings, 0.0),
        ] {
            let capture = render(lights, offset);
            let robust = solve(&capture, Solver::named("robust").unwrap(), None).unwrap();
            let estimated = robust.shading_offset.expect("two elevations identify it");
            let worst = worst_normal_error_deg(&robust);
            // Without the offset model the same images give tilted normals.
            let lambertian = worst_normal_error_deg(&crate::solve::least_squares(&capture));
            eprintln!(
                "offset {offset}: {estimated:?}, worst {worst:.4}°, least squares {lambertian:.3}°"
            );
            assert!(
                (estimated.offset as f64 - offset).abs() < 1e-4,
                "{estimated:?}"
            );
            assert!(worst < 0.002, "worst normal error {worst:.4}°");
            if offset != 0.0 {
                assert!(lambertian > 1.0, "least squares {lambertian:.3}°");
            }
            for row in 0..SIZE.1 {
                for col in 0..SIZE.0 {
                    let albedo = robust.albedo.get(col, row)[0] as f64;
                    let truth = surface(col, row).1;
                    assert!((albedo - truth).abs() < 2e-3 * truth, "{albedo} vs {truth}");
                }
            }
        }
    }

    #[test]
    fn the_estimate_and_the_fits_are_the_same_on_one_thread_and_on_three() {
        let capture = render(LightModel::Rings(vec![HIGH_RING, LOW_RING]), 0.08);
        let on = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| solve(&capture, Solver::named("robust").unwrap(), None).unwrap())
        };
        let (one, three) = (on(1), on(3));
        assert!(one.shading_offset.is_some());
        assert_eq!(one.shading_offset, three.shading_offset);
        assert_eq!(one.normals.as_slice(), three.normals.as_slice());
        assert_eq!(one.albedo.as_slice(), three.albedo.as_slice());
    }

    #[test]
    fn lights_at_one_elevation_cannot_identify_an_offset_and_solve_as_before() {
        let one_ring = LightModel::Ring(Ring {
            count: 8,
            radius_mm: 10.0,
            height_mm: 20.0,
            first_azimuth_deg: 0.0,
        });
        let plane = |width, height| SamplePlane {
            width,
            height,
            pixel_size_mm: 0.015,
        };
        assert!(!identifiable(&one_ring, &plane(640, 480)));
        assert!(!identifiable(&one_ring, &plane(2592, 1944)));
        assert!(identifiable(
            &LightModel::Rings(vec![HIGH_RING, LOW_RING]),
            &plane(640, 480)
        ));
        let directions = (0..8)
            .map(|k| {
                let a = (45.0 * k as f64).to_radians();
                Vector3::new(0.6 * a.cos(), 0.6 * a.sin(), 0.8)
            })
            .collect::<Vec<_>>();
        let s: Vec<[f64; 3]> = directions.iter().map(|d| [d.x, d.y, d.z]).collect();
        assert!(identifiability(&s) < 1e-12, "{}", identifiability(&s));
        let capture = render(LightModel::Distant { directions }, 0.08);
        let robust = solve(&capture, Solver::named("robust").unwrap(), None).unwrap();
        assert_eq!(robust.shading_offset, None);
    }
}
