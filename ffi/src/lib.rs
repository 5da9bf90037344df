//! The C ABI of microtexture (`include/microtexture.h`, library `libmicrotexture`).
//!
//! A thin translation layer: every function checks its C arguments, converts them to the
//! library's types, calls `microtexture` (rust-core) and converts the result back. No science
//! happens here.
//!
//! Conventions (after rustls-ffi):
//! - Every fallible function returns an [`mt_status`]; on failure a message naming the argument
//!   or field at fault is kept per thread ([`mt_last_error`]). Each call clears it first.
//! - No panic crosses the boundary: every body runs inside [`status::boundary`].
//! - Handles ([`mt_capture`], [`mt_reconstruction`], [`mt_texture`], [`mt_mesh`],
//!   [`mt_library`], …) are opaque,
//!   created by one function, read through `const` pointers, and released by their `_free`,
//!   which accepts NULL. The one borrowed handle, a reconstruction's texture
//!   ([`mt_reconstruction_texture`]), lives as long as its reconstruction and is never freed.
//! - Out-pointers are written only on success; NULL pointers and short buffers are errors.
//! - Enum-valued inputs are `uint32_t` fields checked against the enum, so a bad value is an
//!   error rather than undefined behaviour. Flags are `uint8_t` fields checked to be 0 or 1,
//!   never `bool`, so every struct is blittable for .NET's marshaller.
//!
//! Memory: every call estimates its peak memory from its inputs' sizes and options before it
//! starts and refuses, with `MT_STATUS_BUDGET` and the amount it would need, above its budget
//! (its options' `max_memory_mib`, else [`mt_set_max_memory_mib`]'s, else 75 % of the physical
//! memory), so a large input fails the call instead of aborting the host.
//!
//! Thread safety: handles are independent and immutable once made, so calls on different
//! handles — and `const` calls on one handle — may run concurrently; a handle must not be freed
//! while another thread uses it. The one mutable handle, an open material library
//! ([`mt_library`]), serialises the calls on it. The last-error message is per thread.
//!
//! Safety: every pointer argument must be NULL or valid for the documented length; the header
//! states each one. Unsafe functions therefore carry that contract instead of `# Safety`
//! sections.
#![allow(non_camel_case_types, clippy::missing_safety_doc)]
#![deny(unreachable_pub, missing_docs)]

mod analysis;
mod budget;
mod c_enum;
mod calibrate;
mod capture;
mod displace;
mod export;
mod handle;
mod library;
mod mesh;
mod print;
mod reconstruct;
mod reflectance;
mod remix;
mod scan;
mod shared;
mod status;
mod texture;

/// Large buffers on transparent huge pages (`microtexture::memory`: fewer page faults).
#[global_allocator]
static ALLOCATOR: microtexture_core::memory::HugePageAllocator =
    microtexture_core::memory::HugePageAllocator;

pub use analysis::*;
pub use budget::*;
pub use calibrate::*;
pub use capture::*;
pub use displace::*;
pub use export::*;
pub use library::*;
pub use mesh::*;
pub use print::*;
pub use reconstruct::*;
pub use reflectance::*;
pub use remix::*;
pub use scan::*;
pub use shared::*;
pub use status::*;
pub use texture::*;
