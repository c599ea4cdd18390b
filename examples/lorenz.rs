//! The Lorenz system (σ = 10, ρ = 28, β = 8/3) with output at 1,000 times from dense
//! output, written as CSV to stdout; checked against a run at tighter tolerance with
//! another method (the trajectory is chaotic, so the check stops at t = 10).
//!
//! `cargo run --release --example lorenz > lorenz.csv`

use ode::{erk, solve, Options, Output, Problem};

fn lorenz(tol: f64, method: &'static ode::tableau::ButcherTableau) -> ode::Solution<f64, [f64; 3]> {
    let (s, r, b) = (10.0, 28.0, 8.0 / 3.0);
    let mut p = Problem::new(
        move |_t, u: &[f64; 3], du: &mut [f64; 3]| {
            *du = [
                s * (u[1] - u[0]),
                u[0] * (r - u[2]) - u[1],
                u[0] * u[1] - b * u[2],
            ];
        },
        0.0,
        10.0,
        [1.0, 1.0, 1.0],
    );
    let o = Options::tol(tol, tol).with_output(Output::Every(0.01));
    solve(&mut p, method, &o).unwrap_or_else(|f| panic!("{}", f.error))
}

fn main() {
    let sol = lorenz(1e-10, &erk::DOP853);
    let reference = lorenz(1e-13, &erk::VERN9);
    assert_eq!(sol.t.len(), 1001);
    let worst = sol
        .y
        .iter()
        .zip(&reference.y)
        .flat_map(|(a, b)| (0..3).map(move |k| (a[k] - b[k]).abs()))
        .fold(0.0f64, f64::max);
    println!("t,x,y,z");
    for (t, u) in sol.t.iter().zip(&sol.y) {
        println!("{t},{},{},{}", u[0], u[1], u[2]);
    }
    eprintln!(
        "{} points; largest difference from the tight run {worst:.1e}",
        sol.t.len()
    );
    assert!(worst < 1e-5, "difference {worst:e}");
}
