//! State algebra: the one trait a vector type implements to be integrated.
//!
//! A backend supplies a handful of primitives (`as_slice`, `as_mut_slice`,
//! `zeros_like`); every multi-term update the steppers need is a default method over
//! slices, so all backends share one fused, allocation-free implementation
//! (Boost.Odeint's algebra/operations split, with the algebra fixed to contiguous
//! memory because every useful backend is contiguous).

use crate::Real;

/// A state vector of scalars `T` that the solvers can integrate.
///
/// Implemented for `Vec<T>`, `[T; N]`, nalgebra `DVector`/`SVector` and faer `Col`.
///
/// ```
/// use ode::State;
/// let mut x = vec![1.0_f64, 2.0];
/// let y = vec![10.0, 20.0];
/// x.axpy(0.5, &y);
/// assert_eq!(x, vec![6.0, 12.0]);
/// ```
pub trait State<T: Real>: Clone {
    /// The components, in order.
    fn as_slice(&self) -> &[T];
    /// The components, mutably.
    fn as_mut_slice(&mut self) -> &mut [T];
    /// A vector of the same shape filled with zeros (allocates: call at setup only).
    fn zeros_like(&self) -> Self;

    /// The dimension, when the type fixes it (static arrays); `None` for a run-time
    /// length. The common explicit pairs compile their stage sums for fixed-size states,
    /// where the length is known and the loops over the state unroll.
    const FIXED_DIM: Option<usize> = None;

    /// Number of components.
    #[inline]
    fn dim(&self) -> usize {
        self.as_slice().len()
    }
    /// `self ← other` (same length).
    #[inline]
    fn copy_from(&mut self, other: &Self) {
        self.as_mut_slice().copy_from_slice(other.as_slice());
    }
    /// Every component set to `v`.
    #[inline]
    fn fill(&mut self, v: T) {
        self.as_mut_slice().iter_mut().for_each(|x| *x = v);
    }
    /// `self ← self + a·x`.
    #[inline]
    fn axpy(&mut self, a: T, x: &Self) {
        for (s, &xi) in self.as_mut_slice().iter_mut().zip(x.as_slice()) {
            *s = *s + a * xi;
        }
    }
    /// `self ← a·self`.
    #[inline]
    fn scale(&mut self, a: T) {
        self.as_mut_slice().iter_mut().for_each(|x| *x = *x * a);
    }
    /// `self ← x + Σ_j c_j·v_j`, one fused pass (the Runge–Kutta stage update).
    #[inline]
    fn set_lincomb(&mut self, x: &Self, terms: &[(T, &Self)]) {
        let out = self.as_mut_slice();
        out.copy_from_slice(x.as_slice());
        for &(c, v) in terms {
            for (o, &vi) in out.iter_mut().zip(v.as_slice()) {
                *o = *o + c * vi;
            }
        }
    }
    /// Whether every component is finite; the index of the first that is not otherwise.
    #[inline]
    fn first_non_finite(&self) -> Option<usize> {
        let v = self.as_slice();
        // A branch-free test first, and the position looked for only when it fails: the
        // common case is one vectorised pass.
        if all_finite(v) {
            return None;
        }
        v.iter().position(|x| !x.is_finite())
    }
    /// Largest absolute component (0 for an empty vector).
    #[inline]
    fn max_abs(&self) -> T {
        self.as_slice()
            .iter()
            .fold(T::zero(), |m, &x| if x.abs() > m { x.abs() } else { m })
    }
}

/// Whether every entry is finite, without a branch per entry: four partial sums of
/// v·0, which stay 0 unless some v is infinite or NaN (the compiler keeps them in
/// vector registers; an indexed accumulator would go through the stack).
#[inline]
pub(crate) fn all_finite<T: Real>(v: &[T]) -> bool {
    let mut acc = [T::zero(); 4];
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            acc[k] = acc[k] + c[k] * T::zero();
        }
    }
    let tail = chunks
        .remainder()
        .iter()
        .fold(T::zero(), |a, &x| a + x * T::zero());
    (acc[0] + acc[1] + acc[2] + acc[3] + tail).is_finite()
}

/// `State` for a contiguous container: its slices through `$slice` and `$slice_mut`,
/// `zeros_like` built by `$zeros`.
macro_rules! slice_state {
    ([$($generics:tt)*] $ty:ty, $slice:path, $slice_mut:path, |$v:ident| $zeros:expr $(, $fixed:expr)?) => {
        impl<$($generics)*> State<T> for $ty {
            $(const FIXED_DIM: Option<usize> = Some($fixed);)?
            #[inline]
            fn as_slice(&self) -> &[T] {
                $slice(self)
            }
            #[inline]
            fn as_mut_slice(&mut self) -> &mut [T] {
                $slice_mut(self)
            }
            fn zeros_like(&self) -> Self {
                let $v = self;
                $zeros
            }
        }
    };
}

slice_state!([T: Real] Vec<T>, AsRef::as_ref, AsMut::as_mut, |v| vec![T::zero(); v.len()]);
slice_state!([T: Real, const N: usize] [T; N], AsRef::as_ref, AsMut::as_mut, |_v| [T::zero(); N], N);

/// A state built from a slice of its own length: `Vec` and static arrays, the types
/// [`by_size!`](crate::by_size) dispatches to.
pub trait FromSlice<T: Real>: State<T> {
    /// The state holding `y`.
    ///
    /// # Panics
    /// For a static array, when `y` has not its length (`by_size!` dispatches on it).
    fn from_slice(y: &[T]) -> Self;
}

impl<T: Real> FromSlice<T> for Vec<T> {
    fn from_slice(y: &[T]) -> Self {
        y.to_vec()
    }
}

impl<T: Real, const N: usize> FromSlice<T> for [T; N] {
    fn from_slice(y: &[T]) -> Self {
        let mut a = [T::zero(); N];
        a.copy_from_slice(y);
        a
    }
}

/// Calls `$f::<S>(args…)` with `S` the static array `[f64; n]` for `n` from 1 to 8 and
/// `Vec<f64>` beyond: how a front end whose state size is known only at run time
/// (typed equations, a problem chosen by name) integrates a small system as fast as
/// code written for its size. A static array keeps the state on the stack and its
/// loops at a length the compiler knows; the arithmetic is the same on every state
/// type, so the results are the same bits.
///
/// ```
/// use ode::{FromSlice, State};
///
/// fn norm<S: FromSlice<f64>>(y: &[f64]) -> f64 {
///     S::from_slice(y).as_slice().iter().map(|v| v * v).sum::<f64>().sqrt()
/// }
///
/// let y = [3.0, 4.0];
/// assert_eq!(ode::by_size!(y.len(), norm(&y)), 5.0);
/// ```
#[macro_export]
macro_rules! by_size {
    ($n:expr, $f:ident($($a:expr),* $(,)?)) => {
        match $n {
            1 => $f::<[f64; 1]>($($a),*),
            2 => $f::<[f64; 2]>($($a),*),
            3 => $f::<[f64; 3]>($($a),*),
            4 => $f::<[f64; 4]>($($a),*),
            5 => $f::<[f64; 5]>($($a),*),
            6 => $f::<[f64; 6]>($($a),*),
            7 => $f::<[f64; 7]>($($a),*),
            8 => $f::<[f64; 8]>($($a),*),
            _ => $f::<::std::vec::Vec<f64>>($($a),*),
        }
    };
}

#[cfg(feature = "nalgebra")]
mod nalgebra_impls {
    use super::State;
    use crate::Real;
    use nalgebra::{DVector, Matrix, SVector};

    slice_state!(
        [T: Real + nalgebra::Scalar] DVector<T>,
        Matrix::as_slice,
        Matrix::as_mut_slice,
        |v| DVector::from_element(v.len(), T::zero())
    );
    slice_state!(
        [T: Real + nalgebra::Scalar, const N: usize] SVector<T, N>,
        Matrix::as_slice,
        Matrix::as_mut_slice,
        |_v| SVector::from_element(T::zero()),
        N
    );
}

mod faer_impls {
    use super::State;
    use crate::Real;
    use faer::Col;

    // An owned faer column is always stored contiguously, so the `try_as_col_major`
    // views below always exist; the empty-slice fallback only keeps the code total.
    impl<T: Real> State<T> for Col<T> {
        #[inline]
        fn as_slice(&self) -> &[T] {
            match self.try_as_col_major() {
                Some(c) => c.as_slice(),
                None => &[],
            }
        }
        #[inline]
        fn as_mut_slice(&mut self) -> &mut [T] {
            match self.try_as_col_major_mut() {
                Some(c) => c.as_slice_mut(),
                None => &mut [],
            }
        }
        fn zeros_like(&self) -> Self {
            Col::from_fn(self.nrows(), |_| T::zero())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use proptest::prelude::*;

    /// One operation of the state algebra, with its scalars.
    #[derive(Debug, Clone)]
    enum Op {
        Axpy(f64),
        Scale(f64),
        Lincomb(f64, f64),
        Fill(f64),
        CopyBack,
    }

    fn op() -> impl Strategy<Value = Op> {
        let x = -1e3..1e3f64;
        prop_oneof![
            x.clone().prop_map(Op::Axpy),
            x.clone().prop_map(Op::Scale),
            (x.clone(), x.clone()).prop_map(|(a, b)| Op::Lincomb(a, b)),
            x.prop_map(Op::Fill),
            Just(Op::CopyBack),
        ]
    }

    /// Runs the operations on (a, b) and returns a's numbers after each, with
    /// `max_abs` and `first_non_finite`.
    fn run<S: State<f64>>(mut a: S, mut b: S, ops: &[Op]) -> Vec<(Vec<u64>, u64, Option<usize>)> {
        let mut out = Vec::new();
        for op in ops {
            match *op {
                Op::Axpy(c) => a.axpy(c, &b),
                Op::Scale(c) => a.scale(c),
                Op::Lincomb(c, d) => {
                    let mut z = a.zeros_like();
                    z.set_lincomb(&a, &[(c, &b), (d, &a)]);
                    a.copy_from(&z);
                }
                Op::Fill(c) => b.fill(c),
                Op::CopyBack => b.copy_from(&a),
            }
            assert_eq!(a.dim(), b.dim());
            out.push((
                a.as_slice().iter().map(|v| v.to_bits()).collect(),
                a.max_abs().to_bits(),
                a.first_non_finite(),
            ));
        }
        out
    }

    proptest! {
        #[test]
        fn every_backend_matches_vec_to_the_bit(
            a in proptest::collection::vec(-1e6..1e6f64, 3),
            b in proptest::collection::vec(-1e6..1e6f64, 3),
            ops in proptest::collection::vec(op(), 1..12),
        ) {
            // The backends share the default implementations over slices, so the
            // arithmetic, and hence every bit, is the same.
            let want = run(a.clone(), b.clone(), &ops);
            let arr = |v: &[f64]| [v[0], v[1], v[2]];
            prop_assert_eq!(&run(arr(&a), arr(&b), &ops), &want);
            prop_assert_eq!(
                &run(nalgebra::DVector::from_row_slice(&a), nalgebra::DVector::from_row_slice(&b), &ops),
                &want
            );
            prop_assert_eq!(
                &run(
                    nalgebra::SVector::<f64, 3>::from_row_slice(&a),
                    nalgebra::SVector::<f64, 3>::from_row_slice(&b),
                    &ops
                ),
                &want
            );
            prop_assert_eq!(
                &run(faer::Col::from_fn(3, |i| a[i]), faer::Col::from_fn(3, |i| b[i]), &ops),
                &want
            );
        }

        #[test]
        fn vec_arithmetic_is_the_formula(
            a in proptest::collection::vec(-1e6..1e6f64, 0..9),
            c in -1e3..1e3f64,
        ) {
            // axpy, scale and set_lincomb against the same expressions written out.
            let b: Vec<f64> = a.iter().map(|v| v * 0.5 - 1.0).collect();
            let mut x = a.clone();
            x.axpy(c, &b);
            let want: Vec<f64> = a.iter().zip(&b).map(|(a, b)| a + c * b).collect();
            prop_assert_eq!(&x, &want);
            x.scale(c);
            let want: Vec<f64> = want.iter().map(|v| v * c).collect();
            prop_assert_eq!(&x, &want);
            let mut z = a.zeros_like();
            z.set_lincomb(&a, &[(c, &b), (2.0, &a)]);
            let want: Vec<f64> = a.iter().zip(&b).map(|(a, b)| a + c * b + 2.0 * a).collect();
            prop_assert_eq!(z, want);
        }
    }

    #[test]
    fn f32_and_awkward_sizes() {
        for n in [0usize, 1, 2, 7, 1000] {
            let mut x: Vec<f32> = (0..n).map(|i| i as f32).collect();
            let y = x.clone();
            x.axpy(1.0, &y);
            assert!(x.iter().enumerate().all(|(i, &v)| v == 2.0 * i as f32));
            assert_eq!(x.max_abs(), if n == 0 { 0.0 } else { 2.0 * (n - 1) as f32 });
        }
        let v = vec![1.0, f64::NAN];
        assert_eq!(v.first_non_finite(), Some(1));
    }
}
