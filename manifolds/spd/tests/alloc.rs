//! The per-point operations of SPD(n ≤ 4) do not allocate.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use rand::SeedableRng;
use rand::rngs::StdRng;
use riepbd_manifold_core::{Batch, BatchMut, Manifold, ManifoldExt};
use riepbd_spd::Spd;

/// Counts the allocations of the current thread (tests run on several).
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards every call to the system allocator unchanged; the counter is
// a const-initialised thread-local without destructor, safe to touch here.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's contract is passed on as is.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn small_matrices_never_touch_the_heap() {
    for n in 1..=4 {
        let m = Spd::new(n).unwrap();
        let (a, d) = (n * n, m.dim());
        let mut rng = StdRng::seed_from_u64(n as u64);
        let x = m.sample_point(&mut rng).unwrap();
        let y = m.sample_point(&mut rng).unwrap();
        let v = m.sample_tangent(&x, &mut rng).unwrap();
        let ys: Vec<f64> = (0..5)
            .flat_map(|_| m.sample_point(&mut rng).unwrap())
            .collect();
        let vs: Vec<f64> = (0..5)
            .flat_map(|_| m.sample_tangent(&x, &mut rng).unwrap())
            .collect();
        let (mut point, mut tangent, mut gamma) = (vec![0.0; a], vec![0.0; d], vec![0.0; d * d]);
        let (mut points, mut tangents) = (vec![0.0; 5 * a], vec![0.0; 5 * d]);
        let count = allocations(|| {
            m.check(&x).unwrap();
            m.exp_into(&x, &v, &mut point).unwrap();
            m.log_into(&x, &y, &mut tangent).unwrap();
            m.dist(&x, &y).unwrap();
            m.transport_into(&x, &y, &v, &mut tangent).unwrap();
            m.transport_matrix_into(&x, &y, &mut gamma).unwrap();
            m.project(&x, &mut point).unwrap();
            let base = Batch::broadcast(&x, 5).unwrap();
            let yb = Batch::new(&ys, a).unwrap();
            let vb = Batch::new(&vs, d).unwrap();
            m.log_batch(base, yb, BatchMut::new(&mut tangents, d).unwrap())
                .unwrap();
            m.exp_batch(base, vb, BatchMut::new(&mut points, a).unwrap())
                .unwrap();
            m.transport_batch(base, yb, vb, BatchMut::new(&mut tangents, d).unwrap())
                .unwrap();
            let xs = Batch::new(&ys, a).unwrap();
            m.log_batch(xs, yb, BatchMut::new(&mut tangents, d).unwrap())
                .unwrap();
        });
        assert_eq!(count, 0, "SPD({n}) allocated {count} times");
    }
    // Beyond n = 4 the scratch goes to the heap, and that is allowed.
    let m = Spd::new(5).unwrap();
    let x = m.origin();
    assert!(allocations(|| m.check(&x).unwrap()) > 0);
}
