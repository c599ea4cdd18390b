//! Implicit and stiff methods: SDIRK/ESDIRK (backward Euler, trapezoid, implicit
//! midpoint, TR-BDF2, Kværnø 4), Radau IIA of order 5, variable-order BDF/NDF, and
//! Rosenbrock methods (Rosenbrock 2(3), Rodas5P).
//!
//! They share one core (`Base`): the Jacobian (analytic, finite differences, or
//! coloured sparse finite differences), the factorised iteration matrix `c·I − J`
//! (faer, dense or sparse, see [`crate::LinearSolver`]), the error norm, and the step-size
//! bookkeeping. Each family keeps its own stage equations, error estimate and dense
//! output in its own file, as tableau data where the method is a Runge–Kutta method.

mod base;
mod bdf;
mod dae;
mod dirk;
mod radau;
mod rosenbrock;
mod schemes;
mod sums;

pub(crate) use base::{Base, Cause};
pub use schemes::*;
pub(crate) use sums::{combine, combine_step};

pub use dirk::{
    DirkTableau, BACKWARD_EULER_TABLEAU, IMPLICIT_MIDPOINT_TABLEAU, KVAERNO4_TABLEAU,
    SDIRK4_TABLEAU, TRAPEZOID_TABLEAU, TR_BDF2_TABLEAU,
};
pub use radau::radau_iia5_matrix;
pub use rosenbrock::{RosenbrockStandard, RosenbrockTableau, RODAS4_TABLEAU, RODAS5P_TABLEAU};

use crate::control::Options;
use crate::driver::{Attempt, Clock, Engine, Next, Start};
use crate::{Real, SecondOrder, SolveError, State, System};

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
        scheme: &'static ImplicitScheme, sys: &mut F, start: Start<'_, T, S>,
    ) -> Result<Self, SolveError> {
        let order = match scheme.kind {
            Kind::Bdf { .. } => 1,
            _ => scheme.order,
        };
        if matches!(scheme.kind, Kind::Dirk(_) | Kind::Rosenbrock23)
            && sys.mass().is_some_and(|m| !m.is_identity())
        {
            return Err(SolveError::Unsupported {
                method: scheme.name,
                reason: "does not take a mass matrix (radau5, bdf, ndf, rodas4 and rodas5p do)",
            });
        }
        let mut base = Base::new(scheme.name, order, scheme.adaptive(), sys, start)?;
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
        &mut self, sys: &mut F, t: T, y: &S,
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
            Family::Ros23(e) => e.sh.last_err,
            Family::Ros(e) => e.sh.last_err,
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
            Family::Ros23(e) => e.sh.begin(b, sys)?,
            Family::Ros(e) => e.sh.begin(b, sys)?,
        }
        Ok(())
    }

    fn attempt<F: SecondOrder<T, S>>(
        &mut self, sys: &mut F, h: T, last: bool,
    ) -> Result<Attempt<T>, SolveError> {
        let b = &mut self.base;
        Ok(match &mut self.family {
            Family::Dirk(e) => e.attempt(b, sys, h),
            Family::Radau(e) => e.attempt(b, sys, h),
            Family::Bdf(e) => e.attempt(b, sys, h, last),
            Family::Ros23(e) => {
                let r = e.stages(b, sys, h);
                e.sh.finish(b, r)
            }
            Family::Ros(e) => {
                let r = e.stages(b, sys, h);
                e.sh.finish(b, r)
            }
        })
    }

    fn accept<F: SecondOrder<T, S>>(
        &mut self, sys: &mut F, h: T, last: bool,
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
            Family::Ros23(e) => e.sh.propose(b, h, err),
            Family::Ros(e) => e.sh.propose(b, h, err),
        }
    }

    fn reject(&mut self, h: T, err: T) -> T {
        let b = &self.base;
        match &mut self.family {
            Family::Dirk(e) => e.reject(b, h, err),
            Family::Radau(e) => e.reject(b, h, err),
            Family::Bdf(e) => e.reject(b, h, err),
            Family::Ros23(e) => e.sh.reject(b, h, err),
            Family::Ros(e) => e.sh.reject(b, h, err),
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
        let (lo, hi) = (o.control.fac_min, o.control.fac_max);
        let mut fac = (err.powf(k.recip()) / o.control.safety)
            .max(hi.recip())
            .min(lo.recip());
        if self.accepted > 0 {
            let g = (self.hacc / h) * (err * err / self.erracc).powf(k.recip()) / o.control.safety;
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
        let fac = (err.powf(k.recip()) / o.control.safety)
            .min(o.control.fac_min.recip())
            .max(T::one());
        if self.accepted == 0 {
            // Rejected first step: the initial guess was far off.
            h * T::lit(0.1)
        } else {
            h / fac
        }
    }
}
