//! Plots with plotters: components against t, or a phase portrait.

use plotters::prelude::*;
use std::path::Path;

/// Draws `series` (name, values) against `t` — or, with `phase = Some((i, j))`, series
/// j against series i — into a PNG or SVG file chosen by the extension.
pub fn plot(
    path: &Path,
    title: &str,
    t: &[f64],
    series: &[(String, Vec<f64>)],
    phase: Option<(usize, usize)>,
) -> Result<(), String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
    }
    // Draw to a temporary name, then rename: a plot is either complete or absent.
    let tmp = path.with_extension(format!("partial.{ext}"));
    let res = match ext.as_str() {
        "png" => draw(
            BitMapBackend::new(&tmp, (1000, 700)).into_drawing_area(),
            title,
            t,
            series,
            phase,
        ),
        "svg" => draw(
            SVGBackend::new(&tmp, (1000, 700)).into_drawing_area(),
            title,
            t,
            series,
            phase,
        ),
        _ => {
            return Err(format!(
                "--plot {}: the file must end in .png or .svg",
                path.display()
            ))
        }
    };
    res.map_err(|e| format!("plotting {}: {e}", path.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("writing {}: {e}", path.display()))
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

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    t: &[f64],
    series: &[(String, Vec<f64>)],
    phase: Option<(usize, usize)>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: &dyn std::fmt::Display| x.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (xs, xlabel): (Vec<f64>, String) = match phase {
        Some((i, _)) => (series[i].1.clone(), series[i].0.clone()),
        None => (t.to_vec(), "t".into()),
    };
    let (x0, x1) = bounds(xs.iter().copied());
    let (y0, y1) = match phase {
        Some((_, j)) => bounds(series[j].1.iter().copied()),
        None => bounds(series.iter().flat_map(|s| s.1.iter().copied())),
    };
    let ylabel = match phase {
        Some((_, j)) => series[j].0.clone(),
        None => "value".into(),
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 26))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc(ylabel)
        .label_style(("sans-serif", 18))
        .draw()
        .map_err(|x| e(&x))?;
    let plotted: Vec<(String, Vec<(f64, f64)>)> = match phase {
        Some((i, j)) => vec![(
            format!("{} vs {}", series[j].0, series[i].0),
            series[i]
                .1
                .iter()
                .copied()
                .zip(series[j].1.iter().copied())
                .collect(),
        )],
        None => series
            .iter()
            .map(|(n, v)| {
                (
                    n.clone(),
                    t.iter().copied().zip(v.iter().copied()).collect(),
                )
            })
            .collect(),
    };
    for (k, (name, pts)) in plotted.into_iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        chart
            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 18))
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}
