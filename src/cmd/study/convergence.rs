//! `tangent study convergence`: error against step size, the observed order.

#[allow(unused_imports)]
use super::*;

/// Arguments of `tangent study convergence`.
#[derive(Args, Debug)]
pub struct ConvergenceArgs {
    /// The problem: built-in or typed equations.
    #[command(flatten)]
    pub input: ProblemArgs,
    /// Methods, comma-separated (any method runs with fixed steps here).
    #[arg(long, value_delimiter = ',', default_values_t = ["euler".to_string(), "heun".to_string(), "rk4".to_string()])]
    pub method: Vec<String>,
    /// Halvings of the step: runs with 8·2^k steps for k = 0..levels.
    #[arg(long, default_value_t = 12)]
    pub levels: usize,
    /// Output format.
    #[arg(long, default_value = "json", value_parser = ["json", "csv"])]
    pub format: String,
    /// Plot error against h (log-log) into FILE.png or FILE.svg.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

pub(super) fn convergence(a: ConvergenceArgs) -> Result<(), Outcome> {
    use crate::cmd::problem::bad;
    use ode::analysis::convergence::{convergence, halving_steps};
    if !(2..=20).contains(&a.levels) {
        return Err(bad(format!("--levels {}: must lie in 2..=20", a.levels)));
    }
    let methods: Vec<ode::Method> = a
        .method
        .iter()
        .map(|n| ode::Method::by_name(n.trim()).map_err(|e| bad(e.to_string())))
        .collect::<Result<_, _>>()?;
    let steps = halving_steps(a.levels);
    let failed =
        |m: &ode::Method, e: ode::SolveError| Outcome::of(&e, format!("{}: {e}", m.name()));
    let r = a.input.resolve("study")?;
    let reference = r.reference.as_ref().map(|(v, eta)| (v.as_slice(), *eta));
    let mut results = Vec::new();
    for m in &methods {
        results.push(
            convergence(*m, || r.system(), r.t0, &r.y0, r.t1, reference, &steps)
                .map_err(|e| failed(m, e))?,
        );
    }
    let source = if reference.is_some() {
        "reference"
    } else {
        "richardson"
    };
    if a.format == "json" {
        let v: Vec<serde_json::Value> = results
            .iter()
            .map(|c| {
                serde_json::json!({
                    "method": c.method, "claimed_order": c.claimed_order,
                    "observed_order": if c.observed_order.is_finite() { Some(c.observed_order) } else { None },
                    "fitted_points": c.fitted_points, "error_source": source,
                    "h": c.points.iter().map(|p| p.h).collect::<Vec<_>>(),
                    "error": c.points.iter().map(|p| p.error).collect::<Vec<_>>(),
                    "rhs_evals": c.points.iter().map(|p| p.rhs_evals).collect::<Vec<_>>(),
                })
            })
            .collect();
        say!("{}", serde_json::to_string_pretty(&v).unwrap_or_default())?;
    } else {
        say!("method,h,error,rhs_evals,observed_order")?;
        for c in &results {
            for p in &c.points {
                say!(
                    "{},{},{},{},{}",
                    c.method,
                    p.h,
                    p.error,
                    p.rhs_evals,
                    c.observed_order
                )?;
            }
        }
    }
    if let Some(path) = &a.plot {
        // Methods whose errors agree to 1% at every step size (above the rounding
        // floor, where the last digits scatter) draw as one curve: on a linear problem
        // every explicit s-stage method of order s ≤ 4 has the same R(z). One series
        // names them all, so that no curve hides another unnamed.
        let floor = 1e3 * f64::EPSILON;
        let same = |a: &ode::analysis::convergence::Convergence,
                    b: &ode::analysis::convergence::Convergence| {
            a.points.len() == b.points.len()
                && a.points.iter().zip(&b.points).all(|(p, q)| {
                    p.h == q.h
                        && ((p.error - q.error).abs() <= 0.01 * p.error.abs().max(q.error.abs())
                            || p.error.max(q.error) < floor)
                })
        };
        let mut groups: Vec<Vec<&ode::analysis::convergence::Convergence>> = Vec::new();
        for c in &results {
            match groups.iter_mut().find(|g| same(g[0], c)) {
                Some(g) => g.push(c),
                None => groups.push(vec![c]),
            }
        }
        let series: Vec<(String, Vec<(f64, f64)>)> = groups
            .iter()
            .map(|g| {
                let names: Vec<&str> = g.iter().map(|c| c.method).collect();
                let c = g[0];
                // "a = b": the same errors.
                let label = format!(
                    "{}: order {:.2} (claimed {})",
                    names.join(" = "),
                    c.observed_order,
                    c.claimed_order
                );
                (label, c.points.iter().map(|p| (p.h, p.error)).collect())
            })
            .collect();
        let against = if reference.is_some() {
            "its reference solution"
        } else {
            "a Richardson estimate"
        };
        crate::plot::loglog(
            path,
            &format!(
                "{}: error at t = {} with fixed steps h, against {against}",
                r.shown, r.t1
            ),
            "step size h",
            "error",
            &series,
        )
        .map_err(Outcome::BadInput)?;
    }
    Ok(())
}
