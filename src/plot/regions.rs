//! Stability regions in the complex plane z = hλ, filled, with their boundary drawn
//! over the fill: a Runge–Kutta method's |R(z)| = 1 by marching squares, a BDF
//! method's boundary locus (stable where the locus does not wind around z); the axis
//! intervals marked.

use super::{colour, e, equal_aspect, frame, plot_dims, render, Key, Mark, Px, MARGIN};
use ode::analysis::contour::contour;
use ode::analysis::stability::stability_function_ab;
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
    /// `adams` at order k: stable where every root of its characteristic polynomial
    /// lies inside the unit circle (the Schur–Cohn level function below 1).
    Adams(usize),
}

/// How a region's boundary is found: a level function contoured at 1 (below 1 inside),
/// or a locus drawn as given.
enum Boundary<'a> {
    Level(Box<dyn Fn(f64, f64) -> f64 + 'a>),
    Locus(&'a [(f64, f64)]),
}

impl RegionShape<'_> {
    fn boundary(&self) -> Boundary<'_> {
        use ode::analysis::Complex64;
        match self {
            RegionShape::RungeKutta { a, b } => Boundary::Level(Box::new(move |x, y| {
                stability_function_ab(a, b, Complex64::new(x, y)).norm()
            })),
            RegionShape::Adams(k) => Boundary::Level(Box::new(move |x, y| {
                ode::analysis::stability::adams_schur(*k, Complex64::new(x, y))
            })),
            RegionShape::Locus(locus) => Boundary::Locus(locus),
        }
    }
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

/// Grid of the fill (cells of a few pixels; the boundary is drawn over its edge).
const FILL: (usize, usize) = (250, 200);

/// A light, opaque tint of `c` (18% of it on white): opaque, so that the cells of a
/// fill leave no seams, and light, so that the boundaries stay the darkest lines.
pub(super) fn tint(c: RGBColor) -> RGBColor {
    let m = |v: u8| (255.0 - 0.18 * (255.0 - f64::from(v))).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}

/// How many times the closed polygon `poly` winds around (x, y) (Sunday's crossing
/// rule: integer arithmetic on signs, no angles).
fn winding(poly: &[(f64, f64)], (x, y): (f64, f64)) -> i32 {
    let mut w = 0;
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        let side = (b.0 - a.0) * (y - a.1) - (x - a.0) * (b.1 - a.1);
        if a.1 <= y {
            if b.1 > y && side > 0.0 {
                w += 1;
            }
        } else if b.1 <= y && side < 0.0 {
            w -= 1;
        }
    }
    w
}

/// The stable cells of the fill grid, merged along rows into rectangles.
fn stable_runs(
    stable: impl Fn(f64, f64) -> bool, (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> Vec<[(f64, f64); 2]> {
    let (dx, dy) = ((x1 - x0) / FILL.0 as f64, (y1 - y0) / FILL.1 as f64);
    let mut runs = Vec::new();
    for j in 0..FILL.1 {
        let y = y0 + (j as f64 + 0.5) * dy;
        let mut start = None;
        for i in 0..=FILL.0 {
            let inside = i < FILL.0 && stable(x0 + (i as f64 + 0.5) * dx, y);
            match (inside, start) {
                (true, None) => start = Some(i),
                (false, Some(s)) => {
                    runs.push([
                        (x0 + s as f64 * dx, y - 0.5 * dy),
                        (x0 + i as f64 * dx, y + 0.5 * dy),
                    ]);
                    start = None;
                }
                _ => {}
            }
        }
    }
    runs
}

/// Draws `regions` into `path` (PNG or SVG).
pub fn regions(path: &Path, title: &str, regions: &[Region<'_>]) -> Result<(), String> {
    let keys: Vec<Key> = regions
        .iter()
        .enumerate()
        .map(|(k, r)| Key {
            label: r.label.clone(),
            colour: colour(k),
            mark: Mark::Fill,
        })
        .collect();
    let size = (900 + super::legend_width(&keys), 820);
    render!(path, size, |root, px| draw(root, px, title, &keys, regions))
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
    root: DrawingArea<DB, plotters::coord::Shift>, px: Px, title: &str, keys: &[Key],
    regions: &[Region<'_>],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let area = frame(&root, title, keys, px)?;
    let (x0, x1, y0, y1) = bounds(regions);
    // Equal aspect: a circle of the complex plane stays a circle.
    let (xa, ya) = (52, 60);
    let ((x0, x1), (y0, y1)) = equal_aspect(
        (x0, x1),
        (y0, y1),
        plot_dims(area.dim_in_pixel(), px, (xa, ya)),
    );
    let mut chart = ChartBuilder::on(&area)
        .margin(px.n(MARGIN))
        .x_label_area_size(px.n(xa))
        .y_label_area_size(px.n(ya))
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    super::charts::mesh(&mut chart, px, ("Re z = Re hλ", "Im z"), [false, false])?;
    // The fills first, every method's, so that no boundary hides under another fill;
    // the largest first, so that nested regions show as rings.
    let mut fills = Vec::new();
    for (k, r) in regions.iter().enumerate() {
        let colour = colour(k);
        let runs = match r.shape.boundary() {
            Boundary::Level(level) => stable_runs(|x, y| level(x, y) <= 1.0, (x0, x1, y0, y1)),
            Boundary::Locus(locus) => {
                let poly: Vec<(f64, f64)> = locus
                    .iter()
                    .copied()
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .collect();
                stable_runs(|x, y| winding(&poly, (x, y)) == 0, (x0, x1, y0, y1))
            }
        };
        let area: f64 = runs.iter().map(|[a, b]| (b.0 - a.0) * (b.1 - a.1)).sum();
        fills.push((area, colour, runs));
    }
    fills.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, colour, runs) in fills {
        chart
            .draw_series(
                runs.into_iter()
                    .map(|r| Rectangle::new(r, tint(colour).filled())),
            )
            .map_err(e)?;
    }
    for (k, r) in regions.iter().enumerate() {
        let colour = colour(k);
        let stroke = colour.stroke_width(px.n(2));
        match r.shape.boundary() {
            Boundary::Level(level) => {
                let segs = contour(level, 1.0, (x0, x1, CELLS.0), (y0, y1, CELLS.1));
                chart
                    .draw_series(
                        segs.into_iter()
                            .map(|s| PathElement::new(s.to_vec(), stroke)),
                    )
                    .map_err(e)?;
                if let Some(re) = r.real.filter(|x| x.is_finite()) {
                    chart
                        .draw_series([Cross::new((re, 0.0), px.n(6), stroke)])
                        .map_err(e)?;
                }
                if let Some(im) = r.imag {
                    chart
                        .draw_series([
                            TriangleMarker::new((0.0, im), px.n(6), colour.filled()),
                            TriangleMarker::new((0.0, -im), px.n(6), colour.filled()),
                        ])
                        .map_err(e)?;
                }
            }
            Boundary::Locus(locus) => {
                chart
                    .draw_series(LineSeries::new(locus.to_vec(), stroke))
                    .map_err(e)?;
            }
        }
    }
    for axis in [[(x0, 0.0), (x1, 0.0)], [(0.0, y0), (0.0, y1)]] {
        chart
            .draw_series(LineSeries::new(axis, BLACK.mix(0.4).stroke_width(px.n(1))))
            .map_err(e)?;
    }
    root.present().map_err(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fill_covers_the_stable_cells_and_winding_sees_inside() {
        let square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        assert_eq!(winding(&square, (0.5, 0.5)), 1);
        assert_eq!(winding(&square, (1.5, 0.5)), 0);
        // The unit disc on [−2, 2]²: the runs' area is π to the fill grid's resolution.
        let runs = stable_runs(|x, y| x * x + y * y <= 1.0, (-2.0, 2.0, -2.0, 2.0));
        let area: f64 = runs.iter().map(|[a, b]| (b.0 - a.0) * (b.1 - a.1)).sum();
        assert!((area - std::f64::consts::PI).abs() < 0.03, "{area}");
        assert!(runs.iter().all(|[a, b]| a.0 < b.0 && a.1 < b.1));
    }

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
