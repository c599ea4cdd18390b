//! The stiff reference problems with their analytic Jacobians: ROBER, VDPOL, HIRES,
//! OREGO, E5 and BRUSS2D (sparse).

use super::{Reference, RhsFn};
use crate::Sparsity;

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
        source: "Robertson (1966); reference: Test Set for IVP Solvers (Bari), ROBER",
        invariants: Some(mass_balance),
        jac: Some(rober_jac),
        stiff: true,
        ..Reference::of(rober)
    }
}

const E5_A: f64 = 7.89e-10;
const E5_B: f64 = 1.1e7;
const E5_C: f64 = 1.13e3;
/// C·M, as the test set writes it.
const E5_CM: f64 = 1.13e9;

/// E5 as the test set's `feval` computes it: y3' = y2' − y4', so that the linear
/// invariant y2 − y3 − y4 = 0 holds to rounding in every Runge–Kutta stage. Written
/// term by term instead (y3' = A y1 − B y1 y3 − C M y2 y3 + C y4), the rounding of the
/// largest terms (~1e-12 while y3 is ~1e-22 at the end) breaks the invariant by more
/// than y2 and y3 themselves, and no tolerance recovers them.
fn e5(_t: f64, y: &[f64], dy: &mut [f64]) {
    let prod1 = E5_A * y[0];
    let prod2 = E5_B * y[0] * y[2];
    let prod3 = E5_CM * y[1] * y[2];
    let prod4 = E5_C * y[3];
    dy[0] = -prod1 - prod2;
    dy[1] = prod1 - prod3;
    dy[3] = prod2 - prod4;
    dy[2] = dy[1] - dy[3];
}

fn e5_jac(_t: f64, y: &[f64], j: &mut [f64]) {
    // Rows of y1', y2' and y4' by column; y3''s row is y2''s − y4''s, as f is.
    // Column-major: j[col * 4 + row].
    let r1 = [-E5_A - E5_B * y[2], 0.0, -E5_B * y[0], 0.0];
    let r2 = [E5_A, -E5_CM * y[2], -E5_CM * y[1], 0.0];
    let r4 = [E5_B * y[2], 0.0, E5_B * y[0], -E5_C];
    for c in 0..4 {
        j[c * 4] = r1[c];
        j[c * 4 + 1] = r2[c];
        j[c * 4 + 2] = r2[c] - r4[c];
        j[c * 4 + 3] = r4[c];
    }
}

fn e5_balance(y: &[f64]) -> Vec<(&'static str, f64)> {
    vec![("y2-y3-y4", y[1] - y[2] - y[3])]
}

/// E5: the pyrolysis problem of the stiff DETEST set, to t = 1e13 (rate constants
/// from 7.89e-10 to 1.13e9; at the end y1 ~ 1e-291 and y2, y3 ~ 8.9e-23, so η = 1e-24
/// compares them relatively).
pub fn e5_problem() -> Reference {
    Reference {
        name: "e5",
        description: "E5 pyrolysis (stiff DETEST), t = 1e13 (stiff, tiny values)",
        t0: 0.0,
        t1: 1e13,
        y0: vec![1.76e-3, 0.0, 0.0, 0.0],
        names: ["y1", "y2", "y3", "y4"].iter().map(|s| s.to_string()).collect(),
        reference: Some(vec![
            0.1152903278711829e-290,
            0.8867655517642120e-22,
            0.8854814626268838e-22,
            0.0,
        ]),
        eta: 1e-24,
        source: "Enright, Hull & Lindberg (1975), problem E5; reference: Test Set for IVP Solvers (Bari), E5",
        invariants: Some(e5_balance),
        jac: Some(e5_jac),
        stiff: true,
        ..Reference::of(e5)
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

/// POLLU's rate constants k1 … k25 (the test set's `pollu.f`).
const POLLU_K: [f64; 25] = [
    0.35, 26.6, 1.23e4, 8.6e-4, 8.2e-4, 1.5e4, 1.3e-4, 2.4e4, 1.65e4, 9e3, 2.2e-2, 1.2e4, 1.88,
    1.63e4, 4.8e6, 3.5e-4, 1.75e-2, 1e8, 4.44e11, 1.24e3, 2.1, 5.78, 4.74e-2, 1.78e3, 3.12,
];

fn pollu(_t: f64, y: &[f64], f: &mut [f64]) {
    let k = &POLLU_K;
    // The 25 reactions, r[i] for reaction i + 1, over species y[j] (j + 1 in the paper).
    let r = [
        k[0] * y[0],
        k[1] * y[1] * y[3],
        k[2] * y[4] * y[1],
        k[3] * y[6],
        k[4] * y[6],
        k[5] * y[6] * y[5],
        k[6] * y[8],
        k[7] * y[8] * y[5],
        k[8] * y[10] * y[1],
        k[9] * y[10] * y[0],
        k[10] * y[12],
        k[11] * y[9] * y[1],
        k[12] * y[13],
        k[13] * y[0] * y[5],
        k[14] * y[2],
        k[15] * y[3],
        k[16] * y[3],
        k[17] * y[15],
        k[18] * y[15],
        k[19] * y[16] * y[5],
        k[20] * y[18],
        k[21] * y[18],
        k[22] * y[0] * y[3],
        k[23] * y[18] * y[0],
        k[24] * y[19],
    ];
    f[0] =
        -r[0] - r[9] - r[13] - r[22] - r[23] + r[1] + r[2] + r[8] + r[10] + r[11] + r[21] + r[24];
    f[1] = -r[1] - r[2] - r[8] - r[11] + r[0] + r[20];
    f[2] = -r[14] + r[0] + r[16] + r[18] + r[21];
    f[3] = -r[1] - r[15] - r[16] - r[22] + r[14];
    f[4] = -r[2] + r[3] + r[3] + r[5] + r[6] + r[12] + r[19];
    f[5] = -r[5] - r[7] - r[13] - r[19] + r[2] + r[17] + r[17];
    f[6] = -r[3] - r[4] - r[5] + r[12];
    f[7] = r[3] + r[4] + r[5] + r[6];
    f[8] = -r[6] - r[7];
    f[9] = -r[11] + r[6] + r[8];
    f[10] = -r[8] - r[9] + r[7] + r[10];
    f[11] = r[8];
    f[12] = -r[10] + r[9];
    f[13] = -r[12] + r[11];
    f[14] = r[13];
    f[15] = -r[17] - r[18] + r[15];
    f[16] = -r[19];
    f[17] = r[19];
    f[18] = -r[20] - r[21] - r[23] + r[22] + r[24];
    f[19] = -r[24] + r[23];
}

/// POLLU: the air-pollution model of the Dutch National Institute of Public Health
/// (Verwer 1994): 20 species, 25 reactions, t ∈ [0, 60] (rate constants up to 4.4e11;
/// components from 0.3 down to 4e-17 at the end, so η = 1e-6 compares the smallest
/// absolutely).
pub fn pollu_problem() -> Reference {
    let mut y0 = vec![0.0; 20];
    (y0[1], y0[3], y0[6], y0[7], y0[8], y0[16]) = (0.2, 0.04, 0.1, 0.3, 0.01, 0.007);
    Reference {
        name: "pollu",
        description: "air pollution chemistry, 20 species, t = 60 (stiff)",
        t0: 0.0,
        t1: 60.0,
        y0,
        names: (1..=20).map(|i| format!("y{i}")).collect(),
        reference: Some(vec![
            0.5646255480022769e-1,
            0.1342484130422339,
            0.4139734331099427e-8,
            0.5523140207484359e-2,
            0.2018977262302196e-6,
            0.1464541863493966e-6,
            0.7784249118997964e-1,
            0.3245075353396018,
            0.7494013383880406e-2,
            0.1622293157301561e-7,
            0.1135863833257075e-7,
            0.2230505975721359e-2,
            0.2087162882798630e-3,
            0.1396921016840158e-4,
            0.8964884856898295e-2,
            0.4352846369330103e-17,
            0.6899219696263405e-2,
            0.1007803037365946e-3,
            0.1772146513969984e-5,
            0.5682943292316392e-4,
        ]),
        eta: 1e-6,
        source: "Verwer (1994); reference: Test Set for IVP Solvers (Bari), POLLU",
        stiff: true,
        ..Reference::of(pollu)
    }
}

/// RINGMOD's circuit: capacitances, resistances, inductances and the diodes' γ, δ
/// (the test set's `ringmod.f`).
mod ring {
    pub const C: f64 = 1.6e-8;
    pub const CS: f64 = 2e-12;
    pub const CP: f64 = 1e-8;
    pub const R: f64 = 25e3;
    pub const RP: f64 = 50.0;
    pub const LH: f64 = 4.45;
    pub const LS1: f64 = 2e-3;
    pub const LS2: f64 = 5e-4;
    pub const LS3: f64 = 5e-4;
    pub const RG1: f64 = 36.3;
    pub const RG2: f64 = 17.3;
    pub const RG3: f64 = 17.3;
    pub const RI: f64 = 50.0;
    pub const RC: f64 = 600.0;
    pub const GAMMA: f64 = 40.67286402e-9;
    pub const DELTA: f64 = 17.7493332;
}

fn ringmod(t: f64, y: &[f64], f: &mut [f64]) {
    use ring::*;
    let pi = std::f64::consts::PI;
    let uin1 = 0.5 * (2e3 * pi * t).sin();
    let uin2 = 2.0 * (2e4 * pi * t).sin();
    let ud1 = y[2] - y[4] - y[6] - uin2;
    let ud2 = -y[3] + y[5] - y[6] - uin2;
    let ud3 = y[3] + y[4] + y[6] + uin2;
    let ud4 = -y[2] - y[5] + y[6] + uin2;
    // The diodes' currents; an overflow (δ·u > 709) is infinite, a failed stage that
    // the methods retry with a smaller step (the test set's feval refuses it too).
    let q = |u: f64| GAMMA * ((DELTA * u).exp() - 1.0);
    let (q1, q2, q3, q4) = (q(ud1), q(ud2), q(ud3), q(ud4));
    f[0] = (y[7] - 0.5 * y[9] + 0.5 * y[10] + y[13] - y[0] / R) / C;
    f[1] = (y[8] - 0.5 * y[11] + 0.5 * y[12] + y[14] - y[1] / R) / C;
    f[2] = (y[9] - q1 + q4) / CS;
    f[3] = (-y[10] + q2 - q3) / CS;
    f[4] = (y[11] + q1 - q3) / CS;
    f[5] = (-y[12] - q2 + q4) / CS;
    f[6] = (-y[6] / RP + q1 + q2 - q3 - q4) / CP;
    f[7] = -y[0] / LH;
    f[8] = -y[1] / LH;
    f[9] = (0.5 * y[0] - y[2] - RG2 * y[9]) / LS2;
    f[10] = (-0.5 * y[0] + y[3] - RG3 * y[10]) / LS3;
    f[11] = (0.5 * y[1] - y[4] - RG2 * y[11]) / LS2;
    f[12] = (-0.5 * y[1] + y[5] - RG3 * y[12]) / LS3;
    f[13] = (-y[0] + uin1 - (RI + RG1) * y[13]) / LS1;
    f[14] = (-y[1] - (RC + RG1) * y[14]) / LS1;
}

fn ringmod_jac(t: f64, y: &[f64], j: &mut [f64]) {
    use ring::*;
    let uin2 = 2.0 * (2e4 * std::f64::consts::PI * t).sin();
    let ud1 = y[2] - y[4] - y[6] - uin2;
    let ud2 = -y[3] + y[5] - y[6] - uin2;
    let ud3 = y[3] + y[4] + y[6] + uin2;
    let ud4 = -y[2] - y[5] + y[6] + uin2;
    let qp = |u: f64| GAMMA * DELTA * (DELTA * u).exp();
    let (p1, p2, p3, p4) = (qp(ud1), qp(ud2), qp(ud3), qp(ud4));
    // Column-major: j[col * 15 + row], rows and columns counted from 1 as in the paper.
    let mut set = |r: usize, c: usize, v: f64| j[(c - 1) * 15 + r - 1] = v;
    set(1, 1, -1.0 / (C * R));
    set(1, 8, 1.0 / C);
    set(1, 10, -0.5 / C);
    set(1, 11, 0.5 / C);
    set(1, 14, 1.0 / C);
    set(2, 2, -1.0 / (C * R));
    set(2, 9, 1.0 / C);
    set(2, 12, -0.5 / C);
    set(2, 13, 0.5 / C);
    set(2, 15, 1.0 / C);
    set(3, 3, (-p1 - p4) / CS);
    set(3, 5, p1 / CS);
    set(3, 6, -p4 / CS);
    set(3, 7, (p1 + p4) / CS);
    set(3, 10, 1.0 / CS);
    set(4, 4, (-p2 - p3) / CS);
    set(4, 5, -p3 / CS);
    set(4, 6, p2 / CS);
    set(4, 7, (-p2 - p3) / CS);
    set(4, 11, -1.0 / CS);
    set(5, 3, p1 / CS);
    set(5, 4, -p3 / CS);
    set(5, 5, (-p1 - p3) / CS);
    set(5, 7, (-p1 - p3) / CS);
    set(5, 12, 1.0 / CS);
    set(6, 3, -p4 / CS);
    set(6, 4, p2 / CS);
    set(6, 6, (-p2 - p4) / CS);
    set(6, 7, (p2 + p4) / CS);
    set(6, 13, -1.0 / CS);
    set(7, 3, (p1 + p4) / CP);
    set(7, 4, (-p2 - p3) / CP);
    set(7, 5, (-p1 - p3) / CP);
    set(7, 6, (p2 + p4) / CP);
    set(7, 7, (-p1 - p2 - p3 - p4 - 1.0 / RP) / CP);
    set(8, 1, -1.0 / LH);
    set(9, 2, -1.0 / LH);
    set(10, 1, 0.5 / LS2);
    set(10, 3, -1.0 / LS2);
    set(10, 10, -RG2 / LS2);
    set(11, 1, -0.5 / LS3);
    set(11, 4, 1.0 / LS3);
    set(11, 11, -RG3 / LS3);
    set(12, 2, 0.5 / LS2);
    set(12, 5, -1.0 / LS2);
    set(12, 12, -RG2 / LS2);
    set(13, 2, -0.5 / LS3);
    set(13, 6, 1.0 / LS3);
    set(13, 13, -RG3 / LS3);
    set(14, 1, -1.0 / LS1);
    set(14, 14, -(RI + RG1) / LS1);
    set(15, 2, -1.0 / LS1);
    set(15, 15, -(RC + RG1) / LS1);
}

/// RINGMOD: the ring modulator (Horneber 1976; Kampowsky, Rentrop & Schmidt 1992), 15
/// voltages and currents driven at 1 kHz and 10 kHz, t ∈ [0, 1e-3]; eigenvalues to
/// about −1e12 and the diodes' exponentials make it among the test set's hardest.
pub fn ringmod_problem() -> Reference {
    Reference {
        name: "ringmod",
        description: "ring modulator circuit, n = 15, t = 1e-3 (stiff, oscillatory)",
        t0: 0.0,
        t1: 1e-3,
        y0: vec![0.0; 15],
        names: (1..=15).map(|i| format!("y{i}")).collect(),
        reference: Some(vec![
            -0.2339057358486745e-1,
            -0.7367485485540825e-2,
            0.2582956709291169,
            -0.4064465721283450,
            -0.4039455665149794,
            0.2607966765422943,
            0.1106761861269975,
            0.2939904342435596e-6,
            -0.2840029933642329e-7,
            0.7267198267264553e-3,
            0.7929487196960840e-3,
            -0.7255283495698965e-3,
            -0.7941401968526521e-3,
            0.7088495416976114e-4,
            0.2390059075236570e-4,
        ]),
        eta: 1e-6,
        source: "Horneber (1976); reference: Test Set for IVP Solvers (Bari), RINGMOD (RADAU at rtol = atol = 1e-12)",
        jac: Some(ringmod_jac),
        stiff: true,
        autonomous: false,
        ..Reference::of(ringmod)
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
        source: "Hairer & Wanner II, §IV.1; reference: Test Set for IVP Solvers (Bari), VDPOL",
        jac: Some(vdpol_jac),
        stiff: true,
        ..Reference::of(vdpol)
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
        source: "Schäfer (1975), Hairer & Wanner II, §IV.10; reference: Test Set for IVP Solvers (Bari), HIRES",
        invariants: Some(hires_invariants),
        jac: Some(hires_jac),
        stiff: true,
        ..Reference::of(hires)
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
        source: "Field & Noyes (1974), Hairer & Wanner II, §IV.10; reference: Hairer's OREGO driver, agreeing with SciPy Radau at rtol 1e-13 to 1.5e-13",
        jac: Some(orego_jac),
        stiff: true,
        ..Reference::of(orego)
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
            Some(include_str!("../../data/bruss2d_16.txt")),
        ),
        32 => (
            bruss2d::<32>,
            bruss2d_sparsity::<32>,
            bruss2d_jac::<32>,
            Some(include_str!("../../data/bruss2d_32.txt")),
        ),
        64 => (
            bruss2d::<64>,
            bruss2d_sparsity::<64>,
            bruss2d_jac::<64>,
            Some(include_str!("../../data/bruss2d_64.txt")),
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
        source:
            "Hairer & Wanner II, §IV.10; SciMLBenchmarks' 2-D Brusselator (A = 3.4, B = 1, α = 10)",
        sparsity: Some(sparsity),
        sparse_jac: Some(jac),
        stiff: true,
        autonomous: false,
        ..Reference::of(rhs)
    })
}
