//! Reconstruction: `microtexture::pipeline::reconstruct` with C options, a progress callback and
//! a cancel flag; the reconstruction's texture (`mt_reconstruction_texture`, borrowed) and the
//! memory it holds.

use std::ffi::c_void;
use std::sync::Arc;

use microtexture_core::capture::Capture;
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
use crate::status::{boundary, guard, mt_status, Failure};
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

/// Photometric-stereo solver.
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_solver {
    /// Per-pixel least squares (Woodham 1980), near-field for ring and point lights.
    LeastSquares = 0,
    /// Shadows and highlights rejected per pixel (Cauchy-reweighted least squares), then least
    /// squares on the kept observations.
    Robust = 1,
    /// Coloured pixels solved on the specular-free diffuse part of SUV colour space (Mallick et
    /// al. 2005), near-grey ones as MT_SOLVER_ROBUST.
    Dichromatic = 2,
    /// Per pixel what the data supports: dichromatic where coloured (joined by a Blinn–Phong
    /// lobe fit of the illuminant's colour where one is found), a Lambertian + Blinn–Phong fit
    /// where near-grey.
    Auto = 3,
}
checked_c_enum!(mt_solver, [LeastSquares, Robust, Dichromatic, Auto]);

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
    /// An `mt_solver`.
    pub solver: u32,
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
}

/// What a reconstruction holds beyond its texture (`mt_reconstruction_texture`).
#[repr(C)]
pub struct mt_reconstruction_info {
    /// Bytes of the texture's maps and the fit's diagnostics: what to report to a garbage
    /// collector (e.g. .NET's `GC.AddMemoryPressure`) for a handle owned by a managed object.
    pub memory_bytes: usize,
}

/// The defaults: least squares, Poisson integration, the capture's encoding, mean removed, no
/// form or L-filter.
#[unsafe(no_mangle)]
pub extern "C" fn mt_reconstruct_options_default() -> mt_reconstruct_options {
    mt_reconstruct_options {
        solver: mt_solver::LeastSquares as u32,
        integration: mt_integration::Poisson as u32,
        encoding: mt_encoding::FromCapture as u32,
        remove_plane: 0,
        form: mt_form::None as u32,
        form_degree: 1,
        l_filter_mm: 0.0,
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
        let solver = match mt_solver::from_raw(options.solver, "options.solver")? {
            mt_solver::LeastSquares => Solver::least_squares(),
            mt_solver::Robust => Solver::named("robust").unwrap(),
            mt_solver::Dichromatic => Solver::named("dichromatic").unwrap(),
            mt_solver::Auto => Solver::named("auto").unwrap(),
        };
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
            reflectance: true,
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
