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
    /// Rejected steps (error test, non-finite stages or failed Newton iterations).
    pub rejected: usize,
    /// Newton iterations of the implicit methods (one linear solve each, or two for
    /// Radau's real and complex systems).
    pub newton_iters: usize,
    /// Newton iterations that did not converge (each leads to a new Jacobian or a
    /// smaller step).
    pub newton_failures: usize,
    /// Method switches made by `auto` (explicit → stiff and back).
    pub switches: usize,
    /// Accepted steps taken by `auto`'s stiff method.
    pub stiff_steps: usize,
}
