//! A counting global allocator, shared by the allocation tests of `ipc-types`,
//! `controller-proc` and `plant-proc` ("nothing allocates inside a step"). A test binary
//! installs it and counts what one closure allocates on the calling thread:
//!
//! ```text
//! #[global_allocator]
//! static GLOBAL: alloc_count::Counting = alloc_count::Counting;
//!
//! let (report, allocations) = alloc_count::counted(|| lockstep.run(&mut ports));
//! ```
//!
//! Only the calling thread is counted, so peers run in threads of their own and the figure
//! is the code under test's.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The system allocator, counting allocations (`alloc`, `alloc_zeroed`, `realloc`) on a
/// thread while [`counted`] runs there.
pub struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: allocations during thread teardown must not panic.
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            ALLOCATIONS.with(|n| n.set(n.get() + 1));
        }
    });
}

// SAFETY: every call is forwarded to the system allocator unchanged; counting touches only
// const-initialised thread-locals without destructors (no allocation, no reentry).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// What `f` returns and how many allocations it made on this thread. Counts only when the
/// test binary installed [`Counting`] as its global allocator (0 otherwise).
pub fn counted<R>(f: impl FnOnce() -> R) -> (R, u64) {
    ALLOCATIONS.with(|n| n.set(0));
    COUNTING.with(|on| on.set(true));
    let r = f();
    COUNTING.with(|on| on.set(false));
    (r, ALLOCATIONS.with(Cell::get))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[global_allocator]
    static GLOBAL: Counting = Counting;

    /// The counter sees an allocation, a growth, and nothing when nothing allocates, and
    /// does not count another thread's.
    #[test]
    fn counts_this_threads_allocations_only() {
        let (_, none) = counted(|| 1 + 1);
        let (v, one) = counted(|| std::hint::black_box(Vec::<u64>::with_capacity(8)));
        let (_, two) = counted(|| {
            let mut w = std::hint::black_box(Vec::<u64>::with_capacity(1));
            w.extend([1, 2, 3]);
            w
        });
        let (_, other) = counted(|| {
            std::thread::scope(|s| {
                s.spawn(|| std::hint::black_box(vec![0u8; 64]));
            })
        });
        drop(v);
        assert_eq!((none, one, two), (0, 1, 2));
        // Spawning allocates on this thread; the spawned thread's vec! is not counted.
        let (_, spawn_only) = counted(|| {
            std::thread::scope(|s| {
                s.spawn(|| ());
            })
        });
        assert_eq!(other, spawn_only);
    }
}
