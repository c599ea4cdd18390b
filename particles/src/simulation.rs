//! The frame loop: births, integration with contacts, ageing and deaths.

use crate::collide::{self, Collider};
use crate::contact::{self, Outcome};
use crate::emit::{Birth, Emitter, Rng};
use crate::error;
use crate::forces;
use crate::held::Held;
use crate::{Mass, ParticleError, ParticleSystem, DEFAULT_MAX_PARTICLES};
use ode::{Method, Options, SolveError, Stepper};
use std::cell::{Cell, RefCell};

/// A [`ode::StepMap`] that is also handed the masses.
type MassStepMap<'a> = dyn FnMut(&Mass, ode::Span<f64>, usize, &[f64], &mut [f64]) -> bool + 'a;

/// How collisions are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contacts {
    /// After every step: a particle whose path over the step crossed a surface is
    /// backed up to the time of impact on that path, responds there and flies the rest
    /// of the step (the `contact` module); no event search, no restart of the whole
    /// frame. The default.
    Projection,
    /// Contact times located by `ode`'s event search on the method's dense output (one
    /// event per particle and collider), the state changed there and the integration
    /// restarted; resting particles are held after each step as in `Projection`.
    Exact,
}

/// How many times each optional pass ran (the "only what it needs" check).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Passes {
    /// Emission passes (frames with at least one emitter).
    pub emission: usize,
    /// Ageing passes (frames of a system with lifetimes).
    pub ageing: usize,
    /// Death passes (age or bounds).
    pub death: usize,
    /// Collision passes (projection passes, or intervals searched for contact events).
    pub collision: usize,
}

/// A particle system, a method, colliders and the time: the lecture's frame loop.
pub struct Simulation {
    sys: ParticleSystem,
    colliders: Vec<Collider>,
    method: Method,
    opts: Options<f64>,
    h: f64,
    t: f64,
    contacts: Contacts,
    hits: usize,
    emitters: Vec<Emitter>,
    rng: Rng,
    bounds: Option<([f64; 3], [f64; 3])>,
    births: Vec<Birth>,
    passes: Passes,
    /// The most particles emitters may bring the system to.
    max_particles: usize,
    /// The integrator, kept across frames while the particle count stays (restarted on
    /// the state the frame loop changed), so that a frame allocates nothing.
    stepper: Option<Stepper<f64, Vec<f64>>>,
    /// The particles held on surfaces inside implicit steps (kept across frames: a held
    /// particle stays held until the net force pulls it off).
    held: Held,
}

/// Refuses a force that names a particle the state does not have (a spring to
/// particle 10 of 5), which the derivative loop would index out of bounds.
fn forces_in_range(sys: &ParticleSystem) -> Result<(), ParticleError> {
    let n = sys.len();
    for f in &sys.forces {
        if let Some(i) = f.max_index().filter(|&i| i >= n) {
            return Err(ParticleError::invalid(
                f.name(),
                format!("names particle {i}, beyond the {n} of the state"),
            ));
        }
    }
    Ok(())
}

impl Simulation {
    /// A simulation stepping with `method`, fixed step `h` for fixed-step methods (the
    /// first step of adaptive ones).
    ///
    /// Checks what the frame loop would otherwise trip over: a state of whole
    /// particles, one positive finite mass per particle, and forces that name only
    /// particles that exist.
    pub fn new(sys: ParticleSystem, method: Method, h: f64) -> Result<Self, ParticleError> {
        error::check(h, h.is_finite() && h > 0.0, "step h", "finite and > 0")?;
        if !sys.state.len().is_multiple_of(6) {
            return Err(ParticleError::invalid(
                "state length",
                format!(
                    "must be a multiple of 6 (x, y, z, vx, vy, vz a particle; got {})",
                    sys.state.len()
                ),
            ));
        }
        let n = sys.len();
        let masses: &[f64] = match &sys.mass {
            Mass::Uniform(m) => std::slice::from_ref(m),
            Mass::PerParticle(v) if v.len() != n => {
                return Err(ParticleError::DimensionMismatch {
                    what: "the mass column",
                    expected: n,
                    found: v.len(),
                })
            }
            Mass::PerParticle(v) => v,
        };
        if let Some(&m) = masses.iter().find(|m| !(m.is_finite() && **m > 0.0)) {
            error::positive(m, "mass")?;
        }
        forces_in_range(&sys)?;
        let mut opts = if method.is_adaptive() {
            let mut o = Options::tol(1e-8, 1e-10);
            o.steps.h0 = Some(h);
            o
        } else {
            Options::fixed(h)
        };
        opts.events.tol = 1e-14;
        Ok(Self {
            sys,
            colliders: Vec::new(),
            method,
            opts,
            h,
            t: 0.0,
            contacts: Contacts::Projection,
            hits: 0,
            emitters: Vec::new(),
            rng: Rng::new(1),
            bounds: None,
            births: Vec::new(),
            passes: Passes::default(),
            max_particles: DEFAULT_MAX_PARTICLES,
            stepper: None,
            held: Held::default(),
        })
    }
    /// Adds an emitter (the system then has id, age and lifetime columns), after
    /// [`Emitter::validate`].
    pub fn add_emitter(&mut self, e: Emitter) -> Result<(), ParticleError> {
        e.validate()?;
        self.sys.ensure_life_columns();
        // The columns a scene declares exist from the start (so output headers do).
        if e.colour.is_some() && self.sys.colour.is_none() {
            self.sys.colour = Some(vec![[1.0; 9]; self.sys.len()]);
        }
        if e.size.is_some() && self.sys.size.is_none() {
            self.sys.size = Some(vec![[1.0; 3]; self.sys.len()]);
        }
        self.emitters.push(e);
        Ok(())
    }
    /// The most particles the emitters may bring the system to (default
    /// [`DEFAULT_MAX_PARTICLES`]); a frame whose births would pass it fails with
    /// `InvalidOption { name: "max_particles" }` before any is allocated. At most
    /// [`crate::MAX_PARTICLES_CEILING`]: a larger `n` is taken as that.
    pub fn with_max_particles(mut self, n: usize) -> Self {
        self.max_particles = n.min(crate::MAX_PARTICLES_CEILING);
        self
    }
    /// The most steps one frame may take (default: `ode`'s `max_steps`, 10⁶): the
    /// budget is a frame's, so a long run is never cut short by its length alone. A
    /// frame that needs more fails with `MaxSteps`.
    pub fn with_max_steps(mut self, n: usize) -> Self {
        self.opts.steps.max_steps = n.max(1);
        self.stepper = None;
        self
    }
    /// Seeds every random draw.
    pub fn seed(mut self, seed: u64) -> Self {
        self.rng = Rng::new(seed);
        self
    }
    /// Particles leaving the box `lo`..`hi` die. Refused unless lo < hi on every axis.
    pub fn bounds(mut self, lo: [f64; 3], hi: [f64; 3]) -> Result<Self, ParticleError> {
        if !(0..3).all(|k| lo[k] < hi[k]) {
            // Inverted (or empty, or NaN) bounds would kill every particle at once.
            return Err(ParticleError::invalid(
                "bounds",
                format!("the lower corner must be below the upper one on every axis (got {lo:?} .. {hi:?})"),
            ));
        }
        self.bounds = Some((lo, hi));
        Ok(self)
    }

    /// One frame of the lecture's loop, the one way a simulation moves: births,
    /// integration over dt with the contacts (the solver is restarted on the new
    /// state), ageing, deaths by age or by leaving the bounds. A non-finite state ends
    /// with a typed error; the state is then the last finite one.
    pub fn frame(&mut self, dt: f64) -> Result<(), ParticleError> {
        error::check(
            dt,
            dt.is_finite() && dt >= 0.0,
            "frame interval dt",
            "finite and >= 0",
        )?;
        if !self.emitters.is_empty() {
            self.passes.emission += 1;
            self.births.clear();
            let mut room = self.max_particles.saturating_sub(self.sys.len());
            for e in &mut self.emitters {
                match e.emit(self.t, dt, &mut self.rng, &mut self.births, room) {
                    Ok(n) => room -= n,
                    Err(n) => {
                        return Err(SolveError::InvalidOption {
                            name: "max_particles",
                            value: self.sys.len() as f64 + (self.births.len() as f64 + n),
                            reason: "this frame's births would take the particle count past it (Simulation::with_max_particles raises it)",
                        }
                        .into())
                    }
                }
            }
            for b in &self.births {
                self.sys.spawn(b);
            }
            if !self.births.is_empty() {
                self.held = Held::default(); // found anew from the state
            }
        }
        // Forces added through `system_mut` since the last frame are checked here.
        forces_in_range(&self.sys)?;
        self.advance(dt)?;
        if let Some(a) = &mut self.sys.age {
            self.passes.ageing += 1;
            a.iter_mut().for_each(|x| *x += dt);
            // Colour and size ramps follow the age.
            let frac = |age: f64, life: f64| {
                if life.is_finite() && life > 0.0 {
                    (age / life).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            };
            if let (Some(c), Some(l)) = (&mut self.sys.colour, &self.sys.lifetime) {
                for ((c, &age), &life) in c.iter_mut().zip(a.iter()).zip(l.iter()) {
                    let f = frac(age, life);
                    for k in 0..3 {
                        c[k] = c[3 + k] + f * (c[6 + k] - c[3 + k]);
                    }
                }
            }
            if let (Some(s), Some(l)) = (&mut self.sys.size, &self.sys.lifetime) {
                for ((s, &age), &life) in s.iter_mut().zip(a.iter()).zip(l.iter()) {
                    s[0] = s[1] + frac(age, life) * (s[2] - s[1]);
                }
            }
        }
        if self.sys.age.is_some() || self.bounds.is_some() {
            self.passes.death += 1;
            let (bounds, before) = (self.bounds, self.sys.len());
            self.sys.retain(|s, i| {
                let alive = match (s.age.as_ref(), s.lifetime.as_ref()) {
                    (Some(a), Some(l)) => a[i] < l[i],
                    _ => true,
                };
                let inside = bounds.is_none_or(|(lo, hi)| {
                    (0..3).all(|k| s.state[6 * i + k] >= lo[k] && s.state[6 * i + k] <= hi[k])
                });
                alive && inside
            });
            if self.sys.len() != before {
                self.held = Held::default(); // renumbered: found anew from the state
            }
        }
        Ok(())
    }
    /// Fixed steps of the `h` given to [`Simulation::new`], also for a method with an
    /// error estimate: backward Euler at one step a frame, as Baraff & Witkin step
    /// cloth. The tolerances then only end each step's Newton iteration.
    pub fn with_fixed_steps(mut self) -> Self {
        self.opts.steps.h = Some(self.h);
        self.opts.steps.h0 = None;
        self.stepper = None;
        self
    }
    /// How the diagonally implicit methods solve their stages ([`ode::Newton`]):
    /// `Newton::Once` with fixed steps makes backward Euler Baraff & Witkin's
    /// linearly implicit step.
    pub fn with_newton(mut self, newton: ode::Newton) -> Self {
        self.opts.newton = newton;
        self.stepper = None;
        self
    }
    /// Adaptive tolerances (for adaptive methods).
    pub fn with_tolerances(mut self, rtol: f64, atol: f64) -> Self {
        self.opts.tol.rtol = rtol;
        self.opts.tol.atol = ode::Atol::Scalar(atol);
        self
    }
    /// Adds a collider.
    pub fn add_collider(&mut self, c: Collider) {
        self.colliders.push(c);
    }
    /// Chooses how contacts are found.
    pub fn contacts(mut self, c: Contacts) -> Self {
        self.contacts = c;
        self
    }
    /// The particles.
    pub fn system(&self) -> &ParticleSystem {
        &self.sys
    }
    /// The particles, mutably.
    pub fn system_mut(&mut self) -> &mut ParticleSystem {
        &mut self.sys
    }
    /// Simulated time.
    pub fn t(&self) -> f64 {
        self.t
    }
    /// How often each optional pass has run.
    pub fn passes(&self) -> Passes {
        self.passes
    }
    /// Collisions handled so far.
    pub fn hits(&self) -> usize {
        self.hits
    }
    /// The integrator's counts (steps, f and Jacobian evaluations, LU factorisations)
    /// since the stepper was made: at the first frame, and anew when births or deaths
    /// changed the particle count. `None` before the first frame.
    pub fn stats(&self) -> Option<ode::Stats> {
        self.stepper.as_ref().map(|s| s.stats())
    }
    /// The fixed step.
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// Integrates from t0 to t1 with the kept stepper (made on first use, or anew when
    /// births or deaths changed the particle count). The state moves into the stepper
    /// and back without a copy. On failure the state is the last finite one reached and
    /// `t` its time. `post` is handed to [`Stepper::integrate_swap_then`], with the
    /// masses (which the integration lends the derivative at the same time).
    fn integrate(
        &mut self, t0: f64, t1: f64, post: Option<&mut MassStepMap<'_>>,
        held: Option<&RefCell<Held>>,
    ) -> Result<(), SolveError> {
        let (mut deriv, state) = self.sys.deriv();
        deriv.held = held;
        let masses = deriv.mass;
        if matches!(self.method, Method::Implicit(_)) {
            deriv.prime_pattern();
        }
        let st = match &mut self.stepper {
            Some(st) if st.y().len() == state.len() => st,
            slot => slot.insert(Stepper::second_order(
                self.method,
                &mut deriv,
                t0,
                state.clone(),
                t1,
                &self.opts,
            )?),
        };
        let result = match post {
            Some(post) => {
                let mut map = |s: ode::Span<f64>, first: usize, b: &[f64], a: &mut [f64]| {
                    post(masses, s, first, b, a)
                };
                st.integrate_swap_then(&mut deriv, t0, state, t1, Some(&mut map))
            }
            None => st.integrate_swap_then(&mut deriv, t0, state, t1, None),
        };
        self.t = st.t();
        result
    }

    /// Integrates over `dt` with the contacts (the middle of [`Simulation::frame`]). A
    /// non-finite state ends with a typed error; the state is then the last finite one
    /// (with contact events: the frame's start).
    fn advance(&mut self, dt: f64) -> Result<(), SolveError> {
        if self.sys.is_empty() || dt == 0.0 {
            self.t += dt;
            return Ok(());
        }
        let (t0, t1) = (self.t, self.t + dt);
        if !self.colliders.is_empty() {
            self.passes.collision += 1;
        }
        let killed = if self.contacts == Contacts::Exact && !self.colliders.is_empty() {
            self.advance_exact(t0, t1)?
        } else if self.colliders.is_empty() {
            self.integrate(t0, t1, None, None)?;
            Vec::new()
        } else {
            self.advance_projection(t0, t1)?
        };
        let before = self.sys.len();
        self.remove(killed);
        if self.contacts == Contacts::Projection {
            // A kill is a hit (the exact contacts count theirs as events).
            self.hits += before - self.sys.len();
        }
        self.t = t1;
        Ok(())
    }

    /// Projection contacts over [t0, t1], after every step, a tile at a time as the
    /// integration hands the tiles over. With an implicit method resting particles
    /// are also held on their surface inside the solve ([`crate::held`]). Returns the
    /// particles that touched a `kill` collider.
    fn advance_projection(&mut self, t0: f64, t1: f64) -> Result<Vec<usize>, SolveError> {
        let implicit = matches!(self.method, Method::Implicit(_));
        if implicit && !self.held.fits(self.sys.len()) {
            self.held = Held::of_state(&self.colliders, &self.sys.state);
        }
        let cols = std::mem::take(&mut self.colliders);
        let held = RefCell::new(std::mem::take(&mut self.held));
        let velocity_terms = self.velocity_terms();
        let (mut hits, mut killed) = (0, Vec::new());
        let mut map =
            |mass: &Mass, step: ode::Span<f64>, first: usize, before: &[f64], after: &mut [f64]| {
                let forces = contact::Forces {
                    velocity_terms: &velocity_terms,
                    mass,
                };
                let mut tally = contact::Tally {
                    impacts: 0,
                    killed: &mut killed,
                };
                let (h, t) = (step.h, &mut tally);
                // An implicit method hands over the whole state (first = 0).
                let changed = if implicit {
                    held.borrow_mut()
                        .after_step(&cols, forces, h, before, after, t)
                } else {
                    contact::step_tile(&cols, forces, first, h, before, after, t)
                };
                hits += tally.impacts;
                changed
            };
        let r = self.integrate(t0, t1, Some(&mut map), implicit.then_some(&held));
        self.colliders = cols;
        self.held = held.into_inner();
        r?;
        self.hits += hits;
        Ok(killed)
    }

    /// The closed forms of the forces that depend on the velocity (drag, wind,
    /// vortex), which the contacts use to follow a force's change at an impact. A force
    /// without a closed form that depends on the velocity is not followed (the bounce
    /// error then falls as h, not h², in the step).
    fn velocity_terms(&self) -> Vec<forces::Closed> {
        let forms = self.sys.forces.iter().filter_map(|f| f.closed_form());
        forms.filter(|c| c.uses_velocity()).collect()
    }

    /// Removes the particles listed (in any order, perhaps more than once).
    fn remove(&mut self, mut killed: Vec<usize>) {
        if !killed.is_empty() {
            killed.sort_unstable();
            killed.dedup();
            self.sys.retain(|_, i| killed.binary_search(&i).is_err());
            self.held = Held::default();
        }
    }

    /// Exact contacts over [t0, t1]: each arrival at a surface is an event of `ode`
    /// (located on the method's dense output, the state changed there and the
    /// integration restarted); a particle that stops bouncing rests on the surface, its
    /// events switched off and its steps held there by the after-step map, until the
    /// net force pulls it away. Returns the particles that touched a `kill` collider.
    fn advance_exact(&mut self, t0: f64, t1: f64) -> Result<Vec<usize>, SolveError> {
        let y0 = self.sys.state.clone();
        let velocity_terms = self.velocity_terms();
        let (deriv, _) = self.sys.deriv();
        let mass = deriv.mass;
        let n = y0.len() / 6;
        let cols = &self.colliders;
        let forces = contact::Forces {
            velocity_terms: &velocity_terms,
            mass,
        };
        // The collider each particle rests on (its index + 1; 0: none).
        let resting: Vec<Cell<usize>> = y0
            .chunks_exact(6)
            .map(|p| {
                Cell::new(
                    cols.iter()
                        .position(|c| contact::resting_on(c, p))
                        .map_or(0, |c| c + 1),
                )
            })
            .collect();
        let resting = &resting[..];
        let hits = Cell::new(0usize);
        let killed = RefCell::new(Vec::new());
        let mut events: Vec<ode::Event<'_, f64, Vec<f64>>> = Vec::with_capacity(n * cols.len());
        for (ci, c) in cols.iter().enumerate() {
            for i in 0..n {
                let (hits, killed) = (&hits, &killed);
                events.push(
                    ode::Event::new(move |_t, x: &Vec<f64>| {
                        if resting[i].get() == ci + 1 {
                            return 1.0;
                        }
                        c.h([x[6 * i], x[6 * i + 1], x[6 * i + 2]])
                    })
                    .direction(ode::Direction::Falling)
                    .action(move |_t, x: &mut Vec<f64>| {
                        hits.set(hits.get() + 1);
                        let p = &mut x[6 * i..6 * i + 6];
                        if c.on_hit == collide::OnHit::Kill {
                            killed.borrow_mut().push(i);
                        } else {
                            // Located just inside (put on the surface, then respond)
                            // or on it.
                            if !c.resolve(p) {
                                c.respond(p);
                            }
                            if contact::resting_on(c, p) {
                                resting[i].set(ci + 1);
                            }
                        }
                        ode::EventAction::Continue
                    }),
                );
            }
        }
        let hold = move |step: ode::Span<f64>, _: usize, before: &[f64], after: &mut [f64]| {
            let mut changed = false;
            for (i, rest) in resting.iter().enumerate() {
                let (b, a) = (&before[6 * i..6 * i + 6], &mut after[6 * i..6 * i + 6]);
                let Some(ci) = rest.get().checked_sub(1) else {
                    // What the events did not catch (a particle that started inside)
                    // is projected, as in projection mode.
                    for (ci, c) in cols.iter().enumerate() {
                        if c.on_hit != collide::OnHit::Kill && c.resolve(a) {
                            changed = true;
                            if contact::resting_on(c, a) {
                                rest.set(ci + 1);
                            }
                        }
                    }
                    continue;
                };
                let on = std::slice::from_ref(&cols[ci]);
                changed |= contact::step_particle(on, forces, i, step.h, b, a) != Outcome::Free;
                if !contact::resting_on(&cols[ci], a) {
                    rest.set(0);
                }
            }
            changed
        };
        let mut problem = ode::Problem::second_order(deriv, t0, t1, y0)
            .events(events)
            .after_step(hold);
        let sol = ode::solve(&mut problem, self.method, &self.opts).map_err(|f| f.error)?;
        drop(problem);
        self.hits += hits.get();
        let y = sol.y.into_iter().next_back().unwrap_or_default();
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(SolveError::NonFiniteState {
                t: t1,
                index: i,
                h: self.h,
            });
        }
        self.sys.state = y;
        Ok(killed.into_inner())
    }
}
