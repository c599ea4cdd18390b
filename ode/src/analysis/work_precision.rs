//! Work-precision: achieved error against run time and against rhs evaluations, per
//! method and tolerance (or step size, for fixed-step methods).
//!
//! Error is measured at the end point with the shared metric
//! `max_i |y_i − ref_i| / (|ref_i| + eta)`, and in L2 over 100 uniform times of the
//! dense output against a reference trajectory. Times are medians of repeated
//! complete solves after a warm-up. A failed run is recorded with its error message,
//! never dropped.

use crate::methods::Method;
use crate::problems::relative_error;
use crate::{solve, Options, Output, System};
use std::time::Instant;

/// Where the reference came from, named in the study's output.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// End value.
    pub end: Vec<f64>,
    /// Trajectory at [`Reference::times`].
    pub trajectory: Vec<Vec<f64>>,
    /// The 100 uniform comparison times.
    pub times: Vec<f64>,
    /// e.g. `"stored reference (Hairer et al.) + vern9 at rtol 1e-13 for the trajectory"`.
    pub source: String,
}

/// One measured run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Method name.
    pub method: &'static str,
    /// Relative tolerance (adaptive methods).
    pub rtol: Option<f64>,
    /// Absolute tolerance (adaptive methods).
    pub atol: Option<f64>,
    /// Step size (fixed-step methods).
    pub h: Option<f64>,
    /// End-point error.
    pub error: f64,
    /// L2 error over the uniform times.
    pub error_l2: f64,
    /// Median wall time of a complete solve.
    pub wall_seconds: f64,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
    /// `"ok"` or `"failed: …"`.
    pub status: String,
}

/// Computes the reference: the stored end value if given, otherwise vern9 at
/// rtol = atol = 1e-13; the trajectory always from vern9 at that tolerance.
pub fn reference<F: System<f64, Vec<f64>>>(
    make: impl Fn() -> F,
    t0: f64,
    y0: &[f64],
    t1: f64,
    stored: Option<&[f64]>,
) -> Result<Reference, crate::SolveError> {
    let times: Vec<f64> = (0..100).map(|i| t0 + (t1 - t0) * i as f64 / 99.0).collect();
    let m = Method::by_name("vern9")?;
    let sol = solve(
        m,
        make(),
        t0,
        y0.to_vec(),
        t1,
        &Options::tol(1e-13, 1e-13),
        Output::At(times.clone()),
    )
    .map_err(|f| f.error)?;
    let (end, source) = match stored {
        Some(r) => (
            r.to_vec(),
            "stored reference value; trajectory by vern9 at rtol = atol = 1e-13".to_string(),
        ),
        None => (
            sol.y[99].clone(),
            "vern9 at rtol = atol = 1e-13".to_string(),
        ),
    };
    Ok(Reference {
        end,
        trajectory: sol.y,
        times,
        source,
    })
}

fn l2(ys: &[Vec<f64>], refs: &[Vec<f64>], eta: f64) -> f64 {
    let mut acc = 0.0;
    for (y, r) in ys.iter().zip(refs) {
        let e = relative_error(y, r, eta);
        acc += e * e;
    }
    (acc / ys.len().max(1) as f64).sqrt()
}

/// Measures one configuration: a warm-up solve, then the median of complete solves
/// repeated until `budget` seconds are spent (at least 3, at most 100).
pub fn measure<F: System<f64, Vec<f64>>>(
    method: Method,
    make: &impl Fn() -> F,
    t0: f64,
    y0: &[f64],
    t1: f64,
    opts: &Options<f64>,
    reference: &Reference,
    eta: f64,
    budget: f64,
) -> Run {
    let mut run = Run {
        method: method.name(),
        rtol: opts.h.is_none().then_some(opts.rtol),
        atol: match (&opts.atol, opts.h) {
            (crate::Atol::Scalar(a), None) => Some(*a),
            _ => None,
        },
        h: opts.h,
        error: f64::NAN,
        error_l2: f64::NAN,
        wall_seconds: f64::NAN,
        rhs_evals: 0,
        status: "ok".into(),
    };
    let once = || {
        solve(
            method,
            make(),
            t0,
            y0.to_vec(),
            t1,
            opts,
            Output::At(reference.times.clone()),
        )
        .map_err(|f| f.error)
    };
    let start = Instant::now();
    let first = once();
    let t_warm = start.elapsed().as_secs_f64();
    match first {
        Err(e) => run.status = format!("failed: {e}"),
        Ok(sol) => {
            run.error = relative_error(&sol.y[sol.y.len() - 1], &reference.end, eta);
            run.error_l2 = l2(&sol.y, &reference.trajectory, eta);
            run.rhs_evals = sol.stats.rhs_evals;
            let reps = ((budget / t_warm.max(1e-9)) as usize).clamp(3, 100);
            let mut ts: Vec<f64> = (0..reps)
                .map(|_| {
                    let s = Instant::now();
                    let r = once();
                    let dt = s.elapsed().as_secs_f64();
                    std::hint::black_box(r.is_ok());
                    dt
                })
                .collect();
            ts.sort_by(f64::total_cmp);
            run.wall_seconds = ts[ts.len() / 2];
        }
    }
    run
}

/// The sweep: adaptive methods over `rtols` (atol = eta·rtol, as the peer protocol),
/// fixed-step methods over `steps` equal steps.
pub fn study<F: System<f64, Vec<f64>>>(
    methods: &[Method],
    make: impl Fn() -> F,
    t0: f64,
    y0: &[f64],
    t1: f64,
    eta: f64,
    rtols: &[f64],
    steps: &[usize],
    reference: &Reference,
    budget: f64,
    mut progress: impl FnMut(usize, usize),
) -> Vec<Run> {
    let total: usize = methods
        .iter()
        .map(|m| {
            if m.is_adaptive() {
                rtols.len()
            } else {
                steps.len()
            }
        })
        .sum();
    let mut done = 0;
    let mut out = Vec::new();
    for &m in methods {
        if m.is_adaptive() {
            for &rtol in rtols {
                let o = Options::tol(rtol, eta * rtol);
                out.push(measure(m, &make, t0, y0, t1, &o, reference, eta, budget));
                done += 1;
                progress(done, total);
            }
        } else {
            for &n in steps {
                let o = Options::fixed((t1 - t0).abs() / n as f64);
                out.push(measure(m, &make, t0, y0, t1, &o, reference, eta, budget));
                done += 1;
                progress(done, total);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problems;

    #[test]
    fn errors_fall_as_tolerances_fall_and_failures_are_kept() {
        let p = problems::aren_problem();
        let r = reference(|| p.system(), p.t0, &p.y0, p.t1, p.reference.as_deref()).unwrap();
        // The trajectory reference agrees with the stored end value.
        assert!(relative_error(&r.trajectory[99], &r.end, 1.0) < 1e-8);
        let ms = [
            Method::by_name("dop853").unwrap(),
            Method::by_name("rk4").unwrap(),
        ];
        let runs = study(
            &ms,
            || p.system(),
            p.t0,
            &p.y0,
            p.t1,
            1.0,
            &[1e-5, 1e-8, 1e-11],
            &[2000, 8000, 32000],
            &r,
            0.0,
            |_, _| {},
        );
        assert_eq!(runs.len(), 6);
        for w in [&runs[0..3], &runs[3..6]] {
            assert!(w.iter().all(|r| r.status == "ok"));
            assert!(w[0].error > w[1].error && w[1].error > w[2].error, "{w:?}");
            assert!(w[0].rhs_evals < w[2].rhs_evals);
        }
        // A run that cannot finish is recorded as failed, not dropped.
        let mut o = Options::tol(1e-10, 1e-10);
        o.max_steps = 5;
        let failed = measure(ms[0], &|| p.system(), p.t0, &p.y0, p.t1, &o, &r, 1.0, 0.0);
        assert!(
            failed.status.starts_with("failed: maximum number of steps"),
            "{}",
            failed.status
        );
    }
}
