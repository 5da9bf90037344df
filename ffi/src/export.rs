//! Writing all outputs of a reconstruction (`microtexture::export::write_reconstruction`) and its
//! texture statistics (`microtexture::texture::statistics`).

use std::ffi::c_char;

use microtexture_core::export::{write_reconstruction, ExportOptions, MeshFormats};
use microtexture_core::maps::NormalConvention;
use microtexture_core::progress::{NoProgress, Timings};
use microtexture_core::texture::statistics::{self, albedo_grey_statistics, height_statistics};

use crate::c_enum::{checked_c_enum, CEnum};
use crate::handle::{self, Out};
use crate::mesh::{from_mesh_options, mt_mesh_options, to_mesh_options};
use crate::reconstruct::mt_reconstruction;
use crate::status::{boundary, mt_status};

/// Bins of the histogram in `mt_texture_statistics`.
pub const MT_HISTOGRAM_BINS: usize = 256;
const _: () = assert!(MT_HISTOGRAM_BINS == statistics::BINS);

/// Green channel of `normals.png`.
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_normal_convention {
    /// Green = +y, image up: Blender, Rhino, Unity, glTF.
    Opengl = 0,
    /// Green = −y: Unreal, 3ds Max, DirectX engines.
    Directx = 1,
}
checked_c_enum!(mt_normal_convention, [Opengl, Directx]);

/// How `mt_write_outputs` writes; start from `mt_export_options_default()`.
#[repr(C)]
pub struct mt_export_options {
    /// An `mt_normal_convention`.
    pub normal_convention: u32,
    /// How the meshes written are built.
    pub mesh: mt_mesh_options,
    /// 1: replace outputs that exist already (and remove this library's outputs of an earlier
    /// run that this set does not write); 0: fail with `MT_STATUS_OUTPUT_EXISTS`.
    pub replace: u8,
    /// 1: write `mesh.obj` with its material `mesh.mtl`; 0: not.
    pub mesh_obj: u8,
    /// 1: write `mesh.ply`; 0: not.
    pub mesh_ply: u8,
    /// 1: write `mesh.stl`; 0: not. With all three 0 no mesh is built: only the maps, the
    /// preview and `report.json` (whose `outputs` lists the files written).
    pub mesh_stl: u8,
}

/// Which map `mt_reconstruction_statistics` describes.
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

/// The defaults of the command line: OpenGL normals, full-resolution open-sheet meshes in every
/// format, no replacing.
#[unsafe(no_mangle)]
pub extern "C" fn mt_export_options_default() -> mt_export_options {
    let defaults = ExportOptions::default();
    mt_export_options {
        normal_convention: mt_normal_convention::Opengl as u32,
        mesh: from_mesh_options(&defaults.mesh),
        replace: u8::from(defaults.replace),
        mesh_obj: u8::from(defaults.mesh_formats.obj),
        mesh_ply: u8::from(defaults.mesh_formats.ply),
        mesh_stl: u8::from(defaults.mesh_formats.stl),
    }
}

/// Writes the outputs of `reconstruction` into `folder` (NUL-terminated UTF-8; created if
/// missing): the same files as `microtexture reconstruct` (`height.tiff`, `normals.png`,
/// `report.json`, …), with the meshes `options` asks for. All are staged and moved into place
/// together: a failure leaves no partial output.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_write_outputs(
    reconstruction: *const mt_reconstruction,
    folder: *const c_char,
    options: *const mt_export_options,
) -> mt_status {
    boundary(|| {
        let reconstructed = handle::borrow(reconstruction, "reconstruction")?;
        let folder = handle::path(folder, "folder")?;
        let options = handle::input(options, "options")?;
        let normal_convention = match mt_normal_convention::from_raw(
            options.normal_convention,
            "options.normal_convention",
        )? {
            mt_normal_convention::Opengl => NormalConvention::OpenGl,
            mt_normal_convention::Directx => NormalConvention::DirectX,
        };
        let export = ExportOptions {
            normal_convention,
            mesh: to_mesh_options(&options.mesh),
            // The C ABI's meshes stay the grid of `options.mesh.step` until it exposes a
            // tolerance (issue 15).
            adaptive: None,
            mesh_formats: MeshFormats {
                obj: handle::flag(options.mesh_obj, "options.mesh_obj")?,
                ply: handle::flag(options.mesh_ply, "options.mesh_ply")?,
                stl: handle::flag(options.mesh_stl, "options.mesh_stl")?,
            },
            replace: handle::flag(options.replace, "options.replace")?,
        };
        write_reconstruction(
            &folder,
            &reconstructed.reconstruction,
            &Timings::default(),
            &export,
            &mut NoProgress,
        )?;
        Ok(())
    })
}

/// Writes the texture statistics of one map (an `mt_map`) of `reconstruction` into `*out_stats`
/// — the numbers of `report.json`'s `statistics`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_reconstruction_statistics(
    reconstruction: *const mt_reconstruction,
    map: u32,
    out_stats: *mut mt_texture_statistics,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_stats, "out_stats")?;
        let reconstruction = &handle::borrow(reconstruction, "reconstruction")?.reconstruction;
        let stats = match mt_map::from_raw(map, "map")? {
            mt_map::HeightMm => {
                height_statistics(reconstruction.texture.height_field().heights_mm.as_slice())
            }
            mt_map::AlbedoGrey => {
                albedo_grey_statistics(reconstruction.texture.albedo().as_slice())
            }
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
