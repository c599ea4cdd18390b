//! The colours frames are drawn in: matplotlib's viridis for speed (perceptually
//! uniform and readable with every common colour-vision deficiency), greys for the rest.

use super::image::Rgb;
use plotters::style::colors::colormaps::{ColorMap, ViridisRGB};

/// The paper.
pub const PAPER: Rgb = [255, 255, 255];
/// Text and the plot frame.
pub const INK: Rgb = [30, 30, 30];
/// Grid lines.
pub const GRID: Rgb = [215, 215, 215];
/// Springs and cloth edges.
pub const LINK: Rgb = [110, 110, 110];

/// The colour of a speed `s` in [0, 1] of the animation's largest.
pub fn speed(s: f64) -> Rgb {
    let c = ViridisRGB.get_color(s.clamp(0.0, 1.0) as f32);
    [c.0, c.1, c.2]
}
