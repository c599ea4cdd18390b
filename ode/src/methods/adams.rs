//! Variable-order (1–12), quasi-constant-step Adams–Bashforth–Moulton in PECE form with
//! local extrapolation: the explicit multistep method of nonstiff codes (Shampine &
//! Gordon's DE/STEP, the nonstiff sides of LSODA and CVODE, MATLAB's ode113). It needs
//! two f evaluations a step at any order, so where f is expensive (a Python callback,
//! a large N-body sum) it can reach an accuracy with fewer evaluations than a
//! Runge–Kutta pair (about 20% fewer than vern9 on AREN, as many on PLEI); its work
//! per step is larger, so with a cheap f the pairs are faster.
//!
//! The history is the backward-difference table of f at spacing h,
//! D_j = ∇^j f_n ([`crate::methods::differences`]). With order k and the Adams
//! coefficients γ_j = ∫₀¹ Π_{i<j}(u + i)/j! du (HNW I, §III.1):
//! - P: y_p = y_n + h Σ_{j<k} γ_j D_j (Adams–Bashforth, order k);
//! - E: f_p = f(t_{n+1}, y_p), and e = f_p − Σ_{j<k} D_j = ∇^k f_{n+1} with f_p in it;
//! - C: y_{n+1} = y_p + h γ_k e (Adams–Moulton of order k + 1, so the step is extrapolated
//!   locally), error estimate h (γ_k − γ_{k−1}) e, the order-k Moulton formula's error;
//! - E: f_{n+1} = f(t_{n+1}, y_{n+1}) and the table moved to t_{n+1}.
//!
//! As in [`crate::implicit`]'s BDF, a new step size re-expresses the table at the new
//! spacing. The step size may change after any step, the order only after k + 1 steps
//! at it, to whichever of k − 1, k, k + 1 allows the largest step (CVODE's policy).

use crate::control::Options;
use crate::driver::{Attempt, Clock, Engine, Next, Start};
use crate::methods::differences::Rescaler;
use crate::{Real, SecondOrder, SolveError, State, System};

/// Highest order (CVODE's for Adams): beyond it the rescaled tables amplify rounding.
pub(crate) const MAX_ORDER: usize = 12;
/// Rows of R and U: orders 0..=MAX_ORDER.
const N: usize = MAX_ORDER + 1;
/// Consecutive rejections after which each further one also lowers the order (CVODE's
/// MXNEF1).
const LOWER_AFTER_REJECTS: usize = 3;
/// A proposed change of step size below this factor keeps the step (CVODE's THRESH):
/// rescaling the table costs more than the small gain.
const KEEP_BELOW: f64 = 1.5;
/// Weight of the order-raising estimate against the others (CVODE's BIAS3/BIAS2).
const RAISE_BIAS: f64 = 10.0 / 6.0;

/// The Adams engine.
pub(crate) struct Adams<T: Real, S: State<T>> {
    /// Time, step sizes, end point, counters: what the driver owns.
    pub(crate) clock: Clock<T>,
    pub(crate) y: S,
    ynew: S,
    /// f(t, y) at the current point.
    fy: S,
    /// f at the predicted point.
    fp: S,
    /// D_0..D_{k+1}: the differences of f at the current point, spacing `hd`.
    d: Vec<Vec<T>>,
    resc: Rescaler<T, N>,
    /// A row of scratch: the sums over the table, the new differences.
    acc: Vec<T>,
    order: usize,
    /// Accepted steps since the order last changed (or the table was restarted).
    n_equal: usize,
    /// Spacing of the table (signed).
    hd: T,
    /// γ_0..γ_{MAX_ORDER+1}.
    gamma: [T; MAX_ORDER + 2],
    opts: Options<T>,
    atol: Vec<T>,
    /// Error-test failures since the last accepted step.
    rejects: usize,
    last_err: T,
    /// Component that was not finite in the last rejected attempt, if any.
    nan_index: Option<usize>,
}

/// The Adams–Bashforth coefficients γ_j = ∫₀¹ Π_{i<j}(u + i)/j! du, j = 0..=MAX_ORDER+1.
pub(crate) fn gammas() -> [f64; MAX_ORDER + 2] {
    std::array::from_fn(|j| integral_coefficients(1.0, j)[j])
}

/// c_j(s) = ∫₀^s Π_{i<j}(u + i)/j! du for j = 0..=k (the rest zero): y(t_n + s·h) =
/// y_n + h Σ_j c_j(s)·∇^j f_n integrates the table's polynomial.
fn integral_coefficients(s: f64, k: usize) -> [f64; MAX_ORDER + 2] {
    let mut c = [0.0; MAX_ORDER + 2];
    // Coefficients of Π_{i<j}(u + i)/j! in powers of u.
    let mut p = [0.0; MAX_ORDER + 3];
    p[0] = 1.0;
    for (j, cj) in c.iter_mut().enumerate().take(k + 1) {
        if j > 0 {
            // p ← p·(u + j − 1)/j
            let a = (j - 1) as f64;
            for m in (0..=j).rev() {
                let lower = if m > 0 { p[m - 1] } else { 0.0 };
                p[m] = (lower + a * p[m]) / j as f64;
            }
        }
        let mut sp = s;
        let mut acc = 0.0;
        for (m, &pm) in p.iter().enumerate().take(j + 1) {
            acc += pm * sp / (m + 1) as f64;
            sp *= s;
        }
        *cj = acc;
    }
    c
}

impl<T: Real, S: State<T>> Adams<T, S> {
    /// Validates the inputs, allocates every buffer, evaluates f(t0, y0) and picks the
    /// first step (Hairer's estimate for order 1).
    pub(crate) fn new<F: System<T, S>>(
        sys: &mut F, start: Start<'_, T, S>,
    ) -> Result<Self, SolveError> {
        let Start { t0, y0, t1, opts } = start;
        let atol = crate::control::validate_start(t0, &y0, t1, opts)?;
        let clock = Clock::new(t0, t1, opts);
        if !clock.adaptive {
            return Err(SolveError::Unsupported {
                method: "adams",
                reason: "chooses its order by its error estimate, so it needs error control \
                         (unset h and substeps)",
            });
        }
        let n = y0.dim();
        let mut me = Self {
            clock,
            ynew: y0.zeros_like(),
            fy: y0.zeros_like(),
            fp: y0.zeros_like(),
            y: y0,
            d: vec![vec![T::zero(); n]; MAX_ORDER + 2],
            resc: Rescaler::new(n),
            acc: vec![T::zero(); n],
            order: 1,
            n_equal: 0,
            hd: T::zero(),
            gamma: gammas().map(T::lit),
            opts: opts.for_engine(),
            atol,
            rejects: 0,
            last_err: T::zero(),
            nan_index: None,
        };
        me.evaluate_start(sys)?;
        me.clock.h = match me.clock.given_first_step(opts) {
            Some(h) => h,
            None => {
                me.clock.dir
                    * crate::control::initial_step(
                        sys,
                        me.clock.t,
                        &me.y,
                        &me.fy,
                        me.clock.tend,
                        &me.atol,
                        &me.opts,
                        1,
                        &mut me.ynew,
                        &mut me.fp,
                        &mut me.clock.stats.rhs_evals,
                    )
            }
        };
        me.hd = me.clock.h;
        Ok(me)
    }

    /// f(t, y) at the current point into `fy`; a derivative that is not finite ends
    /// the solve.
    fn evaluate<F: System<T, S>>(&mut self, sys: &mut F) -> Result<(), SolveError> {
        let s = &mut self.clock.stats.rhs_evals;
        crate::driver::evaluate(sys, self.clock.t, &self.y, &mut self.fy, s)
    }

    /// f at the current point, the table reset to order 1 there.
    fn evaluate_start<F: System<T, S>>(&mut self, sys: &mut F) -> Result<(), SolveError> {
        self.evaluate(sys)?;
        self.d[0].copy_from_slice(self.fy.as_slice());
        for row in &mut self.d[1..] {
            row.iter_mut().for_each(|v| *v = T::zero());
        }
        self.order = 1;
        self.n_equal = 0;
        self.rejects = 0;
        self.hd = self.clock.h;
        Ok(())
    }

    /// f(t, y) at the current point.
    pub(crate) fn dydt(&self) -> &S {
        &self.fy
    }

    /// Error norm of the last attempted step.
    pub(crate) fn error_estimate(&self) -> T {
        self.last_err
    }

    /// Restarts at (t, y) at order 1, e.g. after an event changed the state; the step
    /// size is kept.
    pub(crate) fn restart<F: System<T, S>>(
        &mut self, sys: &mut F, t: T, y: &S,
    ) -> Result<(), SolveError> {
        crate::driver::finite_state(y, t, self.clock.h)?;
        self.y.copy_from(y);
        self.clock.reset_at(t);
        self.evaluate_start(sys)
    }

    /// Takes one accepted step (see [`crate::driver::step`]). Returns the new time.
    pub(crate) fn step<F: SecondOrder<T, S>>(&mut self, sys: &mut F) -> Result<T, SolveError> {
        crate::driver::step(self, sys)
    }

    /// The solution at t within the last step: the table's polynomial integrated from
    /// the current point, of the method's order.
    pub(crate) fn dense(&self, t: T, out: &mut S) {
        if self.clock.hlast == T::zero() || t == self.clock.t {
            out.copy_from(&self.y);
            return;
        }
        let k = self.order;
        let s = ((t - self.clock.t) / self.hd).as_f64();
        let c = integral_coefficients(s, k).map(T::lit);
        let h = self.hd;
        let (o, y) = (out.as_mut_slice(), self.y.as_slice());
        for i in 0..o.len() {
            let mut acc = T::zero();
            for j in (0..=k).rev() {
                acc = acc + c[j] * self.d[j][i];
            }
            o[i] = y[i] + h * acc;
        }
    }

    /// The weighted RMS norm of h·γ*_q·D_q (γ*_q = γ_q − γ_{q−1}), the error estimate of
    /// order q from the table at the current point.
    fn estimate(&self, h: T, q: usize) -> T {
        let c = h * (self.gamma[q] - self.gamma[q - 1]);
        let rtol = self.opts.tol.rtol;
        let y = self.y.as_slice();
        let mut s = T::zero();
        for (i, &dq) in self.d[q].iter().enumerate() {
            let sc = self.atol[i] + rtol * y[i].abs();
            s = s + (c * dq / sc).powi(2);
        }
        (s / T::lit(y.len() as f64)).sqrt()
    }
}

impl<T: Real, S: State<T>> Engine<T, S> for Adams<T, S> {
    fn clock(&self) -> &Clock<T> {
        &self.clock
    }
    fn clock_mut(&mut self) -> &mut Clock<T> {
        &mut self.clock
    }

    fn attempt<F: SecondOrder<T, S>>(
        &mut self, sys: &mut F, h: T, last: bool,
    ) -> Result<Attempt<T>, SolveError> {
        if h != self.hd {
            let k = self.order;
            self.resc.rescale(&mut self.d, k, h / self.hd);
            self.hd = h;
        }
        let k = self.order;
        let tnew = if last {
            self.clock.tend
        } else {
            self.clock.t + h
        };
        // P: Adams–Bashforth, smallest terms first; a pass over the state a row of the
        // table (contiguous, vectorised) rather than the table a component.
        self.acc.iter_mut().for_each(|a| *a = T::zero());
        for j in (0..k).rev() {
            let g = self.gamma[j];
            for (a, &dj) in self.acc.iter_mut().zip(&self.d[j]) {
                *a = *a + g * dj;
            }
        }
        for ((p, &yi), &a) in self
            .ynew
            .as_mut_slice()
            .iter_mut()
            .zip(self.y.as_slice())
            .zip(&self.acc)
        {
            *p = yi + h * a;
        }
        // E, then C with the error estimate in the same pass.
        sys.rhs(tnew, &self.ynew, &mut self.fp);
        self.clock.stats.rhs_evals += 1;
        let ck = h * self.gamma[k];
        let ce = h * (self.gamma[k] - self.gamma[k - 1]);
        let rtol = self.opts.tol.rtol;
        let (yn, y, fp) = (
            self.ynew.as_mut_slice(),
            self.y.as_slice(),
            self.fp.as_slice(),
        );
        self.acc.iter_mut().for_each(|a| *a = T::zero());
        for row in self.d[..k].iter().rev() {
            for (a, &dj) in self.acc.iter_mut().zip(row) {
                *a = *a + dj;
            }
        }
        let mut sum = T::zero();
        for i in 0..yn.len() {
            let e = fp[i] - self.acc[i];
            let yi = yn[i] + ck * e;
            yn[i] = yi;
            let sc = self.atol[i] + rtol * y[i].abs().max(yi.abs());
            sum = sum + (ce * e / sc).powi(2);
        }
        let err = (sum / T::lit(yn.len() as f64)).sqrt();
        self.last_err = err;
        self.nan_index = if err.is_finite() {
            None
        } else {
            self.fp
                .first_non_finite()
                .or(self.ynew.first_non_finite())
                .or(Some(0))
        };
        Ok(Attempt::Done(err))
    }

    fn accept<F: SecondOrder<T, S>>(
        &mut self, sys: &mut F, h: T, last: bool,
    ) -> Result<(), SolveError> {
        std::mem::swap(&mut self.y, &mut self.ynew);
        self.clock.advance(h, last);
        self.evaluate(sys)?;
        // ∇^0 f_{n+1} = f_{n+1}, ∇^{j+1} f_{n+1} = ∇^j f_{n+1} − ∇^j f_n, for j ≤ k + 1
        // (the last one for the order-raising estimate).
        let k = self.order;
        let v = &mut self.acc;
        v.copy_from_slice(self.fy.as_slice());
        for row in &mut self.d[..=k] {
            for (r, v) in row.iter_mut().zip(v.iter_mut()) {
                let old = *r;
                *r = *v;
                *v = *v - old;
            }
        }
        self.d[k + 1].copy_from_slice(v);
        self.n_equal += 1;
        self.rejects = 0;
        Ok(())
    }

    /// CVODE's policy: the step size may change after every step (the table is
    /// rescaled), the order only after k + 1 steps at it, to whichever of k − 1, k,
    /// k + 1 allows the largest step; a change below 1.5× is not worth a rescaling,
    /// and a step right after a rejection does not grow.
    fn propose(&mut self, h: T, err: T, _last: bool) -> Next<T> {
        let k = self.order;
        let c = &self.opts.control;
        let eta = |e: T, q: usize| {
            if e == T::zero() {
                c.fac_max
            } else {
                c.safety * e.powf(-T::one() / T::lit(q as f64 + 1.0))
            }
        };
        let mut best = (eta(err, k), k);
        if self.n_equal > k {
            if k > 1 {
                let f = eta(self.estimate(h, k - 1), k - 1);
                if f > best.0 {
                    best = (f, k - 1);
                }
            }
            if k < MAX_ORDER {
                // Raising the order is biased against, as in CVODE (its 10 against 6).
                let f = eta(T::lit(RAISE_BIAS) * self.estimate(h, k + 1), k + 1);
                if f > best.0 {
                    best = (f, k + 1);
                }
            }
        }
        let mut factor = best.0.min(c.fac_max);
        if self.clock.last_rejected {
            factor = factor.min(T::one());
        }
        if best.1 != k {
            self.order = best.1;
            self.n_equal = 0;
        }
        if factor < T::lit(KEEP_BELOW) {
            // A raised order's top row joins the table at the same spacing.
            return Next::Hold;
        }
        let q = self.order;
        self.resc.rescale(&mut self.d, q, factor);
        self.hd = h * factor;
        Next::Set(self.hd)
    }

    /// CVODE's response to failed error tests: shrink by the estimate, by at least 5×
    /// from the second failure on, and from the third on also drop an order and shrink
    /// 10×, since the history no longer describes the solution.
    fn reject(&mut self, h: T, err: T) -> T {
        let k = self.order;
        self.rejects += 1;
        let c = &self.opts.control;
        if self.rejects >= LOWER_AFTER_REJECTS {
            if k > 1 {
                self.order = k - 1;
                self.n_equal = 0;
            }
            return h * c.fac_min.max(T::lit(0.1));
        }
        let f = c.safety * err.powf(-T::one() / T::lit(k as f64 + 1.0));
        // A NaN error (a stage overflowed) shrinks by the most allowed.
        let mut f = if f.is_nan() {
            c.fac_min
        } else {
            f.min(T::one())
        };
        if self.rejects >= 2 {
            f = f.min(T::lit(0.2));
        }
        h * c.fac_min.max(f)
    }

    fn failure(&self, h: T) -> SolveError {
        self.clock.failure(self.nan_index, h, &self.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_coefficients_are_the_adams_bashforth_gammas() {
        // HNW I, Table III.1.1.
        let want = [
            1.0,
            1.0 / 2.0,
            5.0 / 12.0,
            3.0 / 8.0,
            251.0 / 720.0,
            95.0 / 288.0,
        ];
        for (j, (&g, &w)) in gammas().iter().zip(&want).enumerate() {
            assert!((g - w).abs() < 1e-15, "γ_{j} = {g}, not {w}");
        }
        // c_j(0) = 0 for every j.
        assert!(integral_coefficients(0.0, MAX_ORDER)
            .iter()
            .all(|&c| c == 0.0));
    }
}
