//! BDF and NDF: their correctors against the textbook formulas, their error constants, and their observed orders at fixed order.

use super::*;
use crate::Options;

/// ∇^j y_n as coefficients of (y_n, y_{n−1}, …, y_{n−j}).
fn nabla(j: usize) -> Vec<f64> {
    let mut c = vec![1.0];
    for _ in 0..j {
        let mut next = vec![0.0; c.len() + 1];
        for (i, &v) in c.iter().enumerate() {
            next[i] += v;
            next[i + 1] -= v;
        }
        c = next;
    }
    c
}

/// The corrector the engine solves, α_k(y_{n+1} − Σ_{j≤k} ∇^j y_n) + Σ_{j≥1} γ_j ∇^j y_n
/// = h f_{n+1}, written out as coefficients of (y_{n+1}, y_n, …, y_{n−k}).
fn lagrange(k: usize, ndf: bool) -> Vec<f64> {
    let (gamma, alpha, _) = coefficients(ndf);
    let mut l = vec![0.0; k + 2];
    l[0] = alpha[k];
    for j in 0..=k {
        let w = if j == 0 {
            -alpha[k]
        } else {
            gamma[j] - alpha[k]
        };
        for (i, c) in nabla(j).iter().enumerate() {
            l[1 + i] += w * c;
        }
    }
    l
}

/// The error constant C_{k+1} = (Σ_i a_i i^{k+1} − (k+1)·Σ_i b_i i^k)/(k+1)! of the
/// multistep formula Σ a_i y_{n+1−(k+1)+i} = h b f_{n+1}, points i = k+1 (newest) down
/// to 0 (Hairer, Nørsett & Wanner I, §III.2).
fn error_constant(l: &[f64]) -> f64 {
    let k = l.len() - 2;
    let p = (k + 1) as i32;
    let top = (k + 1) as f64;
    let sum: f64 = l
        .iter()
        .enumerate()
        .map(|(m, a)| a * (top - m as f64).powi(p))
        .sum();
    let fact: f64 = (1..=k + 1).map(|i| i as f64).product();
    (sum - top * top.powi(p - 1)) / fact
}

#[test]
fn bdf_correctors_are_the_textbook_formulas() {
    // BDF-k in Lagrange form (Hairer, Nørsett & Wanner I, Table III.1.2):
    // coefficients of y_{n+1}, y_n, … with h f_{n+1} on the right.
    let table: [&[f64]; 5] = [
        &[1.0, -1.0],
        &[3.0 / 2.0, -2.0, 1.0 / 2.0],
        &[11.0 / 6.0, -3.0, 3.0 / 2.0, -1.0 / 3.0],
        &[25.0 / 12.0, -4.0, 3.0, -4.0 / 3.0, 1.0 / 4.0],
        &[137.0 / 60.0, -5.0, 5.0, -10.0 / 3.0, 5.0 / 4.0, -1.0 / 5.0],
    ];
    for (k, want) in (1..=5).zip(table) {
        let got = lagrange(k, false);
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-14, "BDF{k}: {got:?} vs {want:?}");
        }
    }
}

#[test]
fn bdf_and_ndf_error_constants_are_those_of_their_formulas() {
    let (gamma, _, e_bdf) = coefficients(false);
    let (_, _, e_ndf) = coefficients(true);
    // Normalised (leading coefficient 1) BDF error constants −1/2, −2/9, −3/22,
    // −12/125, −10/137 (Hairer, Nørsett & Wanner I, §III.2).
    let normalised = [
        -1.0 / 2.0,
        -2.0 / 9.0,
        -3.0 / 22.0,
        -12.0 / 125.0,
        -10.0 / 137.0,
    ];
    for k in 1..=5 {
        assert!(
            (-e_bdf[k] / gamma[k] - normalised[k - 1]).abs() < 1e-15,
            "BDF{k}"
        );
        // The engine scales y_{n+1} − y_pred = ∇^{k+1} y_{n+1} by C_k, which must be
        // minus the error constant of the formula it solves.
        for (ndf, e) in [(false, e_bdf[k]), (true, e_ndf[k])] {
            let c = error_constant(&lagrange(k, ndf));
            assert!(
                (c + e).abs() < 1e-13,
                "k = {k}, ndf = {ndf}: C = {c}, engine {e}"
            );
        }
        // NDF-k is BDF-k minus κ_k·γ_k·∇^{k+1}y_{n+1}.
        let (l_bdf, l_ndf) = (lagrange(k, false), lagrange(k, true));
        let d = nabla(k + 1);
        for i in 0..k + 2 {
            let want = l_bdf[i] - NDF_KAPPA[k] * gamma[k] * d[i];
            assert!((l_ndf[i] - want).abs() < 1e-14, "NDF{k} coefficient {i}");
        }
    }
    assert_eq!(NDF_KAPPA[1..], [-0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0]);
}

/// y' = cos t − (y − sin t), exact solution sin t (through t < 0 too, for the
/// starting history).
fn forced(t: f64, y: &Vec<f64>, dy: &mut Vec<f64>) {
    dy[0] = t.cos() - (y[0] - t.sin());
}

/// The largest error of fixed-step BDF-k (or NDF-k) at spacing h over [0, 1],
/// started from the exact history y(−jh).
fn max_error(k: usize, ndf: bool, h: f64) -> f64 {
    let mut o = Options::fixed(h);
    o.tol.rtol = 1e-13;
    o.tol.atol = crate::Atol::Scalar(1e-13);
    let mut sys = forced;
    let scheme = if ndf {
        &super::super::NDF
    } else {
        &super::super::BDF
    };
    let mut it = {
        let start = crate::driver::Start {
            t0: 0.0,
            y0: vec![0.0],
            t1: 1.0,
            opts: &o,
        };
        super::super::Implicit::new(scheme, &mut sys, start).unwrap()
    };
    let super::super::Family::Bdf(e) = &mut it.family else {
        unreachable!("a BDF scheme makes a BDF engine")
    };
    e.order = k;
    for j in 0..=k {
        let d: f64 = nabla(j)
            .iter()
            .enumerate()
            .map(|(i, c)| c * (-(i as f64) * h).sin())
            .sum();
        e.d[j] = vec![d];
    }
    let mut worst = 0.0f64;
    while !it.base.clock.finished {
        it.step(&mut crate::problem::Plain(&mut sys)).unwrap();
        let super::super::Family::Bdf(e) = &it.family else {
            unreachable!("the engine stays BDF")
        };
        assert_eq!(e.order, k);
        worst = worst.max((it.base.y[0] - it.base.clock.t.sin()).abs());
    }
    worst
}

#[test]
fn fixed_order_bdf_and_ndf_converge_at_their_orders() {
    for ndf in [false, true] {
        for k in 1..=5 {
            let hs: Vec<f64> = (4..=7).map(|i| 0.5f64.powi(i)).collect();
            let pts: Vec<(f64, f64)> = hs
                .iter()
                .map(|&h| (h.ln(), max_error(k, ndf, h).ln()))
                .collect();
            let slope = crate::analysis::convergence::slope(&pts);
            assert!(
                (slope - k as f64).abs() < 0.2,
                "{} {k}: slope {slope:.3} ({pts:?})",
                if ndf { "NDF" } else { "BDF" }
            );
        }
    }
}
