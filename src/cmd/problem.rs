//! The problem a command works on, resolved in one place for `solve` and every study:
//! a built-in reference problem (`--problem NAME`) or equations typed as text (`--eq`
//! with `--init` and `--param`), over `--t0`..`--t1`.

use crate::Outcome;
use clap::Args;
use std::collections::HashSet;
use tangent_expr::{excerpt, Expr, Symbols};

/// The problem of a command: `--problem NAME`, or `--eq` with `--init`/`--param`.
#[derive(Args, Debug, Default, Clone)]
pub struct ProblemArgs {
    /// A built-in reference problem: aren, plei, rober, hires, vdpol, orego, … (an
    /// unknown name lists them all); studies use its stored reference where it has one.
    #[arg(long)]
    pub problem: Option<String>,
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
}

/// A resolved problem.
pub(crate) struct Resolved {
    pub(crate) name: String,
    /// Component names, in state order.
    pub(crate) names: Vec<String>,
    pub(crate) t0: f64,
    pub(crate) t1: f64,
    pub(crate) y0: Vec<f64>,
    /// The stored end value and error floor, when the span is the problem's own.
    pub(crate) reference: Option<(Vec<f64>, f64)>,
    pub(crate) eta: f64,
    pub(crate) kind: Kind,
    /// What a figure's title calls it: the problem's name, or the equations as typed.
    pub(crate) shown: String,
}

pub(crate) enum Kind {
    Builtin(ode::problems::Reference),
    Typed(Typed),
}

/// An event typed as text: `EXPR[; rising|falling][; terminal]`, a root of EXPR over
/// the state, the parameters and t.
pub(crate) struct TypedEvent {
    /// As typed, for messages and output.
    pub(crate) spec: String,
    expr: Expr,
    direction: ode::Direction,
    terminal: bool,
}

impl Resolved {
    /// Parses an event `spec` (the `k`-th, counted from 1, for messages).
    pub(crate) fn typed_event(&self, k: usize, spec: &str) -> Result<TypedEvent, Outcome> {
        let shown = excerpt(spec);
        let mut parts = spec.split(';');
        let src = parts.next().unwrap_or("").trim();
        let (mut direction, mut terminal) = (ode::Direction::Any, false);
        for word in parts.map(str::trim).filter(|w| !w.is_empty()) {
            match word {
                "rising" => direction = ode::Direction::Rising,
                "falling" => direction = ode::Direction::Falling,
                "any" => direction = ode::Direction::Any,
                "terminal" => terminal = true,
                w => {
                    return Err(bad(format!(
                        "event {k} \"{shown}\": unknown modifier '{}' (have: rising, falling, any, terminal)",
                        excerpt(w)
                    )))
                }
            }
        }
        let mut table: Vec<&str> = self.names.iter().map(String::as_str).collect();
        if let Kind::Typed(t) = &self.kind {
            table.extend(t.equations().param_names.iter().map(String::as_str));
        }
        table.push("t");
        let symbols = Symbols::new(&table);
        let expr = Expr::parse_in(src, &symbols).map_err(|e| {
            bad(format!(
                "event {k} \"{shown}\": {} at column {} (token '{}')",
                e.message,
                e.position + 1,
                e.token
            ))
        })?;
        Ok(TypedEvent {
            spec: spec.trim().to_string(),
            expr,
            direction,
            terminal,
        })
    }

    /// The event as the library takes it, over the slots (state, parameters, t) its
    /// expression was parsed against.
    pub(crate) fn event<'a, S: ode::State<f64>>(
        &self, e: &'a TypedEvent,
    ) -> ode::Event<'a, f64, S> {
        let params: &[f64] = match &self.kind {
            Kind::Typed(t) => &t.equations().params,
            Kind::Builtin(_) => &[],
        };
        let n = self.names.len();
        let mut slots = vec![0.0; n + params.len() + 1];
        slots[n..n + params.len()].copy_from_slice(params);
        let g = move |t: f64, x: &S| {
            slots[..n].copy_from_slice(x.as_slice());
            *slots.last_mut().expect("t's slot") = t;
            e.expr.eval(&slots)
        };
        let ev = ode::Event::new(g).direction(e.direction);
        if e.terminal {
            ev.terminal()
        } else {
            ev
        }
    }
}

impl ProblemArgs {
    /// The problem, for the command `verb` (named in the errors).
    pub(crate) fn resolve(&self, verb: &str) -> Result<Resolved, Outcome> {
        self.resolve_with(verb, Vec::new(), Vec::new())
    }

    /// The problem, with initial values and parameters given before the flags' (a
    /// problem file's); a flag may not repeat one of them.
    pub(crate) fn resolve_with(
        &self, verb: &str, mut init: Vec<(String, f64)>, mut params: Vec<(String, f64)>,
    ) -> Result<Resolved, Outcome> {
        assignments(&self.init, "init", &mut init)?;
        assignments(&self.param, "param", &mut params)?;
        match (&self.problem, self.eq.is_empty()) {
            (Some(_), false) => Err(bad("give either --problem or equations, not both")),
            (None, true) => Err(bad(format!(
                "nothing to {verb}: give --eq \"x' = ...\"{} or --problem NAME",
                if verb == "solve" {
                    ", a problem file"
                } else {
                    ""
                }
            ))),
            (Some(name), true) => {
                let p = ode::problems::by_name(name).ok_or_else(|| {
                    let known: Vec<&str> = ode::problems::all().iter().map(|p| p.name).collect();
                    bad(format!(
                        "unknown problem '{name}' (known: {})",
                        known.join(", ")
                    ))
                })?;
                if !init.is_empty() || !params.is_empty() {
                    return Err(bad("--init and --param do not apply to a built-in problem"));
                }
                let (t0, t1) = (self.t0.unwrap_or(p.t0), self.t1.unwrap_or(p.t1));
                // The stored reference holds only for the problem's own span.
                let reference = (t0 == p.t0 && t1 == p.t1)
                    .then(|| p.reference.clone().map(|r| (r, p.eta)))
                    .flatten();
                Ok(Resolved {
                    name: p.name.to_string(),
                    names: p.names.clone(),
                    t0,
                    t1,
                    y0: p.y0.clone(),
                    reference,
                    eta: p.eta,
                    shown: p.name.to_string(),
                    kind: Kind::Builtin(p),
                })
            }
            (None, false) => {
                let typed = Typed::new(&self.eq, &params)?;
                let y0 = typed.initial_state(&init)?;
                let t1 = self
                    .t1
                    .ok_or_else(|| bad("missing --t1 (the end of the time span)"))?;
                Ok(Resolved {
                    name: "equations".into(),
                    names: typed.equations().names.clone(),
                    t0: self.t0.unwrap_or(0.0),
                    t1,
                    y0,
                    reference: None,
                    eta: 1.0,
                    kind: Kind::Typed(typed),
                    shown: excerpt(&self.eq.join(", ")),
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
    /// Boxed: it holds its tapes and buffers inline, several times a built-in's size.
    Typed(Box<tangent_expr::TypedSystem<'a>>),
}

impl<S: ode::State<f64>> ode::System<f64, S> for Sys<'_> {
    #[inline]
    fn rhs(&mut self, t: f64, x: &S, dx: &mut S) {
        match self {
            Sys::Builtin(s) => s.rhs(t, x, dx),
            Sys::Typed(s) => s.rhs(t, x, dx),
        }
    }
    fn jacobian(&mut self, t: f64, x: &S, jac: &mut [f64]) -> bool {
        match self {
            Sys::Builtin(s) => s.jacobian(t, x, jac),
            Sys::Typed(s) => s.jacobian(t, x, jac),
        }
    }
    fn is_autonomous(&self) -> bool {
        match self {
            Sys::Builtin(s) => ode::System::<f64, S>::is_autonomous(s),
            Sys::Typed(s) => ode::System::<f64, S>::is_autonomous(s.as_ref()),
        }
    }
    fn time_derivative(&mut self, t: f64, x: &S, dfdt: &mut S) -> bool {
        match self {
            Sys::Builtin(s) => s.time_derivative(t, x, dfdt),
            Sys::Typed(s) => s.time_derivative(t, x, dfdt),
        }
    }
    fn sparsity(&self) -> Option<ode::Sparsity> {
        match self {
            Sys::Builtin(s) => ode::System::<f64, S>::sparsity(s),
            Sys::Typed(s) => ode::System::<f64, S>::sparsity(s.as_ref()),
        }
    }
    fn sparse_jacobian(&mut self, t: f64, x: &S, values: &mut [f64]) -> bool {
        match self {
            Sys::Builtin(s) => s.sparse_jacobian(t, x, values),
            Sys::Typed(s) => s.sparse_jacobian(t, x, values),
        }
    }
    fn mass(&self) -> Option<&ode::problem::Mass> {
        match self {
            Sys::Builtin(s) => ode::System::<f64, S>::mass(s),
            Sys::Typed(s) => ode::System::<f64, S>::mass(s.as_ref()),
        }
    }
}

impl Resolved {
    /// The problem's system: a built-in problem with its analytic Jacobian, typed
    /// equations with their symbolic one.
    pub(crate) fn system(&self) -> Sys<'_> {
        match &self.kind {
            Kind::Builtin(p) => Sys::Builtin(p.full_system()),
            Kind::Typed(t) => Sys::Typed(Box::new(t.jacobian_system())),
        }
    }

    /// Where a built-in problem's f jumps inside the span solved over, in the direction
    /// of integration: the method restarts there (`ode::Options::stops`).
    pub(crate) fn stops(&self) -> Vec<f64> {
        let Kind::Builtin(p) = &self.kind else {
            return Vec::new();
        };
        let (lo, hi) = (self.t0.min(self.t1), self.t0.max(self.t1));
        let mut s: Vec<f64> = p
            .stops
            .iter()
            .copied()
            .filter(|&t| lo < t && t < hi)
            .collect();
        if self.t1 < self.t0 {
            s.reverse();
        }
        s
    }
}

pub(crate) fn bad(m: impl Into<String>) -> Outcome {
    Outcome::BadInput(m.into())
}

/// Parses `NAME=VALUE,NAME=VALUE` lists, refusing duplicates.
pub(crate) fn assignments(
    items: &[String], what: &str, into: &mut Vec<(String, f64)>,
) -> Result<(), Outcome> {
    let mut seen: HashSet<String> = into.iter().map(|(n, _)| n.clone()).collect();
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
            if !seen.insert(name.clone()) {
                return Err(bad(format!("--{what}: {name} is given twice")));
            }
            into.push((name, v));
        }
    }
    Ok(())
}

/// Equations compiled against the symbol table [state..., params..., t].
pub(crate) struct Typed {
    eq: tangent_expr::Compiled,
}

impl Typed {
    pub(crate) fn new(eqs: &[String], params: &[(String, f64)]) -> Result<Self, Outcome> {
        let eq = tangent_expr::Equations::parse(eqs, params).map_err(|e| bad(e.0))?;
        Ok(Self {
            eq: tangent_expr::Compiled::new(eq),
        })
    }

    fn equations(&self) -> &tangent_expr::Equations {
        self.eq.equations()
    }

    /// The initial state from NAME=VALUE pairs (see [`tangent_expr::initial_state`]).
    pub(crate) fn initial_state(&self, init: &[(String, f64)]) -> Result<Vec<f64>, Outcome> {
        tangent_expr::initial_state(&self.equations().names, init).map_err(|e| bad(e.0))
    }

    /// The equations as an [`ode::System`], with their symbolic Jacobian.
    pub(crate) fn jacobian_system(&self) -> tangent_expr::TypedSystem<'_> {
        self.eq.system()
    }
}
