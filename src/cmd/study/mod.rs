//! `tangent study`: stability regions, convergence orders, work-precision diagrams,
//! stiffness profiles, invariant drift and the lecture's figures.

mod convergence;
mod drift;
mod lecture;
mod stability;
mod stiffness;
mod work_precision;

use convergence::convergence;
pub use convergence::ConvergenceArgs;
use drift::drift_study;
pub use drift::DriftArgs;
use lecture::lecture;
pub use lecture::LectureArgs;
use stability::stability;
pub use stability::StabilityArgs;
use stiffness::stiffness_study;
pub use stiffness::StiffnessArgs;
use work_precision::work_precision;
pub use work_precision::WorkPrecisionArgs;

use crate::Outcome;
use clap::{Args, Subcommand};
use ode::analysis::stability::{
    bdf_alpha_degrees, bdf_boundary, imag_interval_ab, real_interval_ab, stiffness,
};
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
    Typed(crate::cmd::solve::Typed),
}

impl ProblemArgs {
    fn resolve(&self) -> Result<Resolved, Outcome> {
        use crate::cmd::solve::{assignments, bad, Typed};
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
    Typed(crate::cmd::solve::TypedSystem<'a>),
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
