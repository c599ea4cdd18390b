//! Butcher tableaux as data, and the rooted-tree order conditions that check them.
//!
//! ```text
//!   c | A
//!  ---+----
//!     | bᵀ          (propagated solution)
//!     | b̃ᵀ = bᵀ−b̂ᵀ  (difference to the embedded solution, if any)
//! ```
//! The same numbers drive stepping and analysis (`ode::analysis` reads them), so
//! there is never a second copy to drift.

/// How a method's dense output (continuous extension) is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DenseKind {
    /// Cubic Hermite interpolation from y, f at both ends of the step (third order,
    /// free for every method because f at the new point is the next step's first stage).
    Hermite,
    /// Hairer's nested form `y0 + θ(F0 + (1−θ)(F1 + θ(F2 + (1−θ)(F3 + …))))` where
    /// F0 = Δy, F1 = h·f0 − Δy, F2 = 2Δy − h(f0 + f1), and `F(3+m) = h Σ_j rows[m][j]·K_j`
    /// over the extended stage list (DOPRI5's `contd5`, DOP853's `contd8`).
    Hairer {
        /// Coefficient rows for F3, F4, …, over extended stages.
        rows: &'static [&'static [f64]],
    },
    /// `y0 + h Σ_i b_i(θ) K_i` with `b_i(θ) = Σ_p r[i][p-1] θ^p` (Tsitouras, Verner).
    Polynomial {
        /// `r[i]` for extended stage i; an empty row means b_i ≡ 0.
        r: &'static [&'static [f64]],
    },
}

/// The Butcher array of a Runge–Kutta method, with its name and orders: what explicit
/// ([`ButcherTableau`]) and diagonally implicit tableaux have in common, and all that
/// the order conditions and the linear stability analysis read.
///
/// Row `i` of `A` holds `a_i0 .. a_i,i-1` for an explicit method and `a_i0 .. a_ii`
/// (the diagonal included) for a diagonally implicit one; entries beyond a row are zero.
#[derive(Debug, Clone, Copy)]
pub struct RungeKutta {
    /// Registry name, e.g. `"dopri5"`.
    pub name: &'static str,
    /// Order of the propagated solution.
    pub order: u32,
    /// Order of the embedded solution, if the method is an embedded pair.
    pub embedded_order: Option<u32>,
    /// Nodes `c`.
    pub c: &'static [f64],
    /// Lower-triangular `A`, row by row (see above).
    pub a: &'static [&'static [f64]],
    /// Weights `b`.
    pub b: &'static [f64],
    /// `b − b̂` for the error estimate (length = stages).
    pub btilde: Option<&'static [f64]>,
    /// Where the coefficients come from.
    pub source: &'static str,
}

impl RungeKutta {
    /// The defaults a literal completes itself from (`..RungeKutta::BASE`): no embedded
    /// pair. The coefficients, name, order and source are left empty and must be given.
    pub const BASE: RungeKutta = RungeKutta {
        name: "",
        order: 0,
        embedded_order: None,
        c: &[],
        a: &[],
        b: &[],
        btilde: None,
        source: "",
    };

    /// Number of stages of one step.
    pub fn stages(&self) -> usize {
        self.b.len()
    }

    /// Whether the method carries an error estimate (and so can adapt its step).
    pub fn is_embedded(&self) -> bool {
        self.btilde.is_some()
    }

    /// The embedded weights `b̂ = b − b̃`, if any.
    pub fn bhat(&self) -> Option<Vec<f64>> {
        self.btilde
            .map(|bt| self.b.iter().zip(bt).map(|(b, e)| b - e).collect())
    }

    /// Dense matrix `A` (s × s), for analysis.
    pub fn a_matrix(&self) -> Vec<Vec<f64>> {
        let s = self.stages();
        (0..s)
            .map(|i| {
                (0..s)
                    .map(|j| self.a[i].get(j).copied().unwrap_or(0.0))
                    .collect()
            })
            .collect()
    }
}

#[cfg(test)]
impl RungeKutta {
    /// Asserts what every tableau must satisfy: `c = A·1` (to `tol`), the claimed order
    /// p and no more (the conditions of order p + 1 fail by more than 1e-6), the claimed
    /// embedded order and no more, and Σ(b − b̂) = 0 (to `tol`/10), the order conditions holding to
    /// `tol`. Published coefficients with few digits need a looser `tol`.
    pub(crate) fn assert_orders(&self, tol: f64) {
        let a = self.a_matrix();
        assert_eq!(self.a.len(), self.stages(), "{}: rows of A", self.name);
        assert_eq!(self.c.len(), self.stages(), "{}: nodes", self.name);
        for (i, row) in a.iter().enumerate() {
            let sum: f64 = row.iter().sum();
            assert!(
                (sum - self.c[i]).abs() < tol,
                "{} stage {i}: Σa = {sum} ≠ c",
                self.name
            );
        }
        let p = self.order as usize;
        assert_eq!(
            achieved_order(&a, self.b, p + 1, tol),
            p,
            "{}: order",
            self.name
        );
        assert!(
            order_defect(&a, self.b, p + 1) > 1e-6,
            "{} beats its order",
            self.name
        );
        if let (Some(q), Some(bt), Some(bhat)) = (self.embedded_order, self.btilde, self.bhat()) {
            let q = q as usize;
            assert_eq!(
                achieved_order(&a, &bhat, q + 1, tol),
                q,
                "{}: embedded order",
                self.name
            );
            let sum: f64 = bt.iter().sum();
            assert!(sum.abs() < tol / 10.0, "{}: Σ(b − b̂) = {sum:e}", self.name);
        }
    }
}

/// An explicit Runge–Kutta method as data.
///
/// Stage `i` is `K_i = f(t + c_i h, y + h Σ_{j<i} a_ij K_j)`. The *extended* stage list
/// used by dense output is `K_0..K_{s-1}`, then (for non-FSAL methods) `f(t+h, y_new)`,
/// then `extra` stages, whose rows index that extended list.
#[derive(Debug, Clone, Copy)]
pub struct ButcherTableau {
    /// The Butcher array (`A` strictly lower triangular), name and orders.
    pub rk: RungeKutta,
    /// A second, lower-order error estimator combined DOP853's way
    /// (`err = e5² / sqrt(e5² + 0.01·e3²)`).
    pub btilde_low: Option<&'static [f64]>,
    /// First same as last: the last stage is evaluated at (t+h, y_new).
    pub fsal: bool,
    /// Extra stages for dense output (rows over the extended stage list).
    pub extra: &'static [(f64, &'static [f64])],
    /// The continuous extension.
    pub dense: DenseKind,
    /// Order of the continuous extension.
    pub dense_order: u32,
    /// β of the PI step-size controller by default (when `Options::controller` is
    /// `None`): the value of the method's reference code, 0.04 for DOPRI5 (and the
    /// pairs without a code of their own), 0 for DOP853 (Hairer's dop853.f), and
    /// DOPRI5's 0.2/k scaled to vern9's k = 9.
    pub pi_beta: f64,
    /// `exact − f64` remainders of `c`, `A`, `b`, `b̃`, where the exact values are known;
    /// added for scalar types more precise than f64 (double-double), so that they run
    /// the exact method rather than its f64 rounding.
    pub lo: Option<&'static Refinement>,
}

/// Low-order parts of a tableau's coefficients (see [`ButcherTableau::lo`]).
#[derive(Debug, Clone, Copy)]
pub struct Refinement {
    /// Remainders of `c`.
    pub c: &'static [f64],
    /// Remainders of `A`, row by row like [`RungeKutta::a`].
    pub a: &'static [&'static [f64]],
    /// Remainders of `b`.
    pub b: &'static [f64],
    /// Remainders of `b − b̂`.
    pub btilde: &'static [f64],
}

impl ButcherTableau {
    /// The defaults a tableau literal completes itself from (`..ButcherTableau::BASE`):
    /// no lower-order estimator, no FSAL, Hermite dense output, β = 0.04, no refinement.
    /// The Butcher array must be given.
    pub const BASE: ButcherTableau = ButcherTableau {
        rk: RungeKutta::BASE,
        btilde_low: None,
        fsal: false,
        extra: &[],
        dense: DenseKind::Hermite,
        dense_order: 0,
        pi_beta: 0.04,
        lo: None,
    };
}

/// A rooted tree, as the multiset of its root's subtrees (kept sorted, so equal trees
/// compare equal).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Tree(pub Vec<Tree>);

impl Tree {
    /// Number of vertices |t|.
    pub fn order(&self) -> usize {
        1 + self.0.iter().map(Tree::order).sum::<usize>()
    }
    /// The density γ(t) = |t| · Π γ(children).
    pub fn gamma(&self) -> f64 {
        self.order() as f64 * self.0.iter().map(Tree::gamma).product::<f64>()
    }
}

/// All rooted trees with exactly `n` vertices (1, 1, 2, 4, 9, 20, 48, 115, 286, …).
pub fn trees_of_order(n: usize) -> Vec<Tree> {
    let mut memo: Vec<Vec<Tree>> = vec![Vec::new(), vec![Tree(Vec::new())]];
    for m in 2..=n.max(1) {
        // A tree of order m: a root plus a multiset of subtrees whose orders sum to m-1.
        let mut out = Vec::new();
        forests(m - 1, usize::MAX, None, &memo, &mut Vec::new(), &mut out);
        out.sort();
        out.dedup();
        memo.push(out);
    }
    if n == 0 {
        Vec::new()
    } else {
        memo[n].clone()
    }
}

/// Enumerates non-increasing sequences of subtrees (by (order, tree)) summing to `left`.
fn forests(
    left: usize, max_order: usize, max_tree: Option<&Tree>, memo: &[Vec<Tree>],
    cur: &mut Vec<Tree>, out: &mut Vec<Tree>,
) {
    if left == 0 {
        let mut kids = cur.clone();
        kids.sort();
        out.push(Tree(kids));
        return;
    }
    for k in (1..=left.min(max_order)).rev() {
        for t in &memo[k] {
            if k == max_order {
                if let Some(mt) = max_tree {
                    if t > mt {
                        continue;
                    }
                }
            }
            cur.push(t.clone());
            let last = cur.last().cloned();
            forests(left - k, k, last.as_ref(), memo, cur, out);
            cur.pop();
        }
    }
}

/// Stage vector Φ_i(t) for every stage i.
pub(crate) fn stage_weights(t: &Tree, a: &[Vec<f64>]) -> Vec<f64> {
    let s = a.len();
    let mut phi = vec![1.0; s];
    for child in &t.0 {
        let g = stage_weights(child, a);
        for i in 0..s {
            phi[i] *= (0..s).map(|j| a[i][j] * g[j]).sum::<f64>();
        }
    }
    phi
}

/// The largest order-condition defect `|bᵀΦ(t) − 1/γ(t)|` over all trees of order `n`
/// for weights `b` (which may be `b`, `b̂`, or θ-dependent dense weights).
pub fn order_defect(a: &[Vec<f64>], b: &[f64], n: usize) -> f64 {
    trees_of_order(n)
        .iter()
        .map(|t| {
            let phi = stage_weights(t, a);
            let w: f64 = b.iter().zip(&phi).map(|(b, p)| b * p).sum();
            (w - 1.0 / t.gamma()).abs()
        })
        .fold(0.0, f64::max)
}

/// The order that weights `b` achieve with matrix `a`: the largest p such that all
/// conditions through order p hold to `tol` (checked up to `max` ).
pub fn achieved_order(a: &[Vec<f64>], b: &[f64], max: usize, tol: f64) -> usize {
    (1..=max)
        .take_while(|&n| order_defect(a, b, n) <= tol)
        .last()
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tree_counts_match_oeis_a000081() {
        let counts: Vec<usize> = (1..=9).map(|n| trees_of_order(n).len()).collect();
        assert_eq!(counts, vec![1, 1, 2, 4, 9, 20, 48, 115, 286]);
    }

    #[test]
    fn densities_of_small_trees() {
        // Order 3: the bushy tree [•,•] has γ = 3, the tall tree [[•]] has γ = 6.
        let mut g: Vec<f64> = trees_of_order(3).iter().map(Tree::gamma).collect();
        g.sort_by(f64::total_cmp);
        assert_eq!(g, vec![3.0, 6.0]);
    }
}
