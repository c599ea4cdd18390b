//! The larger stiff problems of the Bari "Test Set for IVP Solvers": POLLU (air
//! pollution chemistry, 20 species) and RINGMOD (a ring modulator circuit, 15
//! equations), with their references.

use super::Reference;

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
