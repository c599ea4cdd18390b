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

mod common;

use common::{measure, per_solver, summary, write_report, Out, Row, Run, Solver};
use criterion::Criterion;
use diffsol::{NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason, Vector};
use ode::problems::{self, Reference};
use ode::{Method, Options};

struct Tangent(Method);

fn tangent_run<const N: usize>(m: Method, p: &Reference, rtol: f64, atol: f64) -> Run {
    let mut y0 = [0.0; N];
    y0.copy_from_slice(&p.y0);
    let rhs = p.rhs;
    let f = move |t: f64, y: &[f64; N], dy: &mut [f64; N]| rhs(t, y, dy);
    let sol = ode::solve(
        &mut ode::Problem::from_system(f, p.t0, p.t1, y0),
        m,
        &Options::tol(rtol, atol),
    )
    .map_err(|e| e.error.to_string())?;
    Ok(Out {
        y: sol.y[0].to_vec(),
        rhs: sol.stats.rhs_evals,
        steps: sol.stats.accepted,
        ..Out::default()
    })
}

impl Solver for Tangent {
    fn name(&self) -> String {
        format!("tangent-{}", self.0.name())
    }
    fn run(&self, p: &Reference, rtol: f64, atol: f64) -> Run {
        match p.dim() {
            4 => tangent_run::<4>(self.0, p, rtol, atol),
            28 => tangent_run::<28>(self.0, p, rtol, atol),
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

fn ode_solvers_run<const N: usize>(dop853: bool, p: &Reference, rtol: f64, atol: f64) -> Run {
    use ode_solvers::{Dop853, Dopri5, OutputType};
    let y0 = nalgebra::SVector::<f64, N>::from_row_slice(&p.y0);
    let sys = Sys::<N>(p.rhs);
    // Sparse output (every accepted step), as in the peer harness: the crate's dense
    // output mislabels an extrapolated value as y(t1) in some cases.
    let (evals, y) = if dop853 {
        let mut s = Dop853::new(sys, p.t0, p.t1, p.t1, y0, rtol, atol);
        s.set_output(OutputType::Sparse);
        let st = s.integrate().map_err(|e| e.to_string())?;
        (st.num_eval as usize, *s.y_out().last().ok_or("no output")?)
    } else {
        let mut s = Dopri5::new(sys, p.t0, p.t1, p.t1, y0, rtol, atol);
        s.set_output(OutputType::Sparse);
        let st = s.integrate().map_err(|e| e.to_string())?;
        (st.num_eval as usize, *s.y_out().last().ok_or("no output")?)
    };
    Ok(Out {
        y: y.as_slice().to_vec(),
        rhs: evals,
        ..Out::default()
    })
}

impl Solver for OdeSolvers {
    fn name(&self) -> String {
        if self.dop853 {
            "ode_solvers-dop853".into()
        } else {
            "ode_solvers-dopri5".into()
        }
    }
    fn run(&self, p: &Reference, rtol: f64, atol: f64) -> Run {
        match p.dim() {
            4 => ode_solvers_run::<4>(self.dop853, p, rtol, atol),
            28 => ode_solvers_run::<28>(self.dop853, p, rtol, atol),
            n => Err(format!("no static size {n}")),
        }
    }
}

struct DiffsolTsit45;

impl Solver for DiffsolTsit45 {
    fn name(&self) -> String {
        "diffsol-tsit45".into()
    }
    fn run(&self, p: &Reference, rtol: f64, atol: f64) -> Run {
        let nf = std::cell::Cell::new(0usize);
        let rhs = p.rhs;
        let (y0, n) = (p.y0.clone(), p.dim());
        let init = move |_q: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&y0);
        let mut problem = OdeBuilder::<NalgebraMat<f64>>::new()
            .rtol(rtol)
            .atol([atol])
            .rhs(|x: &[f64], _q: &[f64], t: f64, y: &mut [f64]| {
                nf.set(nf.get() + 1);
                rhs(t, x, y)
            })
            .init(init, n)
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
        Ok(Out {
            y,
            rhs: nf.get(),
            ..Out::default()
        })
    }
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
        .filter(|m| m.is_adaptive() && !m.info().implicit)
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
    let names: Vec<String> = solvers.iter().map(|s| s.name()).collect();
    let pnames: Vec<&str> = probs.iter().map(|p| p.name).collect();
    let summary = summary(
        &rows,
        &pnames,
        &[1e-6, 1e-8],
        &names[..n_tangent],
        &names[n_tangent..],
    );
    per_solver(&rows, &pnames, &names, 1e-6);
    let json = serde_json::json!({
        "protocol": "atol = rtol; err = max|y - ref|/(|ref| + 1); median of complete solves after a warm-up",
        "summary": summary,
        "runs": rows.iter().map(Row::json).collect::<Vec<_>>(),
    });
    write_report("nonstiff", &json);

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
                    b.iter(|| s.run(p, rtol, rtol))
                });
            }
        }
        g.finish();
    }
    c.final_summary();
}
