//! BRUSS2D with the sparse path: `cargo run --release -p ode --example bruss [N] [rtol] [method] [dense|sparse]`.
use ode::{problems, solve, LinearSolver, Method, Options};
use std::time::Instant;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(1).and_then(|s| s.parse().ok()).unwrap_or(16);
    let rtol: f64 = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(1e-6);
    let m = a.get(3).map(|s| s.as_str()).unwrap_or("bdf");
    let lin = match a.get(4).map(|s| s.as_str()) {
        Some("dense") => LinearSolver::Dense,
        _ => LinearSolver::Sparse,
    };
    let p = problems::bruss2d_problem(n).expect("N = 16, 32, 64 or 128");
    let mut o = Options::tol(rtol, rtol);
    o.linear = lin;
    // The fastest of TANGENT_REPS solves (default 1): the machine's noise is one-sided.
    let reps: usize = std::env::var("TANGENT_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let mut dt = f64::INFINITY;
    let mut s = None;
    for _ in 0..reps.max(1) {
        let t0 = Instant::now();
        let r = solve(
            &mut ode::Problem::from_system(p.full_system(), 0.0, 1.0, p.y0.clone()),
            Method::by_name(m).unwrap(),
            &o,
        )
        .map_err(|f| f.error)
        .unwrap();
        dt = dt.min(t0.elapsed().as_secs_f64());
        s = Some(r);
    }
    let s = s.expect("at least one solve");
    let err = p.error(&s.y[0]);
    println!(
        "N={n} {m} rtol {rtol:e}: {dt:.5} s, err {err:?}, {:?}",
        s.stats
    );
}
