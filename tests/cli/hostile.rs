//! Hostile and careless input: each case once crashed, hung or corrupted output, and
//! must now end with a clean error (or a correct result) and the files on disk intact.

use super::{scratch, tangent, write_file};

#[test]
fn deep_or_long_expressions_are_refused_by_name_not_by_a_crash() {
    let sum = vec!["x"; 3000].join("+");
    let parens = format!("{}x{}", "(".repeat(10_000), ")".repeat(10_000));
    let calls = format!("{}x{}", "sin(".repeat(10_000), ")".repeat(10_000));
    let tower = format!("{}1", "x^".repeat(10_000));
    for (what, rhs) in [
        ("sum", sum),
        ("parens", parens),
        ("calls", calls),
        ("tower", tower),
    ] {
        for method in ["rk4", "radau5"] {
            let eq = format!("x' = {rhs}");
            let args = [
                "solve", "--eq", &eq, "--init", "x=1", "--t1", "1", "--method", method, "--h",
                "0.1",
            ];
            let (code, out, err) = tangent(&args);
            assert_eq!(code, 2, "{what} {method}: {err}");
            assert!(out.is_empty(), "{what}");
            assert!(
                err.contains("equation 1") && err.contains("deeper than 1000"),
                "{what}: {err}"
            );
            // The equation is named, not echoed whole.
            assert!(err.len() < 400, "{what}: a {}-byte message", err.len());
        }
    }
}

#[test]
fn an_expression_at_the_depth_limit_solves() {
    // A chain of 1000 terms, 1000 levels deep: 999 x's and (-998)*x, so x' = x and
    // x(1) = e.
    let rhs = vec!["x"; 999].join("+");
    let eq = format!("x' = {rhs} + (-998)*x");
    for method in ["rk4", "radau5"] {
        let (code, out, err) = tangent(&[
            "solve", "--eq", &eq, "--init", "x=1", "--t1", "1", "--method", method, "--rtol",
            "1e-10", "--atol", "1e-12", "--h", "0.001",
        ]);
        assert_eq!(code, 0, "{method}: {err}");
        let last: f64 = out
            .lines()
            .last()
            .unwrap()
            .split(',')
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            (last - std::f64::consts::E).abs() < 1e-8,
            "{method}: {last}"
        );
    }
}

#[test]
fn many_equations_set_up_in_linear_time_and_solve() {
    // 20 000 equations x_i' = -x_i + x_{i+1} (cyclic) from x = 1: every x_i stays 1.
    let n = 20_000;
    let dir = scratch("many-equations");
    let mut text = String::from("equations = [\n");
    for i in 0..n {
        text += &format!("\"x{i}' = -x{i} + x{}\",\n", (i + 1) % n);
    }
    text += "]\nt1 = 0.5\nmethod = \"rk4\"\nh = 0.1\n[init]\n";
    for i in 0..n {
        text += &format!("x{i} = 1\n");
    }
    let file = write_file(&dir, "many.toml", &text);
    for method in ["rk4", "bdf"] {
        let (code, out, err) = tangent(&["solve", file.to_str().unwrap(), "--method", method]);
        assert_eq!(code, 0, "{method}: {err}");
        let last = out.lines().last().unwrap();
        let values: Vec<f64> = last
            .split(',')
            .skip(1)
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(values.len(), n, "{method}");
        assert!(values.iter().all(|v| (v - 1.0).abs() < 1e-9), "{method}");
    }
}

/// Runs `tangent args` with its standard output going to `stdout`.
fn with_stdout(args: &[&str], stdout: std::process::Stdio) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_tangent"))
        .args(args)
        .stdout(stdout)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
        .wait_with_output()
        .unwrap()
}

const STDOUT_COMMANDS: [&[&str]; 4] = [
    &["methods"],
    &["scene", "check", "scenes/fountain.toml"],
    &["study", "stability", "--method", "rk4,dopri5"],
    &[
        "solve", "--eq", "x' = -x", "--init", "x=1", "--t1", "10", "--every", "1e-4",
    ],
];

#[test]
fn a_full_standard_output_is_an_error_with_its_message() {
    for args in STDOUT_COMMANDS {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = with_stdout(args, full.into());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(3), "{args:?}: {err}");
        assert!(
            err.contains("writing standard output") && err.contains("No space"),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn a_closed_pipe_ends_the_command_quietly() {
    for args in STDOUT_COMMANDS {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_tangent"))
            .args(args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // The reader reads a line and goes away, as `head -1` does.
        let mut first = [0u8; 1];
        let mut stdout = child.stdout.take().unwrap();
        std::io::Read::read_exact(&mut stdout, &mut first).unwrap();
        drop(stdout);
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
}
