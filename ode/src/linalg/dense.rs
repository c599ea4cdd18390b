//! Dense LU of the shifted iteration matrix through faer.

use super::{Elem, JacStore, MassEntries, ShiftedSolver};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::{MatMut, MatRef, Par};

/// Writes `shift·M − J` column-major into `m` (n × n), from either storage (M the
/// identity when `mass` is None).
pub(super) fn shifted_dense<E: Elem>(
    m: &mut [E], n: usize, shift: E, jac: &JacStore, mass: Option<&MassEntries>,
) {
    match jac {
        JacStore::Dense { a, .. } => {
            for (m, &j) in m.iter_mut().zip(a) {
                *m = -E::from(j);
            }
        }
        JacStore::Sparse { pattern, vals } => {
            m.iter_mut().for_each(|m| *m = E::from(0.0));
            for j in 0..n {
                for k in pattern.col_ptr[j]..pattern.col_ptr[j + 1] {
                    m[j * n + pattern.row_idx[k]] = -E::from(vals[k]);
                }
            }
        }
    }
    match mass {
        None => {
            for i in 0..n {
                m[i * n + i] += shift;
            }
        }
        Some(entries) => {
            for &(r, c, v) in entries.iter() {
                m[c * n + r] += shift * E::from(v);
            }
        }
    }
}

/// Dense partial-pivoting LU (faer), all workspace allocated once.
pub(crate) struct DenseLu<E: Elem> {
    n: usize,
    m: Vec<E>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    mass: Option<MassEntries>,
    mem: MemBuffer,
}

impl<E: Elem> DenseLu<E> {
    pub(crate) fn new(n: usize, mass: Option<MassEntries>) -> Self {
        let req = StackReq::any_of(&[
            factor::lu_in_place_scratch::<usize, E>(n, n, Par::Seq, Default::default()),
            solve::solve_in_place_scratch::<usize, E>(n, 1, Par::Seq),
        ]);
        Self {
            n,
            m: vec![E::from(0.0); n * n],
            perm: vec![0; n],
            perm_inv: vec![0; n],
            mass,
            mem: MemBuffer::new(req),
        }
    }
}

impl<E: Elem> ShiftedSolver<E> for DenseLu<E> {
    fn factor(&mut self, shift: E, jac: &JacStore) -> bool {
        let n = self.n;
        shifted_dense(&mut self.m, n, shift, jac, self.mass.as_ref());
        let mat = MatMut::from_column_major_slice_mut(&mut self.m, n, n);
        factor::lu_in_place(
            mat,
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        (0..n).all(|i| {
            let d = self.m[i * n + i].mag();
            d != 0.0 && d.is_finite()
        })
    }

    fn solve(&mut self, b: &mut [E]) {
        let n = self.n;
        let lu = MatRef::from_column_major_slice(&self.m, n, n);
        // The permutation arrays are the ones lu_in_place wrote.
        let perm = faer::perm::PermRef::new_checked(&self.perm, &self.perm_inv, n);
        solve::solve_in_place(
            lu,
            lu,
            perm,
            MatMut::from_column_major_slice_mut(b, n, 1),
            Par::Seq,
            MemStack::new(&mut self.mem),
        );
    }
}
