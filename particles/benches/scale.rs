//! [scale] benches: the LAMMPS `in.lj` run (32,000 atoms, fcc at density 0.8442,
//! T = 1.44, cutoff 2.5σ, skin 0.3σ, dt = 0.005τ, 100 velocity-Verlet steps) through
//! `particles` on 1 and 2 threads, and Debian's `lmp` on the same input in the same
//! session (1 rank, 1 rank with `-sf opt`, 2 MPI ranks), as atom-steps per second; and
//! Barnes–Hut (θ = 0.5) force evaluations at N = 10^4, 10^5, 10^6 on 1 and 2 threads,
//! as particles per second per core, with the fitted growth exponent. JSON in
//! `target/scale-bench.json`.
//!
//! `cargo bench -p particles --bench scale [-- --no-lammps] [--quick] [--only lj|bh]`

use particles::forces::{Force, NBody};
use particles::pair::LennardJones;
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

/// Seconds for 100 steps of the in.lj fluid, best of `reps`.
fn tangent_lj(threads: usize, reps: usize) -> f64 {
    pool(threads).install(|| {
        (0..reps)
            .map(|_| {
                let (state, l) = particles::init::lj_fluid(20, 0.8442, 1.44, 87287);
                let mut sys = ParticleSystem::new(state);
                sys.add_force(LennardJones::new(1.0, 1.0, 2.5, 0.3, Some([l; 3])).expect("valid"));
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

/// LAMMPS's own "Loop time" for the run, if `lmp` is installed.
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

fn bh_time(n: usize, threads: usize, reps: usize) -> f64 {
    let mut rng = particles::emit::Rng::new(42);
    let x: Vec<f64> = particles::init::plummer(n, 1.0, 1.0, 1.0, &mut rng)
        .into_iter()
        .flat_map(|(p, v)| [p[0], p[1], p[2], v[0], v[1], v[2]])
        .collect();
    let mass = Mass::Uniform(1.0 / n as f64);
    let mut f = vec![0.0; 3 * n];
    let mut bh = NBody::barnes_hut(1.0, 1e-3, 0.5).unwrap();
    pool(threads).install(|| {
        (0..reps)
            .map(|_| {
                let t = Instant::now();
                bh.add(0.0, 0, &x, &mass, &mut f);
                t.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    })
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let no_lammps = args.iter().any(|a| a == "--no-lammps");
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
        println!("LAMMPS in.lj: 32,000 atoms, 100 steps (atom-steps per second)");
        let t1 = tangent_lj(1, 3);
        let t2 = tangent_lj(2, 3);
        println!(
            "  particles, 1 thread      {:>6.2} M  ({t1:.3} s)",
            steps / t1 / 1e6
        );
        println!(
            "  particles, 2 threads     {:>6.2} M  ({t2:.3} s)",
            steps / t2 / 1e6
        );
        json += &format!(
            "\"lj\":{{\"tangent_1\":{},\"tangent_2\":{}",
            steps / t1,
            steps / t2
        );
        if !no_lammps {
            for (name, a, mpi, ours) in [
                ("lmp, 1 rank", &[][..], None, t1),
                ("lmp -sf opt, 1 rank", &["-sf", "opt"][..], None, t1),
                ("lmp, 2 MPI ranks", &[][..], Some(2), t2),
                ("lmp -sf opt, 2 ranks", &["-sf", "opt"][..], Some(2), t2),
            ] {
                match lammps(a, mpi) {
                    Some(l) => {
                        println!(
                            "  {name:<24} {:>6.2} M  ({l:.3} s); particles is {:.2}x its speed",
                            steps / l / 1e6,
                            l / ours
                        );
                        json += &format!(",\"{name}\":{}", steps / l);
                    }
                    None => println!("  {name:<24} not run (lmp or mpirun missing)"),
                }
            }
        }
        json += "},";
    }
    if run_bh {
        json += "\"barnes_hut\":[";
        println!("Barnes-Hut, theta = 0.5, Plummer sphere (one force evaluation incl. tree build)");
        let sizes: &[usize] = if quick {
            &[10_000, 100_000]
        } else {
            &[10_000, 100_000, 1_000_000]
        };
        let mut pts = Vec::new();
        for (k, &n) in sizes.iter().enumerate() {
            let reps = if n >= 1_000_000 { 2 } else { 5 };
            let a = bh_time(n, 1, reps);
            let b = bh_time(n, 2, reps);
            println!(
            "  N = {n:>8}: 1 thread {a:>7.3} s = {:>8.0} particles/s/core; 2 threads {b:>7.3} s = {:>8.0} particles/s/core; speed-up {:.2}x",
            n as f64 / a,
            n as f64 / b / 2.0,
            a / b
        );
            pts.push((n as f64, a));
            json += &format!(
                "{}{{\"n\":{n},\"t1\":{a},\"t2\":{b}}}",
                if k > 0 { "," } else { "" }
            );
        }
        let (lx, ly): (Vec<f64>, Vec<f64>) = pts.iter().map(|(n, t)| (n.ln(), t.ln())).unzip();
        let m = lx.len() as f64;
        let (sx, sy) = (lx.iter().sum::<f64>() / m, ly.iter().sum::<f64>() / m);
        let slope = lx
            .iter()
            .zip(&ly)
            .map(|(x, y)| (x - sx) * (y - sy))
            .sum::<f64>()
            / lx.iter().map(|x| (x - sx).powi(2)).sum::<f64>();
        println!("  time grows as N^{slope:.3} (N log N over this range would fit about N^1.1)");
        json += &format!("],\"bh_exponent\":{slope},");
    }
    json += "\"done\":true}\n";
    let _ = std::fs::create_dir_all("../target");
    let _ = std::fs::write("../target/scale-bench.json", json);
}
