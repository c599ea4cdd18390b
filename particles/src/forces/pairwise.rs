//! Forces between particles named by index (springs) or between all pairs (N-body
//! gravity, summed directly or by the Barnes–Hut tree).

use super::{neg, outer, pos, scaled_plus_identity, Force, ForceJacobian, Wrt};
use crate::barnes_hut::BarnesHut;
use crate::vec3::dot;
use crate::{error, Mass, ParticleError};

#[inline]
fn vel(x: &[f64], i: usize) -> [f64; 3] {
    [x[6 * i + 3], x[6 * i + 4], x[6 * i + 5]]
}

/// A damped spring between particles a and b: f_a = −(k(|d| − rest) + c (v_a − v_b)·d̂) d̂
/// with d = x_a − x_b, and f_b = −f_a; V = ½ k (|d| − rest)².
#[derive(Debug, Clone)]
pub struct Spring {
    a: usize,
    b: usize,
    k: f64,
    rest: f64,
    damping: f64,
}

impl Spring {
    /// A spring of stiffness k and rest length `rest` between the particles `a` and `b`
    /// (their indices in the state, distinct; checked against the state when the
    /// simulation starts), with damping c along it. k, rest and c are finite and ≥ 0.
    pub fn new(a: usize, b: usize, k: f64, rest: f64, damping: f64) -> Result<Self, ParticleError> {
        if a == b {
            return Err(ParticleError::invalid(
                "spring.b",
                format!("a spring joins two distinct particles (both ends are {a})"),
            ));
        }
        let non_negative =
            |v: f64, what| error::check(v, v.is_finite() && v >= 0.0, what, "finite and >= 0");
        Ok(Self {
            a,
            b,
            k: non_negative(k, "spring.k")?,
            rest: non_negative(rest, "spring.rest")?,
            damping: non_negative(damping, "spring.damping")?,
        })
    }
    /// The particles it joins.
    pub fn ends(&self) -> (usize, usize) {
        (self.a, self.b)
    }

    /// The spring along its length at the state x, or `None` at zero length.
    #[inline]
    fn along(&self, x: &[f64]) -> Option<Along> {
        let (pa, pb, va, vb) = (
            pos(x, self.a),
            pos(x, self.b),
            vel(x, self.a),
            vel(x, self.b),
        );
        let d = [pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]];
        let len = dot(d, d).sqrt();
        if len == 0.0 {
            return None;
        }
        let u = [d[0] / len, d[1] / len, d[2] / len];
        let vrel = [va[0] - vb[0], va[1] - vb[1], va[2] - vb[2]];
        let vn = dot(vrel, u);
        Some(Along {
            u,
            len,
            vrel,
            vn,
            mag: self.k * (len - self.rest) + self.damping * vn,
        })
    }
}

/// A spring at a state: its direction u (from b to a), length, the ends' relative
/// velocity, its part along u, and the magnitude of the force on a (along −u).
struct Along {
    u: [f64; 3],
    len: f64,
    vrel: [f64; 3],
    vn: f64,
    mag: f64,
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
    fn couplings(&self, pairs: &mut Vec<(usize, usize)>) {
        pairs.push((self.a, self.b));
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
        let Some(s) = self.along(x) else {
            return;
        };
        for k in 0..3 {
            f[3 * self.a + k] -= s.mag * s.u[k];
            f[3 * self.b + k] += s.mag * s.u[k];
        }
    }
    /// With d = x_a − x_b, u = d/|d|, P = I − u uᵀ and m the force's magnitude:
    /// ∂F_a/∂x_a = −(k u uᵀ + c u (P v_ab)ᵀ/|d| + max(m, 0) P/|d|), ∂F_a/∂v_a =
    /// −c u uᵀ; the other three blocks by F_b = −F_a and d depending on x_a − x_b
    /// alone. (Under compression, m < 0, the exact term m P/|d| is left out, as Choi &
    /// Ko (2002) do: it makes the iteration matrix indefinite, and a cloth that buckles
    /// under large implicit steps blows up.)
    fn jacobian(&mut self, _t: f64, x: &[f64], _mass: &Mass, jac: &mut ForceJacobian) -> bool {
        // At zero length the force is 0 (no direction): so is what it adds.
        let Some(Along {
            u,
            len,
            vrel,
            vn,
            mag,
        }) = self.along(x)
        else {
            return true;
        };
        let pv = [
            vrel[0] - vn * u[0],
            vrel[1] - vn * u[1],
            vrel[2] - vn * u[2],
        ];
        let uu = outer(u, u);
        let g = (mag / len).max(0.0);
        let mut kx = scaled_plus_identity(self.k - g, uu, g);
        let upv = outer(u, pv);
        for (row, extra) in kx.iter_mut().zip(upv) {
            for (v, e) in row.iter_mut().zip(extra) {
                *v = -(*v + self.damping / len * e);
            }
        }
        let kv = scaled_plus_identity(-self.damping, uu, 0.0);
        for (wrt, k) in [(Wrt::Position, kx), (Wrt::Velocity, kv)] {
            let minus = neg(k);
            jac.add(self.a, self.a, wrt, &k);
            jac.add(self.a, self.b, wrt, &minus);
            jac.add(self.b, self.a, wrt, &minus);
            jac.add(self.b, self.b, wrt, &k);
        }
        true
    }
    fn potential(&self, x: &[f64], _mass: &Mass) -> Option<f64> {
        let (pa, pb) = (pos(x, self.a), pos(x, self.b));
        let d = [pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]];
        let s = dot(d, d).sqrt() - self.rest;
        Some(0.5 * self.k * s * s)
    }
}

/// N-body gravity with softening: F_ij = G m_i m_j r_ij / (|r_ij|² + ε²)^{3/2},
/// V = −Σ_{i<j} G m_i m_j / sqrt(r² + ε²). Summed directly over all pairs (exact,
/// O(N²)) or by a Barnes–Hut tree (O(N log N), to the accuracy its opening angle
/// allows); the potential (for energy diagnostics) is always the exact pair sum.
///
/// ```
/// use particles::forces::NBody;
/// assert!(NBody::new(1.0, 0.01).is_ok());
/// assert!(NBody::barnes_hut(1.0, 0.01, 0.5).is_ok());
/// assert!(NBody::new(f64::NAN, 0.01).is_err());
/// assert!(NBody::barnes_hut(1.0, 0.01, 2.0).is_err());
/// ```
pub struct NBody {
    g: f64,
    softening: f64,
    /// The tree when the sum is approximated.
    tree: Option<BarnesHut>,
}

impl std::fmt::Debug for NBody {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NBody")
            .field("g", &self.g)
            .field("softening", &self.softening)
            .field("theta", &self.tree.as_ref().map(BarnesHut::theta))
            .finish()
    }
}

impl NBody {
    /// Direct summation with gravitational constant G (finite) and softening ε (finite,
    /// ≥ 0).
    pub fn new(g: f64, softening: f64) -> Result<Self, ParticleError> {
        let ok = softening.is_finite() && softening >= 0.0;
        Ok(Self {
            g: error::check(g, g.is_finite(), "nbody.G", "finite")?,
            softening: error::check(softening, ok, "nbody.softening", "finite and >= 0")?,
            tree: None,
        })
    }

    /// The Barnes–Hut approximation with opening angle θ (see [`BarnesHut::new`]).
    pub fn barnes_hut(g: f64, softening: f64, theta: f64) -> Result<Self, ParticleError> {
        let direct = Self::new(g, softening)?;
        Ok(Self {
            tree: Some(BarnesHut::new(g, softening, theta)?),
            ..direct
        })
    }

    /// The gravitational constant G.
    pub fn g(&self) -> f64 {
        self.g
    }

    /// The softening length ε.
    pub fn softening(&self) -> f64 {
        self.softening
    }
}

impl Force for NBody {
    fn name(&self) -> &'static str {
        "nbody"
    }
    fn uses_velocity(&self) -> bool {
        false
    }
    fn add(&mut self, _t: f64, _first: usize, x: &[f64], mass: &Mass, f: &mut [f64]) {
        if let Some(tree) = &mut self.tree {
            tree.add_forces(x, mass, f);
            return;
        }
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
    /// Each particle's own block (the pattern holds no others): with d = x_j − x_i,
    /// ∂F_i/∂x_i = Σ_j G m_i m_j (3 d dᵀ/r⁵ − I/r³).
    /// None under the tree approximation: these blocks cost O(N²), which the tree is
    /// there to avoid (the implicit methods then difference the system).
    fn jacobian(&mut self, _t: f64, x: &[f64], mass: &Mass, jac: &mut ForceJacobian) -> bool {
        if self.tree.is_some() {
            return false;
        }
        let n = x.len() / 6;
        let e2 = self.softening * self.softening;
        for i in 0..n {
            let pi = pos(x, i);
            let mut k = [[0.0; 3]; 3];
            for j in (0..n).filter(|&j| j != i) {
                let pj = pos(x, j);
                let d = [pj[0] - pi[0], pj[1] - pi[1], pj[2] - pi[2]];
                let r2 = dot(d, d) + e2;
                let w = self.g * mass.of(i) * mass.of(j) / (r2 * r2.sqrt());
                let b = scaled_plus_identity(3.0 * w / r2, outer(d, d), -w);
                for (kr, br) in k.iter_mut().zip(b) {
                    kr.iter_mut().zip(br).for_each(|(a, v)| *a += v);
                }
            }
            jac.add(i, i, Wrt::Position, &k);
        }
        true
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
