//! The implicit schemes as registry entries: what `tangent methods` prints, and which
//! engine runs each.

use super::dirk::{
    DirkTableau, BACKWARD_EULER_TABLEAU, IMPLICIT_MIDPOINT_TABLEAU, KVAERNO4_TABLEAU,
    SDIRK4_TABLEAU, TRAPEZOID_TABLEAU, TR_BDF2_TABLEAU,
};
use super::radau::radau_iia5_matrix;
use super::rosenbrock::{RosenbrockTableau, RODAS4_TABLEAU, RODAS5P_TABLEAU};

/// What an implicit scheme is, for the registry and `tangent methods`.
#[derive(Debug)]
pub struct ImplicitScheme {
    /// Registry name.
    pub name: &'static str,
    /// Family shown by `tangent methods`.
    pub family: &'static str,
    /// Order of the propagated solution.
    pub order: u32,
    /// Order of the error estimator.
    pub embedded_order: Option<u32>,
    /// Stages (implicit stage equations or linear solves per step).
    pub stages: usize,
    /// Order of the dense output.
    pub dense_order: u32,
    /// A-stable (BDF3–5: A(α)-stable only, see `alpha_degrees`).
    pub a_stable: bool,
    /// L-stable.
    pub l_stable: bool,
    /// Where the method and its coefficients come from.
    pub source: &'static str,
    pub(crate) kind: Kind,
}

#[derive(Debug, Clone, Copy)]
pub(crate) enum Kind {
    Dirk(&'static DirkTableau),
    Radau5,
    /// `ndf`: use the NDF κ of Shampine & Reichelt (ode15s) instead of plain BDF.
    Bdf {
        ndf: bool,
    },
    Rosenbrock23,
    Rosenbrock(&'static RosenbrockTableau),
}

impl ImplicitScheme {
    /// The Runge–Kutta matrix A and weights b, for the stability analysis (None for BDF
    /// and Rosenbrock, which are not Runge–Kutta methods in this sense).
    pub fn runge_kutta(&self) -> Option<(Vec<Vec<f64>>, Vec<f64>)> {
        match self.kind {
            Kind::Dirk(t) => Some((t.rk.a_matrix(), t.rk.b.to_vec())),
            Kind::Radau5 => {
                let a = radau_iia5_matrix();
                let b = a[2].clone();
                Some((a, b))
            }
            _ => None,
        }
    }

    /// Whether the scheme adapts its step.
    pub fn adaptive(&self) -> bool {
        match self.kind {
            Kind::Dirk(t) => t.rk.btilde.is_some(),
            _ => true,
        }
    }

    /// The BDF variant's maximal order, if this is BDF/NDF.
    pub fn is_multistep(&self) -> bool {
        matches!(self.kind, Kind::Bdf { .. })
    }
}

/// Backward Euler (ESDIRK form with its first-order error estimate).
pub static BACKWARD_EULER: ImplicitScheme = dirk_scheme(&BACKWARD_EULER_TABLEAU, true, true);
/// Trapezoidal rule (Crank–Nicolson).
pub static TRAPEZOID: ImplicitScheme = dirk_scheme(&TRAPEZOID_TABLEAU, true, false);
/// Implicit midpoint rule (symplectic with a fixed step; adaptive against explicit Euler).
pub static IMPLICIT_MIDPOINT: ImplicitScheme = dirk_scheme(&IMPLICIT_MIDPOINT_TABLEAU, true, false);
/// TR-BDF2 (Hosea & Shampine).
pub static TR_BDF2: ImplicitScheme = dirk_scheme(&TR_BDF2_TABLEAU, true, true);
/// Kværnø's ESDIRK 4(3) (A-stable only).
pub static KVAERNO4: ImplicitScheme = dirk_scheme(&KVAERNO4_TABLEAU, true, false);
/// Hairer & Wanner's SDIRK4 (L-stable).
pub static SDIRK4: ImplicitScheme = dirk_scheme(&SDIRK4_TABLEAU, true, true);

const fn dirk_scheme(t: &'static DirkTableau, a: bool, l: bool) -> ImplicitScheme {
    ImplicitScheme {
        name: t.rk.name,
        family: "diagonally implicit Runge-Kutta (SDIRK/ESDIRK)",
        order: t.rk.order,
        embedded_order: t.rk.embedded_order,
        stages: t.rk.b.len(),
        dense_order: t.dense_order,
        a_stable: a,
        l_stable: l,
        source: t.rk.source,
        kind: Kind::Dirk(t),
    }
}

/// Radau IIA, 3 stages, order 5 (Hairer & Wanner's RADAU5).
pub static RADAU5: ImplicitScheme = ImplicitScheme {
    name: "radau5",
    family: "fully implicit Runge-Kutta (Radau IIA collocation)",
    order: 5,
    embedded_order: Some(3),
    stages: 3,
    dense_order: 3,
    a_stable: true,
    l_stable: true,
    source: "Hairer & Wanner, Solving ODEs II, §IV.8 and their RADAU5 code (1996): Radau IIA c = (4∓√6)/10, 1; transformation T, T⁻¹ and eigenvalues of A⁻¹ as in radau5.f",
    kind: Kind::Radau5,
};

/// Variable-order (1–5), quasi-constant-step BDF.
pub static BDF: ImplicitScheme = multistep_scheme(
    false,
    "backward differentiation formulas (multistep, orders 1-5)",
    "Shampine & Reichelt, The MATLAB ODE Suite, SIAM J. Sci. Comput. 18 (1997): quasi-constant step size BDF in backward-difference form with κ = 0 (as SciPy's BDF)",
);

/// Variable-order (1–5) numerical differentiation formulas (ode15s).
pub static NDF: ImplicitScheme = multistep_scheme(
    true,
    "numerical differentiation formulas (multistep, orders 1-5)",
    "Shampine & Reichelt, The MATLAB ODE Suite, SIAM J. Sci. Comput. 18 (1997): NDF with κ = (−0.1850, −1/9, −0.0823, −0.0415, 0)",
);

/// BDF (κ = 0) or NDF: one stage equation a step, orders 1 to 5, A(α)-stable only.
const fn multistep_scheme(ndf: bool, family: &'static str, source: &'static str) -> ImplicitScheme {
    ImplicitScheme {
        name: if ndf { "ndf" } else { "bdf" },
        family,
        order: 5,
        embedded_order: None,
        stages: 1,
        dense_order: 5,
        a_stable: false,
        l_stable: false,
        source,
        kind: Kind::Bdf { ndf },
    }
}

/// Shampine & Reichelt's Rosenbrock 2(3) (MATLAB's ode23s).
pub static ROSENBROCK23: ImplicitScheme = ImplicitScheme {
    name: "rosenbrock23",
    family: "Rosenbrock (linearly implicit)",
    order: 2,
    embedded_order: Some(3),
    stages: 3,
    dense_order: 2,
    a_stable: true,
    l_stable: true,
    source: "Shampine & Reichelt, The MATLAB ODE Suite, SIAM J. Sci. Comput. 18 (1997), §3: d = 1/(2+√2), e32 = 6+√2",
    kind: Kind::Rosenbrock23,
};

/// Rodas5P (Steinebach 2023).
pub static RODAS5P: ImplicitScheme = rosenbrock_scheme(&RODAS5P_TABLEAU);

/// RODAS (Hairer & Wanner), order 4(3).
pub static RODAS4: ImplicitScheme = rosenbrock_scheme(&RODAS4_TABLEAU);

/// A stiffly accurate Rosenbrock tableau's entry: everything but the stability facts
/// (both are L-stable) read off the tableau; its dense output is of the embedded order.
const fn rosenbrock_scheme(t: &'static RosenbrockTableau) -> ImplicitScheme {
    ImplicitScheme {
        name: t.name,
        family: "Rosenbrock (linearly implicit, stiffly accurate)",
        order: t.order,
        embedded_order: Some(t.embedded_order),
        stages: t.b.len(),
        dense_order: t.embedded_order,
        a_stable: true,
        l_stable: true,
        source: t.source,
        kind: Kind::Rosenbrock(t),
    }
}

/// Every implicit scheme, in listing order.
pub static ALL: [&ImplicitScheme; 12] = [
    &BACKWARD_EULER,
    &TRAPEZOID,
    &IMPLICIT_MIDPOINT,
    &TR_BDF2,
    &SDIRK4,
    &KVAERNO4,
    &RADAU5,
    &BDF,
    &NDF,
    &ROSENBROCK23,
    &RODAS4,
    &RODAS5P,
];
