//! The explicit engine: Runge–Kutta tableaux (FSAL, embedded estimates, lazy extra
//! dense stages, DOPRI5's stiffness estimate) and the symplectic schemes, which share
//! its Hermite dense output. The step loop is the driver's ([`crate::driver::step`]).

use crate::control::{ControlState, Controller, Options};
use crate::driver::{self, Attempt, Clock, Engine, Next, Start};
use crate::erk::{self, Coeffs};
use crate::methods::Method;
use crate::symplectic::{self, Kind};
use crate::tableau::ButcherTableau;
use crate::{Real, SecondOrder, SolveError, State, System};

/// The explicit Runge–Kutta and symplectic engine.
pub(crate) struct Explicit<T: Real, S: State<T>> {
    tableau: &'static ButcherTableau,
    co: Coeffs<T>,
    /// The compiled step of a common pair, or the table's (the same bits either way).
    kernel: erk::fixed::Kernel,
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
    /// Length of a position/velocity block of the state (the whole state unless the
    /// system is a [`SecondOrder`] one that says otherwise); fixed at construction, so
    /// that a step given the system without its structure still reads the layout right.
    block: usize,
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
        tableau: &'static ButcherTableau, sys: &mut F, start: Start<'_, T, S>,
    ) -> Result<Self, SolveError> {
        let Start { t0, y0, t1, opts } = start;
        let atol = crate::control::validate_start(t0, &y0, t1, opts)?;
        let mut clock = Clock::new(t0, t1, opts);
        if clock.adaptive && !tableau.rk.is_embedded() {
            return Err(SolveError::Unsupported {
                method: tableau.rk.name,
                reason: "has no error estimate, so it needs a fixed step (set h)",
            });
        }
        let n = y0.dim();
        let co = Coeffs::new(tableau);
        let mut k: Vec<S> = (0..co.ext_len).map(|_| y0.zeros_like()).collect();
        driver::evaluate(sys, t0, &y0, &mut k[0], &mut clock.stats.rhs_evals)?;
        let k_exp = T::lit(match (tableau.btilde_low, tableau.rk.embedded_order) {
            (Some(_), _) => tableau.rk.order as f64,
            (None, Some(q)) => q as f64 + 1.0,
            (None, None) => tableau.rk.order as f64 + 1.0,
        });
        let mut it = Self {
            tableau,
            kernel: erk::fixed::Kernel::of::<T>(tableau),
            co,
            ytmp: y0.zeros_like(),
            ynew: y0.zeros_like(),
            // Read only after a step has swapped the old state in; zeros are pages the
            // system need not touch (large states allocate lazily).
            yprev: y0.zeros_like(),
            k: Vec::new(),
            y: y0,
            clock,
            opts: opts.for_engine(),
            atol,
            k_exp,
            ctl: ControlState::new(),
            controller: opts.control.controller.unwrap_or(Controller::PI {
                beta: tableau.pi_beta,
            }),
            k0_pending: false,
            extras_ready: false,
            last_err: T::zero(),
            symplectic: None,
            block: n,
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

    /// An explicit or symplectic engine for a registry method.
    pub(crate) fn with_method<F: SecondOrder<T, S>>(
        method: Method, sys: &mut F, start: Start<'_, T, S>,
    ) -> Result<Self, SolveError> {
        match method {
            Method::Explicit(tab) => Self::new(tab, sys, start),
            Method::Implicit(_) | Method::Auto | Method::Adams => Err(SolveError::Unsupported {
                method: method.name(),
                reason: "is not an explicit method",
            }),
            Method::Symplectic(s) => {
                let n = start.y0.dim();
                let block = sys.second_order_block().unwrap_or(n);
                if n == 0 || n % 2 != 0 || block == 0 || block % 2 != 0 || n % block != 0 {
                    return Err(if n == 0 {
                        SolveError::EmptyState
                    } else {
                        SolveError::NotSecondOrder { method: s.name, n }
                    });
                }
                if start.opts.steps.h.is_none() && start.opts.steps.substeps.is_none() {
                    return Err(SolveError::Unsupported {
                        method: s.name,
                        reason: "has fixed steps: set h (or substeps)",
                    });
                }
                let mut it = Self::new(&erk::EULER, sys, start)?;
                it.symplectic = Some(s.kind);
                it.block = block;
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
            self.tableau.rk.order,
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
        let s = tab.rk.stages();
        if !tab.fsal
            || s < 3
            || tab.rk.c[s - 2] != 1.0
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
                let aj = tab.rk.a[s - 1].get(j).copied().unwrap_or(0.0)
                    - tab.rk.a[s - 2].get(j).copied().unwrap_or(0.0);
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
    pub(crate) fn span_blockwise<F: SecondOrder<T, S>>(
        &mut self, sys: &mut F, t0: T, y: &mut S, post: Option<&mut crate::StepMap<'_, T>>,
    ) -> bool {
        let kind = match self.symplectic {
            Some(k)
                if k != Kind::Yoshida4
                    && !self.tile.is_empty()
                    && !self.clock.adaptive
                    && sys.is_blockwise() =>
            {
                k
            }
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
        let (n, block) = (y.dim(), self.block);
        let need = 3 * (symplectic::SPAN_TILE_BLOCKS * block).min(n);
        if self.span_tile.len() < need {
            self.span_tile = vec![T::zero(); need];
        }
        if !symplectic::advance_tiled(
            kind,
            sys,
            self.clock.tend,
            &self.schedule,
            block,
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
        crate::driver::finite_state(y, t, self.clock.h)?;
        self.y.copy_from(y);
        self.restart_current(sys, t)
    }

    /// Restarts at (t, the current y), which the caller has changed in place.
    pub(crate) fn restart_current<F: System<T, S>>(
        &mut self, sys: &mut F, t: T,
    ) -> Result<(), SolveError> {
        crate::driver::finite_state(&self.y, t, self.clock.h)?;
        self.clock.reset_at(t);
        self.k0_pending = false;
        self.extras_ready = false;
        driver::evaluate(
            sys,
            t,
            &self.y,
            &mut self.k[0],
            &mut self.clock.stats.rhs_evals,
        )
    }

    /// Takes one accepted step (see [`driver::step`]). Returns the new time.
    pub(crate) fn step<F: SecondOrder<T, S>>(&mut self, sys: &mut F) -> Result<T, SolveError> {
        driver::step(self, sys)
    }

    /// Moves to the accepted point and evaluates f there (FSAL methods have it already).
    fn move_to<F: System<T, S>>(
        &mut self, sys: &mut F, h: T, last: bool,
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

    fn begin<F: SecondOrder<T, S>>(&mut self, _sys: &mut F) -> Result<(), SolveError> {
        if self.k0_pending {
            self.k.swap(0, self.co.fnew);
            self.k0_pending = false;
        }
        Ok(())
    }

    fn attempt<F: SecondOrder<T, S>>(
        &mut self, sys: &mut F, h: T, last: bool,
    ) -> Result<Attempt<T>, SolveError> {
        let err = match self.symplectic {
            Some(kind) if !self.tile.is_empty() && sys.is_blockwise() => {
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
                    self.block,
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
                    self.block,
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
                        symplectic::finish_velocity_free(&self.ynew, &mut rest[0], self.block);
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
            None => erk::fixed::step_by(
                self.kernel,
                &self.co,
                sys,
                self.clock.t,
                h,
                &self.y,
                &mut self.ynew,
                &mut self.k,
                &mut self.ytmp,
                &self.atol,
                self.opts.tol.rtol,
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

    fn accept<F: SecondOrder<T, S>>(
        &mut self, sys: &mut F, h: T, last: bool,
    ) -> Result<(), SolveError> {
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
        self.clock.failure(self.nan_index, h, &self.y)
    }
}
