//! Short-range pair interactions: a cell list (the lecture's "buckets") over an open or
//! periodic box, a Verlet neighbour list with a skin built from it and rebuilt when any
//! particle has moved more than half the skin (LAMMPS's `neigh_modify check yes`), and
//! the Lennard-Jones force on that list.
//!
//! The lists are half lists (each pair once, Newton's third law), and the forces are
//! summed over a fixed partition of the particles into [`CHUNKS`] chunks, each into its
//! own buffer, the buffers then added in chunk order: the same sums in the same order
//! however many threads run the chunks, so the forces are the same to the bit with 1
//! or many threads (feature `parallel`).

use crate::forces::Force;
use crate::Mass;

#[inline]
fn pos(x: &[f64], i: usize) -> [f64; 3] {
    [x[6 * i], x[6 * i + 1], x[6 * i + 2]]
}

/// The nearest integer (ties to even) by the 1.5·2⁵² trick: two additions instead of
/// a libm call (`round` has no instruction on baseline x86-64); exact for |v| < 2⁵¹.
#[inline(always)]
fn nearest(v: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    (v + MAGIC) - MAGIC
}

/// Minimum-image difference a − b in a periodic box (or the plain difference).
#[inline(always)]
pub(crate) fn diff(a: [f64; 3], b: [f64; 3], period: Option<[f64; 3]>) -> [f64; 3] {
    let mut d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    if let Some(l) = period {
        for k in 0..3 {
            d[k] -= l[k] * nearest(d[k] / l[k]);
        }
    }
    d
}

/// A uniform grid of cells, each at least `reach` wide, with the particles sorted by
/// cell (counting sort, so the order within a cell is the particles' order).
#[derive(Debug, Clone, Default)]
pub(crate) struct Grid {
    lo: [f64; 3],
    cell: [f64; 3],
    dims: [usize; 3],
    periodic: bool,
    start: Vec<u32>,
    items: Vec<u32>,
    of: Vec<u32>,
}

impl Grid {
    /// The grid over the n particles of `x` (6 numbers each) for interactions up to
    /// `reach`; a periodic box has its origin at 0.
    pub(crate) fn build(x: &[f64], reach: f64, period: Option<[f64; 3]>) -> Self {
        let mut g = Self::default();
        g.rebuild(x, reach, period);
        g
    }

    /// [`Grid::build`] into this grid's buffers (no allocation once they are large
    /// enough).
    pub(crate) fn rebuild(&mut self, x: &[f64], reach: f64, period: Option<[f64; 3]>) {
        let n = x.len() / 6;
        let (lo, ext, periodic) = match period {
            Some(l) => ([0.0; 3], l, true),
            None => {
                let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
                for i in 0..n {
                    let p = pos(x, i);
                    for k in 0..3 {
                        lo[k] = lo[k].min(p[k]);
                        hi[k] = hi[k].max(p[k]);
                    }
                }
                if n == 0 {
                    (lo, hi) = ([0.0; 3], [0.0; 3]);
                }
                (lo, [0, 1, 2].map(|k| (hi[k] - lo[k]).max(0.0)), false)
            }
        };
        // No more cells than about 2 per particle per axis-product, however sparse.
        let cap = ((2 * n.max(1)) as f64).cbrt().ceil().max(1.0) as usize;
        let dims = [0, 1, 2].map(|k| {
            let d = (ext[k] / reach).floor() as usize;
            if periodic {
                d.max(1)
            } else {
                d.clamp(1, cap.max(1))
            }
        });
        let cell = [0, 1, 2].map(|k| {
            if periodic {
                ext[k] / dims[k] as f64
            } else {
                (ext[k] / dims[k] as f64).max(reach)
            }
        });
        let g = self;
        (g.lo, g.cell, g.dims, g.periodic) = (lo, cell, dims, periodic);
        g.start.clear();
        g.start.resize(dims[0] * dims[1] * dims[2] + 1, 0);
        g.items.resize(n, 0);
        g.of.resize(n, 0);
        for i in 0..n {
            let c = g.cell_of(pos(x, i));
            g.of[i] = c as u32;
            g.start[c + 1] += 1;
        }
        for c in 0..g.start.len() - 1 {
            g.start[c + 1] += g.start[c];
        }
        // Place each particle at its cell's running start, then shift the starts back.
        for i in 0..n {
            let c = g.of[i] as usize;
            g.items[g.start[c] as usize] = i as u32;
            g.start[c] += 1;
        }
        for c in (1..g.start.len()).rev() {
            g.start[c] = g.start[c - 1];
        }
        g.start[0] = 0;
    }

    fn coords(&self, p: [f64; 3]) -> [usize; 3] {
        [0, 1, 2].map(|k| {
            let d = self.dims[k] as i64;
            let c = ((p[k] - self.lo[k]) / self.cell[k]).floor();
            let c = if c.is_finite() { c as i64 } else { 0 };
            if self.periodic {
                c.rem_euclid(d) as usize
            } else {
                c.clamp(0, d - 1) as usize
            }
        })
    }

    fn cell_of(&self, p: [f64; 3]) -> usize {
        let c = self.coords(p);
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// The cells next to particle i's (its own included), each once, in a fixed order.
    pub(crate) fn around(&self, x: &[f64], i: usize) -> Cells {
        self.around_r(x, i, 1)
    }

    /// The cells within `r` cells of particle i's on each axis (r ≤ 2), each once.
    pub(crate) fn around_r(&self, x: &[f64], i: usize, r: i64) -> Cells {
        self.stencil(x, i, r, false)
    }

    /// Whether the stencil of radius r wraps onto a cell twice (small periodic boxes).
    pub(crate) fn wraps(&self, r: i64) -> bool {
        self.periodic && self.dims.iter().any(|&d| (d as i64) < 2 * r + 1)
    }

    /// The cells within r of particle i's; with `half`, only those at offsets after
    /// (0, 0, 0) in (z, y, x) order, so that two cells see each other from one side
    /// only (its own cell excluded). `half` needs a stencil that does not wrap.
    pub(crate) fn stencil(&self, x: &[f64], i: usize, r: i64, half: bool) -> Cells {
        let mut out = Cells::default();
        let c = self.coords(pos(x, i));
        // Small periodic boxes wrap onto the same cell twice: only they need the check.
        let wraps = self.wraps(r);
        for dz in -r..=r {
            for dy in -r..=r {
                for dx in -r..=r {
                    if half && (dz, dy, dx) <= (0, 0, 0) {
                        continue;
                    }
                    let mut q = [0usize; 3];
                    let mut ok = true;
                    for (k, d) in [dx, dy, dz].into_iter().enumerate() {
                        let v = c[k] as i64 + d;
                        let dk = self.dims[k] as i64;
                        if self.periodic {
                            q[k] = v.rem_euclid(dk) as usize;
                        } else if v < 0 || v >= dk {
                            ok = false;
                        } else {
                            q[k] = v as usize;
                        }
                    }
                    if ok {
                        let id = (q[2] * self.dims[1] + q[1]) * self.dims[0] + q[0];
                        if !wraps || !out.as_slice().contains(&id) {
                            out.ids[out.len] = id;
                            out.len += 1;
                        }
                    }
                }
            }
        }
        out
    }

    /// The particles of cell c.
    pub(crate) fn members(&self, c: usize) -> &[u32] {
        &self.items[self.start[c] as usize..self.start[c + 1] as usize]
    }
}

/// Up to 125 cell ids (no allocation).
pub(crate) struct Cells {
    ids: [usize; 125],
    len: usize,
}

impl Default for Cells {
    fn default() -> Self {
        Self {
            ids: [0; 125],
            len: 0,
        }
    }
}

impl Cells {
    pub(crate) fn as_slice(&self) -> &[usize] {
        &self.ids[..self.len]
    }
}

/// One neighbour: its index and the periodic image it is seen in (multiples of the box
/// on each axis, fixed when the list is built: between rebuilds nobody moves more than
/// half the skin, so the nearest image stays the nearest).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Entry {
    pub(crate) j: u32,
    pub(crate) image: [i8; 3],
}

/// A half neighbour list: for each particle, the higher-numbered others within `reach`
/// when built, in fixed-size slots (so that the list builds in parallel, each particle
/// its own slot).
pub(crate) struct Neighbours {
    grid: Grid,
    slot: usize,
    count: Vec<u32>,
    list: Vec<Entry>,
    built_at: Vec<[f64; 3]>,
    /// Rebuilds so far.
    pub(crate) builds: usize,
}

impl Neighbours {
    pub(crate) fn new() -> Self {
        Self {
            grid: Grid::default(),
            slot: 64,
            count: Vec::new(),
            list: Vec::new(),
            built_at: Vec::new(),
            builds: 0,
        }
    }

    /// Whether some particle has moved more than `half_skin` since the list was built
    /// (or the count changed).
    pub(crate) fn stale(&self, x: &[f64], half_skin: f64) -> bool {
        let n = x.len() / 6;
        if n != self.built_at.len() || self.builds == 0 {
            return true;
        }
        let h2 = half_skin * half_skin;
        (0..n).any(|i| {
            let (p, q) = (pos(x, i), self.built_at[i]);
            let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > h2
        })
    }

    pub(crate) fn build(&mut self, x: &[f64], reach: f64, period: Option<[f64; 3]>) {
        let n = x.len() / 6;
        // Cells of half the reach and a 5×5×5 stencil: 1.7 times fewer candidates than
        // reach-wide cells and 27.
        self.grid.rebuild(x, 0.5 * reach, period);
        let r2 = reach * reach;
        let inv_l = period.map_or([0.0; 3], |l| l.map(|v| 1.0 / v));
        self.count.resize(n, 0);
        loop {
            let slot = self.slot;
            self.list.resize(n * slot, Entry::default());
            let g = &self.grid;
            // Each particle fills its own slot and returns its count, which may exceed
            // the slot (the build is then redone with a larger one).
            // Half list, each pair once: from i's own cell the higher-numbered particles,
            // from the forward half of the stencil all of them (or, where the stencil
            // wraps, every cell and the higher-numbered particles).
            let wraps = g.wraps(2);
            let fill = |i: usize, out: &mut [Entry]| -> u32 {
                let p = pos(x, i);
                let mut c = 0usize;
                let own = g.cell_of(p);
                let cells = g.stencil(x, i, 2, !wraps);
                let all = std::iter::once(own)
                    .filter(|_| !wraps)
                    .chain(cells.as_slice().iter().copied());
                for cell in all {
                    let by_index = wraps || cell == own;
                    for &j in g.members(cell) {
                        if by_index && j as usize <= i {
                            continue;
                        }
                        let q = pos(x, j as usize);
                        let mut d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
                        let mut image = [0i8; 3];
                        if let Some(l) = period {
                            for k in 0..3 {
                                let m = nearest(d[k] * inv_l[k]);
                                d[k] -= l[k] * m;
                                image[k] = m.clamp(-127.0, 127.0) as i8;
                            }
                        }
                        if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < r2 {
                            if c < out.len() {
                                out[c] = Entry { j, image };
                            }
                            c += 1;
                        }
                    }
                }
                c as u32
            };
            crate::par::for_each_slot(&mut self.list, slot, &mut self.count, fill);
            let most = self.count.iter().copied().max().unwrap_or(0) as usize;
            if most <= slot {
                break;
            }
            self.slot = most + most / 4 + 8;
        }
        self.built_at.clear();
        self.built_at.extend((0..n).map(|i| pos(x, i)));
        self.builds += 1;
    }

    #[inline]
    pub(crate) fn of(&self, i: usize) -> &[Entry] {
        &self.list[i * self.slot..i * self.slot + self.count[i] as usize]
    }
}

/// How many chunks the particles are split into for the force sums (fixed, so that
/// the sums do not depend on the thread count).
pub const CHUNKS: usize = 8;

/// Lennard-Jones: V(r) = 4ε((σ/r)¹² − (σ/r)⁶) for r < r_c, on a Verlet neighbour list
/// with a skin. The potential energy is shifted by −V(r_c) (so that it is continuous at
/// the cutoff); the force is not (it jumps by V'(r_c) there, as LAMMPS's `lj/cut`).
pub struct LennardJones {
    epsilon: f64,
    sigma: f64,
    rc: f64,
    skin: f64,
    period: Option<[f64; 3]>,
    neigh: Neighbours,
    packed: Vec<[f64; 4]>,
    bufs: Vec<Vec<f64>>,
}

impl LennardJones {
    /// ε, σ, the cutoff in units of σ, the skin (absolute) and an optional periodic box
    /// [0, L]³ (minimum image; each L must be at least twice cutoff + skin).
    pub fn new(
        epsilon: f64,
        sigma: f64,
        cutoff: f64,
        skin: f64,
        period: Option<[f64; 3]>,
    ) -> Result<Self, String> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !ok(epsilon) || !ok(sigma) || !ok(cutoff) {
            return Err(format!(
                "epsilon, sigma and cutoff must be > 0 (got {epsilon}, {sigma}, {cutoff})"
            ));
        }
        if !(skin.is_finite() && skin >= 0.0) {
            return Err(format!("skin must be >= 0 (got {skin})"));
        }
        let rc = cutoff * sigma;
        if let Some(l) = period {
            if l.iter()
                .any(|v| !(v.is_finite() && *v >= 2.0 * (rc + skin)))
            {
                return Err(format!(
                    "the periodic box {l:?} must be at least 2 (cutoff + skin) = {} wide on every axis",
                    2.0 * (rc + skin)
                ));
            }
        }
        Ok(Self {
            epsilon,
            sigma,
            rc,
            skin,
            period,
            neigh: Neighbours::new(),
            packed: Vec::new(),
            bufs: Vec::new(),
        })
    }

    /// Neighbour-list builds so far.
    pub fn builds(&self) -> usize {
        self.neigh.builds
    }

    /// The pair forces of chunk `c` of the particles into `buf` (3 per particle, zeroed
    /// here): each listed pair within the cutoff adds to both of its particles.
    fn chunk_forces(&self, x: &[[f64; 4]], c: usize, buf: &mut [f64]) {
        buf.iter_mut().for_each(|v| *v = 0.0);
        let n = x.len();
        let (s2, rc2, e24) = (
            self.sigma * self.sigma,
            self.rc * self.rc,
            24.0 * self.epsilon,
        );
        let l = self.period.unwrap_or([0.0; 3]);
        for i in c * n / CHUNKS..(c + 1) * n / CHUNKS {
            let p = x[i];
            let mut f = [0.0; 3];
            for e in self.neigh.of(i) {
                let j = e.j as usize;
                let q = x[j];
                // The image fixed at the last build (0 in an open box).
                let d = [0, 1, 2].map(|k| p[k] - q[k] - l[k] * f64::from(e.image[k]));
                let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                // Branch-free: about a third of the listed pairs lie in the skin, beyond
                // the cutoff, and a mispredicted branch costs more than the arithmetic.
                let inside = r2 < rc2;
                let inv = 1.0 / if inside { r2 } else { rc2 };
                let sr2 = s2 * inv;
                let sr6 = sr2 * sr2 * sr2;
                let w = if inside {
                    e24 * sr6 * (2.0 * sr6 - 1.0) * inv
                } else {
                    0.0
                };
                for k in 0..3 {
                    f[k] += w * d[k];
                    buf[3 * j + k] -= w * d[k];
                }
            }
            for k in 0..3 {
                buf[3 * i + k] += f[k];
            }
        }
    }

    fn pair_energy(&self, r2: f64) -> f64 {
        let v = |r2: f64| {
            let sr6 = (self.sigma * self.sigma / r2).powi(3);
            4.0 * self.epsilon * (sr6 * sr6 - sr6)
        };
        v(r2) - v(self.rc * self.rc)
    }
}

impl Force for LennardJones {
    fn name(&self) -> &'static str {
        "lennard-jones"
    }
    fn uses_velocity(&self) -> bool {
        false
    }
    fn add(&mut self, _t: f64, _first: usize, x: &[f64], _mass: &Mass, f: &mut [f64]) {
        if self.neigh.stale(x, 0.5 * self.skin) {
            self.neigh.build(x, self.rc + self.skin, self.period);
        }
        // Positions alone, 32 bytes each: the neighbour loop touches half the lines.
        self.packed.clear();
        self.packed
            .extend(x.chunks_exact(6).map(|b| [b[0], b[1], b[2], 0.0]));
        let n = self.packed.len();
        let mut bufs = std::mem::take(&mut self.bufs);
        bufs.resize_with(CHUNKS, Vec::new);
        bufs.iter_mut().for_each(|b| b.resize(3 * n, 0.0));
        let (this, packed) = (&*self, &self.packed);
        crate::par::for_each_item(&mut bufs, |c, b| this.chunk_forces(packed, c, b));
        let bufs_ref = &bufs;
        crate::par::for_each_block(f, 3, |i, fi| {
            for b in bufs_ref {
                for k in 0..3 {
                    fi[k] += b[3 * i + k];
                }
            }
        });
        self.bufs = bufs;
    }
    fn potential(&self, x: &[f64], _mass: &Mass) -> Option<f64> {
        let g = Grid::build(x, self.rc, self.period);
        let rc2 = self.rc * self.rc;
        let mut v = 0.0;
        for i in 0..x.len() / 6 {
            let p = pos(x, i);
            for &c in g.around(x, i).as_slice() {
                for &j in g.members(c) {
                    if (j as usize) > i {
                        let d = diff(p, pos(x, j as usize), self.period);
                        let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                        if r2 < rc2 {
                            v += self.pair_energy(r2);
                        }
                    }
                }
            }
        }
        Some(v)
    }
}
