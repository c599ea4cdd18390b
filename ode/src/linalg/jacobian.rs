//! The Jacobian for the implicit methods: the system's own (dense or over its pattern)
//! when it has one, otherwise forward differences, one column per f evaluation or one
//! colour of the pattern per evaluation; and the pattern itself, found by differences
//! when the system declares none.

use super::JacStore;
use crate::{Real, SolveError, State, Stats, System};

/// Which analytic Jacobian the system is asked for (`false`: it said it has none).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Analytic {
    Dense(bool),
    Sparse(bool),
}

/// ∂f/∂x at (t, x) into `jac`: analytic (dense or sparse) when the system has it,
/// otherwise forward differences with RADAU5's increments δ_j = sqrt(u·max(1e-5, |x_j|)),
/// one column per evaluation (dense) or one colour per evaluation (sparse).
pub(crate) fn jacobian_into<T: Real, S: State<T>, F: System<T, S>>(
    sys: &mut F, t: T, x: &S, fx: &S, jac: &mut JacStore, analytic: &mut Analytic,
    jac_t: &mut Vec<T>, colours: Option<&(Vec<usize>, usize)>, fd_y: &mut S, fd_f: &mut S,
    rhs_evals: &mut usize,
) {
    let n = x.dim();
    if let Analytic::Dense(true) | Analytic::Sparse(true) = *analytic {
        let sparse = matches!(analytic, Analytic::Sparse(_));
        let dst = match jac {
            JacStore::Dense { a, .. } => a,
            JacStore::Sparse { vals, .. } => vals,
        };
        let mut call = |buf: &mut [T]| {
            buf.iter_mut().for_each(|v| *v = T::zero());
            if sparse {
                sys.sparse_jacobian(t, x, buf)
            } else {
                sys.jacobian(t, x, buf)
            }
        };
        let wrote = match (dst as &mut dyn std::any::Any).downcast_mut::<Vec<T>>() {
            Some(direct) => call(direct),
            None => {
                let w = call(jac_t);
                for (d, s) in dst.iter_mut().zip(jac_t.iter()) {
                    *d = s.as_f64();
                }
                w
            }
        };
        if wrote {
            return;
        }
        *analytic = if sparse {
            Analytic::Sparse(false)
        } else {
            Analytic::Dense(false)
        };
    }
    let u = T::epsilon();
    let inc = |xj: T| (u * xj.abs().max(T::lit(1e-5))).sqrt();
    fd_y.copy_from(x);
    match jac {
        JacStore::Dense { a, .. } => {
            for j in 0..n {
                let xj = x.as_slice()[j];
                let d = inc(xj);
                fd_y.as_mut_slice()[j] = xj + d;
                // The increment actually represented in floating point.
                let d = fd_y.as_slice()[j] - xj;
                sys.rhs(t, fd_y, fd_f);
                fd_y.as_mut_slice()[j] = xj;
                let (ff, f0) = (fd_f.as_slice(), fx.as_slice());
                for i in 0..n {
                    a[j * n + i] = ((ff[i] - f0[i]) / d).as_f64();
                }
            }
            *rhs_evals += n;
        }
        JacStore::Sparse { pattern, vals } => {
            let Some((colour, k)) = colours else {
                return;
            };
            for c in 0..*k {
                for j in 0..n {
                    if colour[j] == c {
                        let xj = x.as_slice()[j];
                        fd_y.as_mut_slice()[j] = xj + inc(xj);
                    }
                }
                sys.rhs(t, fd_y, fd_f);
                let (ff, f0) = (fd_f.as_slice(), fx.as_slice());
                for j in 0..n {
                    if colour[j] == c {
                        let xj = x.as_slice()[j];
                        let d = fd_y.as_slice()[j] - xj;
                        for p in pattern.col_ptr()[j]..pattern.col_ptr()[j + 1] {
                            let i = pattern.row_idx()[p];
                            vals[p] = ((ff[i] - f0[i]) / d).as_f64();
                        }
                        fd_y.as_mut_slice()[j] = xj;
                    }
                }
            }
            *rhs_evals += *k;
        }
    }
}

/// Finds the Jacobian's pattern by dense finite differences at the initial point and at
/// a perturbed point (so entries that vanish by accident at x0 are still found).
pub(crate) fn detect_pattern<T: Real, S: State<T>, F: System<T, S>>(
    sys: &mut F, t: T, x0: &S, f0: &S, stats: &mut Stats,
) -> Result<crate::Sparsity, SolveError> {
    let n = x0.dim();
    let mut entries = Vec::new();
    let mut xp = x0.clone();
    let mut base = f0.clone();
    let mut fp = x0.zeros_like();
    for pass in 0..2 {
        if pass == 1 {
            for (i, v) in xp.as_mut_slice().iter_mut().enumerate() {
                *v = *v + T::lit(1e-3 * (1.0 + (i % 5) as f64)) * (T::one() + v.abs());
            }
            sys.rhs(t, &xp, &mut base);
            stats.rhs_evals += 1;
        }
        for j in 0..n {
            let xj = xp.as_slice()[j];
            let d = T::lit(1e-7) * (T::one() + xj.abs());
            xp.as_mut_slice()[j] = xj + d;
            sys.rhs(t, &xp, &mut fp);
            xp.as_mut_slice()[j] = xj;
            for i in 0..n {
                if fp.as_slice()[i] != base.as_slice()[i] {
                    entries.push((i, j));
                }
            }
        }
        stats.rhs_evals += n;
    }
    crate::Sparsity::from_entries(n, &entries)
}
