//! Printable solids (`microtexture::print`): a texture's watertight solid at a lateral scale with
//! its relief exaggerated, on a base, as an `mt_solid` whose mesh (print mm), numbers and files
//! (binary STL or 3MF, with the report comparing it with the source at print scale) the caller
//! takes.

use std::ffi::{c_char, c_void};

use microtexture_core::mesh::AdaptiveOptions;
use microtexture_core::print::{solid, write_solid, PrintOptions, Solid};

use crate::handle::{self, Handle, Out};
use crate::mesh::mt_mesh;
use crate::shared::{caller_progress, mt_progress_callback};
use crate::status::{boundary, fields, guard, mt_status};
use crate::texture::mt_texture;

/// A printable solid: a closed, consistently oriented mesh in print mm and what was measured on
/// it. Immutable; free with `mt_solid_free`.
pub struct mt_solid {
    _private: [u8; 0],
}

impl Handle for mt_solid {
    type Rust = Solid;
}

/// How `mt_print_solid` shapes the print; start from `mt_print_options_default()`.
#[repr(C)]
pub struct mt_print_options {
    /// Lateral enlargement, print mm per object mm (> 0; 5 is 5:1).
    pub scale: f64,
    /// Multiplies the enlarged relief (> 0; 1 keeps the true shape).
    pub relief_exaggeration: f64,
    /// Thickness of the base below the lowest point of the top, print mm (> 0).
    pub base_mm: f64,
    /// The top adaptive to this vertical error at every pixel centre, µm at print scale; 0: the
    /// full grid.
    pub max_error_um: f64,
    /// With `max_error_um` > 0, stop the top at this many triangles (≥ 2); 0: no budget.
    pub max_triangles: usize,
    /// The printer's smallest lateral feature (nozzle or XY resolution), print mm: the heights
    /// pass the ISO 16610-61 Gaussian S-filter with λs = nozzle_mm / scale first; 0: no filter.
    pub nozzle_mm: f64,
}

/// What was measured on a solid.
#[repr(C)]
pub struct mt_solid_info {
    /// Triangles of the top (the mesh's first ones; the rest are walls and bottom).
    pub top_triangles: usize,
    /// Largest deviation of the top from the (filtered) print-scale heights at any pixel centre,
    /// µm (0 for the grid).
    pub deviation_um: f64,
    /// Enclosed volume, mm³.
    pub volume_mm3: f64,
    /// Extent along x, mm.
    pub extent_x_mm: f64,
    /// Extent along y, mm.
    pub extent_y_mm: f64,
    /// Extent along z, mm.
    pub extent_z_mm: f64,
}

/// The defaults of `microtexture print`: 5:1, true relief, a 2 mm base, the top adaptive to
/// 5 µm at print scale, no filter.
#[unsafe(no_mangle)]
pub extern "C" fn mt_print_options_default() -> mt_print_options {
    let defaults = PrintOptions::default();
    mt_print_options {
        scale: defaults.scale,
        relief_exaggeration: defaults.relief_exaggeration,
        base_mm: defaults.base_mm,
        max_error_um: defaults.adaptive.map_or(0.0, |a| a.max_error_um),
        max_triangles: defaults.adaptive.and_then(|a| a.max_triangles).unwrap_or(0),
        nozzle_mm: defaults.smallest_feature_mm.unwrap_or(0.0),
    }
}

/// Builds the printable solid of `texture` as `options` say. `progress` (may be NULL) hears
/// filter, mesh and analysis; `cancel` as in `mt_reconstruct`. On success `*out_solid` receives
/// a new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_print_solid(
    texture: *const mt_texture,
    options: *const mt_print_options,
    progress: mt_progress_callback,
    user_data: *mut c_void,
    cancel: *const i32,
    out_solid: *mut *mut mt_solid,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_solid, "out_solid")?;
        let texture = handle::borrow(texture, "texture")?;
        let options = to_print_options(handle::input(options, "options")?);
        let mut report = caller_progress(progress, user_data, cancel)?;
        let built = solid(texture, &options, &mut report).map_err(|e| {
            fields(
                e,
                "options",
                &[
                    ("print scale", "`options.scale`"),
                    ("relief exaggeration", "`options.relief_exaggeration`"),
                    ("base thickness", "`options.base_mm`"),
                    ("smallest printable feature", "`options.nozzle_mm`"),
                    ("mesh error", "`options.max_error_um`"),
                    ("mesh triangle budget", "`options.max_triangles`"),
                ],
            )
        })?;
        out.write(handle::into_raw(built));
        Ok(())
    })
}

fn to_print_options(options: &mt_print_options) -> PrintOptions {
    // 0 is "none"; any other value (negative, NaN) is the library's to refuse, naming it.
    let given = |value: f64| (value != 0.0).then_some(value);
    PrintOptions {
        scale: options.scale,
        relief_exaggeration: options.relief_exaggeration,
        base_mm: options.base_mm,
        adaptive: given(options.max_error_um).map(|max_error_um| AdaptiveOptions {
            max_error_um,
            max_triangles: (options.max_triangles != 0).then_some(options.max_triangles),
        }),
        smallest_feature_mm: given(options.nozzle_mm),
    }
}

/// Writes what was measured on `solid` into `*out_info`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_solid_get_info(
    solid: *const mt_solid,
    out_info: *mut mt_solid_info,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_info, "out_info")?;
        let solid = handle::borrow(solid, "solid")?;
        let [x, y, z] = solid.extents_mm;
        out.write(mt_solid_info {
            top_triangles: solid.top_triangles,
            deviation_um: solid.deviation_um,
            volume_mm3: solid.volume_mm3,
            extent_x_mm: x,
            extent_y_mm: y,
            extent_z_mm: z,
        });
        Ok(())
    })
}

/// The mesh of `solid` (print mm), valid while the solid is: do not free it.
/// NULL for a NULL solid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_solid_mesh(solid: *const mt_solid) -> *const mt_mesh {
    guard(std::ptr::null(), || {
        handle::borrow(solid, "solid")
            .map_or(std::ptr::null(), |s| std::ptr::from_ref(&s.mesh).cast())
    })
}

/// Writes `solid` to `out` (NUL-terminated UTF-8; `.stl` binary STL or `.3mf` by the extension)
/// and, unless `report` is NULL, its report (JSON, format `microtexture-print/1`) in the same
/// folder — what `microtexture print` writes. Both are staged and committed together; existing
/// files are replaced only with `replace` 1.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_solid_write(
    solid: *const mt_solid,
    out: *const c_char,
    report: *const c_char,
    replace: u8,
) -> mt_status {
    boundary(|| {
        let solid = handle::borrow(solid, "solid")?;
        let out = handle::path(out, "out")?;
        let report = handle::optional_text(report, "report")?;
        let replace = handle::flag(replace, "replace")?;
        write_solid(
            &out,
            report.as_ref().map(std::path::Path::new),
            solid,
            replace,
        )
        .map_err(|e| {
            fields(
                e,
                "",
                &[("solid output", "`out`"), ("print report", "`report`")],
            )
        })?;
        Ok(())
    })
}

/// Releases a solid (NULL is ignored); its mesh goes with it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_solid_free(solid: *mut mt_solid) {
    guard((), || handle::free(solid))
}
