//! `auto`: an explicit pair that hands over to a stiff method when the problem turns
//! stiff, and takes over again when it stops being so.
//!
//! Stiffness is detected two ways after each accepted explicit step; either hands
//! over to the stiff method, since the step size is then limited by stability, not
//! accuracy:
//! - as in Hairer's DOPRI5: h·ρ with ρ = ‖k₇ − k₆‖/‖y₇ − y₆‖ (two stages at t + h)
//!   exceeds 1.2 (DOPRI5's real stability boundary is 3.3; see `BOUNDARY` for why the
//!   threshold sits lower) on 15 steps without 6 non-stiff steps in between;
//! - by a nonlinear power iteration on f carried across steps (Shampine's idea, as in
//!   `analysis::stiffness`), one f evaluation every 4 steps: h·|λ| above 1.5 on 15
//!   consecutive steps. Hairer's estimate sees λ only through y₇ − y₆, the step's
//!   error direction, and misses fast modes that are already damped: on HIRES it stays
//!   near 0.05 while the step sits at the boundary, and auto switched only at t = 13.2
//!   at rtol 1e-8. The power iteration finds 3.3 there and switches at t ≈ 3.
//!
//! While stiff, h·ρ(J) is measured with the Jacobian the stiff method already holds
//! (power iteration); after 20 consecutive steps with h·ρ below 1, an explicit step of
//! the same size would be stable and cheaper, and DOPRI5 resumes. Every switch is
//! recorded with its time.
//!
//! The stiff method: Rodas5P for up to 50 unknowns, Radau5 there at rtol ≤ 1e-7
//! (`RADAU5_AT_OR_BELOW`), BDF above 50.

use crate::control::Options;
use crate::driver::Start;
use crate::implicit::{Implicit, ImplicitScheme, BDF, RADAU5, RODAS5P};
use crate::methods::explicit::Explicit;
use crate::power::{power_step, start_direction};
use crate::{Real, SecondOrder, SolveError, State, Stats, System};

/// The h·ρ above which a DOPRI5 step counts as stiff. Hairer's DOPRI5 uses 3.25, just
/// below the real stability boundary (3.31); but a PI-controlled step that stability
/// limits settles below the boundary (h·ρ ≈ 2.7–3.0 at loose tolerances, ≈ 1.3 at rtol
/// 1e-8 on x' = −1000(x − cos t), where the embedded estimate of the damped transients
/// sets the step). Non-stiff problems stay lower (AREN at rtol 1e-6: median 0.22, 95%
/// below 0.71); 15 such steps without 6 calm ones in between are needed to switch.
const BOUNDARY: f64 = 1.2;
const STIFF_STEPS_TO_SWITCH: usize = 15;
const NONSTIFF_RESET: usize = 6;
const NONSTIFF_STEPS_TO_SWITCH: usize = 20;
/// Explicit steps per power-iteration product (one f evaluation each). A product
/// every step switched HIRES at the same t (rtol 1e-8) or 0.05 earlier (1e-6), for
/// more f evaluations in all, and cost non-stiff problems 13–15% more of them (AREN,
/// PLEI at rtol 1e-4…1e-8); every 4th step costs them 3–4%.
const PROBE_EVERY: usize = 4;
/// The power iteration's h·|λ| above which a step counts toward `power_run`. Over 15
/// consecutive dopri5 steps it stays below 0.64 on AREN and PLEI (rtol 1e-3…1e-10),
/// whose close encounters give single steps up to 54; stability-limited stretches of
/// HIRES, ROBER, VDPOL and OREGO hold 3.3. Fifteen *consecutive* steps, unlike
/// Hairer's count with gaps, because those encounters come in bursts.
const POWER_BOUNDARY: f64 = 1.5;
/// The rtol at and below which a small system's stiff method is Radau5 rather than
/// Rodas5P. Hairer & Wanner's advice (Rosenbrock methods for moderate tolerances,
/// Radau5 for stringent ones), and what the stiff bench measured on ROBER, HIRES, VDPOL
/// and OREGO: auto's time against the best single method at error 1e-8 was 1.6 / 1.6 /
/// 2.3 / 1.6x with Rodas5P and 1.1 / 1.7 / 0.9 / 1.1x with Radau5; at 1e-10 3.4 / 2.2 /
/// 3.5 / 1.4x against 1.5 / 2.1 / 1.0 / 1.8x. Above it Rodas5P stays ahead (at error
/// 1e-4, ROBER 1.5x against Radau5's 1.9x).
const RADAU5_AT_OR_BELOW: f64 = 1e-7;

pub(crate) struct Auto<T: Real, S: State<T>> {
    explicit: Explicit<T, S>,
    stiff: Option<Implicit<T, S>>,
    scheme: &'static ImplicitScheme,
    opts: Options<T>,
    tend: T,
    stiff_active: bool,
    pending: bool,
    iasti: usize,
    nonsti: usize,
    calm: usize,
    switches: Vec<(T, &'static str)>,
    /// The state handed over at a switch, and the power iteration's two vectors,
    /// allocated up front so that switches and stiff steps allocate nothing.
    handover: S,
    rho_buf: Vec<f64>,
    /// The explicit phase's own estimate of |λ_max|: a nonlinear power iteration on f
    /// carried across steps (direction, probe point, f there), one f evaluation every
    /// `PROBE_EVERY` steps.
    probe_v: S,
    probe_y: S,
    probe_f: S,
    lambda: T,
    since_probe: usize,
    probe_evals: usize,
    /// Consecutive explicit steps with the power iteration's h·|λ| > POWER_BOUNDARY.
    power_run: usize,
}

/// The stiff method `auto` runs (and the one it runs alone on a system with a mass
/// matrix, which the explicit methods cannot take). Small systems: Rodas5P (one LU per
/// step, no Newton), Radau5 at tight tolerances. Large ones: BDF, whose Jacobian and
/// factorisation live for many steps.
pub(crate) fn stiff_choice(n: usize, rtol: f64) -> &'static ImplicitScheme {
    if n > 50 {
        &BDF
    } else if rtol <= RADAU5_AT_OR_BELOW {
        &RADAU5
    } else {
        &RODAS5P
    }
}

impl<T: Real, S: State<T>> Auto<T, S> {
    pub(crate) fn new<F: System<T, S>>(
        sys: &mut F, start: Start<'_, T, S>,
    ) -> Result<Self, SolveError> {
        let (opts, tend) = (start.opts, start.t1);
        if opts.steps.h.is_some() || opts.steps.substeps.is_some() {
            return Err(SolveError::Unsupported {
                method: "auto",
                reason: "switches between adaptive methods: it cannot take fixed steps (leave h and substeps unset)",
            });
        }
        let n = start.y0.dim();
        let scheme = stiff_choice(n, opts.tol.rtol.as_f64());
        let handover = start.y0.clone();
        let (probe_y, probe_f) = (start.y0.zeros_like(), start.y0.zeros_like());
        let mut probe_v = start.y0.zeros_like();
        start_direction(probe_v.as_mut_slice());
        let explicit = Explicit::new(&crate::erk::DOPRI5, sys, start)?;
        Ok(Self {
            explicit,
            stiff: None,
            scheme,
            opts: opts.for_engine(),
            tend,
            stiff_active: false,
            pending: false,
            iasti: 0,
            nonsti: 0,
            calm: 0,
            // Room for the usual few switches; beyond 16 the list grows (amortised).
            switches: Vec::with_capacity(16),
            handover,
            rho_buf: vec![0.0; 2 * n],
            probe_v,
            probe_y,
            probe_f,
            lambda: T::zero(),
            since_probe: 0,
            probe_evals: 0,
            power_run: 0,
        })
    }

    /// Runs `e` on the explicit engine or `b` on the stiff one's core, whichever took
    /// the last step.
    pub(crate) fn with_active<R>(
        &self, e: impl FnOnce(&Explicit<T, S>) -> R,
        b: impl FnOnce(&crate::implicit::Base<T, S>) -> R,
    ) -> R {
        match (&self.stiff, self.stiff_active) {
            (Some(s), true) => b(&s.base),
            _ => e(&self.explicit),
        }
    }

    pub(crate) fn y(&self) -> &S {
        match (&self.stiff, self.stiff_active) {
            (Some(s), true) => &s.base.y,
            _ => &self.explicit.y,
        }
    }

    pub(crate) fn dydt(&self) -> &S {
        match (&self.stiff, self.stiff_active) {
            (Some(s), true) => &s.base.fy,
            _ => self.explicit.dydt(),
        }
    }

    pub(crate) fn error_estimate(&self) -> T {
        match (&self.stiff, self.stiff_active) {
            (Some(s), true) => s.error_estimate(),
            _ => self.explicit.error_estimate(),
        }
    }

    pub(crate) fn active_name(&self) -> &'static str {
        if self.stiff_active {
            self.scheme.name
        } else {
            "dopri5"
        }
    }

    pub(crate) fn switches(&self) -> &[(T, &'static str)] {
        &self.switches
    }

    pub(crate) fn stats(&self) -> Stats {
        let mut s = self.explicit.clock.stats;
        s.rhs_evals += self.probe_evals;
        if let Some(st) = &self.stiff {
            let b = st.base.clock.stats;
            s.rhs_evals += b.rhs_evals;
            s.jac_evals += b.jac_evals;
            s.lu_decomps += b.lu_decomps;
            s.steps += b.steps;
            s.accepted += b.accepted;
            s.rejected += b.rejected;
            s.newton_iters += b.newton_iters;
            s.newton_failures += b.newton_failures;
            s.stiff_steps = b.accepted;
        }
        s.switches = self.switches.len();
        s
    }

    pub(crate) fn set_step(&mut self, h: T) {
        match (&mut self.stiff, self.stiff_active) {
            (Some(s), true) => s.base.clock.set_step(h),
            _ => self.explicit.clock.set_step(h),
        }
    }

    pub(crate) fn set_end(&mut self, t1: T) {
        self.tend = t1;
        self.explicit.clock.set_end(t1);
        if let Some(s) = &mut self.stiff {
            s.base.clock.set_end(t1);
        }
    }

    pub(crate) fn open_span(&mut self) {
        self.explicit.clock.open_span();
        if let Some(s) = &mut self.stiff {
            s.base.clock.open_span();
        }
    }

    pub(crate) fn restart<F: System<T, S>>(
        &mut self, sys: &mut F, t: T, y: &S,
    ) -> Result<(), SolveError> {
        match (&mut self.stiff, self.stiff_active) {
            (Some(s), true) => s.restart(sys, t, y),
            _ => self.explicit.restart(sys, t, y),
        }
    }

    fn switch<F: System<T, S>>(&mut self, sys: &mut F) -> Result<(), SolveError> {
        if self.stiff_active {
            let st = self
                .stiff
                .as_ref()
                .expect("stiff engine exists while active");
            let (t, h) = (st.base.clock.t, st.base.clock.h);
            self.handover.copy_from(&st.base.y);
            self.explicit.clock.set_end(self.tend);
            self.explicit.restart(sys, t, &self.handover)?;
            self.explicit.clock.set_step(h);
            // The last estimate is stale (the stiff phase ended because h·ρ fell): probe
            // again at the first explicit step, from the direction kept.
            self.lambda = T::zero();
            self.since_probe = PROBE_EVERY;
            self.stiff_active = false;
            self.switches.push((t, "dopri5"));
        } else {
            let (t, h) = (self.explicit.clock.t, self.explicit.clock.h);
            match &mut self.stiff {
                Some(st) => {
                    self.handover.copy_from(&self.explicit.y);
                    st.base.clock.set_end(self.tend);
                    st.restart(sys, t, &self.handover)?;
                    st.base.clock.set_step(h);
                }
                None => {
                    let mut o = self.opts.clone();
                    o.steps.h0 = Some(h.abs());
                    let start = Start {
                        t0: t,
                        y0: self.explicit.y.clone(),
                        t1: self.tend,
                        opts: &o,
                    };
                    self.stiff = Some(Implicit::new(self.scheme, sys, start)?);
                }
            }
            self.stiff_active = true;
            self.calm = 0;
            self.switches.push((t, self.scheme.name));
        }
        self.iasti = 0;
        self.nonsti = 0;
        self.power_run = 0;
        Ok(())
    }

    pub(crate) fn step<F: SecondOrder<T, S>>(&mut self, sys: &mut F) -> Result<T, SolveError> {
        if self.pending {
            // Switch only now, so that dense output of the previous step still came
            // from the method that took it.
            self.pending = false;
            self.switch(sys)?;
        }
        if self.stiff_active {
            let st = self
                .stiff
                .as_mut()
                .expect("stiff engine exists while active");
            let t = st.step(sys)?;
            let h = st.base.clock.h.abs().as_f64();
            // Only h·ρ < 1 matters: stop the power iteration once ρ is clearly above.
            let hrho = h * st.base.spectral_radius(&mut self.rho_buf, 10.0 / h);
            if hrho < 1.0 {
                self.calm += 1;
                if self.calm >= NONSTIFF_STEPS_TO_SWITCH && !st.base.clock.finished {
                    self.pending = true;
                }
            } else {
                self.calm = 0;
            }
            Ok(t)
        } else {
            let t = self.explicit.step(sys)?;
            self.since_probe += 1;
            if self.since_probe >= PROBE_EVERY && !self.explicit.clock.finished {
                self.since_probe = 0;
                let e = &self.explicit;
                let lambda = power_step(
                    &e.y,
                    e.dydt(),
                    &mut self.probe_v,
                    &mut self.probe_y,
                    &mut self.probe_f,
                    |yp, fp| {
                        sys.rhs(t, yp, fp);
                        self.probe_evals += 1;
                    },
                );
                self.lambda = lambda.unwrap_or(T::zero());
            }
            let power = self.explicit.clock.hlast.abs() * self.lambda;
            if power.as_f64() > POWER_BOUNDARY {
                self.power_run += 1;
                if self.power_run >= STIFF_STEPS_TO_SWITCH && !self.explicit.clock.finished {
                    self.pending = true;
                }
            } else {
                self.power_run = 0;
            }
            if let Some(hrho) = self.explicit.stiffness_hrho() {
                if hrho.as_f64() > BOUNDARY {
                    self.nonsti = 0;
                    self.iasti += 1;
                    if self.iasti >= STIFF_STEPS_TO_SWITCH && !self.explicit.clock.finished {
                        self.pending = true;
                    }
                } else {
                    self.nonsti += 1;
                    if self.nonsti >= NONSTIFF_RESET {
                        self.iasti = 0;
                    }
                }
            }
            Ok(t)
        }
    }

    pub(crate) fn dense<F: System<T, S>>(&mut self, sys: &mut F, t: T, out: &mut S) {
        match (&mut self.stiff, self.stiff_active) {
            (Some(s), true) => s.dense(t, out),
            _ => self.explicit.dense(sys, t, out),
        }
    }
}
