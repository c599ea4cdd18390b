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
//!     .bounds([-10.0, -1.0, -10.0], [10.0, 20.0, 10.0])?;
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
pub mod cloth;
pub mod collide;
pub mod contact;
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

mod deriv;
mod held;
mod simulation;
mod system;
mod vec3;

pub use error::ParticleError;
pub use simulation::{Contacts, Passes, Simulation};
pub use system::{Mass, ParticleSystem};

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

/// The most particles `max_particles` may be raised to: 2·10⁷ particles take about
/// 1 GB of state, and a step's stages and forces several times that. A larger request
/// is refused when the scene is read, rather than ending in an out-of-memory abort
/// part-way through a frame; [`Simulation::with_max_particles`] holds to it as well.
pub const MAX_PARTICLES_CEILING: usize = 20_000_000;
