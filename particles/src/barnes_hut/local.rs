//! A group's far field: the monopole and quadrupole terms of one cell at a point (what
//! the walk sums at each particle), and the local expansion that gathers distant cells
//! once per group.

/// The powers of the distance and the quadrupole products of one cell at d from its
/// centre of mass, softened: r² = |d|² + ε².
#[derive(Clone, Copy)]
pub(super) struct Terms {
    pub(super) inv2: f64,
    inv3: f64,
    pub(super) inv5: f64,
    pub(super) inv7: f64,
    /// Q d and dᵀ Q d.
    pub(super) qd: [f64; 3],
    pub(super) dqd: f64,
}

impl Terms {
    #[inline(always)]
    pub(super) fn at(d: [f64; 3], eps2: f64, q: [f64; 6]) -> Self {
        let inv2 = 1.0 / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + eps2);
        let inv3 = inv2 * inv2.sqrt();
        let qd = [
            q[0] * d[0] + q[3] * d[1] + q[4] * d[2],
            q[3] * d[0] + q[1] * d[1] + q[5] * d[2],
            q[4] * d[0] + q[5] * d[1] + q[2] * d[2],
        ];
        let dqd = d[0] * qd[0] + d[1] * qd[1] + d[2] * qd[2];
        let inv5 = inv3 * inv2;
        Self {
            inv2,
            inv3,
            inv5,
            inv7: inv5 * inv2,
            qd,
            dqd,
        }
    }

    /// The coefficient of d in the acceleration: −M/r³ − (5/2)(dᵀQd)/r⁷.
    #[inline(always)]
    pub(super) fn radial(&self, mass: f64) -> f64 {
        -mass * self.inv3 - 2.5 * self.dqd * self.inv7
    }

    /// The acceleration a = −M d/r³ + Q d/r⁵ − (5/2)(dᵀQd) d/r⁷.
    #[inline(always)]
    pub(super) fn accel(&self, d: [f64; 3], mass: f64) -> [f64; 3] {
        let s = self.radial(mass);
        [0, 1, 2].map(|k| s * d[k] + self.qd[k] * self.inv5)
    }
}

/// A group's local expansion: the acceleration field of distant cells about the group's
/// centre g, to second order in δ = p − g: a_i(g + δ) = l1_i + l2_ij δ_j + ½ l3_ijk δ_j δ_k
/// (l2 symmetric: xx yy zz xy xz yz; l3 fully symmetric: xxx yyy zzz xxy xxz xyy yyz
/// xzz yzz xyz), the monopole's to second order and the quadrupole's to first.
#[derive(Default, Clone, Copy)]
pub(super) struct Local {
    l1: [f64; 3],
    l2: [f64; 6],
    l3: [f64; 10],
}

impl Local {
    /// Adds the field of a cell of this mass and quadrupole at r = g − c from its centre
    /// of mass c (softened as the far cells are).
    #[inline(always)]
    pub(super) fn add(&mut self, r: [f64; 3], mass: f64, q: [f64; 6], eps2: f64) {
        // Monopole: a = M ∇(1/r), ∂_j a_i = M(3 r_i r_j/r⁵ − δ_ij/r³),
        // ∂_k ∂_j a_i = M(−15 r_i r_j r_k/r⁷ + 3(r_i δ_jk + r_j δ_ik + r_k δ_ij)/r⁵).
        // Quadrupole: a_i = (Qr)_i/r⁵ − (5/2) s r_i/r⁷ with s = rᵀQr, and
        // ∂_j a_i = Q_ij/r⁵ − 5((Qr)_i r_j + (Qr)_j r_i)/r⁷ − (5/2) s δ_ij/r⁷
        // + (35/2) s r_i r_j/r⁹.
        let m = Terms::at(r, eps2, q);
        let (inv5, inv7, qr, s) = (m.inv5, m.inv7, m.qd, m.dqd);
        let inv9 = inv7 * m.inv2;
        let c1 = m.radial(mass);
        let l1 = m.accel(r, mass);
        for k in 0..3 {
            self.l1[k] += l1[k];
        }
        let e = 3.0 * mass * inv5 + 17.5 * s * inv9;
        for (k, (i, j)) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
            .into_iter()
            .enumerate()
        {
            let diag = if i == j { c1 } else { 0.0 };
            self.l2[k] +=
                e * r[i] * r[j] + diag + q[k] * inv5 - 5.0 * (qr[i] * r[j] + qr[j] * r[i]) * inv7;
        }
        let (m5, m7) = (3.0 * mass * inv5, 15.0 * mass * inv7);
        const TRIPLES: [(usize, usize, usize); 10] = [
            (0, 0, 0),
            (1, 1, 1),
            (2, 2, 2),
            (0, 0, 1),
            (0, 0, 2),
            (0, 1, 1),
            (1, 1, 2),
            (0, 2, 2),
            (1, 2, 2),
            (0, 1, 2),
        ];
        for (n, (i, j, k)) in TRIPLES.into_iter().enumerate() {
            let mut t = -m7 * r[i] * r[j] * r[k];
            if j == k {
                t += m5 * r[i];
            }
            if i == k {
                t += m5 * r[j];
            }
            if i == j {
                t += m5 * r[k];
            }
            self.l3[n] += t;
        }
    }

    /// The expansion's acceleration at δ from the group's centre.
    #[inline(always)]
    pub(super) fn at(&self, d: [f64; 3]) -> [f64; 3] {
        let (l1, l2, l3) = (&self.l1, &self.l2, &self.l3);
        let [x, y, z] = d;
        let (xx, yy, zz) = (0.5 * x * x, 0.5 * y * y, 0.5 * z * z);
        let (xy, xz, yz) = (x * y, x * z, y * z);
        [
            l1[0]
                + l2[0] * x
                + l2[3] * y
                + l2[4] * z
                + l3[0] * xx
                + l3[5] * yy
                + l3[7] * zz
                + l3[3] * xy
                + l3[4] * xz
                + l3[9] * yz,
            l1[1]
                + l2[3] * x
                + l2[1] * y
                + l2[5] * z
                + l3[3] * xx
                + l3[1] * yy
                + l3[8] * zz
                + l3[5] * xy
                + l3[9] * xz
                + l3[6] * yz,
            l1[2]
                + l2[4] * x
                + l2[5] * y
                + l2[2] * z
                + l3[4] * xx
                + l3[6] * yy
                + l3[2] * zz
                + l3[9] * xy
                + l3[7] * xz
                + l3[8] * yz,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The local expansion about a group's centre against the multipole field it expands (as the walk sums it at
    /// each particle, unsoftened):
    /// the monopole's error falls as |δ|³ (expanded to second order), the quadrupole's
    /// as |δ|² (to first), so each derivative term is checked by the order it loses.
    #[test]
    fn the_local_expansion_converges_at_the_orders_it_keeps() {
        let r = [6.0, -3.0, 4.5];
        let dir = [0.3, 0.8, -0.52];
        let q = [0.7, -0.2, -0.5, 0.3, -0.4, 0.25];
        for (mass, q, order) in [(1.0, [0.0; 6], 3), (0.0, q, 2)] {
            let mut l = Local::default();
            l.add(r, mass, q, 0.0);
            let err = |h: f64| {
                let d = dir.map(|v| h * v);
                let exact = {
                    let p = [0, 1, 2].map(|k| r[k] + d[k]);
                    Terms::at(p, 0.0, q).accel(p, mass)
                };
                let got = l.at(d);
                (0..3)
                    .map(|k| (got[k] - exact[k]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            };
            // At δ = 0 the expansion is the field itself.
            let (e0, e1, e2) = (err(0.0), err(0.2), err(0.1));
            let at0 = Terms::at(r, 0.0, q).accel(r, mass);
            let scale = at0.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!(e0 < 1e-14 * scale, "{e0:e}");
            let observed = (e1 / e2).log2();
            assert!(
                (observed - order as f64).abs() < 0.15,
                "error falls as h^{observed}"
            );
        }
    }
}
