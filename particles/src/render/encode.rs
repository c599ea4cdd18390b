//! Frames to files: GIF with one fixed palette for the whole animation (no per-frame
//! quantisation, which is what made plotters' GIFs slow) and exact frame timing, and
//! PNG.

use super::image::Image;
use super::palette;
use std::io::Write;

/// The palette index that stands for "as in the frame before".
const SAME: u8 = 255;

/// GIF's colours, fixed for every animation: 41 greys (the paper, grid, text and their
/// antialiased edges), 64 steps of the speed colour map and a 5 × 6 × 5 cube for colour
/// attributes: 255, and the 256th is [`SAME`], transparent.
fn gif_palette() -> Vec<[u8; 3]> {
    let mut p = Vec::with_capacity(256);
    for k in 0..41u32 {
        let v = (k * 255 / 40) as u8;
        p.push([v, v, v]);
    }
    for k in 0..64 {
        p.push(palette::speed(f64::from(k) / 63.0));
    }
    for r in 0..5u32 {
        for g in 0..6u32 {
            for b in 0..5u32 {
                p.push([
                    (r * 255 / 4) as u8,
                    (g * 255 / 5) as u8,
                    (b * 255 / 4) as u8,
                ]);
            }
        }
    }
    debug_assert_eq!(p.len(), 255);
    p
}

/// Nearest palette entry for every colour at 5 bits a channel (32³ entries), by a
/// distance weighted towards green as the eye is.
fn lookup(pal: &[[u8; 3]]) -> Vec<u8> {
    let mut lut = vec![0u8; 1 << 15];
    for (key, out) in lut.iter_mut().enumerate() {
        // Each bin stands for its end points at 0 and 31, so that black and white stay exact.
        let c = [(key >> 10) & 31, (key >> 5) & 31, key & 31].map(|v| (v * 255 / 31) as i32);
        let mut best = (i32::MAX, 0u8);
        for (k, q) in pal.iter().enumerate() {
            let d = [0, 1, 2].map(|j| c[j] - i32::from(q[j]));
            let e = 2 * d[0] * d[0] + 4 * d[1] * d[1] + 3 * d[2] * d[2];
            if e < best.0 {
                best = (e, k as u8);
            }
        }
        *out = best.1;
    }
    lut
}

/// An animated GIF written frame by frame as frames arrive: memory independent of the
/// number of frames. After the first, each frame carries only the rectangle that
/// changed, with the pixels that did not marked transparent (the frame before shows
/// through): long runs of one index, which LZW packs into a few codes.
pub struct GifEncoder<W: Write> {
    enc: gif::Encoder<W>,
    lut: Vec<u8>,
    indices: Vec<u8>,
    previous: Vec<u8>,
    patch: Vec<u8>,
    size: (u32, u32),
    fps: f64,
    frames: u64,
}

/// The delay of frame `k` in GIF's hundredths of a second, so that frame k starts at
/// round(100 k / fps) cs: at 30 fps the delays run 3, 4, 3, 3, 4, 3, … and a second of
/// frames lasts a second, where a fixed delay of 3 cs would play 10% fast.
pub fn gif_delay(k: u64, fps: f64) -> u16 {
    let at = |k: u64| (100.0 * k as f64 / fps).round();
    (at(k + 1) - at(k)).clamp(1.0, f64::from(u16::MAX)) as u16
}

impl<W: Write> GifEncoder<W> {
    /// Starts a looping GIF of `width × height` frames shown at `fps` frames a second.
    pub fn new(w: W, width: u32, height: u32, fps: f64) -> Result<Self, String> {
        let (Ok(gw), Ok(gh)) = (u16::try_from(width), u16::try_from(height)) else {
            return Err(format!(
                "a GIF is at most 65535 pixels a side, not {width}×{height}"
            ));
        };
        if !(fps.is_finite() && fps > 0.0) {
            return Err(format!("frames a second must be > 0, not {fps}"));
        }
        let pal = gif_palette();
        let mut flat: Vec<u8> = pal.iter().flatten().copied().collect();
        flat.extend_from_slice(&[255, 255, 255]);
        let mut enc = gif::Encoder::new(w, gw, gh, &flat).map_err(|e| e.to_string())?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| e.to_string())?;
        Ok(Self {
            enc,
            lut: lookup(&pal),
            indices: vec![0; width as usize * height as usize],
            previous: Vec::new(),
            patch: Vec::new(),
            size: (width, height),
            fps,
            frames: 0,
        })
    }

    /// Appends one frame (of the size given at the start).
    pub fn push(&mut self, img: &Image) -> Result<(), String> {
        if (img.width, img.height) != self.size {
            return Err(format!(
                "frame of {}×{} in a GIF of {}×{}",
                img.width, img.height, self.size.0, self.size.1
            ));
        }
        for (i, p) in self.indices.iter_mut().zip(img.rgb.chunks_exact(3)) {
            let key = (usize::from(p[0] >> 3) << 10)
                | (usize::from(p[1] >> 3) << 5)
                | usize::from(p[2] >> 3);
            *i = self.lut[key];
        }
        let (w, h) = (self.size.0 as usize, self.size.1 as usize);
        let delay = gif_delay(self.frames, self.fps);
        let mut frame = gif::Frame {
            width: w as u16,
            height: h as u16,
            delay,
            dispose: gif::DisposalMethod::Keep,
            ..gif::Frame::default()
        };
        if self.previous.is_empty() {
            frame.buffer = std::borrow::Cow::Borrowed(&self.indices);
            self.enc.write_frame(&frame).map_err(|e| e.to_string())?;
            self.previous = self.indices.clone();
        } else {
            // The rows and columns that changed.
            let (mut x0, mut x1, mut y0, mut y1) = (w, 0, h, 0);
            for y in 0..h {
                let (a, b) = (
                    &self.indices[y * w..(y + 1) * w],
                    &self.previous[y * w..(y + 1) * w],
                );
                if let Some(first) = a.iter().zip(b).position(|(p, q)| p != q) {
                    let last = w
                        - 1
                        - a.iter()
                            .rev()
                            .zip(b.iter().rev())
                            .position(|(p, q)| p != q)
                            .unwrap_or(0);
                    x0 = x0.min(first);
                    x1 = x1.max(last + 1);
                    y0 = y0.min(y);
                    y1 = y + 1;
                }
            }
            if x0 >= x1 {
                // Nothing changed: one transparent pixel holds the frame's time.
                (x0, x1, y0, y1) = (0, 1, 0, 1);
            }
            self.patch.clear();
            for y in y0..y1 {
                let row = y * w;
                for x in x0..x1 {
                    let (p, q) = (self.indices[row + x], self.previous[row + x]);
                    self.patch.push(if p == q { SAME } else { p });
                }
            }
            frame.left = x0 as u16;
            frame.top = y0 as u16;
            frame.width = (x1 - x0) as u16;
            frame.height = (y1 - y0) as u16;
            frame.transparent = Some(SAME);
            frame.buffer = std::borrow::Cow::Borrowed(&self.patch);
            self.enc.write_frame(&frame).map_err(|e| e.to_string())?;
            std::mem::swap(&mut self.previous, &mut self.indices);
        }
        self.frames += 1;
        Ok(())
    }

    /// Writes the trailer and hands back the writer.
    pub fn finish(self) -> Result<W, String> {
        self.enc.into_inner().map_err(|e| e.to_string())
    }
}

/// `img` as a PNG (8-bit RGB).
pub fn write_png(w: impl Write, img: &Image) -> Result<(), String> {
    let mut enc = png::Encoder::new(w, img.width, img.height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Fast);
    let mut w = enc.write_header().map_err(|e| e.to_string())?;
    w.write_image_data(&img.rgb).map_err(|e| e.to_string())?;
    w.finish().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_add_up_to_the_frame_times() {
        for fps in [20.0, 24.0, 25.0, 30.0, 60.0, 7.0] {
            let total: u64 = (0..600).map(|k| u64::from(gif_delay(k, fps))).sum();
            let want = (100.0 * 600.0 / fps).round() as u64;
            assert_eq!(total, want, "{fps} fps");
        }
        assert_eq!(
            (0..6).map(|k| gif_delay(k, 30.0)).collect::<Vec<_>>(),
            [3, 4, 3, 3, 4, 3]
        );
    }

    #[test]
    fn the_palette_keeps_the_paper_and_ink_exact() {
        let pal = gif_palette();
        let lut = lookup(&pal);
        let key = |c: [u8; 3]| {
            (usize::from(c[0] >> 3) << 10) | (usize::from(c[1] >> 3) << 5) | usize::from(c[2] >> 3)
        };
        for c in [[255, 255, 255], [0, 0, 0]] {
            assert_eq!(pal[usize::from(lut[key(c)])], c);
        }
        // Every colour lands within a cube step of itself.
        for c in [[200, 30, 40], [12, 200, 100], [68, 1, 84], [250, 230, 40]] {
            let q = pal[usize::from(lut[key(c)])];
            let d: i32 = (0..3)
                .map(|j| (i32::from(c[j]) - i32::from(q[j])).abs())
                .max()
                .unwrap();
            assert!(d <= 32, "{c:?} → {q:?}");
        }
    }

    #[test]
    fn frames_carry_only_what_changed_and_decode_to_the_whole_picture() {
        let pal = gif_palette();
        let lut = lookup(&pal);
        let mut imgs = vec![Image::new(64, 48, [255, 255, 255])];
        let mut b = imgs[0].clone();
        b.disc(20.0, 20.0, 6.0, [200, 30, 40]);
        imgs.push(b.clone());
        imgs.push(b.clone()); // unchanged
        b.line([0.0, 47.0], [63.0, 0.0], [30, 30, 30], 1.0);
        imgs.push(b);
        let mut enc = GifEncoder::new(Vec::new(), 64, 48, 25.0).unwrap();
        for i in &imgs {
            enc.push(i).unwrap();
        }
        let bytes = enc.finish().unwrap();
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::Indexed);
        let mut dec = opts.read_info(&bytes[..]).unwrap();
        let mut canvas = vec![0u8; 64 * 48];
        let mut sizes = Vec::new();
        for want in &imgs {
            let f = dec.read_next_frame().unwrap().expect("a frame");
            sizes.push(usize::from(f.width) * usize::from(f.height));
            for y in 0..usize::from(f.height) {
                for x in 0..usize::from(f.width) {
                    let v = f.buffer[y * usize::from(f.width) + x];
                    if Some(v) != f.transparent {
                        canvas[(y + usize::from(f.top)) * 64 + x + usize::from(f.left)] = v;
                    }
                }
            }
            for (k, p) in want.rgb.chunks_exact(3).enumerate() {
                let key = (usize::from(p[0] >> 3) << 10)
                    | (usize::from(p[1] >> 3) << 5)
                    | usize::from(p[2] >> 3);
                assert_eq!(canvas[k], lut[key], "pixel {k}");
            }
        }
        assert!(dec.read_next_frame().unwrap().is_none());
        // The whole first frame, the disc's box, one pixel, then the line's span.
        assert_eq!(sizes[0], 64 * 48);
        assert!(sizes[1] <= 14 * 14, "{sizes:?}");
        assert_eq!(sizes[2], 1);
    }
}
