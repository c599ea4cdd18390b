//! Every bad input ends in a typed error that names what is wrong and where.

use ode::{solve, Atol, Method, Options, Output, SolveError};

fn run(
    f: impl FnMut(f64, &Vec<f64>, &mut Vec<f64>), y0: Vec<f64>, t1: f64, o: Options<f64>,
) -> SolveError {
    solve(
        &mut ode::Problem::from_system(f, 0.0, t1, y0),
        Method::by_name("dopri5").unwrap(),
        &o,
    )
    .unwrap_err()
    .error
}

/// The error of solving x' = -x, x(0) = 1 on [0, 1] with `method`.
fn decay_error(method: &str, o: Options<f64>, out: Output<f64>) -> SolveError {
    solve(
        &mut ode::Problem::from_system(decay, 0.0, 1.0, vec![1.0]),
        Method::by_name(method).unwrap(),
        &o.clone().with_output(out),
    )
    .unwrap_err()
    .error
}

fn decay(_t: f64, x: &Vec<f64>, d: &mut Vec<f64>) {
    for (d, x) in d.iter_mut().zip(x) {
        *d = -x;
    }
}

#[test]
fn bad_inputs_have_typed_errors() {
    assert_eq!(
        run(decay, vec![], 1.0, Options::default()),
        SolveError::EmptyState
    );
    let e = run(decay, vec![1.0, f64::NAN], 1.0, Options::default());
    assert!(matches!(e, SolveError::NonFiniteInitial { index: 1, .. }));
    assert!(e.to_string().contains("component 1"));
    let e = run(decay, vec![1.0], f64::INFINITY, Options::default());
    assert!(matches!(e, SolveError::NonFiniteSpan { .. }));
    let e = run(
        decay,
        vec![1.0, 2.0],
        1.0,
        Options::default().with_atol_vec(vec![1e-9]),
    );
    assert_eq!(
        e,
        SolveError::DimensionMismatch {
            what: "atol",
            expected: 2,
            found: 1
        }
    );
    assert!(e
        .to_string()
        .contains("atol has 1 components, the state has 2"));
    for rtol in [0.0, -1e-3, f64::NAN] {
        let e = run(decay, vec![1.0], 1.0, Options::tol(rtol, 1e-9));
        assert!(
            matches!(e, SolveError::InvalidOption { name: "rtol", .. }),
            "{e}"
        );
    }
    let e = run(decay, vec![1.0], 1.0, Options::tol(1e-6, -1.0));
    assert!(matches!(e, SolveError::InvalidOption { name: "atol", .. }));
    let mut o = Options::default();
    o.tol.atol = Atol::PerComponent(vec![f64::NAN]);
    assert!(matches!(
        run(decay, vec![1.0], 1.0, o),
        SolveError::InvalidOption { name: "atol", .. }
    ));
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let e = decay_error("rk4", Options::fixed(h), Output::End);
        assert!(
            matches!(e, SolveError::InvalidOption { name: "h", .. }),
            "h = {h}: {e}"
        );
    }
    // A step that cannot move t, and one that needs more than max_steps steps over
    // the span, for an explicit and an implicit fixed-step method: known up front.
    for m in ["rk4", "backward-euler"] {
        for (h, why) in [
            (1e-17, "too small to move t"),
            (
                1e-7,
                "needs 10000000 steps to cover the span, more than max_steps = 1000000",
            ),
        ] {
            let e = solve(
                &mut ode::Problem::from_system(decay, 1.0, 2.0, vec![1.0]),
                Method::by_name(m).unwrap(),
                &Options::fixed(h),
            )
            .unwrap_err()
            .error;
            assert!(
                matches!(
                    e,
                    SolveError::InvalidOption { name: "h", .. }
                        | SolveError::TooManyFixedSteps {
                            max_steps: 1_000_000,
                            ..
                        }
                ) && e.to_string().contains(why),
                "{m}, h = {h}: {e}"
            );
        }
    }
    let mut o = Options::fixed(1e-7);
    o.steps.max_steps = 10_000_000;
    assert!(solve(
        &mut ode::Problem::from_system(decay, 0.0, 1.0, vec![1.0]),
        Method::by_name("euler").unwrap(),
        &o
    )
    .is_ok());
    let e = decay_error("rk4", Options::default(), Output::End);
    assert!(matches!(e, SolveError::Unsupported { method: "rk4", .. }));
    assert!(matches!(
        Method::by_name("dopri6"),
        Err(SolveError::UnknownMethod { .. })
    ));
    let e = decay_error("dopri5", Options::default(), Output::At(vec![0.5, 0.2]));
    assert!(matches!(
        e,
        SolveError::InvalidOption {
            name: "output time",
            ..
        }
    ));
    // Output grids: more than 1e8 points is refused, also when the count is beyond
    // usize (it used to become zero points, i.e. only the ends); 11 points otherwise.
    for (t1, dt) in [(1.0, 1e-9), (1e300, 1e-300), (1.0, 0.0), (1.0, f64::NAN)] {
        assert!(
            matches!(
                Output::every(0.0, t1, dt),
                Err(SolveError::InvalidOption { name: "every", .. })
            ),
            "every({t1}, {dt})"
        );
    }
    match Output::every(0.0, 1.0, 0.1) {
        Ok(Output::At(ts)) => {
            assert_eq!(ts.len(), 11);
            assert_eq!((ts[0], ts[10]), (0.0, 1.0));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn non_finite_derivative_names_t() {
    let e = run(
        |_t, _x, d| d[0] = f64::NAN,
        vec![1.0],
        1.0,
        Options::default(),
    );
    assert_eq!(e, SolveError::NonFiniteDerivative { t: 0.0, index: 0 });
    // A derivative that turns NaN mid-run: the step shrinks onto the boundary, then fails there.
    let f = |t: f64, x: &Vec<f64>, d: &mut Vec<f64>| d[0] = if t > 0.5 { f64::NAN } else { -x[0] };
    match run(f, vec![1.0], 1.0, Options::default()) {
        SolveError::NonFiniteDerivative { t, .. } => assert!((t - 0.5).abs() < 1e-6, "t = {t}"),
        e => panic!("unexpected {e}"),
    }
}

/// Measured: 416 steps (2026-12-17).
const STEPS_BOUND: usize = 1000;

#[test]
fn finite_time_blow_up_ends_near_the_singularity() {
    // x' = x², x(0) = 1 blows up at t = 1.
    let mut p = ode::Problem::new(
        |_t: f64, x: &Vec<f64>, d: &mut Vec<f64>| d[0] = x[0] * x[0],
        0.0,
        2.0,
        vec![1.0],
    );
    let o = Options::default().with_output(Output::Steps);
    let fail = solve(&mut p, Method::by_name("dopri5").unwrap(), &o).unwrap_err();
    match fail.error {
        SolveError::StepSizeUnderflow { t, max_abs, .. } => {
            assert!((t - 1.0).abs() < 1e-6, "t = {t}");
            assert!(max_abs > 1e6);
        }
        e => panic!("unexpected {e}"),
    }
    assert!(fail.error.to_string().contains("blow up"));
    assert!(
        fail.partial.t.len() > 10,
        "the steps before the failure are kept"
    );
    // It gives up after a bounded number of steps rather than crawling towards t = 1.
    let steps = fail.partial.stats.steps;
    assert!(steps < STEPS_BOUND, "{steps} steps");
}

#[test]
fn max_steps_is_reported() {
    let mut o = Options::tol(1e-10, 1e-10);
    o.steps.max_steps = 10;
    let p = ode::problems::aren_problem();
    let e = solve(
        &mut ode::Problem::from_system(p.system(), 0.0, p.t1, p.y0.clone()),
        Method::by_name("dopri5").unwrap(),
        &o,
    )
    .unwrap_err()
    .error;
    match e {
        // Ten steps at rtol 1e-10 cover well under a tenth of AREN's 17.07.
        SolveError::MaxSteps { t, h, steps: 10 } => {
            assert!(h > 0.0 && h < 1.0 && t > 0.0 && t < 1.7, "t = {t}, h = {h}")
        }
        ref e => panic!("unexpected {e}"),
    }
    assert!(e.to_string().contains("maximum number of steps (10)"));
    assert!(e.to_string().contains("with steps of h = "), "{e}");
    // The step reported is the one it would have tried: within h_max.
    let mut o = Options::tol(1e-6, 1e-6);
    o.steps.max_steps = 50;
    o.steps.h_max = Some(1e-3);
    let fail = solve(
        &mut ode::Problem::new(
            |_t: f64, _x: &Vec<f64>, d: &mut Vec<f64>| d[0] = 1.0,
            0.0,
            1.0,
            vec![0.0],
        ),
        Method::by_name("dopri5").unwrap(),
        &o,
    )
    .unwrap_err();
    match fail.error {
        SolveError::MaxSteps { h, steps: 50, .. } => assert_eq!(h, 1e-3),
        ref e => panic!("unexpected {e}"),
    }
}

#[test]
fn fixed_step_instability_is_a_typed_error() {
    let f = |_t: f64, x: &Vec<f64>, d: &mut Vec<f64>| d[0] = -1e3 * x[0];
    let e = solve(
        &mut ode::Problem::from_system(f, 0.0, 1000.0, vec![1.0]),
        Method::by_name("euler").unwrap(),
        &Options::fixed(1.0),
    )
    .unwrap_err()
    .error;
    assert!(matches!(e, SolveError::NonFiniteState { .. }), "{e}");
    assert!(e.to_string().contains("stability"));
}

#[test]
fn output_every_covers_the_span_and_refuses_a_bad_interval() {
    // Every(dt) is the times of Output::every over the problem's own span, forwards and
    // backwards, with the same values.
    for (t0, t1) in [(0.0, 1.0), (1.0, 0.0)] {
        let go = |out: Output<f64>| {
            let mut p = ode::Problem::from_system(decay, t0, t1, vec![1.0]);
            solve(
                &mut p,
                Method::by_name("dopri5").unwrap(),
                &Options::default().with_output(out),
            )
            .unwrap()
        };
        let every = go(Output::Every(0.25));
        let explicit = go(Output::every(t0, t1, 0.25).unwrap());
        assert_eq!(every.t, explicit.t);
        assert_eq!(every.y, explicit.y);
        assert_eq!(every.t.len(), 5);
        assert_eq!((every.t[0], every.t[4]), (t0, t1));
    }
    for dt in [0.0, -1.0, f64::NAN, 1e-12] {
        let e = decay_error("dopri5", Options::default(), Output::Every(dt));
        assert!(
            matches!(e, SolveError::InvalidOption { name: "every", .. }),
            "dt = {dt}: {e}"
        );
    }
}

#[test]
fn an_undefined_error_scale_and_an_impossible_h_min_are_bad_input() {
    // atol 0 and x(0) = 0 in component 1: atol + rtol·|x| is 0 there.
    for method in ["dopri5", "adams", "radau5", "bdf", "rodas5p"] {
        let mut o = Options::default();
        o.tol.atol = Atol::PerComponent(vec![1e-9, 0.0]);
        let e = solve(
            &mut ode::Problem::from_system(decay, 0.0, 1.0, vec![1.0, 0.0]),
            Method::by_name(method).unwrap(),
            &o,
        )
        .unwrap_err()
        .error;
        assert!(
            matches!(e, SolveError::ZeroErrorScale { index: 1 }),
            "{method}: {e}"
        );
        assert_eq!(e.kind(), ode::ErrorKind::BadInput);
    }
    // A fixed step does not weigh errors: atol 0 is fine there.
    let mut o = Options::default();
    o.tol.atol = Atol::Scalar(0.0);
    o.steps.h = Some(0.1);
    let y = solve(
        &mut ode::Problem::from_system(decay, 0.0, 1.0, vec![0.0]),
        Method::by_name("rk4").unwrap(),
        &o,
    )
    .unwrap();
    assert_eq!(y.y.last().unwrap()[0], 0.0);
    // h_min beyond the span: said as such, not as a blow-up.
    let mut o = Options::default();
    o.steps.h_min = 2.0;
    let e = decay_error("dopri5", o, Output::End);
    assert!(
        matches!(e, SolveError::InvalidOption { name: "h_min", .. }),
        "{e}"
    );
    // h_min reached inside the span: the message names it.
    let mut o = Options::default();
    o.steps.h_min = 1e-3;
    o.tol.rtol = 1e-12;
    o.tol.atol = Atol::Scalar(1e-14);
    let e = run(|_t, x, d| d[0] = -1e4 * x[0], vec![1.0], 1.0, o);
    let text = e.to_string();
    assert!(matches!(e, SolveError::StepSizeUnderflow { .. }), "{e}");
    assert!(
        text.contains("below h_min = 0.001") && !text.contains("blow up"),
        "{text}"
    );
}
