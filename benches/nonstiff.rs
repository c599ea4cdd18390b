//! Non-stiff benchmarks: every adaptive Tangent method on AREN and PLEI, beside the
//! Rust peers `ode_solvers` (Dopri5, Dop853) and `diffsol` (Tsit45), in the same
//! process run and under the protocol of `shared/peers` (atol = rtol, error
//! `max |y − ref| / (|ref| + 1)`, a warm-up solve then the median of repeated complete
//! solves). A summary gives each solver's time at matched achieved error (log-log
//! interpolation on its Pareto front, no extrapolation) and Tangent's best ratio to the
//! fastest peer; it is printed and written to `target/nonstiff.json`. Criterion then
//! times each solver's run nearest to error 1e-6.
//!
//! `cargo bench --bench nonstiff` (add `-- --quick` for a three-tolerance sweep).

use criterion::Criterion;
use diffsol::{NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason, Vector};
use ode::problems::{self, Problem};
use ode::{Method, Options, Output};
use std::time::Instant;

/// One solve: y(t1) and the rhs evaluations it took.
type Run = Result<(Vec<f64>, usize), String>;

trait Solver {
    fn name(&self) -> String;
    fn run(&self, p: &Problem, rtol: f64) -> Run;
}

struct Tangent(Method);

fn tangent_run<const N: usize>(m: Method, p: &Problem, rtol: f64) -> Run {
    let mut y0 = [0.0; N];
    y0.copy_from_slice(&p.y0);
    let rhs = p.rhs;
    let f = move |t: f64, y: &[f64; N], dy: &mut [f64; N]| rhs(t, y, dy);
    let sol = ode::solve(m, f, p.t0, y0, p.t1, &Options::tol(rtol, rtol), Output::End)
        .map_err(|e| e.error.to_string())?;
    Ok((sol.y[0].to_vec(), sol.stats.rhs_evals))
}

impl Solver for Tangent {
    fn name(&self) -> String {
        format!("tangent-{}", self.0.name())
    }
    fn run(&self, p: &Problem, rtol: f64) -> Run {
        match p.dim() {
            4 => tangent_run::<4>(self.0, p, rtol),
            28 => tangent_run::<28>(self.0, p, rtol),
            n => Err(format!("no static size {n}")),
        }
    }
}

struct OdeSolvers {
    dop853: bool,
}

struct Sys<const N: usize>(fn(f64, &[f64], &mut [f64]));

impl<const N: usize> ode_solvers::System<f64, nalgebra::SVector<f64, N>> for Sys<N> {
    fn system(&self, t: f64, y: &nalgebra::SVector<f64, N>, dy: &mut nalgebra::SVector<f64, N>) {
        (self.0)(t, y.as_slice(), dy.as_mut_slice());
    }
}

fn ode_solvers_run<const N: usize>(dop853: bool, p: &Problem, rtol: f64) -> Run {
    use ode_solvers::{Dop853, Dopri5, OutputType};
    let y0 = nalgebra::SVector::<f64, N>::from_row_slice(&p.y0);
    let sys = Sys::<N>(p.rhs);
    // Sparse output (every accepted step), as in the peer harness: the crate's dense
    // output mislabels an extrapolated value as y(t1) in some cases.
    let (evals, y) = if dop853 {
        let mut s = Dop853::new(sys, p.t0, p.t1, p.t1, y0, rtol, rtol);
        s.set_output(OutputType::Sparse);
        let st = s.integrate().map_err(|e| e.to_string())?;
        (st.num_eval as usize, *s.y_out().last().ok_or("no output")?)
    } else {
        let mut s = Dopri5::new(sys, p.t0, p.t1, p.t1, y0, rtol, rtol);
        s.set_output(OutputType::Sparse);
        let st = s.integrate().map_err(|e| e.to_string())?;
        (st.num_eval as usize, *s.y_out().last().ok_or("no output")?)
    };
    Ok((y.as_slice().to_vec(), evals))
}

impl Solver for OdeSolvers {
    fn name(&self) -> String {
        if self.dop853 {
            "ode_solvers-dop853".into()
        } else {
            "ode_solvers-dopri5".into()
        }
    }
    fn run(&self, p: &Problem, rtol: f64) -> Run {
        match p.dim() {
            4 => ode_solvers_run::<4>(self.dop853, p, rtol),
            28 => ode_solvers_run::<28>(self.dop853, p, rtol),
            n => Err(format!("no static size {n}")),
        }
    }
}

struct DiffsolTsit45;

impl Solver for DiffsolTsit45 {
    fn name(&self) -> String {
        "diffsol-tsit45".into()
    }
    fn run(&self, p: &Problem, rtol: f64) -> Run {
        let nf = std::cell::Cell::new(0usize);
        let rhs = p.rhs;
        let y0 = p.y0.clone();
        let mut problem = OdeBuilder::<NalgebraMat<f64>>::new()
            .rtol(rtol)
            .atol([rtol])
            .rhs(|x: &[f64], _q: &[f64], t: f64, y: &mut [f64]| {
                nf.set(nf.get() + 1);
                rhs(t, x, y)
            })
            .init(
                |_q: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&y0),
                p.dim(),
            )
            .build()
            .map_err(|e| e.to_string())?;
        problem.ode_options.max_number_timesteps = 100_000_000;
        let mut s = problem.tsit45().map_err(|e| e.to_string())?;
        s.set_stop_time(p.t1).map_err(|e| e.to_string())?;
        loop {
            match s.step().map_err(|e| e.to_string())? {
                OdeSolverStopReason::TstopReached => break,
                OdeSolverStopReason::InternalTimestep => {}
                OdeSolverStopReason::RootFound(..) => return Err("unexpected root".into()),
            }
        }
        let y: Vec<f64> = s.state().y.clone_as_vec();
        drop(s);
        Ok((y, nf.get()))
    }
}

#[derive(Clone, Debug)]
struct Row {
    solver: String,
    problem: &'static str,
    rtol: f64,
    error: f64,
    seconds: f64,
    rhs_evals: usize,
    status: String,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The peers' protocol: a warm-up, then max(5, 0.2 s / t) (≤ 200) timed solves.
fn measure(s: &dyn Solver, p: &Problem, rtol: f64) -> Row {
    let mut row = Row {
        solver: s.name(),
        problem: p.name,
        rtol,
        error: f64::NAN,
        seconds: f64::NAN,
        rhs_evals: 0,
        status: "ok".into(),
    };
    let t = Instant::now();
    let first = s.run(p, rtol);
    let t0 = t.elapsed().as_secs_f64();
    match first {
        Err(e) => row.status = format!("failed: {e}"),
        Ok((y, evals)) => {
            row.error = p.error(&y).unwrap_or(f64::NAN);
            row.rhs_evals = evals;
            let reps = if t0 >= 0.5 {
                1
            } else {
                ((0.2 / t0.max(1e-9)).ceil() as usize).clamp(5, 200)
            };
            let mut samples: Vec<f64> = (0..reps)
                .map(|_| {
                    let t = Instant::now();
                    let r = s.run(p, rtol);
                    let dt = t.elapsed().as_secs_f64();
                    std::hint::black_box(r.ok());
                    dt
                })
                .collect();
            row.seconds = median(&mut samples);
        }
    }
    row
}

/// Time at achieved error `target` by log-log interpolation on the Pareto front;
/// `(time, exact)` where `exact = false` means the loosest run already beat the target.
fn time_at(rows: &[&Row], target: f64) -> Option<(f64, bool)> {
    let mut pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.status == "ok" && r.error.is_finite() && r.error > 0.0)
        .map(|r| (r.error, r.seconds))
        .collect();
    pts.sort_by(|a, b| a.1.total_cmp(&b.1));
    // Pareto front: each faster point kept only if no slower point... keep points whose
    // error is below every faster point's error.
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in pts {
        if front.last().is_none_or(|l| p.0 < l.0) {
            front.push(p);
        }
    }
    if let Some(first) = front.first() {
        if first.0 <= target {
            return Some((first.1, false));
        }
    }
    for w in front.windows(2) {
        let ((e0, t0), (e1, t1)) = (w[0], w[1]);
        if e0 >= target && e1 <= target {
            let f = (target.ln() - e0.ln()) / (e1.ln() - e0.ln());
            return Some(((t0.ln() + f * (t1.ln() - t0.ln())).exp(), true));
        }
    }
    None
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let rtols: Vec<f64> = if quick {
        vec![1e-4, 1e-7, 1e-10]
    } else {
        (3..=12).map(|k| 10f64.powi(-k)).collect()
    };
    let mut solvers: Vec<Box<dyn Solver>> = Method::all()
        .into_iter()
        .filter(|m| m.is_adaptive())
        .map(|m| Box::new(Tangent(m)) as Box<dyn Solver>)
        .collect();
    let n_tangent = solvers.len();
    solvers.push(Box::new(OdeSolvers { dop853: false }));
    solvers.push(Box::new(OdeSolvers { dop853: true }));
    solvers.push(Box::new(DiffsolTsit45));
    let probs = [problems::aren_problem(), problems::plei_problem()];
    let mut rows = Vec::new();
    for p in &probs {
        for (k, s) in solvers.iter().enumerate() {
            let low_order = k < n_tangent && s.name().ends_with("heun-euler");
            for &rtol in &rtols {
                // Heun–Euler needs ~1e7 steps below 1e-8: it is swept only to there.
                if low_order && rtol < 1e-8 {
                    continue;
                }
                rows.push(measure(s.as_ref(), p, rtol));
            }
        }
    }
    let mut summary = Vec::new();
    println!(
        "\n{:<6} {:>7} {:<22} {:>12} {:<22} {:>12} {:>7}",
        "prob", "error", "best tangent", "ms", "fastest peer", "ms", "ratio"
    );
    for p in &probs {
        for target in [1e-6, 1e-8] {
            let at = |name: &str| {
                let rs: Vec<&Row> = rows
                    .iter()
                    .filter(|r| r.problem == p.name && r.solver == name)
                    .collect();
                time_at(&rs, target)
            };
            let best = |names: &[String]| {
                names
                    .iter()
                    .filter_map(|n| at(n).map(|t| (n.clone(), t)))
                    .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))
            };
            let names: Vec<String> = solvers.iter().map(|s| s.name()).collect();
            let ours = best(&names[..n_tangent]);
            let peer = best(&names[n_tangent..]);
            if let (Some((on, (ot, _))), Some((pn, (pt, _)))) = (&ours, &peer) {
                println!(
                    "{:<6} {:>7.0e} {:<22} {:>12.4} {:<22} {:>12.4} {:>7.2}",
                    p.name,
                    target,
                    on,
                    ot * 1e3,
                    pn,
                    pt * 1e3,
                    ot / pt
                );
                summary.push(serde_json::json!({"problem": p.name, "target_error": target, "tangent": on, "tangent_ms": ot * 1e3, "peer": pn, "peer_ms": pt * 1e3, "ratio": ot / pt}));
            }
        }
    }
    println!("\nper solver at error 1e-6 (ms):");
    for p in &probs {
        for s in &solvers {
            let rs: Vec<&Row> = rows
                .iter()
                .filter(|r| r.problem == p.name && r.solver == s.name())
                .collect();
            if let Some((t, exact)) = time_at(&rs, 1e-6) {
                println!(
                    "  {:<5} {:<22} {}{:.4}",
                    p.name,
                    s.name(),
                    if exact { "" } else { "<=" },
                    t * 1e3
                );
            }
        }
    }
    let json = serde_json::json!({
        "protocol": "atol = rtol; err = max|y - ref|/(|ref| + 1); median of complete solves after a warm-up",
        "summary": summary,
        "runs": rows.iter().map(|r| serde_json::json!({"solver": r.solver, "problem": r.problem, "rtol": r.rtol, "error": r.error, "wall_seconds": r.seconds, "rhs_evals": r.rhs_evals, "status": r.status})).collect::<Vec<_>>(),
    });
    let _ = std::fs::create_dir_all("target");
    let _ = std::fs::write(
        "target/nonstiff.json",
        serde_json::to_string_pretty(&json).unwrap_or_default(),
    );
    println!("\nwrote target/nonstiff.json");

    // Criterion, at each solver's run nearest to error 1e-6 on each problem.
    let mut c = Criterion::default()
        .sample_size(20)
        .measurement_time(std::time::Duration::from_millis(800))
        .warm_up_time(std::time::Duration::from_millis(200))
        .configure_from_args();
    for p in &probs {
        let mut g = c.benchmark_group(format!("{}-err1e-6", p.name));
        for s in &solvers {
            let near = rows
                .iter()
                .filter(|r| {
                    r.problem == p.name
                        && r.solver == s.name()
                        && r.status == "ok"
                        && r.error.is_finite()
                })
                .min_by(|a, b| {
                    (a.error.ln() - (1e-6f64).ln())
                        .abs()
                        .total_cmp(&(b.error.ln() - (1e-6f64).ln()).abs())
                });
            if let Some(r) = near {
                let rtol = r.rtol;
                g.bench_function(format!("{} rtol={rtol:.0e}", s.name()), |b| {
                    b.iter(|| s.run(p, rtol))
                });
            }
        }
        g.finish();
    }
    c.final_summary();
}
