//! The device models of the Bari test set's MOS circuits (NAND, TBA): Shichman and
//! Hodges' MOSFET drain current, the bulk pn-junctions' current and capacitance, and
//! the trapezoidal input pulses. Each circuit scales them with its own parameters.

/// A MOSFET's threshold and gain (Shichman–Hodges): V_T0, γ, φ, β.
#[derive(Clone, Copy, Debug)]
pub(super) struct Mos {
    pub vt0: f64,
    pub gamma: f64,
    pub phi: f64,
    pub beta: f64,
}

/// The drain-source current for V_DS ≥ 0 (`forward`) from V_DS, the gate voltage and
/// the bulk voltage against the source, or for V_DS < 0 against the drain; δ is the
/// channel-length modulation. NaN where the bulk voltage exceeds φ (the model's square
/// root is undefined there: the test set's code flags the evaluation as failed, and a
/// method then retries with a smaller step).
fn drain_current(m: Mos, delta: f64, forward: bool, vds: f64, vg: f64, vb: f64) -> f64 {
    if m.phi - vb < 0.0 {
        return f64::NAN;
    }
    let vte = m.vt0 + m.gamma * ((m.phi - vb).sqrt() - m.phi.sqrt());
    let on = vg - vte;
    let (s, d) = if forward { (vds, 1.0) } else { (-vds, -1.0) };
    // s = |V_DS|; the saturated and the linear region.
    let mag = if on <= 0.0 {
        0.0
    } else if on <= s {
        on * on
    } else {
        s * (2.0 * on - s)
    };
    -d * m.beta * mag * (1.0 + d * delta * vds)
}

/// The drain current (the test set's IDS) of a transistor with model `forward` for
/// V_DS > 0 and `reverse` for V_DS < 0, from its five terminal voltages: 0 at V_DS = 0.
#[allow(clippy::too_many_arguments)]
pub(super) fn ids(
    forward: Mos, reverse: Mos, delta: f64, vds: f64, vgs: f64, vbs: f64, vgd: f64, vbd: f64,
) -> f64 {
    if vds > 0.0 {
        drain_current(forward, delta, true, vds, vgs, vbs)
    } else if vds < 0.0 {
        // The reverse-biased form is the forward one with V_DS's sign turned, times −1:
        // −β (V_GD − V_TE)²(1 − δ V_DS) in saturation, −β V_DS (2(V_GD − V_TE) + V_DS)
        // (1 − δ V_DS) in the linear region.
        drain_current(reverse, delta, false, vds, vgd, vbd)
    } else {
        0.0
    }
}

/// The bulk pn-junctions (bulk–source and bulk–drain alike): saturation current,
/// thermal voltage and zero-bias capacitance.
#[derive(Clone, Copy, Debug)]
pub(super) struct Junction {
    pub curis: f64,
    pub vth: f64,
    pub cbd: f64,
}

impl Junction {
    /// The junction's current at voltage v (the test set's IBS and IBD).
    pub fn current(&self, v: f64) -> f64 {
        if v <= 0.0 {
            -self.curis * ((v / self.vth).exp() - 1.0)
        } else {
            0.0
        }
    }

    /// The junction's capacitance at voltage v (the test set's CBDBS).
    pub fn capacitance(&self, v: f64) -> f64 {
        const PHIB: f64 = 0.87;
        if v <= 0.0 {
            self.cbd / (1.0 - v / PHIB).sqrt()
        } else {
            self.cbd * (1.0 + v / (2.0 * PHIB))
        }
    }
}

/// A trapezoidal input signal: `low` until `delay`, rising over `rise`, `high` for
/// `width`, falling over `fall`, repeated every `period` (the test set's PULSE).
#[derive(Clone, Copy, Debug)]
pub(super) struct Pulse {
    pub low: f64,
    pub high: f64,
    pub delay: f64,
    pub rise: f64,
    pub width: f64,
    pub fall: f64,
    pub period: f64,
}

impl Pulse {
    /// A pulse from 0 to 5 V with the given timing.
    pub const fn volts5(delay: f64, rise: f64, width: f64, fall: f64, period: f64) -> Pulse {
        Pulse {
            low: 0.0,
            high: 5.0,
            delay,
            rise,
            width,
            fall,
            period,
        }
    }

    /// The signal and its time derivative at t.
    pub fn at(&self, t: f64) -> (f64, f64) {
        let Pulse {
            low,
            high,
            delay,
            rise,
            width,
            fall,
            period,
        } = *self;
        let time = t % period;
        let slope_up = (high - low) / rise;
        let slope_down = (high - low) / fall;
        if time > delay + rise + width + fall {
            (low, 0.0)
        } else if time > delay + rise + width {
            (
                slope_down * (delay + rise + width + fall - time) + low,
                -slope_down,
            )
        } else if time > delay + rise {
            (high, 0.0)
        } else if time > delay {
            (slope_up * (time - delay) + low, slope_up)
        } else {
            (low, 0.0)
        }
    }
}

/// The multiples of `step` strictly inside (0, K + 1)·step: the corners of pulses whose
/// timings are all multiples of `step`, where their derivatives (and so f) jump.
pub(super) const fn multiples<const K: usize>(step: f64) -> [f64; K] {
    let mut a = [0.0; K];
    let mut i = 0;
    while i < K {
        a[i] = step * (i + 1) as f64;
        i += 1;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pulse_is_the_test_sets_trapezoid() {
        // Low to 5, up over [5, 10], high to 15, down over [15, 20], period 20.
        let p = Pulse::volts5(5.0, 5.0, 5.0, 5.0, 20.0);
        assert_eq!(p.at(2.0), (0.0, 0.0));
        assert_eq!(p.at(7.5), (2.5, 1.0));
        assert_eq!(p.at(12.0), (5.0, 0.0));
        assert_eq!(p.at(17.0), (3.0, -1.0));
        assert_eq!(p.at(27.5), (2.5, 1.0));
    }

    #[test]
    fn the_drain_current_is_odd_in_the_drain_source_voltage() {
        // A symmetric device with its terminals swapped carries the opposite current.
        let m = Mos {
            vt0: 0.2,
            gamma: 0.035,
            phi: 1.01,
            beta: 2.0,
        };
        for (vds, vg, vb) in [(0.3, 1.0, -0.5), (2.0, 1.0, -0.5), (0.5, 0.1, 0.0)] {
            let fwd = ids(m, m, 0.02, vds, vg, vb, 0.0, 0.0);
            let rev = ids(m, m, 0.02, -vds, 0.0, 0.0, vg, vb);
            assert!((fwd + rev).abs() <= 1e-15 * fwd.abs(), "{fwd} vs {rev}");
        }
        // Saturation at V_DS ≥ V_GS − V_TE: −β (V_GS − V_TE)² (1 + δ V_DS), V_TE = V_T0 at
        // V_BS = 0.
        let sat = ids(m, m, 0.02, 2.0, 1.0, 0.0, 0.0, 0.0);
        assert!((sat + 2.0 * 0.8f64.powi(2) * 1.04).abs() < 1e-14, "{sat}");
        assert!(ids(m, m, 0.02, 0.3, 1.0, 1.5, 0.0, 0.0).is_nan());
    }

    #[test]
    fn the_corners_are_the_multiples_of_the_step() {
        assert_eq!(multiples::<3>(5.0), [5.0, 10.0, 15.0]);
    }
}
