//! The stiff DETEST set (Enright, Hull & Lindberg): its end values checked against
//! closed forms and against two methods of different families, and every stiff method's
//! accuracy over the tolerances the scorecard sweeps; and MEDAKZO, PLATE and BEAM.

use super::stiff::run;
use ode::problems::{self, Reference};

fn detest() -> Vec<Reference> {
    problems::detest_problems()
}

fn by_name(name: &str) -> Reference {
    problems::by_name(name).unwrap_or_else(|| panic!("{name} is registered"))
}

#[test]
fn the_set_has_its_thirty_problems_and_every_one_is_registered() {
    let set = detest();
    assert_eq!(set.len(), 30);
    let dims: Vec<usize> = set.iter().map(|p| p.dim()).collect();
    // A1–A4, B1–B5, C1–C5, D1–D6, E1–E5, F1–F5 as the set states their sizes.
    assert_eq!(
        dims,
        [
            4, 9, 4, 10, 4, 6, 6, 6, 6, 4, 4, 4, 4, 4, 3, 3, 4, 3, 2, 3, 4, 2, 3, 4, 4, 4, 2, 5, 3,
            4
        ]
    );
    for p in &set {
        assert_eq!(by_name(p.name).y0, p.y0);
        assert_eq!(p.reference.as_ref().unwrap().len(), p.dim(), "{}", p.name);
    }
}

#[test]
fn the_linear_problems_end_values_are_their_closed_forms() {
    let exact = |name: &str, y: &[f64]| {
        let r = by_name(name).reference.unwrap();
        for (i, (a, b)) in r.iter().zip(y).enumerate() {
            assert!(
                (a - b).abs() <= 1e-15 * b.abs(),
                "{name} y{}: {a:e} against {b:e}",
                i + 1
            );
        }
    };
    let e = |x: f64| (-x).exp();
    exact("detest_a1", &[e(10.0), e(20.0), 0.0, 0.0]);
    let a4: Vec<f64> = (1..=10).map(|i| e((i as f64).powi(5))).collect();
    exact("detest_a4", &a4);
    // B1: y1 + i·y2/10 rotates at 10 rad/s and decays as e^−t; y3, y4 decay as e^−100t.
    exact(
        "detest_b1",
        &[
            e(20.0) * 200f64.cos(),
            -10.0 * e(20.0) * 200f64.sin(),
            0.0,
            0.0,
        ],
    );
    for (name, alpha) in [
        ("detest_b2", 3.0f64),
        ("detest_b3", 8.0),
        ("detest_b4", 25.0),
        ("detest_b5", 100.0),
    ] {
        let (c, s) = ((20.0 * alpha).cos(), (20.0 * alpha).sin());
        exact(
            name,
            &[
                e(200.0) * (c + s),
                e(200.0) * (c - s),
                e(80.0),
                e(20.0),
                e(10.0),
                e(2.0),
            ],
        );
    }
    // E4 in z = U y: z1 + i z2 → −20 + 20i, z3 → 0, z4 = 1/(100 − 101 e^{0.01 t}).
    let z4 = 1.0 / (100.0 - 101.0 * 10f64.exp());
    exact(
        "detest_e4",
        &[20.0 + z4 / 2.0, z4 / 2.0 - 20.0, z4 / 2.0, -z4 / 2.0],
    );
}

#[test]
fn detest_references_agree_with_two_methods() {
    // radau5 (collocation) and rodas5p (Rosenbrock) at rtol 1e-10, atol η·rtol: both
    // within 1e-8 of every end value (worst: radau5 4.5e-9 on B1, rodas5p 1.3e-9 on E1,
    // whose y2 … y4 sit at the rounding floor of Γ⁴·y1 − 1).
    for p in detest() {
        for m in ["radau5", "rodas5p"] {
            let s = run(m, &p, 1e-10, p.eta * 1e-10)
                .unwrap_or_else(|e| panic!("{m} on {}: {e}", p.name));
            let err = p.error(&s.y[0]).unwrap();
            assert!(err < 1e-8, "{m} on {}: error {err:e}", p.name);
        }
    }
}

/// Cells where a method's error exceeds 100× rtol, each with its cause (also listed in
/// docs/scorecard.md): BDF's local-error-per-step control lets the global error of a
/// component that decays to 1e-9 of its start grow with the number of steps, and the
/// end value is that tiny; SciPy's BDF and LSODA are 30–4000× off on the same cells.
fn expected_miss(problem: &str, method: &str, rtol: f64) -> bool {
    let multistep = method == "bdf" || method == "ndf";
    match problem {
        "detest_a1" => multistep && rtol <= 1e-6,
        "detest_b1" => multistep,
        // van der Pol μ = 5 over two periods, and E4 at atol 1e-15 next to components of
        // size 20: 118× and 943× (SciPy's BDF 54× and 129× at 1e-8).
        "detest_e2" => multistep && rtol <= 1e-10,
        "detest_e4" => method == "bdf" && rtol <= 1e-10,
        _ => false,
    }
}

#[test]
fn every_stiff_method_is_within_100_rtol_on_the_set_but_in_the_listed_cells() {
    for p in detest() {
        for m in ["radau5", "bdf", "ndf", "rodas5p", "rodas4"] {
            for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
                let s = run(m, &p, rtol, p.eta * rtol)
                    .unwrap_or_else(|e| panic!("{m} on {} at {rtol:e}: {e}", p.name));
                let err = p.error(&s.y[0]).unwrap();
                // A listed cell may improve; none may get worse than 10⁴× rtol.
                let bound = if expected_miss(p.name, m, rtol) {
                    1e4
                } else {
                    100.0
                };
                assert!(
                    err <= bound * rtol,
                    "{m} on {} at rtol {rtol:e}: error {err:e} (bound {bound}× rtol)",
                    p.name
                );
            }
        }
    }
}

#[test]
fn medakzo_reaches_its_reference_through_the_switch_at_t_5() {
    // 400 equations, the boundary supply switched off at t = 5 (f jumps there). Errors
    // at rtol 1e-8: radau5 2.0e-7, rodas5p 1.5e-7, bdf 2.4e-6; the reference's own floor
    // is 1.6e-7 (see `medakzo_problem`).
    let p = by_name("medakzo");
    for (m, bound) in [("radau5", 1e-6), ("rodas5p", 1e-6), ("bdf", 1e-5)] {
        let s = run(m, &p, 1e-8, p.eta * 1e-8).unwrap_or_else(|e| panic!("{m}: {e}"));
        let err = p.error(&s.y[0]).unwrap();
        assert!(err < bound, "{m} on MEDAKZO: error {err:e}");
    }
}

#[test]
fn plate_reaches_its_reference() {
    // Linear, with a constant analytic Jacobian; errors at rtol 1e-8, atol 1e-11:
    // radau5 3.3e-7, rodas5p 6.1e-9, bdf 4.3e-8.
    let p = by_name("plate");
    for m in ["radau5", "rodas5p", "bdf"] {
        let s = run(m, &p, 1e-8, p.eta * 1e-8).unwrap_or_else(|e| panic!("{m}: {e}"));
        let err = p.error(&s.y[0]).unwrap();
        assert!(err < 1e-6, "{m} on PLATE: error {err:e}");
    }
}

#[test]
fn beam_reaches_its_reference_in_angles_and_rates() {
    // Eigenvalues near the imaginary axis: the L-stable methods damp the fast modes the
    // load excites, so the rates converge slowly. At rtol = atol = 1e-6 rodas5p is within
    // 4.3e-5; radau5 at 1e-8 within 1.9e-5, its angles within 1e-7.
    let p = by_name("beam");
    let s = run("rodas5p", &p, 1e-6, 1e-6).unwrap();
    let err = p.error(&s.y[0]).unwrap();
    assert!(err < 1e-4, "rodas5p on BEAM: error {err:e}");
    let s = run("radau5", &p, 1e-8, 1e-8).unwrap();
    let y = &s.y[0];
    let r = p.reference.as_ref().unwrap();
    let angles = (0..40).map(|i| (y[i] - r[i]).abs()).fold(0.0, f64::max);
    let all = p.error(y).unwrap();
    assert!(
        angles < 1e-7 && all < 1e-4,
        "radau5 on BEAM: angles {angles:e}, all {all:e}"
    );
}
