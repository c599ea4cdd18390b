//! Mass matrices and index-1 differential-algebraic systems: the Bari test set's DAEs
//! against their references, consistency of the start, and the methods that refuse.

use crate::stiff::run;
use ode::problem::Mass;
use ode::problems::{self, Reference};
use ode::{solve, ErrorKind, LinearSolver, Method, Options, Problem, SolveError};

/// Significant correct digits as the test set counts them: −log10 of the largest
/// relative error (with the problem's floor η for components near zero).
fn digits(p: &Reference, y: &[f64]) -> f64 {
    -p.error(y).unwrap().log10()
}

/// (problem, atol at rtol 1e-8): ROBER's y2 ~ 1e-5 needs a floor far below it.
fn dae_set() -> Vec<(Reference, f64)> {
    vec![
        (problems::rober_dae_problem(), 1e-14),
        (problems::chemakzo_problem(), 1e-12),
        (problems::transamp_problem(), 1e-12),
    ]
}

#[test]
fn the_three_daes_reach_their_references_at_rtol_1e8() {
    for (p, atol) in dae_set() {
        for (m, want) in [
            ("radau5", 6.0),
            ("bdf", 6.0),
            ("ndf", 6.0),
            ("rodas5p", 5.0),
        ] {
            let s = run(m, &p, 1e-8, atol).unwrap_or_else(|e| panic!("{m} on {}: {e}", p.name));
            let d = digits(&p, &s.y[0]);
            assert!(
                d >= want,
                "{m} on {}: {d:.2} correct digits, want {want}",
                p.name
            );
        }
    }
}

#[test]
fn tba_reaches_the_test_sets_three_outputs() {
    // The two-bit adding unit: 350 equations, a traced sparsity pattern, 63 pulse
    // corners as stops, and 16 capacitance-free node clusters whose current balances
    // stand in for one charge equation each. At rtol 1e-4 (atol η·rtol) radau5 1.1e-6,
    // bdf 6.1e-7, rodas5p 1.5e-6 against the test set's RADAU5 run at 1e-5, which is
    // itself 8e-7 from what every method converges to at tighter tolerances.
    let p = problems::tba_problem();
    for m in ["radau5", "bdf", "rodas5p"] {
        let o = Options::tol(1e-4, 1e-4 * p.eta).with_stops(p.stops.to_vec());
        let s = solve(&mut p.problem(), Method::by_name(m).unwrap(), &o)
            .unwrap_or_else(|e| panic!("{m} on tba: {}", e.error));
        let err = p.error(&s.y[0]).unwrap();
        assert!(err < 3e-6, "{m} on tba: error {err:e}");
    }
}

#[test]
fn bdf_restarts_tba_after_its_stops_at_rtol_1e10() {
    // After a stop the cluster charges (near 0, computed from terms of about 3) move by
    // rounding, 1e-15, at every Newton update: 1e-3 of bdf's tolerance at atol 1e-13,
    // but two such updates have a ratio near 1, which failed the divergence test at
    // every step size after the stop at 30 (on [0, 45]; which stop depends on the step
    // sequence, so on t1). With the rounding floor accepted, bdf and ndf agree with
    // radau5 at t = 45.
    let mut p = problems::tba_problem();
    p.t1 = 45.0;
    let stops: Vec<f64> = p.stops.iter().copied().filter(|&s| s < p.t1).collect();
    let o = Options::tol(1e-10, 1e-13).with_stops(stops);
    let end = |m: &str| {
        let s = solve(&mut p.problem(), Method::by_name(m).unwrap(), &o)
            .unwrap_or_else(|e| panic!("{m} on tba to 45: {}", e.error));
        s.y[0].clone()
    };
    let r = end("radau5");
    for m in ["bdf", "ndf"] {
        let y = end(m);
        let err = problems::relative_error(&y, &r, p.eta);
        assert!(err < 1e-7, "{m} against radau5 at t = 45: {err:e}");
    }
}

#[test]
fn rober_dae_keeps_its_conservation_law_to_rounding() {
    let p = problems::rober_dae_problem();
    for m in ["radau5", "bdf", "rodas5p", "rodas4"] {
        let s = solve(
            &mut p.problem(),
            Method::by_name(m).unwrap(),
            &Options::tol(1e-8, 1e-14).with_output(ode::Output::Steps),
        )
        .unwrap();
        let worst =
            s.y.iter()
                .map(|y| (y[0] + y[1] + y[2] - 1.0).abs())
                .fold(0.0, f64::max);
        assert!(worst <= 1e-12, "{m}: |y1 + y2 + y3 − 1| reaches {worst:e}");
    }
}

#[test]
fn a_dae_agrees_with_the_ode_it_reduces_to() {
    // ROBER as a DAE and as an ODE: the same solution (y3 = 1 − y1 − y2 exactly).
    let ode_ref = problems::rober40_problem();
    let dae = Reference {
        t1: 40.0,
        ..problems::rober_dae_problem()
    };
    for m in ["radau5", "bdf", "rodas5p"] {
        let a = run(m, &dae, 1e-10, 1e-16).unwrap();
        let err = ode_ref.error(&a.y[0]).unwrap();
        assert!(err < 1e-7, "{m}: the DAE misses ROBER at t = 40 by {err:e}");
    }
}

#[test]
fn a_regular_mass_matrix_scales_the_derivative() {
    // 2·x' = −2x is x' = −x: e^(−1) at t = 1, with a dense M and with sparse LUs.
    for (m, linear) in [
        (Mass::diagonal(&[2.0]).unwrap(), LinearSolver::Dense),
        (Mass::dense(1, &[2.0]).unwrap(), LinearSolver::Sparse),
    ] {
        for method in ["radau5", "bdf", "rodas5p", "rodas4", "auto"] {
            let mut p = Problem::new(
                |_t, x: &Vec<f64>, f: &mut Vec<f64>| f[0] = -2.0 * x[0],
                0.0,
                1.0,
                vec![1.0],
            )
            .mass(m.clone());
            let mut o = Options::tol(1e-10, 1e-12);
            o.linear = linear.clone();
            let s = solve(&mut p, Method::by_name(method).unwrap(), &o).unwrap();
            let err = (s.y[0][0] - (-1f64).exp()).abs();
            assert!(err < 1e-8, "{method} with {linear:?}: error {err:e}");
        }
    }
}

#[test]
fn sparse_lus_solve_a_dae_like_the_dense_one() {
    // CHEMAKZO with a declared dense pattern, factored by the sparse LU: the mass
    // matrix's pattern joins the Jacobian's there.
    let p = problems::chemakzo_problem();
    let mut o = Options::tol(1e-8, 1e-12);
    o.linear = LinearSolver::Sparse;
    for m in ["radau5", "bdf", "rodas5p"] {
        let s = solve(&mut p.problem(), Method::by_name(m).unwrap(), &o).unwrap();
        let d = digits(&p, &s.y[0]);
        assert!(d >= 6.0, "{m} with a sparse LU: {d:.2} digits");
    }
}

fn rober_dae_from(
    y0: Vec<f64>,
) -> Problem<'static, f64, Vec<f64>, impl ode::SecondOrder<f64, Vec<f64>>> {
    Problem::new(
        |_t, y: &Vec<f64>, f: &mut Vec<f64>| {
            f[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
            f[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] * y[1];
            f[2] = y[0] + y[1] + y[2] - 1.0;
        },
        0.0,
        40.0,
        y0,
    )
    .mass(Mass::diagonal(&[1.0, 1.0, 0.0]).unwrap())
}

#[test]
fn an_inconsistent_start_is_named_and_can_be_corrected() {
    // y3 = 0.2 breaks 0 = y1 + y2 + y3 − 1 by 0.2.
    let e = solve(
        &mut rober_dae_from(vec![1.0, 0.0, 0.2]),
        Method::by_name("radau5").unwrap(),
        &Options::tol(1e-8, 1e-12),
    )
    .unwrap_err()
    .error;
    assert_eq!(e.kind(), ErrorKind::BadInput);
    let text = e.to_string();
    assert!(
        matches!(e, SolveError::InconsistentInitial { .. })
            && text.contains("algebraic equation 0 (row 2")
            && text.contains("component 2 is off by about -2.000e-1"),
        "{text}"
    );
    let o = Options::tol(1e-8, 1e-12)
        .with_consistent_initialisation()
        .with_output(ode::Output::Steps);
    for m in ["radau5", "bdf", "rodas5p"] {
        let s = solve(
            &mut rober_dae_from(vec![1.0, 0.0, 0.2]),
            Method::by_name(m).unwrap(),
            &o,
        )
        .unwrap_or_else(|f| panic!("{m}: {}", f.error));
        // The start is corrected (y3 = 0) and the solution is ROBER's.
        assert!(
            s.y[0][2].abs() < 1e-14,
            "{m}: corrected y3 = {:e}",
            s.y[0][2]
        );
        let err = problems::rober40_problem()
            .error(s.y.last().unwrap())
            .unwrap();
        assert!(err < 1e-6, "{m}: error {err:e} after the correction");
    }
}

#[test]
fn a_nonlinear_algebraic_component_is_found_by_newton() {
    // x' = −x, 0 = z³ + z − x: from z = 0 the correction solves z³ + z = 1 at t = 0.
    let mut p = Problem::new(
        |_t, y: &Vec<f64>, f: &mut Vec<f64>| {
            f[0] = -y[0];
            f[1] = y[1].powi(3) + y[1] - y[0];
        },
        0.0,
        1.0,
        vec![1.0, 0.0],
    )
    .mass(Mass::diagonal(&[1.0, 0.0]).unwrap());
    let o = Options::tol(1e-10, 1e-12)
        .with_consistent_initialisation()
        .with_output(ode::Output::Steps);
    let s = solve(&mut p, Method::by_name("radau5").unwrap(), &o).unwrap();
    let z0 = s.y[0][1];
    assert!((z0.powi(3) + z0 - 1.0).abs() < 1e-12, "z(0) = {z0}");
    let (x1, z1) = (s.y.last().unwrap()[0], s.y.last().unwrap()[1]);
    assert!((x1 - (-1f64).exp()).abs() < 1e-9);
    assert!(
        (z1.powi(3) + z1 - x1).abs() < 1e-9,
        "z(1) = {z1} misses z³ + z = x"
    );
}

#[test]
fn a_higher_index_system_is_refused_at_the_start() {
    // x' = y, 0 = x − sin t: ∂g/∂y = 0, index 2.
    let mut p = Problem::new(
        |t: f64, y: &Vec<f64>, f: &mut Vec<f64>| {
            f[0] = y[1];
            f[1] = y[0] - t.sin();
        },
        0.0,
        1.0,
        vec![0.0, 1.0],
    )
    .mass(Mass::diagonal(&[1.0, 0.0]).unwrap());
    let e = solve(
        &mut p,
        Method::by_name("radau5").unwrap(),
        &Options::tol(1e-8, 1e-10),
    )
    .unwrap_err()
    .error;
    assert!(e.to_string().contains("not of index 1"), "{e}");
}

#[test]
fn methods_without_mass_matrices_refuse_one() {
    for (m, says) in [
        ("dopri5", "cannot solve a differential-algebraic system"),
        (
            "velocity-verlet",
            "cannot solve a differential-algebraic system",
        ),
        ("sdirk4", "does not take a mass matrix"),
        ("rosenbrock23", "does not take a mass matrix"),
    ] {
        let e = solve(
            &mut rober_dae_from(vec![1.0, 0.0, 0.0]),
            Method::by_name(m).unwrap(),
            &Options::tol(1e-6, 1e-10),
        );
        let Err(f) = e else {
            panic!("{m} took a singular mass matrix")
        };
        assert!(
            matches!(f.error, SolveError::Unsupported { .. }) && f.error.to_string().contains(says),
            "{m}: {}",
            f.error
        );
    }
    // A mass matrix of the wrong size.
    let mut p = Problem::new(
        |_t, _x: &Vec<f64>, f: &mut Vec<f64>| f[0] = 0.0,
        0.0,
        1.0,
        vec![1.0],
    )
    .mass(Mass::diagonal(&[1.0, 0.0]).unwrap());
    let e = solve(
        &mut p,
        Method::by_name("radau5").unwrap(),
        &Options::tol(1e-6, 1e-9),
    )
    .unwrap_err()
    .error;
    assert!(
        matches!(
            e,
            SolveError::DimensionMismatch {
                what: "mass matrix",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn an_event_that_moves_a_differential_component_drags_the_algebraic_one_along() {
    // x' = −x, 0 = z − x²; at x = 0.5 the event sets x back to 1: z must follow to 1,
    // and from there on z = x² again (x = e^(−(t − t_e)) after the event).
    for m in ["radau5", "bdf", "rodas5p"] {
        let mut p = Problem::new(
            |_t, y: &Vec<f64>, f: &mut Vec<f64>| {
                f[0] = -y[0];
                f[1] = y[1] - y[0] * y[0];
            },
            0.0,
            1.0,
            vec![1.0, 1.0],
        )
        .mass(Mass::diagonal(&[1.0, 0.0]).unwrap())
        .event(
            ode::Event::new(|_t, y: &Vec<f64>| y[0] - 0.5).action(|_t, y| {
                y[0] = 1.0;
                ode::EventAction::Continue
            }),
        );
        let s = solve(
            &mut p,
            Method::by_name(m).unwrap(),
            &Options::tol(1e-10, 1e-12),
        )
        .unwrap_or_else(|f| panic!("{m}: {}", f.error));
        let te = s.events[0].t;
        assert!((te - 2f64.ln()).abs() < 1e-8, "{m}: event at {te}");
        let y = &s.y[0];
        let x = (-(1.0 - te)).exp();
        assert!((y[0] - x).abs() < 1e-8, "{m}: x(1) = {}, want {x}", y[0]);
        assert!(
            (y[1] - x * x).abs() < 1e-8,
            "{m}: z(1) = {} misses x² = {}",
            y[1],
            x * x
        );
    }
}

#[test]
fn bdf_solves_rober_dae_below_the_algebraic_rounding_floor() {
    // At rtol 1e-11 and 1e-12 (atol 1e-17, 1e-18) the error scale of y3 = 1 − y1 − y2
    // early on (y3 ~ 1e-7) is below the 1e-16 its equation's rounding leaves; BDF
    // shrank its step to underflow at t ≈ 1e-6 until the algebraic components' scales
    // were floored at the state's rounding level. Errors now 1.9e-10 and 1.1e-11.
    let p = problems::rober_dae_problem();
    for m in ["bdf", "ndf"] {
        for rtol in [1e-11, 1e-12] {
            let s = run(m, &p, rtol, p.eta * rtol)
                .unwrap_or_else(|e| panic!("{m} at rtol {rtol:e}: {e}"));
            let err = p.error(&s.y[0]).unwrap();
            assert!(err < 1e3 * rtol, "{m} at rtol {rtol:e}: error {err:e}");
        }
    }
}
