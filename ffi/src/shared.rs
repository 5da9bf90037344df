//! The C types several areas share, in one place beneath them: the progress callback and
//! cancel flag of the long-running calls (reconstruction, scanning, displacement, printing), the
//! encoding of a capture's samples (captures, calibration, reconstruction) and the F-operator
//! (analysis, reconstruction). Like `status`, `handle` and `c_enum`, it imports no area.

use std::ffi::{c_char, c_void, CString};
use std::sync::atomic::{AtomicI32, Ordering};

use microtexture_core::analysis::filter::Form;
use microtexture_core::color::Encoding;

use crate::c_enum::{checked_c_enum, CEnum};
use crate::status::{Failure, FfiResult};

/// Called before each stage with the fraction done (0..1) and the stage's name (valid during
/// the call only); `user_data` is passed through.
pub type mt_progress_callback =
    Option<unsafe extern "C" fn(user_data: *mut c_void, fraction: f64, stage: *const c_char)>;

/// The library's progress reporter for a caller's `progress` callback (may be NULL) and
/// `cancel` flag (NULL, or an aligned `int32_t` the caller keeps alive; non-zero cancels).
pub(crate) fn caller_progress(
    progress: mt_progress_callback,
    user_data: *mut c_void,
    cancel: *const i32,
) -> FfiResult<impl FnMut(f64, &str) -> bool> {
    if !cancel.is_null() && !cancel.cast::<AtomicI32>().is_aligned() {
        return Err(Failure::invalid("`cancel` is not aligned for an int32_t"));
    }
    Ok(move |fraction: f64, stage: &str| {
        if let Some(callback) = progress {
            let stage = CString::new(stage).unwrap_or_default();
            // SAFETY: the caller's callback, with its own user data.
            unsafe { callback(user_data, fraction, stage.as_ptr()) };
        }
        // SAFETY: NULL or an aligned int32_t (checked above) the caller keeps alive.
        let cancelled = unsafe { cancel.cast::<AtomicI32>().as_ref() }
            .is_some_and(|flag| flag.load(Ordering::Acquire) != 0);
        !cancelled
    })
}

/// How the stored samples relate to radiance (`encoding` of `capture.json`).
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_encoding {
    /// Keep the capture's own encoding (only as an override in `mt_reconstruct_options`).
    FromCapture = 0,
    /// Camera output with the sRGB curve; linearised before solving.
    Srgb = 1,
    /// Samples proportional to radiance.
    Linear = 2,
}
checked_c_enum!(mt_encoding, [FromCapture, Srgb, Linear]);

impl mt_encoding {
    /// The library's encoding; `None` for `FromCapture`.
    pub(crate) fn to_encoding(self) -> Option<Encoding> {
        match self {
            mt_encoding::FromCapture => None,
            mt_encoding::Srgb => Some(Encoding::Srgb),
            mt_encoding::Linear => Some(Encoding::Linear),
        }
    }
}

/// The F-operator: what is removed before analysis.
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_form {
    /// Nothing (parameters are still taken about the mean height).
    None = 0,
    /// The least-squares plane.
    Plane = 1,
    /// The least-squares polynomial of total degree `form_degree` (1..10).
    Polynomial = 2,
}
checked_c_enum!(mt_form, [None, Plane, Polynomial]);

/// The form of an `mt_form` field `form` (its name in `field`) and its `form_degree`.
pub(crate) fn to_form(form: u32, form_degree: u32, field: &'static str) -> FfiResult<Form> {
    Ok(match mt_form::from_raw(form, field)? {
        mt_form::None => Form::None,
        mt_form::Plane => Form::Plane,
        mt_form::Polynomial => Form::Polynomial(form_degree as usize),
    })
}

/// A nesting-index field: 0 is none; any other value (negative, NaN) is the library's to
/// refuse, naming the field.
pub(crate) fn to_nesting_index(mm: f64) -> Option<f64> {
    (mm != 0.0).then_some(mm)
}
