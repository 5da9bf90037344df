//! Reconstruction: `microtexture::pipeline::reconstruct` with C options, a progress callback and
//! a cancel flag; the reconstruction's texture (`mt_reconstruction_texture`, borrowed) and the
//! memory it holds.

use std::ffi::{c_char, c_void, CString};
use std::sync::{Arc, OnceLock};

use microtexture_core::capture::{Capture, Samples};
use microtexture_core::integrate::Integration;
use microtexture_core::pipeline::{reconstruct, ReconstructOptions, Reconstruction};
use microtexture_core::solve::Solver;

use microtexture_core::analysis::filter::Form;

use crate::c_enum::{checked_c_enum, CEnum};
use crate::capture::mt_capture;
use crate::handle::{self, Handle, Out};
use crate::shared::{
    caller_progress, mt_encoding, mt_form, mt_progress_callback, to_form, to_nesting_index,
};
use crate::status::{boundary, guard, mt_status, Failure, FfiResult};
use crate::texture::{mt_texture, texture_bytes};

/// A reconstruction: the texture of one capture (normals, albedo and height;
/// `mt_reconstruction_texture`) and the fit's diagnostics. Immutable; free with
/// `mt_reconstruction_free`.
pub struct mt_reconstruction {
    _private: [u8; 0],
}

/// What a reconstruction handle owns.
pub(crate) struct Reconstructed {
    pub(crate) reconstruction: Reconstruction,
}

impl Handle for mt_reconstruction {
    type Rust = Reconstructed;
}

/// A photometric-stereo solver as `mt_solver_get` describes it. The strings are the library's,
/// NUL-terminated UTF-8, valid for the life of the process.
#[repr(C)]
pub struct mt_solver_info {
    /// Its name, what `mt_reconstruct_options.solver` takes (e.g. `"least-squares"`).
    pub name: *const c_char,
    /// What it does, in one line.
    pub summary: *const c_char,
    /// 1 for the solver a reconstruction uses when `mt_reconstruct_options.solver` is NULL.
    pub is_default: u8,
}

/// The registry's names and summaries as C strings, made once.
fn solver_strings() -> &'static [(CString, CString)] {
    static STRINGS: OnceLock<Vec<(CString, CString)>> = OnceLock::new();
    STRINGS.get_or_init(|| {
        Solver::all()
            .map(|s| {
                let c = |text: &str| CString::new(text).expect("no NUL in the registry's text");
                (c(s.as_str()), c(s.summary()))
            })
            .collect()
    })
}

/// How many solvers the library has: `mt_solver_get` takes `0 ..= count - 1` (0 is least
/// squares, the baseline).
#[unsafe(no_mangle)]
pub extern "C" fn mt_solver_count() -> usize {
    Solver::all().count()
}

/// Describes solver `index` (`0 ..= mt_solver_count() - 1`) in `*out_info`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_solver_get(index: usize, out_info: *mut mt_solver_info) -> mt_status {
    boundary(|| {
        let out = Out::new(out_info, "out_info")?;
        let strings = solver_strings();
        let Some((solver, (name, summary))) = Solver::all().zip(strings).nth(index) else {
            return Err(Failure::invalid(format!(
                "`index` is {index}, but there are {} solvers",
                strings.len()
            )));
        };
        out.write(mt_solver_info {
            name: name.as_ptr(),
            summary: summary.as_ptr(),
            is_default: u8::from(solver == Solver::default()),
        });
        Ok(())
    })
}

/// The solver named by `options.solver`: the default for NULL, else one of the registry's.
unsafe fn solver_named(name: *const c_char) -> FfiResult<Solver> {
    // SAFETY: the caller gives NULL or a NUL-terminated string.
    let Some(name) = (unsafe { handle::optional_text(name, "options.solver") })? else {
        return Ok(Solver::default());
    };
    name.parse::<Solver>()
        .map_err(|message| Failure::invalid(format!("`options.solver`: {message}")))
}

/// Normal integration.
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_integration {
    /// Least squares with Neumann boundary, DCT solution (Simchony et al. 1990).
    Poisson = 0,
    /// Periodic Fourier projection (Frankot & Chellappa 1988), for textures that tile.
    FrankotChellappa = 1,
    /// Least squares with each edge weighted by the solve's per-pixel confidence (conjugate
    /// gradients preconditioned by the DCT solution), so unreliable pixels do not pull the
    /// height.
    WeightedPoisson = 2,
    /// Bilateral normal integration (Cao et al., ECCV 2022): steps the normals cannot describe
    /// are cut instead of smeared; weighted by the solve's confidence too.
    Bilateral = 3,
}
checked_c_enum!(
    mt_integration,
    [Poisson, FrankotChellappa, WeightedPoisson, Bilateral]
);

/// Choices of a reconstruction; start from `mt_reconstruct_options_default()`.
#[repr(C)]
pub struct mt_reconstruct_options {
    /// The solver by name (NUL-terminated UTF-8, one of `mt_solver_get`'s: `"least-squares"`,
    /// `"robust"`, `"dichromatic"`, `"auto"`, …), or NULL for the library's default (the one
    /// `mt_solver_get` marks `is_default`). The string is read during `mt_reconstruct` only.
    pub solver: *const c_char,
    /// An `mt_integration`.
    pub integration: u32,
    /// An `mt_encoding`: `MT_ENCODING_FROM_CAPTURE` keeps the capture's, others override it.
    pub encoding: u32,
    /// 1: subtract the least-squares plane from the height (the same as `form` =
    /// `MT_FORM_PLANE`; then `form` must be `MT_FORM_NONE` or `MT_FORM_PLANE`); 0: as `form` says.
    pub remove_plane: u8,
    /// An `mt_form`: the F-operator applied to the height before it is stored, as the analysis
    /// applies it (`MT_FORM_NONE`: only the mean).
    pub form: u32,
    /// The polynomial's degree for `MT_FORM_POLYNOMIAL` (1..10); ignored otherwise.
    pub form_degree: u32,
    /// L-filter nesting index λc, mm: wavelengths longer than this are removed from the height
    /// after the form (ISO 16610-61 Gaussian, 50 % transmission at λc); 0 for none.
    pub l_filter_mm: f64,
    /// Most MiB of memory the call may use: work estimated (from the inputs' sizes and these
    /// options) to need more is refused before it starts, with `MT_STATUS_BUDGET` and the
    /// amount it would need; 0: the process's budget (`mt_set_max_memory_mib`).
    pub max_memory_mib: u64,
    /// 1: fit the reflectance after the solve — per-pixel F₀, GGX roughness and confidence
    /// (`mt_texture_copy_reflectance`), and the albedo as the fitted diffuse colour where a lobe is
    /// found; it takes 10–20 times the default solve. 0 (the default): no fit, no specular maps.
    pub reflectance: u8,
}

/// What a reconstruction holds beyond its texture (`mt_reconstruction_texture`).
#[repr(C)]
pub struct mt_reconstruction_info {
    /// Bytes of the texture's maps and the fit's diagnostics: what to report to a garbage
    /// collector (e.g. .NET's `GC.AddMemoryPressure`) for a handle owned by a managed object.
    pub memory_bytes: usize,
}

/// The defaults: the library's default solver (NULL), Poisson integration, the capture's encoding, mean removed, no
/// form or L-filter.
#[unsafe(no_mangle)]
pub extern "C" fn mt_reconstruct_options_default() -> mt_reconstruct_options {
    mt_reconstruct_options {
        solver: std::ptr::null(),
        integration: mt_integration::Poisson as u32,
        encoding: mt_encoding::FromCapture as u32,
        remove_plane: 0,
        form: mt_form::None as u32,
        form_degree: 1,
        l_filter_mm: 0.0,
        max_memory_mib: 0,
        reflectance: 0,
    }
}

/// Reconstructs `capture`. `progress` (may be NULL) is called before each stage; `cancel` (may
/// be NULL) is polled between stages and stops the run with `MT_STATUS_CANCELLED` once it holds
/// a non-zero value — set it from another thread with an atomic store. On success
/// `*out_reconstruction` receives a new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_reconstruct(
    capture: *const mt_capture,
    options: *const mt_reconstruct_options,
    progress: mt_progress_callback,
    user_data: *mut c_void,
    cancel: *const i32,
    out_reconstruction: *mut *mut mt_reconstruction,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_reconstruction, "out_reconstruction")?;
        let capture = handle::borrow(capture, "capture")?;
        let options = handle::input(options, "options")?;
        let _limit = crate::budget::call_limit(options.max_memory_mib);
        // SAFETY: the caller gives NULL or a NUL-terminated string.
        let solver = unsafe { solver_named(options.solver) }?;
        let integration =
            match mt_integration::from_raw(options.integration, "options.integration")? {
                mt_integration::Poisson => Integration::Poisson,
                mt_integration::FrankotChellappa => Integration::FrankotChellappa,
                mt_integration::WeightedPoisson => Integration::WeightedPoisson,
                mt_integration::Bilateral => Integration::Bilateral,
            };
        let encoding = mt_encoding::from_raw(options.encoding, "options.encoding")?.to_encoding();
        let form =
            match (
                handle::flag(options.remove_plane, "options.remove_plane")?,
                to_form(options.form, options.form_degree, "options.form")?,
            ) {
                (true, Form::None | Form::Plane) => Form::Plane,
                (true, _) => return Err(Failure::invalid(
                    "`options.remove_plane` is 1 and `options.form` is MT_FORM_POLYNOMIAL: give \
                     the form in one of them (remove_plane 1 is MT_FORM_PLANE)",
                )),
                (false, form) => form,
            };
        let mut report = caller_progress(progress, user_data, cancel)?;
        let capture = match encoding {
            Some(encoding) if encoding != capture.manifest().encoding => {
                // Another encoding is another capture: its images are copied.
                let bytes: u64 = capture
                    .frames()
                    .iter()
                    .chain(capture.dark())
                    .map(|frame| match &frame.samples {
                        Samples::U8(v) => v.len() as u64,
                        Samples::U16(v) => 2 * v.len() as u64,
                        Samples::F32(v) => 4 * v.len() as u64,
                    })
                    .sum();
                microtexture_core::budget::admit(&microtexture_core::budget::Estimate::new(
                    "copying the capture to decode it with another encoding",
                    bytes,
                ))?;
                let mut overridden = Capture::clone(capture);
                overridden.set_encoding(encoding);
                Arc::new(overridden)
            }
            _ => Arc::clone(capture),
        };
        let options = ReconstructOptions {
            solver,
            integration,
            form,
            l_filter_mm: to_nesting_index(options.l_filter_mm),
            reflectance: handle::flag(options.reflectance, "options.reflectance")?,
        };
        let reconstruction = reconstruct(&capture, &options, &mut report)?;
        out.write(handle::into_raw(Reconstructed { reconstruction }));
        Ok(())
    })
}

/// The texture of `reconstruction`, valid while the reconstruction is: do not free it. NULL for
/// a NULL reconstruction.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_reconstruction_texture(
    reconstruction: *const mt_reconstruction,
) -> *const mt_texture {
    guard(std::ptr::null(), || {
        handle::borrow(reconstruction, "reconstruction").map_or(std::ptr::null(), |r| {
            std::ptr::from_ref(&r.reconstruction.texture).cast()
        })
    })
}

/// Writes what `reconstruction` holds into `*out_info`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_reconstruction_get_info(
    reconstruction: *const mt_reconstruction,
    out_info: *mut mt_reconstruction_info,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_info, "out_info")?;
        let Reconstruction {
            texture,
            diagnostics,
            ..
        } = &handle::borrow(reconstruction, "reconstruction")?.reconstruction;
        out.write(mt_reconstruction_info {
            memory_bytes: texture_bytes(texture)
                + size_of_val(diagnostics.residual.as_slice())
                + size_of_val(diagnostics.kept.as_slice())
                + size_of_val(diagnostics.confidence.as_slice()),
        });
        Ok(())
    })
}

/// Releases a reconstruction (NULL is ignored).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_reconstruction_free(reconstruction: *mut mt_reconstruction) {
    guard((), || handle::free(reconstruction))
}
