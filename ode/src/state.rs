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
        // A branch-free test first (v·0 sums stay 0 unless some v is not finite), and
        // the position looked for only when it fails: the common case is one
        // vectorised pass.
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
        if (acc[0] + acc[1] + acc[2] + acc[3] + tail).is_finite() {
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

impl<T: Real> State<T> for Vec<T> {
    #[inline]
    fn as_slice(&self) -> &[T] {
        self
    }
    #[inline]
    fn as_mut_slice(&mut self) -> &mut [T] {
        self
    }
    fn zeros_like(&self) -> Self {
        vec![T::zero(); self.len()]
    }
}

impl<T: Real, const N: usize> State<T> for [T; N] {
    #[inline]
    fn as_slice(&self) -> &[T] {
        self
    }
    #[inline]
    fn as_mut_slice(&mut self) -> &mut [T] {
        self
    }
    fn zeros_like(&self) -> Self {
        [T::zero(); N]
    }
}

#[cfg(feature = "nalgebra")]
mod nalgebra_impls {
    use super::State;
    use crate::Real;
    use nalgebra::{DVector, SVector};

    impl<T: Real + nalgebra::Scalar> State<T> for DVector<T> {
        #[inline]
        fn as_slice(&self) -> &[T] {
            nalgebra::Matrix::as_slice(self)
        }
        #[inline]
        fn as_mut_slice(&mut self) -> &mut [T] {
            nalgebra::Matrix::as_mut_slice(self)
        }
        fn zeros_like(&self) -> Self {
            DVector::from_element(self.len(), T::zero())
        }
    }

    impl<T: Real + nalgebra::Scalar, const N: usize> State<T> for SVector<T, N> {
        #[inline]
        fn as_slice(&self) -> &[T] {
            nalgebra::Matrix::as_slice(self)
        }
        #[inline]
        fn as_mut_slice(&mut self) -> &mut [T] {
            nalgebra::Matrix::as_mut_slice(self)
        }
        fn zeros_like(&self) -> Self {
            SVector::from_element(T::zero())
        }
    }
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

    fn exercise<S: State<f64>>(mut a: S, b: S) {
        let n = a.dim();
        a.axpy(2.0, &b);
        a.scale(0.5);
        let mut c = a.zeros_like();
        c.set_lincomb(&a, &[(1.0, &b), (-1.0, &b)]);
        assert_eq!(c.as_slice(), a.as_slice());
        assert_eq!(c.dim(), n);
        assert!(c.first_non_finite().is_none());
    }

    #[test]
    fn every_backend_agrees() {
        let a = [1.0, -2.0, 3.0];
        let b = [0.5, 0.25, -1.0];
        exercise(a.to_vec(), b.to_vec());
        exercise(a, b);
        exercise(
            nalgebra::DVector::from_row_slice(&a),
            nalgebra::DVector::from_row_slice(&b),
        );
        exercise(
            nalgebra::SVector::<f64, 3>::from_row_slice(&a),
            nalgebra::SVector::<f64, 3>::from_row_slice(&b),
        );
        exercise(
            faer::Col::from_fn(3, |i| a[i]),
            faer::Col::from_fn(3, |i| b[i]),
        );
        let mut v = vec![1.0, 2.0];
        v.axpy(1.0, &vec![1.0, 1.0]);
        assert_eq!(v, vec![2.0, 3.0]);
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
