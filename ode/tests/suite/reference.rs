//! AREN (one period) and PLEI reach their published end values at rtol = atol = 1e-12.

use ode::{problems, solve, Method, Options};

#[test]
fn aren_and_plei_reach_their_reference_values() {
    for p in [problems::aren_problem(), problems::plei_problem()] {
        for name in ["dopri5", "tsit5", "vern7", "vern9", "dop853"] {
            let sol = solve(
                &mut ode::Problem::from_system(p.system(), p.t0, p.t1, p.y0.clone()),
                Method::by_name(name).unwrap(),
                &Options::tol(1e-12, 1e-12),
            )
            .unwrap();
            let err = p.error(&sol.y[0]).unwrap();
            assert!(err < 1e-7, "{} with {name}: error {err:e}", p.name);
            assert_eq!(*sol.t.last().unwrap(), p.t1);
        }
    }
}

#[test]
fn every_adaptive_explicit_method_reaches_its_measured_accuracy_on_aren() {
    // Explicit methods and auto; the implicit ones are tested on stiff problems
    // (tests/suite/stiff.rs), where their cost per step pays off. (method, rtol = atol,
    // bound): each bound is about 3× the error measured on 2026-12-17 (in brackets), so
    // that a method which loses an order or a digit fails. AREN's error is dominated by
    // the phase error around the close approaches, which is why rtol 1e-10 ends near
    // 1e-6 for the fifth-order pairs.
    let table = [
        ("heun-euler", 1e-8, 2.5e-4), // 7.96e-5
        ("bs3", 1e-8, 1.5e-3),        // 4.51e-4
        ("rkf45", 1e-10, 5e-5),       // 1.61e-5
        ("cash-karp", 1e-10, 1e-5),   // 3.24e-6
        ("dopri5", 1e-10, 7.5e-6),    // 2.42e-6
        ("tsit5", 1e-10, 2e-7),       // 5.86e-8
        ("vern7", 1e-10, 4e-7),       // 1.39e-7
        ("vern9", 1e-10, 2.5e-7),     // 7.74e-8
        ("dop853", 1e-10, 4e-6),      // 1.28e-6
        ("adams", 1e-10, 3e-5),       // 9.20e-6 (2026-12-25)
        ("auto", 1e-10, 7.5e-6),      // 2.42e-6 (dopri5 throughout: AREN is not stiff)
    ];
    let adaptive: Vec<&str> = Method::all()
        .into_iter()
        .filter(|m| m.is_adaptive() && !m.info().implicit)
        .map(|m| m.name())
        .collect();
    assert_eq!(
        adaptive,
        table.iter().map(|r| r.0).collect::<Vec<_>>(),
        "every adaptive explicit method has its row"
    );
    let p = problems::aren_problem();
    for (name, tol, bound) in table {
        let sol = solve(
            &mut ode::Problem::from_system(p.system(), p.t0, p.t1, p.y0.clone()),
            Method::by_name(name).unwrap(),
            &Options::tol(tol, tol),
        )
        .unwrap();
        let err = p.error(&sol.y[0]).unwrap();
        assert!(err < bound, "{name}: error {err:e}, bound {bound:e}");
    }
}

#[test]
fn every_controller_reaches_the_reference() {
    let p = problems::aren_problem();
    let mut steps = Vec::new();
    for ctl in [
        ode::Controller::I,
        ode::Controller::PI { beta: 0.04 },
        ode::Controller::H312,
    ] {
        let mut o = Options::tol(1e-10, 1e-10);
        o.control.controller = Some(ctl);
        let sol = solve(
            &mut ode::Problem::from_system(p.system(), p.t0, p.t1, p.y0.clone()),
            Method::by_name("dopri5").unwrap(),
            &o,
        )
        .unwrap();
        let err = p.error(&sol.y[0]).unwrap();
        // Measured 3.27e-6 (I), 2.42e-6 (PI), 3.27e-6 (H312).
        assert!(err < 1e-5, "{ctl:?}: error {err:e}");
        steps.push(sol.stats.steps);
    }
    // The choice takes effect: the three controllers do not walk the same steps.
    assert!(
        steps[0] != steps[1] && steps[1] != steps[2],
        "steps {steps:?}"
    );
}

/// The slope of log(error) against log(rtol) that error-per-step control predicts:
/// a method of order p whose estimate behaves as h^k takes h ∝ rtol^(1/k), so its
/// global error goes as rtol^(p/k).
fn predicted_slope(m: Method) -> f64 {
    match m.name() {
        // The estimate measures the method's own error (k = p + 1).
        "backward-euler" => 0.5,
        "tr-bdf2" | "rosenbrock23" => 2.0 / 3.0,
        // Hairer's RADAU5 replaces rtol by 0.1·rtol^(2/3) and controls with k = 4:
        // error ∝ (rtol^(2/3))^(5/4) = rtol^(5/6).
        "radau5" => 5.0 / 6.0,
        // Variable order 1–5, each with its own error estimate: k/(k + 1) between
        // 2/3 and 5/6 as the order climbs with the tolerance.
        "bdf" | "ndf" => 0.76,
        // Local extrapolation: the pair advances with order p and estimates the error
        // of its order-(p − 1) companion, k = p (DOP853's combined estimate too).
        _ => 1.0,
    }
}

#[test]
fn every_adaptive_method_is_tolerance_proportional() {
    // The damped oscillator (closed form) at rtol = 1e-4 … 1e-10, atol = rtol/100.
    // Measured slopes (2026-12-17), all within 0.2 of the prediction: 1.00 (heun-euler),
    // 1.00 (bs3), 1.01 (rkf45), 1.04 (cash-karp), 0.99 (dopri5), 1.07 (tsit5),
    // 1.03 (vern7), 0.98 (vern9), 0.99 (dop853), 0.50 (backward-euler), 1.00
    // (trapezoid), 1.00 (implicit-midpoint), 0.67 (tr-bdf2), 1.01 (sdirk4), 1.00
    // (kvaerno4), 0.82 (radau5), 0.76 (bdf), 0.76 (ndf), 0.67 (rosenbrock23), 1.00
    // (rodas4), 1.18 (rodas5p: its error falls faster than its estimate on this linear
    // problem), 0.99 (auto, dopri5 throughout).
    let p = problems::oscillator_problem();
    for m in Method::all().into_iter().filter(|m| m.is_adaptive()) {
        // Below order 3 the tightest tolerances take millions of steps.
        let tightest = if m.info().order <= 2 { 9 } else { 10 };
        let pts: Vec<(f64, f64)> = (4..=tightest)
            .map(|k| {
                let rtol = 10f64.powi(-k);
                let s = solve(
                    &mut ode::Problem::from_system(p.system(), p.t0, p.t1, p.y0.clone()),
                    m,
                    &Options::tol(rtol, rtol * 1e-2),
                )
                .unwrap_or_else(|f| panic!("{} at rtol {rtol:e}: {}", m.name(), f.error));
                (rtol.ln(), p.error(&s.y[0]).unwrap().ln())
            })
            .collect();
        let slope = ode::analysis::convergence::slope(&pts);
        let want = predicted_slope(m);
        assert!(
            (slope - want).abs() <= 0.2,
            "{}: error ∝ rtol^{slope:.3}, predicted {want:.3}",
            m.name()
        );
    }
}
