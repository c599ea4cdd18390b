//! The sparsity pattern of a Jacobian and its greedy column colouring.

use crate::SolveError;
use std::sync::Arc;

/// The sparsity pattern of a Jacobian, compressed by column (CSC): the rows of column
/// `j` are `row_idx[col_ptr[j]..col_ptr[j+1]]`, strictly increasing. Clones share the
/// indices (a system, its Jacobian's store and its solvers hold one pattern).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sparsity {
    pub(super) n: usize,
    pub(super) col_ptr: Arc<[usize]>,
    pub(super) row_idx: Arc<[usize]>,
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
        // Counted, placed by column, then sorted and deduplicated in place: one
        // allocation of exactly the entries (a pattern lives as long as its solver).
        let mut col_ptr = vec![0usize; n + 1];
        for &(r, c) in entries {
            if r >= n || c >= n {
                return Err(SolveError::BadSparsity {
                    reason: format!("entry ({r}, {c}) lies outside the {n}×{n} matrix"),
                });
            }
            col_ptr[c + 1] += 1;
        }
        for j in 0..n {
            col_ptr[j + 1] += col_ptr[j];
        }
        let mut next = col_ptr.clone();
        let mut row_idx = vec![0usize; entries.len()];
        for &(r, c) in entries {
            row_idx[next[c]] = r;
            next[c] += 1;
        }
        let mut len = 0;
        for j in 0..n {
            let (a, b) = (col_ptr[j], col_ptr[j + 1]);
            row_idx[a..b].sort_unstable();
            col_ptr[j] = len;
            for k in a..b {
                if k == a || row_idx[k] != row_idx[k - 1] {
                    row_idx[len] = row_idx[k];
                    len += 1;
                }
            }
        }
        col_ptr[n] = len;
        row_idx.truncate(len);
        Ok(Self {
            n,
            col_ptr: col_ptr.into(),
            row_idx: row_idx.into(),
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

    /// The number of unknowns in the largest block the pattern falls apart into: the
    /// largest connected component of the graph with an edge for every entry (i, j).
    /// An LU factorisation never fills outside these blocks.
    ///
    /// ```
    /// // {0, 1} joined both ways, {2} alone, {3, 4} joined one way.
    /// let p = ode::Sparsity::from_entries(5, &[(0, 1), (1, 0), (2, 2), (3, 4)]).unwrap();
    /// assert_eq!(p.largest_block(), 2);
    /// let chain = ode::Sparsity::from_entries(4, &[(0, 1), (1, 2), (2, 3)]).unwrap();
    /// assert_eq!(chain.largest_block(), 4);
    /// ```
    pub fn largest_block(&self) -> usize {
        // Union-find with path halving, union by size.
        let mut parent: Vec<usize> = (0..self.n).collect();
        let mut size = vec![1usize; self.n];
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        for j in 0..self.n {
            for &r in &self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]] {
                let (a, b) = (root(&mut parent, r), root(&mut parent, j));
                if a != b {
                    let (big, small) = if size[a] >= size[b] { (a, b) } else { (b, a) };
                    parent[small] = big;
                    size[big] += size[small];
                }
            }
        }
        (0..self.n)
            .filter(|&i| parent[i] == i)
            .map(|i| size[i])
            .max()
            .unwrap_or(0)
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
