//! # particles — particle systems on top of `ode`
//!
//! The lecture's particle system (Witkin & Baraff): positions and velocities stacked into
//! one state vector of 6 numbers a particle (x, y, z, vx, vy, vz), a derivative assembled
//! from force objects (clear the accumulators, let each force add its part, divide by
//! mass), and any `ode` method to integrate it, explicit, implicit or symplectic (the
//! state tells the symplectic methods where positions and velocities sit through
//! [`ode::SecondOrder::second_order_block`]).
//!
//! A system carries only what it uses: the state and the forces; mass is one number
//! unless a column of masses is given; colliders add a pass only when present.
//!
//! A ball under gravity, one frame of a second:
//!
//! ```
//! use particles::{forces::Gravity, ParticleSystem, Simulation};
//! let mut sys = ParticleSystem::new(vec![0.0, 10.0, 0.0, 1.0, 0.0, 0.0]);
//! sys.add_force(Gravity { g: [0.0, -9.81, 0.0] });
//! let mut sim = Simulation::new(sys, ode::Method::by_name("velocity-verlet")?, 1e-3)?;
//! sim.frame(1.0)?;
//! let y = sim.system().state()[1];
//! assert!((y - (10.0 - 0.5 * 9.81)).abs() < 1e-9);
//! # Ok::<(), particles::ParticleError>(())
//! ```
//!
//! The fountain scene built in code (`examples/fountain.rs`; the same particles, to the
//! bit, as `scenes/fountain.toml`): an emitter, gravity, drag and a ground plane, and
//! [`Simulation::frame`] doing everything a frame does (emit, integrate, collide, age,
//! kill):
//!
//! ```
//! use particles::{collide::Collider, emit::{EmitShape, Emitter}, forces::{Drag, Gravity}};
//! use particles::{ParticleSystem, Simulation};
//! let mut sys = ParticleSystem::new(Vec::new());
//! sys.add_force(Gravity { g: [0.0, -9.81, 0.0] });
//! sys.add_force(Drag { k: 0.05 });
//! let euler = ode::Method::by_name("symplectic-euler")?;
//! let mut sim = Simulation::new(sys, euler, 1.0 / 120.0)?
//!     .seed(1)
//!     .bounds([-10.0, -1.0, -10.0], [10.0, 20.0, 10.0]);
//! sim.add_emitter(
//!     Emitter::point([0.0; 3], 300.0, 8.0, [0.0, 1.0, 0.0], 3.0)
//!         .shape(EmitShape::Disc { radius: 0.1 })
//!         .variance(30.0, 1.0, 0.5)
//!         .spread_degrees(15.0),
//! )?;
//! sim.add_collider(Collider::plane([0.0; 3], [0.0, 1.0, 0.0], 0.5, 0.2)?);
//! for _ in 0..30 {
//!     sim.frame(1.0 / 30.0)?;
//! }
//! assert!(sim.system().len() > 250);
//! # Ok::<(), particles::ParticleError>(())
//! ```
#![deny(missing_docs)]

pub mod barnes_hut;
pub mod collide;
pub mod emit;
pub mod error;
pub mod flock;
pub mod forces;
pub mod init;
pub mod pair;
mod par;
#[cfg(feature = "render")]
pub mod render;
#[cfg(feature = "scene")]
pub mod scene;
pub mod view;

pub use error::ParticleError;

use collide::Collider;
use emit::{Birth, Emitter, Rng};
use forces::Force;
use ode::{Method, Options, SecondOrder, SolveError, Stepper, System};

/// Numbers per particle in the state handed to `ode`: x, y, z, vx, vy, vz.
pub const STATE_PER_PARTICLE: usize = 6;

/// Length of the stacked state of `n` particles.
///
/// ```
/// assert_eq!(particles::state_len(10), 60);
/// ```
pub const fn state_len(n: usize) -> usize {
    n * STATE_PER_PARTICLE
}

/// Particle masses: one value for all, or a column.
#[derive(Debug, Clone, PartialEq)]
pub enum Mass {
    /// Every particle has this mass (no column is stored).
    Uniform(f64),
    /// One mass a particle.
    PerParticle(Vec<f64>),
}

impl Mass {
    /// Mass of particle i.
    #[inline]
    pub fn of(&self, i: usize) -> f64 {
        match self {
            Mass::Uniform(m) => *m,
            Mass::PerParticle(v) => v[i],
        }
    }
}

/// The particles' state, the forces on them, and the columns a scene asked for.
pub struct ParticleSystem {
    state: Vec<f64>,
    mass: Mass,
    forces: Vec<Box<dyn Force>>,
    /// The forces' closed forms, when every force has one (the one-pass derivative).
    closed: Option<Vec<forces::Closed>>,
    acc: Vec<f64>,
    /// Stable ids, only once particles are born or die (else the index is the id).
    ids: Option<Vec<u64>>,
    next_id: u64,
    /// Age and lifetime columns, only with emitters.
    age: Option<Vec<f64>>,
    lifetime: Option<Vec<f64>>,
    /// Colour column (current RGB, start RGB, end RGB), only when an emitter has colour.
    colour: Option<Vec<[f64; 9]>>,
    /// Size column (current, start, end), only when an emitter has a size.
    size: Option<Vec<[f64; 3]>>,
    /// Pinned particles (they do not move), only when a scene pins one.
    pinned: Option<Vec<bool>>,
}

impl ParticleSystem {
    /// Particles from their stacked state (6 numbers each), unit mass, no forces.
    pub fn new(state: Vec<f64>) -> Self {
        let n = state.len() / 6;
        Self {
            state,
            mass: Mass::Uniform(1.0),
            forces: Vec::new(),
            closed: Some(Vec::new()),
            acc: vec![0.0; 3 * n],
            ids: None,
            next_id: n as u64,
            age: None,
            lifetime: None,
            colour: None,
            size: None,
            pinned: None,
        }
    }

    /// Stable id of particle i (its index until births or deaths happen).
    pub fn id(&self, i: usize) -> u64 {
        self.ids.as_ref().map_or(i as u64, |v| v[i])
    }
    /// Ages, if the system has lifetimes.
    pub fn ages(&self) -> Option<&[f64]> {
        self.age.as_deref()
    }
    /// Lifetimes, if the system has them.
    pub fn lifetimes(&self) -> Option<&[f64]> {
        self.lifetime.as_deref()
    }
    /// Names of the per-particle columns beyond the 6N state (for output and for the
    /// "only what it needs" check).
    pub fn columns(&self) -> Vec<&'static str> {
        let mut c = Vec::new();
        if matches!(self.mass, Mass::PerParticle(_)) {
            c.push("mass");
        }
        if self.ids.is_some() {
            c.push("id");
        }
        if self.age.is_some() {
            c.push("age");
        }
        if self.lifetime.is_some() {
            c.push("lifetime");
        }
        if self.colour.is_some() {
            c.extend(["r", "g", "b"]);
        }
        if self.size.is_some() {
            c.push("size");
        }
        if self.pinned.is_some() {
            c.push("pinned");
        }
        c
    }

    /// Size of particle i, if the system has a size column.
    pub fn size(&self, i: usize) -> Option<f64> {
        self.size.as_ref().map(|s| s[i][0])
    }
    /// Colour of particle i, if the system has a colour column.
    pub fn colour(&self, i: usize) -> Option<[f64; 3]> {
        self.colour.as_ref().map(|c| [c[i][0], c[i][1], c[i][2]])
    }

    fn ensure_life_columns(&mut self) {
        let n = self.len();
        if self.ids.is_none() {
            self.ids = Some((0..n as u64).collect());
        }
        if self.age.is_none() {
            self.age = Some(vec![0.0; n]);
            self.lifetime = Some(vec![f64::INFINITY; n]);
        }
    }

    /// Adds a newborn particle (creates the id, age and lifetime columns on first use).
    pub fn spawn(&mut self, b: &Birth) {
        self.ensure_life_columns();
        self.state.extend_from_slice(&b.state);
        if let Mass::PerParticle(v) = &mut self.mass {
            v.push(v.last().copied().unwrap_or(1.0));
        }
        if let Some(ids) = &mut self.ids {
            ids.push(self.next_id);
        }
        self.next_id += 1;
        if let (Some(a), Some(l)) = (&mut self.age, &mut self.lifetime) {
            a.push(0.0);
            l.push(b.lifetime);
        }
        if b.colour.is_some() && self.colour.is_none() {
            let n = self.len() - 1;
            self.colour = Some(vec![[1.0; 9]; n]);
        }
        if let Some(c) = &mut self.colour {
            let (s0, s1) = b.colour.unwrap_or(([1.0; 3], [1.0; 3]));
            c.push([
                s0[0], s0[1], s0[2], s0[0], s0[1], s0[2], s1[0], s1[1], s1[2],
            ]);
        }
        if b.size.is_some() && self.size.is_none() {
            let n = self.len() - 1;
            self.size = Some(vec![[1.0; 3]; n]);
        }
        if let Some(s) = &mut self.size {
            let (a, e) = b.size.unwrap_or((1.0, 1.0));
            s.push([a, a, e]);
        }
        if let Some(p) = &mut self.pinned {
            p.push(false);
        }
    }

    /// Keeps the particles for which `keep(i)` holds, compacting every column in order
    /// (ids stay with their particles). Returns how many were removed.
    pub fn retain(&mut self, keep: impl Fn(&Self, usize) -> bool) -> usize {
        let n = self.len();
        let flags: Vec<bool> = (0..n).map(|i| keep(self, i)).collect();
        let removed = flags.iter().filter(|k| !**k).count();
        if removed == 0 {
            return 0;
        }
        if self.ids.is_none() {
            self.ids = Some((0..n as u64).collect());
        }
        let mut w = 0;
        for i in 0..n {
            if flags[i] {
                if w != i {
                    self.state.copy_within(6 * i..6 * i + 6, 6 * w);
                    if let Mass::PerParticle(v) = &mut self.mass {
                        v[w] = v[i];
                    }
                    for col in [&mut self.age, &mut self.lifetime].into_iter().flatten() {
                        col[w] = col[i];
                    }
                    if let Some(ids) = &mut self.ids {
                        ids[w] = ids[i];
                    }
                    if let Some(c) = &mut self.colour {
                        c[w] = c[i];
                    }
                    if let Some(s) = &mut self.size {
                        s[w] = s[i];
                    }
                    if let Some(p) = &mut self.pinned {
                        p[w] = p[i];
                    }
                }
                w += 1;
            }
        }
        self.state.truncate(6 * w);
        if let Mass::PerParticle(v) = &mut self.mass {
            v.truncate(w);
        }
        for col in [&mut self.age, &mut self.lifetime].into_iter().flatten() {
            col.truncate(w);
        }
        if let Some(ids) = &mut self.ids {
            ids.truncate(w);
        }
        if let Some(c) = &mut self.colour {
            c.truncate(w);
        }
        if let Some(s) = &mut self.size {
            s.truncate(w);
        }
        if let Some(p) = &mut self.pinned {
            p.truncate(w);
        }
        // Forces that name particles by index follow them, and springs that lost an end
        // break. Without forces that do, nothing is built.
        if self.forces.iter().any(|f| f.closed_form().is_none()) {
            let mut next = 0;
            let map: Vec<usize> = flags
                .iter()
                .map(|&k| {
                    if k {
                        next += 1;
                        next - 1
                    } else {
                        usize::MAX
                    }
                })
                .collect();
            let before = self.forces.len();
            self.forces.retain_mut(|f| f.reindex(&map));
            if self.forces.len() != before {
                self.closed = self.forces.iter().map(|f| f.closed_form()).collect();
            }
        }
        removed
    }
    /// Pins particle i: it keeps its position and does not move (a rope's anchor). Adds
    /// the `pinned` column on first use. Its velocity is set to zero.
    pub fn pin(&mut self, i: usize) {
        let n = self.len();
        if i < n {
            self.pinned.get_or_insert_with(|| vec![false; n])[i] = true;
            self.state[6 * i + 3..6 * i + 6].fill(0.0);
        }
    }
    /// Whether particle i is pinned.
    pub fn is_pinned(&self, i: usize) -> bool {
        self.pinned.as_ref().is_some_and(|p| p[i])
    }
    /// Reserves `k` ids (for particles kept outside the state, such as procedural
    /// ones), so that particles born later do not reuse them.
    pub fn reserve_ids(&mut self, k: usize) {
        self.next_id += k as u64;
    }
    /// Sets the masses.
    pub fn with_mass(mut self, mass: Mass) -> Self {
        self.mass = mass;
        self
    }
    /// Adds a force object.
    pub fn add_force(&mut self, f: impl Force + 'static) {
        match (&mut self.closed, f.closed_form()) {
            (Some(c), Some(cf)) => c.push(cf),
            (c, _) => *c = None,
        }
        self.forces.push(Box::new(f));
    }
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.state.len() / 6
    }
    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.state.is_empty()
    }
    /// The stacked state.
    pub fn state(&self) -> &[f64] {
        &self.state
    }
    /// The stacked state, mutably (e.g. to set initial conditions).
    pub fn state_mut(&mut self) -> &mut [f64] {
        &mut self.state
    }
    /// The masses.
    pub fn mass(&self) -> &Mass {
        &self.mass
    }
    /// Names of the forces, in order.
    pub fn force_names(&self) -> Vec<&'static str> {
        self.forces.iter().map(|f| f.name()).collect()
    }
    /// Kinetic energy Σ ½ m |v|².
    pub fn kinetic(&self) -> f64 {
        (0..self.len())
            .map(|i| {
                let v = &self.state[6 * i + 3..6 * i + 6];
                0.5 * self.mass.of(i) * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            })
            .sum()
    }
    /// Potential energy of the conservative forces present.
    pub fn potential(&self) -> f64 {
        self.forces
            .iter()
            .filter_map(|f| f.potential(&self.state, &self.mass))
            .sum()
    }
    /// Total momentum Σ m v.
    pub fn momentum(&self) -> [f64; 3] {
        let mut p = [0.0; 3];
        for i in 0..self.len() {
            for (k, pk) in p.iter_mut().enumerate() {
                *pk += self.mass.of(i) * self.state[6 * i + 3 + k];
            }
        }
        p
    }
}

/// The derivative of a particle system, lent to `ode` for one integration interval.
struct Deriv<'a> {
    forces: &'a mut [Box<dyn Force>],
    pinned: &'a Option<Vec<bool>>,
    closed: &'a Option<Vec<forces::Closed>>,
    mass: &'a Mass,
    acc: &'a mut Vec<f64>,
}

impl Deriv<'_> {
    /// The lecture's derivative on the particles `first..` held in `x`: clear the force
    /// accumulators, let each force add its part, divide by mass.
    fn eval(&mut self, t: f64, first: usize, x: &[f64], dx: &mut [f64]) {
        self.eval_free(t, first, x, dx);
        if let Some(p) = self.pinned {
            for (d, _) in dx
                .chunks_exact_mut(6)
                .zip(&p[first..])
                .filter(|(_, pinned)| **pinned)
            {
                d.fill(0.0);
            }
        }
    }

    /// [`Deriv::eval`] before pinned particles are held still.
    fn eval_free(&mut self, t: f64, first: usize, x: &[f64], dx: &mut [f64]) {
        if let Some(closed) = self.closed {
            // Every force in closed form: summed in registers and L1, in the order of the
            // accumulator path below, so both give the same bits.
            let mut sink = |i: usize, d: &[f64]| dx[6 * i..6 * i + 6].copy_from_slice(d);
            forces::closed_each(closed, first, x, self.mass, None, &mut sink);
            return;
        }
        let n = x.len() / 6;
        if self.acc.len() < 3 * n {
            // Only after births, between integration intervals.
            self.acc.resize(3 * n, 0.0);
        }
        let acc = &mut self.acc[..3 * n];
        par::fill(acc, |_| 0.0);
        for f in self.forces.iter_mut() {
            f.add(t, first, x, self.mass, acc);
        }
        divide_by_mass(dx, x, acc, self.mass, first);
    }
}

/// dx = [v, f/m] per particle from the states `x` and the summed forces `acc` of the
/// particles `first..`.
#[inline]
fn divide_by_mass(dx: &mut [f64], x: &[f64], acc: &[f64], mass: &Mass, first: usize) {
    // Particle by particle, in parallel for large systems (one thread per particle,
    // the same arithmetic: the same bits on any thread count).
    let inv_uniform = match mass {
        Mass::Uniform(m) => 1.0 / m,
        Mass::PerParticle(_) => 0.0,
    };
    par::for_each_block(dx, 6, |i, d| {
        let inv = match mass {
            Mass::Uniform(_) => inv_uniform,
            Mass::PerParticle(v) => 1.0 / v[first + i],
        };
        for k in 0..3 {
            d[k] = x[6 * i + 3 + k];
            d[3 + k] = acc[3 * i + k] * inv;
        }
    });
}

impl System<f64, Vec<f64>> for Deriv<'_> {
    fn rhs(&mut self, t: f64, x: &Vec<f64>, dx: &mut Vec<f64>) {
        self.eval(t, 0, x, dx);
    }
}

impl SecondOrder<f64, Vec<f64>> for Deriv<'_> {
    fn second_order_block(&self) -> Option<usize> {
        Some(6)
    }
    fn is_blockwise(&self) -> bool {
        self.closed.is_some() || self.forces.iter().all(|f| f.is_local())
    }
    fn rhs_blocks(&mut self, t: f64, first: usize, x: &[f64], dx: &mut [f64]) {
        self.eval(t, first, x, dx);
    }
    fn rhs_blocks_each<G: ode::BlockSink<f64>>(
        &mut self,
        t: f64,
        first: usize,
        x: &[f64],
        scratch: &mut [f64],
        mut each: G,
    ) {
        match self.closed {
            // The last force's loop hands each particle's derivative straight to `each`,
            // which fuses its update into that loop (`forces::closed_each`).
            Some(closed) => {
                let pinned = self.pinned.as_deref();
                forces::closed_each(closed, first, x, self.mass, pinned, &mut each);
            }
            None => {
                let f = &mut scratch[..x.len()];
                self.eval(t, first, x, f);
                f.chunks_exact(6)
                    .enumerate()
                    .for_each(|(i, d)| each.put(i, d));
            }
        }
    }
    fn acceleration_ignores_velocity(&self) -> bool {
        self.forces.iter().all(|f| !f.uses_velocity())
    }
}

/// How collisions are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contacts {
    /// After each integration interval, particles found inside a collider are projected
    /// back to its surface and their velocity responds (cheap, O(h) in the contact time).
    Projection,
    /// Contact times located exactly by `ode`'s event search (one event per particle and
    /// collider), the state changed there and the integration restarted.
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

/// `v` scaled to length 1, or None if it is zero or not finite. Scaled by its largest
/// component first, so that lengths beyond f64's range (a normal of 1e200 or 1e-300)
/// neither overflow to a zero vector nor underflow to "zero".
pub(crate) fn unit(v: [f64; 3]) -> Option<[f64; 3]> {
    let m = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(m > 0.0 && m.is_finite()) {
        return None;
    }
    let w = v.map(|x| x / m);
    let l = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    Some(w.map(|x| x / l))
}

/// The most particles emitters may bring a [`Simulation`] to, and a scene may hold,
/// unless raised: about 50 MB of state, which a run on a small machine can afford
/// several copies of.
pub const DEFAULT_MAX_PARTICLES: usize = 1_000_000;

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
        if sys.state.len() % 6 != 0 {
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
        for f in &sys.forces {
            if let Some(i) = f.max_index().filter(|&i| i >= n) {
                return Err(ParticleError::invalid(
                    f.name(),
                    format!("names particle {i}, beyond the {n} of the state"),
                ));
            }
        }
        let mut opts = if method.is_adaptive() {
            let mut o = Options::tol(1e-8, 1e-10);
            o.h0 = Some(h);
            o
        } else {
            Options::fixed(h)
        };
        opts.event_tol = 1e-14;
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
    /// `InvalidOption { name: "max_particles" }` before any is allocated.
    pub fn with_max_particles(mut self, n: usize) -> Self {
        self.max_particles = n;
        self
    }
    /// Seeds every random draw.
    pub fn seed(mut self, seed: u64) -> Self {
        self.rng = Rng::new(seed);
        self
    }
    /// Particles leaving this box die.
    pub fn bounds(mut self, lo: [f64; 3], hi: [f64; 3]) -> Self {
        self.bounds = Some((lo, hi));
        self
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
        }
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
            let bounds = self.bounds;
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
        }
        Ok(())
    }
    /// Adaptive tolerances (for adaptive methods).
    pub fn with_tolerances(mut self, rtol: f64, atol: f64) -> Self {
        self.opts.rtol = rtol;
        self.opts.atol = ode::Atol::Scalar(atol);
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
    /// The fixed step.
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// Integrates from t0 to t1 with the kept stepper (made on first use, or anew when
    /// births or deaths changed the particle count). The state moves into the stepper
    /// and back without a copy. On failure the state is the last finite one reached and
    /// `t` its time. `post` is handed to [`Stepper::integrate_swap_then`].
    fn integrate(
        &mut self,
        t0: f64,
        t1: f64,
        post: Option<&mut ode::BlockMap<'_, f64>>,
    ) -> Result<(), SolveError> {
        let ParticleSystem {
            forces,
            closed,
            mass,
            acc,
            state,
            pinned,
            ..
        } = &mut self.sys;
        let mut deriv = Deriv {
            forces,
            pinned,
            closed,
            mass,
            acc,
        };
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
        let result = st.integrate_swap_then(&mut deriv, t0, state, t1, post);
        self.t = st.t();
        result
    }

    /// The speed a particle resting on a surface gains over an interval dt, about
    /// |g|·dt: a bounce slower than twice that is resting contact, not a bounce.
    fn resting_gain(&self, dt: f64) -> f64 {
        let mut a = [0.0; 3];
        for f in &self.sys.forces {
            if let Some(g) = f.uniform_acceleration() {
                (0..3).for_each(|k| a[k] += g[k]);
            }
        }
        (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt() * dt.abs()
    }

    /// Integrates over `dt` with the contacts (the middle of [`Simulation::frame`]). A
    /// non-finite state ends with a typed error; the state is then the last finite one
    /// (with contact events: the frame's start).
    fn advance(&mut self, dt: f64) -> Result<(), SolveError> {
        if self.sys.is_empty() || dt == 0.0 {
            self.t += dt;
            return Ok(());
        }
        let t0 = self.t;
        let t1 = t0 + dt;
        let exact = self.contacts == Contacts::Exact && !self.colliders.is_empty();
        if !exact && self.colliders.is_empty() {
            self.integrate(t0, t1, None)?;
        }
        if exact {
            let y0 = self.sys.state.clone();
            let ParticleSystem {
                forces,
                closed,
                mass,
                acc,
                pinned,
                ..
            } = &mut self.sys;
            let deriv = Deriv {
                forces,
                pinned,
                closed,
                mass,
                acc,
            };
            self.passes.collision += 1;
            let n = y0.len() / 6;
            let cols = &self.colliders;
            let hits = std::cell::Cell::new(0usize);
            // Particles that touched a `kill` collider: removed once the interval ends.
            let killed = std::cell::RefCell::new(Vec::new());
            let mut events: Vec<ode::Event<'_, f64, Vec<f64>>> = Vec::new();
            for (ci, c) in cols.iter().enumerate() {
                for i in 0..n {
                    let (hits, killed) = (&hits, &killed);
                    events.push(
                        ode::Event::new(move |_t, x: &Vec<f64>| {
                            c.h([x[6 * i], x[6 * i + 1], x[6 * i + 2]])
                        })
                        .direction(ode::Direction::Falling)
                        .action(move |_t, x: &mut Vec<f64>| {
                            hits.set(hits.get() + 1);
                            if cols[ci].on_hit == collide::OnHit::Kill {
                                killed.borrow_mut().push(i);
                            } else {
                                cols[ci].respond(&mut x[6 * i..6 * i + 6]);
                            }
                            ode::EventAction::Continue
                        }),
                    );
                }
            }
            let mut problem = ode::Problem::second_order(deriv, t0, t1, y0).events(events);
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
            let mut killed = killed.into_inner();
            if !killed.is_empty() {
                killed.sort_unstable();
                self.sys.retain(|_, i| killed.binary_search(&i).is_err());
            }
        }
        if !exact && !self.colliders.is_empty() {
            // Projection contacts, applied to the end state of the interval a tile at a
            // time as the integration hands the tiles over.
            let gain = self.resting_gain(dt);
            let cols = std::mem::take(&mut self.colliders);
            let (mut hits, mut killed) = (0, Vec::new());
            let mut pass = |first: usize, tile: &mut [f64]| {
                for c in &cols {
                    let kill = c.on_hit == collide::OnHit::Kill;
                    let rest = c.rest_speed.max(2.0 * gain);
                    hits += c.resolve_all(tile, rest, |i| {
                        if kill {
                            killed.push(first + i);
                        }
                    });
                }
            };
            let r = self.integrate(t0, t1, Some(&mut pass));
            self.colliders = cols;
            r?;
            self.passes.collision += 1;
            self.hits += hits;
            if !killed.is_empty() {
                // Several colliders, or tiles, may list a particle out of order or twice.
                killed.sort_unstable();
                killed.dedup();
                self.sys.retain(|_, i| killed.binary_search(&i).is_err());
            }
        }
        self.t = t1;
        Ok(())
    }
}
