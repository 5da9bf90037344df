//! Meshes of a texture (`microtexture::mesh::Mesh::from_height_field`) and copies of
//! their arrays into caller buffers.

use microtexture_core::mesh::{AdaptiveOptions, Mesh, MeshOptions};

use crate::handle::{self, copy_out, Handle, Out};
use crate::status::{boundary, mt_status, FfiResult};
use crate::texture::mt_texture;

/// A triangle mesh in mm with UVs and vertex colours. Immutable; free with `mt_mesh_free`.
pub struct mt_mesh {
    _private: [u8; 0],
}

impl Handle for mt_mesh {
    type Rust = Mesh;
}

/// How to mesh a height field; start from `mt_mesh_options_default()`.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct mt_mesh_options {
    /// Keep every `step`-th pixel column and row (≥ 1); the last ones are always kept.
    pub step: usize,
    /// Multiplies the heights (> 0); 1 keeps true scale.
    pub relief_exaggeration: f64,
    /// 0 for an open sheet; otherwise close it into a solid whose flat bottom lies this far
    /// (mm, > 0) below the lowest vertex.
    pub base_thickness_mm: f64,
    /// 0: the grid of `step`; > 0: an adaptive mesh (`step` must be 1) with no pixel centre
    /// farther than this from it vertically, µm after exaggeration (Garland–Heckbert greedy
    /// insertion into a Delaunay triangulation).
    pub max_error_um: f64,
    /// With `max_error_um` > 0, stop at this many sheet triangles (≥ 2) even above the error;
    /// 0: the default budget, a sixteenth of the grid's triangles (the error is then raised,
    /// doubling, until the mesh fits it).
    pub max_triangles: usize,
    /// With `max_error_um` > 0: 1 raises the error to 8 times the height's measured pixel-scale
    /// noise where that is larger (the mesh follows the surface, not its noise; the default of
    /// `microtexture reconstruct`); 0 holds `max_error_um` exactly.
    pub above_noise: u8,
    /// Most MiB of memory the call may use: work estimated (from the inputs' sizes and these
    /// options) to need more is refused before it starts, with `MT_STATUS_BUDGET` and the
    /// amount it would need; 0: the process's budget (`mt_set_max_memory_mib`).
    pub max_memory_mib: u64,
}

/// Counts of a mesh.
#[repr(C)]
pub struct mt_mesh_info {
    /// Vertices; each has a position (3 floats) and, where the mesh has them, a UV (2 floats)
    /// and a colour (3 bytes).
    pub vertex_count: usize,
    /// Triangles; each is 3 vertex indices.
    pub triangle_count: usize,
    /// 1: every vertex has a UV (a height-field mesh); 0: none (a displaced design).
    pub has_uvs: u8,
    /// 1: every vertex has a colour (a height-field mesh); 0: none.
    pub has_colors: u8,
}

/// The defaults: every pixel (the full grid), true scale, open sheet.
#[unsafe(no_mangle)]
pub extern "C" fn mt_mesh_options_default() -> mt_mesh_options {
    from_mesh_options(&MeshOptions::default(), None)
}

pub(crate) fn from_mesh_options(
    options: &MeshOptions,
    adaptive: Option<&AdaptiveOptions>,
) -> mt_mesh_options {
    mt_mesh_options {
        step: options.step,
        relief_exaggeration: options.relief_exaggeration,
        base_thickness_mm: options.base_thickness_mm.unwrap_or(0.0),
        max_error_um: adaptive.map_or(0.0, |a| a.max_error_um),
        max_triangles: adaptive.and_then(|a| a.max_triangles).unwrap_or(0),
        above_noise: u8::from(adaptive.is_none_or(|a| a.above_noise)),
        max_memory_mib: 0,
    }
}

/// The library's grid options and, with `max_error_um` ≠ 0, adaptive options (negative or NaN
/// errors and budgets under 2 are the library's to refuse, naming them).
pub(crate) fn to_mesh_options(
    options: &mt_mesh_options,
    within: &str,
) -> FfiResult<(MeshOptions, Option<AdaptiveOptions>)> {
    let above_noise = handle::flag(options.above_noise, &format!("{within}.above_noise"))?;
    let mesh = MeshOptions {
        step: options.step,
        relief_exaggeration: options.relief_exaggeration,
        base_thickness_mm: (options.base_thickness_mm != 0.0).then_some(options.base_thickness_mm),
    };
    let adaptive = (options.max_error_um != 0.0).then_some(AdaptiveOptions {
        max_error_um: options.max_error_um,
        max_triangles: (options.max_triangles != 0).then_some(options.max_triangles),
        above_noise,
    });
    Ok((mesh, adaptive))
}

/// Meshes the height field of `texture`: the full grid — a vertex at the centre of every `step`-th
/// pixel at x = (col + 0.5 − W/2)·Δ, y = (H/2 − row − 0.5)·Δ, z = height·exaggeration (mm; x
/// right, y up, z toward the camera), triangles counter-clockwise seen from +z, UVs in OpenGL
/// convention (v up), colours the albedo in 8-bit sRGB. On success `*out_mesh` receives a new
/// handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_mesh_build(
    texture: *const mt_texture,
    options: *const mt_mesh_options,
    out_mesh: *mut *mut mt_mesh,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_mesh, "out_mesh")?;
        let texture = handle::borrow(texture, "texture")?;
        let options = handle::input(options, "options")?;
        let _limit = crate::budget::call_limit(options.max_memory_mib);
        let (options, adaptive) = to_mesh_options(options, "options")?;
        let (height, albedo) = (texture.height_field(), Some(texture.albedo()));
        microtexture_core::budget::admit(&microtexture_core::budget::Estimate::new(
            "meshing the texture",
            microtexture_core::mesh::mesh_memory(texture.size(), &options, adaptive.as_ref()),
        ))?;
        let mesh = match adaptive {
            Some(adaptive) => Mesh::adaptive(height, albedo, &options, &adaptive)?.0,
            None => Mesh::from_height_field(height, albedo, &options)?,
        };
        out.write(handle::into_raw(mesh));
        Ok(())
    })
}

/// Writes the counts of `mesh` into `*out_info`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_mesh_get_info(
    mesh: *const mt_mesh,
    out_info: *mut mt_mesh_info,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_info, "out_info")?;
        let mesh = handle::borrow(mesh, "mesh")?;
        out.write(mt_mesh_info {
            vertex_count: mesh.positions_mm.len(),
            triangle_count: mesh.triangles.len(),
            has_uvs: u8::from(!mesh.uvs.is_empty()),
            has_colors: u8::from(!mesh.colors.is_empty()),
        });
        Ok(())
    })
}

/// Copies the vertex positions, vertex_count × 3 floats [x, y, z]: mm for a height-field mesh,
/// the design's units for a displaced design.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_mesh_copy_vertices_mm(
    mesh: *const mt_mesh,
    buffer: *mut f32,
    buffer_len: usize,
) -> mt_status {
    boundary(|| {
        let positions = &borrowed(mesh)?.positions_mm;
        copy_out(
            buffer,
            buffer_len,
            positions.as_flattened(),
            "the vertices (vertex_count × 3)",
        )
    })
}

/// Copies the triangles, triangle_count × 3 vertex indices (counter-clockwise seen from outside).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_mesh_copy_triangles(
    mesh: *const mt_mesh,
    buffer: *mut u32,
    buffer_len: usize,
) -> mt_status {
    boundary(|| {
        let triangles = &borrowed(mesh)?.triangles;
        copy_out(
            buffer,
            buffer_len,
            triangles.as_flattened(),
            "the triangles (triangle_count × 3)",
        )
    })
}

/// Copies the texture coordinates, vertex_count × 2 floats [u, v] in 0..1, v up (nothing for a
/// mesh without UVs: `mt_mesh_info.has_uvs`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_mesh_copy_uvs(
    mesh: *const mt_mesh,
    buffer: *mut f32,
    buffer_len: usize,
) -> mt_status {
    boundary(|| {
        let uvs = &borrowed(mesh)?.uvs;
        copy_out(
            buffer,
            buffer_len,
            uvs.as_flattened(),
            "the UVs (vertex_count × 2)",
        )
    })
}

/// Copies the vertex colours, vertex_count × 3 bytes of 8-bit sRGB (nothing for a mesh without
/// colours: `mt_mesh_info.has_colors`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_mesh_copy_colors(
    mesh: *const mt_mesh,
    buffer: *mut u8,
    buffer_len: usize,
) -> mt_status {
    boundary(|| {
        let colors = &borrowed(mesh)?.colors;
        copy_out(
            buffer,
            buffer_len,
            colors.as_flattened(),
            "the colours (vertex_count × 3)",
        )
    })
}

/// Releases a mesh (NULL is ignored).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_mesh_free(mesh: *mut mt_mesh) {
    crate::status::guard((), || handle::free(mesh))
}

unsafe fn borrowed<'a>(mesh: *const mt_mesh) -> FfiResult<&'a Mesh> {
    handle::borrow(mesh, "mesh")
}
