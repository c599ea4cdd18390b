//! The machinery under the implicit methods: their dense output, the sparse LU and the
//! coloured finite-difference Jacobian, Newton's failures as typed errors, and the
//! checks of a setup.

use crate::stiff::run;
use ode::problems::{self, Reference};
use ode::{solve, Method, Options, Output, SolveError, System};

#[test]
fn dense_output_of_stiff_methods_matches_the_solution() {
    // y' = −50(y − cos t): stiff, smooth; compare dense output mid-step with a tight run.
    let f = |t: f64, y: &Vec<f64>, dy: &mut Vec<f64>| dy[0] = -50.0 * (y[0] - t.cos());
    let exact = |t: f64| {
        // y = (2500 cos t + 50 sin t)/2501 + c e^{−50t}, y(0) = 0.
        let c = -2500.0 / 2501.0;
        (2500.0 * t.cos() + 50.0 * t.sin()) / 2501.0 + c * (-50.0 * t).exp()
    };
    let ts: Vec<f64> = (1..40).map(|i| 0.05 * i as f64 + 0.013).collect();
    for m in [
        "radau5",
        "bdf",
        "rodas5p",
        "rodas4",
        "rosenbrock23",
        "kvaerno4",
        "tr-bdf2",
    ] {
        let s = solve(
            &mut ode::Problem::from_system(f, 0.0, 2.0, vec![0.0]),
            Method::by_name(m).unwrap(),
            &Options::tol(1e-8, 1e-10).with_output(Output::At(ts.clone())),
        )
        .unwrap();
        let worst =
            s.t.iter()
                .zip(&s.y)
                .map(|(&t, y)| (y[0] - exact(t)).abs())
                .fold(0.0, f64::max);
        // Own continuous extensions (order ≥ 3 with y', collocation, BDF polynomial) vs
        // cubic Hermite (kvaerno4, tr-bdf2) and ode23s' second-order interpolant.
        let tol = match m {
            "kvaerno4" | "tr-bdf2" => 1e-4,
            "rosenbrock23" => 1e-5,
            _ => 1e-6,
        };
        assert!(worst < tol, "{m}: dense output off by {worst:e}");
    }
}

#[test]
fn sparse_path_solves_bruss2d_and_agrees_with_dense() {
    let p = problems::bruss2d_problem(16).unwrap();
    let bruss = |m: &str, linear| {
        let mut o = Options::tol(1e-6, 1e-6);
        o.linear = linear;
        solve(
            &mut ode::Problem::from_system(p.full_system(), 0.0, 1.0, p.y0.clone()),
            Method::by_name(m).unwrap(),
            &o,
        )
        .unwrap()
    };
    let s = bruss("bdf", ode::LinearSolver::Sparse);
    let err = p.error(&s.y[0]).unwrap();
    assert!(err < 1e-5, "sparse bdf error {err:e}");
    // One analytic sparse Jacobian evaluation, no finite-difference columns.
    assert!(
        s.stats.rhs_evals < 2 * s.stats.newton_iters + 10,
        "{:?}",
        s.stats
    );
    let d = bruss("bdf", ode::LinearSolver::Dense);
    let diff = problems::relative_error(&s.y[0], &d.y[0], 1.0);
    assert!(diff < 1e-9, "sparse vs dense LU: {diff:e}");
    // The other users of the sparse LU: radau5 (its complex factorisation too),
    // rodas5p (one LU per step, no Newton) and sdirk4, against the reference
    // (measured at rtol 1e-6: 2.6e-8, 4.6e-7, 3.5e-7).
    for (m, bound) in [("radau5", 1e-6), ("rodas5p", 2e-6), ("sdirk4", 2e-6)] {
        let err = p.error(&bruss(m, ode::LinearSolver::Sparse).y[0]).unwrap();
        assert!(err < bound, "sparse {m} error {err:e}");
    }
}

/// BRUSS2D without its analytic Jacobian: the coloured finite differences need one f
/// evaluation per colour, not one per column.
#[test]
fn coloured_finite_differences_cost_one_evaluation_per_colour() {
    struct NoJac(Reference);
    impl System<f64, Vec<f64>> for NoJac {
        fn rhs(&mut self, t: f64, x: &Vec<f64>, dx: &mut Vec<f64>) {
            self.0.f(t, x, dx)
        }
        fn sparsity(&self) -> Option<ode::Sparsity> {
            self.0.sparsity.map(|f| f())
        }
    }
    let p = problems::bruss2d_problem(16).unwrap();
    let pattern = (p.sparsity.unwrap())();
    let (_, colours) = pattern.colouring();
    assert!(
        colours <= 12,
        "{colours} colours for a 5-point stencil plus coupling"
    );
    let mut o = Options::tol(1e-6, 1e-6);
    o.linear = ode::LinearSolver::Sparse;
    let y0 = p.y0.clone();
    let s = solve(
        &mut ode::Problem::from_system(NoJac(p.clone()), 0.0, 1.0, y0),
        Method::by_name("bdf").unwrap(),
        &o,
    )
    .unwrap();
    assert!(p.error(&s.y[0]).unwrap() < 1e-5);
    let fd_evals = s.stats.rhs_evals - s.stats.newton_iters;
    assert!(
        fd_evals <= s.stats.jac_evals * (colours + 1) + 5,
        "{:?} with {colours} colours",
        s.stats
    );
}

// ---------------------------------------------------------------- bad input

struct Custom<F: FnMut(f64, &Vec<f64>, &mut Vec<f64>), J: FnMut(&mut [f64])>(F, J);
impl<F: FnMut(f64, &Vec<f64>, &mut Vec<f64>), J: FnMut(&mut [f64])> System<f64, Vec<f64>>
    for Custom<F, J>
{
    fn rhs(&mut self, t: f64, x: &Vec<f64>, dx: &mut Vec<f64>) {
        (self.0)(t, x, dx)
    }
    fn jacobian(&mut self, _t: f64, _x: &Vec<f64>, jac: &mut [f64]) -> bool {
        (self.1)(jac);
        true
    }
}

fn decay2(_t: f64, x: &Vec<f64>, dx: &mut Vec<f64>) {
    dx[0] = -x[0];
    dx[1] = -x[1];
}

#[test]
fn nan_jacobian_ends_with_a_typed_error_naming_t() {
    for m in ["radau5", "bdf", "rodas5p", "kvaerno4", "rosenbrock23"] {
        let sys = Custom(decay2, |j: &mut [f64]| {
            j.iter_mut().for_each(|v| *v = f64::NAN)
        });
        let e = solve(
            &mut ode::Problem::from_system(sys, 0.0, 1.0, vec![1.0, 1.0]),
            Method::by_name(m).unwrap(),
            &Options::default(),
        )
        .unwrap_err();
        match e.error {
            SolveError::NonFiniteJacobian { t, row, col } => {
                assert_eq!((t, row, col), (0.0, 0, 0), "{m}");
            }
            other => panic!("{m}: {other:?}"),
        }
        assert!(e
            .error
            .to_string()
            .contains("Jacobian is not finite at t = 0"));
    }
}

#[test]
fn singular_iteration_matrix_ends_with_a_typed_error() {
    // A rank-one Jacobian of size 1e300 swamps the shift c·I in floating point, so
    // c·I − J is numerically singular for every step size.
    for m in ["radau5", "bdf", "rodas5p", "kvaerno4"] {
        let sys = Custom(decay2, |j: &mut [f64]| {
            j.iter_mut().for_each(|v| *v = 1e300)
        });
        let e = solve(
            &mut ode::Problem::from_system(sys, 0.0, 1.0, vec![1.0, 1.0]),
            Method::by_name(m).unwrap(),
            &Options::default(),
        )
        .unwrap_err();
        match &e.error {
            SolveError::ImplicitSolveFailed { t, cause, .. } => {
                assert_eq!(*t, 0.0, "{m}");
                assert!(cause.contains("singular"), "{m}: {cause}");
            }
            other => panic!("{m}: {other:?}"),
        }
    }
}

#[test]
fn newton_without_a_solution_ends_with_a_typed_error() {
    // x' = −sign(x) with x(0) = 0 (sign(0) = +1): the implicit stage equation
    // z + hγ·sign(z) = 0 has no solution for any h, so Newton cannot converge.
    let f = |_t: f64, x: &Vec<f64>, dx: &mut Vec<f64>| dx[0] = if x[0] >= 0.0 { -1.0 } else { 1.0 };
    for m in ["radau5", "bdf", "kvaerno4", "backward-euler"] {
        // atol far below any iterate: "converged" must mean relatively converged.
        let o = Options::tol(1e-6, 1e-300);
        let e = solve(
            &mut ode::Problem::from_system(f, 0.0, 1.0, vec![0.0]),
            Method::by_name(m).unwrap(),
            &o,
        )
        .unwrap_err();
        match &e.error {
            SolveError::ImplicitSolveFailed { t, cause, .. } => {
                assert!(*t < 1e-3, "{m}: failed late, at {t}");
                assert!(
                    cause.contains("Newton") || cause.contains("singular"),
                    "{m}: {cause}"
                );
            }
            other => panic!("{m}: {other:?}"),
        }
    }
}

#[test]
fn implicit_methods_reject_bad_setups() {
    let m = Method::by_name("radau5").unwrap();
    assert!(matches!(
        solve(
            &mut ode::Problem::from_system(decay2, 0.0, 1.0, vec![]),
            m,
            &Options::default()
        )
        .unwrap_err()
        .error,
        SolveError::EmptyState
    ));
    assert!(matches!(
        solve(
            &mut ode::Problem::from_system(decay2, 0.0, 1.0, vec![f64::NAN, 1.0]),
            m,
            &Options::default()
        )
        .unwrap_err()
        .error,
        SolveError::NonFiniteInitial { index: 0, .. }
    ));
    assert!(matches!(
        solve(
            &mut ode::Problem::from_system(decay2, 0.0, 1.0, vec![1.0, 1.0]),
            m,
            &Options::tol(-1.0, 1e-6)
        )
        .unwrap_err()
        .error,
        SolveError::InvalidOption { name: "rtol", .. }
    ));
    assert!(matches!(
        solve(
            &mut ode::Problem::from_system(decay2, 0.0, 1.0, vec![1.0, 1.0]),
            Method::Auto,
            &Options::fixed(0.1)
        )
        .unwrap_err()
        .error,
        SolveError::Unsupported { method: "auto", .. }
    ));
    // A sparsity pattern of the wrong size.
    struct Bad;
    impl System<f64, Vec<f64>> for Bad {
        fn rhs(&mut self, _t: f64, x: &Vec<f64>, dx: &mut Vec<f64>) {
            dx.copy_from_slice(x)
        }
        fn sparsity(&self) -> Option<ode::Sparsity> {
            ode::Sparsity::from_entries(3, &[(0, 0)]).ok()
        }
    }
    assert!(matches!(
        solve(
            &mut ode::Problem::from_system(Bad, 0.0, 1.0, vec![1.0, 1.0]),
            m,
            &Options::default()
        )
        .unwrap_err()
        .error,
        SolveError::DimensionMismatch {
            what: "Jacobian sparsity pattern",
            ..
        }
    ));
}

#[test]
fn newton_takes_few_updates_once_h_and_the_matrix_settle() {
    // BDF carries its Newton rate from step to step, so a step whose h and iteration
    // matrix are unchanged converges on one update; the DIRK methods refresh a
    // Jacobian that contracts slowly and start each stage from the previous stage's
    // k. Before these, BDF took ~3 updates a step and the DIRKs 5–6 a stage
    // (newton_iters per attempted step / implicit stages); with the refresh but
    // starting from the previous stage value, 3.71 (tr-bdf2) and 3.63 (kvaerno4).
    for (m, p, rtol, stages, bound) in [
        ("bdf", problems::hires_problem(), 1e-8, 1.0, 2.2),
        ("bdf", problems::rober_problem(), 1e-8, 1.0, 2.2),
        ("ndf", problems::vdpol_problem(), 1e-8, 1.0, 2.2),
        ("tr-bdf2", problems::rober_problem(), 1e-6, 2.0, 3.2),
        ("kvaerno4", problems::hires_problem(), 1e-6, 4.0, 3.45),
    ] {
        let s = run(m, &p, rtol, rtol * p.eta).unwrap();
        let per = s.stats.newton_iters as f64 / (s.stats.steps as f64 * stages);
        assert!(per < bound, "{m} on {}: {per:.2} updates", p.name);
        assert!(p.error(&s.y[0]).unwrap() < 1e3 * rtol, "{m} on {}", p.name);
    }
}

#[test]
fn a_fixed_step_converges_where_the_simplified_iteration_cannot() {
    // y' = −1000 y³, y(0) = 1, one backward Euler step of h = 1: the stage equation
    // y1 + 1000 y1³ = 1 (y1 ≈ 0.0967). Its derivative at the start (−3000) is 300×
    // that at the root (−29.4), so the iteration with ∂f/∂x of the start contracts too
    // slowly to finish in its budget; a fixed step cannot shrink, and Newton's own
    // iteration (∂f/∂x at each iterate, damped) must solve it.
    let f = |_t: f64, y: &Vec<f64>, dy: &mut Vec<f64>| dy[0] = -1000.0 * y[0].powi(3);
    let s = solve(
        &mut ode::Problem::from_system(f, 0.0, 1.0, vec![1.0]),
        Method::by_name("backward-euler").unwrap(),
        &Options::fixed(1.0),
    )
    .unwrap();
    let y1 = s.y[0][0];
    assert!((y1 + 1000.0 * y1.powi(3) - 1.0).abs() < 1e-6, "y1 = {y1}");
    assert!((y1 - 0.0967).abs() < 1e-4, "y1 = {y1}");
    assert!(
        s.stats.jac_evals > 2,
        "∂f/∂x at the iterates: {:?}",
        s.stats
    );
}

#[test]
fn one_newton_iteration_is_the_linearly_implicit_euler_step() {
    // Newton::Once: y1 = y0 + (I − hJ)⁻¹ h f(y0) with J at y0, Baraff & Witkin's step.
    // On y' = −1000 y³ from 1 with h = 0.01: Δ = h·(−1000)/(1 + 3000h) = −10/31.
    let f = |_t: f64, y: &Vec<f64>, dy: &mut Vec<f64>| dy[0] = -1000.0 * y[0].powi(3);
    let mut o = Options::fixed(0.01);
    o.newton = ode::Newton::Once;
    let s = solve(
        &mut ode::Problem::from_system(f, 0.0, 0.01, vec![1.0]),
        Method::by_name("backward-euler").unwrap(),
        &o,
    )
    .unwrap();
    // (∂f/∂x by differences: 1e-6.)
    assert!(
        (s.y[0][0] - (1.0 - 10.0 / 31.0)).abs() < 1e-6,
        "y1 = {}",
        s.y[0][0]
    );
    // On y' = λy it is backward Euler exactly: y_n = (1 − hλ)^{−n}.
    let g = |_t: f64, y: &Vec<f64>, dy: &mut Vec<f64>| dy[0] = -50.0 * y[0];
    let s = solve(
        &mut ode::Problem::from_system(g, 0.0, 1.0, vec![1.0]),
        Method::by_name("backward-euler").unwrap(),
        &o,
    )
    .unwrap();
    let exact = (1.0f64 + 0.5).powi(-100);
    assert!(
        ((s.y[0][0] - exact) / exact).abs() < 1e-6,
        "{} vs {exact}",
        s.y[0][0]
    );
    // Adaptive steps need the converged stages' error estimate: refused by name.
    let mut a = Options::tol(1e-6, 1e-9);
    a.newton = ode::Newton::Once;
    let e = solve(
        &mut ode::Problem::from_system(g, 0.0, 1.0, vec![1.0]),
        Method::by_name("backward-euler").unwrap(),
        &a,
    )
    .unwrap_err();
    assert!(
        matches!(e.error, SolveError::InvalidOption { name: "newton", .. }),
        "{:?}",
        e.error
    );
}
