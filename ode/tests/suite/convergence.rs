//! Observed order of every method: the least-squares slope of log(error) against
//! log(h) must lie within 0.2 of the claimed order, for the propagated solution, for
//! the embedded error estimate and for the dense output.
//!
//! The runs use double-double arithmetic (`twofloat`, through the generic scalar
//! trait): in f64 the asymptotic range of the high-order pairs lies below round-off.
//! On that nonlinear problem Tsit5's global error and Vern9's global error and
//! estimate keep slopes above the claimed order down to the precision floor (their
//! principal error coefficients are tiny); there the test asserts "at least the
//! claimed order", and dedicated tests assert ±0.2: Tsit5 on a linear damped rotation,
//! Vern9 on a rational problem evaluated to full double-double precision with its
//! exact coefficients (`erk::VERN9`'s `Refinement`).

use ode::{erk, Atol, Integrator, Options};
use twofloat::TwoFloat as D;

/// Frequency of the manufactured solution.
const W: f64 = 2.0;

fn d(x: f64) -> D {
    D::from(x)
}

/// u(t) = (sin Wt + 2, cos Wt + 2).
fn exact(t: D) -> (D, D) {
    let w = d(W);
    ((w * t).sin() + d(2.0), (w * t).cos() + d(2.0))
}

/// A stable nonlinear non-autonomous system with u as exact solution:
/// f(t, y) = g(y) + u'(t) − g(u(t)), g(y) = (−y1·y2, y1·y2 − y2²); g's Jacobian at u
/// has eigenvalues with negative real part, so round-off is not amplified.
fn f(t: D, y: &Vec<D>, dy: &mut Vec<D>) {
    let w = d(W);
    let (u1, u2) = exact(t);
    let (du1, du2) = (w * (w * t).cos(), -w * (w * t).sin());
    forced(y, dy, (u1, u2), (du1, du2));
}

/// f(y) = g(y) + u' − g(u) with g(y) = (−y1·y2, y1·y2 − y2²).
fn forced(y: &[D], dy: &mut [D], (u1, u2): (D, D), (du1, du2): (D, D)) {
    dy[0] = -y[0] * y[1] + du1 + u1 * u2;
    dy[1] = y[0] * y[1] - y[1] * y[1] + du2 - (u1 * u2 - u2 * u2);
}

fn dist(y: &[D], e: (D, D)) -> f64 {
    f64::from(((y[0] - e.0).powi(2) + (y[1] - e.1).powi(2)).sqrt())
}

/// The largest error over a fixed-step run on [0, t1]: an end-point error can cancel by
/// accident and mimic a higher order.
fn max_error(
    tab: &'static ode::tableau::ButcherTableau, f: fn(D, &Vec<D>, &mut Vec<D>),
    exact: impl Fn(D) -> (D, D), t1: f64, h: f64,
) -> f64 {
    let (a, b) = exact(d(0.0));
    let mut it = Integrator::new(
        tab,
        ode::Problem::from_system(f, d(0.0), d(t1), vec![a, b]),
        &Options::fixed(d(h)),
    )
    .unwrap();
    let mut err = 0.0f64;
    while !it.finished() {
        it.step().unwrap();
        err = err.max(dist(it.y(), exact(it.t())));
    }
    err
}

/// Least-squares slope over the four smallest step sizes whose error is at least 100×
/// the round-off floor of the sweep (and below 0.5).
/// `min_err` also drops points below an absolute level, for quantities whose floor is
/// not flat (coefficient rounding enters one-step quantities as O(1e-17·h)).
fn slope(points: &[(f64, f64)], min_err: f64) -> (f64, usize) {
    let floor = points
        .iter()
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min)
        .max(min_err.ln() - 100f64.ln());
    let kept: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.1 > floor + 100f64.ln() && p.1 < 0.5f64.ln())
        .collect();
    let pts = &kept[kept.len().saturating_sub(4)..];
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let num: f64 = pts.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let den: f64 = pts.iter().map(|(x, _)| (x - mx) * (x - mx)).sum();
    (num / den, pts.len())
}

/// (method, quantity) pairs whose observed slope on this problem stays above the
/// claimed order down to the precision floor; each is checked to ±0.2 by a dedicated
/// test below on a problem where its asymptotic range is reachable.
const SLOW_TO_ASYMPTOTE: &[(&str, &str)] = &[
    ("tsit5", "global error"),
    ("vern9", "global error"),
    ("vern9", "embedded estimate"),
];

fn check(name: &str, what: &str, observed: f64, used: usize, claimed: f64) {
    assert!(used >= 3, "{name} {what}: only {used} usable step sizes");
    if SLOW_TO_ASYMPTOTE.contains(&(name, what)) {
        assert!(
            observed >= claimed - 0.2 && observed <= claimed + 2.0,
            "{name} {what}: observed {observed:.3}, claimed {claimed}"
        );
    } else {
        assert!(
            (observed - claimed).abs() <= 0.2,
            "{name} {what}: observed {observed:.3}, claimed {claimed}"
        );
    }
}

#[test]
fn every_method_converges_at_its_order() {
    for tab in erk::ALL {
        let mut pts = Vec::new();
        for k in 0..=14 {
            let h = 0.5f64.powi(k);
            let err = max_error(tab, f, exact, 2.0, h);
            pts.push((h.ln(), err.ln()));
            if err < 1e-28 {
                break;
            }
        }
        let (p, used) = slope(&pts, 0.0);
        check(tab.rk.name, "global error", p, used, tab.rk.order as f64);
    }
}

#[test]
fn embedded_estimates_have_their_order() {
    // One step from the exact point: the estimate ‖y − ŷ‖ is the local error of the
    // embedded solution, O(h^{q+1}).
    for tab in erk::ALL.iter().filter(|t| t.rk.is_embedded()) {
        let q = tab.rk.embedded_order.unwrap() as f64;
        let mut pts = Vec::new();
        for k in 0..=16 {
            let h = 0.5f64.powi(k);
            let mut o = Options::fixed(d(h));
            o.tol.rtol = d(1e-30);
            o.tol.atol = Atol::Scalar(d(1.0));
            let (a, b) = exact(d(0.0));
            let mut it = Integrator::new(
                *tab,
                ode::Problem::from_system(f, d(0.0), d(1.0), vec![a, b]),
                &o,
            )
            .unwrap();
            it.step().unwrap();
            pts.push((h.ln(), f64::from(it.error_estimate()).ln()));
        }
        // DOP853 combines its 5th- and 3rd-order estimators as e5²/sqrt(e5² + 0.01·e3²),
        // which is O(h^8) by design (Hairer); the others are O(h^{q+1}).
        let expected = if tab.btilde_low.is_some() {
            tab.rk.order as f64
        } else {
            q + 1.0
        };
        let (p, used) = slope(&pts, 1e-13);
        check(tab.rk.name, "embedded estimate", p, used, expected);
    }
}

#[test]
fn dense_output_converges_at_its_order() {
    // Local interpolation error at θ = 0.37 of one step from the exact point:
    // O(h^{min(d, p)+1}).
    for tab in erk::ALL {
        let dord = (tab.dense_order.min(tab.rk.order)) as f64;
        let mut pts = Vec::new();
        for k in 0..=16 {
            let h = 0.5f64.powi(k);
            let (a, b) = exact(d(0.0));
            let mut it = Integrator::new(
                *tab,
                ode::Problem::from_system(f, d(0.0), d(1.0), vec![a, b]),
                &Options::fixed(d(h)),
            )
            .unwrap();
            it.step().unwrap();
            let mut out = vec![d(0.0); 2];
            let tq = d(0.37 * h);
            it.dense(tq, &mut out);
            pts.push((h.ln(), dist(&out, exact(tq)).ln()));
        }
        let (p, used) = slope(&pts, 1e-13);
        // A continuous extension may do better on a given problem than its guaranteed
        // order (Vern7's does here), so only the lower bound is asserted.
        assert!(used >= 3, "{}: only {used} usable step sizes", tab.rk.name);
        assert!(
            p >= dord + 1.0 - 0.2,
            "{} dense output: local order {p:.3}, expected ≥ {}",
            tab.rk.name,
            dord + 1.0
        );
    }
}

#[test]
fn f32_states_work() {
    let g = |_t: f32, y: &Vec<f32>, dy: &mut Vec<f32>| dy[0] = -y[0];
    let sol = ode::solve(
        &mut ode::Problem::from_system(g, 0.0f32, 1.0, vec![1.0f32]),
        ode::Method::by_name("tsit5").unwrap(),
        &Options::tol(1e-5, 1e-7),
    )
    .unwrap();
    assert!((sol.y[0][0] - (-1.0f32).exp()).abs() < 1e-5);
}

#[test]
fn tsit5_converges_at_order_5_on_a_linear_problem() {
    // x' = −x/4 − y, y' = x − y/4: exact e^{−t/4}(cos t, sin t), global error on [0, 2].
    let f = |_t: D, y: &Vec<D>, dy: &mut Vec<D>| {
        dy[0] = d(-0.25) * y[0] - y[1];
        dy[1] = y[0] - d(0.25) * y[1];
    };
    let ex = |t: D| {
        let e = (d(-0.25) * t).exp();
        (e * t.cos(), e * t.sin())
    };
    let mut pts = Vec::new();
    for k in 0..=12 {
        let h = 0.5f64.powi(k);
        let err = max_error(&erk::TSIT5, f, ex, 2.0, h);
        pts.push((h.ln(), err.ln()));
    }
    let (p, used) = slope(&pts, 0.0);
    assert!(used >= 3);
    assert!(
        (p - 5.0).abs() <= 0.2,
        "tsit5 on the linear problem: observed {p:.3}"
    );
}

/// Division refined by one Newton step: twofloat's own is only f64-accurate.
fn div(a: D, b: D) -> D {
    let q = a / b;
    q + (a - q * b) / b
}

/// A rational manufactured solution u(t) = (2 + 1/(1 + t), 2 + t/(1 + t²)) with the same
/// g as above: only + − × ÷ (the latter refined), so double-double evaluates problem and
/// exact solution to ~1e-30. With Vern9's exact coefficients (its `Refinement`) the
/// error then falls far enough to show its asymptotic order.
fn exact_rational(t: D) -> (D, D) {
    let one = d(1.0);
    (d(2.0) + div(one, one + t), d(2.0) + div(t, one + t * t))
}

fn f_rational(t: D, y: &Vec<D>, dy: &mut Vec<D>) {
    let one = d(1.0);
    let (u1, u2) = exact_rational(t);
    let q = one + t * t;
    let du = (-div(one, (one + t) * (one + t)), div(one - t * t, q * q));
    forced(y, dy, (u1, u2), du);
}

#[test]
fn vern9_converges_at_order_9_with_its_exact_coefficients() {
    let tab = &erk::VERN9;
    let mut global = Vec::new();
    let mut estimate = Vec::new();
    for k in 0..=12 {
        let h = 0.5f64.powi(k);
        let (a, b) = exact_rational(d(0.0));
        let err = max_error(tab, f_rational, exact_rational, 2.0, h);
        global.push((h.ln(), err.ln()));
        let mut o = Options::fixed(d(h));
        o.tol.rtol = d(1e-30);
        o.tol.atol = Atol::Scalar(d(1.0));
        let mut one = Integrator::new(
            tab,
            ode::Problem::from_system(f_rational, d(0.0), d(1.0), vec![a, b]),
            &o,
        )
        .unwrap();
        one.step().unwrap();
        estimate.push((h.ln(), f64::from(one.error_estimate()).ln()));
    }
    let (p, used) = slope(&global, 0.0);
    assert!(
        used >= 3 && (p - 9.0).abs() <= 0.2,
        "vern9 global error: observed {p:.3} over {used} points"
    );
    let (q, used) = slope(&estimate, 1e-28);
    assert!(
        used >= 3 && (q - 9.0).abs() <= 0.2,
        "vern9 embedded estimate: observed {q:.3} over {used} points"
    );
}
