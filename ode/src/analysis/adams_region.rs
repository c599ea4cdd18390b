//! Linear stability of the `adams` method at a fixed order: the characteristic
//! polynomial of its step on y' = λy, the Schur–Cohn test that decides whether all its
//! roots lie inside the unit circle (the region), its spectral radius, and the axis
//! intervals. Re-exported by [`super::stability`], where `Subject::Adams` uses them.

use super::stability::{bisect, extent};
use num_complex::Complex64 as C;

/// Orders the Adams analysis covers: those the `adams` method runs.
pub const ADAMS_ORDERS: std::ops::RangeInclusive<usize> = 1..=crate::methods::adams::MAX_ORDER;
const ADAMS_LEN: usize = crate::methods::adams::MAX_ORDER + 1;

/// The characteristic polynomial of `adams` at order k on y' = λy, z = hλ, in ascending
/// powers of ζ (degree k): the step as the engine takes it, an Adams–Bashforth
/// predictor of order k, f there, the Adams–Moulton corrector of order k + 1 and f at
/// the result (PECE with local extrapolation), gives with w = 1 − 1/ζ,
/// a(ζ) = Σ_{j<k} γ_j w^j and e(ζ) = Σ_{j<k} w^j
///
/// ```text
/// ζ = (1 + γ_k z)(1 + z a(ζ)) − γ_k z e(ζ),
/// ```
///
/// multiplied by ζ^{k−1}. At order 1 it is ζ = 1 + z + z²/2: Heun's R(z).
pub fn adams_characteristic(k: usize, z: C) -> Vec<C> {
    let (c, deg) = adams_poly(k, z);
    c[..=deg].to_vec()
}

fn adams_poly(k: usize, z: C) -> ([C; ADAMS_LEN], usize) {
    let k = k.clamp(1, crate::methods::adams::MAX_ORDER);
    let g = crate::methods::adams::gammas();
    let mut c = [C::new(0.0, 0.0); ADAMS_LEN];
    let gk = g[k];
    c[k - 1] += 1.0 + gk * z;
    c[k] -= C::new(1.0, 0.0);
    for (j, &gj) in g.iter().enumerate().take(k) {
        // ζ^{k−1} w^j = ζ^{k−1−j} (ζ − 1)^j.
        let w = z * (1.0 + gk * z) * gj - gk * z;
        let mut binom = 1.0;
        for m in 0..=j {
            let sign = if (j - m) % 2 == 0 { 1.0 } else { -1.0 };
            c[k - 1 - j + m] += w * (sign * binom);
            binom = binom * (j - m) as f64 / (m + 1) as f64;
        }
    }
    (c, k)
}

/// The largest |a_0/a_m| of the Schur–Cohn reduction of the polynomial c_0 + … + c_m ζ^m:
/// below 1 exactly when every root lies inside the unit circle, and 1 where one lies on
/// it (a continuous level function whose level set 1 bounds the stable set).
fn schur_cohn(mut c: [C; ADAMS_LEN], mut deg: usize) -> f64 {
    let mut worst: f64 = 0.0;
    while deg >= 1 {
        let (a0, am) = (c[0], c[deg]);
        if am.norm() == 0.0 {
            return f64::INFINITY;
        }
        worst = worst.max(a0.norm() / am.norm());
        // (ā_m p − a_0 p*) / ζ, p* the reversed conjugate; scaled to keep its size.
        let mut next = [C::new(0.0, 0.0); ADAMS_LEN];
        let mut big: f64 = 0.0;
        for i in 0..deg {
            next[i] = am.conj() * c[i + 1] - a0 * c[deg - 1 - i].conj();
            big = big.max(next[i].norm());
        }
        if big == 0.0 || !big.is_finite() {
            return f64::INFINITY;
        }
        for v in next.iter_mut().take(deg) {
            *v /= big;
        }
        c = next;
        deg -= 1;
    }
    worst
}

/// Below 1 where `adams` at order k is stable at z (every root of
/// [`adams_characteristic`] inside the unit circle), 1 on the region's boundary:
/// the level function the regions are drawn from.
pub fn adams_schur(k: usize, z: C) -> f64 {
    let (c, deg) = adams_poly(k, z);
    schur_cohn(c, deg)
}

/// The spectral radius of `adams` at order k: the largest root modulus of
/// [`adams_characteristic`], found by bisection on r with the Schur–Cohn test of
/// p(rζ); at order 1 it is |R(z)| of Heun's method.
pub fn adams_spectral_radius(k: usize, z: C) -> f64 {
    let (c, deg) = adams_poly(k, z);
    // Cauchy's bound holds every root.
    let lead = c[deg].norm();
    if lead == 0.0 {
        return f64::INFINITY;
    }
    let bound = 1.0 + c[..deg].iter().map(|v| v.norm() / lead).fold(0.0, f64::max);
    let inside = |r: f64| {
        let mut s = c;
        let mut p = 1.0;
        for v in s.iter_mut().take(deg + 1) {
            *v *= p;
            p *= r;
        }
        schur_cohn(s, deg) < 1.0
    };
    bisect(inside, bound, 0.0, 60)
}

/// The real and imaginary stability intervals of `adams` at order k, as for the
/// Runge–Kutta methods ([`super::stability::real_interval`],
/// [`super::stability::imag_interval`]).
pub fn adams_intervals(k: usize) -> (Option<f64>, Option<f64>) {
    let real = extent(|x| adams_schur(k, C::new(-x, 0.0)) < 1.0, 10.0).map(|x| -x);
    // Where the axis is not inside, the level function is 1 + O(y^m) near 0 and
    // rounding there can pass the test: an "interval" under 0.01 is that, not a reach.
    let imag = extent(|y| adams_schur(k, C::new(0.0, y)) < 1.0, 10.0).filter(|&y| y >= 1e-2);
    (real, imag)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::stability::Subject;

    #[test]
    fn adams_at_order_one_is_heuns_method() {
        // AB1 then AM2 with local extrapolation: y(1 + z + z²/2), one root.
        for (x, y) in [(-0.7, 0.4), (-2.5, 1.0), (0.3, -1.2), (-1.0, 0.0)] {
            let z = C::new(x, y);
            let r = (1.0 + z + z * z / 2.0).norm();
            assert!((adams_spectral_radius(1, z) - r).abs() < 1e-12 * r.max(1.0));
            assert!((adams_schur(1, z) - r).abs() < 1e-12 * r.max(1.0));
        }
        let f = Subject::by_name("adams1").unwrap().facts("adams1");
        assert!((f.real_interval.unwrap() + 2.0).abs() < 1e-9);
        assert_eq!(f.imag_interval, None);
    }

    #[test]
    fn adams_principal_root_follows_e_to_the_z_to_its_order() {
        // The root near 1 is the step's amplification of the exact solution's e^z: its
        // error is the local error, O(z^{k+2}) at order k (the corrector's order k + 1).
        let root = |k: usize, z: C| {
            let c = adams_characteristic(k, z);
            let (mut r, mut done) = (1.0 + z, 0);
            while done < 50 {
                let p: C = c.iter().rev().fold(C::new(0.0, 0.0), |a, &v| a * r + v);
                let dp: C = c
                    .iter()
                    .enumerate()
                    .skip(1)
                    .rev()
                    .fold(C::new(0.0, 0.0), |a, (i, &v)| a * r + v * i as f64);
                r -= p / dp;
                done += 1;
            }
            r
        };
        for k in 1..=6 {
            let err = |x: f64| (root(k, C::new(x, 0.0)) - x.exp()).norm();
            let slope = (err(-0.2) / err(-0.1)).log2();
            assert!(
                (slope - (k + 2) as f64).abs() < 0.3,
                "adams{k}: error slope {slope:.2}, want {}",
                k + 2
            );
        }
    }

    #[test]
    fn adams_spectral_radius_is_the_growth_of_its_recurrence() {
        // The characteristic polynomial's recurrence c_k y_{m+k} = −Σ c_i y_{m+i}, run
        // from a generic start, grows as the largest root: against the bisection on
        // the Schur–Cohn test, at points inside and outside the region.
        for (k, x, y) in [
            (3, -0.5, 0.3),
            (3, -2.5, 0.0),
            (6, -0.3, 0.2),
            (9, -1.0, 0.5),
        ] {
            let z = C::new(x, y);
            let c = adams_characteristic(k, z);
            let mut h: Vec<C> = (0..k)
                .map(|i| C::new(1.0 + i as f64, 0.3 * i as f64))
                .collect();
            let (mut log_growth, steps) = (0.0, 4000);
            for _ in 0..steps {
                let next = -(0..k).map(|i| c[i] * h[h.len() - k + i]).sum::<C>() / c[k];
                h.push(next);
                let scale = h.iter().rev().take(k).map(|v| v.norm()).fold(0.0, f64::max);
                log_growth += scale.ln();
                let tail: Vec<C> = h[h.len() - k..].iter().map(|v| v / scale).collect();
                h = tail;
            }
            let growth = (log_growth / steps as f64).exp();
            let rho = adams_spectral_radius(k, z);
            assert!(
                (growth - rho).abs() < 2e-3 * rho,
                "adams{k} at {z}: {growth} against {rho}"
            );
            assert_eq!(rho < 1.0, adams_schur(k, z) < 1.0, "adams{k} at {z}");
        }
    }

    #[test]
    fn adams_regions_shrink_with_the_order_from_order_two() {
        // Measured 2026-12-25: real intervals −2, −2.4, −1.93, −1.41, −1.04, … , −0.062
        // at orders 1 … 12 (the usual picture of Adams methods: the higher the order,
        // the smaller the region); only order 2 (AB2 with AM3) reaches up the
        // imaginary axis, to ±1.2.
        let real: Vec<f64> = ADAMS_ORDERS
            .map(|k| -adams_intervals(k).0.unwrap())
            .collect();
        assert!((real[1] - 2.4).abs() < 1e-6, "{real:?}");
        assert!(real.windows(2).skip(1).all(|w| w[1] < w[0]), "{real:?}");
        assert!((adams_intervals(2).1.unwrap() - 1.2).abs() < 1e-9);
        assert!(Subject::by_name("adams").is_err() && Subject::by_name("adams13").is_err());
    }
}
