//! Rosenbrock (linearly implicit) methods: no Newton iteration, one Jacobian and one LU
//! per step, one linear solve per stage.
//!
//! In the transformed form (Hairer & Wanner II, (IV.7.25)) stage i solves
//!
//! ```text
//! (1/(hγ) I − J) k_i = f(t + c_i h, y + Σ_{j<i} a_ij k_j) + Σ_{j<i} (C_ij/h) k_j + d_i h ∂f/∂t
//! ```
//! and `y_new = y + Σ b_i k_i`, `err = Σ b̃_i k_i`.

use super::{combine, combine_step, Base, Cause, Predictive};
use crate::driver::{Attempt, Next};
use crate::{Real, SolveError, State, System};

mod tableaux;
pub use tableaux::*;

pub(crate) struct Ros<T: Real, S: State<T>> {
    tab: &'static RosenbrockTableau,
    a: Vec<Vec<T>>,
    cm: Vec<Vec<T>>,
    c: Vec<T>,
    d: Vec<T>,
    b: Vec<T>,
    bt: Vec<T>,
    hd: Vec<Vec<T>>,
    k: Vec<S>,
    u: S,
    fu: S,
    /// C_ij/h of the current stage.
    w: Vec<T>,
    /// Σ (C_ij/h)·k_j and M times it (only with a mass matrix).
    ck: [Vec<T>; 2],
    /// Dense-output coefficient vectors of the last step.
    kd: Vec<Vec<T>>,
    pub(crate) sh: Shared<T, S>,
}

fn lits<T: Real>(v: &[f64]) -> Vec<T> {
    v.iter().map(|&x| T::lit(x)).collect()
}

impl<T: Real, S: State<T>> Ros<T, S> {
    pub(crate) fn new(tab: &'static RosenbrockTableau, base: &Base<T, S>) -> Self {
        let z = base.y.zeros_like();
        Self {
            tab,
            a: tab.a.iter().map(|r| lits(r)).collect(),
            cm: tab.cm.iter().map(|r| lits(r)).collect(),
            c: lits(tab.c),
            d: lits(tab.d),
            b: lits(tab.b),
            bt: lits(tab.btilde),
            hd: tab.dense.iter().map(|r| lits(r)).collect(),
            k: (0..tab.b.len()).map(|_| z.clone()).collect(),
            u: z.clone(),
            fu: z,
            w: vec![T::zero(); tab.b.len()],
            ck: if base.mass.is_some() {
                [vec![T::zero(); base.n], vec![T::zero(); base.n]]
            } else {
                Default::default()
            },
            kd: vec![vec![T::zero(); base.n]; tab.dense.len()],
            sh: Shared::new(base, tab.embedded_order as f64 + 1.0),
        }
    }

    pub(crate) fn stages<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, h: T,
    ) -> Result<(), Cause> {
        let g = T::lit(self.tab.gamma);
        if !base.factor((T::one() / (h * g)).as_f64()) {
            return Err(Cause::Singular);
        }
        let s = self.b.len();
        let n = base.n;
        for i in 0..s {
            // Stage i is built in k_i itself and solved there, the earlier stages read
            // beside it; the first term of each sum is fused with the copy that began
            // it ([`combine`]). The additions are the same in the same order, without
            // the copies (on two or three components, `memcpy` calls).
            let (done, rest) = self.k.split_at_mut(i);
            let ki = rest[0].as_mut_slice();
            // u = y + Σ a_ij k_j, then f(u) (stage 0 reuses f(t, y)).
            let fu: &S = if i == 0 {
                &base.fy
            } else {
                let (u, y) = (self.u.as_mut_slice(), base.y.as_slice());
                combine(u, |m| y[m], &self.a[i][..i], done);
                sys.rhs(base.clock.t + self.c[i] * h, &self.u, &mut self.fu);
                base.clock.stats.rhs_evals += 1;
                &self.fu
            };
            let di = self.d[i] * h;
            let (fu, ft) = (fu.as_slice(), self.sh.ft.as_slice());
            for (w, &c) in self.w.iter_mut().zip(&self.cm[i][..i]) {
                *w = c / h;
            }
            let w = &self.w[..i];
            if base.mass.is_none() {
                // k_i = f(…) + d_i h f_t + Σ (C_ij/h) k_j.
                combine(ki, |m| fu[m] + di * ft[m], w, done);
            } else {
                for m in 0..n {
                    ki[m] = fu[m] + di * ft[m];
                }
            }
            if base.mass.is_some() && i > 0 {
                // (M/(hγ) − J) k_i = f(…) + M·Σ (C_ij/h) k_j + d_i h f_t.
                let [ck, mck] = &mut self.ck;
                combine(ck, |_| T::zero(), w, done);
                base.mass_mul(ck, mck);
                for (x, &m) in ki.iter_mut().zip(mck.iter()) {
                    *x = *x + m;
                }
            }
            base.solve(ki);
            if ki.iter().any(|v| !v.is_finite()) {
                return Err(Cause::NonFiniteStage);
            }
        }
        let (yn, err, y) = (
            self.sh.ynew.as_mut_slice(),
            &mut self.sh.err,
            base.y.as_slice(),
        );
        combine_step(yn, err, y, &self.b, &self.bt, &self.k);
        Ok(())
    }

    pub(crate) fn accept<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, h: T, last: bool,
    ) -> Result<(), SolveError> {
        // Component by component with the sum in a register: the same additions in the
        // same order as stage by stage over the vector, without a store and reload of
        // each partial sum (which made this loop a tenth of a small system's step).
        for (row, kd) in self.hd.iter().zip(&mut self.kd) {
            for (i, x) in kd.iter_mut().enumerate() {
                let mut acc = T::zero();
                for (&w, kj) in row.iter().zip(&self.k) {
                    acc = acc + w * kj.as_slice()[i];
                }
                *x = acc;
            }
        }
        base.advance(h, last, &mut self.sh.ynew);
        base.eval_fy(sys)
    }

    pub(crate) fn dense(&mut self, base: &Base<T, S>, t: T, out: &mut S) {
        let th = (t - base.clock.tprev) / base.clock.hlast;
        let th1 = T::one() - th;
        let (y0, y1) = (base.yprev.as_slice(), base.y.as_slice());
        let o = out.as_mut_slice();
        for i in 0..o.len() {
            let inner = self.kd[0][i] + th * (self.kd[1][i] + th * self.kd[2][i]);
            o[i] = th1 * y0[i] + th * (y1[i] + th1 * inner);
        }
    }
}

/// Shampine & Reichelt's Rosenbrock 2(3) (ode23s): W = I − h d J, FSAL.
pub(crate) struct Ros23<T: Real, S: State<T>> {
    k1: Vec<T>,
    k2: Vec<T>,
    k3: Vec<T>,
    u: S,
    f1: S,
    fnew: S,
    pub(crate) sh: Shared<T, S>,
}

impl<T: Real, S: State<T>> Ros23<T, S> {
    pub(crate) fn new(base: &Base<T, S>) -> Self {
        let z = base.y.zeros_like();
        let v = vec![T::zero(); base.n];
        Self {
            k1: v.clone(),
            k2: v.clone(),
            k3: v,
            u: z.clone(),
            f1: z.clone(),
            fnew: z,
            sh: Shared::new(base, 3.0),
        }
    }

    /// One attempt; Err if a stage is not finite or the matrix singular.
    pub(crate) fn stages<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, h: T,
    ) -> Result<(), Cause> {
        let d = T::one() / (T::lit(2.0) + T::lit(2.0).sqrt());
        let e32 = T::lit(6.0) + T::lit(2.0).sqrt();
        let hd = h * d;
        if !base.factor((T::one() / hd).as_f64()) {
            return Err(Cause::Singular);
        }
        let n = base.n;
        let (f0, ft) = (base.fy.as_slice(), self.sh.ft.as_slice());
        // W⁻¹ v = M⁻¹ v / (hd) with M = I/(hd) − J.
        for m in 0..n {
            self.k1[m] = (f0[m] + hd * ft[m]) / hd;
        }
        base.solve(&mut self.k1);
        let half = T::lit(0.5) * h;
        for (u, (&y, &k)) in self
            .u
            .as_mut_slice()
            .iter_mut()
            .zip(base.y.as_slice().iter().zip(&self.k1))
        {
            *u = y + half * k;
        }
        sys.rhs(base.clock.t + half, &self.u, &mut self.f1);
        base.clock.stats.rhs_evals += 1;
        let f1 = self.f1.as_slice();
        for m in 0..n {
            self.k2[m] = (f1[m] - self.k1[m]) / hd;
        }
        base.solve(&mut self.k2);
        for m in 0..n {
            self.k2[m] = self.k2[m] + self.k1[m];
        }
        for (u, (&y, &k)) in self
            .sh
            .ynew
            .as_mut_slice()
            .iter_mut()
            .zip(base.y.as_slice().iter().zip(&self.k2))
        {
            *u = y + h * k;
        }
        if self.sh.ynew.first_non_finite().is_some() {
            return Err(Cause::NonFiniteStage);
        }
        sys.rhs(base.clock.t + h, &self.sh.ynew, &mut self.fnew);
        base.clock.stats.rhs_evals += 1;
        let (f2, f1, f0, ft) = (
            self.fnew.as_slice(),
            self.f1.as_slice(),
            base.fy.as_slice(),
            self.sh.ft.as_slice(),
        );
        let two = T::lit(2.0);
        for m in 0..n {
            self.k3[m] =
                (f2[m] - e32 * (self.k2[m] - f1[m]) - two * (self.k1[m] - f0[m]) + hd * ft[m]) / hd;
        }
        base.solve(&mut self.k3);
        let h6 = h / T::lit(6.0);
        for m in 0..n {
            self.sh.err[m] = h6 * (self.k1[m] - two * self.k2[m] + self.k3[m]);
        }
        if self.sh.err.iter().any(|v| !v.is_finite()) {
            return Err(Cause::NonFiniteStage);
        }
        Ok(())
    }

    pub(crate) fn accept(
        &mut self, base: &mut Base<T, S>, h: T, last: bool,
    ) -> Result<(), SolveError> {
        base.advance(h, last, &mut self.sh.ynew);
        // FSAL: f(t+h, y_new) was the third stage's.
        base.fy.copy_from(&self.fnew);
        base.check_fy()
    }

    pub(crate) fn dense(&mut self, base: &Base<T, S>, t: T, out: &mut S) {
        let d = T::one() / (T::lit(2.0) + T::lit(2.0).sqrt());
        let h = base.clock.hlast;
        let th = (t - base.clock.tprev) / h;
        let den = T::one() - T::lit(2.0) * d;
        let w1 = th * (T::one() - th) / den;
        let w2 = th * (th - T::lit(2.0) * d) / den;
        let y0 = base.yprev.as_slice();
        for (i, o) in out.as_mut_slice().iter_mut().enumerate() {
            *o = y0[i] + h * (w1 * self.k1[i] + w2 * self.k2[i]);
        }
    }
}

/// What the two Rosenbrock engines share around their stages: ∂f/∂t, the new point and
/// the embedded error, Gustafsson's controller and the last error norm.
pub(crate) struct Shared<T: Real, S: State<T>> {
    ft: S,
    ynew: S,
    err: Vec<T>,
    ctl: Predictive<T>,
    /// Order of the error estimate + 1.
    k_exp: T,
    pub(crate) last_err: T,
}

impl<T: Real, S: State<T>> Shared<T, S> {
    fn new(base: &Base<T, S>, k_exp: f64) -> Self {
        Self {
            ft: base.y.zeros_like(),
            ynew: base.y.zeros_like(),
            err: vec![T::zero(); base.n],
            ctl: Predictive::new(),
            k_exp: T::lit(k_exp),
            last_err: T::zero(),
        }
    }

    /// J and ∂f/∂t at the current point, once per step (kept across rejections: the
    /// point has not moved).
    pub(crate) fn begin<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F,
    ) -> Result<(), SolveError> {
        if !base.jac_current && !base.eval_jac_current(sys) {
            return Err(base.underflow(base.clock.h));
        }
        base.time_derivative(sys, &mut self.ft);
        Ok(())
    }

    /// The attempt's outcome from its stages: the error norm of the embedded estimate,
    /// or a failure (a tenth of the step next, as Hairer's codes retreat from a
    /// non-finite stage) with its cause kept.
    pub(crate) fn finish(&mut self, base: &mut Base<T, S>, res: Result<(), Cause>) -> Attempt<T> {
        match res {
            Ok(()) => {
                let e = if base.clock.adaptive {
                    base.norm(&self.err, base.y.as_slice(), self.ynew.as_slice())
                } else {
                    T::zero()
                };
                self.last_err = if e.is_finite() { e } else { T::nan() };
                Attempt::Done(e)
            }
            Err(c) => {
                base.cause = Some(c);
                self.last_err = T::nan();
                Attempt::Failed {
                    shrink: T::lit(0.1),
                }
            }
        }
    }

    pub(crate) fn propose(&mut self, base: &Base<T, S>, h: T, err: T) -> Next<T> {
        let hnew = self.ctl.accept(&base.opts, h, err, self.k_exp);
        Next::Propose(base.clock.capped(hnew, h))
    }

    pub(crate) fn reject(&mut self, base: &Base<T, S>, h: T, err: T) -> T {
        self.ctl.reject(&base.opts, h, err, self.k_exp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tableau::{trees_of_order, Tree};

    /// Stage weights of tree t for the standard form: k_i's coefficient of the
    /// elementary differential F(t). h f(y0 + Σ α_ij k_j) contributes the product over
    /// t's subtrees of (α·c(subtree))_i; h J Σ γ_ij k_j contributes (Γ·c(u))_i when t
    /// is [u], a root with one child (J is linear).
    fn weights(t: &Tree, f: &RosenbrockStandard) -> Vec<f64> {
        let s = f.b.len();
        let kids: Vec<Vec<f64>> = t.0.iter().map(|u| weights(u, f)).collect();
        let dot =
            |m: &Vec<Vec<f64>>, v: &[f64], i: usize| (0..s).map(|j| m[i][j] * v[j]).sum::<f64>();
        (0..s)
            .map(|i| {
                let mut w: f64 = kids.iter().map(|k| dot(&f.alpha, k, i)).product();
                if kids.len() == 1 {
                    w += dot(&f.gamma, &kids[0], i);
                }
                w
            })
            .collect()
    }

    /// The largest |Σ b_i c_i(t) − 1/γ(t)| over the trees of order n.
    fn defect(f: &RosenbrockStandard, b: &[f64], n: usize) -> f64 {
        trees_of_order(n)
            .iter()
            .map(|t| {
                let w: f64 = b.iter().zip(weights(t, f)).map(|(b, c)| b * c).sum();
                (w - 1.0 / t.gamma()).abs()
            })
            .fold(0.0, f64::max)
    }

    fn check(tab: &RosenbrockTableau, tol: f64) {
        let f = tab.standard_form();
        let s = f.b.len();
        for i in 0..s {
            let ai: f64 = f.alpha[i].iter().sum();
            let gi: f64 = f.gamma[i].iter().sum();
            assert!(
                (ai - tab.c[i]).abs() < tol,
                "{} c[{i}]: Σα = {ai}",
                tab.name
            );
            assert!(
                (gi - tab.d[i]).abs() < tol,
                "{} d[{i}]: Σγ = {gi}",
                tab.name
            );
            assert!((f.gamma[i][i] - tab.gamma).abs() < 1e-15, "{} γ", tab.name);
        }
        // Both solutions meet every condition through their order and miss the next.
        for (weights, order, which) in [
            (&f.b, tab.order, "solution"),
            (&f.bhat, tab.embedded_order, "embedded"),
        ] {
            let p = order as usize;
            for n in 1..=p {
                let d = defect(&f, weights, n);
                assert!(d < tol, "{} {which}: order-{n} defect {d:e}", tab.name);
            }
            let d = defect(&f, weights, p + 1);
            assert!(d > 1e-4, "{} {which} beats its order {p}: {d:e}", tab.name);
        }
    }

    #[test]
    fn rosenbrock_tableaux_satisfy_their_order_conditions() {
        // The coefficients are tabulated to 16 digits; every defect through each order
        // is below 1e-13 for both (measured 2026-12-17), and above 1e-4 one order up.
        check(&RODAS4_TABLEAU, 1e-12);
        check(&RODAS5P_TABLEAU, 1e-12);
    }

    #[test]
    fn order_condition_weights_reproduce_known_sums() {
        // For the tree [•] the weight is α_i + γ_i (Hairer & Wanner's β_i): the
        // condition Σ b_i β_i = 1/2 is theirs, Σ b_i β'_i = 1/2 − γ with β'_i = β_i − γ.
        let f = RODAS4_TABLEAU.standard_form();
        let t = Tree(vec![Tree(vec![])]);
        let w = weights(&t, &f);
        for i in 0..w.len() {
            assert!((w[i] - (RODAS4_TABLEAU.c[i] + RODAS4_TABLEAU.d[i])).abs() < 1e-12);
        }
    }
}
