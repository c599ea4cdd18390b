//! The one way the command line writes files: under a temporary name beside the target,
//! renamed into place when complete, so that a reader (or a run that was interrupted or
//! failed) never sees half a file under the real name.
//!
//! Two forms: [`publish`] for a file produced in one go by a writer that wants a path
//! (plotters' PNG, SVG and GIF backends, a PLY frame, a solve's output), and [`Stream`]
//! for a file written row by row over a long run (a scene's CSVs), kept under its real
//! name even when the run fails part-way.

use crate::Outcome;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary name of `path` while it is written: `name.partial.ext` beside it (the
/// extension kept last, since image backends pick the format by it).
pub fn temp_path(path: &Path) -> PathBuf {
    match path.extension().and_then(|e| e.to_str()) {
        Some(ext) => path.with_extension(format!("partial.{ext}")),
        None => path.with_extension("partial"),
    }
}

/// Creates the directory that will hold `path`, if it names one.
pub fn parent_dir(path: &Path) -> Result<(), String> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display())),
        _ => Ok(()),
    }
}

/// Writes `path` through `write`, which receives the temporary path to write to; the
/// temporary is renamed to `path` when `write` succeeds and removed when it fails.
pub fn publish(path: &Path, write: impl FnOnce(&Path) -> Result<(), String>) -> Result<(), String> {
    parent_dir(path)?;
    let tmp = temp_path(path);
    if let Err(e) = write(&tmp) {
        let _ = std::fs::remove_file(&tmp);
        return Err(format!("writing {}: {e}", path.display()));
    }
    std::fs::rename(&tmp, path).map_err(|e| format!("writing {}: {e}", path.display()))
}

/// `bytes` as the whole content of `path`.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), String> {
    publish(path, |tmp| {
        std::fs::write(tmp, bytes).map_err(|e| e.to_string())
    })
}

/// A file written as a stream under its temporary name and renamed by [`Stream::finish`]
/// (also after a failed run, so that the rows already written are kept).
pub struct Stream {
    tmp: PathBuf,
    path: PathBuf,
    w: BufWriter<File>,
}

impl Stream {
    /// Starts writing `path`.
    pub fn create(path: PathBuf) -> Result<Self, String> {
        parent_dir(&path)?;
        let tmp = temp_path(&path);
        let f = File::create(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
        Ok(Self {
            tmp,
            path,
            w: BufWriter::new(f),
        })
    }

    /// Flushes what was written and moves it to the real name.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.w.flush()?;
        std::fs::rename(&self.tmp, &self.path)
    }
}

impl Write for Stream {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.w.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}

/// Writes `text` to standard output and flushes it. A closed pipe (the reader went
/// away, as `head` does) ends the command quietly, as Unix tools do; any other write
/// error (a full disk, `/dev/full`) is the command's failure, with its message.
pub fn print(text: &str) -> Result<(), Outcome> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| stdout_error(&e))
}

/// How a failed write to standard output ends the command.
pub fn stdout_error(e: &std::io::Error) -> Outcome {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        Outcome::ReaderGone
    } else {
        Outcome::SolverFailed(format!("writing standard output: {e}"))
    }
}
