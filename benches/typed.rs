//! Typed equations against the same right-hand side written in Rust: the cost of one f
//! evaluation of AREN (4 equations) and ROBER (3), and of ROBER's symbolic Jacobian,
//! through the expression tree's walk ([`tangent_expr::Expr::eval`]) and through the
//! compiled tape ([`tangent_expr::Tape::run`]) that the command line evaluates. Each
//! evaluation's input depends on the last one's output, as in a solver's stages. Printed as
//! ns per evaluation with the ratio to Rust, written to `target/typed.json`; criterion
//! then times the three on AREN.
//!
//! `cargo bench --bench typed`

mod common;

use criterion::Criterion;
use std::hint::black_box;
use std::time::Instant;
use tangent_expr::{Equations, Tape};

const AREN: [&str; 4] = [
    "y1' = y1p",
    "y2' = y2p",
    "y1p' = y1 + 2*y2p - mup*(y1 + mu)/(((y1 + mu)^2 + y2^2)*sqrt((y1 + mu)^2 + y2^2)) \
     - mu*(y1 - mup)/(((y1 - mup)^2 + y2^2)*sqrt((y1 - mup)^2 + y2^2))",
    "y2p' = y2 - 2*y1p - mup*y2/(((y1 + mu)^2 + y2^2)*sqrt((y1 + mu)^2 + y2^2)) \
     - mu*y2/(((y1 - mup)^2 + y2^2)*sqrt((y1 - mup)^2 + y2^2))",
];
/// AREN as it is usually typed (and as the Python bench types it): the distance to the
/// power 1.5.
const AREN_POW: [&str; 4] = [
    "y1' = y1p",
    "y2' = y2p",
    "y1p' = y1 + 2*y2p - mup*(y1 + mu)/((y1 + mu)^2 + y2^2)^1.5 \
     - mu*(y1 - mup)/((y1 - mup)^2 + y2^2)^1.5",
    "y2p' = y2 - 2*y1p - mup*y2/((y1 + mu)^2 + y2^2)^1.5 - mu*y2/((y1 - mup)^2 + y2^2)^1.5",
];
const MU: f64 = 0.012277471;

/// AREN in Rust: the library's own right-hand side (a direct call, inlined).
fn aren_rust(y: &[f64], dy: &mut [f64]) {
    ode::problems::aren_problem_rhs(0.0, y, dy);
}

const ROBER: [&str; 3] = [
    "y1' = -0.04*y1 + 1e4*y2*y3",
    "y2' = 0.04*y1 - 1e4*y2*y3 - 3e7*y2^2",
    "y3' = 3e7*y2^2",
];

fn rober_rust(y: &[f64], dy: &mut [f64]) {
    dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
    dy[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] * y[1];
    dy[2] = 3e7 * y[1] * y[1];
}

/// ROBER's Jacobian, row-major.
fn rober_jac_rust(y: &[f64], j: &mut [f64]) {
    j[0] = -0.04;
    j[1] = 1e4 * y[2];
    j[2] = 1e4 * y[1];
    j[3] = 0.04;
    j[4] = -1e4 * y[2] - 6e7 * y[1];
    j[5] = -1e4 * y[1];
    j[6] = 0.0;
    j[7] = 6e7 * y[1];
    j[8] = 0.0;
}

/// ns per call of `f`, best of 7 batches of `reps`. Each call's state depends on the
/// last call's result, as a Runge–Kutta stage depends on the stage before, so the
/// figure is an evaluation's latency, not the throughput of independent ones.
fn ns_per_call(y0: &[f64], reps: usize, mut f: impl FnMut(&[f64], &mut [f64])) -> f64 {
    let mut y = y0.to_vec();
    let mut out = vec![0.0; 16];
    let mut best = f64::INFINITY;
    for _ in 0..7 {
        let t = Instant::now();
        for _ in 0..reps {
            y[0] = y0[0] + 1e-30 * (out[0] + out[1] + out[2]);
            f(black_box(&y), &mut out);
        }
        black_box(&out);
        best = best.min(t.elapsed().as_secs_f64() * 1e9 / reps as f64);
    }
    best
}

/// The slots [state, params, t] and the three ways to evaluate the right side.
struct Typed {
    eq: Equations,
    tape: Tape,
}

impl Typed {
    fn new(eqs: &[&str], params: &[(&str, f64)]) -> Self {
        let params: Vec<(String, f64)> = params.iter().map(|(n, v)| (n.to_string(), *v)).collect();
        let eq = Equations::parse(eqs, &params).expect("equations");
        let tape = Tape::compile(&eq.exprs, eq.names.len() + params.len() + 1);
        Self { eq, tape }
    }
    /// Puts the state into its slots, as the command line does (the parameters'
    /// slots are filled once, t's is last).
    /// The tape's registers with the parameters in their slots, as the command line
    /// keeps them.
    fn registers(&self) -> tangent_expr::Registers {
        let mut r = self.tape.registers();
        let n = self.eq.names.len();
        r.vars()[n..n + self.eq.params.len()].copy_from_slice(&self.eq.params);
        r
    }
    fn slots(&self, y: &[f64], slots: &mut Vec<f64>) {
        let n = y.len();
        if slots.len() != n + self.eq.params.len() + 1 {
            slots.clear();
            slots.extend_from_slice(y);
            slots.extend_from_slice(&self.eq.params);
            slots.push(0.0);
        }
        slots[..n].copy_from_slice(y);
    }
}

fn main() {
    let aren = Typed::new(&AREN, &[("mu", MU), ("mup", 1.0 - MU)]);
    let aren_pow = Typed::new(&AREN_POW, &[("mu", MU), ("mup", 1.0 - MU)]);
    let rober = Typed::new(&ROBER, &[]);
    let y_aren = [0.994, 0.0, 0.0, -2.00158510637908252240537862224];
    let y_rober = [0.9, 1e-5, 0.1];
    // ROBER's symbolic Jacobian, entry by entry (row-major), compiled into one tape.
    let jac: Vec<tangent_expr::Expr> = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| rober.eq.exprs[i].derivative(j))
        .collect();
    let jac_tape = Tape::compile(&jac, 4);
    let reps = 2_000_000;
    let mut slots = Vec::new();
    let mut rows = Vec::new();
    let mut report = Vec::new();
    type Case<'a> = (&'a str, &'a Typed, &'a [f64], fn(&[f64], &mut [f64]));
    let cases: [Case; 3] = [
        ("aren f", &aren, &y_aren, aren_rust),
        ("aren f (^1.5)", &aren_pow, &y_aren, aren_rust),
        ("rober f", &rober, &y_rober, rober_rust),
    ];
    for (name, typed, y0, rust) in cases {
        let r = ns_per_call(y0, reps, rust);
        let tree = ns_per_call(y0, reps, |y, out| {
            typed.slots(y, &mut slots);
            for (o, e) in out.iter_mut().zip(&typed.eq.exprs) {
                *o = e.eval(&slots);
            }
        });
        let mut regs = typed.registers();
        let tape = ns_per_call(y0, reps, |y, out| {
            regs.vars()[..y.len()].copy_from_slice(y);
            typed.tape.run(&mut regs, out);
        });
        rows.push((name.to_string(), r, tree, tape, typed.tape.len()));
    }
    let r = ns_per_call(&y_rober, reps, rober_jac_rust);
    let tree = ns_per_call(&y_rober, reps, |y, out| {
        rober.slots(y, &mut slots);
        for (o, e) in out.iter_mut().zip(&jac) {
            *o = e.eval(&slots);
        }
    });
    let mut regs = jac_tape.registers();
    let tape = ns_per_call(&y_rober, reps, |y, out| {
        regs.vars()[..y.len()].copy_from_slice(y);
        jac_tape.run(&mut regs, out);
    });
    rows.push(("rober jacobian".into(), r, tree, tape, jac_tape.len()));

    println!(
        "\n| evaluation | Rust ns | tree ns | tape ns | tree/Rust | tape/Rust | instructions |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (name, r, tree, tape, len) in &rows {
        println!(
            "| {name} | {r:.1} | {tree:.1} | {tape:.1} | {:.2} | {:.2} | {len} |",
            tree / r,
            tape / r
        );
        report.push(serde_json::json!({
            "evaluation": name, "rust_ns": r, "tree_ns": tree, "tape_ns": tape,
            "tree_ratio": tree / r, "tape_ratio": tape / r, "instructions": len,
        }));
    }
    common::write_report("typed", &serde_json::Value::Array(report));

    let mut c = Criterion::default().configure_from_args();
    let mut g = c.benchmark_group("aren-f");
    let mut out = [0.0; 4];
    g.bench_function("rust", |b| {
        b.iter(|| aren_rust(black_box(&y_aren), &mut out))
    });
    g.bench_function("tree", |b| {
        b.iter(|| {
            aren.slots(black_box(&y_aren), &mut slots);
            for (o, e) in out.iter_mut().zip(&aren.eq.exprs) {
                *o = e.eval(&slots);
            }
        })
    });
    let mut regs = aren.registers();
    g.bench_function("tape", |b| {
        b.iter(|| {
            regs.vars()[..4].copy_from_slice(black_box(&y_aren));
            aren.tape.run(&mut regs, &mut out);
        })
    });
    g.finish();
    c.final_summary();
}
