//! NAND, the Bari test set's NAND gate: a MOS circuit of 14 node potentials written as
//! C(y)·y' = g(t, y), index 0: the capacitance matrix depends on the state but stays
//! nonsingular, so the problem is the ODE y' = C(y)⁻¹ g(t, y), solved here with one
//! small elimination per evaluation.

use super::mos::{self, Junction, Mos, Pulse};
use super::Reference;

/// The circuit's resistances (kΩ), capacitances (nF scaled as in the test set), the
/// channel-length modulation δ, the diodes' saturation current and thermal voltage,
/// and the supply and bulk voltages (the test set's `nand.f` and deTestSet's defaults).
mod par {
    pub const RGS: f64 = 4.0;
    pub const RGD: f64 = 4.0;
    pub const RBS: f64 = 10.0;
    pub const RBD: f64 = 10.0;
    pub const CGS: f64 = 0.6e-4;
    pub const CGD: f64 = 0.6e-4;
    pub const CBD: f64 = 2.4e-5;
    pub const C9: f64 = 0.5e-4;
    pub const DELTA: f64 = 0.2e-1;
    pub const CURIS: f64 = 1e-14;
    pub const VTH: f64 = 25.85;
    pub const VDD: f64 = 5.0;
    pub const VBB: f64 = -2.5;
}

/// The depletion-type transistor.
const DEPLETION: Mos = Mos {
    vt0: -2.43,
    gamma: 0.2,
    phi: 1.28,
    beta: 5.35e-4,
};

/// The enhancement-type transistors, for V_DS > 0 and V_DS < 0: the test set's source
/// gives them β = 1.748e-3 and 1.748e-4 (its reference solution was computed so).
const ENHANCEMENT: (Mos, Mos) = (
    Mos {
        vt0: 0.2,
        gamma: 0.035,
        phi: 1.01,
        beta: 1.748e-3,
    },
    Mos {
        vt0: 0.2,
        gamma: 0.035,
        phi: 1.01,
        beta: 1.748e-4,
    },
);

/// The bulk junctions.
const JUNCTION: Junction = Junction {
    curis: par::CURIS,
    vth: par::VTH,
    cbd: par::CBD,
};

/// The drain current of transistor kind `depletion` (otherwise enhancement) with its
/// five terminal voltages.
fn ids(depletion: bool, vds: f64, vgs: f64, vbs: f64, vgd: f64, vbd: f64) -> f64 {
    let (p, m) = if depletion {
        (DEPLETION, DEPLETION)
    } else {
        ENHANCEMENT
    };
    mos::ids(p, m, par::DELTA, vds, vgs, vbs, vgd, vbd)
}

fn diode(v: f64) -> f64 {
    JUNCTION.current(v)
}

fn cbdbs(v: f64) -> f64 {
    JUNCTION.capacitance(v)
}

const N: usize = 14;

/// g(t, y): the currents into each node (the test set's FCN).
fn currents(t: f64, y: &[f64], g: &mut [f64; N]) {
    use par::*;
    let (v1, v1d) = Pulse::volts5(5.0, 5.0, 5.0, 5.0, 20.0).at(t);
    let (v2, v2d) = Pulse::volts5(15.0, 5.0, 15.0, 5.0, 40.0).at(t);
    let i1 = ids(
        true,
        y[1] - y[0],
        y[4] - y[0],
        y[2] - y[4],
        y[4] - y[1],
        y[3] - VDD,
    );
    let i2 = ids(
        false,
        y[6] - y[5],
        v1 - y[5],
        y[7] - y[9],
        v1 - y[6],
        y[8] - y[4],
    );
    let i3 = ids(
        false,
        y[11] - y[10],
        v2 - y[10],
        y[12],
        v2 - y[11],
        y[13] - y[9],
    );
    g[0] = -(y[0] - y[4]) / RGS - i1;
    g[1] = -(y[1] - VDD) / RGD + i1;
    g[2] = -(y[2] - VBB) / RBS + diode(y[2] - y[4]);
    g[3] = -(y[3] - VBB) / RBD + diode(y[3] - VDD);
    g[4] = -(y[4] - y[0]) / RGS - diode(y[2] - y[4]) - (y[4] - y[6]) / RGD - diode(y[8] - y[4]);
    g[5] = CGS * v1d - (y[5] - y[9]) / RGS - i2;
    g[6] = CGD * v1d - (y[6] - y[4]) / RGD + i2;
    g[7] = -(y[7] - VBB) / RBS + diode(y[7] - y[9]);
    g[8] = -(y[8] - VBB) / RBD + diode(y[8] - y[4]);
    g[9] = -(y[9] - y[5]) / RGS - diode(y[7] - y[9]) - (y[9] - y[11]) / RGD - diode(y[13] - y[9]);
    g[10] = CGS * v2d - y[10] / RGS - i3;
    g[11] = CGD * v2d - (y[11] - y[9]) / RGD + i3;
    g[12] = -(y[12] - VBB) / RBS + diode(y[12]);
    g[13] = -(y[13] - VBB) / RBD + diode(y[13] - y[9]);
}

/// C(y), row by row (the test set's CAP).
fn capacitance(y: &[f64], c: &mut [[f64; N]; N]) {
    use par::*;
    *c = [[0.0; N]; N];
    let (b35, b4, b95, b810, b1410, b13) = (
        cbdbs(y[2] - y[4]),
        cbdbs(y[3] - VDD),
        cbdbs(y[8] - y[4]),
        cbdbs(y[7] - y[9]),
        cbdbs(y[13] - y[9]),
        cbdbs(y[12]),
    );
    (c[0][0], c[0][4]) = (CGS, -CGS);
    (c[1][1], c[1][4]) = (CGD, -CGD);
    (c[2][2], c[2][4]) = (b35, -b35);
    c[3][3] = b4;
    (c[4][0], c[4][1], c[4][2]) = (-CGS, -CGD, -b35);
    c[4][4] = CGS + CGD + b35 + b95 + C9;
    c[4][8] = -b95;
    c[5][5] = CGS;
    c[6][6] = CGD;
    (c[7][7], c[7][9]) = (b810, -b810);
    (c[8][4], c[8][8]) = (-b95, b95);
    c[9][7] = -b810;
    c[9][9] = b810 + b1410 + C9;
    c[9][13] = -b1410;
    c[10][10] = CGS;
    c[11][11] = CGD;
    c[12][12] = b13;
    (c[13][9], c[13][13]) = (-b1410, b1410);
}

/// Solves a·x = b in place (x into b) by Gaussian elimination with partial pivoting;
/// a singular matrix gives NaN.
fn solve_in_place(a: &mut [[f64; N]; N], b: &mut [f64; N]) {
    for k in 0..N {
        let p = (k..N)
            .max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))
            .unwrap_or(k);
        a.swap(k, p);
        b.swap(k, p);
        let d = a[k][k];
        for i in k + 1..N {
            let m = a[i][k] / d;
            if m != 0.0 {
                for j in k..N {
                    a[i][j] -= m * a[k][j];
                }
                b[i] -= m * b[k];
            }
        }
    }
    for k in (0..N).rev() {
        let s: f64 = (k + 1..N).map(|j| a[k][j] * b[j]).sum();
        b[k] = (b[k] - s) / a[k][k];
    }
}

fn nand(t: f64, y: &[f64], f: &mut [f64]) {
    let mut g = [0.0; N];
    let mut c = [[0.0; N]; N];
    currents(t, y, &mut g);
    capacitance(y, &mut c);
    solve_in_place(&mut c, &mut g);
    f.copy_from_slice(&g);
}

/// The pulses' corners, where f jumps: every multiple of 5 inside the span (without
/// them bdf, ndf, rodas4 and rodas5p underflow at a corner at rtol 1e-10).
const NAND_STOPS: [f64; 15] = mos::multiples(5.0);

/// NAND: the NAND gate of the Bari test set (Günther & Rentrop 1993): 14 node
/// potentials of two enhancement and one depletion MOSFET driven by two trapezoidal
/// pulses, t ∈ [0, 80]; C(y)·y' = g(t, y) with C nonsingular, taken as y' = C⁻¹g. The
/// pulses' derivatives jump at their corners, so f does too (every 5 time units: the
/// problem's stops).
pub fn nand_problem() -> Reference {
    use par::VBB;
    Reference {
        name: "nand",
        description: "NAND gate, C(y)·y' = g(t, y), n = 14, t = 80 (stiff, pulsed)",
        t0: 0.0,
        t1: 80.0,
        y0: vec![
            5.0, 5.0, VBB, VBB, 5.0, 3.62385, 5.0, VBB, VBB, 3.62385, 0.0, 3.62385, VBB, VBB,
        ],
        names: (1..=N).map(|i| format!("y{i}")).collect(),
        reference: Some(vec![
            0.4971088699385777e1,
            0.4999752103929311e1,
            -0.2499998781491227e1,
            -0.2499999999999975e1,
            0.4970837023296724e1,
            -0.2091214032073855,
            0.4970593243278363e1,
            -0.2500077409198803e1,
            -0.2499998781491227e1,
            -0.2090289583878100,
            -0.2399999999966269e-3,
            -0.2091214032073855,
            -0.2499999999999991e1,
            -0.2500077409198803e1,
        ]),
        eta: 1e-4,
        source: "Günther & Rentrop (1993); reference: Test Set for IVP Solvers (Bari), NAND (PSIDE at rtol = atol = 1e-16)",
        stiff: true,
        autonomous: false,
        stops: &NAND_STOPS,
        ..Reference::of(nand)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_derivative_solves_the_network_equation() {
        // C(y)·f(t, y) = g(t, y) off the initial state, at a time inside a rising edge.
        let p = nand_problem();
        let y: Vec<f64> =
            p.y0.iter()
                .enumerate()
                .map(|(i, v)| v + 0.01 * (i as f64 - 6.0))
                .collect();
        let t = 6.5;
        let mut f = vec![0.0; N];
        (p.rhs)(t, &y, &mut f);
        let (mut g, mut c) = ([0.0; N], [[0.0; N]; N]);
        currents(t, &y, &mut g);
        capacitance(&y, &mut c);
        for i in 0..N {
            let cf: f64 = (0..N).map(|j| c[i][j] * f[j]).sum();
            assert!(
                (cf - g[i]).abs() <= 1e-12 * (1.0 + g[i].abs()),
                "row {i}: {cf} vs {}",
                g[i]
            );
        }
    }
}
