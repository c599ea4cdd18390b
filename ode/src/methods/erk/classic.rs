//! Fixed-step classics and the low-order embedded pairs.
//!
//! Coefficients are exact rationals, written as such.

use crate::tableau::{ButcherTableau, RungeKutta};

/// Forward Euler: y₁ = y₀ + h f(t₀, y₀).
pub const EULER: ButcherTableau = ButcherTableau {
    rk: RungeKutta {
        name: "euler",
        order: 1,
        c: &[0.0],
        a: &[&[]],
        b: &[1.0],
        source: "L. Euler, Institutionum calculi integralis (1768); Hairer, Nørsett & Wanner, Solving ODEs I, §I.7",
        ..RungeKutta::BASE
    },
    dense_order: 1,
    ..ButcherTableau::BASE
};

/// Explicit midpoint rule (Runge 1895).
pub const MIDPOINT: ButcherTableau = ButcherTableau {
    rk: RungeKutta {
        name: "midpoint",
        order: 2,
        c: &[0.0, 0.5],
        a: &[&[], &[0.5]],
        b: &[0.0, 1.0],
        source: "C. Runge, Math. Ann. 46 (1895) 167-178; Hairer, Nørsett & Wanner I, Table II.1.1",
        ..RungeKutta::BASE
    },
    dense_order: 2,
    ..ButcherTableau::BASE
};

/// Heun's method: the lecture's "trapezoid / improved Euler".
pub const HEUN: ButcherTableau = ButcherTableau {
    rk: RungeKutta {
        name: "heun",
        order: 2,
        c: &[0.0, 1.0],
        a: &[&[], &[1.0]],
        b: &[0.5, 0.5],
        source: "K. Heun, Z. Math. Phys. 45 (1900) 23-38",
        ..RungeKutta::BASE
    },
    dense_order: 2,
    ..ButcherTableau::BASE
};

/// Ralston's second-order method (minimum error bound).
pub const RALSTON: ButcherTableau = ButcherTableau {
    rk: RungeKutta {
        name: "ralston",
        order: 2,
        c: &[0.0, 2.0 / 3.0],
        a: &[&[], &[2.0 / 3.0]],
        b: &[0.25, 0.75],
        source: "A. Ralston, Math. Comp. 16 (1962) 431-437",
        ..RungeKutta::BASE
    },
    dense_order: 2,
    ..ButcherTableau::BASE
};

/// Kutta's third-order method.
pub const RK3: ButcherTableau = ButcherTableau {
    rk: RungeKutta {
        name: "rk3",
        order: 3,
        c: &[0.0, 0.5, 1.0],
        a: &[&[], &[0.5], &[-1.0, 2.0]],
        b: &[1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0],
        source: "W. Kutta, Z. Math. Phys. 46 (1901) 435-453",
        ..RungeKutta::BASE
    },
    dense_order: 3,
    ..ButcherTableau::BASE
};

/// The classical fourth-order Runge–Kutta method.
pub const RK4: ButcherTableau = ButcherTableau {
    rk: RungeKutta {
        name: "rk4",
        order: 4,
        c: &[0.0, 0.5, 0.5, 1.0],
        a: &[&[], &[0.5], &[0.0, 0.5], &[0.0, 0.0, 1.0]],
        b: &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
        source: "W. Kutta, Z. Math. Phys. 46 (1901) 435-453",
        ..RungeKutta::BASE
    },
    dense_order: 3,
    ..ButcherTableau::BASE
};

/// Kutta's 3/8 rule, fourth order.
pub const RK38: ButcherTableau = ButcherTableau {
    rk: RungeKutta {
        name: "rk38",
        order: 4,
        c: &[0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0],
        a: &[&[], &[1.0 / 3.0], &[-1.0 / 3.0, 1.0], &[1.0, -1.0, 1.0]],
        b: &[0.125, 0.375, 0.375, 0.125],
        source: "W. Kutta, Z. Math. Phys. 46 (1901) 435-453 (the 3/8 rule)",
        ..RungeKutta::BASE
    },
    dense_order: 3,
    ..ButcherTableau::BASE
};

/// Heun's method with forward Euler embedded: the simplest adaptive pair, 2(1).
pub const HEUN_EULER: ButcherTableau = ButcherTableau {
    rk: RungeKutta {
        name: "heun-euler",
        order: 2,
        embedded_order: Some(1),
        c: &[0.0, 1.0],
        a: &[&[], &[1.0]],
        b: &[0.5, 0.5],
        btilde: Some(&[0.5 - 1.0, 0.5]),
        source: "Heun (1900) with an embedded Euler step; Hairer, Nørsett & Wanner I, §II.4",
    },
    dense_order: 2,
    ..ButcherTableau::BASE
};

/// Bogacki–Shampine 3(2), FSAL; its free continuous extension is the cubic Hermite
/// interpolant, which is third order for this pair.
pub const BS3: ButcherTableau = ButcherTableau {
    rk: RungeKutta {
        name: "bs3",
        order: 3,
        embedded_order: Some(2),
        c: &[0.0, 0.5, 0.75, 1.0],
        a: &[
            &[],
            &[0.5],
            &[0.0, 0.75],
            &[2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0],
        ],
        b: &[2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0],
        btilde: Some(&[
            2.0 / 9.0 - 7.0 / 24.0,
            1.0 / 3.0 - 0.25,
            4.0 / 9.0 - 1.0 / 3.0,
            -0.125,
        ]),
        source: "P. Bogacki & L. F. Shampine, Appl. Math. Lett. 2 (1989) 321-325",
    },
    fsal: true,
    dense_order: 3,
    ..ButcherTableau::BASE
};

/// Runge–Kutta–Fehlberg 4(5), propagating the fifth-order solution (local extrapolation).
pub const RKF45: ButcherTableau = ButcherTableau {
    rk: RungeKutta {
        name: "rkf45",
        order: 5,
        embedded_order: Some(4),
        c: &[0.0, 0.25, 3.0 / 8.0, 12.0 / 13.0, 1.0, 0.5],
        a: &[
            &[],
            &[0.25],
            &[3.0 / 32.0, 9.0 / 32.0],
            &[1932.0 / 2197.0, -7200.0 / 2197.0, 7296.0 / 2197.0],
            &[439.0 / 216.0, -8.0, 3680.0 / 513.0, -845.0 / 4104.0],
            &[
                -8.0 / 27.0,
                2.0,
                -3544.0 / 2565.0,
                1859.0 / 4104.0,
                -11.0 / 40.0,
            ],
        ],
        b: &[
            16.0 / 135.0,
            0.0,
            6656.0 / 12825.0,
            28561.0 / 56430.0,
            -9.0 / 50.0,
            2.0 / 55.0,
        ],
        btilde: Some(&[
            16.0 / 135.0 - 25.0 / 216.0,
            0.0,
            6656.0 / 12825.0 - 1408.0 / 2565.0,
            28561.0 / 56430.0 - 2197.0 / 4104.0,
            -9.0 / 50.0 + 0.2,
            2.0 / 55.0,
        ]),
        source: "E. Fehlberg, NASA Technical Report R-315 (1969)",
    },
    dense_order: 3,
    ..ButcherTableau::BASE
};

/// Cash–Karp 5(4), propagating the fifth-order solution.
pub const CASH_KARP: ButcherTableau = ButcherTableau {
    rk: RungeKutta {
        name: "cash-karp",
        order: 5,
        embedded_order: Some(4),
        c: &[0.0, 0.2, 0.3, 0.6, 1.0, 7.0 / 8.0],
        a: &[
            &[],
            &[0.2],
            &[3.0 / 40.0, 9.0 / 40.0],
            &[0.3, -0.9, 1.2],
            &[-11.0 / 54.0, 2.5, -70.0 / 27.0, 35.0 / 27.0],
            &[
                1631.0 / 55296.0,
                175.0 / 512.0,
                575.0 / 13824.0,
                44275.0 / 110592.0,
                253.0 / 4096.0,
            ],
        ],
        b: &[
            37.0 / 378.0,
            0.0,
            250.0 / 621.0,
            125.0 / 594.0,
            0.0,
            512.0 / 1771.0,
        ],
        btilde: Some(&[
            37.0 / 378.0 - 2825.0 / 27648.0,
            0.0,
            250.0 / 621.0 - 18575.0 / 48384.0,
            125.0 / 594.0 - 13525.0 / 55296.0,
            -277.0 / 14336.0,
            512.0 / 1771.0 - 0.25,
        ]),
        source: "J. R. Cash & A. H. Karp, ACM Trans. Math. Software 16 (1990) 201-222",
    },
    dense_order: 3,
    ..ButcherTableau::BASE
};
