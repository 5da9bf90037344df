//! A texture's measured reflectance (`microtexture::texture::Reflectance`, fitted by
//! `microtexture::reflectance::fit` when `mt_reconstruct_options.reflectance` is 1): which maps
//! it has and copies of them into caller buffers. The base colour is the albedo
//! (`mt_texture_copy_albedo`: linear RGB, the fitted diffuse colour where a lobe was found).

use microtexture_core::texture::Reflectance;

use crate::c_enum::{checked_c_enum, CEnum};
use crate::handle::{self, copy_out, Out};
use crate::status::{boundary, mt_status, Failure};
use crate::texture::mt_texture;

/// One map of a texture's measured reflectance, width × height floats, rows top first.
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_reflectance_map {
    /// glTF's perceptual roughness `r` (GGX `α = r²`), 0.03..1: glTF's `roughnessFactor`,
    /// Blender's and Rhino's Roughness — the same number.
    Roughness = 0,
    /// `F₀`, the specular reflectance at normal incidence, 0..1 (0 where no lobe was found;
    /// Blender's and Rhino's Specular is `F₀ / 0.08`).
    Specular = 1,
    /// How far each pixel's own observations determined its lobe, 0..1 (below 0.5 the lobe is
    /// the material's or the fallback's); only a measured texture has it.
    Confidence = 2,
}
checked_c_enum!(mt_reflectance_map, [Roughness, Specular, Confidence]);

/// Which reflectance maps a texture has.
#[repr(C)]
pub struct mt_reflectance_info {
    /// 1: the texture has roughness and specular maps (a reconstruction with
    /// `options.reflectance` 1, a texture folder with `reflectance.tiff`, a remix of either);
    /// 0: none (a renderer takes it as matte, roughness 1).
    pub has_maps: u8,
    /// 1: it also has the fit's confidence (a measured texture); 0: none.
    pub has_confidence: u8,
}

/// Writes which reflectance maps `texture` has into `*out_info`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_texture_reflectance_info(
    texture: *const mt_texture,
    out_info: *mut mt_reflectance_info,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_info, "out_info")?;
        let maps = handle::borrow(texture, "texture")?.reflectance();
        out.write(mt_reflectance_info {
            has_maps: u8::from(maps.is_some()),
            has_confidence: u8::from(maps.and_then(Reflectance::confidence).is_some()),
        });
        Ok(())
    })
}

/// Copies one reflectance map (an `mt_reflectance_map`) of `texture`, width × height floats,
/// rows top first. A map the texture does not have (`mt_texture_reflectance_info`) is
/// `MT_STATUS_INVALID_ARGUMENT` naming it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_texture_copy_reflectance(
    texture: *const mt_texture,
    map: u32,
    buffer: *mut f32,
    buffer_len: usize,
) -> mt_status {
    boundary(|| {
        let texture = handle::borrow(texture, "texture")?;
        let map = mt_reflectance_map::from_raw(map, "map")?;
        let missing = |what: &str| {
            Failure::invalid(format!(
                "`texture` has no {what} map: reconstruct with `options.reflectance` 1, or open \
                 a texture folder with reflectance.tiff"
            ))
        };
        let maps = texture
            .reflectance()
            .ok_or_else(|| missing("reflectance"))?;
        let (grid, what) = match map {
            mt_reflectance_map::Roughness => (maps.roughness(), "the roughness (width × height)"),
            mt_reflectance_map::Specular => (maps.specular(), "the specular F₀ (width × height)"),
            mt_reflectance_map::Confidence => (
                maps.confidence()
                    .ok_or_else(|| missing("reflectance confidence"))?,
                "the reflectance confidence (width × height)",
            ),
        };
        copy_out(buffer, buffer_len, grid.as_slice(), what)
    })
}
