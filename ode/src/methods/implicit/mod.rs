//! Implicit and stiff methods: SDIRK/ESDIRK (backward Euler, trapezoid, implicit
//! midpoint, TR-BDF2, Kværnø 4), Radau IIA of order 5, variable-order BDF/NDF, and
//! Rosenbrock methods (Rosenbrock 2(3), Rodas5P).
//!
//! They share one core (`Base`): the Jacobian (analytic, finite differences, or
//! coloured sparse finite differences), the factorised iteration matrix `c·I − J`
//! (faer, dense or sparse, see [`crate::LinearSolver`]), the error norm, and the step-size
//! bookkeeping. Each family keeps its own stage equations, error estimate and dense
//! output in its own file, as tableau data where the method is a Runge–Kutta method.

mod bdf;
mod dirk;
mod radau;
mod rosenbrock;

pub use dirk::{
    DirkTableau, BACKWARD_EULER_TABLEAU, IMPLICIT_MIDPOINT_TABLEAU, KVAERNO4_TABLEAU,
    SDIRK4_TABLEAU, TRAPEZOID_TABLEAU, TR_BDF2_TABLEAU,
};
pub use radau::radau_iia5_matrix;
pub use rosenbrock::{RosenbrockStandard, RosenbrockTableau, RODAS4_TABLEAU, RODAS5P_TABLEAU};

use crate::control::Options;
use crate::driver::{Attempt, Clock, Engine, Next};
use crate::linalg::{JacStore, LinearSolver, Lu};
use crate::{Real, SecondOrder, SolveError, State, Stats, System};

/// What an implicit scheme is, for the registry and `tangent methods`.
#[derive(Debug)]
pub struct ImplicitScheme {
    /// Registry name.
    pub name: &'static str,
    /// Family shown by `tangent methods`.
    pub family: &'static str,
    /// Order of the propagated solution.
    pub order: u32,
    /// Order of the error estimator.
    pub embedded_order: Option<u32>,
    /// Stages (implicit stage equations or linear solves per step).
    pub stages: usize,
    /// Order of the dense output.
    pub dense_order: u32,
    /// A-stable (BDF3–5: A(α)-stable only, see `alpha_degrees`).
    pub a_stable: bool,
    /// L-stable.
    pub l_stable: bool,
    /// Where the method and its coefficients come from.
    pub source: &'static str,
    pub(crate) kind: Kind,
}

#[derive(Debug, Clone, Copy)]
pub(crate) enum Kind {
    Dirk(&'static DirkTableau),
    Radau5,
    /// `ndf`: use the NDF κ of Shampine & Reichelt (ode15s) instead of plain BDF.
    Bdf {
        ndf: bool,
    },
    Rosenbrock23,
    Rosenbrock(&'static RosenbrockTableau),
}

impl ImplicitScheme {
    /// The Runge–Kutta matrix A and weights b, for the stability analysis (None for BDF
    /// and Rosenbrock, which are not Runge–Kutta methods in this sense).
    pub fn runge_kutta(&self) -> Option<(Vec<Vec<f64>>, Vec<f64>)> {
        match self.kind {
            Kind::Dirk(t) => Some((t.a_matrix(), t.b.to_vec())),
            Kind::Radau5 => {
                let a = radau_iia5_matrix();
                let b = a[2].clone();
                Some((a, b))
            }
            _ => None,
        }
    }

    /// Whether the scheme adapts its step.
    pub fn adaptive(&self) -> bool {
        match self.kind {
            Kind::Dirk(t) => t.btilde.is_some(),
            _ => true,
        }
    }

    /// The BDF variant's maximal order, if this is BDF/NDF.
    pub fn is_multistep(&self) -> bool {
        matches!(self.kind, Kind::Bdf { .. })
    }
}

/// Backward Euler (ESDIRK form with its first-order error estimate).
pub static BACKWARD_EULER: ImplicitScheme = dirk_scheme(&BACKWARD_EULER_TABLEAU, true, true);
/// Trapezoidal rule (Crank–Nicolson).
pub static TRAPEZOID: ImplicitScheme = dirk_scheme(&TRAPEZOID_TABLEAU, true, false);
/// Implicit midpoint rule (symplectic with a fixed step; adaptive against explicit Euler).
pub static IMPLICIT_MIDPOINT: ImplicitScheme = dirk_scheme(&IMPLICIT_MIDPOINT_TABLEAU, true, false);
/// TR-BDF2 (Hosea & Shampine).
pub static TR_BDF2: ImplicitScheme = dirk_scheme(&TR_BDF2_TABLEAU, true, true);
/// Kværnø's ESDIRK 4(3) (A-stable only).
pub static KVAERNO4: ImplicitScheme = dirk_scheme(&KVAERNO4_TABLEAU, true, false);
/// Hairer & Wanner's SDIRK4 (L-stable).
pub static SDIRK4: ImplicitScheme = dirk_scheme(&SDIRK4_TABLEAU, true, true);

const fn dirk_scheme(t: &'static DirkTableau, a: bool, l: bool) -> ImplicitScheme {
    ImplicitScheme {
        name: t.name,
        family: "diagonally implicit Runge-Kutta (SDIRK/ESDIRK)",
        order: t.order,
        embedded_order: t.embedded_order,
        stages: t.b.len(),
        dense_order: t.dense_order,
        a_stable: a,
        l_stable: l,
        source: t.source,
        kind: Kind::Dirk(t),
    }
}

/// Radau IIA, 3 stages, order 5 (Hairer & Wanner's RADAU5).
pub static RADAU5: ImplicitScheme = ImplicitScheme {
    name: "radau5",
    family: "fully implicit Runge-Kutta (Radau IIA collocation)",
    order: 5,
    embedded_order: Some(3),
    stages: 3,
    dense_order: 3,
    a_stable: true,
    l_stable: true,
    source: "Hairer & Wanner, Solving ODEs II, §IV.8 and their RADAU5 code (1996): Radau IIA c = (4∓√6)/10, 1; transformation T, T⁻¹ and eigenvalues of A⁻¹ as in radau5.f",
    kind: Kind::Radau5,
};

/// Variable-order (1–5), quasi-constant-step BDF.
pub static BDF: ImplicitScheme = ImplicitScheme {
    name: "bdf",
    family: "backward differentiation formulas (multistep, orders 1-5)",
    order: 5,
    embedded_order: None,
    stages: 1,
    dense_order: 5,
    a_stable: false,
    l_stable: false,
    source: "Shampine & Reichelt, The MATLAB ODE Suite, SIAM J. Sci. Comput. 18 (1997): quasi-constant step size BDF in backward-difference form with κ = 0 (as SciPy's BDF)",
    kind: Kind::Bdf { ndf: false },
};

/// Variable-order (1–5) numerical differentiation formulas (ode15s).
pub static NDF: ImplicitScheme = ImplicitScheme {
    name: "ndf",
    family: "numerical differentiation formulas (multistep, orders 1-5)",
    order: 5,
    embedded_order: None,
    stages: 1,
    dense_order: 5,
    a_stable: false,
    l_stable: false,
    source: "Shampine & Reichelt, The MATLAB ODE Suite, SIAM J. Sci. Comput. 18 (1997): NDF with κ = (−0.1850, −1/9, −0.0823, −0.0415, 0)",
    kind: Kind::Bdf { ndf: true },
};

/// Shampine & Reichelt's Rosenbrock 2(3) (MATLAB's ode23s).
pub static ROSENBROCK23: ImplicitScheme = ImplicitScheme {
    name: "rosenbrock23",
    family: "Rosenbrock (linearly implicit)",
    order: 2,
    embedded_order: Some(3),
    stages: 3,
    dense_order: 2,
    a_stable: true,
    l_stable: true,
    source: "Shampine & Reichelt, The MATLAB ODE Suite, SIAM J. Sci. Comput. 18 (1997), §3: d = 1/(2+√2), e32 = 6+√2",
    kind: Kind::Rosenbrock23,
};

/// Rodas5P (Steinebach 2023).
pub static RODAS5P: ImplicitScheme = ImplicitScheme {
    name: "rodas5p",
    family: "Rosenbrock (linearly implicit, stiffly accurate)",
    order: 5,
    embedded_order: Some(4),
    stages: 8,
    dense_order: 4,
    a_stable: true,
    l_stable: true,
    source: RODAS5P_TABLEAU.source,
    kind: Kind::Rosenbrock(&RODAS5P_TABLEAU),
};

/// RODAS (Hairer & Wanner), order 4(3).
pub static RODAS4: ImplicitScheme = ImplicitScheme {
    name: "rodas4",
    family: "Rosenbrock (linearly implicit, stiffly accurate)",
    order: 4,
    embedded_order: Some(3),
    stages: 6,
    dense_order: 3,
    a_stable: true,
    l_stable: true,
    source: RODAS4_TABLEAU.source,
    kind: Kind::Rosenbrock(&RODAS4_TABLEAU),
};

/// Every implicit scheme, in listing order.
pub static ALL: [&ImplicitScheme; 12] = [
    &BACKWARD_EULER,
    &TRAPEZOID,
    &IMPLICIT_MIDPOINT,
    &TR_BDF2,
    &SDIRK4,
    &KVAERNO4,
    &RADAU5,
    &BDF,
    &NDF,
    &ROSENBROCK23,
    &RODAS4,
    &RODAS5P,
];

/// Why an implicit step attempt failed (kept to name the cause if the step underflows).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Cause {
    Singular,
    Diverged,
    NonFiniteJacobian(usize, usize),
    NonFiniteStage,
}

impl Cause {
    fn text(self) -> &'static str {
        match self {
            Cause::Singular => "the iteration matrix is singular",
            Cause::Diverged => "the Newton iteration does not converge",
            Cause::NonFiniteJacobian(..) => "the Jacobian is not finite",
            Cause::NonFiniteStage => "a stage value or derivative is not finite",
        }
    }
}

/// What every implicit method shares: the point, the Jacobian, the factorisation, the
/// tolerances and the counters.
pub(crate) struct Base<T: Real, S: State<T>> {
    pub(crate) n: usize,
    /// Time, step sizes, end point, counters: what the driver owns.
    pub(crate) clock: Clock<T>,
    pub(crate) y: S,
    pub(crate) yprev: S,
    /// f(t, y).
    pub(crate) fy: S,
    pub(crate) opts: Options<T>,
    pub(crate) atol: Vec<T>,
    pub(crate) rtol: T,
    pub(crate) jac: JacStore,
    /// The Jacobian was evaluated at the current accepted point.
    pub(crate) jac_current: bool,
    /// A Jacobian has been evaluated at all.
    pub(crate) jac_valid: bool,
    pub(crate) lu: Lu<f64>,
    /// The shift the LU currently holds (NaN: none).
    pub(crate) lu_shift: f64,
    colours: Option<(Vec<usize>, usize)>,
    fd_y: S,
    fd_f: S,
    pub(crate) autonomous: bool,
    /// Whether to ask the system for its Jacobian (until it says it has none).
    analytic: Analytic,
    jac_t: Vec<T>,
    pub(crate) xbuf: Vec<f64>,
    pub(crate) cause: Option<Cause>,
}

impl<T: Real, S: State<T>> Base<T, S> {
    pub(crate) fn new<F: System<T, S>>(
        name: &'static str,
        order: u32,
        adaptive_capable: bool,
        sys: &mut F,
        t0: T,
        y0: S,
        t1: T,
        opts: &Options<T>,
    ) -> Result<Self, SolveError> {
        let n = y0.dim();
        let atol = crate::control::validate_start(t0, &y0, t1, opts)?;
        let mut clock = Clock::new(t0, t1, opts);
        if clock.adaptive && !adaptive_capable {
            return Err(SolveError::Unsupported {
                method: name,
                reason: "has no error estimate, so it needs a fixed step (set h)",
            });
        }
        let pattern = sys.sparsity();
        if let Some(p) = &pattern {
            if p.n() != n {
                return Err(SolveError::DimensionMismatch {
                    what: "Jacobian sparsity pattern",
                    expected: n,
                    found: p.n(),
                });
            }
        }
        let sparse = match opts.linear {
            LinearSolver::Dense => false,
            LinearSolver::Sparse => true,
            LinearSolver::Auto => pattern.is_some() && n >= 200,
        };
        let mut fy = y0.zeros_like();
        sys.rhs(t0, &y0, &mut fy);
        clock.stats.rhs_evals += 1;
        if let Some(i) = fy.first_non_finite() {
            return Err(SolveError::NonFiniteDerivative {
                t: t0.as_f64(),
                index: i,
            });
        }
        // An analytic Jacobian is asked for in the storage the LU uses: a sparse one
        // in the order of the system's own pattern, a dense one otherwise. Whether the
        // system has it is known at its first evaluation (finite differences after a
        // `false`).
        let analytic = if sparse {
            Analytic::Sparse(pattern.is_some())
        } else {
            Analytic::Dense(true)
        };
        let (jac, colours) = if sparse {
            let p = match pattern {
                Some(p) => p,
                None => detect_pattern(sys, t0, &y0, &fy, &mut clock.stats)?,
            };
            let col = Some(p.colouring());
            let nnz = p.nnz();
            (
                JacStore::Sparse {
                    pattern: p,
                    vals: vec![0.0; nnz],
                },
                col,
            )
        } else {
            (
                JacStore::Dense {
                    n,
                    a: vec![0.0; n * n],
                },
                None,
            )
        };
        let lu = Lu::for_jacobian(&jac)?;
        let jac_len = match &jac {
            JacStore::Dense { a, .. } => a.len(),
            JacStore::Sparse { vals, .. } => vals.len(),
        };
        let mut b = Self {
            n,
            clock,
            yprev: y0.clone(),
            fd_y: y0.zeros_like(),
            fd_f: y0.zeros_like(),
            y: y0,
            fy,
            opts: opts.for_engine(),
            atol,
            rtol: opts.rtol,
            jac,
            jac_current: false,
            jac_valid: false,
            lu,
            lu_shift: f64::NAN,
            colours,
            autonomous: sys.is_autonomous(),
            analytic,
            // f64 Jacobians are written straight into the store; other scalars through
            // this buffer.
            jac_t: vec![
                T::zero();
                if std::any::TypeId::of::<T>() == std::any::TypeId::of::<f64>() {
                    0
                } else {
                    jac_len
                }
            ],
            xbuf: vec![0.0; n],
            cause: None,
        };
        b.clock.h = match b.clock.given_first_step(opts) {
            Some(h) => h,
            None => {
                let (mut a, mut c) = (b.y.zeros_like(), b.y.zeros_like());
                b.clock.dir
                    * crate::control::initial_step(
                        sys,
                        t0,
                        &b.y,
                        &b.fy,
                        t1,
                        &b.atol,
                        opts,
                        order,
                        &mut a,
                        &mut c,
                        &mut b.clock.stats.rhs_evals,
                    )
            }
        };
        Ok(b)
    }

    /// Evaluates ∂f/∂x at the current accepted point into `self.jac`; false (and the
    /// cause recorded) if an entry is not finite.
    pub(crate) fn eval_jac_current<F: System<T, S>>(&mut self, sys: &mut F) -> bool {
        self.clock.stats.jac_evals += 1;
        self.lu_shift = f64::NAN;
        jacobian_into(
            sys,
            self.clock.t,
            &self.y,
            &self.fy,
            &mut self.jac,
            &mut self.analytic,
            &mut self.jac_t,
            self.colours.as_ref(),
            &mut self.fd_y,
            &mut self.fd_f,
            &mut self.clock.stats.rhs_evals,
        );
        self.jac_current = true;
        self.jac_checked()
    }

    fn jac_checked(&mut self) -> bool {
        if let Some((r, c)) = self.jac.first_non_finite() {
            self.cause = Some(Cause::NonFiniteJacobian(r, c));
            self.jac_valid = false;
            return false;
        }
        self.jac_valid = true;
        true
    }

    /// Factors `shift·I − J` unless it already holds that shift.
    pub(crate) fn factor(&mut self, shift: f64) -> bool {
        if shift == self.lu_shift {
            return true;
        }
        self.clock.stats.lu_decomps += 1;
        if self.lu.factor(shift, &self.jac) {
            self.lu_shift = shift;
            true
        } else {
            self.lu_shift = f64::NAN;
            self.cause = Some(Cause::Singular);
            false
        }
    }

    /// `b ← (shift·I − J)⁻¹ b` in f64, whatever T is.
    pub(crate) fn solve(&mut self, b: &mut [T]) {
        for (x, v) in self.xbuf.iter_mut().zip(b.iter()) {
            *x = v.as_f64();
        }
        self.lu.solve(&mut self.xbuf);
        for (v, x) in b.iter_mut().zip(&self.xbuf) {
            *v = T::lit(*x);
        }
    }

    /// Weighted RMS norm of `v` with scales `atol + rtol·max(|a|, |b|)`.
    pub(crate) fn norm(&self, v: &[T], a: &[T], b: &[T]) -> T {
        let mut s = T::zero();
        for i in 0..v.len() {
            let sc = self.atol[i] + self.rtol * a[i].abs().max(b[i].abs());
            s = s + (v[i] / sc).powi(2);
        }
        (s / T::lit(v.len() as f64)).sqrt()
    }

    /// ∂f/∂t at (t, y) by a forward difference (zero for autonomous systems).
    pub(crate) fn time_derivative<F: System<T, S>>(&mut self, sys: &mut F, out: &mut S) {
        if self.autonomous {
            out.fill(T::zero());
            return;
        }
        let dt = (T::epsilon() * self.clock.t.abs().max(T::one())).sqrt();
        sys.rhs(self.clock.t + dt, &self.y, out);
        self.clock.stats.rhs_evals += 1;
        for (o, &f) in out.as_mut_slice().iter_mut().zip(self.fy.as_slice()) {
            *o = (*o - f) / dt;
        }
    }

    /// The error for a step that can no longer shrink: the cause of the failures if
    /// there was one, otherwise plain step-size underflow.
    pub(crate) fn underflow(&self, h: T) -> SolveError {
        match self.cause {
            Some(Cause::NonFiniteJacobian(row, col)) => SolveError::NonFiniteJacobian {
                t: self.clock.t.as_f64(),
                row,
                col,
            },
            Some(c) => SolveError::ImplicitSolveFailed {
                t: self.clock.t.as_f64(),
                h: h.as_f64(),
                cause: c.text(),
            },
            None => self.clock.underflow(h, &self.y),
        }
    }

    /// Moves to the accepted point (t + h, `ynew`); `ynew` receives the old state.
    pub(crate) fn advance(&mut self, h: T, last: bool, ynew: &mut S) {
        std::mem::swap(&mut self.yprev, &mut self.y);
        std::mem::swap(&mut self.y, ynew);
        self.clock.advance(h, last);
        self.jac_current = false;
        self.cause = None;
    }

    /// f at the new point into `fy`, checked.
    pub(crate) fn eval_fy<F: System<T, S>>(&mut self, sys: &mut F) -> Result<(), SolveError> {
        sys.rhs(self.clock.t, &self.y, &mut self.fy);
        self.clock.stats.rhs_evals += 1;
        self.check_fy()
    }

    pub(crate) fn check_fy(&self) -> Result<(), SolveError> {
        match self.fy.first_non_finite() {
            Some(i) => Err(SolveError::NonFiniteDerivative {
                t: self.clock.t.as_f64(),
                index: i,
            }),
            None => Ok(()),
        }
    }

    /// Resets to (t, y) after an event changed the state.
    pub(crate) fn restart<F: System<T, S>>(
        &mut self,
        sys: &mut F,
        t: T,
        y: &S,
    ) -> Result<(), SolveError> {
        if let Some(i) = y.first_non_finite() {
            return Err(SolveError::NonFiniteState {
                t: t.as_f64(),
                index: i,
                h: self.clock.h.as_f64(),
            });
        }
        self.y.copy_from(y);
        self.yprev.copy_from(y);
        self.clock.reset_at(t);
        self.jac_current = false;
        self.eval_fy(sys)
    }

    /// A Jacobian-vector estimate of the spectral radius of J by power iteration
    /// (a few products with the stored Jacobian; used by `auto` to decide when to
    /// switch back to an explicit method).
    ///
    /// `buf` holds the two vectors (2n long, so that a step allocates nothing). Up to 12
    /// products; after the third, it stops once the estimate exceeds `enough`. `auto`
    /// only asks whether h·ρ < 1, and on a stiff stretch the answer is clear early:
    /// the full 12 products took a third of auto's time on ROBER at rtol 1e-8.
    pub(crate) fn spectral_radius(&self, buf: &mut [f64], enough: f64) -> f64 {
        let n = self.n;
        let (mut x, mut y) = buf[..2 * n].split_at_mut(n);
        crate::power::start_direction(x);
        let mut rho = 0.0;
        for k in 0..12 {
            let nx = x.iter().map(|v| v * v).sum::<f64>().sqrt();
            if nx == 0.0 || !nx.is_finite() {
                return rho;
            }
            x.iter_mut().for_each(|v| *v /= nx);
            self.jac.mul(x, y);
            rho = y.iter().map(|v| v * v).sum::<f64>().sqrt();
            std::mem::swap(&mut x, &mut y);
            if k >= 2 && rho > enough {
                break;
            }
        }
        rho
    }
}

/// Which analytic Jacobian the system is asked for (`false`: it said it has none).
#[derive(Debug, Clone, Copy)]
enum Analytic {
    Dense(bool),
    Sparse(bool),
}

/// ∂f/∂x at (t, x) into `jac`: analytic (dense or sparse) when the system has it,
/// otherwise forward differences with RADAU5's increments δ_j = sqrt(u·max(1e-5, |x_j|)),
/// one column per evaluation (dense) or one colour per evaluation (sparse).
fn jacobian_into<T: Real, S: State<T>, F: System<T, S>>(
    sys: &mut F,
    t: T,
    x: &S,
    fx: &S,
    jac: &mut JacStore,
    analytic: &mut Analytic,
    jac_t: &mut Vec<T>,
    colours: Option<&(Vec<usize>, usize)>,
    fd_y: &mut S,
    fd_f: &mut S,
    rhs_evals: &mut usize,
) {
    let n = x.dim();
    if let Analytic::Dense(true) | Analytic::Sparse(true) = *analytic {
        let sparse = matches!(analytic, Analytic::Sparse(_));
        let dst = match jac {
            JacStore::Dense { a, .. } => a,
            JacStore::Sparse { vals, .. } => vals,
        };
        let mut call = |buf: &mut [T]| {
            buf.iter_mut().for_each(|v| *v = T::zero());
            if sparse {
                sys.sparse_jacobian(t, x, buf)
            } else {
                sys.jacobian(t, x, buf)
            }
        };
        let wrote = match (dst as &mut dyn std::any::Any).downcast_mut::<Vec<T>>() {
            Some(direct) => call(direct),
            None => {
                let w = call(jac_t);
                for (d, s) in dst.iter_mut().zip(jac_t.iter()) {
                    *d = s.as_f64();
                }
                w
            }
        };
        if wrote {
            return;
        }
        *analytic = if sparse {
            Analytic::Sparse(false)
        } else {
            Analytic::Dense(false)
        };
    }
    let u = T::epsilon();
    let inc = |xj: T| (u * xj.abs().max(T::lit(1e-5))).sqrt();
    fd_y.copy_from(x);
    match jac {
        JacStore::Dense { a, .. } => {
            for j in 0..n {
                let xj = x.as_slice()[j];
                let d = inc(xj);
                fd_y.as_mut_slice()[j] = xj + d;
                // The increment actually represented in floating point.
                let d = fd_y.as_slice()[j] - xj;
                sys.rhs(t, fd_y, fd_f);
                fd_y.as_mut_slice()[j] = xj;
                let (ff, f0) = (fd_f.as_slice(), fx.as_slice());
                for i in 0..n {
                    a[j * n + i] = ((ff[i] - f0[i]) / d).as_f64();
                }
            }
            *rhs_evals += n;
        }
        JacStore::Sparse { pattern, vals } => {
            let Some((colour, k)) = colours else {
                return;
            };
            for c in 0..*k {
                for j in 0..n {
                    if colour[j] == c {
                        let xj = x.as_slice()[j];
                        fd_y.as_mut_slice()[j] = xj + inc(xj);
                    }
                }
                sys.rhs(t, fd_y, fd_f);
                let (ff, f0) = (fd_f.as_slice(), fx.as_slice());
                for j in 0..n {
                    if colour[j] == c {
                        let xj = x.as_slice()[j];
                        let d = fd_y.as_slice()[j] - xj;
                        for p in pattern.col_ptr()[j]..pattern.col_ptr()[j + 1] {
                            let i = pattern.row_idx()[p];
                            vals[p] = ((ff[i] - f0[i]) / d).as_f64();
                        }
                        fd_y.as_mut_slice()[j] = xj;
                    }
                }
            }
            *rhs_evals += *k;
        }
    }
}

/// Finds the Jacobian's pattern by dense finite differences at the initial point and at
/// a perturbed point (so entries that vanish by accident at x0 are still found).
fn detect_pattern<T: Real, S: State<T>, F: System<T, S>>(
    sys: &mut F,
    t: T,
    x0: &S,
    f0: &S,
    stats: &mut Stats,
) -> Result<crate::Sparsity, SolveError> {
    let n = x0.dim();
    let mut entries = Vec::new();
    let mut xp = x0.clone();
    let mut base = f0.clone();
    let mut fp = x0.zeros_like();
    for pass in 0..2 {
        if pass == 1 {
            for (i, v) in xp.as_mut_slice().iter_mut().enumerate() {
                *v = *v + T::lit(1e-3 * (1.0 + (i % 5) as f64)) * (T::one() + v.abs());
            }
            sys.rhs(t, &xp, &mut base);
            stats.rhs_evals += 1;
        }
        for j in 0..n {
            let xj = xp.as_slice()[j];
            let d = T::lit(1e-7) * (T::one() + xj.abs());
            xp.as_mut_slice()[j] = xj + d;
            sys.rhs(t, &xp, &mut fp);
            xp.as_mut_slice()[j] = xj;
            for i in 0..n {
                if fp.as_slice()[i] != base.as_slice()[i] {
                    entries.push((i, j));
                }
            }
        }
        stats.rhs_evals += n;
    }
    crate::Sparsity::from_entries(n, &entries)
}

/// An implicit integrator: the shared core plus the method's own state.
pub(crate) struct Implicit<T: Real, S: State<T>> {
    pub(crate) base: Base<T, S>,
    family: Family<T, S>,
    pub(crate) scheme: &'static ImplicitScheme,
}

/// The family's own stages, error estimate, controller and dense output.
enum Family<T: Real, S: State<T>> {
    Dirk(Box<dirk::Dirk<T, S>>),
    Radau(Box<radau::Radau<T, S>>),
    Bdf(Box<bdf::Bdf<T, S>>),
    Ros23(Box<rosenbrock::Ros23<T, S>>),
    Ros(Box<rosenbrock::Ros<T, S>>),
}

impl<T: Real, S: State<T>> Implicit<T, S> {
    pub(crate) fn new<F: System<T, S>>(
        scheme: &'static ImplicitScheme,
        sys: &mut F,
        t0: T,
        y0: S,
        t1: T,
        opts: &Options<T>,
    ) -> Result<Self, SolveError> {
        let order = match scheme.kind {
            Kind::Bdf { .. } => 1,
            _ => scheme.order,
        };
        let mut base = Base::new(scheme.name, order, scheme.adaptive(), sys, t0, y0, t1, opts)?;
        let family = match scheme.kind {
            Kind::Dirk(t) => Family::Dirk(Box::new(dirk::Dirk::new(t, &base))),
            Kind::Radau5 => Family::Radau(Box::new(radau::Radau::new(&mut base))),
            Kind::Bdf { ndf } => Family::Bdf(Box::new(bdf::Bdf::new(&base, ndf))),
            Kind::Rosenbrock23 => Family::Ros23(Box::new(rosenbrock::Ros23::new(&base))),
            Kind::Rosenbrock(t) => Family::Ros(Box::new(rosenbrock::Ros::new(t, &base))),
        };
        Ok(Self {
            base,
            family,
            scheme,
        })
    }

    /// Takes one accepted step (see [`crate::driver::step`]). Returns the new time.
    pub(crate) fn step<F: SecondOrder<T, S>>(&mut self, sys: &mut F) -> Result<T, SolveError> {
        crate::driver::step(self, sys)
    }

    pub(crate) fn dense(&mut self, t: T, out: &mut S) {
        if self.base.clock.hlast == T::zero() || t == self.base.clock.t {
            out.copy_from(&self.base.y);
            return;
        }
        match &mut self.family {
            Family::Dirk(e) => e.dense(&self.base, t, out),
            Family::Radau(e) => e.dense(&self.base, t, out),
            Family::Bdf(e) => e.dense(&self.base, t, out),
            Family::Ros23(e) => e.dense(&self.base, t, out),
            Family::Ros(e) => e.dense(&self.base, t, out),
        }
    }

    pub(crate) fn restart<F: System<T, S>>(
        &mut self,
        sys: &mut F,
        t: T,
        y: &S,
    ) -> Result<(), SolveError> {
        self.base.restart(sys, t, y)?;
        match &mut self.family {
            Family::Dirk(e) => e.restart(&self.base),
            Family::Radau(e) => e.restart(),
            Family::Bdf(e) => e.restart(&self.base),
            Family::Ros23(_) | Family::Ros(_) => {}
        }
        Ok(())
    }

    /// Error norm of the last attempt.
    pub(crate) fn error_estimate(&self) -> T {
        match &self.family {
            Family::Dirk(e) => e.last_err,
            Family::Radau(e) => e.last_err,
            Family::Bdf(e) => e.last_err,
            Family::Ros23(e) => e.last_err,
            Family::Ros(e) => e.last_err,
        }
    }
}

impl<T: Real, S: State<T>> Engine<T, S> for Implicit<T, S> {
    fn clock(&self) -> &Clock<T> {
        &self.base.clock
    }
    fn clock_mut(&mut self) -> &mut Clock<T> {
        &mut self.base.clock
    }

    fn begin<F: SecondOrder<T, S>>(&mut self, sys: &mut F) -> Result<(), SolveError> {
        let b = &mut self.base;
        match &mut self.family {
            Family::Dirk(e) => e.begin(),
            Family::Bdf(e) => e.begin(),
            Family::Radau(_) => {}
            Family::Ros23(e) => e.begin(b, sys)?,
            Family::Ros(e) => e.begin(b, sys)?,
        }
        Ok(())
    }

    fn attempt<F: SecondOrder<T, S>>(
        &mut self,
        sys: &mut F,
        h: T,
        last: bool,
    ) -> Result<Attempt<T>, SolveError> {
        let b = &mut self.base;
        Ok(match &mut self.family {
            Family::Dirk(e) => e.attempt(b, sys, h),
            Family::Radau(e) => e.attempt(b, sys, h),
            Family::Bdf(e) => e.attempt(b, sys, h, last),
            Family::Ros23(e) => e.attempt(b, sys, h),
            Family::Ros(e) => e.attempt(b, sys, h),
        })
    }

    fn accept<F: SecondOrder<T, S>>(
        &mut self,
        sys: &mut F,
        h: T,
        last: bool,
    ) -> Result<(), SolveError> {
        let b = &mut self.base;
        match &mut self.family {
            Family::Dirk(e) => e.accept(b, sys, h, last),
            Family::Radau(e) => e.accept(b, sys, h, last),
            Family::Bdf(e) => {
                e.accept(b, h, last);
                Ok(())
            }
            Family::Ros23(e) => e.accept(b, h, last),
            Family::Ros(e) => e.accept(b, sys, h, last),
        }
    }

    fn propose(&mut self, h: T, err: T, last: bool) -> Next<T> {
        let b = &self.base;
        match &mut self.family {
            Family::Dirk(e) => e.propose(b, h, err, last),
            Family::Radau(e) => e.propose(b, h, err),
            Family::Bdf(e) => e.propose(b, h, err),
            Family::Ros23(e) => e.propose(b, h, err),
            Family::Ros(e) => e.propose(b, h, err),
        }
    }

    fn reject(&mut self, h: T, err: T) -> T {
        let b = &self.base;
        match &mut self.family {
            Family::Dirk(e) => e.reject(b, h, err),
            Family::Radau(e) => e.reject(b, h, err),
            Family::Bdf(e) => e.reject(b, h, err),
            Family::Ros23(e) => e.reject(b, h, err),
            Family::Ros(e) => e.reject(b, h, err),
        }
    }

    fn failure(&self, h: T) -> SolveError {
        self.base.underflow(h)
    }
}

/// Gustafsson's predictive step-size controller (Hairer & Wanner II, (IV.8.25)), as in
/// RADAU5, RODAS and SDIRK4: it damps the step oscillations plain control shows on stiff
/// problems. The Rosenbrock and DIRK methods use it; Radau and BDF keep their codes'
/// own rules.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Predictive<T> {
    hacc: T,
    erracc: T,
    accepted: usize,
}

impl<T: Real> Predictive<T> {
    pub(crate) fn new() -> Self {
        Self {
            hacc: T::zero(),
            erracc: T::one(),
            accepted: 0,
        }
    }

    /// The next step after an accepted step h with error norm `err`; `k` is the
    /// estimate's order + 1.
    pub(crate) fn accept(&mut self, o: &Options<T>, h: T, err: T, k: T) -> T {
        let err = err.max(T::lit(1e-10));
        let (lo, hi) = (o.fac_min, o.fac_max);
        let mut fac = (err.powf(k.recip()) / o.safety)
            .max(hi.recip())
            .min(lo.recip());
        if self.accepted > 0 {
            let g = (self.hacc / h) * (err * err / self.erracc).powf(k.recip()) / o.safety;
            let g = g.max(hi.recip()).min(lo.recip());
            fac = fac.max(g);
        }
        self.accepted += 1;
        self.hacc = h;
        self.erracc = err.max(T::lit(1e-2));
        h / fac
    }

    /// The retry after a rejected step.
    pub(crate) fn reject(&self, o: &Options<T>, h: T, err: T, k: T) -> T {
        if !err.is_finite() {
            return h * T::lit(0.1);
        }
        let fac = (err.powf(k.recip()) / o.safety)
            .min(o.fac_min.recip())
            .max(T::one());
        if self.accepted == 0 {
            // Rejected first step: the initial guess was far off.
            h * T::lit(0.1)
        } else {
            h / fac
        }
    }
}
