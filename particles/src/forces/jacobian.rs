//! Where forces write their part of the system's Jacobian: 3×3 blocks of ∂F/∂x and
//! ∂F/∂v over the system's sparsity pattern, so that the implicit methods get ∂f/∂x
//! without a finite difference (and without a dense matrix).

use ode::Sparsity;

/// Which half of particle j's state a block differentiates by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrt {
    /// ∂/∂x_j (positions).
    Position,
    /// ∂/∂v_j (velocities).
    Velocity,
}

/// The force part of the system's Jacobian over its pattern, filled by
/// [`crate::forces::Force::jacobian`]: [`ForceJacobian::add`] adds the 3×3 block
/// ∂F_i/∂x_j or ∂F_i/∂v_j of the *force* on particle i (the system divides by mass and
/// holds pinned particles afterwards).
pub struct ForceJacobian<'a> {
    pattern: &'a Sparsity,
    values: &'a mut [f64],
    missed: bool,
}

impl<'a> ForceJacobian<'a> {
    pub(crate) fn new(pattern: &'a Sparsity, values: &'a mut [f64]) -> Self {
        Self {
            pattern,
            values,
            missed: false,
        }
    }

    /// Adds `block[r][c]` = `∂F_i[r]/∂(x or v)_j[c]`. A block outside the pattern (a
    /// coupling the force did not declare in [`crate::forces::Force::couplings`]) is
    /// not dropped silently: the whole analytic Jacobian is then refused and the
    /// implicit methods difference f instead.
    pub fn add(&mut self, i: usize, j: usize, wrt: Wrt, block: &[[f64; 3]; 3]) {
        let col0 = 6 * j + if wrt == Wrt::Velocity { 3 } else { 0 };
        for (c, col) in (col0..col0 + 3).enumerate() {
            for (r, row) in block.iter().enumerate() {
                if row[c] == 0.0 {
                    continue;
                }
                match (col < self.pattern.n())
                    .then(|| self.pattern.position(6 * i + 3 + r, col))
                    .flatten()
                {
                    Some(p) => self.values[p] += row[c],
                    None => self.missed = true,
                }
            }
        }
    }

    /// Whether some block fell outside the pattern.
    pub(crate) fn missed(&self) -> bool {
        self.missed
    }
}

/// u uᵀ.
#[inline]
pub(crate) fn outer(u: [f64; 3], w: [f64; 3]) -> [[f64; 3]; 3] {
    [
        [u[0] * w[0], u[0] * w[1], u[0] * w[2]],
        [u[1] * w[0], u[1] * w[1], u[1] * w[2]],
        [u[2] * w[0], u[2] * w[1], u[2] * w[2]],
    ]
}

/// a·A + b·I.
#[inline]
pub(crate) fn scaled_plus_identity(a: f64, m: [[f64; 3]; 3], b: f64) -> [[f64; 3]; 3] {
    let mut out = m;
    for (r, row) in out.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = a * *v + if r == c { b } else { 0.0 };
        }
    }
    out
}

/// −A.
#[inline]
pub(crate) fn neg(m: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    m.map(|row| row.map(|v| -v))
}
