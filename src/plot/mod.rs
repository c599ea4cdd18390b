//! Figures with plotters: the charts the studies and `solve --plot` draw, PNG or SVG by
//! the file's extension, each written through the output layer (complete or absent).
//!
//! - `charts`: panels of named layers (lines, dashed lines, markers, arrows) on linear or
//!   logarithmic axes, equal-aspect where the plot is geometric;
//! - `regions`: stability regions in the complex plane, filled and contoured.
//!
//! Every figure shares one frame: the title across the top, the legend in its own column
//! to the right of the data (so that it never hides a curve), one colour-blind-safe
//! palette. plotters' bitmap backend draws lines and markers without antialiasing, so a
//! PNG is drawn at [`SUPERSAMPLE`]× its size and averaged down (text, lines and fills
//! alike); an SVG is drawn at its size and left to the viewer's own antialiasing.

mod charts;
mod regions;

pub use charts::{figure, Axis, Layer, Mark, Panel};
pub use regions::{regions, Region, RegionShape};

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// How many pixels a side a PNG's pixel is drawn from (3 × 3 = ten levels of coverage).
pub const SUPERSAMPLE: u32 = 3;

/// Colours that stay apart for every common colour-vision deficiency: Okabe & Ito's
/// without their yellow (which does not show on white), three of Tol's muted set, and
/// Okabe & Ito's black last (its tint is a plain grey).
pub const COLOURS: [RGBColor; 10] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(51, 34, 136),
    RGBColor(136, 34, 85),
    RGBColor(153, 153, 51),
    RGBColor(0, 0, 0),
];

/// The palette's `k`-th colour (it repeats after ten).
pub fn colour(k: usize) -> RGBColor {
    COLOURS[k % COLOURS.len()]
}

/// The grey of reference curves and of the lecture's field arrows.
pub const GREY: RGBColor = RGBColor(120, 120, 120);

/// Pixel sizes of one figure: the sizes below are given for the figure's own pixels
/// and multiplied by the drawing's scale (the supersampling factor for PNG).
#[derive(Clone, Copy, Debug)]
pub struct Px(pub u32);

impl Px {
    /// `v` figure pixels in drawing pixels.
    pub fn n(self, v: u32) -> u32 {
        v * self.0
    }
    /// Signed.
    pub fn i(self, v: i32) -> i32 {
        v * self.0 as i32
    }
    /// The figures' font at `size` figure pixels.
    pub fn font(self, size: u32) -> TextStyle<'static> {
        ("sans-serif", f64::from(self.n(size)))
            .into_font()
            .color(&BLACK)
    }
}

/// Sizes of the frame, in figure pixels.
const TITLE_FONT: u32 = 22;
const TITLE_BAND: u32 = 44;
const SUBTITLE: u32 = 22;
const LABEL_FONT: u32 = 17;
const LEGEND_FONT: u32 = 16;
const LEGEND_ROW: u32 = 26;
const LEGEND_KEY: u32 = 34;
const MARGIN: u32 = 16;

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

/// Draws a `w × h` PNG at [`SUPERSAMPLE`]× into memory with `draw` and writes its box
/// average to `tmp`.
pub fn supersampled(
    tmp: &Path, (w, h): (u32, u32), draw: impl FnOnce(&mut [u8], (u32, u32)) -> Result<(), String>,
) -> Result<(), String> {
    let s = SUPERSAMPLE as usize;
    let (bw, bh) = (w as usize * s, h as usize * s);
    let mut big = vec![255u8; bw * bh * 3];
    draw(&mut big, (bw as u32, bh as u32))?;
    let small = downsample(&big, (w as usize, h as usize), s);
    let file = std::fs::File::create(tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    // Antialiased edges have many colours: the adaptive filter and the best deflate
    // take about half the bytes off, for a few milliseconds.
    enc.set_compression(png::Compression::Best);
    enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut wr = enc.write_header().map_err(e)?;
    wr.write_image_data(&small).map_err(e)?;
    wr.finish().map_err(e)
}

/// The mean of each `s × s` block of the RGB image `big` (`w·s × h·s` pixels).
fn downsample(big: &[u8], (w, h): (usize, usize), s: usize) -> Vec<u8> {
    let bw = w * s;
    let n = (s * s) as u32;
    let mut out = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let mut acc = [0u32; 3];
            for dy in 0..s {
                let row = ((y * s + dy) * bw + x * s) * 3;
                for px in big[row..row + 3 * s].chunks_exact(3) {
                    acc[0] += u32::from(px[0]);
                    acc[1] += u32::from(px[1]);
                    acc[2] += u32::from(px[2]);
                }
            }
            let o = (y * w + x) * 3;
            for c in 0..3 {
                out[o + c] = ((acc[c] + n / 2) / n) as u8;
            }
        }
    }
    out
}

/// `render!(path, (w, h), |root, px| draw(root, px, …))`: [`render_with`] with the
/// drawing closure instantiated once per backend (a closure cannot be generic over it).
macro_rules! render {
    ($path:expr, $size:expr, $draw:expr) => {
        $crate::plot::render_with($path, |tmp, ext| {
            if ext == "png" {
                $crate::plot::supersampled(tmp, $size, |buf, big| {
                    $draw(
                        plotters::prelude::BitMapBackend::with_buffer(buf, big).into_drawing_area(),
                        $crate::plot::Px($crate::plot::SUPERSAMPLE),
                    )
                })
            } else {
                $draw(
                    plotters::prelude::SVGBackend::new(tmp, $size).into_drawing_area(),
                    $crate::plot::Px(1),
                )
            }
        })
    };
}
pub(crate) use render;

/// A plotters error as the message the command prints.
fn e(x: impl std::fmt::Display) -> String {
    x.to_string()
}

/// One legend entry: its text and the sample drawn before it.
#[derive(Clone, Debug)]
pub struct Key {
    /// The text.
    pub label: String,
    /// Its colour.
    pub colour: RGBColor,
    /// How the sample is drawn.
    pub mark: Mark,
}

/// Width in figure pixels of the legend column that `keys` need (0 without keys).
fn legend_width(keys: &[Key]) -> u32 {
    let font = ("sans-serif", f64::from(LEGEND_FONT)).into_font();
    let text = keys
        .iter()
        .map(|k| {
            font.box_size(&k.label)
                .map_or(8 * k.label.len() as u32, |b| b.0)
        })
        .max();
    text.map_or(0, |t| t + LEGEND_KEY + 3 * MARGIN)
}

/// The figure's frame: white, the title centred across the top (a second line after a
/// newline, smaller: what the figure is measured against), the legend in a column on
/// the right beginning level with the plots' tops. Returns the area left for the plots.
fn frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>, title: &str, keys: &[Key], px: Px,
) -> Result<DrawingArea<DB, Shift>, String>
where
    DB::ErrorType: 'static,
{
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    root.fill(&WHITE).map_err(e)?;
    let (w, _) = root.dim_in_pixel();
    let (line, sub) = title.split_once('\n').unwrap_or((title, ""));
    let band = if sub.is_empty() {
        TITLE_BAND
    } else {
        TITLE_BAND + SUBTITLE
    };
    let (top, body) = root.split_vertically(px.n(band));
    let centre = Pos::new(HPos::Center, VPos::Center);
    let mid = (w / 2) as i32;
    top.draw_text(
        line,
        &px.font(TITLE_FONT).pos(centre),
        (mid, px.i(TITLE_BAND as i32 / 2 + 2)),
    )
    .map_err(e)?;
    if !sub.is_empty() {
        let y = px.i((TITLE_BAND + SUBTITLE / 2) as i32 - 6);
        top.draw_text(sub, &px.font(LABEL_FONT).pos(centre), (mid, y))
            .map_err(e)?;
    }
    let lw = px.n(legend_width(keys));
    if lw == 0 {
        return Ok(body);
    }
    let (plots, side) = body.split_horizontally(w - lw);
    draw_legend(&side, keys, px)?;
    Ok(plots)
}

/// The legend's entries down the column `area`, each a sample and its text.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>, keys: &[Key], px: Px,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let font = px
        .font(LEGEND_FONT)
        .pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Left,
            plotters::style::text_anchor::VPos::Center,
        ));
    let x0 = px.i(MARGIN as i32);
    let xk = x0 + px.i(LEGEND_KEY as i32 - 8);
    for (row, k) in keys.iter().enumerate() {
        let y = px.i((MARGIN + LEGEND_ROW / 2 + LEGEND_ROW * row as u32) as i32);
        sample(area, k, (x0, xk, y), px)?;
        area.draw_text(&k.label, &font, (xk + px.i(8), y))
            .map_err(e)?;
    }
    Ok(())
}

/// A legend sample for `k` between x0 and x1 at height y (drawing pixels).
fn sample<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>, k: &Key, (x0, x1, y): (i32, i32, i32), px: Px,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let c = k.colour;
    let xm = (x0 + x1) / 2;
    let line = |w: u32| PathElement::new(vec![(x0, y), (x1, y)], c.stroke_width(px.n(w)));
    match k.mark {
        Mark::Line(w) => area.draw(&line(w)),
        Mark::Dashed(w) => {
            let d = (x1 - x0) / 5;
            for s in [0, 2, 4] {
                area.draw(&PathElement::new(
                    vec![(x0 + s * d, y), (x0 + (s + 1) * d, y)],
                    c.stroke_width(px.n(w)),
                ))
                .map_err(e)?;
            }
            Ok(())
        }
        Mark::Dots(r) => area.draw(&Circle::new((xm, y), px.n(r + 1), c.filled())),
        Mark::LineDots(w, r) => {
            area.draw(&line(w)).map_err(e)?;
            area.draw(&Circle::new((xm, y), px.n(r + 1), c.filled()))
        }
        Mark::Arrows(w) => {
            area.draw(&line(w)).map_err(e)?;
            let a = px.i(7);
            area.draw(&Polygon::new(
                vec![(x1, y), (x1 - a, y - a / 2), (x1 - a, y + a / 2)],
                c.filled(),
            ))
        }
        Mark::Fill => area
            .draw(&Rectangle::new(
                [(x0, y - px.i(7)), (x1, y + px.i(7))],
                regions::tint(c).filled(),
            ))
            .and_then(|_| {
                area.draw(&Rectangle::new(
                    [(x0, y - px.i(7)), (x1, y + px.i(7))],
                    c.stroke_width(px.n(2)),
                ))
            }),
    }
    .map_err(e)
}

/// Widens the narrower of the ranges `x`, `y` about its centre so that one unit spans
/// as many pixels on both axes of a `(w, h)`-pixel plot.
pub fn equal_aspect(x: (f64, f64), y: (f64, f64), (w, h): (u32, u32)) -> ((f64, f64), (f64, f64)) {
    let (sx, sy) = (
        (x.1 - x.0) / f64::from(w.max(1)),
        (y.1 - y.0) / f64::from(h.max(1)),
    );
    let widen = |r: (f64, f64), f: f64| {
        let (c, half) = (0.5 * (r.0 + r.1), 0.5 * (r.1 - r.0) * f);
        (c - half, c + half)
    };
    if sx < sy {
        (widen(x, sy / sx), y)
    } else {
        (x, widen(y, sx / sy))
    }
}

/// The pixel size of the plot that a chart with `MARGIN` all round and label areas
/// `(under, left)` (figure pixels) leaves inside an area of `dims` drawing pixels.
fn plot_dims(dims: (u32, u32), px: Px, (under, left): (u32, u32)) -> (u32, u32) {
    (
        dims.0.saturating_sub(px.n(2 * MARGIN + left)),
        dims.1.saturating_sub(px.n(2 * MARGIN + under)),
    )
}

/// The finite values' range with a 5% pad ((−1, 1) when there are none).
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

/// Named series as lines in the palette's colours, with markers at the points when
/// there are few enough to read.
pub fn layers(series: &[Named]) -> Vec<Layer> {
    series
        .iter()
        .enumerate()
        .map(|(k, (name, pts))| {
            Layer::new(name, colour(k), Mark::for_points(pts.len()), pts.clone())
        })
        .collect()
}

/// One log-log panel of `series`, e.g. error against step size or against run time.
pub fn loglog(
    path: &Path, title: &str, xlabel: &str, ylabel: &str, series: &[Named],
) -> Result<(), String> {
    let p = Panel::new(Axis::log(xlabel), Axis::log(ylabel), layers(series));
    figure(path, title, (1000, 680), &[p])
}

/// Draws `series` (name, values) against `t` — or, with `phase = Some((i, j))`, series
/// j against series i at equal aspect — into a PNG or SVG file chosen by the extension.
pub fn plot(
    path: &Path, title: &str, t: &[f64], series: &[(String, Vec<f64>)],
    phase: Option<(usize, usize)>,
) -> Result<(), String> {
    let panel = match phase {
        Some((i, j)) => {
            let pts: Vec<(f64, f64)> = series[i]
                .1
                .iter()
                .copied()
                .zip(series[j].1.iter().copied())
                .collect();
            let name = format!("{} against {}", series[j].0, series[i].0);
            Panel::new(
                Axis::linear(&series[i].0),
                Axis::linear(&series[j].0),
                vec![Layer::new(&name, colour(0), Mark::Line(2), pts)],
            )
            .equal()
        }
        None => {
            let named: Vec<Named> = series
                .iter()
                .map(|(n, v)| {
                    (
                        n.clone(),
                        t.iter().copied().zip(v.iter().copied()).collect(),
                    )
                })
                .collect();
            Panel::new(Axis::linear("t"), Axis::linear("value"), layers(&named))
        }
    };
    let size = if phase.is_some() {
        (900, 800)
    } else {
        (1000, 680)
    };
    figure(path, title, size, &[panel])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_aspect_widens_the_narrow_range_about_its_centre() {
        // 2 units over 400 px across, 2 units over 200 px down: x must widen to 4.
        let (x, y) = equal_aspect((-1.0, 1.0), (0.0, 2.0), (400, 200));
        assert_eq!(y, (0.0, 2.0));
        assert!(
            (x.0 + 2.0).abs() < 1e-12 && (x.1 - 2.0).abs() < 1e-12,
            "{x:?}"
        );
        let (x, y) = equal_aspect((0.0, 10.0), (0.0, 1.0), (100, 100));
        assert_eq!(x, (0.0, 10.0));
        assert!(
            (y.0 + 4.5).abs() < 1e-12 && (y.1 - 5.5).abs() < 1e-12,
            "{y:?}"
        );
    }

    #[test]
    fn downsampling_averages_each_block() {
        // A 2 × 1 image at s = 2: the left block half black, the right all white.
        let mut big = vec![255u8; 4 * 2 * 3];
        for p in [0usize, 4] {
            big[p * 3..p * 3 + 3].fill(0);
        }
        let small = downsample(&big, (2, 1), 2);
        assert_eq!(small, vec![128, 128, 128, 255, 255, 255]);
    }
}
