//! `tangent study stiffness`: where an explicit method is held by stability (h·|λ|).

#[allow(unused_imports)]
use super::*;

/// Arguments of `tangent study stiffness`.
#[derive(Args, Debug)]
pub struct StiffnessArgs {
    /// The problem: built-in or typed equations.
    #[command(flatten)]
    pub input: ProblemArgs,
    /// An explicit adaptive method.
    #[arg(long, default_value = "dopri5")]
    pub method: String,
    /// Relative tolerance.
    #[arg(long, default_value_t = 1e-6)]
    pub rtol: f64,
    /// Absolute tolerance.
    #[arg(long, default_value_t = 1e-9)]
    pub atol: f64,
    /// Output format.
    #[arg(long, default_value = "json", value_parser = ["json", "csv"])]
    pub format: String,
    /// Plot h·|λ| against t with the stability boundary into FILE.png or FILE.svg.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

pub(super) fn stiffness_study(a: StiffnessArgs) -> Result<(), Outcome> {
    use crate::cmd::problem::bad;
    use ode::analysis::stiffness::profile;
    let m = ode::Method::by_name(&a.method).map_err(|e| bad(e.to_string()))?;
    if !m.is_adaptive() {
        return Err(bad(format!(
            "--method {}: the profile needs an adaptive explicit method",
            a.method
        )));
    }
    let opts = ode::Options::tol(a.rtol, a.atol);
    let failed = |e: ode::SolveError| Outcome::of(&e, e.to_string());
    let r = a.input.resolve("study")?;
    let name = r.name.clone();
    let prof =
        profile(m, r.system(), r.system(), r.t0, r.y0.clone(), r.t1, &opts).map_err(failed)?;
    if a.format == "json" {
        let doc = serde_json::json!({
            "problem": name, "method": prof.method, "stability_boundary": prof.boundary,
            "stiff_fraction": prof.stiff_fraction(),
            "t": prof.points.iter().map(|p| p.t).collect::<Vec<_>>(),
            "h": prof.points.iter().map(|p| p.h).collect::<Vec<_>>(),
            "lambda": prof.points.iter().map(|p| p.lambda).collect::<Vec<_>>(),
            "h_lambda": prof.points.iter().map(|p| p.h_lambda).collect::<Vec<_>>(),
            "stability_limited": prof.points.iter().map(|p| p.stability_limited).collect::<Vec<_>>(),
        });
        say!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default())?;
    } else {
        say!("t,h,lambda,h_lambda,stability_limited")?;
        for p in &prof.points {
            say!(
                "{},{},{},{},{}",
                p.t,
                p.h,
                p.lambda,
                p.h_lambda,
                p.stability_limited
            )?;
        }
    }
    if let Some(path) = &a.plot {
        let pts: Vec<(f64, f64)> = prof.points.iter().map(|p| (p.t, p.h_lambda)).collect();
        use crate::plot::{Axis, Layer, Mark, Panel};
        let (t0, t1) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
        let level = vec![(t0, prof.boundary), (t1, prof.boundary)];
        let panel = Panel::new(
            Axis::linear("t"),
            Axis::log("h·|λ| (estimated)"),
            vec![
                Layer::new(
                    "h·|λ| per accepted step",
                    crate::plot::colour(0),
                    Mark::Dots(2),
                    pts,
                ),
                Layer::new(
                    &format!("stability boundary {:.3}", prof.boundary),
                    crate::plot::colour(1),
                    Mark::Line(3),
                    level,
                ),
            ],
        );
        crate::plot::figure(
            path,
            &format!(
                "{}, {}: h·|λ| of each step against its stability boundary ({:.0}% of steps at it)",
                r.shown,
                prof.method,
                100.0 * prof.stiff_fraction()
            ),
            (1000, 600),
            &[panel],
        )
        .map_err(Outcome::BadInput)?;
    }
    Ok(())
}
