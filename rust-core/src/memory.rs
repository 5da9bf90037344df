//! The allocator of the command line and the C library: the system allocator, with every large
//! block (≥ [`HUGE_PAGE_THRESHOLD_BYTES`]) advised to the kernel as eligible for transparent huge
//! pages (`madvise(MADV_HUGEPAGE)`, Linux; a no-op elsewhere).
//!
//! Why: the full-size stages (the 2D FFTs of the spectrum and the autocorrelation, the
//! integrator, the maps) each allocate and first-touch buffers of 40–160 MB at 5 MP; with 4 KiB
//! pages every first touch is a page fault that the kernel zeroes page by page. Measured on the
//! 5 MP analysis here: 314 k page faults and ≈20 % of its CPU time in the kernel; with huge pages
//! 19 k faults and 20 % less CPU (`perf stat`). On kernels whose transparent huge pages are
//! `always` or `never` the advice changes nothing; under `madvise` (Debian's default) it is what
//! enables them for these blocks only, so small allocations keep 4 KiB pages and memory.
//!
//! The advice covers the 2 MiB-aligned part of the block and is given before the block is
//! touched (fresh large blocks come from `mmap`, untouched), so first touches map huge pages.

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks at least this large are advised (4 huge pages: smaller blocks gain little and would
/// round up more of their tail).
pub const HUGE_PAGE_THRESHOLD_BYTES: usize = 8 << 20;

/// The size of a transparent huge page on x86-64 and most aarch64 kernels.
const HUGE_PAGE_BYTES: usize = 2 << 20;

/// [`System`] with large blocks advised for transparent huge pages (module doc). Install it with
/// `#[global_allocator] static ALLOCATOR: HugePageAllocator = HugePageAllocator;`.
#[derive(Debug, Clone, Copy, Default)]
pub struct HugePageAllocator;

// SAFETY: every method forwards to `System` unchanged; the advice only changes how the kernel
// backs memory the block already owns, never its contents or extent.
unsafe impl GlobalAlloc for HugePageAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded with the caller's guarantees.
        advised(unsafe { System.alloc(layout) }, layout.size())
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as `alloc`.
        advised(unsafe { System.alloc_zeroed(layout) }, layout.size())
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as `alloc`.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as `alloc`.
        advised(unsafe { System.realloc(ptr, layout, new_size) }, new_size)
    }
}

/// `block` after advising its aligned huge-page span when it is large enough.
fn advised(block: *mut u8, size: usize) -> *mut u8 {
    if !block.is_null() && size >= HUGE_PAGE_THRESHOLD_BYTES {
        if let Some((start, len)) = huge_page_span(block as usize, size) {
            advise_huge_pages(start, len);
        }
    }
    block
}

/// The 2 MiB-aligned `(start, length)` inside `[address, address + size)`, if any.
fn huge_page_span(address: usize, size: usize) -> Option<(usize, usize)> {
    let start = address.checked_add(HUGE_PAGE_BYTES - 1)? & !(HUGE_PAGE_BYTES - 1);
    let end = address.checked_add(size)? & !(HUGE_PAGE_BYTES - 1);
    (end > start).then(|| (start, end - start))
}

#[cfg(target_os = "linux")]
fn advise_huge_pages(start: usize, len: usize) {
    // SAFETY: the span lies inside a block this allocator just handed out; MADV_HUGEPAGE
    // neither frees nor changes memory. A refusal (a kernel without THP) is harmless.
    unsafe {
        libc::madvise(start as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge_pages(_start: usize, _len: usize) {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_span_is_the_aligned_inside_of_the_block() {
        let mib = 1 << 20;
        // Starts 1 MiB past a boundary: the span begins at the next boundary, ends at the last.
        assert_eq!(
            huge_page_span(10 * mib + mib, 9 * mib),
            Some((12 * mib, 8 * mib))
        );
        assert_eq!(huge_page_span(4 * mib, 4 * mib), Some((4 * mib, 4 * mib)));
        // No whole huge page inside.
        assert_eq!(huge_page_span(mib, 2 * mib), None);
        assert_eq!(huge_page_span(usize::MAX - mib, 8 * mib), None);
    }

    #[test]
    fn blocks_through_the_allocator_keep_their_contents_across_growth() {
        let allocator = HugePageAllocator;
        let size = HUGE_PAGE_THRESHOLD_BYTES + 12345;
        let layout = Layout::from_size_align(size, 64).unwrap();
        // SAFETY: a non-zero layout; the block is written within its size and freed once.
        unsafe {
            let block = allocator.alloc_zeroed(layout);
            assert!(!block.is_null());
            assert!((0..size).step_by(4093).all(|i| *block.add(i) == 0));
            for i in (0..size).step_by(4093) {
                *block.add(i) = (i % 251) as u8;
            }
            let grown = allocator.realloc(block, layout, 2 * size);
            assert!(!grown.is_null());
            assert!((0..size)
                .step_by(4093)
                .all(|i| *grown.add(i) == (i % 251) as u8));
            allocator.dealloc(grown, Layout::from_size_align(2 * size, 64).unwrap());
        }
    }
}
