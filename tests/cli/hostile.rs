//! Hostile and careless input: each case once crashed, hung or corrupted output, and
//! must now end with a clean error (or a correct result) and the files on disk intact.

use super::{scratch, tangent, words, write_file};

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
fn deep_scene_expressions_are_refused_by_key() {
    let dir = scratch("deep-scene");
    let sum = vec!["x"; 100_000].join("+");
    let nest = format!("{}t{}", "sin(".repeat(100_000), ")".repeat(100_000));
    for (table, key) in [
        (
            format!("[[force]]\nkind = \"field\"\nfx = \"{sum}\"\nfy = \"0\"\nfz = \"0\"\n"),
            "fx",
        ),
        (
            format!("[[procedural]]\nposition = [\"{nest}\", \"0\", \"0\"]\n"),
            "procedural",
        ),
    ] {
        let text = format!("[simulation]\nduration = 0.1\nfps = 10\n\n[[particle]]\nposition = [0, 0, 0]\n\n{table}");
        let f = write_file(&dir, "deep.toml", &text);
        let (code, _, err) = tangent(&["scene", "check", f.to_str().unwrap()]);
        assert_eq!(code, 2, "{key}: {err}");
        assert!(
            err.contains("deeper than 1000") && err.contains(key),
            "{key}: {err}"
        );
        assert!(err.len() < 500, "{key}: a {}-byte message", err.len());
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

/// A scratch directory for the test `name` holding the fountain over 12 s (about
/// 0.35 s to run), and that scene's path.
fn long_fountain(name: &str) -> (std::path::PathBuf, String) {
    let dir = scratch(name);
    let text = std::fs::read_to_string("scenes/fountain.toml").unwrap();
    assert!(text.contains("duration = 4.0"));
    let text = text.replace("duration = 4.0", "duration = 12.0");
    let scene = write_file(&dir, "fountain.toml", &text);
    (dir, scene.to_string_lossy().into_owned())
}

fn manifest(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap()
}

/// Waits until `dir` holds a manifest (the run holds its lock and watches signals).
fn wait_for_manifest(dir: &std::path::Path, child: &mut std::process::Child) {
    let start = std::time::Instant::now();
    while !dir.join("manifest.json").exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its manifest"
        );
        assert!(start.elapsed().as_secs() < 60, "no manifest after a minute");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

/// `tangent scene run SCENE --out OUT --seed SEED`.
fn scene_run(scene: &str, out: &std::path::Path, seed: &str) -> (i32, String, String) {
    tangent(&[
        "scene",
        "run",
        scene,
        "--out",
        out.to_str().unwrap(),
        "--seed",
        seed,
    ])
}

fn spawn_scene(args: &[&str]) -> std::process::Child {
    std::process::Command::new(env!("CARGO_BIN_EXE_tangent"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn a_second_run_into_a_locked_directory_is_refused_and_the_first_is_untouched() {
    let (dir, scene) = long_fountain("locked-out");
    let (shared, lone, scene) = (dir.join("shared"), dir.join("lone"), scene.as_str());
    let mut first = spawn_scene(&[
        "scene",
        "run",
        scene,
        "--out",
        shared.to_str().unwrap(),
        "--seed",
        "1",
    ]);
    wait_for_manifest(&shared, &mut first);
    let (code, _, err) = scene_run(scene, &shared, "2");
    let first = first.wait_with_output().unwrap();
    assert_eq!(
        first.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("another run") && err.contains(".tangent.lock"),
        "{err}"
    );
    let (code, _, err) = scene_run(scene, &lone, "1");
    assert_eq!(code, 0, "{err}");
    for f in ["particles.csv", "diagnostics.csv"] {
        let (a, b) = (
            std::fs::read(shared.join(f)).unwrap(),
            std::fs::read(lone.join(f)).unwrap(),
        );
        assert!(a == b, "{f} differs from a lone run's");
    }
    assert_eq!(manifest(&shared)["complete"], true);
    // Nothing but the outputs, the manifest and the lock: no temporaries left.
    let mut names: Vec<String> = std::fs::read_dir(&shared)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            ".tangent.lock",
            "diagnostics.csv",
            "manifest.json",
            "particles.csv",
            "render.json"
        ]
    );
}

#[test]
fn an_interrupted_run_keeps_whole_frames_and_says_it_is_incomplete() {
    let (dir, scene) = long_fountain("interrupted");
    let (full, cut, scene) = (dir.join("full"), dir.join("cut"), scene.as_str());
    let (code, _, err) = scene_run(scene, &full, "7");
    assert_eq!(code, 0, "{err}");
    let whole = std::fs::read_to_string(full.join("particles.csv")).unwrap();
    let whole_diag = std::fs::read_to_string(full.join("diagnostics.csv")).unwrap();
    let gif = cut.join("run.gif");
    // The first run into `cut` is complete: each interrupted one after it must not
    // leave its rows standing.
    let (code, _, err) = scene_run(scene, &cut, "7");
    assert_eq!(code, 0, "{err}");
    let mut interrupted = 0;
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    for run in 0..20 {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let delay = std::time::Duration::from_millis(state % 300);
        let (signal, code) = if run % 4 == 3 {
            ("-TERM", 143)
        } else {
            ("-INT", 130)
        };
        let mut args = vec![
            "scene",
            "run",
            scene,
            "--out",
            cut.to_str().unwrap(),
            "--seed",
            "7",
        ];
        if run % 5 == 0 {
            args.extend(["--gif", gif.to_str().unwrap()]);
        }
        let _ = std::fs::remove_file(cut.join("manifest.json"));
        let mut child = spawn_scene(&args);
        wait_for_manifest(&cut, &mut child);
        std::thread::sleep(delay);
        std::process::Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        let m = manifest(&cut);
        let frames = m["frames"].as_u64().unwrap() as usize;
        if out.status.code() == Some(0) {
            // The signal came after the last frame.
            assert_eq!(m["complete"], true);
            continue;
        }
        interrupted += 1;
        assert_eq!(out.status.code(), Some(code), "run {run}: {err}");
        assert!(err.contains("interrupted by SIG"), "{err}");
        assert_eq!(m["complete"], false, "run {run}");
        assert_eq!(m["status"], "interrupted", "run {run}");
        let rows = std::fs::read_to_string(cut.join("particles.csv")).unwrap();
        let diag = std::fs::read_to_string(cut.join("diagnostics.csv")).unwrap();
        assert!(
            rows.ends_with('\n') && diag.ends_with('\n'),
            "run {run}: a cut line"
        );
        // Exactly the uninterrupted run's rows of the frames the manifest counts.
        let frames_in = |csv: &str| {
            csv.lines()
                .skip(1)
                .filter(|l| l.split(',').next().unwrap().parse::<usize>().unwrap() < frames)
                .count()
        };
        assert_eq!(diag.lines().count(), frames + 1, "run {run}");
        assert!(
            whole_diag.starts_with(&diag),
            "run {run}: diagnostics differ"
        );
        assert!(whole.starts_with(&rows), "run {run}: particles differ");
        assert_eq!(rows.lines().count() - 1, frames_in(&whole), "run {run}");
        if run % 5 == 0 {
            let bytes = std::fs::read(&gif).unwrap();
            assert!(
                bytes.starts_with(b"GIF89a") && bytes.ends_with(&[0x3b]),
                "run {run}: GIF"
            );
        }
    }
    assert!(
        interrupted >= 10,
        "only {interrupted} of 20 runs were interrupted"
    );
}

const SOLVE: [&str; 8] = [
    "solve", "--eq", "x' = -x", "--init", "x=1", "--t1", "1", "--steps",
];

fn solve_to(out: &std::path::Path) -> (i32, String, String) {
    let mut args: Vec<&str> = SOLVE.to_vec();
    args.extend(["--out", out.to_str().unwrap()]);
    tangent(&args)
}

#[test]
fn out_follows_symlinks_and_writes_devices_and_pipes_in_place() {
    use std::os::unix::fs::FileTypeExt;
    let dir = scratch("out-targets");
    let (_, expected, _) = tangent(&SOLVE);
    assert!(expected.starts_with("t,x\n"));
    // A symlink: its target gets the output, the link stays a link.
    let target = dir.join("target.csv");
    std::fs::write(&target, "old\n").unwrap();
    let link = dir.join("link.csv");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink("target.csv", &link).unwrap();
    let (code, _, err) = solve_to(&link);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(std::fs::read_to_string(&target).unwrap(), expected);
    // A dangling symlink: the file it names is created.
    let dangling = dir.join("dangling.csv");
    let _ = std::fs::remove_file(&dangling);
    std::os::unix::fs::symlink("made.csv", &dangling).unwrap();
    let (code, _, err) = solve_to(&dangling);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("made.csv")).unwrap(),
        expected
    );
    // A named pipe: written through, not replaced.
    let fifo = dir.join("pipe");
    let _ = std::fs::remove_file(&fifo);
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let (code, _, err) = solve_to(&fifo);
    assert_eq!(code, 0, "{err}");
    assert_eq!(reader.join().unwrap(), expected);
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    // /dev/stdout is standard output; /dev/full fails with its message and stays a device.
    let (code, out, err) = solve_to(std::path::Path::new("/dev/stdout"));
    assert_eq!((code, out.as_str()), (0, expected.as_str()), "{err}");
    let (code, _, err) = solve_to(std::path::Path::new("/dev/full"));
    assert_ne!(code, 0);
    assert!(
        err.contains("/dev/full") && err.contains("No space"),
        "{err}"
    );
    assert!(std::fs::metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
    // A failed write leaves no temporary behind.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.contains("partial")), "{names:?}");
}

#[test]
fn messages_name_the_thing_and_checks_come_before_the_work() {
    let dir = scratch("messages");
    let x = |extra: &[&str]| {
        let mut args = vec!["solve", "--eq", "x' = -x", "--init", "x=0", "--t1", "1"];
        args.extend(extra);
        tangent(&args)
    };
    // atol 0 on a component at 0: its relative error is undefined, not "not finite".
    let (code, _, err) = x(&["--atol", "0"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("starts at 0 with atol = 0") && err.contains("is x]"),
        "{err}"
    );
    // A bad --plot extension is refused before any result is printed.
    let bmp = dir.join("x.bmp");
    let (code, out, err) = x(&["--plot", bmp.to_str().unwrap()]);
    assert_eq!((code, out.as_str()), (2, ""), "{err}");
    assert!(err.contains(".png or .svg"), "{err}");
    // A fixed step larger than the span.
    let (code, _, err) = x(&["--method", "rk4", "--h", "2"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--h 2") && err.contains("larger than the span"),
        "{err}"
    );
    // 1e8 output points are refused at once, with the figure.
    let (code, _, err) = x(&["--every", "1.0000001e-8"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("output times") && err.contains("--every"),
        "{err}"
    );
    // A step-size underflow at t = 1e300 prints t shortest, not in 301 digits.
    let (code, _, err) = tangent(&[
        "solve", "--eq", "x' = -x", "--init", "x=1", "--t0", "1e300", "--t1", "2e300", "--method",
        "dopri5",
    ]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("t = 1e300") && err.len() < 300, "{err}");
    // --gif where nothing can be written: refused before the run, naming the path.
    let out_dir = dir.join("gif-run");
    let mut args = words("scene run scenes/fountain.toml --gif /proc/x.gif --out");
    args.push(out_dir.to_string_lossy().into_owned());
    let (code, _, err) = tangent(&args);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--gif /proc/x.gif"), "{err}");
    assert!(!out_dir.join("particles.csv").exists());
}

#[test]
fn json_keeps_the_state_order() {
    let (code, out, err) = tangent(&[
        "solve",
        "--eq",
        "z' = -z",
        "--eq",
        "a' = z",
        "--eq",
        "m' = a",
        "--init",
        "z=1,a=0,m=0",
        "--t1",
        "1",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let (z, a, m) = (out.find("\"z\":"), out.find("\"a\":"), out.find("\"m\":"));
    assert!(z < a && a < m && z.is_some(), "{out}");
}

#[test]
fn a_particle_at_1e308_is_drawn_without_hanging() {
    let dir = scratch("far-particle");
    let particles =
        ["[1e308, 0, 0]", "[0, 1, 0]"].map(|p| format!("[[particle]]\nposition = {p}\n"));
    let text = format!(
        "[simulation]\nduration = 0.2\nfps = 10\nintegrator = \"euler\"\n{}",
        particles.concat()
    );
    let scene = write_file(&dir, "far.toml", &text);
    let out = dir.join("out");
    let (scene, gif) = (scene.to_string_lossy(), out.join("run.gif"));
    let (o, g) = (out.to_string_lossy(), gif.to_string_lossy());
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_tangent"))
        .args(["scene", "run", &scene, "--out", &o, "--png", "--gif", &g])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed().as_secs() > 60 {
            child.kill().unwrap();
            panic!("drawing a particle at 1e308 did not finish in a minute");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let status = child.wait().unwrap();
    assert!(status.success());
    for f in [
        "frames/frame_00000.png",
        "frames/frame_00002.png",
        "run.gif",
    ] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
}

#[test]
fn scene_values_that_cannot_work_are_refused_by_key() {
    let dir = scratch("scene-values");
    let head = "[simulation]\nduration = 0.1\nfps = 10\n";
    for (body, needle) in [
        (
            "[[cluster]]\nn = 10\nradius = 1\nmass = 1\nG = -1\n",
            "key 'cluster.G': must be finite and > 0 (got -1)",
        ),
        (
            "[[emitter]]\nrate = 0\nspeed = 1\nbursts = [[-1.0, 10]]\n",
            "line 7, key 'emitter.bursts'",
        ),
        (
            "[[lattice]]\nkind = \"fcc\"\ncells = [0, 3, 3]\ndensity = 0.8\n",
            "line 6, key 'lattice.cells'",
        ),
        (
            "max_particles = 1000000000000\n",
            "more than the 20000000 particles",
        ),
        ("[render]\nview = \"front\"\nbad = \"", "line"),
    ] {
        let text = format!("{head}{body}");
        let f = write_file(&dir, "bad.toml", &text);
        let (f, o) = (f.to_string_lossy(), dir.join("o"));
        let (code, _, err) = tangent(&["scene", "run", &f, "--out", &o.to_string_lossy()]);
        assert_eq!(code, 2, "{text}: {err}");
        assert!(err.contains(needle), "{text:?}: {err}");
    }
    // A TOML error names the line without echoing it (it may be 200 KB long).
    let long = format!("{head}bad = {}\n", "x".repeat(200_000));
    let f = write_file(&dir, "long.toml", &long);
    for cmd in [&["scene", "check"][..], &["solve"][..]] {
        let mut args = cmd.to_vec();
        args.push(f.to_str().unwrap());
        let (code, _, err) = tangent(&args);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains("line 4") && err.len() < 300,
            "{cmd:?}: {} bytes",
            err.len()
        );
    }
    // An input over 16 MB is refused before it is parsed.
    let big = dir.join("big.toml");
    std::fs::write(&big, vec![b'#'; 17 << 20]).unwrap();
    let (code, _, err) = tangent(&["scene", "check", big.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("more than the 16 MB"), "{err}");
    // `scene check` says what a scene holds in the scene file's own terms.
    let (code, out, _) = tangent(&["scene", "check", "scenes/fountain.toml"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("render: perspective, fov 40°, eye fitted, target fitted"),
        "{out}"
    );
    assert!(
        out.contains("bounds [-10, -1, -10] .. [10, 20, 10]"),
        "{out}"
    );
    assert!(!out.contains("Some(") && !out.contains('{'), "{out}");
}

#[test]
fn a_full_disk_ends_the_run_on_whole_frames_naming_the_file() {
    // `ulimit -f` stands in for a full disk: past 2 MB a write fails with EFBIG (the
    // signal it would raise is ignored, as a full disk raises none).
    let (dir, scene) = long_fountain("full-disk");
    let out = dir.join("out");
    let cmd = format!(
        "trap '' XFSZ; ulimit -f 2000; exec '{}' scene run '{}' --out '{}' --seed 3",
        env!("CARGO_BIN_EXE_tangent"),
        scene,
        out.display()
    );
    let run = std::process::Command::new("sh")
        .args(["-c", &cmd])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(3), "{err}");
    assert!(
        err.contains(&format!("writing {}", out.join("particles.csv").display())),
        "{err}"
    );
    let m = manifest(&out);
    assert_eq!(
        (m["complete"].as_bool(), m["status"].as_str()),
        (Some(false), Some("failed"))
    );
    let frames = m["frames"].as_u64().unwrap() as usize;
    assert!(frames > 0 && frames < 361, "{frames}");
    // Both CSVs end on the same whole frame, the one the manifest counts.
    let last_frame = |f: &str| -> usize {
        let text = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(text.ends_with('\n'), "{f}");
        text.lines()
            .last()
            .unwrap()
            .split(',')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    assert_eq!(last_frame("particles.csv"), frames - 1);
    assert_eq!(last_frame("diagnostics.csv"), frames - 1);
}

#[test]
fn events_from_the_command_line_and_problem_files() {
    // A ball dropped from 10 m under g = 9.81: v = -5 at t = 5/9.81, the ground at
    // t = sqrt(20/9.81), where the terminal event ends the solve.
    let (g, h) = (9.81f64, 10.0f64);
    let ground = (2.0 * h / g).sqrt();
    let (code, out, err) = tangent(&[
        "solve",
        "--eq",
        "x' = v",
        "--eq",
        "v' = -g",
        "--param",
        "g=9.81",
        "--init",
        "x=10,v=0",
        "--t1",
        "5",
        "--rtol",
        "1e-10",
        "--atol",
        "1e-12",
        "--event",
        "x; falling; terminal",
        "--event",
        "v + 5",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let ev = doc["events"].as_array().unwrap();
    assert_eq!(ev.len(), 2, "{out}");
    assert_eq!(
        (ev[0]["event"].as_u64(), ev[1]["event"].as_u64()),
        (Some(2), Some(1))
    );
    let t = |k: usize| ev[k]["t"].as_f64().unwrap();
    assert!((t(0) - 5.0 / g).abs() < 1e-9, "{}", t(0));
    assert!((t(1) - ground).abs() < 1e-9, "{}", t(1));
    assert!((ev[1]["y"]["v"].as_f64().unwrap() + g * ground).abs() < 1e-8);
    // The terminal event ends the solve there.
    assert!(
        (doc["t"][0].as_f64().unwrap() - ground).abs() < 1e-9,
        "{out}"
    );
    // The same from a problem file, with a CSV on stdout and the hits on stderr.
    let dir = scratch("events-file");
    let file = write_file(
        &dir,
        "drop.toml",
        "equations = [\"x' = v\", \"v' = -9.81\"]\ninit = { x = 10, v = 0 }\nt1 = 5\n\
         rtol = 1e-10\natol = 1e-12\nevents = [\"x; falling; terminal\"]\n",
    );
    let (code, out, err) = tangent(&["solve", file.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.starts_with("t,x,v\n") && !out.contains("event"),
        "{out}"
    );
    let te: f64 = err
        .lines()
        .find_map(|l| l.strip_prefix("event 1 (x; falling; terminal) at t = "))
        .and_then(|rest| rest.split(':').next())
        .expect(&err)
        .parse()
        .unwrap();
    assert!((te - ground).abs() < 1e-9, "{err}");
    // Malformed events are bad input naming the event.
    for (spec, needle) in [
        (
            "x; sideways",
            "event 1 \"x; sideways\": unknown modifier 'sideways'",
        ),
        ("x +", "event 1 \"x +\": unexpected end"),
        ("y", "unknown variable 'y'"),
    ] {
        let (code, _, err) = tangent(&[
            "solve", "--eq", "x' = -x", "--init", "x=1", "--t1", "1", "--event", spec,
        ]);
        assert_eq!(code, 2, "{spec}: {err}");
        assert!(err.contains(needle), "{spec}: {err}");
    }
    // A step-limit failure names the flag that raises it.
    let (code, _, err) = tangent(&[
        "solve",
        "--eq",
        "x' = -x",
        "--init",
        "x=1",
        "--t1",
        "1",
        "--method",
        "dopri5",
        "--max-steps",
        "3",
        "--rtol",
        "1e-12",
    ]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("raise --max-steps"), "{err}");
}

/// Peak resident memory, in KB, of `tangent args`, as the kernel counts it for a
/// waited-for child (Python's `resource`, the one portable reader at hand).
fn peak_kb(args: &[&str]) -> u64 {
    let script = "import resource, subprocess, sys\n\
                  r = subprocess.run(sys.argv[1:], capture_output=True)\n\
                  assert r.returncode == 0, r.stderr\n\
                  print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)";
    let out = std::process::Command::new("python3")
        .args(["-c", script, env!("CARGO_BIN_EXE_tangent")])
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    String::from_utf8_lossy(&out.stdout).trim().parse().unwrap()
}

#[test]
fn a_gif_costs_no_memory_per_frame() {
    // ~8 000 particles over 180 frames: keeping the frames (as the GIF once did) held
    // 115 MB beside a run of about 20 MB; spooled to disk, the GIF adds nothing
    // that grows with the frames.
    let dir = scratch("gif-memory");
    let text = std::fs::read_to_string("scenes/fountain.toml").unwrap();
    let text = text
        .replace("duration = 4.0", "duration = 6.0")
        .replace("rate = 300", "rate = 3000");
    let scene = write_file(&dir, "busy.toml", &text);
    let scene = scene.to_str().unwrap();
    let (plain, gif) = (dir.join("plain"), dir.join("gif"));
    let without = peak_kb(&["scene", "run", scene, "--out", plain.to_str().unwrap()]);
    let gif_path = gif.join("run.gif");
    let with = peak_kb(&[
        "scene",
        "run",
        scene,
        "--out",
        gif.to_str().unwrap(),
        "--gif",
        gif_path.to_str().unwrap(),
    ]);
    assert!(
        with < 2 * without,
        "{with} KB with --gif, {without} KB without"
    );
    assert!(std::fs::metadata(&gif_path).unwrap().len() > 100_000);
    // The spool is gone.
    let left: Vec<_> = std::fs::read_dir(&gif)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(
        !left.iter().any(|n| n.to_string_lossy().contains("spool")),
        "{left:?}"
    );
}
