//! The built-in local forces in closed form, and the passes that evaluate them over a
//! tile of particles: one straight loop per kind of force, the last fused into the loop
//! that hands the derivative over.

use super::jacobian::{outer, scaled_plus_identity};
use super::Force;
use crate::vec3::{cross, dot};
use crate::Mass;
use ode::BlockSink;

/// A built-in local force in closed form: the force on one particle from its own mass,
/// position and velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Closed {
    /// f = m g.
    Gravity([f64; 3]),
    /// f = −k v.
    Drag(f64),
    /// f = −k |v| v.
    QuadraticDrag(f64),
    /// f = −k (v − w).
    Wind {
        /// Air velocity w.
        velocity: [f64; 3],
        /// Coefficient k.
        k: f64,
    },
    /// f = s m (c − x) / (|c − x|² + ε²)^{3/2}.
    Attractor {
        /// Centre c.
        center: [f64; 3],
        /// Strength s.
        strength: f64,
        /// ε².
        softening2: f64,
    },
    /// f = m ω (â × v).
    Vortex {
        /// Unit axis â.
        axis: [f64; 3],
        /// ω.
        strength: f64,
    },
}

impl Closed {
    /// Whether the force depends on the particle's velocity.
    pub fn uses_velocity(&self) -> bool {
        !matches!(self, Closed::Gravity(_) | Closed::Attractor { .. })
    }

    /// Whether the force has a potential ([`Closed::potential`]).
    pub fn is_conservative(&self) -> bool {
        matches!(self, Closed::Gravity(_) | Closed::Attractor { .. })
    }

    /// The potential energy of a particle of mass m with state p, for the conservative
    /// forces (0 for the others): V = −m g·x for gravity, −s m / sqrt(|c − x|² + ε²) for
    /// an attractor.
    pub fn potential(&self, m: f64, p: &[f64]) -> f64 {
        let x = [p[0], p[1], p[2]];
        match *self {
            Closed::Gravity(g) => -m * dot(g, x),
            Closed::Attractor {
                center: c,
                strength,
                softening2,
            } => {
                let d = [c[0] - x[0], c[1] - x[1], c[2] - x[2]];
                -strength * m / (dot(d, d) + softening2).sqrt()
            }
            _ => 0.0,
        }
    }

    /// The force on a particle of mass m with state p = (x, y, z, vx, vy, vz).
    #[inline(always)]
    pub fn force(&self, m: f64, p: &[f64]) -> [f64; 3] {
        let v = [p[3], p[4], p[5]];
        match *self {
            Closed::Gravity(g) => [m * g[0], m * g[1], m * g[2]],
            Closed::Drag(k) => [-k * v[0], -k * v[1], -k * v[2]],
            Closed::QuadraticDrag(k) => {
                let s = dot(v, v).sqrt();
                [-k * s * v[0], -k * s * v[1], -k * s * v[2]]
            }
            Closed::Wind { velocity: w, k } => {
                [-k * (v[0] - w[0]), -k * (v[1] - w[1]), -k * (v[2] - w[2])]
            }
            Closed::Attractor {
                center: c,
                strength,
                softening2,
            } => {
                let (d, _, w) = attraction(c, strength, softening2, m, p);
                [w * d[0], w * d[1], w * d[2]]
            }
            Closed::Vortex { axis, strength } => {
                let c = cross(axis, v);
                let w = m * strength;
                [w * c[0], w * c[1], w * c[2]]
            }
        }
    }

    /// ∂F/∂x and ∂F/∂v of [`Closed::force`] for a particle of mass m with state p,
    /// exact (row r, column c: ∂F_r/∂x_c).
    pub fn jacobian(&self, m: f64, p: &[f64]) -> ([[f64; 3]; 3], [[f64; 3]; 3]) {
        let zero = [[0.0; 3]; 3];
        let v = [p[3], p[4], p[5]];
        let diag = |a: f64| scaled_plus_identity(0.0, zero, a);
        match *self {
            Closed::Gravity(_) => (zero, zero),
            Closed::Drag(k) | Closed::Wind { k, .. } => (zero, diag(-k)),
            Closed::QuadraticDrag(k) => {
                // F = −k|v|v: ∂F/∂v = −k(|v| I + v vᵀ/|v|), 0 at rest.
                let s = dot(v, v).sqrt();
                if s == 0.0 {
                    return (zero, zero);
                }
                (zero, scaled_plus_identity(-k / s, outer(v, v), -k * s))
            }
            Closed::Attractor {
                center: c,
                strength,
                softening2,
            } => {
                // F = w d, d = c − x, w = s m r⁻³: ∂F/∂x = −w I + 3 s m r⁻⁵ d dᵀ.
                let (d, r2, w) = attraction(c, strength, softening2, m, p);
                (scaled_plus_identity(3.0 * w / r2, outer(d, d), -w), zero)
            }
            Closed::Vortex { axis: a, strength } => {
                // F = m ω (a × v) = m ω [a]ₓ v.
                let w = m * strength;
                let cross = [
                    [0.0, -a[2] * w, a[1] * w],
                    [a[2] * w, 0.0, -a[0] * w],
                    [-a[1] * w, a[0] * w, 0.0],
                ];
                (zero, cross)
            }
        }
    }
}

/// An attractor's pull on a particle of mass m at p: d = c − x, r² = |d|² + ε² and
/// the weight w = s m / r³ of F = w d.
#[inline(always)]
fn attraction(
    c: [f64; 3], strength: f64, softening2: f64, m: f64, p: &[f64],
) -> ([f64; 3], f64, f64) {
    let d = [c[0] - p[0], c[1] - p[1], c[2] - p[2]];
    let r2 = dot(d, d) + softening2;
    (d, r2, strength * m / (r2 * r2.sqrt()))
}

/// Adds a force with a closed form (its `add`) through that form.
pub(super) fn add_own<F: Force + ?Sized>(
    force: &F, first: usize, x: &[f64], mass: &Mass, f: &mut [f64],
) {
    if let Some(c) = force.closed_form() {
        add_closed(&c, first, x, mass, f);
    }
}

/// Adds a closed-form force to the accumulators of the particles `first..`: the pass of
/// [`closed_each`] that adds to accumulators, with the kind of force and of mass matched
/// once, outside the particle loop.
fn add_closed(c: &Closed, first: usize, x: &[f64], mass: &Mass, f: &mut [f64]) {
    match mass {
        Mass::Uniform(m) => closed_pass::<false>(c, x, f, [0.0; 3], &|_| *m),
        Mass::PerParticle(v) => closed_pass::<false>(c, x, f, [0.0; 3], &|i| v[first + i]),
    }
}

/// The derivative [v, f/m] of the particles `first..` held in `x` when every force has
/// a closed form, handed to `sink` particle by particle (`put(i, d)`, i counted from the
/// start of `x`); particles that `pinned` marks get 0.
///
/// The forces are summed in their order, 0 + f₁ + f₂ + …, then times 1/m: the sums of
/// the accumulator path, so the two give the same bits. How, to keep the arithmetic in
/// registers and L1:
/// - leading forces that are the same for every particle (gravity, with a uniform mass)
///   are summed once;
/// - the others but the last take a pass each over a chunk of particles, into
///   accumulators on the stack, each pass a straight loop for its kind of force;
/// - the last is added particle by particle in the loop that hands the derivative over,
///   so that the caller's use of it (an integrator's update) is fused into that loop.
pub(crate) fn closed_each<S: BlockSink<f64>>(
    forces: &[Closed], first: usize, x: &[f64], mass: &Mass, pinned: Option<&[bool]>, sink: &mut S,
) {
    let pinned = pinned.map(|p| &p[first..]);
    match mass {
        Mass::Uniform(m) => {
            let inv = 1.0 / m;
            // Leading gravity, summed once: 0 + m g₁ + m g₂ … as for each particle.
            let (mut lead, mut base) = (0, [0.0; 3]);
            while lead + 1 < forces.len() && matches!(forces[lead], Closed::Gravity(_)) {
                let f = forces[lead].force(*m, &[0.0; 6]);
                for k in 0..3 {
                    base[k] += f[k];
                }
                lead += 1;
            }
            let rest = &forces[lead..];
            if *m == 1.0 {
                // The default unit mass as a constant: m·f and f·(1/m) are f exactly, and
                // the compiler drops the products.
                closed_chunks(rest, base, x, pinned, sink, |_| 1.0, |_| 1.0)
            } else {
                closed_chunks(rest, base, x, pinned, sink, |_| *m, |_| inv)
            }
        }
        Mass::PerParticle(v) => {
            let v = &v[first..];
            closed_chunks(forces, [0.0; 3], x, pinned, sink, |i| v[i], |i| 1.0 / v[i])
        }
    }
}

/// Particles per chunk of [`closed_each`]: its accumulators (1.5 KB) live on the stack.
const CHUNK: usize = 64;

#[inline(always)]
fn closed_chunks<S: BlockSink<f64>>(
    forces: &[Closed], base: [f64; 3], x: &[f64], pinned: Option<&[bool]>, sink: &mut S,
    mass: impl Fn(usize) -> f64, inv: impl Fn(usize) -> f64,
) {
    let Some((last, mid)) = forces.split_last() else {
        // No force: the zero accumulators divided by mass, as the accumulator path.
        for (i, p) in x.chunks_exact(6).enumerate() {
            let z = base[0] * inv(i);
            let d = [p[3], p[4], p[5], z, z, z];
            let pin = pinned.is_some_and(|p| p[i]);
            sink.put(i, if pin { &[0.0; 6] } else { &d });
        }
        return;
    };
    let mut acc = [0.0f64; 3 * CHUNK];
    for (c, xc) in x.chunks(6 * CHUNK).enumerate() {
        let i0 = c * CHUNK;
        let a = &mut acc[..xc.len() / 2];
        let (mass, inv) = (|i| mass(i0 + i), |i| inv(i0 + i));
        for (j, f) in mid.iter().enumerate() {
            if j == 0 {
                closed_pass::<true>(f, xc, a, base, &mass);
            } else {
                closed_pass::<false>(f, xc, a, base, &mass);
            }
        }
        let pin = pinned.map(|p| &p[i0..]);
        if mid.is_empty() {
            last_pass::<false, S>(last, xc, a, base, i0, pin, sink, &mass, &inv);
        } else {
            last_pass::<true, S>(last, xc, a, base, i0, pin, sink, &mass, &inv);
        }
    }
}

/// Builds the variant of `c` inside each arm and calls `$each` with it, so that the
/// variant is a compile-time fact there: `force` inlines and its match folds away.
macro_rules! by_kind {
    ($c:expr, $each:path, ( $($arg:expr),* )) => {
        match *$c {
            Closed::Gravity(g) => $each(&Closed::Gravity(g), $($arg),*),
            Closed::Drag(k) => $each(&Closed::Drag(k), $($arg),*),
            Closed::QuadraticDrag(k) => $each(&Closed::QuadraticDrag(k), $($arg),*),
            Closed::Wind { velocity, k } => $each(&Closed::Wind { velocity, k }, $($arg),*),
            Closed::Attractor {
                center,
                strength,
                softening2,
            } => $each(
                &Closed::Attractor {
                    center,
                    strength,
                    softening2,
                },
                $($arg),*
            ),
            Closed::Vortex { axis, strength } => {
                $each(&Closed::Vortex { axis, strength }, $($arg),*)
            }
        }
    };
}

/// One force's pass over a chunk into the accumulators; FIRST: they start from `base`.
#[inline(always)]
fn closed_pass<const FIRST: bool>(
    c: &Closed, x: &[f64], acc: &mut [f64], base: [f64; 3], mass: &impl Fn(usize) -> f64,
) {
    #[inline(always)]
    fn each<const FIRST: bool>(
        c: &Closed, x: &[f64], acc: &mut [f64], base: [f64; 3], mass: &impl Fn(usize) -> f64,
    ) {
        for (i, (a, p)) in acc.chunks_exact_mut(3).zip(x.chunks_exact(6)).enumerate() {
            let f = c.force(mass(i), p);
            for k in 0..3 {
                a[k] = if FIRST { base[k] } else { a[k] } + f[k];
            }
        }
    }
    by_kind!(c, each::<FIRST>, (x, acc, base, mass))
}

/// The last force, added particle by particle (to the accumulators if ACC, else to
/// `base`) and divided by mass, each particle's derivative handed to the sink.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn last_pass<const ACC: bool, S: BlockSink<f64>>(
    c: &Closed, x: &[f64], acc: &[f64], base: [f64; 3], i0: usize, pinned: Option<&[bool]>,
    sink: &mut S, mass: &impl Fn(usize) -> f64, inv: &impl Fn(usize) -> f64,
) {
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn each<const ACC: bool, S: BlockSink<f64>>(
        c: &Closed, x: &[f64], acc: &[f64], base: [f64; 3], i0: usize, pinned: Option<&[bool]>,
        sink: &mut S, mass: &impl Fn(usize) -> f64, inv: &impl Fn(usize) -> f64,
    ) {
        for (i, p) in x.chunks_exact(6).enumerate() {
            let f = c.force(mass(i), p);
            let inv = inv(i);
            let mut d = [p[3], p[4], p[5], 0.0, 0.0, 0.0];
            for k in 0..3 {
                let s = if ACC { acc[3 * i + k] } else { base[k] };
                d[3 + k] = (s + f[k]) * inv;
            }
            if pinned.is_some_and(|p| p[i]) {
                d = [0.0; 6];
            }
            sink.put(i0 + i, &d);
        }
    }
    by_kind!(
        c,
        each::<ACC, S>,
        (x, acc, base, i0, pinned, sink, mass, inv)
    )
}
