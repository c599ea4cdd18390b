//! Variable-order (1–5), quasi-constant-step BDF and NDF in backward-difference form
//! (Shampine & Reichelt 1997, the scheme of MATLAB's ode15s and SciPy's BDF).
//!
//! The history is the array D of backward differences of the interpolating polynomial
//! at spacing h. A step-size change by a factor r re-expresses the same polynomial at
//! the new spacing (D ← (R(r)·U)ᵀ D); the predictor is Σ_{j≤k} D_j, the corrector
//! solves `y − c·f(t, y) = y_pred − ψ` with c = h/α_k by simplified Newton on
//! `I − cJ`, and the error estimate is `C_k·(y − y_pred)`. Order changes compare the
//! estimates of orders k−1, k, k+1 after k+1 steps of equal size.
//!
//! Newton stops on Hairer's test (remaining error ≈ rate/(1 − rate)·‖Δ‖ < 0.2) with the
//! rate carried between steps as RADAU5 carries FACCON, so that a step whose matrix
//! and h are unchanged usually converges on one update (as CVODE and diffsol do).

use super::{Base, Cause};
use crate::driver::{Attempt, Next};
use crate::methods::differences::Rescaler;
use crate::{Real, State, System};

const MAX_ORDER: usize = 5;
const NEWTON_MAXITER: usize = 4;

pub(crate) struct Bdf<T: Real, S: State<T>> {
    d: Vec<Vec<T>>,
    /// Rescales D at every change of h ([`Bdf::change_d`]).
    resc: Rescaler<T, { MAX_ORDER + 1 }>,
    order: usize,
    n_equal: usize,
    /// Spacing of D (signed).
    hd: T,
    alpha: [T; MAX_ORDER + 1],
    gamma: [T; MAX_ORDER + 1],
    err_const: [T; MAX_ORDER + 2],
    ypred: S,
    ynew: S,
    fz: S,
    psi: Vec<T>,
    dcorr: Vec<T>,
    dy: Vec<T>,
    scratch: Vec<T>,
    /// ψ + d and M·(ψ + d) (only with a mass matrix).
    mpsi: [Vec<T>; 2],
    newton_tol: T,
    /// rate/(1 − rate) of the Newton contraction, carried from step to step
    /// (RADAU5's FACCON); reset high whenever the iteration matrix or h changes.
    faccon: T,
    h_last_newton: T,
    started: bool,
    /// This step's Jacobian was evaluated at its start point (a Newton failure then
    /// shrinks h instead of refreshing it).
    current_jac: bool,
    /// Newton iterations of the last attempt (the step controller's safety factor).
    iters: usize,
    /// Error-test failures since the last accepted step.
    rejects: usize,
    pub(crate) last_err: T,
}

/// FACCON after a new factorisation (20^1.25) and after a change of h with the old one
/// (100^1.25): the first update alone then cannot pass the test, the second measures
/// the rate afresh. The values are diffsol's.
const FACCON_RESET: f64 = 42.29;
const FACCON_NEW_H: f64 = 316.2;

/// Newton tolerance in the weighted RMS norm of the error test. With the carried rate
/// most steps converge on one update. SciPy's min(0.03, √rtol) (tried until 2026-12)
/// forced at least two updates a step and about 1.6 times the f evaluations at the
/// same achieved error, without better accuracy.
const NEWTON_TOL: f64 = 0.2;

/// NDF's κ_k of Shampine & Reichelt (1997), Table 1; BDF is κ = 0.
const NDF_KAPPA: [f64; MAX_ORDER + 1] = [0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0];

/// (γ_k, α_k, C_k) for k = 0..: γ_k = Σ_{j≤k} 1/j, α_k = (1 − κ_k)·γ_k, and the error
/// constant C_k = κ_k·γ_k + 1/(k + 1) (Shampine & Reichelt 1997, §2), one past the
/// highest order for the order-raising estimate.
fn coefficients(
    ndf: bool,
) -> (
    [f64; MAX_ORDER + 1],
    [f64; MAX_ORDER + 1],
    [f64; MAX_ORDER + 2],
) {
    let kappa = if ndf { NDF_KAPPA } else { [0.0; MAX_ORDER + 1] };
    let mut gamma = [0.0; MAX_ORDER + 1];
    let mut alpha = [0.0; MAX_ORDER + 1];
    let mut err_const = [0.0; MAX_ORDER + 2];
    let mut g = 0.0;
    for k in 0..=MAX_ORDER {
        if k > 0 {
            g += 1.0 / k as f64;
        }
        gamma[k] = g;
        alpha[k] = (1.0 - kappa[k]) * g;
    }
    for k in 0..MAX_ORDER + 2 {
        let (kk, gk) = if k <= MAX_ORDER {
            (kappa[k], gamma[k])
        } else {
            (0.0, 0.0)
        };
        err_const[k] = kk * gk + 1.0 / (k as f64 + 1.0);
    }
    (gamma, alpha, err_const)
}

impl<T: Real, S: State<T>> Bdf<T, S> {
    pub(crate) fn new(base: &Base<T, S>, ndf: bool) -> Self {
        let n = base.n;
        let (g, a, e) = coefficients(ndf);
        let gamma = g.map(T::lit);
        let alpha = a.map(T::lit);
        let err_const = e.map(T::lit);
        let mut me = Self {
            d: vec![vec![T::zero(); n]; MAX_ORDER + 3],
            resc: Rescaler::new(n),
            order: 1,
            n_equal: 0,
            hd: base.clock.h,
            alpha,
            gamma,
            err_const,
            ypred: base.y.zeros_like(),
            ynew: base.y.zeros_like(),
            fz: base.y.zeros_like(),
            psi: vec![T::zero(); n],
            dcorr: vec![T::zero(); n],
            dy: vec![T::zero(); n],
            scratch: vec![T::zero(); n],
            mpsi: if base.mass.is_some() {
                [vec![T::zero(); n], vec![T::zero(); n]]
            } else {
                Default::default()
            },
            newton_tol: (T::lit(10.0) * T::epsilon() / base.rtol).max(T::lit(NEWTON_TOL)),
            faccon: T::lit(FACCON_RESET),
            h_last_newton: T::zero(),
            started: false,
            current_jac: false,
            iters: 0,
            rejects: 0,
            last_err: T::zero(),
        };
        me.restart(base);
        me
    }

    pub(crate) fn restart(&mut self, base: &Base<T, S>) {
        self.order = 1;
        self.n_equal = 0;
        self.hd = base.clock.h;
        self.d[0].copy_from_slice(base.y.as_slice());
        for (d, &f) in self.d[1].iter_mut().zip(base.fy.as_slice()) {
            *d = base.clock.h * f;
        }
        // With a mass matrix the first difference is h·x', not h·f.
        if let Some(m) = &base.mass {
            if super::dae::derivative(m, base.fy.as_slice(), &mut self.d[1]).is_ok() {
                self.d[1].iter_mut().for_each(|d| *d = base.clock.h * *d);
            }
        }
        self.started = true;
    }

    /// Re-expresses D[0..=order] for spacing factor·h.
    fn change_d(&mut self, factor: T) {
        let k = self.order;
        self.resc.rescale(&mut self.d, k, factor);
    }

    /// Newton on the corrector; Ok(iterations) when converged.
    fn corrector<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, tnew: T, c: T,
    ) -> Result<usize, Cause> {
        let dae = base.is_dae();
        self.dcorr.iter_mut().for_each(|v| *v = T::zero());
        self.ynew.copy_from(&self.ypred);
        let mut first: Option<T> = None;
        // The carried factor relaxes towards 1 at each new solve (RADAU5's rule).
        self.faccon = self
            .faccon
            .max(T::lit(1e4) * T::epsilon())
            .powf(T::lit(0.8));
        for k in 0..NEWTON_MAXITER {
            base.newton_rhs(sys, tnew, &self.ynew, &mut self.fz)?;
            // (I − cJ) Δ = c f − ψ − d  ⇔  M Δ = f − (ψ + d)/c with M = I/c − J; with M
            // factored for c' = 1/shift, (I − c'J) Δ = c f − ψ − d scales by c/c'.
            let f = self.fz.as_slice();
            let q = c * T::lit(base.lu_shift);
            if base.mass.is_some() {
                // M·(y − y_pred + ψ) = c·f: the same with M(ψ + d) for ψ + d.
                let [s, ms] = &mut self.mpsi;
                for i in 0..s.len() {
                    s[i] = self.psi[i] + self.dcorr[i];
                }
                base.mass_mul(s, ms);
                for i in 0..self.dy.len() {
                    self.dy[i] = q * (f[i] - ms[i] / c);
                }
            } else {
                for i in 0..self.dy.len() {
                    self.dy[i] = q * (f[i] - (self.psi[i] + self.dcorr[i]) / c);
                }
            }
            base.solve(&mut self.dy);
            // Scaled by the last accepted state, not the predictor: on stiff components
            // the predictor can be off by h·|λ|·|y|, and would loosen the test with it.
            let dn = base.norm(&self.dy, base.y.as_slice(), base.y.as_slice());
            if !dn.is_finite() {
                return Err(Cause::NonFiniteStage);
            }
            // Mean contraction since the first update.
            let rate = first.map(|d0| {
                let q = dn / d0;
                if k == 1 {
                    q
                } else {
                    q.powf(T::one() / T::lit(k as f64))
                }
            });
            // A DAE's second update after a first already within tolerance, and at a
            // tenth of it, is the rounding floor, not a slow contraction: on TBA at rtol
            // 1e-10 the cluster charges near 0, computed from terms of about 3, move by
            // 1e-15 at every update (1e-3 of the tolerance), and a ratio near 1 between
            // two such updates failed Newton at every step size after a stop.
            let at_floor = dae
                && k == 1
                && first.is_some_and(|d0| d0 < self.newton_tol)
                && dn <= T::lit(0.1) * self.newton_tol;
            if let Some(r) = rate.filter(|_| !at_floor) {
                if r >= T::lit(0.9)
                    || r.powi((NEWTON_MAXITER - k) as i32) / (T::one() - r) * dn > self.newton_tol
                {
                    return Err(Cause::Diverged);
                }
                self.faccon = r / (T::one() - r);
            }
            for ((y, dc), &d) in self
                .ynew
                .as_mut_slice()
                .iter_mut()
                .zip(self.dcorr.iter_mut())
                .zip(&self.dy)
            {
                *y = *y + d;
                *dc = *dc + d;
            }
            // Converged once the estimated remaining error, rate/(1 − rate) times the
            // last update, is below the tolerance; on the first update the rate is the
            // one carried from earlier solves with the same matrix and h. Not for a
            // differential-algebraic system: there the carried rate is the differential
            // components', and one update with a stale Jacobian can leave the algebraic
            // equations' residual far above the tolerance (TRANSAMP at rtol 1e-4: the
            // next steps' error tests then failed at any h), so a second update
            // measures the rate itself.
            if dn == T::zero()
                || at_floor
                || (self.faccon * dn < self.newton_tol && (k > 0 || !dae))
            {
                return Ok(k + 1);
            }
            if first.is_none() {
                first = Some(dn);
            }
        }
        Err(Cause::Diverged)
    }

    pub(crate) fn begin(&mut self) {
        self.current_jac = false;
    }

    pub(crate) fn attempt<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, h: T, last: bool,
    ) -> Attempt<T> {
        if h != self.hd {
            self.change_d(h / self.hd);
            self.hd = h;
            self.n_equal = 0;
        }
        let k = self.order;
        let tnew = if last {
            base.clock.tend
        } else {
            base.clock.t + h
        };
        // Predictor and ψ.
        {
            let yp = self.ypred.as_mut_slice();
            yp.copy_from_slice(&self.d[0]);
            for j in 1..=k {
                for (y, &dj) in yp.iter_mut().zip(&self.d[j]) {
                    *y = *y + dj;
                }
            }
            self.psi.iter_mut().for_each(|v| *v = T::zero());
            for j in 1..=k {
                let g = self.gamma[j] / self.alpha[k];
                for (p, &dj) in self.psi.iter_mut().zip(&self.d[j]) {
                    *p = *p + g * dj;
                }
            }
        }
        let c = h / self.alpha[k];
        let half = Attempt::Failed {
            shrink: T::lit(0.5),
        };
        // The Jacobian is taken at the last accepted point, where f is known and
        // finite differences are well scaled (the predictor can be far off on stiff
        // components).
        // A differential-algebraic system also takes a fresh Jacobian after a failed
        // error test: Newton with a stale one contracts slowly on the algebraic
        // components and stops with their equations' residual near the tolerance,
        // which the next error estimate counts again at any h (TRANSAMP at rtol 1e-6
        // then shrank its steps to underflow). An ODE keeps CVODE's rule (only a
        // Newton failure refreshes it).
        let dae = base.is_dae();
        if !base.jac_valid || (dae && self.rejects > 0 && !self.current_jac) {
            let ok = base.eval_jac_current(sys);
            self.current_jac = true;
            if !ok {
                return half;
            }
        }
        // Reuse the factorisation while c has moved by less than 30% (CVODE's
        // DGMAX rule); the corrector scales its right-hand side to the old c. Not for
        // a differential-algebraic system: with M singular, the old c scales the
        // algebraic components' updates by c/c_old, the iteration contracts there by
        // only |1 − c/c_old|, and what it leaves of the algebraic equations' residual
        // no smaller step removes (on TRANSAMP the steps then shrank to underflow).
        let reuse = {
            let q = c.as_f64() * base.lu_shift;
            q.is_finite() && (q - 1.0).abs() < if dae { 0.0 } else { 0.3 }
        };
        if !reuse {
            self.faccon = T::lit(FACCON_RESET);
        } else if h != self.h_last_newton {
            self.faccon = self.faccon.max(T::lit(FACCON_NEW_H));
        }
        self.h_last_newton = h;
        let res = if reuse || base.factor((T::one() / c).as_f64()) {
            self.corrector(base, sys, tnew, c)
        } else {
            Err(Cause::Singular)
        };
        self.iters = match res {
            Ok(it) => it,
            Err(cause) => {
                base.clock.stats.newton_failures += 1;
                base.cause = Some(cause);
                if !self.current_jac {
                    // Retry the same step with a fresh Jacobian (not counted as a step).
                    base.eval_jac_current(sys);
                    self.current_jac = true;
                    return Attempt::Again { counted: false };
                }
                return half;
            }
        };
        for (s, &dc) in self.scratch.iter_mut().zip(&self.dcorr) {
            *s = self.err_const[k] * dc;
        }
        let err = if base.clock.adaptive {
            base.norm(&self.scratch, self.ynew.as_slice(), self.ynew.as_slice())
        } else {
            T::zero()
        };
        self.last_err = err;
        Attempt::Done(err)
    }

    /// The step-size safety factor, lower the more Newton iterations the step took.
    fn safety(&self) -> T {
        T::lit(
            0.9 * (2.0 * NEWTON_MAXITER as f64 + 1.0)
                / (2.0 * NEWTON_MAXITER as f64 + self.iters as f64),
        )
    }

    pub(crate) fn reject(&mut self, base: &Base<T, S>, h: T, err: T) -> T {
        let k = self.order;
        self.rejects += 1;
        let factor = base
            .opts
            .control
            .fac_min
            .max(self.safety() * err.powf(-T::one() / T::lit(k as f64 + 1.0)));
        h * factor
    }

    pub(crate) fn accept(&mut self, base: &mut Base<T, S>, h: T, last: bool) {
        let k = self.order;
        // D^{j+1} y_n = D^j y_n − D^j y_{n−1}.
        self.n_equal += 1;
        self.rejects = 0;
        {
            let (lo, hi) = self.d.split_at_mut(k + 2);
            let dk1 = &mut lo[k + 1];
            let dk2 = &mut hi[0];
            for i in 0..dk1.len() {
                dk2[i] = self.dcorr[i] - dk1[i];
                dk1[i] = self.dcorr[i];
            }
        }
        for i in (0..=k).rev() {
            let (lo, hi) = self.d.split_at_mut(i + 1);
            for (a, &b) in lo[i].iter_mut().zip(&hi[0]) {
                *a = *a + b;
            }
        }
        base.advance(h, last, &mut self.ynew);
        // BDF itself never needs f(t_new, y_new); the last corrector evaluation
        // (within the Newton tolerance of it) stands in for dydt().
        base.fy.copy_from(&self.fz);
        base.fy_stale = true;
    }

    /// After k + 1 steps of one size: the order among k − 1, k, k + 1 that allows the
    /// largest step, and the history rescaled to it.
    pub(crate) fn propose(&mut self, base: &Base<T, S>, h: T, err: T) -> Next<T> {
        let k = self.order;
        if self.n_equal < k + 1 {
            return Next::Hold;
        }
        let norm_of = |me: &Self, base: &Base<T, S>, row: usize, order: usize, buf: &mut Vec<T>| {
            for (s, &v) in buf.iter_mut().zip(&me.d[row]) {
                *s = me.err_const[order] * v;
            }
            base.norm(buf, base.y.as_slice(), base.y.as_slice())
        };
        let mut buf = std::mem::take(&mut self.scratch);
        let em = if k > 1 {
            norm_of(self, base, k, k - 1, &mut buf)
        } else {
            T::infinity()
        };
        let ep = if k < MAX_ORDER {
            norm_of(self, base, k + 2, k + 1, &mut buf)
        } else {
            T::infinity()
        };
        self.scratch = buf;
        let f = |e: T, q: usize| {
            if e == T::zero() {
                T::infinity()
            } else {
                e.powf(-T::one() / T::lit(q as f64))
            }
        };
        let facs = [f(em, k), f(err, k + 1), f(ep, k + 2)];
        let mut best = 1;
        for i in [0, 2] {
            if facs[i] > facs[best] {
                best = i;
            }
        }
        self.order = (k as isize + best as isize - 1) as usize;
        let factor = base.opts.control.fac_max.min(self.safety() * facs[best]);
        self.change_d(factor);
        self.hd = h * factor;
        self.n_equal = 0;
        Next::Set(self.hd)
    }

    pub(crate) fn dense(&mut self, base: &Base<T, S>, t: T, out: &mut S) {
        let h = self.hd;
        let o = out.as_mut_slice();
        o.copy_from_slice(&self.d[0]);
        let mut p = T::one();
        for j in 1..=self.order {
            let shift = base.clock.t - h * T::lit((j - 1) as f64);
            p = p * (t - shift) / (h * T::lit(j as f64));
            for (x, &dj) in o.iter_mut().zip(&self.d[j]) {
                *x = *x + p * dj;
            }
        }
    }
}

#[cfg(test)]
mod tests;
