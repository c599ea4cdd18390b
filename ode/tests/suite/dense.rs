//! The dense output kept after a solve: for every method, the stored interpolant gives
//! the method's own interpolant (what output at requested times uses) to rounding, and
//! an event that ends the solve ends the dense output there too.

use ode::{solve, Direction, Event, Method, Options, Output, Problem};

fn lotka(_t: f64, x: &Vec<f64>, d: &mut Vec<f64>) {
    d[0] = 1.5 * x[0] - x[0] * x[1];
    d[1] = -3.0 * x[1] + x[0] * x[1];
}

fn options(m: &Method) -> Options<f64> {
    if m.is_adaptive() {
        Options::tol(1e-7, 1e-9)
    } else {
        Options::fixed(0.01)
    }
}

#[test]
fn every_methods_stored_interpolant_is_its_own_interpolant() {
    // Output times off the step grid (a fixed step of 0.01 never lands on them).
    let times: Vec<f64> = (1..40).map(|k| 0.0751 * k as f64).collect();
    for m in Method::all() {
        if m.info().system == "second-order" {
            continue;
        }
        let (t0, t1, y0) = (0.0, 3.0, vec![1.0, 1.0]);
        let at = options(&m).with_output(Output::At(times.clone()));
        let sampled = solve(&mut Problem::new(lotka, t0, t1, y0.clone()), m, &at).unwrap();
        let kept = options(&m).with_dense_output();
        let sol = solve(&mut Problem::new(lotka, t0, t1, y0), m, &kept).unwrap();
        let dense = sol.dense.as_ref().expect("asked for");
        assert_eq!(dense.span(), Some((t0, t1)), "{}", m.name());
        // Vern9's own interpolant rounds at about 1e-12 here: its weights b_i(θ) are
        // Horner sums of monomial coefficients up to ~7e3 in magnitude that cancel to
        // O(1), so each weight carries ~7e3·ε of rounding times h·|k_i| (measured:
        // 1.2e-12, the other methods below 3e-14).
        let tol = if m.name() == "vern9" { 5e-12 } else { 1e-12 };
        for (t, y) in sampled.t.iter().zip(&sampled.y) {
            let z = dense.at(*t);
            for (a, b) in y.iter().zip(&z) {
                // The interpolants are polynomials of degree ≤ 9: the ten stored values
                // reproduce them up to the barycentric formula's rounding.
                assert!(
                    (a - b).abs() <= tol * a.abs().max(1.0),
                    "{} at t = {t}: {a} vs {b}",
                    m.name()
                );
            }
        }
        // At the end of a step it gives the step's own value.
        assert_eq!(dense.at(t1), sol.y[0], "{}", m.name());
    }
}

#[test]
fn a_terminal_event_ends_the_dense_output_where_it_stopped() {
    // x' = 1 from 0 backward to −5: the event x = −2 stops it at t = −2.
    let f = |_t: f64, _x: &Vec<f64>, d: &mut Vec<f64>| d[0] = 1.0;
    let ev = Event::new(|_t, x: &Vec<f64>| x[0] + 2.0)
        .direction(Direction::Falling)
        .terminal();
    let mut p = Problem::new(f, 0.0, -5.0, vec![0.0]).event(ev);
    let o = Options::tol(1e-10, 1e-12).with_dense_output();
    let sol = solve(&mut p, Method::by_name("dopri5").unwrap(), &o).unwrap();
    let dense = sol.dense.unwrap();
    let (a, b) = dense.span().unwrap();
    assert_eq!(a, 0.0);
    assert!((b + 2.0).abs() < 1e-10, "ends at {b}");
    for t in [-0.3, -1.1, -1.99] {
        assert!((dense.at(t)[0] - t).abs() < 1e-12, "at {t}");
    }
}

#[test]
fn extrapolation_far_past_the_end_keeps_the_polynomials_own_degree() {
    // A cannon ball, y'' = −g: the solution is a quadratic, which every step's
    // interpolant holds exactly; extrapolated 1,600 steps past the end (SciPy's
    // test_duplicate_timestamps) it must still be that quadratic.
    let g = 9.80665;
    let f = move |_t: f64, x: &Vec<f64>, d: &mut Vec<f64>| {
        d[0] = x[1];
        d[1] = -g;
    };
    let mut p = Problem::new(f, 0.0, 0.002, vec![0.0, 0.01]);
    let mut o = Options::tol(1e-3, 1e-6).with_dense_output();
    o.steps.h_max = Some(0.05 * 0.001 / g);
    let sol = solve(&mut p, Method::by_name("dopri5").unwrap(), &o).unwrap();
    let dense = sol.dense.unwrap();
    for t in [0.01, 0.1, -0.05] {
        let y = dense.at(t);
        let exact = [0.01 * t - 0.5 * g * t * t, 0.01 - g * t];
        for (a, b) in y.iter().zip(exact) {
            assert!(
                (a - b).abs() <= 1e-9 * b.abs().max(1e-3),
                "at t = {t}: {a} vs {b}"
            );
        }
    }
}
