//! The built-in local forces as objects: each is its closed form ([`Closed`]) with a
//! name, and the expression field, the one local force without a closed form.

use super::{Closed, Force};
use crate::{error, Mass, ParticleError};

/// `impl Force` for a built-in local force: its scene name and its closed form, from
/// which the trait's defaults derive the rest (accumulation, velocity use, potential).
/// Given fields, it also declares the force as a plain struct that a scene's `[[force]]`
/// table deserialises into (unknown keys refused).
macro_rules! closed_force {
    ($ty:ident, $name:literal, |$s:ident| $closed:expr) => {
        impl Force for $ty {
            fn name(&self) -> &'static str {
                $name
            }
            fn closed_form(&self) -> Option<Closed> {
                let $s = self;
                Some($closed)
            }
        }
    };
    (
        $(#[$doc:meta])* $ty:ident, $name:literal,
        { $($(#[$fdoc:meta])* $field:ident: $fty:ty),+ $(,)? },
        |$s:ident| $closed:expr
    ) => {
        $(#[$doc])*
        #[derive(Debug, Clone)]
        #[cfg_attr(feature = "scene", derive(serde::Deserialize), serde(deny_unknown_fields))]
        pub struct $ty {
            $($(#[$fdoc])* pub $field: $fty),+
        }
        closed_force!($ty, $name, |$s| $closed);
    };
}

closed_force!(
    /// Constant acceleration g (down for sand, up for smoke): f = m g, V = −m g·x.
    Gravity, "gravity",
    {
        /// The acceleration.
        g: [f64; 3],
    },
    |s| Closed::Gravity(s.g)
);

closed_force!(
    /// Linear drag f = −k v (the lecture's viscous drag).
    Drag, "drag",
    {
        /// Coefficient k.
        k: f64,
    },
    |s| Closed::Drag(s.k)
);

closed_force!(
    /// Quadratic drag f = −k |v| v (turbulent air).
    QuadraticDrag, "quadratic-drag",
    {
        /// Coefficient k.
        k: f64,
    },
    |s| Closed::QuadraticDrag(s.k)
);

closed_force!(
    /// Wind: drag towards the air's velocity, f = −k (v − w).
    Wind, "wind",
    {
        /// Air velocity w.
        velocity: [f64; 3],
        /// Coefficient k.
        k: f64,
    },
    |s| Closed::Wind { velocity: s.velocity, k: s.k }
);

closed_force!(
    /// Point attractor (strength > 0) or repeller (< 0) with inverse-square falloff and
    /// softening: f = s m (c − x) / (|c − x|² + ε²)^{3/2}, V = −s m / sqrt(|c − x|² + ε²).
    Attractor, "attractor",
    {
        /// Centre.
        center: [f64; 3],
        /// Strength s.
        strength: f64,
        /// Softening length ε (0 in a scene that does not give it).
        #[cfg_attr(feature = "scene", serde(default))]
        softening: f64,
    },
    |s| Closed::Attractor {
        center: s.center,
        strength: s.strength,
        softening2: s.softening * s.softening,
    }
);

/// Vortex about an axis: f = m ω (â × v), a swirl that turns velocities about the axis
/// without doing work (the force a magnetic field exerts on a charge), so particles
/// circle the axis at angular speed ω.
#[derive(Debug, Clone)]
pub struct Vortex {
    axis: [f64; 3],
    strength: f64,
}

impl Vortex {
    /// A vortex about `axis` (any length but zero; it is normalised) at angular speed
    /// `strength` (the sense follows the right-hand rule about −â).
    pub fn new(axis: [f64; 3], strength: f64) -> Result<Self, ParticleError> {
        Ok(Self {
            axis: error::direction(axis, "vortex.axis")?,
            strength: error::check(strength, strength.is_finite(), "vortex.strength", "finite")?,
        })
    }
    /// The unit axis â.
    pub fn axis(&self) -> [f64; 3] {
        self.axis
    }
}

closed_force!(Vortex, "vortex", |s| Closed::Vortex {
    axis: s.axis,
    strength: s.strength,
});

/// A force field given as a function of position and time, F(t, x) (a scene's `field`
/// force, an expression of x, y, z and t per component). With `acceleration` the field
/// is an acceleration and the force m·F.
pub struct Field {
    /// F(t, [x, y, z]).
    pub f: Box<dyn Fn(f64, [f64; 3]) -> [f64; 3] + Send>,
    /// Whether F is an acceleration (else a force).
    pub acceleration: bool,
}

impl Force for Field {
    fn name(&self) -> &'static str {
        "field"
    }
    fn is_local(&self) -> bool {
        true
    }
    fn uses_velocity(&self) -> bool {
        false
    }
    fn add(&mut self, t: f64, first: usize, x: &[f64], mass: &Mass, f: &mut [f64]) {
        for (i, (f, p)) in f.chunks_exact_mut(3).zip(x.chunks_exact(6)).enumerate() {
            let a = (self.f)(t, [p[0], p[1], p[2]]);
            let m = if self.acceleration {
                mass.of(first + i)
            } else {
                1.0
            };
            for k in 0..3 {
                f[k] += m * a[k];
            }
        }
    }
}
