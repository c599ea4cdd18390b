//! Symplectic methods for second-order systems x'' = a(t, x, v).
//!
//! The state is one vector of positions then velocities, `[x, v]` (the particle
//! layout), and the acceleration is the second half of the first-order right-hand side
//! f(t, [x, v]) = [v, a], so every first-order method runs on the same problem too
//! (DESIGN.md, "Second-order systems"). Fixed steps; the dense output is the cubic
//! Hermite interpolant. Forces that depend on v (drag) are evaluated at a predicted
//! end-of-step velocity, v½ + (h/2)·a₀, which keeps velocity Verlet second order;
//! for them the method is no longer exactly symplectic (nor Yoshida's composition
//! fourth order), as for any explicit scheme.

/// Which composition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Euler,
    Verlet,
    Yoshida4,
}

/// Registry name of a scheme kind.
pub(crate) fn name_of(k: Kind) -> &'static str {
    ALL.iter()
        .find(|s| s.kind == k)
        .map(|s| s.name)
        .unwrap_or("symplectic")
}

/// A symplectic scheme, as listed by `tangent methods`.
#[derive(Debug)]
pub struct SymplecticScheme {
    /// Registry name.
    pub name: &'static str,
    /// Order.
    pub order: u32,
    /// Acceleration evaluations per step (counting the end-of-step one).
    pub evals_per_step: usize,
    /// Where it comes from.
    pub source: &'static str,
    pub(crate) kind: Kind,
}

/// Symplectic Euler (velocity first): v₁ = v₀ + h a(x₀, v₀), x₁ = x₀ + h v₁.
pub const SYMPLECTIC_EULER: SymplecticScheme = SymplecticScheme {
    name: "symplectic-euler",
    order: 1,
    evals_per_step: 1,
    source: "Hairer, Lubich & Wanner, Geometric Numerical Integration, §I.1.2",
    kind: Kind::Euler,
};

/// Velocity Verlet / leapfrog (Störmer–Verlet), second order, time-reversible.
pub const VELOCITY_VERLET: SymplecticScheme = SymplecticScheme {
    name: "velocity-verlet",
    order: 2,
    evals_per_step: 2,
    source: "L. Verlet, Phys. Rev. 159 (1967) 98-103; Hairer, Lubich & Wanner, §I.1.4",
    kind: Kind::Verlet,
};

/// Yoshida's fourth-order composition of three Verlet steps, weights
/// w₁ = 1/(2 − 2^{1/3}), w₀ = −2^{1/3}/(2 − 2^{1/3}).
pub const YOSHIDA4: SymplecticScheme = SymplecticScheme {
    name: "yoshida4",
    order: 4,
    evals_per_step: 6,
    source: "H. Yoshida, Phys. Lett. A 150 (1990) 262-268",
    kind: Kind::Yoshida4,
};

/// Every symplectic scheme, in listing order.
pub const ALL: &[&SymplecticScheme] = &[&SYMPLECTIC_EULER, &VELOCITY_VERLET, &YOSHIDA4];

use crate::{Real, State, System};

/// Where positions and velocities sit: the state is a sequence of blocks of `block`
/// numbers, positions in the first half of each block and velocities in the second
/// ([`System::second_order_block`]; one block = the whole state by default).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    block: usize,
    split: usize,
    half: usize,
}

impl Layout {
    pub(crate) fn of<T: Real, S: State<T>, F: System<T, S>>(sys: &F, n: usize) -> Self {
        let block = sys.second_order_block().unwrap_or(n);
        Self {
            block,
            split: block / 2,
            half: n / 2,
        }
    }
    /// State indices of the k-th position and its velocity.
    #[inline(always)]
    fn at(self, k: usize) -> (usize, usize) {
        let (b, o) = (k / self.split, k % self.split);
        let p = b * self.block + o;
        (p, p + self.split)
    }
}

/// One step from (t, y) with k0 = f(t, y); writes y(t + h) into `ynew`. `scratch`
/// receives intermediate f values and `ytmp` intermediate states.
#[allow(clippy::too_many_arguments)]
pub(crate) fn step<T: Real, S: State<T>, F: System<T, S>>(
    kind: Kind,
    sys: &mut F,
    t: T,
    h: T,
    y: &S,
    k0: &S,
    ynew: &mut S,
    scratch: &mut S,
    ytmp: &mut S,
    evals: &mut usize,
) {
    let two = T::one() + T::one();
    let lay = Layout::of(sys, y.dim());
    match kind {
        Kind::Euler => {
            let (ys, a, out) = (y.as_slice(), k0.as_slice(), ynew.as_mut_slice());
            for k in 0..lay.half {
                let (p, v) = lay.at(k);
                let v1 = ys[v] + h * a[v];
                out[v] = v1;
                out[p] = ys[p] + h * v1;
            }
        }
        Kind::Verlet => {
            ynew.copy_from(y);
            scratch.copy_from(k0);
            verlet(sys, t, h, ynew, scratch, ytmp, false, evals, lay);
        }
        Kind::Yoshida4 => {
            let cbrt2 = two.cbrt();
            let w1 = T::one() / (two - cbrt2);
            let w0 = -cbrt2 * w1;
            ynew.copy_from(y);
            scratch.copy_from(k0);
            let mut ts = t;
            for (s, w) in [w1, w0, w1].into_iter().enumerate() {
                let hs = w * h;
                verlet(sys, ts, hs, ynew, scratch, ytmp, s < 2, evals, lay);
                ts = ts + hs;
            }
        }
    }
}

/// A Verlet step of size h in place on `y` = [x, v], with `a` holding f(t, y) on
/// entry; with `refresh`, `a` holds f(t + h, y_new) on exit.
#[allow(clippy::too_many_arguments)]
fn verlet<T: Real, S: State<T>, F: System<T, S>>(
    sys: &mut F,
    t: T,
    h: T,
    y: &mut S,
    a: &mut S,
    ytmp: &mut S,
    refresh: bool,
    evals: &mut usize,
    lay: Layout,
) {
    let hh = h / (T::one() + T::one());
    {
        // ytmp = [x₁, v½ + (h/2)a₀]; y keeps v½ in its velocity half until the update.
        let (av, tmp) = (a.as_slice(), ytmp.as_mut_slice());
        let ys = y.as_mut_slice();
        for k in 0..lay.half {
            let (p, v) = lay.at(k);
            let vh = ys[v] + hh * av[v];
            ys[v] = vh;
            tmp[p] = ys[p] + h * vh;
            tmp[v] = vh + hh * av[v];
        }
    }
    sys.rhs(t + h, ytmp, a);
    *evals += 1;
    {
        let (tmp, av, ys) = (ytmp.as_slice(), a.as_slice(), y.as_mut_slice());
        for k in 0..lay.half {
            let (p, v) = lay.at(k);
            ys[p] = tmp[p];
            ys[v] = ys[v] + hh * av[v];
        }
    }
    if refresh {
        sys.rhs(t + h, y, a);
        *evals += 1;
    }
}
