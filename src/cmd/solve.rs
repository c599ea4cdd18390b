//! `tangent solve`: equations typed as text, a built-in problem, or a TOML problem file.

use crate::Outcome;
use clap::Args;
use ode::{Method, Options, Output, Solution};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;
use tangent_expr::Expr;

/// Arguments of `tangent solve`.
#[derive(Args, Debug, Default)]
pub struct SolveArgs {
    /// A problem file (TOML) with equations, init, params, t0, t1, method, rtol, atol, h.
    pub file: Option<PathBuf>,
    /// An equation "NAME' = EXPR" (repeatable; their order is the state order).
    #[arg(long = "eq")]
    pub eq: Vec<String>,
    /// Initial values NAME=VALUE[,NAME=VALUE...] (repeatable).
    #[arg(long)]
    pub init: Vec<String>,
    /// Named constants NAME=VALUE[,...] (repeatable).
    #[arg(long)]
    pub param: Vec<String>,
    /// Start time (default 0, or the problem's).
    #[arg(long, allow_hyphen_values = true)]
    pub t0: Option<f64>,
    /// End time (required with --eq; default the problem's); t1 < t0 integrates backward.
    #[arg(long, allow_hyphen_values = true)]
    pub t1: Option<f64>,
    /// A built-in reference problem (aren, plei, decay, rotation, oscillator).
    #[arg(long)]
    pub problem: Option<String>,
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
}

pub(crate) fn bad(m: impl Into<String>) -> Outcome {
    Outcome::BadInput(m.into())
}

/// Parses `NAME=VALUE,NAME=VALUE` lists, refusing duplicates.
pub(crate) fn assignments(
    items: &[String], what: &str, into: &mut Vec<(String, f64)>,
) -> Result<(), Outcome> {
    for item in items {
        for part in item.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (name, value) = part
                .split_once('=')
                .ok_or_else(|| bad(format!("--{what} '{part}': expected NAME=VALUE")))?;
            let name = name.trim().to_string();
            let v: f64 = value.trim().parse().map_err(|_| {
                bad(format!(
                    "--{what} {name}: '{}' is not a number",
                    value.trim()
                ))
            })?;
            if !v.is_finite() {
                return Err(bad(format!("--{what} {name} = {v} is not finite")));
            }
            if into.iter().any(|(n, _)| *n == name) {
                return Err(bad(format!("--{what}: {name} is given twice")));
            }
            into.push((name, v));
        }
    }
    Ok(())
}

/// Equations compiled against the symbol table [state..., params..., t].
pub(crate) struct Typed {
    pub(crate) names: Vec<String>,
    exprs: Vec<Expr>,
    params: Vec<f64>,
}

impl Typed {
    pub(crate) fn new(eqs: &[String], params: &[(String, f64)]) -> Result<Self, Outcome> {
        let mut names = Vec::new();
        let mut rhs = Vec::new();
        for (k, eq) in eqs.iter().enumerate() {
            let (lhs, r) = eq.split_once('=').ok_or_else(|| {
                bad(format!(
                    "equation {} \"{eq}\": expected NAME' = EXPR",
                    k + 1
                ))
            })?;
            let lhs = lhs.trim();
            let name = lhs.strip_suffix('\'').map(str::trim).unwrap_or("");
            if name.is_empty()
                || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                || name.starts_with(|c: char| c.is_ascii_digit())
            {
                return Err(bad(format!(
                    "equation {} \"{eq}\": the left side must be NAME' (got '{lhs}')",
                    k + 1
                )));
            }
            if names.iter().any(|n| n == name) {
                return Err(bad(format!(
                    "equation {} \"{eq}\": {name}' is defined twice",
                    k + 1
                )));
            }
            if name == "t" || name == "pi" {
                return Err(bad(format!(
                    "equation {} \"{eq}\": '{name}' is reserved",
                    k + 1
                )));
            }
            names.push(name.to_string());
            rhs.push((eq.clone(), r.to_string(), lhs.len() + 1));
        }
        for (p, _) in params {
            if names.iter().any(|n| n == p) {
                return Err(bad(format!("--param {p}: {p} is also a state variable")));
            }
        }
        let mut table: Vec<&str> = names.iter().map(String::as_str).collect();
        table.extend(params.iter().map(|(n, _)| n.as_str()));
        table.push("t");
        let mut exprs = Vec::new();
        for (k, (eq, r, offset)) in rhs.iter().enumerate() {
            let e = Expr::parse(r, &table).map_err(|e| {
                bad(format!(
                    "equation {} \"{eq}\": {} at column {} (token '{}')",
                    k + 1,
                    e.message,
                    e.position + offset + 1,
                    e.token
                ))
            })?;
            exprs.push(e);
        }
        Ok(Self {
            names,
            exprs,
            params: params.iter().map(|p| p.1).collect(),
        })
    }

    /// The initial state from NAME=VALUE pairs: every state variable needs one, and
    /// every name must be a state variable.
    pub(crate) fn initial_state(&self, init: &[(String, f64)]) -> Result<Vec<f64>, Outcome> {
        for (n, _) in init {
            if !self.names.contains(n) {
                return Err(bad(format!(
                    "--init {n}: '{n}' is not a state variable (have: {})",
                    self.names.join(", ")
                )));
            }
        }
        self.names
            .iter()
            .map(|n| {
                init.iter()
                    .find(|(k, _)| k == n)
                    .map(|(_, v)| *v)
                    .ok_or_else(|| {
                        bad(format!(
                            "missing initial value for '{n}' (add --init {n}=VALUE)"
                        ))
                    })
            })
            .collect()
    }

    /// The equations as an [`ode::System`] with their symbolic Jacobian (each ∂fᵢ/∂xⱼ
    /// differentiated and simplified once; entries that vanish identically form the
    /// sparsity pattern), and autonomy read off whether `t` occurs.
    pub(crate) fn jacobian_system(&self) -> TypedSystem<'_> {
        let n = self.names.len();
        let tslot = n + self.params.len();
        let mut entries = Vec::new();
        let mut dexprs = Vec::new();
        for j in 0..n {
            for (i, e) in self.exprs.iter().enumerate() {
                if e.uses(j) {
                    let d = e.derivative(j);
                    if !matches!(d, Expr::Num(v) if v == 0.0) {
                        entries.push((i, j));
                        dexprs.push(d);
                    }
                }
            }
        }
        let mut slots = vec![0.0; tslot + 1];
        slots[n..tslot].copy_from_slice(&self.params);
        TypedSystem {
            typed: self,
            pattern: ode::Sparsity::from_entries(n, &entries).ok(),
            entries,
            dexprs,
            slots,
            autonomous: !self.exprs.iter().any(|e| e.uses(tslot)),
        }
    }
}

/// Typed equations with their symbolic Jacobian, for the implicit methods.
pub(crate) struct TypedSystem<'a> {
    typed: &'a Typed,
    /// (row, col) of each non-zero entry, column by column (the pattern's order).
    entries: Vec<(usize, usize)>,
    dexprs: Vec<Expr>,
    pattern: Option<ode::Sparsity>,
    slots: Vec<f64>,
    autonomous: bool,
}

impl TypedSystem<'_> {
    fn load(&mut self, t: f64, x: &[f64]) {
        let n = x.len();
        self.slots[..n].copy_from_slice(x);
        let last = self.slots.len() - 1;
        self.slots[last] = t;
    }
}

impl ode::System<f64, Vec<f64>> for TypedSystem<'_> {
    fn rhs(&mut self, t: f64, x: &Vec<f64>, dx: &mut Vec<f64>) {
        self.load(t, x);
        for (d, e) in dx.iter_mut().zip(&self.typed.exprs) {
            *d = e.eval(&self.slots);
        }
    }
    fn jacobian(&mut self, t: f64, x: &Vec<f64>, jac: &mut [f64]) -> bool {
        self.load(t, x);
        let n = x.len();
        for (&(i, j), d) in self.entries.iter().zip(&self.dexprs) {
            jac[j * n + i] = d.eval(&self.slots);
        }
        true
    }
    fn is_autonomous(&self) -> bool {
        self.autonomous
    }
    fn sparsity(&self) -> Option<ode::Sparsity> {
        self.pattern.clone()
    }
    fn sparse_jacobian(&mut self, t: f64, x: &Vec<f64>, values: &mut [f64]) -> bool {
        if self.pattern.is_none() {
            return false;
        }
        // `entries` is column by column with rows increasing within a column (the loop
        // order above), which is the pattern's own order.
        self.load(t, x);
        for (v, d) in values.iter_mut().zip(&self.dexprs) {
            *v = d.eval(&self.slots);
        }
        true
    }
}

/// Runs `tangent solve`.
pub fn run(mut a: SolveArgs) -> Result<(), Outcome> {
    let mut file = ProblemFile::default();
    if let Some(path) = &a.file {
        let text =
            std::fs::read_to_string(path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
        file = toml::from_str(&text).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    }
    let mut eqs = a.eq.clone();
    if let Some(fe) = file.equations.take() {
        if !eqs.is_empty() {
            return Err(bad(
                "equations given both in the problem file and with --eq",
            ));
        }
        eqs = fe;
    }
    let problem_name = a.problem.clone().or(file.problem.take());
    // TOML reads nan and inf as floats: refuse them here, as the flags' values are.
    let finite = |m: &BTreeMap<String, f64>, what: &str| -> Result<Vec<(String, f64)>, Outcome> {
        m.iter()
            .map(|(k, &v)| {
                if v.is_finite() {
                    Ok((k.clone(), v))
                } else {
                    Err(bad(format!("problem file: {what}.{k} = {v} is not finite")))
                }
            })
            .collect()
    };
    let mut init = match &file.init {
        Some(m) => finite(m, "init")?,
        None => Vec::new(),
    };
    assignments(&a.init, "init", &mut init)?;
    let mut params = match &file.params {
        Some(m) => finite(m, "params")?,
        None => Vec::new(),
    };
    assignments(&a.param, "param", &mut params)?;
    a.method = a.method.or(file.method.take());
    a.rtol = a.rtol.or(file.rtol);
    a.atol = a.atol.or(file.atol);
    a.h = a.h.or(file.h);
    let t0_in = a.t0.or(file.t0);
    let t1_in = a.t1.or(file.t1);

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

    match (problem_name, eqs.is_empty()) {
        (Some(_), false) => Err(bad("give either --problem or equations, not both")),
        (None, true) => Err(bad(
            "nothing to solve: give --eq \"x' = ...\", --problem NAME or a problem file",
        )),
        (Some(name), true) => {
            let p = ode::problems::by_name(&name).ok_or_else(|| {
                let known: Vec<&str> = ode::problems::all().iter().map(|p| p.name).collect();
                bad(format!(
                    "unknown problem '{name}' (known: {})",
                    known.join(", ")
                ))
            })?;
            if !init.is_empty() || !params.is_empty() {
                return Err(bad("--init and --param do not apply to a built-in problem"));
            }
            let t0 = t0_in.unwrap_or(p.t0);
            let t1 = t1_in.unwrap_or(p.t1);
            let output = output_spec(&a, t0, t1)?;
            let start = Instant::now();
            let res = ode::solve(
                &mut ode::Problem::from_system(p.full_system(), t0, t1, p.y0.clone()),
                method,
                &opts.clone().with_output(output),
            );
            finish(&a, &p.names, method.name(), res, start)
        }
        (None, false) => {
            let typed = Typed::new(&eqs, &params)?;
            let y0 = typed.initial_state(&init)?;
            let t0 = t0_in.unwrap_or(0.0);
            let t1 = t1_in.ok_or_else(|| bad("missing --t1 (the end of the time span)"))?;
            let output = output_spec(&a, t0, t1)?;
            let start = Instant::now();
            let res = ode::solve(
                &mut ode::Problem::from_system(typed.jacobian_system(), t0, t1, y0),
                method,
                &opts.clone().with_output(output),
            );
            finish(&a, &typed.names, method.name(), res, start)
        }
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

fn finish(
    a: &SolveArgs, names: &[String], method: &str,
    res: Result<Solution<f64, Vec<f64>>, ode::Failure<f64, Vec<f64>>>, start: Instant,
) -> Result<(), Outcome> {
    let wall = start.elapsed().as_secs_f64();
    let (sol, err) = match res {
        Ok(s) => (s, None),
        Err(f) => {
            if f.error.kind() == ode::ErrorKind::BadInput {
                return Err(bad(f.error.to_string()));
            }
            (f.partial, Some(f.error))
        }
    };
    let text = if a.format == "json" {
        let mut y = serde_json::Map::new();
        for (k, n) in names.iter().enumerate() {
            y.insert(
                n.clone(),
                sol.y.iter().map(|v| v[k]).collect::<Vec<f64>>().into(),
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
        if let Some(e) = &err {
            doc["error"] = e.to_string().into();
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
            for v in y {
                out.push(',');
                out.push_str(&ode::shortest(*v));
            }
            out.push('\n');
        }
        out
    };
    match &a.out {
        Some(p) => write_atomic(p, text.as_bytes())?,
        None => {
            let _ = std::io::stdout().write_all(text.as_bytes());
        }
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
            .map(|(k, n)| (n.clone(), sol.y.iter().map(|v| v[k]).collect()))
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
        Some(e) => Err(Outcome::SolverFailed(e.to_string())),
        None => Ok(()),
    }
}

/// Writes to a temporary file beside `path`, then renames: readers never see half a file.
fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> Result<(), Outcome> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir)
                .map_err(|e| bad(format!("cannot create {}: {e}", dir.display())))?;
        }
    }
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, bytes).map_err(|e| bad(format!("writing {}: {e}", tmp.display())))?;
    std::fs::rename(&tmp, path).map_err(|e| bad(format!("writing {}: {e}", path.display())))
}
