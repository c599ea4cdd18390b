//! Stepping allocates nothing after setup: a counting global allocator proves it.

#![allow(unsafe_code)] // A counting allocator has to implement the unsafe GlobalAlloc trait.

use std::alloc::{GlobalAlloc, Layout, System as Sys};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { Sys.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { Sys.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { Sys.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

use ode::{erk, problems, Integrator, Options, State};

fn count_steps<S: State<f64>>(y0: S) -> usize {
    let p = problems::aren_problem();
    let f = move |t: f64, y: &S, dy: &mut S| {
        problems::aren_problem_rhs(t, y.as_slice(), dy.as_mut_slice())
    };
    let mut total = 0;
    for tab in erk::ALL.iter().filter(|t| t.is_embedded()) {
        let mut it =
            Integrator::new(tab, f, 0.0, y0.clone(), p.t1, &Options::tol(1e-8, 1e-8)).unwrap();
        let mut out = y0.clone();
        let before = ALLOCS.load(Ordering::SeqCst);
        while !it.finished() {
            it.step().unwrap();
            it.dense(0.5 * (it.t() + it.t_prev()), &mut out);
        }
        total += ALLOCS.load(Ordering::SeqCst) - before;
        assert!(it.stats().accepted > 10);
    }
    total
}

#[test]
fn no_allocation_while_stepping() {
    let y0 = problems::aren_problem().y0;
    assert_eq!(count_steps(y0.clone()), 0, "Vec<f64> state");
    let dv = nalgebra::DVector::from_vec(y0.clone());
    assert_eq!(count_steps(dv), 0, "nalgebra DVector state");
    let sv = nalgebra::SVector::<f64, 4>::from_row_slice(&y0);
    assert_eq!(count_steps(sv), 0, "nalgebra SVector state");
    let fc = faer::Col::<f64>::from_fn(4, |i| y0[i]);
    assert_eq!(count_steps(fc), 0, "faer Col state");
}
