//! Where a particle's path through a step first meets a collider: the path (the cubic
//! Hermite curve of the step's ends), segment entry for each shape, and the crossing
//! and return times refined along the path.

use super::{slack, CHORDS};
use crate::collide::Shape;
use crate::vec3::{dot, sub};

fn norm1(v: [f64; 3]) -> f64 {
    v[0].abs() + v[1].abs() + v[2].abs()
}

pub(super) fn axpy(a: f64, x: [f64; 3], y: [f64; 3]) -> [f64; 3] {
    [y[0] + a * x[0], y[1] + a * x[1], y[2] + a * x[2]]
}

/// One step's path: the cubic Hermite curve from (x0, v0) to (x1, v1) over a time h,
/// evaluated at the fraction s of the step.
#[derive(Debug, Clone, Copy)]
pub(super) struct Path {
    pub(super) x0: [f64; 3],
    pub(super) v0: [f64; 3],
    pub(super) x1: [f64; 3],
    pub(super) v1: [f64; 3],
    pub(super) h: f64,
}

impl Path {
    /// The path between two states of a particle (6 numbers each) a time h apart.
    #[inline(always)]
    pub(super) fn of(before: &[f64], after: &[f64], h: f64) -> Self {
        Self {
            x0: [before[0], before[1], before[2]],
            v0: [before[3], before[4], before[5]],
            x1: [after[0], after[1], after[2]],
            v1: [after[3], after[4], after[5]],
            h,
        }
    }

    pub(super) fn position(&self, s: f64) -> [f64; 3] {
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = (s3 - 2.0 * s2 + s) * self.h;
        let h01 = 3.0 * s2 - 2.0 * s3;
        let h11 = (s3 - s2) * self.h;
        [0, 1, 2].map(|k| h00 * self.x0[k] + h10 * self.v0[k] + h01 * self.x1[k] + h11 * self.v1[k])
    }

    pub(super) fn velocity(&self, s: f64) -> [f64; 3] {
        let s2 = s * s;
        let d00 = (6.0 * s2 - 6.0 * s) / self.h;
        let d10 = 3.0 * s2 - 4.0 * s + 1.0;
        let d11 = 3.0 * s2 - 2.0 * s;
        [0, 1, 2].map(|k| d00 * (self.x0[k] - self.x1[k]) + d10 * self.v0[k] + d11 * self.v1[k])
    }

    /// A bound on the path's length: |dp/ds| ≤ h|v0| + h|v1| + 1.5|x1 − x0| (the
    /// Hermite basis' derivatives are bounded by 1, 1 and 1.5 on [0, 1]), in the
    /// 1-norm, which bounds the 2-norm and needs no square root.
    pub(super) fn length_bound(&self) -> f64 {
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
    pub(super) fn crossing(&self, path: &Path) -> Option<f64> {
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
