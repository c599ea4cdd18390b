//! Partial-pivoting LU by hand for small dense matrices.

use super::dense::shifted_dense;
use super::{Elem, JacStore, MassEntries, Rhs, ShiftedSolver};

/// Partial-pivoting LU for small dense matrices, by hand: below n = 16 faer's
/// blocked, SIMD-dispatched kernels spend more time in call overhead than in
/// arithmetic (measured: 45% of a whole HIRES Radau5 solve, n = 8).
pub(crate) struct SmallLu<E: Elem> {
    n: usize,
    m: Vec<E>,
    piv: Vec<usize>,
    /// The row swaps of `piv` composed into one permutation: b[perm[i]] is the i-th
    /// entry of Pb. The size-specialised solves gather through it, so that they work
    /// on a local array the compiler keeps in registers. `piv` stays for
    /// [`SmallLu::solve_any`]: building `perm` inside the factorisation and gathering
    /// there too (without `piv`) gave the same bits but measured 5–7% slower on HIRES
    /// with ndf and bdf (interleaved best of 6), for no reason found.
    perm: Vec<usize>,
    /// Reciprocals of U's diagonal: the solves multiply (a complex division costs
    /// several multiplications and a real division).
    rdiag: Vec<E>,
    mass: Option<MassEntries>,
}

/// Largest dimension factored by [`SmallLu`] rather than faer.
pub(crate) const SMALL: usize = 16;

impl<E: Elem> SmallLu<E> {
    pub(crate) fn new(n: usize, mass: Option<MassEntries>) -> Self {
        Self {
            n,
            m: vec![E::from(0.0); n * n],
            piv: vec![0; n],
            perm: (0..n).collect(),
            rdiag: vec![E::from(0.0); n],
            mass,
        }
    }
}

impl<E: Elem> ShiftedSolver<E> for SmallLu<E> {
    fn factor(&mut self, shift: E, jac: &JacStore) -> bool {
        let n = self.n;
        shifted_dense(&mut self.m, n, shift, jac, self.mass.as_ref());
        let m = &mut self.m;
        for k in 0..n {
            // Pivot: the largest entry of column k at or below the diagonal.
            let mut p = k;
            let mut best = m[k * n + k].mag();
            for i in k + 1..n {
                let v = m[k * n + i].mag();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if best == 0.0 || !best.is_finite() {
                return false;
            }
            self.piv[k] = p;
            if p != k {
                for j in 0..n {
                    m.swap(j * n + k, j * n + p);
                }
            }
            let r = E::from(1.0) / m[k * n + k];
            self.rdiag[k] = r;
            for i in k + 1..n {
                let l = m[k * n + i] * r;
                m[k * n + i] = l;
            }
            // Column-major: column k (the multipliers) is split off so that the
            // updates of the later columns run over slices, without bounds checks.
            let (head, tail) = m.split_at_mut((k + 1) * n);
            let lk = &head[k * n + k + 1..];
            for col in tail.chunks_exact_mut(n) {
                let u = col[k];
                if u.mag() != 0.0 {
                    for (x, &l) in col[k + 1..].iter_mut().zip(lk) {
                        *x -= l * u;
                    }
                }
            }
        }
        for (i, p) in self.perm.iter_mut().enumerate() {
            *p = i;
        }
        for (k, &p) in self.piv.iter().enumerate() {
            self.perm.swap(k, p);
        }
        true
    }

    fn solve(&mut self, b: &mut [E]) {
        if !self.solve_fixed_rhs(b) {
            self.solve_any(b);
        }
    }
}

impl<E: Elem> SmallLu<E> {
    /// The sizes of the common small problems get their own copy of the loops, with
    /// the size known: fully unrolled, no bounds checks (HIRES n = 8, OREGO and ROBER
    /// 3, VDPOL 2). False (and `r` untouched) for the other sizes.
    #[inline]
    pub(super) fn solve_fixed_rhs<R: Rhs<E> + ?Sized>(&self, r: &mut R) -> bool {
        match self.n {
            2 => self.solve_fixed::<2, R>(r),
            3 => self.solve_fixed::<3, R>(r),
            4 => self.solve_fixed::<4, R>(r),
            5 => self.solve_fixed::<5, R>(r),
            6 => self.solve_fixed::<6, R>(r),
            7 => self.solve_fixed::<7, R>(r),
            8 => self.solve_fixed::<8, R>(r),
            _ => return false,
        }
        true
    }

    /// The same operations in the same order as [`SmallLu::solve_any`], on a local
    /// array: working in `b` itself, every update went through memory (a store and a
    /// reload per entry and column), which made the solve latency-bound.
    #[inline(always)]
    fn solve_fixed<const N: usize, R: Rhs<E> + ?Sized>(&self, r: &mut R) {
        assert!(r.len() >= N, "right side shorter than the matrix");
        let m = &self.m[..N * N];
        let perm = &self.perm[..N];
        let rdiag = &self.rdiag[..N];
        let mut x = [E::from(0.0); N];
        for i in 0..N {
            x[i] = r.get(perm[i]);
        }
        for j in 0..N {
            let xj = x[j];
            for i in j + 1..N {
                x[i] -= m[j * N + i] * xj;
            }
        }
        for j in (0..N).rev() {
            let xj = x[j] * rdiag[j];
            x[j] = xj;
            for i in 0..j {
                x[i] -= m[j * N + i] * xj;
            }
        }
        for (i, &v) in x.iter().enumerate() {
            r.set(i, v);
        }
    }

    fn solve_any(&self, b: &mut [E]) {
        let n = self.n;
        let b = &mut b[..n];
        for (k, &p) in self.piv.iter().enumerate() {
            b.swap(k, p);
        }
        for (j, col) in self.m.chunks_exact(n).enumerate() {
            let (done, rest) = b.split_at_mut(j + 1);
            let bj = done[j];
            for (x, &l) in rest.iter_mut().zip(&col[j + 1..]) {
                *x -= l * bj;
            }
        }
        for (j, col) in self.m.chunks_exact(n).enumerate().rev() {
            let (rest, done) = b.split_at_mut(j);
            let bj = done[0] * self.rdiag[j];
            done[0] = bj;
            for (x, &u) in rest.iter_mut().zip(&col[..j]) {
                *x -= u * bj;
            }
        }
    }
}
