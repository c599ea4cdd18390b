//! Drawing particle frames (feature `render`): a rasteriser that draws straight into a
//! pixel buffer ([`Image`]) through a [`Camera`] fixed over the animation, encoded to
//! GIF with one fixed palette as frames arrive ([`GifEncoder`]), to PNG, or handed to a
//! video encoder. Particles are discs sized by their size attribute and coloured by
//! their colour attribute or, without one, by speed on a colour bar; springs are lines
//! under them, far particles are drawn first.

mod encode;
mod image;
mod layout;
pub mod palette;

pub use encode::{gif_delay, write_png, GifEncoder};
pub use image::{Image, Rgb};

use crate::view::{Camera, RenderSettings, View};
use layout::{label, ticks, Layout};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use std::collections::HashMap;
use std::collections::VecDeque;

/// One particle as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dot {
    /// The particle's id (its trail follows it across frames).
    pub id: u64,
    /// Position.
    pub pos: [f64; 3],
    /// Velocity (for colouring by speed and for the heading).
    pub vel: [f64; 3],
    /// Colour attribute, if the scene has one.
    pub colour: Option<[f64; 3]>,
    /// Size attribute (1 without one).
    pub size: f64,
}

/// The particles of `sys` as drawn: position, velocity, id, colour and size attributes.
pub fn dots(sys: &crate::ParticleSystem) -> impl Iterator<Item = Dot> + '_ {
    sys.state().chunks(6).enumerate().map(|(i, c)| Dot {
        id: sys.id(i),
        pos: [c[0], c[1], c[2]],
        vel: [c[3], c[4], c[5]],
        colour: sys.colour(i),
        size: sys.size(i).unwrap_or(1.0),
    })
}

impl Dot {
    /// |v|, which colours a particle without a colour attribute.
    pub fn speed(&self) -> f64 {
        let v = self.vel;
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    }
}

/// What a fixed camera and speed scale are fitted to: the bounding box of the drawable
/// positions and the largest finite speed, gathered frame by frame as a run goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent {
    lo: [f64; 3],
    hi: [f64; 3],
    vmax: f64,
    by_speed: bool,
}

impl Default for Extent {
    fn default() -> Self {
        Self {
            lo: [f64::INFINITY; 3],
            hi: [f64::NEG_INFINITY; 3],
            vmax: 0.0,
            by_speed: false,
        }
    }
}

impl Extent {
    /// Takes `d` in.
    pub fn add(&mut self, d: &Dot) {
        if d.pos.iter().all(|v| v.abs() <= crate::view::DRAWABLE) {
            for k in 0..3 {
                self.lo[k] = self.lo[k].min(d.pos[k]);
                self.hi[k] = self.hi[k].max(d.pos[k]);
            }
        }
        let v = d.speed();
        if v.is_finite() {
            self.vmax = self.vmax.max(v);
        }
        self.by_speed |= d.colour.is_none();
    }

    /// Takes every dot of every frame in.
    pub fn of<'a>(frames: impl IntoIterator<Item = &'a [Dot]>) -> Self {
        let mut e = Self::default();
        frames.into_iter().flatten().for_each(|d| e.add(d));
        e
    }

    /// The renderer for everything taken in.
    pub fn renderer(&self, settings: &RenderSettings) -> Result<Renderer, String> {
        Renderer::new(settings, self)
    }
}

/// A particle's last positions on the picture.
struct Trail {
    pts: VecDeque<[f64; 2]>,
    frame: u64,
}

/// One particle ready to draw.
#[derive(Debug, Clone, Copy)]
struct Item {
    depth: f64,
    at: [f64; 2],
    r: f64,
    colour: Rgb,
    index: usize,
}

/// Draws frames with a camera and speed scale fixed over an animation; reuses its
/// buffers, so a frame allocates nothing once the particle count has been reached.
pub struct Renderer {
    camera: Camera,
    settings: RenderSettings,
    vmax: f64,
    layout: Layout,
    speeds: Vec<Rgb>,
    background: Image,
    frame: Image,
    items: Vec<Item>,
    screen: Vec<Option<[f64; 2]>>,
    trails: HashMap<u64, Trail>,
    count: u64,
}

fn text_err(e: impl std::fmt::Display) -> String {
    format!("drawing text: {e}")
}

impl Renderer {
    /// A renderer for `settings`, its camera and speed scale fitted to `extent`.
    pub fn new(settings: &RenderSettings, extent: &Extent) -> Result<Self, String> {
        let corners: Vec<[f64; 3]> = if extent.lo[0] <= extent.hi[0] {
            vec![extent.lo, extent.hi]
        } else {
            Vec::new()
        };
        let camera = Camera::fit(&settings.view, &corners);
        let (w, h) = settings.size;
        if w < 16 || h < 16 || w > 8192 || h > 8192 {
            return Err(format!(
                "a frame of {w}×{h} pixels: each side must be 16 … 8192"
            ));
        }
        let layout = Layout::new(w, h, camera.ortho_window().is_some(), extent.by_speed);
        let mut r = Self {
            camera,
            settings: settings.clone(),
            vmax: extent.vmax.max(1e-12),
            layout,
            speeds: (0..256)
                .map(|k| palette::speed(f64::from(k) / 255.0))
                .collect(),
            background: Image::new(w, h, palette::PAPER),
            frame: Image::new(w, h, palette::PAPER),
            items: Vec::new(),
            screen: Vec::new(),
            trails: HashMap::new(),
            count: 0,
        };
        r.draw_background()?;
        Ok(r)
    }

    /// The picture size in pixels.
    pub fn size(&self) -> (u32, u32) {
        self.settings.size
    }

    fn text(
        img: &mut Image, s: &str, at: [f64; 2], px: f64, pos: (HPos, VPos),
    ) -> Result<(), String> {
        let (w, h) = (img.width, img.height);
        let root = BitMapBackend::with_buffer(&mut img.rgb, (w, h)).into_drawing_area();
        let [r, g, b] = palette::INK;
        let style = ("sans-serif", px)
            .into_font()
            .color(&RGBColor(r, g, b))
            .pos(plotters::style::text_anchor::Pos::new(pos.0, pos.1));
        root.draw_text(s, &style, (at[0].round() as i32, at[1].round() as i32))
            .map_err(text_err)?;
        root.present().map_err(text_err)
    }

    /// The picture under every frame: grid and axes, or the ground grid, and the
    /// colour bar.
    fn draw_background(&mut self) -> Result<(), String> {
        let l = self.layout;
        let s = l.scale;
        let mut img = Image::new(self.settings.size.0, self.settings.size.1, palette::PAPER);
        let [x0, y0, side] = l.square;
        match self.camera.ortho_window() {
            Some((xw, yw)) => {
                // Each screen axis is a world axis, perhaps reversed (top view: up is −z).
                let (names, signs) = match self.settings.view {
                    View::Top => (["x", "z"], [1.0, -1.0]),
                    View::Side => (["z", "y"], [1.0, 1.0]),
                    _ => (["x", "y"], [1.0, 1.0]),
                };
                let font = 13.0 * s;
                for (k, (lo, hi)) in [xw, yw].into_iter().enumerate() {
                    let (w0, w1) = if signs[k] > 0.0 { (lo, hi) } else { (-hi, -lo) };
                    let (vals, dec) = ticks(w0, w1, 6);
                    for v in vals {
                        let f = (signs[k] * v - lo) / (hi - lo);
                        let (a, b, at, anchor) = if k == 0 {
                            let x = x0 + f * side;
                            (
                                [x, y0],
                                [x, y0 + side],
                                [x, y0 + side + 5.0 * s],
                                (HPos::Center, VPos::Top),
                            )
                        } else {
                            let y = y0 + (1.0 - f) * side;
                            (
                                [x0, y],
                                [x0 + side, y],
                                [x0 - 6.0 * s, y],
                                (HPos::Right, VPos::Center),
                            )
                        };
                        img.line(a, b, palette::GRID, 1.0);
                        Self::text(&mut img, &label(v, dec), at, font, anchor)?;
                    }
                }
                Self::text(
                    &mut img,
                    names[0],
                    [x0 + side, y0 + side + 21.0 * s],
                    font,
                    (HPos::Right, VPos::Top),
                )?;
                Self::text(
                    &mut img,
                    names[1],
                    [x0 - 44.0 * s, y0],
                    font,
                    (HPos::Left, VPos::Top),
                )?;
                let c = [
                    [x0, y0],
                    [x0 + side, y0],
                    [x0 + side, y0 + side],
                    [x0, y0 + side],
                ];
                for k in 0..4 {
                    img.line(c[k], c[(k + 1) % 4], palette::INK, 1.0);
                }
            }
            None => self.ground_grid(&mut img),
        }
        if let Some([bx, by, bw, bh]) = l.bar {
            for y in by.round() as i64..(by + bh).round() as i64 {
                let f = 1.0 - (y as f64 + 0.5 - by) / bh;
                let c = palette::speed(f);
                img.fill_rect(bx.round() as i64, y, (bx + bw).round() as i64, y + 1, c);
            }
            let font = 12.0 * s;
            let (vals, dec) = ticks(0.0, self.vmax, 4);
            for v in vals {
                let y = by + (1.0 - v / self.vmax) * bh;
                img.line([bx + bw, y], [bx + bw + 4.0 * s, y], palette::INK, 1.0);
                Self::text(
                    &mut img,
                    &label(v, dec),
                    [bx + bw + 6.0 * s, y],
                    font,
                    (HPos::Left, VPos::Center),
                )?;
            }
            Self::text(
                &mut img,
                "speed",
                [bx + 0.5 * bw, by - 6.0 * s],
                font,
                (HPos::Center, VPos::Bottom),
            )?;
        }
        self.background = img;
        Ok(())
    }

    /// A grid on the lowest plane the particles reach, for depth cues in perspective.
    fn ground_grid(&self, img: &mut Image) {
        let (lo, hi) = self.camera.bounds;
        let pad = 0.1 * (hi[0] - lo[0]).max(hi[2] - lo[2]).max(1e-9);
        let (x0, x1, z0, z1, y) = (lo[0] - pad, hi[0] + pad, lo[2] - pad, hi[2] + pad, lo[1]);
        let n = 10;
        for i in 0..=n {
            let f = i as f64 / n as f64;
            let x = x0 + f * (x1 - x0);
            let z = z0 + f * (z1 - z0);
            for (a, b) in [([x, y, z0], [x, y, z1]), ([x0, y, z], [x1, y, z])] {
                // Sampled, so that a line crossing behind the camera is cut, not wrapped.
                let mut prev: Option<[f64; 2]> = None;
                for k in 0..=20 {
                    let f = f64::from(k) / 20.0;
                    let p = [0, 1, 2].map(|j| a[j] + f * (b[j] - a[j]));
                    let q = self.camera.project(p).map(|(q, _)| self.layout.pixel(q));
                    if let (Some(u), Some(v)) = (prev, q) {
                        img.line(u, v, palette::GRID, 1.0);
                    }
                    prev = q;
                }
            }
        }
    }

    fn colour(&self, d: &Dot) -> Rgb {
        match d.colour {
            Some(c) => c.map(|v| (255.0 * v.clamp(0.0, 1.0)).round() as u8),
            None => {
                let s = (d.speed() / self.vmax).clamp(0.0, 1.0);
                // NaN speeds (a diverged particle) take the low end.
                self.speeds[if s.is_nan() {
                    0
                } else {
                    (255.0 * s).round() as usize
                }]
            }
        }
    }

    /// Draws one frame at time `t` and returns it.
    pub fn draw(&mut self, dots: &[Dot], t: f64) -> Result<&Image, String> {
        let s = self.layout.scale;
        self.frame.rgb.copy_from_slice(&self.background.rgb);
        self.items.clear();
        self.screen.clear();
        for (index, d) in dots.iter().enumerate() {
            let p = self
                .camera
                .project(d.pos)
                .filter(|(q, z)| q[0].is_finite() && q[1].is_finite() && z.is_finite());
            self.screen.push(p.map(|(q, _)| self.layout.pixel(q)));
            if let Some((q, z)) = p {
                let r = (self.settings.point_size * d.size * z * s).clamp(0.5, 60.0 * s);
                self.items.push(Item {
                    depth: self.camera.depth(d.pos),
                    at: self.layout.pixel(q),
                    r: if r.is_nan() { 0.5 } else { r },
                    colour: self.colour(d),
                    index,
                });
            }
        }
        // Far first, so that near ones are drawn over them; ties in the given order.
        self.items
            .sort_unstable_by(|a, b| b.depth.total_cmp(&a.depth).then(a.index.cmp(&b.index)));
        self.count += 1;
        if self.settings.trail > 0 {
            self.trails(dots);
        }
        for &(a, b) in &self.settings.links {
            if let (Some(Some(p)), Some(Some(q))) = (self.screen.get(a), self.screen.get(b)) {
                self.frame.line(*p, *q, palette::LINK, 1.0);
            }
        }
        for it in &self.items {
            self.frame.disc(it.at[0], it.at[1], it.r, it.colour);
        }
        if self.settings.heading {
            for it in &self.items {
                if let Some(dir) = self.heading(&dots[it.index], it.at) {
                    let len = 2.5 * it.r + 3.0 * s;
                    let tip = [it.at[0] + len * dir[0], it.at[1] + len * dir[1]];
                    self.frame.line(it.at, tip, it.colour, 1.0);
                }
            }
        }
        let caption = format!(
            "t = {t:.2} s    {} particle{}",
            dots.len(),
            if dots.len() == 1 { "" } else { "s" }
        );
        Self::text(
            &mut self.frame,
            &caption,
            [10.0 * s, 8.0 * s],
            17.0 * s,
            (HPos::Left, VPos::Top),
        )?;
        Ok(&self.frame)
    }

    /// The direction on the picture of a particle's velocity, if it has one there.
    fn heading(&self, d: &Dot, at: [f64; 2]) -> Option<[f64; 2]> {
        let v = d.speed();
        if !(v > 0.0 && v.is_finite()) {
            return None;
        }
        let scale = 1e-3
            * (self.camera.bounds.1[0] - self.camera.bounds.0[0])
                .abs()
                .max(1e-9)
            / v;
        let ahead = [0, 1, 2].map(|k| d.pos[k] + scale * d.vel[k]);
        let (q, _) = self.camera.project(ahead)?;
        let q = self.layout.pixel(q);
        let (dx, dy) = (q[0] - at[0], q[1] - at[1]);
        let n = (dx * dx + dy * dy).sqrt();
        (n > 1e-9 && n.is_finite()).then(|| [dx / n, dy / n])
    }

    /// Each particle's last `trail` positions as a line fading into the past.
    fn trails(&mut self, dots: &[Dot]) {
        let keep = self.settings.trail;
        for (i, d) in dots.iter().enumerate() {
            let Some(at) = self.screen[i] else { continue };
            let c = self.colour(d);
            let tr = self.trails.entry(d.id).or_insert_with(|| Trail {
                pts: VecDeque::with_capacity(keep + 1),
                frame: 0,
            });
            tr.pts.push_back(at);
            if tr.pts.len() > keep + 1 {
                tr.pts.pop_front();
            }
            tr.frame = self.count;
            let n = tr.pts.len();
            for k in 1..n {
                let a = 0.7 * k as f32 / n as f32;
                self.frame.line(tr.pts[k - 1], tr.pts[k], c, a);
            }
        }
        let now = self.count;
        self.trails.retain(|_, t| t.frame == now);
    }
}

#[cfg(test)]
mod tests;
