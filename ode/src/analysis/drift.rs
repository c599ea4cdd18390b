//! Invariant drift over long runs: the relative change of a problem's conserved
//! quantities (energy, angular momentum, mass balance) against time, per method.

use crate::methods::Method;
use crate::problems::InvariantFn;
use crate::{solve, Options, Output, Problem, SolveError, System};

/// The drift record of one method.
#[derive(Debug, Clone, PartialEq)]
pub struct Drift {
    /// Method name.
    pub method: &'static str,
    /// Sample times.
    pub t: Vec<f64>,
    /// Per invariant: its name and |I(t) − I(t0)| / |I(t0)| (absolute if I(t0) = 0).
    pub drift: Vec<(&'static str, Vec<f64>)>,
    /// Right-hand-side evaluations of the run.
    pub rhs_evals: usize,
    /// `"ok"`, or the error that ended the run (the samples before it are kept).
    pub status: String,
}

/// Integrates with `opts` and samples the invariants at `times`.
pub fn drift<F: System<f64, Vec<f64>>>(
    method: Method, sys: F, t0: f64, y0: &[f64], times: &[f64], invariants: InvariantFn,
    opts: &Options<f64>,
) -> Result<Drift, SolveError> {
    let t1 = *times.last().ok_or(SolveError::InvalidOption {
        name: "times",
        value: 0.0,
        reason: "at least one sample time is needed",
    })?;
    let i0 = invariants(y0);
    let (sol, status) = match solve(
        &mut Problem::from_system(sys, t0, t1, y0.to_vec()),
        method,
        &(*opts).clone().with_output(Output::At(times.to_vec())),
    ) {
        Ok(s) => (s, "ok".to_string()),
        Err(f) => {
            let msg = format!("failed: {}", f.error);
            (f.partial, msg)
        }
    };
    let rel = |now: f64, then: f64| {
        if then != 0.0 {
            ((now - then) / then).abs()
        } else {
            (now - then).abs()
        }
    };
    let drift = i0
        .iter()
        .enumerate()
        .map(|(k, (name, v0))| {
            (
                *name,
                sol.y.iter().map(|y| rel(invariants(y)[k].1, *v0)).collect(),
            )
        })
        .collect();
    Ok(Drift {
        method: method.name(),
        t: sol.t,
        drift,
        rhs_evals: sol.stats.rhs_evals,
        status,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problems;

    #[test]
    fn euler_drifts_and_rk4_far_less_on_kepler() {
        let p = problems::kepler_problem();
        let inv = p.invariants.unwrap();
        let times: Vec<f64> = (1..=50).map(|k| k as f64 * p.t1).collect();
        let o = Options::fixed(1e-3);
        let run = |name: &str| {
            let m = Method::by_name(name).unwrap();
            drift(m, p.system(), 0.0, &p.y0, &times, inv, &o).unwrap()
        };
        let (eu, rk) = (run("euler"), run("rk4"));
        let energy = |d: &Drift| d.drift[0].1.clone();
        let (ee, er) = (energy(&eu), energy(&rk));
        // Explicit Euler's energy error keeps growing orbit after orbit (a trend, not
        // noise: every tenth orbit is worse than the one ten before); rk4's stays tiny.
        assert!(
            ee[49] > 3.0 * ee[4] && ee[49] > 1e-2,
            "euler: {} → {}",
            ee[4],
            ee[49]
        );
        assert!(
            (0..40).step_by(10).all(|k| ee[k + 10] > ee[k]),
            "euler: {ee:?}"
        );
        assert!(er[49] < 1e-8, "rk4: {}", er[49]);
        assert_eq!(eu.drift[1].0, "angular_momentum");
    }
}
