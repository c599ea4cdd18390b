//! BRUSS2D with the sparse path: `cargo run --release -p ode --example bruss [N] [rtol] [method] [dense|sparse]`.
use ode::{problems, solve, LinearSolver, Method, Options, Output};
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
    let t0 = Instant::now();
    let s = solve(
        Method::by_name(m).unwrap(),
        p.full_system(),
        0.0,
        p.y0.clone(),
        1.0,
        &o,
        Output::End,
    )
    .map_err(|f| f.error)
    .unwrap();
    let dt = t0.elapsed().as_secs_f64();
    let err = p.error(&s.y[0]);
    println!(
        "N={n} {m} rtol {rtol:e}: {dt:.5} s, err {err:?}, {:?}",
        s.stats
    );
}
