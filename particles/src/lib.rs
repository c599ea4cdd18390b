//! # particles — particle systems on top of `ode` (skeleton)
//!
//! This crate will stack particle positions and velocities into one 6N state vector,
//! assemble the derivative from force objects and integrate it with any `ode` method
//! (the particles issue in the tracker). Until then it only fixes the layout the lecture prescribes.
#![deny(missing_docs)]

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
