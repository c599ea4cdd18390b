//! Particles against closed forms: projectile, drag and terminal velocity, a spring
//! pair's period, a vortex circle, bounces with restitution, resting contact, and
//! energy over 10^4 periods.

use ode::Method;
use particles::collide::Collider;
use particles::forces::{Drag, Gravity, Spring, Vortex};
use particles::{Contacts, Mass, ParticleSystem, Simulation};

const G: f64 = 9.81;

fn m(name: &str) -> Method {
    Method::by_name(name).unwrap()
}

#[test]
fn projectile_under_gravity_is_exact_for_second_order_methods() {
    for (name, h) in [
        ("velocity-verlet", 1e-2),
        ("rk4", 1e-2),
        ("yoshida4", 1e-2),
        ("dopri5", 1e-3),
    ] {
        let mut sys = ParticleSystem::new(vec![0.0, 2.0, 0.5, 3.0, 4.0, -1.0]);
        sys.add_force(Gravity { g: [0.0, -G, 0.0] });
        let mut sim = Simulation::new(sys, m(name), h).unwrap();
        for _ in 0..30 {
            sim.frame(1.0 / 30.0).unwrap();
        }
        let t = sim.t();
        let s = sim.system().state();
        let exact = [
            3.0 * t,
            2.0 + 4.0 * t - 0.5 * G * t * t,
            0.5 - t,
            3.0,
            4.0 - G * t,
            -1.0,
        ];
        crate::assert_close(&s[..6], &exact, 1e-9, name);
    }
}

#[test]
fn linear_drag_decays_to_the_terminal_velocity() {
    // m v' = −k v + m g: v(t) = v_T + (v0 − v_T) e^{−kt/m}, v_T = m g / k.
    let (mass, k) = (2.0, 0.5);
    let mut sys =
        ParticleSystem::new(vec![0.0, 0.0, 0.0, 4.0, 10.0, 0.0]).with_mass(Mass::Uniform(mass));
    sys.add_force(Gravity { g: [0.0, -G, 0.0] });
    sys.add_force(Drag { k });
    let mut sim = Simulation::new(sys, m("dopri5"), 1e-3)
        .unwrap()
        .with_tolerances(1e-11, 1e-12);
    let vt = -mass * G / k;
    for frame in 1..=100 {
        sim.frame(0.2).unwrap();
        let t = 0.2 * frame as f64;
        let s = sim.system().state();
        let decay = (-k * t / mass).exp();
        assert!((s[3] - 4.0 * decay).abs() < 1e-8, "vx at t = {t}");
        assert!(
            (s[4] - (vt + (10.0 - vt) * decay)).abs() < 1e-8,
            "vy at t = {t}"
        );
    }
    // 200 s later (50 time constants) the speed is terminal.
    sim.frame(200.0).unwrap();
    assert!((sim.system().state()[4] - vt).abs() < 1e-8);
}

#[test]
fn spring_pair_oscillates_with_the_reduced_mass_period() {
    // Two unit masses, k = 8, rest 1: the stretch oscillates at ω = sqrt(2k/m) = 4.
    let (k, rest, s0) = (8.0, 1.0, 0.3);
    let mut sys = ParticleSystem::new(crate::pair_on_x(rest + s0));
    sys.add_force(Spring::new(0, 1, k, rest, 0.0).unwrap());
    let omega = (2.0 * k / 1.0f64).sqrt();
    let period = std::f64::consts::TAU / omega;
    let mut sim = crate::tight(sys, "dop853");
    let stretch = |s: &[f64]| s[6] - s[0] - rest;
    for q in 1..=8 {
        sim.frame(period / 4.0).unwrap();
        let t = q as f64 * period / 4.0;
        let want = s0 * (omega * t).cos();
        assert!(
            (stretch(sim.system().state()) - want).abs() < 1e-9,
            "quarter period {q}"
        );
    }
    // The centre of mass stays put.
    let s = sim.system().state();
    assert!(((s[0] + s[6]) / 2.0 - (rest + s0) / 2.0).abs() < 1e-10);
}

#[test]
fn vortex_moves_a_particle_on_a_circle() {
    // a = ω (ẑ × v): from (R, 0, 0) with v = (0, ωR, 0) the particle circles the z axis.
    let (r, w) = (2.0, 1.5);
    let mut sys = ParticleSystem::new(vec![r, 0.0, 0.7, 0.0, w * r, 0.0]);
    sys.add_force(Vortex::new([0.0, 0.0, 1.0], w).unwrap());
    let mut sim = crate::tight(sys, "dop853");
    for frame in 1..=40 {
        sim.frame(0.25).unwrap();
        let t = 0.25 * frame as f64;
        let s = sim.system().state();
        assert!(
            (s[0] - r * (w * t).cos()).abs() < 1e-8 && (s[1] - r * (w * t).sin()).abs() < 1e-8,
            "t = {t}"
        );
        assert!((s[2] - 0.7).abs() < 1e-12);
    }
}

#[test]
fn bounces_lose_eps_squared_of_apex_height_with_exact_contacts() {
    let eps = 0.9;
    let mut sys = ParticleSystem::new(vec![0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    sys.add_force(Gravity { g: [0.0, -G, 0.0] });
    let mut sim = Simulation::new(sys, m("velocity-verlet"), 1e-3)
        .unwrap()
        .contacts(Contacts::Exact);
    let mut plane = Collider::plane([0.0; 3], [0.0, 1.0, 0.0], eps, 0.0).unwrap();
    plane.rest_speed = 0.0;
    sim.add_collider(plane);
    // The apex height y + vy²/(2g) is constant between bounces: record it per bounce.
    let mut apex: Vec<f64> = vec![1.0];
    let mut last_hits = 0;
    while apex.len() < 6 {
        sim.frame(1.0 / 240.0).unwrap();
        if sim.hits() > last_hits {
            last_hits = sim.hits();
            sim.frame(1e-3).unwrap(); // clear of the contact
            let s = sim.system().state();
            apex.push(s[1] + s[4] * s[4] / (2.0 * G));
        }
    }
    for k in 1..apex.len() {
        let ratio = apex[k] / apex[k - 1];
        assert!(
            (ratio / (eps * eps) - 1.0).abs() < 1e-6,
            "bounce {k}: ratio {ratio}"
        );
    }
}

#[test]
fn resting_contact_neither_jitters_nor_sinks() {
    let mut sys = ParticleSystem::new(vec![0.3, 0.0, 0.0, 0.0, 0.0, 0.0]);
    sys.add_force(Gravity { g: [0.0, -G, 0.0] });
    let mut sim = Simulation::new(sys, m("symplectic-euler"), 1.0 / 120.0).unwrap();
    sim.add_collider(Collider::plane([0.0; 3], [0.0, 1.0, 0.0], 0.5, 0.0).unwrap());
    for _ in 0..1200 {
        sim.frame(1.0 / 120.0).unwrap();
        let s = sim.system().state();
        assert!(
            s[1].abs() < 1e-9 && s[4].abs() < 1e-9,
            "t = {}: y = {}, vy = {}",
            sim.t(),
            s[1],
            s[4]
        );
        assert_eq!(s[0], 0.3);
    }
}

/// Relative energy error of a spring pair: the largest over each period (sampled at
/// every step, so that every phase of the bounded oscillation is seen).
fn energy_errors(method: &str, periods: usize, steps_per_period: usize) -> Vec<f64> {
    let mut sys = ParticleSystem::new(vec![
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.3, 0.0, 0.0, 0.0, 0.0, 0.0,
    ]);
    sys.add_force(Spring::new(0, 1, 8.0, 1.0, 0.0).unwrap());
    let period = std::f64::consts::TAU / 4.0;
    let h = period / steps_per_period as f64;
    let mut sim = Simulation::new(sys, m(method), h).unwrap();
    let e = |s: &ParticleSystem| s.kinetic() + s.potential();
    let e0 = e(sim.system());
    (0..periods)
        .map(|_| {
            let mut worst = 0.0f64;
            for _ in 0..steps_per_period {
                sim.frame(h).unwrap();
                worst = worst.max(((e(sim.system()) - e0) / e0).abs());
            }
            worst
        })
        .collect()
}

#[test]
fn symplectic_energy_stays_bounded_over_ten_thousand_periods_euler_grows() {
    for (name, bound) in [("velocity-verlet", 1e-2), ("yoshida4", 1e-4)] {
        let errs = energy_errors(name, 10_000, 40);
        let first = errs[..1000].iter().cloned().fold(0.0, f64::max);
        let last = errs[9000..].iter().cloned().fold(0.0, f64::max);
        assert!(last < bound, "{name}: |ΔE/E| = {last:e}");
        // No trend: the last thousand periods are no worse than the first (within 10%).
        assert!(
            last <= 1.1 * first,
            "{name}: first {first:e}, last {last:e}"
        );
    }
    let errs = energy_errors("euler", 200, 40);
    assert!(
        errs[199] > 10.0 * errs[19] && errs[19] > errs[0],
        "explicit Euler: {:e} {:e} {:e}",
        errs[0],
        errs[19],
        errs[199]
    );
}

#[test]
fn a_scene_carries_only_what_it_declares() {
    use particles::emit::Emitter;
    use particles::Passes;
    let plain = || {
        let mut sys = ParticleSystem::new(vec![0.0; 48]);
        sys.add_force(Gravity { g: [0.0, -G, 0.0] });
        Simulation::new(sys, m("velocity-verlet"), 0.01).unwrap()
    };
    // 8 particles: 48 numbers (6 a particle), uniform mass, no other column; after 10
    // frames no emission, ageing, death or collision pass has run.
    let mut sim = plain();
    for _ in 0..10 {
        sim.frame(0.1).unwrap();
    }
    assert_eq!(sim.system().state().len(), particles::state_len(8));
    assert_eq!(sim.system().mass(), &Mass::Uniform(1.0));
    assert!(sim.system().columns().is_empty());
    assert_eq!(sim.passes(), Passes::default());
    // A collider adds its pass and no column.
    let mut sim = plain();
    sim.add_collider(Collider::plane([0.0, -100.0, 0.0], [0.0, 1.0, 0.0], 0.5, 0.0).unwrap());
    for _ in 0..10 {
        sim.frame(0.1).unwrap();
    }
    assert!(sim.system().columns().is_empty());
    assert_eq!(
        sim.passes(),
        Passes {
            collision: 10,
            ..Passes::default()
        }
    );
    // An emitter adds id, age and lifetime columns and the emission, ageing, death passes.
    let mut sim = plain();
    sim.add_emitter(Emitter::point([0.0; 3], 10.0, 1.0, [0.0, 1.0, 0.0], 5.0))
        .unwrap();
    for _ in 0..10 {
        sim.frame(0.1).unwrap();
    }
    assert_eq!(sim.system().columns(), vec!["id", "age", "lifetime"]);
    assert_eq!(
        sim.passes(),
        Passes {
            emission: 10,
            ageing: 10,
            death: 10,
            collision: 0
        }
    );
    // Per-particle masses add exactly the mass column.
    let sys = ParticleSystem::new(vec![0.0; 12]).with_mass(Mass::PerParticle(vec![1.0, 2.0]));
    assert_eq!(sys.columns(), vec!["mass"]);
}

#[test]
fn a_non_finite_state_ends_the_frame_with_a_typed_error() {
    // A stiff spring far beyond explicit Euler's stability limit (h·ω ≈ 70): the
    // oscillation grows by ~5000 a step until it overflows.
    let mut sys = ParticleSystem::new(vec![
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.1, 0.0, 0.0, 0.0, 0.0, 0.0,
    ]);
    sys.add_force(Spring::new(0, 1, 1e6, 1.0, 0.0).unwrap());
    let mut sim = Simulation::new(sys, m("euler"), 0.05).unwrap();
    let mut failed = None;
    for _ in 0..400 {
        if let Err(e) = sim.frame(0.05) {
            failed = Some(e);
            break;
        }
    }
    let e = failed.expect("the state overflows");
    assert!(
        matches!(
            e,
            particles::ParticleError::Solve(
                ode::SolveError::NonFiniteState { .. }
                    | ode::SolveError::NonFiniteDerivative { .. }
            )
        ),
        "{e:?}"
    );
    // The state is the last good frame's.
    assert!(sim.system().state().iter().all(|v| v.is_finite()));
}

#[test]
fn emitter_count_matches_rate_and_the_seed_fixes_every_byte() {
    use particles::emit::{Emitter, Spread};
    let run = |seed: u64| {
        let sys = ParticleSystem::new(Vec::new());
        let mut sim = Simulation::new(sys, m("symplectic-euler"), 1.0 / 30.0)
            .unwrap()
            .seed(seed);
        let mut e = Emitter::point([0.0; 3], 200.0, 5.0, [0.0, 1.0, 0.0], 1e9);
        e.rate = Spread {
            mean: 200.0,
            variance: 20.0,
        };
        e.speed = Spread {
            mean: 5.0,
            variance: 1.0,
        };
        e.spread_degrees = 15.0;
        sim.add_emitter(e).unwrap();
        for _ in 0..3000 {
            sim.frame(1.0 / 30.0).unwrap();
        }
        sim
    };
    let a = run(7);
    // 100 s at 200 ± 20 per second, drawn per frame: σ = sqrt(3000)·(20/30)/sqrt(3) ≈ 21.
    let n = a.system().len() as f64;
    let sigma = (3000f64).sqrt() * (20.0 / 30.0) / 3f64.sqrt();
    assert!((n - 20_000.0).abs() < 4.0 * sigma + 1.0, "{n} particles");
    assert_eq!(a.system().columns(), vec!["id", "age", "lifetime"]);
    let b = run(7);
    assert_eq!(
        a.system().state(),
        b.system().state(),
        "same seed, same particles"
    );
    assert_ne!(run(8).system().state(), a.system().state());
}

#[test]
fn particles_die_by_age_and_by_leaving_the_bounds_with_stable_ids() {
    use particles::emit::Emitter;
    // Five seconds of 10 births a second upwards at `speed`, inside y ≤ 2.5.
    let run = |speed: f64, lifetime: f64| {
        let sys = ParticleSystem::new(Vec::new());
        let mut sim = Simulation::new(sys, m("symplectic-euler"), 0.1)
            .unwrap()
            .bounds([-1.0; 3], [1.0, 2.5, 1.0])
            .unwrap();
        let up = Emitter::point([0.0; 3], 10.0, speed, [0.0, 1.0, 0.0], lifetime);
        sim.add_emitter(up).unwrap();
        for _ in 0..50 {
            sim.frame(0.1).unwrap();
        }
        sim
    };
    // At 1 m/s, lifetime 2.05 s (off the 0.1 s frame grid, so rounding of the summed
    // ages cannot decide): the bounds are not reached.
    let sim = run(1.0, 2.05);
    let s = sim.system();
    assert_eq!(s.len(), 20, "2 s of births alive");
    let ids: Vec<u64> = (0..s.len()).map(|i| s.id(i)).collect();
    assert_eq!(ids, (30..50).collect::<Vec<u64>>());
    assert!(s.ages().unwrap().iter().all(|&a| a < 2.05));
    // Faster particles reach y = 2.5 first and die there: 3 m/s, lifetime 10 s.
    let sim = run(3.0, 10.0);
    let s = sim.system();
    assert!(s.state().chunks(6).all(|p| p[1] <= 2.5));
    assert!(
        s.len() >= 8 && s.len() <= 9,
        "{} alive (2.5 m at 3 m/s is 0.83 s)",
        s.len()
    );
}

#[test]
fn emitters_stop_at_the_particle_cap_with_a_typed_error() {
    use particles::emit::Emitter;
    use particles::DEFAULT_MAX_PARTICLES;
    let cap_error = |r: Result<(), particles::ParticleError>| match r {
        Err(particles::ParticleError::Solve(ode::SolveError::InvalidOption {
            name,
            value,
            ..
        })) => {
            assert_eq!(name, "max_particles");
            value
        }
        other => panic!("expected the particle cap, got {other:?}"),
    };
    // 10 per second with a cap of 25: frames of 0.1 s give one each, so frame 26 is
    // refused, with the count it would have reached, and the 25 born stay as they were.
    let mut sim = Simulation::new(ParticleSystem::new(Vec::new()), m("symplectic-euler"), 0.1)
        .unwrap()
        .with_max_particles(25);
    sim.add_emitter(Emitter::point([0.0; 3], 10.0, 1.0, [0.0, 1.0, 0.0], 100.0))
        .unwrap();
    for _ in 0..25 {
        sim.frame(0.1).unwrap();
    }
    let before = sim.system().state().to_vec();
    assert_eq!(before.len(), 6 * 25);
    assert_eq!(cap_error(sim.frame(0.1)), 26.0);
    assert_eq!(sim.system().state(), &before[..]);
    // An absurd rate is refused before anything is allocated (it used to loop pushing
    // births until the memory ran out), under the default cap; an infinite one is
    // refused by the emitter's own check.
    let mut sim =
        Simulation::new(ParticleSystem::new(Vec::new()), m("symplectic-euler"), 0.1).unwrap();
    sim.add_emitter(Emitter::point([0.0; 3], 1e12, 1.0, [0.0, 1.0, 0.0], 1.0))
        .unwrap();
    let n = cap_error(sim.frame(0.1));
    assert!(n > DEFAULT_MAX_PARTICLES as f64, "{n}");
    assert_eq!(sim.system().len(), 0);
    let infinite = Emitter::point([0.0; 3], f64::INFINITY, 1.0, [0.0, 1.0, 0.0], 1.0);
    assert_eq!(
        sim.add_emitter(infinite),
        Err(particles::ParticleError::invalid(
            "emitter rate",
            "must be >= 0"
        ))
    );
}

#[test]
fn colour_ramps_over_each_particles_life() {
    use particles::emit::Emitter;
    let mut sim =
        Simulation::new(ParticleSystem::new(Vec::new()), m("symplectic-euler"), 0.1).unwrap();
    let mut e = Emitter::point([0.0; 3], 10.0, 0.0, [0.0, 1.0, 0.0], 1.0);
    e.colour = Some(([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]));
    sim.add_emitter(e).unwrap();
    assert_eq!(
        sim.system().columns(),
        vec!["id", "age", "lifetime", "r", "g", "b"]
    );
    for _ in 0..5 {
        sim.frame(0.1).unwrap();
    }
    let s = sim.system();
    // 10 per second over 5 frames of 0.1 s: one birth a frame, none dead yet (life 1 s),
    // so the ramp is seen at five different ages.
    assert_eq!(s.len(), 5);
    let ages = s.ages().unwrap();
    assert!(
        ages.iter().all(|&a| a > 0.0 && a <= 0.5 + 1e-12),
        "{ages:?}"
    );
    for i in 0..s.len() {
        let f = s.ages().unwrap()[i] / 1.0;
        let c = s.colour(i).unwrap();
        assert!(
            (c[0] - (1.0 - f)).abs() < 1e-12 && (c[2] - f).abs() < 1e-12 && c[1] == 0.0,
            "{c:?} at age {f}"
        );
    }
}

#[test]
fn on_hit_kill_removes_the_particles_that_touch() {
    use particles::collide::OnHit;
    // Two particles: one falls onto a killing floor, one hovers above it at rest (no
    // gravity on it would be simpler, but both feel gravity: the second starts higher).
    let mut sys = ParticleSystem::new(vec![
        0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 1.0, 50.0, 0.0, 0.0, 0.0, 0.0,
    ]);
    sys.add_force(Gravity { g: [0.0, -G, 0.0] });
    let mut sim = Simulation::new(sys, m("velocity-verlet"), 0.01).unwrap();
    let mut floor = Collider::plane([0.0; 3], [0.0, 1.0, 0.0], 0.5, 0.0).unwrap();
    floor.on_hit = OnHit::Kill;
    sim.add_collider(floor);
    for _ in 0..10 {
        sim.frame(0.05).unwrap();
    }
    let s = sim.system();
    assert_eq!(s.len(), 1);
    assert_eq!(s.id(0), 1, "the survivor keeps its id");
    assert_eq!(sim.hits(), 1);
}

/// A force with no closed form (it adds nothing): its presence sends the derivative
/// through the force accumulators instead of the one-pass closed-form loop.
struct Opaque;
impl particles::forces::Force for Opaque {
    fn name(&self) -> &'static str {
        "opaque"
    }
    fn add(&mut self, _t: f64, _first: usize, _x: &[f64], _m: &Mass, _f: &mut [f64]) {}
}

#[test]
fn one_pass_closed_forms_and_force_accumulators_agree_bit_for_bit() {
    use particles::forces::{Attractor, QuadraticDrag, Wind};
    // 1000 particles: the span engine's tiles of 128, one short; an opaque force sends
    // the other run through accumulators and whole-state steps, contacts included.
    // Masses per particle, one uniform mass, and the default unit mass (which the
    // closed-form loop treats as a constant).
    let run = |opaque: bool, method: &str, mass: &Mass| {
        let state: Vec<f64> = (0..6000)
            .map(|i| ((i * 37) % 23) as f64 / 7.0 - 1.5)
            .collect();
        let mut sys = ParticleSystem::new(state).with_mass(mass.clone());
        sys.add_force(Gravity {
            g: [0.0, -9.81, 0.0],
        });
        sys.add_force(Drag { k: 0.2 });
        sys.add_force(QuadraticDrag { k: 0.05 });
        sys.add_force(Wind {
            velocity: [1.0, 0.0, 0.5],
            k: 0.3,
        });
        sys.add_force(Attractor {
            center: [0.0, 2.0, 0.0],
            strength: 3.0,
            softening: 0.1,
        });
        sys.add_force(Vortex::new([0.0, 1.0, 0.0], 0.7).unwrap());
        if opaque {
            sys.add_force(Opaque);
        }
        let mut sim = Simulation::new(sys, m(method), 1.0 / 240.0).unwrap();
        sim.add_collider(Collider::plane([0.0; 3], [0.0, 1.0, 0.0], 0.5, 0.2).unwrap());
        // A wall that removes what reaches it, and a second ground without friction.
        let mut wall = Collider::plane([1.4, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5, 0.0).unwrap();
        wall.on_hit = particles::collide::OnHit::Kill;
        sim.add_collider(wall);
        sim.add_collider(Collider::plane([0.0, -0.5, 0.0], [0.0, 1.0, 0.0], 0.8, 0.0).unwrap());
        for _ in 0..20 {
            sim.frame(1.0 / 60.0).unwrap();
        }
        let s = sim.system();
        let ids: Vec<u64> = (0..s.len()).map(|i| s.id(i)).collect();
        (s.state().to_vec(), ids, sim.hits())
    };
    let masses = [
        Mass::PerParticle((0..1000).map(|i| 1.0 + (i % 5) as f64).collect()),
        Mass::Uniform(2.5),
        Mass::Uniform(1.0),
    ];
    for (method, mass) in ["symplectic-euler", "velocity-verlet", "rk4"]
        .into_iter()
        .flat_map(|m| masses.iter().map(move |k| (m, k)))
    {
        let ((a, ia, ha), (b, ib, hb)) = (run(false, method, mass), run(true, method, mass));
        assert!(a.iter().all(|v| v.is_finite()));
        assert!(
            ia.len() < 1000 && ia.len() > 500,
            "{method}: {} left",
            ia.len()
        );
        assert_eq!(ia, ib, "{method}: the same particles are killed");
        assert_eq!(ha, hb, "{method}: hits");
        let same = a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same, "{method}: the two derivative paths differ");
    }
}
