//! AREN (one period) and PLEI reach their published end values at rtol = atol = 1e-12.

use ode::{problems, solve, Method, Options, Output};

#[test]
fn aren_and_plei_reach_their_reference_values() {
    for p in [problems::aren_problem(), problems::plei_problem()] {
        for name in ["dopri5", "tsit5", "vern7", "vern9", "dop853"] {
            let sol = solve(
                Method::by_name(name).unwrap(),
                p.system(),
                p.t0,
                p.y0.clone(),
                p.t1,
                &Options::tol(1e-12, 1e-12),
                Output::End,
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
            Method::by_name(name).unwrap(),
            p.system(),
            p.t0,
            p.y0.clone(),
            p.t1,
            &Options::tol(tol, tol),
            Output::End,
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
        o.controller = Some(ctl);
        let sol = solve(
            Method::by_name("dopri5").unwrap(),
            p.system(),
            p.t0,
            p.y0.clone(),
            p.t1,
            &o,
            Output::End,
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
