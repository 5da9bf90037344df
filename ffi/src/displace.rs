//! Displacement onto a design (`microtexture::displace`): a caller's triangle mesh (a Rhino
//! mesh's vertex and face arrays) refined and moved along its normals by a texture's height,
//! returned as an `mt_mesh` in the design's units.

use std::ffi::c_void;

use microtexture_core::displace::{
    displace, render_displacement, Axis, DisplaceOptions, Mapping, TargetMesh, TileSize,
    DEFAULT_MAX_FACES,
};

use crate::c_enum::{checked_c_enum, CEnum};
use crate::handle::{self, Out};
use crate::mesh::mt_mesh;
use crate::shared::{caller_progress, mt_progress_callback};
use crate::status::{boundary, fields, mt_status, Failure, FfiResult};
use crate::texture::mt_texture;

/// How the texture's coordinates are found on the design.
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_mapping {
    /// Projected along the axis.
    Planar = 0,
    /// Projected along the axis nearest each face's normal.
    Box = 1,
    /// Wrapped around the axis (whole tiles around).
    Cylindrical = 2,
    /// Longitude and latitude around the origin (whole tiles around).
    Spherical = 3,
    /// The design's own texture coordinates (one UV unit is one tile).
    Uv = 4,
}
checked_c_enum!(mt_mapping, [Planar, Box, Cylindrical, Spherical, Uv]);

/// A coordinate axis of the design.
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_axis {
    /// x.
    X = 0,
    /// y.
    Y = 1,
    /// z.
    Z = 2,
}
checked_c_enum!(mt_axis, [X, Y, Z]);

/// A design to displace: flat arrays as a CAD mesh holds them.
#[repr(C)]
pub struct mt_design {
    /// `vertex_count` × 3 coordinates [x, y, z] in the design's units.
    pub positions: *const f64,
    /// Vertices.
    pub vertex_count: usize,
    /// `triangle_count` × 3 vertex indices, counter-clockwise seen from outside.
    pub triangles: *const u32,
    /// Triangles.
    pub triangle_count: usize,
    /// `vertex_count` × 2 texture coordinates [u, v] (v up), or NULL; needed by
    /// `MT_MAPPING_UV`.
    pub uvs: *const f64,
}

/// Choices of `mt_displace`; start from `mt_displace_options_default()`.
#[repr(C)]
pub struct mt_displace_options {
    /// An `mt_mapping`.
    pub mapping: u32,
    /// An `mt_axis`: the planar projection's direction, the cylinder's axis, the sphere's pole.
    pub axis: u32,
    /// 1: project from `origin_*_mm`; 0: from the centre of the design's bounding box.
    pub origin_given: u8,
    /// The projections' origin, x, mm.
    pub origin_x_mm: f64,
    /// The projections' origin, y, mm.
    pub origin_y_mm: f64,
    /// The projections' origin, z, mm.
    pub origin_z_mm: f64,
    /// The cylinder's or sphere's radius, mm; 0: the design's largest distance from the axis
    /// or origin.
    pub radius_mm: f64,
    /// What one texture tile covers on the design along the texture's x, mm.
    pub tile_width_mm: f64,
    /// The same along the texture's y, mm; 0: from the width and the tile's aspect ratio.
    pub tile_height_mm: f64,
    /// 1: crop the texture to whole structural periods before making it seamless.
    pub whole_periods: u8,
    /// Multiplies the heights (> 0); 1 keeps true scale.
    pub relief_exaggeration: f64,
    /// Most triangles of the result: refinement stops there.
    pub max_faces: usize,
    /// mm per unit of the design's coordinates (1: the design is in mm; 25.4: inches).
    pub unit_mm: f64,
}

/// What `mt_displace` did.
#[repr(C)]
pub struct mt_displace_report {
    /// Vertices after welding coincident ones.
    pub welded_vertices: usize,
    /// Refinement passes run.
    pub passes: usize,
    /// The edge length refinement aims at (one texture pixel on the design), mm.
    pub texture_pixel_mm: f64,
    /// The longest edge of the result, mm.
    pub longest_edge_mm: f64,
    /// 1 when refinement stopped at `max_faces` before reaching the texture pixel.
    pub stopped_at_face_budget: u8,
    /// The tile on the design as applied (whole tiles around a cylinder or sphere), mm.
    pub tile_width_mm: f64,
    /// The same along the texture's y, mm.
    pub tile_height_mm: f64,
    /// The smallest offset along the normals, mm.
    pub offset_min_mm: f64,
    /// The largest offset along the normals, mm.
    pub offset_max_mm: f64,
}

/// A Rhino texture mapping and the black and white offsets with which a renderer displacing by
/// the tile's `height.png` (16-bit, the tile's lowest height black, highest white) puts
/// `mt_displace`'s relief on the design at render time: `TextureMapping.CreatePlaneMapping`,
/// `CreateBoxMapping` (capped), `CreateCylinderMapping` (uncapped), `CreateSphereMapping` or the
/// mesh's own coordinates, then the `UvwTransform` `u' = repeat[0]·u + offset[0]`, `v' =
/// repeat[1]·v + offset[1]` in tiles. Lengths in mm in the design's frame.
#[repr(C)]
pub struct mt_render_mapping {
    /// The `mt_mapping` made.
    pub mapping: u32,
    /// The mapping plane's origin [x, y, z], mm (the cylinder's base circle's centre).
    pub origin_mm: [f64; 3],
    /// The plane's unit x axis (the angle's zero of cylinder and sphere).
    pub x_axis: [f64; 3],
    /// The plane's unit y axis; x × y is the cylinder's axis and the sphere's pole.
    pub y_axis: [f64; 3],
    /// Planar and box: the interval of the plane's x mapped to [0, 1], mm.
    pub x_interval_mm: [f64; 2],
    /// Planar and box: the interval of the plane's y mapped to [0, 1], mm.
    pub y_interval_mm: [f64; 2],
    /// Box: the interval of the plane's z mapped to [0, 1]; cylindrical: the height interval
    /// [0, height], mm.
    pub z_interval_mm: [f64; 2],
    /// The cylinder's or sphere's radius, mm (0 for the other mappings).
    pub radius_mm: f64,
    /// The UVW transform's scale of u and v.
    pub repeat: [f64; 2],
    /// The UVW transform's offset of u and v, in tiles.
    pub offset: [f64; 2],
    /// 1 when every point gets `mt_displace`'s coordinates; 0 for a box with a tile that is
    /// not square (squeezed on its top and bottom).
    pub exact: u8,
    /// The tile on the design as applied, along the texture's x, mm.
    pub tile_width_mm: f64,
    /// The same along the texture's y, mm.
    pub tile_height_mm: f64,
    /// The offset along the normal of black: the tile's lowest height × exaggeration, mm.
    pub black_mm: f64,
    /// The offset along the normal of white: the tile's highest height × exaggeration, mm.
    pub white_mm: f64,
}

/// The render-time form of `mt_displace` with the same `design` and `options` (whose
/// `max_faces` is the renderer's face limit, the design within it): `*out_tile` receives a new
/// handle of the seamless tile whose `height.png` (`mt_texture_write`) is the displacement
/// image, `*out_mapping` how to map it and its black and white offsets. Both are written only
/// on success.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_displace_render(
    texture: *const mt_texture,
    design: *const mt_design,
    options: *const mt_displace_options,
    out_tile: *mut *mut mt_texture,
    out_mapping: *mut mt_render_mapping,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_tile, "out_tile")?;
        let out_mapping = Out::new(out_mapping, "out_mapping")?;
        let texture = handle::borrow(texture, "texture")?;
        let target = target(handle::input(design, "design")?)?;
        let options = to_displace_options(handle::input(options, "options")?)?;
        let render = render_displacement(&target, texture, &options).map_err(options_fields)?;
        let m = &render.mapping;
        out_mapping.write(mt_render_mapping {
            mapping: c_mapping(m.mapping) as u32,
            origin_mm: m.origin_mm,
            x_axis: m.x_axis,
            y_axis: m.y_axis,
            x_interval_mm: m.intervals_mm[0],
            y_interval_mm: m.intervals_mm[1],
            z_interval_mm: m.intervals_mm[2],
            radius_mm: m.radius_mm,
            repeat: m.repeat,
            offset: m.offset,
            exact: u8::from(m.exact),
            tile_width_mm: render.tile_mm[0],
            tile_height_mm: render.tile_mm[1],
            black_mm: render.black_mm,
            white_mm: render.white_mm,
        });
        out.write(handle::into_raw(render.tile));
        Ok(())
    })
}

/// The C names of the library's fields in `options` errors.
fn options_fields(e: microtexture_core::Error) -> Failure {
    fields(
        e,
        "options",
        &[
            (
                "tile_mm",
                "`options.tile_width_mm` or `options.tile_height_mm`",
            ),
            ("origin_mm", "`options.origin_x_mm`, `_y_mm`, `_z_mm`"),
            ("target mesh", "`design`"),
        ],
    )
}

fn c_mapping(mapping: Mapping) -> mt_mapping {
    match mapping {
        Mapping::Planar => mt_mapping::Planar,
        Mapping::Box => mt_mapping::Box,
        Mapping::Cylindrical => mt_mapping::Cylindrical,
        Mapping::Spherical => mt_mapping::Spherical,
        Mapping::Uv => mt_mapping::Uv,
    }
}

/// The defaults of `microtexture displace`: planar along z from the bounding box's centre, a
/// 10 mm tile of the texture's aspect, true relief, the default face budget, a design in mm.
#[unsafe(no_mangle)]
pub extern "C" fn mt_displace_options_default() -> mt_displace_options {
    mt_displace_options {
        mapping: mt_mapping::Planar as u32,
        axis: mt_axis::Z as u32,
        origin_given: 0,
        origin_x_mm: 0.0,
        origin_y_mm: 0.0,
        origin_z_mm: 0.0,
        radius_mm: 0.0,
        tile_width_mm: 10.0,
        tile_height_mm: 0.0,
        whole_periods: 0,
        relief_exaggeration: 1.0,
        max_faces: DEFAULT_MAX_FACES,
        unit_mm: 1.0,
    }
}

/// Displaces `design` by the height of `texture`, tiled seamlessly as `options` say: the design
/// is welded, refined (conforming, so a closed design stays closed) until its edges are one
/// texture pixel or `options.max_faces` is reached, and each vertex moved along its
/// angle-weighted normal by the bicubically sampled height × exaggeration (positive outward).
/// `progress` (may be NULL) hears weld, refine and sample; `cancel` as in `mt_reconstruct`. On
/// success `*out_mesh` receives the result in the design's units (no UVs or colours) and
/// `*out_report` (may be NULL) what was done.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_displace(
    texture: *const mt_texture,
    design: *const mt_design,
    options: *const mt_displace_options,
    progress: mt_progress_callback,
    user_data: *mut c_void,
    cancel: *const i32,
    out_mesh: *mut *mut mt_mesh,
    out_report: *mut mt_displace_report,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_mesh, "out_mesh")?;
        let texture = handle::borrow(texture, "texture")?;
        let target = target(handle::input(design, "design")?)?;
        let options = to_displace_options(handle::input(options, "options")?)?;
        let mut report = caller_progress(progress, user_data, cancel)?;
        let displaced =
            displace(&target, texture, &options, &mut report).map_err(options_fields)?;
        let mesh = displaced.mesh()?;
        let r = &displaced.report;
        // SAFETY: NULL or a valid `mt_displace_report` by the caller's contract.
        if let Some(out_report) = unsafe { out_report.as_mut() } {
            *out_report = mt_displace_report {
                welded_vertices: r.welded_vertices,
                passes: r.passes,
                texture_pixel_mm: r.texture_pixel_mm,
                longest_edge_mm: r.longest_edge_mm,
                stopped_at_face_budget: u8::from(r.stopped_at_face_budget),
                tile_width_mm: r.tile_mm[0],
                tile_height_mm: r.tile_mm[1],
                offset_min_mm: r.offset_range_mm[0],
                offset_max_mm: r.offset_range_mm[1],
            };
        }
        out.write(handle::into_raw(mesh));
        Ok(())
    })
}

/// The library's target of the caller's arrays; NULL arrays with non-zero counts are errors.
fn target(design: &mt_design) -> FfiResult<TargetMesh> {
    /// `count` × `per` values at `data`, which may be NULL only when `count` is 0.
    fn values<'a, T>(data: *const T, count: usize, per: usize, name: &str) -> FfiResult<&'a [T]> {
        if count == 0 {
            return Ok(&[]);
        }
        if data.is_null() {
            return Err(handle::null(name));
        }
        let len = count.checked_mul(per).ok_or_else(|| {
            Failure::invalid(format!("`{name}`: {count} × {per} values overflow"))
        })?;
        // SAFETY: `count` × `per` valid values by the caller's contract.
        Ok(unsafe { std::slice::from_raw_parts(data, len) })
    }
    let positions = values(design.positions, design.vertex_count, 3, "design.positions")?;
    let triangles = values(
        design.triangles,
        design.triangle_count,
        3,
        "design.triangles",
    )?;
    let uvs = if design.uvs.is_null() {
        None
    } else {
        Some(values(design.uvs, design.vertex_count, 2, "design.uvs")?)
    };
    TargetMesh::from_arrays(positions, triangles, uvs)
        .map_err(|e| fields(e, "design", &[("target mesh", "`design`")]))
}

fn to_displace_options(options: &mt_displace_options) -> FfiResult<DisplaceOptions> {
    let mapping = match mt_mapping::from_raw(options.mapping, "options.mapping")? {
        mt_mapping::Planar => Mapping::Planar,
        mt_mapping::Box => Mapping::Box,
        mt_mapping::Cylindrical => Mapping::Cylindrical,
        mt_mapping::Spherical => Mapping::Spherical,
        mt_mapping::Uv => Mapping::Uv,
    };
    let axis = match mt_axis::from_raw(options.axis, "options.axis")? {
        mt_axis::X => Axis::X,
        mt_axis::Y => Axis::Y,
        mt_axis::Z => Axis::Z,
    };
    // 0 is "from the design"; any other value (negative, NaN) is the library's to refuse.
    let given = |value: f64| (value != 0.0).then_some(value);
    Ok(DisplaceOptions {
        mapping,
        axis,
        origin_mm: handle::flag(options.origin_given, "options.origin_given")?.then_some([
            options.origin_x_mm,
            options.origin_y_mm,
            options.origin_z_mm,
        ]),
        radius_mm: given(options.radius_mm),
        tile: TileSize {
            width_mm: options.tile_width_mm,
            height_mm: given(options.tile_height_mm),
        },
        whole_periods: handle::flag(options.whole_periods, "options.whole_periods")?,
        relief_exaggeration: options.relief_exaggeration,
        max_faces: options.max_faces,
        unit_mm: options.unit_mm,
    })
}
