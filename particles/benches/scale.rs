//! [scale] benches: the LAMMPS `in.lj` run (32,000 atoms, fcc at density 0.8442,
//! T = 1.44, cutoff 2.5σ, skin 0.3σ, dt = 0.005τ, 100 velocity-Verlet steps) through
//! `particles` on 1 and 2 threads (with in.lj's own neighbour policy, a rebuild every 20
//! steps unchecked, and with the default one, a rebuild whenever an atom has moved half
//! the skin), and Debian's `lmp` on the same input in the same
//! run (1 rank, 1 rank with `-sf opt`, 2 MPI ranks), as atom-steps per second; and
//! Barnes–Hut force evaluations against pytreegrav (PyPI, in a virtual environment the
//! bench makes in `target/bench-python`) at matched RMS force error, then at N = 10^4,
//! 10^5, 10^6 on 1 and 2 threads as particles per second per core, with the fitted
//! growth exponent. JSON in `target/scale-bench.json`.
//!
//! `cargo bench -p tangent-particles --bench scale [-- --no-lammps] [--no-python] [--quick]
//! [--only lj|bh]`

use particles::forces::{Force, NBody};
use particles::pair::{LennardJones, Rebuild};
use particles::{Mass, ParticleSystem, Simulation};
use std::time::Instant;

const IN_LJ: &str = "units lj
atom_style atomic
lattice fcc 0.8442
region box block 0 20 0 20 0 20
create_box 1 box
create_atoms 1 box
mass 1 1.0
velocity all create 1.44 87287 loop geom
pair_style lj/cut 2.5
pair_coeff 1 1 1.0 1.0 2.5
neighbor 0.3 bin
neigh_modify delay 0 every 20 check no
fix 1 all nve
run 100
";

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}

/// Seconds for 100 steps of the in.lj fluid with the neighbour policy `rebuild`, best
/// of `reps`.
fn tangent_lj(threads: usize, reps: usize, rebuild: Rebuild) -> f64 {
    pool(threads).install(|| {
        (0..reps)
            .map(|_| {
                let (state, l) = particles::init::lj_fluid(20, 0.8442, 1.44, 87287);
                let mut sys = ParticleSystem::new(state);
                let lj = LennardJones::new(1.0, 1.0, 2.5, 0.3, Some([l; 3]))
                    .expect("valid")
                    .with_rebuild(rebuild)
                    .expect("valid");
                sys.add_force(lj);
                let m = ode::Method::by_name("velocity-verlet").expect("registered");
                let mut sim = Simulation::new(sys, m, 0.005).expect("valid");
                // As LAMMPS's "Loop time", which leaves out its setup (the first
                // neighbour list and forces): one step first, which makes the integrator
                // (f at the start, the first list), then 100 timed steps. The timed frame
                // still restarts the integrator (one more force evaluation than LAMMPS).
                sim.frame(0.005).expect("finite");
                let t = Instant::now();
                sim.frame(0.5).expect("finite");
                t.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    })
}

/// LAMMPS's own "Loop time" for one run, if `lmp` is installed.
fn lammps(args: &[&str], mpi: Option<usize>) -> Option<f64> {
    let dir = std::env::temp_dir().join("tangent-lammps");
    std::fs::create_dir_all(&dir).ok()?;
    std::fs::write(dir.join("in.lj"), IN_LJ).ok()?;
    let mut cmd = match mpi {
        Some(np) => {
            let mut c = std::process::Command::new("mpirun");
            c.args([
                "--allow-run-as-root",
                "--oversubscribe",
                "-np",
                &np.to_string(),
                "lmp",
            ]);
            c
        }
        None => std::process::Command::new("lmp"),
    };
    cmd.current_dir(&dir)
        .args(["-in", "in.lj", "-log", "none"])
        .args(args)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
    let out = cmd.output().ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().find(|l| l.starts_with("Loop time of"))?;
    line.split_whitespace().nth(3)?.parse().ok()
}

/// The Plummer sphere of the Barnes–Hut runs (seed 42): x, y, z, vx, vy, vz per particle.
fn sphere(n: usize) -> Vec<f64> {
    let mut rng = particles::emit::Rng::new(42);
    particles::init::plummer(n, 1.0, 1.0, 1.0, &mut rng)
        .into_iter()
        .flat_map(|(p, v)| [p[0], p[1], p[2], v[0], v[1], v[2]])
        .collect()
}

/// Softening of the Barnes–Hut runs (Plummer ε; pytreegrav gets the M4 spline support
/// of the same force far out, 2.8 ε).
const EPS: f64 = 1e-3;

/// Seconds for one force evaluation (tree build included) at opening angle `theta`,
/// best of `reps`.
fn bh_time(x: &[f64], theta: f64, threads: usize, reps: usize) -> f64 {
    let n = x.len() / 6;
    let mass = Mass::Uniform(1.0 / n as f64);
    let mut f = vec![0.0; 3 * n];
    let mut bh = NBody::barnes_hut(1.0, EPS, theta).unwrap();
    pool(threads).install(|| {
        (0..reps)
            .map(|_| {
                let t = Instant::now();
                bh.add(0.0, 0, x, &mass, &mut f);
                t.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    })
}

/// Every 100th particle: where the force error is measured against direct summation.
fn sample(n: usize) -> Vec<usize> {
    (0..n).step_by(100).collect()
}

/// Direct-summation accelerations at the particles `sub`.
fn direct(x: &[f64], sub: &[usize]) -> Vec<[f64; 3]> {
    let n = x.len() / 6;
    let m = 1.0 / n as f64;
    let e2 = EPS * EPS;
    sub.iter()
        .map(|&i| {
            let mut d = [0.0; 3];
            for j in (0..n).filter(|&j| j != i) {
                let r = [0, 1, 2].map(|k| x[6 * j + k] - x[6 * i + k]);
                let r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + e2;
                let w = m / (r2 * r2.sqrt());
                (0..3).for_each(|k| d[k] += w * r[k]);
            }
            d
        })
        .collect()
}

/// RMS over the sample of |a − a_direct| / |a_direct|.
fn rms_error(a: &[[f64; 3]], sub: &[usize], reference: &[[f64; 3]]) -> f64 {
    let sum: f64 = sub
        .iter()
        .zip(reference)
        .map(|(&i, d)| {
            let err: f64 = (0..3).map(|k| (a[i][k] - d[k]).powi(2)).sum();
            err / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        })
        .sum();
    (sum / sub.len() as f64).sqrt()
}

/// pytreegrav's side, run by Python from a virtual environment the bench makes in
/// `target/bench-python`: for each configuration, its seconds for one `Accel` (tree
/// build included, one core) and its RMS error on the same sample against its own
/// direct summation.
const PYTREEGRAV: &str = r#"
import sys, time, numpy as np
from pytreegrav import Accel, AccelTarget
path, n, eps, configs = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4:]
pos = np.fromfile(path, dtype="<f8").reshape(n, 3)
m = np.full(n, 1.0 / n)
h = np.full(n, 2.8 * eps)
sub = np.arange(0, n, 100)
Accel(pos[:4096], m[:4096], h[:4096], method="tree")
Accel(pos[:4096], m[:4096], h[:4096], method="tree", quadrupole=True)
ref = None
for c in configs:
    theta, quad, reps, err = c.split(":")
    best = float("inf")
    for _ in range(int(reps)):
        t = time.perf_counter()
        a = Accel(pos, m, h, theta=float(theta), method="tree", quadrupole=quad == "q")
        best = min(best, time.perf_counter() - t)
    e = float("nan")
    if err == "e":
        if ref is None:
            ref = AccelTarget(pos[sub], pos, m, softening_source=h, method="bruteforce")
        rel = np.sum((a[sub] - ref) ** 2, 1) / np.sum(ref**2, 1)
        e = float(np.sqrt(np.mean(rel)))
    print(theta, quad, best, e, flush=True)
"#;

/// The interpreter of `target/bench-python`, made and given pytreegrav on first use.
fn bench_python() -> Option<std::path::PathBuf> {
    let env = std::path::Path::new("../target/bench-python");
    let py = env.join("bin/python");
    let ok = |py: &std::path::Path| {
        std::process::Command::new(py)
            .args(["-c", "import pytreegrav, numba"])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !ok(&py) {
        println!("  making {} with pytreegrav 1.5.0 (pip)", env.display());
        let made = std::process::Command::new("python3")
            .args(["-m", "venv"])
            .arg(env)
            .status()
            .is_ok_and(|s| s.success())
            && std::process::Command::new(env.join("bin/pip"))
                .args(["install", "-q", "pytreegrav==1.5.0", "numba", "numpy"])
                .status()
                .is_ok_and(|s| s.success());
        if !made || !ok(&py) {
            return None;
        }
    }
    Some(py)
}

/// pytreegrav on the sphere `x` for configurations "theta:q|m:reps:e|-"; per
/// configuration (seconds, RMS error or NaN).
fn pytreegrav(py: &std::path::Path, x: &[f64], configs: &[String]) -> Option<Vec<(f64, f64)>> {
    let n = x.len() / 6;
    let dir = std::env::temp_dir().join("tangent-pytreegrav");
    std::fs::create_dir_all(&dir).ok()?;
    let bytes: Vec<u8> = (0..n)
        .flat_map(|i| (0..3).flat_map(move |k| x[6 * i + k].to_le_bytes()))
        .collect();
    let pos = dir.join(format!("plummer-{n}.f64"));
    std::fs::write(&pos, bytes).ok()?;
    std::fs::write(dir.join("run.py"), PYTREEGRAV).ok()?;
    let out = std::process::Command::new(py)
        .arg(dir.join("run.py"))
        .arg(&pos)
        .arg(n.to_string())
        .arg(EPS.to_string())
        .args(configs)
        .output()
        .ok()?;
    if !out.status.success() {
        println!(
            "  pytreegrav failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        return None;
    }
    let rows: Vec<(f64, f64)> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            Some((w.get(2)?.parse().ok()?, w.get(3)?.parse().ok()?))
        })
        .collect();
    (rows.len() == configs.len()).then_some(rows)
}

/// Least-squares slope of log t against log N.
fn growth(pts: &[(f64, f64)]) -> f64 {
    let (lx, ly): (Vec<f64>, Vec<f64>) = pts.iter().map(|(n, t)| (n.ln(), t.ln())).unzip();
    let m = lx.len() as f64;
    let (sx, sy) = (lx.iter().sum::<f64>() / m, ly.iter().sum::<f64>() / m);
    lx.iter()
        .zip(&ly)
        .map(|(x, y)| (x - sx) * (y - sy))
        .sum::<f64>()
        / lx.iter().map(|x| (x - sx).powi(2)).sum::<f64>()
}

/// pytreegrav's configurations tried at N = 10^5 ("θ:m" monopoles, "θ:q" with
/// quadrupoles; groups of 8, its default), its default first.
const PTG_CONFIGS: [&str; 5] = ["0.7:m", "0.5:m", "0.8:q", "0.9:q", "1.0:q"];

/// Barnes–Hut against pytreegrav at matched RMS force error, both measured on the
/// N = 10^5 sphere against direct summation: pytreegrav's default (θ = 0.7, monopoles)
/// sets the error; each code then runs the fastest of its configurations whose error is
/// no larger (pytreegrav: [`PTG_CONFIGS`]; ours: the largest θ on a grid of 0.025), and both are
/// timed at N = 10^6 on one core. Then our growth from 10^4 to 10^6 at that θ, and the
/// speed-up on two threads.
fn barnes_hut(quick: bool, no_python: bool, json: &mut String) {
    println!("Barnes-Hut, Plummer sphere, softening {EPS} (one force evaluation incl. tree build)");
    let big = if quick { 100_000 } else { 1_000_000 };
    let x5 = sphere(100_000);
    let xb = sphere(big);
    let py = if no_python { None } else { bench_python() };
    let theirs = py.as_deref().and_then(|py| {
        let configs: Vec<String> = PTG_CONFIGS.iter().map(|c| format!("{c}:3:e")).collect();
        let rows = pytreegrav(py, &x5, &configs)?;
        let target = rows[0].1;
        for (c, (t, e)) in PTG_CONFIGS.iter().zip(&rows) {
            println!(
                "  pytreegrav 1.5 {c}: error {e:.2e}, {:.0} particles/s at N = 1e5",
                1e5 / t
            );
        }
        let fastest = (0..rows.len())
            .filter(|&k| rows[k].1 <= target)
            .min_by(|&a, &b| rows[a].0.total_cmp(&rows[b].0))?;
        let t = pytreegrav(py, &xb, &[format!("{}:2:-", PTG_CONFIGS[fastest])])?;
        Some((target, PTG_CONFIGS[fastest], t[0].0))
    });
    let target = match &theirs {
        Some((e, c, tb)) => {
            println!(
                "  pytreegrav's fastest within its default's error {e:.2e}: {c}, {tb:.2} s = {:.0} particles/s at N = {big} (1 core)",
                big as f64 / tb
            );
            *json +=
                &format!("\"pytreegrav\":{{\"error\":{e},\"config\":\"{c}\",\"t_big\":{tb}}},");
            *e
        }
        None => {
            println!("  pytreegrav not run (no Python, or pip could not install it): matching the error its default reached, 1.9e-3");
            1.9e-3
        }
    };
    let sub = sample(100_000);
    let reference = direct(&x5, &sub);
    let mass = Mass::Uniform(1e-5);
    // The largest θ of the grid within the error (time falls with θ; choosing by the
    // error alone keeps the choice free of timing noise).
    let mut best: Option<(f64, f64)> = None;
    for k in 0..=20 {
        let theta = 0.5 + 0.025 * k as f64;
        let mut bh = particles::barnes_hut::BarnesHut::new(1.0, EPS, theta).unwrap();
        let e = rms_error(&bh.accelerations(&x5, &mass), &sub, &reference);
        println!("  theta {theta:.3}: error {e:.2e} at N = 1e5");
        if e <= target {
            best = Some((theta, e));
        }
    }
    let Some((theta, err)) = best else {
        println!("  no theta on the grid reaches {target:.2e}");
        return;
    };
    let sizes: &[usize] = if quick {
        &[10_000, 100_000]
    } else {
        &[10_000, 100_000, 1_000_000]
    };
    println!("  theta {theta:.3} (our largest within that error: {err:.2e}):");
    *json += &format!("\"theta\":{theta},\"error\":{err},\"barnes_hut\":[");
    let mut pts = Vec::new();
    for (k, &n) in sizes.iter().enumerate() {
        let owned;
        let x: &[f64] = if n == big {
            &xb
        } else {
            owned = sphere(n);
            &owned
        };
        let reps = if n >= 1_000_000 { 2 } else { 5 };
        let a = bh_time(x, theta, 1, reps);
        let b = bh_time(x, theta, 2, reps);
        println!(
            "  N = {n:>8}: 1 thread {a:>7.3} s = {:>8.0} particles/s/core; 2 threads {b:>7.3} s = {:>8.0} particles/s/core; speed-up {:.2}x",
            n as f64 / a,
            n as f64 / b / 2.0,
            a / b
        );
        if let Some((_, _, tb)) = theirs.as_ref().filter(|_| n == big) {
            println!(
                "  particles/s per core against pytreegrav at N = {n}: {:.2}x",
                tb / a
            );
        }
        pts.push((n as f64, a));
        *json += &format!(
            "{}{{\"n\":{n},\"t1\":{a},\"t2\":{b}}}",
            if k > 0 { "," } else { "" }
        );
    }
    let slope = growth(&pts);
    println!("  time grows as N^{slope:.3} (N log N over this range would fit about N^1.09)");
    *json += &format!("],\"bh_exponent\":{slope},");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let no_lammps = args.iter().any(|a| a == "--no-lammps");
    let no_python = args.iter().any(|a| a == "--no-python");
    let only = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1))
        .cloned();
    let run_lj = only.as_deref().is_none_or(|o| o == "lj");
    let run_bh = only.as_deref().is_none_or(|o| o == "bh");
    let steps = 32_000.0 * 100.0;
    let mut json = String::from("{");
    if run_lj {
        println!("LAMMPS in.lj: 32,000 atoms, 100 steps (atom-steps per second, best of 3)");
        const LMP: [(&str, &[&str], Option<usize>); 4] = [
            ("lmp, 1 rank", &[], None),
            ("lmp -sf opt, 1 rank", &["-sf", "opt"], None),
            ("lmp, 2 MPI ranks", &[], Some(2)),
            ("lmp -sf opt, 2 ranks", &["-sf", "opt"], Some(2)),
        ];
        // Three rounds, each running ours and every LAMMPS configuration once, best of
        // each kept: the machine's speed drifts over tens of seconds, and interleaving
        // gives every contender the same spells.
        // (short name, what it is, the policy)
        const OURS: [(&str, &str, Rebuild); 2] = [
            (
                "every 20",
                "every 20 unchecked, as in.lj",
                Rebuild::Every(20),
            ),
            ("checked", "checked (skin/2 moved)", Rebuild::Checked),
        ];
        let mut ours = [[f64::INFINITY; 2]; 2];
        let mut theirs: [Option<f64>; 4] = [None; 4];
        for _ in 0..3 {
            for (t, (_, _, rebuild)) in ours.iter_mut().zip(OURS) {
                t[0] = t[0].min(tangent_lj(1, 1, rebuild));
                t[1] = t[1].min(tangent_lj(2, 1, rebuild));
            }
            if no_lammps {
                continue;
            }
            for (best, (_, a, mpi)) in theirs.iter_mut().zip(LMP) {
                if let Some(l) = lammps(a, mpi) {
                    *best = Some(best.map_or(l, |b| b.min(l)));
                }
            }
        }
        json += "\"lj\":{";
        for ((_, name, _), [t1, t2]) in OURS.iter().zip(ours) {
            println!("  particles, rebuild {name}");
            println!(
                "    1 thread               {:>6.2} M  ({t1:.3} s)",
                steps / t1 / 1e6
            );
            println!(
                "    2 threads              {:>6.2} M  ({t2:.3} s)",
                steps / t2 / 1e6
            );
            json += &format!(
                "\"tangent {name}, 1 thread\":{},\"tangent {name}, 2 threads\":{},",
                steps / t1,
                steps / t2
            );
        }
        if !no_lammps {
            for (best, (name, _, mpi)) in theirs.iter().zip(LMP) {
                match best {
                    Some(l) => {
                        let vs = OURS
                            .iter()
                            .zip(ours)
                            .map(|((short, _, _), t)| {
                                let t = if mpi.is_some() { t[1] } else { t[0] };
                                format!("{:.2}x ({short})", l / t)
                            })
                            .collect::<Vec<_>>()
                            .join(", ");
                        println!(
                            "  {name:<24} {:>6.2} M  ({l:.3} s); particles at {vs}",
                            steps / l / 1e6
                        );
                        json += &format!("\"{name}\":{},", steps / l);
                    }
                    None => println!("  {name:<24} not run (lmp or mpirun missing)"),
                }
            }
        }
        json.pop();
        json += "},";
    }
    if run_bh {
        barnes_hut(quick, no_python, &mut json);
    }
    json += "\"done\":true}\n";
    let _ = std::fs::create_dir_all("../target");
    let _ = std::fs::write("../target/scale-bench.json", json);
}
