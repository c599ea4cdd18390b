//! The mass matrix M of M·x' = f(t, x): constant, dense or sparse, and possibly
//! singular, which makes the system differential-algebraic (index 1 when the algebraic
//! part determines the algebraic components).
//!
//! A singular M splits the system in two. The left null space of M (vectors q with
//! qᵀM = 0) gives the algebraic equations qᵀf(t, x) = 0; its right null space (vectors
//! v with Mv = 0) gives the directions in which x is not governed by a derivative, the
//! algebraic components. In the common semi-explicit form (zero rows and zero columns
//! of M, as in ROBER written with its conservation law) both are sets of unit vectors
//! and the algebraic equations and components have indices; otherwise (a circuit whose
//! capacitors join two nodes) they are computed from M once.

use crate::{Real, SolveError, Sparsity};

/// A constant mass matrix M of M·x' = f(t, x), stored by columns over its nonzero
/// entries.
///
/// ```
/// use ode::problem::Mass;
/// // ROBER with its conservation law as the third equation: 0 = y1 + y2 + y3 − 1.
/// let m = Mass::diagonal(&[1.0, 1.0, 0.0]).unwrap();
/// assert!(m.is_singular());
/// assert!(Mass::dense(2, &[1.0, f64::NAN, 0.0, 1.0]).is_err());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Mass {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    vals: Vec<f64>,
    /// How M splits the system (computed once, at construction).
    split: Split,
}

/// The algebraic part of a singular M; `Regular` when M is nonsingular.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Split {
    /// M is nonsingular: an ODE written with a mass matrix.
    Regular,
    /// Zero rows (the algebraic equations) and as many zero columns (the algebraic
    /// components), the rest of M nonsingular.
    Units { rows: Vec<usize>, cols: Vec<usize> },
    /// Null-space bases of M: left (rows of Qᵀ) and right (columns of N), each a dense
    /// n-vector, as many of each as M's rank falls short of n.
    Dense {
        left: Vec<Vec<f64>>,
        right: Vec<Vec<f64>>,
    },
}

/// Largest M whose null spaces are found by dense elimination. A larger singular M
/// must come in semi-explicit form (zero rows and columns).
const DENSE_SPLIT_MAX: usize = 1000;

fn bad(reason: String) -> SolveError {
    SolveError::BadMass { reason }
}

impl Mass {
    /// A diagonal M; zero entries mark algebraic equations (and components).
    pub fn diagonal(d: &[f64]) -> Result<Self, SolveError> {
        let n = d.len();
        let mut col_ptr = vec![0];
        let (mut row_idx, mut vals) = (Vec::new(), Vec::new());
        for (j, &v) in d.iter().enumerate() {
            if v != 0.0 {
                row_idx.push(j);
                vals.push(v);
            }
            col_ptr.push(row_idx.len());
        }
        Self::build(n, col_ptr, row_idx, vals)
    }

    /// A dense n×n M, column-major (`m[col·n + row]`).
    pub fn dense(n: usize, m: &[f64]) -> Result<Self, SolveError> {
        if m.len() != n * n {
            return Err(SolveError::DimensionMismatch {
                what: "dense mass matrix (n·n entries)",
                expected: n * n,
                found: m.len(),
            });
        }
        let mut col_ptr = vec![0];
        let (mut row_idx, mut vals) = (Vec::new(), Vec::new());
        for j in 0..n {
            for i in 0..n {
                let v = m[j * n + i];
                if v != 0.0 {
                    row_idx.push(i);
                    vals.push(v);
                }
            }
            col_ptr.push(row_idx.len());
        }
        // Non-finite entries are reported by `build`, which sees only the nonzeros;
        // a NaN is nonzero, so it is among them.
        Self::build(n, col_ptr, row_idx, vals)
    }

    /// M over a sparsity pattern: `values` in the pattern's order (column by column).
    pub fn sparse(pattern: &Sparsity, values: &[f64]) -> Result<Self, SolveError> {
        if values.len() != pattern.nnz() {
            return Err(SolveError::DimensionMismatch {
                what: "sparse mass matrix values (one per pattern entry)",
                expected: pattern.nnz(),
                found: values.len(),
            });
        }
        let n = pattern.n();
        let mut col_ptr = vec![0];
        let (mut row_idx, mut vals) = (Vec::new(), Vec::new());
        for j in 0..n {
            for k in pattern.col_ptr()[j]..pattern.col_ptr()[j + 1] {
                if values[k] != 0.0 {
                    row_idx.push(pattern.row_idx()[k]);
                    vals.push(values[k]);
                }
            }
            col_ptr.push(row_idx.len());
        }
        Self::build(n, col_ptr, row_idx, vals)
    }

    fn build(
        n: usize, col_ptr: Vec<usize>, row_idx: Vec<usize>, vals: Vec<f64>,
    ) -> Result<Self, SolveError> {
        if n == 0 {
            return Err(SolveError::EmptyState);
        }
        for j in 0..n {
            for k in col_ptr[j]..col_ptr[j + 1] {
                if !vals[k].is_finite() {
                    return Err(bad(format!(
                        "entry (row {}, column {j}) is {}",
                        row_idx[k], vals[k]
                    )));
                }
            }
        }
        let mut m = Self {
            n,
            col_ptr,
            row_idx,
            vals,
            split: Split::Regular,
        };
        m.split = m.find_split()?;
        Ok(m)
    }

    /// Dimension.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Whether M is the identity (a plain ODE).
    pub fn is_identity(&self) -> bool {
        (0..self.n).all(|j| {
            let (a, b) = (self.col_ptr[j], self.col_ptr[j + 1]);
            b == a + 1 && self.row_idx[a] == j && self.vals[a] == 1.0
        })
    }

    /// Whether M is singular: the system is differential-algebraic.
    pub fn is_singular(&self) -> bool {
        self.split != Split::Regular
    }

    /// How many algebraic equations (n − rank M).
    pub fn algebraic_count(&self) -> usize {
        match &self.split {
            Split::Regular => 0,
            Split::Units { rows, .. } => rows.len(),
            Split::Dense { left, .. } => left.len(),
        }
    }

    /// The indices of the algebraic equations (the zero rows of M) when M is in
    /// semi-explicit form; None when it is nonsingular or its null space is not made
    /// of unit vectors.
    pub fn algebraic_equations(&self) -> Option<&[usize]> {
        match &self.split {
            Split::Units { rows, .. } => Some(rows),
            _ => None,
        }
    }

    /// The nonzero entries as (row, column, value), column by column.
    pub fn entries(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        (0..self.n).flat_map(move |j| {
            (self.col_ptr[j]..self.col_ptr[j + 1]).map(move |k| (self.row_idx[k], j, self.vals[k]))
        })
    }

    /// The pattern of M's nonzeros.
    pub fn pattern(&self) -> Sparsity {
        let e: Vec<(usize, usize)> = self.entries().map(|(r, c, _)| (r, c)).collect();
        Sparsity::from_entries(self.n, &e).expect("entries lie inside the matrix")
    }

    /// `out = M·x`.
    #[inline]
    pub fn mul<T: Real>(&self, x: &[T], out: &mut [T]) {
        out.iter_mut().for_each(|o| *o = T::zero());
        for j in 0..self.n {
            let xj = x[j];
            for k in self.col_ptr[j]..self.col_ptr[j + 1] {
                let o = &mut out[self.row_idx[k]];
                *o = *o + T::lit(self.vals[k]) * xj;
            }
        }
    }

    pub(crate) fn split(&self) -> &Split {
        &self.split
    }

    /// M as a dense column-major matrix.
    pub(crate) fn to_dense(&self) -> Vec<f64> {
        let n = self.n;
        let mut a = vec![0.0; n * n];
        for (r, c, v) in self.entries() {
            a[c * n + r] = v;
        }
        a
    }

    fn find_split(&self) -> Result<Split, SolveError> {
        let n = self.n;
        let mut row_used = vec![false; n];
        for &r in &self.row_idx {
            row_used[r] = true;
        }
        let rows: Vec<usize> = (0..n).filter(|&i| !row_used[i]).collect();
        let cols: Vec<usize> = (0..n)
            .filter(|&j| self.col_ptr[j] == self.col_ptr[j + 1])
            .collect();
        if n > DENSE_SPLIT_MAX {
            // Too large to eliminate densely: the zero rows and columns are taken as
            // the whole algebraic part (the rest of M is assumed nonsingular).
            return match (rows.len(), cols.len()) {
                (0, 0) => Ok(Split::Regular),
                (r, c) if r == c => Ok(Split::Units { rows, cols }),
                (r, c) => Err(bad(format!(
                    "{r} zero rows but {c} zero columns: a singular mass matrix larger than \
                     {DENSE_SPLIT_MAX} must pair each algebraic equation (zero row) with an \
                     algebraic component (zero column)"
                ))),
            };
        }
        let a = self.to_dense();
        let right = null_space(&a, n, false);
        if right.is_empty() {
            return Ok(Split::Regular);
        }
        if rows.len() == right.len() && cols.len() == right.len() {
            return Ok(Split::Units { rows, cols });
        }
        let left = null_space(&a, n, true);
        Ok(Split::Dense { left, right })
    }
}

/// A basis of the null space of the n×n column-major `a` (of its transpose when
/// `transpose`), by Gauss–Jordan elimination with partial pivoting and a relative rank
/// tolerance.
fn null_space(a: &[f64], n: usize, transpose: bool) -> Vec<Vec<f64>> {
    let at = |i: usize, j: usize| {
        if transpose {
            a[i * n + j]
        } else {
            a[j * n + i]
        }
    };
    // Row-major working copy.
    let mut m: Vec<f64> = (0..n * n).map(|k| at(k / n, k % n)).collect();
    let scale = m.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    let tol = scale * n as f64 * f64::EPSILON * 16.0;
    let mut pivot_cols = Vec::new();
    let mut row = 0;
    for col in 0..n {
        if row == n {
            break;
        }
        let p = (row..n)
            .max_by(|&x, &y| m[x * n + col].abs().total_cmp(&m[y * n + col].abs()))
            .expect("rows remain");
        if m[p * n + col].abs() <= tol {
            continue;
        }
        for k in 0..n {
            m.swap(row * n + k, p * n + k);
        }
        let d = m[row * n + col];
        for k in 0..n {
            m[row * n + k] /= d;
        }
        for i in 0..n {
            if i != row {
                let f = m[i * n + col];
                if f != 0.0 {
                    for k in 0..n {
                        m[i * n + k] -= f * m[row * n + k];
                    }
                }
            }
        }
        pivot_cols.push(col);
        row += 1;
    }
    let mut basis = Vec::new();
    for free in (0..n).filter(|c| !pivot_cols.contains(c)) {
        let mut v = vec![0.0; n];
        v[free] = 1.0;
        for (r, &pc) in pivot_cols.iter().enumerate() {
            v[pc] = -m[r * n + free];
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v.iter_mut().for_each(|x| *x /= norm);
        basis.push(v);
    }
    basis
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn semi_explicit_form_names_its_algebraic_equations() {
        let m = Mass::diagonal(&[1.0, 1.0, 0.0]).unwrap();
        assert_eq!(
            m.split(),
            &Split::Units {
                rows: vec![2],
                cols: vec![2]
            }
        );
        assert_eq!(m.algebraic_equations(), Some(&[2][..]));
        assert!(!m.is_identity());
        assert!(Mass::diagonal(&[1.0, 1.0]).unwrap().is_identity());
        assert!(!Mass::diagonal(&[2.0, 1.0]).unwrap().is_singular());
    }

    #[test]
    fn coupled_capacitors_give_dense_null_spaces() {
        // [[−c, c], [c, −c]]: rank 1, null spaces spanned by (1, 1)/√2.
        let c = 1e-6;
        let m = Mass::dense(2, &[-c, c, c, -c]).unwrap();
        let Split::Dense { left, right } = m.split() else {
            panic!("expected a dense split, got {:?}", m.split());
        };
        let s = 0.5f64.sqrt();
        for v in [&left[0], &right[0]] {
            assert!((v[0].abs() - s).abs() < 1e-15 && (v[0] - v[1]).abs() < 1e-15);
        }
        let mut out = [0.0; 2];
        m.mul(&right[0], &mut out);
        assert!(out.iter().all(|o| o.abs() < 1e-20));
    }

    #[test]
    fn malformed_mass_matrices_are_refused() {
        assert!(matches!(Mass::diagonal(&[]), Err(SolveError::EmptyState)));
        assert!(matches!(
            Mass::dense(2, &[1.0, 0.0, 0.0]),
            Err(SolveError::DimensionMismatch { .. })
        ));
        let e = Mass::diagonal(&[1.0, f64::INFINITY])
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 1, column 1"), "{e}");
    }
}
