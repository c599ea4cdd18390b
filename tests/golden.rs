//! The golden corpus: what the command line prints and writes, recorded before the
//! stepping engines were unified, so that any change of behaviour shows up as a changed
//! byte. Every case runs the `tangent` binary in a fresh directory; its stdout, stderr,
//! exit code and every file it writes (images aside: their pixels depend on the fonts)
//! are normalised and hashed, and the hashes are compared with `tests/golden/manifest.txt`.
//!
//! - Normalisation removes only what is measured rather than computed: the
//!   `wall_seconds` keys of JSON documents and columns of CSV files, and the seconds
//!   `tangent demo` reports; and the checkout's path, written as `<root>`.
//! - `GOLDEN_UPDATE=1 cargo test --profile ci --test golden` rewrites the manifest
//!   (say in the commit why each entry changed);
//!   `GOLDEN_DUMP=DIR` also writes every normalised output under DIR, to diff two runs.
//!
//! The cases: every README command (with `--out`, without images), `tangent solve
//! --format json` for every registry method on AREN, ROBER, HIRES and two typed
//! equations (fixed-step methods with `--h 1e-3`), every example scene's CSVs with seed
//! 1, and every study's JSON.

use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
mod common;

use common::words;
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

const BIN: &str = env!("CARGO_BIN_EXE_tangent");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// One case: a name (its key in the manifest), the arguments, and files to place in its
/// directory first.
struct Case {
    name: String,
    args: Vec<String>,
    setup: Vec<(&'static str, &'static str)>,
}

fn case(name: impl Into<String>, args: &[impl AsRef<str>]) -> Case {
    Case {
        name: name.into(),
        args: args.iter().map(|s| s.as_ref().to_string()).collect(),
        setup: Vec::new(),
    }
}

fn scene(name: &str) -> String {
    format!("{ROOT}/scenes/{name}.toml")
}

/// The example problem file of the README's `tangent solve problem.toml`.
const PROBLEM_TOML: &str = "equations = [\"x' = v\", \"v' = -k*x - c*v\"]\n\
init = { x = 1, v = 0 }\nparams = { k = 4, c = 0.1 }\nt0 = 0\nt1 = 10\n\
method = \"dopri5\"\nrtol = 1e-8\natol = 1e-10\n";

fn method_names() -> Vec<(String, bool)> {
    let out = Command::new(BIN)
        .args(["methods", "--format", "json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v.as_array()
        .unwrap()
        .iter()
        .map(|m| {
            (
                m["name"].as_str().unwrap().to_string(),
                m["adaptive"].as_bool().unwrap(),
            )
        })
        .collect()
}

fn cases() -> Vec<Case> {
    let mut c = vec![
        // README, command line.
        case(
            "readme/solve-oscillator",
            &words(r#"solve --eq "x' = v" --eq "v' = -k*x - c*v" --init x=1,v=0 --param k=4,c=0.1 --t0 0 --t1 10 --method dopri5 --rtol 1e-8 --atol 1e-10 --format json"#),
        ),
        case(
            "readme/solve-plei",
            &words("solve --problem plei --method vern9 --rtol 1e-12 --atol 1e-12"),
        ),
        case(
            "readme/solve-rober",
            &words("solve --problem rober --method radau5 --rtol 1e-8 --atol 1e-14 --format json"),
        ),
        case(
            "readme/solve-auto",
            &words(r#"solve --eq "x' = -1000*(x - cos(t))" --init x=0 --t1 10"#),
        ),
        Case {
            setup: vec![("problem.toml", PROBLEM_TOML)],
            ..case("readme/solve-file", &["solve", "problem.toml"])
        },
        case("readme/methods", &words("methods --format json")),
        case(
            "readme/study-stability",
            &words("study stability --method rk4,dopri5,bdf3 --format json"),
        ),
        case(
            "readme/study-convergence",
            &words("study convergence --problem oscillator --method euler,heun,rk4 --format json"),
        ),
        case(
            "readme/study-work-precision-aren",
            &words("study work-precision --problem aren --methods dopri5,tsit5,vern7,dop853,rk4 --format json"),
        ),
        case(
            "readme/study-work-precision-rober",
            &words("study work-precision --problem rober --methods radau5,bdf,rodas5p,tr-bdf2 --format json"),
        ),
        case(
            "readme/study-stiffness",
            &words(r#"study stiffness --eq "y' = -1000*(y - cos(t))" --init y=0 --t1 3 --format json"#),
        ),
        case(
            "readme/study-drift",
            &words("study drift --problem kepler --methods euler,midpoint,rk4 --periods 1000 --format json"),
        ),
        case(
            "readme/scene-check",
            &["scene", "check", &scene("fountain")],
        ),
    ];
    // The lecture's figures: their data, every series' points.
    for fig in ["spiral", "decay", "midpoint-heun"] {
        c.push(case(
            format!("study/lecture-{fig}"),
            &["study", "lecture", "--figure", fig, "--format", "json"],
        ));
    }
    c.push(case("readme/demo", &["demo"]));
    // Every example scene, seed 1; the rope also as PLY and VTK.
    for s in [
        "bouncing-ball",
        "bouncing-balls",
        "flock",
        "fountain",
        "lj-fluid",
        "rope",
        "smoke",
        "solar-system",
        "star-clusters",
    ] {
        let path = scene(s);
        let mut args = vec!["scene", "run", path.as_str(), "--out", "out", "--seed", "1"];
        if s == "rope" {
            args.extend(["--ply", "--vtk"]);
        }
        c.push(case(format!("scene/{s}"), &args));
    }
    // Every method on three reference problems and two typed equations.
    let typed = [
        (
            "oscillator",
            r#"--eq "x' = v" --eq "v' = -x" --init x=1,v=0 --t1 10"#,
        ),
        (
            "stiff",
            r#"--eq "y' = -1000*(y - cos(t))" --init y=0 --t1 3"#,
        ),
    ];
    for (m, adaptive) in method_names() {
        let fixed: &[&str] = if adaptive { &[] } else { &["--h", "1e-3"] };
        for p in ["aren", "rober", "hires"] {
            let mut args = vec!["solve", "--problem", p, "--method", &m, "--format", "json"];
            args.extend(fixed);
            c.push(case(format!("solve/{p}/{m}"), &args));
        }
        for (name, eq) in typed {
            let mut args = words(&format!("solve {eq} --method {m} --format json"));
            args.extend(fixed.iter().map(|s| s.to_string()));
            c.push(case(format!("solve/{name}/{m}"), &args));
        }
    }
    c
}

/// Drops every `wall_seconds` key, at any depth.
fn strip_wall(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.remove("wall_seconds");
            m.values_mut().for_each(strip_wall);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_wall),
        _ => {}
    }
}

/// What is measured rather than computed, taken out of one output, and the checkout's
/// path (`scene check` names its file), which differs from clone to clone.
fn normalise(name: &str, bytes: &[u8]) -> Vec<u8> {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return bytes.to_vec();
    };
    if text.contains(ROOT) {
        return normalise(name, text.replace(ROOT, "<root>").as_bytes());
    }
    if let Ok(mut v) = serde_json::from_str::<serde_json::Value>(text) {
        if text.contains("wall_seconds") {
            strip_wall(&mut v);
            return serde_json::to_vec(&v).unwrap();
        }
        return bytes.to_vec();
    }
    let mut lines = text.lines();
    if let Some(header) = lines.next() {
        let cols: Vec<&str> = header.split(',').collect();
        if let Some(k) = cols.iter().position(|c| *c == "wall_seconds") {
            let keep = |l: &str| {
                l.split(',')
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(_, f)| f)
                    .collect::<Vec<_>>()
                    .join(",")
            };
            let mut out = keep(header);
            for l in lines {
                out.push('\n');
                out.push_str(&keep(l));
            }
            return out.into_bytes();
        }
    }
    if name.starts_with("readme/demo") {
        // "… (0.42 s)": the seconds are measured.
        let out: Vec<String> = text
            .split(' ')
            .map(|w| {
                let num = w.trim_start_matches('(');
                if num.contains('.') && num.parse::<f64>().is_ok() {
                    w.replace(num, "<s>")
                } else {
                    w.into()
                }
            })
            .collect();
        return out.join(" ").into_bytes();
    }
    bytes.to_vec()
}

/// Every regular file under `dir`, relative paths sorted.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// Runs one case in a fresh directory: (output name, normalised bytes) for stdout,
/// stderr, the exit code and each file written (images aside).
fn run(c: &Case, base: &Path, k: usize) -> Vec<(String, Vec<u8>)> {
    let dir = base.join(format!("case-{k}"));
    std::fs::create_dir_all(&dir).unwrap();
    for (f, text) in &c.setup {
        std::fs::write(dir.join(f), text).unwrap();
    }
    let before: Vec<PathBuf> = files(&dir);
    let out = Command::new(BIN)
        .args(&c.args)
        .current_dir(&dir)
        .output()
        .unwrap();
    let mut got = vec![
        ("stdout".to_string(), normalise(&c.name, &out.stdout)),
        ("stderr".to_string(), normalise(&c.name, &out.stderr)),
        (
            "exit".to_string(),
            format!("{:?}", out.status.code()).into_bytes(),
        ),
    ];
    for f in files(&dir) {
        let ext = f.extension().and_then(|e| e.to_str()).unwrap_or("");
        // A run directory's lock and manifest (which names the binary's path) are
        // checked by the CLI tests; the corpus holds the results.
        let meta = f
            .file_name()
            .is_some_and(|n| n == ".tangent.lock" || n == "manifest.json");
        if before.contains(&f) || meta || matches!(ext, "png" | "gif" | "svg") {
            continue;
        }
        let bytes = std::fs::read(dir.join(&f)).unwrap();
        let name = f.to_string_lossy().replace('\\', "/");
        got.push((name.clone(), normalise(&name, &bytes)));
    }
    std::fs::remove_dir_all(&dir).ok();
    got
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn the_command_line_matches_the_golden_corpus() {
    // The slowest cases first, so that the two workers end together.
    let mut cases = cases();
    cases.sort_by_key(|c| !(c.name.contains("star-clusters") || c.name.contains("lj-fluid")));
    let base = std::env::temp_dir().join(format!("tangent-golden-{}", std::process::id()));
    let dump = std::env::var_os("GOLDEN_DUMP").map(PathBuf::from);
    let results: Mutex<BTreeMap<String, String>> = Mutex::new(BTreeMap::new());
    let next = AtomicUsize::new(0);
    // Two workers: the machine has two cores, and a case is one process.
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(c) = cases.get(k) else { break };
                for (what, bytes) in run(c, &base, k) {
                    let key = format!("{}/{what}", c.name);
                    if let Some(d) = &dump {
                        let p = d.join(&key);
                        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
                        std::fs::write(p, &bytes).unwrap();
                    }
                    let line = format!("{} {}", hex(&Sha256::digest(&bytes)), bytes.len());
                    results.lock().unwrap().insert(key, line);
                }
            });
        }
    });
    std::fs::remove_dir_all(&base).ok();
    let results = results.into_inner().unwrap();
    let manifest_path = Path::new(ROOT).join("tests/golden/manifest.txt");
    let text: String = results.iter().map(|(k, v)| format!("{k} {v}\n")).collect();
    if std::env::var_os("GOLDEN_UPDATE").is_some() {
        std::fs::create_dir_all(manifest_path.parent().unwrap()).unwrap();
        std::fs::write(&manifest_path, &text).unwrap();
        println!("golden: wrote {} entries", results.len());
        return;
    }
    let want = std::fs::read_to_string(&manifest_path).expect("tests/golden/manifest.txt");
    let want: BTreeMap<&str, &str> = want.lines().map(|l| l.split_once(' ').unwrap()).collect();
    let mut diff = Vec::new();
    for (k, v) in &results {
        match want.get(k.as_str()) {
            Some(w) if w == v => {}
            Some(w) => diff.push(format!("changed: {k} (was {w}, now {v})")),
            None => diff.push(format!("new: {k}")),
        }
    }
    for k in want.keys() {
        if !results.contains_key(*k) {
            diff.push(format!("gone: {k}"));
        }
    }
    assert!(
        diff.is_empty(),
        "{} of {} outputs differ from the golden corpus:\n{}",
        diff.len(),
        results.len(),
        diff.join("\n")
    );
    assert!(results.len() > 500, "only {} outputs", results.len());
}
