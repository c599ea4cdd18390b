//! Blockwise systems: the tiled fixed-step symplectic path must give the same bits as
//! the whole-state path, and the borrowed-system `Stepper` the same as `Integrator`.

use ode::{Method, Options, SecondOrder, Stepper, System};

/// Damped oscillators with a time-dependent push, one per block of `block` numbers
/// (positions then velocities in each block); `tiled` says whether to offer the tiled
/// evaluation.
struct Osc {
    block: usize,
    tiled: bool,
}

impl Osc {
    fn eval(&self, t: f64, first: usize, x: &[f64], dx: &mut [f64]) {
        let s = self.block / 2;
        for (b, (xb, db)) in x
            .chunks_exact(self.block)
            .zip(dx.chunks_exact_mut(self.block))
            .enumerate()
        {
            let w = 1.0 + 0.01 * (first + b) as f64;
            for o in 0..s {
                db[o] = xb[o + s];
                db[o + s] = -w * w * xb[o] - 0.1 * xb[o + s] + (0.3 * t).sin();
            }
        }
    }
}

impl System<f64, Vec<f64>> for Osc {
    fn rhs(&mut self, t: f64, x: &Vec<f64>, dx: &mut Vec<f64>) {
        self.eval(t, 0, x, dx);
    }
}

impl SecondOrder<f64, Vec<f64>> for Osc {
    fn second_order_block(&self) -> Option<usize> {
        Some(self.block)
    }
    fn is_blockwise(&self) -> bool {
        self.tiled
    }
    fn rhs_blocks(&mut self, t: f64, first: usize, x: &[f64], dx: &mut [f64]) {
        self.eval(t, first, x, dx);
    }
}

fn run(method: &str, block: usize, blocks: usize, tiled: bool) -> (Vec<f64>, usize) {
    let y0: Vec<f64> = (0..block * blocks)
        .map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0)
        .collect();
    let mut sys = Osc { block, tiled };
    let m = Method::by_name(method).unwrap();
    // h does not divide the span: the last step is shortened and ends exactly at t1.
    let mut st = Stepper::second_order(m, &mut sys, 0.0, y0, 1.234, &Options::fixed(0.01)).unwrap();
    while !st.finished() {
        st.step_second_order(&mut sys).unwrap();
    }
    (st.y().clone(), st.stats().steps)
}

#[test]
fn tiled_steps_match_whole_state_steps_bit_for_bit() {
    // 700 blocks of 6: two full tiles of 256 and a partial one; blocks of 4 take the
    // general kernel.
    for method in ["symplectic-euler", "velocity-verlet"] {
        for (block, blocks) in [(6, 700), (4, 300), (6, 3)] {
            let (a, sa) = run(method, block, blocks, true);
            let (b, sb) = run(method, block, blocks, false);
            assert_eq!(sa, sb);
            assert_eq!(sa, 124);
            for (i, (x, y)) in a.iter().zip(&b).enumerate() {
                assert_eq!(
                    x.to_bits(),
                    y.to_bits(),
                    "{method}, block {block}: component {i}"
                );
            }
        }
    }
}

#[test]
fn stepper_restart_swap_and_take_state_round_trip() {
    let mut sys = Osc {
        block: 6,
        tiled: true,
    };
    let m = Method::by_name("symplectic-euler").unwrap();
    let y0: Vec<f64> = (0..60).map(|i| i as f64 / 60.0).collect();
    let opts = Options::fixed(0.01);
    // Reference: one stepper straight through 0 → 0.5 → 1.
    let mut reference = ode::Integrator::new(
        m,
        ode::Problem::second_order(
            Osc {
                block: 6,
                tiled: false,
            },
            0.0,
            1.0,
            y0.clone(),
        ),
        &opts,
    )
    .unwrap();
    reference.set_end(0.5);
    while !reference.finished() {
        reference.step().unwrap();
    }
    let mid = reference.y().clone();
    reference.set_end(1.0);
    reference.restart(0.5, &mid).unwrap();
    while !reference.finished() {
        reference.step().unwrap();
    }
    // The same through take_state / restart_swap, the caller holding the state between.
    let mut st = Stepper::second_order(m, &mut sys, 0.0, y0.clone(), 0.5, &opts).unwrap();
    while !st.finished() {
        st.step_second_order(&mut sys).unwrap();
    }
    let mut held = vec![0.0; 60];
    st.take_state(&mut held).unwrap();
    assert_eq!(held, mid);
    // Stepping without a restart is refused, not silently wrong.
    assert!(matches!(
        st.step_second_order(&mut sys),
        Err(ode::SolveError::Unsupported { .. })
    ));
    st.set_end(1.0);
    st.restart_swap(&mut sys, 0.5, &mut held).unwrap();
    while !st.finished() {
        st.step_second_order(&mut sys).unwrap();
    }
    assert_eq!(st.y(), reference.y());
    // A restart with the wrong dimension is a typed error.
    let mut short = vec![0.0; 6];
    assert!(matches!(
        st.restart_swap(&mut sys, 1.0, &mut short),
        Err(ode::SolveError::DimensionMismatch {
            expected: 60,
            found: 6,
            ..
        })
    ));
}

/// x'' = 1e200 x: overflows within a few steps (offered blockwise or not).
struct Blowup(bool);

impl System<f64, Vec<f64>> for Blowup {
    fn rhs(&mut self, t: f64, x: &Vec<f64>, dx: &mut Vec<f64>) {
        self.rhs_blocks(t, 0, x, dx);
    }
}

impl SecondOrder<f64, Vec<f64>> for Blowup {
    fn second_order_block(&self) -> Option<usize> {
        Some(6)
    }
    fn is_blockwise(&self) -> bool {
        self.0
    }
    fn acceleration_ignores_velocity(&self) -> bool {
        true
    }
    fn rhs_blocks(&mut self, _t: f64, _first: usize, x: &[f64], dx: &mut [f64]) {
        for (xb, db) in x.chunks_exact(6).zip(dx.chunks_exact_mut(6)) {
            for o in 0..3 {
                db[o] = xb[o + 3];
                db[o + 3] = 1e200 * xb[o];
            }
        }
    }
}

#[test]
fn overflow_in_a_tiled_or_velocity_free_step_is_a_typed_error() {
    for (method, tiled) in [
        ("symplectic-euler", true),
        ("velocity-verlet", true),
        ("velocity-verlet", false),
    ] {
        let mut y0 = vec![0.0; 600];
        y0[300] = 1.0;
        let m = Method::by_name(method).unwrap();
        let r = ode::solve(
            &mut ode::Problem::second_order(Blowup(tiled), 0.0, 1.0, y0),
            m,
            &Options::fixed(0.1),
        );
        let e = r.err().map(|f| f.error);
        assert!(
            matches!(e, Some(ode::SolveError::NonFiniteState { index, .. }) if index >= 300),
            "{method}: {e:?}"
        );
    }
}

/// Spans of 50, 3, 1 and 70 steps of 0.01: even and odd counts, one step alone.
const SPANS: [(f64, f64); 4] = [(0.0, 0.5), (0.5, 0.53), (0.53, 0.54), (0.54, 1.234)];

/// Integrates over `SPANS` with one stepper: one step at a time, restarting between
/// spans (`whole` false), or a span at a time through `Stepper::integrate_swap`.
fn over_spans<F: SecondOrder<f64, Vec<f64>>>(
    whole: bool, m: Method, sys: &mut F, y0: &[f64],
) -> (Vec<f64>, Result<(), ode::SolveError>, f64, ode::Stats) {
    let opts = Options::fixed(0.01);
    let mut st = Stepper::second_order(m, sys, 0.0, y0.to_vec(), 0.5, &opts).unwrap();
    let mut result = Ok(());
    let mut y = y0.to_vec();
    for (a, b) in SPANS {
        if whole {
            result = st.integrate_swap_then(sys, a, &mut y, b, None);
        } else {
            st.set_end(b);
            st.restart(sys, a, &y).unwrap();
            while result.is_ok() && !st.finished() {
                result = st.step_second_order(sys).map(|_| ());
            }
            st.take_state(&mut y).unwrap();
        }
        if result.is_err() {
            break;
        }
    }
    (y, result, st.t(), st.stats())
}

#[test]
fn whole_spans_in_cache_match_steps_bit_for_bit() {
    // 700 blocks of 6: five full span tiles of 128 and a partial one; blocks of 4 take
    // the general kernel; one short tile.
    for method in ["symplectic-euler", "velocity-verlet", "yoshida4", "rk4"] {
        let m = Method::by_name(method).unwrap();
        for (block, blocks) in [(6, 700), (4, 300), (6, 3)] {
            let y0: Vec<f64> = (0..block * blocks)
                .map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0)
                .collect();
            let mut sys = Osc { block, tiled: true };
            let (a, ra, ta, sa) = over_spans(false, m, &mut sys, &y0);
            let (b, rb, tb, sb) = over_spans(true, m, &mut sys, &y0);
            assert!(ra.is_ok() && rb.is_ok());
            assert_eq!((ta, tb), (1.234, 1.234));
            assert_eq!(sa.steps, 124, "{method}");
            assert_eq!(sa.steps, sb.steps, "{method}");
            assert_eq!(sa.rhs_evals, sb.rhs_evals, "{method}");
            for (i, (x, y)) in a.iter().zip(&b).enumerate() {
                assert_eq!(x.to_bits(), y.to_bits(), "{method}, block {block}: {i}");
            }
        }
    }
}

#[test]
fn a_span_that_overflows_reports_as_the_steps_do() {
    for method in ["symplectic-euler", "velocity-verlet"] {
        let m = Method::by_name(method).unwrap();
        let mut y0 = vec![0.0; 1200];
        y0[900] = 1e-300;
        let mut sys = Blowup(true);
        let (a, ra, ta, _) = over_spans(false, m, &mut sys, &y0);
        let (b, rb, tb, _) = over_spans(true, m, &mut sys, &y0);
        // Fails after some steps of the first or second span, at the same time and
        // index, leaving the same last finite state.
        let (ea, eb) = (ra.unwrap_err(), rb.unwrap_err());
        assert!(
            matches!(ea, ode::SolveError::NonFiniteState { index, .. } if index >= 900),
            "{method}: {ea:?}"
        );
        assert_eq!(format!("{ea:?}"), format!("{eb:?}"));
        assert_eq!(ta, tb);
        assert!(ta > 0.0 && ta < 1.234, "{method}: {ta}");
        assert!(a.iter().all(|v| v.is_finite()));
        assert_eq!(a, b);
    }
}
