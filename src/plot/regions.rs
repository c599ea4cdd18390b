//! Stability regions in the complex plane z = hλ: a Runge–Kutta method's boundary
//! |R(z)| = 1 traced cell by cell, a BDF method's boundary locus, the axis intervals
//! marked.

use super::{axes, e, frame, legend, render};
use ode::analysis::stability::boundary_cells;
use plotters::prelude::*;
use std::path::Path;

/// What bounds a region.
pub enum RegionShape<'a> {
    /// A Runge–Kutta method (A, b): |R(z)| = 1 found on a grid over the frame.
    RungeKutta {
        /// Its matrix A.
        a: &'a [Vec<f64>],
        /// Its weights b.
        b: &'a [f64],
    },
    /// A boundary locus given as points (BDF: stable outside it).
    Locus(Vec<(f64, f64)>),
}

/// One method's region and its marks.
pub struct Region<'a> {
    /// Legend text.
    pub label: String,
    /// The boundary.
    pub shape: RegionShape<'a>,
    /// Where the region meets the negative real axis (crossed), if it does.
    pub real: Option<f64>,
    /// Its reach up the imaginary axis (triangles at ±), if any.
    pub imag: Option<f64>,
    /// An A-stable Runge–Kutta method (its interesting part lies right of the axis).
    pub a_stable: bool,
}

/// Grid of the boundary scan over the frame.
const CELLS: (usize, usize) = (400, 360);

/// Draws `regions` into `path` (PNG or SVG).
pub fn regions(path: &Path, title: &str, regions: &[Region<'_>]) -> Result<(), String> {
    render!(path, (1000, 800), |root| draw(root, title, regions))
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>, title: &str, regions: &[Region<'_>],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(e)?;
    // Frame the most negative real interval (or a BDF locus) with some margin.
    let left = regions
        .iter()
        .filter_map(|r| r.real)
        .filter(|x| x.is_finite())
        .fold(-3.0f64, f64::min)
        - 1.0;
    // With only A-stable methods the interesting part (where they are unstable) lies to
    // the right: widen the frame there.
    let (x0, x1, y0, y1) = if regions.iter().all(|r| r.a_stable) {
        (-4.0, 12.0, -8.0, 8.0)
    } else {
        (left.max(-12.0), 3.0, -4.5, 4.5)
    };
    let mut chart = frame(&root, title, 60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    axes(&mut chart, "Re z = Re hλ", "Im z", [false, false])?;
    for (k, r) in regions.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let key =
            move |(x, y): (i32, i32)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], color.filled());
        match &r.shape {
            RegionShape::RungeKutta { a, b } => {
                let pts = boundary_cells(a, b, (x0, x1, CELLS.0), (y0, y1, CELLS.1));
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 1, color.filled())))
                    .map_err(e)?
                    .label(&r.label)
                    .legend(key);
                if let Some(re) = r.real.filter(|x| x.is_finite()) {
                    chart
                        .draw_series([Cross::new((re, 0.0), 6, color.stroke_width(2))])
                        .map_err(e)?;
                }
                if let Some(im) = r.imag {
                    chart
                        .draw_series([
                            TriangleMarker::new((0.0, im), 6, color.filled()),
                            TriangleMarker::new((0.0, -im), 6, color.filled()),
                        ])
                        .map_err(e)?;
                }
            }
            RegionShape::Locus(locus) => {
                chart
                    .draw_series(LineSeries::new(locus.clone(), color.stroke_width(2)))
                    .map_err(e)?
                    .label(&r.label)
                    .legend(key);
            }
        }
    }
    for axis in [[(x0, 0.0), (x1, 0.0)], [(0.0, y0), (0.0, y1)]] {
        chart
            .draw_series(LineSeries::new(axis, BLACK.mix(0.4)))
            .map_err(e)?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    root.present().map_err(e)
}
