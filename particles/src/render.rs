//! Drawing particle frames with plotters (feature `render`): PNG frames and animated
//! GIFs through a [`Camera`], particles coloured by their colour attribute or, without
//! one, by speed, and sized by their size attribute.

use crate::view::{Camera, RenderSettings};
use plotters::prelude::*;
use std::path::Path;

/// The colour of springs and cloth edges.
const LINK: RGBColor = RGBColor(110, 110, 110);

/// One particle as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dot {
    /// Position.
    pub pos: [f64; 3],
    /// Velocity (for colouring by speed).
    pub vel: [f64; 3],
    /// Colour attribute, if the scene has one.
    pub colour: Option<[f64; 3]>,
    /// Size attribute (1 without one).
    pub size: f64,
}

/// A camera and a speed scale fixed over a whole animation.
pub struct Painter {
    camera: Camera,
    settings: RenderSettings,
    vmax: f64,
}

fn e(x: impl std::fmt::Display) -> String {
    x.to_string()
}

/// What a fixed camera and speed scale are fitted to: the bounding box of the drawable
/// positions and the largest finite speed, gathered frame by frame as a run goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent {
    lo: [f64; 3],
    hi: [f64; 3],
    vmax: f64,
}

impl Default for Extent {
    fn default() -> Self {
        Self {
            lo: [f64::INFINITY; 3],
            hi: [f64::NEG_INFINITY; 3],
            vmax: 0.0,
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
    }

    /// The painter for everything taken in.
    pub fn painter(&self, settings: &RenderSettings) -> Painter {
        let corners: Vec<[f64; 3]> = if self.lo[0] <= self.hi[0] {
            vec![self.lo, self.hi]
        } else {
            Vec::new()
        };
        Painter {
            camera: Camera::fit(&settings.view, &corners),
            settings: settings.clone(),
            vmax: self.vmax.max(1e-12),
        }
    }
}

impl Dot {
    /// |v|, which colours a particle without a colour attribute.
    pub fn speed(&self) -> f64 {
        let v = self.vel;
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    }
}

impl Painter {
    /// Fits the camera (and the speed colour scale) to every frame given.
    pub fn fit(settings: &RenderSettings, frames: &[Vec<Dot>]) -> Self {
        let mut extent = Extent::default();
        frames.iter().flatten().for_each(|d| extent.add(d));
        extent.painter(settings)
    }

    fn colour(&self, d: &Dot) -> RGBColor {
        match d.colour {
            Some(c) => {
                let q = |v: f64| (255.0 * v.clamp(0.0, 1.0)) as u8;
                RGBColor(q(c[0]), q(c[1]), q(c[2]))
            }
            None => {
                let s = (d.speed() / self.vmax).clamp(0.0, 1.0);
                RGBColor(
                    (40.0 + 215.0 * s) as u8,
                    (90.0 * (1.0 - s)) as u8 + 40,
                    (255.0 * (1.0 - s)) as u8,
                )
            }
        }
    }

    /// Draws one frame.
    pub fn draw<DB: DrawingBackend>(
        &self, root: &DrawingArea<DB, plotters::coord::Shift>, dots: &[Dot], t: f64,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(e)?;
        let caption = format!(
            "t = {t:.2} s, {} particles{}",
            dots.len(),
            if dots.first().is_some_and(|d| d.colour.is_none()) {
                " (colour: speed)"
            } else {
                ""
            }
        );
        // Far points first, so that near ones are drawn over them.
        let mut order: Vec<(f64, usize)> = dots
            .iter()
            .enumerate()
            .map(|(i, d)| (self.camera.depth(d.pos), i))
            .collect();
        order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let mut items: Vec<((f64, f64), i32, RGBColor)> = Vec::with_capacity(dots.len());
        for (_, i) in order {
            let d = &dots[i];
            if let Some((p, s)) = self.camera.project(d.pos) {
                let r = (self.settings.point_size * d.size * s)
                    .round()
                    .clamp(1.0, 60.0) as i32;
                items.push(((p[0], p[1]), r, self.colour(d)));
            }
        }
        let mut builder = ChartBuilder::on(root);
        builder.caption(caption, ("sans-serif", 22)).margin(10);
        match self.camera.ortho_window() {
            Some(((x0, x1), (y0, y1))) => {
                // World axes: the chart maps [−1, 1] onto the fitted window.
                let mut chart = builder
                    .x_label_area_size(35)
                    .y_label_area_size(45)
                    .build_cartesian_2d(x0..x1, y0..y1)
                    .map_err(e)?;
                chart.configure_mesh().draw().map_err(e)?;
                let (cx, hx) = (0.5 * (x0 + x1), 0.5 * (x1 - x0));
                let (cy, hy) = (0.5 * (y0 + y1), 0.5 * (y1 - y0));
                let world = |(x, y): (f64, f64)| (cx + x * hx, cy + y * hy);
                chart
                    .draw_series(self.links(dots).map(|(a, b)| {
                        PathElement::new(vec![world(a), world(b)], LINK.stroke_width(1))
                    }))
                    .map_err(e)?;
                chart
                    .draw_series(items.iter().map(|&((x, y), r, c)| {
                        Circle::new((cx + x * hx, cy + y * hy), r, c.filled())
                    }))
                    .map_err(e)?;
            }
            None => {
                let mut chart = builder
                    .build_cartesian_2d(-1.0..1.0, -1.0..1.0)
                    .map_err(e)?;
                self.ground_grid(&mut chart)?;
                chart
                    .draw_series(
                        self.links(dots)
                            .map(|(a, b)| PathElement::new(vec![a, b], LINK.stroke_width(1))),
                    )
                    .map_err(e)?;
                chart
                    .draw_series(items.iter().map(|&(p, r, c)| Circle::new(p, r, c.filled())))
                    .map_err(e)?;
            }
        }
        root.present().map_err(e)
    }

    /// The projected ends of each link both of whose particles are in view: drawn
    /// under the particles.
    fn links<'a>(&'a self, dots: &'a [Dot]) -> impl Iterator<Item = ((f64, f64), (f64, f64))> + 'a {
        let at = move |i: usize| {
            let d = dots.get(i)?;
            self.camera.project(d.pos).map(|(p, _)| (p[0], p[1]))
        };
        self.settings
            .links
            .iter()
            .filter_map(move |&(a, b)| Some((at(a)?, at(b)?)))
    }

    /// A grid on the lowest plane the particles reach, for depth cues in perspective.
    fn ground_grid<DB: DrawingBackend>(
        &self,
        chart: &mut ChartContext<
            DB,
            Cartesian2d<
                plotters::coord::types::RangedCoordf64,
                plotters::coord::types::RangedCoordf64,
            >,
        >,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let (lo, hi) = self.camera.bounds;
        let pad = 0.1 * (hi[0] - lo[0]).max(hi[2] - lo[2]).max(1e-9);
        let (x0, x1, z0, z1, y) = (lo[0] - pad, hi[0] + pad, lo[2] - pad, hi[2] + pad, lo[1]);
        let grey = RGBColor(200, 200, 200);
        let n = 10;
        let mut lines = Vec::new();
        for i in 0..=n {
            let f = i as f64 / n as f64;
            let x = x0 + f * (x1 - x0);
            let z = z0 + f * (z1 - z0);
            lines.push(([x, y, z0], [x, y, z1]));
            lines.push(([x0, y, z], [x1, y, z]));
        }
        for (a, b) in lines {
            // Sampled, so that a line crossing behind the camera is cut, not wrapped.
            let pts: Vec<(f64, f64)> = (0..=20)
                .filter_map(|k| {
                    let f = k as f64 / 20.0;
                    let p = [0, 1, 2].map(|j| a[j] + f * (b[j] - a[j]));
                    self.camera.project(p).map(|(q, _)| (q[0], q[1]))
                })
                .collect();
            chart
                .draw_series(std::iter::once(PathElement::new(pts, grey)))
                .map_err(e)?;
        }
        Ok(())
    }
}

/// One frame as a PNG (camera fitted to this frame).
pub fn png(path: &Path, settings: &RenderSettings, dots: &[Dot], t: f64) -> Result<(), String> {
    let frames = [dots.to_vec()];
    let p = Painter::fit(settings, &frames);
    let root = BitMapBackend::new(path, (640, 640)).into_drawing_area();
    p.draw(&root, dots, t)
}

/// All frames as an animated GIF with a fixed camera, written to `path` (callers that
/// want the file to appear only when complete write a temporary and rename it, as the
/// command line does).
pub fn gif(
    path: &Path, settings: &RenderSettings, frames: &[Vec<Dot>], dt: f64,
) -> Result<(), String> {
    let mut w = GifWriter::create(path, Painter::fit(settings, frames), dt)?;
    for (k, f) in frames.iter().enumerate() {
        w.frame(f, k as f64 * dt)?;
    }
    Ok(())
}

/// An animated GIF encoded frame by frame as frames are handed to it: memory does not
/// grow with the number of frames.
pub struct GifWriter {
    painter: Painter,
    root: DrawingArea<BitMapBackend<'static>, plotters::coord::Shift>,
}

impl GifWriter {
    /// Starts the GIF at `path`, drawn by `painter` (whose camera stays fixed), one
    /// frame every `dt` seconds.
    pub fn create(path: &Path, painter: Painter, dt: f64) -> Result<Self, String> {
        let delay = ((dt * 1000.0).round() as u32).max(20);
        let root = BitMapBackend::gif(path, (480, 480), delay)
            .map_err(e)?
            .into_drawing_area();
        Ok(Self { painter, root })
    }

    /// Encodes one frame at time `t`.
    pub fn frame(&mut self, dots: &[Dot], t: f64) -> Result<(), String> {
        self.painter.draw(&self.root, dots, t)
    }
}
