//! `tangent study suite`: every built-in stiff and differential-algebraic problem
//! against every stiff method over a tolerance sweep, scored as the test sets score
//! them (achieved error, significant correct digits, work).

#[allow(unused_imports)]
use super::*;

/// Arguments of `tangent study suite`.
#[derive(Args, Debug)]
pub struct SuiteArgs {
    /// Problems, comma-separated (default: every built-in stiff and DAE problem with a
    /// reference).
    #[arg(long, value_delimiter = ',')]
    pub problems: Vec<String>,
    /// Methods, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = ["radau5".to_string(), "bdf".to_string(), "ndf".to_string(), "rodas5p".to_string(), "rodas4".to_string()])]
    pub methods: Vec<String>,
    /// Relative tolerances (atol = eta·rtol, eta the problem's error floor).
    #[arg(long, value_delimiter = ',', default_values_t = [1e-4, 1e-6, 1e-8, 1e-10])]
    pub rtols: Vec<f64>,
    /// Seconds of repeated solves per cell (the median is reported; at least one).
    #[arg(long, default_value_t = 0.05)]
    pub budget: f64,
    /// Output format; CSV rows are written as each cell finishes.
    #[arg(long, default_value = "csv", value_parser = ["csv", "json"])]
    pub format: String,
}

/// One cell of the scorecard.
struct Cell {
    problem: &'static str,
    method: String,
    rtol: f64,
    atol: f64,
    status: String,
    error: Option<f64>,
    stats: ode::Stats,
    seconds: f64,
}

impl Cell {
    /// Significant correct digits: −log10 of the largest relative error.
    fn digits(&self) -> Option<f64> {
        self.error.map(|e| -e.max(f64::MIN_POSITIVE).log10())
    }
    /// The solve said ok but missed the reference by more than 100× its tolerance.
    fn wrong(&self) -> bool {
        self.status == "ok" && self.error.is_none_or(|e| e > 100.0 * self.rtol)
    }
    fn csv(&self) -> String {
        let s = &self.stats;
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{:.3e}",
            self.problem,
            self.method,
            ode::shortest(self.rtol),
            // η·rtol, rounded to what it was meant to be (1e-2·1e-4, not 1.0000000000000002e-6).
            ode::shortest(format!("{:.6e}", self.atol).parse().unwrap_or(self.atol)),
            self.status.replace(',', ";"),
            self.error.map_or(String::new(), |e| format!("{e:.3e}")),
            cell(self.digits().map(|d| (d * 100.0).round() / 100.0)),
            self.wrong(),
            s.rhs_evals,
            s.jac_evals,
            s.lu_decomps,
            s.accepted,
            s.rejected,
            self.seconds
        )
    }
    fn json(&self) -> serde_json::Value {
        let s = &self.stats;
        serde_json::json!({
            "problem": self.problem, "method": self.method, "rtol": self.rtol,
            "atol": self.atol, "status": self.status, "error": self.error,
            "digits": self.digits(), "wrong": self.wrong(), "rhs_evals": s.rhs_evals,
            "jac_evals": s.jac_evals, "lu_decomps": s.lu_decomps, "accepted": s.accepted,
            "rejected": s.rejected, "seconds": self.seconds,
        })
    }
}

const HEADER: &str =
    "problem,method,rtol,atol,status,error,digits,wrong,rhs_evals,jac_evals,lu_decomps,accepted,rejected,seconds";

pub(super) fn suite(a: SuiteArgs) -> Result<(), Outcome> {
    use crate::cmd::problem::bad;
    if a.rtols.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(bad("--rtols: every tolerance must be finite and > 0"));
    }
    if !(a.budget.is_finite() && a.budget >= 0.0) {
        return Err(bad("--budget must be finite and >= 0"));
    }
    let problems: Vec<ode::problems::Reference> = if a.problems.is_empty() {
        ode::problems::all()
            .into_iter()
            .filter(|p| p.stiff && p.reference.is_some())
            .collect()
    } else {
        a.problems
            .iter()
            .map(|n| {
                let p = ode::problems::by_name(n.trim())
                    .ok_or_else(|| bad(format!("unknown problem '{}'", n.trim())))?;
                match p.reference {
                    Some(_) => Ok(p),
                    None => Err(bad(format!(
                        "problem '{}' has no reference to score against",
                        p.name
                    ))),
                }
            })
            .collect::<Result<_, _>>()?
    };
    let methods: Vec<ode::Method> = a
        .methods
        .iter()
        .map(|n| ode::Method::by_name(n.trim()).map_err(|e| bad(e.to_string())))
        .collect::<Result<_, _>>()?;
    if let Some(m) = methods.iter().find(|m| !m.is_adaptive()) {
        return Err(bad(format!(
            "method '{}' has fixed steps: the suite sweeps tolerances",
            m.name()
        )));
    }
    if a.format == "csv" {
        say!("{HEADER}")?;
    }
    let mut cells = Vec::new();
    for p in &problems {
        for m in &methods {
            for &rtol in &a.rtols {
                let c = score(p, *m, rtol, a.budget);
                if a.format == "csv" {
                    say!("{}", c.csv())?;
                }
                cells.push(c);
            }
        }
    }
    if a.format == "json" {
        let v: Vec<serde_json::Value> = cells.iter().map(Cell::json).collect();
        say!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({"cells": v})).unwrap_or_default()
        )?;
    }
    Ok(())
}

/// One problem, method and tolerance: the solve repeated within `budget` seconds, its
/// median time, and the end value against the reference.
fn score(p: &ode::problems::Reference, m: ode::Method, rtol: f64, budget: f64) -> Cell {
    ode::by_size!(p.dim(), score_on(p, m, rtol, budget))
}

/// [`score`] on the state type S: a static array up to 8 unknowns, as `solve` and the
/// work-precision study run them (the same code, compiled once for all three).
fn score_on<S: ode::FromSlice<f64>>(
    p: &ode::problems::Reference, m: ode::Method, rtol: f64, budget: f64,
) -> Cell {
    let atol = rtol * p.eta;
    let opts = ode::Options::tol(rtol, atol).with_stops(p.stops.to_vec());
    let mut times = Vec::new();
    let started = std::time::Instant::now();
    let result = loop {
        let sys = crate::cmd::problem::Sys::Builtin(p.full_system());
        let mut problem = ode::Problem::from_system(sys, p.t0, p.t1, S::from_slice(&p.y0));
        let t = std::time::Instant::now();
        let r = ode::solve(&mut problem, m, &opts);
        times.push(t.elapsed().as_secs_f64());
        if r.is_err() || started.elapsed().as_secs_f64() >= budget || times.len() >= 1000 {
            break r;
        }
    };
    times.sort_by(f64::total_cmp);
    let seconds = times[times.len() / 2];
    let (status, error, stats) = match result {
        Ok(s) => ("ok".to_string(), p.error(s.y[0].as_slice()), s.stats),
        Err(f) => (f.error.to_string(), None, f.partial.stats),
    };
    Cell {
        problem: p.name,
        method: m.name().to_string(),
        rtol,
        atol,
        status,
        error,
        stats,
        seconds,
    }
}
