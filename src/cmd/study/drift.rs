//! `tangent study drift`: drift of conserved quantities over many periods.

#[allow(unused_imports)]
use super::*;

/// Arguments of `tangent study drift`.
#[derive(Args, Debug)]
pub struct DriftArgs {
    /// A built-in problem with invariants (kepler).
    #[arg(long, default_value = "kepler")]
    pub problem: String,
    /// Methods, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = ["euler".to_string(), "midpoint".to_string(), "rk4".to_string()])]
    pub methods: Vec<String>,
    /// Number of periods (the problem's span) to integrate; one sample per period.
    #[arg(long, default_value_t = 1000)]
    pub periods: usize,
    /// Fixed step for every method (rounded so that a whole number of steps fits a
    /// period); with --rtol, adaptive methods adapt instead.
    #[arg(long, default_value_t = 0.01)]
    pub h: f64,
    /// Relative (= absolute) tolerance for adaptive methods instead of the fixed step.
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Output format.
    #[arg(long, default_value = "json", value_parser = ["json", "csv"])]
    pub format: String,
    /// Plot the relative drift against t (log-log) into FILE.png or FILE.svg.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

pub(super) fn drift_study(a: DriftArgs) -> Result<(), Outcome> {
    use crate::cmd::problem::bad;
    use ode::analysis::drift::drift;
    let p = ode::problems::by_name(&a.problem)
        .ok_or_else(|| bad(format!("unknown problem '{}'", a.problem)))?;
    let inv = p.invariants.ok_or_else(|| {
        bad(format!(
            "problem '{}' declares no invariants (try kepler)",
            p.name
        ))
    })?;
    if a.periods == 0 || a.periods > 1_000_000 {
        return Err(bad(format!(
            "--periods {}: must lie in 1..=1000000",
            a.periods
        )));
    }
    let period = p.t1 - p.t0;
    let times: Vec<f64> = (1..=a.periods).map(|k| p.t0 + k as f64 * period).collect();
    let mut results = Vec::new();
    for n in &a.methods {
        let m = ode::Method::by_name(n.trim()).map_err(|e| bad(e.to_string()))?;
        let opts = match a.rtol {
            Some(r) if m.is_adaptive() => ode::Options::tol(r, r),
            // A whole number of steps per period, so that every sample is a step end
            // (not a dense-output interpolation, whose error would mask the drift).
            _ => ode::Options::fixed(period / (period / a.h).round().max(1.0)),
        };
        let d = drift(m, p.system(), p.t0, &p.y0, &times, inv, &opts)
            .map_err(|e| bad(e.to_string()))?;
        results.push(d);
    }
    if a.format == "json" {
        let v: Vec<serde_json::Value> = results
            .iter()
            .map(|d| {
                let mut o = serde_json::json!({"method": d.method, "status": d.status, "rhs_evals": d.rhs_evals, "t": d.t});
                for (name, vals) in &d.drift {
                    o[*name] = serde_json::json!(vals);
                    o[format!("{name}_final")] = serde_json::json!(vals.last());
                }
                o
            })
            .collect();
        say!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({"problem": p.name, "runs": v}))
                .unwrap_or_default()
        )?;
    } else {
        let names: Vec<&str> = results
            .first()
            .map(|d| d.drift.iter().map(|x| x.0).collect())
            .unwrap_or_default();
        say!("method,t,{}", names.join(","))?;
        for d in &results {
            for (k, t) in d.t.iter().enumerate() {
                let vals: Vec<String> = d.drift.iter().map(|x| format!("{}", x.1[k])).collect();
                say!("{},{},{}", d.method, t, vals.join(","))?;
            }
        }
    }
    if let Some(path) = &a.plot {
        use crate::plot::{Axis, Layer, Mark, Panel};
        // A colour a method, a line style an invariant.
        let layers: Vec<Layer> = results
            .iter()
            .enumerate()
            .flat_map(|(k, d)| {
                d.drift.iter().enumerate().map(move |(i, (name, vals))| {
                    Layer::new(
                        &format!("{} {}", d.method, name.replace('_', " ")),
                        crate::plot::colour(k),
                        if i == 0 {
                            Mark::Line(2)
                        } else {
                            Mark::Dashed(2)
                        },
                        d.t.iter().copied().zip(vals.iter().copied()).collect(),
                    )
                })
            })
            .collect();
        let invariants: Vec<String> = results
            .first()
            .map(|d| d.drift.iter().map(|x| x.0.replace('_', " ")).collect())
            .unwrap_or_default();
        let panel = Panel::new(
            Axis::log("t"),
            Axis::log("relative drift |I(t) − I(0)| / |I(0)|"),
            layers,
        );
        crate::plot::figure(
            path,
            &format!(
                "{}: drift of {} over {} periods",
                p.name,
                invariants.join(" and "),
                a.periods
            ),
            (1000, 680),
            &[panel],
        )
        .map_err(Outcome::BadInput)?;
    }
    Ok(())
}
