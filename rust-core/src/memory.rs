//! The allocator of the command line and the C library: the system allocator for small blocks;
//! every large block (≥ [`HUGE_PAGE_THRESHOLD_BYTES`]) mapped directly, 2 MiB-aligned, and
//! advised to the kernel as eligible for transparent huge pages (`madvise(MADV_HUGEPAGE)`,
//! Linux; elsewhere the system allocator for every block).
//!
//! Why: the full-size stages (the solve's maps, the 2D FFTs of the spectrum and the
//! autocorrelation, the integrator) each allocate and first-touch buffers of 1–160 MB; with
//! 4 KiB pages every first touch is a page fault, and in a virtual machine each costs ≈ 2–3 µs
//! besides the zeroing. Measured on the 5 MP analysis here: 314 k page faults and ≈20 % of its
//! CPU time in the kernel; with huge pages 19 k faults and 20 % less CPU (`perf stat`). Mapping
//! large blocks directly, instead of through glibc, also keeps their cost the same in every
//! process: glibc raises its mmap threshold after large frees and then serves such blocks from
//! its heap, where `calloc` zeroes them serially on the calling thread — the 640×480 solve took
//! 9–10 ms instead of 5.5–6 ms after a rendering had freed large buffers in the same process.
//!
//! A mapped block's length is its size rounded up to 2 MiB; growing remaps it (`mremap`,
//! contents kept). Fresh mappings are zero, so zeroed allocation costs nothing until first
//! touch, which then happens on whichever thread writes the block. Freed blocks are kept mapped,
//! up to [`FREED_LIMIT_BYTES`] in all, for the next unzeroed allocation of about their length:
//! the kernel zeroes every fresh huge page on first touch, which was 6–11 % of the CPU time of
//! the 640×480 sample's run (`perf`), where one stage's buffers are freed just before the next
//! stage asks for the same sizes. Zeroed allocations always get fresh pages.
//!
//! **Kept blocks never raise the peak.** The bytes of live mapped blocks are counted
//! ([`live_mapped_bytes`]), with the most they have been ([`peak_mapped_bytes`]). Before a fresh
//! mapping, kept blocks are unmapped until the live blocks, the new one and the kept ones
//! together are no more than that peak (or than the live bytes with the new block, when those
//! set a new peak): so the resident memory of large blocks is never more than the most the
//! program has had in use at once, which is what its memory estimates count
//! ([`crate::budget`]).

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks at least this large are mapped directly on huge pages.
pub const HUGE_PAGE_THRESHOLD_BYTES: usize = 1 << 20;

/// The size of a transparent huge page on x86-64 and most aarch64 kernels.
const HUGE_PAGE_BYTES: usize = 2 << 20;

/// The most bytes of freed blocks kept mapped for reuse; a block that does not fit is unmapped.
pub const FREED_LIMIT_BYTES: usize = 64 << 20;

/// The most freed blocks kept.
const FREED_SLOTS: usize = 16;

/// Freed mapped blocks kept for reuse: (address, mapped length), length 0 for an empty slot.
#[cfg(target_os = "linux")]
static FREED: std::sync::Mutex<FreedBlocks> = std::sync::Mutex::new(FreedBlocks {
    blocks: [(0, 0); FREED_SLOTS],
    bytes: 0,
});

#[cfg(target_os = "linux")]
struct FreedBlocks {
    blocks: [(usize, usize); FREED_SLOTS],
    bytes: usize,
}

/// Bytes of live mapped blocks (their mapped lengths).
static LIVE: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// The most [`LIVE`] has been.
static PEAK: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Bytes of the live large blocks mapped by [`HugePageAllocator`] (0 where it maps none).
pub fn live_mapped_bytes() -> usize {
    LIVE.load(std::sync::atomic::Ordering::Relaxed)
}

/// The most [`live_mapped_bytes`] has been since the process started.
pub fn peak_mapped_bytes() -> usize {
    PEAK.load(std::sync::atomic::Ordering::Relaxed)
}

#[cfg(target_os = "linux")]
fn count_mapped(len: usize) {
    use std::sync::atomic::Ordering;
    let live = LIVE.fetch_add(len, Ordering::Relaxed) + len;
    PEAK.fetch_max(live, Ordering::Relaxed);
}

#[cfg(target_os = "linux")]
fn count_unmapped(len: usize) {
    LIVE.fetch_sub(len, std::sync::atomic::Ordering::Relaxed);
}

#[cfg(target_os = "linux")]
impl FreedBlocks {
    /// Unmaps kept blocks, largest first, until the live blocks, `len` more bytes and the kept
    /// ones together are no more than the peak of live bytes (module doc).
    fn make_room(&mut self, len: usize) {
        use std::sync::atomic::Ordering;
        let live = LIVE.load(Ordering::Relaxed) + len;
        let allowed = PEAK.load(Ordering::Relaxed).max(live) - live;
        while self.bytes > allowed {
            let Some(slot) = (0..FREED_SLOTS)
                .filter(|&i| self.blocks[i].1 > 0)
                .max_by_key(|&i| self.blocks[i].1)
            else {
                break;
            };
            let (address, kept) = std::mem::take(&mut self.blocks[slot]);
            self.bytes -= kept;
            // SAFETY: a kept block, which nothing references.
            unsafe {
                libc::munmap(address as *mut libc::c_void, kept);
            }
        }
    }

    /// Takes the shortest kept block of `len..=2 · len` bytes: (address, its length).
    fn take(&mut self, len: usize) -> Option<(usize, usize)> {
        let slot = (0..FREED_SLOTS)
            .filter(|&i| (len..=2 * len).contains(&self.blocks[i].1))
            .min_by_key(|&i| self.blocks[i].1)?;
        let block = std::mem::take(&mut self.blocks[slot]);
        self.bytes -= block.1;
        Some(block)
    }

    /// Keeps a freed block if it fits the limit and a slot; false when the caller must unmap it.
    fn keep(&mut self, address: usize, len: usize) -> bool {
        let Some(slot) = self.blocks.iter_mut().find(|block| block.1 == 0) else {
            return false;
        };
        if self.bytes + len > FREED_LIMIT_BYTES {
            return false;
        }
        *slot = (address, len);
        self.bytes += len;
        true
    }
}

/// The kept blocks, whatever a panicking holder left (the allocator itself never panics).
#[cfg(target_os = "linux")]
fn freed_blocks() -> std::sync::MutexGuard<'static, FreedBlocks> {
    FREED
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// [`System`] with large blocks mapped on transparent huge pages (module doc). Install it with
/// `#[global_allocator] static ALLOCATOR: HugePageAllocator = HugePageAllocator;`.
#[derive(Debug, Clone, Copy, Default)]
pub struct HugePageAllocator;

/// Whether a block of `size` bytes aligned to `align` is mapped directly (alignments above a
/// huge page, never asked for in practice, stay with the system allocator).
fn is_mapped(size: usize, align: usize) -> bool {
    cfg!(target_os = "linux") && size >= HUGE_PAGE_THRESHOLD_BYTES && align <= HUGE_PAGE_BYTES
}

/// The mapped length of a block of `size` bytes.
fn mapped_len(size: usize) -> usize {
    size.div_ceil(HUGE_PAGE_BYTES) * HUGE_PAGE_BYTES
}

// SAFETY: small blocks are the system allocator's. Large blocks are fresh anonymous mappings of
// at least their size, aligned to 2 MiB (≥ any alignment routed here), private to the block
// until unmapped by `dealloc` or moved by `realloc`, which keeps their contents.
unsafe impl GlobalAlloc for HugePageAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if is_mapped(layout.size(), layout.align()) {
            return reuse_or_map(layout.size());
        }
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if is_mapped(layout.size(), layout.align()) {
            // Fresh anonymous mappings read as zero.
            return map(layout.size());
        }
        // SAFETY: as `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if is_mapped(layout.size(), layout.align()) {
            // SAFETY: `ptr` is a mapped block of this size (the caller's layout).
            return unsafe { free(ptr, layout.size()) };
        }
        // SAFETY: as `alloc`.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let align = layout.align();
        match (is_mapped(layout.size(), align), is_mapped(new_size, align)) {
            // SAFETY: as `alloc`.
            (false, false) => unsafe { System.realloc(ptr, layout, new_size) },
            // SAFETY: `ptr` is a mapped block of `layout.size()` bytes.
            (true, true) => unsafe { remap(ptr, layout.size(), new_size, align) },
            (old_mapped, _) => {
                // Across the threshold: a new block of the other kind, the common prefix copied.
                // SAFETY: `new_size` is non-zero (the caller's guarantee) with the same align.
                let new_layout = unsafe { Layout::from_size_align_unchecked(new_size, align) };
                // SAFETY: as `alloc`.
                let block = unsafe { self.alloc(new_layout) };
                if !block.is_null() {
                    // SAFETY: both blocks hold at least the copied length; they are distinct.
                    unsafe {
                        std::ptr::copy_nonoverlapping(ptr, block, layout.size().min(new_size));
                        if old_mapped {
                            free(ptr, layout.size());
                        } else {
                            System.dealloc(ptr, layout);
                        }
                    }
                }
                block
            }
        }
    }
}

/// A fresh, zero, 2 MiB-aligned anonymous mapping of `mapped_len(size)` bytes advised for huge
/// pages, or null.
#[cfg(target_os = "linux")]
fn map(size: usize) -> *mut u8 {
    let len = mapped_len(size);
    freed_blocks().make_room(len);
    let block = map_fresh(len);
    if !block.is_null() {
        count_mapped(len);
    }
    block
}

/// A fresh mapping of `len` (a multiple of 2 MiB) bytes, 2 MiB-aligned, or null.
#[cfg(target_os = "linux")]
fn map_fresh(len: usize) -> *mut u8 {
    // Over-map by one huge page, then trim to the aligned span.
    let Some(span) = len.checked_add(HUGE_PAGE_BYTES) else {
        return std::ptr::null_mut();
    };
    // SAFETY: an anonymous private mapping chosen by the kernel; the trims unmap only the parts
    // of it outside the aligned span, which nothing references.
    unsafe {
        let raw = libc::mmap(
            std::ptr::null_mut(),
            span,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
            -1,
            0,
        );
        if raw == libc::MAP_FAILED {
            return std::ptr::null_mut();
        }
        let start = raw as usize;
        let aligned = start.next_multiple_of(HUGE_PAGE_BYTES);
        if aligned > start {
            libc::munmap(raw, aligned - start);
        }
        let tail = start + span - (aligned + len);
        if tail > 0 {
            libc::munmap((aligned + len) as *mut libc::c_void, tail);
        }
        // A refusal (a kernel without THP) is harmless: the block keeps 4 KiB pages.
        libc::madvise(aligned as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
        aligned as *mut u8
    }
}

/// A kept freed block of about `size`'s length, trimmed to it, or else a fresh mapping.
#[cfg(target_os = "linux")]
fn reuse_or_map(size: usize) -> *mut u8 {
    let len = mapped_len(size);
    let Some((address, kept)) = freed_blocks().take(len) else {
        return map(size);
    };
    count_mapped(len);
    if kept > len {
        // SAFETY: the tail past `len` belongs to the taken block, which nothing else references.
        unsafe {
            libc::munmap((address + len) as *mut libc::c_void, kept - len);
        }
    }
    address as *mut u8
}

/// Keeps a freed block for reuse or unmaps it.
#[cfg(target_os = "linux")]
unsafe fn free(ptr: *mut u8, size: usize) {
    count_unmapped(mapped_len(size));
    if !freed_blocks().keep(ptr as usize, mapped_len(size)) {
        // SAFETY: the caller's block, which it no longer uses.
        unsafe { unmap(ptr, size) }
    }
}

/// Unmaps a block `map` or `remap` returned for `size` bytes.
#[cfg(target_os = "linux")]
unsafe fn unmap(ptr: *mut u8, size: usize) {
    // SAFETY: the caller's block spans `mapped_len(size)` bytes from `ptr`.
    unsafe {
        libc::munmap(ptr as *mut libc::c_void, mapped_len(size));
    }
}

/// The mapped block `ptr` of `size` bytes resized to `new_size`, contents kept, or null (the
/// old block then stays valid).
#[cfg(target_os = "linux")]
unsafe fn remap(ptr: *mut u8, size: usize, new_size: usize, align: usize) -> *mut u8 {
    let (old_len, new_len) = (mapped_len(size), mapped_len(new_size));
    if old_len == new_len {
        return ptr;
    }
    if align > 4096 {
        // A moved mapping is only page-aligned: copy into a fresh aligned block instead.
        let block = map(new_size);
        if !block.is_null() {
            // SAFETY: both blocks hold the copied length; the old one is then unmapped.
            unsafe {
                std::ptr::copy_nonoverlapping(ptr, block, size.min(new_size));
                free(ptr, size);
            }
        }
        return block;
    }
    if new_len > old_len {
        freed_blocks().make_room(new_len - old_len);
    }
    // SAFETY: `ptr` spans `old_len` mapped bytes; MREMAP_MAYMOVE keeps the contents.
    unsafe {
        let moved = libc::mremap(
            ptr as *mut libc::c_void,
            old_len,
            new_len,
            libc::MREMAP_MAYMOVE,
        );
        if moved == libc::MAP_FAILED {
            return std::ptr::null_mut();
        }
        if new_len > old_len {
            count_mapped(new_len - old_len);
        } else {
            count_unmapped(old_len - new_len);
        }
        libc::madvise(moved, new_len, libc::MADV_HUGEPAGE);
        moved as *mut u8
    }
}

#[cfg(not(target_os = "linux"))]
fn map(_size: usize) -> *mut u8 {
    unreachable!("blocks are mapped on Linux only (is_mapped)")
}

#[cfg(not(target_os = "linux"))]
fn reuse_or_map(_size: usize) -> *mut u8 {
    unreachable!("blocks are mapped on Linux only (is_mapped)")
}

#[cfg(not(target_os = "linux"))]
unsafe fn free(_ptr: *mut u8, _size: usize) {
    unreachable!("blocks are mapped on Linux only (is_mapped)")
}

#[cfg(not(target_os = "linux"))]
unsafe fn remap(_ptr: *mut u8, _size: usize, _new_size: usize, _align: usize) -> *mut u8 {
    unreachable!("blocks are mapped on Linux only (is_mapped)")
}

/// A buffer of `len` elements that parallel workers initialise chunk by chunk, never filled
/// first. `vec![0; len]` asks for fresh zeroed pages, which the kernel clears on first touch
/// (a tenth of the 640×480 solve's CPU time, `perf`) even where [`HugePageAllocator`] holds a
/// freed block of that length that the workers overwrite anyway; `vec![v; len]` fills serially.
pub(crate) struct Unfilled<T> {
    slots: Vec<std::mem::MaybeUninit<T>>,
}

impl<T: Copy> Unfilled<T> {
    pub(crate) fn new(len: usize) -> Self {
        let mut slots = Vec::with_capacity(len);
        // SAFETY: MaybeUninit needs no initialisation.
        unsafe { slots.set_len(len) };
        Unfilled { slots }
    }

    /// The slots, for the workers to pass through [`initialise`].
    pub(crate) fn slots(&mut self) -> &mut [std::mem::MaybeUninit<T>] {
        &mut self.slots
    }

    /// The elements.
    ///
    /// # Safety
    /// Every slot has been written, e.g. through [`initialise`].
    pub(crate) unsafe fn assume_init(self) -> Vec<T> {
        let mut slots = std::mem::ManuallyDrop::new(self.slots);
        let (ptr, len, capacity) = (slots.as_mut_ptr(), slots.len(), slots.capacity());
        // SAFETY: MaybeUninit<T> has T's layout, the allocation is the vector's own, and the
        // caller guarantees every element is initialised.
        unsafe { Vec::from_raw_parts(ptr.cast::<T>(), len, capacity) }
    }
}

/// `slots` with every element set to `value`, as initialised elements.
pub(crate) fn initialise<T: Copy>(slots: &mut [std::mem::MaybeUninit<T>], value: T) -> &mut [T] {
    for slot in slots.iter_mut() {
        slot.write(value);
    }
    // SAFETY: every element was just written, and MaybeUninit<T> has T's layout.
    unsafe { &mut *(slots as *mut [std::mem::MaybeUninit<T>] as *mut [T]) }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Writes a pattern every 4093 bytes of `block[..size]`.
    unsafe fn fill(block: *mut u8, size: usize) {
        for i in (0..size).step_by(4093) {
            // SAFETY: within the block.
            unsafe { *block.add(i) = (i % 251) as u8 };
        }
    }

    /// Whether `block[..size]` holds [`fill`]'s pattern.
    unsafe fn filled(block: *const u8, size: usize) -> bool {
        // SAFETY: within the block.
        (0..size)
            .step_by(4093)
            .all(|i| unsafe { *block.add(i) } == (i % 251) as u8)
    }

    #[test]
    fn blocks_keep_their_contents_across_growth_shrinking_and_the_threshold() {
        let allocator = HugePageAllocator;
        // Small → large → larger (remapped) → small again, and a huge-page-aligned large block.
        let sizes = [
            HUGE_PAGE_THRESHOLD_BYTES / 3,
            HUGE_PAGE_THRESHOLD_BYTES + 12345,
            5 * HUGE_PAGE_BYTES + 7,
            HUGE_PAGE_THRESHOLD_BYTES / 5,
        ];
        for align in [8, 64, 8192] {
            let layout = Layout::from_size_align(sizes[0], align).unwrap();
            // SAFETY: non-zero layouts; each block is used within its size and freed once.
            unsafe {
                let mut block = allocator.alloc_zeroed(layout);
                assert!(!block.is_null());
                assert!((0..sizes[0]).step_by(4093).all(|i| *block.add(i) == 0));
                fill(block, sizes[0]);
                for pair in sizes.windows(2) {
                    let old = Layout::from_size_align(pair[0], align).unwrap();
                    block = allocator.realloc(block, old, pair[1]);
                    assert!(!block.is_null());
                    assert_eq!(block as usize % align, 0, "align {align}");
                    assert!(filled(block, pair[0].min(pair[1])), "{pair:?}");
                    fill(block, pair[1]);
                }
                allocator.dealloc(block, Layout::from_size_align(sizes[3], align).unwrap());
            }
        }
    }

    #[test]
    fn freed_blocks_are_reused_without_overlapping_live_ones_and_never_as_zeroed_blocks() {
        let allocator = HugePageAllocator;
        // Sizes in several 2 MiB classes; each live block holds its own byte.
        let sizes = [
            HUGE_PAGE_THRESHOLD_BYTES,
            HUGE_PAGE_BYTES + 1,
            3 * HUGE_PAGE_BYTES - 5,
            HUGE_PAGE_BYTES,
            5 * HUGE_PAGE_BYTES,
        ];
        let layout = |size| Layout::from_size_align(size, 64).unwrap();
        let holds = |block: *mut u8, size: usize, byte: u8| {
            // SAFETY: within a live block.
            (0..size)
                .step_by(4093)
                .all(|i| unsafe { *block.add(i) } == byte)
        };
        // SAFETY: non-zero layouts; each block is used within its size and freed once.
        unsafe {
            let mut live: Vec<(*mut u8, usize, u8)> = Vec::new();
            for round in 0..6u8 {
                for (i, &size) in sizes.iter().enumerate() {
                    let block = if (round as usize + i).is_multiple_of(3) {
                        let block = allocator.alloc_zeroed(layout(size));
                        assert!(holds(block, size, 0), "a zeroed block of {size} bytes");
                        block
                    } else {
                        allocator.alloc(layout(size))
                    };
                    assert!(!block.is_null());
                    if cfg!(target_os = "linux") {
                        assert_eq!(block as usize % HUGE_PAGE_BYTES, 0);
                    }
                    let byte = round * 16 + i as u8 + 1;
                    std::ptr::write_bytes(block, byte, size);
                    live.push((block, size, byte));
                }
                // Free every other block (dirty), then check the rest kept their bytes.
                let mut index = 0usize;
                live.retain(|&(block, size, _)| {
                    index += 1;
                    let freed = index.is_multiple_of(2);
                    if freed {
                        allocator.dealloc(block, layout(size));
                    }
                    !freed
                });
                for &(block, size, byte) in &live {
                    assert!(holds(block, size, byte), "a live block of {size} bytes");
                }
            }
            for (block, size, _) in live {
                allocator.dealloc(block, layout(size));
            }
        }
    }

    #[test]
    fn large_blocks_are_huge_page_aligned_and_zero() {
        let allocator = HugePageAllocator;
        let layout = Layout::from_size_align(3 * HUGE_PAGE_THRESHOLD_BYTES + 1, 16).unwrap();
        // SAFETY: a non-zero layout; the block is read within its size and freed once.
        unsafe {
            let block = allocator.alloc_zeroed(layout);
            assert!(!block.is_null());
            if cfg!(target_os = "linux") {
                assert_eq!(block as usize % HUGE_PAGE_BYTES, 0);
            }
            assert!((0..layout.size()).step_by(4093).all(|i| *block.add(i) == 0));
            allocator.dealloc(block, layout);
        }
        assert_eq!(mapped_len(1), HUGE_PAGE_BYTES);
        assert_eq!(mapped_len(HUGE_PAGE_BYTES), HUGE_PAGE_BYTES);
        assert_eq!(mapped_len(HUGE_PAGE_BYTES + 1), 2 * HUGE_PAGE_BYTES);
    }
}
