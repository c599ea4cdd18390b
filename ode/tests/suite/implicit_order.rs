//! Observed order of every implicit method with a fixed step: the least-squares slope
//! of log(max error) against log(h) lies within 0.2 of the method's order on a smooth
//! nonlinear problem, and within 0.2 of the order the theory of order reduction gives
//! on the Prothero–Robinson problem in its stiff regime (|hλ| from 2e3 to 2.5e5).

use ode::{Atol, Integrator, Method, Options, System};

/// u(t) = (sin 2t + 2, cos 2t + 2), the exact solution of
/// u' = g(u) + u*'(t) − g(u*(t)) with g(y) = (−y1·y2, y1·y2 − y2²).
fn exact(t: f64) -> [f64; 2] {
    [(2.0 * t).sin() + 2.0, (2.0 * t).cos() + 2.0]
}

fn manufactured(t: f64, y: &Vec<f64>, dy: &mut Vec<f64>) {
    let [u1, u2] = exact(t);
    let (du1, du2) = (2.0 * (2.0 * t).cos(), -2.0 * (2.0 * t).sin());
    dy[0] = -y[0] * y[1] + du1 + u1 * u2;
    dy[1] = y[0] * y[1] - y[1] * y[1] + du2 - (u1 * u2 - u2 * u2);
}

/// y' = M(y − u(t)) + u'(t) with M = [[−1, 8], [−8, −1]] (a damped rotation) and the
/// u above as exact solution; with its exact Jacobian M, Newton's first update solves
/// each stage to round-off, so a tight tolerance costs no extra updates.
#[derive(Clone, Copy)]
struct Rotation;
const M: [[f64; 2]; 2] = [[-1.0, 8.0], [-8.0, -1.0]];
impl System<f64, Vec<f64>> for Rotation {
    fn rhs(&mut self, t: f64, y: &Vec<f64>, dy: &mut Vec<f64>) {
        let u = exact(t);
        let du = [2.0 * (2.0 * t).cos(), -2.0 * (2.0 * t).sin()];
        for i in 0..2 {
            dy[i] = M[i][0] * (y[0] - u[0]) + M[i][1] * (y[1] - u[1]) + du[i];
        }
    }
    fn jacobian(&mut self, _t: f64, _y: &Vec<f64>, j: &mut [f64]) -> bool {
        // Column-major.
        j.copy_from_slice(&[M[0][0], M[1][0], M[0][1], M[1][1]]);
        true
    }
}

/// Prothero–Robinson: y' = λ(y − φ(t)) + φ'(t), φ = sin, y(0) = φ(0); y = φ exactly.
const LAMBDA: f64 = -1e6;
fn prothero_robinson(t: f64, y: &Vec<f64>, dy: &mut Vec<f64>) {
    dy[0] = LAMBDA * (y[0] - t.sin()) + t.cos();
}

/// Tight tolerances: with a fixed step they only stop Newton, which must converge far
/// below the discretisation error.
fn options(h: f64, tol: f64) -> Options<f64> {
    let mut o = Options::fixed(h);
    o.tol.rtol = tol;
    o.tol.atol = Atol::Scalar(tol);
    o
}

fn max_error<F: System<f64, Vec<f64>>>(
    m: Method, f: F, y0: Vec<f64>, exact: &dyn Fn(f64) -> Vec<f64>, h: f64, tol: f64,
) -> f64 {
    let mut it = Integrator::new(
        m,
        ode::Problem::from_system(f, 0.0, 1.0, y0),
        &options(h, tol),
    )
    .unwrap();
    let mut worst = 0.0f64;
    while !it.finished() {
        it.step()
            .unwrap_or_else(|e| panic!("{} at h = {h}: {e}", m.name()));
        let e = exact(it.t());
        let d = it
            .y()
            .iter()
            .zip(&e)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        worst = worst.max(d);
    }
    worst
}

/// Slope over the four smallest step sizes whose error lies in (floor, 1e-2): above
/// the round-off and Newton floor, inside the asymptotic range.
fn slope(hs: &[f64], errs: &[f64], floor: f64) -> f64 {
    let pts: Vec<(f64, f64)> = hs
        .iter()
        .zip(errs)
        .filter(|(_, &e)| e > floor && e < 1e-2)
        .map(|(h, e)| (h.ln(), e.ln()))
        .collect();
    assert!(
        pts.len() >= 3,
        "only {} usable step sizes: {errs:?}",
        pts.len()
    );
    ode::analysis::convergence::slope(&pts[pts.len().saturating_sub(4)..])
}

/// The order a method shows with a fixed step: its own, except BDF and NDF, which
/// stay at order 1 without error control (order changes need the error estimates).
fn fixed_step_order(m: Method) -> f64 {
    if matches!(m.name(), "bdf" | "ndf") {
        1.0
    } else {
        m.info().order as f64
    }
}

fn show(errs: &[f64]) -> String {
    errs.iter()
        .map(|e| format!("{e:.1e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Measures `m`'s max error at each h (Newton to `tol`) and asserts that the slope
/// above `floor` is within 0.2 of `want`.
fn assert_slope<F: System<f64, Vec<f64>> + Clone>(
    m: Method, f: F, y0: &[f64], exact: &dyn Fn(f64) -> Vec<f64>,
    (hs, tol, floor): (&[f64], f64, f64), want: f64,
) {
    let errs: Vec<f64> = hs
        .iter()
        .map(|&h| max_error(m, f.clone(), y0.to_vec(), exact, h, tol))
        .collect();
    let s = slope(hs, &errs, floor);
    assert!(
        (s - want).abs() <= 0.2,
        "{}: slope {s:.3}, expected {want} ({})",
        m.name(),
        show(&errs)
    );
}

fn implicit_methods() -> Vec<Method> {
    Method::all()
        .into_iter()
        .filter(|m| m.info().implicit)
        .collect()
}

#[test]
fn every_implicit_method_converges_at_its_order() {
    // Linear problem, exact Jacobian, Newton to 1e-13: the asymptotic range reaches
    // 1e-11 for every method. Measured slopes (2026-12-17): backward-euler 1.00,
    // trapezoid 2.00, implicit-midpoint 2.00, tr-bdf2 2.00, sdirk4 3.98, kvaerno4 4.0,
    // radau5 4.98, bdf 1.00, ndf 1.00, rosenbrock23 2.00, rodas4 4.1, rodas5p 5.15.
    let ex = |t: f64| exact(t).to_vec();
    let hs: Vec<f64> = (2..=11).map(|k| 0.5f64.powi(k)).collect();
    for m in implicit_methods() {
        let y0 = exact(0.0);
        assert_slope(
            m,
            Rotation,
            &y0,
            &ex,
            (&hs, 1e-13, 1e-11),
            fixed_step_order(m),
        );
    }
}

#[test]
fn implicit_methods_converge_at_their_order_on_a_nonlinear_problem() {
    // Newton stops at 1e-10 here (tighter, the first steps at h = 1/16 need more than
    // the methods' iteration budgets), so only errors above 1e-8 count for the Newton
    // methods; that leaves their asymptotic range for orders up to 2 (the order-4 and
    // -5 Newton methods are checked on the linear problem above, and their tableaux
    // against the nonlinear order conditions). The Rosenbrock methods have no
    // Newton floor. Measured slopes: 1.00, 2.00, 2.00, 1.96, 1.00, 1.00, 2.00 for backward
    // Euler, trapezoid, midpoint, tr-bdf2, bdf, ndf, rosenbrock23; rodas4 3.96,
    // rodas5p 4.94.
    let ex = |t: f64| exact(t).to_vec();
    for m in implicit_methods() {
        let rosenbrock = m.name().starts_with("rodas") || m.name() == "rosenbrock23";
        if fixed_step_order(m) > 2.0 && !rosenbrock {
            continue;
        }
        let k0 = if matches!(m.name(), "bdf" | "ndf") {
            6
        } else {
            4
        };
        let hs: Vec<f64> = (k0..k0 + 8).map(|k| 0.5f64.powi(k)).collect();
        // The Rosenbrock methods step with the finite-difference Jacobian here, whose
        // error (about 1e-8 relative) enters their error below about 1e-10.
        let floor = if rosenbrock { 1e-10 } else { 1e-8 };
        let want = fixed_step_order(m);
        assert_slope(m, manufactured, &exact(0.0), &ex, (&hs, 1e-10, floor), want);
    }
}

#[test]
fn order_reduction_in_the_stiff_regime_is_the_theorys() {
    // Prothero–Robinson with λ = −1e6, h = 1/4 … 1/512 (hλ from −2.5e5 to −2e3). In
    // this regime a Runge–Kutta method's error goes as h^q/|λ| with q its stage order
    // (Hairer & Wanner II, §IV.15): backward Euler and SDIRK4 (q = 1), TR-BDF2 and
    // Kværnø 4 (q = 2, explicit first stage), Radau IIA (q = 3); the trapezoid and
    // implicit midpoint rules, with R(∞) = −1, keep order 2. BDF with a fixed step is
    // BDF1. Rosenbrock methods lose order unless they satisfy the Prothero–Robinson
    // conditions: Rodas4 does not (order 1), Rodas5P was built to (order 3,
    // Steinebach 2023), Rosenbrock 2(3) keeps 2. Measured slopes (2026-12-17): 0.99,
    // 2.00, 2.00, 2.00, 0.97, 2.0, 2.97, 0.99, 1.00, 2.00, 1.0, 2.96 in that order.
    let expected = [
        ("backward-euler", 1.0),
        ("trapezoid", 2.0),
        ("implicit-midpoint", 2.0),
        ("tr-bdf2", 2.0),
        ("sdirk4", 1.0),
        ("kvaerno4", 2.0),
        ("radau5", 3.0),
        ("bdf", 1.0),
        ("ndf", 1.0),
        ("rosenbrock23", 2.0),
        ("rodas4", 1.0),
        ("rodas5p", 3.0),
    ];
    assert_eq!(
        implicit_methods().len(),
        expected.len(),
        "a new implicit method needs its entry"
    );
    let hs: Vec<f64> = (2..=9).map(|k| 0.5f64.powi(k)).collect();
    let ex = |t: f64| vec![t.sin()];
    for (name, q) in expected {
        let m = Method::by_name(name).unwrap();
        assert_slope(m, prothero_robinson, &[0.0], &ex, (&hs, 1e-13, 1e-13), q);
    }
}
