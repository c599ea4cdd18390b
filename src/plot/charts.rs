//! Log-log, paired log-log, semi-log and line charts of named (x, y) series.

use super::{axes, bounds, coloured, e, frame, legend, render, Panel, Series};
use plotters::prelude::*;
use std::path::Path;

/// A log-log chart of several (x, y) series with markers and lines, e.g. error against
/// step size or against run time. Non-positive points are left out.
pub fn loglog(
    path: &Path, title: &str, xlabel: &str, ylabel: &str, series: &[(String, Vec<(f64, f64)>)],
    at: SeriesLabelPosition,
) -> Result<(), String> {
    render!(path, (1000, 700), |root| single(
        root, title, xlabel, ylabel, series, at
    ))
}

/// One log-log chart on a whole drawing area.
fn single<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>, title: &str, xlabel: &str, ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)], at: SeriesLabelPosition,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(e)?;
    draw_loglog(&root, title, xlabel, ylabel, series, at)?;
    root.present().map_err(e)
}

fn draw_loglog<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>, title: &str, xlabel: &str, ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)], at: SeriesLabelPosition,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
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
    let mut chart = frame(root, title, 90)
        .build_cartesian_2d(
            (x0 / 1.5..x1 * 1.5).log_scale(),
            (y0 / 3.0..y1 * 3.0).log_scale(),
        )
        .map_err(e)?;
    axes(&mut chart, xlabel, ylabel, [true, true])?;
    for (color, name, pts) in coloured(series, |x, y| pos(x) && pos(y)) {
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(e)?;
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
            .map_err(e)?
            .label(name)
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
    }
    legend(&mut chart, at)?;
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
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(title, ("sans-serif", 24)).map_err(e)?;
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
    root.present().map_err(e)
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
    root.fill(&WHITE).map_err(e)?;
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
    let mut chart = frame(&root, title, 90)
        .build_cartesian_2d(
            x0..x1.max(x0 + f64::EPSILON),
            (y0 / 3.0..y1 * 3.0).log_scale(),
        )
        .map_err(e)?;
    axes(&mut chart, xlabel, ylabel, [false, true])?;
    let c0 = Palette99::pick(0).to_rgba();
    let c1 = Palette99::pick(1).to_rgba();
    chart
        .draw_series(pts.iter().map(|&p| Circle::new(p, 2, c0.filled())))
        .map_err(e)?
        .label(series.0)
        .legend(move |(x, y)| Circle::new((x + 10, y), 4, c0.filled()));
    chart
        .draw_series(LineSeries::new(
            [(x0, level.1), (x1, level.1)],
            c1.stroke_width(3),
        ))
        .map_err(e)?
        .label(level.0)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c1.stroke_width(3)));
    legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    root.present().map_err(e)
}

/// Several named (x, y) series on linear axes, lines with markers at the data points.
pub fn lines(
    path: &Path, title: &str, xlabel: &str, ylabel: &str, series: &Series, at: SeriesLabelPosition,
) -> Result<(), String> {
    render!(path, (1000, 750), |root| draw_lines(
        root, title, xlabel, ylabel, series, at
    ))
}

fn draw_lines<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>, title: &str, xlabel: &str, ylabel: &str,
    series: &Series, at: SeriesLabelPosition,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(e)?;
    let (x0, x1) = bounds(series.iter().flat_map(|s| s.1.iter().map(|p| p.0)));
    let (y0, y1) = bounds(series.iter().flat_map(|s| s.1.iter().map(|p| p.1)));
    let mut chart = frame(&root, title, 70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    axes(&mut chart, xlabel, ylabel, [false, false])?;
    let finite = |x: f64, y: f64| x.is_finite() && y.is_finite();
    for (k, (color, name, pts)) in coloured(series, finite).enumerate() {
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(e)?
            .label(name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
            });
        // Markers only where they stay readable (the steps of a coarse method).
        if k > 0 && pts.len() <= 300 {
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(e)?;
        }
    }
    legend(&mut chart, at)?;
    root.present().map_err(e)
}
