//! Property-based fuzzing of everything that reads what a user types: the expression
//! parser (with every pass over what it accepts), typed equations with initial values,
//! problem files and scene files through the scene builder. Each input must end in a
//! value or a typed error: no panic, no abort, no run over 1 s, and no more than
//! 100 MB allocated at once, as a counting allocator measures.
//!
//! CI runs a few thousand inputs a target. The long run (10⁶ a target):
//!
//! ```text
//! TANGENT_FUZZ_CASES=1000000 cargo test --profile ci --test fuzz -- --nocapture --test-threads 1
//! ```
//!
//! prints, per target, the inputs run, the slowest one's time and the largest peak.
// The counting allocator is the one place this crate needs `unsafe`: it forwards to
// the system allocator and only counts.
#![allow(unsafe_code)]

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::{Duration, Instant};

/// Counts the bytes live on each thread and their peak since the last reset.
struct Counting;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn count(delta: isize) {
    // `try_with`: the thread-locals may be gone while a thread exits.
    let _ = LIVE.try_with(|l| {
        let now = l.get() + delta;
        l.set(now);
        let _ = PEAK.try_with(|p| p.set(p.get().max(now)));
    });
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(layout.size() as isize);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        count(-(layout.size() as isize));
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new: usize) -> *mut u8 {
        count(new as isize - layout.size() as isize);
        unsafe { System.realloc(ptr, layout, new) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// The most one input may take.
const TIME_LIMIT: Duration = Duration::from_secs(1);
/// The most one input may have allocated at once.
const MEMORY_LIMIT: isize = 100 << 20;

fn cases() -> u32 {
    std::env::var("TANGENT_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000)
}

/// Runs `check` on `cases()` inputs of `strategy`, holding each to the time and
/// memory limits, and reports the worst of each.
fn fuzz<S: Strategy>(name: &str, strategy: S, check: impl Fn(S::Value))
where
    S::Value: std::fmt::Debug,
{
    let config = Config {
        cases: cases(),
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner = TestRunner::new(config);
    let (slowest, largest) = (Cell::new(Duration::ZERO), Cell::new(0isize));
    let result = runner.run(&strategy, |input| {
        let base = LIVE.with(Cell::get);
        PEAK.with(|p| p.set(base));
        let start = Instant::now();
        check(input);
        let took = start.elapsed();
        let peak = PEAK.with(Cell::get) - base;
        slowest.set(slowest.get().max(took));
        largest.set(largest.get().max(peak));
        prop_assert!(took < TIME_LIMIT, "{name}: {took:?}");
        prop_assert!(peak < MEMORY_LIMIT, "{name}: {peak} bytes at once");
        Ok(())
    });
    println!(
        "{name}: {} inputs, slowest {:.1} ms, largest peak {:.2} MB",
        cases(),
        slowest.get().as_secs_f64() * 1e3,
        largest.get() as f64 / 1e6
    );
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
}

/// Pieces of expressions, good and bad, so that random sequences of them reach deep
/// into the grammar (nesting, calls, powers, numbers at the edges of f64).
fn expr_piece() -> impl Strategy<Value = String> {
    prop_oneof![
        8 => prop::sample::select(vec![
            "x", "y", "t", "pi", "k", "1", "0", "2.5", ".5", "1e308", "1e-320", "1e400", "-",
            "+", "*", "/", "^", "(", ")", ",", " ", "sin(", "cos(", "exp(", "ln(", "sqrt(",
            "abs(", "atan2(", "min(", "max(", "pow(", "tanh(", "log(", "x^x^", "((((", "))))",
            "---", "1.2.3", "e", "é", "_", "\t", "0/0", "1/0",
        ])
        .prop_map(str::to_string),
        1 => "\\PC{0,6}",
    ]
}

fn expression() -> impl Strategy<Value = String> {
    prop::collection::vec(expr_piece(), 0..40).prop_map(|v| v.concat())
}

#[test]
fn fuzz_the_expression_parser_and_every_pass_over_what_it_accepts() {
    fuzz("expressions", expression(), |src| {
        let vars = ["x", "y", "t"];
        if let Ok(e) = tangent_expr::Expr::parse(&src, &vars) {
            let v = [0.5, -1.5, 2.0];
            // The compiled tape gives the tree's bits, for the expression and its
            // derivatives compiled together (sharing their common nodes).
            let all = [e.clone(), e.derivative(0), e.derivative(1)];
            let tape = tangent_expr::Tape::compile(&all, 2);
            let mut out = [0.0; 3];
            tape.eval(&v, &mut Vec::new(), &mut out);
            for (a, o) in all.iter().zip(out) {
                let tree = a.eval(&v[..2]);
                assert!(same(tree, o), "{src:?}: tree {tree} vs tape {o}");
            }
            let _ = e.variables();
            // What it prints, it reads back (unless the printed form nests deeper).
            let back = e.to_source(&vars);
            if let Ok(b) = tangent_expr::Expr::parse(&back, &vars) {
                let (a, c) = (e.eval(&v), b.eval(&v));
                assert!(a == c || (a.is_nan() && c.is_nan()), "{src:?}: {a} vs {c}");
            }
        }
    });
}

/// The same bits, or both NaN: a NaN's sign and payload are not specified (the
/// optimiser may swap the operands of a commutative operation on two NaNs).
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Well-formed expressions, built from the grammar (every one parses), with the
/// numbers where IEEE arithmetic has its edges: signed zeros, 2 (squares), integer and
/// fractional exponents, huge and tiny magnitudes.
fn well_formed() -> impl Strategy<Value = String> {
    let leaf = prop::sample::select(vec![
        "x", "y", "t", "0", "-0", "2", "3", "-2", "0.5", "1e308", "1e-310", "pi", "(0/0)",
    ])
    .prop_map(str::to_string);
    leaf.prop_recursive(6, 64, 3, |inner| {
        prop_oneof![
            (
                inner.clone(),
                prop::sample::select(vec!["+", "-", "*", "/", "^"]),
                inner.clone()
            )
                .prop_map(|(a, op, b)| format!("({a}){op}({b})")),
            inner.clone().prop_map(|a| format!("-({a})")),
            (
                prop::sample::select(vec!["sin", "exp", "ln", "sqrt", "abs", "tanh", "atan"]),
                inner.clone()
            )
                .prop_map(|(f, a)| format!("{f}({a})")),
            (
                prop::sample::select(vec!["atan2", "min", "max", "pow"]),
                inner.clone(),
                inner
            )
                .prop_map(|(f, a, b)| format!("{f}({a}, {b})")),
        ]
    })
}

#[test]
fn fuzz_compiled_tapes_against_the_tree() {
    fuzz(
        "tapes",
        prop::collection::vec(well_formed(), 1..4),
        |srcs| {
            let vars = ["x", "y", "t"];
            let mut exprs: Vec<tangent_expr::Expr> = srcs
                .iter()
                .map(|s| tangent_expr::Expr::parse(s, &vars).expect("well-formed"))
                .collect();
            exprs.push(exprs[0].derivative(0));
            let tape = tangent_expr::Tape::compile(&exprs, 3);
            let mut regs = tape.registers();
            let mut out = vec![0.0; exprs.len()];
            for v in [
                [0.5, -1.5, 2.0],
                [0.0, -0.0, 1e300],
                [-3.0, 2.0, f64::INFINITY],
            ] {
                regs.vars().copy_from_slice(&v);
                tape.run(&mut regs, &mut out);
                for (e, o) in exprs.iter().zip(&out) {
                    let tree = e.eval(&v);
                    assert!(same(tree, *o), "{srcs:?} at {v:?}: {tree} vs {o}");
                }
            }
        },
    );
}

fn equation() -> impl Strategy<Value = String> {
    (
        prop::sample::select(vec!["x", "y", "t", "pi", "1x", "x y", "", "v", "é"]),
        prop::sample::select(vec!["' = ", "'=", " = ", "' ", "''= ", "' == "]),
        expression(),
    )
        .prop_map(|(lhs, eq, rhs)| format!("{lhs}{eq}{rhs}"))
}

#[test]
fn fuzz_typed_equations_and_their_initial_values() {
    let inputs = (
        prop::collection::vec(equation(), 0..5),
        prop::collection::vec(
            (
                prop::sample::select(vec!["k", "x", "t", "c"]),
                prop::num::f64::ANY,
            ),
            0..3,
        ),
        prop::collection::vec(
            (
                prop::sample::select(vec!["x", "y", "v", "z"]),
                prop::num::f64::ANY,
            ),
            0..4,
        ),
    );
    fuzz("equations", inputs, |(eqs, params, init)| {
        let params: Vec<(String, f64)> = params.into_iter().map(|(n, v)| (n.into(), v)).collect();
        let init: Vec<(String, f64)> = init.into_iter().map(|(n, v)| (n.into(), v)).collect();
        if let Ok(e) = tangent_expr::Equations::parse(&eqs, &params) {
            let _ = tangent_expr::initial_state(&e.names, &init);
            let slots = vec![0.25; e.names.len() + e.params.len() + 1];
            for x in &e.exprs {
                let _ = x.eval(&slots);
            }
        }
    });
}

/// Problem files as the command line reads them: TOML with `equations`, `init`,
/// `params`, span, method and tolerances, assembled from good and bad lines.
fn problem_file() -> impl Strategy<Value = String> {
    let line = prop_oneof![
        3 => prop::collection::vec(equation(), 0..4).prop_map(|v| {
            let quoted: Vec<String> = v.iter().map(|e| format!("{e:?}")).collect();
            format!("equations = [{}]", quoted.join(", "))
        }),
        2 => prop::sample::select(vec![
            "init = { x = 1, v = 0 }", "init = { x = nan }", "params = { k = 4 }",
            "params = { k = inf }", "t0 = 0", "t1 = 10", "t1 = -1e308", "method = \"rk4\"",
            "method = \"nope\"", "rtol = 0", "atol = -1", "h = 1e-300", "events = [\"x\"]",
            "max_steps = 0", "[init]", "x = 1", "equations = 3", "t1 = \"soon\"",
            "init = { x = 1, x = 2 }", "a = [[[[[[1]]]]]]",
        ])
        .prop_map(str::to_string),
        1 => "\\PC{0,30}",
    ];
    prop::collection::vec(line, 0..8).prop_map(|v| v.join("\n"))
}

#[test]
fn fuzz_problem_files() {
    fuzz("problem files", problem_file(), |text| {
        let Ok(doc) = toml::from_str::<toml::Table>(&text) else {
            return;
        };
        let strings = |key: &str| -> Vec<String> {
            doc.get(key)
                .and_then(|v| v.as_array())
                .map(|a| {
                    a.iter()
                        .filter_map(|s| s.as_str().map(String::from))
                        .collect()
                })
                .unwrap_or_default()
        };
        let numbers = |key: &str| -> Vec<(String, f64)> {
            doc.get(key)
                .and_then(|v| v.as_table())
                .map(|t| {
                    t.iter()
                        .filter_map(|(k, v)| {
                            v.as_float()
                                .or(v.as_integer().map(|i| i as f64))
                                .map(|f| (k.clone(), f))
                        })
                        .collect()
                })
                .unwrap_or_default()
        };
        if let Ok(e) = tangent_expr::Equations::parse(&strings("equations"), &numbers("params")) {
            let _ = tangent_expr::initial_state(&e.names, &numbers("init"));
        }
    });
}

/// The example scenes with a few edits each: lines dropped or repeated, numbers set
/// to the edges of what TOML and f64 hold, keywords swapped, tables added.
fn scene_file() -> impl Strategy<Value = String> {
    let scenes: Vec<String> = std::fs::read_dir("scenes")
        .unwrap()
        .map(|e| std::fs::read_to_string(e.unwrap().path()).unwrap())
        .collect();
    let edit = (
        0..4u8,
        any::<prop::sample::Index>(),
        prop::sample::select(vec![
            "0",
            "-1",
            "1e308",
            "-1e308",
            "nan",
            "inf",
            "1e12",
            "-0.0",
            "3.5",
            "1000000000",
            "[]",
            "[1e308, -1e308, nan]",
            "\"front\"",
            "\"perspective\"",
            "\"rk4\"",
            "\"radau5\"",
            "\"bdf\"",
            "\"sphere\"",
            "\"box\"",
            "true",
            "[[0, 0, 0], [1, 1, 1]]",
            "\"x^x^x\"",
        ]),
    );
    let extra = prop::sample::select(vec![
        "[[force]]\nkind = \"lennard-jones\"",
        "[[force]]\nkind = \"nbody\"\nG = -1",
        "[[collider]]\nkind = \"plane\"\nnormal = [0, 0, 0]",
        "[[particle]]\nposition = [0, 0, 0]",
        "[[cluster]]\nn = 100000000",
        "[[lattice]]\nkind = \"fcc\"\ncells = [1000, 1000, 1000]",
        "[[emitter]]\nrate = 1e300",
        "[render]\nview = \"sideways\"",
        "[simulation]",
        "[[procedural]]\nposition = [\"sin(t)\", \"((((t\", \"0\"]",
        "[[field]]\nforce = [\"x^x^x^x\", \"0\", \"0\"]",
    ]);
    (
        prop::sample::select(scenes),
        prop::collection::vec(edit, 0..4),
        prop::option::of(extra),
    )
        .prop_map(|(text, edits, extra)| {
            let mut lines: Vec<String> = text.lines().map(String::from).collect();
            for (kind, at, value) in edits {
                if lines.is_empty() {
                    break;
                }
                let i = at.index(lines.len());
                match kind {
                    0 => {
                        lines.remove(i);
                    }
                    1 => lines.insert(i, lines[i].clone()),
                    _ => {
                        if let Some((key, _)) = lines[i].split_once(" = ") {
                            lines[i] = format!("{key} = {value}");
                        }
                    }
                }
            }
            if let Some(e) = extra {
                lines.push(e.to_string());
            }
            lines.join("\n")
        })
}

#[test]
fn fuzz_scene_files_through_the_scene_builder() {
    fuzz(
        "scene files",
        (scene_file(), any::<u64>()),
        |(text, seed)| {
            // Building is the whole of it: checks, forces, emitters, colliders, springs.
            if let Ok(scene) = particles::scene::parse(&text, None, Some(seed)) {
                let _ = scene.summary.len();
            }
        },
    );
}
