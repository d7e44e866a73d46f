//! `Transient::step` allocates nothing, on the dense and on the sparse path (a counting global
//! allocator; the counter is per thread so the test harness's own threads do not interfere).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use sdmg_grid::{SolverChoice, Transient};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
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

fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

#[test]
fn step_allocates_nothing() {
    let cases = [
        (
            "1 bus, 9 terminals",
            common::single_bus_9_terminals(),
            SolverChoice::Auto,
        ),
        // Every 4th bus has C = 0 and terminals sit on some of them: the algebraic subsystem
        // is solved every step too.
        (
            "10 buses, dense",
            common::meshed(10, 4, 3),
            SolverChoice::Auto,
        ),
        (
            "40 buses, sparse",
            common::meshed(40, 4, 4),
            SolverChoice::Sparse,
        ),
        (
            "200 buses, sparse",
            common::meshed(200, 4, 5),
            SolverChoice::Auto,
        ),
    ];
    for (name, net, choice) in cases {
        let mut sim = Transient::with_solver(&net, 1e-4, choice).unwrap();
        sim.set_uniform_voltage(380.0).unwrap();
        let u = common::injections_for(&net, 1.0);
        sim.step(&u).unwrap();
        let before = allocations();
        for _ in 0..1000 {
            sim.step(&u).unwrap();
        }
        let n = allocations() - before;
        assert_eq!(n, 0, "{name}: {n} allocations in 1000 steps");
        // A load change refactorizes (allocating is fine there), then steps are free again.
        let before = allocations();
        sim.set_load_resistance(0, 7.0).unwrap();
        assert!(allocations() > before, "the counter counts");
        let before = allocations();
        for _ in 0..100 {
            sim.step(&u).unwrap();
        }
        assert_eq!(allocations() - before, 0, "{name} after a load change");
    }
}
