//! Status codes, the per-thread last-error message, and the panic boundary.

use std::any::Any;
use std::cell::RefCell;
use std::ffi::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

use microtexture_core::Error;

/// The outcome of a call. Values are fixed: 1000s are misuse of the C API, 2000s failures
/// reported by the library, by cause. Retired values are never reused.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum mt_status {
    /// Success.
    Ok = 0,
    /// A required pointer argument is NULL.
    NullArgument = 1000,
    /// A caller buffer is shorter than the data to copy into it.
    BufferTooSmall = 1001,
    /// An argument is out of range: an unknown enum value, a non-UTF-8 path, an inconsistent
    /// image description.
    InvalidArgument = 1002,
    /// An internal error (a Rust panic) was caught at the boundary; please report it.
    Panic = 1003,
    /// A manifest (`capture.json` or a capture description) is malformed or has a wrong or
    /// missing field.
    Manifest = 2000,
    /// An image cannot be read or decoded, or does not fit the capture.
    Image = 2001,
    /// The lights cannot determine a normal (fewer than 3, coplanar, ill-conditioned).
    DegenerateLights = 2002,
    /// A parameter (mesh step, relief exaggeration, base thickness, …) is out of range.
    Parameter = 2003,
    /// An output exists and replacing it was not asked for.
    OutputExists = 2004,
    /// A file-system operation failed (e.g. a missing capture folder).
    Io = 2005,
    /// The caller's cancel flag was set.
    Cancelled = 2006,
    /// A device (the LED ring or the camera) failed, answered wrongly or not at all.
    Device = 2007,
    /// Another run is writing into the output folder (it is claimed for the whole run).
    Busy = 2008,
    /// Reading the input would take more than its budget (e.g. images that decode to more
    /// than the decode budget).
    Budget = 2009,
    /// The system could not provide the memory a step needs (checked before the step).
    OutOfMemory = 2010,
    /// A material library refused an operation or its file cannot be used: a missing, foreign,
    /// truncated or damaged library file, an unknown record, a scan or name that is in the
    /// library already, a library kept busy by another writer for too long.
    Library = 2011,
    /// A data file is malformed or not what it should be: a material library file that is
    /// foreign (not SQLite, or another program's database), truncated or damaged; a texture
    /// folder's `report.json`; a design mesh file; another instrument's file (X3P, SDF, SUR,
    /// PLU, OPD) that is damaged or not what its extension says.
    Format = 2012,
    /// Another failure of the library.
    Other = 2099,
}

/// A failed call: its status and message.
#[derive(Debug)]
pub(crate) struct Failure {
    pub(crate) status: mt_status,
    pub(crate) message: String,
}

impl Failure {
    pub(crate) fn new(status: mt_status, message: impl Into<String>) -> Failure {
        Failure {
            status,
            message: message.into(),
        }
    }

    pub(crate) fn invalid(message: impl Into<String>) -> Failure {
        Failure::new(mt_status::InvalidArgument, message)
    }
}

impl From<Error> for Failure {
    fn from(error: Error) -> Failure {
        let status = match &error {
            Error::Manifest { .. } => mt_status::Manifest,
            Error::Image { .. } => mt_status::Image,
            Error::DegenerateLights(_) => mt_status::DegenerateLights,
            Error::Parameter { .. } => mt_status::Parameter,
            Error::OutputExists { .. } | Error::Output { .. } => mt_status::OutputExists,
            Error::Busy { .. } => mt_status::Busy,
            Error::Budget { .. } => mt_status::Budget,
            Error::OutOfMemory { .. } => mt_status::OutOfMemory,
            Error::Io { .. } => mt_status::Io,
            Error::Cancelled => mt_status::Cancelled,
            Error::Device { .. } => mt_status::Device,
            Error::Library { .. } => mt_status::Library,
            Error::Format { .. } => mt_status::Format,
            _ => mt_status::Other,
        };
        // Every variant's message already includes its cause.
        Failure::new(status, error.to_string())
    }
}

pub(crate) type FfiResult<T = ()> = Result<T, Failure>;

/// The library's `error` with its parameter named as the caller knows it: by `rename` (library
/// name → the caller's argument or field, as displayed), else as the field of the caller's
/// struct `within` (`options.radius_mm`). Other errors convert as they are.
pub(crate) fn fields(error: Error, within: &str, rename: &[(&str, &str)]) -> Failure {
    match error {
        Error::Parameter { name, message } => {
            let field = rename
                .iter()
                .find(|(from, _)| *from == name)
                .map_or_else(|| format!("`{within}.{name}`"), |(_, to)| to.to_string());
            Failure::new(mt_status::Parameter, format!("{field}: {message}"))
        }
        other => other.into(),
    }
}

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

/// Records `message` for this thread. During thread teardown (a call from a thread-local
/// destructor) the slot may be gone: the message is then dropped rather than panicking.
fn set_last_error(message: String) {
    let _ = LAST_ERROR.try_with(|e| *e.borrow_mut() = message);
}

/// Runs `f`, catching any panic; `fallback` is returned after a panic. The last error is
/// cleared first and holds the panic's message afterwards.
pub(crate) fn guard<T>(fallback: T, f: impl FnOnce() -> T) -> T {
    set_last_error(String::new());
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| {
        set_last_error(format!(
            "internal error (please report): {}",
            panic_message(&*payload)
        ));
        fallback
    })
}

/// The boundary of every fallible export: runs `f`, records its failure message, and turns a
/// panic into [`mt_status::Panic`].
pub(crate) fn boundary(f: impl FnOnce() -> FfiResult) -> mt_status {
    guard(mt_status::Panic, || match f() {
        Ok(()) => mt_status::Ok,
        Err(failure) => {
            set_last_error(failure.message);
            failure.status
        }
    })
}

fn panic_message(payload: &(dyn Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("a panic without a message")
}

/// Length in bytes, including the terminating NUL, of the message of the last failed call on
/// this thread (1 — the empty message — after a successful call).
#[unsafe(no_mangle)]
pub extern "C" fn mt_last_error_length() -> usize {
    // Not through `guard`: reading the message must not clear it.
    LAST_ERROR.try_with(|e| e.borrow().len() + 1).unwrap_or(1)
}

/// Copies the message of the last failed call on this thread into `buffer` as a NUL-terminated
/// UTF-8 string. `buffer_len` must be at least `mt_last_error_length()`; otherwise nothing is
/// written and `MT_STATUS_BUFFER_TOO_SMALL` is returned. This call never changes the message.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_last_error(buffer: *mut c_char, buffer_len: usize) -> mt_status {
    catch_unwind(|| {
        let message = LAST_ERROR
            .try_with(|e| e.borrow().clone())
            .unwrap_or_default();
        if buffer.is_null() {
            return mt_status::NullArgument;
        }
        if buffer_len < message.len() + 1 {
            return mt_status::BufferTooSmall;
        }
        // SAFETY: the caller gives `buffer_len` writable bytes, checked above to be enough.
        unsafe {
            std::ptr::copy_nonoverlapping(message.as_ptr(), buffer.cast(), message.len());
            *buffer.add(message.len()) = 0;
        }
        mt_status::Ok
    })
    .unwrap_or(mt_status::Panic)
}

/// The library version (`MT_VERSION` of the header it was built with), a static
/// NUL-terminated string.
#[unsafe(no_mangle)]
pub extern "C" fn mt_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn last_error() -> String {
        LAST_ERROR.with(|e| e.borrow().clone())
    }

    #[test]
    fn a_panic_becomes_a_status_and_a_message() {
        let status = boundary(|| panic!("index {} out of range", 7));
        assert_eq!(status, mt_status::Panic);
        assert_eq!(
            last_error(),
            "internal error (please report): index 7 out of range"
        );
    }

    #[test]
    fn a_success_clears_the_previous_message() {
        assert_eq!(
            boundary(|| Err(Failure::invalid("bad"))),
            mt_status::InvalidArgument
        );
        assert_eq!(last_error(), "bad");
        assert_eq!(boundary(|| Ok(())), mt_status::Ok);
        assert_eq!(mt_last_error_length(), 1);
    }

    #[test]
    fn calls_from_a_thread_local_destructor_do_not_panic() {
        struct CallsOnTeardown;
        impl Drop for CallsOnTeardown {
            fn drop(&mut self) {
                // LAST_ERROR may already be destroyed when this runs.
                assert_eq!(
                    boundary(|| Err(Failure::invalid("late"))),
                    mt_status::InvalidArgument
                );
                let _ = mt_last_error_length();
            }
        }
        thread_local! {
            static LATE: std::cell::RefCell<Option<CallsOnTeardown>> = const { std::cell::RefCell::new(None) };
        }
        std::thread::spawn(|| {
            // Initialised after LAST_ERROR's first use, so destroyed first or after: either way.
            set_last_error("early".into());
            LATE.with(|l| *l.borrow_mut() = Some(CallsOnTeardown));
        })
        .join()
        .expect("no panic in thread teardown");
    }

    #[test]
    fn library_errors_keep_their_cause_and_message() {
        let io = Error::Io {
            path: "/nowhere".into(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "capture folder not found"),
        };
        let failure = Failure::from(io);
        assert_eq!(failure.status, mt_status::Io);
        assert_eq!(failure.message, "/nowhere: capture folder not found");
    }
}
