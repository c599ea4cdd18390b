//! Where things go on a frame: the square the camera's view maps onto, the colour
//! bar, and round tick values for the axes.

/// Where things go on the picture, in pixels.
#[derive(Debug, Clone, Copy)]
pub(super) struct Layout {
    /// Pixels per pixel of the 480² picture the sizes are given for.
    pub(super) scale: f64,
    /// The square that [−1, 1]² maps onto: left, top, side.
    pub(super) square: [f64; 3],
    /// The colour bar: left, top, width, height.
    pub(super) bar: Option<[f64; 4]>,
}

impl Layout {
    pub(super) fn new(w: u32, h: u32, ortho: bool, bar: bool) -> Self {
        let s = f64::from(w.min(h)) / 480.0;
        let (top, bottom) = (34.0 * s, if ortho { 40.0 } else { 10.0 } * s);
        let (left, right) = (
            if ortho { 58.0 } else { 10.0 } * s,
            if bar { 78.0 } else { 10.0 } * s,
        );
        let aw = f64::from(w) - left - right;
        let ah = f64::from(h) - top - bottom;
        let side = aw.min(ah).max(8.0);
        let square = [left + 0.5 * (aw - side), top + 0.5 * (ah - side), side];
        let bar = bar.then(|| {
            [
                square[0] + side + 14.0 * s,
                square[1] + 0.1 * side,
                12.0 * s,
                0.8 * side,
            ]
        });
        Self {
            scale: s,
            square,
            bar,
        }
    }

    /// Pixel coordinates of a point of the camera's square.
    pub(super) fn pixel(&self, p: [f64; 2]) -> [f64; 2] {
        let [x0, y0, side] = self.square;
        [
            x0 + 0.5 * (p[0] + 1.0) * side,
            y0 + 0.5 * (1.0 - p[1]) * side,
        ]
    }
}

/// Round tick values over [lo, hi], about `n` of them (1, 2 or 5 times a power of ten).
pub(super) fn ticks(lo: f64, hi: f64, n: usize) -> (Vec<f64>, usize) {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) || !(hi - lo).is_finite() {
        return (vec![lo], 0);
    }
    let raw = (hi - lo) / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|&s| s >= raw)
        .unwrap_or(10.0 * mag);
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let v = (first..=last).map(|k| k as f64 * step).collect();
    (v, decimals)
}

pub(super) fn label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    // "-0.0" reads as a different number from "0.0".
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}
