//! The step path must not allocate: counts allocations with a wrapping global allocator.

mod common;

use common::grid::GridDae;
use common::LimitedLag;
use dae_solver::{DaeState, Integrator, NewtonPolicy, Options};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

// One test function so that no other test thread allocates while counting.
#[test]
fn stepping_does_not_allocate() {
    for policy in [NewtonPolicy::Honest, NewtonPolicy::VeryDishonest] {
        let mut p = GridDae::new(40, 4);
        let mut s = p.equilibrium_guess();
        let mut integ = Integrator::new(
            &p,
            Options {
                policy,
                ..Options::default()
            },
        )
        .unwrap();
        integ.reinitialize(&p, &mut s).unwrap();
        p.balance_pm(&s);
        GridDae::kick(&mut s, 0.01);
        integ.reinitialize(&p, &mut s).unwrap();
        integ.advance_to(&p, &mut s, 0.05, 1.0 / 120.0).unwrap();
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        integ.invalidate_jacobian();
        integ.advance_to(&p, &mut s, 1.0, 1.0 / 120.0).unwrap();
        integ.reinitialize(&p, &mut s).unwrap();
        integ.advance_to(&p, &mut s, 1.2, 1.0 / 120.0).unwrap();
        let after = ALLOCATIONS.load(Ordering::Relaxed);
        assert_eq!(
            after - before,
            0,
            "{policy:?}: allocations on the step path"
        );
    }
    // Limiter engagement and release do not allocate either.
    let mut p = LimitedLag::new(0.5, 2.0, 0.0, 1.0);
    let mut s = DaeState::new(0.0, vec![0.0], vec![0.0]);
    let start = ALLOCATIONS.load(Ordering::Relaxed);
    let mut integ = Integrator::new(&p, Options::default()).unwrap();
    assert!(
        ALLOCATIONS.load(Ordering::Relaxed) > start,
        "the counter counts"
    );
    integ.reinitialize(&p, &mut s).unwrap();
    integ.step(&p, &mut s, 1e-3).unwrap();
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    integ.advance_to(&p, &mut s, 1.0, 1e-3).unwrap();
    p.u0 = 0.5;
    integ.reinitialize(&p, &mut s).unwrap();
    integ.advance_to(&p, &mut s, 1.5, 1e-3).unwrap();
    assert_eq!(
        ALLOCATIONS.load(Ordering::Relaxed) - before,
        0,
        "limiter path allocates"
    );
    assert!(s.x[0] < 1.0);
}
