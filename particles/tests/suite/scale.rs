//! [scale]: Barnes–Hut against direct summation, Lennard-Jones neighbour lists against
//! brute force, the LJ dimer, energy conservation of an LJ fluid, flocks, and bitwise
//! reproducibility across thread counts.

use particles::emit::Rng;
use particles::forces::{Drag, Force, NBody};
use particles::pair::{LennardJones, Rebuild};
use particles::{Mass, ParticleSystem, Simulation};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn plummer_state(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    particles::init::plummer(n, 1.0, 1.0, 1.0, &mut rng)
        .into_iter()
        .flat_map(|(p, v)| [p[0], p[1], p[2], v[0], v[1], v[2]])
        .collect()
}

#[test]
fn barnes_hut_force_error_against_direct_summation_falls_with_theta() {
    let n = 10_000;
    let x = plummer_state(n, 3);
    let mass = Mass::Uniform(1.0 / n as f64);
    let mut direct = vec![0.0; 3 * n];
    NBody::new(1.0, 1e-3)
        .unwrap()
        .add(0.0, 0, &x, &mass, &mut direct);
    let mut medians = Vec::new();
    for theta in [1.0, 0.7, 0.5, 0.3] {
        let mut f = vec![0.0; 3 * n];
        NBody::barnes_hut(1.0, 1e-3, theta)
            .unwrap()
            .add(0.0, 0, &x, &mass, &mut f);
        let rel: Vec<f64> = (0..n)
            .map(|i| {
                let e: f64 = (0..3)
                    .map(|k| (f[3 * i + k] - direct[3 * i + k]).powi(2))
                    .sum();
                let d: f64 = (0..3).map(|k| direct[3 * i + k].powi(2)).sum();
                (e / d).sqrt()
            })
            .collect();
        let m = median(rel);
        println!("theta = {theta}: median relative force error {m:.3e}");
        medians.push(m);
    }
    assert!(medians[2] < 1e-3, "theta = 0.5: {:.3e}", medians[2]);
    assert!(medians.windows(2).all(|w| w[1] < w[0]), "{medians:?}");
}

/// A jittered cubic lattice: random but never closer than 0.8 σ.
fn jittered(side: usize, spacing: f64, seed: u64) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    let mut x = Vec::new();
    for k in 0..side {
        for j in 0..side {
            for i in 0..side {
                for (c, idx) in [i, j, k].into_iter().enumerate() {
                    let _ = c;
                    x.push(spacing * (idx as f64 + 0.5) + 0.1 * (2.0 * rng.uniform() - 1.0));
                }
                x.extend_from_slice(&[0.0; 3]);
            }
        }
    }
    x
}

fn brute_lj(x: &[f64], rc: f64, period: Option<[f64; 3]>) -> Vec<f64> {
    let n = x.len() / 6;
    let mut f = vec![0.0; 3 * n];
    for i in 0..n {
        for j in 0..n {
            if i == j {
                continue;
            }
            let mut d = [0, 1, 2].map(|k| x[6 * i + k] - x[6 * j + k]);
            if let Some(l) = period {
                for k in 0..3 {
                    d[k] -= l[k] * (d[k] / l[k]).round();
                }
            }
            let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if r2 < rc * rc {
                let sr6 = (1.0 / r2).powi(3);
                let w = 24.0 * sr6 * (2.0 * sr6 - 1.0) / r2;
                for k in 0..3 {
                    f[3 * i + k] += w * d[k];
                }
            }
        }
    }
    f
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().map(|v| v.abs()).fold(0.0, f64::max);
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn lennard_jones_neighbour_lists_equal_brute_force_open_and_periodic() {
    // 9 × 1.1: seven cells of half the reach a side (the stencil rows, wrapping at
    // the faces); 5 × 1.2: four, so the stencil wraps onto itself (pair by pair images).
    // 3 × 1.1 in a box of 1e4: 27 particles that would have asked for 4.5e10 cells
    // (capacity overflow) get about 2 per particle, each far wider than the reach.
    for (side, spacing, period) in [
        (9, 1.1, None),
        (9, 1.1, Some([9.9; 3])),
        (5, 1.2, Some([6.0; 3])),
        (3, 1.1, Some([1e4; 3])),
    ] {
        let mut x = jittered(side, spacing, 11);
        let mut lj = LennardJones::new(1.0, 1.0, 2.5, 0.3, period).unwrap();
        let m = Mass::Uniform(1.0);
        for round in 0..3 {
            let mut f = vec![0.0; x.len() / 2];
            lj.add(0.0, 0, &x, &m, &mut f);
            let e = max_rel(&f, &brute_lj(&x, 2.5, period));
            assert!(e < 1e-12, "{period:?}, round {round}: {e:.3e}");
            // Move every particle by 0.1 (under half the skin): the list is kept; then
            // one particle by 0.2: it is rebuilt.
            let b = lj.builds();
            if round == 0 {
                x.iter_mut().step_by(6).for_each(|v| *v += 0.1);
            } else {
                x[0] += 0.2;
            }
            let mut f2 = vec![0.0; x.len() / 2];
            lj.add(0.0, 0, &x, &m, &mut f2);
            assert_eq!(
                lj.builds(),
                if round == 0 { b } else { b + 1 },
                "round {round}"
            );
            let e = max_rel(&f2, &brute_lj(&x, 2.5, period));
            assert!(e < 1e-12, "{period:?}, after moving: {e:.3e}");
        }
    }
    // A box too small for the minimum image is refused.
    assert!(LennardJones::new(1.0, 1.0, 2.5, 0.3, Some([5.0; 3])).is_err());
}

#[test]
fn the_unchecked_policy_rebuilds_every_n_evaluations_and_misses_what_came_in_between() {
    // Every(5): builds at evaluations 1, 6, 11 whatever the motion. Small moves (0.01
    // per evaluation, 0.04 between builds) keep every pair on the list: the forces
    // equal brute force throughout.
    let period = Some([9.9; 3]);
    let mut x = jittered(9, 1.1, 11);
    let mut lj = LennardJones::new(1.0, 1.0, 2.5, 0.3, period)
        .unwrap()
        .with_rebuild(Rebuild::Every(5))
        .unwrap();
    let m = Mass::Uniform(1.0);
    let mut f = vec![0.0; x.len() / 2];
    for k in 1..=12 {
        f.iter_mut().for_each(|v| *v = 0.0);
        lj.add(0.0, 0, &x, &m, &mut f);
        assert_eq!(lj.builds(), 1 + (k - 1) / 5, "evaluation {k}");
        let e = max_rel(&f, &brute_lj(&x, 2.5, period));
        assert!(e < 1e-12, "evaluation {k}: {e:.3e}");
        x.iter_mut().step_by(6).for_each(|v| *v += 0.01);
    }
    // Two particles 2.9 apart (beyond cutoff + skin, so not listed) brought to 2.0:
    // until the next build the list does not have them and their force is missing; the
    // checked policy rebuilds at once.
    let pair = |r: f64| vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, r, 0.0, 0.0, 0.0, 0.0, 0.0];
    for (rebuild, missed) in [(Rebuild::Every(3), true), (Rebuild::Checked, false)] {
        let mut lj = LennardJones::new(1.0, 1.0, 2.5, 0.3, None)
            .unwrap()
            .with_rebuild(rebuild)
            .unwrap();
        let mut f = vec![0.0; 6];
        lj.add(0.0, 0, &pair(2.9), &m, &mut f);
        assert_eq!(f, vec![0.0; 6]);
        lj.add(0.0, 0, &pair(2.0), &m, &mut f);
        let exact = brute_lj(&pair(2.0), 2.5, None);
        assert_eq!(f == vec![0.0; 6], missed, "{rebuild:?}: {f:?}");
        f.iter_mut().for_each(|v| *v = 0.0);
        lj.add(0.0, 0, &pair(2.0), &m, &mut f); // the third: still the first list
        f.iter_mut().for_each(|v| *v = 0.0);
        lj.add(0.0, 0, &pair(2.0), &m, &mut f); // the fourth: Every(3) has rebuilt
        assert!(max_rel(&f, &exact) < 1e-14, "{rebuild:?}: {f:?}");
    }
    assert!(LennardJones::new(1.0, 1.0, 2.5, 0.3, None)
        .unwrap()
        .with_rebuild(Rebuild::Every(0))
        .is_err());
}

#[test]
fn a_lennard_jones_dimer_settles_at_two_to_the_sixth_sigma() {
    let sigma = 1.3;
    let mut sys = ParticleSystem::new(crate::pair_on_x(1.2 * sigma));
    sys.add_force(LennardJones::new(2.0, sigma, 2.5, 0.3, None).unwrap());
    sys.add_force(Drag { k: 2.0 });
    let mut sim =
        Simulation::new(sys, ode::Method::by_name("velocity-verlet").unwrap(), 0.002).unwrap();
    for _ in 0..200 {
        sim.frame(0.1).unwrap();
    }
    let s = sim.system().state();
    let r = s[6] - s[0];
    assert!((r - 2f64.powf(1.0 / 6.0) * sigma).abs() < 1e-9, "r = {r}");
}

/// The LAMMPS `in.lj` fluid: fcc at reduced density 0.8442, T = 1.44, cutoff 2.5σ, skin
/// 0.3σ, dt = 0.005τ, periodic; the neighbour list rebuilt as `rebuild` says.
fn lj_fluid(cells: usize, seed: u64, rebuild: Rebuild) -> (ParticleSystem, f64) {
    let (state, l) = particles::init::lj_fluid(cells, 0.8442, 1.44, seed);
    let mut sys = ParticleSystem::new(state);
    let lj = LennardJones::new(1.0, 1.0, 2.5, 0.3, Some([l; 3])).unwrap();
    sys.add_force(lj.with_rebuild(rebuild).unwrap());
    (sys, l)
}

#[test]
fn lennard_jones_fluid_energy_drift_over_1000_steps_is_below_half_a_percent() {
    // 20³ cells = 32,000 atoms, as in LAMMPS's in.lj; with the default checked list
    // and with in.lj's own policy (every 20 steps unchecked: atoms cross half the skin
    // in about 7 steps here, so some pairs are missed for a while).
    for rebuild in [Rebuild::Checked, Rebuild::Every(20)] {
        let (sys, _) = lj_fluid(20, 87287, rebuild);
        assert_eq!(sys.len(), 32_000);
        let e0 = sys.kinetic() + sys.potential();
        let mut sim =
            Simulation::new(sys, ode::Method::by_name("velocity-verlet").unwrap(), 0.005).unwrap();
        let mut worst = 0.0f64;
        for _ in 0..10 {
            sim.frame(0.5).unwrap(); // 100 steps
            let s = sim.system();
            let e = s.kinetic() + s.potential();
            worst = worst.max(((e - e0) / e0).abs());
        }
        println!("{rebuild:?}: E0 = {e0:.6}, worst |dE/E| over 1000 steps = {worst:.3e}");
        assert!(worst < 5e-3, "{rebuild:?}: {worst:.3e}");
    }
}

#[test]
fn a_flock_aligns_its_velocities() {
    // 400 boids with headings scattered about one direction: alignment makes them
    // coherent (polarisation |mean unit heading| towards 1).
    let mut rng = Rng::new(5);
    let mut state = Vec::new();
    for _ in 0..400 {
        let p = [0, 1, 2].map(|_| 4.0 * rng.uniform());
        // Headings scattered about +x.
        let v = [0, 1, 2].map(|k| 2.0 * rng.uniform() - 1.0 + if k == 0 { 0.7 } else { 0.0 });
        state.extend_from_slice(&p);
        state.extend_from_slice(&v);
    }
    let order = |s: &[f64]| {
        let (mut m, mut tot) = ([0.0; 3], 0.0);
        for b in s.chunks(6) {
            let sp = (b[3] * b[3] + b[4] * b[4] + b[5] * b[5]).sqrt();
            for k in 0..3 {
                m[k] += b[3 + k] / sp;
            }
            tot += 1.0;
        }
        (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt() / tot
    };
    let before = order(&state);
    let run = |alignment: f64| {
        let mut sys = ParticleSystem::new(state.clone());
        let flock = particles::flock::Flock::new(1.5).unwrap();
        sys.add_force(flock.weights(0.05, alignment, 0.3).speed(1.0));
        let mut sim = Simulation::new(sys, ode::Method::by_name("rk4").unwrap(), 0.01).unwrap();
        for _ in 0..150 {
            sim.frame(0.1).unwrap();
        }
        order(sim.system().state())
    };
    let (with, without) = (run(2.0), run(0.0));
    println!("polarisation {before:.3} -> {with:.3} (alignment 2), {without:.3} (none)");
    assert!(
        before < 0.6 && with > 0.95 && without < 0.75,
        "{before} -> {with}, {without}"
    );
}

#[test]
fn forces_are_identical_to_the_bit_on_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sys =
                ParticleSystem::new(plummer_state(5000, 8)).with_mass(Mass::Uniform(2e-4));
            sys.add_force(NBody::barnes_hut(1.0, 1e-2, 0.5).unwrap());
            let mut sim =
                Simulation::new(sys, ode::Method::by_name("velocity-verlet").unwrap(), 1e-3)
                    .unwrap();
            for _ in 0..5 {
                sim.frame(0.01).unwrap();
            }
            let (lj, _) = lj_fluid(8, 1, Rebuild::Checked);
            let mut sim2 =
                Simulation::new(lj, ode::Method::by_name("velocity-verlet").unwrap(), 0.005)
                    .unwrap();
            sim2.frame(0.05).unwrap();
            let mut v = sim.system().state().to_vec();
            v.extend_from_slice(sim2.system().state());
            v
        })
    };
    let (a, b) = (run(1), run(2));
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn barnes_hut_handles_coincident_particles_and_tiny_systems() {
    // 300 particles at one point (one deepest leaf with more than a block of 128 of
    // them) and 5 elsewhere: every force finite and equal to direct summation with
    // softening.
    let mut x = Vec::new();
    for _ in 0..300 {
        x.extend_from_slice(&[0.5, 0.5, 0.5, 0.0, 0.0, 0.0]);
    }
    for i in 0..5 {
        x.extend_from_slice(&[i as f64, -1.0, 2.0, 0.0, 0.0, 0.0]);
    }
    let m = Mass::Uniform(1.0);
    let (mut a, mut b) = (vec![0.0; x.len() / 2], vec![0.0; x.len() / 2]);
    NBody::barnes_hut(1.0, 0.1, 0.5)
        .unwrap()
        .add(0.0, 0, &x, &m, &mut a);
    NBody::new(1.0, 0.1).unwrap().add(0.0, 0, &x, &m, &mut b);
    assert!(a.iter().all(|v| v.is_finite()));
    assert!(max_rel(&a, &b) < 1e-3, "{}", max_rel(&a, &b));
    let mut one = vec![0.0; 3];
    NBody::barnes_hut(1.0, 0.0, 0.5)
        .unwrap()
        .add(0.0, 0, &x[..6], &m, &mut one);
    assert_eq!(one, vec![0.0; 3]);
}
