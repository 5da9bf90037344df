//! Displacement of a design by a texture: a triangle mesh (a chair seat, a phone case, read from
//! OBJ, PLY or STL, or handed over as arrays through the C ABI) gets the texture's relief, each
//! vertex moved along its normal by the texture's height there.
//!
//! 1. **Weld** ([`weld`]): vertices at exactly the same position become one (a box whose faces
//!    carry their own vertices, an STL's per-facet corners, the two copies of a UV seam);
//!    unreferenced vertices and triangles that collapse are dropped. Every later value is one
//!    per welded position, so surfaces that touched still touch: the largest gap a seam can
//!    open is 0 by construction.
//! 2. **Refine** ([`refine`]): conforming longest-edge bisection until every edge is at most one
//!    texture pixel on the design, or the face budget is reached.
//! 3. **Normals**: angle-weighted vertex normals (Thürmer & Wüthrich 1998: each face's unit
//!    normal weighted by its angle at the vertex), which — unlike area weights — do not depend
//!    on how a flat face is split, so refinement leaves them as they were. Normals follow the
//!    winding: counter-clockwise seen from outside gives outward normals.
//! 4. **Map** ([`mapping`]): texture coordinates `(s, t)` in mm on the tile plane for every
//!    triangle corner — planar, box, cylindrical, spherical or the mesh's own UVs.
//! 5. **Sample** ([`sample`]): the texture's seamless tile ([`crate::remix::tile::seamless_tile`],
//!    the periodic component of its height) repeated without a seam and sampled by periodic
//!    bicubic convolution in mm. A vertex whose corners carry different coordinates (on a UV
//!    seam, on the edge between two box projections) takes the **mean of the heights at its
//!    distinct coordinates**, so both sides of the seam get the same one value.
//! 6. **Displace**: `position + normal × height × relief_exaggeration`; positive heights (toward
//!    the camera in the scan) move outward. Heights are the scan's, in mm, not scaled with the
//!    tile: the tile size sets the lateral scale, the exaggeration the vertical one.
//!
//! [`render`] gives the same relief for a renderer to apply at render time (Rhino's
//! `MeshDisplacementInfo`): the seamless tile as the displacement image, its black and white
//! offsets and the texture mapping, without making the geometry.
//!
//! The design's coordinates are mm unless [`DisplaceOptions::unit_mm`] says how many mm one of
//! its units is (25.4 for inches): everything is computed in mm and the result is given back in
//! the design's units. Memory is bounded by the face budget ([`DisplaceOptions::max_faces`]),
//! checked before each refinement pass allocates, with the pass's working memory reserved first
//! ([`crate::error::reserve_working_memory`]).

pub mod files;
pub mod mapping;
pub mod refine;
pub mod render;
pub mod sample;
pub mod weld;

use std::str::FromStr;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::mesh::{Mesh, MAX_MESH_EXTENT_MM};
use crate::progress::{Part, Progress};
use crate::remix::tile::seamless_tile;
use crate::texture::Texture;

pub use crate::formats::mesh_read::{read_target, write_displaced, MeshFile, TargetMesh};
pub use files::displace_file;
pub use mapping::{Axis, Mapping};
pub use render::{render_displacement, RenderDisplacement, RenderMapping};

/// The default face budget: 1 M triangles, well below the ~2 M at which slicers are reported to
/// fail.
pub const DEFAULT_MAX_FACES: usize = 1 << 20;

/// The largest face budget: vertex indices stay within 32 bits.
pub const MAX_FACES: usize = 1 << 30;

impl TargetMesh {
    /// A target from flat arrays, as a C caller holds them: `xyz` (3 per vertex), `indices`
    /// (3 per triangle) and optionally `uv` (2 per vertex).
    pub fn from_arrays(xyz: &[f64], indices: &[u32], uv: Option<&[f64]>) -> Result<TargetMesh> {
        if !xyz.len().is_multiple_of(3) || !indices.len().is_multiple_of(3) {
            return Err(Error::parameter(
                "target mesh",
                format!(
                    "{} coordinates and {} indices: expected 3 per vertex and 3 per triangle",
                    xyz.len(),
                    indices.len()
                ),
            ));
        }
        let vertices = xyz.len() / 3;
        if let Some(uv) = uv.filter(|uv| uv.len() != 2 * vertices) {
            return Err(Error::parameter(
                "target mesh",
                format!(
                    "{} texture coordinates for {vertices} vertices: expected 2 per vertex",
                    uv.len()
                ),
            ));
        }
        let target = TargetMesh {
            positions: xyz.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect(),
            triangles: indices
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect(),
            uvs: uv.map(|uv| uv.chunks_exact(2).map(|c| [c[0], c[1]]).collect()),
        };
        target.check()?;
        Ok(target)
    }

    /// Indices in range, finite coordinates, one UV per vertex.
    pub(crate) fn check(&self) -> Result<()> {
        let n = self.positions.len();
        if let Some((t, tri)) = self
            .triangles
            .iter()
            .enumerate()
            .find(|(_, tri)| tri.iter().any(|&v| v as usize >= n))
        {
            return Err(Error::parameter(
                "target mesh",
                format!("triangle {t} has vertex indices {tri:?}, but there are {n} vertices"),
            ));
        }
        if let Some(v) = self
            .positions
            .iter()
            .position(|p| p.iter().any(|c| !c.is_finite()))
        {
            return Err(Error::parameter(
                "target mesh",
                format!("vertex {v} has a non-finite coordinate"),
            ));
        }
        match &self.uvs {
            Some(uvs) if uvs.len() != n => Err(Error::parameter(
                "target mesh",
                format!("{} texture coordinates for {n} vertices", uvs.len()),
            )),
            Some(uvs) => match uvs.iter().position(|c| c.iter().any(|v| !v.is_finite())) {
                Some(v) => Err(Error::parameter(
                    "target mesh",
                    format!("vertex {v} has a non-finite texture coordinate"),
                )),
                None => Ok(()),
            },
            None => Ok(()),
        }
    }
}

/// The physical size one texture tile covers on the design, mm: `W` or `WxH` (`H` defaults to
/// `W` times the tile's physical aspect ratio `H·Δy / (W·Δx)`, so the texture is not stretched).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TileSize {
    /// Along the texture's x (s), mm.
    pub width_mm: f64,
    /// Along the texture's y (t), mm; `None`: from the width and the tile's aspect ratio.
    pub height_mm: Option<f64>,
}

impl FromStr for TileSize {
    type Err = String;

    fn from_str(text: &str) -> std::result::Result<TileSize, String> {
        let expected = || format!("`{text}`: expected W or WxH in mm, e.g. 5 or 5x4");
        let parse = |v: &str| v.trim().parse::<f64>().map_err(|_| expected());
        Ok(match text.split_once(['x', 'X']) {
            Some((w, h)) => TileSize {
                width_mm: parse(w)?,
                height_mm: Some(parse(h)?),
            },
            None => TileSize {
                width_mm: parse(text)?,
                height_mm: None,
            },
        })
    }
}

/// How [`displace`] maps, refines and moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplaceOptions {
    /// How texture coordinates are found.
    pub mapping: Mapping,
    /// The projection direction of [`Mapping::Planar`], the axis of [`Mapping::Cylindrical`]
    /// and the polar axis of [`Mapping::Spherical`].
    pub axis: Axis,
    /// The origin of the projections, mm; `None`: the centre of the design's bounding box.
    pub origin_mm: Option<[f64; 3]>,
    /// The radius of the cylinder or sphere the texture is wrapped on, mm; `None`: the largest
    /// distance of a vertex from the axis (cylinder) or the origin (sphere).
    pub radius_mm: Option<f64>,
    /// What one texture tile covers on the design.
    pub tile: TileSize,
    /// Crop the texture to whole structural periods before making it seamless
    /// ([`seamless_tile`]).
    pub whole_periods: bool,
    /// Multiplies the heights (finite, > 0).
    pub relief_exaggeration: f64,
    /// Most triangles of the result (at most [`MAX_FACES`]).
    pub max_faces: usize,
    /// mm per unit of the design's coordinates (1: the design is in mm).
    pub unit_mm: f64,
}

impl DisplaceOptions {
    /// Mapping and tile size with every other option at its default.
    pub fn new(mapping: Mapping, tile: TileSize) -> DisplaceOptions {
        DisplaceOptions {
            mapping,
            axis: Axis::Z,
            origin_mm: None,
            radius_mm: None,
            tile,
            whole_periods: false,
            relief_exaggeration: 1.0,
            max_faces: DEFAULT_MAX_FACES,
            unit_mm: 1.0,
        }
    }

    fn check(&self) -> Result<()> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let checks = [
            ("relief_exaggeration", self.relief_exaggeration, ""),
            ("unit_mm", self.unit_mm, " mm"),
            ("tile_mm", self.tile.width_mm, " mm"),
            ("tile_mm", self.tile.height_mm.unwrap_or(1.0), " mm"),
            ("radius_mm", self.radius_mm.unwrap_or(1.0), " mm"),
        ];
        for (name, value, unit) in checks {
            if !positive(value) {
                return Err(Error::parameter(
                    name,
                    format!("{value}{unit}; must be finite and > 0"),
                ));
            }
        }
        if let Some(origin) = self.origin_mm.filter(|o| o.iter().any(|c| !c.is_finite())) {
            return Err(Error::parameter(
                "origin_mm",
                format!("{origin:?}; must be finite"),
            ));
        }
        if !(1..=MAX_FACES).contains(&self.max_faces) {
            return Err(Error::parameter(
                "max_faces",
                format!("{}; must be 1 … {MAX_FACES}", self.max_faces),
            ));
        }
        Ok(())
    }
}

/// What [`displace`] did, in mm.
#[derive(Debug, Clone, PartialEq)]
pub struct DisplaceReport {
    /// Vertices of the design as given.
    pub input_vertices: usize,
    /// Triangles of the design as given.
    pub input_triangles: usize,
    /// Vertices after welding coincident ones.
    pub welded_vertices: usize,
    /// Triangles dropped because two of their corners welded into one.
    pub collapsed_triangles: usize,
    /// Vertices of the result.
    pub vertices: usize,
    /// Triangles of the result.
    pub triangles: usize,
    /// Refinement passes run.
    pub passes: usize,
    /// The edge length refinement aims at: one texture pixel on the design, mm.
    pub texture_pixel_mm: f64,
    /// The longest edge of the result, mm.
    pub longest_edge_mm: f64,
    /// Whether refinement stopped at the face budget before reaching the texture pixel.
    pub stopped_at_face_budget: bool,
    /// The tile's size on the design as applied, mm (whole tiles around a cylinder or sphere).
    pub tile_mm: [f64; 2],
    /// The origin of the projections, mm.
    pub origin_mm: [f64; 3],
    /// The radius of the cylinder or sphere, mm (`None` for the other mappings).
    pub radius_mm: Option<f64>,
    /// The smallest and largest offset along the normals, mm.
    pub offset_range_mm: [f64; 2],
    /// Vertices whose faces have no area (no normal): left in place.
    pub vertices_without_normal: usize,
}

/// A displaced design: the refined surface, its normals and each vertex's offset.
#[derive(Debug, Clone, PartialEq)]
pub struct Displacement {
    /// The refined, welded design before displacement, in the design's units.
    pub base_positions: Vec<[f64; 3]>,
    /// Unit angle-weighted vertex normals of the refined design (zero where there is none).
    pub normals: Vec<[f64; 3]>,
    /// Each vertex's offset along its normal, mm (height × exaggeration).
    pub offsets_mm: Vec<f64>,
    /// Triangles, counter-clockwise seen from outside, as in the design.
    pub triangles: Vec<[u32; 3]>,
    /// What was done.
    pub report: DisplaceReport,
    unit_mm: f64,
}

impl Displacement {
    /// The displaced vertex positions, in the design's units.
    pub fn positions(&self) -> Vec<[f64; 3]> {
        self.base_positions
            .par_iter()
            .zip(&self.normals)
            .zip(&self.offsets_mm)
            .map(|((p, n), &offset_mm)| {
                let along = offset_mm / self.unit_mm;
                [0, 1, 2].map(|k| p[k] + n[k] * along)
            })
            .collect()
    }

    /// The displaced design as a [`Mesh`] for the OBJ, PLY and STL writers (f32 coordinates in
    /// the design's units, no texture coordinates or colours: the texture is geometry now).
    pub fn mesh(&self) -> Result<Mesh> {
        let positions = self.positions();
        let extent = positions
            .iter()
            .flatten()
            .fold(0.0f64, |m, c| m.max(c.abs() * self.unit_mm));
        if extent >= MAX_MESH_EXTENT_MM {
            return Err(Error::parameter(
                "target mesh",
                format!("reaches {extent:e} mm from the origin: f32 coordinates need less than {MAX_MESH_EXTENT_MM:e} mm"),
            ));
        }
        Ok(Mesh {
            positions_mm: positions.iter().map(|p| p.map(|c| c as f32)).collect(),
            uvs: Vec::new(),
            colors: Vec::new(),
            triangles: self.triangles.clone(),
        })
    }
}

/// Displaces `target` by `texture` (module doc). Progress: weld, refine, sample; `false` from
/// `progress` cancels ([`Error::Cancelled`]). Fails on a target with indices out of range,
/// non-finite coordinates, more triangles than the budget or, for [`Mapping::Uv`], no UVs; on
/// options out of range; on a cylinder or sphere of no radius.
pub fn displace(
    target: &TargetMesh,
    texture: &Texture,
    options: &DisplaceOptions,
    progress: &mut dyn Progress,
) -> Result<Displacement> {
    check_request(target, options)?;
    let cancelled = |progress: &mut dyn Progress, fraction: f64, stage: &str| {
        if progress.report(fraction, stage) {
            Ok(())
        } else {
            Err(Error::Cancelled)
        }
    };
    cancelled(progress, 0.0, "tile")?;
    let (tile, _) = seamless_tile(texture, options.whole_periods)?;
    cancelled(progress, 0.05, "weld")?;
    let mut surface = weld::weld(target, options.unit_mm, options.mapping == Mapping::Uv)?;
    let welded_vertices = surface.positions_mm.len();
    let collapsed_triangles = target.triangles.len() - surface.triangles.len();
    let projection = mapping::Projection::new(options, &surface, &tile)?;
    let sampler = sample::TileSampler::new(&tile, projection.tile_mm);
    let texture_pixel_mm = sampler.pixel_mm();

    let refinement = refine::refine(
        &mut surface,
        texture_pixel_mm,
        options.max_faces,
        &mut Part::new(progress, 0.1, 0.8),
    )?;
    cancelled(progress, 0.8, "sample")?;
    let normals = vertex_normals(&surface.positions_mm, &surface.triangles);
    let heights = projection.vertex_heights_mm(&surface, &sampler);
    let offsets_mm: Vec<f64> = heights
        .iter()
        .map(|h| h * options.relief_exaggeration)
        .collect();
    let offset_range_mm = offsets_mm
        .iter()
        .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], &o| {
            [lo.min(o), hi.max(o)]
        });
    let report = DisplaceReport {
        input_vertices: target.positions.len(),
        input_triangles: target.triangles.len(),
        welded_vertices,
        collapsed_triangles,
        vertices: surface.positions_mm.len(),
        triangles: surface.triangles.len(),
        passes: refinement.passes,
        texture_pixel_mm,
        longest_edge_mm: refinement.longest_edge_mm,
        stopped_at_face_budget: refinement.stopped_at_face_budget,
        tile_mm: projection.tile_mm,
        origin_mm: projection.origin_mm,
        radius_mm: projection.radius_mm,
        offset_range_mm,
        vertices_without_normal: normals.iter().filter(|n| **n == [0.0; 3]).count(),
    };
    let unit_mm = options.unit_mm;
    let base_positions = surface
        .positions_mm
        .par_iter()
        .map(|p| p.map(|c| c / unit_mm))
        .collect();
    cancelled(progress, 1.0, "displaced")?;
    Ok(Displacement {
        base_positions,
        normals,
        offsets_mm,
        triangles: surface.triangles,
        report,
        unit_mm,
    })
}

/// The options in range, and a target [`displace`] and [`render::render_displacement`] can
/// work on: valid indices and coordinates, triangles within the budget, UVs for uv mapping.
fn check_request(target: &TargetMesh, options: &DisplaceOptions) -> Result<()> {
    options.check()?;
    target.check()?;
    if target.triangles.len() > options.max_faces {
        return Err(Error::parameter(
            "max_faces",
            format!(
                "{}, but the design already has {} triangles",
                options.max_faces,
                target.triangles.len()
            ),
        ));
    }
    if target.triangles.is_empty() {
        return Err(Error::parameter("target mesh", "has no triangles"));
    }
    if options.mapping == Mapping::Uv && target.uvs.is_none() {
        return Err(Error::parameter(
            "mapping",
            "uv needs texture coordinates, and the design has none",
        ));
    }
    Ok(())
}

/// Unit vertex normals weighted by each face's angle at the vertex (Thürmer & Wüthrich 1998);
/// faces of no area add nothing, and a vertex with none keeps a zero normal.
pub fn vertex_normals(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<[f64; 3]> {
    let mut sums = vec![[0.0f64; 3]; positions.len()];
    for tri in triangles {
        let p = tri.map(|v| positions[v as usize]);
        let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        let length = norm(n);
        if length == 0.0 {
            continue;
        }
        let unit = n.map(|c| c / length);
        for k in 0..3 {
            let (u, v) = (sub(p[(k + 1) % 3], p[k]), sub(p[(k + 2) % 3], p[k]));
            let angle = norm(cross(u, v)).atan2(dot(u, v));
            let sum = &mut sums[tri[k] as usize];
            for c in 0..3 {
                sum[c] += angle * unit[c];
            }
        }
    }
    sums.into_iter()
        .map(|s| {
            let length = norm(s);
            if length > 0.0 {
                s.map(|c| c / length)
            } else {
                [0.0; 3]
            }
        })
        .collect()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(u: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}

fn dot(u: [f64; 3], v: [f64; 3]) -> f64 {
    u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
}

fn norm(u: [f64; 3]) -> f64 {
    dot(u, u).sqrt()
}
