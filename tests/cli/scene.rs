//! `tangent scene` and `tangent demo`: outputs, their bytes, and the errors of scene files.

use super::*;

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
