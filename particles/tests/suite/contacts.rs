//! Contacts every step: bounces that converge with the step, resting contact at the
//! end of a bounce sequence (Zeno's) in both modes, and no tunnelling through thin
//! colliders at any speed.

use ode::Method;
use particles::collide::{Collider, OnHit, Shape};
use particles::forces::{Drag, Gravity};
use particles::{Contacts, ParticleSystem, Simulation};

const G: f64 = 9.81;

fn m(name: &str) -> Method {
    Method::by_name(name).unwrap()
}

fn floor(eps: f64, mu: f64) -> Collider {
    Collider::plane([0.0; 3], [0.0, 1.0, 0.0], eps, mu).unwrap()
}

/// A ball dropped from 1 m onto a plane (ε = 0.7) under gravity and linear drag `k`,
/// velocity Verlet, 200 frames a second of `substeps` steps: the apex heights of its
/// first `n` bounces, each read from the first frame after the bounce as y + v²/(2g)
/// (the apex of the free flight from there when k = 0).
fn apexes(substeps: usize, k: f64, contacts: Contacts, n: usize) -> Vec<f64> {
    let fps = 200.0;
    let mut sys = ParticleSystem::new(vec![0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    sys.add_force(Gravity { g: [0.0, -G, 0.0] });
    if k > 0.0 {
        sys.add_force(Drag { k });
    }
    let h = 1.0 / (fps * substeps as f64);
    let mut sim = Simulation::new(sys, m("velocity-verlet"), h)
        .unwrap()
        .contacts(contacts);
    sim.add_collider(floor(0.7, 0.0));
    let mut out = Vec::new();
    let mut vy_prev = 0.0;
    while out.len() < n {
        sim.frame(1.0 / fps).unwrap();
        let s = sim.system().state();
        if vy_prev <= 0.0 && s[4] > 0.0 {
            out.push(s[1] + s[4] * s[4] / (2.0 * G));
        }
        vy_prev = s[4];
        assert!(sim.t() < 5.0, "no bounce found");
    }
    out
}

/// The worst error of the first three apex ratios against ε² = 0.49.
fn ratio_error(substeps: usize, contacts: Contacts) -> f64 {
    let a = apexes(substeps, 0.0, contacts, 3);
    let ratios = [a[0], a[1] / a[0], a[2] / a[1]];
    ratios.iter().map(|r| (r - 0.49).abs()).fold(0.0, f64::max)
}

#[test]
fn bounce_ratios_are_exact_under_gravity_at_every_substep_count() {
    // Under gravity alone a Verlet step is exact, its path (the cubic through both
    // ends) is the true parabola, and the time of impact is found on it: the ratios
    // are ε² to round-off at any step (they were 0.4993, 0.5116, 0.5089 with the
    // frame's end projected, whatever the substeps). Measured worst error: below 1e-12
    // at 1, 4 and 16 substeps, in both modes.
    for contacts in [Contacts::Projection, Contacts::Exact] {
        for sub in [1, 4, 16] {
            let e = ratio_error(sub, contacts);
            assert!(e < 1e-10, "{contacts:?}, {sub} substeps: ratio error {e:e}");
        }
    }
}

#[test]
fn with_drag_the_bounce_converges_at_second_order_in_the_step() {
    // Drag makes the acceleration vary within a step, so the rest of a step after an
    // impact (flown at the step's mean acceleration) is no longer exact. Against exact
    // contact times (events on the method's dense output) at 256 substeps, the first
    // three apexes' error falls as h²: fitted slope over 1, 4, 16 substeps ≥ 1.8
    // (measured 1.96; the errors 6.9e-6, 5.0e-7, 3.0e-8).
    let k = 0.5;
    let reference = apexes(256, k, Contacts::Exact, 3);
    let err = |sub| {
        let a = apexes(sub, k, Contacts::Projection, 3);
        a.iter()
            .zip(&reference)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let e: Vec<f64> = [1, 4, 16].into_iter().map(err).collect();
    let slope = (e[0] / e[2]).log(4.0) / 2.0;
    assert!(slope > 1.8, "errors {e:?}: slope {slope}");
    assert!(e[2] < 1e-6, "errors {e:?}");
}

/// A particle under gravity released at `p` with velocity `v` above a plane with the
/// normal `n` (through the origin), with restitution ε and friction μ, run for 10 s:
/// the lowest height above the plane seen at any frame and the final state.
fn settle(p: [f64; 3], v: [f64; 3], n: [f64; 3], mu: f64, contacts: Contacts) -> (f64, [f64; 6]) {
    let sim = Simulation::new(falling(p, v), m("velocity-verlet"), 1.0 / 240.0)
        .unwrap()
        .contacts(contacts);
    on_plane(sim, Collider::plane([0.0; 3], n, 0.7, mu).unwrap(), 300)
}

/// A particle under gravity at `p` with velocity `v`.
fn falling(p: [f64; 3], v: [f64; 3]) -> ParticleSystem {
    let mut sys = ParticleSystem::new(vec![p[0], p[1], p[2], v[0], v[1], v[2]]);
    sys.add_force(Gravity { g: [0.0, -G, 0.0] });
    sys
}

/// Runs `sim` against `plane` for `frames` frames at 30 fps: the lowest height above
/// the plane seen at any frame and the final state of its one particle.
fn on_plane(mut sim: Simulation, plane: Collider, frames: usize) -> (f64, [f64; 6]) {
    sim.add_collider(plane.clone());
    let mut lowest = f64::INFINITY;
    for _ in 0..frames {
        sim.frame(1.0 / 30.0).unwrap();
        let s = sim.system().state();
        lowest = lowest.min(plane.h([s[0], s[1], s[2]]));
    }
    let s = sim.system().state();
    (lowest, [s[0], s[1], s[2], s[3], s[4], s[5]])
}

#[test]
fn bounce_sequences_end_at_rest_on_the_surface_in_both_modes() {
    // The same ball over 10 s fell to y = −0.958 by t = 3 s with exact contacts
    // (bounces accumulating faster than events can follow). Now the last bounces end
    // in resting contact: never below the plane by more than 1e-9, at rest at the end.
    let n = (20f64.to_radians().sin(), 20f64.to_radians().cos(), 0.0);
    for contacts in [Contacts::Projection, Contacts::Exact] {
        let (low, end) = settle([0.0, 1.0, 0.0], [0.0; 3], [0.0, 1.0, 0.0], 0.0, contacts);
        let speed = (end[3] * end[3] + end[4] * end[4] + end[5] * end[5]).sqrt();
        assert!(low > -1e-9, "{contacts:?}: {low} below the floor");
        assert!(
            speed < 1e-6 && end[1].abs() < 1e-9,
            "{contacts:?}: ends at {end:?}"
        );
        // Rolling onto a 20° slope (μ = 0.5 > tan 20° = 0.36 holds it): bounces down
        // the slope, then stops on it.
        let slope = [n.0, n.1, n.2];
        let (low, end) = settle([0.0, 1.0, 0.0], [0.5, 0.0, 0.0], slope, 0.5, contacts);
        let speed = (end[3] * end[3] + end[4] * end[4] + end[5] * end[5]).sqrt();
        let h = end[0] * slope[0] + end[1] * slope[1];
        assert!(low > -1e-9, "{contacts:?}: {low} below the slope");
        assert!(
            speed < 1e-6 && h.abs() < 1e-9,
            "{contacts:?}: slope ends at {end:?}"
        );
    }
}

#[test]
fn no_particle_tunnels_through_a_thin_collider_at_any_speed() {
    // One step a frame at 30 fps: at 10⁴ m/s a step is 333 m, against a box 0.05 thick,
    // a sphere of radius 0.05 and a plane, all 5 m below. Every particle must end on
    // the near side (above), in both modes and for every response.
    let shapes = [
        Shape::Box {
            center: [0.0, -5.0, 0.0],
            half: [1.0, 0.025, 1.0],
            inside: false,
        },
        Shape::Sphere {
            center: [0.0, -5.0, 0.0],
            radius: 0.05,
            inside: false,
        },
        Shape::Plane {
            point: [0.0, -5.0, 0.0],
            normal: [0.0, 1.0, 0.0],
        },
    ];
    for shape in shapes {
        for contacts in [Contacts::Projection, Contacts::Exact] {
            for speed in [10.0, 300.0, 1e4] {
                for on_hit in [OnHit::Bounce, OnHit::Stick] {
                    let mut sys = ParticleSystem::new(vec![0.0, 0.0, 0.0, 0.0, -speed, 0.0]);
                    sys.add_force(Gravity { g: [0.0, -G, 0.0] });
                    let mut sim = Simulation::new(sys, m("symplectic-euler"), 1.0 / 30.0)
                        .unwrap()
                        .contacts(contacts);
                    sim.add_collider(Collider {
                        shape: shape.clone(),
                        restitution: 0.5,
                        friction: 0.0,
                        on_hit,
                        rest_speed: 1e-3,
                    });
                    for _ in 0..30 {
                        sim.frame(1.0 / 30.0).unwrap();
                    }
                    let s = sim.system().state();
                    let (y, inside) = (s[1], shape.h([s[0], s[1], s[2]]));
                    assert!(
                        y >= -5.0 - 1e-9 && inside > -1e-9,
                        "{shape:?}, {contacts:?}, {speed} m/s, {on_hit:?}: ends at y = {y}"
                    );
                }
            }
        }
    }
}

#[test]
fn the_step_budget_is_a_frames_so_long_runs_finish() {
    // 900 s at 60 fps and 20 substeps is 1.08e6 steps: past a budget of 10⁶ counted
    // over the whole run (it failed at t = 833 s), well within one of 10⁶ a frame.
    let free = || {
        let sys = ParticleSystem::new(vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        Simulation::new(sys, m("velocity-verlet"), 1.0 / 1200.0).unwrap()
    };
    let mut sim = free();
    for _ in 0..54_000 {
        sim.frame(1.0 / 60.0).unwrap();
    }
    assert!((sim.t() - 900.0).abs() < 1e-9, "t = {}", sim.t());
    assert!((sim.system().state()[0] - 900.0).abs() < 1e-8);
    // A frame needing more steps than the budget set fails with MaxSteps.
    let mut sim = free().with_max_steps(10);
    sim.frame(1.0 / 120.0).unwrap();
    let e = sim.frame(1.0 / 60.0).unwrap_err();
    assert!(
        e.to_string().contains("maximum number of steps (10)"),
        "{e}"
    );
}

#[test]
fn adaptive_and_implicit_methods_bounce_after_every_accepted_step() {
    // The step map runs after every accepted step of an adaptive method too (the
    // stepwise path, with a restart on the changed state). At rtol 1e-10 the apex
    // ratios of the ball are ε² to round-off (≤ 2.7e-15) for dopri5, tsit5 and radau5,
    // whose steps are exact on a parabola, and to 3.8e-8 for bdf.
    for method in ["dopri5", "tsit5", "radau5", "bdf"] {
        let mut sys = ParticleSystem::new(vec![0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
        sys.add_force(Gravity { g: [0.0, -G, 0.0] });
        let mut sim = Simulation::new(sys, m(method), 1e-3)
            .unwrap()
            .with_tolerances(1e-10, 1e-12);
        sim.add_collider(floor(0.7, 0.0));
        let mut apex = vec![1.0];
        let mut vy_prev = 0.0;
        while apex.len() < 4 {
            sim.frame(1.0 / 200.0).unwrap();
            let s = sim.system().state();
            if vy_prev <= 0.0 && s[4] > 0.0 {
                apex.push(s[1] + s[4] * s[4] / (2.0 * G));
            }
            vy_prev = s[4];
            assert!(sim.t() < 5.0, "{method}: no bounce");
        }
        for k in 1..4 {
            let r = apex[k] / apex[k - 1];
            assert!((r - 0.49).abs() < 1e-7, "{method}: bounce {k} ratio {r}");
        }
    }
}

/// A particle on a plane of normal `n` with friction μ under gravity, stepped by
/// linearised backward Euler at one step a frame (30 fps), as a cloth is: released at
/// `p` with velocity `v`, run for `frames`. Returns the lowest height above the plane
/// at any frame and the final state.
fn settle_implicit(
    p: [f64; 3], v: [f64; 3], n: [f64; 3], mu: f64, frames: usize,
) -> (f64, [f64; 6]) {
    let sim = Simulation::new(falling(p, v), m("backward-euler"), 1.0 / 30.0)
        .unwrap()
        .with_fixed_steps()
        .with_newton(ode::Newton::Once);
    on_plane(sim, Collider::plane([0.0; 3], n, 0.0, mu).unwrap(), frames)
}

#[test]
fn implicit_steps_hold_a_resting_particle_on_its_surface_with_coulomb_friction() {
    let tilt = |deg: f64| [deg.to_radians().sin(), deg.to_radians().cos(), 0.0];
    // Dropped from 0.5 m onto the floor (ε = 0): lands within a step, stays on it.
    let (low, end) = settle_implicit([0.0, 0.5, 0.0], [0.0; 3], [0.0, 1.0, 0.0], 0.0, 60);
    assert!(low > -1e-9, "{low} below the floor");
    assert!(
        end[1].abs() < 1e-12 && end[4].abs() < 1e-12,
        "ends at {end:?}"
    );
    // At rest under a ceiling (normal down): gravity pulls it off at the end of the
    // first step, then it falls freely for the 29 others: backward Euler's
    // −g h²·29·30/2 = −4.741 m, 3.4 % past the exact −½g(1 − h)².
    let (low, end) = settle_implicit([0.0; 3], [0.0; 3], [0.0, -1.0, 0.0], 0.5, 30);
    let fall = 0.5 * G * (1.0 - 1.0 / 30.0f64).powi(2);
    assert!(low > -1e-9, "{low} above the ceiling");
    assert!(
        (-end[1] / fall - 1.0).abs() < 0.05,
        "fell to {} m, exact {}",
        end[1],
        -fall
    );
    // Put at rest on a 20° slope with μ = 0.5 > tan 20° = 0.36: static friction holds
    // it where it was put, to rounding.
    let (low, end) = settle_implicit([0.0; 3], [0.0; 3], tilt(20.0), 0.5, 60);
    let moved = (end[0] * end[0] + end[1] * end[1]).sqrt();
    assert!(low > -1e-9, "{low} below the slope");
    assert!(
        moved < 1e-12,
        "crept {moved} m down a slope friction holds it on"
    );
    // On a 30° slope with μ = 0.3 < tan 30° it slides, a = g(sin θ − μ cos θ): put
    // there at rest it is first held by static friction, which lets go at the end of
    // the first step, so over 1 s its speed is a·(1 − h) to 1 %. Its distance is
    // within 12 % of ½a(1 − h)² (measured 2026-12-17: 1.221 m against 1.101 m):
    // backward Euler's position runs a step ahead, and kinetic friction slows the
    // velocity after the step, not the move (h²μg cos θ a step more), both first
    // order in h.
    let (low, end) = settle_implicit([0.0; 3], [0.0; 3], tilt(30.0), 0.3, 30);
    let a = G * (30f64.to_radians().sin() - 0.3 * 30f64.to_radians().cos());
    let dist = (end[0] * end[0] + end[1] * end[1]).sqrt();
    let speed = (end[3] * end[3] + end[4] * end[4]).sqrt();
    assert!(low > -1e-9, "{low} below the slope");
    let t = 1.0 - 1.0 / 30.0;
    let exact = 0.5 * a * t * t;
    assert!(
        (dist / exact - 1.0).abs() < 0.12,
        "slid {dist} m, exact {exact}"
    );
    assert!(
        (speed / (a * t) - 1.0).abs() < 0.01,
        "speed {speed} m/s, exact {}",
        a * t
    );
}
