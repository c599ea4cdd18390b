//! A fountain-like scene with 10^6 live particles (gravity, linear drag, a ground plane
//! with restitution, symplectic Euler, 4 substeps a frame, contacts after every step)
//! through `particles`' `Simulation`, against a hand-fused loop doing the same
//! arithmetic (the flight, and the contact test in the same pass) in one pass over the
//! state per step: the memory-bound limit, 96 bytes (read and write x and v) per
//! particle-step. Printed as particle-steps per second and their ratio; written to
//! `target/particles-bench.json`.
//!
//! `cargo bench -p particles --bench fountain [-- --n 1000000 --frames 30]`

use particles::collide::Collider;
use particles::forces::{Closed, Drag, Gravity};
use particles::{ParticleSystem, Simulation};
use std::time::Instant;

const G: [f64; 3] = [0.0, -9.81, 0.0];
const K: f64 = 0.1;
const EPS: f64 = 0.6;
const FPS: f64 = 30.0;
const SUB: usize = 4;

/// Deterministic initial state: particles in a column above the ground, moving out.
fn initial(n: usize) -> Vec<f64> {
    let mut s = Vec::with_capacity(6 * n);
    let mut r = particles::emit::Rng::new(7);
    for _ in 0..n {
        let u = [r.uniform(), r.uniform(), r.uniform()];
        s.extend_from_slice(&[
            u[0] - 0.5,
            3.0 * u[1],
            u[2] - 0.5,
            4.0 * (u[0] - 0.5),
            8.0 * u[1],
            4.0 * (u[2] - 0.5),
        ]);
    }
    s
}

fn simulation(n: usize) -> Simulation {
    let mut sys = ParticleSystem::new(initial(n));
    sys.add_force(Gravity { g: G });
    sys.add_force(Drag { k: K });
    let method = ode::Method::by_name("symplectic-euler").expect("registered");
    let mut sim = Simulation::new(sys, method, 1.0 / (FPS * SUB as f64)).expect("valid step");
    sim.add_collider(Collider::plane([0.0; 3], [0.0, 1.0, 0.0], EPS, 0.0).unwrap());
    sim
}

/// The hand-fused loop: per step one pass doing v ← v + h(g − k v/m), x ← x + h v, and
/// in the same pass the test `Simulation` makes after every step of whether the
/// particle's path may have met the ground (its height along the step's cubic Hermite
/// path is at least the lower end's less a quarter of the end slopes' departure from
/// the chord); a particle that may have is handed to the same contact code
/// (`particles::contact::resolve_step`), so both do the same arithmetic.
fn fused(state: &mut [f64], frames: usize) {
    let h = 1.0 / (FPS * SUB as f64);
    let ground = [Collider::plane([0.0; 3], [0.0, 1.0, 0.0], EPS, 0.0).unwrap()];
    let drag = [Closed::Drag(K)];
    let mut before = [0.0; 6];
    for _ in 0..frames {
        for _ in 0..SUB {
            for p in state.chunks_exact_mut(6) {
                let (y0, vy0) = (p[1], p[4]);
                before.copy_from_slice(p);
                for k in 0..3 {
                    let v = p[3 + k] + h * (G[k] - K * p[3 + k]);
                    p[3 + k] = v;
                    p[k] += h * v;
                }
                let (chord, d0, d1) = (p[1] - y0, h * vy0, h * p[4]);
                let bend = 0.25 * (d0 - chord).abs().max((d1 - chord).abs());
                if y0.min(p[1]) <= bend {
                    contact(&ground, &drag, h, &before, p);
                }
            }
        }
    }
}

#[cold]
#[inline(never)]
fn contact(ground: &[Collider], drag: &[Closed], h: f64, before: &[f64], p: &mut [f64]) {
    particles::contact::resolve_step(ground, drag, 1.0, h, before, p);
}

fn arg(name: &str, default: usize) -> usize {
    let a: Vec<String> = std::env::args().collect();
    a.iter()
        .position(|x| x == name)
        .and_then(|i| a.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let n = arg("--n", 1_000_000);
    let frames = arg("--frames", 30);
    let reps = arg("--reps", 3);
    let steps = (n * SUB * frames) as f64;
    let mut best_sim = f64::INFINITY;
    let mut best_fused = f64::INFINITY;
    let (mut diff, mut hits) = (0.0, 0.0);
    let mut first_frame = f64::INFINITY;
    for _ in 0..reps {
        // Steady state, after one warm-up frame on each side: the simulation's first
        // frame makes its integrator (buffers of the state's size, whose pages the
        // system maps on first touch), which is timed on its own.
        let mut sim = simulation(n);
        let t = Instant::now();
        sim.frame(1.0 / FPS).expect("finite");
        first_frame = first_frame.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        for _ in 0..frames {
            sim.frame(1.0 / FPS).expect("finite");
        }
        best_sim = best_sim.min(t.elapsed().as_secs_f64());
        let ys = sim.system().state().to_vec();
        hits = sim.hits() as f64 / (frames + 1) as f64;
        let mut st = initial(n);
        fused(&mut st, 1);
        let t = Instant::now();
        fused(&mut st, frames);
        best_fused = best_fused.min(t.elapsed().as_secs_f64());
        diff = ys
            .iter()
            .zip(&st)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
    }
    let (rs, rf) = (steps / best_sim, steps / best_fused);
    println!("fountain-like scene, N = {n}, {frames} frames x {SUB} substeps after one warm-up frame, best of {reps}");
    println!(
        "  particles::Simulation  {:>8.2} M particle-steps/s  ({best_sim:.3} s)",
        rs / 1e6
    );
    println!("  hand-fused loop        {:>8.2} M particle-steps/s  ({best_fused:.3} s, {:.2} GB/s at 96 B/particle-step)", rf / 1e6, rf * 96.0 / 1e9);
    println!(
        "  ratio (time) Simulation / fused: {:.2}",
        best_sim / best_fused
    );
    println!(
        "  Simulation's first frame (integrator set-up included): {:.1} ms, a steady frame {:.1} ms",
        first_frame * 1e3,
        best_sim / frames as f64 * 1e3
    );
    // Both did the same arithmetic, so they reach the same state.
    println!(
        "  check: max |Simulation - fused| over the state = {diff:e}; {hits:.0} ground impacts a frame"
    );
    let json = format!(
        "{{\"n\":{n},\"frames\":{frames},\"substeps\":{SUB},\"simulation_steps_per_s\":{rs},\"fused_steps_per_s\":{rf},\"ratio\":{},\"first_frame_s\":{first_frame}}}\n",
        best_sim / best_fused
    );
    let _ = std::fs::create_dir_all("../target");
    let _ = std::fs::write("../target/particles-bench.json", json);
}
