//! Cloth under implicit steps: a stiff mass-spring cloth that backward Euler holds at
//! one step a frame and velocity Verlet at that step cannot.

use particles::cloth::{Cloth, Pin};
use particles::collide::Collider;
use particles::forces::Gravity;
use particles::{ParticleSystem, Simulation};

/// An 8 × 8 cloth, 0.7 m a side and 0.64 kg (k/m = 2·10⁵ s⁻², so its fastest mode
/// ω ≈ 1.3·10³ s⁻¹ needs h < 1.6 ms for Verlet), held at the two ends of its first row,
/// starting flat under gravity.
fn stiff_cloth() -> ParticleSystem {
    let mut c = Cloth::new(8, 8, 0.1, 2000.0).unwrap();
    c.mass = 0.64;
    c.damping = 0.5;
    c.pin = Pin::EdgeCorners;
    under_gravity(&c)
}

/// The system of a cloth, under gravity.
fn under_gravity(c: &Cloth) -> ParticleSystem {
    let mut sys = c.system().unwrap();
    sys.add_force(Gravity {
        g: [0.0, -9.81, 0.0],
    });
    sys
}

/// Linearised backward Euler at fixed steps of h (Baraff & Witkin's step).
fn backward_euler_once(sys: ParticleSystem, h: f64) -> Simulation {
    let be = ode::Method::by_name("backward-euler").unwrap();
    Simulation::new(sys, be, h)
        .unwrap()
        .with_fixed_steps()
        .with_newton(ode::Newton::Once)
}

/// Largest speed and total energy of a state.
fn speed_and_energy(sim: &Simulation) -> (f64, f64) {
    let s = sim.system();
    let vmax = s
        .state()
        .chunks_exact(6)
        .map(|p| (p[3] * p[3] + p[4] * p[4] + p[5] * p[5]).sqrt())
        .fold(0.0, f64::max);
    (vmax, s.kinetic() + s.potential())
}

#[test]
fn backward_euler_at_one_step_a_frame_holds_a_stiff_cloth_that_verlet_cannot() {
    let h = 1.0 / 30.0;
    let mut sim = backward_euler_once(stiff_cloth(), h);
    let (_, e0) = speed_and_energy(&sim);
    let mut e_max = e0;
    for frame in 0..300 {
        sim.frame(h)
            .unwrap_or_else(|e| panic!("frame {frame}: {e}"));
        let (v, e) = speed_and_energy(&sim);
        // The cloth swings down about 0.7 m: free fall from there reaches 3.7 m/s.
        assert!(v < 5.0, "frame {frame}: speed {v}");
        e_max = e_max.max(e);
    }
    let stats = sim.stats().unwrap();
    assert_eq!(stats.steps, 300, "one step a frame: {stats:?}");
    // ∂f/∂x from the forces' own Jacobians, every step: three f evaluations a step
    // (the frame's start, the stage's and the step end's), none for differences (a
    // coloured difference Jacobian of this pattern costs dozens a step).
    assert_eq!(stats.jac_evals, 300, "{stats:?}");
    assert!(stats.rhs_evals <= 3 * stats.steps + 1, "{stats:?}");
    // Backward Euler only takes energy out: never above the start, and most of the
    // swing's gone after 10 s (it hangs, still, below the pins).
    let (v_end, e_end) = speed_and_energy(&sim);
    // (It starts flat at y = 0: E₀ = 0. Measured 2026-12-17: E = −2.20 J at 10 s,
    // 0.023 m/s, lowest point −0.70 m.)
    assert!(e_max <= e0 + 1e-9, "energy rose to {e_max} from {e0}");
    assert!(
        e_end < -1.5,
        "energy {e_end} J at 10 s: the swing was not damped"
    );
    assert!(v_end < 0.5, "still moving at {v_end} m/s after 10 s");
    let ys: Vec<f64> = sim.system().state().chunks_exact(6).map(|p| p[1]).collect();
    let lowest = ys.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(
        (-0.9..-0.6).contains(&lowest),
        "lowest point {lowest}: hanging below the pins (a 0.7 m cloth, its springs stretched)"
    );

    // Velocity Verlet at the same step: h·ω ≈ 40 ≫ 2, it blows up within the 10 s.
    let vv = ode::Method::by_name("velocity-verlet").unwrap();
    let mut sim = Simulation::new(stiff_cloth(), vv, h).unwrap();
    let blew_up = (0..300).any(|_| sim.frame(h).is_err() || speed_and_energy(&sim).0 > 1e3);
    assert!(blew_up, "velocity Verlet stayed bounded at h·ω ≈ 40");
}

/// The deepest a state goes inside a sphere (negative: inside), over its particles.
fn depth_in(sim: &Simulation, c: [f64; 3], r: f64) -> f64 {
    let s = sim.system().state();
    let d =
        |p: &[f64]| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt();
    s.chunks_exact(6)
        .map(|p| d(p) - r)
        .fold(f64::INFINITY, f64::min)
}

/// A free 12 × 12 stiff cloth (0.55 m a side, k/m = 2.9·10⁵ s⁻²) dropped 0.1 m onto a
/// sphere of radius 0.3, backward Euler at one step a frame (30 fps), friction 0.3.
/// The particles resting on the sphere are held on its tangent plane inside the
/// step's solve: the cloth never goes into the sphere, drapes over it and comes to
/// rest, hanging down all round.
#[test]
fn a_stiff_cloth_dropped_on_a_sphere_drapes_over_it_at_one_implicit_step_a_frame() {
    let (h, centre, radius) = (1.0 / 30.0, [0.0, -0.3, 0.0], 0.3);
    let mut c = Cloth::new(12, 12, 0.05, 2000.0).unwrap();
    c.origin = [-0.275, 0.1, -0.275];
    c.mass = 1.0;
    c.damping = 1.0;
    c.pin = Pin::None;
    let mut sim = backward_euler_once(under_gravity(&c), h);
    sim.add_collider(Collider::sphere(centre, radius, false, 0.0, 0.3).unwrap());
    let (_, e0) = speed_and_energy(&sim);
    // The largest energy over the impact (the first second) and after it.
    let (mut e_impact, mut e_after, mut deepest) = (e0, f64::NEG_INFINITY, 0.0f64);
    for frame in 0..120 {
        sim.frame(h)
            .unwrap_or_else(|e| panic!("frame {frame}: {e}"));
        deepest = deepest.min(depth_in(&sim, centre, radius));
        let e = speed_and_energy(&sim).1;
        if frame < 30 {
            e_impact = e_impact.max(e);
        } else {
            e_after = e_after.max(e);
        }
    }
    // Never inside the sphere (to rounding: held particles are put back on it).
    assert!(
        deepest > -1e-9,
        "a particle went {deepest} m into the sphere"
    );
    let (v_end, e_end) = speed_and_energy(&sim);
    let ys: Vec<f64> = sim.system().state().chunks_exact(6).map(|p| p[1]).collect();
    let (top, lowest) = (
        ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        ys.iter().cloned().fold(f64::INFINITY, f64::min),
    );
    // E₀ = 0.98 J (1 kg at 0.1 m). At the impact one linearised step a frame stretches
    // the springs where the cloth folds over the sphere (a spring turned through an
    // angle θ in one linear step comes out 1/cos θ long), for a few frames: measured
    // 2026-12-17, a peak of 17.8 J (corrected only after each step, not held inside
    // the solve, the same cloth peaked at 41.2 J). The damping then takes it out:
    // −0.69 J at most after 1 s, −0.71 J at 4 s, at rest (2·10⁻⁸ m/s), the top 2 mm
    // below the sphere's (the particles slid down it while the cloth spread) and the
    // corners 0.22 m below it; the deepest particle 6·10⁻¹⁴ m inside.
    assert!(
        e_impact < 25.0,
        "energy rose to {e_impact} J from {e0} J at the impact"
    );
    assert!(
        e_after < e0,
        "energy {e_after} J after the first second, above E₀ = {e0} J"
    );
    assert!(
        e_end < -0.5,
        "energy {e_end} J at 4 s: the cloth did not drape"
    );
    assert!(v_end < 0.05, "still moving at {v_end} m/s after 4 s");
    assert!(
        top.abs() < 0.01,
        "the cloth's top at {top} m, not resting on the sphere's top (0)"
    );
    assert!(
        lowest < -0.15,
        "lowest point {lowest} m: the cloth did not hang down"
    );
}
