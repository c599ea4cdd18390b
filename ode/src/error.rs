//! Typed failures. Every variant carries what went wrong and where (the time t).

/// The shortest text that reads back to the same `f64`, with an exponent for
/// magnitudes below 1e-5 or from 1e16 up: plain `{}` writes 1e300 as 301 digits and
/// 1e-300 as 302. Used by the error messages and by the command line's CSV.
pub fn shortest(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && a.is_finite() && !(1e-5..1e16).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Why a solve could not start or could not finish.
///
/// Times and values are reported as `f64` whatever the scalar type, so the error type is
/// the same for every solver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SolveError {
    /// The initial state has no components.
    #[error("the initial state is empty: there is nothing to integrate")]
    EmptyState,
    /// A vector handed in has the wrong length.
    #[error("dimension mismatch: {what} has {found} components, the state has {expected}")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// The state dimension.
        expected: usize,
        /// What was given.
        found: usize,
    },
    /// A component of the initial state is NaN or infinite.
    #[error("initial state component {index} is not finite ({value})")]
    NonFiniteInitial {
        /// Component index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The time span is not finite.
    #[error("the time span [{}, {}] is not finite", shortest(*.t0), shortest(*.t1))]
    NonFiniteSpan {
        /// Start.
        t0: f64,
        /// End.
        t1: f64,
    },
    /// The right-hand side returned NaN or infinity.
    #[error("the derivative is not finite at t = {} (component {index})", shortest(*.t))]
    NonFiniteDerivative {
        /// Where.
        t: f64,
        /// Component index.
        index: usize,
    },
    /// A fixed-step integration produced a non-finite state.
    #[error("the state became non-finite at t = {} (component {index}); the step h = {} may be beyond the method's stability limit", shortest(*.t), shortest(*.h))]
    NonFiniteState {
        /// Where.
        t: f64,
        /// Component index.
        index: usize,
        /// The step in use.
        h: f64,
    },
    /// An option has a value that makes no sense.
    #[error("invalid option {name} = {}: {reason}", shortest(*.value))]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// The step size fell below what floating point can resolve at t.
    #[error("{}", underflow(*.t, *.h, *.max_abs, *.h_min))]
    StepSizeUnderflow {
        /// Where.
        t: f64,
        /// The step that was too small.
        h: f64,
        /// Largest state component at the failure, a hint for finite-time blow-up.
        max_abs: f64,
        /// The smallest step allowed (`Options::steps.h_min`; 0 by default).
        h_min: f64,
    },
    /// An adaptive solve with atol = 0 for a component that starts at 0: its error
    /// scale atol + rtol·|x| is 0, so its relative error is undefined.
    #[error("component {index} starts at 0 with atol = 0: its relative error is undefined; give atol > 0 for it")]
    ZeroErrorScale {
        /// Component index.
        index: usize,
    },
    /// The maximum number of steps was reached before the end of the span.
    #[error("maximum number of steps ({steps}) reached at t = {} with steps of h = {} before the end of the span: raise max_steps, or, if stiffness holds the step down, use auto or an L-stable implicit method (radau5, bdf, rodas5p)", shortest(*.t), shortest(*.h))]
    MaxSteps {
        /// Where.
        t: f64,
        /// The step size it was taking: tiny against the span left when stability,
        /// not accuracy, sets it.
        h: f64,
        /// The limit.
        steps: usize,
    },
    /// A fixed step too small for the span: covering it would take more than
    /// `max_steps` steps (known before the first one).
    #[error("the fixed step h = {} needs {} steps to cover the span, more than max_steps = {max_steps} (raise max_steps or h)", shortest(*.h), shortest(*.needed))]
    TooManyFixedSteps {
        /// The step.
        h: f64,
        /// Steps the span needs, |t1 − t0|/h rounded up.
        needed: f64,
        /// The limit.
        max_steps: usize,
    },
    /// A method name that the registry does not know.
    #[error("unknown method '{name}' (see `tangent methods` for the list)")]
    UnknownMethod {
        /// The name given.
        name: String,
    },
    /// The method cannot do what was asked (for example adaptive stepping without an
    /// error estimate).
    #[error("method '{method}' {reason}")]
    Unsupported {
        /// Method name.
        method: &'static str,
        /// What it cannot do.
        reason: &'static str,
    },
    /// A second-order (symplectic) method was given a state that is not positions then
    /// velocities.
    #[error("method '{method}' integrates x'' = a: the state must be positions then velocities (even length), got {n} components")]
    NotSecondOrder {
        /// Method name.
        method: &'static str,
        /// State length.
        n: usize,
    },
    /// A Jacobian sparsity pattern is malformed.
    #[error("bad Jacobian sparsity pattern: {reason}")]
    BadSparsity {
        /// What is wrong with it.
        reason: String,
    },
    /// A mass matrix is malformed (a non-finite entry, or a singular form that cannot
    /// be split into differential and algebraic parts).
    #[error("bad mass matrix: {reason}")]
    BadMass {
        /// What is wrong with it.
        reason: String,
    },
    /// The initial state of a differential-algebraic system does not satisfy its
    /// algebraic equations (or they do not determine its algebraic components).
    #[error("inconsistent initial value at t = {t}: {reason}")]
    InconsistentInitial {
        /// Where.
        t: f64,
        /// Which equation and component, and by how much.
        reason: String,
        /// The component furthest off, when one is.
        component: Option<usize>,
    },
    /// The Jacobian holds NaN or infinity and shrinking the step did not help.
    #[error("the Jacobian is not finite at t = {t} (entry row {row}, column {col})")]
    NonFiniteJacobian {
        /// Where.
        t: f64,
        /// Row of the first bad entry.
        row: usize,
        /// Its column.
        col: usize,
    },
    /// The implicit stage equations could not be solved even with ever smaller steps.
    #[error("the implicit solve failed at t = {t} with h = {h:e}: {cause}")]
    ImplicitSolveFailed {
        /// Where.
        t: f64,
        /// The last step tried.
        h: f64,
        /// `"singular iteration matrix"`, `"Newton iteration diverged"`, …
        cause: &'static str,
    },
    /// An event function returned NaN or infinity.
    #[error("event function {index} is not finite at t = {t}")]
    NonFiniteEvent {
        /// Which event.
        index: usize,
        /// Where.
        t: f64,
    },
}

/// Whose side a failure is on, so that every front end maps errors the same way (the
/// command line: exit 2 for bad input, 3 for a failed solve).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The problem or the options cannot be solved as given, and that is known before
    /// the first step: an empty or non-finite initial state, a non-finite span, a vector
    /// of the wrong length, an invalid option, an unknown method or one that cannot do
    /// what was asked, a malformed sparsity pattern. Nothing was integrated.
    BadInput,
    /// The integration started and could not finish: the solution or its derivative
    /// left floating point, the step underflowed, the step budget ran out, the implicit
    /// stages or an event function failed. What was computed before is kept.
    SolverFailed,
}

impl SolveError {
    /// Whether this is bad input or a failed solve.
    ///
    /// ```
    /// use ode::{ErrorKind, SolveError};
    /// assert_eq!(SolveError::EmptyState.kind(), ErrorKind::BadInput);
    /// let e = SolveError::MaxSteps { t: 1.0, h: 1e-9, steps: 10 };
    /// assert_eq!(e.kind(), ErrorKind::SolverFailed);
    /// ```
    pub fn kind(&self) -> ErrorKind {
        use SolveError::*;
        match self {
            EmptyState
            | DimensionMismatch { .. }
            | NonFiniteInitial { .. }
            | NonFiniteSpan { .. }
            | InvalidOption { .. }
            | TooManyFixedSteps { .. }
            | UnknownMethod { .. }
            | Unsupported { .. }
            | NotSecondOrder { .. }
            | ZeroErrorScale { .. }
            | BadSparsity { .. }
            | BadMass { .. }
            | InconsistentInitial { .. } => ErrorKind::BadInput,
            NonFiniteDerivative { .. }
            | NonFiniteState { .. }
            | StepSizeUnderflow { .. }
            | MaxSteps { .. }
            | NonFiniteJacobian { .. }
            | ImplicitSolveFailed { .. }
            | NonFiniteEvent { .. } => ErrorKind::SolverFailed,
        }
    }
}

/// The step-size underflow message: a step held below `h_min` says so; a step too
/// small for floating point at t hints at a blow-up there.
fn underflow(t: f64, h: f64, max_abs: f64, h_min: f64) -> String {
    if h.abs() < h_min {
        format!(
            "the step fell below h_min = {} at t = {} (h = {}): the error tolerances need smaller steps there",
            shortest(h_min),
            shortest(t),
            shortest(h)
        )
    } else {
        format!(
            "step size underflow at t = {}: h = {} cannot advance t (largest |x| = {}; the solution may blow up in finite time near t = {})",
            shortest(t),
            shortest(h),
            shortest(max_abs),
            shortest(t)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::shortest;

    #[test]
    fn shortest_numbers_read_back_and_stay_short() {
        for (x, text) in [
            (1e300, "1e300"),
            (-2.5e-7, "-2.5e-7"),
            (0.1, "0.1"),
            (123456.0, "123456"),
            (0.0, "0"),
            (f64::NAN, "NaN"),
        ] {
            assert_eq!(shortest(x), text);
        }
        for x in [
            std::f64::consts::PI * 1e-9,
            6.02214076e23,
            1.0 / 3.0,
            5e-324,
        ] {
            assert_eq!(shortest(x).parse::<f64>().unwrap(), x);
        }
    }
}
