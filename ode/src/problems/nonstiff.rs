//! The non-stiff reference problems: AREN, PLEI, KEPLER, and the lecture's decay,
//! rotation and damped oscillator.

use super::Reference;

/// Arenstorf period.
pub const AREN_T: f64 = 17.065_216_560_157_962_558_891_720_624_9;
const AREN_Y0: [f64; 4] = [0.994, 0.0, 0.0, -2.001_585_106_379_082_522_405_378_622_24];

/// The AREN right-hand side over slices (for callers that use their own state type).
pub fn aren_problem_rhs(t: f64, y: &[f64], dy: &mut [f64]) {
    aren(t, y, dy)
}

/// The PLEI right-hand side over slices.
pub fn plei_problem_rhs(t: f64, y: &[f64], dy: &mut [f64]) {
    plei(t, y, dy)
}

fn aren(_t: f64, y: &[f64], dy: &mut [f64]) {
    let mu = 0.012277471;
    let mup = 1.0 - mu;
    let r1 = (y[0] + mu).powi(2) + y[1] * y[1];
    let r2 = (y[0] - mup).powi(2) + y[1] * y[1];
    let d1 = r1 * r1.sqrt();
    let d2 = r2 * r2.sqrt();
    dy[0] = y[2];
    dy[1] = y[3];
    dy[2] = y[0] + 2.0 * y[3] - mup * (y[0] + mu) / d1 - mu * (y[0] - mup) / d2;
    dy[3] = y[1] - 2.0 * y[2] - mup * y[1] / d1 - mu * y[1] / d2;
}

/// AREN: the Arenstorf orbit of the restricted three-body problem over one period,
/// after which the exact solution returns to y(0).
pub fn aren_problem() -> Reference {
    Reference {
        name: "aren",
        description: "Arenstorf orbit (restricted three-body problem), one period",
        t0: 0.0,
        t1: AREN_T,
        y0: AREN_Y0.to_vec(),
        names: ["y1", "y2", "y1p", "y2p"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        reference: Some(AREN_Y0.to_vec()),
        eta: 1.0,
        source: "Hairer, Nørsett & Wanner I, §II.0 (periodic orbit, exact return)",
        ..Reference::of(aren)
    }
}

fn plei(_t: f64, y: &[f64], dy: &mut [f64]) {
    let (x, rest) = y.split_at(7);
    let (yy, rest) = rest.split_at(7);
    let (vx, vy) = rest.split_at(7);
    let (dx, drest) = dy.split_at_mut(7);
    let (dyy, drest) = drest.split_at_mut(7);
    let (ax, ay) = drest.split_at_mut(7);
    dx.copy_from_slice(vx);
    dyy.copy_from_slice(vy);
    ax.iter_mut().for_each(|a| *a = 0.0);
    ay.iter_mut().for_each(|a| *a = 0.0);
    for i in 0..7 {
        for j in (i + 1)..7 {
            let ddx = x[j] - x[i];
            let ddy = yy[j] - yy[i];
            let r2 = ddx * ddx + ddy * ddy;
            let r3 = r2 * r2.sqrt();
            let (mi, mj) = ((i + 1) as f64, (j + 1) as f64);
            ax[i] += mj * ddx / r3;
            ay[i] += mj * ddy / r3;
            ax[j] -= mi * ddx / r3;
            ay[j] -= mi * ddy / r3;
        }
    }
}

/// PLEI: the Pleiades, seven bodies in the plane (28 equations) on [0, 3].
pub fn plei_problem() -> Reference {
    let mut y0 = vec![3.0, 3.0, -1.0, -3.0, 2.0, -2.0, 2.0];
    y0.extend([3.0, -3.0, 2.0, 0.0, 0.0, -4.0, 4.0]);
    y0.extend([0.0, 0.0, 0.0, 0.0, 0.0, 1.75, -1.5]);
    y0.extend([0.0, 0.0, 0.0, -1.25, 1.0, 0.0, 0.0]);
    let mut names = Vec::new();
    for p in ["x", "y", "vx", "vy"] {
        for i in 1..=7 {
            names.push(format!("{p}{i}"));
        }
    }
    Reference {
        name: "plei",
        description: "Pleiades: seven bodies in the plane, 28 equations",
        t0: 0.0,
        t1: 3.0,
        y0,
        names,
        reference: Some(vec![
            0.3706139143970502,
            3.237284092057233,
            -3.222559032418324,
            0.6597091455775310,
            0.3425581707156584,
            1.562172101400631,
            -0.7003092922212495,
            -3.943437585517392,
            -3.271380973972550,
            5.225081843456543,
            -2.590612434977470,
            1.198213693392275,
            -0.2429682344935824,
            1.091449240428980,
            3.417003806314313,
            1.354584501625501,
            -2.590065597810775,
            2.025053734714242,
            -1.155815100160448,
            -0.8072988170223021,
            0.5952396354208710,
            -3.741244961234010,
            0.3773459685750630,
            0.9386858869551073,
            0.3667922227200571,
            -0.3474046353808490,
            2.344915448180937,
            -1.947020434263292,
        ]),
        eta: 1.0,
        source: "Hairer, Nørsett & Wanner I, §II.10; Test Set for IVP Solvers (Bari), plei.f",
        ..Reference::of(plei)
    }
}

fn decay(_t: f64, y: &[f64], dy: &mut [f64]) {
    dy[0] = -y[0];
}

/// The lecture's x' = −x on [0, 1] (exact solution e^{−t}).
pub fn decay_problem() -> Reference {
    Reference {
        name: "decay",
        description: "x' = -x, x(0) = 1 on [0, 1] (exact e^-t)",
        t0: 0.0,
        t1: 1.0,
        y0: vec![1.0],
        names: vec!["x".into()],
        reference: Some(vec![(-1.0f64).exp()]),
        eta: 1e-12,
        source: "lecture: exponential decay",
        ..Reference::of(decay)
    }
}

fn rotation(_t: f64, y: &[f64], dy: &mut [f64]) {
    dy[0] = -y[1];
    dy[1] = y[0];
}

/// The lecture's rotation field f(x, y) = (−y, x) over one turn: exact solution a circle.
pub fn rotation_problem() -> Reference {
    Reference {
        name: "rotation",
        description: "rotation field (x, y)' = (-y, x) over one turn (exact: the unit circle)",
        t0: 0.0,
        t1: 2.0 * std::f64::consts::PI,
        y0: vec![1.0, 0.0],
        names: vec!["x".into(), "y".into()],
        reference: Some(vec![1.0, 0.0]),
        eta: 1.0,
        source: "lecture: the rotation field",
        ..Reference::of(rotation)
    }
}

fn oscillator(_t: f64, y: &[f64], dy: &mut [f64]) {
    // x'' + 0.2 x' + 4 x = 0 (underdamped).
    dy[0] = y[1];
    dy[1] = -4.0 * y[0] - 0.2 * y[1];
}

/// A damped oscillator x'' + 0.2x' + 4x = 0, x(0) = 1, x'(0) = 0 on [0, 10].
pub fn oscillator_problem() -> Reference {
    let (alpha, beta) = (-0.1f64, (4.0f64 - 0.01).sqrt());
    let t = 10.0f64;
    // x = e^{αt}(cos βt − (α/β) sin βt), v = x'.
    let (c1, c2) = (1.0, -alpha / beta);
    let e = (alpha * t).exp();
    let x = e * (c1 * (beta * t).cos() + c2 * (beta * t).sin());
    let v = alpha * x + e * beta * (-c1 * (beta * t).sin() + c2 * (beta * t).cos());
    Reference {
        name: "oscillator",
        description: "damped oscillator x'' + 0.2 x' + 4 x = 0 on [0, 10] (closed form)",
        t0: 0.0,
        t1: t,
        y0: vec![1.0, 0.0],
        names: vec!["x".into(), "v".into()],
        reference: Some(vec![x, v]),
        eta: 1.0,
        source: "lecture: the damped oscillator (underdamped regime)",
        ..Reference::of(oscillator)
    }
}

/// Kepler eccentricity.
pub const KEPLER_E: f64 = 0.5;

fn kepler(_t: f64, y: &[f64], dy: &mut [f64]) {
    let r2 = y[0] * y[0] + y[1] * y[1];
    let r3 = r2 * r2.sqrt();
    dy[0] = y[2];
    dy[1] = y[3];
    dy[2] = -y[0] / r3;
    dy[3] = -y[1] / r3;
}

fn kepler_invariants(y: &[f64]) -> Vec<(&'static str, f64)> {
    let r = y[0].hypot(y[1]);
    vec![
        ("energy", 0.5 * (y[2] * y[2] + y[3] * y[3]) - 1.0 / r),
        ("angular_momentum", y[0] * y[3] - y[1] * y[2]),
    ]
}

/// KEPLER: the two-body problem q'' = −q/|q|³ with eccentricity 0.5, one period (2π),
/// after which the exact solution returns to y(0); energy and angular momentum are
/// conserved.
pub fn kepler_problem() -> Reference {
    let e = KEPLER_E;
    let y0 = vec![1.0 - e, 0.0, 0.0, ((1.0 + e) / (1.0 - e)).sqrt()];
    Reference {
        name: "kepler",
        description: "Kepler two-body orbit, eccentricity 0.5, one period 2π (exact return)",
        t0: 0.0,
        t1: 2.0 * std::f64::consts::PI,
        y0: y0.clone(),
        names: ["qx", "qy", "px", "py"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        reference: Some(y0),
        eta: 1.0,
        source: "Hairer, Lubich & Wanner, Geometric Numerical Integration, §I.2",
        invariants: Some(kepler_invariants),
        ..Reference::of(kepler)
    }
}
