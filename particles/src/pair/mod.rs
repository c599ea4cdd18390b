//! Short-range pair interactions: a cell list (the lecture's "buckets") over an open or
//! periodic box, a Verlet neighbour list with a skin built from it and rebuilt when any
//! particle has moved more than half the skin (LAMMPS's `neigh_modify every 1 check
//! yes`) or, if asked, every n force evaluations unchecked ([`Rebuild`]), and the
//! Lennard-Jones force on that list.
//!
//! The lists are half lists (each pair once, Newton's third law), and the forces are
//! summed over a fixed partition of the particles into [`CHUNKS`] chunks, each into its
//! own buffer, the buffers then added in chunk order: the same sums in the same order
//! however many threads run the chunks, so the forces are the same to the bit with 1
//! or many threads (feature `parallel`).

mod grid;
mod neighbours;

pub(crate) use grid::Grid;
use neighbours::{image_shifts, Neighbours, IMAGE_BITS};

use crate::forces::{outer, scaled_plus_identity, Force, ForceJacobian, Wrt};
use crate::{Mass, ParticleError};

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

/// The Lennard-Jones force over r of a pair at d = x_i − x_j, 24ε s⁶(2s⁶ − 1)/r² with
/// s = σ/r, and 0 beyond the cutoff. Branch-free: about a third of the listed pairs lie
/// in the skin, beyond the cutoff, and a mispredicted branch costs more than the
/// arithmetic. (The compiler turns selects of values into branches; a mask of bits it
/// leaves alone.)
#[inline(always)]
fn lj_weight(dx: f64, dy: f64, dz: f64, s2: f64, rc2: f64, e24: f64) -> f64 {
    let r2 = dx * dx + dy * dy + dz * dz;
    let inside = r2 < rc2;
    let mask = (inside as u64).wrapping_neg();
    let r2c = f64::from_bits((r2.to_bits() & mask) | (rc2.to_bits() & !mask));
    let inv = 1.0 / r2c;
    let sr2 = s2 * inv;
    let sr6 = sr2 * sr2 * sr2;
    f64::from_bits((e24 * sr6 * (2.0 * sr6 - 1.0) * inv).to_bits() & mask)
}

/// When the neighbour list is rebuilt.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Rebuild {
    /// Whenever some particle has moved more than half the skin since the last build,
    /// tested at every force evaluation: the list then holds every pair within the
    /// cutoff, always. LAMMPS's `neigh_modify every 1 delay 0 check yes`.
    #[default]
    Checked,
    /// Every n force evaluations (a velocity-Verlet step is one), without looking at
    /// how far anybody moved: LAMMPS's `neigh_modify every n delay 0 check no`, which
    /// its `in.lj` benchmark uses with n = 20. Cheaper when particles need more than n
    /// steps to cross half the skin; when they cross it sooner, pairs that came within
    /// the cutoff since the build are missed until the next one (the energy drifts).
    Every(u32),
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
    rebuild: Rebuild,
    /// Force evaluations since the last build.
    since_build: u32,
    neigh: Neighbours,
    packed: Vec<[f64; 4]>,
    bufs: Vec<Vec<f64>>,
    /// Each particle's own Jacobian block, summed over its pairs.
    blocks: Vec<[[f64; 3]; 3]>,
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
            rebuild: Rebuild::Checked,
            since_build: 0,
            neigh: Neighbours::new(),
            packed: Vec::new(),
            bufs: Vec::new(),
            blocks: Vec::new(),
        })
    }

    /// The same force with another rebuild policy (`Every(0)` is refused).
    pub fn with_rebuild(mut self, rebuild: Rebuild) -> Result<Self, ParticleError> {
        if rebuild == Rebuild::Every(0) {
            return Err(ParticleError::invalid(
                "lennard-jones.rebuild_every",
                "must be at least 1 evaluation (got 0)",
            ));
        }
        self.rebuild = rebuild;
        Ok(self)
    }

    /// Refreshes the neighbour list as its [`Rebuild`] policy says, and packs the
    /// positions: 32 bytes each, in the list's cell order, with the multiple of the box
    /// taken off at the build, so that the neighbour loop touches half the lines and
    /// neighbours sit near each other.
    fn pack(&mut self, x: &[f64]) {
        let rebuild = match self.rebuild {
            Rebuild::Checked => self.neigh.stale(x, 0.5 * self.skin),
            Rebuild::Every(n) => self.since_build >= n || self.neigh.unbuilt_for(x),
        };
        if rebuild {
            self.neigh.build(x, self.rc + self.skin, self.period);
            self.since_build = 0;
        }
        self.since_build = self.since_build.saturating_add(1);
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
    }

    /// Neighbour-list builds so far.
    pub fn builds(&self) -> usize {
        self.neigh.builds
    }

    /// The pair forces of chunk `c` of the particles (in cell order) into `buf`, 3 per
    /// particle of the chunk's window, zeroed here: each listed pair within the cutoff
    /// adds to both of its particles.
    #[inline(always)]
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
            // Four pairs at a time: their weights are computed lane by lane (vectorised
            // under `par::wide`), then added to both particles one pair after another,
            // in list order as the remainder does, so the sums are the same to the bit.
            let list = self.neigh.of(i);
            let mut quads = list.chunks_exact(4);
            for es in &mut quads {
                let mut d = [[0.0; 4]; 3];
                for (l, &e) in es.iter().enumerate() {
                    let q = x[(e >> IMAGE_BITS) as usize];
                    // The image fixed at the last build (0 in an open box).
                    let s = shifts[(e & ((1 << IMAGE_BITS) - 1)) as usize];
                    for k in 0..3 {
                        d[k][l] = p[k] - q[k] - s[k];
                    }
                }
                let w: [f64; 4] =
                    std::array::from_fn(|l| lj_weight(d[0][l], d[1][l], d[2][l], s2, rc2, e24));
                for (l, &e) in es.iter().enumerate() {
                    let j = (e >> IMAGE_BITS) as usize;
                    let bj = &mut buf[3 * (j - lo)..3 * (j - lo) + 3];
                    for k in 0..3 {
                        f[k] += w[l] * d[k][l];
                        bj[k] -= w[l] * d[k][l];
                    }
                }
            }
            for &e in quads.remainder() {
                let j = (e >> IMAGE_BITS) as usize;
                let q = x[j];
                let s = shifts[(e & ((1 << IMAGE_BITS) - 1)) as usize];
                let d = [0, 1, 2].map(|k| p[k] - q[k] - s[k]);
                let w = lj_weight(d[0], d[1], d[2], s2, rc2, e24);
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

/// One chunk's pair forces ([`LennardJones::chunk_forces`]) as an operation for
/// [`crate::par::wide`].
struct ChunkForces<'a> {
    lj: &'a LennardJones,
    x: &'a [[f64; 4]],
    shifts: &'a [[f64; 4]; 32],
    chunk: usize,
    buf: &'a mut [f64],
}

impl pulp::WithSimd for ChunkForces<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) {
        let c = self;
        c.lj.chunk_forces(c.x, c.shifts, c.chunk, c.buf);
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
        self.pack(x);
        let shifts = image_shifts(self.period.unwrap_or([0.0; 3]));
        let mut bufs = std::mem::take(&mut self.bufs);
        bufs.resize_with(CHUNKS, Vec::new);
        for (b, &(lo, hi)) in bufs.iter_mut().zip(&self.neigh.window) {
            b.resize(3 * (hi - lo), 0.0);
        }
        let (this, packed) = (&*self, &self.packed);
        crate::par::for_each_item(&mut bufs, |c, b| {
            crate::par::wide(ChunkForces {
                lj: this,
                x: packed,
                shifts: &shifts,
                chunk: c,
                buf: b,
            })
        });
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
    /// Each particle's own block (the pattern holds no others): with d = x_i − x_j and
    /// F_i = Σ_j φ(r²) d, φ = 24ε s⁶(2s⁶ − 1)/r², s = σ/r:
    /// ∂F_i/∂x_i = Σ_j (φ I + 2φ'(r²) d dᵀ), 2φ' = 96ε s⁶(2 − 7s⁶)/r⁴.
    fn jacobian(&mut self, _t: f64, x: &[f64], _mass: &Mass, jac: &mut ForceJacobian) -> bool {
        // Over the force's own half list: each pair's block is the same for both of
        // its particles (d changes sign, d dᵀ does not).
        self.pack(x);
        let shifts = image_shifts(self.period.unwrap_or([0.0; 3]));
        let (s2, rc2) = (self.sigma * self.sigma, self.rc * self.rc);
        let (nb, packed) = (&self.neigh, &self.packed);
        self.blocks.clear();
        self.blocks.resize(x.len() / 6, [[0.0; 3]; 3]);
        for (k, p) in packed.iter().enumerate() {
            for &e in nb.of(k) {
                let j = (e >> IMAGE_BITS) as usize;
                let (q, sh) = (packed[j], shifts[(e & ((1 << IMAGE_BITS) - 1)) as usize]);
                let d = [0, 1, 2].map(|a| p[a] - q[a] - sh[a]);
                let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                if r2 >= rc2 {
                    continue;
                }
                let sr6 = (s2 / r2).powi(3);
                let phi = 24.0 * self.epsilon * sr6 * (2.0 * sr6 - 1.0) / r2;
                let dphi2 = 96.0 * self.epsilon * sr6 * (2.0 - 7.0 * sr6) / (r2 * r2);
                let b = scaled_plus_identity(dphi2, outer(d, d), phi);
                for i in [nb.perm[k], nb.perm[j]] {
                    let blk = &mut self.blocks[i as usize];
                    for (kr, br) in blk.iter_mut().zip(b) {
                        kr.iter_mut().zip(br).for_each(|(a, v)| *a += v);
                    }
                }
            }
        }
        for (i, b) in self.blocks.iter().enumerate() {
            jac.add(i, i, Wrt::Position, b);
        }
        true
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The pair loop dispatched to the CPU's widest vectors (AVX2 where present) and
    /// the same loop on the baseline instructions give the same forces to the bit, in
    /// the periodic fluid (about a third of the listed pairs beyond the cutoff).
    #[test]
    fn the_wide_pair_loop_matches_the_baseline_loop_to_the_bit() {
        let (x, l) = crate::init::lj_fluid(6, 0.8442, 1.44, 3);
        let mut lj = LennardJones::new(1.0, 1.0, 2.5, 0.3, Some([l; 3])).unwrap();
        lj.pack(&x);
        let shifts = image_shifts([l; 3]);
        for c in 0..CHUNKS {
            let (lo, hi) = lj.neigh.window[c];
            let (mut wide, mut base) = (vec![0.0; 3 * (hi - lo)], vec![0.0; 3 * (hi - lo)]);
            let op = |buf| ChunkForces {
                lj: &lj,
                x: &lj.packed,
                shifts: &shifts,
                chunk: c,
                buf,
            };
            crate::par::wide(op(&mut wide));
            pulp::WithSimd::with_simd(op(&mut base), pulp::Scalar::new());
            assert!(wide.iter().any(|v| *v != 0.0));
            let same = wide
                .iter()
                .zip(&base)
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "chunk {c}");
        }
    }
}
