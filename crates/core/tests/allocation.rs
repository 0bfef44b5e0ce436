//! The step loop allocates nothing: the number of heap allocations of an integration does
//! not depend on how many steps it takes. Only the measuring thread's allocations count (the
//! test harness allocates on its own threads at any time).
//!
//! The counting allocator is the one unsafe code of the workspace: wrapping the system
//! allocator takes an `unsafe impl`, and this test is where it pays for itself.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nalgebra::Vector3;
use springsat::model::Relative;
use springsat::ode::{Adams, AdaptiveOptions, Dopri5, Event, Integrator, Output, Rk4, Stormer};
use springsat::{Params, State};

struct Counting;

thread_local! {
    // Const-initialised, so that reading them never allocates inside the allocator.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn note_allocation() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations made by `run` on this thread.
fn allocations(run: impl FnOnce()) -> usize {
    ALLOCATIONS.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    run();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn integrations_allocate_the_same_however_many_steps_they_take() {
    let params = Params::default();
    let model = Relative::new(params);
    let r = 7.0e6;
    let speed = (params.gm / r).sqrt();
    let state = State {
        r1: Vector3::new(r + 1.0, 0.0, 0.0),
        r2: Vector3::new(r - 1.0, 0.0, 0.0),
        v1: Vector3::new(0.0, speed, 0.001),
        v2: Vector3::new(0.0, speed, 0.0),
    };
    let y0 = springsat::model::RelativeState::from_state(&params, &state).to_flat();
    let run = |t_end: f64, rtol: f64| {
        let output = Output::Times(vec![t_end]);
        // An event that never fires: its function is evaluated on every step.
        let events = [Event::new("never", |_, y: &[f64; 12]| y[0] + 1e9)];
        let dopri = Dopri5::new(AdaptiveOptions::with_tolerances(rtol, 1e-3));
        let adaptive = allocations(|| {
            let s = dopri
                .solve(&model, (0.0, t_end), y0, &output, &events)
                .unwrap();
            assert!(s.status.is_success());
        });
        let fixed = allocations(|| {
            let s = Rk4::new(1.0)
                .solve(&model, (0.0, t_end), y0, &output, &events)
                .unwrap();
            assert!(s.status.is_success());
        });
        // The multistep methods (coefficients computed before, outside the count).
        let multistep = [
            allocations(|| {
                let s = Adams::new(1.0, 10)
                    .solve(&model, (0.0, t_end), y0, &output, &events)
                    .unwrap();
                assert!(s.status.is_success());
            }),
            allocations(|| {
                let s = Stormer::new(1.0, 10)
                    .solve(&model, (0.0, t_end), y0, &output, &events)
                    .unwrap();
                assert!(s.status.is_success());
            }),
        ];
        (adaptive, fixed, multistep)
    };
    // Once, so that the coefficient tables (computed on first use) exist before counting.
    run(10.0, 1e-8);
    let short = run(100.0, 1e-8);
    let long = run(20_000.0, 1e-10);
    assert_eq!(
        short, long,
        "allocations (Dopri5, Rk4, [Adams, Stormer]): short run {short:?}, long run {long:?}"
    );
}
