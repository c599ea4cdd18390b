//! `tangent study`: stability regions, convergence orders, work-precision diagrams,
//! stiffness profiles, invariant drift and the lecture's figures.

mod convergence;
mod drift;
mod lecture;
mod stability;
mod stiffness;
mod suite;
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
use suite::suite;
pub use suite::SuiteArgs;
use work_precision::work_precision;
pub use work_precision::WorkPrecisionArgs;

pub use crate::cmd::problem::ProblemArgs;
use crate::cmd::problem::{Kind, Resolved};
use crate::Outcome;
use clap::{Args, Subcommand};
use ode::analysis::stability::bdf_boundary;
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
    /// Every built-in stiff and DAE problem against the stiff methods over a tolerance
    /// sweep: achieved error, correct digits, f/J/LU counts and time per cell.
    Suite(Box<SuiteArgs>),
    /// The lecture's figures: spiral (Euler on the rotation field beside midpoint and
    /// rk4), decay (Euler on -kx at h = 0.5/k, 1.5/k, 2.5/k), midpoint-heun.
    Lecture(Box<LectureArgs>),
}

impl Resolved {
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

/// An optional number as a CSV cell: empty when absent.
fn cell(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v}"))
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
        Study::Suite(a) => suite(*a),
    }
}
