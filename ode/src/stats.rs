//! Counters every result carries.

/// Work done by a solve (DOPRI5's counters, diffsol's statistics).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Right-hand-side evaluations, including those for the initial step, dense-output
    /// stages and finite-difference Jacobians.
    pub rhs_evals: usize,
    /// Jacobian evaluations.
    pub jac_evals: usize,
    /// LU factorisations.
    pub lu_decomps: usize,
    /// Step attempts (accepted + rejected).
    pub steps: usize,
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps (error test or non-finite stages).
    pub rejected: usize,
}
