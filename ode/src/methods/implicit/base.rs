//! What every implicit method shares: the point, f there, the Jacobian and the
//! factorised iteration matrix, the error norm, and the clock the driver reads.

use crate::control::Options;
use crate::driver::{Clock, Start};
use crate::linalg::jacobian::{detect_pattern, jacobian_into, Analytic};
use crate::linalg::{mass_entries, JacStore, LinearSolver, Lu, RealRhs};
use crate::problem::Mass;
use crate::{Real, SolveError, State, System};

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
    /// f(t, y), or, when `fy_stale`, BDF's last corrector evaluation standing in for it.
    pub(crate) fy: S,
    /// `fy` is within the Newton tolerance of f(t, y), not f(t, y) itself: finite
    /// differences must not be taken against it (its error over an increment of
    /// √u·|y| swamps the Jacobian on stiff components), so they evaluate f first.
    pub(crate) fy_stale: bool,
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
    /// The mass matrix of M·x' = f, when it is not the identity.
    pub(crate) mass: Option<Mass>,
    /// For a DAE, the components whose error scale is floored at the rounding level of
    /// the state (see [`Base::norm`]): the algebraic ones of a semi-explicit M, every
    /// one for a dense split. Empty for an ODE.
    floored: Vec<bool>,
}

impl<T: Real, S: State<T>> Base<T, S> {
    /// f at a Newton iterate y, into `f`, counted as an evaluation and an iteration; a
    /// value that is not finite ends the attempt.
    pub(crate) fn newton_rhs<F: System<T, S>>(
        &mut self, sys: &mut F, t: T, y: &S, f: &mut S,
    ) -> Result<(), Cause> {
        sys.rhs(t, y, f);
        self.clock.stats.rhs_evals += 1;
        self.clock.stats.newton_iters += 1;
        match f.first_non_finite() {
            Some(_) => Err(Cause::NonFiniteStage),
            None => Ok(()),
        }
    }

    pub(crate) fn new<F: System<T, S>>(
        name: &'static str, order: u32, adaptive_capable: bool, sys: &mut F, start: Start<'_, T, S>,
    ) -> Result<Self, SolveError> {
        let Start { t0, y0, t1, opts } = start;
        let n = y0.dim();
        let atol = crate::control::validate_start(t0, &y0, t1, opts)?;
        let mut clock = Clock::new(t0, t1, opts);
        if clock.adaptive && !adaptive_capable {
            return Err(SolveError::Unsupported {
                method: name,
                reason: "has no error estimate, so it needs a fixed step (set h)",
            });
        }
        let mass = sys.mass().filter(|m| !m.is_identity()).cloned();
        if let Some(m) = &mass {
            if m.n() != n {
                return Err(SolveError::DimensionMismatch {
                    what: "mass matrix",
                    expected: n,
                    found: m.n(),
                });
            }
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
        crate::driver::evaluate(sys, t0, &y0, &mut fy, &mut clock.stats.rhs_evals)?;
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
        let lu = Lu::for_jacobian(&jac, mass_entries(mass.as_ref()))?;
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
            fy_stale: false,
            opts: opts.for_engine(),
            atol,
            rtol: opts.tol.rtol,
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
            mass: None,
            floored: Vec::new(),
        };
        // The starting step reads x'(t0), which is f only when M = I.
        b.floored = match mass.as_ref().map(|m| m.split()) {
            Some(crate::problem::Split::Units { cols, .. }) => {
                let mut f = vec![false; n];
                cols.iter().for_each(|&c| f[c] = true);
                f
            }
            Some(crate::problem::Split::Dense { .. }) => vec![true; n],
            _ => Vec::new(),
        };
        b.mass = mass;
        b.settle_algebraic(sys, opts.consistent_initialisation)?;
        let mut yp = None;
        if let Some(m) = &b.mass {
            let mut d = b.y.zeros_like();
            super::dae::derivative(m, b.fy.as_slice(), d.as_mut_slice())?;
            yp = Some(d);
        }
        b.clock.h = match (b.clock.given_first_step(opts), &yp) {
            (Some(h), _) => h,
            // With a mass matrix f is not x', and the second-derivative estimate of the
            // explicit starting step means nothing: Hairer's first guess alone.
            (None, Some(d)) => {
                b.clock.dir * crate::control::first_guess(&b.y, d, t0, t1, &b.atol, opts)
            }
            (None, None) => {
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
        self.eval_jac(sys, None)
    }

    /// Evaluates ∂f/∂x at a Newton iterate (t, y) with f(t, y) = `fy` into `self.jac`
    /// (for the full Newton iteration of fixed steps); false if an entry is not finite.
    pub(crate) fn eval_jac_at<F: System<T, S>>(
        &mut self, sys: &mut F, t: T, y: &S, fy: &S,
    ) -> bool {
        self.eval_jac(sys, Some((t, y, fy)))
    }

    /// ∂f/∂x at `at` (t, y, f(t, y)), or at the accepted point when `None`.
    fn eval_jac<F: System<T, S>>(&mut self, sys: &mut F, at: Option<(T, &S, &S)>) -> bool {
        self.clock.stats.jac_evals += 1;
        self.lu_shift = f64::NAN;
        self.jac_current = at.is_none();
        let asks = |a: Analytic| matches!(a, Analytic::Dense(true) | Analytic::Sparse(true));
        if at.is_none() && self.fy_stale && !asks(self.analytic) {
            self.refresh_fy(sys);
        }
        let asked = asks(self.analytic);
        self.differentiate(sys, at);
        if at.is_none() && self.fy_stale && asked && !asks(self.analytic) {
            // The system turned out to have no Jacobian: difference again, against f.
            self.refresh_fy(sys);
            self.differentiate(sys, at);
        }
        self.jac_checked()
    }

    fn refresh_fy<F: System<T, S>>(&mut self, sys: &mut F) {
        sys.rhs(self.clock.t, &self.y, &mut self.fy);
        self.clock.stats.rhs_evals += 1;
        self.fy_stale = false;
    }

    fn differentiate<F: System<T, S>>(&mut self, sys: &mut F, at: Option<(T, &S, &S)>) {
        let (t, y, fy) = at.unwrap_or((self.clock.t, &self.y, &self.fy));
        jacobian_into(
            sys,
            t,
            y,
            fy,
            &mut self.jac,
            &mut self.analytic,
            &mut self.jac_t,
            self.colours.as_ref(),
            &mut self.fd_y,
            &mut self.fd_f,
            &mut self.clock.stats.rhs_evals,
        );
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

    /// `out = M·v` (M the mass matrix; only called when there is one).
    #[inline]
    pub(crate) fn mass_mul(&self, v: &[T], out: &mut [T]) {
        if let Some(m) = &self.mass {
            m.mul(v, out);
        }
    }

    /// Factors `shift·M − J` unless it already holds that shift.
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

    /// `b ← (shift·M − J)⁻¹ b` in f64, whatever T is.
    pub(crate) fn solve(&mut self, b: &mut [T]) {
        self.lu.solve_rhs(&mut RealRhs(b), &mut self.xbuf);
    }

    /// Weighted RMS norm of `v` with scales `atol + rtol·max(|a|, |b|)`.
    ///
    /// In a DAE an algebraic component is as exact as the rounding of its equation's
    /// terms allows, about ε times the state's largest component (ROBER-DAE's
    /// y3 = 1 − y1 − y2 carries 1e-16 while y3 ~ 1e-7 early on). A scale below that
    /// (atol 1e-17 at rtol 1e-11) is one no Newton update or error test can meet, and
    /// BDF shrank its step to underflow asking for it; the scales of those components
    /// are floored at 16ε‖y‖∞ instead.
    pub(crate) fn norm(&self, v: &[T], a: &[T], b: &[T]) -> T {
        if !self.floored.is_empty() {
            return self.norm_floored(v, a, b);
        }
        let mut s = T::zero();
        for i in 0..v.len() {
            let sc = self.atol[i] + self.rtol * a[i].abs().max(b[i].abs());
            s = s + (v[i] / sc).powi(2);
        }
        (s / T::lit(v.len() as f64)).sqrt()
    }

    fn norm_floored(&self, v: &[T], a: &[T], b: &[T]) -> T {
        let big = (0..v.len()).fold(T::zero(), |m, i| m.max(a[i].abs()).max(b[i].abs()));
        let floor = T::lit(16.0) * T::epsilon() * big;
        let mut s = T::zero();
        for i in 0..v.len() {
            let mut sc = self.atol[i] + self.rtol * a[i].abs().max(b[i].abs());
            if self.floored[i] {
                sc = sc.max(floor);
            }
            s = s + (v[i] / sc).powi(2);
        }
        (s / T::lit(v.len() as f64)).sqrt()
    }

    /// ∂f/∂t at (t, y): zero for autonomous systems, the system's own when it has one,
    /// else a one-sided difference of second order.
    pub(crate) fn time_derivative<F: System<T, S>>(&mut self, sys: &mut F, out: &mut S) {
        if self.autonomous {
            out.fill(T::zero());
            return;
        }
        if sys.time_derivative(self.clock.t, &self.y, out) {
            return;
        }
        // Otherwise the one-sided difference of second order
        // (−3f(t) + 4f(t+δ) − f(t+2δ)) / 2δ, δ = √(ε·max(|t|, 1e-5)) pointing the way of
        // integration. δ is scaled to t (as in Hairer's RODAS), not to 1, so that a
        // problem on a short span (RINGMOD's 1e-3, a 1e-4 period) is differenced on its
        // own time scale; second order, not RODAS' first, because the first-order
        // difference's error (relative ωδ/2) entered every Rosenbrock stage, and at tight
        // tolerances it was the error the steps shrank for (RINGMOD at rtol 1e-8 ran out
        // of 10⁶ steps). One-sided, so that f is never evaluated before t0.
        let t = self.clock.t;
        let dt = self.clock.dir * (T::epsilon() * t.abs().max(T::lit(1e-5))).sqrt();
        let (t1, t2) = (t + dt, t + dt + dt);
        sys.rhs(t1, &self.y, out);
        sys.rhs(t2, &self.y, &mut self.fd_f);
        self.clock.stats.rhs_evals += 2;
        // The weights for the increments as rounded (exact differences of nearby
        // numbers), which for a large |t| are not quite δ and 2δ.
        let (d1, d2) = (t1 - t, t2 - t);
        let w1 = d2 / (d1 * (d2 - d1));
        let w2 = -d1 / (d2 * (d2 - d1));
        let w0 = -(w1 + w2);
        let (f0, f2) = (self.fy.as_slice(), self.fd_f.as_slice());
        for ((o, &a), &c) in out.as_mut_slice().iter_mut().zip(f0).zip(f2) {
            *o = w1 * *o + w2 * c + w0 * a;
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
        let t = self.clock.t;
        crate::driver::evaluate(
            sys,
            t,
            &self.y,
            &mut self.fy,
            &mut self.clock.stats.rhs_evals,
        )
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
        &mut self, sys: &mut F, t: T, y: &S,
    ) -> Result<(), SolveError> {
        crate::driver::finite_state(y, t, self.clock.h)?;
        self.y.copy_from(y);
        self.yprev.copy_from(y);
        self.clock.reset_at(t);
        self.jac_current = false;
        self.eval_fy(sys)?;
        // An event's action or a step map may change a DAE's differential components;
        // its algebraic components follow them, or the restart would begin off the
        // constraint manifold.
        self.settle_algebraic(sys, true)
    }

    /// Whether the system is differential-algebraic (a singular mass matrix).
    pub(crate) fn is_dae(&self) -> bool {
        self.mass.as_ref().is_some_and(|m| m.is_singular())
    }

    /// For a DAE: checks the current point against the algebraic equations, or with
    /// `fix` corrects its algebraic components ([`Base::consistent_start`]).
    fn settle_algebraic<F: System<T, S>>(
        &mut self, sys: &mut F, fix: bool,
    ) -> Result<(), SolveError> {
        match self.mass.take() {
            Some(m) => {
                let r = if m.is_singular() {
                    self.consistent_start(sys, &m, fix)
                } else {
                    Ok(())
                };
                self.mass = Some(m);
                r
            }
            None => Ok(()),
        }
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
