//! Panels of named layers on linear or logarithmic axes: every line chart the studies
//! draw (error against step size or run time, drift, stiffness, trajectories, phase
//! portraits, the lecture's constructions) is one [`figure`] of one or more [`Panel`]s.

use super::{bounds, e, equal_aspect, frame, plot_dims, render, Key, Px, LABEL_FONT, MARGIN};
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// How a layer is drawn; widths and radii in figure pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mark {
    /// A polyline of the given width.
    Line(u32),
    /// A dashed polyline.
    Dashed(u32),
    /// Filled discs of the given radius at the points.
    Dots(u32),
    /// A polyline with discs at the points.
    LineDots(u32, u32),
    /// Arrows from each even-numbered point to the next.
    Arrows(u32),
    /// A filled region (legend samples only: the stability fills).
    Fill,
}

impl Mark {
    /// A line, with markers while `n` points stay few enough to read one by one.
    pub fn for_points(n: usize) -> Mark {
        if n <= 60 {
            Mark::LineDots(2, 4)
        } else {
            Mark::Line(2)
        }
    }
}

/// One series of points and how it is drawn.
#[derive(Clone, Debug)]
pub struct Layer {
    /// Legend text; empty for a layer the legend leaves out.
    pub name: String,
    /// Its colour.
    pub colour: RGBColor,
    /// How it is drawn.
    pub mark: Mark,
    /// Its points (for [`Mark::Arrows`], tail and head pairs).
    pub pts: Vec<(f64, f64)>,
}

impl Layer {
    /// A layer named `name` (the empty name keeps it out of the legend).
    pub fn new(name: &str, colour: RGBColor, mark: Mark, pts: Vec<(f64, f64)>) -> Layer {
        Layer {
            name: name.to_string(),
            colour,
            mark,
            pts,
        }
    }
}

/// An axis: its label and scale.
#[derive(Clone, Debug)]
pub struct Axis {
    /// The label.
    pub label: String,
    /// Logarithmic (positive values only).
    pub log: bool,
}

impl Axis {
    /// A linear axis.
    pub fn linear(label: &str) -> Axis {
        Axis {
            label: label.into(),
            log: false,
        }
    }
    /// A logarithmic axis.
    pub fn log(label: &str) -> Axis {
        Axis {
            label: label.into(),
            log: true,
        }
    }
}

/// One chart of a figure.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Its own title above it (empty: none).
    pub title: String,
    /// The horizontal axis.
    pub x: Axis,
    /// The vertical axis.
    pub y: Axis,
    /// What it shows, drawn in order (the last on top).
    pub layers: Vec<Layer>,
    /// One unit spans as many pixels across as down (geometric plots; linear axes).
    pub equal: bool,
    /// The ranges shown, when not the data's (panels to compare side by side).
    pub range: Option<((f64, f64), (f64, f64))>,
}

impl Panel {
    /// A panel of `layers` on the axes `x`, `y`.
    pub fn new(x: Axis, y: Axis, layers: Vec<Layer>) -> Panel {
        Panel {
            title: String::new(),
            x,
            y,
            layers,
            equal: false,
            range: None,
        }
    }
    /// Showing `x` × `y` whatever the data.
    pub fn ranged(mut self, x: (f64, f64), y: (f64, f64)) -> Panel {
        self.range = Some((x, y));
        self
    }
    /// At equal aspect.
    pub fn equal(mut self) -> Panel {
        self.equal = true;
        self
    }
    /// With its own title.
    pub fn titled(mut self, title: &str) -> Panel {
        self.title = title.into();
        self
    }
}

/// The legend of `panels`: each named layer once, in order of first appearance.
fn keys(panels: &[Panel]) -> Vec<Key> {
    let mut keys: Vec<Key> = Vec::new();
    for l in panels.iter().flat_map(|p| &p.layers) {
        if !l.name.is_empty() && !keys.iter().any(|k| k.label == l.name) {
            keys.push(Key {
                label: l.name.clone(),
                colour: l.colour,
                mark: l.mark,
            });
        }
    }
    keys
}

/// Draws `panels` side by side under `title`, the legend to their right, into `path`
/// (PNG or SVG). `size` is the size of the plots; the figure widens by the legend.
pub fn figure(path: &Path, title: &str, size: (u32, u32), panels: &[Panel]) -> Result<(), String> {
    if panels.is_empty() {
        return Err("nothing to plot".into());
    }
    let keys = keys(panels);
    let size = (size.0 + super::legend_width(&keys), size.1);
    render!(path, size, |root, px| draw(root, px, title, &keys, panels))
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>, px: Px, title: &str, keys: &[Key], panels: &[Panel],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let plots = frame(&root, title, keys, px)?;
    for (area, panel) in plots.split_evenly((1, panels.len())).iter().zip(panels) {
        draw_panel(area, px, panel)?;
    }
    root.present().map_err(e)
}

/// The data's range on one axis: positive values on a log axis (a factor 1.5 either
/// side), finite ones on a linear axis (5% either side).
fn range(
    panel: &Panel, axis: &Axis, pick: impl Fn(&(f64, f64)) -> f64,
) -> Result<(f64, f64), String> {
    let vals = panel.layers.iter().flat_map(|l| l.pts.iter().map(&pick));
    if axis.log {
        let (lo, hi) = vals
            .filter(|v| v.is_finite() && *v > 0.0)
            .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        if !lo.is_finite() {
            return Err(format!(
                "nothing to plot: no positive values of {}",
                axis.label
            ));
        }
        Ok((lo / 1.5, hi * 1.5))
    } else {
        Ok(bounds(vals))
    }
}

/// Label area under the plot and left of it, in figure pixels (log ticks are wider).
fn label_areas(panel: &Panel) -> (u32, u32) {
    (52, if panel.y.log { 78 } else { 66 })
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>, px: Px, panel: &Panel,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let area = if panel.title.is_empty() {
        area.clone()
    } else {
        area.titled(&panel.title, px.font(LABEL_FONT + 1))
            .map_err(e)?
    };
    let (mut x, mut y) = match panel.range {
        Some(r) => r,
        None => (
            range(panel, &panel.x, |p| p.0)?,
            range(panel, &panel.y, |p| p.1)?,
        ),
    };
    let (xa, ya) = label_areas(panel);
    if panel.equal && !panel.x.log && !panel.y.log {
        (x, y) = equal_aspect(x, y, plot_dims(area.dim_in_pixel(), px, (xa, ya)));
    }
    let mut b = ChartBuilder::on(&area);
    b.margin(px.n(MARGIN))
        .x_label_area_size(px.n(xa))
        .y_label_area_size(px.n(ya));
    // One body for the four scale combinations (their coordinate types differ).
    macro_rules! body {
        ($xr:expr, $yr:expr) => {{
            let mut chart = b.build_cartesian_2d($xr, $yr).map_err(e)?;
            mesh(
                &mut chart,
                px,
                (&panel.x.label, &panel.y.label),
                [panel.x.log, panel.y.log],
            )?;
            for l in &panel.layers {
                layer(&mut chart, px, l, panel)?;
            }
            Ok(())
        }};
    }
    match (panel.x.log, panel.y.log) {
        (false, false) => body!(x.0..x.1, y.0..y.1),
        (true, false) => body!((x.0..x.1).log_scale(), y.0..y.1),
        (false, true) => body!(x.0..x.1, (y.0..y.1).log_scale()),
        (true, true) => body!((x.0..x.1).log_scale(), (y.0..y.1).log_scale()),
    }
}

/// Grid, tick labels (scientific on a log axis) and axis labels.
pub(super) fn mesh<DB: DrawingBackend, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>, px: Px, (xl, yl): (&str, &str),
    log: [bool; 2],
) -> Result<(), String>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    DB::ErrorType: 'static,
{
    // On a log axis, labels at 1, 2 and 5 of each decade only (plotters offers every
    // integer multiple when the axis spans less than a few decades).
    let sci = |v: &f64| {
        let m = v / 10f64.powf(v.log10().floor());
        if [1.0, 2.0, 5.0, 10.0]
            .iter()
            .any(|k| (m - k).abs() < 1e-6 * k)
        {
            format!("{v:.0e}")
        } else {
            String::new()
        }
    };
    // On a linear axis, a tick a rounding error away from 0 (or at −0) reads "0.0",
    // not "-0.0".
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let snap = |v: f64, span: f64| if v.abs() <= 1e-9 * span.abs() { 0.0 } else { v };
    let lin_x = move |v: &f64| X::format(&snap(*v, xr.end - xr.start));
    let lin_y = move |v: &f64| Y::format(&snap(*v, yr.end - yr.start));
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(xl)
        .y_desc(yl)
        .label_style(px.font(LABEL_FONT))
        .axis_desc_style(px.font(LABEL_FONT))
        .bold_line_style(BLACK.mix(0.12).stroke_width(px.n(1)))
        .light_line_style(BLACK.mix(0.04).stroke_width(px.n(1)))
        .axis_style(BLACK.stroke_width(px.n(1)))
        .x_label_style(px.font(LABEL_FONT))
        .set_all_tick_mark_size(px.n(5));
    if log[0] {
        mesh.x_label_formatter(&sci);
    } else {
        mesh.x_label_formatter(&lin_x);
    }
    if log[1] {
        mesh.y_label_formatter(&sci);
    } else {
        mesh.y_label_formatter(&lin_y);
    }
    mesh.draw().map_err(e)
}

/// Draws one layer; points a log axis cannot show (and non-finite ones) are left out.
fn layer<DB: DrawingBackend, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>, px: Px, l: &Layer, panel: &Panel,
) -> Result<(), String>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
    DB::ErrorType: 'static,
{
    let ok = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
    let keep = |p: &(f64, f64)| ok(p.0, panel.x.log) && ok(p.1, panel.y.log);
    let c = l.colour;
    let pts = || l.pts.iter().copied().filter(keep);
    match l.mark {
        Mark::Line(w) => {
            chart
                .draw_series(LineSeries::new(pts(), c.stroke_width(px.n(w))))
                .map_err(e)?;
        }
        Mark::Dashed(w) => {
            chart
                .draw_series(DashedLineSeries::new(
                    pts().collect::<Vec<_>>(),
                    px.n(8),
                    px.n(6),
                    c.stroke_width(px.n(w)),
                ))
                .map_err(e)?;
        }
        Mark::Dots(r) => {
            chart
                .draw_series(pts().map(|p| Circle::new(p, px.n(r), c.filled())))
                .map_err(e)?;
        }
        Mark::LineDots(w, r) => {
            chart
                .draw_series(LineSeries::new(pts(), c.stroke_width(px.n(w))))
                .map_err(e)?;
            chart
                .draw_series(pts().map(|p| Circle::new(p, px.n(r), c.filled())))
                .map_err(e)?;
        }
        Mark::Arrows(w) => {
            for pair in l.pts.chunks_exact(2) {
                if keep(&pair[0]) && keep(&pair[1]) {
                    arrow(chart, px, (pair[0], pair[1]), c, w)?;
                }
            }
        }
        Mark::Fill => {}
    }
    Ok(())
}

/// An arrow from `tail` to `head`, its head a triangle sized in pixels (so that it
/// keeps its shape on any scale), shorter arrows getting smaller heads.
fn arrow<DB: DrawingBackend, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>, px: Px,
    (tail, head): ((f64, f64), (f64, f64)), c: RGBColor, w: u32,
) -> Result<(), String>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
    DB::ErrorType: 'static,
{
    let (t, h) = (chart.backend_coord(&tail), chart.backend_coord(&head));
    let (dx, dy) = (f64::from(h.0 - t.0), f64::from(h.1 - t.1));
    let len = dx.hypot(dy);
    if len < 1.0 {
        return Ok(());
    }
    let size = (f64::from(px.n(7 + 3 * w))).min(0.5 * len);
    let (ux, uy) = (dx / len, dy / len);
    let base = (f64::from(h.0) - ux * size, f64::from(h.1) - uy * size);
    let side = 0.45 * size;
    let corner = |s: f64| {
        (
            (base.0 - uy * s).round() as i32,
            (base.1 + ux * s).round() as i32,
        )
    };
    let shaft_end = (base.0.round() as i32, base.1.round() as i32);
    let area = chart.plotting_area();
    let origin = area.get_base_pixel();
    // The plotting area draws in its own pixel frame: shift the backend coordinates.
    let local = |p: (i32, i32)| (p.0 - origin.0, p.1 - origin.1);
    let strip = area.strip_coord_spec();
    strip
        .draw(&PathElement::new(
            vec![local(t), local(shaft_end)],
            c.stroke_width(px.n(w)),
        ))
        .map_err(e)?;
    strip
        .draw(&Polygon::new(
            vec![local(h), local(corner(side)), local(corner(-side))],
            c.filled(),
        ))
        .map_err(e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::colour;

    /// A scratch file for one test.
    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("tangent-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    /// The points of every SVG polyline of more than two points drawn in `stroke`
    /// (e.g. "#0072B2"): the data's, not the legend's samples.
    fn polylines(svg: &str, stroke: &str) -> Vec<(f64, f64)> {
        svg.split("<polyline")
            .skip(1)
            .filter(|p| p.contains(&format!("stroke=\"{stroke}\"")))
            .map(|p| {
                let pts = p
                    .split("points=\"")
                    .nth(1)
                    .unwrap()
                    .split('"')
                    .next()
                    .unwrap();
                pts.split_whitespace()
                    .map(|xy| {
                        let (x, y) = xy.split_once(',').unwrap();
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect::<Vec<_>>()
            })
            .filter(|pts| pts.len() > 2)
            .flatten()
            .collect()
    }

    /// A panel of one layer on linear (or log) axes.
    fn one(name: &str, colour: RGBColor, mark: Mark, pts: Vec<(f64, f64)>, log: bool) -> Panel {
        let axis = |l: &str| if log { Axis::log(l) } else { Axis::linear(l) };
        Panel::new(
            axis("x"),
            axis("y"),
            vec![Layer::new(name, colour, mark, pts)],
        )
    }

    fn circle() -> Vec<(f64, f64)> {
        (0..=200)
            .map(|i| std::f64::consts::TAU * f64::from(i) / 200.0)
            .map(|t| (t.cos(), t.sin()))
            .collect()
    }

    #[test]
    fn an_equal_aspect_circle_is_round_and_the_legend_is_beside_the_data() {
        // A wide figure: without equal aspect the circle would be drawn twice as wide.
        let path = scratch("circle.svg");
        let panel = one("unit circle", colour(0), Mark::Line(2), circle(), false).equal();
        figure(&path, "circle", (1000, 500), &[panel]).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        let pts = polylines(&svg, "#0072B2");
        assert!(pts.len() > 100, "{} points", pts.len());
        let span = |f: fn(&(f64, f64)) -> f64| {
            let v: Vec<f64> = pts.iter().map(f).collect();
            v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
        };
        let (w, h) = (span(|p| p.0), span(|p| p.1));
        assert!((w - h).abs() <= 0.01 * h + 2.0, "{w} × {h} px");
        // The legend's text starts right of everything the data drew.
        let right = pts.iter().map(|p| p.0).fold(f64::MIN, f64::max);
        let at = svg.find("unit circle").unwrap();
        let tag = &svg[svg[..at].rfind("<text").unwrap()..at];
        let x: f64 = tag
            .split("x=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(x > right, "legend at x = {x}, data to {right}");
    }

    #[test]
    fn a_png_is_antialiased() {
        // Discs along a diagonal. plotters' bitmap backend blends a little of their rims
        // (25 grey levels here when drawn at 1×); at 3× averaged down, every rim pixel
        // takes its share of coverage (about 150 levels).
        let path = scratch("discs.png");
        let line = (0..=10)
            .map(|i| (f64::from(i), 0.37 * f64::from(i)))
            .collect();
        let panel = one("", RGBColor(0, 0, 0), Mark::Dots(8), line, false);
        figure(&path, "", (300, 200), &[panel]).unwrap();
        let decoder = png::Decoder::new(std::fs::File::open(&path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (300, 200));
        // Inside the plot, away from the text (antialiased either way), counting the
        // greys darker than any grid line.
        let mut levels = std::collections::BTreeSet::new();
        for y in 70..125 {
            for x in 100..270 {
                let px = &buf[(y * 300 + x) * 3..][..3];
                if px[0] == px[1] && px[1] == px[2] && px[0] < 200 {
                    levels.insert(px[0]);
                }
            }
        }
        assert!(levels.len() >= 80, "grey levels {levels:?}");
    }

    #[test]
    fn log_axes_leave_out_what_they_cannot_show_and_an_empty_panel_is_an_error() {
        let path = scratch("empty.svg");
        let panel = one(
            "a",
            colour(0),
            Mark::Line(2),
            vec![(0.0, 1.0), (-1.0, 2.0)],
            true,
        );
        let err = figure(&path, "t", (400, 300), &[panel]).unwrap_err();
        assert!(err.contains("no positive values of x"), "{err}");
        assert!(!path.exists());
        assert!(figure(&path, "t", (400, 300), &[]).is_err());
    }
}
