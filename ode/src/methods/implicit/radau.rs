//! Radau IIA of order 5 (3 stages), after Hairer & Wanner's RADAU5.
//!
//! The 3n×3n stage system is decoupled by the eigen-decomposition of A⁻¹ (one real
//! eigenvalue γ, one complex pair α ± iβ): each simplified Newton iteration solves one
//! real n×n system with `γ/h·I − J` and one complex n×n system with
//! `(α + iβ)/h·I − J`. The error estimate is filtered through `(γ/h·I − J)⁻¹`; the dense
//! output is the collocation polynomial.

use super::{Base, Cause};
use crate::driver::{Attempt, Next};
use crate::linalg::{ComplexRhs, Lu};
use crate::{Real, SolveError, State, System};
use faer::c64;

const SQ6: f64 = 2.449_489_742_783_178;
const C1: f64 = (4.0 - SQ6) / 10.0;
const C2: f64 = (4.0 + SQ6) / 10.0;
const C1M1: f64 = C1 - 1.0;
const C2M1: f64 = C2 - 1.0;
const C1MC2: f64 = C1 - C2;
const DD1: f64 = -(13.0 + 7.0 * SQ6) / 3.0;
const DD2: f64 = (-13.0 + 7.0 * SQ6) / 3.0;
const DD3: f64 = -1.0 / 3.0;
// T and T⁻¹ (T32 = 1, T33 = 0) from radau5.f.
const T11: f64 = 9.123_239_487_089_294e-2;
const T12: f64 = -0.141_255_295_020_954_2;
const T13: f64 = -3.002_919_410_514_742_4e-2;
const T21: f64 = 0.241_717_932_707_107;
const T22: f64 = 0.204_129_352_293_8;
const T23: f64 = 0.382_942_112_757_261_9;
const T31: f64 = 0.966_048_182_615_092_9;
const TI11: f64 = 4.325_579_890_063_155;
const TI12: f64 = 0.339_199_251_815_809_87;
const TI13: f64 = 0.541_770_539_935_874_9;
const TI21: f64 = -4.178_718_591_551_905;
const TI22: f64 = -0.327_682_820_761_062_4;
const TI23: f64 = 0.476_623_554_500_550_45;
const TI31: f64 = -0.502_872_634_945_786_9;
const TI32: f64 = 2.571_926_949_855_605;
const TI33: f64 = -0.596_039_204_828_224_9;
const NIT: usize = 7;
/// Jacobian reuse threshold on the Newton contraction (RADAU5's THET).
const THET: f64 = 0.001;

/// Eigenvalues of A⁻¹: γ (real), α ± iβ.
fn eigen() -> (f64, f64, f64) {
    let c81 = 81f64.cbrt();
    let c9 = 9f64.cbrt();
    let u1 = (6.0 + c81 - c9) / 30.0;
    let al = (12.0 - c81 + c9) / 60.0;
    let be = (c81 + c9) * 3f64.sqrt() / 60.0;
    let cno = al * al + be * be;
    (1.0 / u1, al / cno, be / cno)
}

/// The Radau IIA (order 5) coefficient matrix, in closed form.
pub fn radau_iia5_matrix() -> Vec<Vec<f64>> {
    let s = SQ6;
    vec![
        vec![
            (88.0 - 7.0 * s) / 360.0,
            (296.0 - 169.0 * s) / 1800.0,
            (-2.0 + 3.0 * s) / 225.0,
        ],
        vec![
            (296.0 + 169.0 * s) / 1800.0,
            (88.0 + 7.0 * s) / 360.0,
            (-2.0 - 3.0 * s) / 225.0,
        ],
        vec![(16.0 - s) / 36.0, (16.0 + s) / 36.0, 1.0 / 9.0],
    ]
}

pub(crate) struct Radau<T: Real, S: State<T>> {
    z: [Vec<T>; 3],
    f: [Vec<T>; 3],
    cont: [Vec<T>; 3],
    /// M·f of the transformed iterates (only with a mass matrix).
    mf: [Vec<T>; 3],
    u: S,
    /// f at the three collocation points of the current Newton iterate.
    fu: [S; 3],
    ynew: S,
    e: Vec<T>,
    cbuf: Vec<c64>,
    lu2: Lu<c64>,
    lu2_key: (f64, usize),
    gamma: f64,
    alpha: f64,
    beta: f64,
    fnewt: T,
    faccon: T,
    theta: T,
    hold: T,
    first: bool,
    need_jac: bool,
    /// Newton iterations of the last attempt (the step controller reads them).
    newt: usize,
    hacc: T,
    erracc: T,
    accepted: usize,
    pub(crate) last_err: T,
}

impl<T: Real, S: State<T>> Radau<T, S> {
    pub(crate) fn new(base: &mut Base<T, S>) -> Self {
        // RADAU5's tolerance transformation: the order-3 estimate is asked for
        // rtol' = 0.1·rtol^(2/3) so that the order-5 solution's error tracks rtol.
        let r = base.rtol;
        let r2 = T::lit(0.1) * r.powf(T::lit(2.0 / 3.0));
        for a in base.atol.iter_mut() {
            *a = r2 * (*a / r);
        }
        base.rtol = r2;
        let n = base.n;
        let v = vec![T::zero(); n];
        let (gamma, alpha, beta) = eigen();
        let lu2 = Lu::sharing(
            &base.lu,
            &base.jac,
            crate::linalg::mass_entries(base.mass.as_ref()),
        )
        .expect("same pattern as the real factorisation");
        Self {
            z: [v.clone(), v.clone(), v.clone()],
            f: [v.clone(), v.clone(), v.clone()],
            cont: [v.clone(), v.clone(), v.clone()],
            mf: if base.mass.is_some() {
                [v.clone(), v.clone(), v.clone()]
            } else {
                Default::default()
            },
            e: v,
            u: base.y.zeros_like(),
            fu: [
                base.y.zeros_like(),
                base.y.zeros_like(),
                base.y.zeros_like(),
            ],
            ynew: base.y.zeros_like(),
            cbuf: vec![c64::new(0.0, 0.0); n],
            lu2,
            lu2_key: (f64::NAN, usize::MAX),
            gamma,
            alpha,
            beta,
            fnewt: (T::lit(10.0) * T::epsilon() / r2).max(T::lit(0.03).min(r2.sqrt())),
            faccon: T::one(),
            theta: T::one(),
            hold: T::zero(),
            first: true,
            need_jac: true,
            newt: 0,
            hacc: T::zero(),
            erracc: T::one(),
            accepted: 0,
            last_err: T::zero(),
        }
    }

    pub(crate) fn restart(&mut self) {
        self.first = true;
        self.need_jac = true;
    }

    fn factor(&mut self, base: &mut Base<T, S>, h: T) -> bool {
        let hf = h.as_f64();
        if !base.factor(self.gamma / hf) {
            return false;
        }
        let key = (hf, base.clock.stats.jac_evals);
        if key != self.lu2_key {
            self.lu2.adopt(&base.lu);
            if !self
                .lu2
                .factor(c64::new(self.alpha / hf, self.beta / hf), &base.jac)
            {
                self.lu2_key = (f64::NAN, usize::MAX);
                base.cause = Some(Cause::Singular);
                return false;
            }
            self.lu2_key = key;
        }
        true
    }

    fn solve_complex(&mut self, re: &mut [T], im: &mut [T]) {
        self.lu2.solve_rhs(&mut ComplexRhs(re, im), &mut self.cbuf);
    }

    /// The simplified Newton iteration. Ok(iterations) or Err(step factor, cause).
    fn newton<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, h: T,
    ) -> Result<usize, (T, Cause)> {
        let n = base.n;
        let l = T::lit;
        // Starting values: zero, or the last collocation polynomial extrapolated.
        if self.first || self.hold == T::zero() {
            for k in 0..3 {
                self.z[k].iter_mut().for_each(|v| *v = T::zero());
                self.f[k].iter_mut().for_each(|v| *v = T::zero());
            }
        } else {
            let c3q = h / self.hold;
            let (c1q, c2q) = (l(C1) * c3q, l(C2) * c3q);
            for i in 0..n {
                let (a1, a2, a3) = (self.cont[0][i], self.cont[1][i], self.cont[2][i]);
                let ex = |q: T| q * (a1 + (q - l(C2M1)) * (a2 + (q - l(C1M1)) * a3));
                let (z1, z2, z3) = (ex(c1q), ex(c2q), ex(c3q));
                self.z[0][i] = z1;
                self.z[1][i] = z2;
                self.z[2][i] = z3;
                self.f[0][i] = l(TI11) * z1 + l(TI12) * z2 + l(TI13) * z3;
                self.f[1][i] = l(TI21) * z1 + l(TI22) * z2 + l(TI23) * z3;
                self.f[2][i] = l(TI31) * z1 + l(TI32) * z2 + l(TI33) * z3;
            }
        }
        self.faccon = self.faccon.max(T::epsilon()).powf(l(0.8));
        self.theta = l(THET);
        let (fac1, alphn, betan) = (l(self.gamma) / h, l(self.alpha) / h, l(self.beta) / h);
        let cs = [l(C1), l(C2), T::one()];
        let mut dynold = T::one();
        let mut thqold = T::one();
        let mut newt = 0;
        loop {
            if newt >= NIT {
                return Err((l(0.5), Cause::Diverged));
            }
            for k in 0..3 {
                for (u, (&y, &z)) in self
                    .u
                    .as_mut_slice()
                    .iter_mut()
                    .zip(base.y.as_slice().iter().zip(&self.z[k]))
                {
                    *u = y + z;
                }
                sys.rhs(base.clock.t + cs[k] * h, &self.u, &mut self.fu[k]);
                if self.fu[k].first_non_finite().is_some() {
                    base.clock.stats.rhs_evals += k + 1;
                    return Err((l(0.5), Cause::NonFiniteStage));
                }
            }
            base.clock.stats.rhs_evals += 3;
            base.clock.stats.newton_iters += 1;
            // With a mass matrix the iterates enter the residual as M·F (radau5.f's
            // full-mass branch of SLVRAD).
            if base.mass.is_some() {
                for k in 0..3 {
                    base.mass_mul(&self.f[k], &mut self.mf[k]);
                }
            }
            let mf = if base.mass.is_some() {
                &self.mf
            } else {
                &self.f
            };
            let fu = [
                self.fu[0].as_slice(),
                self.fu[1].as_slice(),
                self.fu[2].as_slice(),
            ];
            for i in 0..n {
                let (a1, a2, a3) = (fu[0][i], fu[1][i], fu[2][i]);
                let (s1, s2, s3) = (
                    l(TI11) * a1 + l(TI12) * a2 + l(TI13) * a3,
                    l(TI21) * a1 + l(TI22) * a2 + l(TI23) * a3,
                    l(TI31) * a1 + l(TI32) * a2 + l(TI33) * a3,
                );
                let (f1, f2, f3) = (mf[0][i], mf[1][i], mf[2][i]);
                self.z[0][i] = s1 - f1 * fac1;
                self.z[1][i] = s2 - f2 * alphn + f3 * betan;
                self.z[2][i] = s3 - f3 * alphn - f2 * betan;
            }
            let mut z0 = std::mem::take(&mut self.z[0]);
            base.solve(&mut z0);
            self.z[0] = z0;
            let (mut z1, mut z2) = (
                std::mem::take(&mut self.z[1]),
                std::mem::take(&mut self.z[2]),
            );
            self.solve_complex(&mut z1, &mut z2);
            self.z[1] = z1;
            self.z[2] = z2;
            newt += 1;
            let mut dyno = T::zero();
            for i in 0..n {
                let w = (base.atol[i] + base.rtol * base.y.as_slice()[i].abs()).recip();
                dyno = dyno
                    + (self.z[0][i] * w).powi(2)
                    + (self.z[1][i] * w).powi(2)
                    + (self.z[2][i] * w).powi(2);
            }
            let dyno = (dyno / l(3.0 * n as f64)).sqrt();
            if !dyno.is_finite() {
                return Err((l(0.5), Cause::NonFiniteStage));
            }
            if newt > 1 && newt < NIT {
                let thq = dyno / dynold;
                self.theta = if newt == 2 {
                    thq
                } else {
                    (thq * thqold).sqrt()
                };
                thqold = thq;
                if self.theta < l(0.99) {
                    self.faccon = self.theta / (T::one() - self.theta);
                    let dyth =
                        self.faccon * dyno * self.theta.powi((NIT - 1 - newt) as i32) / self.fnewt;
                    if dyth >= T::one() {
                        let qnewt = dyth.min(l(20.0)).max(l(1e-4));
                        let hhfac = l(0.8)
                            * qnewt.powf(-T::one() / l(4.0 + NIT as f64 - 1.0 - newt as f64));
                        return Err((hhfac, Cause::Diverged));
                    }
                } else {
                    return Err((l(0.5), Cause::Diverged));
                }
            }
            dynold = dyno.max(T::epsilon());
            for i in 0..n {
                let f1 = self.f[0][i] + self.z[0][i];
                let f2 = self.f[1][i] + self.z[1][i];
                let f3 = self.f[2][i] + self.z[2][i];
                self.f[0][i] = f1;
                self.f[1][i] = f2;
                self.f[2][i] = f3;
                self.z[0][i] = l(T11) * f1 + l(T12) * f2 + l(T13) * f3;
                self.z[1][i] = l(T21) * f1 + l(T22) * f2 + l(T23) * f3;
                self.z[2][i] = l(T31) * f1 + f2;
            }
            if self.faccon * dyno <= self.fnewt {
                return Ok(newt);
            }
        }
    }

    /// Hairer's filtered error estimate (ESTRAD).
    fn error<F: System<T, S>>(&mut self, base: &mut Base<T, S>, sys: &mut F, h: T) -> T {
        let n = base.n;
        let (h1, h2, h3) = (T::lit(DD1) / h, T::lit(DD2) / h, T::lit(DD3) / h);
        // f[1] is free now: it holds the h-scaled combination (times M).
        for i in 0..n {
            self.f[1][i] = h1 * self.z[0][i] + h2 * self.z[1][i] + h3 * self.z[2][i];
        }
        if base.mass.is_some() {
            self.e.copy_from_slice(&self.f[1]);
            base.mass_mul(&self.e, &mut self.f[1]);
        }
        for i in 0..n {
            self.e[i] = self.f[1][i] + base.fy.as_slice()[i];
        }
        base.solve(&mut self.e);
        let y = base.y.as_slice();
        let mut err = base.norm(&self.e, y, y).max(T::lit(1e-10));
        if err >= T::one() && (self.first || base.clock.last_rejected) {
            for (u, (&yi, &ei)) in self.u.as_mut_slice().iter_mut().zip(y.iter().zip(&self.e)) {
                *u = yi + ei;
            }
            sys.rhs(base.clock.t, &self.u, &mut self.fu[0]);
            base.clock.stats.rhs_evals += 1;
            for i in 0..n {
                self.e[i] = self.fu[0].as_slice()[i] + self.f[1][i];
            }
            base.solve(&mut self.e);
            err = base
                .norm(&self.e, base.y.as_slice(), base.y.as_slice())
                .max(T::lit(1e-10));
        }
        if err.is_finite() {
            err
        } else {
            T::infinity()
        }
    }

    pub(crate) fn attempt<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, h: T,
    ) -> Attempt<T> {
        let half = Attempt::Failed {
            shrink: T::lit(0.5),
        };
        if self.need_jac || !base.jac_valid {
            if !base.eval_jac_current(sys) {
                return half;
            }
            self.need_jac = false;
        }
        if !self.factor(base, h) {
            return half;
        }
        self.newt = match self.newton(base, sys, h) {
            Ok(k) => k,
            Err((shrink, cause)) => {
                base.clock.stats.newton_failures += 1;
                base.cause = Some(cause);
                if !base.jac_current {
                    self.need_jac = true;
                }
                return Attempt::Failed { shrink };
            }
        };
        let err = if base.clock.adaptive {
            self.error(base, sys, h)
        } else {
            T::zero()
        };
        self.last_err = err;
        Attempt::Done(err)
    }

    /// RADAU5's step quotient h/h_new from the error and the Newton iterations.
    fn quot(&self, base: &Base<T, S>, err: T) -> T {
        let (l, o) = (T::lit, &base.opts);
        let cfac = o.control.safety * l(1.0 + 2.0 * NIT as f64);
        let fac = o.control.safety.min(cfac / l((self.newt + 2 * NIT) as f64));
        let (facl, facr) = (o.control.fac_min.recip(), o.control.fac_max.recip());
        facr.max(facl.min(err.sqrt().sqrt() / fac))
    }

    pub(crate) fn accept<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, h: T, last: bool,
    ) -> Result<(), SolveError> {
        let l = T::lit;
        self.first = false;
        self.hold = h;
        // New point and the collocation polynomial for dense output.
        for i in 0..base.n {
            let (z1, z2, z3) = (self.z[0][i], self.z[1][i], self.z[2][i]);
            self.ynew.as_mut_slice()[i] = base.y.as_slice()[i] + z3;
            let c1 = (z2 - z3) / l(C2M1);
            let ak = (z1 - z2) / l(C1MC2);
            let acont3 = (ak - z1 / l(C1)) / l(C2);
            let c2 = (ak - c1) / l(C1M1);
            self.cont[0][i] = c1;
            self.cont[1][i] = c2;
            self.cont[2][i] = c2 - acont3;
        }
        base.advance(h, last, &mut self.ynew);
        base.eval_fy(sys)
    }

    /// Gustafsson's predictive controller over RADAU5's quotient; h, the Jacobian and
    /// both factorisations are kept when the change is small and Newton was fast.
    pub(crate) fn propose(&mut self, base: &Base<T, S>, h: T, err: T) -> Next<T> {
        let l = T::lit;
        let o = &base.opts;
        let (facl, facr) = (o.control.fac_min.recip(), o.control.fac_max.recip());
        let mut quot = self.quot(base, err);
        if self.accepted > 0 {
            let g = (self.hacc / h) * (err * err / self.erracc).sqrt().sqrt() / o.control.safety;
            quot = quot.max(facr.max(facl.min(g)));
        }
        self.accepted += 1;
        self.hacc = h;
        self.erracc = err.max(l(1e-2));
        let hnew = base.clock.capped(h / quot, h);
        let qt = hnew / h;
        let keep = self.theta <= l(THET) && qt >= T::one() && qt <= l(1.2);
        self.need_jac = self.theta > l(THET);
        if keep {
            Next::Hold
        } else {
            Next::Propose(hnew)
        }
    }

    pub(crate) fn reject(&mut self, base: &Base<T, S>, h: T, err: T) -> T {
        if !base.jac_current {
            self.need_jac = true;
        }
        if self.first {
            h * T::lit(0.1)
        } else {
            h / self.quot(base, err)
        }
    }

    pub(crate) fn dense(&mut self, base: &Base<T, S>, t: T, out: &mut S) {
        let s = (t - base.clock.t) / self.hold;
        let l = T::lit;
        let y = base.y.as_slice();
        for (i, o) in out.as_mut_slice().iter_mut().enumerate() {
            *o = y[i]
                + s * (self.cont[0][i]
                    + (s - l(C2M1)) * (self.cont[1][i] + (s - l(C1M1)) * self.cont[2][i]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tableau::{achieved_order, order_defect};

    #[test]
    fn radau_iia5_is_order_five_and_matches_the_transformation() {
        let a = radau_iia5_matrix();
        let b = a[2].clone();
        assert_eq!(achieved_order(&a, &b, 6, 1e-14), 5);
        assert!(order_defect(&a, &b, 6) > 1e-6);
        // T⁻¹ A⁻¹ T = [[γ,0,0],[0,α,−β],[0,β,α]]: check A·T·diag-block = T, i.e.
        // the columns of T are the (generalised) eigenvectors of A⁻¹.
        let t = [[T11, T12, T13], [T21, T22, T23], [T31, 1.0, 0.0]];
        let (g, al, be) = eigen();
        let lam = [[g, 0.0, 0.0], [0.0, al, -be], [0.0, be, al]];
        // A⁻¹ T = T Λ  ⇔  T = A T Λ.
        for i in 0..3 {
            for j in 0..3 {
                let mut v = 0.0;
                for k in 0..3 {
                    let tl: f64 = (0..3).map(|m| t[k][m] * lam[m][j]).sum();
                    v += a[i][k] * tl;
                }
                assert!((v - t[i][j]).abs() < 1e-14, "({i},{j}): {v} vs {}", t[i][j]);
            }
        }
    }
}
