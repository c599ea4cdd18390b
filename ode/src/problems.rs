//! Reference problems shared by tests, benches and studies, with published end values
//! (Hairer–Nørsett–Wanner; the Bari "Test Set for IVP Solvers").

use crate::problem::FirstOrder;
use crate::{Sparsity, System};

/// A right-hand side (or Jacobian) over slices.
pub type RhsFn = fn(f64, &[f64], &mut [f64]);

/// Conserved quantities of a problem: (name, value) at a state.
pub type InvariantFn = fn(&[f64]) -> Vec<(&'static str, f64)>;

/// A standard initial-value problem.
#[derive(Debug, Clone)]
pub struct Reference {
    /// Registry name (`aren`, `plei`, …).
    pub name: &'static str,
    /// One line on what it is.
    pub description: &'static str,
    /// Start time.
    pub t0: f64,
    /// End time of the reference value.
    pub t1: f64,
    /// Initial state.
    pub y0: Vec<f64>,
    /// Component names, for output.
    pub names: Vec<String>,
    /// The state at t1 to high accuracy, if known.
    pub reference: Option<Vec<f64>>,
    /// Error floor η of [`relative_error`] and the natural atol/rtol ratio.
    pub eta: f64,
    /// f(t, y).
    pub rhs: RhsFn,
    /// Where the problem and its reference come from.
    pub source: &'static str,
    /// Conserved quantities, for drift studies.
    pub invariants: Option<InvariantFn>,
    /// Analytic Jacobian ∂f/∂y (n×n, column-major), if given.
    pub jac: Option<RhsFn>,
    /// Sparsity pattern of the Jacobian, for large sparse problems.
    pub sparsity: Option<fn() -> Sparsity>,
    /// Analytic Jacobian values in the order of `sparsity`'s pattern.
    pub sparse_jac: Option<RhsFn>,
    /// Whether the problem is stiff (explicit methods are stability-limited on it).
    pub stiff: bool,
    /// Whether f does not depend on t.
    pub autonomous: bool,
}

impl Reference {
    /// f(t, y) into `dy`.
    #[inline]
    pub fn f(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        (self.rhs)(t, y, dy)
    }

    /// The right-hand side as a closure over `Vec<f64>` states.
    pub fn system(&self) -> impl FnMut(f64, &Vec<f64>, &mut Vec<f64>) {
        let f = self.rhs;
        move |t, y, dy| f(t, y, dy)
    }

    /// Error of `y` at t1 against the reference, or None without one.
    pub fn error(&self, y: &[f64]) -> Option<f64> {
        self.reference
            .as_ref()
            .map(|r| relative_error(y, r, self.eta))
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.y0.len()
    }

    /// The problem to solve: [`Reference::full_system`] over the span and initial
    /// state.
    pub fn problem(&self) -> crate::Problem<'static, f64, Vec<f64>, FirstOrder<ReferenceSystem>> {
        crate::Problem::from_system(self.full_system(), self.t0, self.t1, self.y0.clone())
    }

    /// The problem as a [`System`] that also hands its analytic Jacobian (dense or
    /// sparse), sparsity pattern and autonomy to the implicit methods.
    pub fn full_system(&self) -> ReferenceSystem {
        ReferenceSystem {
            rhs: self.rhs,
            jac: self.jac,
            sparsity: self.sparsity,
            sparse_jac: self.sparse_jac,
            autonomous: self.autonomous,
        }
    }
}

/// A [`Reference`] as a [`System`] over `Vec<f64>`, with its Jacobian hooks.
#[derive(Debug, Clone, Copy)]
pub struct ReferenceSystem {
    rhs: RhsFn,
    jac: Option<RhsFn>,
    sparsity: Option<fn() -> Sparsity>,
    sparse_jac: Option<RhsFn>,
    autonomous: bool,
}

impl System<f64, Vec<f64>> for ReferenceSystem {
    #[inline]
    fn rhs(&mut self, t: f64, x: &Vec<f64>, dxdt: &mut Vec<f64>) {
        (self.rhs)(t, x, dxdt)
    }
    fn jacobian(&mut self, t: f64, x: &Vec<f64>, jac: &mut [f64]) -> bool {
        match self.jac {
            Some(j) => {
                j(t, x, jac);
                true
            }
            None => false,
        }
    }
    fn is_autonomous(&self) -> bool {
        self.autonomous
    }
    fn sparsity(&self) -> Option<Sparsity> {
        self.sparsity.map(|f| f())
    }
    fn sparse_jacobian(&mut self, t: f64, x: &Vec<f64>, values: &mut [f64]) -> bool {
        match self.sparse_jac {
            Some(j) => {
                j(t, x, values);
                true
            }
            None => false,
        }
    }
}

/// The one error metric used throughout (tests, benches, studies, and the peer
/// harness): `max_i |y_i − ref_i| / (|ref_i| + η)`.
pub fn relative_error(y: &[f64], reference: &[f64], eta: f64) -> f64 {
    if y.len() != reference.len() {
        return f64::INFINITY;
    }
    y.iter()
        .zip(reference)
        .map(|(a, r)| {
            let e = (a - r).abs() / (r.abs() + eta);
            if e.is_nan() {
                f64::INFINITY
            } else {
                e
            }
        })
        .fold(0.0, f64::max)
}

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
        rhs: aren,
        source: "Hairer, Nørsett & Wanner I, §II.0 (periodic orbit, exact return)",
        invariants: None,
        jac: None,
        sparsity: None,
        sparse_jac: None,
        stiff: false,
        autonomous: true,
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
        rhs: plei,
        source: "Hairer, Nørsett & Wanner I, §II.10; Test Set for IVP Solvers (Bari), plei.f",
        invariants: None,
        jac: None,
        sparsity: None,
        sparse_jac: None,
        stiff: false,
        autonomous: true,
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
        rhs: decay,
        source: "lecture: exponential decay",
        invariants: None,
        jac: None,
        sparsity: None,
        sparse_jac: None,
        stiff: false,
        autonomous: true,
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
        rhs: rotation,
        source: "lecture: the rotation field",
        invariants: None,
        jac: None,
        sparsity: None,
        sparse_jac: None,
        stiff: false,
        autonomous: true,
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
        rhs: oscillator,
        source: "lecture: the damped oscillator (underdamped regime)",
        invariants: None,
        jac: None,
        sparsity: None,
        sparse_jac: None,
        stiff: false,
        autonomous: true,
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
        rhs: kepler,
        source: "Hairer, Lubich & Wanner, Geometric Numerical Integration, §I.2",
        invariants: Some(kepler_invariants),
        jac: None,
        sparsity: None,
        sparse_jac: None,
        stiff: false,
        autonomous: true,
    }
}

// ---------------------------------------------------------------- stiff problems

fn rober(_t: f64, y: &[f64], dy: &mut [f64]) {
    dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
    dy[2] = 3e7 * y[1] * y[1];
    dy[1] = -dy[0] - dy[2];
}

fn rober_jac(_t: f64, y: &[f64], j: &mut [f64]) {
    // Column-major: j[col * 3 + row].
    j[0] = -0.04;
    j[1] = 0.04;
    j[2] = 0.0;
    j[3] = 1e4 * y[2];
    j[4] = -1e4 * y[2] - 6e7 * y[1];
    j[5] = 6e7 * y[1];
    j[6] = 1e4 * y[1];
    j[7] = -1e4 * y[1];
    j[8] = 0.0;
}

fn mass_balance(y: &[f64]) -> Vec<(&'static str, f64)> {
    vec![("y1+y2+y3", y[0] + y[1] + y[2])]
}

/// ROBER: Robertson's chemical kinetics to t = 1e11 (eigenvalues from −0.04 to about
/// −1e4·y3 − 6e7·y2; y2 ~ 1e-13 at the end, so η = 1e-6 compares it absolutely).
pub fn rober_problem() -> Reference {
    Reference {
        name: "rober",
        description: "Robertson chemical kinetics, t = 1e11 (stiff)",
        t0: 0.0,
        t1: 1e11,
        y0: vec![1.0, 0.0, 0.0],
        names: ["y1", "y2", "y3"].iter().map(|s| s.to_string()).collect(),
        reference: Some(vec![
            0.2083340149701255e-7,
            0.8333360770334713e-13,
            0.9999999791665050,
        ]),
        eta: 1e-6,
        rhs: rober,
        source: "Robertson (1966); reference: Test Set for IVP Solvers (Bari), ROBER",
        invariants: Some(mass_balance),
        jac: Some(rober_jac),
        sparsity: None,
        sparse_jac: None,
        stiff: true,
        autonomous: true,
    }
}

/// ROBER40: the same to t = 40 (the usual short run).
pub fn rober40_problem() -> Reference {
    Reference {
        name: "rober40",
        description: "Robertson chemical kinetics, t = 40 (stiff)",
        t1: 40.0,
        reference: Some(vec![0.7158270687194038, 9.185534764557768e-06, 0.28416374574582975]),
        source: "Robertson (1966); reference: SciPy Radau at rtol 1e-13 (ode/data/references.md), agreeing with CVODE to 1e-11",
        ..rober_problem()
    }
}

const VDPOL_EPS: f64 = 1e-6;

fn vdpol(_t: f64, y: &[f64], dy: &mut [f64]) {
    dy[0] = y[1];
    dy[1] = ((1.0 - y[0] * y[0]) * y[1] - y[0]) / VDPOL_EPS;
}

fn vdpol_jac(_t: f64, y: &[f64], j: &mut [f64]) {
    j[0] = 0.0;
    j[1] = (-2.0 * y[0] * y[1] - 1.0) / VDPOL_EPS;
    j[2] = 1.0;
    j[3] = (1.0 - y[0] * y[0]) / VDPOL_EPS;
}

/// VDPOL: the van der Pol oscillator in its scaled form, ε = 1e-6, to t = 2.
pub fn vdpol_problem() -> Reference {
    Reference {
        name: "vdpol",
        description: "van der Pol oscillator, scaled form eps = 1e-6, t = 2 (stiff)",
        t0: 0.0,
        t1: 2.0,
        y0: vec![2.0, 0.0],
        names: ["y1", "y2"].iter().map(|s| s.to_string()).collect(),
        reference: Some(vec![0.1706167732170483e1, -0.8928097010247975e0]),
        eta: 1.0,
        rhs: vdpol,
        source: "Hairer & Wanner II, §IV.1; reference: Test Set for IVP Solvers (Bari), VDPOL",
        invariants: None,
        jac: Some(vdpol_jac),
        sparsity: None,
        sparse_jac: None,
        stiff: true,
        autonomous: true,
    }
}

fn hires(_t: f64, y: &[f64], dy: &mut [f64]) {
    dy[0] = -1.71 * y[0] + 0.43 * y[1] + 8.32 * y[2] + 0.0007;
    dy[1] = 1.71 * y[0] - 8.75 * y[1];
    dy[2] = -10.03 * y[2] + 0.43 * y[3] + 0.035 * y[4];
    dy[3] = 8.32 * y[1] + 1.71 * y[2] - 1.12 * y[3];
    dy[4] = -1.745 * y[4] + 0.43 * y[5] + 0.43 * y[6];
    dy[5] = -280.0 * y[5] * y[7] + 0.69 * y[3] + 1.71 * y[4] - 0.43 * y[5] + 0.69 * y[6];
    dy[6] = 280.0 * y[5] * y[7] - 1.81 * y[6];
    dy[7] = -dy[6];
}

fn hires_jac(_t: f64, y: &[f64], j: &mut [f64]) {
    j.iter_mut().for_each(|v| *v = 0.0);
    let mut set = |r: usize, c: usize, v: f64| j[c * 8 + r] = v;
    set(0, 0, -1.71);
    set(0, 1, 0.43);
    set(0, 2, 8.32);
    set(1, 0, 1.71);
    set(1, 1, -8.75);
    set(2, 2, -10.03);
    set(2, 3, 0.43);
    set(2, 4, 0.035);
    set(3, 1, 8.32);
    set(3, 2, 1.71);
    set(3, 3, -1.12);
    set(4, 4, -1.745);
    set(4, 5, 0.43);
    set(4, 6, 0.43);
    set(5, 3, 0.69);
    set(5, 4, 1.71);
    set(5, 5, -280.0 * y[7] - 0.43);
    set(5, 6, 0.69);
    set(5, 7, -280.0 * y[5]);
    set(6, 5, 280.0 * y[7]);
    set(6, 6, -1.81);
    set(6, 7, 280.0 * y[5]);
    set(7, 5, -280.0 * y[7]);
    set(7, 6, 1.81);
    set(7, 7, -280.0 * y[5]);
}

fn hires_invariants(y: &[f64]) -> Vec<(&'static str, f64)> {
    vec![("y7+y8", y[6] + y[7])]
}

/// HIRES: Schäfer's plant-physiology model (8 species) to t = 321.8122.
pub fn hires_problem() -> Reference {
    Reference {
        name: "hires",
        description: "HIRES plant physiology (8 equations), t = 321.8122 (stiff)",
        t0: 0.0,
        t1: 321.8122,
        y0: vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0057],
        names: (1..=8).map(|i| format!("y{i}")).collect(),
        reference: Some(vec![
            0.7371312573325668e-3,
            0.1442485726316185e-3,
            0.5888729740967575e-4,
            0.1175651343283149e-2,
            0.2386356198831331e-2,
            0.6238968252742796e-2,
            0.2849998395185769e-2,
            0.2850001604814231e-2,
        ]),
        eta: 1e-4,
        rhs: hires,
        source: "Schäfer (1975), Hairer & Wanner II, §IV.10; reference: Test Set for IVP Solvers (Bari), HIRES",
        invariants: Some(hires_invariants),
        jac: Some(hires_jac),
        sparsity: None,
        sparse_jac: None,
        stiff: true,
        autonomous: true,
    }
}

fn orego(_t: f64, y: &[f64], dy: &mut [f64]) {
    dy[0] = 77.27 * (y[1] + y[0] * (1.0 - 8.375e-6 * y[0] - y[1]));
    dy[1] = (y[2] - (1.0 + y[0]) * y[1]) / 77.27;
    dy[2] = 0.161 * (y[0] - y[2]);
}

fn orego_jac(_t: f64, y: &[f64], j: &mut [f64]) {
    j[0] = 77.27 * (1.0 - 2.0 * 8.375e-6 * y[0] - y[1]);
    j[1] = -y[1] / 77.27;
    j[2] = 0.161;
    j[3] = 77.27 * (1.0 - y[0]);
    j[4] = -(1.0 + y[0]) / 77.27;
    j[5] = 0.0;
    j[6] = 0.0;
    j[7] = 1.0 / 77.27;
    j[8] = -0.161;
}

/// OREGO: the Oregonator (Belousov–Zhabotinsky reaction) to t = 360.
pub fn orego_problem() -> Reference {
    Reference {
        name: "orego",
        description: "Oregonator (Belousov-Zhabotinsky), t = 360 (stiff)",
        t0: 0.0,
        t1: 360.0,
        y0: vec![1.0, 2.0, 3.0],
        names: ["y1", "y2", "y3"].iter().map(|s| s.to_string()).collect(),
        reference: Some(vec![0.1000814870318523e1, 0.1228178521549917e4, 0.1320554942846706e3]),
        eta: 1.0,
        rhs: orego,
        source: "Field & Noyes (1974), Hairer & Wanner II, §IV.10; reference: Hairer's OREGO driver, agreeing with SciPy Radau at rtol 1e-13 to 1.5e-13",
        invariants: None,
        jac: Some(orego_jac),
        sparsity: None,
        sparse_jac: None,
        stiff: true,
        autonomous: true,
    }
}

// BRUSS2D: 2-D Brusselator on an N×N periodic grid (SciMLBenchmarks' form).
const BRUSS_A: f64 = 3.4;
const BRUSS_B: f64 = 1.0;

fn bruss2d<const N: usize>(t: f64, y: &[f64], dy: &mut [f64]) {
    let nn = N * N;
    let dx = 1.0 / (N as f64 - 1.0);
    let a = 10.0 / (dx * dx);
    let (u, v) = y.split_at(nn);
    let (du, dv) = dy.split_at_mut(nn);
    for j in 0..N {
        let (jm, jp) = ((j + N - 1) % N, (j + 1) % N);
        let yj = j as f64 * dx;
        for i in 0..N {
            let (im, ip) = ((i + N - 1) % N, (i + 1) % N);
            let k = i + N * j;
            let lap = |w: &[f64]| {
                w[im + N * j] + w[ip + N * j] + w[i + N * jp] + w[i + N * jm] - 4.0 * w[k]
            };
            let (uk, vk) = (u[k], v[k]);
            let uuv = uk * uk * vk;
            let xi = i as f64 * dx;
            let forcing = if t >= 1.1 && (xi - 0.3).powi(2) + (yj - 0.6).powi(2) <= 0.01 {
                5.0
            } else {
                0.0
            };
            du[k] = a * lap(u) + BRUSS_B + uuv - (BRUSS_A + 1.0) * uk + forcing;
            dv[k] = a * lap(v) + BRUSS_A * uk - uuv;
        }
    }
}

fn bruss2d_sparsity<const N: usize>() -> Sparsity {
    let nn = N * N;
    let mut e = Vec::with_capacity(12 * nn);
    for j in 0..N {
        for i in 0..N {
            let k = i + N * j;
            for nb in [
                k,
                (i + N - 1) % N + N * j,
                (i + 1) % N + N * j,
                i + N * ((j + 1) % N),
                i + N * ((j + N - 1) % N),
            ] {
                e.push((nb, k)); // ∂u_nb/∂u_k
                e.push((nn + nb, nn + k)); // ∂v_nb/∂v_k
            }
            e.push((nn + k, k)); // ∂v_k/∂u_k
            e.push((k, nn + k)); // ∂u_k/∂v_k
        }
    }
    Sparsity::from_entries(2 * nn, &e).expect("a valid stencil")
}

fn bruss2d_jac<const N: usize>(_t: f64, y: &[f64], vals: &mut [f64]) {
    // Walk the pattern in its own (column, sorted row) order.
    let nn = N * N;
    let dx = 1.0 / (N as f64 - 1.0);
    let a = 10.0 / (dx * dx);
    let p = bruss2d_pattern_cached::<N>();
    for col in 0..2 * nn {
        for q in p.col_ptr()[col]..p.col_ptr()[col + 1] {
            let row = p.row_idx()[q];
            let cell = row % nn;
            let (u, v) = (y[cell], y[nn + cell]);
            vals[q] = match (row < nn, col < nn) {
                (true, true) if row == col => -4.0 * a + 2.0 * u * v - (BRUSS_A + 1.0),
                (true, true) => a,
                (true, false) => u * u,
                (false, true) => BRUSS_A - 2.0 * u * v,
                (false, false) if row == col => -4.0 * a - u * u,
                (false, false) => a,
            };
        }
    }
}

/// The pattern built once per N (the Jacobian walks it every evaluation).
fn bruss2d_pattern_cached<const N: usize>() -> &'static Sparsity {
    use std::sync::OnceLock;
    static CACHE: OnceLock<std::sync::Mutex<Vec<(usize, &'static Sparsity)>>> = OnceLock::new();
    let m = CACHE.get_or_init(|| std::sync::Mutex::new(Vec::new()));
    let mut g = m.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = g.iter().find(|(n, _)| *n == N) {
        return p;
    }
    let p: &'static Sparsity = Box::leak(Box::new(bruss2d_sparsity::<N>()));
    g.push((N, p));
    p
}

fn bruss2d_y0(n: usize) -> Vec<f64> {
    let dx = 1.0 / (n as f64 - 1.0);
    let mut y = vec![0.0; 2 * n * n];
    for j in 0..n {
        for i in 0..n {
            let (x, yy) = (i as f64 * dx, j as f64 * dx);
            y[i + n * j] = 22.0 * (yy * (1.0 - yy)).powf(1.5);
            y[n * n + i + n * j] = 27.0 * (x * (1.0 - x)).powf(1.5);
        }
    }
    y
}

fn parse_reference(text: &str) -> Vec<f64> {
    text.lines().filter_map(|l| l.trim().parse().ok()).collect()
}

/// BRUSS2D on an N×N grid (n = 2N²), t ∈ [0, 1] (before the forcing switches on):
/// sparse, 6 Jacobian entries per column, |λ| up to about 80(N−1)². N is 16, 32, 64
/// or 128; the reference (SciPy Radau at rtol 1e-13, agreeing with CVODE to 3e-11) is
/// stored for 16, 32 and 64.
pub fn bruss2d_problem(n: usize) -> Option<Reference> {
    let (rhs, sparsity, jac, reference): (RhsFn, fn() -> Sparsity, RhsFn, Option<&str>) = match n {
        16 => (
            bruss2d::<16>,
            bruss2d_sparsity::<16>,
            bruss2d_jac::<16>,
            Some(include_str!("../data/bruss2d_16.txt")),
        ),
        32 => (
            bruss2d::<32>,
            bruss2d_sparsity::<32>,
            bruss2d_jac::<32>,
            Some(include_str!("../data/bruss2d_32.txt")),
        ),
        64 => (
            bruss2d::<64>,
            bruss2d_sparsity::<64>,
            bruss2d_jac::<64>,
            Some(include_str!("../data/bruss2d_64.txt")),
        ),
        128 => (
            bruss2d::<128>,
            bruss2d_sparsity::<128>,
            bruss2d_jac::<128>,
            None,
        ),
        _ => return None,
    };
    let name: &'static str = match n {
        16 => "bruss2d_16",
        32 => "bruss2d_32",
        64 => "bruss2d_64",
        _ => "bruss2d_128",
    };
    let nn = n * n;
    Some(Reference {
        name,
        description: "2-D Brusselator reaction-diffusion, periodic N×N grid, t = 1 (stiff, sparse)",
        t0: 0.0,
        t1: 1.0,
        y0: bruss2d_y0(n),
        names: (0..2 * nn)
            .map(|k| {
                if k < nn {
                    format!("u{k}")
                } else {
                    format!("v{}", k - nn)
                }
            })
            .collect(),
        reference: reference.map(parse_reference),
        eta: 1.0,
        rhs,
        source:
            "Hairer & Wanner II, §IV.10; SciMLBenchmarks' 2-D Brusselator (A = 3.4, B = 1, α = 10)",
        invariants: None,
        jac: None,
        sparsity: Some(sparsity),
        sparse_jac: Some(jac),
        stiff: true,
        autonomous: false,
    })
}

/// Every built-in problem.
pub fn all() -> Vec<Reference> {
    vec![
        kepler_problem(),
        aren_problem(),
        plei_problem(),
        decay_problem(),
        rotation_problem(),
        oscillator_problem(),
        rober_problem(),
        rober40_problem(),
        vdpol_problem(),
        hires_problem(),
        orego_problem(),
    ]
}

/// Looks a problem up by name (case-insensitive).
pub fn by_name(name: &str) -> Option<Reference> {
    let lower = name.to_ascii_lowercase();
    if let Some(n) = lower.strip_prefix("bruss2d_").and_then(|n| n.parse().ok()) {
        return bruss2d_problem(n);
    }
    all()
        .into_iter()
        .find(|p| p.name.eq_ignore_ascii_case(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metric_is_the_peers_one() {
        assert_eq!(relative_error(&[1.0, 2.0], &[1.0, 1.0], 1.0), 0.5);
        assert_eq!(relative_error(&[f64::NAN], &[1.0], 1.0), f64::INFINITY);
        assert_eq!(relative_error(&[1.0], &[1.0, 2.0], 1.0), f64::INFINITY);
    }

    #[test]
    fn oscillator_reference_satisfies_the_ode() {
        // The closed form x(t) = e^{αt}(cos βt − (α/β) sin βt), α = −0.1, β = √3.99,
        // written out again here: it starts at (1, 0), its central differences are
        // (v, f₂(x, v)) to 1e-8 (δ = 1e-4, error O(δ²)), and it is the reference at t1.
        let p = oscillator_problem();
        let (a, b) = (-0.1f64, 3.99f64.sqrt());
        let x = |t: f64| (a * t).exp() * ((b * t).cos() - (a / b) * (b * t).sin());
        let r = p.reference.clone().unwrap();
        assert!((x(0.0) - 1.0).abs() < 1e-15 && (x(p.t1) - r[0]).abs() < 1e-15);
        let d = 1e-4;
        for t in [0.0, 1.3, 4.7, p.t1] {
            let v = (x(t + d) - x(t - d)) / (2.0 * d);
            let acc = (x(t + d) - 2.0 * x(t) + x(t - d)) / (d * d);
            let mut dy = [0.0; 2];
            p.f(t, &[x(t), v], &mut dy);
            assert!((dy[0] - v).abs() < 1e-12, "x' at t = {t}");
            assert!(
                (dy[1] - acc).abs() < 1e-6,
                "x'' at t = {t}: {} vs {acc}",
                dy[1]
            );
            if t == 0.0 {
                assert!(v.abs() < 1e-8, "v(0) = {v}");
            }
            if t == p.t1 {
                assert!((v - r[1]).abs() < 1e-8, "v(t1) = {v} vs {}", r[1]);
            }
        }
    }
}
