//! `tangent solve`: equations typed as text, a built-in problem, or a TOML problem file.

use crate::cmd::problem::{bad, ProblemArgs};
use crate::Outcome;
use clap::Args;
use ode::{Method, Options, Output, Solution};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;
use tangent_expr::excerpt;

/// Arguments of `tangent solve`.
#[derive(Args, Debug, Default)]
pub struct SolveArgs {
    /// A problem file (TOML) with equations, init, params, t0, t1, method, rtol, atol, h.
    pub file: Option<PathBuf>,
    /// The problem: --problem, or --eq with --init and --param, over --t0..--t1.
    #[command(flatten)]
    pub input: ProblemArgs,
    /// Method name (see `tangent methods`); `auto` starts with dopri5 and switches to a
    /// stiff method (and back) when stiffness is detected.
    #[arg(long)]
    pub method: Option<String>,
    /// Fixed step (or the first step of an adaptive method).
    #[arg(long, allow_hyphen_values = true)]
    pub h: Option<f64>,
    /// Relative tolerance (default 1e-6).
    #[arg(long, allow_hyphen_values = true)]
    pub rtol: Option<f64>,
    /// Absolute tolerance (default 1e-9).
    #[arg(long, allow_hyphen_values = true)]
    pub atol: Option<f64>,
    /// Output at these times (comma-separated), from dense output.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub at: Option<Vec<f64>>,
    /// Output every DT from t0 to t1, from dense output.
    #[arg(long, allow_hyphen_values = true)]
    pub every: Option<f64>,
    /// Output at every accepted step.
    #[arg(long)]
    pub steps: bool,
    /// Output format.
    #[arg(long, default_value = "csv", value_parser = ["csv", "json"])]
    pub format: String,
    /// Write the output to FILE instead of stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Plot the solution into FILE.png or FILE.svg.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Phase portrait of X against Y instead of components against t.
    #[arg(long)]
    pub phase: Option<String>,
    /// Attempted steps before the solve fails (default 1000000).
    #[arg(long = "max-steps")]
    pub max_steps: Option<usize>,
    /// The largest step any method may take (default: the whole span).
    #[arg(long = "max-step", allow_hyphen_values = true)]
    pub max_step: Option<f64>,
    /// An event "EXPR[; rising|falling][; terminal]" (repeatable): where EXPR of the
    /// state, parameters and t crosses 0, only upwards or downwards if so marked,
    /// ending the solve there if terminal. Hits go to stderr (CSV) or "events" (JSON).
    #[arg(long = "event", allow_hyphen_values = true)]
    pub events: Vec<String>,
    /// With algebraic equations (0 = EXPR): compute the algebraic variables' initial
    /// values from the differential ones (Newton, from the --init values) instead of
    /// refusing initial values that miss the equations.
    #[arg(long = "consistent-init")]
    pub consistent_init: bool,
    /// Times where the right-hand side jumps (comma-separated, inside the span): each
    /// method ends a step at each and restarts after it instead of stepping across
    /// (default: none, or a built-in problem's own).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub stops: Option<Vec<f64>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ProblemFile {
    equations: Option<Vec<String>>,
    problem: Option<String>,
    init: Option<BTreeMap<String, f64>>,
    params: Option<BTreeMap<String, f64>>,
    t0: Option<f64>,
    t1: Option<f64>,
    method: Option<String>,
    rtol: Option<f64>,
    atol: Option<f64>,
    h: Option<f64>,
    max_steps: Option<usize>,
    max_step: Option<f64>,
    events: Option<Vec<String>>,
    consistent_init: Option<bool>,
    stops: Option<Vec<f64>>,
}

/// Runs `tangent solve`.
pub fn run(mut a: SolveArgs) -> Result<(), Outcome> {
    let mut file = ProblemFile::default();
    if let Some(path) = &a.file {
        let text = super::read_input(path)?;
        file = toml::from_str(&text).map_err(|e| {
            bad(format!(
                "{}: {}",
                path.display(),
                super::toml_error(&text, &e)
            ))
        })?;
    }
    let mut input = a.input.clone();
    if let Some(fe) = file.equations.take() {
        if !input.eq.is_empty() {
            return Err(bad(
                "equations given both in the problem file and with --eq",
            ));
        }
        input.eq = fe;
    }
    input.problem = input.problem.or(file.problem.take());
    input.t0 = input.t0.or(file.t0);
    input.t1 = input.t1.or(file.t1);
    // TOML reads nan and inf as floats: refuse them here, as the flags' values are.
    let finite = |m: &Option<BTreeMap<String, f64>>, what: &str| {
        m.iter()
            .flatten()
            .map(|(k, &v)| {
                if v.is_finite() {
                    Ok((k.clone(), v))
                } else {
                    Err(bad(format!("problem file: {what}.{k} = {v} is not finite")))
                }
            })
            .collect::<Result<Vec<_>, Outcome>>()
    };
    let (init, params) = (finite(&file.init, "init")?, finite(&file.params, "params")?);
    a.method = a.method.or(file.method.take());
    a.rtol = a.rtol.or(file.rtol);
    a.atol = a.atol.or(file.atol);
    a.h = a.h.or(file.h);
    a.max_steps = a.max_steps.or(file.max_steps);
    a.max_step = a.max_step.or(file.max_step);
    a.consistent_init |= file.consistent_init.unwrap_or(false);
    a.stops = a.stops.take().or(file.stops.take());
    if let Some(fe) = file.events.take() {
        // The file's events first, then the flags'.
        a.events.splice(0..0, fe);
    }

    let method_name = a.method.clone().unwrap_or_else(|| "auto".into());
    let method = Method::by_name(&method_name).map_err(|e| bad(e.to_string()))?;

    let mut opts = Options::<f64>::default();
    if let Some(r) = a.rtol {
        opts.tol.rtol = r;
    }
    if let Some(at) = a.atol {
        opts.tol.atol = ode::Atol::Scalar(at);
    }
    if let Some(n) = a.max_steps {
        opts.steps.max_steps = n;
    }
    opts.steps.h_max = a.max_step;
    opts.consistent_initialisation = a.consistent_init;
    if let Some(h) = a.h {
        if method.is_adaptive() {
            opts.steps.h0 = Some(h);
        } else {
            opts.steps.h = Some(h);
        }
    } else if !method.is_adaptive() {
        return Err(bad(format!(
            "method '{}' has fixed steps: give --h",
            method.name()
        )));
    }

    if let Some(p) = &a.plot {
        crate::plot::format_of(p).map_err(bad)?;
    }
    let r = input.resolve_with("solve", init, params)?;
    opts.stops = match &a.stops {
        Some(s) => s.clone(),
        None => r.stops(),
    };
    if let Some(h) = opts.steps.h {
        let span = (r.t1 - r.t0).abs();
        if h > span && span > 0.0 {
            return Err(bad(format!(
                "--h {}: a fixed step larger than the span |t1 - t0| = {}",
                ode::shortest(h),
                ode::shortest(span)
            )));
        }
    }
    let output = output_spec(&a, r.t0, r.t1)?;
    if let Output::At(ts) = &output {
        let values = ts.len().saturating_mul(r.y0.len() + 1);
        if values > MAX_OUTPUT_VALUES {
            return Err(bad(format!(
                "{} output times of {} values each: more than the {} numbers (about {} MB) \
                 a solve prints; use a larger --every or fewer --at times",
                ts.len(),
                r.y0.len() + 1,
                MAX_OUTPUT_VALUES,
                MAX_OUTPUT_VALUES * 8 / 1_000_000
            )));
        }
    }
    let events = a
        .events
        .iter()
        .enumerate()
        .map(|(k, spec)| r.typed_event(k + 1, spec))
        .collect::<Result<Vec<_>, _>>()?;
    let run = Run {
        a: &a,
        r: &r,
        events: &events,
        method,
        opts: &opts.with_output(output),
    };
    ode::by_size!(r.y0.len(), solve_on(&run))
}

/// A solve, resolved and checked.
struct Run<'a> {
    a: &'a SolveArgs,
    r: &'a super::problem::Resolved,
    events: &'a [super::problem::TypedEvent],
    method: Method,
    opts: &'a Options<f64>,
}

/// The solve on the state type S: a static array up to 8 unknowns ([`ode::by_size!`]),
/// so that a typed or built-in problem costs what the library costs on it.
fn solve_on<S: ode::FromSlice<f64>>(run: &Run<'_>) -> Result<(), Outcome> {
    let r = run.r;
    let start = Instant::now();
    let mut problem = ode::Problem::from_system(r.system(), r.t0, r.t1, S::from_slice(&r.y0))
        .events(run.events.iter().map(|e| r.event(e)));
    let res = ode::solve(&mut problem, run.method, run.opts);
    finish(run.a, &r.names, run.events, run.method.name(), res, start)
}

/// The events hit, as the JSON document's "events" list, and one line each on stderr
/// beside a CSV.
fn event_report<S: ode::State<f64>>(
    sol: &Solution<f64, S>, names: &[String], events: &[super::problem::TypedEvent],
) -> (serde_json::Value, String) {
    let mut list = Vec::new();
    let mut lines = String::new();
    for hit in &sol.events {
        let spec = events.get(hit.index).map_or("", |e| e.spec.as_str());
        let mut y = serde_json::Map::new();
        let mut values = Vec::new();
        for (n, v) in names.iter().zip(hit.y.as_slice()) {
            y.insert(n.clone(), (*v).into());
            values.push(format!("{n} = {}", ode::shortest(*v)));
        }
        list.push(serde_json::json!({"event": hit.index + 1, "spec": spec, "t": hit.t, "y": y}));
        lines += &format!(
            "event {} ({}) at t = {}: {}\n",
            hit.index + 1,
            excerpt(spec),
            ode::shortest(hit.t),
            values.join(", ")
        );
    }
    (list.into(), lines)
}

/// The most numbers (times and state values) a solve's output may hold: it is kept in
/// memory until written, about 8 bytes each and some 20 characters of text.
const MAX_OUTPUT_VALUES: usize = 20_000_000;

/// The failure's message, with the state variable named where it names a component.
fn described(e: &ode::SolveError, names: &[String]) -> String {
    use ode::SolveError::*;
    let index = match e {
        NonFiniteDerivative { index, .. }
        | NonFiniteState { index, .. }
        | NonFiniteInitial { index, .. }
        | ZeroErrorScale { index } => Some(*index),
        InconsistentInitial { component, .. } => *component,
        _ => None,
    };
    // The library's option names, as this command spells them.
    let text = e
        .to_string()
        .replace("raise max_steps", "raise --max-steps")
        .replace("(consistent initialisation)", "(--consistent-init)");
    match index.and_then(|i| names.get(i)) {
        Some(name) => format!("{text} [component {} is {name}]", index.unwrap_or(0)),
        None => text,
    }
}

fn output_spec(a: &SolveArgs, t0: f64, t1: f64) -> Result<Output<f64>, Outcome> {
    if !(t0.is_finite() && t1.is_finite()) {
        return Err(bad(format!("the time span [{t0}, {t1}] is not finite")));
    }
    let given = a.at.is_some() as u8 + a.every.is_some() as u8 + a.steps as u8;
    if given > 1 {
        return Err(bad("give at most one of --at, --every, --steps"));
    }
    if let Some(ts) = &a.at {
        return Ok(Output::At(ts.clone()));
    }
    if let Some(dt) = a.every {
        return Output::every(t0, t1, dt).map_err(|e| bad(format!("--every: {e}")));
    }
    if a.steps {
        return Ok(Output::Steps);
    }
    // A plot of the end point alone says nothing: sample 1000 points of the dense
    // output (smooth curves even where the method takes long steps).
    if a.plot.is_some() && t1 != t0 {
        return Output::every(t0, t1, (t1 - t0).abs() / 1000.0).map_err(|e| bad(e.to_string()));
    }
    Ok(Output::End)
}

fn finish<S: ode::State<f64>>(
    a: &SolveArgs, names: &[String], events: &[super::problem::TypedEvent], method: &str,
    res: Result<Solution<f64, S>, ode::Failure<f64, S>>, start: Instant,
) -> Result<(), Outcome> {
    let wall = start.elapsed().as_secs_f64();
    let (sol, err) = match res {
        Ok(s) => (s, None),
        Err(f) => {
            if f.error.kind() == ode::ErrorKind::BadInput {
                return Err(bad(described(&f.error, names)));
            }
            (f.partial, Some(f.error))
        }
    };
    let text = if a.format == "json" {
        let mut y = serde_json::Map::new();
        for (k, n) in names.iter().enumerate() {
            y.insert(
                n.clone(),
                sol.y
                    .iter()
                    .map(|v| v.as_slice()[k])
                    .collect::<Vec<f64>>()
                    .into(),
            );
        }
        let s = sol.stats;
        let mut doc = serde_json::json!({
            "status": if err.is_some() { "error" } else { "ok" },
            "method": method, "t": sol.t, "y": y,
            "stats": {"rhs_evals": s.rhs_evals, "jac_evals": s.jac_evals, "lu_decomps": s.lu_decomps,
                      "steps": s.steps, "accepted": s.accepted, "rejected": s.rejected,
                      "newton_iters": s.newton_iters, "newton_failures": s.newton_failures,
                      "switches": sol.switches.iter().map(|(t, m)| serde_json::json!({"t": t, "to": m})).collect::<Vec<_>>(),
                      "stiff_steps": s.stiff_steps, "wall_seconds": wall},
        });
        if !events.is_empty() {
            doc["events"] = event_report(&sol, names, events).0;
        }
        if let Some(e) = &err {
            doc["error"] = described(e, names).into();
        }
        serde_json::to_string(&doc).unwrap_or_default() + "\n"
    } else {
        let mut out = String::from("t");
        for n in names {
            out.push(',');
            out.push_str(n);
        }
        out.push('\n');
        for (t, y) in sol.t.iter().zip(&sol.y) {
            out.push_str(&ode::shortest(*t));
            for v in y.as_slice() {
                out.push(',');
                out.push_str(&ode::shortest(*v));
            }
            out.push('\n');
        }
        out
    };
    match &a.out {
        Some(p) => crate::output::write_bytes(p, text.as_bytes()).map_err(bad)?,
        None => crate::output::print(&text)?,
    }
    if a.format != "json" && !events.is_empty() {
        eprint!("{}", event_report(&sol, names, events).1);
    }
    if let Some(p) = &a.plot {
        let phase = match &a.phase {
            Some(s) => {
                let (x, y) = s
                    .split_once(',')
                    .ok_or_else(|| bad(format!("--phase '{s}': expected X,Y")))?;
                let idx = |v: &str| {
                    names.iter().position(|n| n == v.trim()).ok_or_else(|| {
                        bad(format!("--phase: '{}' is not a state variable", v.trim()))
                    })
                };
                Some((idx(x)?, idx(y)?))
            }
            None => None,
        };
        let series: Vec<(String, Vec<f64>)> = names
            .iter()
            .enumerate()
            .map(|(k, n)| (n.clone(), sol.y.iter().map(|v| v.as_slice()[k]).collect()))
            .collect();
        let title = match phase {
            Some((i, j)) => format!(
                "{method}: phase portrait, {} against {}",
                names[j], names[i]
            ),
            None => format!("{method}: {}", names.join(", ")),
        };
        crate::plot::plot(p, &title, &sol.t, &series, phase).map_err(Outcome::BadInput)?;
    }
    match err {
        Some(e) => Err(Outcome::SolverFailed(described(&e, names))),
        None => Ok(()),
    }
}
