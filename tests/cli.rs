//! The command line, end to end: output formats, exit codes and error messages.

mod common;

use common::{scratch, words, write_file};
use std::process::Command;

/// Runs a command that must succeed with JSON output, and parses it.
fn json_ok<S: AsRef<std::ffi::OsStr> + std::fmt::Debug>(args: &[S]) -> serde_json::Value {
    let (code, out, err) = tangent(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

/// Every command exits 2, without a panic, with a message that contains its needle.
fn refused(cases: &[(Vec<String>, &str)]) {
    for (args, needle) in cases {
        let (code, _, err) = tangent(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

fn tangent<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tangent"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn solve_json_matches_the_closed_form() {
    let v = json_ok(&words(
        r#"solve --eq "x' = v" --eq "v' = -k*x" --init x=1,v=0 --param k=4 --t1 1 --method dopri5 --rtol 1e-10 --atol 1e-12 --format json"#,
    ));
    assert_eq!(v["status"], "ok");
    let x = v["y"]["x"][0].as_f64().unwrap();
    assert!((x - 2f64.cos()).abs() < 1e-8, "x = {x}");
    assert!(v["stats"]["rhs_evals"].as_u64().unwrap() > 0);
}

#[test]
fn solve_csv_at_requested_times() {
    let (code, out, _) = tangent(&words(
        r#"solve --eq "x' = -x" --init x=1 --t1 1 --at 0,0.5,1 --rtol 1e-10 --atol 1e-12"#,
    ));
    assert_eq!(code, 0);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "t,x");
    assert_eq!(lines.len(), 4);
    let last: Vec<f64> = lines[3].split(',').map(|s| s.parse().unwrap()).collect();
    assert!((last[1] - (-1f64).exp()).abs() < 1e-9);
}

#[test]
fn built_in_problem_and_backward_integration() {
    let v = json_ok(&words(
        "solve --problem aren --method dop853 --rtol 1e-12 --atol 1e-12 --format json",
    ));
    assert!((v["y"]["y1"][0].as_f64().unwrap() - 0.994).abs() < 1e-7);
    let (code, out, _) = tangent(&words(
        r#"solve --eq "x' = x" --init x=1 --t0 1 --t1 0 --rtol 1e-10 --atol 1e-12"#,
    ));
    assert_eq!(code, 0);
    let last: Vec<f64> = out
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(last[0], 0.0);
    assert!((last[1] - (-1f64).exp()).abs() < 1e-9);
}

#[test]
fn bad_input_exits_2_with_a_message_naming_the_problem() {
    let cases: [(Vec<String>, &str); 7] = [
        (
            words(r#"solve --eq "x' = x + * 2" --init x=1 --t1 1"#),
            "token '*'",
        ),
        (
            words(r#"solve --eq "x' = y" --init x=1 --t1 1"#),
            "unknown variable 'y'",
        ),
        (
            words(r#"solve --eq "x' = -x" --eq "y' = x" --init x=1 --t1 1"#),
            "missing initial value for 'y'",
        ),
        (
            words(r#"solve --eq "x' = -x" --init x=1,x=2 --t1 1"#),
            "x is given twice",
        ),
        (
            words(r#"solve --eq "x' = -x" --init x=1 --t1 1 --rtol -1"#),
            "rtol",
        ),
        (
            words(r#"solve --eq "x' = -x" --init x=1 --t1 1 --method nope"#),
            "unknown method 'nope'",
        ),
        (
            words(r#"solve --eq "x' = -x" --init z=1 --t1 1"#),
            "'z' is not a state variable",
        ),
    ];
    refused(&cases);
}

#[test]
fn solver_failure_exits_3_and_keeps_the_output() {
    let (code, out, err) = tangent(&words(
        r#"solve --eq "x' = x^2" --init x=1 --t1 2 --steps --format json"#,
    ));
    assert_eq!(code, 3, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "error");
    assert!(v["error"].as_str().unwrap().contains("step size underflow"));
    assert!(v["t"].as_array().unwrap().len() > 10);
    assert!(err.contains("near t = 1.0000"));
}

#[test]
fn methods_json_lists_every_method() {
    let (code, out, _) = tangent(&words("methods --format json"));
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let names: Vec<&str> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    for n in [
        "euler",
        "midpoint",
        "heun",
        "ralston",
        "rk3",
        "rk4",
        "rk38",
        "heun-euler",
        "bs3",
        "rkf45",
        "cash-karp",
        "dopri5",
        "tsit5",
        "vern7",
        "vern9",
        "dop853",
        "symplectic-euler",
        "velocity-verlet",
        "yoshida4",
        "backward-euler",
        "trapezoid",
        "implicit-midpoint",
        "tr-bdf2",
        "sdirk4",
        "kvaerno4",
        "radau5",
        "bdf",
        "ndf",
        "rosenbrock23",
        "rodas5p",
        "auto",
    ] {
        assert!(names.contains(&n), "{n} missing");
    }
    let radau = v
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "radau5")
        .unwrap();
    assert_eq!(radau["implicit"], true);
    assert_eq!(radau["order"], 5);
    for m in v.as_array().unwrap() {
        assert!(
            m["family"].is_string()
                && m["order"].is_u64()
                && m["stages"].is_u64()
                && m["source"].as_str().unwrap().len() > 10
        );
    }
}

#[test]
fn plot_is_written() {
    let dir = scratch("plot");
    let png = dir.join("x.png");
    let (code, _, err) = tangent(&[
        "solve",
        "--problem",
        "oscillator",
        "--plot",
        png.to_str().unwrap(),
        "--out",
        dir.join("x.csv").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn problem_file_and_more_bad_inputs() {
    let dir = scratch("file");
    let file = write_file(&dir, "osc.toml", "equations = [\"x' = v\", \"v' = -k*x\"]\ninit = { x = 1, v = 0 }\nparams = { k = 4 }\nt0 = 0\nt1 = 1\nmethod = \"vern7\"\nrtol = 1e-10\natol = 1e-12\n");
    let v = json_ok(&[
        "solve",
        file.to_str().unwrap(),
        "--format",
        "json",
        "--every",
        "0.5",
    ]);
    assert_eq!(v["method"], "vern7");
    assert_eq!(v["t"].as_array().unwrap().len(), 3);
    let x = v["y"]["x"][2].as_f64().unwrap();
    assert!((x - 2f64.cos()).abs() < 1e-9, "x(1) = {x}");
    std::fs::write(
        &file,
        "equations = [\"x' = -x\"]\ninit = { x = 1 }\nt1 = 1\nbogus = 3\n",
    )
    .unwrap();
    let (code, _, err) = tangent(&["solve", file.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("bogus"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
    let cases: [(Vec<String>, &str); 3] = [
        (
            words(r#"solve --eq "x' = -k*x" --init x=1 --param k=nan --t1 1"#),
            "k = NaN is not finite",
        ),
        (
            words(r#"solve --eq "x' = -x" --eq "x' = 1" --init x=1 --t1 1"#),
            "x' is defined twice",
        ),
        (
            words(r#"solve --eq "x' = -x" --init x=1 --t1 1 --plot /tmp/p.png --phase x,q"#),
            "'q' is not a state variable",
        ),
    ];
    refused(&cases);
}

#[test]
fn study_stability_reproduces_the_reference_table() {
    let v = json_ok(&words("study stability --method euler,midpoint,heun,rk3,rk4,dopri5,tsit5,bdf1,bdf2,bdf3,bdf4,bdf5,backward-euler,radau5,trapezoid,implicit-midpoint,sdirk4,kvaerno4 --format json"));
    let rows = v.as_array().unwrap();
    let get = |name: &str| rows.iter().find(|r| r["name"] == name).unwrap().clone();
    for (name, real) in [
        ("euler", -2.0),
        ("midpoint", -2.0),
        ("heun", -2.0),
        ("rk3", -2.512745),
        ("rk4", -2.785294),
        ("dopri5", -3.306568),
        ("tsit5", -3.5068),
    ] {
        let x = get(name)["real_interval"].as_f64().unwrap();
        assert!((x - real).abs() < 1e-4, "{name}: {x}");
        assert_eq!(get(name)["a_stable"], false);
    }
    assert!((get("rk3")["imag_interval"].as_f64().unwrap() - 3f64.sqrt()).abs() < 1e-4);
    assert!((get("rk4")["imag_interval"].as_f64().unwrap() - 8f64.sqrt()).abs() < 1e-4);
    assert!(get("euler")["imag_interval"].is_null());
    for k in ["bdf1", "bdf2"] {
        assert_eq!(get(k)["a_stable"], true, "{k}");
    }
    for (k, alpha) in [("bdf3", 86.03), ("bdf4", 73.35), ("bdf5", 51.84)] {
        let a = get(k)["alpha_degrees"].as_f64().unwrap();
        assert!((a - alpha).abs() < 0.1, "{k}: {a}");
        assert_eq!(get(k)["a_stable"], false);
    }
    for (k, a, l) in [
        ("backward-euler", true, true),
        ("radau5", true, true),
        ("sdirk4", true, true),
        ("trapezoid", true, false),
        ("implicit-midpoint", true, false),
        ("kvaerno4", true, false),
    ] {
        assert_eq!(
            (get(k)["a_stable"].as_bool(), get(k)["l_stable"].as_bool()),
            (Some(a), Some(l)),
            "{k}"
        );
    }
    let (code, _, err) = tangent(&words("study stability --method bdf7"));
    assert_eq!(code, 2);
    assert!(err.contains("orders 1..6"), "{err}");
}

#[test]
fn study_convergence_reports_observed_orders() {
    let v = json_ok(&words("study convergence --problem oscillator --method euler,midpoint,heun,ralston,rk3,rk4,rk38 --format json"));
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 7, "one row per method");
    for r in rows {
        let (p, q) = (
            r["observed_order"].as_f64().unwrap(),
            r["claimed_order"].as_f64().unwrap(),
        );
        assert!(
            (p - q).abs() <= 0.2,
            "{}: observed {p}, claimed {q}",
            r["method"]
        );
        assert_eq!(r["error_source"], "reference");
    }
    let v = json_ok(&words(
        r#"study convergence --eq "x' = v" --eq "v' = -x" --init x=1,v=0 --t1 3 --method rk3 --format json"#,
    ));
    assert_eq!(v[0]["error_source"], "richardson");
    assert!((v[0]["observed_order"].as_f64().unwrap() - 3.0).abs() <= 0.2);
}

#[test]
fn study_work_precision_on_aren() {
    let v = json_ok(&words("study work-precision --problem aren --methods dopri5,dop853,rk4 --rtols 1e-6,1e-8,1e-10,1e-12 --steps 3000,10000,30000 --budget 0 --format json"));
    assert!(v["reference"]
        .as_str()
        .unwrap()
        .contains("stored reference"));
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 11);
    for m in ["dopri5", "dop853", "rk4"] {
        let errs: Vec<f64> = runs
            .iter()
            .filter(|r| r["method"] == m)
            .map(|r| r["error"].as_f64().unwrap())
            .collect();
        assert!(errs.len() >= 3, "{m}: {} runs", errs.len());
        assert!(
            errs.windows(2).all(|w| w[1] < w[0]),
            "{m}: errors do not fall: {errs:?}"
        );
        for r in runs.iter().filter(|r| r["method"] == m) {
            assert_eq!(r["status"], "ok");
            assert!(
                r["wall_seconds"].as_f64().unwrap() > 0.0 && r["rhs_evals"].as_u64().unwrap() > 0
            );
        }
    }
    let rk4 = runs.iter().find(|r| r["method"] == "rk4").unwrap();
    assert!(rk4["rtol"].is_null() && rk4["h"].as_f64().unwrap() > 0.0);
}

#[test]
fn study_stiffness_marks_stability_limited_steps() {
    let v = json_ok(&words(
        r#"study stiffness --eq "y' = -1000*(y - cos(t))" --init y=0 --t1 3 --format json"#,
    ));
    assert!((v["stability_boundary"].as_f64().unwrap() - 3.306568).abs() < 1e-5);
    assert!(v["stiff_fraction"].as_f64().unwrap() > 0.8);
    let lam = v["lambda"].as_array().unwrap();
    assert!((lam[lam.len() / 2].as_f64().unwrap() - 1000.0).abs() < 1.0);
    let v = json_ok(&words(
        "study stiffness --problem aren --rtol 1e-8 --atol 1e-8 --format json",
    ));
    assert!(v["stiff_fraction"].as_f64().unwrap() < 0.1);
    let (code, _, err) = tangent(&words("study stiffness --problem aren --method rk4"));
    assert_eq!(code, 2, "{err}");
}

#[test]
fn study_drift_on_kepler() {
    let v = json_ok(&words(
        "study drift --periods 200 --methods euler,rk4 --format json",
    ));
    let runs = v["runs"].as_array().unwrap();
    let final_energy = |m: &str| {
        runs.iter().find(|r| r["method"] == m).unwrap()["energy_final"]
            .as_f64()
            .unwrap()
    };
    assert!(
        final_energy("euler") > 0.1,
        "euler {}",
        final_energy("euler")
    );
    assert!(final_energy("rk4") < 1e-5, "rk4 {}", final_energy("rk4"));
    assert_eq!(runs[0]["t"].as_array().unwrap().len(), 200);
    let (code, _, err) = tangent(&words("study drift --problem aren"));
    assert_eq!(code, 2);
    assert!(err.contains("no invariants"), "{err}");
}

#[test]
fn lecture_figures_are_written() {
    let dir = scratch("lecture");
    for fig in ["spiral", "decay", "midpoint-heun"] {
        let out = dir.join(format!("{fig}.svg"));
        let (code, _, err) = tangent(&[
            "study",
            "lecture",
            "--figure",
            fig,
            "--plot",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{fig}: {err}");
        let svg = std::fs::read_to_string(&out).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("polyline"), "{fig}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn solve_defaults_to_auto_which_switches_on_a_stiff_equation() {
    // x' = −1000 (x − cos t): stiff after a short transient; the exact solution is
    // x = (1e6 cos t + 1e3 sin t)/(1e6 + 1) − 1e6/(1e6 + 1)·e^{−1000t}.
    let v = json_ok(&words(
        r#"solve --eq "x' = -1000*(x - cos(t))" --init x=0 --t1 10 --rtol 1e-8 --atol 1e-10 --format json"#,
    ));
    assert_eq!(v["method"], "auto");
    let x = v["y"]["x"][0].as_f64().unwrap();
    let exact = (1e6 * 10f64.cos() + 1e3 * 10f64.sin()) / (1e6 + 1.0);
    assert!((x - exact).abs() < 1e-7, "{x} vs {exact}");
    let sw = v["stats"]["switches"].as_array().unwrap();
    // Radau5 at rtol <= 1e-7 (rodas5p above).
    assert_eq!(sw[0]["to"], "radau5");
    assert!(sw[0]["t"].as_f64().unwrap() < 0.1);
    // A stability-limited dopri5 would need ~3e3 steps for t = 10.
    assert!(
        v["stats"]["accepted"].as_u64().unwrap() < 500,
        "{}",
        v["stats"]
    );
}

#[test]
fn typed_equations_get_their_symbolic_jacobian() {
    // ROBER typed in: radau5 with the symbolic Jacobian needs no finite-difference
    // columns, so rhs evaluations stay at (1 + 3·Newton iterations + error checks).
    let v = json_ok(&words(
        r#"solve --eq "y1' = -0.04*y1 + 1e4*y2*y3" --eq "y2' = 0.04*y1 - 1e4*y2*y3 - 3e7*y2^2" --eq "y3' = 3e7*y2^2" --init y1=1,y2=0,y3=0 --t1 40 --method radau5 --rtol 1e-8 --atol 1e-14 --format json"#,
    ));
    let st = &v["stats"];
    let (rhs, newton, jac) = (
        st["rhs_evals"].as_u64().unwrap(),
        st["newton_iters"].as_u64().unwrap(),
        st["jac_evals"].as_u64().unwrap(),
    );
    assert!(jac > 0);
    assert!(
        rhs < 3 * newton + 2 * st["steps"].as_u64().unwrap() + 10,
        "{st}"
    );
    let y1 = v["y"]["y1"][0].as_f64().unwrap();
    assert!(
        (y1 - 0.7158270687194038).abs() < 1e-6 * 0.72,
        "y1(40) = {y1}"
    );
}

#[test]
fn built_in_stiff_problem_with_radau5() {
    let v = json_ok(&words(
        "solve --problem rober --method radau5 --rtol 1e-8 --atol 1e-14 --format json",
    ));
    let y = &v["y"];
    let got = [
        y["y1"][0].as_f64().unwrap(),
        y["y2"][0].as_f64().unwrap(),
        y["y3"][0].as_f64().unwrap(),
    ];
    let reference = [
        0.2083340149701255e-7,
        0.8333360770334713e-13,
        0.9999999791665050,
    ];
    for (g, r) in got.iter().zip(reference) {
        assert!((g - r).abs() / (r.abs() + 1e-6) < 1e-6, "{g} vs {r}");
    }
}

#[test]
fn study_work_precision_on_rober_with_the_stiff_methods() {
    let v = json_ok(&words("study work-precision --problem rober --methods radau5,bdf,rodas5p,tr-bdf2 --rtols 1e-4,1e-6,1e-8 --budget 0 --format json"));
    let src = v["reference"].as_str().unwrap();
    assert!(
        src.contains("stored reference") && src.contains("radau5"),
        "{src}"
    );
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 12);
    for m in ["radau5", "bdf", "rodas5p", "tr-bdf2"] {
        let errs: Vec<f64> = runs
            .iter()
            .filter(|r| r["method"] == m)
            .map(|r| r["error"].as_f64().unwrap())
            .collect();
        assert!(runs
            .iter()
            .filter(|r| r["method"] == m)
            .all(|r| r["status"] == "ok"));
        // Falls by at least a decade from rtol 1e-4 to 1e-8, and at each step but
        // BDF's first (its error is not monotone in rtol at loose tolerances).
        assert!(errs[2] < 0.1 * errs[0], "{m}: {errs:?}");
        assert!(errs[2] < errs[1], "{m}: {errs:?}");
    }
}

#[test]
fn scene_run_writes_csv_and_the_same_seed_gives_the_same_bytes() {
    let dir = scratch("scene");
    let scene = write_file(&dir, "s.toml", "[simulation]\nduration = 1.0\nfps = 10\nsubsteps = 2\nintegrator = \"verlet\"\nseed = 3\n\n[[emitter]]\nshape = \"sphere\"\nradius = 0.5\nrate = 50\nrate_variance = 10\nspeed = 2\nlifetime = 0.5\n\n[[force]]\nkind = \"gravity\"\ng = [0, -9.81, 0]\n\n[[collider]]\nkind = \"plane\"\npoint = [0, -1, 0]\nnormal = [0, 1, 0]\nrestitution = 0.5\n");
    let run = |out: &str| {
        let o = dir.join(out);
        let (code, _, err) = tangent(&[
            "scene",
            "run",
            scene.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
            "--ply",
        ]);
        assert_eq!(code, 0, "{err}");
        (
            std::fs::read(o.join("particles.csv")).unwrap(),
            std::fs::read(o.join("diagnostics.csv")).unwrap(),
            o,
        )
    };
    let (a, da, o) = run("a");
    let (b, db, _) = run("b");
    assert_eq!(a, b);
    assert_eq!(da, db);
    // Equal because equal, not because empty: 50 ± 10 births a second live 0.5 s, so
    // every frame after the first holds particles (the diagnostics' count column;
    // measured 0, 4, 8, 13, 18, 19, 21, 21, 20, 21, 20).
    let counts: Vec<usize> = String::from_utf8(da.clone())
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    assert_eq!(counts.len(), 11);
    assert!(counts[1..].iter().all(|&c| c > 0), "{counts:?}");
    assert!(counts[5..].iter().all(|&c| c >= 15), "{counts:?}");
    let text = String::from_utf8(a).unwrap();
    assert!(
        text.starts_with("frame,t,id,x,y,z,vx,vy,vz,age,lifetime\n"),
        "{}",
        &text[..60]
    );
    let diag = String::from_utf8(da).unwrap();
    assert!(diag.starts_with("frame,t,count,kinetic,potential,total,px,py,pz\n"));
    assert_eq!(diag.lines().count(), 12);
    assert!(o.join("frames/frame_00010.ply").exists());
    // No particle falls through the plane y = −1.
    for line in text.lines().skip(1) {
        let y: f64 = line.split(',').nth(4).unwrap().parse().unwrap();
        assert!(y >= -1.0 - 1e-12, "{line}");
    }
}

#[test]
fn scene_errors_name_the_key_and_line() {
    let dir = scratch("scene-bad");
    for (text, needle) in [
        ("[simulation]\nduration = 1\nfps = 0\n", "line 3, key 'simulation.fps'"),
        ("[simulation]\nduration = 1\nfps = 10\nsubsteps = 0\n", "line 4, key 'simulation.substeps'"),
        ("[simulation]\nduration = 1\nfps = 10\nintegrator = \"rk5\"\n", "line 4, key 'simulation.integrator'"),
        ("[simulation]\nduration = 1\nfps = 10\n\n[[particle]]\nposition = [0, 0, 0]\nmass = -2\n", "line 7, key 'particle.mass'"),
        ("[simulation]\nduration = 1\nfps = 10\ncolour = 3\n", "line 4"),
        ("[simulation]\nduration = 1\nfps = 10\n\n[[force]]\nkind = \"magnetism\"\n", "magnetism"),
        ("[simulation]\nduration = 1\nfps = \"fast\"\n", "line 3"),
    ] {
        let f = dir.join("bad.toml");
        std::fs::write(&f, text).unwrap();
        let (code, _, err) = tangent(&["scene", "check", f.to_str().unwrap()]);
        assert_eq!(code, 2, "{text}");
        assert!(err.contains(needle), "{text:?}: {err}");
    }
}

#[test]
fn a_failed_scene_names_the_particle_and_keeps_the_frames_before() {
    // Two particles at one point under Lennard-Jones: the force is not finite at the
    // first evaluation. The message says which particle's number that is.
    let dir = scratch("scene-nan");
    let f = write_file(
        &dir,
        "lj.toml",
        "[simulation]\nduration = 1\nfps = 10\n\
         [[particle]]\nposition = [1, 1, 1]\n[[particle]]\nposition = [1, 1, 1]\n\
         [[force]]\nkind = \"lennard-jones\"\nepsilon = 1\nsigma = 1\n",
    );
    let out = dir.join("out");
    let (code, _, err) = tangent(&[
        "scene",
        "run",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("frame 1"), "{err}");
    assert!(
        err.contains("is the rate of change of particle 0 (id 0)'s vx"),
        "{err}"
    );
    // Frame 0 was written before the failure, and the file is complete.
    let csv = std::fs::read_to_string(out.join("particles.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn demo_writes_the_gif_and_the_plots() {
    let dir = scratch("demo");
    let out = Command::new(env!("CARGO_BIN_EXE_tangent"))
        .arg("demo")
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "out/demo.gif",
        "out/demo-work-precision.png",
        "out/demo-stability.png",
        "out/demo/particles.csv",
        "out/demo/diagnostics.csv",
    ] {
        let m = std::fs::metadata(dir.join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        assert!(m.len() > 1000, "{f} is {} bytes", m.len());
    }
    // The GIF really is one (and animated: more than one image descriptor).
    let gif = std::fs::read(dir.join("out/demo.gif")).unwrap();
    assert_eq!(&gif[..6], b"GIF89a");
    assert!(gif.iter().filter(|&&b| b == 0x2C).count() > 10);
}

#[test]
fn scene_output_is_byte_identical_on_one_and_two_threads() {
    // Barnes–Hut on 2,500 stars and Lennard-Jones on 2,048 atoms: both above the size
    // at which the force loops go parallel.
    let dir = scratch("threads");
    let scene = write_file(
        &dir,
        "s.toml",
        r#"
[simulation]
duration = 0.1
fps = 20
substeps = 5
integrator = "velocity-verlet"
seed = 9
[[cluster]]
n = 2500
radius = 0.5
mass = 1.0
[[lattice]]
cells = [8, 8, 8]
density = 0.8442
temperature = 1.44
origin = [100, 0, 0]
[[force]]
kind = "nbody"
G = 1.0
softening = 0.05
method = "barnes-hut"
[[force]]
kind = "lennard-jones"
cutoff = 2.5
"#,
    );
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.join(format!("out{threads}"));
        let st = Command::new(env!("CARGO_BIN_EXE_tangent"))
            .args([
                "scene",
                "run",
                scene.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .env("RAYON_NUM_THREADS", threads)
            .status()
            .unwrap();
        assert!(st.success());
        outs.push(std::fs::read(out.join("particles.csv")).unwrap());
    }
    assert!(outs[0].len() > 4500 * 3 * 50);
    assert!(
        outs[0] == outs[1],
        "particles.csv differs between 1 and 2 threads"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn errors_known_before_the_first_step_are_bad_input() {
    // `ode` classifies its errors (`SolveError::kind`): a symplectic method on a state
    // of odd length is refused before any step, exit 2 with the reason; a solve that
    // runs out of steps is a solver failure, exit 3 with a JSON document of what it did.
    let (code, out, err) = tangent(&words(
        "solve --problem rober --method symplectic-euler --h 1e-3 --format json",
    ));
    assert_eq!(code, 2, "{out}{err}");
    assert!(
        out.is_empty() && err.contains("positions then velocities (even length), got 3"),
        "{err}"
    );
    let (code, out, err) = tangent(&words(
        "solve --problem rober --method dopri5 --max-steps 100 --format json",
    ));
    assert_eq!(code, 3, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "error");
    assert!(
        v["error"]
            .as_str()
            .unwrap()
            .contains("maximum number of steps (100)"),
        "{v}"
    );
}

#[test]
fn max_step_bounds_every_step_and_bad_limits_are_refused() {
    // --max-step 0.01 over [0, 1]: at least 100 steps, where x' = -x alone takes a few.
    let steps = |extra: &[&str]| {
        let mut args = vec![
            "solve", "--eq", "x' = -x", "--init", "x=1", "--t1", "1", "--method", "dopri5",
            "--steps", "--format", "json",
        ];
        args.extend(extra);
        let v = json_ok(&args);
        v["t"].as_array().unwrap().len() - 1
    };
    let free = steps(&[]);
    assert!(free < 20, "{free} steps");
    let bounded = steps(&["--max-step", "0.01"]);
    assert!((100..=102).contains(&bounded), "{bounded} steps");
    for (flag, value, name) in [
        ("--max-step", "-1", "h_max"),
        ("--max-steps", "0", "max_steps"),
    ] {
        let (code, _, err) = tangent(&[
            "solve", "--eq", "x' = -x", "--init", "x=1", "--t1", "1", flag, value,
        ]);
        assert_eq!(code, 2, "{flag} {value}: {err}");
        assert!(err.contains(name), "{flag}: {err}");
    }
}
