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

fn norm1(v: [f64; 3]) -> f64 {
    v[0].abs() + v[1].abs() + v[2].abs()
}

fn axpy(a: f64, x: [f64; 3], y: [f64; 3]) -> [f64; 3] {
    [y[0] + a * x[0], y[1] + a * x[1], y[2] + a * x[2]]
}

/// One step's path: the cubic Hermite curve from (x0, v0) to (x1, v1) over a time h,
/// evaluated at the fraction s of the step.
#[derive(Debug, Clone, Copy)]
struct Path {
    x0: [f64; 3],
    v0: [f64; 3],
    x1: [f64; 3],
    v1: [f64; 3],
    h: f64,
}

impl Path {
    /// The path between two states of a particle (6 numbers each) a time h apart.
    #[inline(always)]
    fn of(before: &[f64], after: &[f64], h: f64) -> Self {
        Self {
            x0: [before[0], before[1], before[2]],
            v0: [before[3], before[4], before[5]],
            x1: [after[0], after[1], after[2]],
            v1: [after[3], after[4], after[5]],
            h,
        }
    }

    fn position(&self, s: f64) -> [f64; 3] {
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = (s3 - 2.0 * s2 + s) * self.h;
        let h01 = 3.0 * s2 - 2.0 * s3;
        let h11 = (s3 - s2) * self.h;
        [0, 1, 2].map(|k| h00 * self.x0[k] + h10 * self.v0[k] + h01 * self.x1[k] + h11 * self.v1[k])
    }

    fn velocity(&self, s: f64) -> [f64; 3] {
        let s2 = s * s;
        let d00 = (6.0 * s2 - 6.0 * s) / self.h;
        let d10 = 3.0 * s2 - 4.0 * s + 1.0;
        let d11 = 3.0 * s2 - 2.0 * s;
        [0, 1, 2].map(|k| d00 * (self.x0[k] - self.x1[k]) + d10 * self.v0[k] + d11 * self.v1[k])
    }

    /// A bound on the path's length: |dp/ds| ≤ h|v0| + h|v1| + 1.5|x1 − x0| (the
    /// Hermite basis' derivatives are bounded by 1, 1 and 1.5 on [0, 1]), in the
    /// 1-norm, which bounds the 2-norm and needs no square root.
    fn length_bound(&self) -> f64 {
        self.h.abs() * (norm1(self.v0) + norm1(self.v1)) + 1.5 * norm1(sub(self.x1, self.x0))
    }
}

impl Shape {
    /// The first fraction u ∈ [0, 1] of the segment a → b at which it enters the solid
    /// (H turns negative), for a segment that starts outside. Exact for planes, solid
    /// spheres and boxes (both end points may be outside: a thin wall is crossed in
    /// between); containers are convex from inside, so an end point outside settles it;
    /// unions and intersections are sphere-traced (H bounds the distance to the
    /// surface, so no crossing is stepped over).
    fn entry(&self, a: [f64; 3], b: [f64; 3]) -> Option<f64> {
        let d = sub(b, a);
        match self {
            Shape::Plane { .. } => {
                let (ha, hb) = (self.h(a).max(0.0), self.h(b));
                (hb < 0.0).then(|| ha / (ha - hb))
            }
            Shape::Sphere {
                center,
                radius,
                inside: false,
            } => {
                let m = sub(a, *center);
                let (qa, qb, qc) = (dot(d, d), dot(m, d), dot(m, m) - radius * radius);
                if qc <= 0.0 {
                    return (qb < 0.0 || self.h(b) < 0.0).then_some(0.0);
                }
                let disc = qb * qb - qa * qc;
                if qa == 0.0 || disc < 0.0 || qb >= 0.0 {
                    return None;
                }
                let u = (-qb - disc.sqrt()) / qa;
                (u <= 1.0).then_some(u.max(0.0))
            }
            Shape::Box {
                center,
                half,
                inside: false,
            } => {
                let (mut lo, mut hi) = (0.0f64, 1.0f64);
                for k in 0..3 {
                    let (min, max) = (center[k] - half[k], center[k] + half[k]);
                    if d[k] == 0.0 {
                        if a[k] < min || a[k] > max {
                            return None;
                        }
                        continue;
                    }
                    let (t1, t2) = ((min - a[k]) / d[k], (max - a[k]) / d[k]);
                    lo = lo.max(t1.min(t2));
                    hi = hi.min(t1.max(t2));
                    if lo > hi {
                        return None;
                    }
                }
                Some(lo)
            }
            Shape::Sphere { inside: true, .. } | Shape::Box { inside: true, .. } => {
                (self.h(b) < 0.0).then(|| self.bisect(a, b))
            }
            Shape::Union(_) | Shape::Intersection(_) => {
                let len = dot(d, d).sqrt();
                let tiny = slack(a);
                let mut u = 0.0;
                for _ in 0..128 {
                    let h = self.h(axpy(u, d, a));
                    if h <= tiny {
                        return Some(u);
                    }
                    u += h / len;
                    if u > 1.0 {
                        return None;
                    }
                }
                // A grazing path traced slowly: the end point decides.
                (self.h(b) < 0.0).then(|| self.bisect(a, b))
            }
        }
    }

    /// Where H changes sign on a → b (H(a) ≥ 0 > H(b)), by bisection.
    fn bisect(&self, a: [f64; 3], b: [f64; 3]) -> f64 {
        let d = sub(b, a);
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if self.h(axpy(mid, d, a)) < 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        lo
    }

    /// The fraction s of the step at which the path first enters the solid, for a
    /// particle that starts outside it or on its surface (a particle found deeper
    /// inside is left to the projection). None when the path stays outside.
    fn crossing(&self, path: &Path) -> Option<f64> {
        let h0 = self.h(path.x0);
        if h0 < -slack(path.x0) {
            return None;
        }
        let h1 = self.h(path.x1);
        // H is 1-Lipschitz: a path shorter than its distances from the surface at
        // both ends cannot reach it. Most particles of a scene stop here.
        if h0 + h1 > path.length_bound() {
            return None;
        }
        if h0 <= slack(path.x0) {
            return self.return_to(path);
        }
        let mut a = path.x0;
        for k in 1..=CHORDS {
            let (sa, sb) = ((k - 1) as f64 / CHORDS as f64, k as f64 / CHORDS as f64);
            let b = if k == CHORDS {
                path.x1
            } else {
                path.position(sb)
            };
            if let Some(u) = self.entry(a, b) {
                return Some(self.refine(path, sa, sb, sa + u * (sb - sa)));
            }
            a = b;
        }
        None
    }

    /// The crossing of a path that starts on the surface: at once if it starts inwards
    /// (or along the surface and then in: a resting particle); after its flight if it
    /// starts outwards and comes back within the step; None if it stays out.
    fn return_to(&self, path: &Path) -> Option<f64> {
        let f = |s: f64| self.h(path.position(s));
        let n = crate::collide::unit(self.grad(path.x0));
        if dot(path.v0, n) <= 0.0 {
            // Along the surface or into it: a resting particle, or an impact now.
            return Some(0.0);
        }
        // The first sample of the path back inside, then a point after the start that
        // is outside, to bracket the return.
        let k = (1..=CHORDS).find(|&k| f(k as f64 / CHORDS as f64) < 0.0)?;
        let sb = k as f64 / CHORDS as f64;
        let mut sa = (k - 1) as f64 / CHORDS as f64;
        if k == 1 {
            sa = sb;
            while f(sa) < 0.0 {
                sa *= 0.5;
                if sa < 1e-4 {
                    // Back within 1e-4 of the step: resting.
                    return Some(0.0);
                }
            }
        }
        Some(self.refine(path, sa, sb, 0.5 * (sa + sb)))
    }

    /// The crossing on the path itself near the chord's estimate `guess` in [sa, sb]:
    /// Illinois on H(p(s)) over a bracket, returning the outside end (the particle
    /// responds on or just before the surface). Where the path stays outside at the
    /// estimate and the chord's far end (a wall thinner than the path's bend), the
    /// chord's estimate stands.
    fn refine(&self, path: &Path, sa: f64, sb: f64, guess: f64) -> f64 {
        let f = |s: f64| self.h(path.position(s));
        let (mut lo, mut flo) = (sa, f(sa));
        if flo <= 0.0 {
            return sa;
        }
        let fg = f(guess);
        let (mut hi, mut fhi) = if fg < 0.0 {
            (guess, fg)
        } else {
            let fb = f(sb);
            if fb >= 0.0 {
                return guess;
            }
            (lo, flo) = (guess, fg);
            (sb, fb)
        };
        let mut side = 0;
        for _ in 0..80 {
            if hi - lo <= 4.0 * f64::EPSILON * hi.max(1e-300) {
                break;
            }
            let mut s = (lo * fhi - hi * flo) / (fhi - flo);
            if !(s > lo && s < hi) {
                s = 0.5 * (lo + hi);
            }
            let fs = f(s);
            if fs < 0.0 {
                (hi, fhi) = (s, fs);
                if side == 1 {
                    flo *= 0.5;
                }
                side = 1;
            } else {
                (lo, flo) = (s, fs);
                if side == -1 {
                    fhi *= 0.5;
                }
                side = -1;
            }
        }
        lo
    }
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
