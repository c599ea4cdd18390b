//! The DIRK tableaux: backward Euler, the trapezoid and implicit midpoint rules,
//! TR-BDF2, SDIRK4 and Kværnø's ESDIRK 4(3).

use crate::tableau::RungeKutta;

/// A diagonally implicit Runge–Kutta method as data.
#[derive(Debug)]
pub struct DirkTableau {
    /// The Butcher array (`A` lower triangular, the diagonal included), name and orders;
    /// no estimator (`btilde: None`) means fixed steps only.
    pub rk: RungeKutta,
    /// Order of the (cubic Hermite) dense output.
    pub dense_order: u32,
    /// Whether the error estimate is filtered through (I − hγJ)⁻¹ (L-stable methods).
    pub filter_estimate: bool,
}

impl DirkTableau {
    /// First stage explicit (a_00 = 0): the stage is f(t, y), shared with the last step.
    pub(crate) fn explicit_first(&self) -> bool {
        self.rk.a[0][0] == 0.0
    }
    /// Last row of A equals b: y_new is the last stage (and f there comes for free).
    pub(crate) fn stiffly_accurate(&self) -> bool {
        self.rk.a[self.rk.stages() - 1] == self.rk.b
    }
}

/// Backward (implicit) Euler, written as a 2-stage ESDIRK so that its first-order error
/// estimate `h/2·(f(t+h, y1) − f(t, y0))` falls out of the stages.
pub static BACKWARD_EULER_TABLEAU: DirkTableau = DirkTableau {
    rk: RungeKutta {
        name: "backward-euler",
        order: 1,
        embedded_order: Some(2),
        c: &[0.0, 1.0],
        a: &[&[0.0], &[0.0, 1.0]],
        b: &[0.0, 1.0],
        btilde: Some(&[-0.5, 0.5]),
        source: "Euler (1768); error estimate h/2·(f1 − f0) filtered by (I − hJ)⁻¹ as in Hairer & Wanner II, §IV.8",
    },
    dense_order: 1,
    filter_estimate: true,
};

/// The trapezoidal rule (Crank–Nicolson): A-stable, not L-stable.
pub static TRAPEZOID_TABLEAU: DirkTableau = DirkTableau {
    rk: RungeKutta {
        name: "trapezoid",
        order: 2,
        embedded_order: Some(1),
        c: &[0.0, 1.0],
        a: &[&[0.0], &[0.5, 0.5]],
        b: &[0.5, 0.5],
        btilde: Some(&[-0.5, 0.5]),
        source: "Crank & Nicolson (1947); estimate against explicit Euler",
    },
    dense_order: 2,
    filter_estimate: false,
};

/// The implicit midpoint rule: symplectic (with a fixed step), A-stable, not L-stable.
///
/// Written as a 2-stage ESDIRK with an explicit first stage, f(t, y), which the step
/// needs anyway for the Hermite dense output: the implicit stage is the midpoint
/// z = y + h/2·f(t + h/2, z), and y_new = y + h·f(t + h/2, z) = 2z − y, the same
/// scheme as the 1-stage tableau. The first stage also gives the error estimate against
/// explicit Euler, h·(f(t + h/2, z) − f(t, y)), of order 2 as for the trapezoid rule.
///
/// Unlike the trapezoid rule's, this estimate is filtered through (I − h/2·J)⁻¹. Raw, it
/// is h·λ·d for a stiff component ringing with amplitude d (f(t, y) carries the ringing,
/// the midpoint z averages it out), and it held the step down: 17-18x the steps on OREGO
/// and VDPOL at rtol 1e-4 (measured with plain step control). Filtered it measures d itself; the errors stay below 1e-3 at rtol
/// 1e-4 on VDPOL, HIRES and OREGO. (Filtering the trapezoid rule's estimate instead let
/// ROBER blow up.) With a fixed step the method keeps its geometric properties;
/// adaptive steps trade them for error control.
pub static IMPLICIT_MIDPOINT_TABLEAU: DirkTableau = DirkTableau {
    rk: RungeKutta {
        name: "implicit-midpoint",
        order: 2,
        embedded_order: Some(1),
        c: &[0.0, 0.5],
        a: &[&[0.0], &[0.0, 0.5]],
        b: &[0.0, 1.0],
        btilde: Some(&[-1.0, 1.0]),
        source: "Hairer, Lubich & Wanner, Geometric Numerical Integration, §II.1; estimate against explicit Euler",
    },
    dense_order: 2,
    filter_estimate: true,
};

/// TR-BDF2 as an ESDIRK (γ = 2 − √2): a trapezoid stage to t + γh, then BDF2.
pub static TR_BDF2_TABLEAU: DirkTableau = DirkTableau {
    rk: RungeKutta {
        name: "tr-bdf2",
        order: 2,
        embedded_order: Some(3),
        c: &[0.0, 0.585_786_437_626_904_9, 1.0],
        a: &[
            &[0.0],
            &[0.292_893_218_813_452_5, 0.292_893_218_813_452_5],
            &[0.353_553_390_593_273_8, 0.353_553_390_593_273_8, 0.292_893_218_813_452_5],
        ],
        b: &[0.353_553_390_593_273_8, 0.353_553_390_593_273_8, 0.292_893_218_813_452_5],
        // b̂ = ((1−w)/3, (3w+1)/3, d/3), w = √2/4, d = γ/2.
        btilde: Some(&[0.138_071_187_457_698_37, -1.0 / 3.0, 0.195_262_145_875_635]),
        source: "Bank et al. (1985); Hosea & Shampine, Analysis and implementation of TR-BDF2, Appl. Numer. Math. 20 (1996): γ = 2−√2 with the third-order embedded estimate",
    },
    dense_order: 2,
    filter_estimate: true,
};

/// Hairer & Wanner's L-stable SDIRK 4(3), 5 stages, stiffly accurate, γ = 1/4.
pub static SDIRK4_TABLEAU: DirkTableau = DirkTableau {
    rk: RungeKutta {
        name: "sdirk4",
        order: 4,
        embedded_order: Some(3),
        c: &[0.25, 0.75, 11.0 / 20.0, 0.5, 1.0],
        a: &[
            &[0.25],
            &[0.5, 0.25],
            &[17.0 / 50.0, -1.0 / 25.0, 0.25],
            &[371.0 / 1360.0, -137.0 / 2720.0, 15.0 / 544.0, 0.25],
            &[25.0 / 24.0, -49.0 / 48.0, 125.0 / 16.0, -85.0 / 12.0, 0.25],
        ],
        b: &[25.0 / 24.0, -49.0 / 48.0, 125.0 / 16.0, -85.0 / 12.0, 0.25],
        // b̂ = (59/48, −17/96, 225/32, −85/12, 0).
        btilde: Some(&[
            25.0 / 24.0 - 59.0 / 48.0,
            -49.0 / 48.0 + 17.0 / 96.0,
            125.0 / 16.0 - 225.0 / 32.0,
            0.0,
            0.25,
        ]),
        source: "Hairer & Wanner, Solving ODEs II, Table IV.6.5 (SDIRK4, rational coefficients)",
    },
    dense_order: 3,
    filter_estimate: true,
};

/// Kværnø's ESDIRK 4(3), 5 stages, stiffly accurate: A-stable, not L-stable
/// (|R(−∞)| ≈ 0.72, as SUNDIALS' table of its KVAERNO_5_3_4 also states).
pub static KVAERNO4_TABLEAU: DirkTableau = DirkTableau {
    rk: RungeKutta {
        name: "kvaerno4",
        order: 4,
        embedded_order: Some(3),
        c: &[0.0, 0.871_733_043, 0.468_238_744_853_136, 1.0, 1.0],
        a: &[
            &[0.0],
            &[0.435_866_521_5, 0.435_866_521_5],
            &[0.140_737_774_731_968, -0.108_365_551_378_832, 0.435_866_521_5],
            &[
                0.102_399_400_616_089,
                -0.376_878_452_267_324,
                0.838_612_530_151_233,
                0.435_866_521_5,
            ],
            &[
                0.157_024_897_860_995,
                0.117_330_441_357_768,
                0.616_678_030_391_68,
                -0.326_899_891_110_444,
                0.435_866_521_5,
            ],
        ],
        b: &[
            0.157_024_897_860_995,
            0.117_330_441_357_768,
            0.616_678_030_391_68,
            -0.326_899_891_110_444,
            0.435_866_521_5,
        ],
        btilde: Some(&[
            0.054_625_497_244_906,
            0.494_208_893_625_092,
            -0.221_934_499_759_553,
            -0.762_766_412_610_444,
            0.435_866_521_5,
        ]),
        source: "Kværnø, Singly diagonally implicit Runge-Kutta methods with an explicit first stage, BIT 44 (2004), ESDIRK 4(3) (published to 10-15 digits)",
    },
    dense_order: 3,
    filter_estimate: true,
};
