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
        self.rebuild_from(x.len() / 6, |i| pos(x, i), reach, period)
    }

    /// [`Grid::rebuild`] over the n positions `pos(i)`.
    pub(crate) fn rebuild_from(
        &mut self, n: usize, pos: impl Fn(usize) -> [f64; 3], reach: f64, period: Option<[f64; 3]>,
    ) {
        let (lo, ext, periodic) = match period {
            Some(l) => ([0.0; 3], l, true),
            None => {
                let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
                for i in 0..n {
                    let p = pos(i);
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
        // No more cells than about 2 per particle per axis-product, however sparse (a
        // periodic box keeps at least 3 a side where it fits them, so that its stencil
        // need not wrap): a box of 1e6 around a cutoff of 1e-3 would otherwise ask for
        // 1e27 cells. Fewer cells are only wider, never narrower than `reach`.
        let cap = ((2 * n.max(1)) as f64).cbrt().ceil().max(1.0) as usize;
        let cap = if periodic { cap.max(3) } else { cap };
        let dims = [0, 1, 2].map(|k| ((ext[k] / reach).floor() as usize).clamp(1, cap));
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
            let c = g.cell_of(pos(i));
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
        self.stencil_at(self.coords(pos(x, i)), r, half)
    }

    /// [`Grid::stencil`] around the cell `cell`.
    pub(crate) fn stencil_of_cell(&self, cell: usize, r: i64, half: bool) -> Cells {
        self.stencil_at(self.cell_coords(cell), r, half)
    }

    /// The coordinates of cell `cell`.
    #[inline]
    pub(crate) fn cell_coords(&self, cell: usize) -> [usize; 3] {
        let (dx, dy) = (self.dims[0], self.dims[1]);
        [cell % dx, (cell / dx) % dy, cell / (dx * dy)]
    }

    /// The cell at offset `o` (each |o| ≤ 2) from the cell at `c`, and the image its
    /// particles are seen in from there: wrapped in a periodic box (whose stencil must
    /// not wrap, see [`Grid::wraps`]; image −1 below the box, 1 above), None outside an
    /// open one.
    #[inline]
    pub(crate) fn offset_cell(&self, c: [usize; 3], o: [i64; 3]) -> Option<(usize, [i64; 3])> {
        let mut q = [0usize; 3];
        let mut m = [0i64; 3];
        for k in 0..3 {
            let d = self.dims[k] as i64;
            let mut v = c[k] as i64 + o[k];
            if self.periodic {
                if v < 0 {
                    v += d;
                    m[k] = -1;
                } else if v >= d {
                    v -= d;
                    m[k] = 1;
                }
            } else if v < 0 || v >= d {
                return None;
            }
            q[k] = v as usize;
        }
        Some(((q[2] * self.dims[1] + q[1]) * self.dims[0] + q[0], m))
    }

    /// The cells x0..=x1 of a row along x with nx cells, as segments (first, last,
    /// image): wrapped around a periodic box (image −1 or 1 for the part that wrapped),
    /// cut at the faces of an open one. At most two segments.
    #[inline]
    pub(crate) fn row_segments(
        &self, x0: i64, x1: i64, nx: i64,
    ) -> impl Iterator<Item = (usize, usize, i64)> {
        // Below the box (seen as image −1), inside, above (image 1).
        let zones = [
            (x0, x1.min(-1), -1),
            (x0.max(0), x1.min(nx - 1), 0),
            (x0.max(nx), x1, 1),
        ];
        let periodic = self.periodic;
        zones
            .into_iter()
            .filter(move |&(a, b, m)| a <= b && (periodic || m == 0))
            .map(move |(a, b, m)| ((a + m * -nx) as usize, (b + m * -nx) as usize, m))
    }

    /// The positions in `items` of cell `cell`'s particles.
    #[inline]
    pub(crate) fn range(&self, cell: usize) -> (usize, usize) {
        (self.start[cell] as usize, self.start[cell + 1] as usize)
    }

    fn stencil_at(&self, c: [usize; 3], r: i64, half: bool) -> Cells {
        let mut out = Cells::default();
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

/// One neighbour: its index in the list's cell order, shifted left by [`IMAGE_BITS`],
/// and the periodic image it is seen in, as a code 0..27 (for images −1, 0, 1 on each
/// axis of the box-wrapped positions, fixed when the list is built: between rebuilds
/// nobody moves more than half the skin, so the nearest image stays the nearest).
pub(crate) type Entry = u32;

/// Low bits of an [`Entry`] that hold the image code.
const IMAGE_BITS: u32 = 5;

/// The image code of images m ∈ {−1, 0, 1}³.
#[inline]
fn image_code(m: [i64; 3]) -> u32 {
    ((m[0] + 1) + 3 * (m[1] + 1) + 9 * (m[2] + 1)) as u32
}

/// The 27 image shifts l·m, by code (4 wide, for aligned loads; 32 entries, so that
/// any code's bits index it without a bounds check).
fn image_shifts(l: [f64; 3]) -> [[f64; 4]; 32] {
    let mut s = [[0.0; 4]; 32];
    for mz in -1..=1i64 {
        for my in -1..=1i64 {
            for mx in -1..=1i64 {
                let c = image_code([mx, my, mz]) as usize;
                s[c] = [l[0] * mx as f64, l[1] * my as f64, l[2] * mz as f64, 0.0];
            }
        }
    }
    s
}

/// A half neighbour list: for each particle, the others within `reach` when built, each
/// pair once, in fixed-size slots (so that the list builds in parallel, each particle
/// its own slot).
///
/// The particles are numbered in cell order (`perm`, the grid's counting sort): a
/// particle's neighbours are then near it in memory, the forward cells of a cell are a
/// few ranges of indices, and a fixed chunk of particles touches a narrow window of the
/// force buffers. In a periodic box each particle's position is taken modulo the box at
/// the build (`offset` is what was taken off), so that every listed pair is seen in an
/// image −1, 0 or 1 on each axis.
pub(crate) struct Neighbours {
    grid: Grid,
    slot: usize,
    count: Vec<u32>,
    list: Vec<Entry>,
    built_at: Vec<[f64; 3]>,
    /// perm[k]: the particle that is k-th in cell order; rank is its inverse.
    pub(crate) perm: Vec<u32>,
    pub(crate) rank: Vec<u32>,
    /// Per particle in cell order, the multiple of the box taken off its position.
    pub(crate) offset: Vec<[f64; 4]>,
    sorted: Vec<[f64; 4]>,
    wrapped: Vec<[f64; 3]>,
    cell_of: Vec<u32>,
    /// For each chunk of [`CHUNKS`], the range of particles (in cell order) its pairs
    /// touch: its own and those of its neighbours.
    pub(crate) window: [(usize, usize); CHUNKS],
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
            perm: Vec::new(),
            rank: Vec::new(),
            offset: Vec::new(),
            sorted: Vec::new(),
            wrapped: Vec::new(),
            cell_of: Vec::new(),
            window: [(0, 0); CHUNKS],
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
        crate::par::any(n, |i| {
            let (p, q) = (pos(x, i), self.built_at[i]);
            let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > h2
        })
    }

    pub(crate) fn build(&mut self, x: &[f64], reach: f64, period: Option<[f64; 3]>) {
        let n = x.len() / 6;
        let l = period.unwrap_or([0.0; 3]);
        let inv_l = period.map_or([0.0; 3], |l| l.map(|v| 1.0 / v));
        // Positions taken into the box [0, L) (the same numbers for the grid and the
        // list, so that a neighbour cell's image follows from how its index wrapped).
        self.wrapped.resize(n, [0.0; 3]);
        crate::par::fill(&mut self.wrapped, |i| {
            let p = pos(x, i);
            match period {
                Some(_) => [0, 1, 2].map(|k| {
                    let w = p[k] - l[k] * (p[k] * inv_l[k]).floor();
                    if w >= 0.0 && w < l[k] {
                        w
                    } else {
                        // Rounding at the box's faces: the face itself is cell 0's.
                        0.0
                    }
                }),
                None => p,
            }
        });
        // Cells of half the reach and a 5×5×5 stencil: 1.7 times fewer candidates than
        // reach-wide cells and 27.
        let wrapped = &self.wrapped;
        self.grid
            .rebuild_from(n, |i| wrapped[i], 0.5 * reach, period);
        let g = &self.grid;
        if let Some(l) = period {
            // A position a hair below L may round into cell 0 (and one at 0 into the
            // last cell): move it to that cell's side, so that positions and cells agree.
            for (i, w) in self.wrapped.iter_mut().enumerate() {
                let c = g.cell_coords(g.of[i] as usize);
                for k in 0..3 {
                    if c[k] == 0 && w[k] > 0.5 * l[k] {
                        w[k] -= l[k];
                    } else if c[k] + 1 == g.dims[k] && w[k] < 0.5 * l[k] {
                        w[k] += l[k];
                    }
                }
            }
        }
        self.perm.clear();
        self.perm.extend_from_slice(&g.items);
        self.rank.resize(n, 0);
        for (k, &i) in self.perm.iter().enumerate() {
            self.rank[i as usize] = k as u32;
        }
        self.offset.resize(n, [0.0; 4]);
        self.sorted.resize(n, [0.0; 4]);
        let (perm, wrapped) = (&self.perm, &self.wrapped);
        crate::par::fill(&mut self.offset, |k| {
            let i = perm[k] as usize;
            let (p, w) = (pos(x, i), wrapped[i]);
            [p[0] - w[0], p[1] - w[1], p[2] - w[2], 0.0]
        });
        crate::par::fill(&mut self.sorted, |k| {
            let w = wrapped[perm[k] as usize];
            [w[0], w[1], w[2], 0.0]
        });
        // Each particle's cell, in cell order: the cells' ranges of `items`.
        let mut cell_of = std::mem::take(&mut self.cell_of);
        cell_of.resize(n, 0);
        crate::par::fill(&mut cell_of, |k| g.of[perm[k] as usize]);
        let r2 = reach * reach;
        let wraps = g.wraps(2);
        self.count.resize(n, 0);
        loop {
            // One spare entry per slot: candidates are written unconditionally at the
            // next free place (see `take`), so a full slot needs somewhere harmless.
            let slot = self.slot;
            self.list.resize(n * (slot + 1), 0);
            let (g, sorted) = (&self.grid, &self.sorted);
            // Each particle fills its own slot and returns its count, which may exceed
            // the slot (the build is then redone with a larger one). Half list, each pair
            // once: from k's own cell the particles after k, from the forward half of
            // the stencil all of them (or, where the stencil wraps onto a cell twice in
            // a small periodic box, every distinct cell and the particles after k).
            let fill = |k: usize, out: &mut [Entry]| -> u32 {
                let p = sorted[k];
                let mut c = 0usize;
                // Candidates j seen in the image shift s (code `code`).
                // Branch-free: about three candidates in four are rejected, at random, so
                // each is written at the next free place and counted only if accepted.
                let last = out.len() - 1;
                let mut take = |j: usize, s: [f64; 3], code: u32, c: &mut usize| {
                    let q = sorted[j];
                    let d = [p[0] - q[0] - s[0], p[1] - q[1] - s[1], p[2] - q[2] - s[2]];
                    let accept = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < r2;
                    out[(*c).min(last)] = ((j as u32) << IMAGE_BITS) | code;
                    *c += accept as usize;
                };
                let own = cell_of[k] as usize;
                let zero = image_code([0; 3]);
                if wraps {
                    // A small periodic box: the nearest image pair by pair.
                    for &cell in g.stencil_of_cell(own, 2, false).as_slice() {
                        let (a, b) = g.range(cell);
                        for j in a.max(k + 1)..b {
                            let q = sorted[j];
                            let m = [0, 1, 2].map(|a| nearest((p[a] - q[a]) * inv_l[a]));
                            let s = [0, 1, 2].map(|a| l[a] * m[a]);
                            take(j, s, image_code(m.map(|v| v as i64)), &mut c);
                        }
                    }
                    return c as u32;
                }
                let (_, b) = g.range(own);
                for j in k + 1..b {
                    take(j, [0.0; 3], zero, &mut c);
                }
                // The forward cells as 13 rows along x (cells of a row are next to each
                // other in cell order, so a row is one range of particles, or two where
                // it wraps around a periodic box).
                let cc = g.cell_coords(own);
                for &(dy, dz, x0) in &FORWARD_ROWS {
                    let Some((first, m)) = g.offset_cell(cc, [0, dy, dz]) else {
                        continue;
                    };
                    let (cx, nx) = (cc[0] as i64, g.dims[0] as i64);
                    let row0 = first - cc[0];
                    for (lo, hi, mx) in g.row_segments(cx + x0, cx + 2, nx) {
                        let mm = [mx, m[1], m[2]];
                        let s = [0, 1, 2].map(|a| l[a] * mm[a] as f64);
                        let (a, _) = g.range(row0 + lo);
                        let (_, b) = g.range(row0 + hi);
                        let code = image_code(mm);
                        for j in a..b {
                            take(j, s, code, &mut c);
                        }
                    }
                }
                c as u32
            };
            crate::par::for_each_slot(&mut self.list, slot + 1, &mut self.count, fill);
            let most = self.count.iter().copied().max().unwrap_or(0) as usize;
            if most <= slot {
                break;
            }
            self.slot = most + most / 4 + 8;
        }
        self.cell_of = cell_of;
        let mut window = [(0, 0); CHUNKS];
        let this = &*self;
        crate::par::for_each_item(&mut window, |c, w| {
            let (a, b) = (c * n / CHUNKS, (c + 1) * n / CHUNKS);
            let (mut lo, mut hi) = (a, b);
            for k in a..b {
                for &e in this.of(k) {
                    let j = (e >> IMAGE_BITS) as usize;
                    lo = lo.min(j);
                    hi = hi.max(j + 1);
                }
            }
            *w = (lo, hi);
        });
        self.window = window;
        self.built_at.resize(n, [0.0; 3]);
        crate::par::fill(&mut self.built_at, |i| pos(x, i));
        self.builds += 1;
    }

    /// The neighbours of the k-th particle in cell order.
    #[inline]
    pub(crate) fn of(&self, k: usize) -> &[Entry] {
        let at = k * (self.slot + 1);
        &self.list[at..at + self.count[k] as usize]
    }
}

/// The forward half of the 5×5×5 stencil as rows along x, (dy, dz, first dx), in
/// (dz, dy) order: the rows with dz = 0 and dy > 0, or dz > 0, from dx = −2, and the
/// own row from dx = 1.
const FORWARD_ROWS: [(i64, i64, i64); 13] = [
    (1, 0, -2),
    (2, 0, -2),
    (-2, 1, -2),
    (-1, 1, -2),
    (0, 1, -2),
    (1, 1, -2),
    (2, 1, -2),
    (-2, 2, -2),
    (-1, 2, -2),
    (0, 2, -2),
    (1, 2, -2),
    (2, 2, -2),
    (0, 0, 1),
];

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
        epsilon: f64, sigma: f64, cutoff: f64, skin: f64, period: Option<[f64; 3]>,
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

    /// The pair forces of chunk `c` of the particles (in cell order) into `buf`, 3 per
    /// particle of the chunk's window, zeroed here: each listed pair within the cutoff
    /// adds to both of its particles.
    fn chunk_forces(&self, x: &[[f64; 4]], shifts: &[[f64; 4]; 32], c: usize, buf: &mut [f64]) {
        let (lo, hi) = self.neigh.window[c];
        let buf = &mut buf[..3 * (hi - lo)];
        buf.iter_mut().for_each(|v| *v = 0.0);
        let n = x.len();
        let (s2, rc2, e24) = (
            self.sigma * self.sigma,
            self.rc * self.rc,
            24.0 * self.epsilon,
        );
        for i in c * n / CHUNKS..(c + 1) * n / CHUNKS {
            let p = x[i];
            let mut f = [0.0; 3];
            for &e in self.neigh.of(i) {
                let j = (e >> IMAGE_BITS) as usize;
                let q = x[j];
                // The image fixed at the last build (0 in an open box).
                let s = shifts[(e & ((1 << IMAGE_BITS) - 1)) as usize];
                let d = [0, 1, 2].map(|k| p[k] - q[k] - s[k]);
                let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                // Branch-free: about a third of the listed pairs lie in the skin, beyond
                // the cutoff, and a mispredicted branch costs more than the arithmetic.
                // (The compiler turns selects of values into branches; a mask of bits it
                // leaves alone.)
                let inside = r2 < rc2;
                let mask = (inside as u64).wrapping_neg();
                let r2c = f64::from_bits((r2.to_bits() & mask) | (rc2.to_bits() & !mask));
                let inv = 1.0 / r2c;
                let sr2 = s2 * inv;
                let sr6 = sr2 * sr2 * sr2;
                let w = f64::from_bits((e24 * sr6 * (2.0 * sr6 - 1.0) * inv).to_bits() & mask);
                let bj = &mut buf[3 * (j - lo)..3 * (j - lo) + 3];
                for k in 0..3 {
                    f[k] += w * d[k];
                    bj[k] -= w * d[k];
                }
            }
            for k in 0..3 {
                buf[3 * (i - lo) + k] += f[k];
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
        // Positions alone, 32 bytes each, in the list's cell order, with the multiple of
        // the box taken off at the build: the neighbour loop touches half the lines, and
        // neighbours sit near each other.
        let nb = &self.neigh;
        self.packed.resize(nb.perm.len(), [0.0; 4]);
        crate::par::fill(&mut self.packed, |k| {
            let (i, o) = (nb.perm[k] as usize, nb.offset[k]);
            [
                x[6 * i] - o[0],
                x[6 * i + 1] - o[1],
                x[6 * i + 2] - o[2],
                0.0,
            ]
        });
        let shifts = image_shifts(self.period.unwrap_or([0.0; 3]));
        let mut bufs = std::mem::take(&mut self.bufs);
        bufs.resize_with(CHUNKS, Vec::new);
        for (b, &(lo, hi)) in bufs.iter_mut().zip(&self.neigh.window) {
            b.resize(3 * (hi - lo), 0.0);
        }
        let (this, packed) = (&*self, &self.packed);
        crate::par::for_each_item(&mut bufs, |c, b| this.chunk_forces(packed, &shifts, c, b));
        // Each particle's force from the chunks whose window holds it, in chunk order.
        let (bufs_ref, nb) = (&bufs, &self.neigh);
        crate::par::for_each_block(f, 3, |i, fi| {
            let k = nb.rank[i] as usize;
            for (b, &(lo, hi)) in bufs_ref.iter().zip(&nb.window) {
                if (lo..hi).contains(&k) {
                    for a in 0..3 {
                        fi[a] += b[3 * (k - lo) + a];
                    }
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
