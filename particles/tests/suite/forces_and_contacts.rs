//! The forces and contact responses that had no independent check, against closed
//! forms: quadratic drag (the tanh and tan solutions), wind (drag relative to the air),
//! the attractor (a circular orbit at the speed its law gives), Coulomb friction (the
//! sliding stop distance v²/(2μg), sticking and sliding on a slope), restitution under
//! projection contacts, and sphere colliders (the reflection law, a spherical
//! container).

use ode::Method;
use particles::collide::{Collider, OnHit, Shape};
use particles::forces::{Attractor, Gravity, QuadraticDrag, Wind};
use particles::{Contacts, Mass, ParticleSystem, Simulation};

const G: f64 = 9.81;

fn m(name: &str) -> Method {
    Method::by_name(name).unwrap()
}

/// A tight-tolerance dopri5 simulation of one particle.
fn precise(state: [f64; 6], mass: f64) -> (ParticleSystem, f64) {
    (
        ParticleSystem::new(state.to_vec()).with_mass(Mass::Uniform(mass)),
        mass,
    )
}

#[test]
fn quadratic_drag_follows_the_tanh_and_tan_solutions() {
    // m v' = −k|v|v − m g (vertical). With v_T = √(mg/k) and τ = v_T/g:
    // falling from rest, v(t) = −v_T tanh(t/τ); thrown up at v0, until the apex,
    // v(t) = v_T tan(atan(v0/v_T) − t/τ).
    let (mass, k) = (0.5, 0.2);
    let vt = (mass * G / k).sqrt();
    let tau = vt / G;
    for v0 in [0.0, 12.0] {
        let (mut sys, _) = precise([0.0, 0.0, 0.0, 0.0, v0, 0.0], mass);
        sys.add_force(Gravity { g: [0.0, -G, 0.0] });
        sys.add_force(QuadraticDrag { k });
        let mut sim = crate::tight(sys, "dopri5");
        let apex = tau * (v0 / vt).atan();
        let mut checked = 0;
        for frame in 1..=40 {
            sim.frame(0.05).unwrap();
            let t = 0.05 * frame as f64;
            let v = sim.system().state()[4];
            let want = if v0 == 0.0 {
                -vt * (t / tau).tanh()
            } else if t < apex {
                vt * ((v0 / vt).atan() - t / tau).tan()
            } else {
                continue;
            };
            assert!((v - want).abs() < 1e-9, "v0 = {v0}, t = {t}: {v} vs {want}");
            checked += 1;
        }
        assert!(checked >= 10, "v0 = {v0}: {checked} points");
    }
}

#[test]
fn wind_drags_towards_the_air_velocity() {
    // m v' = −k (v − w): v(t) = w + (v0 − w) e^{−kt/m},
    // x(t) = x0 + w t + (v0 − w)(m/k)(1 − e^{−kt/m}).
    let (mass, k, w) = (2.0, 0.7, [3.0, -1.0, 0.5]);
    let v0 = [0.0, 4.0, -2.0];
    let (mut sys, _) = precise([1.0, 2.0, 3.0, v0[0], v0[1], v0[2]], mass);
    sys.add_force(Wind { velocity: w, k });
    let mut sim = crate::tight(sys, "dopri5");
    for frame in 1..=30 {
        sim.frame(0.1).unwrap();
        let t = 0.1 * frame as f64;
        let e = (-k * t / mass).exp();
        let s = sim.system().state();
        for c in 0..3 {
            let x = [1.0, 2.0, 3.0][c] + w[c] * t + (v0[c] - w[c]) * (mass / k) * (1.0 - e);
            let v = w[c] + (v0[c] - w[c]) * e;
            assert!((s[c] - x).abs() < 1e-9, "x[{c}] at t = {t}");
            assert!((s[3 + c] - v).abs() < 1e-9, "v[{c}] at t = {t}");
        }
    }
}

#[test]
fn an_attractor_holds_a_circular_orbit_at_the_speed_of_its_law() {
    // |f|/m = s R/(R² + ε²)^{3/2} = v²/R on a circle of radius R about the centre:
    // v = R √(s/(R² + ε²)^{3/2}), period 2πR/v.
    let (s, eps, r, c): (f64, f64, f64, _) = (3.0, 0.2, 1.5, [0.5, -1.0, 2.0]);
    let v = r * (s / (r * r + eps * eps).powf(1.5)).sqrt();
    let period = std::f64::consts::TAU * r / v;
    let start = [c[0] + r, c[1], c[2], 0.0, 0.0, v];
    let (mut sys, _) = precise(start, 4.0);
    sys.add_force(Attractor {
        center: c,
        strength: s,
        softening: eps,
    });
    let mut sim = crate::tight(sys, "dopri5");
    let frames = 200;
    for _ in 0..frames {
        sim.frame(period / frames as f64).unwrap();
        let p = sim.system().state();
        let d = ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt();
        let speed = (p[3] * p[3] + p[4] * p[4] + p[5] * p[5]).sqrt();
        assert!((d - r).abs() < 1e-8, "radius {d}");
        assert!((speed - v).abs() < 1e-8, "speed {speed} vs {v}");
    }
    // Back at the start after one period.
    let p = sim.system().state();
    crate::assert_close(&p[..6], &start[..6], 1e-7, "after one period");
}

/// A particle resting on the plane through the origin with unit normal n, given the
/// velocity v0, under gravity, with contacts resolved after every step h.
fn slide(n: [f64; 3], v0: [f64; 3], mu: f64, h: f64, steps: usize) -> Vec<[f64; 6]> {
    let mut sys = ParticleSystem::new(vec![0.0, 0.0, 0.0, v0[0], v0[1], v0[2]]);
    sys.add_force(Gravity { g: [0.0, -G, 0.0] });
    let mut sim = Simulation::new(sys, m("symplectic-euler"), h).unwrap();
    let mut floor = Collider::plane([0.0; 3], n, 0.0, mu).unwrap();
    floor.rest_speed = 1e-3;
    sim.add_collider(floor);
    (0..steps)
        .map(|_| {
            sim.frame(h).unwrap();
            let s = sim.system().state();
            [s[0], s[1], s[2], s[3], s[4], s[5]]
        })
        .collect()
}

#[test]
fn coulomb_friction_stops_a_slide_after_v_squared_over_2_mu_g() {
    // On level ground the normal impulse per step is g h, so friction takes μ g h off
    // the sliding speed each step: deceleration μg, stop after v0/(μg) at distance
    // v0²/(2μg). With h = 1e-4 the discrete sum differs by O(v0 h): measured relative
    // error 2.5e-4 (distance) and one step (time).
    let (v0, mu, h) = (2.0, 0.5, 1e-4);
    let path = slide([0.0, 1.0, 0.0], [v0, 0.0, 0.0], mu, h, 10_000);
    let want = v0 * v0 / (2.0 * mu * G);
    let stop = path
        .iter()
        .position(|p| p[3] == 0.0)
        .expect("the slide stops");
    let t_stop = (stop + 1) as f64 * h;
    assert!(
        (t_stop - v0 / (mu * G)).abs() <= 2.0 * h,
        "stopped at t = {t_stop}"
    );
    let end = path.last().unwrap();
    assert!(
        (end[0] - want).abs() < 1e-3 * want,
        "slid {} vs {want}",
        end[0]
    );
    // Then it rests: on the ground, not moving.
    assert!(
        end[1].abs() < 1e-12 && end[3] == 0.0 && end[4] == 0.0,
        "{end:?}"
    );
    // Before the stop, x(t) = v0 t − μ g t²/2 (to the same O(v0 h)).
    let t = 2000.0 * h;
    let x = path[1999][0];
    assert!(
        (x - (v0 * t - 0.5 * mu * G * t * t)).abs() < 1e-3,
        "x({t}) = {x}"
    );
}

#[test]
fn on_a_slope_friction_holds_below_the_friction_angle_and_slides_above_it() {
    // A slope at angle θ: gravity's tangential part g sin θ against friction μ g cos θ.
    // tan θ < μ: the particle stays where it is; tan θ > μ: it slides down with
    // acceleration g (sin θ − μ cos θ) (measured: the distance after 0.5 s within
    // 1.0e-3 of a t²/2, the O(h/t) of the step sum).
    let mu: f64 = 0.4;
    let (h, steps) = (1e-4, 5000);
    let t = h * steps as f64;
    for (tan, slides) in [(0.8 * mu, false), (1.5 * mu, true)] {
        let th = tan.atan();
        // Normal (−sin θ, cos θ, 0): the slope descends towards +x.
        let n = [th.sin(), th.cos(), 0.0];
        let path = slide(n, [0.0; 3], mu, h, steps);
        let p = path.last().unwrap();
        let along = p[0] * th.cos() - p[1] * th.sin();
        let into = p[0] * n[0] + p[1] * n[1];
        assert!(
            into.abs() < 1e-12,
            "tan θ = {tan}: off the surface by {into}"
        );
        if slides {
            let want = 0.5 * G * (th.sin() - mu * th.cos()) * t * t;
            assert!(
                (along - want).abs() < 2e-3 * want,
                "tan θ = {tan}: {along} vs {want}"
            );
        } else {
            // Held by static friction: resting contact removes the normal part of
            // gravity and friction cancels the tangential part, so it does not move.
            assert!(along.abs() < 1e-12, "tan θ = {tan}: moved {along}");
            assert!(p[3].abs() < 1e-12 && p[4].abs() < 1e-12, "{p:?}");
        }
    }
}

#[test]
fn projection_contacts_bounce_with_the_restitution() {
    // Dropped from 1 m onto a plane with ε = 0.8, contacts projected after each step of
    // 1e-4: each apex is ε² of the last, to O(h) (measured: within 6.1e-4 over four
    // bounces).
    let eps = 0.8;
    let mut sys = ParticleSystem::new(vec![0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    sys.add_force(Gravity { g: [0.0, -G, 0.0] });
    let h = 1e-4;
    let mut sim = Simulation::new(sys, m("velocity-verlet"), h).unwrap();
    let mut floor = Collider::plane([0.0; 3], [0.0, 1.0, 0.0], eps, 0.0).unwrap();
    floor.rest_speed = 0.0;
    sim.add_collider(floor);
    let mut apexes = vec![1.0];
    let mut rising = false;
    let mut top = 0.0f64;
    while apexes.len() < 5 {
        sim.frame(h).unwrap();
        let s = sim.system().state();
        assert!(s[1] >= 0.0, "below the floor at t = {}", sim.t());
        if s[4] > 0.0 {
            rising = true;
            top = top.max(s[1]);
        } else if rising {
            apexes.push(top);
            rising = false;
            top = 0.0;
        }
    }
    for k in 1..apexes.len() {
        let r = apexes[k] / apexes[k - 1];
        assert!(
            (r / (eps * eps) - 1.0).abs() < 1e-3,
            "bounce {k}: ratio {r}"
        );
    }
}

fn sphere(center: [f64; 3], radius: f64, inside: bool, restitution: f64) -> Collider {
    Collider {
        shape: Shape::Sphere {
            center,
            radius,
            inside,
        },
        restitution,
        friction: 0.0,
        on_hit: OnHit::Bounce,
        rest_speed: 0.0,
    }
}

#[test]
fn a_sphere_reflects_by_its_normal_at_the_contact_point() {
    // A particle moving along +x at height b = 0.5 meets the unit sphere at
    // x_c = (−√(1 − b²), b, 0) at t_c = 2 − √(1 − b²) (no gravity), where the normal is
    // n = x_c. With ε = 1: v' = v − 2(v·n)n = (1 − 2·(3/4), 2·(√3/2)(1/2), 0).
    let b: f64 = 0.5;
    let xc = [-(1.0 - b * b).sqrt(), b, 0.0];
    let tc = 2.0 + xc[0];
    let sys = ParticleSystem::new(vec![-2.0, b, 0.0, 1.0, 0.0, 0.0]);
    let mut sim = Simulation::new(sys, m("rk4"), 1e-3)
        .unwrap()
        .contacts(Contacts::Exact);
    sim.add_collider(sphere([0.0; 3], 1.0, false, 1.0));
    sim.frame(2.0).unwrap();
    let vn = xc[0]; // v·n with v = (1, 0, 0)
    let v1 = [1.0 - 2.0 * vn * xc[0], -2.0 * vn * xc[1], 0.0];
    let s = sim.system().state();
    for k in 0..3 {
        let x = xc[k] + v1[k] * (2.0 - tc);
        assert!(
            (s[3 + k] - v1[k]).abs() < 1e-9,
            "v[{k}] {} vs {}",
            s[3 + k],
            v1[k]
        );
        assert!((s[k] - x).abs() < 1e-9, "x[{k}] {} vs {x}", s[k]);
    }
    assert_eq!(sim.hits(), 1);
}

#[test]
fn a_spherical_container_keeps_its_particle_in_with_elastic_walls() {
    // Inside a sphere of radius 2 with ε = 1 and no gravity, a particle bounces from
    // wall to wall: it never leaves, and its speed is the same after every bounce.
    let sys = ParticleSystem::new(vec![0.3, -0.2, 0.1, 1.7, 0.9, -0.4]);
    let speed0 = (1.7f64 * 1.7 + 0.9 * 0.9 + 0.4 * 0.4).sqrt();
    let mut sim = Simulation::new(sys, m("velocity-verlet"), 1e-3).unwrap();
    sim.add_collider(sphere([0.0; 3], 2.0, true, 1.0));
    for _ in 0..5000 {
        sim.frame(1e-3).unwrap();
        let s = sim.system().state();
        let r = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
        assert!(r <= 2.0 + 1e-12, "left the container: r = {r}");
        let speed = (s[3] * s[3] + s[4] * s[4] + s[5] * s[5]).sqrt();
        assert!((speed - speed0).abs() < 1e-12, "speed {speed}");
    }
    // 5 s at 2 m/s across a ball of diameter 4: several bounces.
    assert!(sim.hits() >= 3, "{} hits", sim.hits());
}
