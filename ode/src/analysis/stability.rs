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
// The Adams method's regions, beside the Runge–Kutta and BDF ones.
pub use super::adams_region::{
    adams_characteristic, adams_intervals, adams_schur, adams_spectral_radius, ADAMS_ORDERS,
};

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
pub(super) fn extent(inside: impl Fn(f64) -> bool, t_max: f64) -> Option<f64> {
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

/// Bisection between `keep`, where `holds` is true, and `other`, where it is false:
/// the last point found where it holds, after `n` halvings.
pub(super) fn bisect(holds: impl Fn(f64) -> bool, mut keep: f64, mut other: f64, n: usize) -> f64 {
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
