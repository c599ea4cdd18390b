//! Level curves of a function on a grid (marching squares), for stability boundaries.

/// The curve f(x, y) = `level` over a grid of `nx × ny` cells, by marching squares:
/// straight segments between points on the cells' edges, placed by linear
/// interpolation of f between the cell corners (so the curve is smooth at the grid's
/// resolution, not a staircase of cells). A saddle cell is split by f at its centre.
///
/// ```
/// use ode::analysis::contour::contour;
/// let segs = contour(|x, y| x * x + y * y, 1.0, (-2.0, 2.0, 100), (-2.0, 2.0, 100));
/// let length: f64 = segs.iter().map(|[a, b]| (b.0 - a.0).hypot(b.1 - a.1)).sum();
/// // Chords of cells 0.04 wide: 1.2e-3 shorter than the arc.
/// assert!((length - std::f64::consts::TAU).abs() < 2e-3);
/// ```
pub fn contour(
    f: impl Fn(f64, f64) -> f64, level: f64, (x0, x1, nx): (f64, f64, usize),
    (y0, y1, ny): (f64, f64, usize),
) -> Vec<[(f64, f64); 2]> {
    let (dx, dy) = ((x1 - x0) / nx as f64, (y1 - y0) / ny as f64);
    let at = |i: usize, j: usize| (x0 + i as f64 * dx, y0 + j as f64 * dy);
    // Values less the level, row by row; NaN counts as above it (|R| overflowing).
    let v: Vec<f64> = (0..=ny)
        .flat_map(|j| (0..=nx).map(move |i| (i, j)))
        .map(|(i, j)| {
            let (x, y) = at(i, j);
            let d = f(x, y) - level;
            if d.is_nan() {
                f64::INFINITY
            } else {
                d
            }
        })
        .collect();
    let val = |i: usize, j: usize| v[j * (nx + 1) + i];
    let mut segs = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            // Corners counter-clockwise from the lower left; edge k joins corner k to k + 1.
            let c = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let d = c.map(|(a, b)| val(a, b));
            let below = d.map(|x| x < 0.0);
            let cross = |k: usize| -> Option<(f64, f64)> {
                let (m, n) = (k, (k + 1) % 4);
                if below[m] == below[n] {
                    return None;
                }
                let (p, q) = (at(c[m].0, c[m].1), at(c[n].0, c[n].1));
                let t = if d[m].is_finite() && d[n].is_finite() {
                    (d[m] / (d[m] - d[n])).clamp(0.0, 1.0)
                } else if d[m].is_finite() {
                    0.0
                } else {
                    1.0
                };
                Some((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)))
            };
            let e: Vec<(usize, (f64, f64))> =
                (0..4).filter_map(|k| cross(k).map(|p| (k, p))).collect();
            match e.len() {
                2 => segs.push([e[0].1, e[1].1]),
                4 => {
                    let (cx, cy) = (x0 + (i as f64 + 0.5) * dx, y0 + (j as f64 + 0.5) * dy);
                    let centre_below = f(cx, cy) - level < 0.0;
                    // The centre on corner 0's side joins corners 0 and 2: the curve
                    // cuts off corners 1 and 3 (edges 0–1 and 2–3); else corners 0 and 2.
                    if centre_below == below[0] {
                        segs.push([e[0].1, e[1].1]);
                        segs.push([e[2].1, e[3].1]);
                    } else {
                        segs.push([e[3].1, e[0].1]);
                        segs.push([e[1].1, e[2].1]);
                    }
                }
                _ => {}
            }
        }
    }
    segs
}
