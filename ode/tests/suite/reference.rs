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
fn every_adaptive_method_solves_aren_loosely() {
    // Explicit methods and auto; the implicit ones are tested on stiff problems
    // (tests/suite/stiff.rs), where their cost per step pays off.
    for m in Method::all()
        .into_iter()
        .filter(|m| m.is_adaptive() && !m.info().implicit)
    {
        let p = problems::aren_problem();
        let tol = if m.info().order <= 3 { 1e-8 } else { 1e-10 };
        let sol = solve(
            m,
            p.system(),
            p.t0,
            p.y0.clone(),
            p.t1,
            &Options::tol(tol, tol),
            Output::End,
        )
        .unwrap();
        let err = p.error(&sol.y[0]).unwrap();
        assert!(err < 5e-2, "{}: error {err:e}", m.name());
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
        assert!(err < 1e-4, "{ctl:?}: error {err:e}");
        steps.push(sol.stats.steps);
    }
    // The choice takes effect: the three controllers do not walk the same steps.
    assert!(
        steps[0] != steps[1] && steps[1] != steps[2],
        "steps {steps:?}"
    );
}
