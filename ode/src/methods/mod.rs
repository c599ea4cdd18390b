//! The method registry: every method is a value looked up by its literature name, so
//! the command line, scenes and studies never match on strings themselves.

pub(crate) mod adams;
pub(crate) mod auto;
pub(crate) mod differences;
pub mod erk;
pub(crate) mod explicit;
pub mod implicit;
pub mod symplectic;

use crate::tableau::{ButcherTableau, DenseKind};
use crate::SolveError;
use implicit::ImplicitScheme;
use symplectic::SymplecticScheme;

/// A method the solvers can run.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub enum Method {
    /// An explicit Runge–Kutta method given by its tableau.
    Explicit(&'static ButcherTableau),
    /// A symplectic method for second-order systems (state = positions, velocities).
    Symplectic(&'static SymplecticScheme),
    /// An implicit or linearly implicit method for stiff problems.
    Implicit(&'static ImplicitScheme),
    /// DOPRI5 with automatic switching to a stiff method (and back) by stiffness
    /// detection.
    Auto,
    /// Variable-order Adams–Bashforth–Moulton (PECE, orders 1–12 plus local
    /// extrapolation): two f evaluations a step, for nonstiff problems with expensive f.
    Adams,
}

impl From<&'static ButcherTableau> for Method {
    fn from(t: &'static ButcherTableau) -> Self {
        Method::Explicit(t)
    }
}

impl From<&'static ImplicitScheme> for Method {
    fn from(s: &'static ImplicitScheme) -> Self {
        Method::Implicit(s)
    }
}

impl From<&'static SymplecticScheme> for Method {
    fn from(s: &'static SymplecticScheme) -> Self {
        Method::Symplectic(s)
    }
}

/// What `tangent methods` prints about a method.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodInfo {
    /// Registry name.
    pub name: &'static str,
    /// Method family.
    pub family: &'static str,
    /// Order of the propagated solution.
    pub order: u32,
    /// Order of the embedded error estimator.
    pub embedded_order: Option<u32>,
    /// Stages per step (function evaluations per step, FSAL aside).
    pub stages: usize,
    /// Whether the stages are implicit.
    pub implicit: bool,
    /// Whether the method adapts its step (has an error estimate).
    pub adaptive: bool,
    /// `"first-order"` or `"second-order"` systems.
    pub system: &'static str,
    /// First same as last.
    pub fsal: bool,
    /// Order of the dense output, and how it is built.
    pub dense_order: u32,
    /// `"hermite"`, or `"own"` for a method-specific continuous extension.
    pub dense: &'static str,
    /// Extra evaluations per step for the dense output.
    pub dense_extra_stages: usize,
    /// Where the coefficients come from.
    pub source: &'static str,
}

impl Method {
    /// Every method, in listing order.
    pub fn all() -> Vec<Method> {
        erk::ALL
            .iter()
            .map(|t| Method::Explicit(t))
            .chain(symplectic::ALL.iter().map(|s| Method::Symplectic(s)))
            .chain(implicit::ALL.iter().map(|s| Method::Implicit(s)))
            .chain([Method::Adams, Method::Auto])
            .collect()
    }

    /// Looks a method up by name.
    ///
    /// ```
    /// assert_eq!(ode::Method::by_name("tsit5").unwrap().name(), "tsit5");
    /// assert!(ode::Method::by_name("tsit6").is_err());
    /// ```
    pub fn by_name(name: &str) -> Result<Method, SolveError> {
        Self::all()
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| SolveError::UnknownMethod {
                name: name.to_string(),
            })
    }

    /// Registry name.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Explicit(t) => t.rk.name,
            Method::Symplectic(s) => s.name,
            Method::Implicit(s) => s.name,
            Method::Auto => "auto",
            Method::Adams => "adams",
        }
    }

    /// The Butcher tableau, for Runge–Kutta methods.
    pub fn tableau(&self) -> Option<&'static ButcherTableau> {
        match self {
            Method::Explicit(t) => Some(t),
            _ => None,
        }
    }

    /// Whether the method adapts its step.
    pub fn is_adaptive(&self) -> bool {
        self.info().adaptive
    }

    /// Metadata.
    pub fn info(&self) -> MethodInfo {
        match self {
            Method::Explicit(t) => MethodInfo {
                name: t.rk.name,
                family: if t.rk.is_embedded() {
                    "explicit Runge-Kutta (embedded pair)"
                } else {
                    "explicit Runge-Kutta"
                },
                order: t.rk.order,
                embedded_order: t.rk.embedded_order,
                stages: t.rk.stages(),
                implicit: false,
                adaptive: t.rk.is_embedded(),
                system: "first-order",
                fsal: t.fsal,
                dense_order: t.dense_order,
                dense: match t.dense {
                    DenseKind::Hermite => "hermite",
                    _ => "own",
                },
                dense_extra_stages: t.extra.len(),
                source: t.rk.source,
            },
            Method::Symplectic(s) => MethodInfo {
                name: s.name,
                family: "symplectic (second-order systems)",
                order: s.order,
                embedded_order: None,
                stages: s.evals_per_step,
                implicit: false,
                adaptive: false,
                system: "second-order",
                fsal: false,
                dense_order: 3,
                dense: "hermite",
                dense_extra_stages: 0,
                source: s.source,
            },
            Method::Implicit(s) => MethodInfo {
                name: s.name,
                family: s.family,
                order: s.order,
                embedded_order: s.embedded_order,
                stages: s.stages,
                implicit: true,
                adaptive: s.adaptive(),
                system: "first-order",
                fsal: false,
                dense_order: s.dense_order,
                dense: "own",
                dense_extra_stages: 0,
                source: s.source,
            },
            Method::Adams => MethodInfo {
                name: "adams",
                family: "Adams-Bashforth-Moulton (variable-order multistep, PECE)",
                order: adams::MAX_ORDER as u32 + 1,
                embedded_order: Some(adams::MAX_ORDER as u32),
                stages: 2,
                implicit: false,
                adaptive: true,
                system: "first-order",
                fsal: false,
                dense_order: adams::MAX_ORDER as u32 + 1,
                dense: "own",
                dense_extra_stages: 0,
                source: "Hairer, Nørsett & Wanner I, §III.1 (backward-difference form); Shampine & Gordon (1975), local extrapolation; Shampine & Reichelt (1997), step changes",
            },
            Method::Auto => MethodInfo {
                name: "auto",
                family: "automatic: dopri5, switching to a stiff method by stiffness detection",
                order: 5,
                embedded_order: Some(4),
                stages: 7,
                implicit: false,
                adaptive: true,
                system: "first-order",
                fsal: true,
                dense_order: 4,
                dense: "own",
                dense_extra_stages: 0,
                source: "Hairer, Nørsett & Wanner I, §IV.2 (stiffness detection in DOPRI5); stiff side: rodas5p (n ≤ 50) or bdf",
            },
        }
    }
}
