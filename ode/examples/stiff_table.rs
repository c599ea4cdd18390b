//! Prints error, work and time of every stiff method on the stiff reference problems:
//! `cargo run --release -p ode --example stiff_table [rtol ...]`.
use ode::{problems, solve, Method, Options};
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
    // TANGENT_REPS=5 reports the fastest of five runs.
    let reps: usize = std::env::var("TANGENT_REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    // Every implicit method of the registry, and auto.
    let all: Vec<&str> = ode::implicit::ALL
        .iter()
        .map(|m| m.name)
        .chain(["auto"])
        .collect();
    // TANGENT_METHODS=radau5,bdf narrows the methods.
    let pick = std::env::var("TANGENT_METHODS").unwrap_or_default();
    let methods: Vec<&str> = all
        .into_iter()
        .filter(|m| pick.is_empty() || pick.split(',').any(|o| o == *m))
        .collect();
    // TANGENT_PROBLEMS=hires,orego narrows the table.
    let only = std::env::var("TANGENT_PROBLEMS").unwrap_or_default();
    for p in ["rober", "vdpol", "hires", "orego"] {
        if !only.is_empty() && !only.split(',').any(|o| o == p) {
            continue;
        }
        let prob = problems::by_name(p).unwrap();
        for &rtol in &rtols {
            for &m in &methods {
                let opts = Options::tol(rtol, rtol * prob.eta);
                let timed = || {
                    let t0 = Instant::now();
                    let r = solve(
                        &mut ode::Problem::from_system(
                            prob.full_system(),
                            prob.t0,
                            prob.t1,
                            prob.y0.clone(),
                        ),
                        Method::by_name(m).unwrap(),
                        &opts,
                    );
                    (r, t0.elapsed().as_secs_f64() * 1e3)
                };
                let (r, mut dt) = timed();
                for _ in 1..reps {
                    dt = dt.min(timed().1);
                }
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
