//! Plots with plotters: components against t, or a phase portrait.

use plotters::prelude::*;
use std::path::Path;

/// Writes a figure to `path`, PNG or SVG by its extension, through a temporary file
/// renamed at the end, so that a plot is either complete or absent. `draw` receives
/// the temporary path and the extension.
pub fn render_with(
    path: &Path, draw: impl FnOnce(&Path, &str) -> Result<(), String>,
) -> Result<(), String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if ext != "png" && ext != "svg" {
        return Err(format!(
            "--plot {}: the file must end in .png or .svg",
            path.display()
        ));
    }
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
    }
    let tmp = path.with_extension(format!("partial.{ext}"));
    draw(&tmp, &ext).map_err(|e| format!("plotting {}: {e}", path.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("writing {}: {e}", path.display()))
}

/// `render!(path, (w, h), |root| draw(root, …))`: [`render_with`] with the drawing
/// closure instantiated once per backend (a closure cannot be generic over it).
macro_rules! render {
    ($path:expr, $size:expr, $draw:expr) => {
        $crate::plot::render_with($path, |tmp, ext| {
            if ext == "png" {
                $draw(plotters::prelude::BitMapBackend::new(tmp, $size).into_drawing_area())
            } else {
                $draw(plotters::prelude::SVGBackend::new(tmp, $size).into_drawing_area())
            }
        })
    };
}
pub(crate) use render;

/// Draws `series` (name, values) against `t` — or, with `phase = Some((i, j))`, series
/// j against series i — into a PNG or SVG file chosen by the extension.
pub fn plot(
    path: &Path, title: &str, t: &[f64], series: &[(String, Vec<f64>)],
    phase: Option<(usize, usize)>,
) -> Result<(), String> {
    let (xlabel, ylabel, pts): (String, String, Vec<Named>) = match phase {
        Some((i, j)) => (
            series[i].0.clone(),
            series[j].0.clone(),
            vec![(
                format!("{} vs {}", series[j].0, series[i].0),
                series[i]
                    .1
                    .iter()
                    .copied()
                    .zip(series[j].1.iter().copied())
                    .collect(),
            )],
        ),
        None => (
            "t".into(),
            "value".into(),
            series
                .iter()
                .map(|(n, v)| {
                    (
                        n.clone(),
                        t.iter().copied().zip(v.iter().copied()).collect(),
                    )
                })
                .collect(),
        ),
    };
    lines(
        path,
        title,
        &xlabel,
        &ylabel,
        &pts,
        SeriesLabelPosition::UpperRight,
    )
}

fn bounds(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-12 * lo.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// One named (x, y) series.
pub type Named = (String, Vec<(f64, f64)>);
/// Named (x, y) series.
pub type Series = [Named];
/// A panel of a paired chart: its x-axis label and its series.
pub type Panel<'a> = (&'a str, &'a Series);

/// A log-log chart of several (x, y) series with markers and lines, e.g. error against
/// step size or against run time. Non-positive points are left out.
pub fn loglog(
    path: &Path, title: &str, xlabel: &str, ylabel: &str, series: &[(String, Vec<(f64, f64)>)],
    legend: SeriesLabelPosition,
) -> Result<(), String> {
    render!(path, (1000, 700), |root| single(
        root, title, xlabel, ylabel, series, legend
    ))
}

/// One log-log chart on a whole drawing area.
fn single<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>, title: &str, xlabel: &str, ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)], legend: SeriesLabelPosition,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|x| x.to_string())?;
    draw_loglog(&root, title, xlabel, ylabel, series, legend)?;
    root.present().map_err(|x| x.to_string())
}

fn draw_loglog<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>, title: &str, xlabel: &str, ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)], legend: SeriesLabelPosition,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let pos = |v: f64| v.is_finite() && v > 0.0;
    let all: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.1.iter().copied())
        .filter(|p| pos(p.0) && pos(p.1))
        .collect();
    if all.is_empty() {
        return Err("nothing to plot (no positive values)".into());
    }
    let (x0, x1) = all.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.0), b.max(p.0))
    });
    let (y0, y1) = all.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.1), b.max(p.1))
    });
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(
            (x0 / 1.5..x1 * 1.5).log_scale(),
            (y0 / 3.0..y1 * 3.0).log_scale(),
        )
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc(ylabel)
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", 18))
        .draw()
        .map_err(|x| e(&x))?;
    for (k, (name, pts)) in series.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let pts: Vec<(f64, f64)> = pts
            .iter()
            .copied()
            .filter(|p| pos(p.0) && pos(p.1))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(|x| e(&x))?;
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
            .map_err(|x| e(&x))?
            .label(name.clone())
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
    }
    chart
        .configure_series_labels()
        .position(legend)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 17))
        .draw()
        .map_err(|x| e(&x))?;
    Ok(())
}

/// Two log-log panels side by side sharing the y quantity (work-precision: error
/// against run time, and against rhs evaluations).
pub fn loglog_pair(
    path: &Path, title: &str, left: Panel<'_>, right: Panel<'_>, ylabel: &str,
) -> Result<(), String> {
    render!(path, (1600, 700), |root| both(
        root, title, left, right, ylabel
    ))
}

/// The two panels of [`loglog_pair`].
fn both<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>, title: &str, left: Panel<'_>, right: Panel<'_>,
    ylabel: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|x| x.to_string())?;
    let root = root
        .titled(title, ("sans-serif", 24))
        .map_err(|x| x.to_string())?;
    let (l, r) = root.split_horizontally(root.dim_in_pixel().0 / 2);
    draw_loglog(
        &l,
        "",
        left.0,
        ylabel,
        left.1,
        SeriesLabelPosition::LowerRight,
    )?;
    draw_loglog(
        &r,
        "",
        right.0,
        ylabel,
        right.1,
        SeriesLabelPosition::LowerRight,
    )?;
    root.present().map_err(|x| x.to_string())
}

/// One series on a linear-x, log-y chart with a horizontal reference level (the
/// stiffness profile against the stability boundary).
pub fn semilogy_with_level(
    path: &Path, title: &str, xlabel: &str, ylabel: &str, series: (&str, &[(f64, f64)]),
    level: (&str, f64),
) -> Result<(), String> {
    render!(path, (1000, 600), |root| draw_level(
        root, title, xlabel, ylabel, series, level
    ))
}

fn draw_level<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>, title: &str, xlabel: &str, ylabel: &str,
    series: (&str, &[(f64, f64)]), level: (&str, f64),
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: &dyn std::fmt::Display| x.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let pts: Vec<(f64, f64)> = series
        .1
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1 > 0.0)
        .collect();
    if pts.is_empty() {
        return Err("nothing to plot".into());
    }
    let (x0, x1) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (y0, y1) = pts
        .iter()
        .fold((level.1, level.1), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(
            x0..x1.max(x0 + f64::EPSILON),
            (y0 / 3.0..y1 * 3.0).log_scale(),
        )
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc(ylabel)
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .label_style(("sans-serif", 18))
        .draw()
        .map_err(|x| e(&x))?;
    let c0 = Palette99::pick(0).to_rgba();
    let c1 = Palette99::pick(1).to_rgba();
    chart
        .draw_series(pts.iter().map(|&p| Circle::new(p, 2, c0.filled())))
        .map_err(|x| e(&x))?
        .label(series.0)
        .legend(move |(x, y)| Circle::new((x + 10, y), 4, c0.filled()));
    chart
        .draw_series(LineSeries::new(
            [(x0, level.1), (x1, level.1)],
            c1.stroke_width(3),
        ))
        .map_err(|x| e(&x))?
        .label(level.0)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c1.stroke_width(3)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 17))
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}

/// Several named (x, y) series on linear axes, lines with markers at the data points.
pub fn lines(
    path: &Path, title: &str, xlabel: &str, ylabel: &str, series: &Series,
    legend: SeriesLabelPosition,
) -> Result<(), String> {
    render!(path, (1000, 750), |root| draw_lines(
        root, title, xlabel, ylabel, series, legend
    ))
}

fn draw_lines<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>, title: &str, xlabel: &str, ylabel: &str,
    series: &Series, legend: SeriesLabelPosition,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: &dyn std::fmt::Display| x.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (x0, x1) = bounds(series.iter().flat_map(|s| s.1.iter().map(|p| p.0)));
    let (y0, y1) = bounds(series.iter().flat_map(|s| s.1.iter().map(|p| p.1)));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc(ylabel)
        .label_style(("sans-serif", 18))
        .draw()
        .map_err(|x| e(&x))?;
    for (k, (name, pts)) in series.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let pts: Vec<(f64, f64)> = pts
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
            });
        // Markers only where they stay readable (the steps of a coarse method).
        if k > 0 && pts.len() <= 300 {
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(|x| e(&x))?;
        }
    }
    chart
        .configure_series_labels()
        .position(legend)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 17))
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}
