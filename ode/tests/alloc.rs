//! Stepping allocates nothing after setup: a counting global allocator proves it.

#![allow(unsafe_code)] // A counting allocator has to implement the unsafe GlobalAlloc trait.

use std::alloc::{GlobalAlloc, Layout, System as Sys};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Only the test's own thread counts. The harness's main thread allocates while
    /// it sets up and reports; on a loaded machine that landed inside the counted
    /// window (4 allocations in 13 of 60 runs beside two busy loops).
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTED.with(Cell::get) {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        unsafe { Sys.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { Sys.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        unsafe { Sys.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

use ode::{erk, problems, Integrator, Method, Options, State};

/// Allocations made while `step` runs, until it returns false (the callers check that
/// the integration then reached its end, so a failed step cannot pass for a clean one).
fn allocations(mut step: impl FnMut() -> bool) -> usize {
    let before = ALLOCS.load(Ordering::SeqCst);
    while step() {}
    ALLOCS.load(Ordering::SeqCst) - before
}

/// [`allocations`] of stepping `$it` to its end with a dense output into `$out` at the
/// middle of every step (a macro: the integrators' types differ).
macro_rules! stepping_with_dense {
    ($it:ident, $out:ident) => {{
        let n = allocations(|| {
            if $it.finished() {
                return false;
            }
            $it.step().unwrap();
            $it.dense(0.5 * ($it.t() + $it.t_prev()), &mut $out);
            true
        });
        assert!($it.finished());
        n
    }};
}

fn count_steps<S: State<f64>>(y0: S) -> usize {
    let p = problems::aren_problem();
    let f = move |t: f64, y: &S, dy: &mut S| {
        problems::aren_problem_rhs(t, y.as_slice(), dy.as_mut_slice())
    };
    let mut total = 0;
    // The embedded pairs and the multistep engine (its table rescalings and order
    // changes included).
    let methods = erk::ALL
        .iter()
        .filter(|t| t.rk.is_embedded())
        .map(|t| Method::Explicit(t))
        .chain([Method::Adams]);
    for m in methods {
        let mut it = Integrator::new(
            m,
            ode::Problem::from_system(f, 0.0, p.t1, y0.clone()),
            &Options::tol(1e-8, 1e-8),
        )
        .unwrap();
        let mut out = y0.clone();
        total += stepping_with_dense!(it, out);
        assert!(it.stats().accepted > 10);
    }
    total
}

#[test]
fn no_allocation_while_stepping() {
    COUNTED.with(|c| c.set(true));
    let y0 = problems::aren_problem().y0;
    assert_eq!(count_steps(y0.clone()), 0, "Vec<f64> state");
    let dv = nalgebra::DVector::from_vec(y0.clone());
    assert_eq!(count_steps(dv), 0, "nalgebra DVector state");
    let sv = nalgebra::SVector::<f64, 4>::from_row_slice(&y0);
    assert_eq!(count_steps(sv), 0, "nalgebra SVector state");
    let fc = faer::Col::<f64>::from_fn(4, |i| y0[i]);
    assert_eq!(count_steps(fc), 0, "faer Col state");
    // One test function, so that the engines' set-up outside the counted windows is
    // the only other allocation on this thread.
    no_allocation_in_implicit_steps();
}

/// The implicit engines on HIRES (analytic Jacobian) and on VDPOL through finite
/// differences, and the faer dense LU on a 20-unknown chain (above the small-LU size).
fn no_allocation_in_implicit_steps() {
    let chain = |_t: f64, y: &Vec<f64>, dy: &mut Vec<f64>| {
        let n = y.len();
        for i in 0..n {
            let left = if i > 0 { y[i - 1] } else { 1.0 };
            dy[i] = -1e3 * (y[i] - left) - y[i] * y[i];
        }
    };
    for name in [
        "radau5",
        "bdf",
        "ndf",
        "rodas5p",
        "rosenbrock23",
        "sdirk4",
        "tr-bdf2",
        "kvaerno4",
        "backward-euler",
    ] {
        let m = Method::by_name(name).unwrap();
        for (label, allocs) in [
            ("hires", {
                let p = problems::hires_problem();
                let mut it = Integrator::new(
                    m,
                    ode::Problem::from_system(p.full_system(), 0.0, p.t1, p.y0.clone()),
                    &Options::tol(1e-6, 1e-10),
                )
                .unwrap();
                let mut out = p.y0.clone();
                stepping_with_dense!(it, out)
            }),
            ("vdpol (finite differences)", {
                let p = problems::vdpol_problem();
                let mut it = Integrator::new(
                    m,
                    ode::Problem::from_system(p.system(), 0.0, 0.5, p.y0.clone()),
                    &Options::tol(1e-5, 1e-5),
                )
                .unwrap();
                let n = allocations(|| !it.finished() && it.step().is_ok());
                assert!(it.finished(), "stopped at t = {}", it.t());
                n
            }),
            ("chain n = 20 (faer LU)", {
                let mut it = Integrator::new(
                    m,
                    ode::Problem::from_system(chain, 0.0, 1.0, vec![0.0; 20]),
                    &Options::tol(1e-5, 1e-8),
                )
                .unwrap();
                let n = allocations(|| !it.finished() && it.step().is_ok());
                assert!(it.finished(), "stopped at t = {}", it.t());
                n
            }),
        ] {
            assert_eq!(allocs, 0, "{name} on {label}");
        }
    }
    // auto allocates its stiff engine at the first switch, then nothing: not at later
    // switches (VDPOL switches 5 times over [0, 2]) nor in its stiffness checks.
    let p = problems::vdpol_problem();
    let mut it = Integrator::new(
        Method::by_name("auto").unwrap(),
        ode::Problem::from_system(p.full_system(), 0.0, 2.0, p.y0.clone()),
        &Options::tol(1e-6, 1e-6),
    )
    .unwrap();
    while it.stats().switches == 0 {
        it.step().unwrap();
    }
    it.step().unwrap();
    let before = ALLOCS.load(Ordering::SeqCst);
    while !it.finished() {
        it.step().unwrap();
    }
    let allocs = ALLOCS.load(Ordering::SeqCst) - before;
    assert!(it.stats().switches >= 3, "{} switches", it.stats().switches);
    assert_eq!(allocs, 0, "auto on VDPOL after its first switch");
}
