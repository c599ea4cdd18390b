use ode::{solve, Method, Options};
fn main() {
    for p in [
        ode::problems::rober_dae_problem(),
        ode::problems::chemakzo_problem(),
        ode::problems::transamp_problem(),
    ] {
        for m in ["radau5", "bdf", "ndf", "rodas5p", "rodas4", "auto"] {
            for (rtol, atol) in [(1e-8, 1e-8), (1e-6, 1e-6), (1e-8, 1e-12)] {
                let mut pr = p.problem();
                let t = std::time::Instant::now();
                match solve(
                    &mut pr,
                    Method::by_name(m).unwrap(),
                    &Options::tol(rtol, atol),
                ) {
                    Ok(s) => {
                        let e = p.error(&s.y[0]).unwrap();
                        let y = &s.y[0];
                        println!("{:10} {:8} rtol {rtol:e}: err {e:.2e} scd {:.1} steps {} f {} J {} lu {} {:?} sum-1 {:.1e}", p.name, m, -e.log10(), s.stats.accepted, s.stats.rhs_evals, s.stats.jac_evals, s.stats.lu_decomps, t.elapsed(), y[0]+y[1]+y[2]-1.0);
                    }
                    Err(f) => println!("{:10} {:8} rtol {rtol:e}: FAIL {}", p.name, m, f.error),
                }
            }
        }
    }
}
