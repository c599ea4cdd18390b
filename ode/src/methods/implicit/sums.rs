//! The stage and step sums of the Rosenbrock and DIRK methods, `init + Σ_j w_j k_j`,
//! four components at a time with the partial sums in registers.
//!
//! Summed vector by vector, each term reloaded the entry the last term had just stored,
//! a chain through memory that was a fifth of a Rosenbrock attempt on three components;
//! summed one component at a time, the loop did not vectorise (HIRES, eight components,
//! 15% slower). The additions are the same in the same order either way.

use crate::{Real, State};

/// A pass over a state in chunks whose length is known at compile time.
trait Chunked {
    fn chunk<const C: usize>(&mut self, m0: usize);
}

/// Runs `p` over `0..n` in chunks of 4, then the remainder as one chunk of 3, 2 or 1:
/// with a run-time chunk length the copies in and out of the accumulators were
/// `memcpy` calls.
#[inline(always)]
fn for_chunks(n: usize, p: &mut impl Chunked) {
    let mut m0 = 0;
    while n - m0 >= 4 {
        p.chunk::<4>(m0);
        m0 += 4;
    }
    match n - m0 {
        3 => p.chunk::<3>(m0),
        2 => p.chunk::<2>(m0),
        1 => p.chunk::<1>(m0),
        _ => {}
    }
}

/// `out[m] = init(m) + Σ_j w_j k_j[m]` over the nonzero weights, in that order.
pub(crate) fn combine<T: Real, S: State<T>>(
    out: &mut [T], init: impl Fn(usize) -> T, w: &[T], k: &[S],
) {
    let n = out.len();
    for_chunks(n, &mut Stage { out, init, w, k });
}

struct Stage<'a, T, S, I> {
    out: &'a mut [T],
    init: I,
    w: &'a [T],
    k: &'a [S],
}

impl<T: Real, S: State<T>, I: Fn(usize) -> T> Chunked for Stage<'_, T, S, I> {
    #[inline(always)]
    fn chunk<const C: usize>(&mut self, m0: usize) {
        let mut acc = [T::zero(); C];
        for (l, a) in acc.iter_mut().enumerate() {
            *a = (self.init)(m0 + l);
        }
        for (&wj, kj) in self.w.iter().zip(self.k) {
            if wj == T::zero() {
                continue;
            }
            let kj = &kj.as_slice()[m0..m0 + C];
            for l in 0..C {
                acc[l] = acc[l] + wj * kj[l];
            }
        }
        self.out[m0..m0 + C].copy_from_slice(&acc);
    }
}

/// `y_new = y + Σ_j b_j k_j` and `err = 0 + Σ_j b̃_j k_j` over every stage (zero
/// weights included), in chunks as [`combine`] does.
pub(crate) fn combine_step<T: Real, S: State<T>>(
    ynew: &mut [T], err: &mut [T], y: &[T], b: &[T], bt: &[T], k: &[S],
) {
    let n = ynew.len().min(err.len());
    for_chunks(
        n,
        &mut Step {
            ynew,
            err,
            y,
            b,
            bt,
            k,
        },
    );
}

struct Step<'a, T, S> {
    ynew: &'a mut [T],
    err: &'a mut [T],
    y: &'a [T],
    b: &'a [T],
    bt: &'a [T],
    k: &'a [S],
}

impl<T: Real, S: State<T>> Chunked for Step<'_, T, S> {
    #[inline(always)]
    fn chunk<const C: usize>(&mut self, m0: usize) {
        let mut ay = [T::zero(); C];
        ay.copy_from_slice(&self.y[m0..m0 + C]);
        let mut ae = [T::zero(); C];
        for ((&wb, &we), kj) in self.b.iter().zip(self.bt).zip(self.k) {
            let kj = &kj.as_slice()[m0..m0 + C];
            for l in 0..C {
                ay[l] = ay[l] + wb * kj[l];
                ae[l] = ae[l] + we * kj[l];
            }
        }
        self.ynew[m0..m0 + C].copy_from_slice(&ay);
        self.err[m0..m0 + C].copy_from_slice(&ae);
    }
}

#[cfg(test)]
mod tests {
    use super::{combine, combine_step};

    #[test]
    fn the_stage_and_step_sums_give_the_bits_of_the_sums_vector_by_vector() {
        // Every chunking (whole chunks of 4 and each remainder), zero weights skipped
        // (a zero weight times an infinite entry would otherwise give NaN), the
        // additions in order: against the plain loop, bit for bit.
        for n in 1..=11 {
            let k: Vec<Vec<f64>> = (0..5)
                .map(|j| (0..n).map(|m| ((j * 7 + m) as f64).sin() * 1e3).collect())
                .collect();
            let mut k = k;
            k[2][n - 1] = f64::INFINITY;
            let w = [0.3, -1.7, 0.0, 2.5e-3, 1.0 / 3.0];
            let y: Vec<f64> = (0..n).map(|m| (m as f64).cos()).collect();
            let mut want = y.clone();
            for (&wj, kj) in w.iter().zip(&k) {
                if wj != 0.0 {
                    for (x, &v) in want.iter_mut().zip(kj) {
                        *x += wj * v;
                    }
                }
            }
            let mut got = vec![0.0; n];
            combine(&mut got, |m| y[m], &w, &k);
            assert_eq!(
                got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                want.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "n = {n}"
            );
            assert!(
                got.iter().all(|v| v.is_finite()),
                "n = {n}: the zero weight was applied"
            );
            // The step's two sums: every weight applied (the infinite entry reaches
            // both), y_new from y and err from zero.
            let bt = [0.1, 0.0, -0.2, 0.4, 0.7];
            let (mut yn, mut err) = (vec![0.0; n], vec![0.0; n]);
            combine_step(&mut yn, &mut err, &y, &w, &bt, &k);
            let (mut wy, mut we) = (y.clone(), vec![0.0; n]);
            for ((&wb, &wt), kj) in w.iter().zip(&bt).zip(&k) {
                for m in 0..n {
                    wy[m] += wb * kj[m];
                    we[m] += wt * kj[m];
                }
            }
            for m in 0..n {
                assert_eq!(yn[m].to_bits(), wy[m].to_bits(), "y_new, n = {n}, {m}");
                assert_eq!(err[m].to_bits(), we[m].to_bits(), "err, n = {n}, {m}");
            }
            assert!(yn[n - 1].is_nan(), "n = {n}: 0 · ∞ must reach y_new");
        }
    }
}
