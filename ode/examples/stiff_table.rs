//! Prints error, work and time of every stiff method on the stiff reference problems:
//! `cargo run --release -p ode --example stiff_table [rtol ...]`.
use ode::{problems, solve, Method, Options, Output};
use std::time::Instant;

fn main() {
    let rtols: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let rtols = if rtols.is_empty() {
        vec![1e-4, 1e-8]
    } else {
        rtols
    };
    let methods = [
        "backward-euler",
        "trapezoid",
        "tr-bdf2",
        "sdirk4",
        "kvaerno4",
        "radau5",
        "bdf",
        "ndf",
        "rosenbrock23",
        "rodas5p",
        "auto",
    ];
    for p in ["rober", "vdpol", "hires", "orego"] {
        let prob = problems::by_name(p).unwrap();
        for &rtol in &rtols {
            for m in methods {
                let opts = Options::tol(rtol, rtol * prob.eta);
                let t0 = Instant::now();
                let r = solve(
                    Method::by_name(m).unwrap(),
                    prob.full_system(),
                    prob.t0,
                    prob.y0.clone(),
                    prob.t1,
                    &opts,
                    Output::End,
                );
                let dt = t0.elapsed().as_secs_f64() * 1e3;
                match r {
                    Ok(s) => {
                        let y = s.y.last().unwrap();
                        let inv = prob.invariants.map(|f| f(y)[0].1).unwrap_or(f64::NAN);
                        println!(
                            "{p:6} {rtol:7.0e} {m:15} err {:9.2e} {dt:9.3} ms  nfev {:7} jac {:5} lu {:6} acc {:6} rej {:5} newt {:6} fail {:4} sw {} inv {:.3e}",
                            prob.error(y).unwrap(),
                            s.stats.rhs_evals, s.stats.jac_evals, s.stats.lu_decomps, s.stats.accepted, s.stats.rejected,
                            s.stats.newton_iters, s.stats.newton_failures, s.stats.switches, inv
                        );
                    }
                    Err(f) => println!("{p:6} {rtol:7.0e} {m:15} FAILED {dt:9.3} ms: {}", f.error),
                }
            }
        }
    }
}
