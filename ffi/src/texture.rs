//! Textures (`microtexture::Texture`): the one currency of the library — a reconstruction's
//! (`mt_reconstruction_texture`), a remix's or one read from a texture folder — with copies of
//! its maps into caller buffers, its histogram statistics
//! (`microtexture::texture::statistics`) and a preview at a coarser pixel size. Meshing
//! (`mt_mesh_build`), analysis (`mt_analyze`), writing (`mt_texture_write`) and remixing
//! (`mt_remix_*`) take textures too; this file imports none of them.

use std::ffi::c_char;

use microtexture_core::formats::source::{open_complete_texture, OpenOptions};
use microtexture_core::texture::statistics::{self, albedo_grey_statistics, height_statistics};
use microtexture_core::Texture;

use crate::c_enum::{checked_c_enum, CEnum};
use crate::handle::{self, copy_out, Handle, Out};
use crate::status::{boundary, guard, mt_status};

/// Height (mm), unit normals and linear RGB albedo of one surface on one pixel grid, with how it
/// was made. Immutable. A texture from `mt_texture_open`, `mt_texture_downsample` or a
/// `mt_remix_*` function is owned by the caller (free it with `mt_texture_free`); the one of
/// `mt_reconstruction_texture` belongs to its reconstruction.
pub struct mt_texture {
    _private: [u8; 0],
}

impl Handle for mt_texture {
    type Rust = Texture;
}

/// Sizes and height range of a texture.
#[repr(C)]
pub struct mt_texture_info {
    /// Map width in pixels.
    pub width: usize,
    /// Map height in pixels.
    pub height: usize,
    /// Distance between neighbouring columns (along x), mm: the pixel's size for the scanner's
    /// own textures, whose pixels are square.
    pub pixel_size_mm: f64,
    /// Lowest height, mm (the black point of `height.png`).
    pub height_min_mm: f64,
    /// Highest height, mm (the white point of `height.png`).
    pub height_max_mm: f64,
    /// Bytes of the maps: what to report to a garbage collector (e.g. .NET's
    /// `GC.AddMemoryPressure`) for a handle owned by a managed object.
    pub memory_bytes: usize,
    /// Distance between neighbouring rows (along y), mm: `pixel_size_mm` but for another
    /// instrument's file whose pixels are not square.
    pub pixel_size_y_mm: f64,
}

/// Bins of the histogram in `mt_texture_statistics`.
pub const MT_HISTOGRAM_BINS: usize = 256;
const _: () = assert!(MT_HISTOGRAM_BINS == statistics::BINS);

/// Which map `mt_texture_map_statistics` describes.
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_map {
    /// The height, mm; histogram over the data's range.
    HeightMm = 0,
    /// The Rec. 709 grey of the linear albedo; histogram over 0..1.
    AlbedoGrey = 1,
}
checked_c_enum!(mt_map, [HeightMm, AlbedoGrey]);

/// Histogram-moment texture descriptors of a map (Gonzalez & Woods, Table 11.2), in the map's
/// unit (mm for the height).
#[repr(C)]
pub struct mt_texture_statistics {
    /// Mean.
    pub mean: f64,
    /// Variance (the unit squared).
    pub variance: f64,
    /// Standard deviation.
    pub std_dev: f64,
    /// Third standardised moment.
    pub skewness: f64,
    /// Σ pᵢ² over the bins: 1 for a constant map.
    pub uniformity: f64,
    /// −Σ pᵢ log₂ pᵢ, bits (at most 8).
    pub entropy_bits: f64,
    /// Lower edge of the histogram's range.
    pub histogram_min: f64,
    /// Upper edge of the histogram's range.
    pub histogram_max: f64,
    /// Counts per bin.
    pub histogram: [u64; MT_HISTOGRAM_BINS],
}

/// Reads the texture of a reconstruction or remix folder (NUL-terminated UTF-8; `report.json`,
/// `height.tiff`, `normals.tiff`, `albedo.png`, as `microtexture reconstruct` and `microtexture
/// remix` write them), or of another instrument's file (X3P, SDF, SUR, PLU, OPD: its spacings
/// from the file, which may be non-square; its non-measured points filled by Laplace
/// interpolation; a uniform grey albedo). On success `*out_texture` receives a new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_texture_open(
    folder: *const c_char,
    out_texture: *mut *mut mt_texture,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_texture, "out_texture")?;
        let folder = handle::path(folder, "folder")?;
        let (texture, _) = open_complete_texture(&folder, &OpenOptions::default())?;
        out.write(handle::into_raw(texture));
        Ok(())
    })
}

/// Writes the sizes and height range of `texture` into `*out_info`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_texture_get_info(
    texture: *const mt_texture,
    out_info: *mut mt_texture_info,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_info, "out_info")?;
        let texture = handle::borrow(texture, "texture")?;
        let height = texture.height_field();
        let (min, max) = height.range_mm();
        out.write(mt_texture_info {
            width: height.width(),
            height: height.height(),
            pixel_size_mm: height.pixel_size_mm,
            height_min_mm: min as f64,
            height_max_mm: max as f64,
            memory_bytes: texture_bytes(texture),
            pixel_size_y_mm: height.pixel_size_y_mm,
        });
        Ok(())
    })
}

/// Bytes of a texture's maps.
pub(crate) fn texture_bytes(texture: &Texture) -> usize {
    size_of_val(texture.normals().as_slice())
        + size_of_val(texture.albedo().as_slice())
        + size_of_val(texture.height_field().heights_mm.as_slice())
        + texture.reflectance().map_or(0, |maps| {
            size_of_val(maps.roughness().as_slice())
                + size_of_val(maps.specular().as_slice())
                + maps.confidence().map_or(0, |c| size_of_val(c.as_slice()))
        })
}

/// Copies the unit normals, width × height × 3 floats [x, y, z] per pixel, rows top first.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_texture_copy_normals(
    texture: *const mt_texture,
    buffer: *mut f32,
    buffer_len: usize,
) -> mt_status {
    boundary(|| {
        let normals = handle::borrow(texture, "texture")?.normals();
        copy_out(
            buffer,
            buffer_len,
            normals.as_slice().as_flattened(),
            "the normals (width × height × 3)",
        )
    })
}

/// Copies the albedo, width × height × 3 floats of linear RGB reflectance, rows top first.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_texture_copy_albedo(
    texture: *const mt_texture,
    buffer: *mut f32,
    buffer_len: usize,
) -> mt_status {
    boundary(|| {
        let albedo = handle::borrow(texture, "texture")?.albedo();
        copy_out(
            buffer,
            buffer_len,
            albedo.as_slice().as_flattened(),
            "the albedo (width × height × 3)",
        )
    })
}

/// Copies the height, width × height floats in mm (positive toward the camera), rows top first.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_texture_copy_height_mm(
    texture: *const mt_texture,
    buffer: *mut f32,
    buffer_len: usize,
) -> mt_status {
    boundary(|| {
        let height = &handle::borrow(texture, "texture")?
            .height_field()
            .heights_mm;
        copy_out(
            buffer,
            buffer_len,
            height.as_slice(),
            "the height (width × height)",
        )
    })
}

/// Writes the texture statistics of one map (an `mt_map`) of `texture` into `*out_stats` — the
/// numbers of `report.json`'s `statistics`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_texture_map_statistics(
    texture: *const mt_texture,
    map: u32,
    out_stats: *mut mt_texture_statistics,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_stats, "out_stats")?;
        let texture = handle::borrow(texture, "texture")?;
        let stats = match mt_map::from_raw(map, "map")? {
            mt_map::HeightMm => height_statistics(texture.height_field().heights_mm.as_slice()),
            mt_map::AlbedoGrey => albedo_grey_statistics(texture.albedo().as_slice()),
        };
        out.write(mt_texture_statistics {
            mean: stats.mean,
            variance: stats.variance,
            std_dev: stats.std_dev,
            skewness: stats.skewness,
            uniformity: stats.uniformity,
            entropy_bits: stats.entropy_bits,
            histogram_min: stats.histogram_range.0,
            histogram_max: stats.histogram_range.1,
            histogram: stats.histogram.try_into().expect("MT_HISTOGRAM_BINS bins"),
        });
        Ok(())
    })
}

/// `texture` at `factor` times its pixel size, for previews: each pixel the mean of a
/// `factor` × `factor` block (normals renormalised), whole blocks only. A factor of 0, or one
/// that leaves fewer than 2 × 2 pixels, is `MT_STATUS_PARAMETER`. On success `*out_texture`
/// receives a new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_texture_downsample(
    texture: *const mt_texture,
    factor: usize,
    out_texture: *mut *mut mt_texture,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_texture, "out_texture")?;
        let texture = handle::borrow(texture, "texture")?;
        out.write(handle::into_raw(texture.downsampled(factor)?));
        Ok(())
    })
}

/// Releases a texture made by `mt_texture_open`, `mt_texture_downsample` or `mt_remix_*` (NULL
/// is ignored). Never pass the texture of `mt_reconstruction_texture`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_texture_free(texture: *mut mt_texture) {
    guard((), || handle::free(texture))
}
