//! Reference problems shared by tests, benches and studies, with published end values
//! (Hairer–Nørsett–Wanner; the Bari "Test Set for IVP Solvers").

mod dae;
mod detest;
mod emep;
mod medakzo;
mod mos;
mod nand;
mod nonstiff;
mod stiff;
mod structures;
mod tba;
mod testset;

pub use dae::*;
pub use detest::*;
pub use emep::*;
pub use medakzo::*;
pub use nand::*;
pub use nonstiff::*;
pub use stiff::*;
pub use structures::*;
pub use tba::*;
pub use testset::*;

use crate::problem::FirstOrder;
use crate::{Sparsity, State, System};

/// A right-hand side (or Jacobian) over slices.
pub type RhsFn = fn(f64, &[f64], &mut [f64]);

/// Conserved quantities of a problem: (name, value) at a state.
pub type InvariantFn = fn(&[f64]) -> Vec<(&'static str, f64)>;

/// A standard initial-value problem.
#[derive(Debug, Clone)]
pub struct Reference {
    /// Registry name (`aren`, `plei`, …).
    pub name: &'static str,
    /// One line on what it is.
    pub description: &'static str,
    /// Start time.
    pub t0: f64,
    /// End time of the reference value.
    pub t1: f64,
    /// Initial state.
    pub y0: Vec<f64>,
    /// Component names, for output.
    pub names: Vec<String>,
    /// The state at t1 to high accuracy, if known; a component that is NaN is not known
    /// and not scored (TBA's reference covers its three outputs only).
    pub reference: Option<Vec<f64>>,
    /// Error floor η of [`relative_error`] and the natural atol/rtol ratio.
    pub eta: f64,
    /// f(t, y).
    pub rhs: RhsFn,
    /// Where the problem and its reference come from.
    pub source: &'static str,
    /// Conserved quantities, for drift studies.
    pub invariants: Option<InvariantFn>,
    /// Analytic Jacobian ∂f/∂y (n×n, column-major), if given.
    pub jac: Option<RhsFn>,
    /// Sparsity pattern of the Jacobian, for large sparse problems.
    pub sparsity: Option<fn() -> Sparsity>,
    /// Analytic Jacobian values in the order of `sparsity`'s pattern.
    pub sparse_jac: Option<RhsFn>,
    /// Whether the problem is stiff (explicit methods are stability-limited on it).
    pub stiff: bool,
    /// Whether f does not depend on t.
    pub autonomous: bool,
    /// The mass matrix of M·y' = f (a differential-algebraic problem when singular).
    pub mass: Option<fn() -> crate::problem::Mass>,
    /// Times inside the span where f jumps, for [`crate::Options::stops`].
    pub stops: &'static [f64],
}

impl Reference {
    /// The problem x' = rhs(t, x) with nothing else known yet: no name, span, state,
    /// reference, Jacobian or invariants; non-stiff and autonomous. The problems of this
    /// module are literals completed from it (`..Reference::of(rhs)`).
    pub const fn of(rhs: RhsFn) -> Reference {
        Reference {
            name: "",
            description: "",
            t0: 0.0,
            t1: 0.0,
            y0: Vec::new(),
            names: Vec::new(),
            reference: None,
            eta: 1.0,
            rhs,
            source: "",
            invariants: None,
            jac: None,
            sparsity: None,
            sparse_jac: None,
            stiff: false,
            autonomous: true,
            mass: None,
            stops: &[],
        }
    }

    /// f(t, y) into `dy`.
    #[inline]
    pub fn f(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        (self.rhs)(t, y, dy)
    }

    /// The right-hand side as a closure over `Vec<f64>` states.
    pub fn system(&self) -> impl FnMut(f64, &Vec<f64>, &mut Vec<f64>) {
        let f = self.rhs;
        move |t, y, dy| f(t, y, dy)
    }

    /// Error of `y` at t1 against the reference, or None without one.
    pub fn error(&self, y: &[f64]) -> Option<f64> {
        self.reference
            .as_ref()
            .map(|r| relative_error(y, r, self.eta))
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.y0.len()
    }

    /// The problem to solve: [`Reference::full_system`] over the span and initial
    /// state.
    pub fn problem(&self) -> crate::Problem<'static, f64, Vec<f64>, FirstOrder<ReferenceSystem>> {
        crate::Problem::from_system(self.full_system(), self.t0, self.t1, self.y0.clone())
    }

    /// The problem as a [`System`] that also hands its analytic Jacobian (dense or
    /// sparse), sparsity pattern and autonomy to the implicit methods.
    pub fn full_system(&self) -> ReferenceSystem {
        ReferenceSystem {
            rhs: self.rhs,
            jac: self.jac,
            sparsity: self.sparsity,
            sparse_jac: self.sparse_jac,
            autonomous: self.autonomous,
            mass: self.mass.map(|m| m()),
        }
    }
}

/// A [`Reference`] as a [`System`] over `Vec<f64>`, with its Jacobian hooks and mass
/// matrix.
#[derive(Debug, Clone)]
pub struct ReferenceSystem {
    rhs: RhsFn,
    jac: Option<RhsFn>,
    sparsity: Option<fn() -> Sparsity>,
    sparse_jac: Option<RhsFn>,
    autonomous: bool,
    mass: Option<crate::problem::Mass>,
}

impl<S: State<f64>> System<f64, S> for ReferenceSystem {
    #[inline]
    fn rhs(&mut self, t: f64, x: &S, dxdt: &mut S) {
        (self.rhs)(t, x.as_slice(), dxdt.as_mut_slice())
    }
    fn jacobian(&mut self, t: f64, x: &S, jac: &mut [f64]) -> bool {
        self.jac.map(|j| j(t, x.as_slice(), jac)).is_some()
    }
    fn is_autonomous(&self) -> bool {
        self.autonomous
    }
    fn sparsity(&self) -> Option<Sparsity> {
        self.sparsity.map(|f| f())
    }
    fn sparse_jacobian(&mut self, t: f64, x: &S, values: &mut [f64]) -> bool {
        self.sparse_jac
            .map(|j| j(t, x.as_slice(), values))
            .is_some()
    }
    fn mass(&self) -> Option<&crate::problem::Mass> {
        self.mass.as_ref()
    }
}

/// The one error metric used throughout (tests, benches, studies, and the peer
/// harness): `max_i |y_i − ref_i| / (|ref_i| + η)` over the components whose reference
/// is known (not NaN).
pub fn relative_error(y: &[f64], reference: &[f64], eta: f64) -> f64 {
    if y.len() != reference.len() {
        return f64::INFINITY;
    }
    y.iter()
        .zip(reference)
        .filter(|(_, r)| !r.is_nan())
        .map(|(a, r)| {
            let e = (a - r).abs() / (r.abs() + eta);
            if e.is_nan() {
                f64::INFINITY
            } else {
                e
            }
        })
        .fold(0.0, f64::max)
}

/// The values of a reference file under `ode/data/`: one number a line, `#` lines
/// (and anything else that is not a number) skipped.
fn parse_reference(text: &str) -> Vec<f64> {
    text.lines().filter_map(|l| l.trim().parse().ok()).collect()
}

/// Every built-in problem.
pub fn all() -> Vec<Reference> {
    vec![
        kepler_problem(),
        aren_problem(),
        plei_problem(),
        decay_problem(),
        rotation_problem(),
        oscillator_problem(),
        rober_problem(),
        rober40_problem(),
        vdpol_problem(),
        hires_problem(),
        orego_problem(),
        e5_problem(),
        pollu_problem(),
        ringmod_problem(),
        nand_problem(),
        emep_problem(),
        medakzo_problem(),
        plate_problem(),
        beam_problem(),
        rober_dae_problem(),
        chemakzo_problem(),
        transamp_problem(),
        tba_problem(),
    ]
    .into_iter()
    .chain(detest_problems())
    .collect()
}

/// Looks a problem up by name (case-insensitive).
pub fn by_name(name: &str) -> Option<Reference> {
    let lower = name.to_ascii_lowercase();
    if let Some(n) = lower.strip_prefix("bruss2d_").and_then(|n| n.parse().ok()) {
        return bruss2d_problem(n);
    }
    all()
        .into_iter()
        .find(|p| p.name.eq_ignore_ascii_case(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_jacobians_match_central_differences() {
        for p in all() {
            let Some(jac) = p.jac else { continue };
            let n = p.dim();
            // Off the initial state (where many terms vanish), every component non-zero.
            let y: Vec<f64> = (0..n).map(|i| p.y0[i] + 1e-3 * (i + 1) as f64).collect();
            let t = 0.5 * (p.t0 + p.t1);
            let mut j = vec![0.0; n * n];
            jac(t, &y, &mut j);
            let scale = j.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for c in 0..n {
                let h = 1e-6 * y[c].abs().max(1e-3);
                let (mut up, mut down) = (y.clone(), y.clone());
                up[c] += h;
                down[c] -= h;
                let (mut fu, mut fd) = (vec![0.0; n], vec![0.0; n]);
                (p.rhs)(t, &up, &mut fu);
                (p.rhs)(t, &down, &mut fd);
                for r in 0..n {
                    let d = (fu[r] - fd[r]) / (2.0 * h);
                    assert!(
                        (d - j[c * n + r]).abs() <= 1e-6 * scale,
                        "{} J[{r}][{c}] = {} against {d}",
                        p.name,
                        j[c * n + r]
                    );
                }
            }
        }
    }

    #[test]
    fn metric_is_the_peers_one() {
        assert_eq!(relative_error(&[1.0, 2.0], &[1.0, 1.0], 1.0), 0.5);
        assert_eq!(relative_error(&[f64::NAN], &[1.0], 1.0), f64::INFINITY);
        assert_eq!(relative_error(&[1.0], &[1.0, 2.0], 1.0), f64::INFINITY);
        assert_eq!(relative_error(&[5.0, 2.0], &[f64::NAN, 1.0], 1.0), 0.5);
    }

    #[test]
    fn oscillator_reference_satisfies_the_ode() {
        // The closed form x(t) = e^{αt}(cos βt − (α/β) sin βt), α = −0.1, β = √3.99,
        // written out again here: it starts at (1, 0), its central differences are
        // (v, f₂(x, v)) to 1e-8 (δ = 1e-4, error O(δ²)), and it is the reference at t1.
        let p = oscillator_problem();
        let (a, b) = (-0.1f64, 3.99f64.sqrt());
        let x = |t: f64| (a * t).exp() * ((b * t).cos() - (a / b) * (b * t).sin());
        let r = p.reference.clone().unwrap();
        assert!((x(0.0) - 1.0).abs() < 1e-15 && (x(p.t1) - r[0]).abs() < 1e-15);
        let d = 1e-4;
        for t in [0.0, 1.3, 4.7, p.t1] {
            let v = (x(t + d) - x(t - d)) / (2.0 * d);
            let acc = (x(t + d) - 2.0 * x(t) + x(t - d)) / (d * d);
            let mut dy = [0.0; 2];
            p.f(t, &[x(t), v], &mut dy);
            assert!((dy[0] - v).abs() < 1e-12, "x' at t = {t}");
            assert!(
                (dy[1] - acc).abs() < 1e-6,
                "x'' at t = {t}: {} vs {acc}",
                dy[1]
            );
            if t == 0.0 {
                assert!(v.abs() < 1e-8, "v(0) = {v}");
            }
            if t == p.t1 {
                assert!((v - r[1]).abs() < 1e-8, "v(t1) = {v} vs {}", r[1]);
            }
        }
    }
}
