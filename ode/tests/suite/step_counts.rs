//! Step counts against independent implementations of the same pairs: Tangent's
//! dopri5 and dop853 walk the steps of ode_solvers' Dopri5/Dop853 (ports of Hairer's
//! codes) and SciPy's RK45/DOP853 on AREN and PLEI at rtol = atol = 1e-3 … 1e-12. The
//! peers' counts are recorded in `ode/tests/data/peer_step_counts.csv` with the command
//! that extracted them. A changed controller constant, safety factor, initial step or
//! tableau coefficient moves these counts; end accuracy alone would not show it.

use ode::{problems, solve, Method, Options};

struct Row {
    solver: String,
    problem: String,
    rtol: f64,
    steps: usize,
    rejected: usize,
    nfev: usize,
}

fn peers() -> Vec<Row> {
    let text = include_str!("../data/peer_step_counts.csv");
    let rows: Vec<Row> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("solver,"))
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Row {
                solver: f[0].into(),
                problem: f[1].into(),
                rtol: f[2].parse().unwrap(),
                steps: f[3].parse().unwrap(),
                rejected: f[4].parse().unwrap(),
                nfev: f[5].parse().unwrap(),
            }
        })
        .collect();
    // 4 solvers × 2 problems × 10 tolerances.
    assert_eq!(rows.len(), 80);
    rows
}

/// (accepted, rejected, f evaluations) of Tangent's `method` on `problem`.
fn ours(method: &str, problem: &str, rtol: f64) -> (usize, usize, usize) {
    let p = match problem {
        "AREN" => problems::aren_problem(),
        "PLEI" => problems::plei_problem(),
        _ => unreachable!(),
    };
    let s = solve(
        &mut ode::Problem::from_system(p.system(), p.t0, p.t1, p.y0.clone()),
        Method::by_name(method).unwrap(),
        &Options::tol(rtol, rtol),
    )
    .unwrap();
    (s.stats.accepted, s.stats.rejected, s.stats.rhs_evals)
}

/// The largest relative difference in accepted steps between Tangent's `method` and
/// the peer `solver` over the rows with rtol ≤ 1e-4. At 1e-3 the step sequence is
/// chaotic: the peers disagree with each other there (PLEI: ode_solvers' Dopri5 82
/// accepted steps, SciPy's RK45 55), so the row says nothing about the controller.
fn worst(solver: &str, method: &str) -> (f64, String) {
    let mut worst = (0.0f64, String::new());
    for r in peers()
        .iter()
        .filter(|r| r.solver == solver && r.rtol <= 1.0001e-4)
    {
        let (acc, rej, nfev) = ours(method, &r.problem, r.rtol);
        let d = (acc as f64 - r.steps as f64).abs() / r.steps as f64;
        let line = format!(
            "{method} vs {solver} on {} at {:e}: accepted {acc}/{}, rejected {rej}/{}, nfev {nfev}/{}",
            r.problem, r.rtol, r.steps, r.rejected, r.nfev
        );
        println!("{line}");
        if d >= worst.0 {
            worst = (d, line);
        }
    }
    worst
}

#[test]
fn dopri5_and_dop853_take_the_steps_of_independent_implementations() {
    // (peer, our method, largest relative difference in accepted steps allowed).
    // ode_solvers ports Hairer's DOPRI5 and DOP853 with their defaults, which are ours
    // (PI β = 0.04 for DOPRI5, 0 for DOP853); SciPy's RK45 is DOPRI5 with plain
    // control and its own first step, SciPy's DOP853 Hairer's DOP853.
    // Measured worst differences (2026-12-17): 0.031 (AREN 1e-4, 66 against 64), 0.032
    // (PLEI 1e-5, 65/63), 0.100 (AREN 1e-4, 66/60) and 0.021 (PLEI 1e-4, 49/48); from
    // rtol 1e-6 on, dopri5 and ode_solvers' Dopri5 agree to one step on both problems.
    for (solver, method, margin) in [
        ("ode_solvers-dopri5", "dopri5", 0.05),
        ("ode_solvers-dop853", "dop853", 0.05),
        ("scipy-RK45", "dopri5", 0.12),
        ("scipy-DOP853", "dop853", 0.05),
    ] {
        let (d, line) = worst(solver, method);
        println!("worst: {d:.4}  {line}");
        assert!(d <= margin, "{d:.4} > {margin}: {line}");
    }
}
