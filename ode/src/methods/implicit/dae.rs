//! What the implicit methods need of a mass matrix beyond M·v in their stage
//! equations: a consistent start for a differential-algebraic system, and x'(t0).
//!
//! With Qᵀ the algebraic equations (M's left null space) and N the algebraic
//! directions (its right null space), a start is consistent when Qᵀf(t0, x0) = 0. For
//! an index-1 system G = Qᵀ J N is nonsingular, and one Newton step x0 + N·α with
//! G·α = −Qᵀf tells how far x0 is off in its algebraic components: that is what the
//! check compares with the tolerances and, if asked, what the correction iterates.

use super::Base;
use crate::linalg::{JacStore, Lu, Sparsity};
use crate::problem::{Mass, Split};
use crate::{Real, SolveError, State, System};

/// Newton iterations of the consistent initialisation.
const INIT_ITERS: usize = 10;

/// Solves A·x = b once (A n×n column-major, or sparse), by the LUs of the iteration
/// matrix: they factor shift·I − J, so J = −A and shift 0. False if A is singular.
fn solve_once(a: JacStore, b: &mut [f64]) -> bool {
    let Ok(mut lu) = Lu::<f64>::for_jacobian(&a, None) else {
        return false;
    };
    if !lu.factor(0.0, &a) {
        return false;
    }
    lu.solve(b);
    b.iter().all(|v| v.is_finite())
}

/// −A as the store [`solve_once`] factors, dense up to 1000 unknowns.
fn negated(n: usize, entries: impl Iterator<Item = (usize, usize, f64)>) -> JacStore {
    let e: Vec<(usize, usize, f64)> = entries.collect();
    if n <= 1000 {
        let mut a = vec![0.0; n * n];
        for &(r, c, v) in &e {
            a[c * n + r] -= v;
        }
        JacStore::Dense { n, a }
    } else {
        let rc: Vec<(usize, usize)> = e.iter().map(|&(r, c, _)| (r, c)).collect();
        let pattern = Sparsity::from_entries(n, &rc).expect("entries inside the matrix");
        let mut vals = vec![0.0; pattern.nnz()];
        for &(r, c, v) in &e {
            vals[pattern.position(r, c).expect("entry in its pattern")] -= v;
        }
        JacStore::Sparse { pattern, vals }
    }
}

/// The algebraic equations' residuals Qᵀf.
fn residuals(split: &Split, f: &[f64]) -> Vec<f64> {
    match split {
        Split::Regular => Vec::new(),
        Split::Units { rows, .. } => rows.iter().map(|&r| f[r]).collect(),
        Split::Dense { left, .. } => left
            .iter()
            .map(|q| q.iter().zip(f).map(|(a, b)| a * b).sum())
            .collect(),
    }
}

/// The algebraic directions N as dense n-vectors.
fn directions(split: &Split, n: usize) -> Vec<Vec<f64>> {
    match split {
        Split::Regular => Vec::new(),
        Split::Units { cols, .. } => cols
            .iter()
            .map(|&c| {
                let mut v = vec![0.0; n];
                v[c] = 1.0;
                v
            })
            .collect(),
        Split::Dense { right, .. } => right.clone(),
    }
}

/// x'(t0) from M·x' = f: exactly where M is nonsingular; for a singular M the solution
/// of (M + Q·Nᵀ)·x' = f, which satisfies M·x' = f (f lies in M's range at a
/// consistent start) with no part along the algebraic directions.
pub(crate) fn derivative<T: Real>(m: &Mass, f: &[T], out: &mut [T]) -> Result<(), SolveError> {
    let n = m.n();
    let mut extra = Vec::new();
    match m.split() {
        Split::Regular => {}
        Split::Units { rows, cols } => {
            extra.extend(rows.iter().zip(cols).map(|(&r, &c)| (r, c, 1.0)));
        }
        Split::Dense { left, right } => {
            for (q, v) in left.iter().zip(right) {
                for (i, &qi) in q.iter().enumerate().filter(|p| *p.1 != 0.0f64) {
                    for (j, &vj) in v.iter().enumerate().filter(|p| *p.1 != 0.0f64) {
                        extra.push((i, j, qi * vj));
                    }
                }
            }
        }
    }
    let a = negated(n, m.entries().chain(extra));
    let mut b: Vec<f64> = f.iter().map(|v| v.as_f64()).collect();
    if !solve_once(a, &mut b) {
        return Err(SolveError::BadMass {
            reason: "M·x' = f cannot be solved for x' at the start (M is singular in a way \
                     its null spaces do not account for)"
                .into(),
        });
    }
    for (o, v) in out.iter_mut().zip(&b) {
        *o = T::lit(*v);
    }
    Ok(())
}

impl<T: Real, S: State<T>> Base<T, S> {
    /// Checks that the start satisfies the algebraic equations of a singular mass
    /// matrix to within the tolerances, or, with `fix`, corrects its algebraic
    /// components by Newton's method.
    pub(crate) fn consistent_start<F: System<T, S>>(
        &mut self, sys: &mut F, m: &Mass, fix: bool,
    ) -> Result<(), SolveError> {
        let split = m.split();
        let n = self.n;
        let dirs = directions(split, n);
        let k = dirs.len();
        let t = self.clock.t;
        let mut jn = vec![0.0; n];
        for iter in 0..=INIT_ITERS {
            if !self.eval_jac_current(sys) {
                let (row, col) = self.jac.first_non_finite().unwrap_or((0, 0));
                return Err(SolveError::NonFiniteJacobian {
                    t: t.as_f64(),
                    row,
                    col,
                });
            }
            let f: Vec<f64> = self.fy.as_slice().iter().map(|v| v.as_f64()).collect();
            let g = residuals(split, &f);
            // G = Qᵀ J N, column by column.
            let mut gm = Vec::with_capacity(k * k);
            for d in &dirs {
                self.jac.mul(d, &mut jn);
                gm.extend(residuals(split, &jn));
            }
            let mut alpha: Vec<f64> = g.iter().map(|v| -v).collect();
            let entries = (0..k)
                .flat_map(|c| (0..k).map(move |r| (r, c)))
                .map(|(r, c)| (r, c, gm[c * k + r]));
            if !solve_once(negated(k, entries), &mut alpha) {
                return Err(SolveError::InconsistentInitial {
                    t: t.as_f64(),
                    reason: "the algebraic equations do not determine the algebraic \
                             components (their Jacobian along them is singular: the system \
                             is not of index 1)"
                        .into(),
                    component: None,
                });
            }
            let y = self.y.as_slice();
            let mut delta = vec![T::zero(); n];
            for (d, &a) in dirs.iter().zip(&alpha) {
                for (x, &v) in delta.iter_mut().zip(d) {
                    *x = *x + T::lit(a * v);
                }
            }
            // The largest change against its error scale.
            let (worst, size) = delta
                .iter()
                .enumerate()
                .map(|(i, &d)| (i, (d / (self.atol[i] + self.rtol * y[i].abs())).abs()))
                .fold((0, T::zero()), |a, b| if b.1 > a.1 { b } else { a });
            let done = if iter == 0 { T::one() } else { T::lit(1e-3) };
            if size <= done {
                return Ok(());
            }
            if !fix {
                let eq = g.iter().enumerate().fold((0, 0.0f64), |a, (i, &v)| {
                    if v.abs() > a.1.abs() {
                        (i, v)
                    } else {
                        a
                    }
                });
                let which = match split {
                    Split::Units { rows, .. } => format!(
                        "algebraic equation {} (row {} of f, a zero row of M)",
                        eq.0, rows[eq.0]
                    ),
                    _ => format!("algebraic equation {} (a left null vector of M)", eq.0),
                };
                return Err(SolveError::InconsistentInitial {
                    t: t.as_f64(),
                    reason: format!(
                        "{which} has residual {:.3e}; component {worst} is off by about {:.3e} \
                         (its error scale is {:.3e}): give consistent initial values, or ask \
                         for them to be computed (consistent initialisation)",
                        eq.1,
                        delta[worst].as_f64(),
                        (self.atol[worst] + self.rtol * y[worst].abs()).as_f64(),
                    ),
                    component: Some(worst),
                });
            }
            if iter == INIT_ITERS {
                break;
            }
            let y = self.y.as_mut_slice();
            for (x, d) in y.iter_mut().zip(&delta) {
                *x = *x + *d;
            }
            self.yprev.copy_from(&self.y);
            self.eval_fy(sys)?;
        }
        Err(SolveError::InconsistentInitial {
            t: t.as_f64(),
            reason: format!(
                "Newton's method on the algebraic equations did not converge in {INIT_ITERS} \
                 iterations from the given algebraic components"
            ),
            component: None,
        })
    }
}
