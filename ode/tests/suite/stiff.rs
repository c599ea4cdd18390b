//! The stiff methods against the reference problems, the unconditional-stability facts,
//! `auto`'s switching, and every bad input of the implicit machinery.

use ode::problems::{self, Reference};
use ode::{solve, Integrator, Method, Options, Output, SolveError, System};

fn run(
    m: &str, p: &Reference, rtol: f64, atol: f64,
) -> Result<ode::Solution<f64, Vec<f64>>, SolveError> {
    solve(
        &mut ode::Problem::from_system(p.full_system(), p.t0, p.t1, p.y0.clone()),
        Method::by_name(m).unwrap(),
        &Options::tol(rtol, atol),
    )
    .map_err(|f| f.error)
}

/// (problem, atol at rtol 1e-8): η·rtol for VDPOL and OREGO (η = 1); tighter for
/// ROBER (y2 ~ 1e-5, whose relative error needs an absolute floor far below it) and
/// HIRES (y ~ 1e-3..1e-6 late on).
fn stiff_set() -> Vec<(Reference, f64)> {
    vec![
        (problems::rober_problem(), 1e-14),
        (problems::vdpol_problem(), 1e-8),
        (problems::hires_problem(), 1e-12),
        (problems::orego_problem(), 1e-8),
    ]
}

#[test]
fn radau5_bdf_rodas5p_reach_the_references_at_rtol_1e8() {
    for (p, atol) in stiff_set() {
        for m in ["radau5", "bdf", "rodas5p", "rodas4"] {
            let s = run(m, &p, 1e-8, atol).unwrap_or_else(|e| panic!("{m} on {}: {e}", p.name));
            let y = &s.y[0];
            let err = p.error(y).unwrap();
            assert!(err < 1e-6, "{m} on {}: error {err:e}", p.name);
            if let Some(inv) = p.invariants {
                let (name, v) = inv(y)[0];
                let v0 = inv(&p.y0)[0].1;
                assert!(
                    (v - v0).abs() < 1e-10,
                    "{m} on {}: {name} drifted by {:e}",
                    p.name,
                    v - v0
                );
            }
        }
    }
}

#[test]
fn the_stiff_methods_reach_1e3_at_rtol_1e4() {
    // backward-euler (order 1), trapezoid (not L-stable), tr-bdf2 (order 2), kvaerno4
    // (A- but not L-stable), rosenbrock23 (order 2; 1.8e-2 on OREGO), bdf and ndf need
    // tighter tolerances: see the next test. OREGO is the hard one: its error at t = 360
    // is a phase error that BDF codes carry at 1e-4 (bdf 3.2e-3, diffsol's BDF 2.5e-3,
    // CVODE's 1.2e-2), and that jumps between 4e-4 and 6e-3 as rtol moves by 20%.
    for (p, _) in stiff_set() {
        for m in ["sdirk4", "radau5", "rodas5p", "rodas4", "auto"] {
            let s =
                run(m, &p, 1e-4, 1e-4 * p.eta).unwrap_or_else(|e| panic!("{m} on {}: {e}", p.name));
            let err = p.error(&s.y[0]).unwrap();
            assert!(err < 1e-3, "{m} on {}: error {err:e}", p.name);
        }
    }
}

#[test]
fn the_weaker_stiff_methods_reach_1e3_at_tighter_tolerances() {
    // (method, rtol at which it reaches 1e-3 on all four problems)
    for (m, rtol) in [
        ("kvaerno4", 1e-5),
        ("tr-bdf2", 1e-7),
        ("bdf", 1e-5),
        ("ndf", 1e-5),
        ("rosenbrock23", 1e-6),
    ] {
        for (p, _) in stiff_set() {
            let s = run(m, &p, rtol, rtol * p.eta).unwrap();
            let err = p.error(&s.y[0]).unwrap();
            assert!(err < 1e-3, "{m} at rtol {rtol:e} on {}: {err:e}", p.name);
        }
    }
    // Backward Euler (order 1) reaches 1e-3 on ROBER at rtol 1e-5 and on VDPOL at 1e-7;
    // on OREGO it is still at 1e-2 at rtol 1e-7.
    for (p, rtol) in [
        (problems::rober_problem(), 1e-5),
        (problems::vdpol_problem(), 1e-7),
    ] {
        let s = run("backward-euler", &p, rtol, rtol * p.eta).unwrap();
        assert!(
            p.error(&s.y[0]).unwrap() < 1e-3,
            "backward-euler on {}",
            p.name
        );
    }
    // The trapezoid rule (A- but not L-stable) is accurate on VDPOL, HIRES and OREGO at
    // rtol 1e-5; on ROBER its stiff components ring (R(−∞) = −1) and its step stays tiny.
    for p in [
        problems::vdpol_problem(),
        problems::hires_problem(),
        problems::orego_problem(),
    ] {
        let s = run("trapezoid", &p, 1e-5, 1e-5 * p.eta).unwrap();
        assert!(p.error(&s.y[0]).unwrap() < 1e-3, "trapezoid on {}", p.name);
    }
    // The implicit midpoint rule (adaptive against explicit Euler, the estimate filtered)
    // reaches 1e-3 on the same three at rtol 1e-4 (1.0e-5, 3.1e-4, 1.2e-4); on ROBER it
    // rings as the trapezoid rule does and runs out of steps.
    for p in [
        problems::vdpol_problem(),
        problems::hires_problem(),
        problems::orego_problem(),
    ] {
        let s = run("implicit-midpoint", &p, 1e-4, 1e-4 * p.eta).unwrap();
        let err = p.error(&s.y[0]).unwrap();
        assert!(err < 1e-3, "implicit-midpoint on {}: {err:e}", p.name);
    }
    // The error says why: the steps it was taking were tiny against t.
    match run("implicit-midpoint", &problems::rober_problem(), 1e-4, 1e-10) {
        Err(SolveError::MaxSteps { t, h, .. }) => assert!(h > 0.0 && h < 1e-3 * t, "t {t}, h {h}"),
        other => panic!("expected MaxSteps, got {:?}", other.map(|s| s.stats)),
    }
}

/// x' = −k x with its exact Jacobian.
struct Decay(f64);
impl System<f64, Vec<f64>> for Decay {
    fn rhs(&mut self, _t: f64, x: &Vec<f64>, dx: &mut Vec<f64>) {
        dx[0] = -self.0 * x[0];
    }
    fn jacobian(&mut self, _t: f64, _x: &Vec<f64>, j: &mut [f64]) -> bool {
        j[0] = -self.0;
        true
    }
    fn is_autonomous(&self) -> bool {
        true
    }
}

/// x' = −k x with k = 1e8 and h = 1 for 20 steps.
fn stiff_decay(m: &str) -> Vec<f64> {
    let f = Decay(1e8);
    let times: Vec<f64> = (1..=20).map(|i| i as f64).collect();
    // atol far below every value: the Newton iterations converge relatively, so that
    // even 1e-100 is resolved (with the default atol it would be noise below 1e-9).
    let mut o = Options::fixed(1.0).with_output(Output::At(times));
    o.tol.atol = ode::Atol::Scalar(1e-300);
    let s = solve(
        &mut ode::Problem::from_system(f, 0.0, 20.0, vec![1.0]),
        Method::by_name(m).unwrap(),
        &o,
    )
    .unwrap_or_else(|e| panic!("{m}: {}", e.error));
    s.y.iter().map(|y| y[0]).collect()
}

#[test]
fn l_stable_methods_damp_hk_1e8_without_sign_changes() {
    for m in ["backward-euler", "radau5", "bdf", "sdirk4", "rodas4"] {
        let x = stiff_decay(m);
        let mut prev = 1.0;
        for (i, &v) in x.iter().enumerate() {
            assert!(
                v >= 0.0 && v <= prev,
                "{m} step {}: {v:e} after {prev:e}",
                i + 1
            );
            prev = v;
        }
        // One step multiplies by R(−1e8): 1/(1 + 1e8) for BE and BDF1, ≈ 3/1e8 for
        // Radau IIA (R ~ −3/z), ≈ 1.5e-8 for SDIRK4, 8.84e-8 for RODAS4 (R ~ −8.84/z).
        assert!(x[0] < 1e-7, "{m}: first step left {:e}", x[0]);
    }
}

/// R(z) = 1 + z bᵀ(I − zB)⁻¹1 for lower-triangular B, by forward substitution in
/// double-double: at z = −1e8, 1 + z bᵀx cancels to 1e-7 and f64 keeps 1-2 digits.
fn stability_lower(b: &[Vec<f64>], w: &[f64], z: f64) -> f64 {
    use twofloat::TwoFloat as D;
    let z = D::from(z);
    let mut x: Vec<D> = Vec::new();
    for i in 0..w.len() {
        let s = (0..i).fold(D::from(1.0), |s, j| s + z * D::from(b[i][j]) * x[j]);
        x.push(s / (D::from(1.0) - z * D::from(b[i][i])));
    }
    let r = (0..w.len()).fold(D::from(0.0), |r, i| r + D::from(w[i]) * x[i]);
    f64::from(D::from(1.0) + z * r)
}

#[test]
fn rosenbrock_and_tr_bdf2_damp_hk_1e8_but_alternate_in_sign() {
    // Rodas5P, Rosenbrock 2(3) and TR-BDF2 are L-stable (R(−∞) = 0) but approach 0
    // from below: R(−1e8) ≈ −1.25e-7 for Rodas5P and −4.83e-8 for the other two, so
    // x changes sign every step while |x| falls by those factors. The values come
    // from the coefficients: R(z) = 1 + z bᵀ(I − zB)⁻¹1 with B = α + Γ for a
    // Rosenbrock method in standard form (Hairer & Wanner II, §IV.7) and B = A for
    // TR-BDF2; Rosenbrock 2(3) (Shampine & Reichelt 1997) steps
    // k1 = W⁻¹f(y), k2 = W⁻¹(f(y + h k1/2) − k1) + k1, y1 = y + h k2 with W = I − hdJ,
    // d = 1/(2 + √2); its R is written out below with w = 1/(1 − dz).
    let z = -1e8;
    let rodas5p = {
        let f = ode::implicit::RODAS5P_TABLEAU.standard_form();
        let b: Vec<Vec<f64>> = (0..f.b.len())
            .map(|i| {
                (0..f.b.len())
                    .map(|j| f.alpha[i][j] + f.gamma[i][j])
                    .collect()
            })
            .collect();
        stability_lower(&b, &f.b, z)
    };
    let tr_bdf2 = {
        let (a, b) = ode::implicit::TR_BDF2.runge_kutta().unwrap();
        stability_lower(&a, &b, z)
    };
    let ros23 = {
        // For f = λy, z = hλ: h k1 = z w y, h f(y + h k1/2) = z (1 + z w/2) y, and
        // h k2 = w (z(1 + z w/2) − z w) + z w, per unit y.
        let d = 1.0 / (2.0 + 2f64.sqrt());
        let w = 1.0 / (1.0 - d * z);
        1.0 + w * (z * (1.0 + z * w / 2.0) - z * w) + z * w
    };
    for (want, r) in [(-1.25e-7, rodas5p), (-4.83e-8, tr_bdf2), (-4.83e-8, ros23)] {
        assert!(
            (r / want - 1.0).abs() < 2e-3,
            "R(-1e8) = {r:e}, about {want:e}"
        );
    }
    for (m, r) in [
        ("rodas5p", rodas5p),
        ("rosenbrock23", ros23),
        ("tr-bdf2", tr_bdf2),
    ] {
        let x = stiff_decay(m);
        let mut prev = 1.0f64;
        for (i, &v) in x.iter().take(8).enumerate() {
            assert!(
                ((v / prev) - r).abs() < 1e-3 * r.abs(),
                "{m} step {}: ratio {:e}",
                i + 1,
                v / prev
            );
            prev = v;
        }
    }
    // Stepping and the tableau's stability function agree (at z = −10, where R is
    // computed without cancellation).
    let (a, b) = ode::implicit::TR_BDF2.runge_kutta().unwrap();
    let rz = ode::analysis::stability::stability_function_ab(
        &a,
        &b,
        num_complex::Complex64::new(-10.0, 0.0),
    )
    .re;
    let s = solve(
        &mut ode::Problem::from_system(Decay(10.0), 0.0, 1.0, vec![1.0]),
        Method::by_name("tr-bdf2").unwrap(),
        &Options::fixed(1.0),
    )
    .unwrap();
    assert!(
        (s.y[0][0] - rz).abs() < 1e-12,
        "step {} vs R(-10) = {rz}",
        s.y[0][0]
    );
}

#[test]
fn trapezoid_is_a_stable_but_not_l_stable() {
    let x = stiff_decay("trapezoid");
    let r = (1.0 - 0.5e8) / (1.0 + 0.5e8); // R(−1e8) = (1 + z/2)/(1 − z/2) ≈ −1
    let mut prev = 1.0f64;
    for (i, &v) in x.iter().enumerate() {
        assert!(
            v.abs() <= prev.abs() * (1.0 + 1e-12),
            "step {}: grew",
            i + 1
        );
        assert!(v * prev < 0.0, "step {}: no sign change", i + 1);
        assert!(
            (v / prev - r).abs() < 1e-9,
            "step {}: ratio {} vs R = {r}",
            i + 1,
            v / prev
        );
        prev = v;
    }
    assert!(x[19].abs() > 0.99, "barely damped: |x20| = {}", x[19].abs());
}

/// x' = v, v' = −x with its exact Jacobian.
struct Oscillator;
impl System<f64, Vec<f64>> for Oscillator {
    fn rhs(&mut self, _t: f64, y: &Vec<f64>, dy: &mut Vec<f64>) {
        dy[0] = y[1];
        dy[1] = -y[0];
    }
    fn jacobian(&mut self, _t: f64, _y: &Vec<f64>, j: &mut [f64]) -> bool {
        // Column-major 2 × 2.
        j.copy_from_slice(&[0.0, -1.0, 1.0, 0.0]);
        true
    }
    fn is_autonomous(&self) -> bool {
        true
    }
}

#[test]
fn implicit_midpoint_with_a_fixed_step_is_the_cayley_map() {
    // On a linear problem Newton is exact, so the step is R(ih) = (1 + ih/2)/(1 − ih/2):
    // |R| = 1 (the energy is kept) and the phase advances by 2·atan(h/2) per step.
    let (h, n) = (0.1, 1000);
    let s = solve(
        &mut ode::Problem::from_system(Oscillator, 0.0, h * n as f64, vec![1.0, 0.0]),
        Method::by_name("implicit-midpoint").unwrap(),
        &Options::fixed(h),
    )
    .unwrap();
    let y = &s.y[0];
    // Bounds: a few ulps of round-off per step over 1000 steps.
    let phase = n as f64 * 2.0 * (h / 2.0).atan();
    assert!(
        (y[0] - phase.cos()).abs() < 1e-11,
        "x = {} vs {}",
        y[0],
        phase.cos()
    );
    assert!(
        (y[1] + phase.sin()).abs() < 1e-11,
        "v = {} vs {}",
        y[1],
        -phase.sin()
    );
    assert!((y[0] * y[0] + y[1] * y[1] - 1.0).abs() < 1e-12);
    assert_eq!(s.stats.accepted, n);
}

#[test]
fn auto_switches_on_stiff_problems_and_not_on_aren() {
    for p in [problems::rober_problem(), problems::vdpol_problem()] {
        let s = run("auto", &p, 1e-6, 1e-6 * p.eta).unwrap();
        assert!(s.stats.switches >= 1, "{}: no switch", p.name);
        assert!(
            s.stats.stiff_steps > 0 && s.stats.jac_evals > 0,
            "{}: {:?}",
            p.name,
            s.stats
        );
        assert!(p.error(&s.y[0]).unwrap() < 1e-3);
    }
    let p = problems::aren_problem();
    let s = run("auto", &p, 1e-8, 1e-8).unwrap();
    assert_eq!(s.stats.switches, 0);
    assert_eq!(s.stats.jac_evals, 0);
    assert!(p.error(&s.y[0]).unwrap() < 1e-3);
    // Nor on the other non-stiff problems, at any tolerance: their close encounters give
    // the power iteration a few large h·|λ|, never 15 in a row.
    for p in [problems::aren_problem(), problems::plei_problem()] {
        for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
            let s = run("auto", &p, rtol, rtol * p.eta).unwrap();
            assert_eq!(s.stats.switches, 0, "{} at rtol {rtol}", p.name);
        }
    }
}

#[test]
fn auto_finds_hires_stiff_early_with_its_power_iteration() {
    // On HIRES dopri5's step is held at the stability boundary from t ≈ 5 (h·|λ| ≈ 3.3
    // by the power iteration), but Hairer's two-stage estimate stays near 0.05 there:
    // the damped fast modes hardly show in y₇ − y₆. On that estimate alone auto
    // switched only at t = 13.2 at rtol 1e-8, after 1088 explicit steps.
    let p = problems::hires_problem();
    let s = run("auto", &p, 1e-8, 1e-8 * p.eta).unwrap();
    assert_eq!(s.switches.len(), 1, "{:?}", s.switches);
    let (t, to) = s.switches[0];
    assert_eq!(to, "radau5");
    assert!(t > 1.0 && t < 5.0, "switched at t = {t}");
    assert!(
        s.stats.accepted - s.stats.stiff_steps < 500,
        "{:?}",
        s.stats
    );
    let err = p.error(&s.y[0]).unwrap();
    assert!(err < 1e-6, "error {err:e}");
}

#[test]
fn auto_records_where_it_switched() {
    let p = problems::rober_problem();
    let mut it = Integrator::new(
        Method::Auto,
        ode::Problem::from_system(p.full_system(), 0.0, p.t1, p.y0.clone()),
        &Options::tol(1e-6, 1e-12),
    )
    .unwrap();
    while !it.finished() {
        it.step().unwrap();
    }
    let sw = it.switches();
    assert!(!sw.is_empty());
    let (t, to) = sw[0];
    assert_eq!(to, "rodas5p");
    // ROBER turns stiff within its first transient (t < 1).
    assert!(t > 0.0 && t < 1.0, "switched at t = {t}");
}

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
