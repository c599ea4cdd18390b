//! faer's supernodal sparse LU, for the largest systems.

use super::sparse::ShiftedPattern;
use super::Sparsity;
use super::{Elem, JacStore, ShiftedSolver};
use crate::SolveError;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::lu as splu;
use faer::{MatMut, Par};

/// Sparse LU (faer), for the largest systems: COLAMD ordering and symbolic
/// analysis once, at construction; numeric factorisation of each new matrix into
/// preallocated storage. Its supernodal kernels are blocked (matrix-matrix) and
/// SIMD-dispatched, which pays once the dense blocks of the factors are large:
/// on BRUSS2D it is 15% faster than [`SparseLu`] at n = 32768, 26% slower at 8192.
pub(crate) struct SupernodalLu<E: Elem> {
    /// M's pattern and values.
    m: ShiftedPattern<E>,
    symbolic: splu::SymbolicLu<usize>,
    numeric: splu::NumericLu<usize, E>,
    mem: MemBuffer,
    factored: bool,
}

impl<E: Elem> SupernodalLu<E> {
    pub(crate) fn new(
        jac_pattern: &Sparsity, mass: Option<&[(usize, usize, f64)]>,
    ) -> Result<Self, SolveError> {
        let m = ShiftedPattern::new(jac_pattern, mass);
        let sym = m.symbolic();
        // Supernodal always: faer's simplicial (left-looking) LU recomputes each
        // column's reach at every numeric factorisation, which dominated BRUSS2D_16
        // (85% of the solve); the supernodal one keeps its structure from the symbolic
        // analysis.
        let params = splu::LuSymbolicParams {
            supernodal_flop_ratio_threshold:
                faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let symbolic =
            splu::factorize_symbolic_lu(sym, params).map_err(|e| SolveError::BadSparsity {
                reason: format!("symbolic LU failed: {e:?}"),
            })?;
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_lu_scratch::<E>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<E>(1, Par::Seq),
        ]);
        Ok(Self {
            m,
            symbolic,
            numeric: splu::NumericLu::new(),
            mem: MemBuffer::new(req),
            factored: false,
        })
    }
}

impl<E: Elem> ShiftedSolver<E> for SupernodalLu<E> {
    fn factor(&mut self, shift: E, jac: &JacStore) -> bool {
        self.m.fill(shift, jac);
        let a = self.m.matrix();
        self.factored = self
            .symbolic
            .factorize_numeric_lu(
                &mut self.numeric,
                a,
                Par::Seq,
                MemStack::new(&mut self.mem),
                Default::default(),
            )
            .is_ok();
        self.factored
    }

    fn solve(&mut self, b: &mut [E]) {
        if !self.factored {
            b.iter_mut().for_each(|v| *v = E::from(f64::NAN));
            return;
        }
        let n = self.m.pattern.n;
        // `numeric` is the output of `symbolic.factorize_numeric_lu` on a matrix with
        // `symbolic`'s pattern (checked by `factored`): the contract of `new_unchecked`.
        let lu = splu::LuRef::new_unchecked(&self.symbolic, &self.numeric);
        lu.solve_in_place_with_conj(
            faer::Conj::No,
            MatMut::from_column_major_slice_mut(b, n, 1),
            Par::Seq,
            MemStack::new(&mut self.mem),
        );
    }
}
