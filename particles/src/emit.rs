//! Emitters after Reeves (1983): particles are born at a shape, with rate, speed,
//! direction cone and lifetime each drawn as mean ± variance, from a seeded generator
//! so that the same seed gives the same particles.

use crate::error::{self, ParticleError};

/// A value drawn as `mean + u·variance`, u uniform in [−1, 1] (Reeves' convention).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Mean.
    pub mean: f64,
    /// Half-width of the uniform spread.
    pub variance: f64,
}

impl Spread {
    /// A fixed value.
    pub fn fixed(v: f64) -> Self {
        Self {
            mean: v,
            variance: 0.0,
        }
    }
    /// One draw.
    pub fn draw(&self, rng: &mut Rng) -> f64 {
        self.mean + self.variance * (2.0 * rng.uniform() - 1.0)
    }
}

/// Where particles are born.
#[derive(Debug, Clone, PartialEq)]
pub enum EmitShape {
    /// At the centre.
    Point,
    /// Uniformly inside a ball.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// Uniformly inside an axis-aligned box of these half-extents.
    Box {
        /// Half-extents.
        half: [f64; 3],
    },
    /// Uniformly on a disc perpendicular to the emitter's direction.
    Disc {
        /// Radius.
        radius: f64,
    },
}

/// A particle emitter.
#[derive(Debug, Clone, PartialEq)]
pub struct Emitter {
    /// Birth shape.
    pub shape: EmitShape,
    /// Its centre.
    pub center: [f64; 3],
    /// Particles per second, drawn once per frame.
    pub rate: Spread,
    /// Bursts: (time, count), emitted in the frame that contains the time.
    pub bursts: Vec<(f64, usize)>,
    /// Initial speed.
    pub speed: Spread,
    /// Mean direction (normalised when drawing).
    pub direction: [f64; 3],
    /// Half-angle of the direction cone, degrees.
    pub spread_degrees: f64,
    /// Lifetime, seconds.
    pub lifetime: Spread,
    /// Colour at birth and at the end of life (RGB in [0, 1]), ramped linearly over
    /// each particle's life; `None`: the particles have no colour column.
    pub colour: Option<([f64; 3], [f64; 3])>,
    /// Variance of the birth colour: each channel gets uniform(−1, 1)·variance, clamped
    /// to [0, 1].
    pub colour_variance: f64,
    /// Size at birth (mean ± variance) and at the end of life (`None`: constant);
    /// `None`: the particles have no size column.
    pub size: Option<(Spread, Option<f64>)>,
    /// Fractional particle carried to the next frame.
    carry: f64,
}

/// A newborn particle: state (6 numbers) and lifetime.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Birth {
    /// x, y, z, vx, vy, vz.
    pub state: [f64; 6],
    /// Lifetime.
    pub lifetime: f64,
    /// Colour ramp (start, end), if the emitter has one.
    pub colour: Option<([f64; 3], [f64; 3])>,
    /// Size ramp (start, end), if the emitter has one.
    pub size: Option<(f64, f64)>,
}

impl Emitter {
    /// A point emitter with the given rate, speed, direction and lifetime (no spreads).
    pub fn point(
        center: [f64; 3], rate: f64, speed: f64, direction: [f64; 3], lifetime: f64,
    ) -> Self {
        Self {
            shape: EmitShape::Point,
            center,
            rate: Spread::fixed(rate),
            bursts: Vec::new(),
            speed: Spread::fixed(speed),
            direction,
            spread_degrees: 0.0,
            lifetime: Spread::fixed(lifetime),
            colour: None,
            colour_variance: 0.0,
            size: None,
            carry: 0.0,
        }
    }

    /// Births on `shape` instead of at the centre.
    pub fn shape(mut self, shape: EmitShape) -> Self {
        self.shape = shape;
        self
    }

    /// Uniform spreads (half-widths) of the rate, the speed and the lifetime.
    pub fn variance(mut self, rate: f64, speed: f64, lifetime: f64) -> Self {
        self.rate.variance = rate;
        self.speed.variance = speed;
        self.lifetime.variance = lifetime;
        self
    }

    /// Directions drawn uniformly in a cone of this half-angle about `direction`.
    pub fn spread_degrees(mut self, degrees: f64) -> Self {
        self.spread_degrees = degrees;
        self
    }

    /// Checks what the frame loop relies on: a non-zero direction, a rate ≥ 0, a
    /// lifetime > 0, shape sizes ≥ 0 and a size > 0. [`crate::Simulation::add_emitter`]
    /// calls it, so an emitter built in code is held to what a scene file is.
    pub fn validate(&self) -> Result<(), ParticleError> {
        error::direction(self.direction, "emitter direction")?;
        let sizes_ok = match self.shape {
            EmitShape::Point => true,
            EmitShape::Sphere { radius } | EmitShape::Disc { radius } => radius >= 0.0,
            EmitShape::Box { half } => half.iter().all(|v| *v >= 0.0),
        };
        if !sizes_ok {
            return Err(ParticleError::invalid(
                "emitter radius / extent",
                format!("radius and extent must be >= 0 (got {:?})", self.shape),
            ));
        }
        let l = self.lifetime.mean;
        error::check(l, !(l.is_nan() || l <= 0.0), "emitter lifetime", "> 0")?;
        let r = self.rate.mean;
        if !(r.is_finite() && r >= 0.0) {
            return Err(ParticleError::invalid("emitter rate", "must be >= 0"));
        }
        if let Some((sz, _)) = self.size {
            if !(sz.mean.is_finite() && sz.mean > 0.0) {
                return Err(ParticleError::invalid("emitter size", "must be > 0"));
            }
        }
        Ok(())
    }

    /// Appends the births of the frame [t, t + dt) to `out` and returns how many: the
    /// rate's draw (one per frame) with the fraction carried over from the last frame,
    /// plus the bursts inside the frame.
    ///
    /// `Err(count)`, with nothing drawn past the rate and nothing appended, when that
    /// count is more than `room` (`f64::INFINITY` for an infinite or NaN rate): a rate
    /// of 1e12 per second would otherwise fill the memory in one frame.
    pub fn emit(
        &mut self, t: f64, dt: f64, rng: &mut Rng, out: &mut Vec<Birth>, room: usize,
    ) -> Result<usize, f64> {
        let expected = self.rate.draw(rng).max(0.0) * dt + self.carry;
        let bursts = self
            .bursts
            .iter()
            .filter(|(tb, _)| *tb >= t && *tb < t + dt)
            .map(|b| b.1 as f64)
            .sum::<f64>();
        let total = expected.floor() + bursts;
        // Compared as floats, so that a huge or infinite rate cannot wrap or saturate
        // into a count that looks possible.
        if total.is_nan() || total > room as f64 {
            return Err(if total.is_nan() { f64::INFINITY } else { total });
        }
        self.carry = expected - expected.floor();
        let n = total as usize;
        let d = normalise(self.direction);
        let (u, w) = basis(d);
        for _ in 0..n {
            // Position.
            let off = match &self.shape {
                EmitShape::Point => [0.0; 3],
                EmitShape::Sphere { radius } => loop {
                    let p = [
                        2.0 * rng.uniform() - 1.0,
                        2.0 * rng.uniform() - 1.0,
                        2.0 * rng.uniform() - 1.0,
                    ];
                    if p[0] * p[0] + p[1] * p[1] + p[2] * p[2] <= 1.0 {
                        break [p[0] * radius, p[1] * radius, p[2] * radius];
                    }
                },
                EmitShape::Box { half } => [
                    half[0] * (2.0 * rng.uniform() - 1.0),
                    half[1] * (2.0 * rng.uniform() - 1.0),
                    half[2] * (2.0 * rng.uniform() - 1.0),
                ],
                EmitShape::Disc { radius } => {
                    let r = radius * rng.uniform().sqrt();
                    let a = std::f64::consts::TAU * rng.uniform();
                    let (c, s) = (r * a.cos(), r * a.sin());
                    [
                        c * u[0] + s * w[0],
                        c * u[1] + s * w[1],
                        c * u[2] + s * w[2],
                    ]
                }
            };
            // Direction uniformly within the cone (uniform in solid angle).
            let cmax = self.spread_degrees.to_radians().cos();
            let ct = 1.0 - rng.uniform() * (1.0 - cmax);
            let st = (1.0 - ct * ct).max(0.0).sqrt();
            let ph = std::f64::consts::TAU * rng.uniform();
            let dir = [0, 1, 2].map(|k| ct * d[k] + st * (ph.cos() * u[k] + ph.sin() * w[k]));
            let sp = self.speed.draw(rng);
            let life = self.lifetime.draw(rng).max(0.0);
            let colour = self.colour.map(|(c0, c1)| {
                if self.colour_variance > 0.0 {
                    let c = c0.map(|v| {
                        (v + self.colour_variance * (2.0 * rng.uniform() - 1.0)).clamp(0.0, 1.0)
                    });
                    (c, c1)
                } else {
                    (c0, c1)
                }
            });
            let size = self.size.map(|(s, end)| {
                let s0 = s.draw(rng).max(0.0);
                (s0, end.unwrap_or(s0))
            });
            out.push(Birth {
                state: [
                    self.center[0] + off[0],
                    self.center[1] + off[1],
                    self.center[2] + off[2],
                    sp * dir[0],
                    sp * dir[1],
                    sp * dir[2],
                ],
                lifetime: life,
                colour,
                size,
            });
        }
        Ok(n)
    }
}

fn normalise(v: [f64; 3]) -> [f64; 3] {
    crate::unit(v).unwrap_or([0.0, 1.0, 0.0])
}

/// Two unit vectors completing d to an orthonormal basis.
fn basis(d: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let a = if d[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let u = normalise(crate::vec3::cross(d, a));
    (u, crate::vec3::cross(d, u))
}

/// A small seeded generator (SplitMix64): written here so that a seed gives the same
/// particles whatever version of a random-number crate is in the build.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// From a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}
