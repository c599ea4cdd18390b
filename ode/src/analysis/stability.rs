//! Linear stability of Runge–Kutta methods (and of BDF's and Adams's multistep steps).
//!
//! Applied to y' = λy with z = hλ, a Runge–Kutta method multiplies y by its stability
//! function
//!
//! ```text
//! R(z) = 1 + z bᵀ (I − zA)⁻¹ 1  =  det(I − zA + z 1 bᵀ) / det(I − zA)
//! ```
//!
//! (Hairer & Wanner II, §IV.3). The stability region is {z : |R(z)| ≤ 1}. The
//! functions here evaluate R from the tableau's own numbers (a small dense complex
//! solve, so implicit tableaux work too) and locate the region's axis intervals.

use crate::tableau::ButcherTableau;
use num_complex::Complex64 as C;

// Re-exported beside the stability functions it draws the boundaries of.
pub use super::contour::contour;

/// R(z) for the tableau's propagated weights `b`.
///
/// ```
/// use ode::analysis::stability::stability_function;
/// use num_complex::Complex64;
/// // Forward Euler: R(z) = 1 + z.
/// let r = stability_function(&ode::erk::EULER, Complex64::new(-0.5, 0.0));
/// assert!((r.re - 0.5).abs() < 1e-15);
/// ```
pub fn stability_function(tab: &ButcherTableau, z: C) -> C {
    stability_function_with(tab, tab.rk.b, z)
}

/// R(z) for arbitrary weights over the tableau's A (e.g. the embedded b̂).
pub fn stability_function_with(tab: &ButcherTableau, b: &[f64], z: C) -> C {
    stability_function_ab(&tab.rk.a_matrix(), b, z)
}

/// R(z) for any Runge–Kutta matrix `a` (full, so implicit methods too) and weights `b`.
///
/// ```
/// use ode::analysis::{stability::stability_function_ab, Complex64};
/// // Backward Euler: R(z) = 1/(1 − z).
/// let r = stability_function_ab(&[vec![1.0]], &[1.0], Complex64::new(-3.0, 0.0));
/// assert!((r.re - 0.25).abs() < 1e-15);
/// ```
pub fn stability_function_ab(a: &[Vec<f64>], b: &[f64], z: C) -> C {
    let s = b.len();
    // Solve (I − zA) g = 1 by Gaussian elimination with partial pivoting.
    let mut m: Vec<Vec<C>> = (0..s)
        .map(|i| {
            (0..s)
                .map(|j| if i == j { C::new(1.0, 0.0) } else { C::new(0.0, 0.0) } - z * a[i][j])
                .collect()
        })
        .collect();
    let mut g = vec![C::new(1.0, 0.0); s];
    for col in 0..s {
        let piv = (col..s)
            .max_by(|&p, &q| m[p][col].norm().total_cmp(&m[q][col].norm()))
            .unwrap_or(col);
        if m[piv][col].norm() == 0.0 {
            // z is a pole of R (an eigenvalue of A⁻¹): report infinity.
            return C::new(f64::INFINITY, 0.0);
        }
        m.swap(col, piv);
        g.swap(col, piv);
        for r in (col + 1)..s {
            let f = m[r][col] / m[col][col];
            if f != C::new(0.0, 0.0) {
                for c in col..s {
                    let v = m[col][c];
                    m[r][c] -= f * v;
                }
                let v = g[col];
                g[r] -= f * v;
            }
        }
    }
    for col in (0..s).rev() {
        let mut acc = g[col];
        for c in (col + 1)..s {
            acc -= m[col][c] * g[c];
        }
        g[col] = acc / m[col][col];
    }
    C::new(1.0, 0.0) + z * b.iter().zip(&g).map(|(&bi, gi)| gi * bi).sum::<C>()
}

/// Where a sampled predicate first turns false along a ray, refined by bisection:
/// the largest t in (0, t_max] such that `inside(τ)` holds for all sampled τ ≤ t.
fn extent(inside: impl Fn(f64) -> bool, t_max: f64) -> Option<f64> {
    let n = 20_000;
    let dt = t_max / n as f64;
    let mut last_in = None;
    for k in 1..=n {
        let t = k as f64 * dt;
        if inside(t) {
            last_in = Some(t);
        } else {
            break;
        }
    }
    let lo = last_in?;
    if lo >= t_max {
        return Some(t_max);
    }
    Some(bisect(inside, lo, lo + dt, 80))
}

/// The negative real-axis end of the stability interval: the most negative x with
/// |R(ξ)| ≤ 1 for all ξ in [x, 0]. `None` if the interval is empty; `Some(-inf)` for
/// an interval reaching beyond −1e6 (A-stable along the axis as far as sampled).
pub fn real_interval(tab: &ButcherTableau) -> Option<f64> {
    real_interval_ab(&tab.rk.a_matrix(), tab.rk.b)
}

/// [`real_interval`] for any Runge–Kutta matrix `a` and weights `b` (implicit too).
pub fn real_interval_ab(a: &[Vec<f64>], b: &[f64]) -> Option<f64> {
    // On the real axis R is real and |R| < 1 just left of 0 for every consistent
    // method, so no tolerance is needed (it would only shift the end outwards).
    let inside = |x: f64| stability_function_ab(a, b, C::new(-x, 0.0)).norm() <= 1.0;
    let scan = extent(inside, 100.0)?;
    if scan >= 100.0 && inside(1e6) {
        return Some(f64::NEG_INFINITY);
    }
    Some(-scan)
}

/// The imaginary-axis stability interval [−iy, iy]: the largest y with |R(iη)| ≤ 1 for
/// all η in [0, y]. `None` where the only point on the axis is 0 (e.g. explicit Euler).
pub fn imag_interval(tab: &ButcherTableau) -> Option<f64> {
    imag_interval_ab(&tab.rk.a_matrix(), tab.rk.b)
}

/// [`imag_interval`] for any Runge–Kutta matrix `a` and weights `b`.
pub fn imag_interval_ab(a: &[Vec<f64>], b: &[f64]) -> Option<f64> {
    // Methods with a nonzero imaginary interval have |R(iη)| = 1 − c η^{2k} + …; a
    // small tolerance keeps round-off at tiny η from deciding.
    const TOL: f64 = 1e-12;
    let inside = |y: f64| stability_function_ab(a, b, C::new(0.0, y)).norm() <= 1.0 + TOL;
    let y = extent(inside, 100.0)?;
    // Reject an "interval" that is only the round-off neighbourhood of 0.
    if y < 1e-3 {
        None
    } else {
        Some(y)
    }
}

/// Numerical A- and L-stability of a Runge–Kutta method given by `a` and `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stiffness {
    /// |R(z)| ≤ 1 on the whole sampled closed left half-plane.
    pub a_stable: bool,
    /// A-stable and |R(z)| → 0 as z → −∞ (|R(−10^8)| < 1e-6).
    pub l_stable: bool,
    /// |R(−∞)|, estimated at z = −10^8.
    pub r_at_infinity: f64,
}

/// Samples |R| on the imaginary axis (log-spaced to 10^8) and on a polar grid of the
/// left half-plane (radii 10^-3 … 10^8, 181 angles): by the maximum principle this
/// checks A-stability wherever R has no pole in the left half-plane, and a pole shows
/// up as a large |R| on the grid.
pub fn stiffness(a: &[Vec<f64>], b: &[f64]) -> Stiffness {
    const TOL: f64 = 1e-10;
    let mut a_stable = true;
    'outer: for k in 0..=660 {
        let r = 10f64.powf(-3.0 + k as f64 * 0.01); // 1e-3 … 10^3.6, then 1e8
        let r = if k == 660 { 1e8 } else { r };
        for j in 0..=180 {
            let th = std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * j as f64 / 180.0;
            let z = C::from_polar(r, th);
            if stability_function_ab(a, b, z).norm() > 1.0 + TOL {
                a_stable = false;
                break 'outer;
            }
        }
    }
    for k in 0..=1100 {
        let y = 10f64.powf(-3.0 + k as f64 * 0.01);
        if stability_function_ab(a, b, C::new(0.0, y)).norm() > 1.0 + TOL {
            a_stable = false;
        }
    }
    let r_inf = stability_function_ab(a, b, C::new(-1e8, 0.0)).norm();
    Stiffness {
        a_stable,
        l_stable: a_stable && r_inf < 1e-6,
        r_at_infinity: r_inf,
    }
}

/// The boundary |R(z)| = 1 of a Runge–Kutta method's stability region, sampled on a
/// grid of `nx` × `ny` cells over [x0, x1] × [y0, y1]: the centres of the cells where
/// "inside" (|R| ≤ 1) changes against the right or upper neighbour.
///
/// ```
/// use ode::analysis::stability::boundary_cells;
/// // Explicit Euler: the unit circle about −1.
/// let pts = boundary_cells(&[vec![0.0]], &[1.0], (-2.5, 0.5, 300), (-1.5, 1.5, 300));
/// assert!(pts.iter().all(|(x, y)| (((x + 1.0).powi(2) + y * y).sqrt() - 1.0).abs() < 0.02));
/// ```
pub fn boundary_cells(
    a: &[Vec<f64>], b: &[f64], (x0, x1, nx): (f64, f64, usize), (y0, y1, ny): (f64, f64, usize),
) -> Vec<(f64, f64)> {
    let (dx, dy) = ((x1 - x0) / nx as f64, (y1 - y0) / ny as f64);
    let inside = |x: f64, y: f64| stability_function_ab(a, b, C::new(x, y)).norm() <= 1.0;
    let mut pts = Vec::new();
    for i in 0..nx {
        for j in 0..ny {
            let (x, y) = (x0 + i as f64 * dx, y0 + j as f64 * dy);
            let here = inside(x, y);
            if here != inside(x + dx, y) || here != inside(x, y + dy) {
                pts.push((x + 0.5 * dx, y + 0.5 * dy));
            }
        }
    }
    pts
}

/// How many times BDF-k's boundary locus winds around z: the number of roots of
/// ρ(ζ) − z σ(ζ) outside the unit circle (the argument principle), so z is in the
/// stability region exactly when this is 0. Sampled at 720 points of θ.
pub fn bdf_winding(k: usize, z: C) -> i32 {
    let n = 720;
    let mut total = 0.0;
    let mut prev = bdf_boundary(k, 0.0) - z;
    for i in 1..=n {
        let w = bdf_boundary(k, std::f64::consts::TAU * i as f64 / n as f64) - z;
        total += (w / prev).arg();
        prev = w;
    }
    // The locus runs clockwise (e^{−iθ}): its winding counted clockwise.
    -(total / std::f64::consts::TAU).round() as i32
}

/// The boundary locus of the k-step BDF method: z(θ) = Σ_{j=1}^{k} (1 − e^{−iθ})^j / j,
/// the image of the unit circle under ρ(ζ)/σ(ζ) (Hairer & Wanner II, §V.1).
pub fn bdf_boundary(k: usize, theta: f64) -> C {
    let w = C::new(1.0, 0.0) - C::from_polar(1.0, -theta);
    (1..=k).map(|j| w.powu(j as u32) / j as f64).sum()
}

/// The A(α) angle of BDF-k in degrees: the largest α such that the sector
/// |arg(−z)| < α lies in the stability region, i.e. the smallest |arg(−z)| over the
/// boundary locus points in the left half-plane (90° when the locus stays in the
/// right half-plane: BDF1 and BDF2 are A-stable). `None` for k outside 1..=6
/// (BDF7 and beyond are not zero-stable).
pub fn bdf_alpha_degrees(k: usize) -> Option<f64> {
    if !(1..=6).contains(&k) {
        return None;
    }
    let angle = |th: f64| {
        let z = bdf_boundary(k, th);
        if z.re < 0.0 {
            (-z).arg().abs()
        } else {
            std::f64::consts::FRAC_PI_2
        }
    };
    let n = 200_000;
    let (mut best, mut at) = (std::f64::consts::FRAC_PI_2, 0.0);
    for i in 1..n {
        let th = std::f64::consts::PI * i as f64 / n as f64;
        let v = angle(th);
        if v < best {
            best = v;
            at = th;
        }
    }
    // Golden-section refinement around the sampled minimum.
    let h = std::f64::consts::PI / n as f64;
    let (mut lo, mut hi) = (at - h, at + h);
    let r = 0.618_033_988_749_894_9;
    for _ in 0..100 {
        let x1 = hi - r * (hi - lo);
        let x2 = lo + r * (hi - lo);
        if angle(x1) < angle(x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    Some(best.min(angle(0.5 * (lo + hi))).to_degrees())
}

/// Orders the Adams analysis covers: those the `adams` method runs.
pub const ADAMS_ORDERS: std::ops::RangeInclusive<usize> = 1..=crate::methods::adams::MAX_ORDER;
const ADAMS_LEN: usize = crate::methods::adams::MAX_ORDER + 1;

/// The characteristic polynomial of `adams` at order k on y' = λy, z = hλ, in ascending
/// powers of ζ (degree k): the step as the engine takes it, an Adams–Bashforth
/// predictor of order k, f there, the Adams–Moulton corrector of order k + 1 and f at
/// the result (PECE with local extrapolation), gives with w = 1 − 1/ζ,
/// a(ζ) = Σ_{j<k} γ_j w^j and e(ζ) = Σ_{j<k} w^j
///
/// ```text
/// ζ = (1 + γ_k z)(1 + z a(ζ)) − γ_k z e(ζ),
/// ```
///
/// multiplied by ζ^{k−1}. At order 1 it is ζ = 1 + z + z²/2: Heun's R(z).
pub fn adams_characteristic(k: usize, z: C) -> Vec<C> {
    let (c, deg) = adams_poly(k, z);
    c[..=deg].to_vec()
}

fn adams_poly(k: usize, z: C) -> ([C; ADAMS_LEN], usize) {
    let k = k.clamp(1, crate::methods::adams::MAX_ORDER);
    let g = crate::methods::adams::gammas();
    let mut c = [C::new(0.0, 0.0); ADAMS_LEN];
    let gk = g[k];
    c[k - 1] += 1.0 + gk * z;
    c[k] -= C::new(1.0, 0.0);
    for (j, &gj) in g.iter().enumerate().take(k) {
        // ζ^{k−1} w^j = ζ^{k−1−j} (ζ − 1)^j.
        let w = z * (1.0 + gk * z) * gj - gk * z;
        let mut binom = 1.0;
        for m in 0..=j {
            let sign = if (j - m) % 2 == 0 { 1.0 } else { -1.0 };
            c[k - 1 - j + m] += w * (sign * binom);
            binom = binom * (j - m) as f64 / (m + 1) as f64;
        }
    }
    (c, k)
}

/// The largest |a_0/a_m| of the Schur–Cohn reduction of the polynomial c_0 + … + c_m ζ^m:
/// below 1 exactly when every root lies inside the unit circle, and 1 where one lies on
/// it (a continuous level function whose level set 1 bounds the stable set).
fn schur_cohn(mut c: [C; ADAMS_LEN], mut deg: usize) -> f64 {
    let mut worst: f64 = 0.0;
    while deg >= 1 {
        let (a0, am) = (c[0], c[deg]);
        if am.norm() == 0.0 {
            return f64::INFINITY;
        }
        worst = worst.max(a0.norm() / am.norm());
        // (ā_m p − a_0 p*) / ζ, p* the reversed conjugate; scaled to keep its size.
        let mut next = [C::new(0.0, 0.0); ADAMS_LEN];
        let mut big: f64 = 0.0;
        for i in 0..deg {
            next[i] = am.conj() * c[i + 1] - a0 * c[deg - 1 - i].conj();
            big = big.max(next[i].norm());
        }
        if big == 0.0 || !big.is_finite() {
            return f64::INFINITY;
        }
        for v in next.iter_mut().take(deg) {
            *v /= big;
        }
        c = next;
        deg -= 1;
    }
    worst
}

/// Below 1 where `adams` at order k is stable at z (every root of
/// [`adams_characteristic`] inside the unit circle), 1 on the region's boundary:
/// the level function the regions are drawn from.
pub fn adams_schur(k: usize, z: C) -> f64 {
    let (c, deg) = adams_poly(k, z);
    schur_cohn(c, deg)
}

/// The spectral radius of `adams` at order k: the largest root modulus of
/// [`adams_characteristic`], found by bisection on r with the Schur–Cohn test of
/// p(rζ); at order 1 it is |R(z)| of Heun's method.
pub fn adams_spectral_radius(k: usize, z: C) -> f64 {
    let (c, deg) = adams_poly(k, z);
    // Cauchy's bound holds every root.
    let lead = c[deg].norm();
    if lead == 0.0 {
        return f64::INFINITY;
    }
    let bound = 1.0 + c[..deg].iter().map(|v| v.norm() / lead).fold(0.0, f64::max);
    let inside = |r: f64| {
        let mut s = c;
        let mut p = 1.0;
        for v in s.iter_mut().take(deg + 1) {
            *v *= p;
            p *= r;
        }
        schur_cohn(s, deg) < 1.0
    };
    bisect(inside, bound, 0.0, 60)
}

/// Bisection between `keep`, where `holds` is true, and `other`, where it is false:
/// the last point found where it holds, after `n` halvings.
fn bisect(holds: impl Fn(f64) -> bool, mut keep: f64, mut other: f64, n: usize) -> f64 {
    for _ in 0..n {
        let m = 0.5 * (keep + other);
        if holds(m) {
            keep = m;
        } else {
            other = m;
        }
    }
    keep
}

/// The real and imaginary stability intervals of `adams` at order k, as for the
/// Runge–Kutta methods ([`real_interval`], [`imag_interval`]).
pub fn adams_intervals(k: usize) -> (Option<f64>, Option<f64>) {
    let real = extent(|x| adams_schur(k, C::new(-x, 0.0)) < 1.0, 10.0).map(|x| -x);
    // Where the axis is not inside, the level function is 1 + O(y^m) near 0 and
    // rounding there can pass the test: an "interval" under 0.01 is that, not a reach.
    let imag = extent(|y| adams_schur(k, C::new(0.0, y)) < 1.0, 10.0).filter(|&y| y >= 1e-2);
    (real, imag)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::erk;

    // Facts from docs/reference-problems.md (Hairer & Wanner II, §IV.2).
    #[test]
    fn the_contour_of_rk4_lies_on_its_boundary_and_reaches_its_real_end() {
        let (a, b) = (
            vec![
                vec![0.0; 4],
                vec![0.5, 0.0, 0.0, 0.0],
                vec![0.0, 0.5, 0.0, 0.0],
                vec![0.0, 0.0, 1.0, 0.0],
            ],
            vec![1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
        );
        let r = |x: f64, y: f64| stability_function_ab(&a, &b, C::new(x, y)).norm();
        let segs = contour(r, 1.0, (-3.5, 1.0, 300), (-3.5, 3.5, 300));
        assert!(segs.len() > 300);
        // Linear interpolation over cells of 0.015: on the curve to ~1e-3 in |R|.
        let worst = segs
            .iter()
            .flatten()
            .map(|&(x, y)| (r(x, y) - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(worst < 2e-3, "{worst}");
        // The leftmost point is the real interval's end, −2.785293563405282.
        let left = segs
            .iter()
            .flatten()
            .map(|p| p.0)
            .fold(f64::INFINITY, f64::min);
        assert!((left + 2.785293563405282).abs() < 1e-3, "{left}");
    }

    #[test]
    fn bdf_winding_counts_the_roots_outside_the_unit_circle() {
        for k in 1..=6 {
            // Stable far out and on the negative real axis; unstable just right of 0.
            assert_eq!(bdf_winding(k, C::new(-1.0, 0.0)), 0, "BDF{k}");
            assert_eq!(bdf_winding(k, C::new(-50.0, 80.0)), 0, "BDF{k}");
            assert_eq!(bdf_winding(k, C::new(0.3, 0.0)), 1, "BDF{k}");
        }
        // BDF1: unstable exactly inside |z − 1| < 1.
        assert_eq!(bdf_winding(1, C::new(1.0, 0.9)), 1);
        assert_eq!(bdf_winding(1, C::new(1.0, 1.1)), 0);
        // BDF3 is not A-stable: a point left of the axis near its locus is unstable
        // (the locus crosses into Re z < 0 at about ±1.9i … the A(86°) sector).
        let z = bdf_boundary(3, 1.2);
        assert!(z.re < 0.0, "{z}");
        assert_eq!(bdf_winding(3, z + C::new(0.02, 0.0)), 1, "{z}");
        assert_eq!(bdf_winding(3, z - C::new(0.02, 0.0)), 0, "{z}");
    }

    #[test]
    fn real_axis_ends_match_the_literature() {
        let cases: [(&ButcherTableau, f64, f64); 7] = [
            (&erk::EULER, -2.0, 1e-9),
            (&erk::MIDPOINT, -2.0, 1e-9),
            (&erk::HEUN, -2.0, 1e-9),
            (&erk::RK3, -2.512745, 1e-6),
            (&erk::RK4, -2.785294, 1e-6),
            (&erk::DOPRI5, -3.306568, 1e-6),
            (&erk::TSIT5, -3.5068, 1e-4),
        ];
        for (tab, expect, tol) in cases {
            let x = real_interval(tab).unwrap();
            assert!((x - expect).abs() < tol, "{}: {x} vs {expect}", tab.rk.name);
        }
    }

    #[test]
    fn imaginary_intervals_match_the_literature() {
        let rk3 = imag_interval(&erk::RK3).unwrap();
        assert!((rk3 - 3f64.sqrt()).abs() < 1e-6, "rk3: {rk3}");
        let rk4 = imag_interval(&erk::RK4).unwrap();
        assert!((rk4 - 8f64.sqrt()).abs() < 1e-6, "rk4: {rk4}");
        // Euler, midpoint and Heun have no imaginary interval beyond 0.
        for tab in [&erk::EULER, &erk::MIDPOINT, &erk::HEUN] {
            assert_eq!(imag_interval(tab), None, "{}", tab.rk.name);
        }
    }

    #[test]
    fn a_and_l_stability_of_implicit_methods() {
        // Backward Euler, implicit midpoint / trapezoid, 3-stage Radau IIA
        // (Hairer & Wanner II, Table IV.5.6).
        let be = stiffness(&[vec![1.0]], &[1.0]);
        assert!(be.a_stable && be.l_stable, "{be:?}");
        let trap = stiffness(&[vec![0.0, 0.0], vec![0.5, 0.5]], &[0.5, 0.5]);
        assert!(trap.a_stable && !trap.l_stable, "{trap:?}");
        assert!((trap.r_at_infinity - 1.0).abs() < 1e-6);
        let mid = stiffness(&[vec![0.5]], &[1.0]);
        assert!(mid.a_stable && !mid.l_stable, "{mid:?}");
        let radau = crate::methods::implicit::radau_iia5_matrix();
        let b = radau[2].clone();
        let st = stiffness(&radau, &b);
        assert!(st.a_stable && st.l_stable, "{st:?}");
        // Its R(z) is the (2,3) Padé approximant of e^z.
        let z = C::new(-1.3, 0.8);
        let pade = (C::new(1.0, 0.0) + z * 0.4 + z * z / 20.0)
            / (C::new(1.0, 0.0) - z * 0.6 + z * z * 0.15 - z * z * z / 60.0);
        assert!((stability_function_ab(&radau, &b, z) - pade).norm() < 1e-13);
        // Explicit methods are never A-stable.
        for tab in erk::ALL {
            assert!(
                !stiffness(&tab.rk.a_matrix(), tab.rk.b).a_stable,
                "{}",
                tab.rk.name
            );
        }
    }

    #[test]
    fn adams_at_order_one_is_heuns_method() {
        // AB1 then AM2 with local extrapolation: y(1 + z + z²/2), one root.
        for (x, y) in [(-0.7, 0.4), (-2.5, 1.0), (0.3, -1.2), (-1.0, 0.0)] {
            let z = C::new(x, y);
            let r = (1.0 + z + z * z / 2.0).norm();
            assert!((adams_spectral_radius(1, z) - r).abs() < 1e-12 * r.max(1.0));
            assert!((adams_schur(1, z) - r).abs() < 1e-12 * r.max(1.0));
        }
        let f = Subject::by_name("adams1").unwrap().facts("adams1");
        assert!((f.real_interval.unwrap() + 2.0).abs() < 1e-9);
        assert_eq!(f.imag_interval, None);
    }

    #[test]
    fn adams_principal_root_follows_e_to_the_z_to_its_order() {
        // The root near 1 is the step's amplification of the exact solution's e^z: its
        // error is the local error, O(z^{k+2}) at order k (the corrector's order k + 1).
        let root = |k: usize, z: C| {
            let c = adams_characteristic(k, z);
            let (mut r, mut done) = (1.0 + z, 0);
            while done < 50 {
                let p: C = c.iter().rev().fold(C::new(0.0, 0.0), |a, &v| a * r + v);
                let dp: C = c
                    .iter()
                    .enumerate()
                    .skip(1)
                    .rev()
                    .fold(C::new(0.0, 0.0), |a, (i, &v)| a * r + v * i as f64);
                r -= p / dp;
                done += 1;
            }
            r
        };
        for k in 1..=6 {
            let err = |x: f64| (root(k, C::new(x, 0.0)) - x.exp()).norm();
            let slope = (err(-0.2) / err(-0.1)).log2();
            assert!(
                (slope - (k + 2) as f64).abs() < 0.3,
                "adams{k}: error slope {slope:.2}, want {}",
                k + 2
            );
        }
    }

    #[test]
    fn adams_spectral_radius_is_the_growth_of_its_recurrence() {
        // The characteristic polynomial's recurrence c_k y_{m+k} = −Σ c_i y_{m+i}, run
        // from a generic start, grows as the largest root: against the bisection on
        // the Schur–Cohn test, at points inside and outside the region.
        for (k, x, y) in [
            (3, -0.5, 0.3),
            (3, -2.5, 0.0),
            (6, -0.3, 0.2),
            (9, -1.0, 0.5),
        ] {
            let z = C::new(x, y);
            let c = adams_characteristic(k, z);
            let mut h: Vec<C> = (0..k)
                .map(|i| C::new(1.0 + i as f64, 0.3 * i as f64))
                .collect();
            let (mut log_growth, steps) = (0.0, 4000);
            for _ in 0..steps {
                let next = -(0..k).map(|i| c[i] * h[h.len() - k + i]).sum::<C>() / c[k];
                h.push(next);
                let scale = h.iter().rev().take(k).map(|v| v.norm()).fold(0.0, f64::max);
                log_growth += scale.ln();
                let tail: Vec<C> = h[h.len() - k..].iter().map(|v| v / scale).collect();
                h = tail;
            }
            let growth = (log_growth / steps as f64).exp();
            let rho = adams_spectral_radius(k, z);
            assert!(
                (growth - rho).abs() < 2e-3 * rho,
                "adams{k} at {z}: {growth} against {rho}"
            );
            assert_eq!(rho < 1.0, adams_schur(k, z) < 1.0, "adams{k} at {z}");
        }
    }

    #[test]
    fn adams_regions_shrink_with_the_order_from_order_two() {
        // Measured 2026-12-25: real intervals −2, −2.4, −1.93, −1.41, −1.04, … , −0.062
        // at orders 1 … 12 (the usual picture of Adams methods: the higher the order,
        // the smaller the region); only order 2 (AB2 with AM3) reaches up the
        // imaginary axis, to ±1.2.
        let real: Vec<f64> = ADAMS_ORDERS
            .map(|k| -adams_intervals(k).0.unwrap())
            .collect();
        assert!((real[1] - 2.4).abs() < 1e-6, "{real:?}");
        assert!(real.windows(2).skip(1).all(|w| w[1] < w[0]), "{real:?}");
        assert!((adams_intervals(2).1.unwrap() - 1.2).abs() < 1e-9);
        assert!(Subject::by_name("adams").is_err() && Subject::by_name("adams13").is_err());
    }

    #[test]
    fn bdf_angles_match_the_literature() {
        // BDF1 and BDF2 are A-stable: α = 90° (up to the rounding of Re z near θ = 0).
        for k in [1, 2] {
            let a = bdf_alpha_degrees(k).unwrap();
            assert!((a - 90.0).abs() < 1e-6, "BDF{k}: {a}°");
        }
        for (k, alpha) in [(3, 86.03), (4, 73.35), (5, 51.84), (6, 17.84)] {
            let a = bdf_alpha_degrees(k).unwrap();
            assert!((a - alpha).abs() < 0.1, "BDF{k}: {a}° vs {alpha}°");
        }
        assert_eq!(bdf_alpha_degrees(7), None);
    }

    #[test]
    fn stability_polynomials_have_the_expected_coefficients() {
        // RK4: R(z) = Σ_{k≤4} z^k/k!; DOPRI5: up to z^5/120 plus z^6/600.
        let z = C::new(-0.7, 0.4);
        let taylor = |n: usize| {
            (0..=n)
                .fold((C::new(0.0, 0.0), C::new(1.0, 0.0)), |(s, t), k| {
                    (s + t, t * z / (k as f64 + 1.0))
                })
                .0
        };
        assert!((stability_function(&erk::RK4, z) - taylor(4)).norm() < 1e-14);
        let dp = taylor(5) + z.powu(6) / 600.0;
        assert!((stability_function(&erk::DOPRI5, z) - dp).norm() < 1e-14);
    }
}

/// The method a stability analysis is about: a Runge–Kutta method (explicit or
/// implicit, by its A and b), the k-step BDF formula, or `adams` at order k.
#[derive(Debug, Clone, PartialEq)]
pub enum Subject {
    /// A Runge–Kutta method: its A, b and order.
    RungeKutta {
        /// The stage matrix.
        a: Vec<Vec<f64>>,
        /// The propagated weights.
        b: Vec<f64>,
        /// The order.
        order: u32,
    },
    /// BDF-k, k in 1..=6.
    Bdf(usize),
    /// `adams` at order k, k in 1..=12 (PECE: its step at a fixed order).
    Adams(usize),
}

/// What a stability analysis says of one method: the row of `tangent study stability`.
#[derive(Debug, Clone, PartialEq)]
pub struct Facts {
    /// The method's name, as asked for.
    pub name: String,
    /// Its order.
    pub order: u32,
    /// Its stages (1 for BDF).
    pub stages: usize,
    /// The left end −x of the real stability interval [−x, 0] (None when A-stable or
    /// absent).
    pub real_interval: Option<f64>,
    /// y of the imaginary interval [−iy, iy] (None when A-stable or absent).
    pub imag_interval: Option<f64>,
    /// A-stable (for BDF: A(90°)).
    pub a_stable: bool,
    /// L-stable.
    pub l_stable: bool,
    /// BDF's A(α) angle in degrees.
    pub alpha_degrees: Option<f64>,
}

impl Subject {
    /// The method called `name`: any Runge–Kutta method of the registry (explicit, or
    /// implicit with a tableau), `bdf1` … `bdf6`, or `adams1` … `adams12`. The error says
    /// why another is not.
    ///
    /// ```
    /// use ode::analysis::stability::Subject;
    /// let f = Subject::by_name("rk4").unwrap().facts("rk4");
    /// assert!((f.real_interval.unwrap() + 2.785293563405282).abs() < 1e-9);
    /// assert_eq!(Subject::by_name("bdf3").unwrap().facts("bdf3").alpha_degrees.map(f64::round), Some(86.0));
    /// assert!(Subject::by_name("bdf7").is_err());
    /// ```
    pub fn by_name(name: &str) -> Result<Subject, String> {
        if let Some(k) = name
            .strip_prefix("bdf")
            .and_then(|k| k.parse::<usize>().ok())
        {
            if (1..=6).contains(&k) {
                return Ok(Subject::Bdf(k));
            }
            return Err(format!("{name}: BDF is zero-stable only for orders 1..6"));
        }
        if let Some(k) = name
            .strip_prefix("adams")
            .and_then(|k| k.parse::<usize>().ok())
        {
            if ADAMS_ORDERS.contains(&k) {
                return Ok(Subject::Adams(k));
            }
            return Err(format!("{name}: adams runs orders 1..12"));
        }
        if name == "adams" {
            return Err(
                "adams: its order varies; ask for adams1..adams12 (the order it runs at)".into(),
            );
        }
        match crate::Method::by_name(name).map_err(|e| e.to_string())? {
            crate::Method::Explicit(t) => Ok(Subject::RungeKutta {
                a: t.rk.a_matrix(),
                b: t.rk.b.to_vec(),
                order: t.rk.order,
            }),
            crate::Method::Implicit(s) => s
                .runge_kutta()
                .map(|(a, b)| Subject::RungeKutta { a, b, order: s.order })
                .ok_or_else(|| {
                    format!(
                        "{name}: not a Runge-Kutta method (for the BDF family ask for bdf1..bdf6; `bdf` expands to bdf1..bdf5)"
                    )
                }),
            _ => Err(format!("{name}: not a Runge-Kutta method")),
        }
    }

    /// R(z) of a Runge–Kutta method (None for BDF, which has no one-step R).
    pub fn r(&self, z: C) -> Option<C> {
        match self {
            Subject::RungeKutta { a, b, .. } => Some(stability_function_ab(a, b, z)),
            Subject::Bdf(_) | Subject::Adams(_) => None,
        }
    }

    /// The axis intervals, A- and L-stability (and BDF's A(α)), under `name`.
    pub fn facts(&self, name: &str) -> Facts {
        match self {
            Subject::RungeKutta { a, b, order } => {
                let st = stiffness(a, b);
                let (real, imag) = if st.a_stable {
                    (None, None)
                } else {
                    (real_interval_ab(a, b), imag_interval_ab(a, b))
                };
                Facts {
                    name: name.to_string(),
                    order: *order,
                    stages: b.len(),
                    real_interval: real,
                    imag_interval: imag,
                    a_stable: st.a_stable,
                    l_stable: st.l_stable,
                    alpha_degrees: None,
                }
            }
            Subject::Bdf(k) => {
                let alpha = bdf_alpha_degrees(*k);
                let a_stable = alpha.is_some_and(|a| (a - 90.0).abs() < 1e-6);
                Facts {
                    name: name.to_string(),
                    order: *k as u32,
                    stages: 1,
                    real_interval: None,
                    imag_interval: None,
                    a_stable,
                    // BDF's R(∞) is 0 (the locus never reaches ∞): L-stable where A-stable.
                    l_stable: a_stable,
                    alpha_degrees: alpha,
                }
            }
            Subject::Adams(k) => {
                let (real, imag) = adams_intervals(*k);
                Facts {
                    name: name.to_string(),
                    // Locally extrapolated: it advances with the corrector's order.
                    order: *k as u32 + 1,
                    stages: 2,
                    real_interval: real,
                    imag_interval: imag,
                    a_stable: false,
                    l_stable: false,
                    alpha_degrees: None,
                }
            }
        }
    }
}
