//! Remixing (`microtexture::remix`): seamless tiles, synthesis to any size in mm, blends of two
//! textures and textures steered to target roughness — each from textures to a new texture
//! handle, which every other function (meshing, analysis, writing, remixing again) accepts.

use std::ffi::c_char;

use microtexture_core::remix::blend::{blend, read_weight_map, Attractor, BlendMethod, Mix};
use microtexture_core::remix::steer::{steer, Targets};
use microtexture_core::remix::tile::seamless_tile;
use microtexture_core::remix::{grow, GrowMethod, SizeMm};
use microtexture_core::{Error, Texture};

use crate::c_enum::{checked_c_enum, CEnum};
use crate::handle::{self, Out};
use crate::status::{boundary, fields, mt_status, Failure, FfiResult};
use crate::texture::mt_texture;

/// How `mt_remix_grow` synthesises.
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_grow_method {
    /// Random-phase noise (Galerne, Gousseau & Morel 2011): stochastic textures (sandpaper,
    /// leather).
    RandomPhase = 0,
    /// Image quilting with minimum-error cuts (Efros & Freeman 2001): structured textures
    /// (weaves, prints).
    Quilting = 1,
    /// By-example noise with histogram-preserving blending (Heitz & Neyret 2018): any texture.
    ByExample = 2,
    /// Chosen by the source's measured structure: quilting for a repeat or for cells that random
    /// phase would lose, random phase for a Gaussian-like source (the choice is in the result's
    /// provenance). The default.
    Auto = 3,
}
checked_c_enum!(mt_grow_method, [RandomPhase, Quilting, ByExample, Auto]);

/// How `mt_remix_blend` blends.
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_blend_method {
    /// Histogram if either texture is structured (repeats), else spectral.
    Auto = 0,
    /// Log-PSD interpolation under a shared random phase (stochastic textures).
    Spectral = 1,
    /// Histogram-preserving mixing (structured textures).
    Histogram = 2,
}
checked_c_enum!(mt_blend_method, [Auto, Spectral, Histogram]);

/// Choices of `mt_remix_tile`; start from `mt_tile_options_default()`.
#[repr(C)]
pub struct mt_tile_options {
    /// 1: crop to a whole number of the texture's structural periods first (woven, knitted),
    /// so the tile repeats the structure; 0: the whole texture.
    pub whole_periods: u8,
}

/// The structural periods `mt_remix_tile` found (from the autocorrelation).
#[repr(C)]
pub struct mt_tile_periods {
    /// Along x (image right), mm; 0 where the texture does not repeat.
    pub x_mm: f64,
    /// Along y (image up), mm; 0 where the texture does not repeat.
    pub y_mm: f64,
}

/// Choices of `mt_remix_grow`; start from `mt_grow_options_default()`.
#[repr(C)]
pub struct mt_grow_options {
    /// Output width (along x), mm.
    pub width_mm: f64,
    /// Output height (along y), mm.
    pub height_mm: f64,
    /// An `mt_grow_method`.
    pub method: u32,
    /// Seed of the random choices: the same seed gives the same texture.
    pub seed: u64,
    /// Quilting block or by-example cell side, mm; 0 chooses from the source's size
    /// (random-phase has none: it must be 0).
    pub patch_mm: f64,
}

/// A point that pulls a blend towards B: weight 1 at it, falling smoothly to 0 at `radius_mm`;
/// on the sample plane (origin at the centre, y up), mm.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct mt_attractor {
    /// x, mm.
    pub x_mm: f64,
    /// y, mm.
    pub y_mm: f64,
    /// Reach, mm (> 0).
    pub radius_mm: f64,
}

/// Choices of `mt_remix_blend`; start from `mt_blend_options_default()`. B's weight is, of
/// `mask`, `attractors` and `t`, the first one given: giving both a mask and attractors is an
/// error.
#[repr(C)]
pub struct mt_blend_options {
    /// Weight of B everywhere, 0..1 (0: A, 1: B).
    pub t: f64,
    /// A grey image of B's weight per pixel (black A, white B) the size of the common window
    /// (NUL-terminated UTF-8 path), or NULL.
    pub mask: *const c_char,
    /// `attractor_count` attractors (B's weight is the largest pull), or NULL.
    pub attractors: *const mt_attractor,
    /// Number of `attractors`.
    pub attractor_count: usize,
    /// An `mt_blend_method`.
    pub method: u32,
    /// Seed of the shared random phase (spectral blends).
    pub seed: u64,
}

/// Targets of `mt_remix_match`; start from `mt_match_targets_default()` (NaN: keep the
/// source's value).
#[repr(C)]
pub struct mt_match_targets {
    /// RMS height Sq, µm; NaN keeps it.
    pub sq_um: f64,
    /// Skewness Ssk; NaN keeps it.
    pub ssk: f64,
    /// Kurtosis Sku (3 for a Gaussian); NaN keeps it.
    pub sku: f64,
    /// Slope of the log–log radial PSD (negative); NaN keeps it.
    pub psd_slope: f64,
    /// Lateral scale of the features (2: twice as large); 1 keeps them.
    pub scale: f64,
    /// Stretch along the lay direction; 1 keeps it.
    pub stretch: f64,
    /// Rotation of the features, degrees counter-clockwise; 0 keeps it.
    pub rotate_deg: f64,
}

/// The defaults: the whole texture.
#[unsafe(no_mangle)]
pub extern "C" fn mt_tile_options_default() -> mt_tile_options {
    mt_tile_options { whole_periods: 0 }
}

/// The defaults of `microtexture remix grow`: 20 × 20 mm, the method chosen by the source's
/// structure (`MT_GROW_METHOD_AUTO`), seed 1, no patch size.
#[unsafe(no_mangle)]
pub extern "C" fn mt_grow_options_default() -> mt_grow_options {
    mt_grow_options {
        width_mm: 20.0,
        height_mm: 20.0,
        method: mt_grow_method::Auto as u32,
        seed: 1,
        patch_mm: 0.0,
    }
}

/// The defaults: half of each, method chosen by the textures, seed 1, no mask or attractors.
#[unsafe(no_mangle)]
pub extern "C" fn mt_blend_options_default() -> mt_blend_options {
    mt_blend_options {
        t: 0.5,
        mask: std::ptr::null(),
        attractors: std::ptr::null(),
        attractor_count: 0,
        method: mt_blend_method::Auto as u32,
        seed: 1,
    }
}

/// The defaults: every statistic kept, no scale, stretch or rotation.
#[unsafe(no_mangle)]
pub extern "C" fn mt_match_targets_default() -> mt_match_targets {
    let keep = Targets::default();
    let kept = |value: Option<f64>| value.unwrap_or(f64::NAN);
    mt_match_targets {
        sq_um: kept(keep.sq_um),
        ssk: kept(keep.ssk),
        sku: kept(keep.sku),
        psd_slope: kept(keep.psd_slope),
        scale: keep.scale,
        stretch: keep.stretch,
        rotate_deg: keep.rotate_deg,
    }
}

/// A seamless tile of `texture` (periodic + smooth decomposition of height and albedo,
/// Moisan 2011), cropped first to whole structural periods if `options` ask. On success
/// `*out_texture` receives a new handle and `*out_periods` (may be NULL) the periods found.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_remix_tile(
    texture: *const mt_texture,
    options: *const mt_tile_options,
    out_texture: *mut *mut mt_texture,
    out_periods: *mut mt_tile_periods,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_texture, "out_texture")?;
        let texture = handle::borrow(texture, "texture")?;
        let options = handle::input(options, "options")?;
        let whole_periods = handle::flag(options.whole_periods, "options.whole_periods")?;
        let (tile, periods) = seamless_tile(texture, whole_periods)?;
        let mm = |px: Option<f64>| px.map_or(0.0, |px| px * texture.pixel_size_mm());
        // SAFETY: NULL or a valid `mt_tile_periods` by the caller's contract.
        if let Some(out_periods) = unsafe { out_periods.as_mut() } {
            *out_periods = mt_tile_periods {
                x_mm: mm(periods.x_px),
                y_mm: mm(periods.y_px),
            };
        }
        out.write(handle::into_raw(tile));
        Ok(())
    })
}

/// A texture of `options.width_mm` × `options.height_mm` synthesised from `texture` at its
/// pixel size, deterministic in `options.seed` (what `microtexture remix grow` makes). On
/// success `*out_texture` receives a new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_remix_grow(
    texture: *const mt_texture,
    options: *const mt_grow_options,
    out_texture: *mut *mut mt_texture,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_texture, "out_texture")?;
        let texture = handle::borrow(texture, "texture")?;
        let options = handle::input(options, "options")?;
        let method = match mt_grow_method::from_raw(options.method, "options.method")? {
            mt_grow_method::RandomPhase => GrowMethod::RandomPhase,
            mt_grow_method::Quilting => GrowMethod::Quilting,
            mt_grow_method::ByExample => GrowMethod::ByExample,
            mt_grow_method::Auto => GrowMethod::Auto,
        };
        let size_mm = SizeMm {
            width_mm: options.width_mm,
            height_mm: options.height_mm,
        };
        let patch_mm = (options.patch_mm != 0.0).then_some(options.patch_mm);
        let grown = grow(texture, size_mm, method, options.seed, patch_mm).map_err(remix_fields)?;
        out.write(handle::into_raw(grown));
        Ok(())
    })
}

/// A blend of `a` (weight 0) and `b` (weight 1) of one pixel size on their common centred
/// window (what `microtexture remix blend` makes). On success `*out_texture` receives a new
/// handle and `*out_method` (may be NULL) the `mt_blend_method` used (spectral or histogram).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_remix_blend(
    a: *const mt_texture,
    b: *const mt_texture,
    options: *const mt_blend_options,
    out_texture: *mut *mut mt_texture,
    out_method: *mut u32,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_texture, "out_texture")?;
        let (a, b): (&Texture, &Texture) = (handle::borrow(a, "a")?, handle::borrow(b, "b")?);
        let options = handle::input(options, "options")?;
        let method = match mt_blend_method::from_raw(options.method, "options.method")? {
            mt_blend_method::Auto => None,
            mt_blend_method::Spectral => Some(BlendMethod::Spectral),
            mt_blend_method::Histogram => Some(BlendMethod::Histogram),
        };
        let mask = handle::optional_text(options.mask, "options.mask")?;
        let attractors = attractors(options)?;
        let mix = match (mask, attractors.is_empty()) {
            (Some(_), false) => {
                return Err(Failure::invalid(
                    "`options.mask` and `options.attractors` are both given: B's weight \
                     comes from one of them",
                ))
            }
            (Some(mask), true) => Mix::Map(read_weight_map(mask.as_ref()).map_err(remix_fields)?),
            (None, false) => Mix::Attractors(attractors),
            (None, true) => Mix::Uniform(options.t),
        };
        let (blended, used) = blend(a, b, &mix, method, options.seed).map_err(remix_fields)?;
        // SAFETY: NULL or a valid `uint32_t` by the caller's contract.
        if let Some(out_method) = unsafe { out_method.as_mut() } {
            *out_method = match used {
                BlendMethod::Spectral => mt_blend_method::Spectral,
                BlendMethod::Histogram => mt_blend_method::Histogram,
            } as u32;
        }
        out.write(handle::into_raw(blended));
        Ok(())
    })
}

/// The attractors of `options`; a NULL array with a non-zero count is an error.
fn attractors(options: &mt_blend_options) -> FfiResult<Vec<Attractor>> {
    if options.attractor_count == 0 {
        return Ok(Vec::new());
    }
    if options.attractors.is_null() {
        return Err(handle::null("options.attractors"));
    }
    // SAFETY: `attractor_count` valid attractors by the caller's contract.
    let given = unsafe { std::slice::from_raw_parts(options.attractors, options.attractor_count) };
    Ok(given
        .iter()
        .map(|a| Attractor {
            x_mm: a.x_mm,
            y_mm: a.y_mm,
            radius_mm: a.radius_mm,
        })
        .collect())
}

/// `texture` steered to `targets`: the spectrum rescaled, stretched and rotated, then the
/// heights remapped to the target Sq, Ssk, Sku and PSD slope (what `microtexture remix match`
/// makes; the achieved values are in the written `report.json`, or from `mt_analyze`). On
/// success `*out_texture` receives a new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_remix_match(
    texture: *const mt_texture,
    targets: *const mt_match_targets,
    out_texture: *mut *mut mt_texture,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_texture, "out_texture")?;
        let texture = handle::borrow(texture, "texture")?;
        let t = handle::input(targets, "targets")?;
        let target = |value: f64| (!value.is_nan()).then_some(value);
        let targets = Targets {
            sq_um: target(t.sq_um),
            ssk: target(t.ssk),
            sku: target(t.sku),
            psd_slope: target(t.psd_slope),
            scale: t.scale,
            stretch: t.stretch,
            rotate_deg: t.rotate_deg,
        };
        let steered = steer(texture, &targets).map_err(|e| fields(e, "targets", &[]))?;
        out.write(handle::into_raw(steered));
        Ok(())
    })
}

/// A remix's error with its parameter named as the caller's argument or `options` field.
fn remix_fields(error: Error) -> Failure {
    fields(
        error,
        "options",
        &[
            ("a", "`a`"),
            ("b", "`b`"),
            ("source", "`texture`"),
            ("size_mm", "`options.width_mm` × `options.height_mm`"),
            ("attractor", "`options.attractors`"),
        ],
    )
}
