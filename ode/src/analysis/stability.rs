//! Linear stability of Runge–Kutta methods.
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
    stability_function_with(tab, tab.b, z)
}

/// R(z) for arbitrary weights over the tableau's A (e.g. the embedded b̂).
pub fn stability_function_with(tab: &ButcherTableau, b: &[f64], z: C) -> C {
    let s = tab.stages();
    let a = tab.a_matrix();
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
    let (mut a, mut b) = (lo, lo + dt);
    for _ in 0..80 {
        let m = 0.5 * (a + b);
        if inside(m) {
            a = m;
        } else {
            b = m;
        }
    }
    Some(a)
}

/// The negative real-axis end of the stability interval: the most negative x with
/// |R(ξ)| ≤ 1 for all ξ in [x, 0]. `None` if the interval is empty; `Some(-inf)` for
/// an interval reaching beyond −1e6 (A-stable along the axis as far as sampled).
pub fn real_interval(tab: &ButcherTableau) -> Option<f64> {
    const TOL: f64 = 1e-12;
    let inside = |x: f64| stability_function(tab, C::new(-x, 0.0)).norm() <= 1.0 + TOL;
    let scan = extent(inside, 100.0)?;
    if scan >= 100.0 && inside(1e6) {
        return Some(f64::NEG_INFINITY);
    }
    Some(-scan)
}

/// The imaginary-axis stability interval [−iy, iy]: the largest y with |R(iη)| ≤ 1 for
/// all η in [0, y]. `None` where the only point on the axis is 0 (e.g. explicit Euler).
pub fn imag_interval(tab: &ButcherTableau) -> Option<f64> {
    // Methods with a nonzero imaginary interval have |R(iη)| = 1 − c η^{2k} + …; a
    // small tolerance keeps round-off at tiny η from deciding.
    const TOL: f64 = 1e-12;
    let inside = |y: f64| stability_function(tab, C::new(0.0, y)).norm() <= 1.0 + TOL;
    let y = extent(inside, 100.0)?;
    // Reject an "interval" that is only the round-off neighbourhood of 0.
    if y < 1e-3 {
        None
    } else {
        Some(y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::erk;

    // Facts from shared/reference/problems.md (Hairer & Wanner II, §IV.2).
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
            assert!((x - expect).abs() < tol, "{}: {x} vs {expect}", tab.name);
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
            assert_eq!(imag_interval(tab), None, "{}", tab.name);
        }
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
