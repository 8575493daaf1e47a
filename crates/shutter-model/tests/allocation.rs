//! Stepping allocates nothing: once a simulation is built, advancing it through a whole stroke in
//! communication steps, as the FMU does, makes no heap allocation with any of the solvers. A
//! counting global allocator (per thread, so other tests' threads do not count) holds them to it.

use shutter_model::rotor::drive::{Segment, SpeedProfile};
use shutter_model::rotor::parameters::SolverMethod;
use shutter_model::{Parameters, Simulation};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded to the system allocator unchanged; only a counter is bumped.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(|n| n.get())
}

#[test]
fn stepping_a_stroke_allocates_nothing_with_any_solver() {
    for (method, tolerance, max_step) in
        [(SolverMethod::Adaptive, 1e-9, 1e-3), (SolverMethod::Rosenbrock, 1e-7, 0.1), (SolverMethod::Rk4, 1e-9, 1e-4)]
    {
        let mut p = Parameters::default();
        p.solver.method = method;
        p.solver.tolerance = tolerance;
        p.solver.max_step = max_step;
        let trapezoid = SpeedProfile::trapezoid(&p.drive);
        let line = |t: f64| {
            let (speed_rad_s, slope_rad_s2) = trapezoid.nominal(t);
            SpeedProfile::External { segment: Segment { start_s: t, end_s: f64::INFINITY, speed_rad_s, slope_rad_s2 } }
        };
        let mut sim = Simulation::new(&p, line(0.0)).unwrap();
        let before = allocations();
        let mut checksum = 0.0;
        for k in 0..2420 {
            let t = k as f64 * 1e-3;
            sim.set_profile(line(t));
            sim.advance_to(t + 1e-3).unwrap();
            checksum += sim.outputs().force_n[1];
        }
        let made = allocations() - before;
        assert!(checksum.is_finite() && sim.stats().steps >= 2420);
        assert_eq!(made, 0, "{method:?}: {made} allocations while stepping");
        // The counter counts: building a simulation allocates (its ball tables).
        let before = allocations();
        drop(std::hint::black_box(Simulation::new(&p, line(0.0)).unwrap()));
        assert!(allocations() > before, "the counting allocator sees allocations");
    }
}
