//! The control cycle allocates nothing: core, decoupled plant, sensors and
//! the lockstep glue, counted by a global allocator.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    /// Allocations made by this thread (tests run on threads of their own).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_six_axis_cycle_allocates_nothing() {
    let mut ls = common::six_axis_force_task();
    // switch-overs happen outside the cycle, but must not allocate either
    let before = allocations();
    for k in 0..2000 {
        let out = ls.cycle().expect("cycle");
        assert!(out.fault.is_none());
        let _ = ls.record();
        if k == 1000 {
            ls.core.switch(2, &common::force_spec(4.0)).expect("switch");
        }
    }
    let after = allocations();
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

#[test]
fn the_r2_hybrid_task_holds_its_force_and_allocates_nothing() {
    let mut ls = common::r2_hybrid_task();
    let before = allocations();
    for _ in 0..1500 {
        let out = ls.cycle().expect("cycle");
        assert!(out.fault.is_none(), "{:?}", out.fault);
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "{} allocations in 1500 cycles",
        after - before
    );
    let f = ls.task_measurement();
    assert!((f[2] + 5.0).abs() < 0.05, "{f:?}");
}

#[test]
fn the_gravity_compensation_and_the_tare_allocate_nothing() {
    let mut ls = common::r2_hybrid_task();
    // a declared 2 kg tool the simulated arm does not carry, cancelled by a
    // tare of the opposite wrench: both paths run, the force stays held
    let load = fprog::robot::load::ToolLoad {
        mass: 2.0,
        com: nalgebra::Vector3::new(0.0, 0.0, 0.08),
    };
    let tip = nalgebra::Vector3::new(0.0, 0.0, 0.2);
    let weight = load.wrench_in_sensor(&ls.sensor_rotation(), &tip);
    ls.compensation.load = load;
    ls.compensation.tip = tip;
    ls.compensation.tare = weight.map(|v| -v);
    assert!(ls.compensation.is_active());
    let before = allocations();
    for _ in 0..500 {
        let out = ls.cycle().expect("cycle");
        assert!(out.fault.is_none(), "{:?}", out.fault);
        let _ = ls.record();
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "{} allocations in 500 cycles",
        after - before
    );
    let f = ls.task_measurement();
    assert!((f[2] + 5.0).abs() < 0.05, "{f:?}");
}
