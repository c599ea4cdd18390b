//! `tangent study lecture`: the lecture's figures.

#[allow(unused_imports)]
use super::*;

/// Arguments of `tangent study lecture`.
#[derive(Args, Debug)]
pub struct LectureArgs {
    /// Which figure.
    #[arg(long, value_parser = ["spiral", "decay", "midpoint-heun"])]
    pub figure: String,
    /// Write it into FILE.png or FILE.svg.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Print the figure's data: every series' points (`none`: only the plot).
    #[arg(long, default_value = "none", value_parser = ["json", "csv", "none"])]
    pub format: String,
}

/// Fixed-step trajectory of `f` with `method` at every step.
fn trajectory(
    method: &str, f: fn(f64, &Vec<f64>, &mut Vec<f64>), y0: &[f64], t1: f64, h: f64,
) -> Result<ode::Solution<f64, Vec<f64>>, Outcome> {
    let m = ode::Method::by_name(method).map_err(|e| Outcome::BadInput(e.to_string()))?;
    let opts = if m.is_adaptive() {
        ode::Options::tol(1e-12, 1e-12)
    } else {
        ode::Options::fixed(h)
    };
    let out = if m.is_adaptive() {
        ode::Output::every(0.0, t1, t1 / 500.0).map_err(|e| Outcome::BadInput(e.to_string()))?
    } else {
        ode::Output::Steps
    };
    ode::solve(
        &mut ode::Problem::from_system(f, 0.0, t1, y0.to_vec()),
        m,
        &opts.clone().with_output(out),
    )
    .map_err(|e| Outcome::of(&e.error, e.error.to_string()))
}

/// A lecture figure: title, axis labels, named series, legend position.
type Figure = (
    String,
    &'static str,
    &'static str,
    Vec<(String, Vec<(f64, f64)>)>,
    SeriesLabelPosition,
);

pub(super) fn lecture(a: LectureArgs) -> Result<(), Outcome> {
    if a.plot.is_none() && a.format == "none" {
        return Err(Outcome::BadInput(
            "study lecture: give --plot FILE, --format json|csv, or both".into(),
        ));
    }
    fn rotation(_t: f64, y: &Vec<f64>, d: &mut Vec<f64>) {
        d[0] = -y[1];
        d[1] = y[0];
    }
    fn decay(_t: f64, y: &Vec<f64>, d: &mut Vec<f64>) {
        d[0] = -y[0];
    }
    fn pendulum(_t: f64, y: &Vec<f64>, d: &mut Vec<f64>) {
        d[0] = y[1];
        d[1] = -y[0].sin();
    }
    let xy = |s: &ode::Solution<f64, Vec<f64>>, i: usize, j: usize| -> Vec<(f64, f64)> {
        s.y.iter().map(|y| (y[i], y[j])).collect()
    };
    let ty = |s: &ode::Solution<f64, Vec<f64>>, i: usize| -> Vec<(f64, f64)> {
        s.t.iter().zip(&s.y).map(|(t, y)| (*t, y[i])).collect()
    };
    // Each figure puts its legend over a region its curves leave empty.
    let (title, xl, yl, series, legend): Figure = match a.figure.as_str() {
        "spiral" => {
            let h = 0.1;
            let t1 = 4.0 * std::f64::consts::PI;
            let circle: Vec<(f64, f64)> = (0..=400)
                .map(|i| {
                    let th = std::f64::consts::TAU * i as f64 / 400.0;
                    (th.cos(), th.sin())
                })
                .collect();
            let mut s = vec![("exact (unit circle)".to_string(), circle)];
            for m in ["euler", "midpoint", "rk4"] {
                s.push((
                    format!("{m}, h = {h}"),
                    xy(&trajectory(m, rotation, &[1.0, 0.0], t1, h)?, 0, 1),
                ));
            }
            (
                "The rotation field (x, y)' = (-y, x) over two turns: Euler spirals out".into(),
                "x",
                "y",
                s,
                SeriesLabelPosition::UpperRight,
            )
        }
        "decay" => {
            let mut s = vec![(
                "exact e^(-kt)".to_string(),
                (0..=200)
                    .map(|i| {
                        let t = 10.0 * i as f64 / 200.0;
                        (t, (-t).exp())
                    })
                    .collect(),
            )];
            for h in [0.5, 1.5, 2.5] {
                s.push((
                    format!("Euler, h = {h}/k"),
                    ty(&trajectory("euler", decay, &[1.0], 10.0, h)?, 0),
                ));
            }
            (
                "x' = -kx (k = 1): Euler decays, oscillates, or blows up with h".into(),
                "t",
                "x",
                s,
                SeriesLabelPosition::UpperLeft,
            )
        }
        _ => {
            let t1 = 20.0;
            let y0 = [2.0, 0.0];
            let mut s = vec![(
                "dop853, rtol 1e-12".to_string(),
                ty(&trajectory("dop853", pendulum, &y0, t1, 0.0)?, 0),
            )];
            for m in ["midpoint", "heun"] {
                s.push((
                    format!("{m}, h = 0.5"),
                    ty(&trajectory(m, pendulum, &y0, t1, 0.5)?, 0),
                ));
            }
            (
                "Pendulum θ'' = -sin θ, θ(0) = 2: midpoint against heun (trapezoid)".into(),
                "t",
                "θ",
                s,
                // Over t ≈ 2.5..6.5, θ > 0.8, where the curves are in their first trough.
                SeriesLabelPosition::Coordinate(140, 70),
            )
        }
    };
    match a.format.as_str() {
        "json" => {
            let v = serde_json::json!({
                "figure": a.figure, "title": title, "x_label": xl, "y_label": yl,
                "series": series.iter().map(|(name, pts)| serde_json::json!({
                    "name": name,
                    "x": pts.iter().map(|p| p.0).collect::<Vec<_>>(),
                    "y": pts.iter().map(|p| p.1).collect::<Vec<_>>(),
                })).collect::<Vec<_>>(),
            });
            say!("{}", serde_json::to_string_pretty(&v).unwrap_or_default())?;
        }
        "csv" => {
            say!("series,{xl},{yl}")?;
            for (name, pts) in &series {
                for (x, y) in pts {
                    say!("\"{name}\",{x},{y}")?;
                }
            }
        }
        _ => {}
    }
    if let Some(plot) = &a.plot {
        crate::plot::lines(plot, &title, xl, yl, &series, legend).map_err(Outcome::BadInput)?;
        if a.format == "none" {
            say!("wrote {}", plot.display())?;
        }
    }
    Ok(())
}
