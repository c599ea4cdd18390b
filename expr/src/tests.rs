//! Parsing, evaluation, simplification and derivatives against closed forms.

use super::*;

fn ev(s: &str) -> f64 {
    Expr::parse(s, &["x", "y"]).unwrap().eval(&[2.0, 3.0])
}

#[test]
fn precedence_and_functions() {
    assert_eq!(ev("1 + 2 * 3"), 7.0);
    assert_eq!(ev("-x^2"), -4.0);
    assert_eq!(ev("2^3^2"), 512.0);
    assert_eq!(ev("2^-1"), 0.5);
    assert_eq!(ev(".5 + 1e-1 + 2E+1"), 20.6);
    assert_eq!(ev("min(x, y) + max(x, y) + pow(x, y)"), 13.0);
    assert!((ev("atan2(y, x)") - 3f64.atan2(2.0)).abs() < 1e-15);
    assert!((ev("sin(pi/2) + cos(0) + ln(exp(1)) + log(1) + sqrt(abs(-4))") - 5.0).abs() < 1e-15);
    assert!(
        (ev("tanh(0) + sinh(0) + cosh(0) + asin(0) + acos(1) + atan(0) + tan(0)") - 1.0).abs()
            < 1e-15
    );
}

#[test]
fn errors_name_the_token() {
    let e = Expr::parse("x + * y", &["x", "y"]).unwrap_err();
    assert_eq!((e.token.as_str(), e.position), ("*", 4));
    let e = Expr::parse("x + z", &["x", "y"]).unwrap_err();
    assert!(e.message.contains("unknown variable 'z'"));
    let e = Expr::parse("foo(x)", &["x"]).unwrap_err();
    assert!(e.message.contains("unknown function 'foo'"));
    let e = Expr::parse("(x + 1", &["x"]).unwrap_err();
    assert!(e.message.contains("expected ')'"));
    let e = Expr::parse("atan2(x)", &["x"]).unwrap_err();
    assert!(e.message.contains("takes 2"));
    let e = Expr::parse("x $ 2", &["x"]).unwrap_err();
    assert_eq!(e.token, "$");
    let e = Expr::parse("2*1e400", &[]).unwrap_err();
    assert_eq!((e.token.as_str(), e.position), ("1e400", 2));
    assert!(e.message.contains("out of range"));
    assert!(Expr::parse("", &[]).is_err());
    assert!(Expr::parse("x y", &["x", "y"]).is_err());
}

#[test]
fn simplification_keeps_divisions_by_zero() {
    // Folding 0/0 to 0 once made `x' = 0/0` integrate quietly to x(t) = x(0).
    assert!(ev("0/0").is_nan());
    assert_eq!(ev("1/0"), f64::INFINITY);
    assert!(ev("0*(1/0)").is_nan());
}

#[test]
fn derivatives_match_finite_differences() {
    let vars = ["x", "y"];
    for s in [
        "x^3*y - sin(x*y)",
        "exp(-x)/(1 + y^2)",
        "atan2(y, x) + sqrt(x*x + y*y)",
        "x^y",
        "tanh(x) * ln(y) + abs(x - y)",
        "min(x, y) * max(x, 2*y)",
        "asin(x/4) + acos(y/5) + atan(x) + tan(y/4) + cosh(x) + sinh(y) + log10(x)",
    ] {
        let e = Expr::parse(s, &vars).unwrap();
        let p = [1.3, 0.7];
        for i in 0..2 {
            let d = e.derivative(i).eval(&p);
            let hh = 1e-6;
            let mut a = p;
            let mut b = p;
            a[i] += hh;
            b[i] -= hh;
            let fd = (e.eval(&a) - e.eval(&b)) / (2.0 * hh);
            assert!(
                (d - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                "{s} ∂{i}: {d} vs {fd}"
            );
        }
    }
}

use proptest::prelude::*;

const VARS: [&str; 2] = ["x", "y"];

/// Random expressions over x and y: every operator and function, constants
/// including 0, −0, and huge and tiny ones.
fn any_expr() -> impl Strategy<Value = Expr> {
    let leaf = prop_oneof![
        (0usize..2).prop_map(Expr::Var),
        prop_oneof![
            -1e3..1e3f64,
            Just(0.0),
            Just(-0.0),
            Just(1e300),
            Just(2.5e-300)
        ]
        .prop_map(Expr::Num),
    ];
    leaf.prop_recursive(5, 40, 2, |inner| {
        prop_oneof![
            inner.clone().prop_map(|a| Expr::Neg(Box::new(a))),
            (inner.clone(), inner.clone(), 0..5u8).prop_map(|(a, c, k)| {
                let (a, c) = (Box::new(a), Box::new(c));
                match k {
                    0 => Expr::Add(a, c),
                    1 => Expr::Sub(a, c),
                    2 => Expr::Mul(a, c),
                    3 => Expr::Div(a, c),
                    _ => Expr::Pow(a, c),
                }
            }),
            (inner, 0..FUNCS.len()).prop_map(|(a, k)| {
                let (_, f, n) = FUNCS[k];
                Expr::Call(f, vec![a; n])
            }),
        ]
    })
}

/// The same value, any NaN for any NaN.
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Smooth expressions (no kinks, poles or domain edges on the reals), for the
/// derivative check.
fn smooth_expr() -> impl Strategy<Value = Expr> {
    let leaf = prop_oneof![
        (0usize..2).prop_map(Expr::Var),
        (-3.0..3.0f64).prop_map(Expr::Num)
    ];
    leaf.prop_recursive(4, 24, 2, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone(), 0..3u8).prop_map(|(a, c, k)| {
                let (a, c) = (Box::new(a), Box::new(c));
                match k {
                    0 => Expr::Add(a, c),
                    1 => Expr::Sub(a, c),
                    _ => Expr::Mul(a, c),
                }
            }),
            // a / (1 + c²): no pole.
            (inner.clone(), inner.clone()).prop_map(|(a, c)| {
                let c2 = Expr::Mul(Box::new(c.clone()), Box::new(c));
                Expr::Div(
                    Box::new(a),
                    Box::new(Expr::Add(Box::new(Expr::Num(1.0)), Box::new(c2))),
                )
            }),
            (
                inner,
                prop_oneof![
                    Just(Func::Sin),
                    Just(Func::Cos),
                    Just(Func::Tanh),
                    Just(Func::Atan),
                    Just(Func::Sinh),
                    Just(Func::Cosh)
                ]
            )
                .prop_map(|(a, f)| Expr::Call(f, vec![a])),
        ]
    })
}

proptest! {
    #[test]
    fn printed_expressions_parse_back_to_the_same_function(
        e in any_expr(),
        x in -5.0..5.0f64,
        y in -5.0..5.0f64,
    ) {
        let e = e.simplify();
        let src = e.to_source(&VARS);
        let back = Expr::parse(&src, &VARS).unwrap_or_else(|err| panic!("{src}: {err:?}"));
        prop_assert!(same(back.eval(&[x, y]), e.eval(&[x, y])), "{}", src);
        // Printing is a fixed point after one round trip.
        let again = back.to_source(&VARS);
        prop_assert_eq!(Expr::parse(&again, &VARS).unwrap().to_source(&VARS), again);
    }

    #[test]
    fn symbolic_derivatives_match_central_differences(
        e in smooth_expr(),
        x in -2.0..2.0f64,
        y in -2.0..2.0f64,
    ) {
        let p = [x, y];
        for i in 0..2 {
            let d = e.derivative(i).eval(&p);
            // Central differences with h = 1e-5: truncation h²·|f'''|/6 and
            // round-off 1e-16·|f|/h stay within the bound for |f| < 1e4.
            let h = 1e-5;
            let (mut a, mut b) = (p, p);
            a[i] += h;
            b[i] -= h;
            let (fa, fb) = (e.eval(&a), e.eval(&b));
            prop_assume!(fa.abs() < 1e4 && fb.abs() < 1e4);
            let fd = (fa - fb) / (2.0 * h);
            prop_assert!(
                (d - fd).abs() < 1e-5 * (1.0 + fd.abs() + e.eval(&p).abs()),
                "{} d/d{}: {} vs {}", e.to_source(&VARS), VARS[i], d, fd
            );
        }
    }
}

/// Expressions at [`crate::MAX_DEPTH`] of every shape that nests, and one level over.
fn deep_sources(levels: usize) -> Vec<(&'static str, String)> {
    let n = levels;
    vec![
        ("sum chain", vec!["x"; n].join("+")),
        ("product chain", vec!["x"; n].join("*")),
        ("quotient chain", vec!["x"; n].join("/")),
        (
            "parentheses",
            format!("{}x{}", "(".repeat(n), ")".repeat(n)),
        ),
        (
            "sin calls",
            format!("{}x{}", "sin(".repeat(n - 1), ")".repeat(n - 1)),
        ),
        ("unary minus", format!("{}x", "-".repeat(n - 1))),
        ("power tower", format!("{}x", "x^".repeat(n - 1))),
    ]
}

/// Runs `f` on a thread with the stack [`crate::MAX_DEPTH`] promises to fit: 2 MiB,
/// the default of a spawned Rust thread, in an optimised build; 16 MiB in an
/// unoptimised one, whose frames are about eight times larger.
fn on_small_stack<R: Send + 'static>(f: impl FnOnce() -> R + Send + 'static) -> R {
    let stack = if cfg!(debug_assertions) {
        16 << 20
    } else {
        2 << 20
    };
    let worker = std::thread::Builder::new().stack_size(stack);
    worker
        .spawn(f)
        .unwrap()
        .join()
        .expect("a pass at the depth limit failed")
}

#[test]
fn expressions_deeper_than_the_limit_are_refused_by_name() {
    on_small_stack(|| {
        for (what, src) in deep_sources(crate::MAX_DEPTH + 1) {
            let e = Expr::parse(&src, &VARS).expect_err(what);
            assert!(e.message.contains("nests deeper than 1000"), "{what}: {e}");
        }
        // 100 000 nested calls: refused at once, not after the stack is gone.
        let src = format!("{}x{}", "sin(".repeat(100_000), ")".repeat(100_000));
        assert!(Expr::parse(&src, &VARS).is_err());
    });
}

#[test]
fn every_pass_over_an_expression_at_the_limit_fits_a_small_thread_stack() {
    let checked = on_small_stack(|| {
        let v = [0.5, 0.25];
        let mut checked = Vec::new();
        for (what, src) in deep_sources(crate::MAX_DEPTH) {
            let e = Expr::parse(&src, &VARS).unwrap_or_else(|e| panic!("{what}: {e}"));
            let value = e.eval(&v);
            let d = e.derivative(0);
            let source = e.to_source(&VARS).len();
            let printed = e.to_string().len();
            checked.push((what, value, d.eval(&v), source, printed, e.size()));
        }
        checked
    });
    let n = crate::MAX_DEPTH as f64;
    for (what, value, dvalue, source, printed, size) in checked {
        // Values with an exact form: x = 0.5 summed 1000 times is 500; a product of
        // 1000 halves is 2^-1000; an even number of minus signs (999 is odd) negates.
        match what {
            "sum chain" => assert_eq!(value, 0.5 * n, "{what}"),
            "product chain" => assert_eq!(value, 0.5f64.powi(1000), "{what}"),
            "quotient chain" => assert_eq!(value, 0.5f64.powi(-998), "{what}"),
            "parentheses" => assert_eq!(value, 0.5, "{what}"),
            "unary minus" => assert_eq!(value, -0.5, "{what}"),
            _ => assert!(value.is_finite(), "{what}: {value}"),
        }
        assert!(!dvalue.is_nan(), "{what}: d/dx = {dvalue}");
        // Every level's node is printed: at least one character per node.
        assert!(
            source >= size && printed >= size,
            "{what}: {source} {printed} {size}"
        );
    }
}

#[test]
fn a_tape_shares_repeated_nodes_and_gives_the_trees_bits() {
    let vars = ["x", "y", "t"];
    let srcs = [
        "x*y + sin(x*y)",
        "(x*y)^2 + (x*y)^3 + x^-2 + x^0.5 + x^y + pow(x, y)",
        "x^1.5 - y^-0.5 + (x*x + y*y)^-1.5 + y^2.5",
        "atan2(y, x) + min(x, y) - max(x, -y) / exp(-x*y)",
        "0*x - (-0)*y + t",
    ];
    let exprs: Vec<Expr> = srcs
        .iter()
        .map(|s| Expr::parse(s, &vars).unwrap())
        .collect();
    let nodes: usize = exprs.iter().map(Expr::size).sum();
    let tape = Tape::compile(&exprs, 3);
    // x, y and x*y are each computed once for all four expressions.
    assert!(
        tape.len() < nodes - 6,
        "{} instructions for {nodes} nodes",
        tape.len()
    );
    assert_eq!(tape.outputs(), 5);
    let mut scratch = Vec::new();
    let mut out = [0.0; 5];
    for v in [
        [0.5, 3.0, 1.0],
        [-2.0, 0.25, 0.0],
        [0.0, -0.0, -1.0],
        [f64::NAN, 1e308, 2.0],
    ] {
        tape.eval(&v, &mut scratch, &mut out);
        for (e, o) in exprs.iter().zip(out) {
            let tree = e.eval(&v);
            // Both NaN counts as equal: a NaN's sign and payload are unspecified.
            assert!(
                tree.to_bits() == o.to_bits() || tree.is_nan() && o.is_nan(),
                "{e} at {v:?}"
            );
        }
    }
    // Slots past the compiled count, or past the values given, read as NaN.
    let short = Tape::compile(&exprs[4..], 2);
    let mut one = [0.0];
    short.eval(&[1.0, 2.0, 3.0], &mut scratch, &mut one);
    assert!(one[0].is_nan());
    tape.eval(&[1.0], &mut scratch, &mut out);
    assert!(out.iter().all(|v| v.is_nan()));
}

#[test]
fn a_tape_folds_single_reader_arithmetic_and_keeps_the_bits_past_256_registers() {
    let vars = ["x", "y", "t"];
    // 2*y + x: the product's one reader is the sum, so the two are one instruction;
    // x*y is read twice and stays an instruction of its own.
    let folded = Tape::compile(&[Expr::parse("x*y - (2*y + x) / (x*y)", &vars).unwrap()], 3);
    assert_eq!(folded.len(), 3, "{folded:?}");
    // A sum of 300 distinct products needs more than 256 registers: the checked path.
    let long: String = (1..=300)
        .map(|k| format!("{k}*x^{}", k % 7))
        .collect::<Vec<_>>()
        .join(" + ");
    let wide = Expr::parse(&long, &vars).unwrap();
    // 100 products: between 64 and 256 registers, the larger fixed file.
    let mid: String = (1..=100)
        .map(|k| format!("{k}*y^{}", k % 5))
        .collect::<Vec<_>>()
        .join(" - ");
    let mid = Expr::parse(&mid, &vars).unwrap();
    let cases = [
        (Expr::parse("x*y - (2*y + x) / (x*y)", &vars).unwrap(), 1),
        // A square reads its operand twice, so that operand is not folded into it.
        (Expr::parse("(y + 3)^2 - (x - y)^2 * 2", &vars).unwrap(), 1),
        (mid, 64),
        (wide, 256),
    ];
    for (e, min_len) in cases {
        let tape = Tape::compile(std::slice::from_ref(&e), 3);
        assert!(tape.len() >= min_len && (min_len != 64 || tape.len() < 250));
        let (mut scratch, mut out) = (Vec::new(), [0.0]);
        let mut regs = tape.registers();
        for v in [
            [0.75, -1.25, 0.0],
            [1.0 + 1e-9, 3.0, 1.0],
            [-0.0, 1e300, 2.0],
        ] {
            let tree = e.eval(&v);
            tape.eval(&v, &mut scratch, &mut out);
            assert_eq!(out[0].to_bits(), tree.to_bits(), "eval at {v:?}");
            regs.vars().copy_from_slice(&v);
            tape.run(&mut regs, &mut out);
            assert_eq!(out[0].to_bits(), tree.to_bits(), "run at {v:?}");
        }
    }
}

#[test]
fn algebraic_equations_take_the_names_no_equation_differentiates() {
    let eq = Equations::parse(
        &[
            "a' = -k*a + b*c",
            "0 = a + b + c - 1",
            "c' = b - c",
            "0 = b - a^2",
        ],
        &[("k".into(), 2.0)],
    );
    // Only b is free, for two algebraic equations.
    let e = eq.unwrap_err().0;
    assert!(
        e.contains("2 algebraic equations (0 = EXPR) but 1 algebraic variable")
            && e.contains(": b"),
        "{e}"
    );
    let eq = Equations::parse(&["x' = -x + z*w", "0 = z - x", "0 = w + z - sin(t)"], &[]).unwrap();
    assert_eq!(eq.names, ["x", "z", "w"]);
    assert_eq!(eq.algebraic, [false, true, true]);
    // Slots x, z, w, t: the second algebraic equation at x = 1, z = 2, w = 3, t = 0.
    assert_eq!(eq.exprs[2].eval(&[1.0, 2.0, 3.0, 0.0]), 5.0);
    let e = Equations::parse(&["x' = -x", "1 = x"], &[]).unwrap_err().0;
    assert!(e.contains("the left side must be NAME'"), "{e}");
}

#[test]
fn half_exponents_are_square_roots_within_powi_s_rounding_of_powf_with_its_special_cases() {
    let e = Expr::parse("x^y", &["x", "y"]).unwrap();
    let ys = [0.5, -0.5, 1.5, -1.5, 2.5, -3.5, 7.5, -7.5];
    // Finite positive x, over many magnitudes: within the roundings of the square root,
    // the product and powi's repeated squaring (whose relative error grows as n) of powf.
    let mut x = 1e-9_f64;
    while x < 1e9 {
        for y in ys {
            let (v, p) = (e.eval(&[x, y]), x.powf(y));
            let ulps = 3.0 + y.abs() / 2.0;
            if p.is_normal() {
                assert!(
                    (v - p).abs() <= ulps * f64::EPSILON * p.abs(),
                    "{x}^{y}: {v} vs {p}"
                );
            }
        }
        x *= 1.37;
    }
    // Zeros, infinities, negatives and NaN: exactly powf's answer (sign of zero too).
    for x in [0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY, -2.0, f64::NAN] {
        for y in ys {
            let (v, p) = (e.eval(&[x, y]), x.powf(y));
            assert!(
                v.to_bits() == p.to_bits() || v.is_nan() && p.is_nan(),
                "{x}^{y}: {v} vs {p}"
            );
        }
    }
    // 1.25 and 8.5 are not half exponents: powf itself.
    assert_eq!(e.eval(&[3.0, 1.25]), 3f64.powf(1.25));
    assert_eq!(e.eval(&[1.01, 8.5]), 1.01f64.powf(8.5));
}

#[test]
fn typed_equations_give_the_rosenbrock_methods_their_symbolic_time_derivative() {
    use ode::System;
    // ∂f/∂t of y' = −1000(y − cos t) + t² is −1000 sin t + 2t.
    let eq = Equations::parse(&["y' = -1000*(y - cos(t)) + t^2"], &[]).unwrap();
    let c = Compiled::new(eq);
    let mut sys = c.system();
    let mut dfdt = vec![0.0];
    for t in [0.0, 0.3, 2.0] {
        assert!(sys.time_derivative(t, &vec![0.7], &mut dfdt));
        let want = -1000.0 * f64::sin(t) + 2.0 * t;
        assert!(
            (dfdt[0] - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "t = {t}: {dfdt:?}"
        );
    }
    // An autonomous system has none to give (the methods skip ∂f/∂t altogether).
    let auto = Compiled::new(Equations::parse(&["y' = -y"], &[]).unwrap());
    assert!(ode::System::<f64, Vec<f64>>::is_autonomous(&auto.system()));
    // rodas5p with it spends no f evaluations on ∂f/∂t (the same equation as a closure
    // has it differenced, two evaluations a step), to the same accuracy.
    let run = |typed: bool| {
        let opts = ode::Options::tol(1e-8, 1e-8);
        let m = ode::Method::by_name("rodas5p").unwrap();
        let s = if typed {
            ode::solve(
                &mut ode::Problem::from_system(c.system(), 0.0, 3.0, vec![0.0]),
                m,
                &opts,
            )
        } else {
            let f = |t: f64, y: &Vec<f64>, dy: &mut Vec<f64>| {
                dy[0] = -1000.0 * (y[0] - t.cos()) + t * t
            };
            ode::solve(&mut ode::Problem::new(f, 0.0, 3.0, vec![0.0]), m, &opts)
        };
        let s = s.unwrap();
        (s.y[0][0], s.stats.rhs_evals)
    };
    // y = (10⁶ cos t + 10³ sin t)/(10⁶ + 1) + t²/1000 − 2·10⁻⁶ t + 2·10⁻⁹ + C e^{−1000t}.
    let t: f64 = 3.0;
    let exact = (1e6 * t.cos() + 1e3 * t.sin()) / (1e6 + 1.0) + t * t / 1000.0 - 2e-6 * t + 2e-9
        - (1e6 / (1e6 + 1.0) + 2e-9) * (-1000.0 * t).exp();
    let ((yt, ft), (yc, fc)) = (run(true), run(false));
    assert!(ft < fc, "typed {ft} f, closure {fc} f");
    for (what, y) in [("typed", yt), ("closure", yc)] {
        assert!((y - exact).abs() < 1e-6, "{what}: {y} vs {exact}");
    }
}
