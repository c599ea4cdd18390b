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

use crate::SolveError;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::sparse::linalg::amd;
use faer::sparse::linalg::lu as splu;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{c64, MatMut, MatRef, Par};

/// The sparsity pattern of a Jacobian, compressed by column (CSC): the rows of column
/// `j` are `row_idx[col_ptr[j]..col_ptr[j+1]]`, strictly increasing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sparsity {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl Sparsity {
    /// A pattern from its (row, column) entries; duplicates are merged.
    ///
    /// ```
    /// let p = ode::Sparsity::from_entries(3, &[(0, 0), (1, 0), (2, 2), (1, 0)]).unwrap();
    /// assert_eq!(p.nnz(), 3);
    /// assert!(ode::Sparsity::from_entries(2, &[(0, 5)]).is_err());
    /// ```
    pub fn from_entries(n: usize, entries: &[(usize, usize)]) -> Result<Self, SolveError> {
        if n == 0 {
            return Err(SolveError::EmptyState);
        }
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n];
        for &(r, c) in entries {
            if r >= n || c >= n {
                return Err(SolveError::BadSparsity {
                    reason: format!("entry ({r}, {c}) lies outside the {n}×{n} matrix"),
                });
            }
            cols[c].push(r);
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for mut c in cols {
            c.sort_unstable();
            c.dedup();
            row_idx.extend_from_slice(&c);
            col_ptr.push(row_idx.len());
        }
        Ok(Self {
            n,
            col_ptr,
            row_idx,
        })
    }

    /// The dense pattern (every entry).
    pub fn dense(n: usize) -> Self {
        Self {
            n,
            col_ptr: (0..=n).map(|j| j * n).collect(),
            row_idx: (0..n * n).map(|k| k % n).collect(),
        }
    }

    /// Matrix dimension.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }
    /// Column pointers (length n + 1).
    pub fn col_ptr(&self) -> &[usize] {
        &self.col_ptr
    }
    /// Row indices, column by column.
    pub fn row_idx(&self) -> &[usize] {
        &self.row_idx
    }

    /// The same pattern with the diagonal added (the iteration matrix c·I − J needs it).
    pub fn with_diagonal(&self) -> Self {
        let mut e = Vec::with_capacity(self.nnz() + self.n);
        for j in 0..self.n {
            for &r in &self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]] {
                e.push((r, j));
            }
            e.push((j, j));
        }
        Self::from_entries(self.n, &e).expect("entries come from a valid pattern")
    }

    /// Greedy column colouring: columns of one colour share no row, so one perturbed
    /// evaluation of f per colour gives all their Jacobian columns (Curtis, Powell &
    /// Reid 1974). Returns the colour of each column and the number of colours.
    pub fn colouring(&self) -> (Vec<usize>, usize) {
        let n = self.n;
        // Row-wise view: the columns that touch each row.
        let mut row_cols: Vec<Vec<usize>> = vec![Vec::new(); n];
        for j in 0..n {
            for &r in &self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]] {
                row_cols[r].push(j);
            }
        }
        let mut colour = vec![usize::MAX; n];
        let mut mark: Vec<usize> = Vec::new();
        let mut ncol = 0;
        for j in 0..n {
            for &r in &self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]] {
                for &k in &row_cols[r] {
                    if colour[k] != usize::MAX {
                        if mark.len() <= colour[k] {
                            mark.resize(colour[k] + 1, usize::MAX);
                        }
                        mark[colour[k]] = j;
                    }
                }
            }
            let c = (0..)
                .find(|&c| mark.get(c).is_none_or(|&m| m != j))
                .unwrap_or(0);
            colour[j] = c;
            ncol = ncol.max(c + 1);
        }
        (colour, ncol)
    }

    /// Position of entry (row, col) in the value array, if stored.
    pub fn position(&self, row: usize, col: usize) -> Option<usize> {
        let (a, b) = (self.col_ptr[col], self.col_ptr[col + 1]);
        self.row_idx[a..b].binary_search(&row).ok().map(|k| a + k)
    }
}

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

/// Factors c·I − J and solves with it.
pub(crate) trait ShiftedSolver<E: Elem> {
    /// Factors `shift·I − J`; false if the matrix is singular (a zero or non-finite
    /// pivot).
    fn factor(&mut self, shift: E, jac: &JacStore) -> bool;
    /// Overwrites `b` with M⁻¹ b.
    fn solve(&mut self, b: &mut [E]);
}

/// Writes `shift·I − J` column-major into `m` (n × n), from either storage.
fn shifted_dense<E: Elem>(m: &mut [E], n: usize, shift: E, jac: &JacStore) {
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
    for i in 0..n {
        m[i * n + i] += shift;
    }
}

/// Dense partial-pivoting LU (faer), all workspace allocated once.
pub(crate) struct DenseLu<E: Elem> {
    n: usize,
    m: Vec<E>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    mem: MemBuffer,
}

impl<E: Elem> DenseLu<E> {
    pub(crate) fn new(n: usize) -> Self {
        let req = StackReq::any_of(&[
            factor::lu_in_place_scratch::<usize, E>(n, n, Par::Seq, Default::default()),
            solve::solve_in_place_scratch::<usize, E>(n, 1, Par::Seq),
        ]);
        Self {
            n,
            m: vec![E::from(0.0); n * n],
            perm: vec![0; n],
            perm_inv: vec![0; n],
            mem: MemBuffer::new(req),
        }
    }
}

impl<E: Elem> ShiftedSolver<E> for DenseLu<E> {
    fn factor(&mut self, shift: E, jac: &JacStore) -> bool {
        let n = self.n;
        shifted_dense(&mut self.m, n, shift, jac);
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

/// M = shift·I − J over the Jacobian's pattern plus the diagonal, for both sparse LUs.
struct ShiftedPattern<E: Elem> {
    pattern: Sparsity,
    /// Where each Jacobian entry sits in M's values.
    jac_pos: Vec<usize>,
    diag_pos: Vec<usize>,
    vals: Vec<E>,
}

impl<E: Elem> ShiftedPattern<E> {
    fn new(jac_pattern: &Sparsity) -> Self {
        let pattern = jac_pattern.with_diagonal();
        let n = pattern.n;
        let jac_pos = (0..n)
            .flat_map(|j| {
                let p = &pattern;
                jac_pattern.row_idx[jac_pattern.col_ptr[j]..jac_pattern.col_ptr[j + 1]]
                    .iter()
                    .map(move |&r| p.position(r, j).expect("pattern contains the Jacobian's"))
            })
            .collect();
        let diag_pos = (0..n)
            .map(|j| pattern.position(j, j).expect("diagonal was added"))
            .collect();
        let vals = vec![E::from(0.0); pattern.nnz()];
        Self {
            pattern,
            jac_pos,
            diag_pos,
            vals,
        }
    }

    /// Writes shift·I − J into the values, from either storage of J.
    fn fill(&mut self, shift: E, jac: &JacStore) {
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
        for &d in &self.diag_pos {
            self.vals[d] += shift;
        }
    }

    fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        let n = self.pattern.n;
        SymbolicSparseColMatRef::new_checked(
            n,
            n,
            &self.pattern.col_ptr,
            None,
            &self.pattern.row_idx,
        )
    }

    fn matrix(&self) -> SparseColMatRef<'_, usize, E> {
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
    snodes: Vec<Snode>,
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
    faer_lu: splu::simplicial::SimplicialLu<usize, E>,
    mem: MemBuffer,
    /// Whether pivots and patterns exist to refactor with.
    pivoted: bool,
    /// How many times faer chose pivots (the first factorisation and every
    /// failed pivot test).
    pivotings: usize,
    factored: bool,
}

/// Supernode: columns `s0..s1`, the rows below them that they share
/// (`sn_rows[r0..r1]`), and its panel at `panel[base..]`: (width + shared rows) ×
/// width, column-major, column k's multipliers below its diagonal position.
#[derive(Clone, Copy)]
struct Snode {
    s0: usize,
    s1: usize,
    r0: usize,
    r1: usize,
    base: usize,
}

impl Snode {
    fn width(self) -> usize {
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
    pub(crate) fn new(jac_pattern: &Sparsity) -> Result<Self, SolveError> {
        let m = ShiftedPattern::new(jac_pattern);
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
        Ok(Self {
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
            faer_lu: splu::simplicial::SimplicialLu::new(),
            mem: MemBuffer::new(splu::simplicial::factorize_simplicial_numeric_lu_scratch::<
                usize,
                E,
            >(n, n)),
            pivoted: false,
            pivotings: 0,
            factored: false,
        })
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
        if splu::simplicial::factorize_simplicial_numeric_lu(
            &mut self.row_perm,
            &mut self.row_pinv,
            &mut self.faer_lu,
            a,
            cp,
            MemStack::new(&mut self.mem),
        )
        .is_err()
        {
            return false;
        }
        let l = self.faer_lu.l_factor_unsorted();
        let u = self.faer_lu.u_factor_unsorted();
        // U's pattern without its diagonal, rows ascending.
        self.u_idx.clear();
        self.u_ptr[0] = 0;
        for j in 0..n {
            let start = self.u_idx.len();
            self.u_idx
                .extend(u.row_idx_of_col_raw(j).iter().filter(|&&i| i != j));
            self.u_idx[start..].sort_unstable();
            self.u_ptr[j + 1] = self.u_idx.len();
        }
        self.u_val.clear();
        self.u_val.resize(self.u_idx.len(), E::from(0.0));
        // L's columns below the diagonal, sorted; column j + 1 joins j's
        // supernode when column j's rows are j + 1 followed by column j + 1's.
        let mut lrows: Vec<Vec<usize>> = (0..n)
            .map(|j| {
                let mut v: Vec<usize> = l
                    .row_idx_of_col_raw(j)
                    .iter()
                    .copied()
                    .filter(|&i| i != j)
                    .collect();
                v.sort_unstable();
                v
            })
            .collect();
        self.snodes.clear();
        self.sn_rows.clear();
        let mut len = 0;
        let mut widest = 0;
        let mut s0 = 0;
        for j in 1..=n {
            let joins =
                j < n && lrows[j - 1].first() == Some(&j) && lrows[j - 1][1..] == lrows[j][..];
            if joins {
                continue;
            }
            // Columns s0..j form a supernode; its last column's rows are the shared ones.
            let shared = std::mem::take(&mut lrows[j - 1]);
            let r0 = self.sn_rows.len();
            widest = widest.max(shared.len());
            self.sn_rows.extend(shared);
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
        self.panel.clear();
        self.panel.resize(len, E::from(0.0));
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
    x: &mut [E],
    sp: &[E],
    ld: usize,
    s0: usize,
    s1: usize,
    k0: usize,
    e: usize,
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
    pub(crate) fn new(jac_pattern: &Sparsity) -> Result<Self, SolveError> {
        let m = ShiftedPattern::new(jac_pattern);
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
}

/// Largest dimension factored by [`SmallLu`] rather than faer.
pub(crate) const SMALL: usize = 16;

impl<E: Elem> SmallLu<E> {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n,
            m: vec![E::from(0.0); n * n],
            piv: vec![0; n],
            perm: (0..n).collect(),
            rdiag: vec![E::from(0.0); n],
        }
    }
}

impl<E: Elem> ShiftedSolver<E> for SmallLu<E> {
    fn factor(&mut self, shift: E, jac: &JacStore) -> bool {
        let n = self.n;
        shifted_dense(&mut self.m, n, shift, jac);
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
        // The sizes of the common small problems get their own copy of the loops, with
        // the size known: fully unrolled, no bounds checks (HIRES n = 8, OREGO and
        // ROBER 3, VDPOL 2).
        match self.n {
            2 => self.solve_fixed::<2>(b),
            3 => self.solve_fixed::<3>(b),
            4 => self.solve_fixed::<4>(b),
            5 => self.solve_fixed::<5>(b),
            6 => self.solve_fixed::<6>(b),
            7 => self.solve_fixed::<7>(b),
            8 => self.solve_fixed::<8>(b),
            _ => self.solve_any(b),
        }
    }
}

impl<E: Elem> SmallLu<E> {
    /// The same operations in the same order as [`SmallLu::solve_any`], on a local
    /// array: working in `b` itself, every update went through memory (a store and a
    /// reload per entry and column), which made the solve latency-bound.
    fn solve_fixed<const N: usize>(&self, b: &mut [E]) {
        let b = &mut b[..N];
        let m = &self.m[..N * N];
        let perm = &self.perm[..N];
        let rdiag = &self.rdiag[..N];
        let mut x = [E::from(0.0); N];
        for i in 0..N {
            x[i] = b[perm[i]];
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
        b.copy_from_slice(&x);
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

impl<E: Elem> Lu<E> {
    pub(crate) fn for_jacobian(jac: &JacStore) -> Result<Self, SolveError> {
        Ok(match jac {
            JacStore::Dense { n, .. } if *n <= SMALL => Lu::Small(SmallLu::new(*n)),
            JacStore::Dense { n, .. } => Lu::Dense(DenseLu::new(*n)),
            JacStore::Sparse { pattern, .. } if pattern.n() <= REFACTOR_MAX => {
                Lu::Sparse(Box::new(SparseLu::new(pattern)?))
            }
            JacStore::Sparse { pattern, .. } => {
                Lu::Supernodal(Box::new(SupernodalLu::new(pattern)?))
            }
        })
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
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn dense_and_sparse_solve_the_shifted_system() {
        let b = [1.0, -2.0, 0.5];
        let mut d = DenseLu::<f64>::new(3);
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
        let mut s = SparseLu::<f64>::new(&pat).unwrap();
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
        let mut s = SparseLu::<f64>::new(pattern).unwrap();
        let mut sn = SupernodalLu::<f64>::new(pattern).unwrap();
        let mut d = DenseLu::<f64>::new(n);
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
        let mut s = SparseLu::<c64>::new(pattern).unwrap();
        let mut d = DenseLu::<c64>::new(n);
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
            for i in 0..n {
                assert!(
                    (x[i] - z[i]).norm() < 1e-10 * (1.0 + z[i].norm()),
                    "{shift}, {i}"
                );
            }
        }

        // M with a zero column is singular, whichever path factors it.
        let JacStore::Sparse { pattern, mut vals } = js else {
            unreachable!()
        };
        let mut s = SparseLu::<f64>::new(&pattern).unwrap();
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
        assert!(!SmallLu::<f64>::new(2).factor(0.0, &zero));
    }

    fn small_lu_agrees_with_faer_at(n: usize) {
        let a: Vec<f64> = (0..n * n)
            .map(|k| ((k * 37 % 11) as f64 - 5.0) * if k % 3 == 0 { 10.0 } else { 1.0 })
            .collect();
        let jac = JacStore::Dense { n, a };
        let b: Vec<f64> = (0..n).map(|i| i as f64 - 2.5).collect();
        let (mut s, mut d) = (SmallLu::<f64>::new(n), DenseLu::<f64>::new(n));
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
        let (mut s, mut d) = (SmallLu::<c64>::new(n), DenseLu::<c64>::new(n));
        let sh = c64::new(1.0, -2.0);
        assert!(s.factor(sh, &jac) && d.factor(sh, &jac));
        let (mut x, mut y): (Vec<c64>, Vec<c64>) = (
            b.iter().map(|&v| c64::new(v, 1.0)).collect(),
            b.iter().map(|&v| c64::new(v, 1.0)).collect(),
        );
        s.solve(&mut x);
        d.solve(&mut y);
        for i in 0..n {
            assert!(
                (x[i] - y[i]).norm() < 1e-12 * (1.0 + y[i].norm()),
                "n {n}, {i}"
            );
        }
    }

    #[test]
    fn complex_shift_and_singular_detection() {
        let mut d = DenseLu::<c64>::new(3);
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
        assert!(!DenseLu::<f64>::new(2).factor(0.0, &zero));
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
