//! Texture coordinates `(s, t)` in mm on the tiled plane for points of the design, relative to
//! an origin `o` (default: the centre of the design's bounding box), with the axis `a` and the
//! two directions `(e₁, e₂)` completing it to a right-handed frame (`a = z`: `e₁ = x`,
//! `e₂ = y`; `a = x`: `y, z`; `a = y`: `z, x`). With `q = p − o`:
//!
//! - **planar**: `s = q·e₁`, `t = q·e₂` — projected along `a`, seen from `+a` unmirrored.
//! - **box**: each triangle is projected along the axis its face normal is closest to (from the
//!   design's own triangle, before refinement, ties to the lower axis), seen from outside that
//!   face without mirroring: `+x: (y, z)`, `−x: (−y, z)`, `+y: (−x, z)`, `−y: (x, z)`,
//!   `+z: (x, y)`, `−z: (−x, y)`.
//! - **cylindrical**: `s = R·θ`, `θ = atan2(q·e₂, q·e₁)`, and `t = q·a` — arc length on the
//!   cylinder of radius `R` around the axis through `o` (default: the largest distance of a
//!   vertex from the axis); caps get the same projection, stretched radially.
//! - **spherical**: `s = R·θ` as above and `t = R·φ`, `φ = atan2(q·a, |q − (q·a)a|)` the
//!   latitude (default `R`: the largest distance of a vertex from `o`); stretched toward the
//!   poles as every latitude–longitude map.
//! - **uv**: `s = (u − ½)·W`, `t = (v − ½)·H` — one UV unit is one tile.
//!
//! For cylindrical and spherical mappings the tile width is adjusted so a whole number of tiles
//! goes around (`W' = 2πR / round(2πR/W)`, at least one), and the height with it when not
//! given: the texture closes on itself without a seam.

use rayon::prelude::*;

use super::sample::TileSampler;
use super::weld::Surface;
use super::DisplaceOptions;
use crate::error::{Error, Result};
use crate::texture::Texture;

/// How texture coordinates are found (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mapping {
    /// Projected along the axis.
    Planar,
    /// Projected along the axis nearest each face's normal.
    Box,
    /// Wrapped around the axis.
    Cylindrical,
    /// Longitude and latitude around the origin.
    Spherical,
    /// The design's own texture coordinates.
    Uv,
}

/// A coordinate axis of the design.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl Axis {
    /// `(a, e₁, e₂)` as coordinate indices (module doc).
    pub(super) fn frame(self) -> [usize; 3] {
        match self {
            Axis::X => [0, 1, 2],
            Axis::Y => [1, 2, 0],
            Axis::Z => [2, 0, 1],
        }
    }
}

/// A mapping set up for one design and tile.
#[derive(Debug, Clone, PartialEq)]
pub struct Projection {
    mapping: Mapping,
    /// Coordinate indices of `(a, e₁, e₂)`.
    frame: [usize; 3],
    /// The origin, mm.
    pub origin_mm: [f64; 3],
    /// The cylinder's or sphere's radius, mm.
    pub radius_mm: Option<f64>,
    /// One tile on the design, mm, as applied.
    pub tile_mm: [f64; 2],
    /// For box mapping: the projection (axis, positive side) of each of the design's triangles.
    box_faces: Vec<(usize, bool)>,
}

impl Projection {
    /// Sets up `options`' mapping for the welded, unrefined `surface` and `tile`.
    pub fn new(options: &DisplaceOptions, surface: &Surface, tile: &Texture) -> Result<Projection> {
        let positions = &surface.positions_mm;
        let origin_mm = options.origin_mm.unwrap_or_else(|| {
            let (lo, hi) = positions.iter().fold(
                ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
                |(lo, hi), p| {
                    (
                        [0, 1, 2].map(|k| lo[k].min(p[k])),
                        [0, 1, 2].map(|k| hi[k].max(p[k])),
                    )
                },
            );
            [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]))
        });
        let frame = options.axis.frame();
        let [a, e1, e2] = frame;
        let q = |p: &[f64; 3]| [0, 1, 2].map(|k| p[k] - origin_mm[k]);
        let radius_mm = match options.mapping {
            Mapping::Cylindrical | Mapping::Spherical => {
                let radius = options.radius_mm.unwrap_or_else(|| {
                    positions.iter().map(q).fold(0.0f64, |m, q| {
                        let axial = if options.mapping == Mapping::Spherical {
                            q[a]
                        } else {
                            0.0
                        };
                        m.max(q[e1].hypot(q[e2]).hypot(axial))
                    })
                });
                if radius <= 0.0 {
                    return Err(Error::parameter(
                        "radius_mm",
                        "the design has no extent around the axis: give --radius-mm or another axis or origin",
                    ));
                }
                Some(radius)
            }
            _ => None,
        };
        let (w_px, h_px) = tile.size();
        let mut width_mm = options.tile.width_mm;
        if let Some(radius) = radius_mm {
            let around = std::f64::consts::TAU * radius;
            width_mm = around / (around / width_mm).round().max(1.0);
        }
        // The tile's physical aspect: its pixels may be non-square (another instrument's file).
        let (dx, dy) = tile.spacing_mm();
        let height_mm = options
            .tile
            .height_mm
            .unwrap_or(width_mm * (h_px as f64 * dy) / (w_px as f64 * dx));
        let box_faces = if options.mapping == Mapping::Box {
            surface
                .triangles
                .iter()
                .map(|t| {
                    let [p, q, r] = t.map(|v| positions[v as usize]);
                    let n = super::cross(super::sub(q, p), super::sub(r, p));
                    let axis = (0..3).fold(
                        0,
                        |best, k| if n[k].abs() > n[best].abs() { k } else { best },
                    );
                    let axis = if n == [0.0; 3] { 2 } else { axis };
                    (axis, n[axis] >= 0.0)
                })
                .collect()
        } else {
            Vec::new()
        };
        Ok(Projection {
            mapping: options.mapping,
            frame,
            origin_mm,
            radius_mm,
            tile_mm: [width_mm, height_mm],
            box_faces,
        })
    }

    /// Coordinates of point `p` (mm) for mappings that depend on the point alone.
    fn of_point(&self, p: [f64; 3]) -> [f64; 2] {
        let q = [0, 1, 2].map(|k| p[k] - self.origin_mm[k]);
        let [a, e1, e2] = self.frame;
        let radius = self.radius_mm.unwrap_or(0.0);
        match self.mapping {
            Mapping::Cylindrical => [radius * q[e2].atan2(q[e1]), q[a]],
            Mapping::Spherical => [
                radius * q[e2].atan2(q[e1]),
                radius * q[a].atan2(q[e1].hypot(q[e2])),
            ],
            _ => [q[e1], q[e2]],
        }
    }

    /// Coordinates of corner `k` of triangle `t` of the refined `surface`.
    fn of_corner(&self, surface: &Surface, t: usize, k: usize) -> [f64; 2] {
        let p = surface.positions_mm[surface.triangles[t][k] as usize];
        match self.mapping {
            Mapping::Uv => {
                let [u, v] = surface.corner_uvs[t][k];
                [(u - 0.5) * self.tile_mm[0], (v - 0.5) * self.tile_mm[1]]
            }
            Mapping::Box => {
                let q = [0, 1, 2].map(|k| p[k] - self.origin_mm[k]);
                match self.box_faces[surface.parents[t] as usize] {
                    (0, true) => [q[1], q[2]],
                    (0, false) => [-q[1], q[2]],
                    (1, true) => [-q[0], q[2]],
                    (1, false) => [q[0], q[2]],
                    (_, true) => [q[0], q[1]],
                    (_, false) => [-q[0], q[1]],
                }
            }
            _ => self.of_point(p),
        }
    }

    /// The height (mm, not exaggerated) of every vertex of the refined `surface`: at its
    /// coordinates, or the mean over its distinct corner coordinates (module doc of
    /// [`super`]).
    pub fn vertex_heights_mm(&self, surface: &Surface, sampler: &TileSampler) -> Vec<f64> {
        if !matches!(self.mapping, Mapping::Box | Mapping::Uv) {
            return surface
                .positions_mm
                .par_iter()
                .map(|&p| sampler.height_mm(self.of_point(p)))
                .collect();
        }
        let mut corners: Vec<(u32, [f64; 2])> = (0..surface.triangles.len())
            .into_par_iter()
            .flat_map_iter(|t| {
                (0..3).map(move |k| (surface.triangles[t][k], self.of_corner(surface, t, k)))
            })
            .collect();
        let order = |x: &(u32, [f64; 2]), y: &(u32, [f64; 2])| {
            x.0.cmp(&y.0)
                .then(x.1[0].total_cmp(&y.1[0]))
                .then(x.1[1].total_cmp(&y.1[1]))
        };
        corners.par_sort_unstable_by(order);
        corners.dedup_by(|x, y| order(x, y).is_eq());
        let samples: Vec<f64> = corners
            .par_iter()
            .map(|&(_, st)| sampler.height_mm(st))
            .collect();
        let mut sums = vec![(0.0f64, 0u32); surface.positions_mm.len()];
        for (&(v, _), z) in corners.iter().zip(samples) {
            let sum = &mut sums[v as usize];
            sum.0 += z;
            sum.1 += 1;
        }
        sums.into_iter()
            .map(|(sum, n)| sum / n.max(1) as f64)
            .collect()
    }
}
