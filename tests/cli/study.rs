//! `tangent study`: every study against its reference values, and the lecture figures.

use super::*;

/// Runs `command` (words) with `--plot` into an SVG in scratch folder `name`, checks
/// that the figure's text holds every one of `labels`, and returns that text.
fn plotted(name: &str, command: &str, labels: &[&str]) -> String {
    let dir = scratch(name);
    let svg = dir.join("figure.svg");
    let mut args = words(command);
    args.extend(["--plot".to_string(), svg.to_str().unwrap().to_string()]);
    let (code, _, err) = tangent(&args);
    assert_eq!(code, 0, "{command}: {err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    for label in labels {
        assert!(text.contains(label), "{command}: no legend entry {label}");
    }
    let _ = std::fs::remove_dir_all(dir);
    text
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
fn study_stability_draws_the_adams_regions_order_by_order() {
    // `adams` stands for its first six orders; order 1 is Heun's method (real interval
    // −2), order 2 reaches ±1.2 up the imaginary axis, and the intervals shrink from
    // there (measured 2026-12-25: −2.4, −1.93, −1.41, −1.04, −0.77).
    let v = json_ok(&words("study stability --method adams,heun --format json"));
    let rows = v.as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        ["adams1", "adams2", "adams3", "adams4", "adams5", "adams6", "heun"]
    );
    let real = |i: usize| rows[i]["real_interval"].as_f64().unwrap();
    assert!((real(0) - real(6)).abs() < 1e-9, "adams1 is heun");
    assert!((real(1) + 2.4).abs() < 1e-6);
    assert!((1..5).all(|i| real(i + 1) > real(i)));
    assert!((rows[1]["imag_interval"].as_f64().unwrap() - 1.2).abs() < 1e-6);
    assert_eq!(rows[1]["order"], 3);
    plotted(
        "stability-adams",
        "study stability --method adams3,rk4 --format none",
        &["adams3: real -1.9346", "rk4: real -2.7853"],
    );
    let (code, _, err) = tangent(&words("study stability --method adams13"));
    assert_eq!(code, 2);
    assert!(err.contains("orders 1..12"), "{err}");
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
    // On the linear oscillator the 2-stage order-2 methods share R(z), and so do the
    // 4-stage order-4 ones: their errors agree and the plot names each group as one
    // curve, the others one curve each.
    let legend = plotted(
        "convergence-plot",
        "study convergence --problem oscillator --method euler,midpoint,heun,ralston,rk4,rk38,rk3",
        &[
            "euler: order 1.0",
            "midpoint = heun = ralston: order 2.00 (claimed 2)",
            "rk4 = rk38: order 4.00 (claimed 4)",
            "rk3: order 3.00 (claimed 3)",
        ],
    );
    assert!(!legend.contains("\nheun: order"), "heun drawn on its own");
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
fn methods_with_one_stability_function_share_one_region() {
    // midpoint and heun share R(z) = 1 + z + z²/2, rk4 and rk38 theirs: one region
    // each, named for both; euler alone.
    let legend = plotted(
        "stability-twins",
        "study stability --method midpoint,euler,heun,rk4,rk38 --format none",
        &[
            "midpoint = heun: real -2.0000",
            "euler: real -2.0000",
            "rk4 = rk38: real -2.7853, imag ±2.8284",
        ],
    );
    assert!(!legend.contains("\nheun: real"), "heun drawn on its own");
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
        // The rotation field drawn as arrows (a polygon a head) in both field figures.
        if fig != "decay" {
            assert!(svg.matches("<polygon").count() > 80, "{fig}: arrows");
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn lecture_data_exports_as_json_and_csv() {
    // Euler on the rotation field multiplies the radius by sqrt(1 + h²) a step.
    let v = json_ok(&words("study lecture --figure spiral --format json"));
    let euler = v["series"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"].as_str().unwrap().starts_with("euler"))
        .unwrap();
    let (x, y) = (
        euler["x"].as_array().unwrap(),
        euler["y"].as_array().unwrap(),
    );
    // Two turns are 125.66 steps of 0.1: point 125 is after 125 whole steps (the last
    // step is cut to land on t = 4π).
    let n = 125;
    assert_eq!(x.len(), n + 2);
    let r = x[n].as_f64().unwrap().hypot(y[n].as_f64().unwrap());
    let expect = (1.0f64 + 0.01).powf(n as f64 / 2.0);
    assert!(
        (r - expect).abs() < 1e-12 * expect,
        "{r} vs {expect} after {n} steps"
    );
    let (code, out, _) = tangent(&words("study lecture --figure decay --format csv"));
    assert_eq!(code, 0);
    assert!(
        out.starts_with("series,t,x\n\"exact e^(−kt)\",0,1\n"),
        "{}",
        &out[..80]
    );
    // The lecture's construction on the rotation field from (1, 0) with h = 1: the
    // midpoint's half step ends at (1, 0.5), the trapezoid's (a) at (1, 1) and (b) at
    // (0, 1); both steps end at (0.5, 1), the field being linear.
    let v = json_ok(&words("study lecture --figure midpoint-heun --format json"));
    let series = v["series"].as_array().unwrap();
    let ends = |prefix: &str| -> Vec<(f64, f64)> {
        let s = series
            .iter()
            .find(|s| s["name"].as_str().unwrap().starts_with(prefix))
            .unwrap_or_else(|| panic!("no series {prefix}"));
        let (x, y) = (s["x"].as_array().unwrap(), s["y"].as_array().unwrap());
        x.iter()
            .zip(y)
            .map(|(a, b)| (a.as_f64().unwrap(), b.as_f64().unwrap()))
            .collect()
    };
    let close =
        |p: (f64, f64), q: (f64, f64)| (p.0 - q.0).abs() < 1e-15 && (p.1 - q.1).abs() < 1e-15;
    assert!(close(ends("midpoint: ½ Euler step")[1], (1.0, 0.5)));
    assert!(close(ends("midpoint: the step")[1], (0.5, 1.0)));
    assert!(close(ends("trapezoid (Heun): (a)")[1], (1.0, 1.0)));
    assert!(close(ends("trapezoid (Heun): (b)")[1], (0.0, 1.0)));
    assert!(close(ends("trapezoid (Heun): the step")[1], (0.5, 1.0)));
    assert!(close(
        ends("midpoint: exact X(h)")[0],
        (1f64.cos(), 1f64.sin())
    ));
    let (code, _, err) = tangent(&words("study lecture --figure decay"));
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--plot") && err.contains("--format"), "{err}");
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
fn the_suite_scores_problems_against_their_references() {
    let v = json_ok(&words(
        "study suite --problems rober_dae,chemakzo --methods radau5,bdf --rtols 1e-6,1e-8 --budget 0 --format json",
    ));
    let cells = v["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 8);
    for c in cells {
        assert_eq!(c["status"], "ok", "{c}");
        // At least as many correct digits as the tolerance asks, less one.
        let want = -c["rtol"].as_f64().unwrap().log10() - 1.0;
        let d = c["digits"].as_f64().unwrap();
        assert!(d >= want && c["wrong"] == false, "{c}");
        let err = c["error"].as_f64().unwrap();
        assert!(
            (d + err.log10()).abs() < 1e-9,
            "digits = −log10(error): {c}"
        );
    }
    let (code, out, _) = tangent(&words(
        "study suite --problems transamp --methods rodas5p --rtols 1e-4 --budget 0",
    ));
    assert_eq!(code, 0);
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines[0].starts_with("problem,method,rtol,atol,status,error,digits,wrong"));
    assert!(
        lines[1].starts_with("transamp,rodas5p,0.0001,1e-6,ok,"),
        "{}",
        lines[1]
    );
    refused(&[
        (
            words("study suite --problems nosuch"),
            "unknown problem 'nosuch'",
        ),
        (words("study suite --methods rk4"), "has fixed steps"),
        (words("study suite --rtols 0"), "finite and > 0"),
    ]);
}
