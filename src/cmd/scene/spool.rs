//! The spool of a scene run's drawn outputs: every frame's particles kept on disk as
//! the run goes, drawn into PNG frames, a GIF and a video when it ends (one camera and
//! speed scale for the whole run, memory independent of the frame count).

use super::video;
use crate::output;
use crate::Outcome;
use particles::render::{self, Dot};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The frames of PNGs, a GIF or a video kept on disk while the run goes (the camera is fitted to
/// the whole run, so frames are drawn when it ends): 40 bytes a particle, memory
/// independent of the number of frames.
pub(super) struct Spool {
    file: Option<std::io::BufWriter<std::fs::File>>,
    path: PathBuf,
    extent: render::Extent,
    frames: usize,
}

/// What the spooled frames are drawn into.
pub(super) struct Drawn<'a> {
    pub(super) gif: Option<&'a Path>,
    pub(super) video: Option<&'a Path>,
    /// The directory of the PNG frames (`frame_NNNNN.png`).
    pub(super) pngs: Option<&'a Path>,
}

/// One particle in the spool: id, position, velocity (f32), colour (RGB and a flag),
/// size (f32).
const RECORD: usize = 40;

impl Spool {
    /// A spool beside `near`, the output named by `flag`.
    pub(super) fn create(near: &Path, flag: &str) -> Result<Self, Outcome> {
        let (path, file) = output::scratch(near).map_err(|e| {
            Outcome::BadInput(format!(
                "{flag} {}: cannot write there ({e})",
                near.display()
            ))
        })?;
        Ok(Self {
            file: Some(std::io::BufWriter::new(file)),
            path,
            extent: render::Extent::default(),
            frames: 0,
        })
    }

    pub(super) fn push(&mut self, dots: &[Dot], t: f64) -> Result<(), Outcome> {
        let Some(w) = self.file.as_mut() else {
            return Ok(());
        };
        let mut write = || -> std::io::Result<()> {
            w.write_all(&(dots.len() as u64).to_le_bytes())?;
            w.write_all(&t.to_le_bytes())?;
            let mut rec = [0u8; RECORD];
            for d in dots {
                self.extent.add(d);
                rec[..8].copy_from_slice(&d.id.to_le_bytes());
                for (k, v) in d.pos.iter().chain(&d.vel).enumerate() {
                    rec[8 + 4 * k..12 + 4 * k].copy_from_slice(&(*v as f32).to_le_bytes());
                }
                let q = |v: f64| (255.0 * v.clamp(0.0, 1.0)).round() as u8;
                let c = d
                    .colour
                    .map_or([0, 0, 0, 0], |c| [q(c[0]), q(c[1]), q(c[2]), 1]);
                rec[32..36].copy_from_slice(&c);
                rec[36..40].copy_from_slice(&(d.size as f32).to_le_bytes());
                w.write_all(&rec)?;
            }
            Ok(())
        };
        write().map_err(|e| {
            Outcome::SolverFailed(format!(
                "writing {} (the frames to draw): {e}",
                self.path.display()
            ))
        })?;
        self.frames += 1;
        Ok(())
    }

    /// Draws the first `frames` spooled frames into what `to` names (each file through
    /// a temporary renamed into place) and removes the spool.
    pub(super) fn encode(
        mut self, to: &Drawn<'_>, frames: usize, settings: &particles::view::RenderSettings,
        fps: f64,
    ) -> Result<(), Outcome> {
        let (gif, video) = (to.gif, to.video);
        use std::io::Read;
        let failed = |e: String| Outcome::SolverFailed(e);
        if let Some(w) = self.file.take() {
            w.into_inner().map_err(|e| failed(e.to_string()))?;
        }
        let mut renderer = self.extent.renderer(settings).map_err(failed)?;
        let (width, height) = renderer.size();
        let spool = &self.path;
        let frames = self.frames.min(frames);
        let draw = |gt: Option<&Path>, vt: Option<&Path>| -> Result<(), String> {
            let mut r =
                std::io::BufReader::new(std::fs::File::open(spool).map_err(|e| e.to_string())?);
            let mut g = match gt {
                Some(p) => Some(render::GifEncoder::new(
                    std::io::BufWriter::new(std::fs::File::create(p).map_err(|e| e.to_string())?),
                    width,
                    height,
                    fps,
                )?),
                None => None,
            };
            let mut v = match vt {
                Some(p) => Some(video::Video::start(
                    p,
                    video.unwrap_or(p),
                    (width, height),
                    fps,
                )?),
                None => None,
            };
            let mut dots = Vec::new();
            let mut b8 = [0u8; 8];
            let mut rec = [0u8; RECORD];
            for frame in 0..frames {
                r.read_exact(&mut b8).map_err(|e| e.to_string())?;
                let n = u64::from_le_bytes(b8) as usize;
                r.read_exact(&mut b8).map_err(|e| e.to_string())?;
                let t = f64::from_le_bytes(b8);
                dots.clear();
                for _ in 0..n {
                    r.read_exact(&mut rec).map_err(|e| e.to_string())?;
                    let f = |k: usize| {
                        f64::from(f32::from_le_bytes([
                            rec[k],
                            rec[k + 1],
                            rec[k + 2],
                            rec[k + 3],
                        ]))
                    };
                    let c = |k: usize| f64::from(rec[32 + k]) / 255.0;
                    let mut id = [0u8; 8];
                    id.copy_from_slice(&rec[..8]);
                    dots.push(Dot {
                        id: u64::from_le_bytes(id),
                        pos: [f(8), f(12), f(16)],
                        vel: [f(20), f(24), f(28)],
                        colour: (rec[35] == 1).then(|| [c(0), c(1), c(2)]),
                        size: f(36),
                    });
                }
                let img = renderer.draw(&dots, t)?;
                if let Some(dir) = to.pngs {
                    let png = dir.join(format!("frame_{frame:05}.png"));
                    output::publish(&png, |tmp| {
                        let f = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
                        render::write_png(std::io::BufWriter::new(f), img)
                    })?;
                }
                if let Some(g) = &mut g {
                    g.push(img)?;
                }
                if let Some(v) = &mut v {
                    v.push(img)?;
                }
            }
            if let Some(g) = g {
                use std::io::Write;
                g.finish()?.flush().map_err(|e| e.to_string())?;
            }
            match v {
                Some(v) => v.finish(),
                None => Ok(()),
            }
        };
        let published =
            |path: Option<&Path>, f: &mut dyn FnMut(Option<&Path>) -> Result<(), String>| match path
            {
                Some(p) => output::publish(p, |tmp| f(Some(tmp))),
                None => f(None),
            };
        let mut draw = draw;
        published(gif, &mut |gt| published(video, &mut |vt| draw(gt, vt))).map_err(failed)
    }
}

impl Drop for Spool {
    fn drop(&mut self) {
        self.file.take();
        let _ = std::fs::remove_file(&self.path);
    }
}
