//! Force objects: each adds its part to the force accumulators (3 per particle), the
//! lecture's "clear, let each force add, divide by mass".

use crate::Mass;
use ode::BlockSink;

/// A force acting on the particles.
pub trait Force: Send {
    /// Name as in scene files (`"gravity"`, `"drag"`, …).
    fn name(&self) -> &'static str;
    /// Adds this force to `f` (fx, fy, fz per particle) for the state `x` (x, y, z, vx,
    /// vy, vz per particle) at time t. `x` and `f` hold the particles `first`,
    /// `first + 1`, …: a tile of the system for local forces, the whole system (first
    /// = 0) otherwise. The default adds the [`Force::closed_form`]: a force without one
    /// must implement this.
    fn add(&mut self, _t: f64, first: usize, x: &[f64], mass: &Mass, f: &mut [f64]) {
        add_own(self, first, x, mass, f);
    }
    /// Whether the force on a particle depends on that particle alone (gravity, drag,
    /// fields), so that the system can be evaluated a tile of particles at a time.
    fn is_local(&self) -> bool {
        self.closed_form().is_some()
    }
    /// The force in closed form, for the built-in local forces: the derivative loop
    /// then inlines it and evaluates every force on a particle in one pass, without
    /// force accumulators.
    fn closed_form(&self) -> Option<Closed> {
        None
    }
    /// Whether the force depends on velocities (drag, wind, vortex, damping). Forces that
    /// do not let velocity Verlet take one evaluation per step.
    fn uses_velocity(&self) -> bool {
        true
    }
    /// Potential energy at `x`, for conservative forces.
    fn potential(&self, _x: &[f64], _mass: &Mass) -> Option<f64> {
        None
    }
    /// The acceleration this force gives every particle, if it is the same constant for
    /// all (gravity): resting contact uses it to tell a resting particle from a bounce.
    fn uniform_acceleration(&self) -> Option<[f64; 3]> {
        None
    }
    /// Called after particles died: `new_index[i]` is where particle i now is, or
    /// `usize::MAX` if it died. A force that names particles by index moves its
    /// indices along; it returns false when it no longer applies (a spring that lost
    /// an end), and the system drops it.
    fn reindex(&mut self, _new_index: &[usize]) -> bool {
        true
    }
    /// The highest particle index this force names, for forces that name particles
    /// (a spring's ends): checked against the state when a simulation starts.
    fn max_index(&self) -> Option<usize> {
        None
    }
}

#[inline]
fn pos(x: &[f64], i: usize) -> [f64; 3] {
    [x[6 * i], x[6 * i + 1], x[6 * i + 2]]
}
#[inline]
fn vel(x: &[f64], i: usize) -> [f64; 3] {
    [x[6 * i + 3], x[6 * i + 4], x[6 * i + 5]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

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
                let d = [c[0] - p[0], c[1] - p[1], c[2] - p[2]];
                let r2 = dot(d, d) + softening2;
                let w = strength * m / (r2 * r2.sqrt());
                [w * d[0], w * d[1], w * d[2]]
            }
            Closed::Vortex { axis, strength } => {
                let c = cross(axis, v);
                let w = m * strength;
                [w * c[0], w * c[1], w * c[2]]
            }
        }
    }
}

/// Adds a force with a closed form (its `add`) through that form.
fn add_own<F: Force + ?Sized>(force: &F, first: usize, x: &[f64], mass: &Mass, f: &mut [f64]) {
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

/// Constant acceleration g (down for sand, up for smoke): f = m g, V = −m g·x.
#[derive(Debug, Clone)]
pub struct Gravity {
    /// The acceleration.
    pub g: [f64; 3],
}

impl Force for Gravity {
    fn name(&self) -> &'static str {
        "gravity"
    }
    fn uses_velocity(&self) -> bool {
        false
    }
    fn closed_form(&self) -> Option<Closed> {
        Some(Closed::Gravity(self.g))
    }
    fn potential(&self, x: &[f64], mass: &Mass) -> Option<f64> {
        Some(
            (0..x.len() / 6)
                .map(|i| -mass.of(i) * dot(self.g, pos(x, i)))
                .sum(),
        )
    }
    fn uniform_acceleration(&self) -> Option<[f64; 3]> {
        Some(self.g)
    }
}

/// Linear drag f = −k v (the lecture's viscous drag).
#[derive(Debug, Clone)]
pub struct Drag {
    /// Coefficient k.
    pub k: f64,
}

impl Force for Drag {
    fn name(&self) -> &'static str {
        "drag"
    }
    fn closed_form(&self) -> Option<Closed> {
        Some(Closed::Drag(self.k))
    }
}

/// Quadratic drag f = −k |v| v (turbulent air).
#[derive(Debug, Clone)]
pub struct QuadraticDrag {
    /// Coefficient k.
    pub k: f64,
}

impl Force for QuadraticDrag {
    fn name(&self) -> &'static str {
        "quadratic-drag"
    }
    fn closed_form(&self) -> Option<Closed> {
        Some(Closed::QuadraticDrag(self.k))
    }
}

/// Wind: drag towards the air's velocity, f = −k (v − w).
#[derive(Debug, Clone)]
pub struct Wind {
    /// Air velocity w.
    pub velocity: [f64; 3],
    /// Coefficient k.
    pub k: f64,
}

impl Force for Wind {
    fn name(&self) -> &'static str {
        "wind"
    }
    fn closed_form(&self) -> Option<Closed> {
        Some(Closed::Wind {
            velocity: self.velocity,
            k: self.k,
        })
    }
}

/// Point attractor (strength > 0) or repeller (< 0) with inverse-square falloff and
/// softening: f = s m (c − x) / (|c − x|² + ε²)^{3/2}, V = −s m / sqrt(|c − x|² + ε²).
#[derive(Debug, Clone)]
pub struct Attractor {
    /// Centre.
    pub center: [f64; 3],
    /// Strength s.
    pub strength: f64,
    /// Softening length ε.
    pub softening: f64,
}

impl Force for Attractor {
    fn name(&self) -> &'static str {
        "attractor"
    }
    fn uses_velocity(&self) -> bool {
        false
    }
    fn closed_form(&self) -> Option<Closed> {
        Some(Closed::Attractor {
            center: self.center,
            strength: self.strength,
            softening2: self.softening * self.softening,
        })
    }
    fn potential(&self, x: &[f64], mass: &Mass) -> Option<f64> {
        Some(
            (0..x.len() / 6)
                .map(|i| {
                    let p = pos(x, i);
                    let d = [
                        self.center[0] - p[0],
                        self.center[1] - p[1],
                        self.center[2] - p[2],
                    ];
                    -self.strength * mass.of(i)
                        / (dot(d, d) + self.softening * self.softening).sqrt()
                })
                .sum(),
        )
    }
}

/// Vortex about an axis: f = m ω (â × v), a swirl that turns velocities about the axis
/// without doing work (the force a magnetic field exerts on a charge), so particles
/// circle the axis at angular speed ω.
#[derive(Debug, Clone)]
pub struct Vortex {
    /// Unit axis â.
    pub axis: [f64; 3],
    /// Angular speed ω (the sense follows the right-hand rule about −â).
    pub strength: f64,
}

impl Force for Vortex {
    fn name(&self) -> &'static str {
        "vortex"
    }
    fn closed_form(&self) -> Option<Closed> {
        Some(Closed::Vortex {
            axis: self.axis,
            strength: self.strength,
        })
    }
}

/// A damped spring between particles a and b: f_a = −(k(|d| − rest) + c (v_a − v_b)·d̂) d̂
/// with d = x_a − x_b, and f_b = −f_a; V = ½ k (|d| − rest)².
#[derive(Debug, Clone)]
pub struct Spring {
    /// First particle (index in the state).
    pub a: usize,
    /// Second particle.
    pub b: usize,
    /// Stiffness k.
    pub k: f64,
    /// Rest length.
    pub rest: f64,
    /// Damping c.
    pub damping: f64,
}

impl Force for Spring {
    fn name(&self) -> &'static str {
        "spring"
    }
    /// A spring whose end died breaks: it is dropped, as a constraint on a dead point is
    /// in Houdini. Before, its index ran past the state and the next frame panicked.
    fn max_index(&self) -> Option<usize> {
        Some(self.a.max(self.b))
    }
    fn reindex(&mut self, new_index: &[usize]) -> bool {
        match (new_index.get(self.a), new_index.get(self.b)) {
            (Some(&a), Some(&b)) if a != usize::MAX && b != usize::MAX => {
                (self.a, self.b) = (a, b);
                true
            }
            _ => false,
        }
    }
    fn uses_velocity(&self) -> bool {
        self.damping != 0.0
    }
    fn add(&mut self, _t: f64, _first: usize, x: &[f64], _mass: &Mass, f: &mut [f64]) {
        let (pa, pb, va, vb) = (
            pos(x, self.a),
            pos(x, self.b),
            vel(x, self.a),
            vel(x, self.b),
        );
        let d = [pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]];
        let len = dot(d, d).sqrt();
        if len == 0.0 {
            return;
        }
        let u = [d[0] / len, d[1] / len, d[2] / len];
        let vrel = [va[0] - vb[0], va[1] - vb[1], va[2] - vb[2]];
        let mag = self.k * (len - self.rest) + self.damping * dot(vrel, u);
        for k in 0..3 {
            f[3 * self.a + k] -= mag * u[k];
            f[3 * self.b + k] += mag * u[k];
        }
    }
    fn potential(&self, x: &[f64], _mass: &Mass) -> Option<f64> {
        let (pa, pb) = (pos(x, self.a), pos(x, self.b));
        let d = [pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]];
        let s = dot(d, d).sqrt() - self.rest;
        Some(0.5 * self.k * s * s)
    }
}

/// N-body gravity by direct summation with softening:
/// F_ij = G m_i m_j r_ij / (|r_ij|² + ε²)^{3/2}, V = −Σ_{i<j} G m_i m_j / sqrt(r² + ε²).
#[derive(Debug, Clone)]
pub struct NBody {
    /// Gravitational constant G.
    pub g: f64,
    /// Softening ε.
    pub softening: f64,
}

impl Force for NBody {
    fn name(&self) -> &'static str {
        "nbody"
    }
    fn uses_velocity(&self) -> bool {
        false
    }
    fn add(&mut self, _t: f64, _first: usize, x: &[f64], mass: &Mass, f: &mut [f64]) {
        let n = x.len() / 6;
        let e2 = self.softening * self.softening;
        for i in 0..n {
            let pi = pos(x, i);
            for j in i + 1..n {
                let pj = pos(x, j);
                let d = [pj[0] - pi[0], pj[1] - pi[1], pj[2] - pi[2]];
                let r2 = dot(d, d) + e2;
                let w = self.g * mass.of(i) * mass.of(j) / (r2 * r2.sqrt());
                for k in 0..3 {
                    f[3 * i + k] += w * d[k];
                    f[3 * j + k] -= w * d[k];
                }
            }
        }
    }
    fn potential(&self, x: &[f64], mass: &Mass) -> Option<f64> {
        let n = x.len() / 6;
        let e2 = self.softening * self.softening;
        let mut v = 0.0;
        for i in 0..n {
            for j in i + 1..n {
                let (pi, pj) = (pos(x, i), pos(x, j));
                let d = [pj[0] - pi[0], pj[1] - pi[1], pj[2] - pi[2]];
                v -= self.g * mass.of(i) * mass.of(j) / (dot(d, d) + e2).sqrt();
            }
        }
        Some(v)
    }
}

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
