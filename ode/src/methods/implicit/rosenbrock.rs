//! Rosenbrock (linearly implicit) methods: no Newton iteration, one Jacobian and one LU
//! per step, one linear solve per stage.
//!
//! In the transformed form (Hairer & Wanner II, (IV.7.25)) stage i solves
//!
//! ```text
//! (1/(hγ) I − J) k_i = f(t + c_i h, y + Σ_{j<i} a_ij k_j) + Σ_{j<i} (C_ij/h) k_j + d_i h ∂f/∂t
//! ```
//! and `y_new = y + Σ b_i k_i`, `err = Σ b̃_i k_i`.

use super::{Base, Cause, Predictive};
use crate::driver::{Attempt, Next};
use crate::{Real, SolveError, State, System};

/// A Rosenbrock method in transformed form, as data.
#[derive(Debug)]
pub struct RosenbrockTableau {
    /// Registry name.
    pub name: &'static str,
    /// Order.
    pub order: u32,
    /// Order of the embedded solution.
    pub embedded_order: u32,
    /// The diagonal γ.
    pub gamma: f64,
    /// Stage coefficients a_ij (row i has i entries).
    pub a: &'static [&'static [f64]],
    /// Coupling coefficients C_ij (row i has i entries).
    pub cm: &'static [&'static [f64]],
    /// Nodes.
    pub c: &'static [f64],
    /// Coefficients of h·∂f/∂t.
    pub d: &'static [f64],
    /// Weights of y_new.
    pub b: &'static [f64],
    /// Weights of the error estimate.
    pub btilde: &'static [f64],
    /// Dense output rows K_m = Σ_j H_mj k_j of
    /// `y(θ) = (1−θ)y0 + θ(y1 + (1−θ)(K_1 + θ(K_2 + θK_3)))`.
    pub dense: &'static [&'static [f64]],
    /// Where the coefficients come from.
    pub source: &'static str,
}

/// A Rosenbrock method in its standard form (Hairer & Wanner II, (IV.7.4)):
///
/// ```text
/// k_i = h f(y0 + Σ_{j<i} α_ij k_j) + h J Σ_{j≤i} γ_ij k_j,   y1 = y0 + Σ b_i k_i
/// ```
/// recovered from the transformed coefficients the engine steps with.
#[derive(Debug, Clone, PartialEq)]
pub struct RosenbrockStandard {
    /// α (strictly lower triangular).
    pub alpha: Vec<Vec<f64>>,
    /// Γ (lower triangular, γ on the diagonal).
    pub gamma: Vec<Vec<f64>>,
    /// Weights of y1.
    pub b: Vec<f64>,
    /// Weights of the embedded solution.
    pub bhat: Vec<f64>,
}

impl RosenbrockTableau {
    /// The standard form: with u = Γk the transformed stages, a = αΓ⁻¹,
    /// C = diag(1/γ) − Γ⁻¹ and m = bΓ⁻¹ (Hairer & Wanner II, (IV.7.25)); so Γ⁻¹ is
    /// diag(1/γ) − C, α = aΓ and b = mΓ.
    pub fn standard_form(&self) -> RosenbrockStandard {
        let s = self.b.len();
        // Γ⁻¹, lower triangular.
        let mut ginv = vec![vec![0.0; s]; s];
        for i in 0..s {
            ginv[i][i] = 1.0 / self.gamma;
            for (j, &c) in self.cm[i].iter().enumerate() {
                ginv[i][j] = -c;
            }
        }
        // Γ by forward substitution on Γ⁻¹·Γ = I, column by column.
        let mut g = vec![vec![0.0; s]; s];
        for col in 0..s {
            for i in col..s {
                let rhs = if i == col { 1.0 } else { 0.0 };
                let acc: f64 = (col..i).map(|k| ginv[i][k] * g[k][col]).sum();
                g[i][col] = (rhs - acc) / ginv[i][i];
            }
        }
        let times_gamma = |row: &[f64]| -> Vec<f64> {
            (0..s)
                .map(|j| (0..row.len()).map(|k| row[k] * g[k][j]).sum())
                .collect()
        };
        let alpha = self.a.iter().map(|r| times_gamma(r)).collect();
        let mhat: Vec<f64> = self.b.iter().zip(self.btilde).map(|(m, e)| m - e).collect();
        RosenbrockStandard {
            alpha,
            b: times_gamma(self.b),
            bhat: times_gamma(&mhat),
            gamma: g,
        }
    }
}

const R61: f64 = -7.502846399306121;
const R62: f64 = 2.561846144803919;
const R63: f64 = -11.627539656261098;
const R64: f64 = -0.18268767659942256;
const R65: f64 = 0.030198172008377946;

/// Rodas5P: 8 stages, order 5 with an order-4 estimate, stiffly accurate, with a
/// stiff-aware order-4 dense output.
pub static RODAS5P_TABLEAU: RosenbrockTableau = RosenbrockTableau {
    name: "rodas5p",
    order: 5,
    embedded_order: 4,
    gamma: 0.21193756319429014,
    a: &[
        &[],
        &[3.0],
        &[2.849394379747939, 0.45842242204463923],
        &[-6.954028509809101, 2.489845061869568, -10.358996098473584],
        &[2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641],
        &[R61, R62, R63, R64, R65],
        &[R61, R62, R63, R64, R65, 1.0],
        &[R61, R62, R63, R64, R65, 1.0, 1.0],
    ],
    cm: &[
        &[],
        &[-14.155112264123755],
        &[-17.97296035885952, -2.859693295451294],
        &[147.12150275711716, -1.41221402718213, 71.68940251302358],
        &[165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306],
        &[24.854864614690072, -3.0009227002832186, 47.4931110020768, 5.5814197821558125, -0.6610691825249471],
        &[
            30.91273214028599,
            -3.1208243349937974,
            77.79954646070892,
            34.28646028294783,
            -19.097331116725623,
            -28.087943162872662,
        ],
        &[
            37.80277123390563,
            -3.2571969029072276,
            112.26918849496327,
            66.9347231244047,
            -40.06618937091002,
            -54.66780262877968,
            -9.48861652309627,
        ],
    ],
    c: &[
        0.0,
        0.6358126895828704,
        0.4095798393397535,
        0.9769306725060716,
        0.4288403609558664,
        1.0,
        1.0,
        1.0,
    ],
    d: &[
        0.21193756319429014,
        -0.42387512638858027,
        -0.3384627126235924,
        1.8046452872882734,
        2.325825639765069,
        0.0,
        0.0,
        0.0,
    ],
    b: &[R61, R62, R63, R64, R65, 1.0, 1.0, 1.0],
    btilde: &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
    dense: &[
        &[
            25.948786856663858,
            -2.5579724845846235,
            10.433815404888879,
            -2.3679251022685204,
            0.524948541321073,
            1.1241088310450404,
            0.4272876194431874,
            -0.17202221070155493,
        ],
        &[
            -9.91568850695171,
            -0.9689944594115154,
            3.0438037242978453,
            -24.495224566215796,
            20.176138334709044,
            15.98066361424651,
            -6.789040303419874,
            -6.710236069923372,
        ],
        &[
            11.419903575922262,
            2.8879645146136994,
            72.92137995996029,
            80.12511834622643,
            -52.072871366152654,
            -59.78993625266729,
            -0.15582684282751913,
            4.883087185713722,
        ],
    ],
    source: "Steinebach, Construction of Rosenbrock-Wanner method Rodas5P and numerical benchmarks within the Julia Differential Equations package, BIT 63 (2023); coefficients in the transformed form as tabulated in OrdinaryDiffEq.jl",
};

const A51: f64 = 1.221224509226641;
const A52: f64 = 6.019134481288629;
const A53: f64 = 12.53708332932087;
const A54: f64 = -0.6878860361058950;

/// RODAS (Hairer & Wanner): 6 stages, order 4 with an order-3 estimate, stiffly
/// accurate, with its order-3 dense output. Its stability function stays positive far
/// out on the negative axis (R(−10⁸) = 8.8e-8, where Rodas5P's is −1.25e-7): very
/// stiff components decay without changing sign.
pub static RODAS4_TABLEAU: RosenbrockTableau = RosenbrockTableau {
    name: "rodas4",
    order: 4,
    embedded_order: 3,
    gamma: 0.25,
    a: &[
        &[],
        &[1.544],
        &[0.9466785280815826, 0.2557011698983284],
        &[3.314825187068521, 2.896124015972201, 0.9986419139977817],
        &[A51, A52, A53, A54],
        &[A51, A52, A53, A54, 1.0],
    ],
    cm: &[
        &[],
        &[-5.6688],
        &[-2.430093356833875, -0.2063599157091915],
        &[-0.1073529058151375, -9.594562251023355, -20.47028614809616],
        &[7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160],
        &[
            8.083246795921522,
            -7.981132988064893,
            -31.52159432874371,
            16.31930543123136,
            -6.058818238834054,
        ],
    ],
    c: &[0.0, 0.386, 0.21, 0.63, 1.0, 1.0],
    d: &[0.25, -0.1043, 0.1035, -0.3620000000000023e-01, 0.0, 0.0],
    b: &[A51, A52, A53, A54, 1.0, 1.0],
    btilde: &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
    dense: &[
        &[
            10.12623508344586,
            -7.487995877610167,
            -34.80091861555747,
            -7.992771707568823,
            1.025137723295662,
            0.0,
        ],
        &[
            -0.6762803392801253,
            6.087714651680015,
            16.43084320892478,
            24.76722511418386,
            -6.594389125716872,
            0.0,
        ],
        &[0.0; 6],
    ],
    source: "Hairer & Wanner, Solving ODEs II, §IV.7 (Table 7.5) and their code rodas.f (METH = 1): coefficients of RODAS in the transformed form, with its dense output",
};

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
    rhs: Vec<T>,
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
            rhs: vec![T::zero(); base.n],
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
        for i in 0..s {
            // u = y + Σ a_ij k_j, then f(u) (stage 0 reuses f(t, y)).
            let fu: &S = if i == 0 {
                &base.fy
            } else {
                let u = self.u.as_mut_slice();
                u.copy_from_slice(base.y.as_slice());
                for j in 0..i {
                    let w = self.a[i][j];
                    if w != T::zero() {
                        for (x, &kj) in u.iter_mut().zip(self.k[j].as_slice()) {
                            *x = *x + w * kj;
                        }
                    }
                }
                sys.rhs(base.clock.t + self.c[i] * h, &self.u, &mut self.fu);
                base.clock.stats.rhs_evals += 1;
                &self.fu
            };
            let di = self.d[i] * h;
            let (r, fu, ft) = (&mut self.rhs, fu.as_slice(), self.sh.ft.as_slice());
            for m in 0..r.len() {
                r[m] = fu[m] + di * ft[m];
            }
            for j in 0..i {
                let w = self.cm[i][j] / h;
                if w != T::zero() {
                    for (x, &kj) in r.iter_mut().zip(self.k[j].as_slice()) {
                        *x = *x + w * kj;
                    }
                }
            }
            base.solve(&mut self.rhs);
            if self.rhs.iter().any(|v| !v.is_finite()) {
                return Err(Cause::NonFiniteStage);
            }
            self.k[i].as_mut_slice().copy_from_slice(&self.rhs);
        }
        let yn = self.sh.ynew.as_mut_slice();
        yn.copy_from_slice(base.y.as_slice());
        self.sh.err.iter_mut().for_each(|e| *e = T::zero());
        for j in 0..s {
            let (wb, we) = (self.b[j], self.bt[j]);
            let kj = self.k[j].as_slice();
            for m in 0..yn.len() {
                yn[m] = yn[m] + wb * kj[m];
                self.sh.err[m] = self.sh.err[m] + we * kj[m];
            }
        }
        Ok(())
    }

    pub(crate) fn accept<F: System<T, S>>(
        &mut self, base: &mut Base<T, S>, sys: &mut F, h: T, last: bool,
    ) -> Result<(), SolveError> {
        for (m, row) in self.hd.iter().enumerate() {
            let kd = &mut self.kd[m];
            kd.iter_mut().for_each(|v| *v = T::zero());
            for (j, &w) in row.iter().enumerate() {
                for (x, &kj) in kd.iter_mut().zip(self.k[j].as_slice()) {
                    *x = *x + w * kj;
                }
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
