//! Symplectic methods: their order, bounded energy error over 10^4 Kepler orbits
//! (explicit Euler's grows instead), and their input checks.

use ode::analysis::convergence::{convergence, halving_steps};
use ode::analysis::drift::drift;
use ode::{problems, solve, Method, Options, SolveError};

#[test]
fn symplectic_methods_converge_at_their_order() {
    // Stop part-way round the orbit: at a full period errors cancel to higher order.
    let p = problems::kepler_problem();
    let t1 = 4.0;
    let r = solve(
        &mut ode::Problem::from_system(p.system(), 0.0, t1, p.y0.clone()),
        Method::by_name("vern9").unwrap(),
        &Options::tol(1e-14, 1e-14),
    )
    .unwrap()
    .y[0]
        .clone();
    for (name, order) in [
        ("symplectic-euler", 1.0),
        ("velocity-verlet", 2.0),
        ("yoshida4", 4.0),
    ] {
        let m = Method::by_name(name).unwrap();
        let c = convergence(
            m,
            || p.system(),
            p.t0,
            &p.y0,
            t1,
            Some((&r, p.eta)),
            &halving_steps(12),
        )
        .unwrap();
        assert!(
            (c.observed_order - order).abs() <= 0.2,
            "{name}: observed {:.3}",
            c.observed_order
        );
    }
}

#[test]
fn energy_stays_bounded_over_ten_thousand_orbits() {
    let p = problems::kepler_problem();
    let inv = p.invariants.unwrap();
    let period = p.t1;
    let times: Vec<f64> = (1..=100).map(|k| k as f64 * 100.0 * period).collect();
    // 100 steps an orbit: the methods' own energy error then dominates round-off,
    // whose accumulation over millions of steps would otherwise look like a trend.
    let h = period / 100.0;
    let mut o = Options::fixed(h);
    o.steps.max_steps = 100_000_000;
    let energy = |name: &str| {
        let d = drift(
            Method::by_name(name).unwrap(),
            p.system(),
            0.0,
            &p.y0,
            &times,
            inv,
            &o,
        )
        .unwrap();
        assert_eq!(d.status, "ok", "{name}");
        d.drift[0].1.clone()
    };
    let peak = |e: &[f64]| e.iter().copied().fold(0.0, f64::max);
    for (name, bound) in [("velocity-verlet", 5e-2), ("yoshida4", 1e-3)] {
        let e = energy(name);
        let (first, last) = (peak(&e[..10]), peak(&e[90..]));
        // Bounded and without trend: the last thousand orbits are no worse than the first.
        assert!(
            last <= 1.5 * first && last < bound,
            "{name}: first {first:e}, last {last:e}"
        );
    }
    // Explicit Euler at the same step has left the orbit within the first samples
    // (energy error > 1); at a 20× finer step its error visibly keeps growing.
    let e = energy("euler");
    let verlet_peak = peak(&energy("velocity-verlet"));
    assert!(
        e[0] > 1.0 && e[0] > 100.0 * verlet_peak,
        "explicit Euler {} vs Verlet's peak {verlet_peak:e}",
        e[0]
    );
    // At a 20× finer step it stays on a (wrong, widening) orbit longer: over the first
    // 20 orbits its energy error grows orbit after orbit.
    let mut fine = Options::fixed(h / 20.0);
    fine.steps.max_steps = 100_000_000;
    let first20: Vec<f64> = (1..=20).map(|k| k as f64 * period).collect();
    let d = drift(
        Method::by_name("euler").unwrap(),
        p.system(),
        0.0,
        &p.y0,
        &first20,
        inv,
        &fine,
    )
    .unwrap();
    let e = &d.drift[0].1;
    assert!(
        e[19] > 2.0 * e[1] && e.windows(2).all(|w| w[1] > w[0]),
        "explicit Euler: {e:?}"
    );
}

#[test]
fn second_order_inputs_are_checked() {
    let f = |_t: f64, x: &Vec<f64>, d: &mut Vec<f64>| d.copy_from_slice(x);
    let m = Method::by_name("velocity-verlet").unwrap();
    let e = solve(
        &mut ode::Problem::from_system(f, 0.0, 1.0, vec![1.0, 2.0, 3.0]),
        m,
        &Options::fixed(0.1),
    )
    .unwrap_err()
    .error;
    assert_eq!(
        e,
        SolveError::NotSecondOrder {
            method: "velocity-verlet",
            n: 3
        }
    );
    assert!(e.to_string().contains("positions then velocities"));
    let e = solve(
        &mut ode::Problem::from_system(f, 0.0, 1.0, vec![1.0, 2.0]),
        m,
        &Options::default(),
    )
    .unwrap_err()
    .error;
    assert!(
        matches!(
            e,
            SolveError::Unsupported {
                method: "velocity-verlet",
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(m.info().system, "second-order");
}

#[test]
fn verlet_stays_second_order_with_drag() {
    // x'' = −4x − 0.2x' (velocity-dependent): the predicted velocity keeps order 2.
    let p = problems::oscillator_problem();
    let r = p.reference.clone().unwrap();
    let m = Method::by_name("velocity-verlet").unwrap();
    let c = convergence(
        m,
        || p.system(),
        p.t0,
        &p.y0,
        p.t1,
        Some((&r, p.eta)),
        &halving_steps(12),
    )
    .unwrap();
    assert!(
        (c.observed_order - 2.0).abs() <= 0.2,
        "observed {:.3}",
        c.observed_order
    );
}
