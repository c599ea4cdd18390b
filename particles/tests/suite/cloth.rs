//! Cloth under implicit steps: a stiff mass-spring cloth that backward Euler holds at
//! one step a frame and velocity Verlet at that step cannot.

use particles::cloth::{Cloth, Pin};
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
    let mut sys = c.system().unwrap();
    sys.add_force(Gravity {
        g: [0.0, -9.81, 0.0],
    });
    sys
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
    let be = ode::Method::by_name("backward-euler").unwrap();
    let mut sim = Simulation::new(stiff_cloth(), be, h)
        .unwrap()
        .with_fixed_steps()
        .with_newton(ode::Newton::Once);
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
