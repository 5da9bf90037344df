//! Writing outputs: all of a reconstruction's, its fit diagnostics included
//! (`mt_write_outputs`, `microtexture::export::write_reconstruction`), and any texture's
//! (`mt_texture_write`, `microtexture::export::write_texture`), with the options both take.

use std::ffi::c_char;

use microtexture_core::export::{
    write_reconstruction, write_texture, ExportOptions, MeshFormats, Outputs,
};
use microtexture_core::formats::maps::NormalConvention;
use microtexture_core::progress::{NoProgress, Timings};

use crate::c_enum::{checked_c_enum, CEnum};
use crate::handle;
use crate::mesh::{from_mesh_options, mt_mesh_options, to_mesh_options};
use crate::reconstruct::mt_reconstruction;
use crate::status::{boundary, mt_status, Failure, FfiResult};
use crate::texture::mt_texture;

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

/// How `mt_write_outputs` and `mt_texture_write` write; start from `mt_export_options_default()`.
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
    /// NULL: every output; else which outputs to write, NUL-terminated UTF-8 in the form of the
    /// command line's `--outputs` (e.g. `"maps,stl"` or `"-meshes,-analysis"`; docs/reference/outputs.md). The
    /// `mesh_*` flags narrow it further: a format whose flag is 0 is not written.
    pub outputs: *const c_char,
}

/// The library's export options of `options`; bad enum values, flags and outputs name their
/// field.
///
/// # Safety
/// `options.outputs` is NULL or a NUL-terminated string.
pub(crate) unsafe fn to_export_options(options: &mt_export_options) -> FfiResult<ExportOptions> {
    let normal_convention = match mt_normal_convention::from_raw(
        options.normal_convention,
        "options.normal_convention",
    )? {
        mt_normal_convention::Opengl => NormalConvention::OpenGl,
        mt_normal_convention::Directx => NormalConvention::DirectX,
    };
    let (mesh, adaptive) = to_mesh_options(&options.mesh);
    let outputs = match handle::optional_text(options.outputs, "options.outputs")? {
        Some(text) => text
            .parse::<Outputs>()
            .map_err(|e| Failure::invalid(format!("`options.outputs` {e}")))?,
        None => Outputs::ALL,
    };
    Ok(ExportOptions {
        normal_convention,
        mesh,
        adaptive,
        outputs: outputs.with_meshes_only(MeshFormats {
            obj: handle::flag(options.mesh_obj, "options.mesh_obj")?,
            ply: handle::flag(options.mesh_ply, "options.mesh_ply")?,
            stl: handle::flag(options.mesh_stl, "options.mesh_stl")?,
        }),
        replace: handle::flag(options.replace, "options.replace")?,
    })
}

/// The defaults of the command line: OpenGL normals, open-sheet meshes adaptive to 1 µm in every
/// format, no replacing.
#[unsafe(no_mangle)]
pub extern "C" fn mt_export_options_default() -> mt_export_options {
    let defaults = ExportOptions::default();
    mt_export_options {
        normal_convention: mt_normal_convention::Opengl as u32,
        mesh: from_mesh_options(&defaults.mesh, defaults.adaptive.as_ref()),
        replace: u8::from(defaults.replace),
        mesh_obj: 1,
        mesh_ply: 1,
        mesh_stl: 1,
        outputs: std::ptr::null(),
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
        let export = to_export_options(handle::input(options, "options")?)?;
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

/// Writes the outputs of `texture` into `folder` (NUL-terminated UTF-8; created if missing):
/// the files `microtexture remix` writes (`height.tiff`, `normals.png`, `albedo.png`, the meshes
/// `options` asks for, `report.json` with the texture's provenance, …) — a reconstruction's
/// without its fit diagnostics (`mt_write_outputs` writes those). All are staged and moved into
/// place together: a failure leaves no partial output.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_texture_write(
    texture: *const mt_texture,
    folder: *const c_char,
    options: *const mt_export_options,
) -> mt_status {
    boundary(|| {
        let texture = handle::borrow(texture, "texture")?;
        let folder = handle::path(folder, "folder")?;
        let export = to_export_options(handle::input(options, "options")?)?;
        write_texture(
            &folder,
            texture,
            &Timings::default(),
            &export,
            &mut NoProgress,
        )?;
        Ok(())
    })
}
