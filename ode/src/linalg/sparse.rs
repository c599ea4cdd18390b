//! Sparse LU of the shifted iteration matrix: faer chooses the pivots once, a
//! hand-written left-looking refactorisation with supernodal panels reuses them.

use super::{Elem, JacStore, ShiftedSolver, Sparsity};
use crate::SolveError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;
use faer::sparse::linalg::lu as splu;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use std::sync::Arc;

/// shift·M − J over the Jacobian's pattern plus the diagonal (plus the mass matrix's
/// pattern when M ≠ I), for both sparse LUs.
pub(super) struct ShiftedPattern<E: Elem> {
    pub(super) pattern: Sparsity,
    /// Where each Jacobian entry sits in the values (shared, as the pattern is, by
    /// the LUs of one Jacobian: RADAU5's real and complex ones).
    jac_pos: Arc<[usize]>,
    diag_pos: Arc<[usize]>,
    /// Where each entry of M ≠ I sits in the values, with its value.
    mass: Option<Arc<[(usize, f64)]>>,
    vals: Vec<E>,
}

impl<E: Elem> ShiftedPattern<E> {
    pub(super) fn new(jac_pattern: &Sparsity, mass: Option<&[(usize, usize, f64)]>) -> Self {
        let pattern = match mass {
            None => jac_pattern.with_diagonal(),
            Some(m) => {
                let mut e: Vec<(usize, usize)> = m.iter().map(|&(r, c, _)| (r, c)).collect();
                for j in 0..jac_pattern.n {
                    e.push((j, j));
                    let rows =
                        &jac_pattern.row_idx[jac_pattern.col_ptr[j]..jac_pattern.col_ptr[j + 1]];
                    e.extend(rows.iter().map(|&r| (r, j)));
                }
                Sparsity::from_entries(jac_pattern.n, &e).expect("entries of valid patterns")
            }
        };
        let n = pattern.n;
        let mut jac_pos = Vec::with_capacity(jac_pattern.nnz());
        for j in 0..n {
            let rows = &jac_pattern.row_idx[jac_pattern.col_ptr[j]..jac_pattern.col_ptr[j + 1]];
            jac_pos.extend(rows.iter().map(|&r| {
                pattern
                    .position(r, j)
                    .expect("pattern contains the Jacobian's")
            }));
        }
        let diag_pos: Arc<[usize]> = (0..n)
            .map(|j| pattern.position(j, j).expect("diagonal was added"))
            .collect();
        let mass = mass.map(|m| {
            m.iter()
                .map(|&(r, c, v)| (pattern.position(r, c).expect("mass entries were added"), v))
                .collect()
        });
        let vals = vec![E::from(0.0); pattern.nnz()];
        Self {
            pattern,
            jac_pos: jac_pos.into(),
            diag_pos,
            mass,
            vals,
        }
    }

    /// The same M over another element type, its indices shared with `other`.
    pub(super) fn sharing<F: Elem>(other: &ShiftedPattern<F>) -> Self {
        Self {
            pattern: other.pattern.clone(),
            jac_pos: other.jac_pos.clone(),
            diag_pos: other.diag_pos.clone(),
            mass: other.mass.clone(),
            vals: vec![E::from(0.0); other.vals.len()],
        }
    }

    /// Writes shift·M − J into the values, from either storage of J.
    pub(super) fn fill(&mut self, shift: E, jac: &JacStore) {
        self.vals.iter_mut().for_each(|v| *v = E::from(0.0));
        match jac {
            JacStore::Sparse { vals, .. } => {
                for (&p, &v) in self.jac_pos.iter().zip(vals) {
                    self.vals[p] = -E::from(v);
                }
            }
            JacStore::Dense { n, a } => {
                for j in 0..*n {
                    for k in self.pattern.col_ptr[j]..self.pattern.col_ptr[j + 1] {
                        self.vals[k] = -E::from(a[j * n + self.pattern.row_idx[k]]);
                    }
                }
            }
        }
        match &self.mass {
            None => {
                for &d in self.diag_pos.iter() {
                    self.vals[d] += shift;
                }
            }
            Some(m) => {
                for &(p, v) in m.iter() {
                    self.vals[p] += shift * E::from(v);
                }
            }
        }
    }

    pub(super) fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        let n = self.pattern.n;
        SymbolicSparseColMatRef::new_checked(
            n,
            n,
            &self.pattern.col_ptr[..],
            None,
            &self.pattern.row_idx[..],
        )
    }

    pub(super) fn matrix(&self) -> SparseColMatRef<'_, usize, E> {
        SparseColMatRef::new(self.symbolic(), &self.vals)
    }
}

/// Sparse LU for repeated factorisations of one pattern, as KLU's refactor does.
///
/// The first factorisation (and any whose pivots go bad) is faer's simplicial LU
/// with partial pivoting, over an AMD ordering of the pattern of M + Mᵀ. Its row
/// pivots and the patterns of L and U are then kept, and every matrix is factored
/// numerically over them: a left-looking pass with no reach computation, pivot
/// search or allocation. A pivot smaller than [`REPIVOT`] times its column's
/// largest entry sends the factorisation back to faer to choose new pivots.
///
/// L is stored by supernodes: runs of columns whose patterns nest (column k's
/// rows are k + 1 and column k + 1's), each a dense column-major panel over the
/// run's own rows and the rows below it they share. An update from a supernode is
/// then a small dense triangular solve and a dense multiply into a short buffer,
/// scattered once, rather than one indexed update per entry: on BRUSS2D 88-99% of
/// the arithmetic comes from supernodes of eight or more columns.
///
/// Why by hand: M = c·I − J changes only by values between factorisations, and
/// at BRUSS2D's sizes faer's numeric LU spent most of its time in structure work
/// and dispatch (supernodal: 70% of a whole N = 16 solve, on a fill twice AMD's,
/// because its symbolic analysis bounds the fill over every pivot order).
pub(crate) struct SparseLu<E: Elem> {
    /// M's pattern and values.
    m: ShiftedPattern<E>,
    /// Column order (AMD): position j holds column `col_perm[j]` of M.
    col_perm: Vec<usize>,
    col_perm_inv: Vec<usize>,
    /// Row pivots: position k holds row `row_perm[k]` of M; `row_pinv` inverts.
    row_perm: Vec<usize>,
    row_pinv: Vec<usize>,
    /// The supernodes, in column order.
    pub(super) snodes: Vec<Snode>,
    /// Supernode of each column.
    sn_of: Vec<usize>,
    /// The shared rows of every supernode, one after another.
    sn_rows: Vec<usize>,
    /// Every supernode's panel, one after another.
    panel: Vec<E>,
    /// U above its diagonal, by columns, rows ascending (a topological order for
    /// the left-looking pass), and the reciprocals of its diagonal.
    u_ptr: Vec<usize>,
    u_idx: Vec<usize>,
    u_val: Vec<E>,
    u_rdiag: Vec<E>,
    /// Dense work column, zero between uses.
    work: Vec<E>,
    /// A supernode's update to its shared rows, before it is scattered.
    buf: Vec<E>,
    /// Whether pivots and patterns exist to refactor with.
    pivoted: bool,
    /// How many times faer chose pivots (the first factorisation and every
    /// failed pivot test).
    pub(super) pivotings: usize,
    factored: bool,
}

/// Supernode: columns `s0..s1`, the rows below them that they share
/// (`sn_rows[r0..r1]`), and its panel at `panel[base..]`: (width + shared rows) ×
/// width, column-major, column k's multipliers below its diagonal position.
#[derive(Clone, Copy)]
pub(super) struct Snode {
    s0: usize,
    s1: usize,
    r0: usize,
    r1: usize,
    base: usize,
}

impl Snode {
    pub(super) fn width(self) -> usize {
        self.s1 - self.s0
    }
    /// The panel's leading dimension.
    fn ld(self) -> usize {
        self.width() + self.r1 - self.r0
    }
}

/// Threshold of the refactorisation's pivot test (KLU's default pivot tolerance).
const REPIVOT: f64 = 1e-3;

impl<E: Elem> SparseLu<E> {
    pub(crate) fn new(
        jac_pattern: &Sparsity, mass: Option<&[(usize, usize, f64)]>,
    ) -> Result<Self, SolveError> {
        let m = ShiftedPattern::new(jac_pattern, mass);
        let n = m.pattern.n;
        let sym = m.symbolic();
        let mut col_perm = vec![0usize; n];
        let mut col_perm_inv = vec![0usize; n];
        let bad = |e: faer::sparse::FaerError| SolveError::BadSparsity {
            reason: format!("AMD ordering failed: {e:?}"),
        };
        // AMD on M + Mᵀ, not faer's default COLAMD (which orders for MᵀM): with
        // pivots mostly on the diagonal it gave half the fill on BRUSS2D.
        let mut amd_mem = MemBuffer::try_new(amd::order_maybe_unsorted_scratch::<usize>(
            n,
            m.pattern.nnz(),
        ))
        .map_err(|_| bad(faer::sparse::FaerError::OutOfMemory))?;
        amd::order_maybe_unsorted(
            &mut col_perm,
            &mut col_perm_inv,
            sym,
            Default::default(),
            MemStack::new(&mut amd_mem),
        )
        .map_err(bad)?;
        Ok(Self::ordered(m, col_perm, col_perm_inv))
    }

    /// An LU of M in the given column order, before any pivots are chosen.
    fn ordered(m: ShiftedPattern<E>, col_perm: Vec<usize>, col_perm_inv: Vec<usize>) -> Self {
        let n = m.pattern.n;
        Self {
            m,
            col_perm,
            col_perm_inv,
            row_perm: vec![0; n],
            row_pinv: vec![0; n],
            snodes: Vec::new(),
            sn_of: vec![0; n],
            sn_rows: Vec::new(),
            panel: Vec::new(),
            u_ptr: vec![0; n + 1],
            u_idx: Vec::new(),
            u_val: Vec::new(),
            u_rdiag: vec![E::from(0.0); n],
            work: vec![E::from(0.0); n],
            buf: Vec::new(),
            pivoted: false,
            pivotings: 0,
            factored: false,
        }
    }

    /// An LU of the same matrix pattern over another element type: M's indices and
    /// the column order shared with `other`'s (no second AMD ordering).
    pub(crate) fn sharing<F: Elem>(other: &SparseLu<F>) -> Self {
        let m = ShiftedPattern::sharing(&other.m);
        Self::ordered(m, other.col_perm.clone(), other.col_perm_inv.clone())
    }

    /// Takes `other`'s pivots and factor patterns, when it has some and this LU has
    /// none yet: the first factorisation then refactors over them (choosing its own
    /// pivots only if they fail the threshold test), so that RADAU5's complex LU
    /// never builds faer's full factors beside the real one's (its peak memory).
    pub(crate) fn adopt<F: Elem>(&mut self, other: &SparseLu<F>) {
        if self.pivoted || !other.pivoted {
            return;
        }
        self.row_perm.clone_from(&other.row_perm);
        self.row_pinv.clone_from(&other.row_pinv);
        self.snodes.clone_from(&other.snodes);
        self.sn_of.clone_from(&other.sn_of);
        self.sn_rows.clone_from(&other.sn_rows);
        self.u_ptr.clone_from(&other.u_ptr);
        self.u_idx.clone_from(&other.u_idx);
        let zero = E::from(0.0);
        self.u_val.resize(other.u_val.len(), zero);
        self.panel.resize(other.panel.len(), zero);
        self.buf.resize(other.buf.len(), zero);
        self.pivoted = true;
    }

    /// Numeric factorisation over the kept pivots and patterns; false if a pivot
    /// fails the threshold test (or is zero or not finite).
    fn refactor(&mut self) -> bool {
        let n = self.m.pattern.n;
        let zero = E::from(0.0);
        let x = &mut self.work;
        for j in 0..n {
            let c = self.col_perm[j];
            for k in self.m.pattern.col_ptr[c]..self.m.pattern.col_ptr[c + 1] {
                x[self.row_pinv[self.m.pattern.row_idx[k]]] = self.m.vals[k];
            }
            // U(:, j) meets each supernode in a run of consecutive rows (the
            // reach of a row includes the rows its column's multipliers touch).
            let (mut p, end) = (self.u_ptr[j], self.u_ptr[j + 1]);
            while p < end {
                let k0 = self.u_idx[p];
                let sn = self.snodes[self.sn_of[k0]];
                let (s0, s1, w, ld) = (sn.s0, sn.s1, sn.width(), sn.ld());
                let e = s1.min(j);
                let run = e - k0;
                let rows = &self.sn_rows[sn.r0..sn.r1];
                // The run's own rows: a unit lower triangular solve.
                let sp = &self.panel[sn.base..sn.base + ld * w];
                triangular_run(x, sp, ld, s0, s1, k0, e);
                self.u_val[p..p + run].copy_from_slice(&x[k0..e]);
                x[k0..e].iter_mut().for_each(|v| *v = zero);
                // The shared rows below: one dense product, scattered once.
                let t = &mut self.buf[..rows.len()];
                t.iter_mut().for_each(|v| *v = zero);
                sub_product(t, &sp[ld * (k0 - s0)..], ld, w, &self.u_val[p..p + run]);
                for (&r, &ti) in rows.iter().zip(t.iter()) {
                    x[r] += ti;
                }
                p += run;
            }
            let d = x[j];
            x[j] = zero;
            let sn = self.snodes[self.sn_of[j]];
            let (s0, s1, w, ld) = (sn.s0, sn.s1, sn.width(), sn.ld());
            let rows = &self.sn_rows[sn.r0..sn.r1];
            let base = sn.base + ld * (j - s0);
            let mut big = 0.0f64;
            for v in &x[j + 1..s1] {
                big = big.max(v.mag());
            }
            for &r in rows {
                big = big.max(x[r].mag());
            }
            let dm = d.mag();
            if !(dm.is_finite() && dm > 0.0 && dm >= REPIVOT * big) {
                // Leave the work column zero for the next attempt.
                x.iter_mut().for_each(|v| *v = zero);
                return false;
            }
            let rd = E::from(1.0) / d;
            self.u_rdiag[j] = rd;
            let col = &mut self.panel[base..base + ld];
            for (l, xi) in col[j - s0 + 1..w].iter_mut().zip(&mut x[j + 1..s1]) {
                *l = *xi * rd;
                *xi = zero;
            }
            for (l, &r) in col[w..].iter_mut().zip(rows) {
                *l = x[r] * rd;
                x[r] = zero;
            }
        }
        true
    }

    /// faer's partial-pivoting LU of the current values: keeps its pivots and
    /// the patterns of its factors, finds the supernodes, then refactors.
    fn pivot(&mut self) -> bool {
        let n = self.m.pattern.n;
        let a = self.m.matrix();
        let cp = faer::perm::PermRef::new_checked(&self.col_perm, &self.col_perm_inv, n);
        self.pivotings += 1;
        // faer's factors and scratch live only for this call: the refactorisation
        // keeps its own (supernodal panels and U), and a second copy of the factors
        // would double the LU's memory for nothing.
        let mut faer_lu = splu::simplicial::SimplicialLu::new();
        let mut mem = MemBuffer::new(splu::simplicial::factorize_simplicial_numeric_lu_scratch::<
            usize,
            E,
        >(n, n));
        if splu::simplicial::factorize_simplicial_numeric_lu(
            &mut self.row_perm,
            &mut self.row_pinv,
            &mut faer_lu,
            a,
            cp,
            MemStack::new(&mut mem),
        )
        .is_err()
        {
            return false;
        }
        drop(mem);
        let l = faer_lu.l_factor_unsorted();
        let u = faer_lu.u_factor_unsorted();
        // U's pattern without its diagonal, rows ascending (reserved exactly: the
        // factors are the largest thing an implicit method keeps).
        let u_nnz: usize = (0..n).map(|j| u.row_idx_of_col_raw(j).len()).sum();
        self.u_idx.clear();
        self.u_idx.reserve_exact(u_nnz);
        self.u_ptr[0] = 0;
        for j in 0..n {
            let start = self.u_idx.len();
            self.u_idx
                .extend(u.row_idx_of_col_raw(j).iter().filter(|&&i| i != j));
            self.u_idx[start..].sort_unstable();
            self.u_ptr[j + 1] = self.u_idx.len();
        }
        self.u_idx.shrink_to_fit();
        self.u_val.clear();
        self.u_val.resize(self.u_idx.len(), E::from(0.0));
        self.u_val.shrink_to_fit();
        // L's columns below the diagonal, sorted, one after another (`lp`: where
        // each starts); column j + 1 joins j's supernode when column j's rows are
        // j + 1 followed by column j + 1's.
        let l_nnz: usize = (0..n).map(|j| l.row_idx_of_col_raw(j).len()).sum();
        let (mut lr, mut lp) = (Vec::with_capacity(l_nnz), Vec::with_capacity(n + 1));
        lp.push(0);
        for j in 0..n {
            let start = lr.len();
            lr.extend(l.row_idx_of_col_raw(j).iter().filter(|&&i| i != j));
            lr[start..].sort_unstable();
            lp.push(lr.len());
        }
        drop(faer_lu);
        let col = |j: usize| &lr[lp[j]..lp[j + 1]];
        self.snodes.clear();
        self.sn_rows.clear();
        let mut len = 0;
        let mut widest = 0;
        let mut s0 = 0;
        for j in 1..=n {
            let joins = j < n && col(j - 1).first() == Some(&j) && col(j - 1)[1..] == *col(j);
            if joins {
                continue;
            }
            // Columns s0..j form a supernode; its last column's rows are the shared ones.
            let shared = col(j - 1);
            let r0 = self.sn_rows.len();
            widest = widest.max(shared.len());
            self.sn_rows.extend_from_slice(shared);
            let sn = Snode {
                s0,
                s1: j,
                r0,
                r1: self.sn_rows.len(),
                base: len,
            };
            len += sn.ld() * sn.width();
            self.sn_of[s0..j]
                .iter_mut()
                .for_each(|v| *v = self.snodes.len());
            self.snodes.push(sn);
            s0 = j;
        }
        drop((lr, lp));
        self.sn_rows.shrink_to_fit();
        self.snodes.shrink_to_fit();
        self.panel.clear();
        self.panel.resize(len, E::from(0.0));
        self.panel.shrink_to_fit();
        self.buf.resize(widest, E::from(0.0));
        self.pivoted = true;
        self.refactor()
    }
}

/// y −= Σ_c panel[off + c·ld ..][..y.len()] · u[c]: the columns four at a time,
/// so that y is read and written once per four columns rather than once per column.
fn sub_product<E: Elem>(y: &mut [E], panel: &[E], ld: usize, off: usize, u: &[E]) {
    let nr = y.len();
    let col = |c: usize| &panel[off + c * ld..off + c * ld + nr];
    let mut c = 0;
    while c + 4 <= u.len() {
        let (u0, u1, u2, u3) = (u[c], u[c + 1], u[c + 2], u[c + 3]);
        let (a, b, d, e) = (col(c), col(c + 1), col(c + 2), col(c + 3));
        for ((((yi, &a), &b), &d), &e) in y.iter_mut().zip(a).zip(b).zip(d).zip(e) {
            *yi -= a * u0 + b * u1 + d * u2 + e * u3;
        }
        c += 4;
    }
    for (k, &uk) in u.iter().enumerate().skip(c) {
        for (yi, &a) in y.iter_mut().zip(col(k)) {
            *yi -= a * uk;
        }
    }
}

/// Forward substitution with the unit lower triangle of supernode `s0..s1` (its
/// panel `sp`, leading dimension `ld`) for the columns `k0..e`, updating x over
/// the supernode's rows up to `s1`: blocks of four columns, each solved by hand
/// and then applied to the rows below it with [`sub_product`].
fn triangular_run<E: Elem>(
    x: &mut [E], sp: &[E], ld: usize, s0: usize, s1: usize, k0: usize, e: usize,
) {
    let mut b = k0;
    while b < e {
        let bend = (b + 4).min(e);
        for c in b..bend {
            let u = x[c];
            let col = &sp[ld * (c - s0)..];
            for (r, xr) in x[c + 1..bend].iter_mut().enumerate() {
                *xr -= col[c + 1 + r - s0] * u;
            }
        }
        let (lo, hi) = x.split_at_mut(bend);
        sub_product(
            &mut hi[..s1 - bend],
            &sp[ld * (b - s0)..],
            ld,
            bend - s0,
            &lo[b..bend],
        );
        b = bend;
    }
}

impl<E: Elem> ShiftedSolver<E> for SparseLu<E> {
    fn factor(&mut self, shift: E, jac: &JacStore) -> bool {
        self.m.fill(shift, jac);
        self.factored = (self.pivoted && self.refactor()) || self.pivot();
        self.factored
    }

    fn solve(&mut self, b: &mut [E]) {
        if !self.factored {
            b.iter_mut().for_each(|v| *v = E::from(f64::NAN));
            return;
        }
        let zero = E::from(0.0);
        let y = &mut self.work;
        for (yk, &r) in y.iter_mut().zip(&self.row_perm) {
            *yk = b[r];
        }
        // L y = P b, a supernode at a time.
        for &sn in &self.snodes {
            let (s0, s1, w, ld) = (sn.s0, sn.s1, sn.width(), sn.ld());
            let rows = &self.sn_rows[sn.r0..sn.r1];
            let sp = &self.panel[sn.base..sn.base + ld * w];
            triangular_run(y, sp, ld, s0, s1, s0, s1);
            let t = &mut self.buf[..rows.len()];
            t.iter_mut().for_each(|v| *v = zero);
            sub_product(t, sp, ld, w, &y[s0..s1]);
            for (&r, &ti) in rows.iter().zip(t.iter()) {
                y[r] += ti;
            }
        }
        // U z = y, by columns from the last.
        // Column j's entries come in runs of consecutive rows, one per supernode
        // (as in `refactor`), so each run is a contiguous update.
        for j in (0..self.m.pattern.n).rev() {
            let yj = y[j] * self.u_rdiag[j];
            y[j] = yj;
            if yj.mag() != 0.0 {
                let (mut p, end) = (self.u_ptr[j], self.u_ptr[j + 1]);
                while p < end {
                    let k0 = self.u_idx[p];
                    let e = self.snodes[self.sn_of[k0]].s1.min(j);
                    let run = e - k0;
                    for (yk, &u) in y[k0..e].iter_mut().zip(&self.u_val[p..p + run]) {
                        *yk -= u * yj;
                    }
                    p += run;
                }
            }
        }
        for (yk, &c) in y.iter_mut().zip(&self.col_perm) {
            b[c] = *yk;
            *yk = zero;
        }
    }
}
