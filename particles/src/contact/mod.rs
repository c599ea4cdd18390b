//! Contacts over one step (what [`crate::Simulation`] does after every step, and
//! [`resolve_step`] for one particle): the particle's path through the step is found to cross a
//! collider's surface (continuous detection, so a thin wall is not jumped), the particle
//! is backed up to its time of impact, responds there (v ← v_t − ε v_n, Coulomb
//! friction) and is advanced for the rest of the step; a particle that stops bouncing
//! is held on the surface (resting contact) until the net force pulls it away.
//!
//! The path over a step is the cubic Hermite curve through the step's end points with
//! their velocities: the method's positions and velocities at both ends, and exact for
//! motion under constant acceleration (a Verlet step under gravity). The rest of the
//! step after an impact is flown with the step's mean acceleration (v₁ − v₀)/h, which
//! is again exact under constant acceleration, corrected at an impact by the change of
//! the velocity-dependent forces where their closed forms are known; the bounce error
//! then falls as h² (see docs/particles.md for the measured order).

use crate::collide::{Collider, OnHit, Shape};
use crate::forces::Closed;
use crate::vec3::{dot, sub};
use crate::Mass;

/// Impacts one particle may have in one step; beyond them it is held on the surface
/// (a bounce sequence accumulating within one step, Zeno's, ends in rest).
const MAX_IMPACTS: usize = 8;
/// Chords of the path that the crossing is first looked for on.
const CHORDS: usize = 4;

mod impact;
use impact::{axpy, Path};

/// What one step's contacts did to one particle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Outcome {
    /// Nothing touched it.
    Free,
    /// Changed: `impacts` arrivals at a surface faster than its rest speed (held or
    /// projected particles change with no impact).
    Changed {
        /// Impacts counted.
        impacts: usize,
    },
    /// It crossed a `kill` collider.
    Killed,
}

/// How far below a surface (relative to the position's size) a particle still counts
/// as on it: the round-off of putting it there.
fn slack(x: [f64; 3]) -> f64 {
    1e-10 * (1.0 + x[0].abs().max(x[1].abs()).max(x[2].abs()))
}

/// Whether a particle (6 numbers) sits on the collider's surface without moving off or
/// into it faster than the rest speed: resting contact.
pub(crate) fn resting_on(c: &Collider, p: &[f64]) -> bool {
    let x = [p[0], p[1], p[2]];
    if c.on_hit == OnHit::Kill || c.shape.h(x).abs() > slack(x) {
        return false;
    }
    let n = crate::collide::unit(c.shape.grad(x));
    dot([p[3], p[4], p[5]], n).abs() < c.rest_speed
}

/// The rest of a step of length r on the surface with unit normal n, for a particle
/// that has stopped bouncing: the normal part of the acceleration (pressing it in) is
/// removed, and Coulomb friction (μ times that normal part) slows the tangential
/// motion, never reversing it.
fn hold(c: &Collider, x: [f64; 3], v: [f64; 3], a: [f64; 3], n: [f64; 3], r: f64) -> Particle {
    if c.on_hit == OnHit::Stick {
        return Particle { x, v: [0.0; 3] };
    }
    let an = dot(a, n);
    let at = axpy(-an, n, a);
    let vt = axpy(-dot(v, n), n, v);
    let free = axpy(r, at, vt);
    let ve = if c.friction == 0.0 {
        free
    } else {
        slowed(free, c.friction * an.abs() * r)
    };
    // The trapezoid rule: exact for constant acceleration.
    let xe = [0, 1, 2].map(|k| x[k] + 0.5 * r * (vt[k] + ve[k]));
    Particle { x: xe, v: ve }
}

/// A tangential velocity slowed by Coulomb friction by `slow` (μ times the normal
/// velocity change), never reversed.
pub(crate) fn slowed(vt: [f64; 3], slow: f64) -> [f64; 3] {
    let speed = dot(vt, vt).sqrt();
    if speed <= slow {
        [0.0; 3]
    } else {
        vt.map(|w| w * (1.0 - slow / speed))
    }
}

#[derive(Debug, Clone, Copy)]
struct Particle {
    x: [f64; 3],
    v: [f64; 3],
}

/// What the contacts know of the forces: the closed forms of those that depend on the
/// velocity, so that their change at an impact (drag reverses) is followed.
#[derive(Clone, Copy)]
pub(crate) struct Forces<'a> {
    pub(crate) velocity_terms: &'a [Closed],
    pub(crate) mass: &'a Mass,
}

impl Forces<'_> {
    /// The change of particle i's acceleration at x when its velocity jumps from v to w
    /// (zero when no force with a closed form depends on the velocity).
    fn jump(&self, i: usize, x: [f64; 3], v: [f64; 3], w: [f64; 3]) -> [f64; 3] {
        let forces = self.velocity_terms;
        if forces.is_empty() {
            return [0.0; 3];
        }
        let m = self.mass.of(i);
        let (p, q) = (
            [x[0], x[1], x[2], v[0], v[1], v[2]],
            [x[0], x[1], x[2], w[0], w[1], w[2]],
        );
        let mut d = [0.0; 3];
        for f in forces {
            let (a, b) = (f.force(m, &p), f.force(m, &q));
            (0..3).for_each(|k| d[k] += (b[k] - a[k]) / m);
        }
        d
    }
}

/// What a tile's contacts did: impacts counted, particles to remove.
pub(crate) struct Tally<'a> {
    pub(crate) impacts: usize,
    pub(crate) killed: &'a mut Vec<usize>,
}

/// The contacts of the particles `first..` over one step of length h: `before` their
/// states at the start, `after` at the end (changed in place). Returns whether any
/// changed.
pub(crate) fn step_tile(
    cols: &[Collider], forces: Forces<'_>, first: usize, h: f64, before: &[f64], after: &mut [f64],
    tally: &mut Tally<'_>,
) -> bool {
    if h == 0.0 {
        return false;
    }
    let pairs = before.chunks_exact(6).zip(after.chunks_exact_mut(6));
    let mut changed = false;
    if let [c @ Collider {
        shape: Shape::Plane { point, normal: n },
        ..
    }] = cols
    {
        // One plane, the ground of most scenes: the test a particle far from it needs
        // and the hold of one resting on it in one straight loop; the rest by `near`.
        let (q, n) = (*point, *n);
        let (rest, inv_h) = (c.rest_speed, 1.0 / h);
        let kill = c.on_hit == OnHit::Kill;
        for (i, (b, a)) in pairs.enumerate() {
            let path = Path::of(b, a, h);
            let (h0, h1) = (dot(sub(path.x0, q), n), dot(sub(path.x1, q), n));
            let (d0, d1) = (h * dot(path.v0, n), h * dot(path.v1, n));
            // The path's height above the plane is the cubic Hermite of h0, h1, d0, d1:
            // at most a quarter of its end slopes' departure from the chord below
            // the chord.
            let bend = 0.25 * (d0 - (h1 - h0)).abs().max((d1 - (h1 - h0)).abs());
            if h0.min(h1) > bend {
                continue;
            }
            let an = (d1 - d0) * inv_h * inv_h;
            if !kill && h0.abs() <= slack(path.x0) && d0.abs() < rest * h && an < 0.0 {
                let acc = [0, 1, 2].map(|k| (path.v1[k] - path.v0[k]) * inv_h);
                let x = axpy(-h0, n, path.x0);
                let v = axpy(-d0 * inv_h, n, path.v0);
                write(a, hold(c, x, v, acc, n, h));
                changed = true;
                continue;
            }
            changed |= tally.count(near(cols, forces, first + i, path, a), first + i);
        }
        return changed;
    }
    for (i, (b, a)) in pairs.enumerate() {
        let path = Path::of(b, a, h);
        // Most particles of a scene are far from every surface: two values of H each
        // and the path's length settle it.
        let reach = path.length_bound();
        let far = |c: &Collider| {
            let (h0, h1) = (c.shape.h(path.x0), c.shape.h(path.x1));
            h0 >= 0.0 && h1 >= 0.0 && h0 + h1 > reach
        };
        if !cols.iter().all(far) {
            changed |= tally.count(near(cols, forces, first + i, path, a), first + i);
        }
    }
    changed
}

impl Tally<'_> {
    /// Records particle i's outcome; returns whether its state changed.
    fn count(&mut self, o: Outcome, i: usize) -> bool {
        match o {
            Outcome::Free => false,
            Outcome::Changed { impacts } => {
                self.impacts += impacts;
                true
            }
            Outcome::Killed => {
                self.killed.push(i);
                false
            }
        }
    }
}

/// The contacts of one particle of mass `m` over one step of length h, as a
/// [`crate::Simulation`] resolves them after each step: `before` its 6 numbers at the
/// start of the step, `after` at the end (changed in place); `forces` the closed forms
/// of the forces on it that depend on the velocity (their change at an impact is
/// followed). Returns whether it changed `after`, or None when the particle crossed a
/// `kill` collider. For integrators of one's own that want the same contacts.
pub fn resolve_step(
    cols: &[Collider], forces: &[Closed], m: f64, h: f64, before: &[f64], after: &mut [f64],
) -> Option<bool> {
    let mass = Mass::Uniform(m);
    let forces = Forces {
        velocity_terms: forces,
        mass: &mass,
    };
    let mut killed = Vec::new();
    let mut tally = Tally {
        impacts: 0,
        killed: &mut killed,
    };
    let changed = step_tile(
        cols,
        forces,
        0,
        h,
        &before[..6],
        &mut after[..6],
        &mut tally,
    );
    killed.is_empty().then_some(changed)
}

/// The contacts of particle i over one step of length h, as [`step_tile`] (for the
/// exact mode's held particles).
pub(crate) fn step_particle(
    cols: &[Collider], forces: Forces<'_>, i: usize, h: f64, before: &[f64], after: &mut [f64],
) -> Outcome {
    if h == 0.0 {
        return Outcome::Free;
    }
    near(cols, forces, i, Path::of(before, after, h), after)
}

fn write(p: &mut [f64], q: Particle) {
    p[..3].copy_from_slice(&q.x);
    p[3..6].copy_from_slice(&q.v);
}

/// [`step_particle`] for a particle whose path may meet a surface.
#[inline(never)]
fn near(
    cols: &[Collider], forces: Forces<'_>, i: usize, mut path: Path, after: &mut [f64],
) -> Outcome {
    let h = path.h;
    let mut a = [0, 1, 2].map(|k| (path.v1[k] - path.v0[k]) / h);
    let (mut changed, mut impacts) = (false, 0);
    for _ in 0..MAX_IMPACTS {
        let mut first: Option<(f64, usize)> = None;
        for (ci, c) in cols.iter().enumerate() {
            if let Some(s) = c.shape.crossing(&path) {
                if first.is_none_or(|(f, _)| s < f) {
                    first = Some((s, ci));
                }
            }
        }
        let Some((s, ci)) = first else { break };
        let c = &cols[ci];
        if c.on_hit == OnHit::Kill {
            return Outcome::Killed;
        }
        changed = true;
        let mut x = path.position(s);
        let n = crate::collide::unit(c.shape.grad(x));
        // Onto the surface (the crossing is found to round-off, on its outer side).
        x = axpy(-c.shape.h(x), n, x);
        let v = path.velocity(s);
        // A bounce slower than the speed the step's acceleration gives in one step
        // would land again within two: below what the step resolves, it is rest (and
        // Zeno's sequence of ever shorter bounces ends in a few of them).
        let rest = c.rest_speed.max(dot(a, n).abs() * h);
        if -dot(v, n) >= rest {
            impacts += 1;
        }
        let mut p = [x[0], x[1], x[2], v[0], v[1], v[2]];
        c.respond_unit(&mut p, n, rest);
        let w = [p[3], p[4], p[5]];
        // The rest of the step flies with the step's mean acceleration, changed by
        // what the response did to the velocity-dependent forces (drag reverses with
        // the velocity): without this the bounce error falls only as h.
        let jump = forces.jump(i, x, v, w);
        a = [0, 1, 2].map(|k| a[k] + jump[k]);
        let v = w;
        let r = path.h * (1.0 - s);
        if dot(v, n) < rest && dot(a, n) < 0.0 {
            // Resting contact for the rest of the step.
            let held = hold(c, x, v, a, n, r);
            path = Path {
                x0: x,
                v0: v,
                x1: held.x,
                v1: held.v,
                h: r,
            };
            break;
        }
        path = Path {
            x0: x,
            v0: v,
            x1: [0, 1, 2].map(|k| x[k] + r * v[k] + 0.5 * r * r * a[k]),
            v1: axpy(r, a, v),
            h: r,
        };
    }
    let mut out = [
        path.x1[0], path.x1[1], path.x1[2], path.v1[0], path.v1[1], path.v1[2],
    ];
    // What the path missed (a particle that started inside, or the impacts ran out):
    // projected back to the surface.
    for c in cols {
        if c.on_hit == OnHit::Kill {
            if c.h([out[0], out[1], out[2]]) < 0.0 {
                return Outcome::Killed;
            }
        } else if c.resolve(&mut out) {
            changed = true;
        }
    }
    if !changed {
        return Outcome::Free;
    }
    after.copy_from_slice(&out);
    Outcome::Changed { impacts }
}
