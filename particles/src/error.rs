//! What goes wrong in a particle simulation, as a value: a bad parameter of a force,
//! emitter or collider (refused by its constructor, whether it came from a scene file
//! or from code), a system that does not fit together, or a failed integration.

use ode::{ErrorKind, SolveError};

/// A particle-simulation error.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ParticleError {
    /// A parameter that makes no sense: `what` names it (`"collider normal"`), `reason`
    /// says what is wrong with the value given (`"must not be zero"`).
    Invalid {
        /// The parameter.
        what: &'static str,
        /// What is wrong, with the value.
        reason: String,
    },
    /// A column or list whose length does not match the particle count.
    DimensionMismatch {
        /// The column.
        what: &'static str,
        /// The particle count (or the length expected).
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// The integration failed (the state is then the last finite one).
    Solve(SolveError),
}

impl ParticleError {
    /// A bad parameter.
    pub fn invalid(what: &'static str, reason: impl Into<String>) -> Self {
        Self::Invalid {
            what,
            reason: reason.into(),
        }
    }

    /// Which side the error is on, as for [`SolveError::kind`]: a bad input (known
    /// before the first frame) or a failed simulation.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Self::Invalid { .. } | Self::DimensionMismatch { .. } => ErrorKind::BadInput,
            Self::Solve(e) => e.kind(),
        }
    }
}

impl std::fmt::Display for ParticleError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Invalid { what, reason } => write!(f, "{what}: {reason}"),
            Self::DimensionMismatch {
                what,
                expected,
                found,
            } => write!(f, "{what}: {found} entries for {expected} particles"),
            Self::Solve(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for ParticleError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Solve(e) => Some(e),
            _ => None,
        }
    }
}

impl From<SolveError> for ParticleError {
    fn from(e: SolveError) -> Self {
        Self::Solve(e)
    }
}

/// `Ok(v)` when `ok(v)`, else the error "`what`: must be `rule` (got v)".
pub(crate) fn check(
    v: f64, ok: bool, what: &'static str, rule: &str,
) -> Result<f64, ParticleError> {
    if ok {
        Ok(v)
    } else {
        Err(ParticleError::invalid(
            what,
            format!("must be {rule} (got {v})"),
        ))
    }
}

/// A finite value > 0.
pub(crate) fn positive(v: f64, what: &'static str) -> Result<f64, ParticleError> {
    check(v, v.is_finite() && v > 0.0, what, "> 0")
}

/// A non-zero, finite direction, normalised ([`crate::unit`] refuses the others).
pub(crate) fn direction(v: [f64; 3], what: &'static str) -> Result<[f64; 3], ParticleError> {
    crate::unit(v).ok_or_else(|| ParticleError::invalid(what, "must not be zero"))
}
