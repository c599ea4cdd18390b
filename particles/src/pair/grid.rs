//! The cell list: particles sorted into cubic cells of at least the interaction
//! range, over an open or periodic box.

use super::*;

/// A uniform grid of cells, each at least `reach` wide, with the particles sorted by
/// cell (counting sort, so the order within a cell is the particles' order).
#[derive(Debug, Clone, Default)]
pub(crate) struct Grid {
    pub(super) lo: [f64; 3],
    pub(super) cell: [f64; 3],
    pub(super) dims: [usize; 3],
    pub(super) periodic: bool,
    pub(super) start: Vec<u32>,
    pub(super) items: Vec<u32>,
    pub(super) of: Vec<u32>,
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

    pub(super) fn coords(&self, p: [f64; 3]) -> [usize; 3] {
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

    pub(super) fn cell_of(&self, p: [f64; 3]) -> usize {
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

    pub(super) fn stencil_at(&self, c: [usize; 3], r: i64, half: bool) -> Cells {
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
    pub(super) ids: [usize; 125],
    pub(super) len: usize,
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
