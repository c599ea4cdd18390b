//! Differential-algebraic reference problems M·y' = f(t, y) with a singular constant M
//! (index 1): ROBER written with its conservation law, the Chemical Akzo Nobel problem
//! and the transistor amplifier, from the Bari "Test Set for IVP Solvers".

use super::{stiff::rober_problem, Reference};
use crate::problem::Mass;

fn rober_dae(_t: f64, y: &[f64], f: &mut [f64]) {
    f[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
    f[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] * y[1];
    f[2] = y[0] + y[1] + y[2] - 1.0;
}

fn rober_dae_jac(_t: f64, y: &[f64], j: &mut [f64]) {
    // Column-major: j[col * 3 + row].
    j[0] = -0.04;
    j[1] = 0.04;
    j[2] = 1.0;
    j[3] = 1e4 * y[2];
    j[4] = -1e4 * y[2] - 6e7 * y[1];
    j[5] = 1.0;
    j[6] = 1e4 * y[1];
    j[7] = -1e4 * y[1];
    j[8] = 1.0;
}

fn rober_dae_mass() -> Mass {
    Mass::diagonal(&[1.0, 1.0, 0.0]).expect("a valid diagonal")
}

/// ROBER as an index-1 DAE: y1 and y2 by their rate equations, y3 by the conservation
/// law 0 = y1 + y2 + y3 − 1, to t = 1e11 (the exact solution is ROBER's, so is the
/// reference).
pub fn rober_dae_problem() -> Reference {
    Reference {
        name: "rober_dae",
        description: "Robertson kinetics as an index-1 DAE (y3 = 1 - y1 - y2), t = 1e11",
        source: "Robertson (1966) with its conservation law as the algebraic equation; reference: Test Set for IVP Solvers (Bari), ROBER",
        rhs: rober_dae,
        jac: Some(rober_dae_jac),
        mass: Some(rober_dae_mass),
        ..rober_problem()
    }
}

const AKZO_K1: f64 = 18.7;
const AKZO_K2: f64 = 0.58;
const AKZO_K3: f64 = 0.09;
const AKZO_K4: f64 = 0.42;
const AKZO_KBIG: f64 = 34.4;
const AKZO_KLA: f64 = 3.3;
const AKZO_KS: f64 = 115.83;
const AKZO_PCO2: f64 = 0.9;
const AKZO_H: f64 = 737.0;

fn chemakzo(_t: f64, y: &[f64], f: &mut [f64]) {
    // y2 < 0 makes the rates NaN, which the implicit methods treat as a failed stage
    // and retry with a smaller step (the test set's feval returns an error there).
    let sq = y[1].sqrt();
    let r1 = AKZO_K1 * y[0].powi(4) * sq;
    let r2 = AKZO_K2 * y[2] * y[3];
    let r3 = AKZO_K2 / AKZO_KBIG * y[0] * y[4];
    let r4 = AKZO_K3 * y[0] * y[3] * y[3];
    let r5 = AKZO_K4 * y[5] * y[5] * sq;
    let fin = AKZO_KLA * (AKZO_PCO2 / AKZO_H - y[1]);
    f[0] = -2.0 * r1 + r2 - r3 - r4;
    f[1] = -0.5 * r1 - r4 - 0.5 * r5 + fin;
    f[2] = r1 - r2 + r3;
    f[3] = -r2 + r3 - 2.0 * r4;
    f[4] = r2 - r3 + r5;
    f[5] = AKZO_KS * y[0] * y[3] - y[5];
}

fn chemakzo_mass() -> Mass {
    Mass::diagonal(&[1.0, 1.0, 1.0, 1.0, 1.0, 0.0]).expect("a valid diagonal")
}

/// CHEMAKZO: the Chemical Akzo Nobel problem (n = 6, index 1), two species mixed while
/// carbon dioxide is added, t ∈ [0, 180]; y6 is algebraic (0 = Ks·y1·y4 − y6).
pub fn chemakzo_problem() -> Reference {
    Reference {
        name: "chemakzo",
        description: "Chemical Akzo Nobel, index-1 DAE, n = 6, t = 180",
        t0: 0.0,
        t1: 180.0,
        y0: vec![0.444, 0.00123, 0.0, 0.007, 0.0, AKZO_KS * 0.444 * 0.007],
        names: (1..=6).map(|i| format!("y{i}")).collect(),
        reference: Some(vec![
            0.1150794920661702,
            0.1203831471567715e-2,
            0.1611562887407974,
            0.3656156421249283e-3,
            0.1708010885264404e-1,
            0.4873531310307455e-2,
        ]),
        // Every component stays above 3e-4: η sets atol = 1e-4·rtol, hardly a floor.
        eta: 1e-4,
        source: "Akzo Nobel Central Research; Test Set for IVP Solvers (Bari), CHEMAKZO, with its reference",
        mass: Some(chemakzo_mass),
        stiff: true,
        ..Reference::of(chemakzo)
    }
}

const AMP_UB: f64 = 6.0;
const AMP_UF: f64 = 0.026;
const AMP_ALPHA: f64 = 0.99;
const AMP_BETA: f64 = 1e-6;
const AMP_R0: f64 = 1000.0;
const AMP_R: f64 = 9000.0;

fn transamp(t: f64, y: &[f64], f: &mut [f64]) {
    let ue = 0.1 * (200.0 * std::f64::consts::PI * t).sin();
    let g1 = AMP_BETA * (((y[1] - y[2]) / AMP_UF).exp() - 1.0);
    let g2 = AMP_BETA * (((y[4] - y[5]) / AMP_UF).exp() - 1.0);
    f[0] = (y[0] - ue) / AMP_R0;
    f[1] = y[1] / AMP_R + (y[1] - AMP_UB) / AMP_R + (1.0 - AMP_ALPHA) * g1;
    f[2] = y[2] / AMP_R - g1;
    f[3] = (y[3] - AMP_UB) / AMP_R + AMP_ALPHA * g1;
    f[4] = y[4] / AMP_R + (y[4] - AMP_UB) / AMP_R + (1.0 - AMP_ALPHA) * g2;
    f[5] = y[5] / AMP_R - g2;
    f[6] = (y[6] - AMP_UB) / AMP_R + AMP_ALPHA * g2;
    f[7] = y[7] / AMP_R;
}

fn transamp_jac(_t: f64, y: &[f64], j: &mut [f64]) {
    // Column-major: j[col * 8 + row]; g'(U) = β·exp(U/U_F)/U_F.
    let d1 = AMP_BETA * ((y[1] - y[2]) / AMP_UF).exp() / AMP_UF;
    let d2 = AMP_BETA * ((y[4] - y[5]) / AMP_UF).exp() / AMP_UF;
    let mut set = |r: usize, c: usize, v: f64| j[c * 8 + r] = v;
    set(0, 0, 1.0 / AMP_R0);
    set(1, 1, 2.0 / AMP_R + (1.0 - AMP_ALPHA) * d1);
    set(1, 2, -(1.0 - AMP_ALPHA) * d1);
    set(2, 1, -d1);
    set(2, 2, 1.0 / AMP_R + d1);
    set(3, 1, AMP_ALPHA * d1);
    set(3, 2, -AMP_ALPHA * d1);
    set(3, 3, 1.0 / AMP_R);
    set(4, 4, 2.0 / AMP_R + (1.0 - AMP_ALPHA) * d2);
    set(4, 5, -(1.0 - AMP_ALPHA) * d2);
    set(5, 4, -d2);
    set(5, 5, 1.0 / AMP_R + d2);
    set(6, 4, AMP_ALPHA * d2);
    set(6, 5, -AMP_ALPHA * d2);
    set(6, 6, 1.0 / AMP_R);
    set(7, 7, 1.0 / AMP_R);
}

fn transamp_mass() -> Mass {
    // Capacitors C_k = k·1e-6: C1, C3 and C5 join two nodes (rank-one blocks), C2 and
    // C4 lead to ground. Rank 5 of 8.
    let c = |k: f64| k * 1e-6;
    let n = 8;
    let mut m = vec![0.0; n * n];
    let mut set = |r: usize, col: usize, v: f64| m[col * n + r] = v;
    for (a, k) in [(0, 1.0), (3, 3.0), (6, 5.0)] {
        set(a, a, -c(k));
        set(a, a + 1, c(k));
        set(a + 1, a, c(k));
        set(a + 1, a + 1, -c(k));
    }
    set(2, 2, -c(2.0));
    set(5, 5, -c(4.0));
    Mass::dense(n, &m).expect("a valid dense matrix")
}

/// TRANSAMP: the transistor amplifier (n = 8, index 1), M·y' = f with a banded,
/// singular M that is not in semi-explicit form, t ∈ [0, 0.2].
pub fn transamp_problem() -> Reference {
    let y2 = AMP_UB / 2.0;
    Reference {
        name: "transamp",
        description: "transistor amplifier, index-1 DAE, non-diagonal singular M, n = 8, t = 0.2",
        t0: 0.0,
        t1: 0.2,
        y0: vec![0.0, y2, y2, AMP_UB, y2, y2, AMP_UB, 0.0],
        names: (1..=8).map(|i| format!("y{i}")).collect(),
        reference: Some(vec![
            -0.5562145012262709e-2,
            0.3006522471903042e1,
            0.2849958788608128e1,
            0.2926422536206241e1,
            0.2704617865010554e1,
            0.2761837778393145e1,
            0.4770927631616772e1,
            0.1236995868091548e1,
        ]),
        // η = 1e-2, atol = 1e-2·rtol: the algebraic direction y7 + y8 mixes y7 ~ 4 with
        // y8, which passes through zero, so rounding in y7 (~1e-15) already shows in
        // y8; atol = 1e-14 asks for less than that, and at rtol 1e-10 the methods other
        // than radau5 then shrink their steps to underflow. (|y1| = 5.6e-3 at the end
        // is measured against a floor of 1e-2.)
        eta: 1e-2,
        source: "Rentrop, Roche & Steinebach (1989); Test Set for IVP Solvers (Bari), TRANSAMP, with its reference",
        jac: Some(transamp_jac),
        mass: Some(transamp_mass),
        stiff: true,
        autonomous: false,
        ..Reference::of(transamp)
    }
}
