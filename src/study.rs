//! `tangent study`: stability regions, convergence orders, work-precision diagrams,
//! stiffness profiles, invariant drift and the lecture's figures.

use crate::Outcome;
use clap::{Args, Subcommand};
use ode::analysis::stability::{
    bdf_alpha_degrees, bdf_boundary, imag_interval_ab, real_interval_ab, stability_function_ab,
    stiffness,
};
use ode::analysis::Complex64 as C;
use plotters::prelude::*;
use std::path::PathBuf;

/// Studies of error, cost and stability.
#[derive(Subcommand, Debug)]
pub enum Study {
    /// Linear stability: regions, axis intervals, A-/L-stability, BDF's A(α).
    Stability(Box<StabilityArgs>),
    /// Error against step size with fixed steps h/2^k; the observed order per method.
    Convergence(Box<ConvergenceArgs>),
    /// Achieved error against run time and rhs evaluations over a tolerance sweep.
    WorkPrecision(Box<WorkPrecisionArgs>),
    /// Where along the trajectory an explicit method is limited by stability (h·|λ|).
    Stiffness(Box<StiffnessArgs>),
    /// Drift of conserved quantities (energy, angular momentum) over many periods.
    Drift(Box<DriftArgs>),
    /// The lecture's figures: spiral (Euler on the rotation field beside midpoint and
    /// rk4), decay (Euler on -kx at h = 0.5/k, 1.5/k, 2.5/k), midpoint-heun.
    Lecture(Box<LectureArgs>),
}

/// Arguments of `tangent study lecture`.
#[derive(Args, Debug)]
pub struct LectureArgs {
    /// Which figure.
    #[arg(long, value_parser = ["spiral", "decay", "midpoint-heun"])]
    pub figure: String,
    /// Write it into FILE.png or FILE.svg.
    #[arg(long)]
    pub plot: PathBuf,
}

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

/// Arguments of `tangent study stiffness`.
#[derive(Args, Debug)]
pub struct StiffnessArgs {
    /// The problem: built-in or typed equations.
    #[command(flatten)]
    pub input: ProblemArgs,
    /// An explicit adaptive method.
    #[arg(long, default_value = "dopri5")]
    pub method: String,
    /// Relative tolerance.
    #[arg(long, default_value_t = 1e-6)]
    pub rtol: f64,
    /// Absolute tolerance.
    #[arg(long, default_value_t = 1e-9)]
    pub atol: f64,
    /// Output format.
    #[arg(long, default_value = "json", value_parser = ["json", "csv"])]
    pub format: String,
    /// Plot h·|λ| against t with the stability boundary into FILE.png or FILE.svg.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Arguments of `tangent study work-precision`.
#[derive(Args, Debug)]
pub struct WorkPrecisionArgs {
    /// The problem: built-in or typed equations.
    #[command(flatten)]
    pub input: ProblemArgs,
    /// Methods, comma-separated; fixed-step ones sweep their step instead of rtol.
    #[arg(long, value_delimiter = ',', default_values_t = ["dopri5".to_string(), "tsit5".to_string(), "vern7".to_string(), "dop853".to_string()])]
    pub methods: Vec<String>,
    /// Relative tolerances (atol = eta·rtol, eta the problem's error floor; 1 for --eq).
    #[arg(long, value_delimiter = ',', default_values_t = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12])]
    pub rtols: Vec<f64>,
    /// Step counts for fixed-step methods.
    #[arg(long, value_delimiter = ',', default_values_t = [100usize, 300, 1000, 3000, 10000, 30000])]
    pub steps: Vec<usize>,
    /// Seconds of repeated solves per configuration (the median is reported).
    #[arg(long, default_value_t = 0.05)]
    pub budget: f64,
    /// Output format (`none`: only the plot).
    #[arg(long, default_value = "json", value_parser = ["json", "csv", "none"])]
    pub format: String,
    /// Plot error against time and against rhs evaluations into FILE.png or FILE.svg.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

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

/// The problem of a study: `--problem NAME`, or `--eq` with `--init`/`--param`.
#[derive(Args, Debug)]
pub struct ProblemArgs {
    /// A built-in problem (its stored reference is used where it has one).
    #[arg(long)]
    pub problem: Option<String>,
    /// Equations "NAME' = EXPR" instead of --problem.
    #[arg(long = "eq")]
    pub eq: Vec<String>,
    /// Initial values for --eq.
    #[arg(long)]
    pub init: Vec<String>,
    /// Parameters for --eq.
    #[arg(long)]
    pub param: Vec<String>,
    /// Start time (default 0 or the problem's).
    #[arg(long, allow_hyphen_values = true)]
    pub t0: Option<f64>,
    /// End time (required with --eq).
    #[arg(long, allow_hyphen_values = true)]
    pub t1: Option<f64>,
}

/// A resolved study problem.
struct Resolved {
    name: String,
    t0: f64,
    t1: f64,
    y0: Vec<f64>,
    /// The stored end value and error floor, when the span is the problem's own.
    reference: Option<(Vec<f64>, f64)>,
    eta: f64,
    kind: Kind,
}

enum Kind {
    Builtin(ode::problems::Reference),
    Typed(crate::solve_cmd::Typed),
}

impl ProblemArgs {
    fn resolve(&self) -> Result<Resolved, Outcome> {
        use crate::solve_cmd::{assignments, bad, Typed};
        match (&self.problem, self.eq.is_empty()) {
            (Some(_), false) => Err(bad("give either --problem or --eq, not both")),
            (None, true) => Err(bad(
                "nothing to study: give --problem NAME or --eq \"x' = ...\"",
            )),
            (Some(name), true) => {
                let p = ode::problems::by_name(name).ok_or_else(|| {
                    let known: Vec<&str> = ode::problems::all().iter().map(|p| p.name).collect();
                    bad(format!(
                        "unknown problem '{name}' (known: {})",
                        known.join(", ")
                    ))
                })?;
                let (t0, t1) = (self.t0.unwrap_or(p.t0), self.t1.unwrap_or(p.t1));
                // The stored reference holds only for the problem's own span.
                let reference = (t0 == p.t0 && t1 == p.t1)
                    .then(|| p.reference.clone().map(|r| (r, p.eta)))
                    .flatten();
                Ok(Resolved {
                    name: p.name.to_string(),
                    t0,
                    t1,
                    y0: p.y0.clone(),
                    reference,
                    eta: p.eta,
                    kind: Kind::Builtin(p),
                })
            }
            (None, false) => {
                let mut init = Vec::new();
                assignments(&self.init, "init", &mut init)?;
                let mut params = Vec::new();
                assignments(&self.param, "param", &mut params)?;
                let typed = Typed::new(&self.eq, &params)?;
                let y0 = typed.initial_state(&init)?;
                let t1 = self
                    .t1
                    .ok_or_else(|| bad("missing --t1 (the end of the time span)"))?;
                let t0 = self.t0.unwrap_or(0.0);
                Ok(Resolved {
                    name: "equations".into(),
                    t0,
                    t1,
                    y0,
                    reference: None,
                    eta: 1.0,
                    kind: Kind::Typed(typed),
                })
            }
        }
    }
}

/// A system of either kind: one study code path serves both, dispatched by a match
/// (not a boxed trait object) so that f costs what the system itself costs; it forwards
/// the Jacobian hooks, so implicit methods get the analytic (or symbolic) Jacobian.
pub(crate) enum Sys<'a> {
    Builtin(ode::problems::ReferenceSystem),
    Typed(crate::solve_cmd::TypedSystem<'a>),
}

impl ode::System<f64, Vec<f64>> for Sys<'_> {
    #[inline]
    fn rhs(&mut self, t: f64, x: &Vec<f64>, dx: &mut Vec<f64>) {
        match self {
            Sys::Builtin(s) => s.rhs(t, x, dx),
            Sys::Typed(s) => s.rhs(t, x, dx),
        }
    }
    fn jacobian(&mut self, t: f64, x: &Vec<f64>, jac: &mut [f64]) -> bool {
        match self {
            Sys::Builtin(s) => s.jacobian(t, x, jac),
            Sys::Typed(s) => s.jacobian(t, x, jac),
        }
    }
    fn is_autonomous(&self) -> bool {
        match self {
            Sys::Builtin(s) => ode::System::<f64, Vec<f64>>::is_autonomous(s),
            Sys::Typed(s) => s.is_autonomous(),
        }
    }
    fn sparsity(&self) -> Option<ode::Sparsity> {
        match self {
            Sys::Builtin(s) => ode::System::<f64, Vec<f64>>::sparsity(s),
            Sys::Typed(s) => s.sparsity(),
        }
    }
    fn sparse_jacobian(&mut self, t: f64, x: &Vec<f64>, values: &mut [f64]) -> bool {
        match self {
            Sys::Builtin(s) => s.sparse_jacobian(t, x, values),
            Sys::Typed(s) => s.sparse_jacobian(t, x, values),
        }
    }
}

impl Resolved {
    fn system(&self) -> Sys<'_> {
        match &self.kind {
            Kind::Builtin(p) => Sys::Builtin(p.full_system()),
            Kind::Typed(t) => Sys::Typed(t.jacobian_system()),
        }
    }

    fn reference(&self) -> Result<ode::analysis::work_precision::Reference, ode::SolveError> {
        use ode::analysis::work_precision::{reference, ReferenceMethod};
        let stiff = matches!(&self.kind, Kind::Builtin(p) if p.stiff);
        let stored = self.reference.as_ref().map(|x| x.0.as_slice());
        let run = |how| reference(|| self.system(), self.t0, &self.y0, self.t1, stored, how);
        if stiff {
            run(ReferenceMethod::stiff(self.eta))
        } else {
            run(ReferenceMethod::nonstiff()).or_else(|e| match self.kind {
                Kind::Typed(_) => run(ReferenceMethod::stiff(self.eta)),
                Kind::Builtin(_) => Err(e),
            })
        }
    }
}

/// Arguments of `tangent study stability`.
#[derive(Args, Debug)]
pub struct StabilityArgs {
    /// Methods, comma-separated: any Runge–Kutta method of `tangent methods`, or bdf1..bdf6.
    #[arg(long, value_delimiter = ',', default_values_t = ["euler".to_string(), "heun".to_string(), "rk3".to_string(), "rk4".to_string(), "dopri5".to_string()])]
    pub method: Vec<String>,
    /// Output format (`none`: only the plot).
    #[arg(long, default_value = "json", value_parser = ["json", "csv", "none"])]
    pub format: String,
    /// Plot the stability regions into FILE.png or FILE.svg.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

enum Subject {
    /// A Runge–Kutta method, explicit or implicit: (A, b, order).
    Rk(Vec<Vec<f64>>, Vec<f64>, u32),
    Bdf(usize),
}

/// One method's stability facts, as the spec's JSON row.
struct Row {
    name: String,
    order: u32,
    stages: usize,
    real: Option<f64>,
    imag: Option<f64>,
    a_stable: bool,
    l_stable: bool,
    alpha: Option<f64>,
}

fn subject(name: &str) -> Result<Subject, Outcome> {
    if let Some(k) = name
        .strip_prefix("bdf")
        .and_then(|k| k.parse::<usize>().ok())
    {
        if (1..=6).contains(&k) {
            return Ok(Subject::Bdf(k));
        }
        return Err(Outcome::BadInput(format!(
            "--method {name}: BDF is zero-stable only for orders 1..6"
        )));
    }
    let m = ode::Method::by_name(name).map_err(|e| Outcome::BadInput(e.to_string()))?;
    match m {
        ode::Method::Explicit(t) => Ok(Subject::Rk(t.a_matrix(), t.b.to_vec(), t.order)),
        ode::Method::Implicit(s) => s
            .runge_kutta()
            .map(|(a, b)| Subject::Rk(a, b, s.order))
            .ok_or_else(|| {
                Outcome::BadInput(format!(
                    "--method {name}: not a Runge-Kutta method (for the BDF family ask for bdf1..bdf6; `bdf` expands to bdf1..bdf5)"
                ))
            }),
        _ => Err(Outcome::BadInput(format!("--method {name}: not a Runge-Kutta method"))),
    }
}

fn analyse(name: &str, s: &Subject) -> Row {
    match s {
        Subject::Rk(a, b, order) => {
            let st = stiffness(a, b);
            Row {
                name: name.to_string(),
                order: *order,
                stages: b.len(),
                real: if st.a_stable {
                    None
                } else {
                    real_interval_ab(a, b)
                },
                imag: if st.a_stable {
                    None
                } else {
                    imag_interval_ab(a, b)
                },
                a_stable: st.a_stable,
                l_stable: st.l_stable,
                alpha: None,
            }
        }
        Subject::Bdf(k) => {
            let alpha = bdf_alpha_degrees(*k);
            let a_stable = alpha.is_some_and(|a| (a - 90.0).abs() < 1e-6);
            Row {
                name: name.to_string(),
                order: *k as u32,
                stages: 1,
                real: None,
                imag: None,
                a_stable,
                // BDF's R(∞) is 0 (the locus never reaches ∞): L-stable where A-stable.
                l_stable: a_stable,
                alpha,
            }
        }
    }
}

/// Runs `tangent study ...`.
pub fn run(study: Study) -> Result<(), Outcome> {
    match study {
        Study::Stability(a) => stability(*a),
        Study::Convergence(a) => convergence(*a),
        Study::WorkPrecision(a) => work_precision(*a),
        Study::Stiffness(a) => stiffness_study(*a),
        Study::Drift(a) => drift_study(*a),
        Study::Lecture(a) => lecture(*a),
    }
}

/// Fixed-step trajectory of `f` with `method` at every step.
fn trajectory(
    method: &str,
    f: fn(f64, &Vec<f64>, &mut Vec<f64>),
    y0: &[f64],
    t1: f64,
    h: f64,
) -> Result<ode::Solution<f64, Vec<f64>>, Outcome> {
    let m = ode::Method::by_name(method).map_err(|e| Outcome::BadInput(e.to_string()))?;
    let opts = if m.is_adaptive() {
        ode::Options::tol(1e-12, 1e-12)
    } else {
        ode::Options::fixed(h)
    };
    let out = if m.is_adaptive() {
        ode::Output::every(0.0, t1, t1 / 500.0).map_err(|e| Outcome::BadInput(e.to_string()))?
    } else {
        ode::Output::Steps
    };
    ode::solve(
        &mut ode::Problem::from_system(f, 0.0, t1, y0.to_vec()),
        m,
        &opts.clone().with_output(out),
    )
    .map_err(|e| Outcome::of(&e.error, e.error.to_string()))
}

/// A lecture figure: title, axis labels, named series, legend position.
type Figure = (
    String,
    &'static str,
    &'static str,
    Vec<(String, Vec<(f64, f64)>)>,
    SeriesLabelPosition,
);

fn lecture(a: LectureArgs) -> Result<(), Outcome> {
    fn rotation(_t: f64, y: &Vec<f64>, d: &mut Vec<f64>) {
        d[0] = -y[1];
        d[1] = y[0];
    }
    fn decay(_t: f64, y: &Vec<f64>, d: &mut Vec<f64>) {
        d[0] = -y[0];
    }
    fn pendulum(_t: f64, y: &Vec<f64>, d: &mut Vec<f64>) {
        d[0] = y[1];
        d[1] = -y[0].sin();
    }
    let xy = |s: &ode::Solution<f64, Vec<f64>>, i: usize, j: usize| -> Vec<(f64, f64)> {
        s.y.iter().map(|y| (y[i], y[j])).collect()
    };
    let ty = |s: &ode::Solution<f64, Vec<f64>>, i: usize| -> Vec<(f64, f64)> {
        s.t.iter().zip(&s.y).map(|(t, y)| (*t, y[i])).collect()
    };
    // Each figure puts its legend over a region its curves leave empty.
    let (title, xl, yl, series, legend): Figure = match a.figure.as_str() {
        "spiral" => {
            let h = 0.1;
            let t1 = 4.0 * std::f64::consts::PI;
            let circle: Vec<(f64, f64)> = (0..=400)
                .map(|i| {
                    let th = std::f64::consts::TAU * i as f64 / 400.0;
                    (th.cos(), th.sin())
                })
                .collect();
            let mut s = vec![("exact (unit circle)".to_string(), circle)];
            for m in ["euler", "midpoint", "rk4"] {
                s.push((
                    format!("{m}, h = {h}"),
                    xy(&trajectory(m, rotation, &[1.0, 0.0], t1, h)?, 0, 1),
                ));
            }
            (
                "The rotation field (x, y)' = (-y, x) over two turns: Euler spirals out".into(),
                "x",
                "y",
                s,
                SeriesLabelPosition::UpperRight,
            )
        }
        "decay" => {
            let mut s = vec![(
                "exact e^(-kt)".to_string(),
                (0..=200)
                    .map(|i| {
                        let t = 10.0 * i as f64 / 200.0;
                        (t, (-t).exp())
                    })
                    .collect(),
            )];
            for h in [0.5, 1.5, 2.5] {
                s.push((
                    format!("Euler, h = {h}/k"),
                    ty(&trajectory("euler", decay, &[1.0], 10.0, h)?, 0),
                ));
            }
            (
                "x' = -kx (k = 1): Euler decays, oscillates, or blows up with h".into(),
                "t",
                "x",
                s,
                SeriesLabelPosition::UpperLeft,
            )
        }
        _ => {
            let t1 = 20.0;
            let y0 = [2.0, 0.0];
            let mut s = vec![(
                "dop853, rtol 1e-12".to_string(),
                ty(&trajectory("dop853", pendulum, &y0, t1, 0.0)?, 0),
            )];
            for m in ["midpoint", "heun"] {
                s.push((
                    format!("{m}, h = 0.5"),
                    ty(&trajectory(m, pendulum, &y0, t1, 0.5)?, 0),
                ));
            }
            (
                "Pendulum θ'' = -sin θ, θ(0) = 2: midpoint against heun (trapezoid)".into(),
                "t",
                "θ",
                s,
                // Over t ≈ 2.5..6.5, θ > 0.8, where the curves are in their first trough.
                SeriesLabelPosition::Coordinate(140, 70),
            )
        }
    };
    crate::plot::lines(&a.plot, &title, xl, yl, &series, legend).map_err(Outcome::BadInput)?;
    println!("wrote {}", a.plot.display());
    Ok(())
}

fn drift_study(a: DriftArgs) -> Result<(), Outcome> {
    use crate::solve_cmd::bad;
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
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({"problem": p.name, "runs": v}))
                .unwrap_or_default()
        );
    } else {
        let names: Vec<&str> = results
            .first()
            .map(|d| d.drift.iter().map(|x| x.0).collect())
            .unwrap_or_default();
        println!("method,t,{}", names.join(","));
        for d in &results {
            for (k, t) in d.t.iter().enumerate() {
                let vals: Vec<String> = d.drift.iter().map(|x| format!("{}", x.1[k])).collect();
                println!("{},{},{}", d.method, t, vals.join(","));
            }
        }
    }
    if let Some(path) = &a.plot {
        let series: Vec<(String, Vec<(f64, f64)>)> = results
            .iter()
            .flat_map(|d| {
                d.drift.iter().map(move |(name, vals)| {
                    (
                        format!("{} {}", d.method, name.replace('_', " ")),
                        d.t.iter().copied().zip(vals.iter().copied()).collect(),
                    )
                })
            })
            .collect();
        crate::plot::loglog(
            path,
            &format!("invariant drift on {} over {} periods", p.name, a.periods),
            "t",
            "relative drift |ΔI/I0|",
            &series,
            // The band between the drifting and the conserving methods is empty.
            SeriesLabelPosition::MiddleRight,
        )
        .map_err(Outcome::BadInput)?;
    }
    Ok(())
}

fn stiffness_study(a: StiffnessArgs) -> Result<(), Outcome> {
    use crate::solve_cmd::bad;
    use ode::analysis::stiffness::profile;
    let m = ode::Method::by_name(&a.method).map_err(|e| bad(e.to_string()))?;
    if !m.is_adaptive() {
        return Err(bad(format!(
            "--method {}: the profile needs an adaptive explicit method",
            a.method
        )));
    }
    let opts = ode::Options::tol(a.rtol, a.atol);
    let failed = |e: ode::SolveError| Outcome::of(&e, e.to_string());
    let r = a.input.resolve()?;
    let name = r.name.clone();
    let prof =
        profile(m, r.system(), r.system(), r.t0, r.y0.clone(), r.t1, &opts).map_err(failed)?;
    if a.format == "json" {
        let doc = serde_json::json!({
            "problem": name, "method": prof.method, "stability_boundary": prof.boundary,
            "stiff_fraction": prof.stiff_fraction(),
            "t": prof.points.iter().map(|p| p.t).collect::<Vec<_>>(),
            "h": prof.points.iter().map(|p| p.h).collect::<Vec<_>>(),
            "lambda": prof.points.iter().map(|p| p.lambda).collect::<Vec<_>>(),
            "h_lambda": prof.points.iter().map(|p| p.h_lambda).collect::<Vec<_>>(),
            "stability_limited": prof.points.iter().map(|p| p.stability_limited).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
    } else {
        println!("t,h,lambda,h_lambda,stability_limited");
        for p in &prof.points {
            println!(
                "{},{},{},{},{}",
                p.t, p.h, p.lambda, p.h_lambda, p.stability_limited
            );
        }
    }
    if let Some(path) = &a.plot {
        let pts: Vec<(f64, f64)> = prof.points.iter().map(|p| (p.t, p.h_lambda)).collect();
        crate::plot::semilogy_with_level(
            path,
            &format!(
                "stiffness of {name} for {}: {:.0}% of steps stability-limited",
                prof.method,
                100.0 * prof.stiff_fraction()
            ),
            "t",
            "h·|λ| (estimated)",
            ("h·|λ| per accepted step", &pts),
            (
                &format!("stability boundary {:.3}", prof.boundary),
                prof.boundary,
            ),
        )
        .map_err(Outcome::BadInput)?;
    }
    Ok(())
}

fn work_precision(a: WorkPrecisionArgs) -> Result<(), Outcome> {
    use crate::solve_cmd::bad;
    use ode::analysis::work_precision::study;
    if a.rtols.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(bad("--rtols: every tolerance must be finite and > 0"));
    }
    if a.steps.contains(&0) {
        return Err(bad("--steps: step counts must be at least 1"));
    }
    if !(a.budget.is_finite() && a.budget >= 0.0) {
        return Err(bad("--budget must be finite and >= 0"));
    }
    let methods: Vec<ode::Method> = a
        .methods
        .iter()
        .map(|n| ode::Method::by_name(n.trim()).map_err(|e| bad(e.to_string())))
        .collect::<Result<_, _>>()?;
    let total: usize = methods
        .iter()
        .map(|m| {
            if m.is_adaptive() {
                a.rtols.len()
            } else {
                a.steps.len()
            }
        })
        .sum();
    let bar = indicatif::ProgressBar::new(total as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} runs {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let tick = |d: usize, _t: usize| bar.set_position(d as u64);
    let no_ref = |e: ode::SolveError| Outcome::of(&e, format!("reference solution: {e}"));
    let r = a.input.resolve()?;
    let refr = r.reference().map_err(no_ref)?;
    // The non-stiff built-ins of 4 and 28 unknowns (AREN, KEPLER, PLEI) run on static
    // arrays, as the library's own benches do: on a Vec, and through the dispatch over
    // typed equations, an f evaluation of AREN cost 75 ns against 45.
    let runs = match (&r.kind, r.y0.len()) {
        (Kind::Builtin(p), 4) => study(
            &methods,
            || p.full_system(),
            r.t0,
            &fixed::<4>(&r.y0),
            r.t1,
            r.eta,
            &a.rtols,
            &a.steps,
            &refr,
            a.budget,
            tick,
        ),
        (Kind::Builtin(p), 28) => study(
            &methods,
            || p.full_system(),
            r.t0,
            &fixed::<28>(&r.y0),
            r.t1,
            r.eta,
            &a.rtols,
            &a.steps,
            &refr,
            a.budget,
            tick,
        ),
        _ => study(
            &methods,
            || r.system(),
            r.t0,
            &r.y0,
            r.t1,
            r.eta,
            &a.rtols,
            &a.steps,
            &refr,
            a.budget,
            tick,
        ),
    };
    let (name, source) = (r.name.clone(), refr.source);
    bar.finish_and_clear();
    if a.format == "none" {
        // Plot only (tangent demo).
    } else if a.format == "json" {
        let rows: Vec<serde_json::Value> = runs
            .iter()
            .map(|r| {
                let num = |x: f64| if x.is_finite() { Some(x) } else { None };
                serde_json::json!({
                    "method": r.method, "rtol": r.rtol, "atol": r.atol, "h": r.h,
                    "error": num(r.error), "error_l2": num(r.error_l2),
                    "wall_seconds": num(r.wall_seconds), "rhs_evals": r.rhs_evals, "status": r.status,
                })
            })
            .collect();
        let doc = serde_json::json!({"problem": name, "reference": source, "runs": rows});
        println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
    } else {
        println!("method,rtol,atol,h,error,error_l2,wall_seconds,rhs_evals,status");
        let f = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v}"));
        for r in &runs {
            println!(
                "{},{},{},{},{},{},{},{},{}",
                r.method,
                f(r.rtol),
                f(r.atol),
                f(r.h),
                r.error,
                r.error_l2,
                r.wall_seconds,
                r.rhs_evals,
                r.status
            );
        }
    }
    if let Some(path) = &a.plot {
        let mut names: Vec<&str> = runs.iter().map(|r| r.method).collect();
        names.dedup();
        let ok = |r: &&ode::analysis::work_precision::Run| r.status == "ok";
        let by_time: Vec<(String, Vec<(f64, f64)>)> = names
            .iter()
            .map(|n| {
                (
                    n.to_string(),
                    runs.iter()
                        .filter(|r| r.method == *n)
                        .filter(ok)
                        .map(|r| (r.wall_seconds, r.error))
                        .collect(),
                )
            })
            .collect();
        let by_evals: Vec<(String, Vec<(f64, f64)>)> = names
            .iter()
            .map(|n| {
                (
                    n.to_string(),
                    runs.iter()
                        .filter(|r| r.method == *n)
                        .filter(ok)
                        .map(|r| (r.rhs_evals as f64, r.error))
                        .collect(),
                )
            })
            .collect();
        crate::plot::loglog_pair(
            path,
            &format!("work-precision on {name} (reference: {source})"),
            ("wall time per solve [s]", &by_time),
            ("rhs evaluations", &by_evals),
            "end-point error",
        )
        .map_err(Outcome::BadInput)?;
    }
    Ok(())
}

/// A state of N numbers as a static array.
fn fixed<const N: usize>(y: &[f64]) -> [f64; N] {
    let mut a = [0.0; N];
    a.copy_from_slice(y);
    a
}

fn convergence(a: ConvergenceArgs) -> Result<(), Outcome> {
    use crate::solve_cmd::bad;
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
    let r = a.input.resolve()?;
    let reference = r.reference.as_ref().map(|(v, eta)| (v.as_slice(), *eta));
    let mut results = Vec::new();
    for m in &methods {
        results.push(
            convergence(*m, || r.system(), r.t0, &r.y0, r.t1, reference, &steps)
                .map_err(|e| failed(m, e))?,
        );
    }
    let title = format!("convergence on {}", r.name);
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
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    } else {
        println!("method,h,error,rhs_evals,observed_order");
        for c in &results {
            for p in &c.points {
                println!(
                    "{},{},{},{},{}",
                    c.method, p.h, p.error, p.rhs_evals, c.observed_order
                );
            }
        }
    }
    if let Some(path) = &a.plot {
        let series: Vec<(String, Vec<(f64, f64)>)> = results
            .iter()
            .map(|c| {
                (
                    format!(
                        "{} (observed {:.2}, claimed {})",
                        c.method, c.observed_order, c.claimed_order
                    ),
                    c.points.iter().map(|p| (p.h, p.error)).collect(),
                )
            })
            .collect();
        crate::plot::loglog(
            path,
            &format!("{title}: error against step size ({source})"),
            "step size h",
            "error",
            &series,
            SeriesLabelPosition::LowerRight,
        )
        .map_err(Outcome::BadInput)?;
    }
    Ok(())
}

fn stability(a: StabilityArgs) -> Result<(), Outcome> {
    // `bdf` (the variable-order method) stands for the formulas it uses, BDF1..BDF5.
    let names: Vec<String> = a
        .method
        .iter()
        .flat_map(|n| match n.trim() {
            "bdf" => (1..=5).map(|k| format!("bdf{k}")).collect::<Vec<_>>(),
            other => vec![other.to_string()],
        })
        .collect();
    let subjects: Vec<(String, Subject)> = names
        .iter()
        .map(|n| subject(n).map(|s| (n.clone(), s)))
        .collect::<Result<_, _>>()?;
    let rows: Vec<Row> = subjects.iter().map(|(n, s)| analyse(n, s)).collect();
    if a.format == "none" {
        // Plot only (tangent demo).
    } else if a.format == "json" {
        let v: Vec<serde_json::Value> = rows
            .iter()
            .map(|r| {
                let mut o = serde_json::json!({
                    "name": r.name, "order": r.order, "stages": r.stages,
                    "real_interval": r.real, "imag_interval": r.imag,
                    "a_stable": r.a_stable, "l_stable": r.l_stable,
                });
                if let Some(al) = r.alpha {
                    o["alpha_degrees"] = al.into();
                }
                o
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    } else {
        println!("name,order,stages,real_interval,imag_interval,a_stable,l_stable,alpha_degrees");
        let f = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v}"));
        for r in &rows {
            println!(
                "{},{},{},{},{},{},{},{}",
                r.name,
                r.order,
                r.stages,
                f(r.real),
                f(r.imag),
                r.a_stable,
                r.l_stable,
                f(r.alpha)
            );
        }
    }
    if let Some(p) = &a.plot {
        plot_regions(p, &subjects, &rows).map_err(Outcome::BadInput)?;
    }
    Ok(())
}

fn plot_regions(
    path: &std::path::Path,
    subjects: &[(String, Subject)],
    rows: &[Row],
) -> Result<(), String> {
    crate::plot::render!(path, (1000, 800), |root| draw(root, subjects, rows))
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    subjects: &[(String, Subject)],
    rows: &[Row],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: &dyn std::fmt::Display| x.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    // Frame the most negative real interval (or a BDF locus) with some margin.
    let left = rows
        .iter()
        .filter_map(|r| r.real)
        .filter(|x| x.is_finite())
        .fold(-3.0f64, f64::min)
        - 1.0;
    // With only A-stable methods the interesting part (where they are unstable) lies to
    // the right: widen the frame there.
    let all_a = rows.iter().all(|r| r.a_stable && r.alpha.is_none());
    let (x0, x1, y0, y1) = if all_a {
        (-4.0, 12.0, -8.0, 8.0)
    } else {
        (left.max(-12.0), 3.0, -4.5, 4.5)
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Stability regions |R(z)| ≤ 1 (BDF: outside its boundary locus)",
            ("sans-serif", 24),
        )
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("Re z = Re hλ")
        .y_desc("Im z")
        .label_style(("sans-serif", 18))
        .draw()
        .map_err(|x| e(&x))?;
    let (nx, ny) = (400usize, 360usize);
    let (dx, dy) = ((x1 - x0) / nx as f64, (y1 - y0) / ny as f64);
    for (k, ((name, s), row)) in subjects.iter().zip(rows).enumerate() {
        let color = Palette99::pick(k).to_rgba();
        match s {
            Subject::Rk(a, b, _) => {
                // Boundary |R| = 1: cells where |R| − 1 changes sign against a neighbour.
                let inside =
                    |x: f64, y: f64| stability_function_ab(a, b, C::new(x, y)).norm() <= 1.0;
                let mut pts = Vec::new();
                for i in 0..nx {
                    for j in 0..ny {
                        let (x, y) = (x0 + i as f64 * dx, y0 + j as f64 * dy);
                        let here = inside(x, y);
                        if here != inside(x + dx, y) || here != inside(x, y + dy) {
                            pts.push((x + 0.5 * dx, y + 0.5 * dy));
                        }
                    }
                }
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 1, color.filled())))
                    .map_err(|x| e(&x))?
                    .label(label(name, row))
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 18, y + 5)], color.filled())
                    });
                if let Some(r) = row.real.filter(|r| r.is_finite()) {
                    chart
                        .draw_series([Cross::new((r, 0.0), 6, color.stroke_width(2))])
                        .map_err(|x| e(&x))?;
                }
                if let Some(im) = row.imag {
                    chart
                        .draw_series([
                            TriangleMarker::new((0.0, im), 6, color.filled()),
                            TriangleMarker::new((0.0, -im), 6, color.filled()),
                        ])
                        .map_err(|x| e(&x))?;
                }
            }
            Subject::Bdf(k) => {
                let locus: Vec<(f64, f64)> = (0..=2000)
                    .map(|i| bdf_boundary(*k, std::f64::consts::TAU * i as f64 / 2000.0))
                    .map(|z| (z.re, z.im))
                    .collect();
                chart
                    .draw_series(LineSeries::new(locus, color.stroke_width(2)))
                    .map_err(|x| e(&x))?
                    .label(label(name, row))
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 18, y + 5)], color.filled())
                    });
            }
        }
    }
    chart
        .draw_series(LineSeries::new([(x0, 0.0), (x1, 0.0)], BLACK.mix(0.4)))
        .map_err(|x| e(&x))?;
    chart
        .draw_series(LineSeries::new([(0.0, y0), (0.0, y1)], BLACK.mix(0.4)))
        .map_err(|x| e(&x))?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 17))
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

fn label(name: &str, r: &Row) -> String {
    match (r.alpha, r.real, r.imag) {
        (Some(a), _, _) => format!("{name}: A({a:.2}°)"),
        (None, Some(x), Some(y)) => format!("{name}: real {x:.4}, imag ±{y:.4}"),
        (None, Some(x), None) => format!("{name}: real {x:.4}"),
        _ if r.l_stable => format!("{name}: A- and L-stable"),
        _ if r.a_stable => format!("{name}: A-stable, not L-stable"),
        _ => name.to_string(),
    }
}
