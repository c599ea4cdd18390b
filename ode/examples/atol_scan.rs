//! Error at rtol 1e-8 of radau5, bdf, rodas5p and rodas4 for several atols:
//! `cargo run --release -p ode --example atol_scan -- orego`.
use ode::{problems, solve, Method, Options};

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "orego".into());
    let p = problems::by_name(&name).expect("a reference problem");
    for atol in [1e-6, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-14] {
        let mut line = format!("{name} atol {atol:.0e}:");
        for m in ["radau5", "bdf", "ndf", "rodas5p", "rodas4"] {
            let r = solve(
                &mut ode::Problem::from_system(p.full_system(), p.t0, p.t1, p.y0.clone()),
                Method::by_name(m).unwrap(),
                &Options::tol(1e-8, atol),
            );
            match r {
                Ok(s) => line += &format!(" {m} {:.2e}", p.error(&s.y[0]).unwrap()),
                Err(f) => line += &format!(" {m} failed ({})", f.error),
            }
        }
        println!("{line}");
    }
}
