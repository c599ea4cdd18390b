//! The library's time for one solve of a reference problem, as the benches measure it
//! (a static-array state, output at the end only, median of repeated solves): the
//! figure `tangent study work-precision` is compared with.
//!
//! `cargo run --release -p tangent-ode --example solve_time -- aren dop853 1e-6 1e-8`
//!
//! With `TANGENT_STATE=vec` the state is a `Vec<f64>`, as the command line and the
//! Python package integrate problems of more than 8 unknowns (`ode::by_size!`).

use ode::problems;
use ode::{solve, Method, Options, Problem};
use std::time::Instant;

fn time<const N: usize>(p: &problems::Reference, m: Method, rtol: f64) -> (f64, usize) {
    let mut y0 = [0.0; N];
    y0.copy_from_slice(&p.y0);
    time_state(p, m, rtol, y0)
}

fn time_state<S: ode::State<f64> + Clone>(
    p: &problems::Reference, m: Method, rtol: f64, y0: S,
) -> (f64, usize) {
    let o = Options::tol(rtol, p.eta * rtol);
    let once = || {
        let mut pr = Problem::from_system(p.full_system(), p.t0, p.t1, y0.clone());
        solve(&mut pr, m, &o).unwrap_or_else(|f| panic!("{}", f.error))
    };
    let evals = once().stats.rhs_evals;
    let start = Instant::now();
    once();
    let reps = ((0.5 / start.elapsed().as_secs_f64().max(1e-9)) as usize).clamp(3, 100);
    let mut ts: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            std::hint::black_box(once());
            s.elapsed().as_secs_f64()
        })
        .collect();
    ts.sort_by(f64::total_cmp);
    (ts[ts.len() / 2], evals)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let p = problems::by_name(args.first().map_or("aren", |s| s.as_str())).expect("a problem");
    let m = Method::by_name(args.get(1).map_or("dop853", |s| s.as_str())).expect("a method");
    println!("problem,method,rtol,wall_seconds,rhs_evals");
    for r in args.iter().skip(2) {
        let rtol: f64 = r.parse().expect("a tolerance");
        let (t, e) = match p.dim() {
            _ if std::env::var("TANGENT_STATE").is_ok_and(|v| v == "vec") => {
                time_state(&p, m, rtol, p.y0.to_vec())
            }
            2 => time::<2>(&p, m, rtol),
            3 => time::<3>(&p, m, rtol),
            4 => time::<4>(&p, m, rtol),
            8 => time::<8>(&p, m, rtol),
            28 => time::<28>(&p, m, rtol),
            n => panic!("no static size {n}"),
        };
        println!("{},{},{rtol},{t:.4e},{e}", p.name, m.name());
    }
}
