//! The nonlinear power iteration that estimates the dominant local rate |λ| of f
//! without a Jacobian (Shampine's idea): with a direction v carried from the last
//! product, `|λ| ≈ ‖f(y + δv) − f(y)‖ / ‖δv‖`, and the difference becomes the next
//! direction. Carried across the steps of an integration, one f evaluation a product,
//! it converges as y moves. `auto` uses it to detect stiffness; `analysis::stiffness`
//! to profile it.

use crate::{Real, State};

/// The iteration's fixed, deterministic first direction (also the start of the
/// stiff engines' power iteration on their Jacobian).
pub(crate) fn start_direction<T: Real>(v: &mut [T]) {
    for (i, x) in v.iter_mut().enumerate() {
        *x = T::one() + T::lit((i % 7) as f64 * 0.1);
    }
}

/// One product at (y, fy = f(y)): `rhs(y + δv, fp)` evaluates f at the probe point
/// `yp`. Returns |λ|, or None, with the direction started afresh, where f is constant
/// along v or not finite there.
pub(crate) fn power_step<T: Real, S: State<T>>(
    y: &S, fy: &S, v: &mut S, yp: &mut S, fp: &mut S, rhs: impl FnOnce(&S, &mut S),
) -> Option<T> {
    let sq = |v: &[T]| v.iter().fold(T::zero(), |a, &x| a + x * x).sqrt();
    let (ynorm, vnorm) = (sq(y.as_slice()), sq(v.as_slice()));
    if !(vnorm > T::zero() && vnorm.is_finite()) {
        start_direction(v.as_mut_slice());
        return None;
    }
    // A relative increment of √u: the difference quotient's truncation and rounding
    // errors balance there.
    let delta = T::epsilon().sqrt() * (T::one() + ynorm) / vnorm;
    for ((p, &yi), &vi) in yp
        .as_mut_slice()
        .iter_mut()
        .zip(y.as_slice())
        .zip(v.as_slice())
    {
        *p = yi + delta * vi;
    }
    rhs(yp, fp);
    for ((vi, &a), &b) in v
        .as_mut_slice()
        .iter_mut()
        .zip(fp.as_slice())
        .zip(fy.as_slice())
    {
        *vi = a - b;
    }
    let lambda = sq(v.as_slice()) / (delta * vnorm);
    if lambda.is_finite() && lambda > T::zero() {
        Some(lambda)
    } else {
        start_direction(v.as_mut_slice());
        None
    }
}
