//! The Verlet neighbour list: a half list of pairs within cutoff + skin, built from
//! the cell list and rebuilt once any particle has moved more than half the skin.

use super::*;

/// One neighbour: its index in the list's cell order, shifted left by [`IMAGE_BITS`],
/// and the periodic image it is seen in, as a code 0..27 (for images −1, 0, 1 on each
/// axis of the box-wrapped positions, fixed when the list is built: between rebuilds
/// nobody moves more than half the skin, so the nearest image stays the nearest).
pub(crate) type Entry = u32;

/// Low bits of an [`Entry`] that hold the image code.
pub(super) const IMAGE_BITS: u32 = 5;

/// The image code of images m ∈ {−1, 0, 1}³.
#[inline]
pub(super) fn image_code(m: [i64; 3]) -> u32 {
    ((m[0] + 1) + 3 * (m[1] + 1) + 9 * (m[2] + 1)) as u32
}

/// The 27 image shifts l·m, by code (4 wide, for aligned loads; 32 entries, so that
/// any code's bits index it without a bounds check).
pub(super) fn image_shifts(l: [f64; 3]) -> [[f64; 4]; 32] {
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
    pub(super) grid: Grid,
    pub(super) slot: usize,
    pub(super) count: Vec<u32>,
    pub(super) list: Vec<Entry>,
    pub(super) built_at: Vec<[f64; 3]>,
    /// perm[k]: the particle that is k-th in cell order; rank is its inverse.
    pub(crate) perm: Vec<u32>,
    pub(crate) rank: Vec<u32>,
    /// Per particle in cell order, the multiple of the box taken off its position.
    pub(crate) offset: Vec<[f64; 4]>,
    pub(super) sorted: Vec<[f64; 4]>,
    pub(super) wrapped: Vec<[f64; 3]>,
    pub(super) cell_of: Vec<u32>,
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

    /// Whether there is no list yet for these particles (none built, or the count
    /// changed).
    pub(crate) fn unbuilt_for(&self, x: &[f64]) -> bool {
        x.len() / 6 != self.built_at.len() || self.builds == 0
    }

    /// Whether some particle has moved more than `half_skin` since the list was built
    /// (or there is none for these particles).
    pub(crate) fn stale(&self, x: &[f64], half_skin: f64) -> bool {
        let n = x.len() / 6;
        if self.unbuilt_for(x) {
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
pub(super) const FORWARD_ROWS: [(i64, i64, i64); 13] = [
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
