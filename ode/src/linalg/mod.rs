//! Jacobians and the linear solves of the implicit methods.
//!
//! Every implicit method here solves systems with a *shifted* iteration matrix
//! `M = c·I − J`: `c = 1/(hγ)` for SDIRK, Rosenbrock and BDF, and for Radau IIA one real
//! shift and one complex one (Hairer's transformation). One small trait,
//! [`ShiftedSolver`], covers both scalar kinds and both storage kinds:
//! faer's dense partial-pivoting LU, and a sparse LU whose pivots faer chooses once
//! (AMD ordering) and which later matrices reuse, as KLU's refactorisation does
//! (faer's supernodal LU for the largest systems).
//!
//! The Jacobian is kept in f64 whatever the state's scalar type: Newton's method only
//! needs an approximate iteration matrix, while residuals and updates stay in the
//! state's precision (so a double-double integration still converges to double-double).

mod dense;
pub(crate) mod jacobian;
mod rhs;
mod small;
mod sparse;
mod sparsity;
mod store;
mod supernodal;

pub(crate) use rhs::{ComplexRhs, RealRhs, Rhs};
pub use sparsity::Sparsity;
pub(crate) use store::JacStore;

use crate::SolveError;
use dense::DenseLu;
use faer::c64;
use small::SmallLu;
pub(crate) use small::SMALL;
use sparse::SparseLu;
use supernodal::SupernodalLu;

/// How the implicit methods store the Jacobian and solve with the iteration matrix.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum LinearSolver {
    /// Dense unless the system declares a sparsity pattern and has at least 200
    /// unknowns.
    #[default]
    Auto,
    /// faer's dense LU with partial pivoting.
    Dense,
    /// Sparse LU over the system's declared pattern (or, if it declares none, a
    /// pattern detected from finite differences at the initial point): pivots from
    /// faer's partial-pivoting LU, reused by a numeric refactorisation while they
    /// stay good.
    Sparse,
}

/// Scalars of the iteration matrix: f64, and c64 for Radau's complex pair.
pub(crate) trait Elem:
    faer::traits::ComplexField
    + Copy
    + From<f64>
    + std::ops::Sub<Output = Self>
    + std::ops::Neg<Output = Self>
    + std::ops::Add<Output = Self>
    + std::ops::AddAssign
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + std::ops::SubAssign
    + std::ops::DivAssign
{
    fn mag(self) -> f64;
}
impl Elem for f64 {
    fn mag(self) -> f64 {
        self.abs()
    }
}
impl Elem for c64 {
    /// |re| + |im|: LAPACK's cabs1, enough to choose pivots and far cheaper than hypot.
    fn mag(self) -> f64 {
        self.re.abs() + self.im.abs()
    }
}

/// The entries (row, column, value) of a mass matrix M ≠ I, as the LUs add shift·M
/// (shared by the LUs of one Jacobian, like its pattern).
pub(crate) type MassEntries = std::sync::Arc<[(usize, usize, f64)]>;

/// The mass matrix's entries for the LUs; None for none (M = I).
pub(crate) fn mass_entries(m: Option<&crate::problem::Mass>) -> Option<MassEntries> {
    m.filter(|m| !m.is_identity())
        .map(|m| m.entries().collect())
}

/// Factors c·M − J (M the mass matrix, the identity unless one is given) and solves
/// with it.
pub(crate) trait ShiftedSolver<E: Elem> {
    /// Factors `shift·M − J`; false if the matrix is singular (a zero or non-finite
    /// pivot).
    fn factor(&mut self, shift: E, jac: &JacStore) -> bool;
    /// Overwrites `b` with M⁻¹ b.
    fn solve(&mut self, b: &mut [E]);
}

/// Either storage, behind one type (no dynamic dispatch in the hot loop).
pub(crate) enum Lu<E: Elem> {
    Small(SmallLu<E>),
    Dense(DenseLu<E>),
    Sparse(Box<SparseLu<E>>),
    Supernodal(Box<SupernodalLu<E>>),
}

/// Largest sparse system factored by [`SparseLu`]; above it, [`SupernodalLu`].
/// BRUSS2D was measured at n = 8192 and 32768 (see [`SupernodalLu`]); the limit
/// sits between them.
pub(crate) const REFACTOR_MAX: usize = 1 << 14;

/// Patterns with more entries a column than this go to [`SupernodalLu`] at any size:
/// their factors fill into dense blocks that its BLAS-3 kernels eat and the
/// column-at-a-time [`SparseLu`] does not. A mass-spring cloth (6×6 blocks, 12
/// neighbours, 40 a column) factored 13× faster there at n = 864 (2026-12-17); BRUSS2D
/// (5 a column) stays faster in `SparseLu`.
pub(crate) const DENSE_COLUMNS: usize = 16;

/// Patterns that fall apart into independent blocks of at most this many unknowns go
/// to [`SparseLu`] at any size: their factors cannot fill outside the blocks, and the
/// supernodal LU's scratch and factor storage, sized for fill, would triple the
/// memory of a particle system's Jacobian (a Lennard-Jones fluid's 6×6 blocks, n =
/// 24 000: 38 MB peak against 34 MB for radau5, 2026-12-17) and run slower (20.7 s
/// against 14.2 s).
pub(crate) const BLOCK_MAX: usize = 64;

impl<E: Elem> Lu<E> {
    pub(crate) fn for_jacobian(
        jac: &JacStore, mass: Option<MassEntries>,
    ) -> Result<Self, SolveError> {
        Ok(match jac {
            JacStore::Dense { n, .. } if *n <= SMALL => Lu::Small(SmallLu::new(*n, mass)),
            JacStore::Dense { n, .. } => Lu::Dense(DenseLu::new(*n, mass)),
            JacStore::Sparse { pattern, .. }
                if pattern.nnz() <= DENSE_COLUMNS * pattern.n()
                    && (pattern.n() <= REFACTOR_MAX || pattern.largest_block() <= BLOCK_MAX) =>
            {
                Lu::Sparse(Box::new(SparseLu::new(pattern, mass.as_deref())?))
            }
            JacStore::Sparse { pattern, .. } => {
                Lu::Supernodal(Box::new(SupernodalLu::new(pattern, mass.as_deref())?))
            }
        })
    }
    /// An LU for the same Jacobian as `other`, over another element type, sharing
    /// what depends only on the pattern (RADAU5's complex LU beside its real one).
    pub(crate) fn sharing<F: Elem>(
        other: &Lu<F>, jac: &JacStore, mass: Option<MassEntries>,
    ) -> Result<Self, SolveError> {
        match other {
            Lu::Sparse(o) => Ok(Lu::Sparse(Box::new(SparseLu::sharing(o)))),
            _ => Self::for_jacobian(jac, mass),
        }
    }
    /// Starts from `other`'s pivots (see [`SparseLu::adopt`]); a no-op otherwise.
    pub(crate) fn adopt<F: Elem>(&mut self, other: &Lu<F>) {
        if let (Lu::Sparse(a), Lu::Sparse(b)) = (self, other) {
            a.adopt(b);
        }
    }
    pub(crate) fn factor(&mut self, shift: E, jac: &JacStore) -> bool {
        match self {
            Lu::Small(d) => d.factor(shift, jac),
            Lu::Dense(d) => d.factor(shift, jac),
            Lu::Sparse(s) => s.factor(shift, jac),
            Lu::Supernodal(s) => s.factor(shift, jac),
        }
    }
    pub(crate) fn solve(&mut self, b: &mut [E]) {
        match self {
            Lu::Small(d) => d.solve(b),
            Lu::Dense(d) => d.solve(b),
            Lu::Sparse(s) => s.solve(b),
            Lu::Supernodal(s) => s.solve(b),
        }
    }
    /// Overwrites `r` with M⁻¹ r; `buf` (at least r's length) carries the entries for
    /// the solves that work in place on a slice of `E`.
    #[inline]
    pub(crate) fn solve_rhs<R: Rhs<E> + ?Sized>(&mut self, r: &mut R, buf: &mut [E]) {
        if let Lu::Small(d) = self {
            if d.solve_fixed_rhs(r) {
                return;
            }
        }
        let buf = &mut buf[..r.len()];
        for (i, x) in buf.iter_mut().enumerate() {
            *x = r.get(i);
        }
        self.solve(buf);
        for (i, &x) in buf.iter().enumerate() {
            r.set(i, x);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two complex solutions agree entry by entry to `tol`, relative to 1 + |y_i|.
    fn close(x: &[c64], y: &[c64], tol: f64, what: &str) {
        for (i, (a, b)) in x.iter().zip(y).enumerate() {
            assert!((a - b).norm() < tol * (1.0 + b.norm()), "{what}, {i}");
        }
    }

    fn jac3() -> JacStore {
        // J = [[1, 2, 0], [0, 3, 4], [5, 0, 6]] column-major.
        JacStore::Dense {
            n: 3,
            a: vec![1.0, 0.0, 5.0, 2.0, 3.0, 0.0, 0.0, 4.0, 6.0],
        }
    }

    fn residual(shift: f64, x: &[f64], b: &[f64]) -> f64 {
        let JacStore::Dense { a, .. } = jac3() else {
            unreachable!()
        };
        (0..3)
            .map(|i| {
                let mx: f64 = (0..3)
                    .map(|j| (if i == j { shift } else { 0.0 } - a[j * 3 + i]) * x[j])
                    .sum();
                (mx - b[i]).abs()
            })
            .fold(0.0, f64::max)
    }

    /// A dense n × n Jacobian with entries from a fixed LCG in (−1, 1).
    fn lcg_jacobian(n: usize, seed: u64) -> JacStore {
        let mut s = seed;
        let a = (0..n * n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
            .collect();
        JacStore::Dense { n, a }
    }

    #[test]
    fn solves_through_a_view_give_the_bits_of_solves_on_a_buffer() {
        // Every size-specialised small solve (2..=8), the small fallback (12) and
        // faer's dense LU (20): the real solve through `RealRhs`, the complex one
        // through `ComplexRhs` (two real vectors), against `solve` on a buffer. The
        // shift is small against the entries, so the LUs pivot.
        for n in [2, 3, 4, 5, 6, 7, 8, 12, 20] {
            let jac = lcg_jacobian(n, n as u64);
            let b: Vec<f64> = (0..n).map(|i| (i as f64 + 1.0).sin()).collect();
            let bi: Vec<f64> = (0..n).map(|i| (i as f64 + 2.0).cos()).collect();

            let mut lu = Lu::<f64>::for_jacobian(&jac, None).unwrap();
            assert!(lu.factor(0.3, &jac), "n = {n}");
            let mut want = b.clone();
            lu.solve(&mut want);
            let (mut got, mut buf) = (b.clone(), vec![0.0; n]);
            lu.solve_rhs(&mut RealRhs(&mut got), &mut buf);
            assert_eq!(
                got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                want.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "real, n = {n}"
            );
            // The solution solves the system (the view did not, say, drop the
            // permutation on both sides alike).
            let JacStore::Dense { a, .. } = &jac else {
                unreachable!()
            };
            for i in 0..n {
                let r: f64 = (0..n)
                    .map(|j| (if i == j { 0.3 } else { 0.0 } - a[j * n + i]) * got[j])
                    .sum();
                assert!((r - b[i]).abs() < 1e-10, "real residual, n = {n}, row {i}");
            }

            let mut lu2 = Lu::<c64>::for_jacobian(&jac, None).unwrap();
            assert!(lu2.factor(c64::new(0.3, 0.2), &jac), "n = {n}");
            let mut want: Vec<c64> = b.iter().zip(&bi).map(|(&r, &i)| c64::new(r, i)).collect();
            lu2.solve(&mut want);
            let (mut re, mut im, mut cbuf) = (b.clone(), bi.clone(), vec![c64::new(0.0, 0.0); n]);
            lu2.solve_rhs(&mut ComplexRhs(&mut re, &mut im), &mut cbuf);
            for i in 0..n {
                assert_eq!(re[i].to_bits(), want[i].re.to_bits(), "re, n = {n}, {i}");
                assert_eq!(im[i].to_bits(), want[i].im.to_bits(), "im, n = {n}, {i}");
            }
        }
    }

    #[test]
    fn every_lu_factors_shift_times_a_mass_matrix_minus_j() {
        // M = [[2, 1, 0], [1, 2, 0], [0, 0, 0]] (singular), J = jac3: (c·M − J)x = b
        // checked by its residual, the same in all four LUs.
        let m =
            crate::problem::Mass::dense(3, &[2.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
        let entries = mass_entries(Some(&m));
        let JacStore::Dense { a, .. } = jac3() else {
            unreachable!()
        };
        // J's own pattern, without M's entry (1, 0): the LUs add it.
        let pat =
            Sparsity::from_entries(3, &[(0, 0), (2, 0), (0, 1), (1, 1), (1, 2), (2, 2)]).unwrap();
        let vals = (0..3)
            .flat_map(|j| (pat.col_ptr[j]..pat.col_ptr[j + 1]).map(move |k| (j, k)))
            .map(|(j, k)| a[j * 3 + pat.row_idx[k]])
            .collect();
        let js = JacStore::Sparse {
            pattern: pat.clone(),
            vals,
        };
        let b = [1.0, -2.0, 0.5];
        let c = 7.0;
        let check = |x: &[f64], what: &str| {
            let md = m.to_dense();
            for i in 0..3 {
                let r: f64 = (0..3)
                    .map(|j| (c * md[j * 3 + i] - a[j * 3 + i]) * x[j])
                    .sum();
                assert!((r - b[i]).abs() < 1e-13, "{what}: row {i} gives {r}");
            }
        };
        let mut small = SmallLu::<f64>::new(3, entries.clone());
        let mut dense = DenseLu::<f64>::new(3, entries.clone());
        let mut sparse = SparseLu::<f64>::new(&pat, entries.as_deref()).unwrap();
        let mut sn = SupernodalLu::<f64>::new(&pat, entries.as_deref()).unwrap();
        assert!(small.factor(c, &jac3()) && dense.factor(c, &jac3()));
        assert!(sparse.factor(c, &js) && sn.factor(c, &js));
        for (lu, what) in [
            (&mut small as &mut dyn ShiftedSolver<f64>, "small"),
            (&mut dense, "dense"),
            (&mut sparse, "sparse"),
            (&mut sn, "supernodal"),
        ] {
            let mut x = b;
            lu.solve(&mut x);
            check(&x, what);
        }
    }

    #[test]
    fn dense_and_sparse_solve_the_shifted_system() {
        let b = [1.0, -2.0, 0.5];
        let mut d = DenseLu::<f64>::new(3, None);
        assert!(d.factor(10.0, &jac3()));
        let mut x = b;
        d.solve(&mut x);
        assert!(residual(10.0, &x, &b) < 1e-14);

        let pat =
            Sparsity::from_entries(3, &[(0, 0), (2, 0), (0, 1), (1, 1), (1, 2), (2, 2)]).unwrap();
        let JacStore::Dense { a, .. } = jac3() else {
            unreachable!()
        };
        let mut vals = Vec::new();
        for j in 0..3 {
            for k in pat.col_ptr[j]..pat.col_ptr[j + 1] {
                vals.push(a[j * 3 + pat.row_idx[k]]);
            }
        }
        let js = JacStore::Sparse {
            pattern: pat.clone(),
            vals,
        };
        let mut s = SparseLu::<f64>::new(&pat, None).unwrap();
        assert!(s.factor(10.0, &js));
        let mut y = b;
        s.solve(&mut y);
        assert!(residual(10.0, &y, &b) < 1e-14);
    }

    /// A BRUSS2D-like pattern: a periodic k × k grid with two unknowns per point,
    /// each coupled to its partner and to its four neighbours of the same kind;
    /// values from a fixed LCG, so some pivots go bad at small shifts.
    fn grid_jacobian(k: usize) -> (JacStore, JacStore) {
        let n = 2 * k * k;
        let idx = |x: usize, y: usize, c: usize| 2 * ((y % k) * k + (x % k)) + c;
        let mut e = Vec::new();
        for y in 0..k {
            for x in 0..k {
                for c in 0..2 {
                    let i = idx(x, y, c);
                    e.push((i, idx(x, y, 1 - c)));
                    e.push((i, i));
                    for (dx, dy) in [(1, 0), (k - 1, 0), (0, 1), (0, k - 1)] {
                        e.push((i, idx(x + dx, y + dy, c)));
                    }
                }
            }
        }
        let pattern = Sparsity::from_entries(n, &e).unwrap();
        let mut seed = 12345u64;
        let vals: Vec<f64> = (0..pattern.nnz())
            .map(|_| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((seed >> 11) as f64 / (1u64 << 53) as f64) * 8.0 - 4.0
            })
            .collect();
        let mut a = vec![0.0; n * n];
        for j in 0..n {
            for p in pattern.col_ptr[j]..pattern.col_ptr[j + 1] {
                a[j * n + pattern.row_idx[p]] = vals[p];
            }
        }
        (JacStore::Sparse { pattern, vals }, JacStore::Dense { n, a })
    }

    #[test]
    fn sparse_refactor_agrees_with_dense_across_shifts_and_repivots() {
        let (js, jd) = grid_jacobian(6);
        let JacStore::Sparse { pattern, .. } = &js else {
            unreachable!()
        };
        let n = pattern.n();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut s = SparseLu::<f64>::new(pattern, None).unwrap();
        let mut sn = SupernodalLu::<f64>::new(pattern, None).unwrap();
        let mut d = DenseLu::<f64>::new(n, None);
        // Large shifts keep the first pivots; small ones break some of them.
        for shift in [60.0, 40.0, 25.0, 0.3, 1e-2, -3.0, 90.0, 2.0] {
            assert!(s.factor(shift, &js) && sn.factor(shift, &js) && d.factor(shift, &jd));
            let (mut x, mut y, mut z) = (b.clone(), b.clone(), b.clone());
            s.solve(&mut x);
            sn.solve(&mut y);
            d.solve(&mut z);
            let scale = z.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                assert!(
                    (x[i] - z[i]).abs() < 1e-10 * scale,
                    "shift {shift}, {i}: {} vs {}",
                    x[i],
                    z[i]
                );
                assert!(
                    (y[i] - z[i]).abs() < 1e-10 * scale,
                    "shift {shift}, {i}: {} vs {}",
                    y[i],
                    z[i]
                );
            }
        }
        // The refactorisation's pivot test fired and faer chose new pivots, and the
        // factors have supernodes wider than one column.
        assert!(
            s.pivotings > 1 && s.pivotings < 8,
            "pivotings {}",
            s.pivotings
        );
        let widest = s.snodes.iter().map(|sn| sn.width()).max().unwrap();
        assert!(widest >= 4, "widest supernode {widest}");

        // Radau's complex shifts.
        let mut s = SparseLu::<c64>::new(pattern, None).unwrap();
        let mut d = DenseLu::<c64>::new(n, None);
        for shift in [
            c64::new(30.0, 12.0),
            c64::new(0.5, -2.0),
            c64::new(45.0, 20.0),
        ] {
            assert!(s.factor(shift, &js) && d.factor(shift, &jd));
            let mut x: Vec<c64> = b.iter().map(|&v| c64::new(v, 1.0 - v)).collect();
            let mut z = x.clone();
            s.solve(&mut x);
            d.solve(&mut z);
            close(&x, &z, 1e-10, &shift.to_string());
        }

        // M with a zero column is singular, whichever path factors it.
        let JacStore::Sparse { pattern, mut vals } = js else {
            unreachable!()
        };
        let mut s = SparseLu::<f64>::new(&pattern, None).unwrap();
        assert!(s.factor(
            50.0,
            &JacStore::Sparse {
                pattern: pattern.clone(),
                vals: vals.clone()
            }
        ));
        vals[pattern.col_ptr[5]..pattern.col_ptr[6]]
            .iter_mut()
            .for_each(|v| *v = 0.0);
        let zcol = JacStore::Sparse { pattern, vals };
        assert!(!s.factor(0.0, &zcol));
        let mut x = b.clone();
        s.solve(&mut x);
        assert!(x.iter().all(|v| v.is_nan()));
    }

    #[test]
    fn small_lu_agrees_with_faer() {
        // Matrices needing row exchanges, real and complex shifts; every size with its
        // own unrolled solve (2..=8) and two without.
        for n in [2, 3, 4, 5, 6, 7, 8, 9, 16] {
            small_lu_agrees_with_faer_at(n);
        }
        let zero = JacStore::Dense {
            n: 2,
            a: vec![0.0; 4],
        };
        assert!(!SmallLu::<f64>::new(2, None).factor(0.0, &zero));
    }

    fn small_lu_agrees_with_faer_at(n: usize) {
        let a: Vec<f64> = (0..n * n)
            .map(|k| ((k * 37 % 11) as f64 - 5.0) * if k % 3 == 0 { 10.0 } else { 1.0 })
            .collect();
        let jac = JacStore::Dense { n, a };
        let b: Vec<f64> = (0..n).map(|i| i as f64 - 2.5).collect();
        let (mut s, mut d) = (SmallLu::<f64>::new(n, None), DenseLu::<f64>::new(n, None));
        assert!(s.factor(0.5, &jac) && d.factor(0.5, &jac));
        let (mut x, mut y) = (b.clone(), b.clone());
        s.solve(&mut x);
        d.solve(&mut y);
        for i in 0..n {
            assert!(
                (x[i] - y[i]).abs() < 1e-12 * (1.0 + y[i].abs()),
                "n {n}, {i}: {} vs {}",
                x[i],
                y[i]
            );
        }
        let (mut s, mut d) = (SmallLu::<c64>::new(n, None), DenseLu::<c64>::new(n, None));
        let sh = c64::new(1.0, -2.0);
        assert!(s.factor(sh, &jac) && d.factor(sh, &jac));
        let (mut x, mut y): (Vec<c64>, Vec<c64>) = (
            b.iter().map(|&v| c64::new(v, 1.0)).collect(),
            b.iter().map(|&v| c64::new(v, 1.0)).collect(),
        );
        s.solve(&mut x);
        d.solve(&mut y);
        close(&x, &y, 1e-12, &format!("n {n}"));
    }

    #[test]
    fn complex_shift_and_singular_detection() {
        let mut d = DenseLu::<c64>::new(3, None);
        assert!(d.factor(c64::new(2.0, 3.0), &jac3()));
        let mut x = [c64::new(1.0, 0.0); 3];
        d.solve(&mut x);
        // (shift − J) x = 1 checked row by row.
        let JacStore::Dense { a, .. } = jac3() else {
            unreachable!()
        };
        for i in 0..3 {
            let mut r = c64::new(0.0, 0.0);
            for j in 0..3 {
                let m = if i == j {
                    c64::new(2.0, 3.0)
                } else {
                    c64::new(0.0, 0.0)
                } - a[j * 3 + i];
                r += m * x[j];
            }
            assert!((r - c64::new(1.0, 0.0)).norm() < 1e-14);
        }
        let zero = JacStore::Dense {
            n: 2,
            a: vec![0.0; 4],
        };
        assert!(!DenseLu::<f64>::new(2, None).factor(0.0, &zero));
    }

    #[test]
    fn colouring_separates_columns_sharing_a_row() {
        // Tridiagonal 10×10 needs exactly 3 colours.
        let mut e = Vec::new();
        for i in 0..10usize {
            for j in i.saturating_sub(1)..(i + 2).min(10) {
                e.push((i, j));
            }
        }
        let p = Sparsity::from_entries(10, &e).unwrap();
        let (col, k) = p.colouring();
        assert_eq!(k, 3);
        for i in 0..10 {
            let cols: Vec<usize> = (0..10).filter(|&j| p.position(i, j).is_some()).collect();
            for a in 0..cols.len() {
                for b in a + 1..cols.len() {
                    assert_ne!(col[cols[a]], col[cols[b]]);
                }
            }
        }
    }
}
