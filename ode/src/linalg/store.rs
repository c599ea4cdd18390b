//! The Jacobian as the linear solvers read it: f64, dense or over a pattern.

use super::Sparsity;

/// The Jacobian, in f64.
#[derive(Debug, Clone)]
pub(crate) enum JacStore {
    /// Column-major n × n.
    Dense { n: usize, a: Vec<f64> },
    /// Values over a pattern.
    Sparse { pattern: Sparsity, vals: Vec<f64> },
}

impl JacStore {
    /// Index of the first non-finite entry (as row, col).
    pub(crate) fn first_non_finite(&self) -> Option<(usize, usize)> {
        match self {
            JacStore::Dense { n, a } => a
                .iter()
                .position(|v| !v.is_finite())
                .map(|k| (k % n, k / n)),
            JacStore::Sparse { pattern, vals } => {
                vals.iter().position(|v| !v.is_finite()).map(|k| {
                    let col = pattern.col_ptr.partition_point(|&p| p <= k) - 1;
                    (pattern.row_idx[k], col)
                })
            }
        }
    }

    /// y = J x (used by the stiffness estimate).
    pub(crate) fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        match self {
            JacStore::Dense { n, a } => {
                for j in 0..*n {
                    let xj = x[j];
                    if xj != 0.0 {
                        for (yi, aij) in y.iter_mut().zip(&a[j * n..(j + 1) * n]) {
                            *yi += aij * xj;
                        }
                    }
                }
            }
            JacStore::Sparse { pattern, vals } => {
                for j in 0..pattern.n {
                    let xj = x[j];
                    for k in pattern.col_ptr[j]..pattern.col_ptr[j + 1] {
                        y[pattern.row_idx[k]] += vals[k] * xj;
                    }
                }
            }
        }
    }
}
