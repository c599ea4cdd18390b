//! Diagonally implicit Runge–Kutta methods: each stage is one implicit equation
//! `z_i = y + h Σ_{j<i} a_ij k_j + h γ_i f(t + c_i h, z_i)`, solved by simplified Newton
//! with the shared iteration matrix `(1/(hγ))·I − J`.

use super::{combine, Base, Cause, Predictive};
use crate::control::Newton;
use crate::driver::{Attempt, Next};
use crate::{Real, SolveError, State, System};

mod tableaux;
pub use tableaux::*;

/// Iterations of the full Newton iteration of a fixed step before it gives up.
const FULL_NEWTON_ITERS: usize = 30;

pub(crate) struct Dirk<T: Real, S: State<T>> {
    tab: &'static DirkTableau,
    a: Vec<Vec<T>>,
    b: Vec<T>,
    c: Vec<T>,
    bt: Vec<T>,
    k: Vec<S>,
    /// h·a_ij of the current stage.
    w: Vec<T>,
    z: S,
    psi: S,
    fz: S,
    delta: Vec<T>,
    ynew: S,
    /// f at the end of the last step (for Hermite dense output).
    f1: S,
    f0: S,
    err: Vec<T>,
    fnewt: T,
    eta: T,
    k_exp: T,
    /// Slowest Newton contraction of the last step's stages.
    theta_max: T,
    /// Gustafsson's controller, as RADAU5, RODAS and Hairer's SDIRK4 use.
    ctl: Predictive<T>,
    /// This step has already retried with a fresh Jacobian.
    fresh_tried: bool,
    pub(crate) last_err: T,
}

impl<T: Real, S: State<T>> Dirk<T, S> {
    pub(crate) fn new(tab: &'static DirkTableau, base: &Base<T, S>) -> Self {
        let s = tab.rk.b.len();
        let z = base.y.zeros_like();
        let rtol = base.rtol;
        let q = tab
            .rk
            .embedded_order
            .unwrap_or(tab.rk.order)
            .min(tab.rk.order);
        Self {
            tab,
            a: tab
                .rk
                .a
                .iter()
                .map(|r| r.iter().map(|&v| T::lit(v)).collect())
                .collect(),
            b: tab.rk.b.iter().map(|&v| T::lit(v)).collect(),
            c: tab.rk.c.iter().map(|&v| T::lit(v)).collect(),
            bt: tab
                .rk
                .btilde
                .map(|b| b.iter().map(|&v| T::lit(v)).collect())
                .unwrap_or_default(),
            k: (0..s).map(|_| z.clone()).collect(),
            w: vec![T::zero(); s],
            psi: z.clone(),
            fz: z.clone(),
            ynew: z.clone(),
            f1: z.clone(),
            f0: z.clone(),
            delta: vec![T::zero(); base.n],
            err: vec![T::zero(); base.n],
            z,
            fnewt: newton_tol(tab, rtol),
            eta: T::one(),
            k_exp: T::lit(q as f64 + 1.0),
            theta_max: T::zero(),
            ctl: Predictive::new(),
            fresh_tried: false,
            last_err: T::zero(),
        }
    }

    pub(crate) fn restart(&mut self, _base: &Base<T, S>) {
        self.ctl = Predictive::new();
        self.eta = T::one();
        self.theta_max = T::zero();
    }

    /// Solves every stage at step h. Err(cause) if Newton fails.
    fn stages<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, h: T,
    ) -> Result<(), Cause> {
        let s = self.b.len();
        let first = if self.tab.explicit_first() {
            self.k[0].copy_from(&base.fy);
            1
        } else {
            0
        };
        for i in first..s {
            let g = self.a[i][i];
            let hg = h * g;
            if !base.factor((T::one() / hg).as_f64()) {
                return Err(Cause::Singular);
            }
            // ψ = y + h Σ_{j<i} a_ij k_j
            for (w, &a) in self.w.iter_mut().zip(&self.a[i][..i]) {
                *w = h * a;
            }
            let y = base.y.as_slice();
            combine(
                self.psi.as_mut_slice(),
                |m| y[m],
                &self.w[..i],
                &self.k[..i],
            );
            let ti = base.clock.t + self.c[i] * h;
            if base.opts.newton == Newton::Once {
                // Linearly implicit: one iteration from k_i = 0 (z = ψ) with ∂f/∂x
                // of this step's start.
                self.z.copy_from(&self.psi);
                base.newton_rhs(sys, ti, &self.z, &mut self.fz)?;
                let (z, psi, fz) = (self.z.as_slice(), self.psi.as_slice(), self.fz.as_slice());
                stage_residual(z, psi, fz, hg, &mut self.delta);
                base.solve(&mut self.delta);
                for (zi, &d) in self.z.as_mut_slice().iter_mut().zip(&self.delta) {
                    *zi = *zi + d;
                }
            } else {
                self.predict(base, i, hg);
                self.converge(base, sys, ti, hg)?;
            }
            // k_i from the stage equation itself (no extra f evaluation; exact for the
            // converged stage, and well behaved for stiff components).
            {
                let (k, z, psi) = (
                    self.k[i].as_mut_slice(),
                    self.z.as_slice(),
                    self.psi.as_slice(),
                );
                for m in 0..k.len() {
                    k[m] = (z[m] - psi[m]) / hg;
                }
            }
        }
        // y_new
        if self.tab.stiffly_accurate() {
            self.ynew.copy_from(&self.z);
        } else {
            let yn = self.ynew.as_mut_slice();
            yn.copy_from_slice(base.y.as_slice());
            for j in 0..s {
                let w = h * self.b[j];
                for (v, &kj) in yn.iter_mut().zip(self.k[j].as_slice()) {
                    *v = *v + w * kj;
                }
            }
        }
        if self.ynew.first_non_finite().is_some() {
            return Err(Cause::NonFiniteStage);
        }
        Ok(())
    }

    /// The stage's predictor into `z`: the stage equation z = ψ + hγ k_i with k_i
    /// guessed as the previous stage's k (f(y) after an explicit first stage); y for a
    /// first stage that is implicit. The k's come from converged stages, so on stiff
    /// components they are already small; against starting from the previous stage
    /// value this takes 10-25% fewer f evaluations at the same errors (tr-bdf2, sdirk4,
    /// kvaerno4 on ROBER, HIRES, VDPOL, OREGO, rtol 1e-4..1e-8). For an implicit first
    /// stage, y + hγ f(y) saved 5-10% more but tripled sdirk4's work on ROBER at 1e-4,
    /// where y leaves the fast transient.
    fn predict(&mut self, base: &Base<T, S>, i: usize, hg: T) {
        if i == 0 {
            self.z.copy_from(&base.y);
        } else {
            let (z, psi, kp) = (
                self.z.as_mut_slice(),
                self.psi.as_slice(),
                self.k[i - 1].as_slice(),
            );
            for m in 0..z.len() {
                z[m] = psi[m] + hg * kp[m];
            }
        }
    }

    /// The stage equation solved to the tolerances from the predictor in `z`.
    fn converge<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, ti: T, hg: T,
    ) -> Result<(), Cause> {
        match self.simplified_newton(base, sys, ti, hg) {
            Ok(eta) => self.eta = eta,
            // A fixed step cannot shrink: where the iteration with ∂f/∂x of the step's
            // start diverges, Newton's own (∂f/∂x at each iterate, damped) takes over,
            // from z = ψ (k_i = 0): after a jump in the state (a collision response)
            // the predictor's explicit guess can lie far off, and ψ is where the
            // linearly implicit step starts.
            Err(Cause::Diverged) if !base.clock.adaptive => {
                self.z.copy_from(&self.psi);
                self.full_newton(base, sys, ti, hg)?;
                self.eta = T::one();
            }
            Err(cause) => return Err(cause),
        }
        Ok(())
    }

    /// Simplified Newton on the stage equation from the predictor in `z`, with the
    /// factored (1/(hγ))·I − J: the converged stage in `z` and the last rate estimate η.
    fn simplified_newton<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, ti: T, hg: T,
    ) -> Result<T, Cause> {
        let mut old = T::zero();
        let mut eta = self.eta.max(T::epsilon()).powf(T::lit(0.8));
        for it in 0..10i32 {
            base.newton_rhs(sys, ti, &self.z, &mut self.fz)?;
            let (z, psi, fz) = (self.z.as_slice(), self.psi.as_slice(), self.fz.as_slice());
            stage_residual(z, psi, fz, hg, &mut self.delta);
            base.solve(&mut self.delta);
            let dn = base.norm(&self.delta, base.y.as_slice(), base.y.as_slice());
            if !dn.is_finite() {
                return Err(Cause::NonFiniteStage);
            }
            if it > 0 {
                let theta = dn / old;
                self.theta_max = self.theta_max.max(theta);
                if theta >= T::lit(0.99) {
                    return Err(Cause::Diverged);
                }
                eta = theta / (T::one() - theta);
                // Predicted not to converge within the iteration budget.
                if eta * dn * theta.powi(9 - it) > self.fnewt * T::lit(10.0) && it >= 3 {
                    return Err(Cause::Diverged);
                }
            }
            for (zi, &d) in self.z.as_mut_slice().iter_mut().zip(&self.delta) {
                *zi = *zi + d;
            }
            old = dn;
            if eta * dn <= self.fnewt || dn == T::zero() {
                return Ok(eta);
            }
        }
        Err(Cause::Diverged)
    }

    /// The stage residual (ψ − z)/(hγ) + f(ti, z) into `out`, from f(ti, z) in `fz`.
    fn residual(&self, hg: T, out: &mut [T]) {
        stage_residual(
            self.z.as_slice(),
            self.psi.as_slice(),
            self.fz.as_slice(),
            hg,
            out,
        );
    }

    /// Newton's iteration on the stage equation from the predictor in `z`, with ∂f/∂x
    /// at every iterate and each update halved (up to 10 times) until the residual
    /// falls: for fixed steps on strongly nonlinear stages, such as stiff springs whose
    /// stiffness across their length appears only as they stretch (a flat cloth has
    /// none; the iteration with the step start's ∂f/∂x then cannot find the sag).
    fn full_newton<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, ti: T, hg: T,
    ) -> Result<(), Cause> {
        // The residual and the update in the buffers of the simplified iteration and of
        // the error estimate (neither is in use during a stage's iteration).
        let (mut res, mut step) = (
            std::mem::take(&mut self.delta),
            std::mem::take(&mut self.err),
        );
        let out = self.full_newton_in(base, sys, ti, hg, &mut res, &mut step);
        (self.delta, self.err) = (res, step);
        out
    }

    fn full_newton_in<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, ti: T, hg: T, res: &mut [T], step: &mut [T],
    ) -> Result<(), Cause> {
        let norm = |base: &Base<T, S>, v: &[T]| base.norm(v, base.y.as_slice(), base.y.as_slice());
        base.newton_rhs(sys, ti, &self.z, &mut self.fz)?;
        self.residual(hg, res);
        let mut rn = norm(base, res);
        for _ in 0..FULL_NEWTON_ITERS {
            if !base.eval_jac_at(sys, ti, &self.z, &self.fz) {
                return Err(base.cause.unwrap_or(Cause::NonFiniteStage));
            }
            if !base.factor((T::one() / hg).as_f64()) {
                return Err(Cause::Singular);
            }
            step.copy_from_slice(res);
            base.solve(step);
            let dn = norm(base, step);
            if !dn.is_finite() {
                return Err(Cause::NonFiniteStage);
            }
            // The iterate before the update, in the buffer y_new is built in later.
            self.ynew.copy_from(&self.z);
            let mut lambda = T::one();
            for halving in 0..=10 {
                let (z, z0) = (self.z.as_mut_slice(), self.ynew.as_slice());
                for ((zi, &a), &d) in z.iter_mut().zip(z0).zip(step.iter()) {
                    *zi = a + lambda * d;
                }
                let evaluated = base.newton_rhs(sys, ti, &self.z, &mut self.fz).is_ok();
                let new = if evaluated {
                    self.residual(hg, res);
                    norm(base, res)
                } else {
                    T::infinity()
                };
                if new < rn || (evaluated && halving == 10) {
                    rn = new;
                    break;
                }
                if halving == 10 {
                    return Err(Cause::NonFiniteStage);
                }
                lambda = lambda * T::lit(0.5);
            }
            if lambda * dn <= self.fnewt || rn == T::zero() {
                return Ok(());
            }
        }
        Err(Cause::Diverged)
    }

    fn error(&mut self, base: &mut Base<T, S>, h: T) -> T {
        if self.bt.is_empty() {
            return T::zero();
        }
        let s = self.b.len();
        self.err.iter_mut().for_each(|e| *e = T::zero());
        for j in 0..s {
            let w = h * self.bt[j];
            if w != T::zero() {
                for (e, &kj) in self.err.iter_mut().zip(self.k[j].as_slice()) {
                    *e = *e + w * kj;
                }
            }
        }
        // Filter with (I − hγJ)⁻¹ = M⁻¹/(hγ) so that stiff components, which an L-stable
        // method damps, do not inflate the estimate (Hairer & Wanner II, (IV.8.19)).
        // Not for methods with |R(∞)| = 1 (trapezoid): there the stiff components ring
        // instead of decaying, and the raw estimate is what catches it.
        let g = self.a[s - 1][s - 1];
        if self.tab.filter_estimate && base.factor((T::one() / (h * g)).as_f64()) {
            let hg = h * g;
            self.err.iter_mut().for_each(|e| *e = *e / hg);
            base.solve(&mut self.err);
        }
        base.norm(&self.err, base.y.as_slice(), self.ynew.as_slice())
    }

    pub(crate) fn begin(&mut self) {
        self.fresh_tried = false;
    }

    pub(crate) fn attempt<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, h: T,
    ) -> Attempt<T> {
        // A fresh Jacobian when the last attempt's Newton contracted slowly (as
        // RADAU5's THET): a stale one costs more updates per stage than it saves.
        // With one Newton iteration a stage, ∂f/∂x at every step's start (it is all
        // the step knows of f's curvature).
        let once = base.opts.newton == Newton::Once;
        let refresh = !base.jac_valid
            || (self.theta_max > T::lit(JAC_THET) && !base.jac_current)
            || (once && !base.jac_current);
        self.theta_max = T::zero();
        if refresh && !base.eval_jac_current(sys) {
            return Attempt::Failed {
                shrink: T::lit(0.25),
            };
        }
        if let Err(cause) = self.stages(base, sys, h) {
            base.clock.stats.newton_failures += 1;
            base.cause = Some(cause);
            self.eta = T::one();
            if !base.jac_current && !self.fresh_tried {
                // A stale Jacobian is the usual culprit: refresh it at y_n.
                base.eval_jac_current(sys);
                self.fresh_tried = true;
                return Attempt::Again { counted: true };
            }
            return Attempt::Failed {
                shrink: T::lit(0.25),
            };
        }
        let err = if base.clock.adaptive {
            self.error(base, h)
        } else {
            T::zero()
        };
        self.last_err = err;
        Attempt::Done(err)
    }

    pub(crate) fn accept<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, h: T, last: bool,
    ) -> Result<(), SolveError> {
        self.f0.copy_from(&base.fy);
        base.advance(h, last, &mut self.ynew);
        // The last stage's k is f(y_new) only for a converged stage: after a single
        // Newton iteration f is evaluated (differenced Jacobians difference against it).
        if self.tab.stiffly_accurate()
            && self.tab.explicit_first()
            && base.opts.newton == Newton::Converge
        {
            base.fy.copy_from(&self.k[self.b.len() - 1]);
            base.check_fy()?;
        } else {
            base.eval_fy(sys)?;
        }
        self.f1.copy_from(&base.fy);
        Ok(())
    }

    pub(crate) fn propose(&mut self, base: &Base<T, S>, h: T, err: T, last: bool) -> Next<T> {
        let hnew = base
            .clock
            .capped(self.ctl.accept(&base.opts, h, err, self.k_exp), h);
        // Keep h (and the factorisation) when the change would be small.
        let q = hnew / h;
        if !(q >= T::one() && q <= T::lit(1.2)) {
            Next::Propose(hnew)
        } else if !last {
            Next::Hold
        } else {
            Next::Keep
        }
    }

    pub(crate) fn reject(&mut self, base: &Base<T, S>, h: T, err: T) -> T {
        self.ctl.reject(&base.opts, h, err, self.k_exp)
    }

    pub(crate) fn dense(&mut self, base: &Base<T, S>, t: T, out: &mut S) {
        hermite(base, &self.f0, &self.f1, t, out);
    }
}

/// Newton contraction above which the next step takes a fresh Jacobian. Measured on
/// ROBER, HIRES, VDPOL and OREGO at rtol 1e-4…1e-8: 0.03 takes 20–45% fewer f
/// evaluations than never refreshing on rate, at the same errors, for 2–5x the
/// Jacobians (0.01: another 10% fewer f evaluations for twice the Jacobians again).
const JAC_THET: f64 = 0.03;

/// Cubic Hermite interpolation over the last step from y, f at both ends.
/// The stage residual (ψ − z)/(hγ) + f(z) into `out`: the right side of the Newton
/// system ((1/(hγ))·I − J) Δ = residual.
#[inline]
fn stage_residual<T: Real>(z: &[T], psi: &[T], fz: &[T], hg: T, out: &mut [T]) {
    for m in 0..z.len() {
        out[m] = (psi[m] - z[m]) / hg + fz[m];
    }
}

pub(crate) fn hermite<T: Real, S: State<T>>(base: &Base<T, S>, f0: &S, f1: &S, t: T, out: &mut S) {
    let h = base.clock.hlast;
    let th = (t - base.clock.tprev) / h;
    let th1 = T::one() - th;
    let (y0, y1) = (base.yprev.as_slice(), base.y.as_slice());
    let (f0, f1) = (f0.as_slice(), f1.as_slice());
    for (i, o) in out.as_mut_slice().iter_mut().enumerate() {
        let dy = y1[i] - y0[i];
        *o = th1 * y0[i]
            + th * y1[i]
            + th * th1
                * ((T::one() - T::lit(2.0) * th) * dy
                    + (th - T::one()) * h * f0[i]
                    + th * h * f1[i]);
    }
}

/// The Newton tolerance of a DIRK method's stages, in the error test's weighted norm.
///
/// A stage's Newton error feeds the later stages and the new y, and the embedded
/// estimate, built from the same stages, does not see it. How much of it a step can
/// afford depends on what the estimate measures:
///
/// - Where the method advances with the higher-order solution (sdirk4, kvaerno4, and
///   the trapezoid and midpoint rules against explicit Euler), the step's true error
///   is far below the estimate that the controller holds near the tolerance. The
///   Newton error must be smaller still: Hairer's max(10·u/rtol, min(0.03, √rtol)).
///   A constant 0.2 left sdirk4 on BRUSS2D N = 16 at rtol 1e-8 with error 1.1e-6
///   against 4.0e-9, and kvaerno4 2.1e-8 against 8.3e-10; even 0.01 left sdirk4 at
///   rtol 1e-6 with 2.5e-5 against 3.6e-7.
/// - Where it advances with the lower-order solution, whose own error the estimate
///   measures (backward Euler against its second-order extrapolation, TR-BDF2 against
///   its third-order companion), that error is about the tolerance at every step, and
///   a Newton error of 0.2 of it is lost in it, as in BDF (CVODE's 0.1, our and
///   diffsol's 0.2). Measured on ROBER, VDPOL, HIRES, OREGO and BRUSS2D N = 16 at rtol
///   1e-4…1e-8, against Hairer's rule: errors within 1.5x (tr-bdf2 on ROBER at 1e-4;
///   most within 20%, backward Euler's within 3%); tr-bdf2 took 15–35% less time and
///   both 30–45% fewer f evaluations.
pub(crate) fn newton_tol<T: Real>(tab: &DirkTableau, rtol: T) -> T {
    let floor = T::lit(10.0) * T::epsilon() / rtol;
    if tab.rk.embedded_order.is_some_and(|q| q > tab.rk.order) {
        floor.max(T::lit(0.2))
    } else {
        floor.max(T::lit(0.03).min(rtol.sqrt()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dirk_tableaux_have_their_orders() {
        let orders = |t: &DirkTableau| (t.rk.order, t.rk.embedded_order);
        for (t, p, q) in [
            (&BACKWARD_EULER_TABLEAU, 1, 2),
            (&TRAPEZOID_TABLEAU, 2, 1),
            (&IMPLICIT_MIDPOINT_TABLEAU, 2, 1),
            (&TR_BDF2_TABLEAU, 2, 3),
            (&SDIRK4_TABLEAU, 4, 3),
        ] {
            assert_eq!(orders(t), (p, Some(q)), "{}", t.rk.name);
            t.rk.assert_orders(1e-14);
        }
        // Kværnø's coefficients are published to 10-15 digits (γ to 10).
        assert_eq!(orders(&KVAERNO4_TABLEAU), (4, Some(3)));
        KVAERNO4_TABLEAU.rk.assert_orders(1e-9);
    }
}
