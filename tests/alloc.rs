//! The control cycle allocates nothing: core, decoupled plant, sensors and
//! the lockstep glue, counted by a global allocator.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_six_axis_cycle_allocates_nothing() {
    let mut ls = common::six_axis_force_task();
    // switch-overs happen outside the cycle, but must not allocate either
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for k in 0..2000 {
        let out = ls.cycle().expect("cycle");
        assert!(out.fault.is_none());
        let _ = ls.record();
        if k == 1000 {
            ls.core.switch(2, &common::force_spec(4.0)).expect("switch");
        }
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(
        after - before,
        0,
        "{} allocations in 2000 cycles",
        after - before
    );
    // and the loop did something
    let f = ls.task_measurement();
    assert!((f[0] - 1.0).abs() < 0.05, "{f:?}");
}
