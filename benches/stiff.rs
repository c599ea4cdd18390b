//! Stiff benchmarks: Tangent's implicit methods on ROBER, HIRES, VDPOL, OREGO,
//! BRUSS2D and the index-1 DAEs ROBER-DAE, CHEMAKZO and TRANSAMP (`--only dae`) beside
//! `diffsol` (BDF, ESDIRK34, TR-BDF2; BDF with the mass matrix on the DAEs) in the same
//! process run, and
//! SUNDIALS CVODE (BDF with dense LU, or KLU for BRUSS2D) through the C harness of
//! `shared/peers`, which this bench builds against Debian's SUNDIALS 6.4.1 static
//! libraries (fetched with `apt-get download` into `target/cvode/` when absent).
//!
//! Protocol of `shared/peers`: atol = η·rtol, error `max |y − ref| / (|ref| + η)`,
//! rtol 1e-4 … 1e-12 (BRUSS2D: 1e-4 … 1e-8), a warm-up then the median of complete
//! solves; every solver gets the problem's analytic Jacobian (diffsol as J·v products,
//! from which it assembles the matrix). Output: work-precision tables (error, time,
//! rhs and Jacobian evaluations), the time of each solver at errors 1e-6 and 1e-10,
//! Tangent's best against the fastest peer, `auto` against the best stiff method, and
//! BRUSS2D's growth with N for dense and sparse LU. Written to `target/stiff.json`.
//!
//! `cargo bench --bench stiff` (`-- --quick` for rtol 1e-4, 1e-7, 1e-10 only;
//! `-- --no-cvode` to skip the C harnesses (CVODE, and IDA for the DAEs); `-- --only rober,hires` to pick problems;
//! `-- --solvers radau5,diffsol-bdf` to pick solvers by part of their name).

mod common;
#[path = "stiff/peers.rs"]
mod peers;

use common::{measure, median, per_solver, summary, time_at, write_report, Out, Row, Run, Solver};
use ode::problems::{self, Reference};
use ode::{LinearSolver, Method, Options};
use peers::{build_cvode, build_ida, harness_rows, Diffsol};
use std::time::Instant;

struct Tangent {
    method: Method,
    linear: LinearSolver,
}

impl Solver for Tangent {
    fn name(&self) -> String {
        match self.linear {
            LinearSolver::Sparse => format!("tangent-{}-sparse", self.method.name()),
            _ => format!("tangent-{}", self.method.name()),
        }
    }
    fn run(&self, p: &Reference, rtol: f64, atol: f64) -> Run {
        let mut o = Options::tol(rtol, atol);
        o.linear = self.linear.clone();
        o.steps.max_steps = 100_000_000;
        let s = ode::solve(
            &mut ode::Problem::from_system(p.full_system(), p.t0, p.t1, p.y0.clone()),
            self.method,
            &o,
        )
        .map_err(|f| f.error.to_string())?;
        Ok(Out {
            y: s.y[0].clone(),
            rhs: s.stats.rhs_evals,
            jac: s.stats.jac_evals,
            lu: s.stats.lu_decomps,
            steps: s.stats.accepted,
        })
    }
}

fn print_table(rows: &[Row], problem: &str) {
    println!("\n## {problem}\n\n| solver | rtol | error | ms | rhs | jac | lu | steps |\n|---|---|---|---|---|---|---|---|");
    for r in rows.iter().filter(|r| r.problem == problem) {
        if r.status == "ok" {
            println!(
                "| {} | {:.0e} | {:.2e} | {:.4} | {} | {} | {} | {} |",
                r.solver,
                r.rtol,
                r.error,
                r.seconds * 1e3,
                r.out.rhs,
                r.out.jac,
                r.out.lu,
                r.out.steps
            );
        } else {
            println!("| {} | {:.0e} | {} | | | | | |", r.solver, r.rtol, r.status);
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let no_cvode = args.iter().any(|a| a == "--no-cvode");
    let only: Option<Vec<String>> = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1))
        .map(|s| s.split(',').map(|x| x.to_lowercase()).collect());
    // `--solvers radau5,diffsol-bdf`: only solvers whose name contains one of these.
    let solver_filter: Option<Vec<String>> = args
        .iter()
        .position(|a| a == "--solvers")
        .and_then(|i| args.get(i + 1))
        .map(|s| s.split(',').map(|x| x.to_lowercase()).collect());
    let keep = |name: &str| {
        solver_filter
            .as_ref()
            .is_none_or(|o| o.iter().any(|x| name.contains(x.as_str())))
    };
    let dense_rtols: Vec<f64> = if quick {
        vec![1e-4, 1e-7, 1e-10]
    } else {
        (4..=12).map(|k| 10f64.powi(-k)).collect()
    };
    let sparse_rtols: Vec<f64> = if quick {
        vec![1e-4, 1e-6, 1e-8]
    } else {
        (4..=8).map(|k| 10f64.powi(-k)).collect()
    };
    let cvode = harness("CVODE", no_cvode, build_cvode);

    let tangent_dense = ours(
        &[
            "radau5",
            "bdf",
            "ndf",
            "rodas5p",
            "rodas4",
            "sdirk4",
            "kvaerno4",
            "tr-bdf2",
            "rosenbrock23",
            "auto",
        ],
        LinearSolver::Dense,
    );
    let diffsol_dense: Vec<Box<dyn Solver>> = ["bdf", "esdirk34", "tr_bdf2"]
        .iter()
        .map(|m| {
            Box::new(Diffsol {
                method: m,
                sparse: false,
            }) as Box<dyn Solver>
        })
        .collect();
    let tangent_sparse = ours(&["bdf", "radau5", "sdirk4"], LinearSolver::Sparse);
    // The methods that take a mass matrix, for the DAEs.
    let tangent_dae = ours(
        &["radau5", "bdf", "ndf", "rodas5p", "rodas4", "auto"],
        LinearSolver::Dense,
    );
    let diffsol_sparse: Vec<Box<dyn Solver>> = ["bdf", "esdirk34"]
        .iter()
        .map(|m| {
            Box::new(Diffsol {
                method: m,
                sparse: true,
            }) as Box<dyn Solver>
        })
        .collect();

    let want = |name: &str| only.as_ref().is_none_or(|o| o.iter().any(|x| x == name));
    let mut rows: Vec<Row> = Vec::new();
    let mut problems_run: Vec<&'static str> = Vec::new();
    let mut ours: Vec<String> = Vec::new();
    let mut peers: Vec<String> = Vec::new();
    let small = [
        problems::rober_problem(),
        problems::hires_problem(),
        problems::vdpol_problem(),
        problems::orego_problem(),
    ];
    for p in small.iter().filter(|p| want(p.name)) {
        problems_run.push(p.name);
        let solvers = chosen(tangent_dense.iter().chain(&diffsol_dense), &keep);
        let harness = run_with(&cvode, "cvode", "bdf-dense");
        rows.extend(interleaved(&solvers, p, &dense_rtols, harness));
    }
    // The index-1 DAEs: the methods that take a mass matrix, diffsol's BDF with its
    // mass matrix, and SUNDIALS IDA (CVODE has no mass matrix).
    let ida = harness("IDA", no_cvode, build_ida);
    let diffsol_dae: [Box<dyn Solver>; 1] = [Box::new(Diffsol {
        method: "bdf",
        sparse: false,
    })];
    let daes = [
        problems::rober_dae_problem(),
        problems::chemakzo_problem(),
        problems::transamp_problem(),
    ];
    for p in daes.iter().filter(|p| want(p.name) || want("dae")) {
        problems_run.push(p.name);
        let solvers = chosen(tangent_dae.iter().chain(&diffsol_dae), &keep);
        let harness = run_with(&ida, "ida", "dense");
        rows.extend(interleaved(&solvers, p, &dense_rtols, harness));
    }
    for n in [16usize, 32, 64] {
        let p = problems::bruss2d_problem(n).expect("built-in size");
        if !want(p.name) && !want("bruss2d") {
            continue;
        }
        problems_run.push(p.name);
        let solvers = chosen(tangent_sparse.iter().chain(&diffsol_sparse), &keep);
        let harness = run_with(&cvode, "cvode", "bdf-klu-amd");
        rows.extend(interleaved(&solvers, &p, &sparse_rtols, harness));
    }
    for s in tangent_dense.iter().chain(&tangent_sparse) {
        ours.push(s.name());
    }
    for s in diffsol_dense.iter().chain(&diffsol_sparse) {
        peers.push(s.name());
    }
    peers.push("cvode-bdf-dense".into());
    peers.push("ida-dense".into());
    peers.push("cvode-bdf-klu-amd".into());

    for p in &problems_run {
        print_table(&rows, p);
    }
    let summ = summary(&rows, &problems_run, &[1e-6, 1e-10], &ours, &peers);
    let mut all = ours.clone();
    all.extend(peers.iter().cloned());
    per_solver(&rows, &problems_run, &all, 1e-6);

    // auto against the best stiff method alone, at error 1e-6.
    println!("\nauto against the best single stiff method (error 1e-6):");
    let mut auto_json = Vec::new();
    for p in problems_run.iter().filter(|p| !p.starts_with("bruss")) {
        let at = |name: &str| {
            let rs: Vec<&Row> = rows
                .iter()
                .filter(|r| r.problem == *p && r.solver == name)
                .collect();
            time_at(&rs, 1e-6)
        };
        let best = ours
            .iter()
            .filter(|n| !n.ends_with("auto") && !n.ends_with("-sparse"))
            .filter_map(|n| at(n).map(|t| (n.clone(), t.0)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let (Some((auto_t, _)), Some((bn, bt))) = (at("tangent-auto"), best) {
            println!(
                "  {p:<8} auto {:.4} ms, {bn} {:.4} ms: {:.2}x",
                auto_t * 1e3,
                bt * 1e3,
                auto_t / bt
            );
            auto_json.push(serde_json::json!({"problem": p, "auto_ms": auto_t * 1e3, "best": bn, "best_ms": bt * 1e3, "ratio": auto_t / bt}));
        }
    }

    // BRUSS2D growth with N: dense vs sparse LU at rtol 1e-6 (BDF).
    println!("\nBRUSS2D, tangent-bdf at rtol 1e-6: seconds by N (n = 2N²)");
    let mut scale = Vec::new();
    if want("bruss2d") || only.is_none() {
        let ns: &[usize] = if quick {
            &[16, 32, 64]
        } else {
            &[16, 32, 64, 128]
        };
        for &n in ns {
            let p = problems::bruss2d_problem(n).expect("built-in size");
            let mut line = serde_json::json!({"N": n, "n": 2 * n * n});
            for (label, lin) in [
                ("sparse", LinearSolver::Sparse),
                ("dense", LinearSolver::Dense),
            ] {
                // A dense n×n LU costs 2n³/3 flops and 8n² bytes: run it up to n = 2048.
                if lin == LinearSolver::Dense && n > 32 {
                    let gb = 8.0 * (2 * n * n) as f64 * (2 * n * n) as f64 / 1e9;
                    println!("  N={n:<4} {label:<6} not run: the iteration matrix alone is {gb:.1} GB and each LU ~{:.0e} flops", 2.0 / 3.0 * ((2 * n * n) as f64).powi(3));
                    continue;
                }
                let s = Tangent {
                    method: Method::by_name("bdf").unwrap(),
                    linear: lin,
                };
                let mut times = Vec::new();
                let mut err = f64::NAN;
                for _ in 0..if n >= 64 { 1 } else { 3 } {
                    let t = Instant::now();
                    let r = s.run(&p, 1e-6, 1e-6);
                    times.push(t.elapsed().as_secs_f64());
                    if let (Ok(o), Some(_)) = (&r, &p.reference) {
                        err = p.error(&o.y).unwrap_or(f64::NAN);
                    }
                }
                let t = median(&mut times);
                // N = 128 has no stored reference solution.
                let note = if p.reference.is_some() {
                    format!("error {err:.1e}")
                } else {
                    "no reference to measure the error".to_string()
                };
                println!("  N={n:<4} {label:<6} {t:.3} s  ({note})");
                line[label] = serde_json::json!(t);
            }
            scale.push(line);
        }
        // Fitted exponent p in t ~ n^p over the sparse runs.
        let pts: Vec<(f64, f64)> = scale
            .iter()
            .filter_map(|l| Some(((l["n"].as_f64()?).ln(), l["sparse"].as_f64()?.ln())))
            .collect();
        if pts.len() >= 2 {
            let slope = ode::analysis::convergence::slope(&pts);
            println!("  sparse: time grows as n^{slope:.2}");
        }
    }

    let json = serde_json::json!({
        "protocol": "atol = eta*rtol; err = max|y - ref|/(|ref| + eta); median of complete solves after a warm-up (shared/peers)",
        "cvode": match &cvode { Ok(_) => "run".to_string(), Err(e) => format!("not run: {e}") },
        "summary": summ,
        "auto": auto_json,
        "bruss2d_scaling": scale,
        "runs": rows.iter().map(Row::json).collect::<Vec<_>>(),
    });
    write_report("stiff", &json);
}

/// A C harness built, or why it is not run (`--no-cvode`, or the build's error, printed).
fn harness(
    name: &str, skip: bool, build: fn() -> Result<std::path::PathBuf, String>,
) -> Result<std::path::PathBuf, String> {
    let built = if skip {
        Err("--no-cvode".to_string())
    } else {
        build()
    };
    if let Err(e) = &built {
        println!("{name} not run: {e}");
    }
    built
}

/// A built harness as `interleaved` takes it: its path, its name and the variant run.
fn run_with<'a>(
    built: &'a Result<std::path::PathBuf, String>, name: &'a str, variant: &'a str,
) -> Option<(&'a std::path::Path, &'a str, &'a str)> {
    built.as_ref().ok().map(|b| (b.as_path(), name, variant))
}

/// The solvers of `all` that the `--solvers` filter keeps.
fn chosen<'a>(
    all: impl Iterator<Item = &'a Box<dyn Solver>>, keep: &dyn Fn(&str) -> bool,
) -> Vec<&'a dyn Solver> {
    all.filter(|s| keep(&s.name()))
        .map(|s| s.as_ref())
        .collect()
}

/// Every solver on one problem, tolerance by tolerance and every solver in turn,
/// the C harness (binary, row prefix, its solver) included, one tolerance per call:
/// the machine's speed drifts by several per cent over minutes and jumps by a third
/// for seconds at a time (BRUSS2D N = 16: our 14.6 ms at rtol 1e-4 then 11.0 ms at
/// 1e-5 in one pass, for the same deterministic work), and this spreads the drift over
/// all solvers instead of favouring whichever ran in a fast spell. A solver whose
/// solve took over 8 s is not run at tighter tolerances. Rows grouped by solver.
fn interleaved(
    solvers: &[&dyn Solver], p: &Reference, rtols: &[f64],
    harness: Option<(&std::path::Path, &str, &str)>,
) -> Vec<Row> {
    let mut too_slow = vec![false; solvers.len()];
    let mut by_solver: Vec<Vec<Row>> = vec![Vec::new(); solvers.len() + 1];
    let mut harness_slow = false;
    for &rtol in rtols {
        for (i, s) in solvers.iter().enumerate() {
            if too_slow[i] {
                continue;
            }
            let r = measure(*s, p, rtol);
            too_slow[i] = r.seconds > 8.0;
            r.log();
            by_solver[i].push(r);
        }
        if let (Some((bin, prefix, solver)), false) = (harness, harness_slow) {
            for r in harness_rows(bin, prefix, solver, p, &[rtol]) {
                harness_slow |= r.seconds > 8.0;
                by_solver[solvers.len()].push(r);
            }
        }
    }
    by_solver.into_iter().flatten().collect()
}

/// Tangent's solvers for these method names, with this linear solver.
fn ours(methods: &[&str], linear: LinearSolver) -> Vec<Box<dyn Solver>> {
    methods
        .iter()
        .map(|m| {
            let method = Method::by_name(m).unwrap();
            let linear = linear.clone();
            Box::new(Tangent { method, linear }) as Box<dyn Solver>
        })
        .collect()
}
