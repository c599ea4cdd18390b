//! Figures with plotters: the charts the studies and `solve --plot` draw, PNG or SVG by
//! the file's extension, each written through the output layer (complete or absent).
//!
//! - `charts`: log-log, paired log-log, semi-log with a level, and line charts;
//! - `regions`: stability regions in the complex plane.
//!
//! Every chart shares one frame (caption, margins, fonts) and one legend style, set
//! here.

mod charts;
mod regions;

pub use charts::{lines, loglog, loglog_pair, semilogy_with_level};
pub use regions::{regions, Region, RegionShape};

use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::SizeDesc;
use std::path::Path;

/// Writes a figure to `path`, PNG or SVG by its extension, through
/// [`crate::output::publish`]. `draw` receives the temporary path and the extension.
pub fn render_with(
    path: &Path, draw: impl FnOnce(&Path, &str) -> Result<(), String>,
) -> Result<(), String> {
    let ext = format_of(path)?;
    crate::output::publish(path, |tmp| draw(tmp, ext))
}

/// The figure format `path` asks for, "png" or "svg" by its extension: a command checks
/// it before it starts its work.
pub fn format_of(path: &Path) -> Result<&'static str, String> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if ext.eq_ignore_ascii_case("png") {
        Ok("png")
    } else if ext.eq_ignore_ascii_case("svg") {
        Ok("svg")
    } else {
        Err(format!(
            "--plot {}: the file must end in .png or .svg",
            path.display()
        ))
    }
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

/// A plotters error as the message the command prints.
fn e(x: impl std::fmt::Display) -> String {
    x.to_string()
}

/// The chart builder every figure starts from: its caption, margin and label areas
/// (`y_area` pixels for the y labels, which log scales need more of).
fn frame<'a, 'b, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>, title: &str, y_area: impl SizeDesc,
) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(root);
    b.caption(title, ("sans-serif", 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(y_area);
    b
}

/// Draws the grid, tick labels and axis descriptions; `log` axes (x, y) get their ticks
/// in scientific notation.
fn axes<DB: DrawingBackend, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>, xlabel: &str, ylabel: &str, log: [bool; 2],
) -> Result<(), String>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    DB::ErrorType: 'static,
{
    let sci = |v: &f64| format!("{v:.0e}");
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(xlabel)
        .y_desc(ylabel)
        .label_style(("sans-serif", 18));
    if log[0] {
        mesh.x_label_formatter(&sci);
    }
    if log[1] {
        mesh.y_label_formatter(&sci);
    }
    mesh.draw().map_err(e)
}

/// Each series with its palette colour and the points `keep` accepts (a log axis
/// takes positive values only, a linear one finite values).
fn coloured<'s>(
    series: &'s Series, keep: impl Fn(f64, f64) -> bool + 's,
) -> impl Iterator<Item = (RGBAColor, &'s str, Vec<(f64, f64)>)> + 's {
    series.iter().enumerate().map(move |(k, (name, pts))| {
        let kept = pts.iter().copied().filter(|p| keep(p.0, p.1)).collect();
        (Palette99::pick(k).to_rgba(), name.as_str(), kept)
    })
}

/// Draws the series' legend at `at` in the shared style.
fn legend<'a, 'b, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &'b mut ChartContext<'a, DB, CT>, at: SeriesLabelPosition,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(at)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 17))
        .draw()
        .map_err(e)
}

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
