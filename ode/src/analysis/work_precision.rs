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
use crate::{solve, Options, Output, Problem, State, System};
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

/// How the reference trajectory is computed: a method and its (tight) tolerances.
#[derive(Debug, Clone, Copy)]
pub struct ReferenceMethod {
    /// The method.
    pub method: Method,
    /// Its rtol.
    pub rtol: f64,
    /// Its atol.
    pub atol: f64,
}

impl ReferenceMethod {
    /// vern9 at rtol = atol = 1e-13, for non-stiff problems.
    pub fn nonstiff() -> Self {
        Self {
            method: Method::by_name("vern9").expect("registered"),
            rtol: 1e-13,
            atol: 1e-13,
        }
    }
    /// radau5 at rtol 1e-12 and atol 1e-12·η, for stiff ones.
    pub fn stiff(eta: f64) -> Self {
        Self {
            method: Method::by_name("radau5").expect("registered"),
            rtol: 1e-12,
            atol: 1e-12 * eta,
        }
    }
}

/// Computes the reference: the stored end value if given, otherwise the end of the
/// reference trajectory, which `how` computes at 100 uniform times.
pub fn reference<F: System<f64, Vec<f64>>>(
    make: impl Fn() -> F, t0: f64, y0: &[f64], t1: f64, stored: Option<&[f64]>,
    how: ReferenceMethod,
) -> Result<Reference, crate::SolveError> {
    let times: Vec<f64> = (0..100).map(|i| t0 + (t1 - t0) * i as f64 / 99.0).collect();
    let sol = solve(
        &mut Problem::from_system(make(), t0, t1, y0.to_vec()),
        how.method,
        &Options::tol(how.rtol, how.atol)
            .clone()
            .with_output(Output::At(times.clone())),
    )
    .map_err(|f| f.error)?;
    let by = format!(
        "{} at rtol = {}, atol = {}",
        how.method.name(),
        short_float(how.rtol),
        short_float(how.atol)
    );
    let (end, source) = match stored {
        Some(r) => (
            r.to_vec(),
            format!("stored reference value; trajectory by {by}"),
        ),
        None => (sol.y[99].clone(), by),
    };
    Ok(Reference {
        end,
        trajectory: sol.y,
        times,
        source,
    })
}

fn l2<S: State<f64>>(ys: &[S], refs: &[Vec<f64>], eta: f64) -> f64 {
    let mut acc = 0.0;
    for (y, r) in ys.iter().zip(refs) {
        let e = relative_error(y.as_slice(), r, eta);
        acc += e * e;
    }
    (acc / ys.len().max(1) as f64).sqrt()
}

/// Measures one configuration: a first solve with output at the reference's times
/// (its end error and its trajectory error are reported), then the same solve without
/// those output times (the solve a user would time, and the one the benches time): its
/// f evaluations, and its median time repeated until `budget` seconds are spent (at
/// least 3, at most 100). Any state type serves: a static array for a small system
/// costs what the library costs with it.
pub fn measure<S: State<f64>, F: System<f64, S>>(
    method: Method, make: &impl Fn() -> F, t0: f64, y0: &S, t1: f64, opts: &Options<f64>,
    reference: &Reference, eta: f64, budget: f64,
) -> Run {
    let mut run = Run {
        method: method.name(),
        rtol: opts.steps.h.is_none().then_some(opts.tol.rtol),
        atol: match (&opts.tol.atol, opts.steps.h) {
            (crate::Atol::Scalar(a), None) => Some(*a),
            _ => None,
        },
        h: opts.steps.h,
        error: f64::NAN,
        error_l2: f64::NAN,
        wall_seconds: f64::NAN,
        rhs_evals: 0,
        status: "ok".into(),
    };
    let sampled = (*opts)
        .clone()
        .with_output(Output::At(reference.times.clone()));
    let once = |o: &Options<f64>| {
        solve(
            &mut Problem::from_system(make(), t0, t1, y0.clone()),
            method,
            o,
        )
        .map_err(|f| f.error)
    };
    let first = once(&sampled);
    let start = Instant::now();
    let plain = once(opts);
    let t_warm = start.elapsed().as_secs_f64();
    match first.and_then(|s| plain.map(|p| (s, p))) {
        Err(e) => run.status = format!("failed: {e}"),
        Ok((sol, plain)) => {
            run.error = relative_error(sol.y[sol.y.len() - 1].as_slice(), &reference.end, eta);
            run.error_l2 = l2(&sol.y, &reference.trajectory, eta);
            // The timed solve's count: the sampled one adds the extra stages some
            // interpolants need (vern7, vern9, dop853), which no timed solve computes.
            run.rhs_evals = plain.stats.rhs_evals;
            let reps = ((budget / t_warm.max(1e-9)) as usize).clamp(3, 100);
            let mut ts: Vec<f64> = (0..reps)
                .map(|_| {
                    let s = Instant::now();
                    let r = once(opts);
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
pub fn study<S: State<f64>, F: System<f64, S>>(
    methods: &[Method], make: impl Fn() -> F, t0: f64, y0: &S, t1: f64, eta: f64, rtols: &[f64],
    steps: &[usize], reference: &Reference, budget: f64, mut progress: impl FnMut(usize, usize),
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

/// A tolerance to four significant digits, trailing zeros dropped: atol is often
/// η·rtol, whose product prints as 9.999999999999999e-19 in full.
fn short_float(x: f64) -> String {
    let s = format!("{x:.3e}");
    match s.split_once('e') {
        Some((m, e)) => format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.')),
        None => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problems;

    /// The reference trajectory of a registry problem (with its analytic Jacobian).
    fn reference_for(p: &problems::Reference, how: ReferenceMethod) -> Reference {
        let stored = p.reference.as_deref();
        reference(|| p.full_system(), p.t0, &p.y0, p.t1, stored, how).unwrap()
    }

    /// [`study`] on a registry problem, with its error floor and no time budget.
    fn sweep(
        p: &problems::Reference, ms: &[Method], rtols: &[f64], steps: &[usize], r: &Reference,
    ) -> Vec<Run> {
        let sys = || p.full_system();
        study(
            ms,
            sys,
            p.t0,
            &p.y0,
            p.t1,
            p.eta,
            rtols,
            steps,
            r,
            0.0,
            |_, _| {},
        )
    }

    fn methods(names: &[&str]) -> Vec<Method> {
        names.iter().map(|n| Method::by_name(n).unwrap()).collect()
    }

    #[test]
    fn tolerances_print_short() {
        assert_eq!(short_float(1e-12 * 1e-6), "1e-18");
        assert_eq!(short_float(2.5e-7), "2.5e-7");
        assert_eq!(short_float(1.0), "1e0");
        assert_eq!(short_float(1.234_56e-3), "1.235e-3");
    }

    #[test]
    fn errors_fall_as_tolerances_fall_and_failures_are_kept() {
        let p = problems::aren_problem();
        let r = reference_for(&p, ReferenceMethod::nonstiff());
        // The trajectory reference agrees with the stored end value.
        assert!(relative_error(&r.trajectory[99], &r.end, 1.0) < 1e-8);
        let ms = methods(&["dop853", "rk4"]);
        let runs = sweep(&p, &ms, &[1e-5, 1e-8, 1e-11], &[2000, 8000, 32000], &r);
        assert_eq!(runs.len(), 6);
        for w in [&runs[0..3], &runs[3..6]] {
            assert!(w.iter().all(|r| r.status == "ok"));
            assert!(w[0].error > w[1].error && w[1].error > w[2].error, "{w:?}");
            assert!(w[0].rhs_evals < w[2].rhs_evals);
        }
        // The count is the timed solve's: dop853's interpolant adds three stages a step
        // to the sampled solve only.
        let plain = solve(
            &mut Problem::from_system(p.system(), p.t0, p.t1, p.y0.clone()),
            ms[0],
            &Options::tol(1e-8, 1e-8),
        )
        .unwrap();
        assert_eq!(runs[1].rhs_evals, plain.stats.rhs_evals);
        // A run that cannot finish is recorded as failed, not dropped.
        let mut o = Options::tol(1e-10, 1e-10);
        o.steps.max_steps = 5;
        let failed = measure(ms[0], &|| p.system(), p.t0, &p.y0, p.t1, &o, &r, 1.0, 0.0);
        assert!(
            failed.status.starts_with("failed: maximum number of steps"),
            "{}",
            failed.status
        );
    }

    #[test]
    fn stiff_reference_and_sweep_on_rober() {
        let p = problems::rober40_problem();
        let r = reference_for(&p, ReferenceMethod::stiff(p.eta));
        // radau5's trajectory end agrees with the stored reference.
        assert!(relative_error(&r.trajectory[99], &r.end, p.eta) < 1e-8);
        assert!(r.source.contains("radau5"));
        let runs = sweep(
            &p,
            &methods(&["radau5", "bdf"]),
            &[1e-4, 1e-7, 1e-10],
            &[],
            &r,
        );
        for w in [&runs[0..3], &runs[3..6]] {
            assert!(w.iter().all(|r| r.status == "ok"), "{w:?}");
            assert!(w[0].error > w[2].error, "{w:?}");
        }
    }
}
