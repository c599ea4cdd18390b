//! Right sides of the LU solves kept in the state's own vectors.

use faer::c64;

/// A right side kept outside the LU's scalar type (the state's `T`, or Radau's pair of
/// real vectors for one complex one), read into the solve and written back entry by
/// entry: the small solves gather straight from it into registers, where a pass into
/// a buffer and one out of it were a fifth of a two- or three-component step (two
/// `memcpy` calls a solve for f64).
pub(crate) trait Rhs<E> {
    fn len(&self) -> usize;
    fn get(&self, i: usize) -> E;
    fn set(&mut self, i: usize, v: E);
}

impl<E: Copy> Rhs<E> for [E] {
    #[inline(always)]
    fn len(&self) -> usize {
        <[E]>::len(self)
    }
    #[inline(always)]
    fn get(&self, i: usize) -> E {
        self[i]
    }
    #[inline(always)]
    fn set(&mut self, i: usize, v: E) {
        self[i] = v;
    }
}

/// A state-precision vector as an f64 right side.
pub(crate) struct RealRhs<'a, T>(pub(crate) &'a mut [T]);

impl<T: crate::Real> Rhs<f64> for RealRhs<'_, T> {
    #[inline(always)]
    fn len(&self) -> usize {
        self.0.len()
    }
    #[inline(always)]
    fn get(&self, i: usize) -> f64 {
        self.0[i].as_f64()
    }
    #[inline(always)]
    fn set(&mut self, i: usize, v: f64) {
        self.0[i] = T::lit(v);
    }
}

/// Real and imaginary parts in two state-precision vectors as a c64 right side.
pub(crate) struct ComplexRhs<'a, T>(pub(crate) &'a mut [T], pub(crate) &'a mut [T]);

impl<T: crate::Real> Rhs<c64> for ComplexRhs<'_, T> {
    #[inline(always)]
    fn len(&self) -> usize {
        self.0.len().min(self.1.len())
    }
    #[inline(always)]
    fn get(&self, i: usize) -> c64 {
        c64::new(self.0[i].as_f64(), self.1[i].as_f64())
    }
    #[inline(always)]
    fn set(&mut self, i: usize, v: c64) {
        self.0[i] = T::lit(v.re);
        self.1[i] = T::lit(v.im);
    }
}
