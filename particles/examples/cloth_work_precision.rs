//! Error against run time on a stiff cloth: backward Euler (linearised and converged)
//! against explicit and adaptive methods, the table in docs/benchmarks.md.
//!
//! A 10 × 10 cloth, 0.9 m a side and 1 kg (k/m = 2·10⁵ s⁻², fastest mode near
//! ω = 1.3·10³ s⁻¹), held at the two ends of its first row, swinging down for 1 s.
//! Error: the largest position error at t = 1 s against dopri5 at rtol 1e-11.
//!
//! `cargo run --release -p tangent-particles --example cloth_work_precision`

use particles::cloth::{Cloth, Pin};
use particles::forces::Gravity;
use particles::{ParticleSystem, Simulation};
use std::time::Instant;

const FPS: f64 = 30.0;
const FRAMES: usize = 30;

fn cloth() -> ParticleSystem {
    let mut c = Cloth::new(10, 10, 0.1, 2000.0).expect("valid cloth");
    c.damping = 1.0;
    c.pin = Pin::EdgeCorners;
    let mut sys = c.system().expect("valid cloth");
    sys.add_force(Gravity {
        g: [0.0, -9.81, 0.0],
    });
    sys
}

/// How a run steps.
#[derive(Clone, Copy)]
enum Steps {
    /// Fixed, this many a frame.
    Fixed(usize, ode::Newton),
    /// Adaptive at this rtol (atol = rtol·1e-3).
    Adaptive(f64),
}

/// The state at 1 s and the wall time, or why it failed.
fn run(method: &str, steps: Steps) -> Result<(Vec<f64>, f64), String> {
    let m = ode::Method::by_name(method).map_err(|e| e.to_string())?;
    let dt = 1.0 / FPS;
    let mut sim = match steps {
        Steps::Fixed(k, newton) => {
            let sim = Simulation::new(cloth(), m, dt / k as f64).map_err(|e| e.to_string())?;
            let sim = if m.is_adaptive() {
                sim.with_fixed_steps()
            } else {
                sim
            };
            sim.with_newton(newton)
        }
        Steps::Adaptive(rtol) => Simulation::new(cloth(), m, 1e-4)
            .map_err(|e| e.to_string())?
            .with_tolerances(rtol, rtol * 1e-3),
    };
    let start = Instant::now();
    for _ in 0..FRAMES {
        sim.frame(dt).map_err(|e| e.to_string())?;
    }
    Ok((sim.system().state().to_vec(), start.elapsed().as_secs_f64()))
}

fn main() {
    let (reference, _) = run("dopri5", Steps::Adaptive(1e-11)).expect("reference run");
    let once = ode::Newton::Once;
    let conv = ode::Newton::Converge;
    let mut runs: Vec<(&str, String, Steps)> = Vec::new();
    for k in [1, 2, 4, 8, 16, 64] {
        runs.push((
            "backward-euler",
            format!("{k}/frame, linearised"),
            Steps::Fixed(k, once),
        ));
    }
    for k in [1, 4, 16, 64] {
        runs.push((
            "backward-euler",
            format!("{k}/frame, Newton"),
            Steps::Fixed(k, conv),
        ));
    }
    for k in [16, 25, 50, 100, 400] {
        runs.push((
            "velocity-verlet",
            format!("{k}/frame"),
            Steps::Fixed(k, conv),
        ));
    }
    for k in [25, 50, 100] {
        runs.push(("rk4", format!("{k}/frame"), Steps::Fixed(k, conv)));
    }
    for rtol in [1e-3, 1e-5, 1e-7] {
        for m in ["dopri5", "radau5", "bdf"] {
            runs.push((m, format!("rtol {rtol:e}"), Steps::Adaptive(rtol)));
        }
    }
    println!("| method | steps | error at 1 s (m) | time (ms) |");
    println!("|---|---|---:|---:|");
    for (m, label, steps) in runs {
        // Best of three wall times.
        let mut best: Option<(f64, f64)> = None;
        let mut failure = None;
        for _ in 0..3 {
            match run(m, steps) {
                Ok((y, t)) => {
                    let err = y
                        .chunks_exact(6)
                        .zip(reference.chunks_exact(6))
                        .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max))
                        .fold(0.0, f64::max);
                    let err = if err.is_finite() { err } else { f64::INFINITY };
                    best = Some(best.map_or((err, t), |(e, b)| (e, b.min(t))));
                }
                Err(e) => {
                    failure = Some(e);
                    break;
                }
            }
        }
        match (best, failure) {
            (Some((e, t)), None) if e < 1.0 => {
                println!("| {m} | {label} | {e:.2e} | {:.1} |", 1e3 * t)
            }
            (Some(_), None) => println!("| {m} | {label} | unstable | |"),
            (_, Some(f)) => println!("| {m} | {label} | fails: {f} | |"),
            _ => unreachable!("a run either gives a state or fails"),
        }
    }
}
