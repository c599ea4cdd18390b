//! An RGB pixel buffer with the few primitives a particle frame needs: antialiased
//! discs and lines, blended over what is there. Drawn by hand because plotters' shapes
//! cost more per particle than the whole simulation step of a large scene.

/// An image of `width × height` pixels, 3 bytes (R, G, B) each, rows top to bottom:
/// the layout GIF, PNG and `ffmpeg -pix_fmt rgb24` take and plotters' bitmap backend
/// draws text into. No alpha channel: every output is opaque.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The pixels, `3 · width · height` bytes.
    pub rgb: Vec<u8>,
}

/// A colour as drawn.
pub type Rgb = [u8; 3];

impl Image {
    /// An image filled with `bg`.
    pub fn new(width: u32, height: u32, bg: Rgb) -> Self {
        let mut rgb = Vec::with_capacity(3 * width as usize * height as usize);
        for _ in 0..width as usize * height as usize {
            rgb.extend_from_slice(&bg);
        }
        Self { width, height, rgb }
    }

    /// The colour at pixel (x, y).
    pub fn pixel(&self, x: u32, y: u32) -> Rgb {
        let k = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[k], self.rgb[k + 1], self.rgb[k + 2]]
    }

    /// Mixes `c` into pixel (x, y) with weight `a` in [0, 1]; outside the image, nothing.
    #[inline]
    pub fn blend(&mut self, x: i64, y: i64, c: Rgb, a: f32) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        let k = 3 * (y as usize * self.width as usize + x as usize);
        let p = &mut self.rgb[k..k + 3];
        if a >= 1.0 {
            p.copy_from_slice(&c);
        } else if a > 0.0 {
            for j in 0..3 {
                let v = f32::from(p[j]) + a * (f32::from(c[j]) - f32::from(p[j]));
                p[j] = (v + 0.5) as u8;
            }
        }
    }

    /// A filled disc of radius `r` pixels centred at (cx, cy) (pixel centres sit at
    /// half-integers), its rim antialiased over one pixel.
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        if !(cx.is_finite() && cy.is_finite() && r.is_finite()) {
            return;
        }
        let r = r.max(0.5);
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        if cx + r + 1.0 < 0.0 || cy + r + 1.0 < 0.0 || cx - r - 1.0 > w || cy - r - 1.0 > h {
            return;
        }
        let x0 = (cx - r - 0.5).floor().max(0.0) as i64;
        let x1 = (cx + r + 0.5).ceil().min(w - 1.0) as i64;
        let y0 = (cy - r - 0.5).floor().max(0.0) as i64;
        let y1 = (cy + r + 0.5).ceil().min(h - 1.0) as i64;
        for y in y0..=y1 {
            let dy = y as f64 + 0.5 - cy;
            for x in x0..=x1 {
                let dx = x as f64 + 0.5 - cx;
                // Coverage of the pixel by the disc, to first order in its distance
                // from the rim.
                let cov = r + 0.5 - (dx * dx + dy * dy).sqrt();
                if cov > 0.0 {
                    self.blend(x, y, c, cov.min(1.0) as f32);
                }
            }
        }
    }

    /// An antialiased line one pixel wide from (x0, y0) to (x1, y1) (Xiaolin Wu's),
    /// with opacity `alpha`; clipped to the image first, so that a segment reaching far
    /// outside costs only its visible part.
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], c: Rgb, alpha: f32) {
        let Some(([mut x0, mut y0], [mut x1, mut y1])) = self.clip(a, b) else {
            return;
        };
        let steep = (y1 - y0).abs() > (x1 - x0).abs();
        if steep {
            std::mem::swap(&mut x0, &mut y0);
            std::mem::swap(&mut x1, &mut y1);
        }
        if x0 > x1 {
            std::mem::swap(&mut x0, &mut x1);
            std::mem::swap(&mut y0, &mut y1);
        }
        let dx = x1 - x0;
        let grad = if dx < 1e-12 { 0.0 } else { (y1 - y0) / dx };
        let mut plot = |x: i64, y: i64, v: f64| {
            let v = (v as f32) * alpha;
            if steep {
                self.blend(y, x, c, v);
            } else {
                self.blend(x, y, c, v);
            }
        };
        // Pixel centres are at half-integers: shift so that Wu's integer grid is theirs.
        let (x0, y0, x1) = (x0 - 0.5, y0 - 0.5, x1 - 0.5);
        let xs = x0.round() as i64;
        let xe = x1.round() as i64;
        for x in xs..=xe {
            // The ends are weighted by how much of their pixel the segment spans.
            let cover = if xs == xe {
                (x1 - x0).clamp(0.0, 1.0)
            } else if x == xs {
                1.0 - (x0 + 0.5 - xs as f64)
            } else if x == xe {
                x1 + 0.5 - xe as f64
            } else {
                1.0
            };
            let y = y0 + grad * (x as f64 - x0);
            let yf = y.floor();
            let fr = y - yf;
            plot(x, yf as i64, (1.0 - fr) * cover);
            plot(x, yf as i64 + 1, fr * cover);
        }
    }

    /// The part of segment a–b inside the image (with a pixel's margin), by
    /// Liang–Barsky; None when none of it is, or an end is not finite.
    fn clip(&self, a: [f64; 2], b: [f64; 2]) -> Option<([f64; 2], [f64; 2])> {
        if !a.iter().chain(b.iter()).all(|v| v.is_finite()) {
            return None;
        }
        let (lo, hi) = (
            [-1.0, -1.0],
            [f64::from(self.width) + 1.0, f64::from(self.height) + 1.0],
        );
        let d = [b[0] - a[0], b[1] - a[1]];
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for k in 0..2 {
            for (p, q) in [(-d[k], a[k] - lo[k]), (d[k], hi[k] - a[k])] {
                if p == 0.0 {
                    if q < 0.0 {
                        return None;
                    }
                } else {
                    let r = q / p;
                    if p < 0.0 {
                        t0 = t0.max(r);
                    } else {
                        t1 = t1.min(r);
                    }
                }
            }
        }
        (t0 <= t1).then(|| {
            (
                [a[0] + t0 * d[0], a[1] + t0 * d[1]],
                [a[0] + t1 * d[0], a[1] + t1 * d[1]],
            )
        })
    }

    /// Fills the rectangle [x0, x1) × [y0, y1) (clipped) with `c`.
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        for y in y0.max(0)..y1.min(i64::from(self.height)) {
            for x in x0.max(0)..x1.min(i64::from(self.width)) {
                self.blend(x, y, c, 1.0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: Rgb = [255, 255, 255];
    const K: Rgb = [0, 0, 0];

    fn darkness(img: &Image) -> f64 {
        img.rgb.iter().map(|&v| f64::from(255 - v)).sum::<f64>() / (3.0 * 255.0)
    }

    #[test]
    fn a_disc_covers_its_area() {
        // Coverage summed over the pixels is π r² to within the rim's first-order error.
        for r in [2.0, 5.5, 12.0] {
            let mut img = Image::new(40, 40, W);
            img.disc(20.3, 19.7, r, K);
            let area = std::f64::consts::PI * r * r;
            let got = darkness(&img);
            assert!(
                (got - area).abs() < 0.03 * area + 1.0,
                "r = {r}: {got} against {area}"
            );
            assert_eq!(img.pixel(20, 19), K);
            assert_eq!(img.pixel(0, 0), W);
        }
    }

    #[test]
    fn a_line_has_its_length_in_ink() {
        // A 1-pixel line's ink is its length (Wu splits each column's unit between two
        // pixels), whatever its slope.
        for (a, b) in [
            ([5.0, 5.0], [35.0, 5.0]),
            ([5.0, 5.0], [30.0, 20.0]),
            ([8.0, 3.0], [12.0, 36.0]),
        ] {
            let mut img = Image::new(40, 40, W);
            img.line(a, b, K, 1.0);
            let len = (b[0] - a[0]).abs().max((b[1] - a[1]).abs());
            let got = darkness(&img);
            assert!((got - len).abs() < 1.5, "{a:?}–{b:?}: {got} against {len}");
        }
    }

    #[test]
    fn lines_far_outside_cost_nothing_and_draw_nothing() {
        let mut img = Image::new(20, 20, W);
        img.line([-1e300, 5.0], [-1e299, 7.0], K, 1.0);
        img.line([f64::NAN, 5.0], [3.0, 7.0], K, 1.0);
        img.disc(f64::INFINITY, 3.0, 2.0, K);
        assert_eq!(darkness(&img), 0.0);
        // Crossing the whole image from far away: only the visible part is drawn.
        img.line([-1e12, 10.5], [1e12, 10.5], K, 1.0);
        assert!((darkness(&img) - 20.0).abs() < 1.0, "{}", darkness(&img));
    }
}
