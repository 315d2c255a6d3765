//! The stepping loop (fmi2SetReal, fmi2DoStep, fmi2GetReal) does not touch
//! the heap: a counting global allocator sees no allocation across 10,000
//! communication steps, for each solver.
//!
//! Only allocations made on the measuring thread are counted: libtest's
//! main thread allocates now and then (its first blocking receive on the
//! results channel, for one), and on a loaded machine that can fall inside
//! the measured loop. The FMU runs on the caller's thread and starts none,
//! so everything it allocates is counted. This binary also holds a single
//! #[test], so no other test runs meanwhile.

mod common2;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use common2::*;
use fmi2Status::*;

/// Counts allocations (alloc, alloc_zeroed, realloc) on threads that
/// switched counting on; deallocations are free.
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // const-initialized, no destructor: reading it never allocates.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    // try_with: during thread teardown the key may be gone; not counted then.
    if COUNTED.try_with(Cell::get).unwrap_or(false) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: every method forwards to `System` with the same arguments, so
// `System`'s guarantees hold; the counter has no effect on the memory.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's contract for GlobalAlloc::alloc, passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: as for alloc.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` (every allocation goes
        // through this wrapper) with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: as for dealloc; `new_size` is the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.load(Ordering::SeqCst)
}

const STEPS: usize = 10_000;
const WARM_UP: usize = 10;

/// Runs the pulse experiment through the raw C calls (no helper that
/// allocates), returning the allocation counts after the warm-up and at the
/// end, and the final x and theta.
fn run(solver: &str) -> (usize, usize, [f64; 2]) {
    let fmu = pendulum(&format!("no_alloc_{solver}"));
    fmu.set_solver(solver);
    fmu.init();
    let f_vr = [vr("F")];
    let out_vr = [vr("x"), vr("theta")];
    let mut out = [0.0f64; 2];
    let mut after_warm_up = 0;
    for k in 0..STEPS {
        if k == WARM_UP {
            after_warm_up = allocations();
        }
        let t = k as f64 * H;
        let f = [if k == 0 { PULSE } else { 0.0 }];
        // SAFETY: `f_vr`, `f`, `out_vr` and `out` hold the counts passed;
        // `fmu.c` is a live instance.
        let (s1, s2, s3) = unsafe {
            (
                api::fmi2SetReal(fmu.c, f_vr.as_ptr(), 1, f.as_ptr()),
                api::fmi2DoStep(fmu.c, t, H, fmi2False),
                api::fmi2GetReal(fmu.c, out_vr.as_ptr(), 2, out.as_mut_ptr()),
            )
        };
        // Comparing statuses allocates nothing; the panic path only runs on failure.
        if s1 != fmi2OK || s2 != fmi2OK || s3 != fmi2OK {
            panic!("step {k}: SetReal {s1:?}, DoStep {s2:?}, GetReal {s3:?}");
        }
    }
    let at_end = allocations();
    assert!(
        fmu.errors().is_empty(),
        "unexpected errors: {:?}",
        fmu.errors()
    );
    (after_warm_up, at_end, out)
}

#[test]
fn stepping_does_not_allocate_with_any_solver() {
    COUNTED.set(true);
    for solver in ["DormandPrince45", "RK4", "DOP853", "Automatic"] {
        let (before, after, [x, theta]) = run(solver);
        // The run did happen: after the pulse the cart has moved and the
        // pendulum has fallen (model.md: x grows, the pendulum revolves).
        assert!(x > 1.0 && x.is_finite(), "{solver}: x = {x}");
        assert!(theta.is_finite() && (theta - std::f64::consts::PI).abs() > 1.0);
        assert_eq!(
            after,
            before,
            "{solver}: {} allocations in steps {WARM_UP}..{STEPS}",
            after - before
        );
    }
    // The counter does count: an allocation here is seen.
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 64]);
    assert!(allocations() > before, "{}", v.len());
}
