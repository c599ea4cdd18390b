//! Explicit Runge–Kutta methods: tableaux (data), the cache of stage vectors, the step
//! arithmetic and the continuous extensions.
//!
//! Every kernel here is a fused, blocked loop over slices of the state: each block of
//! 64 components is combined from all stage vectors while it sits in L1, so a
//! stage update reads every input once and writes its output once, and the inner loops
//! vectorise.

mod classic;
mod dormand_prince;
pub(crate) mod fixed;
mod tsitouras;
mod verner;

pub use classic::{
    BS3, CASH_KARP, EULER, HEUN, HEUN_EULER, MIDPOINT, RALSTON, RK3, RK38, RK4, RKF45,
};
pub use dormand_prince::{DOP853, DOPRI5};
pub use tsitouras::TSIT5;
pub use verner::{VERN7, VERN9};

use crate::tableau::{ButcherTableau, DenseKind};
use crate::{Real, State, System};

/// Every explicit Runge–Kutta tableau, in the order `tangent methods` lists them.
pub const ALL: &[&ButcherTableau] = &[
    &EULER,
    &MIDPOINT,
    &HEUN,
    &RALSTON,
    &RK3,
    &RK4,
    &RK38,
    &HEUN_EULER,
    &BS3,
    &RKF45,
    &CASH_KARP,
    &DOPRI5,
    &TSIT5,
    &VERN7,
    &VERN9,
    &DOP853,
];

/// Components combined per block in the fused kernels.
const BLOCK: usize = 64;
/// Largest extended stage count of any tableau (Vern9: 16 + 1 + 9).
pub(crate) const MAX_EXT: usize = 26;

type Terms<T> = Vec<(usize, T)>;

fn sparse<T: Real>(row: &[f64]) -> Terms<T> {
    row.iter()
        .enumerate()
        .filter(|(_, &v)| v != 0.0)
        .map(|(j, &v)| (j, T::lit(v)))
        .collect()
}

/// A tableau converted to the working scalar, with zero coefficients dropped.
#[derive(Debug, Clone)]
pub(crate) struct Coeffs<T> {
    pub(crate) stages: usize,
    pub(crate) fsal: bool,
    /// Index of f(t+h, y_new) in the extended stage list.
    pub(crate) fnew: usize,
    pub(crate) c: Vec<T>,
    pub(crate) a: Vec<Terms<T>>,
    pub(crate) b: Terms<T>,
    pub(crate) btilde: Option<Terms<T>>,
    pub(crate) btilde_low: Option<Terms<T>>,
    pub(crate) extra: Vec<(T, Terms<T>)>,
    pub(crate) hairer: Vec<Terms<T>>,
    pub(crate) poly: Vec<Vec<T>>,
    pub(crate) dense: DenseKind,
    /// Total length of the extended stage list.
    pub(crate) ext_len: usize,
}

impl<T: Real> Coeffs<T> {
    pub(crate) fn new(tab: &ButcherTableau) -> Self {
        let stages = tab.rk.stages();
        let fnew = if tab.fsal { stages - 1 } else { stages };
        let ext_len = fnew + 1 + tab.extra.len();
        let (hairer, poly) = match tab.dense {
            DenseKind::Hermite => (Vec::new(), Vec::new()),
            DenseKind::Hairer { rows } => (rows.iter().map(|r| sparse(r)).collect(), Vec::new()),
            DenseKind::Polynomial { r } => (
                Vec::new(),
                r.iter()
                    .map(|row| row.iter().map(|&v| T::lit(v)).collect())
                    .collect(),
            ),
        };
        let lo = tab.lo.filter(|_| refines::<T>());
        let refine = |hi: &[f64], lo: Option<&[f64]>| -> Terms<T> {
            hi.iter()
                .enumerate()
                .filter(|(_, &v)| v != 0.0)
                .map(|(j, &v)| {
                    let l = lo.and_then(|l| l.get(j)).copied().unwrap_or(0.0);
                    (j, T::lit(v) + T::lit(l))
                })
                .collect()
        };
        Self {
            stages,
            fsal: tab.fsal,
            fnew,
            c: tab
                .rk
                .c
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    T::lit(v) + T::lit(lo.and_then(|l| l.c.get(i)).copied().unwrap_or(0.0))
                })
                .collect(),
            a: tab
                .rk
                .a
                .iter()
                .enumerate()
                .map(|(i, r)| refine(r, lo.and_then(|l| l.a.get(i)).copied()))
                .collect(),
            b: refine(tab.rk.b, lo.map(|l| l.b)),
            btilde: tab.rk.btilde.map(|bt| refine(bt, lo.map(|l| l.btilde))),
            btilde_low: tab.btilde_low.map(sparse),
            extra: tab
                .extra
                .iter()
                .map(|(c, r)| (T::lit(*c), sparse(r)))
                .collect(),
            hairer,
            poly,
            dense: tab.dense,
            ext_len,
        }
    }
}

/// `out ← base + h Σ_j a_j K_j`, blocked and fused. Small states take one block, so
/// the loop costs nothing beyond the arithmetic. Always inlined: the compiled pairs
/// (`fixed.rs`) pass terms that are constants there.
#[inline(always)]
pub(crate) fn combine<T: Real, S: State<T>>(
    out: &mut [T], base: &[T], h: T, terms: impl Iterator<Item = (usize, T)> + Clone, k: &[S],
) {
    let n = out.len();
    let mut start = 0;
    while start < n {
        let end = (start + BLOCK).min(n);
        let o = &mut out[start..end];
        o.copy_from_slice(&base[start..end]);
        for (j, a) in terms.clone() {
            let ha = h * a;
            for (oi, &ki) in o.iter_mut().zip(&k[j].as_slice()[start..end]) {
                *oi = *oi + ha * ki;
            }
        }
        start = end;
    }
}

/// Sum of squares of `(h Σ_j e_j K_j)_i / sc_i`, with `sc_i = atol_i + rtol·max(|y_i|, |ỹ_i|)`.
#[inline(always)]
fn weighted_sq<T: Real, S: State<T>>(
    h: T, terms: impl Iterator<Item = (usize, T)> + Clone, k: &[S], y: &[T], ynew: &[T],
    atol: &[T], rtol: T,
) -> T {
    let n = y.len();
    let mut acc = T::zero();
    let mut e = [T::zero(); BLOCK];
    let mut start = 0;
    while start < n {
        let end = (start + BLOCK).min(n);
        let m = end - start;
        let e = &mut e[..m];
        e.iter_mut().for_each(|v| *v = T::zero());
        for (j, w) in terms.clone() {
            for (ei, &ki) in e.iter_mut().zip(&k[j].as_slice()[start..end]) {
                *ei = *ei + w * ki;
            }
        }
        for i in 0..m {
            let g = start + i;
            let sc = atol[g] + rtol * y[g].abs().max(ynew[g].abs());
            let r = h * e[i] / sc;
            acc = acc + r * r;
        }
        start = end;
    }
    acc
}

/// Computes stages 1..s of one step from `y` at `t` (stage 0, f(t, y), must already be
/// in `k[0]`), writes the propagated solution into `ynew` and returns the error norm
/// (weighted RMS; NaN if any stage was not finite; 0 for methods without an estimate).
pub(crate) fn step<T: Real, S: State<T>, F: System<T, S>>(
    co: &Coeffs<T>, sys: &mut F, t: T, h: T, y: &S, ynew: &mut S, k: &mut [S], ytmp: &mut S,
    atol: &[T], rtol: T, evals: &mut usize,
) -> T {
    let s = co.stages;
    for i in 1..s {
        combine(
            ytmp.as_mut_slice(),
            y.as_slice(),
            h,
            co.a[i].iter().copied(),
            &k[..i],
        );
        if co.fsal && i == s - 1 {
            // The last FSAL stage is evaluated at y_new itself.
            ynew.copy_from(ytmp);
        }
        sys.rhs(t + co.c[i] * h, ytmp, &mut k[i]);
        *evals += 1;
    }
    finish(
        co.fsal,
        co.b.iter().copied(),
        co.btilde.as_ref().map(|r| r.iter().copied()),
        co.btilde_low.as_ref().map(|r| r.iter().copied()),
        h,
        y,
        ynew,
        &k[..s],
        atol,
        rtol,
    )
}

/// What a step does after its stages, given its rows of weights: y_new from b (unless
/// the FSAL stage made it), the finite check, the error norm from b − b̂ and DOP853's
/// second estimate. NaN if anything was not finite, 0 without an estimate.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish<T: Real, S: State<T>, I: Iterator<Item = (usize, T)> + Clone>(
    fsal: bool, b: I, btilde: Option<I>, low: Option<I>, h: T, y: &S, ynew: &mut S, ks: &[S],
    atol: &[T], rtol: T,
) -> T {
    if !fsal {
        combine(ynew.as_mut_slice(), y.as_slice(), h, b, ks);
    }
    if ynew.first_non_finite().is_some() {
        return T::nan();
    }
    let Some(bt) = btilde else {
        return T::zero();
    };
    let (yv, yn) = (y.as_slice(), ynew.as_slice());
    let e5 = weighted_sq(h, bt, ks, yv, yn, atol, rtol);
    let e3 = low.map(|low| weighted_sq(h, low, ks, yv, yn, atol, rtol));
    error_norm(e5, e3, T::lit(y.dim() as f64))
}

/// Whether the scalar is more precise than f64, so that a tableau's exact remainders
/// are added to its f64 coefficients (for f64 itself hi + lo rounds back to hi).
pub(crate) fn refines<T: Real>() -> bool {
    T::epsilon().as_f64() < f64::EPSILON
}

/// The step's error norm from the weighted sums of squares of its estimates: their
/// RMS, or with DOP853's second estimate, Hairer's blend E5 / sqrt(n·(E5 + 0.01·E3))
/// (dop853.f's |h|·err5²/sqrt(err5² + 0.01·err3²)/√n, h being inside these sums); NaN
/// unless finite.
#[inline(always)]
fn error_norm<T: Real>(e5: T, e3: Option<T>, n: T) -> T {
    let err = match e3 {
        None => (e5 / n).sqrt(),
        Some(e3) => {
            let deno = e5 + T::lit(0.01) * e3;
            if deno > T::zero() {
                e5 / (n * deno).sqrt()
            } else {
                T::zero()
            }
        }
    };
    if err.is_finite() {
        err
    } else {
        T::nan()
    }
}

/// Evaluates the extra dense-output stages of the last step (`y0` at `t0`, size `h`).
pub(crate) fn extra_stages<T: Real, S: State<T>, F: System<T, S>>(
    co: &Coeffs<T>, sys: &mut F, t0: T, h: T, y0: &S, k: &mut [S], ytmp: &mut S, evals: &mut usize,
) {
    let first = co.fnew + 1;
    for (e, (c, row)) in co.extra.iter().enumerate() {
        let idx = first + e;
        combine(
            ytmp.as_mut_slice(),
            y0.as_slice(),
            h,
            row.iter().copied(),
            &k[..idx],
        );
        sys.rhs(t0 + *c * h, ytmp, &mut k[idx]);
        *evals += 1;
    }
}

/// The continuous extension at `θ ∈ [0, 1]` of the last step into `out`.
pub(crate) fn dense<T: Real, S: State<T>>(
    co: &Coeffs<T>, theta: T, h: T, y0: &S, y1: &S, k: &[S], out: &mut S,
) {
    let (y0s, y1s, o) = (y0.as_slice(), y1.as_slice(), out.as_mut_slice());
    let one = T::one();
    match co.dense {
        DenseKind::Polynomial { .. } => {
            // b_i(θ) for every extended stage, then one fused pass.
            let mut w: [(usize, T); MAX_EXT] = [(0, T::zero()); MAX_EXT];
            let mut m = 0;
            for (i, r) in co.poly.iter().enumerate() {
                if r.is_empty() {
                    continue;
                }
                let mut acc = T::zero();
                for &c in r.iter().rev() {
                    acc = (acc + c) * theta;
                }
                w[m] = (i, acc);
                m += 1;
            }
            combine(o, y0s, h, w[..m].iter().copied(), k);
        }
        DenseKind::Hermite | DenseKind::Hairer { .. } => {
            let (f0, f1) = (k[0].as_slice(), k[co.fnew].as_slice());
            let (y0, y1) = (y0s, y1s);
            let two = one + one;
            let om = one - theta;
            for i in 0..o.len() {
                let d = y1[i] - y0[i];
                let mut fs = [T::zero(); 8];
                fs[0] = d;
                fs[1] = h * f0[i] - d;
                fs[2] = two * d - h * (f0[i] + f1[i]);
                let nf = 3 + co.hairer.len();
                for (m, row) in co.hairer.iter().enumerate() {
                    let mut acc = T::zero();
                    for &(j, c) in row {
                        acc = acc + c * k[j].as_slice()[i];
                    }
                    fs[3 + m] = h * acc;
                }
                let mut acc = T::zero();
                for m in (0..nf).rev() {
                    let w = if m % 2 == 0 { theta } else { om };
                    acc = w * (fs[m] + acc);
                }
                o[i] = y0[i] + acc;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tableau::{achieved_order, stage_weights, trees_of_order};

    /// The extended A matrix (stages, f(y_new), extras) as dense rows.
    fn extended_a(tab: &ButcherTableau) -> Vec<Vec<f64>> {
        let s = tab.rk.stages();
        let fnew = if tab.fsal { s - 1 } else { s };
        let len = fnew + 1 + tab.extra.len();
        let mut a = vec![vec![0.0; len]; len];
        for i in 0..s {
            for (j, &v) in tab.rk.a[i].iter().enumerate() {
                a[i][j] = v;
            }
        }
        if !tab.fsal {
            for (j, &v) in tab.rk.b.iter().enumerate() {
                a[s][j] = v;
            }
        }
        for (e, (_, row)) in tab.extra.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                a[fnew + 1 + e][j] = v;
            }
        }
        a
    }

    /// Dense weights b_i(θ) over the extended stages, straight from the tableau data.
    fn dense_weights(tab: &ButcherTableau, theta: f64, len: usize) -> Vec<f64> {
        let s = tab.rk.stages();
        let fnew = if tab.fsal { s - 1 } else { s };
        let mut w = vec![0.0; len];
        match tab.dense {
            DenseKind::Polynomial { r } => {
                for (i, row) in r.iter().enumerate() {
                    w[i] = row
                        .iter()
                        .enumerate()
                        .map(|(p, c)| c * theta.powi(p as i32 + 1))
                        .sum();
                }
            }
            DenseKind::Hermite | DenseKind::Hairer { .. } => {
                // y(θ) − y0 = h Σ w_i K_i: expand the nested form with Δy = h Σ b_i K_i.
                let rows: &[&[f64]] = match tab.dense {
                    DenseKind::Hairer { rows } => rows,
                    _ => &[],
                };
                let nf = 3 + rows.len();
                let mut fs = vec![vec![0.0; len]; nf];
                for (j, &bj) in tab.rk.b.iter().enumerate() {
                    fs[0][j] += bj;
                    fs[1][j] -= bj;
                    fs[2][j] += 2.0 * bj;
                }
                fs[1][0] += 1.0;
                fs[2][0] -= 1.0;
                fs[2][fnew] -= 1.0;
                for (m, row) in rows.iter().enumerate() {
                    for (j, &v) in row.iter().enumerate() {
                        fs[3 + m][j] += v;
                    }
                }
                let mut acc = vec![0.0; len];
                for m in (0..nf).rev() {
                    let wt = if m % 2 == 0 { theta } else { 1.0 - theta };
                    for j in 0..len {
                        acc[j] = wt * (fs[m][j] + acc[j]);
                    }
                }
                w = acc;
            }
        }
        w
    }

    #[test]
    fn row_sums_equal_c() {
        for tab in ALL {
            for (i, row) in tab.rk.a.iter().enumerate() {
                let sum: f64 = row.iter().sum();
                assert!(
                    (sum - tab.rk.c[i]).abs() < 1e-13,
                    "{} stage {i}: Σa = {sum}, c = {}",
                    tab.rk.name,
                    tab.rk.c[i]
                );
            }
            for (c, row) in tab.extra {
                let sum: f64 = row.iter().sum();
                assert!(
                    (sum - c).abs() < 1e-13,
                    "{} extra stage c = {c}: Σa = {sum}",
                    tab.rk.name
                );
            }
            // Strictly lower triangular (the row and node counts: `assert_orders`).
            for (i, row) in tab.rk.a.iter().enumerate() {
                assert_eq!(row.len(), i, "{}: row {i} of A", tab.rk.name);
            }
            if tab.fsal {
                let last = tab.rk.a[tab.rk.stages() - 1];
                for (j, &v) in last.iter().enumerate() {
                    assert_eq!(
                        v, tab.rk.b[j],
                        "{} is FSAL: last row must equal b",
                        tab.rk.name
                    );
                }
            }
        }
    }

    #[test]
    fn refinements_are_remainders_of_correctly_rounded_values() {
        // |lo| ≤ ulp(hi)/2 everywhere: hi is the correctly rounded exact value.
        let half_ulp = |x: f64| {
            if x == 0.0 {
                0.0
            } else {
                (x.abs() * f64::EPSILON).max(f64::MIN_POSITIVE) * 0.5 + 1e-300
            }
        };
        for tab in ALL {
            let Some(lo) = tab.lo else { continue };
            let pairs = tab
                .rk
                .c
                .iter()
                .zip(lo.c)
                .chain(tab.rk.b.iter().zip(lo.b))
                .chain(tab.rk.btilde.unwrap_or(&[]).iter().zip(lo.btilde))
                .chain(
                    tab.rk
                        .a
                        .iter()
                        .zip(lo.a)
                        .flat_map(|(h, l)| h.iter().zip(l.iter())),
                );
            let mut n = 0;
            for (&h, &l) in pairs {
                assert!(
                    l.abs() <= half_ulp(h),
                    "{}: remainder {l:e} of {h} exceeds half an ulp",
                    tab.rk.name
                );
                n += 1;
            }
            assert_eq!(lo.a.len(), tab.rk.stages(), "{}", tab.rk.name);
            assert!(n > tab.rk.stages() * 3);
        }
    }

    #[test]
    fn claimed_orders_hold_and_are_sharp() {
        for tab in ALL {
            tab.rk.assert_orders(1e-12);
            if let Some(low) = tab.btilde_low {
                let b3: Vec<f64> = tab.rk.b.iter().zip(low).map(|(b, e)| b - e).collect();
                let a = tab.rk.a_matrix();
                assert_eq!(
                    achieved_order(&a, &b3, 4, 1e-11),
                    3,
                    "{}: third-order estimator",
                    tab.rk.name
                );
            }
        }
    }

    #[test]
    fn dense_output_orders() {
        // Σ_i b_i(θ) Φ_i(t) = θ^|t| / γ(t) for every tree through the dense order.
        for tab in ALL {
            let a = extended_a(tab);
            let len = a.len();
            for &theta in &[0.0, 0.3, 0.5, 0.77, 1.0] {
                let w = dense_weights(tab, theta, len);
                for n in 1..=tab.dense_order as usize {
                    for t in trees_of_order(n) {
                        let phi = stage_weights(&t, &a);
                        let lhs: f64 = w.iter().zip(&phi).map(|(w, p)| w * p).sum();
                        let rhs = theta.powi(n as i32) / t.gamma();
                        assert!(
                            (lhs - rhs).abs() < 2e-11,
                            "{} dense θ = {theta}, order {n}: {lhs} vs {rhs} for {t:?}",
                            tab.rk.name
                        );
                    }
                }
            }
            // At θ = 1 the continuous extension reproduces the step (weights = b).
            let w = dense_weights(tab, 1.0, len);
            for (j, &bj) in tab.rk.b.iter().enumerate() {
                assert!(
                    (w[j] - bj).abs() < 1e-11,
                    "{}: b_{j}(1) = {} ≠ b_{j} = {bj}",
                    tab.rk.name,
                    w[j]
                );
            }
        }
    }
}
