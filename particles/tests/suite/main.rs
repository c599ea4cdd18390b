//! The `particles` integration tests as one binary (one fat-LTO link instead of three).

mod closed_forms;
mod cloth;
mod contacts;
mod features;
mod forces_and_contacts;
mod scale;
mod scene_keys;

/// The state of two particles at rest on the x axis, at 0 and at `x`.
pub fn pair_on_x(x: f64) -> Vec<f64> {
    vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, x, 0.0, 0.0, 0.0, 0.0, 0.0]
}

/// Two states agree component by component to `tol`.
pub fn assert_close(got: &[f64], want: &[f64], tol: f64, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    for (k, (a, b)) in got.iter().zip(want).enumerate() {
        assert!((a - b).abs() < tol, "{what} component {k}: {a} vs {b}");
    }
}

/// A simulation of `sys` by the adaptive `method` at tolerances tight enough to compare
/// with closed forms (rtol 1e-12, atol 1e-13).
pub fn tight(sys: particles::ParticleSystem, method: &str) -> particles::Simulation {
    let m = ode::Method::by_name(method).unwrap();
    particles::Simulation::new(sys, m, 1e-3)
        .unwrap()
        .with_tolerances(1e-12, 1e-13)
}
