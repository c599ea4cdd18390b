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

/// Blocks per tile for blockwise systems: three tile buffers of 256 particle blocks
/// (36 KB of f64) stay in L1/L2 through a whole step.
pub(crate) const TILE_BLOCKS: usize = 256;

/// First non-finite entries found by [`step_tiled`]: in the new state, and in f there.
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct TileCheck {
    pub(crate) state: Option<usize>,
    pub(crate) deriv: Option<usize>,
}

/// One fixed symplectic Euler or Verlet step of a blockwise system
/// ([`System::is_blockwise`]), a tile of blocks at a time: from y and k0 = f(t, y),
/// y(t + h) goes to `ynew` and f(t + h, ynew) to `fnew`, each written once while the
/// tile is in cache. Bit for bit the arithmetic of
/// [`step`] followed by the end-of-step evaluation; `tile` is scratch of at least
/// 2 · TILE_BLOCKS · block numbers; `t_new` is the time the step ends at (t + h, or
/// the end point itself on the last step).
#[allow(clippy::too_many_arguments)]
pub(crate) fn step_tiled<T: Real, S: State<T>, F: System<T, S>>(
    kind: Kind,
    sys: &mut F,
    t: T,
    h: T,
    t_new: T,
    y: &S,
    k0: &S,
    ynew: &mut S,
    fnew: &mut S,
    tile: &mut [T],
    evals: &mut usize,
) -> TileCheck {
    let n = y.dim();
    let block = sys.second_order_block().unwrap_or(n);
    let split = block / 2;
    let len = (TILE_BLOCKS * block).min(n);
    let (tmp, a1) = tile.split_at_mut(len);
    let hh = h / (T::one() + T::one());
    let th = t + h;
    let mut check = TileCheck::default();
    let (ys, ks) = (y.as_slice(), k0.as_slice());
    let (out, fs) = (ynew.as_mut_slice(), fnew.as_mut_slice());
    let mut start = 0;
    while start < n {
        let end = (start + len).min(n);
        let m = end - start;
        let first = start / block;
        let (yt, ot) = (&ys[start..end], &mut out[start..end]);
        let k = &ks[start..end];
        // Particle blocks (6) get a loop the compiler unrolls; other sizes the general one.
        match (kind, block) {
            (Kind::Euler, 6) => euler_tile::<T, 3>(h, yt, k, ot),
            (Kind::Euler, _) => euler_tile_dyn(split, h, yt, k, ot),
            _ => {
                let (tmp, a1) = (&mut tmp[..m], &mut a1[..m]);
                for ((yb, kb), (ob, tb)) in yt
                    .chunks_exact(block)
                    .zip(k.chunks_exact(block))
                    .zip(ot.chunks_exact_mut(block).zip(tmp.chunks_exact_mut(block)))
                {
                    for o in 0..split {
                        let v = o + split;
                        let vh = yb[v] + hh * kb[v];
                        ob[v] = vh;
                        tb[o] = yb[o] + h * vh;
                        tb[v] = vh + hh * kb[v];
                    }
                }
                sys.rhs_blocks(th, first, tmp, a1);
                for ((ob, tb), ab) in ot
                    .chunks_exact_mut(block)
                    .zip(tmp.chunks_exact(block))
                    .zip(a1.chunks_exact(block))
                {
                    for o in 0..split {
                        ob[o] = tb[o];
                        ob[o + split] = ob[o + split] + hh * ab[o + split];
                    }
                }
            }
        }
        let ft = &mut fs[start..end];
        sys.rhs_blocks(t_new, first, ot, ft);
        // v·0 is NaN exactly for non-finite v: a branch-free test of the whole tile,
        // and the position is looked for only when it fails.
        if check.state.is_none() && !all_finite(ot) {
            check.state = ot.iter().position(|v| !v.is_finite()).map(|i| start + i);
        }
        if check.deriv.is_none() && !all_finite(ft) {
            check.deriv = ft.iter().position(|v| !v.is_finite()).map(|i| start + i);
        }
        start = end;
    }
    // Counted as whole evaluations of f, as the untiled step would.
    *evals += if kind == Kind::Euler { 1 } else { 2 };
    check
}

/// Symplectic Euler on blocks of 2·H numbers (positions then velocities).
#[inline]
fn euler_tile<T: Real, const H: usize>(h: T, y: &[T], k: &[T], out: &mut [T]) {
    for ((yb, kb), ob) in y
        .chunks_exact(2 * H)
        .zip(k.chunks_exact(2 * H))
        .zip(out.chunks_exact_mut(2 * H))
    {
        for o in 0..H {
            let v1 = yb[o + H] + h * kb[o + H];
            ob[o + H] = v1;
            ob[o] = yb[o] + h * v1;
        }
    }
}

/// [`euler_tile`] for a block size known only at run time.
fn euler_tile_dyn<T: Real>(split: usize, h: T, y: &[T], k: &[T], out: &mut [T]) {
    let b = 2 * split;
    for ((yb, kb), ob) in y
        .chunks_exact(b)
        .zip(k.chunks_exact(b))
        .zip(out.chunks_exact_mut(b))
    {
        for o in 0..split {
            let v1 = yb[o + split] + h * kb[o + split];
            ob[o + split] = v1;
            ob[o] = yb[o] + h * v1;
        }
    }
}

/// Copies the velocities of `y` into the position slots of `f` (f = [v, a] per block),
/// making f(t, y) from an evaluation at the same positions and other velocities when
/// the acceleration ignores velocities.
pub(crate) fn set_velocity_part<T: Real, S: State<T>, F: System<T, S>>(sys: &F, y: &S, f: &mut S) {
    let n = y.dim();
    let block = sys.second_order_block().unwrap_or(n);
    let split = block / 2;
    for (yb, fb) in y
        .as_slice()
        .chunks_exact(block)
        .zip(f.as_mut_slice().chunks_exact_mut(block))
    {
        fb[..split].copy_from_slice(&yb[split..]);
    }
}

/// Whether every entry is finite, without a branch per entry (four partial sums of
/// v·0, which stay 0 unless some v is infinite or NaN).
#[inline]
fn all_finite<T: Real>(v: &[T]) -> bool {
    let mut acc = [T::zero(); 4];
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            acc[k] = acc[k] + c[k] * T::zero();
        }
    }
    let mut tail = T::zero();
    for &x in chunks.remainder() {
        tail = tail + x * T::zero();
    }
    (acc[0] + acc[1] + acc[2] + acc[3] + tail).is_finite()
}
