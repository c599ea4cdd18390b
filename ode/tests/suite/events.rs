//! Event location: the bouncing ball against its closed form, roots closer together
//! than a step, terminal events.

use ode::{solve, Direction, Event, EventAction, Method, Options, Output, Problem};

#[test]
fn bouncing_ball_event_times_match_the_closed_form() {
    let g = 9.81;
    let e = 0.9;
    let f = move |_t: f64, x: &[f64; 2], dx: &mut [f64; 2]| {
        dx[0] = x[1];
        dx[1] = -g;
    };
    let events = [Event::new(|_t, x: &[f64; 2]| x[0])
        .direction(Direction::Falling)
        .action(move |_t, x: &mut [f64; 2]| {
            x[0] = 0.0;
            x[1] *= -e;
            EventAction::Continue
        })];
    // Closed form: first impact at sqrt(2h/g), then flights of 2v/g with v shrinking by e.
    let h0 = 1.0;
    let mut t = (2.0 * h0 / g).sqrt();
    let mut v = g * t;
    let mut expect = vec![];
    for _ in 0..20 {
        expect.push(t);
        v *= e;
        t += 2.0 * v / g;
    }
    let t_end = expect[19] + 1e-3;
    let mut p = Problem::new(f, 0.0, t_end, [h0, 0.0]).events(events);
    // adams restarts at order 1, from a table of one row, after every impact.
    for m in ["dopri5", "adams"] {
        let sol = solve(
            &mut p,
            Method::by_name(m).unwrap(),
            &Options::tol(1e-10, 1e-12),
        )
        .unwrap();
        assert_eq!(sol.events.len(), 20, "{m}");
        for (hit, te) in sol.events.iter().zip(&expect) {
            assert!((hit.t - te).abs() < 1e-9, "{m}: event at {} vs {te}", hit.t);
        }
    }
}

#[test]
fn two_roots_inside_one_step_are_both_found() {
    // x' = 0 lets the controller take the whole span in one step; g = (t − 0.3)(t − 0.3 − δ)
    // keeps its sign at both ends of that step, which a sign check alone misses.
    for delta in [0.05, 1e-3, 1e-6] {
        let f = |_t: f64, _x: &Vec<f64>, dx: &mut Vec<f64>| dx[0] = 0.0;
        let mut o = Options::tol(1e-8, 1e-8);
        o.steps.h0 = Some(1.0);
        let events = [Event::new(move |t: f64, _x: &Vec<f64>| {
            (t - 0.3) * (t - 0.3 - delta)
        })];
        let mut p = Problem::new(f, 0.0, 1.0, vec![1.0]).events(events);
        let sol = solve(&mut p, Method::by_name("dopri5").unwrap(), &o).unwrap();
        assert_eq!(sol.stats.accepted, 1, "the test needs a single step");
        let ts: Vec<f64> = sol.events.iter().map(|e| e.t).collect();
        assert_eq!(ts.len(), 2, "δ = {delta}: found {ts:?}");
        assert!(
            (ts[0] - 0.3).abs() < 1e-10 && (ts[1] - 0.3 - delta).abs() < 1e-10,
            "δ = {delta}: {ts:?}"
        );
    }
}

#[test]
fn terminal_event_ends_the_solve_at_the_root() {
    // x' = 1 from 0: stop when x = 0.75.
    let f = |_t: f64, _x: &Vec<f64>, dx: &mut Vec<f64>| dx[0] = 1.0;
    let events = [Event::new(|_t, x: &Vec<f64>| x[0] - 0.75).terminal()];
    let mut p = Problem::new(f, 0.0, 2.0, vec![0.0]).events(events);
    let o = Options::default().with_output(Output::Steps);
    let sol = solve(&mut p, Method::by_name("tsit5").unwrap(), &o).unwrap();
    assert!((sol.events[0].t - 0.75).abs() < 1e-12);
    assert!(*sol.t.last().unwrap() <= 0.75 + 1e-12);
}
