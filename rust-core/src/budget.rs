//! The memory budget: how much memory a run may use, and the refusal of work whose estimated
//! peak is above it — before anything is decoded or allocated, with the amount it would need.
//!
//! **Estimates.** Every command and C function estimates the peak of its resident memory from
//! what it knows before it starts: image headers (sizes, channels, sample types), the face
//! count a mesh file states, and its options ([`Estimate`]; each step's estimate lives beside
//! the step, e.g. [`crate::pipeline::reconstruction_memory`]). An estimate is of the memory the
//! step adds to what the caller holds already (a C function's inputs are the caller's), and a
//! command's estimate is its steps' peak plus what stays alive between them. Estimates are
//! built to be at least the measured peak and at most 1.5 times it (`microtexture bench
//! --memory` measures both from 0.1 to 64 Mpx).
//!
//! **The budget** ([`current`]) is the smallest of:
//! - the limit set for the process ([`set_process_limit`]: `--max-memory-mib`) or for one call
//!   ([`with_call_limit`]: the C ABI's `max_memory_mib`), else the default: [`DEFAULT_SHARE_PERCENT`]
//!   of the physical memory (of the control group's memory limit when that is lower; Linux);
//! - what the address-space limit (`RLIMIT_AS`, `ulimit -v`) leaves beside the process's current
//!   size, less [`ADDRESS_SPACE_RESERVE_BYTES`] for what the system maps beside the data
//!   (thread stacks, the allocator's arenas).
//!
//! [`admit`] refuses an estimate above the budget with [`Error::Memory`], naming the work, the
//! memory it would need and where the budget comes from.

use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

/// The default budget: this share of the physical memory, percent.
pub const DEFAULT_SHARE_PERCENT: u64 = 75;

/// Kept free of the address-space limit for what the system maps beside the data: thread
/// stacks, the C allocator's per-thread arenas, the huge-page alignment of large blocks.
pub const ADDRESS_SPACE_RESERVE_BYTES: u64 = 32 << 20;

/// The worker threads work runs on, without starting them: `RAYON_NUM_THREADS` if set, else
/// the available parallelism (what the pool starts with).
pub fn threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
        .filter(|&n| n > 0)
        .or_else(|| std::thread::available_parallelism().ok().map(|n| n.get()))
        .unwrap_or(1)
}

/// One MiB.
pub const MIB: u64 = 1 << 20;

/// The resident memory of a command-line process beside its data: its code and libraries, the
/// threads' stacks, the allocator's bookkeeping (measured: 8–12 MiB), and what the allocator
/// keeps between the steps' blocks, which changes from run to run (the same command on the
/// same input was measured up to 8 MiB apart).
pub const PROCESS_BYTES: u64 = 24 * MIB;

/// Memory that grows with the field up to a cap: `bytes_per_pixel` a pixel, at most `cap`
/// bytes — buffers of fixed size per job or per thread (encoders' buffers, transform plans and
/// their scratch), which small fields do not fill.
pub fn overhead(pixels: usize, bytes_per_pixel: f64, cap: u64) -> u64 {
    bytes(pixels, bytes_per_pixel).min(cap)
}

/// The estimated resident peak of some work, bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Estimate {
    /// What the work is ("reconstructing 8 images of 640×480 px").
    pub what: String,
    /// Its peak, bytes.
    pub bytes: u64,
}

impl Estimate {
    /// `bytes` for `what`.
    pub fn new(what: impl Into<String>, bytes: u64) -> Estimate {
        Estimate {
            what: what.into(),
            bytes,
        }
    }

    /// The estimate in MiB, rounded up.
    pub fn mib(&self) -> u64 {
        self.bytes.div_ceil(MIB)
    }

    /// This estimate with `bytes` more (saturating).
    pub fn plus(mut self, bytes: u64) -> Estimate {
        self.bytes = self.bytes.saturating_add(bytes);
        self
    }
}

/// The peak of work in phases: the largest of `phases` (each what is alive during it), named
/// `what`.
pub fn peak_of(what: impl Into<String>, phases: &[u64]) -> Estimate {
    Estimate::new(what, phases.iter().copied().max().unwrap_or(0))
}

/// Bytes of `count` values of `bytes_each` bytes (saturating): the arithmetic of estimates.
pub fn bytes(count: usize, bytes_each: f64) -> u64 {
    let total = count as f64 * bytes_each;
    if total >= u64::MAX as f64 {
        u64::MAX
    } else {
        total.ceil() as u64
    }
}

/// Where a budget comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// Set for the process or the call.
    Set,
    /// The default share of this much physical memory, bytes.
    Default {
        /// The physical memory (or the control group's limit), bytes.
        physical_bytes: u64,
    },
    /// What the address-space limit of `limit_bytes` leaves beside `used_bytes`.
    AddressSpace {
        /// `RLIMIT_AS`, bytes.
        limit_bytes: u64,
        /// The process's address space when asked, bytes.
        used_bytes: u64,
    },
    /// No limit is known (the physical memory could not be read).
    Unlimited,
}

/// A budget: the most bytes a piece of work may add, and where that comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// Bytes.
    pub bytes: u64,
    /// Its origin.
    pub origin: Origin,
}

impl Budget {
    /// The origin in words, as error messages give it.
    pub fn describe(&self) -> String {
        let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
        match self.origin {
            Origin::Set => "the limit set for this run".into(),
            Origin::Default { physical_bytes } => format!(
                "the default, {DEFAULT_SHARE_PERCENT} % of the {:.1} GiB of physical memory",
                gib(physical_bytes)
            ),
            Origin::AddressSpace {
                limit_bytes,
                used_bytes,
            } => format!(
                "what the address-space limit (ulimit -v) of {} MiB leaves beside the {} MiB \
                 the process has mapped",
                limit_bytes / MIB,
                used_bytes / MIB
            ),
            Origin::Unlimited => "no limit known".into(),
        }
    }
}

/// The process's limit in bytes; 0: the default.
static PROCESS_LIMIT: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// The limit of the call running on this thread, if it set one ([`with_call_limit`]).
    static CALL_LIMIT: Cell<Option<u64>> = const { Cell::new(None) };
}

/// Sets the process's limit (`None`: the default share of physical memory again).
pub fn set_process_limit(bytes: Option<u64>) {
    PROCESS_LIMIT.store(bytes.map_or(0, |b| b.max(1)), Ordering::Relaxed);
}

/// Runs `f` with `bytes` as the limit of the work it starts on this thread (`None`: the
/// process's), restoring the previous limit afterwards, also when `f` panics.
pub fn with_call_limit<T>(bytes: Option<u64>, f: impl FnOnce() -> T) -> T {
    struct Restore(Option<u64>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let previous = self.0;
            let _ = CALL_LIMIT.try_with(|limit| limit.set(previous));
        }
    }
    let previous = CALL_LIMIT
        .try_with(|limit| limit.replace(bytes))
        .ok()
        .flatten();
    let _restore = Restore(previous);
    f()
}

/// The limit of the work started on this thread while it lives ([`with_call_limit`] as a
/// guard): what the C ABI sets from a call's `max_memory_mib`.
#[derive(Debug)]
pub struct CallLimit {
    previous: Option<u64>,
}

impl CallLimit {
    /// Sets `bytes` (`None`: the process's limit) until the guard is dropped.
    pub fn set(bytes: Option<u64>) -> CallLimit {
        let previous = CALL_LIMIT
            .try_with(|limit| limit.replace(bytes))
            .ok()
            .flatten();
        CallLimit { previous }
    }
}

impl Drop for CallLimit {
    fn drop(&mut self) {
        let previous = self.previous;
        let _ = CALL_LIMIT.try_with(|limit| limit.set(previous));
    }
}

/// The budget of work started now on this thread (module doc).
pub fn current() -> Budget {
    let set = CALL_LIMIT
        .try_with(Cell::get)
        .ok()
        .flatten()
        .or_else(|| Some(PROCESS_LIMIT.load(Ordering::Relaxed)).filter(|&b| b > 0));
    let limit = match set {
        Some(bytes) => Budget {
            bytes,
            origin: Origin::Set,
        },
        None => match physical_memory_bytes() {
            Some(physical_bytes) => Budget {
                bytes: physical_bytes / 100 * DEFAULT_SHARE_PERCENT,
                origin: Origin::Default { physical_bytes },
            },
            None => Budget {
                bytes: u64::MAX,
                origin: Origin::Unlimited,
            },
        },
    };
    match address_space() {
        Some((limit_bytes, used_bytes)) => {
            let room = limit_bytes
                .saturating_sub(used_bytes)
                .saturating_sub(ADDRESS_SPACE_RESERVE_BYTES);
            if room < limit.bytes {
                Budget {
                    bytes: room,
                    origin: Origin::AddressSpace {
                        limit_bytes,
                        used_bytes,
                    },
                }
            } else {
                limit
            }
        }
        None => limit,
    }
}

/// Under an address-space limit (`ulimit -v`), makes the C allocator keep one arena: its
/// per-thread arenas reserve 64 MiB of address space each that the program never uses, which
/// the limit counts. Without a limit (or off glibc) it does nothing. For a program's `main`,
/// before it starts threads.
pub fn fit_allocator_to_address_space_limit() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    if address_space().is_some() {
        // SAFETY: mallopt only sets the allocator's parameter; called before other threads.
        unsafe {
            libc::mallopt(libc::M_ARENA_MAX, 1);
        }
    }
}

/// Refuses `estimate` when it is above the [`current`] budget ([`Error::Memory`]).
pub fn admit(estimate: &Estimate) -> Result<()> {
    let budget = current();
    if estimate.bytes <= budget.bytes {
        return start_workers();
    }
    Err(Error::Memory {
        what: estimate.what.clone(),
        needed_bytes: estimate.bytes,
        budget_bytes: budget.bytes,
        origin: budget.describe(),
    })
}

/// Starts the worker threads (rayon's global pool) once work is admitted, so that a limit too
/// low for them is an error of the work and no panic in its first parallel step; one thread
/// when that is all the limit allows. A pool started by the caller before is kept.
fn start_workers() -> Result<()> {
    static STARTED: std::sync::OnceLock<std::result::Result<(), String>> =
        std::sync::OnceLock::new();
    STARTED
        .get_or_init(|| {
            let build = |threads: usize| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build_global()
                    .map_err(|e| e.to_string())
            };
            match build(threads()) {
                Ok(()) => Ok(()),
                // Started already (by the caller, or by earlier parallel work).
                Err(e) if e.contains("already been initialized") => Ok(()),
                Err(e) => build(1).map_err(|_| e),
            }
        })
        .clone()
        .map_err(|_| Error::OutOfMemory {
            what: "starting the worker threads",
            bytes: threads().saturating_mul(2 << 20),
        })
}

/// The physical memory, or the control group's memory limit where that is lower (Linux).
pub fn physical_memory_bytes() -> Option<u64> {
    let physical = system_memory_bytes()?;
    Some(cgroup_limit_bytes().map_or(physical, |limit| limit.min(physical)))
}

#[cfg(unix)]
fn system_memory_bytes() -> Option<u64> {
    // SAFETY: sysconf only reads system configuration.
    let (pages, page) = unsafe {
        (
            libc::sysconf(libc::_SC_PHYS_PAGES),
            libc::sysconf(libc::_SC_PAGESIZE),
        )
    };
    (pages > 0 && page > 0).then(|| pages as u64 * page as u64)
}

#[cfg(windows)]
fn system_memory_bytes() -> Option<u64> {
    /// `MEMORYSTATUSEX` of the Windows API.
    #[repr(C)]
    struct MemoryStatus {
        length: u32,
        memory_load: u32,
        total_physical: u64,
        available_physical: u64,
        total_page_file: u64,
        available_page_file: u64,
        total_virtual: u64,
        available_virtual: u64,
        available_extended_virtual: u64,
    }
    #[link(name = "kernel32")]
    extern "system" {
        fn GlobalMemoryStatusEx(buffer: *mut MemoryStatus) -> i32;
    }
    let mut status = MemoryStatus {
        length: std::mem::size_of::<MemoryStatus>() as u32,
        memory_load: 0,
        total_physical: 0,
        available_physical: 0,
        total_page_file: 0,
        available_page_file: 0,
        total_virtual: 0,
        available_virtual: 0,
        available_extended_virtual: 0,
    };
    // SAFETY: a correctly sized MEMORYSTATUSEX whose length field is set, as the API asks.
    let ok = unsafe { GlobalMemoryStatusEx(&mut status) };
    (ok != 0 && status.total_physical > 0).then_some(status.total_physical)
}

#[cfg(not(any(unix, windows)))]
fn system_memory_bytes() -> Option<u64> {
    None
}

/// The memory limit of this process's control group (v2 `memory.max`, v1
/// `memory.limit_in_bytes`), if it has one.
fn cgroup_limit_bytes() -> Option<u64> {
    if !cfg!(target_os = "linux") {
        return None;
    }
    let own = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let mut candidates = Vec::new();
    for line in own.lines() {
        let mut fields = line.splitn(3, ':');
        let (_, controllers, path) = (fields.next()?, fields.next()?, fields.next()?);
        if controllers.is_empty() {
            candidates.push(format!("/sys/fs/cgroup{path}/memory.max"));
        } else if controllers.split(',').any(|c| c == "memory") {
            candidates.push(format!("/sys/fs/cgroup/memory{path}/memory.limit_in_bytes"));
        }
    }
    candidates.push("/sys/fs/cgroup/memory.max".into());
    candidates
        .iter()
        .filter_map(|file| std::fs::read_to_string(file).ok())
        .filter_map(|text| text.trim().parse::<u64>().ok())
        // v1 reports "no limit" as a huge page-aligned number.
        .filter(|&limit| limit < (1u64 << 60))
        .min()
}

/// `(RLIMIT_AS, the process's mapped bytes)` when an address-space limit is set (Linux).
#[cfg(target_os = "linux")]
fn address_space() -> Option<(u64, u64)> {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes the struct it is given.
    if unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut limit) } != 0
        || limit.rlim_cur == libc::RLIM_INFINITY
    {
        return None;
    }
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().next()?.parse().ok()?;
    // SAFETY: sysconf only reads system configuration.
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) }.max(1) as u64;
    Some((limit.rlim_cur, pages * page))
}

#[cfg(not(target_os = "linux"))]
fn address_space() -> Option<(u64, u64)> {
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_estimate_above_the_limit_of_a_call_is_refused_naming_both_amounts() {
        let estimate = Estimate::new("a test", 300 * MIB);
        with_call_limit(Some(200 * MIB), || {
            let refused = admit(&estimate).unwrap_err().to_string();
            assert!(
                refused.contains("a test needs about 300 MiB")
                    && refused.contains("200 MiB")
                    && refused.contains("set for this run"),
                "{refused}"
            );
            with_call_limit(Some(400 * MIB), || admit(&estimate).unwrap());
            assert!(admit(&estimate).is_err(), "the outer limit is restored");
        });
    }

    #[test]
    fn the_default_is_a_share_of_physical_memory() {
        let budget = with_call_limit(None, current);
        if let (Some(physical), Origin::Default { physical_bytes }) =
            (physical_memory_bytes(), budget.origin)
        {
            assert_eq!(physical, physical_bytes);
            assert_eq!(budget.bytes, physical / 100 * DEFAULT_SHARE_PERCENT);
            assert!(budget.describe().contains("75 %"), "{}", budget.describe());
        }
    }

    #[test]
    fn byte_arithmetic_saturates() {
        assert_eq!(bytes(10, 2.5), 25);
        assert_eq!(bytes(usize::MAX, 1e10), u64::MAX);
        assert_eq!(Estimate::new("x", u64::MAX - 1).plus(10).bytes, u64::MAX);
    }
}
