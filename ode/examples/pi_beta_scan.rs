//! How the PI controller's β changes an explicit pair's cost at matched error: each β's
//! evaluation count on the non-stiff references (AREN, PLEI, Kepler, the oscillators,
//! and the DETEST problems the pair solves in 5,000 steps), read off its Pareto front
//! (rtol from 1e-4 to 1e-12 in quarter decades, atol = η·rtol) at errors 1e-5 … 1e-10
//! by log-log interpolation, as a ratio to the first β; then the geometric mean over
//! every cell all the βs reach. The evidence behind vern9's β = 0.2/9.
//!
//! `cargo run --release -p tangent-ode --example pi_beta_scan -- vern9 0.04,0.0222,0`

use ode::problems::{self, Reference};
use ode::{solve, Controller, Method, Options, Problem};

/// (error, f evaluations) of one solve, the error as the benches measure it.
fn run(p: &Reference, m: Method, rtol: f64, beta: f64) -> Option<(f64, f64)> {
    let mut o = Options::tol(rtol, rtol * p.eta);
    o.control.controller = Some(Controller::PI { beta });
    o.steps.max_steps = 5000;
    let mut pr = Problem::from_system(p.full_system(), p.t0, p.t1, p.y0.clone());
    let s = solve(&mut pr, m, &o).ok()?;
    let r = p.reference.as_ref()?;
    let err = s.y[0]
        .iter()
        .zip(r)
        .filter(|(_, b)| b.is_finite())
        .map(|(a, b)| (a - b).abs() / (b.abs() + 1.0))
        .fold(0.0, f64::max);
    Some((err.max(1e-300), s.stats.rhs_evals as f64))
}

/// The cost at error `target` on the Pareto front of `pts` (error, cost), log-log
/// interpolated; None outside the front.
fn at_error(pts: &[(f64, f64)], target: f64) -> Option<f64> {
    let mut v: Vec<(f64, f64)> = pts.iter().map(|&(e, c)| (e.log10(), c.log10())).collect();
    v.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in v {
        if front.last().is_none_or(|l| p.0 < l.0) {
            front.push(p);
        }
    }
    let t = target.log10();
    front.windows(2).find_map(|w| {
        let ((e0, c0), (e1, c1)) = (w[0], w[1]);
        (e0 >= t && t >= e1).then(|| 10f64.powf(c0 + (c1 - c0) * (t - e0) / (e1 - e0)))
    })
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let m = Method::by_name(args.first().map_or("vern9", String::as_str)).expect("a method");
    let betas: Vec<f64> = args
        .get(1)
        .map_or("0.04,0.0222,0", String::as_str)
        .split(',')
        .map(|s| s.parse().expect("a number"))
        .collect();
    let probs: Vec<Reference> = problems::all()
        .into_iter()
        .filter(|p| {
            matches!(
                p.name,
                "kepler" | "aren" | "plei" | "oscillator" | "rotation" | "decay"
            ) || p.name.starts_with("detest")
        })
        .collect();
    let rtols: Vec<f64> = (0..=32)
        .map(|k| 10f64.powf(-4.0 - 0.25 * k as f64))
        .collect();
    let targets = [1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
    let mut logsum = vec![0.0; betas.len()];
    let mut cells = 0;
    for p in &probs {
        let fronts: Vec<Vec<(f64, f64)>> = betas
            .iter()
            .map(|&b| rtols.iter().filter_map(|&r| run(p, m, r, b)).collect())
            .collect();
        let mut line = format!("{:<12}", p.name);
        for &target in &targets {
            let Some(costs) = fronts
                .iter()
                .map(|f| at_error(f, target))
                .collect::<Option<Vec<f64>>>()
            else {
                continue;
            };
            cells += 1;
            line += &format!(" {target:.0e}:");
            for (s, c) in logsum.iter_mut().zip(&costs) {
                *s += (c / costs[0]).ln();
                line += &format!(" {:.2}", c / costs[0]);
            }
        }
        println!("{line}");
    }
    println!(
        "geometric mean against β = {} over {cells} cells:",
        betas[0]
    );
    for (b, s) in betas.iter().zip(&logsum) {
        println!("  β = {b}: {:.3}", (s / cells as f64).exp());
    }
}
