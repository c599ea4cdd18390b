//! The one way the command line writes files.
//!
//! - A regular file is written under a unique temporary name in its own directory
//!   (`.NAME.tangent-PID-N.partial.EXT`, the extension last since image backends pick
//!   the format by it) and renamed into place when complete, so that a reader never
//!   sees half a file under the real name; the temporary is removed when writing fails.
//! - A symlink is followed: the file it points to is replaced, the link stays.
//! - A target that is not a regular file (a device such as `/dev/full`, a named pipe,
//!   `/dev/stdout`) is written in place and never replaced.
//! - A run directory ([`RunDir`]) is locked while a run writes it, so that a second run
//!   into it is refused instead of splicing its rows into the first one's files, and it
//!   carries a manifest that tells a finished run from an interrupted one.
//!
//! Two ways to write: [`publish`] for a file produced in one go by a writer that wants a
//! path (plotters' PNG, SVG and GIF backends, a PLY frame, a solve's output), and
//! [`Stream`] for a file written row by row over a long run (a scene's CSVs), which
//! holds whole lines only and is kept under its real name even when the run fails.

use crate::Outcome;
use std::fs::{File, OpenOptions};
use std::io::{Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Where the bytes for a target path go.
#[derive(Debug, Clone, PartialEq)]
enum Target {
    /// A regular file (or none yet) at this path, the end of any symlinks: written
    /// beside it under a temporary name and renamed onto it.
    Regular(PathBuf),
    /// A device, pipe or socket: written in place.
    Special(PathBuf),
}

/// Follows `path` through symlinks to what will be written.
fn resolve(path: &Path) -> Result<Target, String> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => {
            let real =
                std::fs::canonicalize(path).map_err(|e| format!("{}: {e}", path.display()))?;
            Ok(Target::Regular(real))
        }
        Ok(m) if m.is_dir() => Err(format!("{} is a directory", path.display())),
        Ok(_) => Ok(Target::Special(path.to_path_buf())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            // A dangling symlink names the file to create.
            match std::fs::read_link(path) {
                Ok(to) => {
                    let to = match path.parent() {
                        Some(dir) if to.is_relative() => dir.join(to),
                        _ => to,
                    };
                    Ok(Target::Regular(to))
                }
                Err(_) => Ok(Target::Regular(path.to_path_buf())),
            }
        }
        Err(e) => Err(format!("{}: {e}", path.display())),
    }
}

/// A fresh temporary name beside `path`: unique to this process and call, hidden,
/// and with `path`'s extension last.
fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let stem = path
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into());
    let tag = format!(".{stem}.tangent-{}-{n}.partial", std::process::id());
    let name = match path.extension() {
        Some(ext) => format!("{tag}.{}", ext.to_string_lossy()),
        None => tag,
    };
    path.with_file_name(name)
}

/// Creates the directory that will hold `path`, if it names one.
fn parent_dir(path: &Path) -> Result<(), String> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display())),
        _ => Ok(()),
    }
}

/// Writes `path` through `write`, which receives the path to write to: a fresh
/// temporary, renamed onto `path` (or the file a symlink there points to) when `write`
/// succeeds and removed when it fails; or `path` itself when it is a device or pipe.
pub fn publish(path: &Path, write: impl FnOnce(&Path) -> Result<(), String>) -> Result<(), String> {
    let fail = |e: String| format!("writing {}: {e}", path.display());
    match resolve(path).map_err(fail)? {
        Target::Special(p) => write(&p).map_err(fail),
        Target::Regular(real) => {
            parent_dir(&real)?;
            let tmp = temp_path(&real);
            let done =
                write(&tmp).and_then(|()| std::fs::rename(&tmp, &real).map_err(|e| e.to_string()));
            if done.is_err() {
                let _ = std::fs::remove_file(&tmp);
            }
            done.map_err(fail)
        }
    }
}

/// A scratch file beside `near` (a unique hidden name in its directory), for data a
/// command keeps on disk while it runs; the caller removes it.
pub fn scratch(near: &Path) -> Result<(PathBuf, File), String> {
    let base = match resolve(near)? {
        Target::Regular(p) => p,
        // Beside a device or pipe there is no place of one's own: the temp directory.
        Target::Special(p) => std::env::temp_dir().join(p.file_name().unwrap_or_default()),
    };
    parent_dir(&base)?;
    let path = temp_path(&base).with_extension("spool");
    let file = OpenOptions::new()
        .read(true)
        .write(true)
        .create_new(true)
        .open(&path)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((path, file))
}

/// `bytes` as the whole content of `path`.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), String> {
    publish(path, |to| {
        let mut f = File::create(to).map_err(|e| e.to_string())?;
        f.write_all(bytes)
            .and_then(|()| f.flush())
            .map_err(|e| e.to_string())
    })
}

/// A file written record by record (a record: a frame's rows), which holds whole
/// records only: records are buffered and written out whole, and a write that fails
/// part-way is cut back to the last whole record. [`Stream::finish`] (or dropping it)
/// moves what was written to the real name, also after a failed or interrupted run,
/// so that the records already computed are kept.
pub struct Stream {
    path: PathBuf,
    /// The temporary and the real name, or `None` when the target is written in place.
    tmp: Option<(PathBuf, PathBuf)>,
    file: Option<File>,
    buf: Vec<u8>,
    /// Bytes of whole records in the file.
    good: u64,
    /// Where each record ended that is not in the file yet (offsets in the stream).
    ends: std::collections::VecDeque<u64>,
    /// Where each record in the file ends.
    written: Vec<u64>,
    /// A write has failed: nothing more is written.
    failed: bool,
}

/// Records gathered before they are written out.
const STREAM_BUFFER: usize = 1 << 16;

impl Stream {
    /// Starts writing `path`.
    pub fn create(path: PathBuf) -> Result<Self, String> {
        let fail = |e: String| format!("writing {}: {e}", path.display());
        let (file, tmp) = match resolve(&path).map_err(fail)? {
            Target::Special(p) => {
                let f = OpenOptions::new().write(true).open(&p);
                (f.map_err(|e| fail(e.to_string()))?, None)
            }
            Target::Regular(real) => {
                parent_dir(&real)?;
                let tmp = temp_path(&real);
                let f = OpenOptions::new().write(true).create_new(true).open(&tmp);
                (f.map_err(|e| fail(e.to_string()))?, Some((tmp, real)))
            }
        };
        Ok(Self {
            path,
            tmp,
            file: Some(file),
            buf: Vec::with_capacity(STREAM_BUFFER),
            good: 0,
            ends: std::collections::VecDeque::new(),
            written: Vec::new(),
            failed: false,
        })
    }

    /// Ends a record: what was written since the last one is one unit, in the file
    /// whole or not at all.
    pub fn end_record(&mut self) -> std::io::Result<()> {
        self.ends.push_back(self.good + self.buf.len() as u64);
        if self.buf.len() >= STREAM_BUFFER {
            self.drain()?;
        }
        Ok(())
    }

    /// The error of a failed write, naming the file.
    fn error(&self, e: &std::io::Error) -> std::io::Error {
        std::io::Error::new(e.kind(), format!("writing {}: {e}", self.path.display()))
    }

    /// Writes the whole records gathered so far; on failure cuts the file back to the
    /// records written before, and writes nothing more.
    fn drain(&mut self) -> std::io::Result<()> {
        let Some(&end) = self.ends.back() else {
            return Ok(());
        };
        let (Some(file), false) = (self.file.as_mut(), self.failed) else {
            return Ok(());
        };
        let upto = (end - self.good) as usize;
        match file.write_all(&self.buf[..upto]) {
            Ok(()) => {
                self.good = end;
                self.written.extend(self.ends.drain(..));
                self.buf.drain(..upto);
                Ok(())
            }
            Err(e) => {
                // A regular file can be cut back; a pipe keeps what it took.
                if self.tmp.is_some() {
                    let _ = file.set_len(self.good);
                    let _ = file.seek(std::io::SeekFrom::Start(self.good));
                }
                self.failed = true;
                self.buf.clear();
                self.ends.clear();
                Err(self.error(&e))
            }
        }
    }

    /// Writes out the whole records gathered so far and returns how many the file
    /// holds (all of them, unless a write failed).
    pub fn records(&mut self) -> usize {
        let _ = self.drain();
        self.written.len()
    }

    /// Keeps the first `n` records only (a run's files end on the same frame).
    pub fn keep(&mut self, n: usize) -> std::io::Result<()> {
        let _ = self.drain();
        if n >= self.written.len() {
            return Ok(());
        }
        let end = if n == 0 { 0 } else { self.written[n - 1] };
        if let (Some(file), Some(_)) = (self.file.as_mut(), &self.tmp) {
            file.set_len(end).map_err(|e| self.error(&e))?;
            self.written.truncate(n);
            self.good = end;
        }
        Ok(())
    }

    /// Writes the whole records, syncs them to disk and moves the file to its real
    /// name. What follows the last record's end is dropped.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.close()
    }

    fn close(&mut self) -> std::io::Result<()> {
        let drained = self.drain();
        let Some(file) = self.file.take() else {
            return drained;
        };
        let synced = match &self.tmp {
            Some(_) => file.sync_all().map_err(|e| self.error(&e)),
            None => Ok(()),
        };
        drop(file);
        let renamed = match self.tmp.take() {
            Some((tmp, real)) => std::fs::rename(&tmp, &real).map_err(|e| self.error(&e)),
            None => Ok(()),
        };
        drained.and(synced).and(renamed)
    }
}

impl Write for Stream {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        if self.failed {
            return Err(std::io::Error::other(format!(
                "writing {}: an earlier write failed",
                self.path.display()
            )));
        }
        self.buf.extend_from_slice(bytes);
        Ok(bytes.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.drain()
    }
}

impl Drop for Stream {
    fn drop(&mut self) {
        let _ = self.close();
    }
}

/// A run's output directory, held exclusively while the run writes it: a second run
/// into the same directory is refused while the first holds the lock.
pub struct RunDir {
    dir: PathBuf,
    /// Locked for the life of the value; the lock goes with the file.
    _lock: File,
}

/// The lock file's name in a run directory.
const LOCK: &str = ".tangent.lock";

impl RunDir {
    /// Creates (if need be) and locks `dir`.
    pub fn lock(dir: &Path) -> Result<Self, Outcome> {
        let bad = |e: String| Outcome::BadInput(format!("--out {}: {e}", dir.display()));
        if dir.exists() && !dir.is_dir() {
            return Err(bad("exists and is not a directory".into()));
        }
        std::fs::create_dir_all(dir).map_err(|e| bad(e.to_string()))?;
        let path = dir.join(LOCK);
        let file = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(|e| bad(format!("cannot open the lock {}: {e}", path.display())))?;
        match file.try_lock() {
            Ok(()) => Ok(Self {
                dir: dir.to_path_buf(),
                _lock: file,
            }),
            Err(std::fs::TryLockError::WouldBlock) => Err(bad(format!(
                "another run is writing into this directory (it holds the lock {}); \
                 wait for it to finish or choose another --out",
                path.display()
            ))),
            Err(std::fs::TryLockError::Error(e)) => {
                Err(bad(format!("cannot lock {}: {e}", path.display())))
            }
        }
    }

    /// `name` inside the directory.
    pub fn join(&self, name: impl AsRef<Path>) -> PathBuf {
        self.dir.join(name)
    }

    /// Removes the regular files `name` (relative paths) of an earlier run, so that
    /// stale results do not stand beside an interrupted new run's.
    pub fn clear(&self, names: impl IntoIterator<Item = PathBuf>) -> Result<(), Outcome> {
        for name in names {
            let path = self.dir.join(&name);
            match std::fs::symlink_metadata(&path) {
                Ok(m) if m.is_file() => std::fs::remove_file(&path).map_err(|e| {
                    Outcome::BadInput(format!("cannot remove {}: {e}", path.display()))
                })?,
                _ => {}
            }
        }
        Ok(())
    }
}

/// A run's manifest (`manifest.json` in its directory): what wrote it and from what,
/// how far it got, and, last, whether it is complete. Written when the run starts
/// (`complete: false`) and again when it ends.
#[derive(serde::Serialize)]
pub struct Manifest {
    /// The program and version that wrote the directory.
    pub tool: String,
    /// The command, as typed.
    pub command: Vec<String>,
    /// SHA-256 of the inputs: the scene file's bytes, then each argument that changes
    /// the result (seed, integrator), one per line.
    pub inputs_sha256: String,
    /// Frames written: every CSV holds exactly these, whole.
    pub frames: usize,
    /// Frames the scene asks for.
    pub frames_planned: usize,
    /// "running", "complete", "failed" or "interrupted".
    pub status: &'static str,
    /// Why the run stopped early.
    pub error: Option<String>,
    /// Whether every planned frame was written: a reader's one check.
    pub complete: bool,
}

impl Manifest {
    /// Writes the manifest into `dir`, synced to disk before it is renamed into place.
    pub fn write(&self, dir: &RunDir) -> Result<(), String> {
        let text = serde_json::to_string_pretty(self).map_err(|e| e.to_string())? + "\n";
        publish(&dir.join("manifest.json"), |to| {
            let mut f = File::create(to).map_err(|e| e.to_string())?;
            f.write_all(text.as_bytes())
                .and_then(|()| f.sync_all())
                .map_err(|e| e.to_string())
        })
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
