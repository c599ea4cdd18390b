//! Stiffness profile: the estimated h·|λ| along an explicit integration, against the
//! method's stability boundary.
//!
//! |λ| is the dominant local rate of the Jacobian, estimated without a Jacobian by a
//! nonlinear power iteration carried across steps (Shampine's idea; the iteration
//! `auto` also runs): with direction v from the previous step,
//! `|λ| ≈ ‖f(y + δv) − f(y)‖ / ‖δv‖`, and the difference becomes the next direction.
//! One extra f evaluation per accepted step. Where h·|λ| sits at the real-axis
//! stability boundary, the step size is set by stability, not by accuracy: the
//! problem is stiff for this method.

use crate::analysis::stability::real_interval;
use crate::methods::Method;
use crate::power::{power_step, start_direction};
use crate::{Integrator, Options, Problem, SolveError, State, System};

/// One accepted step of the profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfilePoint {
    /// End of the step.
    pub t: f64,
    /// Step size.
    pub h: f64,
    /// Estimated dominant |λ|.
    pub lambda: f64,
    /// h·|λ|.
    pub h_lambda: f64,
    /// h·|λ| ≥ 0.7 × the method's real-axis stability limit.
    pub stability_limited: bool,
}

/// The whole profile.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Method name.
    pub method: &'static str,
    /// |real-axis end| of the method's stability interval.
    pub boundary: f64,
    /// Per accepted step.
    pub points: Vec<ProfilePoint>,
}

impl Profile {
    /// Share of steps that are stability-limited.
    pub fn stiff_fraction(&self) -> f64 {
        if self.points.is_empty() {
            return 0.0;
        }
        self.points.iter().filter(|p| p.stability_limited).count() as f64 / self.points.len() as f64
    }
}

/// Integrates with the explicit, adaptive `method` and records h·|λ| per step.
/// `probe` is a second instance of the system used for the extra evaluations.
pub fn profile<F: System<f64, Vec<f64>>, G: System<f64, Vec<f64>>>(
    method: Method, sys: F, mut probe: G, t0: f64, y0: Vec<f64>, t1: f64, opts: &Options<f64>,
) -> Result<Profile, SolveError> {
    let tab = method.tableau().ok_or(SolveError::Unsupported {
        method: method.name(),
        reason: "has no tableau, so no stability boundary to compare with",
    })?;
    let boundary = real_interval(tab).map_or(0.0, f64::abs);
    let mut it = Integrator::new(tab, Problem::from_system(sys, t0, t1, y0), opts)?;
    let n = it.y().dim();
    let mut v = vec![0.0; n];
    start_direction(&mut v);
    let (mut yp, mut fp) = (vec![0.0; n], vec![0.0; n]);
    let mut points = Vec::new();
    while !it.finished() {
        it.step()?;
        let (t, h) = (it.t(), it.t() - it.t_prev());
        let lambda = power_step(it.y(), it.dydt(), &mut v, &mut yp, &mut fp, |yp, fp| {
            probe.rhs(t, yp, fp)
        })
        .unwrap_or(0.0);
        let hl = h.abs() * lambda;
        points.push(ProfilePoint {
            t,
            h: h.abs(),
            lambda,
            h_lambda: hl,
            stability_limited: boundary > 0.0 && hl >= 0.7 * boundary,
        });
    }
    Ok(Profile {
        method: method.name(),
        boundary,
        points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_of_a_linear_problem_is_found() {
        let f = |_t: f64, x: &Vec<f64>, d: &mut Vec<f64>| {
            d[0] = -3.0 * x[0];
            d[1] = -40.0 * x[1];
        };
        let m = Method::by_name("dopri5").unwrap();
        let p = profile(
            m,
            f,
            f,
            0.0,
            vec![1.0, 1.0],
            0.2,
            &Options::tol(1e-8, 1e-10),
        )
        .unwrap();
        // After a few steps of the power iteration the dominant rate 40 is found.
        let last = p.points.last().unwrap();
        assert!(
            (last.lambda - 40.0).abs() < 1e-3 * 40.0,
            "λ = {}",
            last.lambda
        );
        assert!((p.boundary - 3.306568).abs() < 1e-5);
    }

    #[test]
    fn stiff_and_non_stiff_problems_are_told_apart() {
        let m = Method::by_name("dopri5").unwrap();
        // y' = −1000 (y − cos t): after the transient, dopri5 is limited by stability.
        let stiff = |t: f64, y: &Vec<f64>, d: &mut Vec<f64>| d[0] = -1000.0 * (y[0] - t.cos());
        let p = profile(
            m,
            stiff,
            stiff,
            0.0,
            vec![0.0],
            5.0,
            &Options::tol(1e-6, 1e-9),
        )
        .unwrap();
        assert!(
            p.stiff_fraction() > 0.8,
            "stiff fraction {}",
            p.stiff_fraction()
        );
        // The Arenstorf orbit is not stiff for dopri5 at ordinary tolerances.
        let a = crate::problems::aren_problem();
        let q = profile(
            m,
            a.system(),
            a.system(),
            a.t0,
            a.y0.clone(),
            a.t1,
            &Options::tol(1e-8, 1e-8),
        )
        .unwrap();
        assert!(
            q.stiff_fraction() < 0.1,
            "AREN stiff fraction {}",
            q.stiff_fraction()
        );
    }
}
