//! Force objects: each adds its part to the force accumulators (3 per particle), the
//! lecture's "clear, let each force add, divide by mass".
//!
//! - `closed`: the built-in local forces in closed form, and the fused passes that
//!   evaluate them without accumulators;
//! - `local`: those forces as objects (gravity, drag, wind, attractor, vortex) and the
//!   expression field;
//! - `pairwise`: springs and direct-sum N-body gravity.

use crate::Mass;
use closed::add_own;

mod closed;
mod jacobian;
mod local;
mod pairwise;

pub(crate) use closed::closed_each;
pub use closed::Closed;
pub(crate) use jacobian::{neg, outer, scaled_plus_identity};
pub use jacobian::{ForceJacobian, Wrt};
pub use local::{Attractor, Drag, Field, Gravity, QuadraticDrag, Vortex, Wind};
pub use pairwise::{NBody, Spring};

/// A force acting on the particles.
pub trait Force: Send {
    /// Name as in scene files (`"gravity"`, `"drag"`, …).
    fn name(&self) -> &'static str;
    /// Adds this force to `f` (fx, fy, fz per particle) for the state `x` (x, y, z, vx,
    /// vy, vz per particle) at time t. `x` and `f` hold the particles `first`,
    /// `first + 1`, …: a tile of the system for local forces, the whole system (first
    /// = 0) otherwise. The default adds the [`Force::closed_form`]: a force without one
    /// must implement this.
    fn add(&mut self, _t: f64, first: usize, x: &[f64], mass: &Mass, f: &mut [f64]) {
        add_own(self, first, x, mass, f);
    }
    /// Whether the force on a particle depends on that particle alone (gravity, drag,
    /// fields), so that the system can be evaluated a tile of particles at a time.
    fn is_local(&self) -> bool {
        self.closed_form().is_some()
    }
    /// The force in closed form, for the built-in local forces: the derivative loop
    /// then inlines it and evaluates every force on a particle in one pass, without
    /// force accumulators.
    fn closed_form(&self) -> Option<Closed> {
        None
    }
    /// Whether the force depends on velocities (drag, wind, vortex, damping). Forces that
    /// do not let velocity Verlet take one evaluation per step. The default: the closed
    /// form's answer, else true (the safe one).
    fn uses_velocity(&self) -> bool {
        self.closed_form().is_none_or(|c| c.uses_velocity())
    }
    /// Potential energy at `x`, for conservative forces. The default sums the closed
    /// form's, where it has one.
    fn potential(&self, x: &[f64], mass: &Mass) -> Option<f64> {
        let c = self.closed_form()?;
        c.is_conservative().then(|| {
            x.chunks_exact(6)
                .enumerate()
                .map(|(i, p)| c.potential(mass.of(i), p))
                .sum()
        })
    }
    /// Called after particles died: `new_index[i]` is where particle i now is, or
    /// `usize::MAX` if it died. A force that names particles by index moves its
    /// indices along; it returns false when it no longer applies (a spring that lost
    /// an end), and the system drops it.
    fn reindex(&mut self, _new_index: &[usize]) -> bool {
        true
    }
    /// Adds the pairs of particles whose states this force couples exactly (a spring's
    /// ends), for the sparsity of the system's Jacobian. The default adds none: local
    /// forces couple a particle only to itself, and many-body forces (N-body,
    /// Lennard-Jones, flocks) are left to their particles' own blocks, an approximate
    /// Jacobian that Newton's iteration in the implicit methods tolerates and whose LU
    /// stays linear in the particle count.
    fn couplings(&self, _pairs: &mut Vec<(usize, usize)>) {}
    /// Adds this force's ∂F/∂x and ∂F/∂v at the state `x` (the whole system) to `jac`,
    /// on the blocks of the system's pattern: every block it couples for forces that
    /// declare their [`Force::couplings`], each particle's own block for many-body
    /// forces. Returns false when it has no analytic Jacobian: the implicit methods then
    /// difference the whole system. The default: the closed form's, where there is one.
    fn jacobian(&mut self, _t: f64, x: &[f64], mass: &Mass, jac: &mut ForceJacobian) -> bool {
        let Some(c) = self.closed_form() else {
            return false;
        };
        for (i, p) in x.chunks_exact(6).enumerate() {
            let (dx, dv) = c.jacobian(mass.of(i), p);
            jac.add(i, i, Wrt::Position, &dx);
            jac.add(i, i, Wrt::Velocity, &dv);
        }
        true
    }
    /// The highest particle index this force names, for forces that name particles
    /// (a spring's ends): checked against the state when a simulation starts.
    fn max_index(&self) -> Option<usize> {
        None
    }
}

#[inline]
fn pos(x: &[f64], i: usize) -> [f64; 3] {
    [x[6 * i], x[6 * i + 1], x[6 * i + 2]]
}
