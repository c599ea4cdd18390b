//! The stepwise integrator: one accepted step at a time, with dense output over the
//! last step. The driver in [`crate::solve`] (output times, events) is built on it, and
//! so can any caller that wants to own the time loop.

use crate::control::{ControlState, Controller, Options};
use crate::driver::{self, Attempt, Clock, Engine, Next};
use crate::erk::{self, Coeffs};
use crate::implicit::Implicit;
use crate::methods::Method;
use crate::symplectic::{self, Kind};
use crate::tableau::ButcherTableau;
use crate::{Real, SolveError, State, Stats, System};

/// The explicit Runge–Kutta and symplectic engine behind [`Integrator`].
pub(crate) struct Explicit<T: Real, S: State<T>> {
    tableau: &'static ButcherTableau,
    co: Coeffs<T>,
    k: Vec<S>,
    ytmp: S,
    ynew: S,
    pub(crate) y: S,
    yprev: S,
    /// Time, step sizes, end point, counters: what the driver owns.
    pub(crate) clock: Clock<T>,
    opts: Options<T>,
    atol: Vec<T>,
    /// Order of the error estimate + 1, the controller's exponent base.
    k_exp: T,
    ctl: ControlState<T>,
    /// The options' controller, or the method's own.
    controller: Controller,
    /// f(t, y) sits in the extended slot `fnew`, not yet moved to `k[0]`.
    k0_pending: bool,
    extras_ready: bool,
    /// Error norm of the last attempted step.
    last_err: T,
    /// The symplectic scheme, when the method is one (its dense output and end-of-step
    /// evaluation come from the Hermite continuation of `tableau` = Euler's).
    pub(crate) symplectic: Option<Kind>,
    /// Component that was not finite in the last rejected attempt, if any.
    nan_index: Option<usize>,
    /// Tile scratch of blockwise systems under fixed-step symplectic methods (empty
    /// otherwise), and whether the last step already wrote f(t + h, y_new).
    tile: Vec<T>,
    fnew_done: Option<Option<usize>>,
    /// Scratch of the span engine ([`symplectic::advance_tiled`]; allocated on first
    /// use) and its step schedule, kept so that spans after the first allocate nothing.
    span_tile: Vec<T>,
    schedule: Vec<(T, T, T)>,
}

impl<T: Real, S: State<T>> Explicit<T, S> {
    /// Validates the inputs, allocates every buffer, evaluates f(t0, y0) and picks the
    /// first step.
    pub(crate) fn new<F: System<T, S>>(
        tableau: &'static ButcherTableau,
        sys: &mut F,
        t0: T,
        y0: S,
        t1: T,
        opts: &Options<T>,
    ) -> Result<Self, SolveError> {
        let atol = crate::control::validate_start(t0, &y0, t1, opts)?;
        let mut clock = Clock::new(t0, t1, opts);
        if clock.adaptive && !tableau.is_embedded() {
            return Err(SolveError::Unsupported {
                method: tableau.name,
                reason: "has no error estimate, so it needs a fixed step (set h)",
            });
        }
        let co = Coeffs::new(tableau);
        let mut k: Vec<S> = (0..co.ext_len).map(|_| y0.zeros_like()).collect();
        sys.rhs(t0, &y0, &mut k[0]);
        clock.stats.rhs_evals += 1;
        if let Some(i) = k[0].first_non_finite() {
            return Err(SolveError::NonFiniteDerivative {
                t: t0.as_f64(),
                index: i,
            });
        }
        let k_exp = T::lit(match (tableau.btilde_low, tableau.embedded_order) {
            (Some(_), _) => tableau.order as f64,
            (None, Some(q)) => q as f64 + 1.0,
            (None, None) => tableau.order as f64 + 1.0,
        });
        let mut it = Self {
            tableau,
            co,
            ytmp: y0.zeros_like(),
            ynew: y0.zeros_like(),
            // Read only after a step has swapped the old state in; zeros are pages the
            // system need not touch (large states allocate lazily).
            yprev: y0.zeros_like(),
            k: Vec::new(),
            y: y0,
            clock,
            opts: opts.clone(),
            atol,
            k_exp,
            ctl: ControlState::new(),
            controller: opts.controller.unwrap_or(Controller::PI {
                beta: tableau.pi_beta,
            }),
            k0_pending: false,
            extras_ready: false,
            last_err: T::zero(),
            symplectic: None,
            nan_index: None,
            tile: Vec::new(),
            fnew_done: None,
            span_tile: Vec::new(),
            schedule: Vec::new(),
        };
        std::mem::swap(&mut it.k, &mut k);
        it.clock.h = match it.clock.given_first_step(opts) {
            Some(h) => h,
            None => it.clock.dir * it.initial_step(sys),
        };
        Ok(it)
    }

    /// [`Integrator::new`] for any registry method.
    pub(crate) fn with_method<F: System<T, S>>(
        method: Method,
        sys: &mut F,
        t0: T,
        y0: S,
        t1: T,
        opts: &Options<T>,
    ) -> Result<Self, SolveError> {
        match method {
            Method::Explicit(tab) => Self::new(tab, sys, t0, y0, t1, opts),
            Method::Implicit(_) | Method::Auto => Err(SolveError::Unsupported {
                method: method.name(),
                reason: "is not an explicit method",
            }),
            Method::Symplectic(s) => {
                let n = y0.dim();
                let block = sys.second_order_block().unwrap_or(n);
                if n == 0 || n % 2 != 0 || block == 0 || block % 2 != 0 || n % block != 0 {
                    return Err(if n == 0 {
                        SolveError::EmptyState
                    } else {
                        SolveError::NotSecondOrder { method: s.name, n }
                    });
                }
                if opts.h.is_none() && opts.substeps.is_none() {
                    return Err(SolveError::Unsupported {
                        method: s.name,
                        reason: "has fixed steps: set h (or substeps)",
                    });
                }
                let mut it = Self::new(&erk::EULER, sys, t0, y0, t1, opts)?;
                it.symplectic = Some(s.kind);
                if sys.is_blockwise() && s.kind != Kind::Yoshida4 {
                    let len = (symplectic::TILE_BLOCKS * block).min(n);
                    it.tile = vec![T::zero(); 2 * len];
                }
                Ok(it)
            }
        }
    }

    fn initial_step<F: System<T, S>>(&mut self, sys: &mut F) -> T {
        crate::control::initial_step(
            sys,
            self.clock.t,
            &self.y,
            &self.k[0],
            self.clock.tend,
            &self.atol,
            &self.opts,
            self.tableau.order,
            &mut self.ytmp,
            &mut self.ynew,
            &mut self.clock.stats.rhs_evals,
        )
    }

    /// f(t, y) at the current point.
    pub fn dydt(&self) -> &S {
        if self.k0_pending {
            &self.k[self.co.fnew]
        } else {
            &self.k[0]
        }
    }
    /// Error norm of the last attempted step (weighted RMS of the embedded estimate;
    /// 0 for methods without one, NaN if a stage was not finite).
    pub fn error_estimate(&self) -> T {
        self.last_err
    }
    /// The method.
    pub fn tableau(&self) -> &'static ButcherTableau {
        self.tableau
    }

    /// h·ρ of the last accepted step, where ρ = ‖k_s − k_{s−1}‖ / ‖y_s − y_{s−1}‖
    /// estimates the dominant eigenvalue's modulus from the last two stages, which
    /// both sit at t + h (Hairer's stiffness test in DOPRI5). None for tableaux without
    /// two stages at c = 1, or before the first step.
    pub(crate) fn stiffness_hrho(&self) -> Option<T> {
        let tab = self.tableau;
        let s = tab.stages();
        if !tab.fsal
            || s < 3
            || tab.c[s - 2] != 1.0
            || self.clock.hlast == T::zero()
            || self.symplectic.is_some()
        {
            return None;
        }
        let (mut num, mut den) = (T::zero(), T::zero());
        let h = self.clock.hlast;
        for i in 0..self.y.dim() {
            let dk = self.k[s - 1].as_slice()[i] - self.k[s - 2].as_slice()[i];
            let mut dy = T::zero();
            for j in 0..s - 1 {
                let aj = tab.a[s - 1].get(j).copied().unwrap_or(0.0)
                    - tab.a[s - 2].get(j).copied().unwrap_or(0.0);
                if aj != 0.0 {
                    dy = dy + T::lit(aj) * self.k[j].as_slice()[i];
                }
            }
            num = num + dk * dk;
            den = den + (h * dy) * (h * dy);
        }
        if den > T::zero() {
            Some(h.abs() * (num / den).sqrt())
        } else {
            None
        }
    }

    /// The span from (t0, *y) to the end point in one go, when the method is fixed-step
    /// symplectic Euler or Verlet and the system blockwise: the steps
    /// [`Explicit::step`] would take (same sizes, same checks, same bits) run tile by
    /// tile through [`symplectic::advance_tiled`], and the end state is swapped into
    /// *y. Returns false, having changed nothing the slow path depends on, when the
    /// method does not allow it or a step would fail (too many steps, step underflow,
    /// a value not finite): the caller then steps one step at a time, which reports it.
    pub(crate) fn span_blockwise<F: System<T, S>>(
        &mut self,
        sys: &mut F,
        t0: T,
        y: &mut S,
        post: Option<&mut crate::BlockMap<'_, T>>,
    ) -> bool {
        let kind = match self.symplectic {
            Some(k) if k != Kind::Yoshida4 && !self.tile.is_empty() && !self.clock.adaptive => k,
            _ => return false,
        };
        if y.dim() != self.y.dim() || (self.clock.tend - t0) * self.clock.dir <= T::zero() {
            return false;
        }
        self.schedule.clear();
        let (mut t, mut steps) = (t0, self.clock.stats.steps);
        loop {
            if !self.clock.budget_left(steps) {
                return false;
            }
            let (h, last, too_small) = self.clock.next_attempt(t);
            if too_small {
                return false;
            }
            let t_new = if last { self.clock.tend } else { t + h };
            self.schedule.push((t, h, t_new));
            steps += 1;
            if last {
                break;
            }
            t = t_new;
        }
        let n = y.dim();
        let block = sys.second_order_block().unwrap_or(n);
        let need = 3 * (symplectic::SPAN_TILE_BLOCKS * block).min(n);
        if self.span_tile.len() < need {
            self.span_tile = vec![T::zero(); need];
        }
        if !symplectic::advance_tiled(
            kind,
            sys,
            self.clock.tend,
            &self.schedule,
            y,
            &mut self.ynew,
            &mut self.span_tile,
            post,
        ) {
            return false;
        }
        std::mem::swap(y, &mut self.ynew);
        let k = self.schedule.len();
        // No dense output is kept over the span: the stepper stands at its end.
        self.clock.t = self.clock.tend;
        self.clock.tprev = self.clock.t;
        self.clock.hlast = T::zero();
        self.clock.stats.steps += k;
        self.clock.stats.accepted += k;
        // As the restart and the steps would have counted them.
        self.clock.stats.rhs_evals += 1 + k * if kind == Kind::Euler { 1 } else { 2 };
        self.k0_pending = false;
        self.extras_ready = false;
        self.clock.finished = true;
        true
    }

    /// Restarts at (t, y), e.g. after an event changed the state: f is re-evaluated, the
    /// step size and controller history are kept.
    pub fn restart<F: System<T, S>>(&mut self, sys: &mut F, t: T, y: &S) -> Result<(), SolveError> {
        if let Some(i) = y.first_non_finite() {
            return Err(SolveError::NonFiniteState {
                t: t.as_f64(),
                index: i,
                h: self.clock.h.as_f64(),
            });
        }
        self.y.copy_from(y);
        self.restart_current(sys, t)
    }

    /// Restarts at (t, the current y), which the caller has changed in place.
    pub(crate) fn restart_current<F: System<T, S>>(
        &mut self,
        sys: &mut F,
        t: T,
    ) -> Result<(), SolveError> {
        if let Some(i) = self.y.first_non_finite() {
            return Err(SolveError::NonFiniteState {
                t: t.as_f64(),
                index: i,
                h: self.clock.h.as_f64(),
            });
        }
        self.clock.reset_at(t);
        self.k0_pending = false;
        self.extras_ready = false;
        sys.rhs(t, &self.y, &mut self.k[0]);
        self.clock.stats.rhs_evals += 1;
        if let Some(i) = self.k[0].first_non_finite() {
            return Err(SolveError::NonFiniteDerivative {
                t: t.as_f64(),
                index: i,
            });
        }
        Ok(())
    }

    /// Takes one accepted step (see [`driver::step`]). Returns the new time.
    pub fn step<F: System<T, S>>(&mut self, sys: &mut F) -> Result<T, SolveError> {
        driver::step(self, sys)
    }

    /// Moves to the accepted point and evaluates f there (FSAL methods have it already).
    fn move_to<F: System<T, S>>(
        &mut self,
        sys: &mut F,
        h: T,
        last: bool,
    ) -> Result<(), SolveError> {
        std::mem::swap(&mut self.yprev, &mut self.y);
        std::mem::swap(&mut self.y, &mut self.ynew);
        self.clock.advance(h, last);
        self.extras_ready = false;
        // A tiled step has evaluated (and checked) f at the new point already.
        let done = self.fnew_done.take();
        if !self.co.fsal && done.is_none() {
            sys.rhs(self.clock.t, &self.y, &mut self.k[self.co.fnew]);
            self.clock.stats.rhs_evals += 1;
        }
        self.k0_pending = true;
        let bad = match done {
            Some(d) => d,
            None => self.k[self.co.fnew].first_non_finite(),
        };
        if let Some(i) = bad {
            return Err(SolveError::NonFiniteDerivative {
                t: self.clock.t.as_f64(),
                index: i,
            });
        }
        Ok(())
    }

    /// The state at time `t` inside the last accepted step, from the method's
    /// continuous extension (evaluating its extra stages on first use).
    ///
    /// Before any step, or for t outside the last step, the result is the
    /// extrapolation of the same polynomial.
    pub fn dense<F: System<T, S>>(&mut self, sys: &mut F, t: T, out: &mut S) {
        if self.clock.hlast == T::zero() {
            out.copy_from(&self.y);
            return;
        }
        if t == self.clock.t {
            out.copy_from(&self.y);
            return;
        }
        if !self.extras_ready && !self.co.extra.is_empty() {
            erk::extra_stages(
                &self.co,
                sys,
                self.clock.tprev,
                self.clock.hlast,
                &self.yprev,
                &mut self.k,
                &mut self.ytmp,
                &mut self.clock.stats.rhs_evals,
            );
        }
        self.extras_ready = true;
        let theta = (t - self.clock.tprev) / self.clock.hlast;
        erk::dense(
            &self.co,
            theta,
            self.clock.hlast,
            &self.yprev,
            &self.y,
            &self.k,
            out,
        );
    }
}

impl<T: Real, S: State<T>> Engine<T, S> for Explicit<T, S> {
    fn clock(&self) -> &Clock<T> {
        &self.clock
    }
    fn clock_mut(&mut self) -> &mut Clock<T> {
        &mut self.clock
    }

    fn begin<F: System<T, S>>(&mut self, _sys: &mut F) -> Result<(), SolveError> {
        if self.k0_pending {
            self.k.swap(0, self.co.fnew);
            self.k0_pending = false;
        }
        Ok(())
    }

    fn attempt<F: System<T, S>>(
        &mut self,
        sys: &mut F,
        h: T,
        last: bool,
    ) -> Result<Attempt<T>, SolveError> {
        let err = match self.symplectic {
            Some(kind) if !self.tile.is_empty() => {
                let (k0, rest) = self.k.split_at_mut(1);
                let check = symplectic::step_tiled(
                    kind,
                    sys,
                    self.clock.t,
                    h,
                    if last {
                        self.clock.tend
                    } else {
                        self.clock.t + h
                    },
                    &self.y,
                    &k0[0],
                    &mut self.ynew,
                    &mut rest[self.co.fnew - 1],
                    &mut self.tile,
                    &mut self.clock.stats.rhs_evals,
                );
                if let Some(i) = check.state {
                    return Err(SolveError::NonFiniteState {
                        t: (self.clock.t + h).as_f64(),
                        index: i,
                        h: h.abs().as_f64(),
                    });
                }
                self.fnew_done = Some(check.deriv);
                T::zero()
            }
            Some(kind) => {
                // k = [f(t, y), scratch]: the scratch slot is where accept() writes
                // f(t + h, y_new) afterwards.
                let (k0, rest) = self.k.split_at_mut(1);
                symplectic::step(
                    kind,
                    sys,
                    self.clock.t,
                    h,
                    &self.y,
                    &k0[0],
                    &mut self.ynew,
                    &mut rest[0],
                    &mut self.ytmp,
                    &mut self.clock.stats.rhs_evals,
                );
                if kind == Kind::Verlet
                    && !self.clock.adaptive
                    && self.co.fnew == 1
                    && sys.acceleration_ignores_velocity()
                {
                    // The scratch holds f(t + h, [x₁, v_pred]) = [v_pred, a(x₁)]: with
                    // velocity-free accelerations only the first half changes.
                    let (bad_y, bad_f) =
                        symplectic::finish_velocity_free(sys, &self.ynew, &mut rest[0]);
                    if let Some(i) = bad_y {
                        return Err(SolveError::NonFiniteState {
                            t: (self.clock.t + h).as_f64(),
                            index: i,
                            h: h.abs().as_f64(),
                        });
                    }
                    self.fnew_done = Some(bad_f);
                }
                T::zero()
            }
            None => erk::step(
                &self.co,
                sys,
                self.clock.t,
                h,
                &self.y,
                &mut self.ynew,
                &mut self.k,
                &mut self.ytmp,
                &self.atol,
                self.opts.rtol,
                &mut self.clock.stats.rhs_evals,
            ),
        };
        self.last_err = err;
        self.nan_index = if err.is_nan() {
            self.ynew.first_non_finite().or(Some(0))
        } else {
            None
        };
        if !self.clock.adaptive {
            // A tiled step has checked the new state already.
            let bad = match self.fnew_done {
                Some(_) => None,
                None => self.ynew.first_non_finite(),
            };
            if let Some(i) = bad {
                return Err(SolveError::NonFiniteState {
                    t: (self.clock.t + h).as_f64(),
                    index: i,
                    h: h.abs().as_f64(),
                });
            }
        }
        Ok(Attempt::Done(err))
    }

    fn accept<F: System<T, S>>(&mut self, sys: &mut F, h: T, last: bool) -> Result<(), SolveError> {
        let r = self.move_to(sys, h, last);
        if self.clock.adaptive {
            return r;
        }
        // In fixed-step mode an overflowing derivative means the step is beyond the
        // method's stability limit: say so.
        r.map_err(|e| match e {
            SolveError::NonFiniteDerivative { t, index } => SolveError::NonFiniteState {
                t,
                index,
                h: h.abs().as_f64(),
            },
            e => e,
        })
    }

    fn propose(&mut self, h: T, err: T, _last: bool) -> Next<T> {
        let fac = self
            .ctl
            .accept(self.controller, self.k_exp, err, &self.opts);
        Next::Propose(self.clock.capped(h * fac, h))
    }

    fn reject(&mut self, h: T, err: T) -> T {
        h * ControlState::reject(self.k_exp, err, &self.opts)
    }

    fn failure(&self, h: T) -> SolveError {
        match self.nan_index {
            Some(index) => SolveError::NonFiniteDerivative {
                t: self.clock.t.as_f64(),
                index,
            },
            None => self.clock.underflow(h, &self.y),
        }
    }
}

/// Integrates one system with one method of the registry, a step at a time.
///
/// All buffers are allocated in [`Integrator::new`] / [`Integrator::with_method`];
/// [`Integrator::step`] and [`Integrator::dense`] never allocate (`auto` allocates
/// once when it switches method). An `Integrator` is a [`Stepper`] together with the
/// system it owns.
///
/// ```
/// use ode::{Integrator, Options, erk::DOPRI5};
/// let f = |_t: f64, x: &Vec<f64>, dx: &mut Vec<f64>| dx[0] = -x[0];
/// let mut it = Integrator::new(&DOPRI5, f, 0.0, vec![1.0], 1.0, &Options::tol(1e-10, 1e-12)).unwrap();
/// while !it.finished() {
///     it.step().unwrap();
/// }
/// assert!((it.y()[0] - (-1.0f64).exp()).abs() < 1e-9);
/// ```
pub struct Integrator<T: Real, S: State<T>, F: System<T, S>> {
    sys: F,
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
/// let mut st = Stepper::with_method(m, &mut f, 0.0, vec![1.0], 1.0, &Options::fixed(0.01)).unwrap();
/// while !st.finished() {
///     st.step(&mut f).unwrap();
/// }
/// assert!((st.y()[0] - (-1.0f64).exp()).abs() < 1e-9);
/// ```
pub struct Stepper<T: Real, S: State<T>> {
    core: Core<T, S>,
    /// The state was taken out ([`Stepper::take_state`]): restart before stepping.
    taken: bool,
}

pub(crate) enum Core<T: Real, S: State<T>> {
    Explicit(Box<Explicit<T, S>>),
    Implicit(Box<Implicit<T, S>>),
    Auto(Box<crate::auto::Auto<T, S>>),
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
        }
    };
}

impl<T: Real, S: State<T>> Stepper<T, S> {
    /// A stepper for an explicit tableau.
    pub fn new<F: System<T, S>>(
        tableau: &'static ButcherTableau,
        sys: &mut F,
        t0: T,
        y0: S,
        t1: T,
        opts: &Options<T>,
    ) -> Result<Self, SolveError> {
        let e = Explicit::new(tableau, sys, t0, y0, t1, opts)?;
        Ok(Self {
            core: Core::Explicit(Box::new(e)),
            taken: false,
        })
    }

    /// A stepper for any registry method.
    pub fn with_method<F: System<T, S>>(
        method: Method,
        sys: &mut F,
        t0: T,
        y0: S,
        t1: T,
        opts: &Options<T>,
    ) -> Result<Self, SolveError> {
        let core = match method {
            Method::Explicit(_) | Method::Symplectic(_) => Core::Explicit(Box::new(
                Explicit::with_method(method, sys, t0, y0, t1, opts)?,
            )),
            Method::Implicit(s) => {
                Core::Implicit(Box::new(Implicit::new(s, sys, t0, y0, t1, opts)?))
            }
            Method::Auto => Core::Auto(Box::new(crate::auto::Auto::new(sys, t0, y0, t1, opts)?)),
        };
        Ok(Self { core, taken: false })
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
        }
    }
    /// f(t, y) at the current point (for BDF: the last corrector evaluation, which
    /// agrees with it to the Newton tolerance).
    pub fn dydt(&self) -> &S {
        match &self.core {
            Core::Explicit(e) => e.dydt(),
            Core::Implicit(i) => &i.base.fy,
            Core::Auto(a) => a.dydt(),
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
        }
    }
    /// Counters so far.
    pub fn stats(&self) -> Stats {
        match &self.core {
            Core::Explicit(e) => e.clock.stats,
            Core::Implicit(i) => i.base.clock.stats,
            Core::Auto(a) => a.stats(),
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
                None => e.tableau().name,
            },
            Core::Implicit(i) => i.scheme.name,
            Core::Auto(a) => a.active_name(),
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
        }
    }

    /// Moves the end of the span (same direction, not behind the current time).
    pub fn set_end(&mut self, t1: T) {
        match &mut self.core {
            Core::Explicit(e) => e.clock.set_end(t1),
            Core::Implicit(i) => i.base.clock.set_end(t1),
            Core::Auto(a) => a.set_end(t1),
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
        }
    }

    /// [`Stepper::restart`] at (t, *y) without copying the state where the engine allows
    /// (explicit and symplectic methods swap buffers): afterwards *y holds a buffer of
    /// the same dimension with unspecified contents.
    pub fn restart_swap<F: System<T, S>>(
        &mut self,
        sys: &mut F,
        t: T,
        y: &mut S,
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
    /// (fixed-step symplectic Euler or Verlet on a [blockwise](System::is_blockwise)
    /// system) each tile of blocks is taken through every step of the span while it is
    /// in cache: two passes over memory for the whole span instead of several per
    /// step, with the same bits, statistics and errors as the steps.
    ///
    /// On an error *y holds the last finite state reached and [`Stepper::t`] its
    /// time. Either way the stepper must be restarted before it steps again; its dense
    /// output is not kept.
    pub fn integrate_swap<F: System<T, S>>(
        &mut self,
        sys: &mut F,
        t0: T,
        y: &mut S,
        t1: T,
    ) -> Result<(), SolveError> {
        self.integrate_swap_then(sys, t0, y, t1, None)
    }

    /// [`Stepper::integrate_swap`], then `post(first, blocks)` on the end state: a map
    /// that acts on each block of [`System::second_order_block`] on its own (a
    /// particle's collision response), given the blocks `first..` it is handed. Where
    /// the span runs tile by tile it is applied to each tile while that is still in
    /// cache, which saves a pass over memory; otherwise once to the whole state
    /// (first = 0). On an error the state is as for `integrate_swap`, and `post` may
    /// have seen some tiles of the failed span: effects other than on the tiles should
    /// be kept only when the call succeeds.
    pub fn integrate_swap_then<F: System<T, S>>(
        &mut self,
        sys: &mut F,
        t0: T,
        y: &mut S,
        t1: T,
        mut post: Option<&mut crate::BlockMap<'_, T>>,
    ) -> Result<(), SolveError> {
        self.same_dim("the state", y)?;
        self.set_end(t1);
        if let Core::Explicit(e) = &mut self.core {
            if e.span_blockwise(sys, t0, y, post.as_deref_mut()) {
                self.taken = true;
                return Ok(());
            }
        }
        self.restart_swap(sys, t0, y)?;
        let mut result = Ok(());
        while !self.finished() {
            if let Err(e) = self.step(sys) {
                result = Err(e);
                break;
            }
        }
        self.take_state(y)?;
        if result.is_ok() {
            if let Some(post) = post {
                post(0, y.as_mut_slice());
            }
        }
        result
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
        }
    }
}

impl<T: Real, S: State<T>, F: System<T, S>> Integrator<T, S, F> {
    /// An integrator for an explicit tableau.
    pub fn new(
        tableau: &'static ButcherTableau,
        mut sys: F,
        t0: T,
        y0: S,
        t1: T,
        opts: &Options<T>,
    ) -> Result<Self, SolveError> {
        let st = Stepper::new(tableau, &mut sys, t0, y0, t1, opts)?;
        Ok(Self { sys, st })
    }

    /// An integrator for any registry method.
    pub fn with_method(
        method: Method,
        mut sys: F,
        t0: T,
        y0: S,
        t1: T,
        opts: &Options<T>,
    ) -> Result<Self, SolveError> {
        let st = Stepper::with_method(method, &mut sys, t0, y0, t1, opts)?;
        Ok(Self { sys, st })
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
    /// The system (for example to read counters kept inside it).
    pub fn system(&self) -> &F {
        &self.sys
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
        self.st.restart(&mut self.sys, t, y)
    }
    /// Takes one accepted step (retrying rejected attempts) towards the end point, never
    /// past it. Returns the new time.
    pub fn step(&mut self) -> Result<T, SolveError> {
        self.st.step(&mut self.sys)
    }
    /// The state at time `t` inside the last accepted step (see [`Stepper::dense`]).
    pub fn dense(&mut self, t: T, out: &mut S) {
        self.st.dense(&mut self.sys, t, out)
    }
}
