//! Backward-difference histories at one spacing, the form both multistep families keep
//! (BDF/NDF over y, Adams over f): D_j = ∇^j of the interpolating polynomial at the
//! grid t_n, t_n − h, t_n − 2h, … A change of spacing by a factor r re-expresses the same
//! polynomial on the new grid, D ← (R(r)·U)ᵀ D with U = R(1) (Shampine & Reichelt 1997,
//! §3), so a step-size change costs one small matrix product and no past values.

use crate::Real;

/// R(order, factor) of Shampine & Reichelt: R_ij = Π_{m=1..i} (m − 1 − factor·j)/m.
fn compute_r<const N: usize>(order: usize, factor: f64) -> [[f64; N]; N] {
    let mut r = [[0.0; N]; N];
    for j in 0..=order {
        r[0][j] = 1.0;
    }
    for i in 1..=order {
        for j in 1..=order {
            r[i][j] = r[i - 1][j] * ((i as f64 - 1.0 - factor * j as f64) / i as f64);
        }
    }
    r
}

/// What rescaling a table of up to N rows needs: U = R(k, 1) for every order k (it
/// does not depend on the factor) and N scratch rows, so that no rescaling allocates.
pub(crate) struct Rescaler<T, const N: usize> {
    u: Box<[[[f64; N]; N]; N]>,
    tmp: Vec<Vec<T>>,
}

impl<T: Real, const N: usize> Rescaler<T, N> {
    /// For tables whose rows have n entries.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            u: Box::new(std::array::from_fn(|k| compute_r::<N>(k, 1.0))),
            tmp: vec![vec![T::zero(); n]; N],
        }
    }

    /// Re-expresses D[0..=order] for spacing factor·h.
    pub(crate) fn rescale(&mut self, d: &mut [Vec<T>], order: usize, factor: T) {
        rescale(d, &mut self.tmp, order, factor, &self.u[order]);
    }
}

/// Re-expresses D[0..=order] for spacing factor·h; `u` is R(order, 1) and `tmp` has
/// order + 1 rows of D's length (scratch, swapped with D's rows).
fn rescale<T: Real, const N: usize>(
    d: &mut [Vec<T>], tmp: &mut [Vec<T>], order: usize, factor: T, u: &[[f64; N]; N],
) {
    let k = order;
    let r = compute_r::<N>(k, factor.as_f64());
    // RU = R·U; D ← RUᵀ D.
    let mut ru = [[0.0; N]; N];
    for i in 0..=k {
        for j in 0..=k {
            ru[i][j] = (0..=k).map(|m| r[i][m] * u[m][j]).sum();
        }
    }
    for i in 0..=k {
        let out = &mut tmp[i];
        out.iter_mut().for_each(|v| *v = T::zero());
        for j in 0..=k {
            let w = T::lit(ru[j][i]);
            if w != T::zero() {
                for (o, &dj) in out.iter_mut().zip(&d[j]) {
                    *o = *o + w * dj;
                }
            }
        }
    }
    for i in 0..=k {
        std::mem::swap(&mut d[i], &mut tmp[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Differences of p at spacing h, p sampled at t0, t0 − h, …
    fn diffs(p: impl Fn(f64) -> f64, t0: f64, h: f64, k: usize) -> Vec<Vec<f64>> {
        let mut v: Vec<f64> = (0..=k).map(|i| p(t0 - h * i as f64)).collect();
        let mut d = vec![vec![v[0]]];
        for _ in 1..=k {
            v = v.windows(2).map(|w| w[0] - w[1]).collect();
            d.push(vec![v[0]]);
        }
        d
    }

    #[test]
    fn a_rescaled_table_is_the_same_polynomial_at_the_new_spacing() {
        // A cubic is its own interpolant of degree 3: rescaling by 0.37 must give its
        // differences at spacing 0.37·h to rounding.
        let p = |t: f64| 2.0 - 3.0 * t + 0.5 * t * t * t;
        let (t0, h, k) = (1.3, 0.2, 3);
        let mut d = diffs(p, t0, h, k);
        Rescaler::<f64, 8>::new(1).rescale(&mut d, k, 0.37);
        let want = diffs(p, t0, 0.37 * h, k);
        for j in 0..=k {
            assert!(
                (d[j][0] - want[j][0]).abs() < 1e-14,
                "D_{j}: {} against {}",
                d[j][0],
                want[j][0]
            );
        }
    }
}
