//! The right-hand side f(t, x) of dx/dt = f(t, x).

use crate::{Real, State};

/// One accepted step as a [`StepMap`] sees it: from `t` to `t + h`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span<T> {
    /// Start of the step.
    pub t: T,
    /// Its (signed) length.
    pub h: T,
}

/// A map applied after every accepted step, `(step, first block, before, after)`: the
/// blocks `first..` of the state at the step's start and (mutably) at its end. It may
/// change `after` (a collision response, a projection onto a manifold) and returns
/// whether it did, so that the engine is restarted on the changed state. Where a
/// span runs tile by tile it is handed one tile of blocks at a time, so it must act
/// on each block on its own (see [`crate::Stepper::integrate_swap_then`]); elsewhere
/// it gets the whole state (first = 0).
pub type StepMap<'a, T> = dyn FnMut(Span<T>, usize, &[T], &mut [T]) -> bool + 'a;

/// Receives f a block at a time from [`SecondOrder::rhs_blocks_each`]: `put(i, f_i)` for the
/// i-th block. Closures `FnMut(usize, &[T])` are sinks; the engines' own sinks are
/// types whose `put` is always inlined, so that an evaluation calling it from several
/// places still compiles to one loop with the update inside.
pub trait BlockSink<T> {
    /// Takes f on the i-th block.
    fn put(&mut self, i: usize, f: &[T]);
}

impl<T, G: FnMut(usize, &[T])> BlockSink<T> for G {
    #[inline(always)]
    fn put(&mut self, i: usize, f: &[T]) {
        self(i, f)
    }
}

/// A first-order system dx/dt = f(t, x), evaluated in place.
///
/// Plain closures `FnMut(t, &x, &mut dxdt)` implement it, and [`crate::Problem`] takes
/// closures for f and its Jacobian, so most users never name it. A type that knows more
/// about f (its Jacobian, its sparsity, that it does not depend on t) says so here:
///
/// ```
/// use ode::System;
/// let mut decay = |_t: f64, x: &Vec<f64>, dx: &mut Vec<f64>| dx[0] = -x[0];
/// let mut out = vec![0.0];
/// decay.rhs(0.0, &vec![2.0], &mut out);
/// assert_eq!(out, vec![-2.0]);
/// ```
pub trait System<T: Real, S: State<T>> {
    /// Writes f(t, x) into `dxdt`. Must not allocate if the integration is to stay
    /// allocation-free.
    fn rhs(&mut self, t: T, x: &S, dxdt: &mut S);

    /// Writes ∂f/∂x at (t, x) into `jac`, an n×n column-major matrix (zeroed before
    /// the call), and returns true; the default writes nothing and returns false, and
    /// the implicit methods then use finite differences. There is no separate flag to
    /// forget: what this returns decides.
    fn jacobian(&mut self, _t: T, _x: &S, _jac: &mut [T]) -> bool {
        false
    }

    /// Whether f does not depend on t. Rosenbrock methods then skip ∂f/∂t (two f
    /// evaluations per step when it is differenced). Default: false, the safe answer.
    fn is_autonomous(&self) -> bool {
        false
    }

    /// Writes ∂f/∂t at (t, x) into `dfdt` and returns true; the default writes nothing
    /// and returns false, and the Rosenbrock methods (the ones that use it) then
    /// difference f in t. Like [`System::jacobian`], what this returns decides.
    fn time_derivative(&mut self, _t: T, _x: &S, _dfdt: &mut S) -> bool {
        false
    }

    /// The sparsity pattern of ∂f/∂x, if known. With it the implicit methods can use a
    /// sparse LU and a coloured finite-difference Jacobian (one f evaluation per colour).
    fn sparsity(&self) -> Option<crate::Sparsity> {
        None
    }

    /// Writes the entries of ∂f/∂x in the order of [`System::sparsity`]'s pattern
    /// (column by column, zeroed before the call) and returns true; the default returns
    /// false (coloured finite differences).
    fn sparse_jacobian(&mut self, _t: T, _x: &S, _values: &mut [T]) -> bool {
        false
    }

    /// The constant mass matrix M of M·x' = f(t, x), if there is one (default: none,
    /// M = I). A singular M makes the system differential-algebraic; the implicit
    /// methods radau5, bdf, ndf, rodas4 and rodas5p take it.
    fn mass(&self) -> Option<&crate::problem::Mass> {
        None
    }
}

/// What a second-order system (particles, N bodies) can tell the engines beyond f: how
/// its state is laid out in position/velocity blocks, and, for systems whose f acts on
/// each block alone, a way to evaluate it a tile of blocks at a time. Only systems that
/// have this structure implement it; everything else is a plain [`System`].
///
/// The symplectic methods read the layout from here; the fixed-step symplectic span
/// engine ([`crate::Stepper::integrate_swap_then`]) uses the block evaluation to keep a
/// tile of particles in cache through whole steps.
pub trait SecondOrder<T: Real, S: State<T>>: System<T, S> {
    /// The state is a sequence of blocks of this (even) length, each holding positions
    /// then velocities (6 for particles stored as x, y, z, vx, vy, vz). `None` (the
    /// default): one block, all positions then all velocities.
    fn second_order_block(&self) -> Option<usize> {
        None
    }

    /// Whether f is local to the blocks of [`SecondOrder::second_order_block`]: block i
    /// of f(t, x) depends on t and block i of x only (particles under gravity, drag,
    /// wind, fields; not springs or N-body). Fixed-step symplectic engines then evaluate
    /// f a tile of blocks at a time through [`SecondOrder::rhs_blocks`], so that a tile
    /// stays in cache through a whole step: one pass over the state per step instead of
    /// three.
    fn is_blockwise(&self) -> bool {
        false
    }

    /// f on whole blocks: `x` and `dxdt` hold the blocks `first`, `first + 1`, … (as
    /// slices of the state). Only called when [`SecondOrder::is_blockwise`] is true, and
    /// must then agree to the bit with [`System::rhs`] on those blocks.
    fn rhs_blocks(&mut self, _t: T, _first: usize, _x: &[T], _dxdt: &mut [T]) {}

    /// [`SecondOrder::rhs_blocks`] handed over a block at a time: `each.put(i, f_i)`
    /// receives f on the i-th block of `x` as soon as it is computed, so that the caller
    /// can use it while it is still in registers (the symplectic span engine fuses its
    /// update into the evaluation this way: one loop over the particles per step, not
    /// one per force and one per update). The values must be those of `rhs_blocks`, to
    /// the bit. The default evaluates `rhs_blocks` into `scratch` (at least as long as
    /// `x`) and then hands over its blocks in turn.
    fn rhs_blocks_each<G: BlockSink<T>>(
        &mut self, t: T, first: usize, x: &[T], scratch: &mut [T], mut each: G,
    ) where
        Self: Sized,
    {
        let n = x.len();
        let block = self.second_order_block().unwrap_or(n).max(1);
        let f = &mut scratch[..n];
        self.rhs_blocks(t, first, x, f);
        for (i, b) in f.chunks_exact(block).enumerate() {
            each.put(i, b);
        }
    }

    /// Whether the acceleration depends on the positions (and t) only, not on the
    /// velocities (gravity, N-body, Lennard-Jones; not drag). Velocity Verlet then takes
    /// f(t + h, y_new) from its own evaluation at the new positions, one evaluation of f
    /// per step instead of two.
    fn acceleration_ignores_velocity(&self) -> bool {
        false
    }
}

impl<T: Real, S: State<T>, F: FnMut(T, &S, &mut S)> System<T, S> for F {
    #[inline]
    fn rhs(&mut self, t: T, x: &S, dxdt: &mut S) {
        self(t, x, dxdt)
    }
}

/// The body of a [`System`] impl for a wrapper `W(inner)` that hands every call to
/// the inner system: the wrappers that give a plain system [`SecondOrder`]'s defaults.
macro_rules! forward_system {
    () => {
        #[inline]
        fn rhs(&mut self, t: T, x: &S, dxdt: &mut S) {
            self.0.rhs(t, x, dxdt)
        }
        #[inline]
        fn jacobian(&mut self, t: T, x: &S, jac: &mut [T]) -> bool {
            self.0.jacobian(t, x, jac)
        }
        fn is_autonomous(&self) -> bool {
            self.0.is_autonomous()
        }
        #[inline]
        fn time_derivative(&mut self, t: T, x: &S, dfdt: &mut S) -> bool {
            self.0.time_derivative(t, x, dfdt)
        }
        fn sparsity(&self) -> Option<crate::Sparsity> {
            self.0.sparsity()
        }
        #[inline]
        fn sparse_jacobian(&mut self, t: T, x: &S, values: &mut [T]) -> bool {
            self.0.sparse_jacobian(t, x, values)
        }
        fn mass(&self) -> Option<&crate::problem::Mass> {
            self.0.mass()
        }
    };
}
pub(crate) use forward_system;

/// A plain [`System`] seen by the engines, which all take [`SecondOrder`] systems: no
/// block structure (one block of positions then velocities, as the symplectic methods
/// expect of a first-order system).
pub(crate) struct Plain<'a, F>(pub(crate) &'a mut F);

impl<T: Real, S: State<T>, F: System<T, S>> System<T, S> for Plain<'_, F> {
    forward_system!();
}

impl<T: Real, S: State<T>, F: System<T, S>> SecondOrder<T, S> for Plain<'_, F> {}
