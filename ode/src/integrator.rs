//! The stepwise integrator: one accepted step at a time, with dense output over the
//! last step. The driver in [`crate::solve`] (output times, events) is built on it, and
//! so can any caller that wants to own the time loop.

use crate::control::{ControlState, Options};
use crate::erk::{self, Coeffs};
use crate::methods::Method;
use crate::symplectic::{self, Kind};
use crate::tableau::ButcherTableau;
use crate::{Real, SolveError, State, Stats, System};

/// Integrates one system with one explicit Runge–Kutta method, a step at a time.
///
/// All buffers are allocated in [`Integrator::new`]; [`Integrator::step`] and
/// [`Integrator::dense`] never allocate.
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
    tableau: &'static ButcherTableau,
    co: Coeffs<T>,
    k: Vec<S>,
    ytmp: S,
    ynew: S,
    y: S,
    yprev: S,
    t: T,
    tprev: T,
    /// Step to try next (signed).
    h: T,
    /// Size of the last accepted step (signed).
    hlast: T,
    tend: T,
    dir: T,
    opts: Options<T>,
    atol: Vec<T>,
    adaptive: bool,
    /// Order of the error estimate + 1, the controller's exponent base.
    k_exp: T,
    ctl: ControlState<T>,
    last_rejected: bool,
    /// f(t, y) sits in the extended slot `fnew`, not yet moved to `k[0]`.
    k0_pending: bool,
    extras_ready: bool,
    stats: Stats,
    finished: bool,
    /// Error norm of the last attempted step.
    last_err: T,
    /// The symplectic scheme, when the method is one (its dense output and end-of-step
    /// evaluation come from the Hermite continuation of `tableau` = Euler's).
    symplectic: Option<Kind>,
    /// Smallest |t| scale of the step-underflow test (sqrt of the least positive value).
    t_floor: T,
    /// Component that was not finite in the last rejected attempt, if any.
    nan_index: Option<usize>,
}

impl<T: Real, S: State<T>, F: System<T, S>> Integrator<T, S, F> {
    /// Validates the inputs, allocates every buffer, evaluates f(t0, y0) and picks the
    /// first step.
    pub fn new(
        tableau: &'static ButcherTableau,
        mut sys: F,
        t0: T,
        y0: S,
        t1: T,
        opts: &Options<T>,
    ) -> Result<Self, SolveError> {
        let n = y0.dim();
        if n == 0 {
            return Err(SolveError::EmptyState);
        }
        if !(t0.is_finite() && t1.is_finite()) {
            return Err(SolveError::NonFiniteSpan {
                t0: t0.as_f64(),
                t1: t1.as_f64(),
            });
        }
        if let Some(i) = y0.first_non_finite() {
            return Err(SolveError::NonFiniteInitial {
                index: i,
                value: y0.as_slice()[i].as_f64(),
            });
        }
        let atol = opts.validate(n)?;
        let adaptive = opts.h.is_none() && opts.substeps.is_none();
        if adaptive && !tableau.is_embedded() {
            return Err(SolveError::Unsupported {
                method: tableau.name,
                reason: "has no error estimate, so it needs a fixed step (set h)",
            });
        }
        let co = Coeffs::new(tableau);
        let mut k: Vec<S> = (0..co.ext_len).map(|_| y0.zeros_like()).collect();
        let mut stats = Stats::default();
        sys.rhs(t0, &y0, &mut k[0]);
        stats.rhs_evals += 1;
        if let Some(i) = k[0].first_non_finite() {
            return Err(SolveError::NonFiniteDerivative {
                t: t0.as_f64(),
                index: i,
            });
        }
        let dir = if t1 >= t0 { T::one() } else { -T::one() };
        let k_exp = T::lit(match (tableau.btilde_low, tableau.embedded_order) {
            (Some(_), _) => tableau.order as f64,
            (None, Some(q)) => q as f64 + 1.0,
            (None, None) => tableau.order as f64 + 1.0,
        });
        let mut it = Self {
            sys,
            tableau,
            co,
            ytmp: y0.zeros_like(),
            ynew: y0.zeros_like(),
            yprev: y0.clone(),
            k: Vec::new(),
            y: y0,
            t: t0,
            tprev: t0,
            h: T::zero(),
            hlast: T::zero(),
            tend: t1,
            dir,
            opts: opts.clone(),
            atol,
            adaptive,
            k_exp,
            ctl: ControlState::new(),
            last_rejected: false,
            k0_pending: false,
            extras_ready: false,
            stats,
            finished: t0 == t1,
            last_err: T::zero(),
            t_floor: T::min_positive_value().sqrt(),
            symplectic: None,
            nan_index: None,
        };
        std::mem::swap(&mut it.k, &mut k);
        it.h = match (opts.h, opts.h0) {
            (Some(h), _) => dir * h,
            (None, Some(h0)) => dir * h0,
            (None, None) if !adaptive => t1 - t0,
            (None, None) => dir * it.initial_step(),
        };
        Ok(it)
    }

    /// [`Integrator::new`] for any registry method.
    pub fn with_method(
        method: Method,
        sys: F,
        t0: T,
        y0: S,
        t1: T,
        opts: &Options<T>,
    ) -> Result<Self, SolveError> {
        match method {
            Method::Explicit(tab) => Self::new(tab, sys, t0, y0, t1, opts),
            Method::Symplectic(s) => {
                let n = y0.dim();
                if n == 0 || n % 2 != 0 {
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
                Ok(it)
            }
        }
    }

    /// Hairer's starting step (HNW I, §II.4): balance ‖y0‖ against ‖f0‖ and a
    /// difference estimate of the second derivative; one extra f evaluation.
    fn initial_step(&mut self) -> T {
        let n = T::lit(self.y.dim() as f64);
        let (y, f0) = (self.y.as_slice(), self.k[0].as_slice());
        let mut d0 = T::zero();
        let mut d1 = T::zero();
        for i in 0..y.len() {
            let sk = self.atol[i] + self.opts.rtol * y[i].abs();
            d0 = d0 + (y[i] / sk).powi(2);
            d1 = d1 + (f0[i] / sk).powi(2);
        }
        let (d0, d1) = ((d0 / n).sqrt(), (d1 / n).sqrt());
        let span = (self.tend - self.t).abs();
        let hmax = self.opts.h_max.unwrap_or(span).min(span);
        let small = T::lit(1e-5);
        let mut h0 = if d0 < small || d1 < small {
            T::lit(1e-6)
        } else {
            T::lit(0.01) * d0 / d1
        };
        h0 = h0.min(hmax);
        // Explicit Euler step to estimate y''.
        let h0s = self.dir * h0;
        combine_axpy(self.ytmp.as_mut_slice(), y, h0s, f0);
        let (ytmp, fnew) = (&self.ytmp, &mut self.ynew);
        self.sys.rhs(self.t + h0s, ytmp, fnew);
        self.stats.rhs_evals += 1;
        let mut d2 = T::zero();
        for i in 0..y.len() {
            let sk = self.atol[i] + self.opts.rtol * y[i].abs();
            d2 = d2 + ((self.ynew.as_slice()[i] - f0[i]) / sk).powi(2);
        }
        let d2 = (d2 / n).sqrt() / h0;
        let p1 = T::lit(self.tableau.order as f64 + 1.0);
        let dm = d1.max(d2);
        let h1 = if dm.is_nan() || dm <= T::lit(1e-15) {
            (h0 * T::lit(1e-3)).max(T::lit(1e-6))
        } else {
            (T::lit(0.01) / dm).powf(p1.recip())
        };
        let h = (T::lit(100.0) * h0).min(h1).min(hmax);
        if h.is_finite() && h > T::zero() {
            h
        } else {
            h0
        }
    }

    /// Whether the end of the span has been reached.
    pub fn finished(&self) -> bool {
        self.finished
    }
    /// Current time.
    pub fn t(&self) -> T {
        self.t
    }
    /// Start of the last accepted step.
    pub fn t_prev(&self) -> T {
        self.tprev
    }
    /// Current state.
    pub fn y(&self) -> &S {
        &self.y
    }
    /// f(t, y) at the current point.
    pub fn dydt(&self) -> &S {
        if self.k0_pending {
            &self.k[self.co.fnew]
        } else {
            &self.k[0]
        }
    }
    /// The step the integrator will try next (signed).
    pub fn next_step(&self) -> T {
        self.h
    }
    /// Error norm of the last attempted step (weighted RMS of the embedded estimate;
    /// 0 for methods without one, NaN if a stage was not finite).
    pub fn error_estimate(&self) -> T {
        self.last_err
    }
    /// Counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }
    /// The method.
    pub fn tableau(&self) -> &'static ButcherTableau {
        self.tableau
    }
    /// The system (for example to read counters kept inside it).
    pub fn system(&self) -> &F {
        &self.sys
    }
    /// The end of the span.
    pub fn t_end(&self) -> T {
        self.tend
    }

    /// Sets the size of the next step (in fixed-step mode: of every step).
    pub fn set_step(&mut self, h: T) {
        self.h = self.dir * h.abs();
    }

    /// Moves the end of the span (same direction, not behind the current time).
    pub fn set_end(&mut self, t1: T) {
        self.tend = t1;
        self.finished = (t1 - self.t) * self.dir <= T::zero();
    }

    /// Restarts at (t, y), e.g. after an event changed the state: f is re-evaluated, the
    /// step size and controller history are kept.
    pub fn restart(&mut self, t: T, y: &S) -> Result<(), SolveError> {
        if let Some(i) = y.first_non_finite() {
            return Err(SolveError::NonFiniteState {
                t: t.as_f64(),
                index: i,
                h: self.h.as_f64(),
            });
        }
        self.y.copy_from(y);
        self.t = t;
        self.tprev = t;
        self.hlast = T::zero();
        self.k0_pending = false;
        self.extras_ready = false;
        self.sys.rhs(t, &self.y, &mut self.k[0]);
        self.stats.rhs_evals += 1;
        if let Some(i) = self.k[0].first_non_finite() {
            return Err(SolveError::NonFiniteDerivative {
                t: t.as_f64(),
                index: i,
            });
        }
        self.finished = (self.tend - t) * self.dir <= T::zero();
        Ok(())
    }

    /// Takes one accepted step (retrying rejected attempts) towards the end point, never
    /// past it. Returns the new time.
    pub fn step(&mut self) -> Result<T, SolveError> {
        if self.finished {
            return Ok(self.t);
        }
        if self.k0_pending {
            self.k.swap(0, self.co.fnew);
            self.k0_pending = false;
        }
        let eps = T::epsilon();
        loop {
            if self.stats.steps >= self.opts.max_steps {
                return Err(SolveError::MaxSteps {
                    t: self.t.as_f64(),
                    steps: self.opts.max_steps,
                });
            }
            let mut h = self.h;
            if let Some(hm) = self.opts.h_max {
                if h.abs() > hm {
                    h = self.dir * hm;
                }
            }
            let remaining = self.tend - self.t;
            let last = (h * T::lit(1.01) - remaining) * self.dir >= T::zero();
            if last {
                h = remaining;
            }
            let tiny = T::lit(16.0) * eps * self.t.abs().max(self.t_floor);
            if !last && (h.abs() <= tiny || h.abs() < self.opts.h_min) {
                if let Some(index) = self.nan_index {
                    return Err(SolveError::NonFiniteDerivative {
                        t: self.t.as_f64(),
                        index,
                    });
                }
                return Err(SolveError::StepSizeUnderflow {
                    t: self.t.as_f64(),
                    h: h.as_f64(),
                    max_abs: self.y.max_abs().as_f64(),
                });
            }
            let err = match self.symplectic {
                Some(kind) => {
                    // k = [f(t, y), scratch]: the scratch slot is where accept() writes
                    // f(t + h, y_new) afterwards.
                    let (k0, rest) = self.k.split_at_mut(1);
                    symplectic::step(
                        kind,
                        &mut self.sys,
                        self.t,
                        h,
                        &self.y,
                        &k0[0],
                        &mut self.ynew,
                        &mut rest[0],
                        &mut self.ytmp,
                        &mut self.stats.rhs_evals,
                    );
                    T::zero()
                }
                None => erk::step(
                    &self.co,
                    &mut self.sys,
                    self.t,
                    h,
                    &self.y,
                    &mut self.ynew,
                    &mut self.k,
                    &mut self.ytmp,
                    &self.atol,
                    self.opts.rtol,
                    &mut self.stats.rhs_evals,
                ),
            };
            self.stats.steps += 1;
            self.last_err = err;
            self.nan_index = if err.is_nan() {
                self.ynew.first_non_finite().or(Some(0))
            } else {
                None
            };
            if !self.adaptive {
                if let Some(i) = self.ynew.first_non_finite() {
                    return Err(SolveError::NonFiniteState {
                        t: (self.t + h).as_f64(),
                        index: i,
                        h: h.abs().as_f64(),
                    });
                }
                // In fixed-step mode an overflowing derivative means the step is beyond
                // the method's stability limit: say so.
                self.accept(h, last).map_err(|e| match e {
                    SolveError::NonFiniteDerivative { t, index } => SolveError::NonFiniteState {
                        t,
                        index,
                        h: h.abs().as_f64(),
                    },
                    e => e,
                })?;
                return Ok(self.t);
            }
            if err <= T::one() {
                let fac = self
                    .ctl
                    .accept(self.opts.controller, self.k_exp, err, &self.opts);
                let mut hnew = h * fac;
                if self.last_rejected && hnew.abs() > h.abs() {
                    hnew = h;
                }
                self.last_rejected = false;
                self.accept(h, last)?;
                // A step shortened to hit the end point says little about the next one.
                if !last || hnew.abs() > self.h.abs() {
                    self.h = hnew;
                }
                return Ok(self.t);
            }
            self.stats.rejected += 1;
            self.last_rejected = true;
            self.h = h * ControlState::reject(self.k_exp, err, &self.opts);
        }
    }

    fn accept(&mut self, h: T, last: bool) -> Result<(), SolveError> {
        self.stats.accepted += 1;
        std::mem::swap(&mut self.yprev, &mut self.y);
        std::mem::swap(&mut self.y, &mut self.ynew);
        self.tprev = self.t;
        self.t = if last { self.tend } else { self.t + h };
        self.hlast = self.t - self.tprev;
        self.extras_ready = false;
        if !self.co.fsal {
            self.sys.rhs(self.t, &self.y, &mut self.k[self.co.fnew]);
            self.stats.rhs_evals += 1;
        }
        self.k0_pending = true;
        if let Some(i) = self.k[self.co.fnew].first_non_finite() {
            return Err(SolveError::NonFiniteDerivative {
                t: self.t.as_f64(),
                index: i,
            });
        }
        if last {
            self.finished = true;
        }
        Ok(())
    }

    /// The state at time `t` inside the last accepted step, from the method's
    /// continuous extension (evaluating its extra stages on first use).
    ///
    /// Before any step, or for t outside the last step, the result is the
    /// extrapolation of the same polynomial.
    pub fn dense(&mut self, t: T, out: &mut S) {
        if self.hlast == T::zero() {
            out.copy_from(&self.y);
            return;
        }
        if t == self.t {
            out.copy_from(&self.y);
            return;
        }
        if !self.extras_ready && !self.co.extra.is_empty() {
            erk::extra_stages(
                &self.co,
                &mut self.sys,
                self.tprev,
                self.hlast,
                &self.yprev,
                &mut self.k,
                &mut self.ytmp,
                &mut self.stats.rhs_evals,
            );
        }
        self.extras_ready = true;
        let theta = (t - self.tprev) / self.hlast;
        erk::dense(
            &self.co,
            theta,
            self.hlast,
            &self.yprev,
            &self.y,
            &self.k,
            out,
        );
    }
}

fn combine_axpy<T: Real>(out: &mut [T], y: &[T], h: T, f: &[T]) {
    for ((o, &yi), &fi) in out.iter_mut().zip(y).zip(f) {
        *o = yi + h * fi;
    }
}
