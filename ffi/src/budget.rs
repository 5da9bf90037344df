//! The memory budget of the C library: the process's limit (`mt_set_max_memory_mib`) and each
//! call's own (`max_memory_mib` of its options), over `microtexture::budget`.

use microtexture_core::budget::{self, CallLimit};

/// The limit of the call being made: `max_memory_mib` MiB, or the process's with 0.
pub(crate) fn call_limit(max_memory_mib: u64) -> CallLimit {
    CallLimit::set((max_memory_mib > 0).then(|| max_memory_mib.saturating_mul(1 << 20)))
}

/// Sets the process's memory budget to `max_memory_mib` MiB (0: the default, 75 % of the
/// physical memory). Every call estimates its peak memory from its inputs' sizes and its
/// options before it starts and fails with `MT_STATUS_BUDGET`, naming the amount it would
/// need, when that is more than its budget: its options' `max_memory_mib` if set, else this,
/// and never more than an address-space limit (`ulimit -v`) leaves.
#[unsafe(no_mangle)]
pub extern "C" fn mt_set_max_memory_mib(max_memory_mib: u64) {
    budget::set_process_limit((max_memory_mib > 0).then(|| max_memory_mib.saturating_mul(1 << 20)));
}

/// The memory budget a call made now on this thread would have, MiB (its options'
/// `max_memory_mib` aside): `mt_set_max_memory_mib`'s, or the default, lowered by an
/// address-space limit.
#[unsafe(no_mangle)]
pub extern "C" fn mt_max_memory_mib() -> u64 {
    budget::current().bytes >> 20
}
