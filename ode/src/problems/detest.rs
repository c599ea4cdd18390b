//! The stiff DETEST set of Enright, Hull and Lindberg (BIT 15, 1975), in the form that
//! Enright and Pryce's STDTST package carries (ACM TOMS 13, 1987): 25 problems in five
//! classes plus the five chemical-kinetics problems F1–F5.
//!
//! - A: linear, real eigenvalues; B: linear, complex eigenvalues; C: nonlinear
//!   coupling (C1 from the transients into the smooth components, C2–C5 the other way,
//!   with β = 0.1, 1, 10, 20); D: nonlinear with real eigenvalues; E: nonlinear with
//!   complex eigenvalues; F: chemical kinetics from applications.
//! - Each problem's `eta` is the set's absolute-error scale for its components (the
//!   atol/rtol ratio the set is run with): 1 where the components are of order one,
//!   1e-10 where they decay to nothing, 1e-5 for E4 and F5.
//! - The end values are the set's where radau5 and rodas5p at rtol 1e-13 confirm them
//!   (test `detest_references_agree_with_two_methods` in the suite). Where the set's
//!   carried values are short of digits, the closed forms replace them (A1, A4, B1–B5,
//!   E4, and E1's steady state; test `the_linear_problems_end_values_are_their_closed_forms`),
//!   or three methods' agreed runs (C1's y1, E5, F3), which are 1e-8 … 3e-7 from the
//!   carried values in components that matter at the problem's scale.

use super::Reference;

fn a1(_t: f64, y: &[f64], f: &mut [f64]) {
    f[0] = -0.5 * y[0];
    f[1] = -y[1];
    f[2] = -100.0 * y[2];
    f[3] = -90.0 * y[3];
}

fn a2(_t: f64, y: &[f64], f: &mut [f64]) {
    f[0] = -1800.0 * y[0] + 900.0 * y[1];
    for i in 1..8 {
        f[i] = y[i - 1] - 2.0 * y[i] + y[i + 1];
    }
    f[8] = 1000.0 * y[7] - 2000.0 * y[8] + 1000.0;
}

fn a3(_t: f64, y: &[f64], f: &mut [f64]) {
    f[0] = -1e4 * y[0] + 100.0 * y[1] - 10.0 * y[2] + y[3];
    f[1] = -1000.0 * y[1] + 10.0 * y[2] - 10.0 * y[3];
    f[2] = -y[2] + 10.0 * y[3];
    f[3] = -0.1 * y[3];
}

fn a4(_t: f64, y: &[f64], f: &mut [f64]) {
    // y_i' = −i⁵ y_i, i = 1 … 10.
    for (i, (fi, yi)) in f.iter_mut().zip(y).enumerate() {
        *fi = -((i + 1) as f64).powi(5) * yi;
    }
}

fn b1(_t: f64, y: &[f64], f: &mut [f64]) {
    f[0] = -y[0] + y[1];
    f[1] = -100.0 * y[0] - y[1];
    f[2] = -100.0 * y[2] + y[3];
    f[3] = -1e4 * y[2] - 100.0 * y[3];
}

/// B2–B5: eigenvalues −10 ± αi, −4, −1, −0.5, −0.1.
fn b_class(alpha: f64, y: &[f64], f: &mut [f64]) {
    f[0] = -10.0 * y[0] + alpha * y[1];
    f[1] = -alpha * y[0] - 10.0 * y[1];
    f[2] = -4.0 * y[2];
    f[3] = -y[3];
    f[4] = -0.5 * y[4];
    f[5] = -0.1 * y[5];
}

fn b2(_t: f64, y: &[f64], f: &mut [f64]) {
    b_class(3.0, y, f)
}
fn b3(_t: f64, y: &[f64], f: &mut [f64]) {
    b_class(8.0, y, f)
}
fn b4(_t: f64, y: &[f64], f: &mut [f64]) {
    b_class(25.0, y, f)
}
fn b5(_t: f64, y: &[f64], f: &mut [f64]) {
    b_class(100.0, y, f)
}

fn c1(_t: f64, y: &[f64], f: &mut [f64]) {
    f[0] = -y[0] + y[1] * y[1] + y[2] * y[2] * y[2] + y[3] * y[3];
    f[1] = -10.0 * y[1] + 10.0 * (y[2] * y[2] + y[3] * y[3]);
    f[2] = -40.0 * y[2] + 40.0 * y[3] * y[3];
    f[3] = -100.0 * y[3] + 2.0;
}

/// C2–C5: the smooth y1 drives the fast y2 … y4 with strength β.
fn c_class(beta: f64, y: &[f64], f: &mut [f64]) {
    let (s1, s2, s3) = (y[0] * y[0], y[1] * y[1], y[2] * y[2]);
    f[0] = -y[0] + 2.0;
    f[1] = -10.0 * y[1] + beta * s1;
    f[2] = -40.0 * y[2] + 4.0 * beta * (s1 + s2);
    f[3] = -100.0 * y[3] + 10.0 * beta * (s1 + s2 + s3);
}

fn c2(_t: f64, y: &[f64], f: &mut [f64]) {
    c_class(0.1, y, f)
}
fn c3(_t: f64, y: &[f64], f: &mut [f64]) {
    c_class(1.0, y, f)
}
fn c4(_t: f64, y: &[f64], f: &mut [f64]) {
    c_class(10.0, y, f)
}
fn c5(_t: f64, y: &[f64], f: &mut [f64]) {
    c_class(20.0, y, f)
}

fn d1(_t: f64, y: &[f64], f: &mut [f64]) {
    f[0] = 0.2 * (y[1] - y[0]);
    f[1] = 10.0 * y[0] - (60.0 - 0.125 * y[2]) * y[1] + 0.125 * y[2];
    f[2] = 1.0;
}

fn d2(_t: f64, y: &[f64], f: &mut [f64]) {
    f[0] = -0.04 * y[0] + 0.01 * y[1] * y[2];
    f[1] = 400.0 * y[0] - 100.0 * y[1] * y[2] - 3000.0 * y[1] * y[1];
    f[2] = 30.0 * y[1] * y[1];
}

fn d3(_t: f64, y: &[f64], f: &mut [f64]) {
    let r = 100.0 * y[0] * y[1];
    f[0] = y[2] - r;
    f[1] = y[2] + 2.0 * y[3] - r - 2e4 * y[1] * y[1];
    f[2] = -y[2] + r;
    f[3] = -y[3] + 1e4 * y[1] * y[1];
}

fn d4(_t: f64, y: &[f64], f: &mut [f64]) {
    let (r1, r2) = (1000.0 * y[0] * y[2], 2500.0 * y[1] * y[2]);
    f[0] = -0.013 * y[0] - r1;
    f[1] = -r2;
    f[2] = -0.013 * y[0] - r1 - r2;
}

fn d5(_t: f64, y: &[f64], f: &mut [f64]) {
    let s = 0.01 + y[0] + y[1];
    f[0] = 0.01 - (1.0 + (y[0] + 1000.0) * (y[0] + 1.0)) * s;
    f[1] = 0.01 - (1.0 + y[1] * y[1]) * s;
}

fn d6(_t: f64, y: &[f64], f: &mut [f64]) {
    f[0] = -y[0] + 1e8 * y[2] * (1.0 - y[0]);
    f[1] = -10.0 * y[1] + 3e7 * y[2] * (1.0 - y[1]);
    // Written as the set writes it, so that y1 + y2 + y3 stays constant in every stage.
    f[2] = -f[0] - f[1];
}

fn e1(_t: f64, y: &[f64], f: &mut [f64]) {
    const G: f64 = 100.0;
    f[0] = y[1];
    f[1] = y[2];
    f[2] = y[3];
    f[3] = (y[0] * y[0] - y[0].sin() - G.powi(4)) * y[0]
        + (y[1] * y[2] / (y[0] * y[0] + 1.0) - 4.0 * G.powi(3)) * y[1]
        + (1.0 - 6.0 * G * G) * y[2]
        + (10.0 * (-y[3] * y[3]).exp() - 4.0 * G) * y[3]
        + 1.0;
}

fn e2(_t: f64, y: &[f64], f: &mut [f64]) {
    // Van der Pol with μ = 5.
    f[0] = y[1];
    f[1] = 5.0 * (1.0 - y[0] * y[0]) * y[1] - y[0];
}

fn e3(_t: f64, y: &[f64], f: &mut [f64]) {
    f[0] = -(55.0 + y[2]) * y[0] + 65.0 * y[1];
    f[1] = 0.0785 * (y[0] - y[1]);
    f[2] = 0.1 * y[0];
}

fn e4(_t: f64, y: &[f64], f: &mut [f64]) {
    // In z = U y with U = ½(11ᵀ − 2I) (so U = Uᵀ = U⁻¹):
    // z' = (10 z1 + 10 z2 + (z1² − z2²)/2, −10 z1 + 10 z2 + z1 z2, −1000 z3 + z3²,
    //       −0.01 z4 + z4²), and y' = U z'.
    let u = |v: &[f64; 4], i: usize| 0.5 * (v[0] + v[1] + v[2] + v[3]) - v[i];
    let yv = [y[0], y[1], y[2], y[3]];
    let z = [u(&yv, 0), u(&yv, 1), u(&yv, 2), u(&yv, 3)];
    let dz = [
        10.0 * z[0] + 10.0 * z[1] + 0.5 * (z[0] * z[0] - z[1] * z[1]),
        -10.0 * z[0] + 10.0 * z[1] + z[0] * z[1],
        -1000.0 * z[2] + z[2] * z[2],
        -0.01 * z[3] + z[3] * z[3],
    ];
    for (i, fi) in f.iter_mut().enumerate().take(4) {
        *fi = u(&dz, i);
    }
}

fn e5(_t: f64, y: &[f64], f: &mut [f64]) {
    // The same chemistry as the Bari set's E5, over [0, 1000] from y1 = 1.76e-3; y3' is
    // formed as y2' − y4' so that y2 − y3 − y4 = 0 holds to rounding (see `e5_problem`).
    let p1 = 7.89e-10 * y[0];
    let p2 = 1.1e7 * y[0] * y[2];
    let p3 = 1.13e9 * y[1] * y[2];
    let p4 = 1.13e3 * y[3];
    f[0] = -p1 - p2;
    f[1] = p1 - p3;
    f[3] = p2 - p4;
    f[2] = f[1] - f[3];
}

fn f1(_t: f64, y: &[f64], f: &mut [f64]) {
    let k = 6e-3 * (20.7 - 15000.0 / y[0]).exp();
    f[0] = 1.3 * (y[2] - y[0]) + 10400.0 * k * y[1];
    f[1] = 1880.0 * (y[3] - y[1] * (1.0 + k));
    f[2] = 1752.0 - 269.0 * y[2] + 267.0 * y[0];
    f[3] = 0.1 + 320.0 * y[1] - 321.0 * y[3];
}

fn f2(_t: f64, y: &[f64], f: &mut [f64]) {
    f[0] = -y[0] - y[0] * y[1] + 294.0 * y[1];
    f[1] = y[0] * (1.0 - y[1]) / 98.0 - 3.0 * y[1];
}

fn f3(_t: f64, y: &[f64], f: &mut [f64]) {
    let (r1, r2) = (1e7 * y[1] * y[0], 1e7 * y[1] * y[4]);
    f[0] = -r1 + 10.0 * y[2];
    f[1] = -r1 - r2 + 10.0 * y[2] + 10.0 * y[3];
    f[2] = r1 - 1.001e4 * y[2] + 1e-3 * y[3];
    f[3] = 1e4 * y[2] - 10.001 * y[3] + r2;
    f[4] = 10.0 * y[3] - r2;
}

fn f4(_t: f64, y: &[f64], f: &mut [f64]) {
    // The Oregonator in Field and Noyes's scaling.
    f[0] = 77.27 * (y[1] - y[0] * y[1] + y[0] - 8.375e-6 * y[0] * y[0]);
    f[1] = (-y[1] - y[0] * y[1] + y[2]) / 77.27;
    f[2] = 0.161 * (y[0] - y[2]);
}

fn f5(_t: f64, y: &[f64], f: &mut [f64]) {
    let (r1, r2) = (3e11 * y[0] * y[1], 9e11 * y[0] * y[2]);
    f[0] = -r1 + 1.2e8 * y[3] - r2;
    f[1] = -r1 + 2e7 * y[3];
    f[2] = -r2 + 1e8 * y[3];
    f[3] = r1 - 1.2e8 * y[3] + r2;
}

/// One row of the set: name, what it is, end time, scale, f, start and end values.
type Row = (
    &'static str,
    &'static str,
    f64,
    f64,
    fn(f64, &[f64], &mut [f64]),
    &'static [f64],
    &'static [f64],
);

#[rustfmt::skip]
const SET: &[Row] = &[
    ("detest_a1", "linear, eigenvalues −0.5, −1, −100, −90",
     20.0, 1e-10, a1, &[1.0; 4],
     &[4.5399929762484854e-05, 2.061153622438558e-09, 0.0, 0.0]),
    ("detest_a2", "linear, a 9-point heat chain driven at one end",
     120.0, 1.0, a2, &[0.0; 9],
     &[9.999912552999704e-02, 1.999982511586291e-01, 2.999975543202422e-01,
       3.999971057541257e-01, 4.999969509963023e-01, 5.999971057569546e-01,
       6.999975543256127e-01, 7.999982511659962e-01, 8.999991255386128e-01]),
    ("detest_a3", "linear, upper triangular, eigenvalues −1e4 … −0.1",
     20.0, 1.0, a3, &[1.0; 4],
     &[-1.353352661867235e-03, 1.368526917891521e-02, 1.503725348455117, 1.353352832366099e-01]),
    ("detest_a4", "linear, eigenvalues −i⁵ for i = 1 … 10",
     1.0, 1e-10, a4, &[1.0; 10],
     &[0.36787944117144233, 1.2664165549094176e-14, 2.927122496515368e-106, 0.0, 0.0, 0.0,
       0.0, 0.0, 0.0, 0.0]),
    ("detest_b1", "linear, eigenvalues −1 ± 10i, −100 ± 100i",
     20.0, 1e-10, b1, &[1.0, 0.0, 1.0, 0.0],
     &[1.0041686411481091e-09, 1.799999887618427e-08, 0.0, 0.0]),
    ("detest_b2", "linear, eigenvalues −10 ± 3i, −4, −1, −0.5, −0.1",
     20.0, 1.0, b2, &[1.0; 6],
     &[-1.7398673754713446e-87, -8.962146557596938e-88, 1.8048513878454153e-35,
       2.061153622438558e-09, 4.5399929762484854e-05, 0.1353352832366127]),
    ("detest_b3", "linear, eigenvalues −10 ± 8i, −4, −1, −0.5, −0.1",
     20.0, 1.0, b3, &[1.0; 6],
     &[-1.0465081644108632e-87, -1.6538318703088949e-87, 1.8048513878454153e-35,
       2.061153622438558e-09, 4.5399929762484854e-05, 0.1353352832366127]),
    ("detest_b4", "linear, eigenvalues −10 ± 25i, −4, −1, −0.5, −0.1",
     20.0, 1.0, b4, &[1.0; 6],
     &[-1.8705037163517594e-87, -5.758081629694633e-88, 1.8048513878454153e-35,
       2.061153622438558e-09, 4.5399929762484854e-05, 0.1353352832366127]),
    ("detest_b5", "linear, eigenvalues −10 ± 100i, −4, −1, −0.5, −0.1",
     20.0, 1.0, b5, &[1.0; 6],
     &[7.785524461725605e-88, -1.7956044336063368e-87, 1.8048513878454153e-35,
       2.061153622438558e-09, 4.5399929762484854e-05, 0.1353352832366127]),
    ("detest_c1", "nonlinear coupling from the transients into the smooth component",
     20.0, 1.0, c1, &[1.0; 4],
     &[4.001624471419e-04, 4.0016e-04, 4.0e-04, 2.0e-02]),
    ("detest_c2", "nonlinear coupling from the smooth component, β = 0.1",
     20.0, 1.0, c2, &[1.0; 4],
     &[1.999999997938994, 3.999999990839974e-02, 4.001599991537078e-02, 4.003201271914461e-02]),
    ("detest_c3", "nonlinear coupling from the smooth component, β = 1",
     20.0, 1.0, c3, &[1.0; 4],
     &[1.999999997939167, 3.999999990840744e-01, 4.159999990793773e-01, 4.333055990159567e-01]),
    ("detest_c4", "nonlinear coupling from the smooth component, β = 10",
     20.0, 1.0, c4, &[1.0; 4],
     &[1.999999997938846, 3.999999990839318, 1.999999991637941e+01, 4.199999965390368e+02]),
    ("detest_c5", "nonlinear coupling from the smooth component, β = 20",
     20.0, 1.0, c5, &[1.0; 4],
     &[1.999999997938846, 7.999999981678634, 1.359999993817714e+02, 3.712799965967762e+04]),
    ("detest_d1", "nonlinear, real eigenvalues (nuclear reactor model)",
     400.0, 1.0, d1, &[0.0; 3],
     &[2.224222010616901e+01, 2.711071334484136e+01, 3.999999999999999e+02]),
    ("detest_d2", "nonlinear chemistry, real eigenvalues",
     40.0, 1.0, d2, &[1.0, 0.0, 0.0],
     &[7.158270687193941e-01, 9.185534764557338e-02, 2.841637457458413e+01]),
    ("detest_d3", "nonlinear chemistry, real eigenvalues",
     20.0, 1.0, d3, &[1.0, 1.0, 0.0, 0.0],
     &[6.397604446889910e-01, 5.630850708287990e-03, 3.602395553110090e-01,
       3.170647969903515e-01]),
    ("detest_d4", "nonlinear chemistry, real eigenvalues",
     50.0, 1.0, d4, &[1.0, 1.0, 0.0],
     &[5.976546980673215e-01, 1.402343408546138, -1.893386540441913e-06]),
    ("detest_d5", "nonlinear, real eigenvalues, a fast and a slow manifold",
     100.0, 1.0, d5, &[0.0, 0.0],
     &[-9.916420698713913e-01, 9.833363588544478e-01]),
    ("detest_d6", "nonlinear chemistry, real eigenvalues, rates up to 1e8",
     1.0, 1e-10, d6, &[1.0, 0.0, 0.0],
     &[8.523995440749948e-01, 1.476003981941319e-01, 5.773087333950041e-08]),
    ("detest_e1", "nonlinear fourth-order equation, complex eigenvalues near −100",
     1.0, 1e-10, e1, &[0.0; 4],
     &[1e-8, 0.0, 0.0, 0.0]),
    ("detest_e2", "van der Pol oscillator, μ = 5",
     10.0, 1.0, e2, &[2.0, 0.0],
     &[-1.158701266031984, 4.304698089780476e-01]),
    ("detest_e3", "nonlinear, complex eigenvalues (a chemical oscillator)",
     500.0, 1.0, e3, &[1.0, 1.0, 0.0],
     &[4.253052197643089e-03, 5.317019548450387e-03, 2.627647748753926e+01]),
    ("detest_e4", "nonlinear, complex eigenvalues 10 ± 10i stabilised by the quadratic terms",
     1000.0, 1e-5, e4, &[0.0, -2.0, -1.0, -1.0],
     &[19.999999775237768, -20.000000224762232, -2.2476223069496144e-07, 2.2476223069496144e-07]),
    ("detest_e5", "atmospheric chemistry (the Bari E5's reactions) over [0, 1000]",
     1000.0, 1e-10, e5, &[1.76e-3, 0.0, 0.0, 0.0],
     &[1.61807699990728e-03, 1.382237030498e-10, 8.25157350068e-12, 1.2997212954910e-10]),
    ("detest_f1", "chemical reactor with Arrhenius kinetics",
     1000.0, 1e-10, f1, &[761.0, 0.0, 600.0, 0.1],
     &[1.211129474696585e+03, 1.271123619113051e-05, 1.208637804660361e+03,
       3.241981171933418e-04]),
    ("detest_f2", "chemical kinetics, two species",
     240.0, 1.0, f2, &[1.0, 0.0],
     &[3.912699122292088e-01, 1.329964166084866e-03]),
    ("detest_f3", "enzyme kinetics, rates up to 1e7",
     100.0, 1e-10, f3, &[4e-6, 1e-6, 0.0, 0.0, 0.0],
     &[3.2360676538930e-13, 2.3606797749979e-07, 7.6393194610702e-14, 7.6393194610702e-07,
       3.2360676538930e-06]),
    ("detest_f4", "the Oregonator (Field–Noyes scaling)",
     300.0, 1.0, f4, &[4.0, 1.1, 4.0],
     &[4.418303324022590, 1.290244712916425, 3.019282584050490]),
    ("detest_f5", "chemical kinetics, rates up to 9e11",
     100.0, 1e-5, f5, &[3.365e-7, 8.261e-3, 1.642e-3, 9.38e-6],
     &[1.713564284690712e-07, 3.713563071160676e-03, 6.189271785267793e-03,
       9.545143571530929e-06]),
];

/// The 30 problems of the stiff DETEST set, named `detest_a1` … `detest_f5`.
pub fn detest_problems() -> Vec<Reference> {
    SET.iter()
        .map(
            |&(name, description, t1, eta, rhs, y0, reference)| Reference {
                name,
                description,
                t0: 0.0,
                t1,
                y0: y0.to_vec(),
                names: (1..=y0.len()).map(|i| format!("y{i}")).collect(),
                reference: Some(reference.to_vec()),
                eta,
                source: "Enright, Hull & Lindberg (1975), stiff DETEST; end values: Enright & \
                     Pryce (1987), STDTST",
                stiff: true,
                ..Reference::of(rhs)
            },
        )
        .collect()
}
