//! The estimator's sample path allocates nothing: a counting global allocator sees no
//! allocation on this thread through 10⁶ gyro propagations and 5·10⁵ tracker updates, half of
//! them late (re-flying the kept intervals), with the ring of kept intervals wrapping.

use lyra_controller::mekf::{Estimate, GyroNoise, Mekf};
use lyra_controller::Attitude;
use nalgebra::{Matrix3, Vector3};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every call is passed to the system allocator unchanged; the count is a thread-local
// cell with no destructor, which an allocator may touch.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, size) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

#[test]
fn a_million_estimator_steps_allocate_nothing() {
    let noise = GyroNoise {
        arw: 1.5e-6,
        rrw: 1.6e-9,
    };
    let start = Estimate {
        t: 0.0,
        attitude: Attitude::identity(),
        bias: Vector3::zeros(),
        covariance: Mekf::<8>::diagonal_covariance(1e-2, 1e-5),
    };
    let mut filter = Mekf::<8>::new(noise, start).unwrap();
    let r = Matrix3::identity() * 1e-9;
    let w = Vector3::new(0.01, -0.02, 0.005);
    let before = allocations();
    let mut truth = Attitude::identity();
    let mut updates = 0;
    for k in 1..=1_000_000u32 {
        let t = f64::from(k) * 0.1;
        truth = truth.compose(&Attitude::from_rotation_vector(&(w * 0.1)));
        filter.propagate(t, &w).unwrap();
        if k % 2 == 0 {
            // Alternately on time and 0.15 s late.
            let late = k % 4 == 0;
            let epoch = if late { t - 0.15 } else { t };
            let seen = if late {
                truth.compose(&Attitude::from_rotation_vector(&(w * -0.15)))
            } else {
                truth
            };
            filter.update(&seen, epoch, &r).unwrap();
            updates += 1;
        }
    }
    let during = allocations() - before;
    assert_eq!(during, 0, "{during} allocations in the loop");
    assert_eq!(updates, 500_000);
    // The filter flew the truth: the gyro is exact here and the bias estimate stays near zero.
    assert!(filter.estimate().attitude.relative_to(&truth).angle() < 1e-6);
    // The counter counts: a Vec allocates once.
    let v: Vec<u8> = Vec::with_capacity(8);
    assert_eq!(allocations() - before, 1);
    drop(v);
}
