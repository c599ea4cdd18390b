//! The one step loop. Every method family is an [`Engine`]: it attempts a step of a
//! given size and reports its error norm or why it failed, moves to the accepted
//! point, and proposes the next size. [`step`] owns everything else: the step budget,
//! the end point, step-size underflow, the accept/reject decision, fixed-step mode,
//! the counters, and the rule that a proposal never grows right after a rejection.
//!
//! Keeping this in one place means a new family writes its stages and its error
//! estimate, and nothing about when a step counts, when it is final or how a
//! failure is reported.

pub(crate) mod dense;
mod events;
pub(crate) mod solve;
pub(crate) mod stepper;

use crate::control::Options;
use crate::{Real, SecondOrder, SolveError, State, Stats, System};

/// Where an integration starts: the span, the initial state and the options, as every
/// engine's constructor takes them.
pub(crate) struct Start<'o, T, S> {
    pub(crate) t0: T,
    pub(crate) y0: S,
    pub(crate) t1: T,
    pub(crate) opts: &'o Options<T>,
}

/// Where an integration stands: what the driver owns for every engine.
#[derive(Debug, Clone)]
pub(crate) struct Clock<T> {
    /// Current time.
    pub(crate) t: T,
    /// Start of the last accepted step.
    pub(crate) tprev: T,
    /// Step to try next (signed).
    pub(crate) h: T,
    /// Size of the last accepted step (signed; zero before the first or after a
    /// restart, when there is no dense output).
    pub(crate) hlast: T,
    pub(crate) tend: T,
    /// +1 or −1: the direction of integration.
    pub(crate) dir: T,
    pub(crate) finished: bool,
    /// Error control on (off with a fixed step or substeps).
    pub(crate) adaptive: bool,
    pub(crate) stats: Stats,
    /// The last attempt was rejected: the next proposal may not exceed it.
    pub(crate) last_rejected: bool,
    max_steps: usize,
    /// The step count at which the budget's span began ([`Clock::open_span`]).
    span_start: usize,
    h_min: T,
    h_max: Option<T>,
    /// Smallest |t| scale of the underflow test (sqrt of the least positive value).
    t_floor: T,
}

impl<T: Real> Clock<T> {
    /// A clock at t0 heading for t1, with the step limits of `opts`; the first step is
    /// set by the engine once it knows f(t0, y0).
    pub(crate) fn new(t0: T, t1: T, opts: &Options<T>) -> Self {
        Self {
            t: t0,
            tprev: t0,
            h: T::zero(),
            hlast: T::zero(),
            tend: t1,
            dir: if t1 >= t0 { T::one() } else { -T::one() },
            finished: t0 == t1,
            adaptive: opts.steps.h.is_none() && opts.steps.substeps.is_none(),
            stats: Stats::default(),
            last_rejected: false,
            max_steps: opts.steps.max_steps,
            span_start: 0,
            h_min: opts.steps.h_min,
            h_max: opts.steps.h_max,
            t_floor: T::min_positive_value().sqrt(),
        }
    }

    /// The first step when the options settle it (signed): the fixed one, the user's
    /// h0, or the whole span for fixed-step methods without h. None: the engine
    /// estimates it (Hairer's starting step) and sets it through [`Clock::set_step`].
    pub(crate) fn given_first_step(&self, opts: &Options<T>) -> Option<T> {
        match (opts.steps.h, opts.steps.h0) {
            (Some(h), _) => Some(self.dir * h),
            (None, Some(h0)) => Some(self.dir * h0),
            (None, None) if !self.adaptive => Some(self.tend - self.t),
            (None, None) => None,
        }
    }

    /// The step to attempt from t: the current size within h_max, shortened to land on
    /// the end point when within 1% of it (`last`); `too_small` when it is not the last
    /// and below h_min or 16 ulps of t (the step has underflowed).
    pub(crate) fn next_attempt(&self, t: T) -> (T, bool, bool) {
        let mut h = self.h;
        if let Some(hm) = self.h_max {
            if h.abs() > hm {
                h = self.dir * hm;
            }
        }
        let remaining = self.tend - t;
        let last = (h * T::lit(1.01) - remaining) * self.dir >= T::zero();
        if last {
            h = remaining;
        }
        let tiny = T::lit(16.0) * T::epsilon() * t.abs().max(self.t_floor);
        let too_small = !last && (h.abs() <= tiny || h.abs() < self.h_min);
        (h, last, too_small)
    }

    /// Whether `steps` more attempts would exceed the budget (counted from the start
    /// of the span, see [`Clock::open_span`]).
    pub(crate) fn budget_left(&self, steps: usize) -> bool {
        steps.saturating_sub(self.span_start) < self.max_steps
    }

    /// Starts the step budget afresh: `max_steps` bounds the attempts from here on (a
    /// stepper kept across a simulation's frames gets the budget once a frame).
    pub(crate) fn open_span(&mut self) {
        self.span_start = self.stats.steps;
    }

    /// Moves to the accepted point t + h (exactly the end point when `last`).
    pub(crate) fn advance(&mut self, h: T, last: bool) {
        self.stats.accepted += 1;
        self.tprev = self.t;
        self.t = if last { self.tend } else { self.t + h };
        self.hlast = self.t - self.tprev;
        if last {
            self.finished = true;
        }
    }

    /// Stands at t with no step behind it (after a restart).
    pub(crate) fn reset_at(&mut self, t: T) {
        self.t = t;
        self.tprev = t;
        self.hlast = T::zero();
        self.finished = (self.tend - t) * self.dir <= T::zero();
    }

    /// Moves the end of the span (same direction, not behind the current time).
    pub(crate) fn set_end(&mut self, t1: T) {
        self.tend = t1;
        self.finished = (t1 - self.t) * self.dir <= T::zero();
    }

    /// Sets the size of the next step (in fixed-step mode: of every step).
    pub(crate) fn set_step(&mut self, h: T) {
        self.h = self.dir * h.abs();
    }

    /// A proposal after an accepted step h, capped at h when the step before was
    /// rejected (growing straight after a rejection invites another).
    pub(crate) fn capped(&self, hnew: T, h: T) -> T {
        if self.last_rejected && hnew.abs() > h.abs() {
            h
        } else {
            hnew
        }
    }

    /// The error of an explicit engine whose step can no longer shrink: the derivative
    /// that was not finite in the last rejected attempt (`nan_index`), else underflow.
    pub(crate) fn failure<S: State<T>>(&self, nan_index: Option<usize>, h: T, y: &S) -> SolveError {
        match nan_index {
            Some(index) => SolveError::NonFiniteDerivative {
                t: self.t.as_f64(),
                index,
            },
            None => self.underflow(h, y),
        }
    }

    /// The error for a step that can no longer shrink, when no failure explains it.
    pub(crate) fn underflow<S: State<T>>(&self, h: T, y: &S) -> SolveError {
        SolveError::StepSizeUnderflow {
            t: self.t.as_f64(),
            h: h.as_f64(),
            max_abs: y.max_abs().as_f64(),
            h_min: self.h_min.as_f64(),
        }
    }
}

/// `Err(NonFiniteState)` naming the first entry of `y` that is not finite, as found at
/// time t with step h.
pub(crate) fn finite_state<T: Real, S: State<T>>(y: &S, t: T, h: T) -> Result<(), SolveError> {
    match y.first_non_finite() {
        Some(index) => Err(SolveError::NonFiniteState {
            t: t.as_f64(),
            index,
            h: h.as_f64(),
        }),
        None => Ok(()),
    }
}

/// f(t, y) into `out`, counted in `rhs_evals`; `Err(NonFiniteDerivative)` naming the
/// first entry that is not finite (where a method starts or restarts).
pub(crate) fn evaluate<T: Real, S: State<T>, F: System<T, S>>(
    sys: &mut F, t: T, y: &S, out: &mut S, rhs_evals: &mut usize,
) -> Result<(), SolveError> {
    sys.rhs(t, y, out);
    *rhs_evals += 1;
    match out.first_non_finite() {
        Some(index) => Err(SolveError::NonFiniteDerivative {
            t: t.as_f64(),
            index,
        }),
        None => Ok(()),
    }
}

/// How an attempt ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Attempt<T> {
    /// The step was computed; its error norm (zero when steps are fixed, NaN when a
    /// stage was not finite). Accepted when ≤ 1.
    Done(T),
    /// No step was computed (Newton diverged, the matrix is singular, the Jacobian is
    /// not finite; the engine keeps the cause): a rejection. With a fixed step it ends
    /// the solve with [`Engine::failure`]; otherwise the next try is h·`shrink`.
    Failed {
        /// Factor for the next try.
        shrink: T,
    },
    /// Try the same step again: the engine removed the likely cause (a fresh
    /// Jacobian). `counted`: the attempt counts as a rejected step.
    Again {
        /// Whether the attempt counts as a (rejected) step.
        counted: bool,
    },
}

/// What an engine proposes after an accepted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Next<T> {
    /// The controller's size: taken unless the step was shortened to hit the end point
    /// and the proposal is smaller than the size that step was cut from.
    Propose(T),
    /// The size of the step just taken (so that a factorisation stays valid).
    Hold,
    /// Leave the stored size as it is.
    Keep,
    /// Exactly this size (BDF's order change has rescaled its history to it).
    Set(T),
}

/// A method family: what it takes to attempt, accept and reject one step.
pub(crate) trait Engine<T: Real, S: State<T>> {
    fn clock(&self) -> &Clock<T>;
    fn clock_mut(&mut self) -> &mut Clock<T>;
    /// Work shared by the attempts of one step, before the first (a Rosenbrock
    /// method's Jacobian and ∂f/∂t at the current point).
    fn begin<F: SecondOrder<T, S>>(&mut self, _sys: &mut F) -> Result<(), SolveError> {
        Ok(())
    }
    /// One attempt of size h from the current point (`last`: it ends the span). Its
    /// errors end the solve.
    fn attempt<F: SecondOrder<T, S>>(
        &mut self, sys: &mut F, h: T, last: bool,
    ) -> Result<Attempt<T>, SolveError>;
    /// Moves to the accepted point (through [`Clock::advance`]) and evaluates what the
    /// next step needs there.
    fn accept<F: SecondOrder<T, S>>(
        &mut self, sys: &mut F, h: T, last: bool,
    ) -> Result<(), SolveError>;
    /// The controller after an accepted, error-controlled step.
    fn propose(&mut self, h: T, err: T, last: bool) -> Next<T>;
    /// The next size after a rejection with error norm `err` (> 1 or NaN).
    fn reject(&mut self, h: T, err: T) -> T;
    /// The error when the step underflows or a fixed step fails: the cause the engine
    /// recorded, else plain underflow.
    fn failure(&self, h: T) -> SolveError;
}

/// Takes one accepted step (retrying rejected attempts) towards the end point, never
/// past it. Returns the new time. This is the only accept/reject loop.
pub(crate) fn step<T, S, E, F>(e: &mut E, sys: &mut F) -> Result<T, SolveError>
where
    T: Real,
    S: State<T>,
    E: Engine<T, S>,
    F: SecondOrder<T, S>,
{
    if e.clock().finished {
        return Ok(e.clock().t);
    }
    e.begin(sys)?;
    loop {
        let c = e.clock();
        let (h, last, too_small) = c.next_attempt(c.t);
        if !c.budget_left(c.stats.steps) {
            // The step it would have tried: within h_max and the end point.
            return Err(SolveError::MaxSteps {
                t: c.t.as_f64(),
                h: h.as_f64(),
                steps: c.max_steps,
            });
        }
        if too_small {
            return Err(e.failure(h));
        }
        e.clock_mut().stats.steps += 1;
        let err = match e.attempt(sys, h, last)? {
            Attempt::Done(err) => err,
            Attempt::Failed { shrink } => {
                let c = e.clock_mut();
                c.stats.rejected += 1;
                c.last_rejected = true;
                if !c.adaptive {
                    return Err(e.failure(h));
                }
                c.h = h * shrink;
                continue;
            }
            Attempt::Again { counted } => {
                let s = &mut e.clock_mut().stats;
                if counted {
                    s.rejected += 1;
                } else {
                    s.steps -= 1;
                }
                continue;
            }
        };
        let adaptive = e.clock().adaptive;
        if !adaptive || err <= T::one() {
            e.accept(sys, h, last)?;
            if adaptive {
                let stored = e.clock().h;
                let next = e.propose(h, err, last);
                let c = e.clock_mut();
                c.h = match next {
                    // A step shortened to hit the end point says little about the next.
                    Next::Propose(hnew) if !last || hnew.abs() > stored.abs() => hnew,
                    Next::Propose(_) | Next::Keep => stored,
                    Next::Hold => h,
                    Next::Set(hnew) => hnew,
                };
            }
            e.clock_mut().last_rejected = false;
            return Ok(e.clock().t);
        }
        let hnew = e.reject(h, err);
        let c = e.clock_mut();
        c.stats.rejected += 1;
        c.last_rejected = true;
        c.h = hnew;
    }
}
