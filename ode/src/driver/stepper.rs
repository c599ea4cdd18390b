//! The stepwise integrators: [`Integrator`] owns its [`Problem`]; [`Stepper`] is lent
//! the system on each call. Both take one accepted step at a time through
//! [`crate::driver::step`] and give dense output over the last step.

use crate::control::Options;
use crate::driver::Start;
use crate::implicit::Implicit;
use crate::methods::adams::Adams;
use crate::methods::auto::Auto;
use crate::methods::explicit::Explicit;
use crate::methods::Method;
use crate::problem::Plain;
use crate::symplectic;
use crate::tableau::ButcherTableau;
use crate::{Problem, Real, SecondOrder, SolveError, Span, State, Stats, StepMap, System};

/// Integrates one system with one method of the registry, a step at a time.
///
/// All buffers are allocated in [`Integrator::new`]; [`Integrator::step`] and
/// [`Integrator::dense`] never allocate (`auto` allocates once when it switches
/// method). An `Integrator` is a [`Stepper`] together with the problem it owns (whose
/// events it does not look for: that is [`crate::solve`]'s work).
///
/// ```
/// use ode::{Integrator, Options, Problem, erk::DOPRI5};
/// let p = Problem::new(|_t: f64, x: &Vec<f64>, dx: &mut Vec<f64>| dx[0] = -x[0], 0.0, 1.0, vec![1.0]);
/// let mut it = Integrator::new(&DOPRI5, p, &Options::tol(1e-10, 1e-12))?;
/// while !it.finished() {
///     it.step()?;
/// }
/// assert!((it.y()[0] - (-1.0f64).exp()).abs() < 1e-9);
/// # Ok::<(), ode::SolveError>(())
/// ```
pub struct Integrator<'a, T: Real, S: State<T>, W> {
    problem: Problem<'a, T, S, W>,
    st: Stepper<T, S>,
}

/// The integrator without its system: each call that evaluates f borrows it. For
/// callers that keep the system inside a larger structure and lend it per call (a
/// particle simulation keeps one `Stepper` across frames, so that no frame allocates).
///
/// ```
/// use ode::{Method, Options, Stepper};
/// let mut f = |_t: f64, x: &Vec<f64>, dx: &mut Vec<f64>| dx[0] = -x[0];
/// let m = Method::by_name("rk4").unwrap();
/// let mut st = Stepper::new(m, &mut f, 0.0, vec![1.0], 1.0, &Options::fixed(0.01)).unwrap();
/// while !st.finished() {
///     st.step(&mut f).unwrap();
/// }
/// assert!((st.y()[0] - (-1.0f64).exp()).abs() < 1e-9);
/// ```
pub struct Stepper<T: Real, S: State<T>> {
    core: Core<T, S>,
    /// The state was taken out ([`Stepper::take_state`]): restart before stepping.
    taken: bool,
    /// The states before and after a step that a [`StepMap`] is handed (made on first
    /// use, kept so that later spans allocate nothing).
    map_buffers: Option<(S, S)>,
}

pub(crate) enum Core<T: Real, S: State<T>> {
    Explicit(Box<Explicit<T, S>>),
    Implicit(Box<Implicit<T, S>>),
    Auto(Box<Auto<T, S>>),
    Adams(Box<Adams<T, S>>),
}

/// Forwards a call to whichever engine is running.
macro_rules! each {
    ($self:expr, $e:ident => $body:expr) => {
        match &$self.core {
            Core::Explicit($e) => $body,
            Core::Implicit(i) => {
                let $e = &i.base;
                $body
            }
            Core::Auto(a) => a.with_active(|$e| $body, |$e| $body),
            Core::Adams($e) => $body,
        }
    };
}

impl<T: Real, S: State<T>> Stepper<T, S> {
    /// A stepper for any method: a registry [`Method`], an explicit tableau
    /// (`&erk::DOPRI5`), or an implicit or symplectic scheme.
    pub fn new<F: System<T, S>>(
        method: impl Into<Method>, sys: &mut F, t0: T, y0: S, t1: T, opts: &Options<T>,
    ) -> Result<Self, SolveError> {
        Self::second_order(method, &mut Plain(sys), t0, y0, t1, opts)
    }

    /// [`Stepper::new`] for a [`SecondOrder`] system: the symplectic methods follow its
    /// block layout (read here, once), and fixed-step symplectic Euler and Verlet
    /// evaluate a blockwise system a tile at a time.
    pub fn second_order<F: SecondOrder<T, S>>(
        method: impl Into<Method>, sys: &mut F, t0: T, y0: S, t1: T, opts: &Options<T>,
    ) -> Result<Self, SolveError> {
        let method = match (method.into(), sys.mass().filter(|m| !m.is_identity())) {
            (Method::Auto, Some(_)) => Method::Implicit(crate::methods::auto::stiff_choice(
                y0.dim(),
                opts.tol.rtol.as_f64(),
            )),
            (m @ (Method::Explicit(_) | Method::Symplectic(_) | Method::Adams), Some(mass)) => {
                return Err(SolveError::Unsupported {
                    method: m.name(),
                    reason: if mass.is_singular() {
                        "is explicit and cannot solve a differential-algebraic system (a \
                         singular mass matrix): use radau5, bdf, ndf, rodas4 or rodas5p"
                    } else {
                        "is explicit and does not take a mass matrix: use radau5, bdf, ndf, \
                         rodas4 or rodas5p"
                    },
                })
            }
            (m, _) => m,
        };
        let start = Start { t0, y0, t1, opts };
        let core = match method {
            Method::Explicit(_) | Method::Symplectic(_) => {
                Core::Explicit(Box::new(Explicit::with_method(method, sys, start)?))
            }
            Method::Implicit(s) => Core::Implicit(Box::new(Implicit::new(s, sys, start)?)),
            Method::Auto => Core::Auto(Box::new(Auto::new(sys, start)?)),
            Method::Adams => Core::Adams(Box::new(Adams::new(sys, start)?)),
        };
        Ok(Self {
            core,
            taken: false,
            map_buffers: None,
        })
    }

    /// Whether the end of the span has been reached.
    pub fn finished(&self) -> bool {
        each!(self, e => e.clock.finished)
    }
    /// Current time.
    pub fn t(&self) -> T {
        each!(self, e => e.clock.t)
    }
    /// Start of the last accepted step.
    pub fn t_prev(&self) -> T {
        each!(self, e => e.clock.tprev)
    }
    /// Current state.
    pub fn y(&self) -> &S {
        match &self.core {
            Core::Explicit(e) => &e.y,
            Core::Implicit(i) => &i.base.y,
            Core::Auto(a) => a.y(),
            Core::Adams(e) => &e.y,
        }
    }
    /// f(t, y) at the current point (for BDF: the last corrector evaluation, which
    /// agrees with it to the Newton tolerance).
    pub fn dydt(&self) -> &S {
        match &self.core {
            Core::Explicit(e) => e.dydt(),
            Core::Implicit(i) => &i.base.fy,
            Core::Auto(a) => a.dydt(),
            Core::Adams(e) => e.dydt(),
        }
    }
    /// The step the integrator will try next (signed).
    pub fn next_step(&self) -> T {
        each!(self, e => e.clock.h)
    }
    /// Error norm of the last attempted step (weighted RMS of the method's estimate;
    /// 0 for methods without one, NaN if a stage was not finite).
    pub fn error_estimate(&self) -> T {
        match &self.core {
            Core::Explicit(e) => e.error_estimate(),
            Core::Implicit(i) => i.error_estimate(),
            Core::Auto(a) => a.error_estimate(),
            Core::Adams(e) => e.error_estimate(),
        }
    }
    /// Counters so far.
    pub fn stats(&self) -> Stats {
        match &self.core {
            Core::Explicit(e) => e.clock.stats,
            Core::Implicit(i) => i.base.clock.stats,
            Core::Auto(a) => a.stats(),
            Core::Adams(e) => e.clock.stats,
        }
    }
    /// The explicit tableau, when the running method is an explicit Runge–Kutta method.
    pub fn tableau(&self) -> Option<&'static ButcherTableau> {
        match &self.core {
            Core::Explicit(e) if e.symplectic.is_none() => Some(e.tableau()),
            _ => None,
        }
    }
    /// Name of the running method (for `auto`, the one active now).
    pub fn method_name(&self) -> &'static str {
        match &self.core {
            Core::Explicit(e) => match e.symplectic {
                Some(k) => symplectic::name_of(k),
                None => e.tableau().rk.name,
            },
            Core::Implicit(i) => i.scheme.name,
            Core::Auto(a) => a.active_name(),
            Core::Adams(_) => "adams",
        }
    }
    /// Where `auto` switched method: (time, the method switched to).
    pub fn switches(&self) -> &[(T, &'static str)] {
        match &self.core {
            Core::Auto(a) => a.switches(),
            _ => &[],
        }
    }
    /// The end of the span.
    pub fn t_end(&self) -> T {
        each!(self, e => e.clock.tend)
    }

    /// Sets the size of the next step (in fixed-step mode: of every step).
    pub fn set_step(&mut self, h: T) {
        match &mut self.core {
            Core::Explicit(e) => e.clock.set_step(h),
            Core::Implicit(i) => i.base.clock.set_step(h),
            Core::Auto(a) => a.set_step(h),
            Core::Adams(e) => e.clock.set_step(h),
        }
    }

    /// Moves the end of the span (same direction, not behind the current time).
    pub fn set_end(&mut self, t1: T) {
        match &mut self.core {
            Core::Explicit(e) => e.clock.set_end(t1),
            Core::Implicit(i) => i.base.clock.set_end(t1),
            Core::Auto(a) => a.set_end(t1),
            Core::Adams(e) => e.clock.set_end(t1),
        }
    }

    /// Restarts at (t, y), e.g. after an event changed the state: f is re-evaluated, the
    /// step size is kept. `y` must have the dimension the stepper was made with.
    pub fn restart<F: System<T, S>>(&mut self, sys: &mut F, t: T, y: &S) -> Result<(), SolveError> {
        self.same_dim("the restart state", y)?;
        self.taken = false;
        match &mut self.core {
            Core::Explicit(e) => e.restart(sys, t, y),
            Core::Implicit(i) => i.restart(sys, t, y),
            Core::Auto(a) => a.restart(sys, t, y),
            Core::Adams(e) => e.restart(sys, t, y),
        }
    }

    /// [`Stepper::restart`] at (t, *y) without copying the state where the engine allows
    /// (explicit and symplectic methods swap buffers): afterwards *y holds a buffer of
    /// the same dimension with unspecified contents.
    pub fn restart_swap<F: System<T, S>>(
        &mut self, sys: &mut F, t: T, y: &mut S,
    ) -> Result<(), SolveError> {
        match &mut self.core {
            Core::Explicit(e) if y.dim() == e.y.dim() => {
                std::mem::swap(&mut e.y, y);
                self.taken = false;
                let r = e.restart_current(sys, t);
                if r.is_err() {
                    // Leave the caller's state where it was.
                    std::mem::swap(&mut e.y, y);
                    self.taken = true;
                }
                r
            }
            _ => self.restart(sys, t, y),
        }
    }

    /// Integrates from (t0, *y) to t1 and hands the end state back in *y: in one call,
    /// what [`Stepper::set_end`], [`Stepper::restart_swap`], [`Stepper::step`] until
    /// finished and [`Stepper::take_state`] do. Where the method and system allow it
    /// (fixed-step symplectic Euler or Verlet on a [blockwise](SecondOrder::is_blockwise)
    /// system) each tile of blocks is taken through every step of the span while it is
    /// in cache: two passes over memory for the whole span instead of several per
    /// step, with the same bits, statistics and errors as the steps.
    ///
    /// On an error *y holds the last finite state reached and [`Stepper::t`] its
    /// time. Either way the stepper must be restarted before it steps again; its dense
    /// output is not kept.
    pub fn integrate_swap<F: System<T, S>>(
        &mut self, sys: &mut F, t0: T, y: &mut S, t1: T,
    ) -> Result<(), SolveError> {
        self.integrate_swap_then(&mut Plain(sys), t0, y, t1, None)
    }

    /// [`Stepper::integrate_swap`] with `post` applied after every accepted step: a
    /// [`StepMap`] given the state at the step's start and, to change, at its end (a
    /// particle's collision response). A change restarts the engine on the changed
    /// state, as an event's action would. Where the span runs tile by tile (see
    /// [`Stepper::integrate_swap`]) the map gets each tile of blocks after each of its
    /// steps, so it must act on each block of [`SecondOrder::second_order_block`] on its
    /// own; otherwise it gets the whole state (first = 0).
    ///
    /// The step budget (`max_steps`) counts the steps of this call. On an error the
    /// state is as for `integrate_swap`, and `post` may have seen steps of the failed
    /// span: effects other than on the state should be kept only when the call
    /// succeeds.
    pub fn integrate_swap_then<F: SecondOrder<T, S>>(
        &mut self, sys: &mut F, t0: T, y: &mut S, t1: T, mut post: Option<&mut StepMap<'_, T>>,
    ) -> Result<(), SolveError> {
        self.same_dim("the state", y)?;
        self.set_end(t1);
        self.open_span();
        if let Core::Explicit(e) = &mut self.core {
            if e.span_blockwise(sys, t0, y, post.as_deref_mut()) {
                self.taken = true;
                return Ok(());
            }
        }
        self.restart_swap(sys, t0, y)?;
        let mut result = Ok(());
        while !self.finished() {
            let Some(post) = post.as_deref_mut() else {
                if let Err(e) = self.step_with(sys) {
                    result = Err(e);
                    break;
                }
                continue;
            };
            // Out of self while the engine steps and restarts; made once a stepper.
            let (mut before, mut after) = match self.map_buffers.take() {
                Some(b) => b,
                None => (self.y().clone(), self.y().clone()),
            };
            before.copy_from(self.y());
            let stepped = self.step_with(sys);
            if stepped.is_ok() {
                after.copy_from(self.y());
                let (ta, tb) = (self.t_prev(), self.t());
                if post(
                    Span { t: ta, h: tb - ta },
                    0,
                    before.as_slice(),
                    after.as_mut_slice(),
                ) {
                    result = self.restart(sys, tb, &after);
                }
            } else {
                result = stepped.map(|_| ());
            }
            self.map_buffers = Some((before, after));
            if result.is_err() {
                break;
            }
        }
        self.take_state(y)?;
        result
    }

    /// Moves the step budget's start here (see [`Stepper::integrate_swap_then`]).
    fn open_span(&mut self) {
        match &mut self.core {
            Core::Explicit(e) => e.clock.open_span(),
            Core::Implicit(i) => i.base.clock.open_span(),
            Core::Auto(a) => a.open_span(),
            Core::Adams(e) => e.clock.open_span(),
        }
    }

    /// A typed error unless `v` has the state's dimension.
    fn same_dim(&self, what: &'static str, v: &S) -> Result<(), SolveError> {
        if v.dim() == self.y().dim() {
            return Ok(());
        }
        Err(SolveError::DimensionMismatch {
            what,
            expected: self.y().dim(),
            found: v.dim(),
        })
    }

    /// Moves the current state into *out (same dimension; swapped for explicit and
    /// symplectic methods, copied otherwise). The stepper must then be restarted
    /// ([`Stepper::restart`] or [`Stepper::restart_swap`]) before it steps again.
    pub fn take_state(&mut self, out: &mut S) -> Result<(), SolveError> {
        self.same_dim("the buffer for the state", out)?;
        match &mut self.core {
            Core::Explicit(e) => std::mem::swap(&mut e.y, out),
            _ => out.copy_from(self.y()),
        }
        self.taken = true;
        Ok(())
    }

    /// Takes one accepted step (retrying rejected attempts) towards the end point, never
    /// past it. Returns the new time.
    pub fn step<F: System<T, S>>(&mut self, sys: &mut F) -> Result<T, SolveError> {
        self.step_with(&mut Plain(sys))
    }

    /// [`Stepper::step`] for a [`SecondOrder`] system (with its block fast paths).
    pub fn step_second_order<F: SecondOrder<T, S>>(
        &mut self, sys: &mut F,
    ) -> Result<T, SolveError> {
        self.step_with(sys)
    }

    fn step_with<F: SecondOrder<T, S>>(&mut self, sys: &mut F) -> Result<T, SolveError> {
        if self.taken {
            return Err(SolveError::Unsupported {
                method: self.method_name(),
                reason: "cannot step after take_state without a restart",
            });
        }
        match &mut self.core {
            Core::Explicit(e) => e.step(sys),
            Core::Implicit(i) => i.step(sys),
            Core::Auto(a) => a.step(sys),
            Core::Adams(e) => e.step(sys),
        }
    }

    /// The state at time `t` inside the last accepted step, from the method's
    /// continuous extension (evaluating its extra stages on first use).
    ///
    /// Before any step, or for t outside the last step, the result is the
    /// extrapolation of the same polynomial.
    pub fn dense<F: System<T, S>>(&mut self, sys: &mut F, t: T, out: &mut S) {
        match &mut self.core {
            Core::Explicit(e) => e.dense(sys, t, out),
            Core::Implicit(i) => i.dense(t, out),
            Core::Auto(a) => a.dense(sys, t, out),
            Core::Adams(e) => e.dense(t, out),
        }
    }
}

impl<'a, T: Real, S: State<T>, W: SecondOrder<T, S>> Integrator<'a, T, S, W> {
    /// An integrator for `problem` with any method: a registry [`Method`], an explicit
    /// tableau (`&erk::DOPRI5`), or an implicit or symplectic scheme.
    pub fn new(
        method: impl Into<Method>, mut problem: Problem<'a, T, S, W>, opts: &Options<T>,
    ) -> Result<Self, SolveError> {
        let (t0, t1, x0) = (problem.t0, problem.t1, problem.x0.clone());
        let st = Stepper::second_order(method, &mut problem.sys, t0, x0, t1, opts)?;
        Ok(Self { problem, st })
    }

    /// Whether the end of the span has been reached.
    pub fn finished(&self) -> bool {
        self.st.finished()
    }
    /// Current time.
    pub fn t(&self) -> T {
        self.st.t()
    }
    /// Start of the last accepted step.
    pub fn t_prev(&self) -> T {
        self.st.t_prev()
    }
    /// Current state.
    pub fn y(&self) -> &S {
        self.st.y()
    }
    /// f(t, y) at the current point (see [`Stepper::dydt`]).
    pub fn dydt(&self) -> &S {
        self.st.dydt()
    }
    /// The step the integrator will try next (signed).
    pub fn next_step(&self) -> T {
        self.st.next_step()
    }
    /// Error norm of the last attempted step (see [`Stepper::error_estimate`]).
    pub fn error_estimate(&self) -> T {
        self.st.error_estimate()
    }
    /// Counters so far.
    pub fn stats(&self) -> Stats {
        self.st.stats()
    }
    /// The explicit tableau, when the running method is an explicit Runge–Kutta method.
    pub fn tableau(&self) -> Option<&'static ButcherTableau> {
        self.st.tableau()
    }
    /// Name of the running method (for `auto`, the one active now).
    pub fn method_name(&self) -> &'static str {
        self.st.method_name()
    }
    /// Where `auto` switched method: (time, the method switched to).
    pub fn switches(&self) -> &[(T, &'static str)] {
        self.st.switches()
    }
    /// The problem (for example to read counters kept inside its system).
    pub fn problem(&self) -> &Problem<'a, T, S, W> {
        &self.problem
    }
    /// The end of the span.
    pub fn t_end(&self) -> T {
        self.st.t_end()
    }
    /// Sets the size of the next step (in fixed-step mode: of every step).
    pub fn set_step(&mut self, h: T) {
        self.st.set_step(h)
    }
    /// Moves the end of the span (same direction, not behind the current time).
    pub fn set_end(&mut self, t1: T) {
        self.st.set_end(t1)
    }
    /// Restarts at (t, y), e.g. after an event changed the state: f is re-evaluated, the
    /// step size is kept.
    pub fn restart(&mut self, t: T, y: &S) -> Result<(), SolveError> {
        self.st.restart(&mut self.problem.sys, t, y)
    }
    /// Takes one accepted step (retrying rejected attempts) towards the end point, never
    /// past it. Returns the new time.
    pub fn step(&mut self) -> Result<T, SolveError> {
        self.st.step_with(&mut self.problem.sys)
    }
    /// The state at time `t` inside the last accepted step (see [`Stepper::dense`]).
    pub fn dense(&mut self, t: T, out: &mut S) {
        self.st.dense(&mut self.problem.sys, t, out)
    }
}
