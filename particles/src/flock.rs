//! Reynolds' boids (1987) as a force: each boid steers by the neighbours it sees (within
//! a view radius and a view angle around its heading, found through the cell list of
//! [`crate::pair`]): separation away from close ones, alignment with their mean
//! velocity, cohesion towards their centre.

use crate::forces::Force;
use crate::pair::{diff, Grid};
use crate::{error, Mass, ParticleError};

/// The flocking force (scene `kind = "flock"`): `Flock::new(radius)?` with the rules'
/// weights set by [`Flock::view_degrees`], [`Flock::weights`] and [`Flock::speed`].
#[derive(Debug, Clone)]
pub struct Flock {
    radius: f64,
    /// Half-angle of the field of view about the heading, degrees (180: all around).
    view_degrees: f64,
    /// Weight of separation: Σ −d/|d|² over neighbours (d from the boid to them).
    separation: f64,
    /// Weight of alignment: mean neighbour velocity − own velocity.
    alignment: f64,
    /// Weight of cohesion: neighbours' centre − own position.
    cohesion: f64,
    /// Cruise speed (0: none): each boid accelerates by (speed − |v|) v̂ towards it, so
    /// that alignment turns headings instead of stopping the boids.
    speed: f64,
    /// The cell grid, rebuilt in place on every evaluation.
    grid: Grid,
}

impl Flock {
    /// Boids that see neighbours within `radius` (finite, > 0) all around, with every
    /// rule's weight 0 and no cruise speed.
    pub fn new(radius: f64) -> Result<Self, ParticleError> {
        Ok(Self {
            radius: error::positive(radius, "flock.radius")?,
            view_degrees: 180.0,
            separation: 0.0,
            alignment: 0.0,
            cohesion: 0.0,
            speed: 0.0,
            grid: Grid::default(),
        })
    }
    /// Half-angle of the field of view about the heading, in degrees (180: all around).
    pub fn view_degrees(mut self, degrees: f64) -> Self {
        self.view_degrees = degrees;
        self
    }
    /// The weights of separation (Σ −d/|d|² over the neighbours, d from the boid to
    /// them), alignment (their mean velocity − own) and cohesion (their centre − own
    /// position).
    pub fn weights(mut self, separation: f64, alignment: f64, cohesion: f64) -> Self {
        (self.separation, self.alignment, self.cohesion) = (separation, alignment, cohesion);
        self
    }
    /// Cruise speed (0: none): each boid accelerates by (speed − |v|) v̂ towards it, so
    /// that alignment turns headings instead of stopping the boids.
    pub fn speed(mut self, speed: f64) -> Self {
        self.speed = speed;
        self
    }
}

#[inline]
fn block(x: &[f64], i: usize) -> ([f64; 3], [f64; 3]) {
    let b = &x[6 * i..6 * i + 6];
    ([b[0], b[1], b[2]], [b[3], b[4], b[5]])
}

impl Flock {
    fn steer(&self, g: &Grid, x: &[f64], i: usize) -> [f64; 3] {
        let (p, v) = block(x, i);
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let cos_view = self.view_degrees.to_radians().cos();
        let r2max = self.radius * self.radius;
        let (mut sep, mut vel, mut cen, mut count) = ([0.0; 3], [0.0; 3], [0.0; 3], 0usize);
        for &c in g.around(x, i).as_slice() {
            for &j in g.members(c) {
                let j = j as usize;
                if j == i {
                    continue;
                }
                let (q, w) = block(x, j);
                let d = diff(q, p, None);
                let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                if r2 >= r2max || r2 == 0.0 {
                    continue;
                }
                // Seen only inside the view cone (a boid at rest sees all around).
                if speed > 0.0 && self.view_degrees < 180.0 {
                    let c = (d[0] * v[0] + d[1] * v[1] + d[2] * v[2]) / (r2.sqrt() * speed);
                    if c < cos_view {
                        continue;
                    }
                }
                count += 1;
                for k in 0..3 {
                    sep[k] -= d[k] / r2;
                    vel[k] += w[k];
                    cen[k] += q[k];
                }
            }
        }
        let cruise = if self.speed > 0.0 && speed > 0.0 {
            (self.speed - speed) / speed
        } else {
            0.0
        };
        if count == 0 {
            return v.map(|vk| cruise * vk);
        }
        let n = count as f64;
        [0, 1, 2].map(|k| {
            self.separation * sep[k]
                + self.alignment * (vel[k] / n - v[k])
                + self.cohesion * (cen[k] / n - p[k])
                + cruise * v[k]
        })
    }
}

impl Force for Flock {
    fn name(&self) -> &'static str {
        "flock"
    }
    fn add(&mut self, _t: f64, _first: usize, x: &[f64], mass: &Mass, f: &mut [f64]) {
        let mut g = std::mem::take(&mut self.grid);
        g.rebuild(x, self.radius, None);
        let this = &*self;
        crate::par::for_each_block(f, 3, |i, fi| {
            let a = this.steer(&g, x, i);
            let m = mass.of(i);
            for k in 0..3 {
                fi[k] += m * a[k];
            }
        });
        self.grid = g;
    }
}
