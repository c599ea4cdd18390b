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

/// The frame (x0, x1, y0, y1): the most negative real interval with some margin, and
/// every BDF locus whole.
fn bounds(regions: &[Region<'_>]) -> (f64, f64, f64, f64) {
    let left = regions
        .iter()
        .filter_map(|r| r.real)
        .filter(|x| x.is_finite())
        .fold(-3.0f64, f64::min)
        - 1.0;
    // With only A-stable methods the interesting part (where they are unstable) lies to
    // the right: widen the frame there.
    let (mut x0, mut x1, mut y0, mut y1): (f64, f64, f64, f64) =
        if regions.iter().all(|r| r.a_stable) {
            (-4.0, 12.0, -8.0, 8.0)
        } else {
            (left.max(-12.0), 3.0, -4.5, 4.5)
        };
    // A BDF locus reaches into the right half-plane (BDF2's to Re z = 4, BDF3's to
    // 6.7, BDF6's to 27.7): the frame takes it whole, since a line leaving the frame
    // would be drawn along its edge as if that were part of the curve.
    for r in regions {
        if let RegionShape::Locus(locus) = &r.shape {
            for &(x, y) in locus.iter().filter(|(x, y)| x.is_finite() && y.is_finite()) {
                x0 = x0.min(x - 0.5);
                x1 = x1.max(x + 0.5);
                y1 = y1.max(y.abs() + 0.5);
                y0 = y0.min(-y.abs() - 0.5);
            }
        }
    }
    (x0, x1, y0, y1)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>, title: &str, regions: &[Region<'_>],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(e)?;
    let (x0, x1, y0, y1) = bounds(regions);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_holds_every_bdf_locus_whole() {
        for k in 1..=6 {
            let locus: Vec<(f64, f64)> = (0..=2000)
                .map(|i| {
                    ode::analysis::stability::bdf_boundary(
                        k,
                        std::f64::consts::TAU * i as f64 / 2000.0,
                    )
                })
                .map(|z| (z.re, z.im))
                .collect();
            let region = Region {
                label: String::new(),
                shape: RegionShape::Locus(locus.clone()),
                real: None,
                imag: None,
                a_stable: false,
            };
            let (x0, x1, y0, y1) = bounds(std::slice::from_ref(&region));
            assert!(
                locus
                    .iter()
                    .all(|&(x, y)| x0 < x && x < x1 && y0 < y && y < y1),
                "BDF{k}: frame {x0}..{x1} × {y0}..{y1}"
            );
        }
        // BDF3 reaches Re z = 6.67 (the old frame stopped at 3).
        let reach = (0..=2000)
            .map(|i| {
                ode::analysis::stability::bdf_boundary(3, std::f64::consts::TAU * i as f64 / 2000.0)
                    .re
            })
            .fold(f64::MIN, f64::max);
        assert!((reach - 6.67).abs() < 0.01, "{reach}");
    }
}
