//! `--video FILE.mp4|FILE.webm`: frames piped to `ffmpeg` as raw RGB, encoded as H.264
//! (MP4) or VP9 (WebM). ffmpeg is found on the PATH; without it, or without the
//! encoder, the run is refused before it starts.

use crate::Outcome;
use particles::render::Image;
use std::io::{Read, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};

/// The container and the encoder a file name asks for.
fn format_of(path: &Path) -> Option<(&'static str, &'static str)> {
    match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
        "mp4" => Some(("mp4", "libx264")),
        "webm" => Some(("webm", "libvpx-vp9")),
        _ => None,
    }
}

/// Refuses a `--video` path that names no known container, or a machine without
/// ffmpeg or its encoder.
pub fn check(path: &Path) -> Result<(), Outcome> {
    let bad = |m: String| Outcome::BadInput(format!("--video {}: {m}", path.display()));
    let (_, encoder) =
        format_of(path).ok_or_else(|| bad("the file name must end in .mp4 or .webm".into()))?;
    let out = Command::new("ffmpeg")
        .args(["-hide_banner", "-encoders"])
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .output()
        .map_err(|e| {
            bad(format!(
                "ffmpeg is needed and was not found on the PATH ({e}); install it (Debian: apt install ffmpeg) or write --gif"
            ))
        })?;
    if !String::from_utf8_lossy(&out.stdout).contains(encoder) {
        return Err(bad(format!("this ffmpeg has no {encoder} encoder")));
    }
    Ok(())
}

/// A running ffmpeg taking frames on its standard input.
pub struct Video {
    child: Child,
    stdin: Option<ChildStdin>,
    errors: Option<std::thread::JoinHandle<String>>,
    size: (u32, u32),
}

impl Video {
    /// Starts ffmpeg writing `to` in the container that `named` (the user's file name)
    /// asks for, `size` pixels, `fps` frames a second.
    pub fn start(to: &Path, named: &Path, size: (u32, u32), fps: f64) -> Result<Self, String> {
        let (container, encoder) =
            format_of(named).ok_or_else(|| format!("{}: not .mp4 or .webm", named.display()))?;
        let mut cmd = Command::new("ffmpeg");
        cmd.args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24"])
            .args(["-s", &format!("{}x{}", size.0, size.1)])
            .args(["-framerate", &ode::shortest(fps), "-i", "-"])
            .args(["-c:v", encoder, "-pix_fmt", "yuv420p"]);
        match container {
            "mp4" => cmd.args(["-crf", "18", "-preset", "medium", "-movflags", "+faststart"]),
            _ => cmd.args(["-crf", "32", "-b:v", "0", "-row-mt", "1"]),
        };
        // No encoder version or creation time in the file: the same run gives the same
        // bytes with the same ffmpeg.
        cmd.args([
            "-fflags",
            "+bitexact",
            "-flags:v",
            "+bitexact",
            "-map_metadata",
            "-1",
        ])
        .args(["-f", container])
        .arg(to)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
        let mut child = cmd.spawn().map_err(|e| format!("starting ffmpeg: {e}"))?;
        let stdin = child.stdin.take();
        let mut err = child.stderr.take();
        // Read beside the writes, so that a chatty ffmpeg never blocks on a full pipe.
        let errors = std::thread::spawn(move || {
            let mut s = String::new();
            if let Some(e) = err.as_mut() {
                let _ = e.read_to_string(&mut s);
            }
            s
        });
        Ok(Self {
            child,
            stdin,
            errors: Some(errors),
            size,
        })
    }

    /// Hands one frame to ffmpeg.
    pub fn push(&mut self, img: &Image) -> Result<(), String> {
        if (img.width, img.height) != self.size {
            return Err(format!(
                "frame of {}×{} in a video of {}×{}",
                img.width, img.height, self.size.0, self.size.1
            ));
        }
        let Some(w) = self.stdin.as_mut() else {
            return Err("ffmpeg's input is closed".into());
        };
        if w.write_all(&img.rgb).is_err() {
            // ffmpeg quit: its own message says why.
            self.stdin = None;
            return Err(self
                .wait()
                .err()
                .unwrap_or_else(|| "ffmpeg stopped reading frames".into()));
        }
        Ok(())
    }

    fn wait(&mut self) -> Result<(), String> {
        self.stdin = None;
        let status = self.child.wait().map_err(|e| format!("ffmpeg: {e}"))?;
        let said = self
            .errors
            .take()
            .and_then(|h| h.join().ok())
            .unwrap_or_default();
        if status.success() {
            Ok(())
        } else {
            Err(format!("ffmpeg failed ({status}): {}", said.trim()))
        }
    }

    /// Closes the input and waits for ffmpeg to finish the file.
    pub fn finish(mut self) -> Result<(), String> {
        self.wait()
    }
}

impl Drop for Video {
    fn drop(&mut self) {
        if self.errors.is_some() {
            self.stdin = None;
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}
