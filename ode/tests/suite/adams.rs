//! The variable-order Adams method: accuracy and cost on PLEI against its reference,
//! stops (a restart at order 1), backward integration, and what it refuses; events in
//! `events.rs`.

use ode::problem::Mass;
use ode::{problems, solve, Method, Options, Problem, SolveError};

#[test]
fn adams_reaches_plei_at_its_measured_accuracy_and_cost() {
    // PLEI (seven bodies, t ∈ [0, 3]) at rtol = atol = 1e-12: measured 2026-12-25, error
    // 1.25e-9 with 3,297 f evaluations, level with vern9 at the same error (about 3,440,
    // between its 2,390 for 6.8e-8 and 3,568 for 7.5e-10). Bounds: 3× the error and 10%
    // over the count, so that a lost order or a worse order choice fails.
    let p = problems::plei_problem();
    let sol = solve(
        &mut Problem::from_system(p.system(), p.t0, p.t1, p.y0.clone()),
        Method::Adams,
        &Options::tol(1e-12, 1e-12),
    )
    .unwrap();
    let err = p.error(&sol.y[0]).unwrap();
    assert!(err < 4e-9, "error {err:e}");
    assert!(
        sol.stats.rhs_evals < 3_630,
        "{} evaluations",
        sol.stats.rhs_evals
    );
    // Two evaluations an attempt that passes, one for one that fails, one to start and
    // one for the starting step's estimate.
    assert_eq!(
        sol.stats.rhs_evals,
        2 * sol.stats.accepted + sol.stats.rejected + 2
    );
}

#[test]
fn adams_restarts_at_a_stop_where_f_jumps() {
    // x' = 1 before t = 1 and −1 after (written so that f at the stop itself is NaN):
    // x(2) = 0.
    let f = |t: f64, _x: &Vec<f64>, dx: &mut Vec<f64>| dx[0] = (1.0 - t) / (1.0 - t).abs();
    let o = Options::tol(1e-10, 1e-12).with_stops(vec![1.0]);
    let sol = solve(&mut Problem::new(f, 0.0, 2.0, vec![0.0]), Method::Adams, &o).unwrap();
    assert!(sol.y[0][0].abs() < 1e-12, "x(2) = {:e}", sol.y[0][0]);
}

#[test]
fn adams_integrates_backward_with_dense_output() {
    // The damped oscillator from its end back to its start, with output at 50 times
    // taken from the dense output: every one against the closed form.
    let p = problems::oscillator_problem();
    // x'' + 0.2x' + 4x = 0, x(0) = 1, x'(0) = 0: x = e^{αt}(cos βt − (α/β) sin βt).
    let (a, b) = (-0.1f64, (4.0f64 - 0.01).sqrt());
    let exact = |t: f64| {
        let (e, c, s) = ((a * t).exp(), (b * t).cos(), (b * t).sin());
        let x = e * (c - a / b * s);
        [x, a * x + e * b * (-s - a / b * c)]
    };
    let y1 = exact(p.t1).to_vec();
    let times: Vec<f64> = (0..=50)
        .map(|i| p.t1 + (p.t0 - p.t1) * i as f64 / 50.0)
        .collect();
    let o = Options::tol(1e-10, 1e-12).with_output(ode::Output::At(times.clone()));
    let sol = solve(
        &mut Problem::from_system(p.system(), p.t1, p.t0, y1),
        Method::Adams,
        &o,
    )
    .unwrap();
    assert_eq!(sol.t, times);
    for (t, y) in sol.t.iter().zip(&sol.y) {
        let want = exact(*t);
        for (a, b) in y.iter().zip(&want) {
            assert!((a - b).abs() < 1e-8, "t = {t}: {a} against {b}");
        }
    }
}

#[test]
fn adams_refuses_a_fixed_step_and_a_mass_matrix() {
    let f = |_t: f64, x: &Vec<f64>, dx: &mut Vec<f64>| dx[0] = -x[0];
    let p = || Problem::new(f, 0.0, 1.0, vec![1.0]);
    let mass = Mass::diagonal(&[2.0]).unwrap();
    for (mut p, o) in [
        (p(), Options::fixed(0.1)),
        (p().mass(mass), Options::default()),
    ] {
        let e = solve(&mut p, Method::Adams, &o).unwrap_err().error;
        assert!(
            matches!(
                e,
                SolveError::Unsupported {
                    method: "adams",
                    ..
                }
            ),
            "{e}"
        );
    }
}
