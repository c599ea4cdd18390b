//! `tangent study lecture`: the lecture's figures.

#[allow(unused_imports)]
use super::*;
use crate::plot::{colour, Axis, Layer, Mark, Panel};
use plotters::style::RGBColor;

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

/// The rotation field f(x, y) = (−y, x) of the lecture's Euler example.
fn rotation(_t: f64, y: &Vec<f64>, d: &mut Vec<f64>) {
    d[0] = -y[1];
    d[1] = y[0];
}

/// The rotation field as arrows on a grid over `[x0, x1] × [y0, y1]` with `n` arrows
/// across: tail and head pairs, each centred on its grid point, the longest as long as
/// 0.8 of the grid's spacing.
fn field(x: (f64, f64), y: (f64, f64), n: usize) -> Layer {
    let step = (x.1 - x.0) / (n - 1) as f64;
    let rows = ((y.1 - y.0) / step).round() as usize + 1;
    let r_max = x.0.abs().max(x.1.abs()).hypot(y.0.abs().max(y.1.abs()));
    let scale = 0.8 * step / r_max;
    let mut pts = Vec::with_capacity(2 * n * rows);
    for j in 0..rows {
        for i in 0..n {
            // Centred on its grid point.
            let (px, py) = (x.0 + i as f64 * step, y.0 + j as f64 * step);
            let (dx, dy) = (-0.5 * scale * py, 0.5 * scale * px);
            pts.push((px - dx, py - dy));
            pts.push((px + dx, py + dy));
        }
    }
    Layer::new(
        "the field f(x, y) = (−y, x)",
        crate::plot::GREY,
        Mark::Arrows(1),
        pts,
    )
}

/// The unit circle from angle a to b, the exact orbit through (1, 0).
fn arc(a: f64, b: f64) -> Vec<(f64, f64)> {
    (0..=400)
        .map(|i| a + (b - a) * i as f64 / 400.0)
        .map(|th| (th.cos(), th.sin()))
        .collect()
}

/// The light band the exact solution is drawn as, under the methods' curves.
const EXACT: RGBColor = RGBColor(190, 190, 190);

/// The lecture's single steps on the rotation field from X₀ = (1, 0) with h = 1, the
/// construction drawn as the lecture lists it: midpoint (half an Euler step, f there,
/// a full step with it) and trapezoid (an Euler step (a), f at its end, a full step
/// with that (b), the average of the two). On a linear field the two land on the same
/// point (both have R(z) = 1 + z + z²/2); they differ where f is not linear.
fn construction() -> Vec<Panel> {
    let f = |(x, y): (f64, f64)| (-y, x);
    let add = |a: (f64, f64), b: (f64, f64), s: f64| (a.0 + s * b.0, a.1 + s * b.1);
    let (x0, h): ((f64, f64), f64) = ((1.0, 0.0), 1.0);
    let arrow = |name: &str, k: usize, w: u32, from, to| {
        Layer::new(name, colour(k), Mark::Arrows(w), vec![from, to])
    };
    // Both panels on one frame: the field's arrows over all of it, the exact arc and
    // end point under each construction.
    let panel = |title: &str, steps: Vec<Layer>| {
        let mut layers = vec![
            field((-0.25, 1.5), (-0.25, 2.0), 8),
            Layer::new(
                "exact: the unit circle",
                EXACT,
                Mark::Line(5),
                arc(-0.25, 1.9),
            ),
        ];
        layers.extend(steps);
        layers.push(Layer::new(
            "exact X(h) = (cos h, sin h)",
            RGBColor(0, 0, 0),
            Mark::Dots(5),
            vec![(h.cos(), h.sin())],
        ));
        Panel::new(Axis::linear("x"), Axis::linear("y"), layers)
            .equal()
            .ranged((-0.45, 1.65), (-0.3, 2.1))
            .titled(title)
    };
    let xm = add(x0, f(x0), 0.5 * h);
    let midpoint = panel(
        "midpoint: ½ Euler step, f at X_m, full step with it",
        vec![
            arrow("½ Euler step to X_m", 0, 2, x0, xm),
            arrow("h·f(X_m), drawn at X_m", 1, 2, xm, add(xm, f(xm), h)),
            arrow("the step X₁ = X₀ + h·f(X_m)", 2, 3, x0, add(x0, f(xm), h)),
        ],
    );
    let xa = add(x0, f(x0), h);
    let xb = add(x0, f(xa), h);
    let trapezoid = panel(
        "trapezoid (Heun): Euler step, f at its end, average",
        vec![
            arrow("(a) Euler step X₀ + h·f(X₀)", 0, 2, x0, xa),
            arrow(
                "h·f(X_a), drawn at the end of (a)",
                1,
                2,
                xa,
                add(xa, f(xa), h),
            ),
            arrow("(b) X₀ + h·f(X_a)", 3, 2, x0, xb),
            Layer::new("", colour(2), Mark::Dashed(1), vec![xa, xb]),
            arrow(
                "the step X₁: average of (a) and (b)",
                2,
                3,
                x0,
                ((xa.0 + xb.0) / 2.0, (xa.1 + xb.1) / 2.0),
            ),
        ],
    );
    vec![midpoint, trapezoid]
}

pub(super) fn lecture(a: LectureArgs) -> Result<(), Outcome> {
    if a.plot.is_none() && a.format == "none" {
        return Err(Outcome::BadInput(
            "study lecture: give --plot FILE, --format json|csv, or both".into(),
        ));
    }
    fn decay(_t: f64, y: &Vec<f64>, d: &mut Vec<f64>) {
        d[0] = -y[0];
    }
    let xy = |s: &ode::Solution<f64, Vec<f64>>| -> Vec<(f64, f64)> {
        s.y.iter().map(|y| (y[0], y[1])).collect()
    };
    let ty = |s: &ode::Solution<f64, Vec<f64>>| -> Vec<(f64, f64)> {
        s.t.iter().zip(&s.y).map(|(t, y)| (*t, y[0])).collect()
    };
    let (title, size, panels): (String, (u32, u32), Vec<Panel>) = match a.figure.as_str() {
        "spiral" => {
            let h = 0.1;
            let t1 = 4.0 * std::f64::consts::PI;
            // Exact first, as a wide light band, so that the methods on it show over it.
            let mut layers = vec![
                field((-2.0, 2.0), (-2.0, 2.0), 11),
                Layer::new("exact: the unit circle", EXACT, Mark::Line(6), arc(0.0, std::f64::consts::TAU)),
            ];
            // rk4 at five times the step, as markers: spaced out along the circle.
            for (k, (m, h, mark)) in [
                ("euler", h, Mark::LineDots(2, 2)),
                ("rk4", 5.0 * h, Mark::Dots(4)),
                ("midpoint", h, Mark::Line(2)),
            ]
            .into_iter()
            .enumerate()
            {
                let pts = xy(&trajectory(m, rotation, &[1.0, 0.0], t1, h)?);
                layers.push(Layer::new(&format!("{m}, h = {h}"), colour(k), mark, pts));
            }
            (
                "Two turns of the rotation field (x, y)' = (−y, x) from (1, 0): Euler spirals out".into(),
                (820, 760),
                vec![Panel::new(Axis::linear("x"), Axis::linear("y"), layers).equal()],
            )
        }
        "decay" => {
            let exact: Vec<(f64, f64)> = (0..=200)
                .map(|i| 10.0 * i as f64 / 200.0)
                .map(|t| (t, (-t).exp()))
                .collect();
            let mut layers = vec![Layer::new("exact e^(−kt)", RGBColor(0, 0, 0), Mark::Line(2), exact)];
            for (k, h) in [0.5, 1.5, 2.5].into_iter().enumerate() {
                let pts = ty(&trajectory("euler", decay, &[1.0], 10.0, h)?);
                layers.push(Layer::new(&format!("Euler, h = {h}/k"), colour(k), Mark::LineDots(2, 4), pts));
            }
            (
                "x' = −kx (k = 1) from x = 1: Euler decays for h < 1/k, oscillates for 1/k < h < 2/k, blows up beyond".into(),
                (1000, 680),
                vec![Panel::new(Axis::linear("t"), Axis::linear("x"), layers)],
            )
        }
        _ => (
            "One step of h = 1 on the rotation field from X₀ = (1, 0): on this linear field both land on the same point".into(),
            (1300, 680),
            construction(),
        ),
    };
    export(&a, &title, &panels)?;
    if let Some(plot) = &a.plot {
        crate::plot::figure(plot, &title, size, &panels).map_err(Outcome::BadInput)?;
        if a.format == "none" {
            say!("wrote {}", plot.display())?;
        }
    }
    Ok(())
}

/// Prints the figure's data as `--format` asks: every layer's points (a field's arrows
/// as tail, head pairs); a figure of several panels prefixes each name with its panel's.
fn export(a: &LectureArgs, title: &str, panels: &[Panel]) -> Result<(), Outcome> {
    let named = |p: &Panel, l: &Layer| {
        let name = if l.name.is_empty() { "guide" } else { &l.name };
        match panels.len() {
            1 => name.to_string(),
            _ => format!("{}: {name}", p.title.split(':').next().unwrap_or("")),
        }
    };
    let all = || {
        panels
            .iter()
            .flat_map(|p| p.layers.iter().map(move |l| (p, l)))
    };
    let (xl, yl) = (&panels[0].x.label, &panels[0].y.label);
    match a.format.as_str() {
        "json" => {
            let v = serde_json::json!({
                "figure": a.figure, "title": title, "x_label": xl, "y_label": yl,
                "series": all().map(|(p, l)| serde_json::json!({
                    "name": named(p, l),
                    "x": l.pts.iter().map(|p| p.0).collect::<Vec<_>>(),
                    "y": l.pts.iter().map(|p| p.1).collect::<Vec<_>>(),
                })).collect::<Vec<_>>(),
            });
            say!("{}", serde_json::to_string_pretty(&v).unwrap_or_default())?;
        }
        "csv" => {
            say!("series,{xl},{yl}")?;
            for (p, l) in all() {
                let name = named(p, l);
                for (x, y) in &l.pts {
                    say!("\"{name}\",{x},{y}")?;
                }
            }
        }
        _ => {}
    }
    Ok(())
}
