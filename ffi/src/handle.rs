//! Ownership of opaque handles and checked access to caller memory.
//!
//! Each opaque C type names the Rust value it stands for ([`Handle::Rust`]); a handle is a
//! `Box` of that value, so creation and `_free` cannot mix up types.

use std::ffi::{c_char, CStr};
use std::path::PathBuf;

use crate::status::{mt_status, Failure, FfiResult};

/// Ties an opaque C type to the Rust value behind it.
pub(crate) trait Handle {
    type Rust;
}

/// Hands `value` to the caller as a `*mut H`.
pub(crate) fn into_raw<H: Handle>(value: H::Rust) -> *mut H {
    Box::into_raw(Box::new(value)).cast()
}

/// Borrows the value behind a handle; NULL is an error naming `name`.
pub(crate) unsafe fn borrow<'a, H: Handle>(handle: *const H, name: &str) -> FfiResult<&'a H::Rust> {
    // SAFETY: a non-NULL handle came from `into_raw::<H>` and has not been freed.
    unsafe { handle.cast::<H::Rust>().as_ref() }.ok_or_else(|| null(name))
}

/// Drops the value behind a handle; NULL is ignored.
pub(crate) unsafe fn free<H: Handle>(handle: *mut H) {
    if !handle.is_null() {
        // SAFETY: as in `borrow`; the caller gives up the handle.
        drop(unsafe { Box::from_raw(handle.cast::<H::Rust>()) });
    }
}

pub(crate) fn null(name: &str) -> Failure {
    Failure::new(mt_status::NullArgument, format!("`{name}` is NULL"))
}

/// The value behind a pointer to a caller's input struct; NULL is an error naming `name`.
pub(crate) unsafe fn input<'a, T>(value: *const T, name: &str) -> FfiResult<&'a T> {
    // SAFETY: the caller gives NULL or a valid `T`.
    unsafe { value.as_ref() }.ok_or_else(|| null(name))
}

/// An out-pointer, checked for NULL before any work, written only on success.
pub(crate) struct Out<T>(*mut T);

impl<T> Out<T> {
    pub(crate) fn new(out: *mut T, name: &str) -> FfiResult<Out<T>> {
        if out.is_null() {
            Err(null(name))
        } else {
            Ok(Out(out))
        }
    }

    pub(crate) fn write(self, value: T) {
        // SAFETY: non-NULL (checked in `new`) and valid for writes by the caller's contract.
        unsafe { self.0.write(value) }
    }
}

/// Copies `data` into the caller's buffer of `len` elements (`what` names the data and how its
/// length follows from the sizes, for the message); a NULL or short buffer is an error.
pub(crate) unsafe fn copy_out<T: Copy>(
    buffer: *mut T,
    len: usize,
    data: &[T],
    what: &str,
) -> FfiResult {
    if buffer.is_null() {
        return Err(null("buffer"));
    }
    if len < data.len() {
        return Err(Failure::new(
            mt_status::BufferTooSmall,
            format!(
                "`buffer_len` is {len}, but {what} needs {} elements",
                data.len()
            ),
        ));
    }
    // SAFETY: the caller gives `len` writable elements, at least `data.len()`.
    unsafe { std::ptr::copy_nonoverlapping(data.as_ptr(), buffer, data.len()) };
    Ok(())
}

/// A `uint8_t` flag field: 0 is false, 1 is true, any other value is an error naming `field`
/// (flags are not C `bool`s, so that every struct is blittable for .NET's marshaller).
pub(crate) fn flag(value: u8, field: &str) -> FfiResult<bool> {
    match value {
        0 => Ok(false),
        1 => Ok(true),
        other => Err(Failure::invalid(format!(
            "`{field}` is {other}: expected 0 (no) or 1 (yes)"
        ))),
    }
}

/// A NUL-terminated UTF-8 path argument.
pub(crate) unsafe fn path(path: *const c_char, name: &str) -> FfiResult<PathBuf> {
    if path.is_null() {
        return Err(null(name));
    }
    // SAFETY: the caller gives a NUL-terminated string.
    let text = unsafe { CStr::from_ptr(path) }.to_str().map_err(|e| {
        Failure::invalid(format!(
            "`{name}` is not valid UTF-8 (byte {})",
            e.valid_up_to()
        ))
    })?;
    Ok(PathBuf::from(text))
}

/// An optional NUL-terminated UTF-8 string argument (NULL: `None`).
pub(crate) unsafe fn optional_text(text: *const c_char, name: &str) -> FfiResult<Option<String>> {
    if text.is_null() {
        return Ok(None);
    }
    // SAFETY: as in `path`.
    let path = unsafe { path(text, name) }?;
    Ok(Some(path.to_string_lossy().into_owned()))
}
