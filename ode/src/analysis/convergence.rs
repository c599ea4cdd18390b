//! Observed order of convergence from step halving.
//!
//! The method runs with fixed steps h, h/2, h/4, …; the error at the end point is
//! measured against a reference (exact or stored) or, without one, estimated by
//! Richardson extrapolation from consecutive halvings. The observed order is the
//! least-squares slope of log(error) against log(h) over the smallest steps whose
//! error stays clear of round-off.

use crate::methods::Method;
use crate::problems::relative_error;
use crate::{solve, Options, Problem, SolveError, System};

/// One run of a convergence study.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvergencePoint {
    /// Step size.
    pub h: f64,
    /// Error at the end point (against the reference, or the Richardson estimate).
    pub error: f64,
    /// Right-hand-side evaluations of the run.
    pub rhs_evals: usize,
}

/// A method's convergence study.
#[derive(Debug, Clone, PartialEq)]
pub struct Convergence {
    /// Method name.
    pub method: &'static str,
    /// The order the method claims.
    pub claimed_order: u32,
    /// Runs, largest step first.
    pub points: Vec<ConvergencePoint>,
    /// Fitted slope (NaN if fewer than 3 points are usable).
    pub observed_order: f64,
    /// How many of the smallest-step points entered the fit.
    pub fitted_points: usize,
    /// `"reference"` or `"richardson"`.
    pub error_source: &'static str,
}

/// Least-squares slope of `y` against `x`.
pub fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let num: f64 = points.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let den: f64 = points.iter().map(|(x, _)| (x - mx) * (x - mx)).sum();
    num / den
}

/// Runs `method` with `steps[k]` equal steps over [t0, t1] for each k and fits the
/// observed order. `make` builds a fresh system per run. With `reference` the error is
/// the shared metric `max_i |y_i − ref_i| / (|ref_i| + eta)`; without, the error of
/// run k is estimated as ‖y_k − y_{k+1}‖ (the Richardson difference, which converges
/// at the same order), so the last run only serves as a reference.
pub fn convergence<F: System<f64, Vec<f64>>>(
    method: Method, make: impl Fn() -> F, t0: f64, y0: &[f64], t1: f64,
    reference: Option<(&[f64], f64)>, steps: &[usize],
) -> Result<Convergence, SolveError> {
    let mut runs = Vec::new();
    for &n in steps {
        let h = (t1 - t0).abs() / n.max(1) as f64;
        let sol = solve(
            &mut Problem::from_system(make(), t0, t1, y0.to_vec()),
            method,
            &Options::fixed(h),
        )
        .map_err(|f| f.error)?;
        runs.push((h, sol.y[0].clone(), sol.stats.rhs_evals));
    }
    let (points, source): (Vec<ConvergencePoint>, _) = match reference {
        Some((r, eta)) => (
            runs.iter()
                .map(|(h, y, ev)| ConvergencePoint {
                    h: *h,
                    error: relative_error(y, r, eta),
                    rhs_evals: *ev,
                })
                .collect(),
            "reference",
        ),
        None => (
            runs.windows(2)
                .map(|w| ConvergencePoint {
                    h: w[0].0,
                    error: relative_error(&w[0].1, &w[1].1, 1.0),
                    rhs_evals: w[0].2,
                })
                .collect(),
            "richardson",
        ),
    };
    // Fit over the four smallest steps with error in (1e-12, 1e-1): below that,
    // round-off; above, the asymptotic range has not begun.
    let usable: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.error > 1e-12 && p.error < 1e-1)
        .map(|p| (p.h.ln(), p.error.ln()))
        .collect();
    let fit = &usable[usable.len().saturating_sub(4)..];
    let observed = if fit.len() >= 3 { slope(fit) } else { f64::NAN };
    Ok(Convergence {
        method: method.name(),
        claimed_order: method.info().order,
        points,
        observed_order: observed,
        fitted_points: fit.len(),
        error_source: source,
    })
}

/// Step counts 8·2^k for k = 0..levels (the default sweep).
pub fn halving_steps(levels: usize) -> Vec<usize> {
    (0..=levels).map(|k| 8usize << k).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problems;

    /// `m`'s convergence on the damped oscillator over 12 halvings of the step.
    fn on_oscillator(m: Method, reference: Option<(&[f64], f64)>) -> Convergence {
        let p = problems::oscillator_problem();
        let steps = halving_steps(12);
        convergence(m, || p.system(), p.t0, &p.y0, p.t1, reference, &steps).unwrap()
    }

    #[test]
    fn fixed_step_methods_show_their_order_on_the_oscillator() {
        let p = problems::oscillator_problem();
        let r = p.reference.clone().unwrap();
        // The oscillator has drag, so it is a test of the Runge–Kutta methods; the
        // symplectic ones are checked on Kepler (tests/suite/symplectic.rs).
        for m in Method::all()
            .into_iter()
            .filter(|m| !m.is_adaptive() && m.tableau().is_some())
        {
            let c = on_oscillator(m, Some((&r, p.eta)));
            assert!(
                (c.observed_order - c.claimed_order as f64).abs() <= 0.2,
                "{}: observed {:.3}, claimed {}",
                c.method,
                c.observed_order,
                c.claimed_order
            );
        }
    }

    #[test]
    fn richardson_estimate_gives_the_same_order() {
        for name in ["heun", "rk3", "rk4"] {
            let m = Method::by_name(name).unwrap();
            let c = on_oscillator(m, None);
            assert_eq!(c.error_source, "richardson");
            assert!(
                (c.observed_order - m.info().order as f64).abs() <= 0.2,
                "{name}: {}",
                c.observed_order
            );
        }
    }
}
