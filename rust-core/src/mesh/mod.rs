//! Triangle meshes of height fields (their OBJ, MTL, PLY, STL and 3MF files are written by
//! [`crate::formats`]).
//!
//! [`Mesh::from_height_field`] puts one vertex at the centre of every `step`-th pixel (the last
//! column and row always included, so the mesh spans the whole field) at
//! `x = (col + 0.5 − W/2)·Δx`, `y = (H/2 − row − 0.5)·Δy`, `z = height · exaggeration` (Δx, Δy
//! the field's spacings along x and y, equal for square pixels), all in mm in
//! the frame of [`crate::lights`] (x right, y up, z toward the camera). Each grid quad becomes two
//! triangles, counter-clockwise seen from +z, split along the same diagonal (lower-left to
//! upper-right), so normals point up. With a base thickness the sheet is closed into a printable
//! solid: vertical walls down from the boundary to a flat bottom `base_thickness_mm` below the
//! lowest vertex, the bottom triangulated without zero-area triangles, every face outward.
//!
//! Texture coordinates follow OpenGL (v up): `u = (col + ½)/W`, `v = 1 − (row + ½)/H`, so each
//! vertex (a pixel centre) samples the centre of its own texel, and a map image stored top row
//! first (as every map of this crate) lies upright on the mesh in Blender, Rhino and other
//! OpenGL-convention readers. Vertex colours are the albedo in 8-bit sRGB.

use crate::color::Encoding;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::heightfield::HeightField;

pub mod adaptive;

pub use adaptive::AdaptiveOptions;
pub(crate) use adaptive::{interpolate, Triangulation};

/// Largest mesh extent or relief, mm (1000 km): beyond it f32 vertices lose their precision.
pub const MAX_MESH_EXTENT_MM: f64 = 1e9;

/// An indexed triangle mesh in mm.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions in mm (x right, y up, z toward the camera).
    pub positions_mm: Vec<[f32; 3]>,
    /// Texture coordinates `(u, v)` in [0, 1], v up; one per vertex.
    pub uvs: Vec<[f32; 2]>,
    /// Vertex colours, 8-bit sRGB; empty if the mesh has none.
    pub colors: Vec<[u8; 3]>,
    /// Vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// How [`Mesh::from_height_field`] samples and shapes the field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshOptions {
    /// Keep every `step`-th column and row (≥ 1); the last column and row are always kept.
    pub step: usize,
    /// Multiplies the heights (> 0); 1 keeps true scale.
    pub relief_exaggeration: f64,
    /// Close the sheet into a solid whose flat bottom lies this far (mm, > 0) below the lowest
    /// (exaggerated) vertex; `None` leaves an open sheet.
    pub base_thickness_mm: Option<f64>,
}

impl Default for MeshOptions {
    fn default() -> Self {
        MeshOptions {
            step: 1,
            relief_exaggeration: 1.0,
            base_thickness_mm: None,
        }
    }
}

/// The material [`Mesh::write_obj`] references, texture paths relative to the OBJ's folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ObjMaterial {
    /// The material's name in `mesh.mtl`.
    pub name: String,
    /// Diffuse colour texture, e.g. `"albedo.png"`.
    pub albedo_texture: String,
    /// Tangent-space normal map (OpenGL convention), e.g. `"normals.png"`.
    pub normal_texture: Option<String>,
}

impl Mesh {
    /// Meshes `height` on the grid (see the module doc). `albedo` (linear RGB, same size)
    /// becomes the vertex colours. Fails on `step` 0, a field smaller than 2 × 2, non-finite
    /// heights, a non-positive or non-finite pixel size, exaggeration or thickness, or an albedo
    /// of another size.
    pub fn from_height_field(
        height: &HeightField,
        albedo: Option<&Grid<[f32; 3]>>,
        options: &MeshOptions,
    ) -> Result<Mesh> {
        if options.step == 0 {
            return Err(Error::parameter("mesh step", "must be at least 1"));
        }
        check(height, albedo, options)?;
        let (w, h) = (height.width(), height.height());
        let cols = samples(w, options.step);
        let rows = samples(h, options.step);
        let (nx, ny) = (cols.len(), rows.len());
        let ring_len = if options.base_thickness_mm.is_some() {
            2 * (nx + ny) - 4
        } else {
            0
        };
        let mut mesh = Mesh::with_capacity(
            nx * ny + ring_len,
            2 * (nx - 1) * (ny - 1) + 3 * ring_len,
            albedo.is_some(),
        )?;
        let sheet = Sheet::new(height, albedo, options.relief_exaggeration);
        for &row in &rows {
            for &col in &cols {
                sheet.push_vertex(&mut mesh, col, row);
            }
        }

        let index = |i: usize, j: usize| (j * nx + i) as u32;
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                // Row j is above row j + 1 (y up): a = upper left, b = upper right,
                // c = lower left, d = lower right.
                let (a, b, c, d) = (
                    index(i, j),
                    index(i + 1, j),
                    index(i, j + 1),
                    index(i + 1, j + 1),
                );
                mesh.triangles.push([c, d, b]);
                mesh.triangles.push([c, b, a]);
            }
        }

        if let Some(thickness) = options.base_thickness_mm {
            // The boundary counter-clockwise seen from +z, from the lower-left corner.
            let mut ring = Vec::with_capacity(ring_len);
            ring.extend((0..nx - 1).map(|i| index(i, ny - 1)));
            ring.extend((1..ny).rev().map(|j| index(nx - 1, j)));
            ring.extend((1..nx).rev().map(|i| index(i, 0)));
            ring.extend((0..ny - 1).map(|j| index(0, j)));
            mesh.close_base(&ring, nx + ny - 2, thickness);
        }
        Ok(mesh)
    }

    /// Meshes `height` adaptively ([`adaptive`]): the fewest vertices the greedy insertion needs
    /// so that no pixel centre is more than `adaptive.max_error_um` from the mesh's z (after
    /// exaggeration), or `adaptive.max_triangles` sheet triangles. Vertices, UVs, colours and
    /// the base are those of [`Mesh::from_height_field`] at the pixels kept; `options.step` must
    /// be 1. Returns the mesh and the largest deviation left, µm.
    pub fn adaptive(
        height: &HeightField,
        albedo: Option<&Grid<[f32; 3]>>,
        options: &MeshOptions,
        adaptive: &AdaptiveOptions,
    ) -> Result<(Mesh, f64)> {
        let (mesh, triangulation) = Mesh::adaptive_parts(height, albedo, options, adaptive)?;
        let error_um = triangulation.max_error * 1e3 * options.relief_exaggeration;
        Ok((mesh, error_um))
    }

    /// [`Mesh::adaptive`] with the triangulation of pixel centres it was built from.
    pub(crate) fn adaptive_parts(
        height: &HeightField,
        albedo: Option<&Grid<[f32; 3]>>,
        options: &MeshOptions,
        adaptive: &AdaptiveOptions,
    ) -> Result<(Mesh, Triangulation)> {
        if options.step != 1 {
            return Err(Error::parameter(
                "mesh step",
                format!(
                    "{}: a step applies to the full grid only; the adaptive mesh chooses its own vertices",
                    options.step
                ),
            ));
        }
        adaptive.check()?;
        check(height, albedo, options)?;
        let exaggeration = options.relief_exaggeration;
        let (w, h) = (height.width(), height.height());
        // The triangulation's working memory: at most the grid's, about 100 bytes a vertex.
        crate::error::reserve_working_memory("the adaptive mesh", w * h * 100)?;
        let tolerance_mm = adaptive.max_error_um * 1e-3 / exaggeration;
        let budget = adaptive.max_triangles.unwrap_or(usize::MAX);
        let triangulation = adaptive::triangulate(&height.heights_mm, tolerance_mm, budget);
        let pixels = &triangulation.pixels;
        let border =
            |[c, r]: [u32; 2]| c == 0 || r == 0 || c as usize == w - 1 || r as usize == h - 1;
        let ring_len = if options.base_thickness_mm.is_some() {
            pixels.iter().filter(|&&p| border(p)).count()
        } else {
            0
        };
        let mut mesh = Mesh::with_capacity(
            pixels.len() + ring_len,
            triangulation.triangles.len() + 3 * ring_len,
            albedo.is_some(),
        )?;
        let sheet = Sheet::new(height, albedo, exaggeration);
        for &[col, row] in pixels {
            sheet.push_vertex(&mut mesh, col as usize, row as usize);
        }
        mesh.triangles.extend_from_slice(&triangulation.triangles);
        if let Some(thickness) = options.base_thickness_mm {
            // Perimeter position counter-clockwise seen from +z, from the lower-left corner.
            let (right, bottom) = ((w - 1) as u64, (h - 1) as u64);
            let perimeter = |[c, r]: [u32; 2]| {
                let (c, r) = (c as u64, r as u64);
                if r == bottom {
                    c
                } else if c == right {
                    right + (bottom - r)
                } else if r == 0 {
                    right + bottom + (right - c)
                } else {
                    2 * right + bottom + r
                }
            };
            let mut ring: Vec<u32> = (0..pixels.len() as u32)
                .filter(|&v| border(pixels[v as usize]))
                .collect();
            ring.sort_unstable_by_key(|&v| perimeter(pixels[v as usize]));
            let corner = ring
                .iter()
                .position(|&v| pixels[v as usize] == [right as u32, 0])
                .expect("the corners are vertices");
            mesh.close_base(&ring, corner, thickness);
        }
        Ok((mesh, triangulation))
    }

    /// An empty mesh with room for `vertices` and `triangles`, its working memory reserved.
    fn with_capacity(vertices: usize, triangles: usize, colors: bool) -> Result<Mesh> {
        if vertices > u32::MAX as usize {
            return Err(Error::parameter(
                "mesh step",
                format!("{vertices} vertices exceed 32-bit indices; use a larger step"),
            ));
        }
        // Positions, UVs, colours and two triangles per vertex: about 64 bytes a vertex.
        crate::error::reserve_working_memory("the mesh", vertices * 64)?;
        Ok(Mesh {
            positions_mm: Vec::with_capacity(vertices),
            uvs: Vec::with_capacity(vertices),
            colors: Vec::with_capacity(if colors { vertices } else { 0 }),
            triangles: Vec::with_capacity(triangles),
        })
    }

    /// Adds walls and a flat bottom under the sheet whose boundary is `ring` (vertex indices
    /// counter-clockwise seen from +z, from the lower-left corner; the upper-right corner at
    /// position `corner`).
    fn close_base(&mut self, ring: &[u32], corner: usize, thickness_mm: f64) {
        let lowest = self
            .positions_mm
            .iter()
            .map(|p| p[2] as f64)
            .fold(f64::INFINITY, f64::min);
        let base_z = (lowest - thickness_mm) as f32;
        let base0 = self.positions_mm.len() as u32;
        for &top in ring {
            let [x, y, _] = self.positions_mm[top as usize];
            self.positions_mm.push([x, y, base_z]);
            self.uvs.push(self.uvs[top as usize]);
            if !self.colors.is_empty() {
                self.colors.push(self.colors[top as usize]);
            }
        }

        // Walls: going counter-clockwise, outside is to the right, so (bp, bq, tq) faces out.
        let n = ring.len();
        for k in 0..n {
            let q = (k + 1) % n;
            let (tp, tq) = (ring[k], ring[q]);
            let (bp, bq) = (base0 + k as u32, base0 + q as u32);
            self.triangles.push([bp, bq, tq]);
            self.triangles.push([bp, tq, tp]);
        }

        // Bottom: zip chain A (lower-left → lower-right → upper-right, counter-clockwise) with
        // chain B (lower-left → upper-left → upper-right, clockwise), advancing the one whose
        // next vertex is nearer along its arc. Collinear triples only arise with a shared end
        // corner, so the first and last triangles take the corners and no other triangle
        // touches them; every other rung joins two different sides.
        let chain_a: Vec<u32> = (0..=corner).map(|i| base0 + i as u32).collect();
        let chain_b: Vec<u32> = (corner..=n).rev().map(|j| base0 + (j % n) as u32).collect();
        let arc = |chain: &[u32]| {
            let mut length = vec![0.0f64; chain.len()];
            for s in 1..chain.len() {
                let (p, q) = (
                    self.positions_mm[chain[s - 1] as usize],
                    self.positions_mm[chain[s] as usize],
                );
                length[s] =
                    length[s - 1] + (q[0] as f64 - p[0] as f64).hypot(q[1] as f64 - p[1] as f64);
            }
            length
        };
        let (arc_a, arc_b) = (arc(&chain_a), arc(&chain_b));
        let (a, b) = (|i: usize| chain_a[i], |j: usize| chain_b[j]);
        let (last_a, last_b) = (chain_a.len() - 2, chain_b.len() - 2);
        // Clockwise seen from +z, so the bottom faces down.
        self.triangles.push([a(0), b(1), a(1)]);
        let (mut i, mut j) = (1, 1);
        while i < last_a || j < last_b {
            let advance_a = j == last_b || (i < last_a && arc_a[i + 1] <= arc_b[j + 1]);
            if advance_a {
                self.triangles.push([a(i), b(j), a(i + 1)]);
                i += 1;
            } else {
                self.triangles.push([b(j), b(j + 1), a(i)]);
                j += 1;
            }
        }
        self.triangles.push([a(last_a), b(last_b), a(corner)]);
    }
}

/// Checks what both meshers need: a field of at least 2 × 2 finite heights, a valid pixel size,
/// exaggeration and thickness, an albedo of the field's size, and extents f32 can hold.
fn check(
    height: &HeightField,
    albedo: Option<&Grid<[f32; 3]>>,
    options: &MeshOptions,
) -> Result<()> {
    let (w, h) = (height.width(), height.height());
    let positive = |v: f64| v.is_finite() && v > 0.0;
    // The last column and row are always kept, so ≥ 2 samples per axis iff ≥ 2 pixels.
    if w < 2 || h < 2 {
        return Err(Error::parameter(
            "height field",
            format!("is {w}×{h} pixels; a mesh needs at least 2×2"),
        ));
    }
    height.check_spacing()?;
    let exaggeration = options.relief_exaggeration;
    if !positive(exaggeration) {
        return Err(Error::parameter(
            "relief exaggeration",
            format!("{exaggeration}; must be finite and > 0"),
        ));
    }
    if let Some(t) = options.base_thickness_mm.filter(|&t| !positive(t)) {
        return Err(Error::parameter(
            "base thickness",
            format!("{t} mm; must be finite and > 0"),
        ));
    }
    if let Some(a) = albedo.filter(|a| a.width() != w || a.height() != h) {
        return Err(Error::parameter(
            "albedo",
            format!(
                "is {}×{} pixels but the height field is {w}×{h}",
                a.width(),
                a.height()
            ),
        ));
    }
    if let Some(i) = height
        .heights_mm
        .as_slice()
        .iter()
        .position(|z| !z.is_finite())
    {
        return Err(Error::parameter(
            "height field",
            format!("non-finite height at column {}, row {}", i % w, i / w),
        ));
    }
    // Vertices are f32 millimetres: extents must stay far inside its range.
    let (lo, hi) = height.range_mm();
    let relief_mm =
        f64::from(lo.abs().max(hi.abs())) * exaggeration + options.base_thickness_mm.unwrap_or(0.0);
    let extent_mm = (w as f64 * height.pixel_size_mm).max(h as f64 * height.pixel_size_y_mm);
    if !(relief_mm < MAX_MESH_EXTENT_MM && extent_mm < MAX_MESH_EXTENT_MM) {
        return Err(Error::parameter(
            "mesh size",
            format!(
                "{extent_mm:e} mm across with {relief_mm:e} mm of relief and base: a mesh in f32 millimetres must stay within {MAX_MESH_EXTENT_MM:e} mm (check the pixel size and the relief exaggeration)"
            ),
        ));
    }
    Ok(())
}

/// The sheet's vertex at a pixel centre: position, UV and colour as the module doc defines them.
struct Sheet<'a> {
    height: &'a HeightField,
    albedo: Option<&'a Grid<[f32; 3]>>,
    exaggeration: f64,
}

impl<'a> Sheet<'a> {
    fn new(height: &'a HeightField, albedo: Option<&'a Grid<[f32; 3]>>, exaggeration: f64) -> Self {
        Sheet {
            height,
            albedo,
            exaggeration,
        }
    }

    fn push_vertex(&self, mesh: &mut Mesh, col: usize, row: usize) {
        let (w, h) = (self.height.width() as f64, self.height.height() as f64);
        let (dx, dy) = self.height.spacing_mm();
        let (c, r) = (col as f64, row as f64);
        let z = self.height.heights_mm.row(row)[col] as f64 * self.exaggeration;
        mesh.positions_mm.push([
            ((c + 0.5 - w / 2.0) * dx) as f32,
            ((h / 2.0 - r - 0.5) * dy) as f32,
            z as f32,
        ]);
        mesh.uvs
            .push([((c + 0.5) / w) as f32, (1.0 - (r + 0.5) / h) as f32]);
        if let Some(albedo) = self.albedo {
            mesh.colors
                .push(albedo.row(row)[col].map(|v| Encoding::Srgb.encode_u8(v)));
        }
    }
}

/// Sample positions along an axis of `n ≥ 1` pixels: every `step`-th, plus the last.
fn samples(n: usize, step: usize) -> Vec<usize> {
    let mut positions: Vec<usize> = (0..n).step_by(step).collect();
    if positions.last() != Some(&(n - 1)) {
        positions.push(n - 1);
    }
    positions
}

pub(crate) fn unit_normal(p: [f32; 3], q: [f32; 3], r: [f32; 3]) -> [f32; 3] {
    let (u, v) = (sub(q, p), sub(r, p));
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let length = n.iter().map(|c| c * c).sum::<f64>().sqrt();
    if length > 0.0 {
        n.map(|c| (c / length) as f32)
    } else {
        [0.0; 3]
    }
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f64; 3] {
    [0, 1, 2].map(|k| a[k] as f64 - b[k] as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn field(w: usize, h: usize, pixel: f64, f: impl Fn(f64, f64) -> f64) -> HeightField {
        let plane = crate::lights::SamplePlane {
            width: w,
            height: h,
            pixel_size_mm: pixel,
        };
        HeightField::square(
            Grid::from_fn(w, h, |c, r| {
                let (x, y) = plane.position_mm(c, r);
                f(x, y) as f32
            }),
            pixel,
        )
    }

    fn bumpy(w: usize, h: usize) -> HeightField {
        field(w, h, 0.05, |x, y| {
            0.02 * (x * 3.0).sin() * (y * 2.0).cos() + 0.003 * x
        })
    }

    fn mesh(f: &HeightField, step: usize, base: Option<f64>) -> Mesh {
        let options = MeshOptions {
            step,
            base_thickness_mm: base,
            ..MeshOptions::default()
        };
        Mesh::from_height_field(f, None, &options).unwrap()
    }

    /// Twice the signed area of the triangle's xy projection.
    fn area2_xy(m: &Mesh, t: [u32; 3]) -> f64 {
        let [p, q, r] = t.map(|v| m.positions_mm[v as usize]);
        let (u, v) = (sub(q, p), sub(r, p));
        u[0] * v[1] - u[1] * v[0]
    }

    fn signed_volume(m: &Mesh) -> f64 {
        m.triangles
            .iter()
            .map(|t| {
                let [p, q, r] = t.map(|v| m.positions_mm[v as usize].map(|c| c as f64));
                let cross = [
                    q[1] * r[2] - q[2] * r[1],
                    q[2] * r[0] - q[0] * r[2],
                    q[0] * r[1] - q[1] * r[0],
                ];
                (p[0] * cross[0] + p[1] * cross[1] + p[2] * cross[2]) / 6.0
            })
            .sum()
    }

    #[test]
    fn counts_for_steps_including_non_divisible_sizes() {
        // (w, h, step) → samples per axis: every step-th plus the last.
        for (w, h, step, nx, ny) in [
            (7, 5, 1, 7, 5),
            (7, 5, 2, 4, 3),
            (8, 6, 2, 5, 4),
            (8, 6, 3, 4, 3),
            (7, 5, 3, 3, 3),
            (2, 2, 5, 2, 2),
        ] {
            let f = bumpy(w, h);
            let open = mesh(&f, step, None);
            assert_eq!(open.positions_mm.len(), nx * ny, "{w}×{h} step {step}");
            assert_eq!(open.uvs.len(), nx * ny);
            assert!(open.colors.is_empty());
            assert_eq!(open.triangles.len(), 2 * (nx - 1) * (ny - 1));
            let ring = 2 * (nx + ny) - 4;
            let solid = mesh(&f, step, Some(1.0));
            assert_eq!(solid.positions_mm.len(), nx * ny + ring);
            // Sheet + walls (2 per ring edge) + bottom (ring − 2).
            assert_eq!(
                solid.triangles.len(),
                2 * (nx - 1) * (ny - 1) + 2 * ring + ring - 2
            );
        }
    }

    #[test]
    fn extents_in_mm_and_uvs() {
        let (w, h, pixel) = (9, 6, 0.1);
        let f = field(w, h, pixel, |x, y| 0.01 * x + 0.02 * y);
        let m = mesh(&f, 4, None); // cols 0 4 8, rows 0 4 5
        let first = m.positions_mm[0];
        let last = *m.positions_mm.last().unwrap();
        let eps = 1e-6;
        assert!((first[0] as f64 + (w as f64 / 2.0 - 0.5) * pixel).abs() < eps);
        assert!(
            (first[1] as f64 - (h as f64 / 2.0 - 0.5) * pixel).abs() < eps,
            "row 0 is the top"
        );
        assert!((last[0] as f64 - (w as f64 / 2.0 - 0.5) * pixel).abs() < eps);
        assert!((last[1] as f64 + (h as f64 / 2.0 - 0.5) * pixel).abs() < eps);
        assert!((first[2] as f64 - (0.01 * first[0] as f64 + 0.02 * first[1] as f64)).abs() < 1e-6);
        // Each vertex samples the centre of its texel: u = (col + ½)/W, v = 1 − (row + ½)/H.
        let close = |a: [f32; 2], b: [f64; 2]| {
            (a[0] as f64 - b[0]).abs() < 1e-6 && (a[1] as f64 - b[1]).abs() < 1e-6
        };
        assert!(close(m.uvs[0], [0.5 / 9.0, 1.0 - 0.5 / 6.0]));
        assert!(close(*m.uvs.last().unwrap(), [8.5 / 9.0, 1.0 - 5.5 / 6.0]));
        assert!(close(m.uvs[1], [4.5 / 9.0, 1.0 - 0.5 / 6.0]));
        // Exaggeration scales z only.
        let options = MeshOptions {
            step: 4,
            relief_exaggeration: 10.0,
            base_thickness_mm: None,
        };
        let e = Mesh::from_height_field(&f, None, &options).unwrap();
        for (p, q) in m.positions_mm.iter().zip(&e.positions_mm) {
            assert_eq!((p[0], p[1]), (q[0], q[1]));
            assert!((q[2] - 10.0 * p[2]).abs() < 1e-6);
        }
    }

    #[test]
    fn colours_are_srgb_of_linear_albedo() {
        let f = bumpy(3, 2);
        let albedo = Grid::from_fn(3, 2, |c, _| {
            [0.0, 0.5, 1.0].map(|v: f32| v * (c == 0) as u8 as f32 + 0.5 * (c != 0) as u8 as f32)
        });
        let m = Mesh::from_height_field(&f, Some(&albedo), &MeshOptions::default()).unwrap();
        assert_eq!(m.colors.len(), 6);
        assert_eq!(m.colors[0], [0, 188, 255]);
        assert_eq!(m.colors[1], [188, 188, 188]);
    }

    #[test]
    fn open_sheet_faces_up() {
        for step in [1, 2, 3] {
            let m = mesh(&bumpy(11, 8), step, None);
            for &t in &m.triangles {
                assert!(area2_xy(&m, t) > 0.0, "counter-clockwise from +z");
                assert!(
                    unit_normal(
                        m.positions_mm[t[0] as usize],
                        m.positions_mm[t[1] as usize],
                        m.positions_mm[t[2] as usize]
                    )[2] > 0.0
                );
            }
        }
    }

    #[test]
    fn closed_solid_is_manifold_with_the_right_volume() {
        for (w, h, step) in [(2, 2, 1), (3, 2, 1), (11, 8, 1), (11, 8, 3), (20, 7, 4)] {
            let f = bumpy(w, h);
            let thickness = 0.5;
            let m = mesh(&f, step, Some(thickness));
            // Every directed edge once, and its reverse once: closed, manifold, oriented.
            let mut edges: HashMap<(u32, u32), usize> = HashMap::new();
            for t in &m.triangles {
                assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
                for k in 0..3 {
                    *edges.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
                }
            }
            for (&(p, q), &count) in &edges {
                assert_eq!(
                    count, 1,
                    "edge {p}→{q} used {count} times ({w}×{h} step {step})"
                );
                assert_eq!(edges.get(&(q, p)), Some(&1), "edge {p}→{q} has no opposite");
            }
            // No zero-area triangles anywhere.
            for t in &m.triangles {
                let [p, q, r] = t.map(|v| m.positions_mm[v as usize]);
                let n = {
                    let (u, v) = (sub(q, p), sub(r, p));
                    [
                        u[1] * v[2] - u[2] * v[1],
                        u[2] * v[0] - u[0] * v[2],
                        u[0] * v[1] - u[1] * v[0],
                    ]
                };
                assert!(
                    n.iter().map(|c| c * c).sum::<f64>().sqrt() > 1e-9,
                    "degenerate {t:?}"
                );
            }
            // The bottom faces down, at the base level.
            let sheet_vertices = samples(w, step).len() * samples(h, step).len();
            let lowest = m.positions_mm[..sheet_vertices]
                .iter()
                .map(|p| p[2] as f64)
                .fold(f64::INFINITY, f64::min);
            let base = lowest - thickness;
            assert!(m.positions_mm[sheet_vertices..]
                .iter()
                .all(|p| (p[2] as f64 - base).abs() < 1e-6));
            let bottom: Vec<_> = m
                .triangles
                .iter()
                .filter(|t| {
                    t.iter()
                        .all(|&v| (m.positions_mm[v as usize][2] as f64 - base).abs() < 1e-6)
                })
                .collect();
            assert!(!bottom.is_empty());
            assert!(bottom.iter().all(|&&t| area2_xy(&m, t) < 0.0));
            // Volume: exactly the prisms under the sheet triangles, and ≈ area × mean height.
            let sheet_triangles = 2 * (samples(w, step).len() - 1) * (samples(h, step).len() - 1);
            let prisms: f64 = m.triangles[..sheet_triangles]
                .iter()
                .map(|&t| {
                    let mean_z = t
                        .iter()
                        .map(|&v| m.positions_mm[v as usize][2] as f64)
                        .sum::<f64>()
                        / 3.0;
                    area2_xy(&m, t) / 2.0 * (mean_z - base)
                })
                .sum();
            let volume = signed_volume(&m);
            assert!(volume > 0.0);
            assert!(
                (volume - prisms).abs() < 1e-6 * prisms,
                "{volume} vs {prisms}"
            );
            let area = ((w - 1) as f64 * f.pixel_size_mm) * ((h - 1) as f64 * f.pixel_size_mm);
            let rough = area * (f.mean_mm() - base);
            assert!((volume - rough).abs() < 0.05 * rough, "{volume} vs {rough}");
        }
    }

    #[test]
    fn rejects_bad_parameters() {
        let f = bumpy(4, 3);
        let bad = |options: MeshOptions| {
            assert!(matches!(
                Mesh::from_height_field(&f, None, &options),
                Err(Error::Parameter { .. })
            ))
        };
        let d = MeshOptions::default();
        bad(MeshOptions { step: 0, ..d });
        for e in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            bad(MeshOptions {
                relief_exaggeration: e,
                ..d
            });
        }
        for t in [0.0, -0.1, f64::NAN] {
            bad(MeshOptions {
                base_thickness_mm: Some(t),
                ..d
            });
        }
        for (w, h) in [(1, 5), (5, 1), (0, 0)] {
            assert!(Mesh::from_height_field(&bumpy(w, h), None, &d).is_err());
        }
        let mut nan = f.clone();
        nan.heights_mm.as_mut_slice()[5] = f32::NAN;
        assert!(Mesh::from_height_field(&nan, None, &d).is_err());
        let albedo = Grid::filled(3, 3, [0.5f32; 3]);
        assert!(Mesh::from_height_field(&f, Some(&albedo), &d).is_err());
    }

    fn written(m: &Mesh, name: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        match name.rsplit('.').next() {
            Some("ply") => m.write_ply(&path).unwrap(),
            Some("stl") => m.write_stl(&path).unwrap(),
            _ => unreachable!(),
        }
        (dir, path)
    }

    #[test]
    fn ply_header_and_size() {
        let f = bumpy(6, 4);
        let albedo = Grid::filled(6, 4, [0.2f32, 0.4, 0.8]);
        let options = MeshOptions {
            step: 2,
            ..MeshOptions::default()
        };
        let coloured = Mesh::from_height_field(&f, Some(&albedo), &options).unwrap();
        let plain = Mesh::from_height_field(&f, None, &options).unwrap();
        for (m, record) in [(&coloured, 12 + 3 + 8), (&plain, 12 + 8)] {
            let (_dir, path) = written(m, "m.ply");
            let bytes = std::fs::read(path).unwrap();
            let end = bytes
                .windows(11)
                .position(|w| w == b"end_header\n")
                .unwrap()
                + 11;
            let header = std::str::from_utf8(&bytes[..end]).unwrap();
            let lines: Vec<&str> = header.lines().collect();
            assert_eq!(lines[0], "ply");
            assert_eq!(lines[1], "format binary_little_endian 1.0");
            assert!(lines.contains(&format!("element vertex {}", m.positions_mm.len()).as_str()));
            assert!(lines.contains(&format!("element face {}", m.triangles.len()).as_str()));
            assert!(lines.contains(&"property list uchar int vertex_indices"));
            assert_eq!(lines.contains(&"property uchar red"), !m.colors.is_empty());
            assert!(lines.contains(&"property float s") && lines.contains(&"property float t"));
            assert_eq!(
                bytes.len(),
                end + m.positions_mm.len() * record + m.triangles.len() * 13
            );
            let x = f32::from_le_bytes(bytes[end..end + 4].try_into().unwrap());
            assert_eq!(x, m.positions_mm[0][0]);
            let face = end + m.positions_mm.len() * record;
            assert_eq!(bytes[face], 3);
            let v1 = i32::from_le_bytes(bytes[face + 5..face + 9].try_into().unwrap());
            assert_eq!(v1 as u32, m.triangles[0][1]);
            if !m.colors.is_empty() {
                assert_eq!(&bytes[end + 12..end + 15], &m.colors[0]);
            }
        }
    }

    #[test]
    fn stl_size_header_and_normals() {
        let m = mesh(&bumpy(7, 5), 1, Some(0.3));
        let (_dir, path) = written(&m, "m.stl");
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(bytes.len(), 84 + 50 * m.triangles.len());
        assert!(std::str::from_utf8(&bytes[..80]).unwrap().contains("mm"));
        assert_eq!(
            u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize,
            m.triangles.len()
        );
        let float = |at: usize| f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
        for (k, t) in m.triangles.iter().enumerate() {
            let at = 84 + 50 * k;
            let n = [float(at), float(at + 4), float(at + 8)];
            assert!((n.iter().map(|c| c * c).sum::<f32>() - 1.0).abs() < 1e-5);
            assert_eq!(
                [float(at + 12), float(at + 16), float(at + 20)],
                m.positions_mm[t[0] as usize]
            );
            assert_eq!(&bytes[at + 48..at + 50], &[0, 0]);
        }
        // The first facet is on the sheet: normal up.
        assert!(float(84 + 8) > 0.0);
    }

    fn material() -> ObjMaterial {
        ObjMaterial {
            name: "scan".into(),
            albedo_texture: "albedo.png".into(),
            normal_texture: Some("normals.png".into()),
        }
    }

    #[test]
    fn obj_lines_and_mtl() {
        let m = mesh(&bumpy(8, 6), 3, Some(0.2));
        let dir = tempfile::tempdir().unwrap();
        let obj = dir.path().join("mesh.obj");
        m.write_obj(&obj, Some(&material())).unwrap();
        let text = std::fs::read_to_string(&obj).unwrap();
        let count = |prefix: &str| text.lines().filter(|l| l.starts_with(prefix)).count();
        assert_eq!(count("v "), m.positions_mm.len());
        assert_eq!(count("vt "), m.uvs.len());
        assert_eq!(count("f "), m.triangles.len());
        assert!(text.lines().any(|l| l == "mtllib mesh.mtl"));
        assert!(text.lines().any(|l| l == "usemtl scan"));
        assert!(text.lines().next().unwrap().starts_with('#') && text.contains("mm"));
        for (line, p) in text
            .lines()
            .filter(|l| l.starts_with("v "))
            .zip(&m.positions_mm)
        {
            let values: Vec<f32> = line[2..].split(' ').map(|v| v.parse().unwrap()).collect();
            for k in 0..3 {
                assert!((values[k] - p[k]).abs() <= 1e-6, "{line} vs {p:?}");
            }
        }
        for line in text.lines().filter(|l| l.starts_with("f ")) {
            let corners: Vec<&str> = line[2..].split(' ').collect();
            assert_eq!(corners.len(), 3);
            for c in corners {
                let (v, t) = c.split_once('/').unwrap();
                assert_eq!(v, t);
                let v: usize = v.parse().unwrap();
                assert!((1..=m.positions_mm.len()).contains(&v));
            }
        }
        let mtl = std::fs::read_to_string(dir.path().join("mesh.mtl")).unwrap();
        for line in [
            "newmtl scan",
            "Kd 1 1 1",
            "map_Kd albedo.png",
            "map_Bump -bm 1 normals.png",
            "norm normals.png",
        ] {
            assert!(mtl.lines().any(|l| l == line), "{line} missing in\n{mtl}");
        }
        // Without a material: no mtllib, no MTL file.
        let bare = dir.path().join("bare.obj");
        m.write_obj(&bare, None).unwrap();
        assert!(!std::fs::read_to_string(&bare).unwrap().contains("mtllib"));
        assert!(!dir.path().join("bare.mtl").exists());
    }

    #[test]
    fn obj_reads_back_with_tobj() {
        let (w, h, pixel) = (13, 9, 0.02);
        let f = field(w, h, pixel, |x, y| 0.004 * (x * 40.0).sin() + 0.002 * y);
        let m = mesh(&f, 2, None);
        let dir = tempfile::tempdir().unwrap();
        let obj = dir.path().join("mesh.obj");
        m.write_obj(&obj, Some(&material())).unwrap();
        let (models, materials) = tobj::load_obj(&obj, &tobj::GPU_LOAD_OPTIONS).unwrap();
        assert_eq!(models.len(), 1);
        let model = &models[0].mesh;
        assert_eq!(model.positions.len(), 3 * m.positions_mm.len());
        assert_eq!(model.indices.len(), 3 * m.triangles.len());
        let xs: Vec<f32> = model.positions.chunks(3).map(|p| p[0]).collect();
        let ys: Vec<f32> = model.positions.chunks(3).map(|p| p[1]).collect();
        let span = |v: &[f32]| {
            v.iter().fold(f32::MIN, |a, &b| a.max(b)) - v.iter().fold(f32::MAX, |a, &b| a.min(b))
        };
        assert!((span(&xs) as f64 - (w - 1) as f64 * pixel).abs() < 1e-6);
        assert!((span(&ys) as f64 - (h - 1) as f64 * pixel).abs() < 1e-6);
        assert_eq!(model.texcoords.len(), 2 * m.positions_mm.len());
        assert!(model.texcoords.iter().all(|t| (0.0..=1.0).contains(t)));
        let materials = materials.unwrap();
        assert_eq!(model.material_id, Some(0));
        assert_eq!(materials[0].name, "scan");
        assert_eq!(materials[0].diffuse_texture.as_deref(), Some("albedo.png"));
        assert_eq!(
            materials[0].unknown_param.get("norm").map(String::as_str),
            Some("normals.png")
        );
    }
}
