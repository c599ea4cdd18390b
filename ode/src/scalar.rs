//! The scalar type every solver is generic over.

use num_traits::{Float, FromPrimitive, ToPrimitive};
use std::fmt::{Debug, Display, LowerExp};

/// A real floating-point scalar: `f64` or `f32` (anything with the same traits works).
///
/// The bound bundles what the solvers need so that `where` clauses stay one line.
pub trait Real:
    Float + FromPrimitive + ToPrimitive + Debug + Display + LowerExp + Default + Send + Sync + 'static
{
    /// Converts an `f64` literal (a tableau coefficient, a default option) into `Self`.
    ///
    /// For `f64` and `f32` this never fails; for an exotic type that cannot represent
    /// the value the result is NaN, which every caller's finiteness check then reports.
    #[inline(always)]
    fn lit(x: f64) -> Self {
        // NumCast rather than FromPrimitive::from_f64: the latter's default truncates
        // to an integer for types that do not override it (double-double types do not).
        <Self as num_traits::NumCast>::from(x).unwrap_or_else(Self::nan)
    }

    /// The value as `f64`, for error messages and statistics (NaN when unrepresentable).
    #[inline(always)]
    fn as_f64(self) -> f64 {
        self.to_f64().unwrap_or(f64::NAN)
    }
}

impl<T> Real for T where
    T: Float
        + FromPrimitive
        + ToPrimitive
        + Debug
        + Display
        + LowerExp
        + Default
        + Send
        + Sync
        + 'static
{
}
