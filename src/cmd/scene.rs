//! `tangent scene run|check`: particle scenes to CSV, PLY, PNG and GIF.

mod files;
mod spool;
mod video;
mod view;

use spool::{Drawn, Spool};

use crate::output::{self, Stream};
use crate::Outcome;
use clap::{Args, Subcommand};
use particles::render::{self, Dot};
use particles::scene::{self, Scene};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Particle scenes.
#[derive(Subcommand)]
pub enum SceneCmd {
    /// Simulate a scene file and write its outputs.
    Run(RunArgs),
    /// Validate a scene and print what it contains, without simulating.
    Check {
        /// The scene file (TOML).
        file: PathBuf,
    },
    /// Write a self-contained HTML viewer (WebGL, no server or network) of a run
    /// directory that `scene run` wrote: DIR/view.html.
    View(view::ViewArgs),
}

/// Arguments of `tangent scene run`.
#[derive(Args)]
pub struct RunArgs {
    /// The scene file (TOML).
    pub file: PathBuf,
    /// Output directory (particles.csv, diagnostics.csv, frames/).
    #[arg(long, default_value = "out/scene")]
    pub out: PathBuf,
    /// Also write a PLY point cloud per frame into OUT/frames/.
    #[arg(long)]
    pub ply: bool,
    /// Also write a VTK file per frame into OUT/frames/ (`.vtu`: every column as a point
    /// array, springs as lines) and their time index OUT/particles.pvd, which ParaView
    /// opens as an animation.
    #[arg(long)]
    pub vtk: bool,
    /// Also write a PNG per frame into OUT/frames/ (drawn when the run ends, like the GIF, with one camera and colour scale for the whole run).
    #[arg(long)]
    pub png: bool,
    /// Write an animated GIF.
    #[arg(long)]
    pub gif: Option<PathBuf>,
    /// Write a video (FILE.mp4: H.264, FILE.webm: VP9) through ffmpeg, which must be on
    /// the PATH.
    #[arg(long)]
    pub video: Option<PathBuf>,
    /// Override the scene's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override the scene's integrator.
    #[arg(long)]
    pub integrator: Option<String>,
}

fn load(file: &Path, integrator: Option<&str>, seed: Option<u64>) -> Result<Scene, Outcome> {
    let text = super::read_input(file)?;
    scene::parse(&text, integrator, seed)
        .map_err(|e| Outcome::BadInput(format!("{}: {e}", file.display())))
}

/// Runs `tangent scene ...`.
pub fn run(cmd: SceneCmd) -> Result<(), Outcome> {
    match cmd {
        SceneCmd::Check { file } => {
            let s = load(&file, None, None)?;
            say!("{}: ok", file.display())?;
            for line in &s.summary {
                say!("  {line}")?;
            }
            Ok(())
        }
        SceneCmd::Run(a) => simulate(a),
        SceneCmd::View(a) => view::run(a),
    }
}

fn io(e: std::io::Error) -> Outcome {
    Outcome::SolverFailed(e.to_string())
}

/// How a run ended before its last frame.
enum Stop {
    Failed(Outcome),
    Interrupted(&'static str, u8),
}

/// A run's open outputs.
struct Outputs {
    particles: Stream,
    diagnostics: Stream,
    frames_dir: PathBuf,
    spool: Option<Spool>,
    /// The VTK frames written: (time, file relative to OUT).
    vtk: Vec<(f64, String)>,
}

fn simulate(a: RunArgs) -> Result<(), Outcome> {
    let text = super::read_input(&a.file)?;
    let mut sc = scene::parse(&text, a.integrator.as_deref(), a.seed)
        .map_err(|e| Outcome::BadInput(format!("{}: {e}", a.file.display())))?;
    if let Some(g) = &a.gif {
        if g.extension().is_none_or(|e| !e.eq_ignore_ascii_case("gif")) {
            return Err(Outcome::BadInput(format!(
                "--gif {}: the file name must end in .gif",
                g.display()
            )));
        }
    }
    if let Some(v) = &a.video {
        video::check(v)?;
    }
    let run = output::RunDir::lock(&a.out)?;
    let nframes = (sc.duration * sc.fps).round() as usize;
    let mut manifest = output::Manifest {
        tool: format!("tangent {}", env!("CARGO_PKG_VERSION")),
        command: std::env::args().collect(),
        inputs_sha256: inputs_hash(&text, &a),
        frames: 0,
        frames_planned: nframes + 1,
        status: "running",
        error: None,
        complete: false,
    };
    // What an earlier run wrote here goes first: an interrupted run must not stand
    // beside an older complete one's rows.
    run.clear(stale_outputs(&run))?;
    manifest.write(&run).map_err(Outcome::SolverFailed)?;
    // How the scene is drawn, for `tangent scene view`.
    let look = view::render_json(&sc);
    output::publish(&run.join("render.json"), |tmp| {
        std::fs::write(tmp, format!("{look:#}\n")).map_err(|e| e.to_string())
    })
    .map_err(Outcome::SolverFailed)?;
    let watch = crate::interrupt::Watch::start()
        .map_err(|e| Outcome::SolverFailed(format!("cannot watch for signals: {e}")))?;
    let frames_dir = run.join("frames");
    if a.ply || a.png || a.vtk {
        std::fs::create_dir_all(&frames_dir)
            .map_err(|e| Outcome::BadInput(format!("{}: {e}", frames_dir.display())))?;
    }
    // PNG frames, the GIF and the video are drawn from one spool when the run ends, so
    // that they share one camera and one speed scale, fitted to the whole run.
    let spool = match (&a.gif, &a.video) {
        (Some(g), _) => Some(Spool::create(g, "--gif")?),
        (None, Some(v)) => Some(Spool::create(v, "--video")?),
        (None, None) if a.png => Some(Spool::create(&frames_dir.join("frame.png"), "--png")?),
        (None, None) => None,
    };
    let mut out = Outputs {
        particles: Stream::create(run.join("particles.csv")).map_err(Outcome::BadInput)?,
        diagnostics: Stream::create(run.join("diagnostics.csv")).map_err(Outcome::BadInput)?,
        frames_dir,
        spool,
        vtk: Vec::new(),
    };
    let stop = frames(&mut sc, &a, nframes, &mut out, &watch, &mut manifest.frames);
    let Outputs {
        particles,
        diagnostics,
        spool,
        mut vtk,
        ..
    } = out;
    // Whatever happened, the rows written are closed on whole frames and kept, the GIF
    // holds the frames so far, and the manifest says how far the run got.
    let (mut particles, mut diagnostics) = (particles, diagnostics);
    manifest.frames = manifest
        .frames
        .min(particles.records())
        .min(diagnostics.records());
    let mut closing = particles
        .keep(manifest.frames)
        .and(diagnostics.keep(manifest.frames))
        .and(particles.finish())
        .and(diagnostics.finish())
        .map_err(io)
        .err();
    if a.vtk {
        // The index lists the frames the CSVs hold whole.
        vtk.truncate(manifest.frames);
        let pvd = run.join("particles.pvd");
        if let Err(e) = output::publish(&pvd, |tmp| {
            files::write_pvd(tmp, &vtk).map_err(|e| e.to_string())
        }) {
            closing = closing.or(Some(Outcome::SolverFailed(e)));
        }
    }
    if let Some(spool) = spool {
        let pngs = a.png.then(|| run.join("frames"));
        let to = Drawn {
            gif: a.gif.as_deref(),
            video: a.video.as_deref(),
            pngs: pngs.as_deref(),
        };
        // The frames the CSVs hold whole.
        if let Err(e) = spool.encode(&to, manifest.frames, &sc.render, sc.fps) {
            closing = closing.or(Some(e));
        }
    }
    let stop = match (stop, closing) {
        (Err(s), _) => Some(s),
        (Ok(()), Some(e)) => Some(Stop::Failed(e)),
        (Ok(()), None) => None,
    };
    let (status, error) = match &stop {
        None => ("complete", None),
        Some(Stop::Failed(o)) => ("failed", Some(message(o))),
        Some(Stop::Interrupted(sig, _)) => ("interrupted", Some(format!("interrupted by {sig}"))),
    };
    manifest.status = status;
    manifest.error = error;
    manifest.complete = stop.is_none();
    manifest.write(&run).map_err(Outcome::SolverFailed)?;
    match stop {
        None => {
            eprintln!("wrote {} frames to {}", nframes + 1, a.out.display());
            Ok(())
        }
        Some(Stop::Failed(o)) => Err(o),
        Some(Stop::Interrupted(sig, code)) => Err(Outcome::Interrupted(
            format!(
                "interrupted by {sig}: {} of {} frames written to {} (manifest.json says \"complete\": false)",
                manifest.frames,
                nframes + 1,
                a.out.display()
            ),
            code,
        )),
    }
}

fn message(o: &Outcome) -> String {
    match o {
        Outcome::BadInput(m) | Outcome::SolverFailed(m) | Outcome::Interrupted(m, _) => m.clone(),
        Outcome::ReaderGone => "standard output closed".into(),
    }
}

/// SHA-256 of the scene file and of the arguments that change its result.
fn inputs_hash(text: &str, a: &RunArgs) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    h.update(text.as_bytes());
    h.update(format!("\nseed={:?}\nintegrator={:?}\n", a.seed, a.integrator).as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The files an earlier run into `run` may have left: the CSVs and numbered frames.
fn stale_outputs(run: &output::RunDir) -> Vec<PathBuf> {
    let mut names = vec![
        PathBuf::from("particles.csv"),
        PathBuf::from("diagnostics.csv"),
        PathBuf::from("particles.pvd"),
        PathBuf::from("render.json"),
        PathBuf::from("view.html"),
    ];
    if let Ok(entries) = std::fs::read_dir(run.join("frames")) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let numbered = name.strip_prefix("frame_").and_then(|r| {
                [".png", ".ply", ".vtu"]
                    .into_iter()
                    .find_map(|ext| r.strip_suffix(ext))
            });
            if numbered.is_some_and(|n| n.len() == 5 && n.bytes().all(|b| b.is_ascii_digit())) {
                names.push(Path::new("frames").join(name));
            }
        }
    }
    names
}

/// Simulates and writes frames 0..=nframes, counting the frames written whole in
/// `written`; stops early on a solver failure, a write error or a signal.
fn frames(
    sc: &mut Scene, a: &RunArgs, nframes: usize, out: &mut Outputs,
    watch: &crate::interrupt::Watch, written: &mut usize,
) -> Result<(), Stop> {
    let dt = 1.0 / sc.fps;
    let bar = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        indicatif::ProgressBar::new(nframes as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let failed = |o: Outcome| Stop::Failed(o);
    let pc = &mut out.particles;
    let dc = &mut out.diagnostics;
    writeln!(dc, "frame,t,count,kinetic,potential,total,px,py,pz")
        .map_err(io)
        .map_err(failed)?;
    let mut header_written = false;
    for frame in 0..=nframes {
        if let Some((sig, code)) = watch.received() {
            bar.finish_and_clear();
            return Err(Stop::Interrupted(sig, code));
        }
        if frame > 0 {
            if let Err(e) = sc.sim.frame(dt) {
                let which = culprit(&e, sc.sim.system());
                bar.finish_and_clear();
                return Err(failed(Outcome::SolverFailed(format!(
                    "frame {frame} (t = {}): {e}{which}",
                    ode::shortest(sc.sim.t())
                ))));
            }
        }
        let s = sc.sim.system();
        let mut rows = || -> std::io::Result<()> {
            if !header_written {
                writeln!(pc, "{}", sc.table_columns().join(","))?;
            }
            let t = sc.sim.t();
            // Every value as f64 prints as the integer or float it is ("3", "0.25").
            let mut failed = Ok(());
            sc.table_rows(frame, |row| {
                if failed.is_ok() {
                    failed = write_row(pc, row);
                }
            });
            failed?;
            // `+ 0.0`: an empty sum is −0, printed as "-0".
            let (k, u) = (s.kinetic() + 0.0, s.potential() + 0.0);
            let pm = s.momentum();
            writeln!(
                dc,
                "{frame},{t},{},{k},{u},{},{},{},{}",
                s.len(),
                k + u,
                pm[0],
                pm[1],
                pm[2]
            )
        };
        rows()
            .and_then(|()| pc.end_record())
            .and_then(|()| dc.end_record())
            .map_err(io)
            .map_err(failed)?;
        header_written = true;
        let t = sc.sim.t();
        if a.ply {
            let ply = out.frames_dir.join(format!("frame_{frame:05}.ply"));
            output::publish(&ply, |tmp| {
                files::write_ply(tmp, sc, frame).map_err(|e| e.to_string())
            })
            .map_err(|e| failed(Outcome::SolverFailed(e)))?;
        }
        if a.vtk {
            let name = format!("frame_{frame:05}.vtu");
            let vtu = out.frames_dir.join(&name);
            output::publish(&vtu, |tmp| {
                files::write_vtu(tmp, sc, frame).map_err(|e| e.to_string())
            })
            .map_err(|e| failed(Outcome::SolverFailed(e)))?;
            out.vtk.push((t, format!("frames/{name}")));
        }
        if out.spool.is_some() {
            let mut pts: Vec<Dot> = render::dots(s).collect();
            pts.extend(sc.procedural.iter().map(|p| {
                let q = p.state(t);
                Dot {
                    id: p.id,
                    pos: [q[0], q[1], q[2]],
                    vel: [q[3], q[4], q[5]],
                    colour: p.colour,
                    size: 1.0,
                }
            }));
            if let Some(spool) = &mut out.spool {
                spool.push(&pts, t).map_err(failed)?;
            }
        }
        // Every file holds this frame whole (the CSVs once their buffers are written).
        *written = frame + 1;
        bar.set_position(frame as u64);
    }
    bar.finish_and_clear();
    Ok(())
}

/// One CSV record: the values comma-separated, each in its shortest form.
fn write_row(w: &mut impl Write, row: &[f64]) -> std::io::Result<()> {
    for (k, v) in row.iter().enumerate() {
        if k > 0 {
            w.write_all(b",")?;
        }
        write!(w, "{v}")?;
    }
    writeln!(w)
}

/// For an error that names a state component: which particle and which of its six
/// numbers that is, since "component 651" means nothing in a scene.
fn culprit(e: &particles::ParticleError, sys: &particles::ParticleSystem) -> String {
    use ode::SolveError::*;
    let particles::ParticleError::Solve(e) = e else {
        return String::new();
    };
    let index = match e {
        NonFiniteDerivative { index, .. }
        | NonFiniteState { index, .. }
        | NonFiniteInitial { index, .. } => *index,
        _ => return String::new(),
    };
    let (i, k) = (index / 6, index % 6);
    if i >= sys.len() {
        return String::new();
    }
    let what = ["x", "y", "z", "vx", "vy", "vz"][k];
    let hint = if k >= 3 && matches!(e, NonFiniteDerivative { .. }) {
        "; perhaps an infinite force, such as two particles at one point under a pair force"
    } else {
        ""
    };
    let of = if matches!(e, NonFiniteDerivative { .. }) {
        "the rate of change of "
    } else {
        ""
    };
    format!(
        " [component {index} is {of}particle {i} (id {})'s {what}{hint}]",
        sys.id(i)
    )
}
