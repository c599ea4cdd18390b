//! The two mechanical problems of the stiff test sets: PLATE (a plate under a passing
//! load, 80 equations, linear and non-autonomous) and BEAM (an elastic beam, 80
//! equations, nonlinear with eigenvalues on the imaginary axis), from Hairer & Wanner,
//! Solving ODEs II, §IV.10 and §IV.1, with the test sets' references.

use super::Reference;

mod plate {
    /// Grid points in x and y, the rows the load runs along, damping ω, stiffness σ and
    /// the load's weight.
    pub const NX: usize = 8;
    pub const NY: usize = 5;
    pub const ROWS: [usize; 2] = [2, 4];
    pub const OMEGA: f64 = 1000.0;
    pub const SIGMA: f64 = 100.0;
    pub const WEIGHT: f64 = 200.0;
    /// Unknowns of the displacement (the velocities follow).
    pub const HALF: usize = NX * NY;
    pub const DX: f64 = 2.0 / (NX as f64 + 1.0);
    /// σ/Δx⁴, the stencil's scale.
    const FAC: f64 = SIGMA / (DX * DX * DX * DX);

    /// σ/Δx⁴ times the clamped 13-point biharmonic ΔΔ at grid point (i, j) (1-based),
    /// as (neighbour offset in x, in y, coefficient) over the points inside the plate.
    pub fn stencil(i: usize, j: usize, mut each: impl FnMut(usize, f64)) {
        let fac = FAC;
        let k = (i - 1) + NX * (j - 1);
        let (ii, jj) = (i as isize, j as isize);
        let inside = |di: isize, dj: isize| {
            let (a, b) = (ii + di, jj + dj);
            a >= 1 && a <= NX as isize && b >= 1 && b <= NY as isize
        };
        let at = |di: isize, dj: isize| (k as isize + di + NX as isize * dj) as usize;
        // The centre carries 16 plus one for every direct neighbour inside (the
        // clamped edge folds the missing neighbour's mirror image onto it).
        let mut centre = 16.0;
        for (di, dj) in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
            if inside(di, dj) {
                centre += 1.0;
                each(at(di, dj), -8.0 * fac);
            }
        }
        each(k, centre * fac);
        for (di, dj) in [(-1, -1), (1, -1), (-1, 1), (1, 1)] {
            if inside(di, dj) {
                each(at(di, dj), 2.0 * fac);
            }
        }
        for (di, dj) in [(-2, 0), (2, 0), (0, -2), (0, 2)] {
            if inside(di, dj) {
                each(at(di, dj), fac);
            }
        }
    }
}

fn plate(t: f64, y: &[f64], f: &mut [f64]) {
    use plate::*;
    for j in 1..=NY {
        for i in 1..=NX {
            let k = (i - 1) + NX * (j - 1);
            f[k] = y[HALF + k];
            let mut bend = 0.0;
            stencil(i, j, |q, c| bend += c * y[q]);
            // The car's two axles cross the plate along rows 2 and 4.
            let force = if ROWS.contains(&j) {
                let xi = i as f64 * DX;
                (-5.0 * (t - xi - 2.0).powi(2)).exp() + (-5.0 * (t - xi - 5.0).powi(2)).exp()
            } else {
                0.0
            };
            f[HALF + k] = -OMEGA * y[HALF + k] - bend + WEIGHT * force;
        }
    }
}

fn plate_jac(_t: f64, _y: &[f64], jac: &mut [f64]) {
    use plate::*;
    let n = 2 * HALF;
    jac.iter_mut().for_each(|v| *v = 0.0);
    // Column-major: jac[col * n + row].
    for j in 1..=NY {
        for i in 1..=NX {
            let k = (i - 1) + NX * (j - 1);
            jac[(HALF + k) * n + k] = 1.0;
            stencil(i, j, |q, c| jac[q * n + HALF + k] = -c);
            jac[(HALF + k) * n + HALF + k] = -OMEGA;
        }
    }
}

/// PLATE over t ∈ [0, 7] from rest: displacements near 1e-3 … 1e-2, so η = 1e-3
/// compares them relatively down to that size. Linear with a constant Jacobian: the
/// bending stiffness K has eigenvalues 6.2e3 … 2.4e6, so λ² + ωλ + k = 0 puts the
/// system's between −994 and −6.2 in real part, with imaginary parts up to ±1460.
pub fn plate_problem() -> Reference {
    Reference {
        name: "plate",
        description: "a clamped plate under a passing load, 80 equations, t = 7 (stiff, linear)",
        t0: 0.0,
        t1: 7.0,
        y0: vec![0.0; 2 * plate::HALF],
        names: (1..=plate::HALF)
            .map(|k| format!("u{k}"))
            .chain((1..=plate::HALF).map(|k| format!("v{k}")))
            .collect(),
        reference: Some(PLATE_REFERENCE.to_vec()),
        eta: 1e-3,
        source: "Hairer & Wanner, Solving ODEs II, §IV.10 (PLATE), with its reference",
        jac: Some(plate_jac),
        stiff: true,
        autonomous: false,
        ..Reference::of(plate)
    }
}

#[rustfmt::skip]
const PLATE_REFERENCE: [f64; 80] = [
    0.000490143813851336, 0.000980081485560611, 0.001462893811482190, 0.001915822464411935,
    0.002285152533727002, 0.002461353376688549, 0.002254597413097122, 0.001438312591933600,
    0.000849025149228402, 0.001697885005625757, 0.002535239886068847, 0.003323989552181772,
    0.003977902193560667, 0.004320231736082990, 0.004025679955083897, 0.002643206356123840,
    0.000980287627702671, 0.001960162971121222, 0.002925787622964379, 0.003831644928823870,
    0.004570305067454005, 0.004922706753377098, 0.004509194826194244, 0.002876625183867201,
    0.000849025149228402, 0.001697885005625757, 0.002535239886068847, 0.003323989552181772,
    0.003977902193560667, 0.004320231736082990, 0.004025679955083897, 0.002643206356123840,
    0.000490143813851336, 0.000980081485560611, 0.001462893811482190, 0.001915822464411935,
    0.002285152533727002, 0.002461353376688549, 0.002254597413097122, 0.001438312591933600,
    -0.001177590304545409, -0.002409005827992214, -0.003722140831656533, -0.005078780056048207,
    -0.006302661811097914, -0.006973399942926759, -0.006394575120415784, -0.003960464551310118,
    -0.002040148244040460, -0.004174829877953482, -0.006456510337516159, -0.008832503276738242,
    -0.011029624807177369, -0.012352389570141255, -0.011524177328690540, -0.007253301886026949,
    -0.002355180609090818, -0.004818011655984428, -0.007444281663313065, -0.010157560112096413,
    -0.012605323622195828, -0.013946799885853517, -0.012789150240831569, -0.007920929102620235,
    -0.002040148244040460, -0.004174829877953482, -0.006456510337516159, -0.008832503276738242,
    -0.011029624807177369, -0.012352389570141255, -0.011524177328690540, -0.007253301886026949,
    -0.001177590304545409, -0.002409005827992214, -0.003722140831656533, -0.005078780056048207,
    -0.006302661811097914, -0.006973399942926759, -0.006394575120415784, -0.003960464551310118,
];

/// BEAM's segments.
const BEAM_N: usize = 40;

fn beam(t: f64, y: &[f64], f: &mut [f64]) {
    const N: usize = BEAM_N;
    let nf = N as f64;
    let (n2, n4) = (nf * nf, nf * nf * nf * nf);
    let (th, om) = y.split_at(N);
    // The end force (−1.5 sin²t, 1.5 sin²t) until t = π, none after.
    let load = if t <= std::f64::consts::PI {
        1.5 * t.sin() * t.sin()
    } else {
        0.0
    };
    let (fx, fy) = (-load, load);
    // v = n⁴ (the second difference with the beam's end conditions) + n² (fy cos θ − fx sin θ).
    let mut v = [0.0; N];
    for i in 0..N {
        // The clamped end: −3θ1 + θ2; the free end: θ_{n−1} − θ_n.
        let left = if i == 0 { -th[0] } else { th[i - 1] };
        let right = if i + 1 == N { th[i] } else { th[i + 1] };
        v[i] = (left - 2.0 * th[i] + right) * n4 + n2 * (fy * th[i].cos() - fx * th[i].sin());
    }
    // C (tridiagonal: 1, 2, …, 2, 3 on the diagonal, −cos(θ_l − θ_{l±1}) beside it) and
    // D (−sin(θ_l − θ_{l±1}) beside the diagonal): w = D v + ω², u = C⁻¹ w, θ'' = C v + D u.
    let mut c = [0.0; N]; // c[i] = cos(θ_i − θ_{i−1}), i ≥ 1
    let mut s = [0.0; N]; // s[i] = sin(θ_i − θ_{i−1})
    for i in 1..N {
        (s[i], c[i]) = (th[i] - th[i - 1]).sin_cos();
    }
    let diag = |i: usize| {
        if i == 0 {
            1.0
        } else if i + 1 == N {
            3.0
        } else {
            2.0
        }
    };
    // D[l][l−1] = −sin(θ_l − θ_{l−1}) = −s[l]; D[l][l+1] = −sin(θ_l − θ_{l+1}) = s[l+1].
    let mut w = [0.0; N];
    for i in 0..N {
        let mut d = om[i] * om[i];
        if i > 0 {
            d -= s[i] * v[i - 1];
        }
        if i + 1 < N {
            d += s[i + 1] * v[i + 1];
        }
        w[i] = d;
    }
    // Thomas algorithm on C (symmetric, off-diagonal −c).
    let mut diag_mod = [0.0; N];
    diag_mod[0] = diag(0);
    for i in 1..N {
        let q = -c[i] / diag_mod[i - 1];
        diag_mod[i] = diag(i) + q * c[i];
        w[i] -= q * w[i - 1];
    }
    let mut u = [0.0; N];
    u[N - 1] = w[N - 1] / diag_mod[N - 1];
    for i in (0..N - 1).rev() {
        u[i] = (w[i] + c[i + 1] * u[i + 1]) / diag_mod[i];
    }
    f[..N].copy_from_slice(om);
    for i in 0..N {
        let mut a = diag(i) * v[i];
        if i > 0 {
            a += -c[i] * v[i - 1] - s[i] * u[i - 1];
        }
        if i + 1 < N {
            a += -c[i + 1] * v[i + 1] + s[i + 1] * u[i + 1];
        }
        f[N + i] = a;
    }
}

/// BEAM over t ∈ [0, 5] from rest: angles θ and their rates, of order 0.01 … 1, so η = 1
/// compares them absolutely. Its Jacobian has eigenvalues near the imaginary axis up to
/// about ±6400i, where BDF of order above 2 is unstable (Hairer & Wanner restrict it).
pub fn beam_problem() -> Reference {
    Reference {
        name: "beam",
        description: "an elastic beam under an end load, 80 equations, t = 5 (stiff, oscillatory)",
        t0: 0.0,
        t1: 5.0,
        y0: vec![0.0; 2 * BEAM_N],
        names: (1..=BEAM_N)
            .map(|k| format!("theta{k}"))
            .chain((1..=BEAM_N).map(|k| format!("omega{k}")))
            .collect(),
        reference: Some(BEAM_REFERENCE.to_vec()),
        eta: 1.0,
        source: "Hairer & Wanner, Solving ODEs II, §IV.1 (BEAM); reference: Test Set for IVP Solvers (Bari), BEAM",
        stiff: true,
        autonomous: false,
        ..Reference::of(beam)
    }
}

/// y(5): the test set's digits (`beam.f`, whose values a public port carries without
/// their decimal exponents, restored here by order of magnitude), confirmed by rodas5p at
/// rtol = atol = 1e-13 to 1.2e-13 in the angles and 2.9e-10 in the rates.
#[rustfmt::skip]
const BEAM_REFERENCE: [f64; 80] = [
    -0.005792366591285007, -0.01695298550721735, -0.02769103312973094, -0.038008156558791584,
    -0.04790616859743763, -0.057387104352745945, -0.06645327313454617, -0.07510730581979037,
    -0.08335219765414992, -0.09119134654647948, -0.09862858700132092, -0.1056682200378002,
    -0.1123150395409595, -0.1185743552727245, -0.1244520128755561, -0.1299544113264161,
    -0.1350885180610398, -0.1398618819194422, -0.1442826441015242, -0.1483595472463012,
    -0.1521019429001447, -0.1555197978061129, -0.1586236993420229, -0.1614248603702127,
    -0.1639351238193223, -0.1661669673440852, -0.1681335081778558, -0.1698485080602243,
    -0.1713263782440888, -0.1725821847462537, -0.1736316537975654, -0.1744911773840049,
    -0.1751778187863392, -0.1757093178712902, -0.1761040960228576, -0.1763812607175549,
    -0.1765606097564671, -0.1766626352260565, -0.176708527080746, -0.1767201761075488,
    0.03747362681329794, 0.1099117880217593, 0.1798360474312799, 0.2472427305442391,
    0.3121293820596567, 0.37449473770195, 0.4343386073492798, 0.4916620354601748,
    0.5464677854586807, 0.598760970262427, 0.648549361111074, 0.6958435169132503,
    0.7406572668520808, 0.7830081747813241, 0.8229176659201515, 0.860411030519056,
    0.8955175502377805, 0.9282708263127953, 0.9587089334522034, 0.9868747821728363,
    1.012816579961883, 1.036587736679858, 1.0582468264813552, 1.077857811433353,
    1.095490222005369, 1.111219164294898, 1.125125269286501, 1.137294526609229,
    1.147818025153607, 1.156792132004482, 1.164318845130183, 1.170505992596124,
    1.17546742429955, 1.179323003228859, 1.1821985862996671, 1.184226111223146,
    1.1855439098055751, 1.186297084203716, 1.186637618908127, 1.186724615113034,
];
