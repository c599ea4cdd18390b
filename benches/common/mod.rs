//! The measurement protocol of `shared/peers`, shared by the benches: a warm-up solve,
//! then the median of max(5, ⌈0.2 s / t⌉) (at most 200) complete solves; a warm-up of
//! 0.5 s or more gets one more solve, 2 s or more is the only sample. Time at a target
//! error is read off each solver's Pareto front by log-log interpolation, never
//! extrapolated.
#![allow(dead_code)]

use ode::problems::Reference;
use std::time::Instant;

/// What one complete solve returns.
#[derive(Debug, Clone, Default)]
pub struct Out {
    pub y: Vec<f64>,
    pub rhs: usize,
    pub jac: usize,
    pub lu: usize,
    pub steps: usize,
}

pub type Run = Result<Out, String>;

/// A solver under test: one complete solve from scratch per call.
pub trait Solver {
    fn name(&self) -> String;
    fn run(&self, p: &Reference, rtol: f64, atol: f64) -> Run;
}

#[derive(Clone, Debug)]
pub struct Row {
    pub solver: String,
    pub problem: String,
    pub rtol: f64,
    pub error: f64,
    pub seconds: f64,
    pub out: Out,
    pub status: String,
}

impl Row {
    /// One progress line on stderr.
    pub fn log(&self) {
        eprintln!(
            "{:<10} {:<24} rtol {:.0e}: err {:.2e} {:.4} ms {}",
            self.problem,
            self.solver,
            self.rtol,
            self.error,
            self.seconds * 1e3,
            self.status
        );
    }

    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "solver": self.solver, "problem": self.problem, "rtol": self.rtol,
            "error": self.error, "wall_seconds": self.seconds, "rhs_evals": self.out.rhs,
            "jac_evals": self.out.jac, "lu_decomps": self.out.lu, "steps": self.out.steps,
            "status": self.status,
        })
    }
}

pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Runs the protocol for one solver, problem and rtol (atol = η·rtol).
pub fn measure(s: &dyn Solver, p: &Reference, rtol: f64) -> Row {
    let atol = p.eta * rtol;
    let mut row = Row {
        solver: s.name(),
        problem: p.name.to_string(),
        rtol,
        error: f64::NAN,
        seconds: f64::NAN,
        out: Out::default(),
        status: "ok".into(),
    };
    let t = Instant::now();
    let first = s.run(p, rtol, atol);
    let t0 = t.elapsed().as_secs_f64();
    match first {
        Err(e) => row.status = format!("failed: {e}"),
        Ok(out) => {
            row.error = p.error(&out.y).unwrap_or(f64::NAN);
            row.out = out;
            let reps = if t0 >= 2.0 {
                0
            } else if t0 >= 0.5 {
                1
            } else {
                ((0.2 / t0.max(1e-9)).ceil() as usize).clamp(5, 200)
            };
            let mut samples: Vec<f64> = if reps == 0 { vec![t0] } else { Vec::new() };
            if reps == 1 {
                samples.push(t0);
            }
            for _ in 0..reps {
                let t = Instant::now();
                let r = s.run(p, rtol, atol);
                samples.push(t.elapsed().as_secs_f64());
                std::hint::black_box(r.ok());
            }
            row.seconds = median(&mut samples);
        }
    }
    row
}

/// Time at achieved error `target` on the Pareto front of `rows`; `(time, exact)` where
/// `exact = false` means the loosest run already beat the target.
pub fn time_at(rows: &[&Row], target: f64) -> Option<(f64, bool)> {
    let mut pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.status == "ok" && r.error.is_finite() && r.error > 0.0)
        .map(|r| (r.error, r.seconds))
        .collect();
    pts.sort_by(|a, b| a.1.total_cmp(&b.1));
    // Keep a point only if it is more accurate than every faster one.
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

/// For each problem and target error: the best of `ours` against the best of `peers`;
/// printed, and returned as JSON rows.
pub fn summary(
    rows: &[Row], problems: &[&str], targets: &[f64], ours: &[String], peers: &[String],
) -> Vec<serde_json::Value> {
    let mut out = Vec::new();
    println!(
        "\n{:<11} {:>7} {:<22} {:>12} {:<22} {:>12} {:>7}",
        "problem", "error", "best tangent", "ms", "fastest peer", "ms", "ratio"
    );
    for &p in problems {
        for &target in targets {
            let at = |name: &str| {
                let rs: Vec<&Row> = rows
                    .iter()
                    .filter(|r| r.problem == p && r.solver == name)
                    .collect();
                time_at(&rs, target)
            };
            let best = |names: &[String]| {
                names
                    .iter()
                    .filter_map(|n| at(n).map(|t| (n.clone(), t)))
                    .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))
            };
            match (best(ours), best(peers)) {
                (Some((on, (ot, oe))), Some((pn, (pt, pe)))) => {
                    let le = |e: bool| if e { "" } else { "<=" };
                    println!(
                        "{:<11} {:>7.0e} {:<22} {:>12} {:<22} {:>12} {:>7.2}",
                        p,
                        target,
                        on,
                        format!("{}{:.4}", le(oe), ot * 1e3),
                        pn,
                        format!("{}{:.4}", le(pe), pt * 1e3),
                        ot / pt
                    );
                    out.push(serde_json::json!({"problem": p, "target_error": target, "tangent": on, "tangent_ms": ot * 1e3, "peer": pn, "peer_ms": pt * 1e3, "ratio": ot / pt}));
                }
                (o, q) => {
                    println!(
                        "{:<11} {:>7.0e} {:<22} {:>12} {:<22} {:>12}",
                        p,
                        target,
                        o.as_ref().map(|x| x.0.as_str()).unwrap_or("none"),
                        o.as_ref()
                            .map(|x| format!("{:.4}", x.1 .0 * 1e3))
                            .unwrap_or_default(),
                        q.as_ref().map(|x| x.0.as_str()).unwrap_or("none"),
                        q.as_ref()
                            .map(|x| format!("{:.4}", x.1 .0 * 1e3))
                            .unwrap_or_default(),
                    );
                }
            }
        }
    }
    out
}

/// Each solver's time at a target error, per problem.
pub fn per_solver(rows: &[Row], problems: &[&str], names: &[String], target: f64) {
    println!("\nper solver at error {target:e} (ms):");
    for &p in problems {
        for s in names {
            let rs: Vec<&Row> = rows
                .iter()
                .filter(|r| r.problem == p && &r.solver == s)
                .collect();
            if let Some((t, exact)) = time_at(&rs, target) {
                println!(
                    "  {:<11} {:<26} {}{:.4}",
                    p,
                    s,
                    if exact { "" } else { "<=" },
                    t * 1e3
                );
            }
        }
    }
}

/// Writes a bench's report to `target/NAME.json` and says so.
pub fn write_report(name: &str, json: &serde_json::Value) {
    let path = format!("target/{name}.json");
    let _ = std::fs::create_dir_all("target");
    let _ = std::fs::write(
        &path,
        serde_json::to_string_pretty(json).unwrap_or_default(),
    );
    println!("\nwrote {path}");
}
