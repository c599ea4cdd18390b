//! Barnes–Hut gravity: an octree built over the particles in Morton (Z-curve) order,
//! each cell carrying its mass, centre of mass and traceless quadrupole, walked without
//! a stack (each node knows where its subtree ends), once per group of nearby particles
//! for the whole group. A cell whose reach b_max around its centre of mass is below θ
//! times its distance d from the group's box is used whole (its multipoles summed at
//! each particle, or, far beyond the group, gathered into the group's local expansion
//! and evaluated once per particle); otherwise it is opened, and leaves are summed
//! directly. Softening as in direct summation.

mod local;

use crate::{error, Mass, ParticleError};
use local::{Local, Terms};

/// Particles per leaf at most.
const LEAF: usize = 32;
/// Particles per group at most: the largest subtrees this small share one walk.
/// Larger groups open more cells (their box is nearer every cell) but share each walk
/// among more particles, and the loops over a group's particles run 4 wide (AVX2): at
/// the same RMS force error on a Plummer sphere (about 1.8e-3), 32/128 needs 0.69× the
/// instructions of 16/64 at N = 10^5 (θ 0.775 against 0.65), and its instructions grow
/// as N^1.08 from 10^4 to 10^6 (docs/benchmarks.md).
const GROUP: usize = 128;
/// Bits per axis of the Morton key.
const BITS: u32 = 21;

#[derive(Debug, Clone, Copy, Default)]
struct Node {
    com: [f64; 3],
    mass: f64,
    /// Traceless quadrupole Σ m (3 d dᵀ − |d|² I) about the centre of mass:
    /// xx, yy, zz, xy, xz, yz.
    quad: [f64; 6],
    /// Cell centre and half side.
    centre: [f64; 3],
    half: f64,
    /// Largest distance from the centre of mass to a particle of the cell (bmax).
    bmax: f64,
    /// Index of the first node after this subtree.
    skip: u32,
    /// Leaf: particles [first, end) in Morton order; internal: end = first.
    first: u32,
    end: u32,
    /// The subtree's particles are [first, last).
    last: u32,
}

/// An octree over one configuration, its buffers kept for the next build.
#[derive(Default)]
pub(crate) struct Tree {
    nodes: Vec<Node>,
    /// Particles in Morton order: x, y, z, m.
    body: Vec<[f64; 4]>,
    /// Original index of each Morton-ordered particle.
    order: Vec<u32>,
    keys: Vec<(u64, u32)>,
    /// Group nodes (see [`Tree::find_groups`]).
    groups: Vec<usize>,
}

/// A group's interaction lists: cells taken whole, and leaves summed directly (scratch
/// kept per thread).
#[derive(Default)]
struct Lists {
    far: Vec<u32>,
    near: Vec<u32>,
}

/// Far cells more than this many group radii away (from the group's centre to the
/// cell's centre of mass) go into the group's local expansion instead of being summed
/// at each particle. Its truncation, about (radius/distance)³ of the cell's own
/// contribution (1/512 here), stays below the multipole's error even for a heavy
/// point-like cell, which the multipole gets exactly (the coincident-particles test:
/// 6 radii gave 1.9e-3 of the largest force there). At N = 10^5 and θ = 0.775 this
/// takes 16% of the instructions off with the same RMS force error (1.80e-3), and the
/// instructions grow as N^1.04 from 10^4 to 10^6 instead of N^1.08.
const LOCAL: f64 = 8.0;

fn spread(v: u64) -> u64 {
    // Interleave: bit k of v goes to bit 3k.
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x1f00000000ffff;
    x = (x | x << 16) & 0x1f0000ff0000ff;
    x = (x | x << 8) & 0x100f00f00f00f00f;
    x = (x | x << 4) & 0x10c30c30c30c30c3;
    x = (x | x << 2) & 0x1249249249249249;
    x
}

impl Tree {
    /// Rebuilds over the particles of `x` (6 numbers each) with their masses.
    pub(crate) fn build(&mut self, x: &[f64], mass: &Mass) {
        let n = x.len() / 6;
        self.nodes.clear();
        self.body.clear();
        self.order.clear();
        self.keys.clear();
        self.groups.clear();
        if n == 0 {
            return;
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for i in 0..n {
            for k in 0..3 {
                lo[k] = lo[k].min(x[6 * i + k]);
                hi[k] = hi[k].max(x[6 * i + k]);
            }
        }
        let side = (0..3)
            .map(|k| hi[k] - lo[k])
            .fold(0.0, f64::max)
            .max(1e-300)
            * (1.0 + 1e-9);
        let scale = (1u64 << BITS) as f64 / side;
        let top = ((1u64 << BITS) - 1) as f64;
        for i in 0..n {
            let q = [0, 1, 2].map(|k| ((x[6 * i + k] - lo[k]) * scale).clamp(0.0, top) as u64);
            let key = spread(q[0]) | spread(q[1]) << 1 | spread(q[2]) << 2;
            self.keys.push((key, i as u32));
        }
        // Ties keep index order: the tree is a function of the configuration alone.
        crate::par::sort_unstable(&mut self.keys);
        for &(_, i) in &self.keys {
            let i = i as usize;
            self.order.push(i as u32);
            self.body
                .push([x[6 * i], x[6 * i + 1], x[6 * i + 2], mass.of(i)]);
        }
        let centre = [0, 1, 2].map(|k| lo[k] + 0.5 * side);
        self.subtree(0, n, 0, centre, 0.5 * side);
        self.find_groups();
    }

    /// Builds the node over Morton-ordered particles [a, b), which share their key's
    /// top `level` octant digits; returns its index.
    fn subtree(&mut self, a: usize, b: usize, level: u32, centre: [f64; 3], half: f64) -> usize {
        let me = self.nodes.len();
        self.nodes.push(Node {
            centre,
            half,
            ..Node::default()
        });
        let leaf = b - a <= LEAF || level == BITS;
        let (mut kids, mut nkids) = ([0usize; 8], 0);
        if !leaf {
            let shift = 3 * (BITS - 1 - level);
            let mut s = a;
            while s < b {
                let oct = (self.keys[s].0 >> shift) & 7;
                let e = s + self.keys[s..b].partition_point(|k| (k.0 >> shift) & 7 <= oct);
                let h = 0.5 * half;
                let c = [0, 1, 2].map(|k| centre[k] + if oct >> k & 1 == 1 { h } else { -h });
                kids[nkids] = self.subtree(s, e, level + 1, c, h);
                nkids += 1;
                s = e;
            }
        }
        // A leaf's moments are those of its particles (points: no quadrupole, no
        // reach); an internal node's those of its children.
        let (mass, com, quad, bmax) = if leaf {
            let pts = self.body[a..b]
                .iter()
                .map(|p| (p[3], [p[0], p[1], p[2]], [0.0; 6], 0.0));
            moments(pts, centre, half)
        } else {
            let ch = kids[..nkids].iter().map(|&k| {
                let n = &self.nodes[k];
                (n.mass, n.com, n.quad, n.bmax)
            });
            moments(ch, centre, half)
        };
        let skip = if leaf { me + 1 } else { self.nodes.len() };
        let nd = &mut self.nodes[me];
        nd.com = com;
        nd.mass = mass;
        nd.quad = quad;
        nd.bmax = bmax;
        nd.skip = skip as u32;
        nd.first = a as u32;
        nd.end = if leaf { b } else { a } as u32;
        nd.last = b as u32;
        me
    }
}

impl Tree {
    /// Finds the groups: the largest subtrees of at most GROUP particles (or leaves),
    /// in Morton order, so that their particle ranges tile [0, n).
    fn find_groups(&mut self) {
        let mut out = std::mem::take(&mut self.groups);
        out.clear();
        let mut k = 0;
        while k < self.nodes.len() {
            let nd = &self.nodes[k];
            if (nd.last - nd.first) as usize <= GROUP || nd.end > nd.first {
                out.push(k);
                k = nd.skip as usize;
            } else {
                k += 1;
            }
        }
        self.groups = out;
    }

    /// Accelerations (per unit G) of the particles of leaf `g` into `out`, by one walk
    /// for the whole group: a cell is used whole when s < θ·d for d the distance from
    /// its centre of mass to the group's bounding box (so for every particle of the
    /// group), and is outside that box, through the group's local expansion when it is
    /// more than [`LOCAL`] group radii away; leaves that are not are summed directly.
    #[inline(always)]
    fn group_accel(
        &self, g: usize, theta2: f64, eps2: f64, lists: &mut Lists, out: &mut [[f64; 3]],
    ) {
        let grp = self.nodes[g];
        let (a, b) = (grp.first as usize, grp.last as usize);
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in &self.body[a..b] {
            for c in 0..3 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        let Lists { far, near } = lists;
        far.clear();
        near.clear();
        let g0 = [0, 1, 2].map(|c| 0.5 * (lo[c] + hi[c]));
        let rg2 = (0..3).map(|c| 0.25 * (hi[c] - lo[c]).powi(2)).sum::<f64>();
        let mut local = Local::default();
        let mut k = 0;
        while k < self.nodes.len() {
            let nd = &self.nodes[k];
            // Distance from the node's centre of mass to the group's box, and whether
            // the node's cell and the box overlap.
            let mut d2 = 0.0;
            let mut overlap = true;
            for c in 0..3 {
                let e = (lo[c] - nd.com[c]).max(nd.com[c] - hi[c]).max(0.0);
                d2 += e * e;
                if nd.centre[c] + nd.half < lo[c] || nd.centre[c] - nd.half > hi[c] {
                    overlap = false;
                }
            }
            // Barnes's bmax form of the opening angle: the cell's reach around its
            // centre of mass, not its side, against the distance.
            let s = nd.bmax;
            if !overlap && s * s < theta2 * d2 {
                let r = [0, 1, 2].map(|c| g0[c] - nd.com[c]);
                let dg2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
                if LOCAL * LOCAL * rg2 < dg2 {
                    local.add(r, nd.mass, nd.quad, eps2);
                } else {
                    far.push(k as u32);
                }
                k = nd.skip as usize;
            } else if nd.end > nd.first {
                near.push(k as u32);
                k = nd.skip as usize;
            } else {
                k += 1;
            }
        }
        // Group positions and accelerations as arrays, so that each interaction is a
        // loop over the group's particles the compiler can vectorise.
        // A leaf at the deepest level may hold more than GROUP particles (coincident
        // keys): the particles go through in blocks of GROUP.
        for base in (a..b).step_by(GROUP) {
            let m = (b - base).min(GROUP);
            let o = &mut out[base - a..base - a + m];
            self.block_accel(base, m, near, far, eps2, o);
            for (t, o) in o.iter_mut().enumerate() {
                let p = self.body[base + t];
                let l = local.at([p[0] - g0[0], p[1] - g0[1], p[2] - g0[2]]);
                for c in 0..3 {
                    o[c] += l[c];
                }
            }
        }
    }

    /// The accelerations of the Morton-ordered particles base..base + m (m ≤ GROUP) from
    /// the near leaves (direct) and far cells (multipoles) of their group.
    #[inline(always)]
    fn block_accel(
        &self, base: usize, m: usize, near: &[u32], far: &[u32], eps2: f64, out: &mut [[f64; 3]],
    ) {
        let a = base;
        let (mut px, mut py, mut pz) = ([0.0; GROUP], [0.0; GROUP], [0.0; GROUP]);
        let (mut ax, mut ay, mut az) = ([0.0; GROUP], [0.0; GROUP], [0.0; GROUP]);
        for (t, p) in self.body[a..a + m].iter().enumerate() {
            (px[t], py[t], pz[t]) = (p[0], p[1], p[2]);
        }
        for &k in near {
            let nd = &self.nodes[k as usize];
            for j in nd.first as usize..nd.end as usize {
                let q = self.body[j];
                for t in 0..m {
                    let d = [q[0] - px[t], q[1] - py[t], q[2] - pz[t]];
                    let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + eps2;
                    // Itself: no force (and no 0/0 without softening).
                    let own = a + t == j;
                    let r2 = if own { 1.0 } else { r2 };
                    let w = if own { 0.0 } else { q[3] / (r2 * r2.sqrt()) };
                    ax[t] += w * d[0];
                    ay[t] += w * d[1];
                    az[t] += w * d[2];
                }
            }
        }
        for &k in far {
            let nd = &self.nodes[k as usize];
            let (c, q, mass) = (nd.com, nd.quad, nd.mass);
            for t in 0..m {
                let d = [px[t] - c[0], py[t] - c[1], pz[t] - c[2]];
                let a = Terms::at(d, eps2, q).accel(d, mass);
                ax[t] += a[0];
                ay[t] += a[1];
                az[t] += a[2];
            }
        }
        for (t, o) in out.iter_mut().enumerate() {
            *o = [ax[t], ay[t], az[t]];
        }
    }
}

/// One group's walk ([`Tree::group_accel`]) as an operation for [`crate::par::wide`].
struct GroupWalk<'a> {
    tree: &'a Tree,
    group: usize,
    theta2: f64,
    eps2: f64,
    lists: &'a mut Lists,
    out: &'a mut [[f64; 3]],
}

impl pulp::WithSimd for GroupWalk<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) {
        let w = self;
        w.tree
            .group_accel(w.group, w.theta2, w.eps2, w.lists, w.out);
    }
}

/// Mass, centre of mass, quadrupole about it and reach (b_max) of parts given as
/// (mass, centre of mass, own quadrupole, own reach), in a cell of this centre and half
/// side: the quadrupoles moved to the common centre by the parallel-axis theorem, the
/// reach bounded by the cell's corners.
fn moments(
    parts: impl Iterator<Item = (f64, [f64; 3], [f64; 6], f64)> + Clone, centre: [f64; 3],
    half: f64,
) -> (f64, [f64; 3], [f64; 6], f64) {
    let (mut m, mut cm) = (0.0, [0.0; 3]);
    for (pm, pc, _, _) in parts.clone() {
        m += pm;
        for k in 0..3 {
            cm[k] += pm * pc[k];
        }
    }
    let com = if m > 0.0 { cm.map(|v| v / m) } else { centre };
    let dist = |c: [f64; 3]| (0..3).map(|k| (c[k] - com[k]).powi(2)).sum::<f64>().sqrt();
    let mut quad = [0.0; 6];
    let mut bmax = 0.0f64;
    for (pm, pc, pq, pb) in parts {
        for k in 0..6 {
            quad[k] += pq[k];
        }
        add_quad(
            &mut quad,
            pm,
            [pc[0] - com[0], pc[1] - com[1], pc[2] - com[2]],
        );
        bmax = bmax.max(pb + dist(pc));
    }
    (m, com, quad, bmax.min(3f64.sqrt() * half + dist(centre)))
}

fn add_quad(q: &mut [f64; 6], m: f64, d: [f64; 3]) {
    let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    q[0] += m * (3.0 * d[0] * d[0] - r2);
    q[1] += m * (3.0 * d[1] * d[1] - r2);
    q[2] += m * (3.0 * d[2] * d[2] - r2);
    q[3] += m * 3.0 * d[0] * d[1];
    q[4] += m * 3.0 * d[0] * d[2];
    q[5] += m * 3.0 * d[1] * d[2];
}

/// The Barnes–Hut tree of N-body gravity ([`crate::forces::NBody::barnes_hut`]; scene
/// `kind = "nbody"`, `method = "barnes-hut"`).
pub struct BarnesHut {
    /// Gravitational constant G, softening ε, opening angle θ.
    g: f64,
    softening: f64,
    theta: f64,
    tree: Tree,
    acc: Vec<[f64; 3]>,
}

impl BarnesHut {
    /// G, softening ε (finite, ≥ 0) and opening angle θ (in (0, 1.5); 0.5 is the usual
    /// choice: larger angles open too few cells for the multipole error to stay small).
    pub fn new(g: f64, softening: f64, theta: f64) -> Result<Self, ParticleError> {
        if !(theta.is_finite() && theta > 0.0 && theta < 1.5) {
            return Err(ParticleError::invalid(
                "nbody.theta",
                format!("the opening angle must be in (0, 1.5) (got {theta})"),
            ));
        }
        let ok = softening.is_finite() && softening >= 0.0;
        Ok(Self {
            g: error::check(g, g.is_finite(), "nbody.G", "finite")?,
            softening: error::check(softening, ok, "nbody.softening", "finite and >= 0")?,
            theta,
            tree: Tree::default(),
            acc: Vec::new(),
        })
    }

    /// Accelerations of every particle of `x` (original order), from a fresh tree.
    pub fn accelerations(&mut self, x: &[f64], mass: &Mass) -> Vec<[f64; 3]> {
        let mut f = vec![0.0; x.len() / 2];
        self.add_accel(x, mass, &mut f, false);
        f.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()
    }

    /// The opening angle θ.
    pub fn theta(&self) -> f64 {
        self.theta
    }

    /// Adds the forces m_i·a_i to `f` (fx, fy, fz per particle).
    pub(crate) fn add_forces(&mut self, x: &[f64], mass: &Mass, f: &mut [f64]) {
        self.add_accel(x, mass, f, true);
    }

    fn add_accel(&mut self, x: &[f64], mass: &Mass, f: &mut [f64], times_mass: bool) {
        self.tree.build(x, mass);
        let n = x.len() / 6;
        self.acc.resize(n, [0.0; 3]);
        let (t2, e2, g) = (
            self.theta * self.theta,
            self.softening * self.softening,
            self.g,
        );
        let tree = &self.tree;
        // One walk per leaf for its whole group, in Morton order; each group writes its
        // own contiguous range, then the results are scattered to the original order.
        let mut parts: Vec<(usize, &mut [[f64; 3]])> = Vec::with_capacity(tree.groups.len());
        let mut rest: &mut [[f64; 3]] = &mut self.acc[..];
        for &l in &tree.groups {
            let len = (tree.nodes[l].last - tree.nodes[l].first) as usize;
            let (head, tail) = rest.split_at_mut(len);
            parts.push((l, head));
            rest = tail;
        }
        crate::par::for_each_item_with(&mut parts, Lists::default, |lists, _, (l, out)| {
            crate::par::wide(GroupWalk {
                tree,
                group: *l,
                theta2: t2,
                eps2: e2,
                lists,
                out,
            });
            for o in out.iter_mut() {
                for c in 0..3 {
                    o[c] *= g;
                }
            }
        });
        for (si, &i) in self.tree.order.iter().enumerate() {
            let i = i as usize;
            let m = if times_mass { mass.of(i) } else { 1.0 };
            for c in 0..3 {
                f[3 * i + c] += m * self.acc[si][c];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The walk dispatched to the CPU's widest vectors (AVX2 where present) and the same
    /// walk on the baseline instructions give the same accelerations to the bit.
    #[test]
    fn the_wide_walk_matches_the_baseline_walk_to_the_bit() {
        let mut rng = crate::emit::Rng::new(5);
        let x: Vec<f64> = crate::init::plummer(3000, 1.0, 1.0, 1.0, &mut rng)
            .into_iter()
            .flat_map(|(p, v)| [p[0], p[1], p[2], v[0], v[1], v[2]])
            .collect();
        let mut tree = Tree::default();
        tree.build(&x, &Mass::Uniform(1.0 / 3000.0));
        assert!(tree.groups.len() > 10, "{} groups", tree.groups.len());
        let (mut l1, mut l2) = (Lists::default(), Lists::default());
        for &g in &tree.groups {
            let len = (tree.nodes[g].last - tree.nodes[g].first) as usize;
            let (mut wide, mut base) = (vec![[0.0; 3]; len], vec![[0.0; 3]; len]);
            let walk = |lists, out| GroupWalk {
                tree: &tree,
                group: g,
                theta2: 0.49,
                eps2: 1e-6,
                lists,
                out,
            };
            crate::par::wide(walk(&mut l1, &mut wide));
            pulp::WithSimd::with_simd(walk(&mut l2, &mut base), pulp::Scalar::new());
            assert!(wide.iter().flatten().all(|v| v.is_finite() && *v != 0.0));
            let same = wide.iter().flatten().zip(base.iter().flatten());
            assert!(
                same.clone().all(|(a, b)| a.to_bits() == b.to_bits()),
                "group {g}"
            );
        }
    }
}
