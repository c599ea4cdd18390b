//! What is integrated: [`Problem`] (f, the span, the initial state, and what is known
//! about f), over the [`System`] trait that the engines evaluate, and the
//! [`SecondOrder`] extension that particle-like systems add.

mod mass;
mod system;

pub use mass::Mass;
pub(crate) use mass::Split;

use system::forward_system;
pub(crate) use system::Plain;
pub use system::{BlockSink, SecondOrder, Span, StepMap, System};

use crate::{Event, Real, Sparsity, State};

/// An initial-value problem dx/dt = f(t, x), x(t0) = x0, integrated to t1, together
/// with what is known about f (its Jacobian as a closure, its sparsity, that it does
/// not depend on t) and the events to look for.
///
/// ```
/// use ode::{solve, Method, Options, Problem};
/// // ROBER, stiff, with its Jacobian: two closures.
/// let mut p = Problem::new(
///     |_t, y: &Vec<f64>, dy: &mut Vec<f64>| {
///         dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
///         dy[2] = 3e7 * y[1] * y[1];
///         dy[1] = -dy[0] - dy[2];
///     },
///     0.0, 40.0, vec![1.0, 0.0, 0.0],
/// )
/// .jacobian(|_t, y: &Vec<f64>, j: &mut [f64]| {
///     // Column-major: j[col * 3 + row] = ∂f_row/∂y_col.
///     j[0] = -0.04;
///     j[1] = 0.04;
///     j[3] = 1e4 * y[2];
///     j[4] = -1e4 * y[2] - 6e7 * y[1];
///     j[5] = 6e7 * y[1];
///     j[6] = 1e4 * y[1];
///     j[7] = -1e4 * y[1];
/// })
/// .autonomous();
/// let sol = solve(&mut p, Method::by_name("radau5")?, &Options::tol(1e-8, 1e-10))
///     .map_err(|f| f.error)?;
/// assert!((sol.y[0][0] - 0.7158270687).abs() < 1e-7);
/// assert!(sol.stats.jac_evals > 0);
/// # Ok::<(), ode::SolveError>(())
/// ```
pub struct Problem<'a, T: Real, S: State<T>, W> {
    pub(crate) sys: W,
    /// Start of the span.
    pub t0: T,
    /// End of the span (before t0 integrates backwards).
    pub t1: T,
    /// Initial state.
    pub x0: S,
    pub(crate) events: Vec<Event<'a, T, S>>,
    pub(crate) after_step: Option<Box<StepMap<'a, T>>>,
}

/// f given as a closure, with an optional Jacobian closure `J` ([`NoJacobian`],
/// [`DenseJacobian`] or [`SparseJacobian`]): the system a [`Problem::new`] holds.
pub struct Closures<F, J> {
    f: F,
    jac: J,
    sparsity: Option<Sparsity>,
    autonomous: bool,
    mass: Option<Mass>,
}

/// No Jacobian: the implicit methods use finite differences.
pub struct NoJacobian;

/// ∂f/∂x as a closure writing an n×n column-major matrix (zeroed before each call).
pub struct DenseJacobian<G>(G);

/// ∂f/∂x as a closure writing the entries of a sparsity pattern, column by column.
pub struct SparseJacobian<G>(G);

/// How a [`Closures`] system writes its Jacobian. Implemented by [`NoJacobian`],
/// [`DenseJacobian`] and [`SparseJacobian`]; users do not implement it.
pub trait JacobianClosure<T, S> {
    /// Writes the dense Jacobian; false when there is none.
    fn dense(&mut self, _t: T, _x: &S, _jac: &mut [T]) -> bool {
        false
    }
    /// Writes the sparse Jacobian's entries; false when there is none.
    fn sparse(&mut self, _t: T, _x: &S, _values: &mut [T]) -> bool {
        false
    }
}

impl<T, S> JacobianClosure<T, S> for NoJacobian {}

impl<T, S, G: FnMut(T, &S, &mut [T])> JacobianClosure<T, S> for DenseJacobian<G> {
    #[inline]
    fn dense(&mut self, t: T, x: &S, jac: &mut [T]) -> bool {
        (self.0)(t, x, jac);
        true
    }
}

impl<T, S, G: FnMut(T, &S, &mut [T])> JacobianClosure<T, S> for SparseJacobian<G> {
    #[inline]
    fn sparse(&mut self, t: T, x: &S, values: &mut [T]) -> bool {
        (self.0)(t, x, values);
        true
    }
}

impl<T, S, F, J> System<T, S> for Closures<F, J>
where
    T: Real,
    S: State<T>,
    F: FnMut(T, &S, &mut S),
    J: JacobianClosure<T, S>,
{
    #[inline]
    fn rhs(&mut self, t: T, x: &S, dxdt: &mut S) {
        (self.f)(t, x, dxdt)
    }
    fn jacobian(&mut self, t: T, x: &S, jac: &mut [T]) -> bool {
        self.jac.dense(t, x, jac)
    }
    fn is_autonomous(&self) -> bool {
        self.autonomous
    }
    fn sparsity(&self) -> Option<Sparsity> {
        self.sparsity.clone()
    }
    fn sparse_jacobian(&mut self, t: T, x: &S, values: &mut [T]) -> bool {
        self.jac.sparse(t, x, values)
    }
    fn mass(&self) -> Option<&Mass> {
        self.mass.as_ref()
    }
}

impl<T: Real, S: State<T>, F, J> SecondOrder<T, S> for Closures<F, J> where Self: System<T, S> {}

/// A user's [`System`] without second-order structure, owned by a [`Problem`]
/// ([`Problem::from_system`]).
pub struct FirstOrder<G>(pub G);

impl<T: Real, S: State<T>, G: System<T, S>> System<T, S> for FirstOrder<G> {
    forward_system!();
}

impl<T: Real, S: State<T>, G: System<T, S>> SecondOrder<T, S> for FirstOrder<G> {}

impl<'a, T: Real, S: State<T>, F: FnMut(T, &S, &mut S)> Problem<'a, T, S, Closures<F, NoJacobian>> {
    /// dx/dt = f(t, x) from x(t0) = x0 to t1, f a closure writing into its third
    /// argument.
    pub fn new(f: F, t0: T, t1: T, x0: S) -> Self {
        Self {
            sys: Closures {
                f,
                jac: NoJacobian,
                sparsity: None,
                autonomous: false,
                mass: None,
            },
            t0,
            t1,
            x0,
            events: Vec::new(),
            after_step: None,
        }
    }
}

impl<'a, T: Real, S: State<T>, F, J> Problem<'a, T, S, Closures<F, J>> {
    fn with_jac<K>(self, jac: K, sparsity: Option<Sparsity>) -> Problem<'a, T, S, Closures<F, K>> {
        let Closures {
            f,
            autonomous,
            mass,
            ..
        } = self.sys;
        Problem {
            sys: Closures {
                f,
                jac,
                sparsity,
                autonomous,
                mass,
            },
            t0: self.t0,
            t1: self.t1,
            x0: self.x0,
            events: self.events,
            after_step: self.after_step,
        }
    }

    /// ∂f/∂x as a closure `j(t, x, jac)` writing an n×n column-major matrix
    /// (`jac[col·n + row]`, zeroed before each call). The implicit methods use it
    /// instead of finite differences.
    pub fn jacobian<G: FnMut(T, &S, &mut [T])>(
        self, j: G,
    ) -> Problem<'a, T, S, Closures<F, DenseJacobian<G>>> {
        let sparsity = self.sys.sparsity.clone();
        self.with_jac(DenseJacobian(j), sparsity)
    }

    /// ∂f/∂x on a sparsity pattern: `j(t, x, values)` writes the pattern's entries
    /// column by column (zeroed before each call). Large problems then factor with a
    /// sparse LU.
    pub fn sparse_jacobian<G: FnMut(T, &S, &mut [T])>(
        self, pattern: Sparsity, j: G,
    ) -> Problem<'a, T, S, Closures<F, SparseJacobian<G>>> {
        self.with_jac(SparseJacobian(j), Some(pattern))
    }

    /// The sparsity pattern of ∂f/∂x (without the Jacobian itself: it is then found by
    /// finite differences, one f evaluation per colour of the pattern).
    pub fn sparsity(mut self, pattern: Sparsity) -> Self {
        self.sys.sparsity = Some(pattern);
        self
    }

    /// The constant mass matrix M of M·x' = f(t, x). A singular M (zero rows for
    /// algebraic equations) makes the problem an index-1 differential-algebraic system,
    /// which radau5, bdf, ndf, rodas4 and rodas5p solve; the initial state must satisfy
    /// the algebraic equations (or see [`crate::Options::with_consistent_initialisation`]).
    ///
    /// ```
    /// use ode::{problem::Mass, solve, Method, Options, Problem};
    /// // ROBER with the conservation law as its third equation: 0 = y1 + y2 + y3 − 1.
    /// let mut p = Problem::new(
    ///     |_t, y: &Vec<f64>, f: &mut Vec<f64>| {
    ///         f[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
    ///         f[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] * y[1];
    ///         f[2] = y[0] + y[1] + y[2] - 1.0;
    ///     },
    ///     0.0, 40.0, vec![1.0, 0.0, 0.0],
    /// )
    /// .mass(Mass::diagonal(&[1.0, 1.0, 0.0])?);
    /// let sol = solve(&mut p, Method::by_name("radau5")?, &Options::tol(1e-8, 1e-10))
    ///     .map_err(|f| f.error)?;
    /// assert!((sol.y[0][0] - 0.7158270687).abs() < 1e-7);
    /// # Ok::<(), ode::SolveError>(())
    /// ```
    pub fn mass(mut self, m: Mass) -> Self {
        self.sys.mass = Some(m);
        self
    }

    /// f does not depend on t (Rosenbrock methods then skip ∂f/∂t).
    pub fn autonomous(mut self) -> Self {
        self.sys.autonomous = true;
        self
    }
}

impl<'a, T: Real, S: State<T>, G: System<T, S>> Problem<'a, T, S, FirstOrder<G>> {
    /// A problem over a type implementing [`System`] (which carries its own Jacobian,
    /// sparsity and autonomy).
    pub fn from_system(sys: G, t0: T, t1: T, x0: S) -> Self {
        Self {
            sys: FirstOrder(sys),
            t0,
            t1,
            x0,
            events: Vec::new(),
            after_step: None,
        }
    }
}

impl<'a, T: Real, S: State<T>, G: SecondOrder<T, S>> Problem<'a, T, S, G> {
    /// A problem over a [`SecondOrder`] system, whose state layout the symplectic
    /// methods follow.
    pub fn second_order(sys: G, t0: T, t1: T, x0: S) -> Self {
        Self {
            sys,
            t0,
            t1,
            x0,
            events: Vec::new(),
            after_step: None,
        }
    }
}

impl<'a, T: Real, S: State<T>, W> Problem<'a, T, S, W> {
    /// Adds an event: a root of g(t, x) to locate (and act on) during the solve.
    pub fn event(mut self, e: Event<'a, T, S>) -> Self {
        self.events.push(e);
        self
    }

    /// Adds events (see [`Problem::event`]).
    pub fn events(mut self, es: impl IntoIterator<Item = Event<'a, T, S>>) -> Self {
        self.events.extend(es);
        self
    }

    /// A map applied by [`crate::solve`] after every accepted step that no event cut
    /// short: `map(step, 0, before, after)` with the whole state at the step's start
    /// and, to change, at its end; it returns whether it changed it (the integration
    /// then restarts there). For projections that are not events: a particle held in
    /// resting contact, a state kept on its manifold.
    pub fn after_step(
        mut self, map: impl FnMut(Span<T>, usize, &[T], &mut [T]) -> bool + 'a,
    ) -> Self {
        self.after_step = Some(Box::new(map));
        self
    }

    /// The system (for example to read counters kept inside it).
    pub fn system(&self) -> &W {
        &self.sys
    }

    /// The system, mutably (to change a parameter between solves).
    pub fn system_mut(&mut self) -> &mut W {
        &mut self.sys
    }
}
