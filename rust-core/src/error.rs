//! Errors, classified by who is at fault: the user's input (manifest, image, parameter),
//! the physics of the input (degenerate lights), the file system, a material library's
//! refusals, or a cancellation.

use std::path::PathBuf;

/// Every failure of the library. Messages name the file and field at fault and what was expected.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A manifest (`capture.json`) is malformed or has a wrong or missing field.
    #[error("{}: {message}", path.display())]
    Manifest {
        /// The manifest (or "capture description" for one built in memory).
        path: PathBuf,
        /// What is wrong, naming the field.
        message: String,
    },
    /// An image cannot be read, decoded, or does not fit the capture.
    #[error("{}: {message}", path.display())]
    Image {
        /// The image file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// The light set cannot determine a normal (fewer than 3 lights, rank < 3, ill-conditioned).
    #[error("degenerate light set: {0}")]
    DegenerateLights(String),
    /// A data file (MAT-file, `.npy` array, a benchmark's text tables) is malformed or lacks
    /// what is expected of it.
    #[error("{}: {message}", path.display())]
    Format {
        /// The data file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A caller-supplied parameter is out of range.
    #[error("invalid {name}: {message}")]
    Parameter {
        /// The parameter (or option).
        name: &'static str,
        /// What is wrong with its value.
        message: String,
    },
    /// An output already exists and replacing it was not allowed.
    #[error("{}: already exists", path.display())]
    OutputExists {
        /// The existing output.
        path: PathBuf,
    },
    /// An existing entry cannot be replaced by an output (a directory where a file goes, an
    /// input of the run), or an output folder is in a state this program did not leave.
    #[error("{}: {message}", path.display())]
    Output {
        /// The entry.
        path: PathBuf,
        /// Why it is not replaced.
        message: String,
    },
    /// Reading an input would take more than its budget (see
    /// [`crate::capture::ReadLimits`]).
    #[error("{}: its {what} would decode to {} MiB, more than the decode budget of {} MiB", path.display(), needed_bytes.div_ceil(1 << 20), budget_bytes >> 20)]
    Budget {
        /// The capture folder or the file.
        path: PathBuf,
        /// What would be decoded: `"images"` of a capture, `"data"` of a topography file.
        what: &'static str,
        /// What decoding would take, bytes.
        needed_bytes: u64,
        /// The budget, bytes.
        budget_bytes: u64,
    },
    /// The estimated peak memory of some work is above the memory budget
    /// ([`crate::budget`]): refused before the work starts.
    #[error("{what} needs about {} MiB, more than the memory budget of {} MiB ({origin})", needed_bytes.div_ceil(1 << 20), budget_bytes >> 20)]
    Memory {
        /// The work.
        what: String,
        /// Its estimated peak, bytes.
        needed_bytes: u64,
        /// The budget, bytes.
        budget_bytes: u64,
        /// Where the budget comes from ([`crate::budget::Budget::describe`]).
        origin: String,
    },
    /// The system could not provide the memory a step needs (reserved before the step, so the
    /// call fails instead of the process aborting mid-way).
    #[error("{what} needs about {} MiB, which the system cannot provide now", bytes.div_ceil(1 << 20))]
    OutOfMemory {
        /// The step.
        what: &'static str,
        /// Its estimated peak working memory, bytes.
        bytes: usize,
    },
    /// Another run is writing into the output folder.
    #[error("{}: another microtexture run is writing into this folder; wait for it or choose another", path.display())]
    Busy {
        /// The output folder.
        path: PathBuf,
    },
    /// A file-system operation failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A device (LED ring, camera) failed, answered wrongly or not at all.
    #[error("{device}: {message}")]
    Device {
        /// The device (port, camera name).
        device: String,
        /// What went wrong.
        message: String,
    },
    /// A material library ([`crate::library`]) refused an operation — a record that exists
    /// already or does not exist, a library busy for too long — or SQLite failed on it.
    #[error("{}: {message}", path.display())]
    Library {
        /// The library file.
        path: PathBuf,
        /// What was refused or failed, naming the record.
        message: String,
    },
    /// The caller asked to stop between stages.
    #[error("cancelled")]
    Cancelled,
}

/// Reserves `bytes` of memory and gives it back at once: a step calls this with its estimated
/// peak before it starts, so a system that cannot provide it gets [`Error::OutOfMemory`] rather
/// than an abort in the middle of the work (where allocation failure is not recoverable).
pub fn reserve_working_memory(what: &'static str, bytes: usize) -> Result<()> {
    let mut probe: Vec<u8> = Vec::new();
    probe
        .try_reserve_exact(bytes)
        .map_err(|_| Error::OutOfMemory { what, bytes })
}

impl Error {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn parameter(name: &'static str, message: impl Into<String>) -> Self {
        Error::Parameter {
            name,
            message: message.into(),
        }
    }
}

/// Result with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_impossible_reservation_is_an_error_not_an_abort() {
        assert!(reserve_working_memory("a test", 1 << 20).is_ok());
        let refused = reserve_working_memory("a test", usize::MAX / 2).unwrap_err();
        assert!(matches!(refused, Error::OutOfMemory { .. }));
        assert!(
            refused.to_string().starts_with("a test needs about"),
            "{refused}"
        );
    }
}
