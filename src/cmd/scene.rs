//! `tangent scene run|check`: particle scenes to CSV, PLY, PNG and GIF.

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
    /// Also write a PNG per frame into OUT/frames/.
    #[arg(long)]
    pub png: bool,
    /// Write an animated GIF.
    #[arg(long)]
    pub gif: Option<PathBuf>,
    /// Override the scene's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override the scene's integrator.
    #[arg(long)]
    pub integrator: Option<String>,
}

fn load(file: &Path, integrator: Option<&str>, seed: Option<u64>) -> Result<Scene, Outcome> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| Outcome::BadInput(format!("{}: {e}", file.display())))?;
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
    }
}

fn io(e: std::io::Error) -> Outcome {
    Outcome::SolverFailed(format!("writing output: {e}"))
}

fn simulate(a: RunArgs) -> Result<(), Outcome> {
    let mut sc = load(&a.file, a.integrator.as_deref(), a.seed)?;
    std::fs::create_dir_all(&a.out)
        .map_err(|e| Outcome::BadInput(format!("{}: {e}", a.out.display())))?;
    let frames_dir = a.out.join("frames");
    if a.ply || a.png {
        std::fs::create_dir_all(&frames_dir)
            .map_err(|e| Outcome::BadInput(format!("{}: {e}", frames_dir.display())))?;
    }
    let mut pc = Stream::create(a.out.join("particles.csv")).map_err(Outcome::BadInput)?;
    let mut dc = Stream::create(a.out.join("diagnostics.csv")).map_err(Outcome::BadInput)?;
    writeln!(dc, "frame,t,count,kinetic,potential,total,px,py,pz").map_err(io)?;
    let nframes = (sc.duration * sc.fps).round() as usize;
    let dt = 1.0 / sc.fps;
    let bar = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        indicatif::ProgressBar::new(nframes as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut gif_frames: Vec<Vec<Dot>> = Vec::new();
    let mut header_written = false;
    let mut failure = None;
    for frame in 0..=nframes {
        if frame > 0 {
            if let Err(e) = sc.sim.frame(dt) {
                let which = culprit(&e, sc.sim.system());
                failure = Some(format!("frame {frame} (t = {:.6}): {e}{which}", sc.sim.t()));
                break;
            }
        }
        let s = sc.sim.system();
        let cols = s.columns();
        let extra: Vec<&str> = cols.iter().copied().filter(|c| *c != "id").collect();
        if !header_written {
            write!(pc, "frame,t,id,x,y,z,vx,vy,vz").map_err(io)?;
            for c in &extra {
                write!(pc, ",{c}").map_err(io)?;
            }
            writeln!(pc).map_err(io)?;
            header_written = true;
        }
        let t = sc.sim.t();
        let st = s.state();
        for i in 0..s.len() {
            let p = &st[6 * i..6 * i + 6];
            write!(
                pc,
                "{frame},{t},{},{},{},{},{},{},{}",
                s.id(i),
                p[0],
                p[1],
                p[2],
                p[3],
                p[4],
                p[5]
            )
            .map_err(io)?;
            for c in &extra {
                let col = s.colour(i).unwrap_or([0.0; 3]);
                let v = match *c {
                    "mass" => s.mass().of(i),
                    "age" => s.ages().map_or(0.0, |a| a[i]),
                    "lifetime" => s.lifetimes().map_or(0.0, |a| a[i]),
                    "r" => col[0],
                    "g" => col[1],
                    "b" => col[2],
                    "size" => s.size(i).unwrap_or(1.0),
                    "pinned" => f64::from(u8::from(s.is_pinned(i))),
                    _ => 0.0,
                };
                write!(pc, ",{v}").map_err(io)?;
            }
            writeln!(pc).map_err(io)?;
        }
        // Procedural particles: their formula's state; attributes they lack are 0.
        for p in &sc.procedural {
            let q = p.state(t);
            write!(
                pc,
                "{frame},{t},{},{},{},{},{},{},{}",
                p.id, q[0], q[1], q[2], q[3], q[4], q[5]
            )
            .map_err(io)?;
            for c in &extra {
                let col = p.colour.unwrap_or([0.0; 3]);
                let v = match *c {
                    "mass" | "size" => 1.0,
                    "r" => col[0],
                    "g" => col[1],
                    "b" => col[2],
                    _ => 0.0,
                };
                write!(pc, ",{v}").map_err(io)?;
            }
            writeln!(pc).map_err(io)?;
        }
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
        .map_err(io)?;
        if a.ply {
            let ply = frames_dir.join(format!("frame_{frame:05}.ply"));
            output::publish(&ply, |tmp| write_ply(tmp, st).map_err(|e| e.to_string()))
                .map_err(Outcome::SolverFailed)?;
        }
        if a.gif.is_some() || a.png {
            let mut pts: Vec<Dot> = st
                .chunks(6)
                .enumerate()
                .map(|(i, c)| Dot {
                    pos: [c[0], c[1], c[2]],
                    vel: [c[3], c[4], c[5]],
                    colour: s.colour(i),
                    size: s.size(i).unwrap_or(1.0),
                })
                .collect();
            pts.extend(sc.procedural.iter().map(|p| {
                let q = p.state(t);
                Dot {
                    pos: [q[0], q[1], q[2]],
                    vel: [q[3], q[4], q[5]],
                    colour: p.colour,
                    size: 1.0,
                }
            }));
            if a.png {
                let png = frames_dir.join(format!("frame_{frame:05}.png"));
                output::publish(&png, |tmp| render::png(tmp, &sc.render, &pts, t))
                    .map_err(Outcome::SolverFailed)?;
            }
            if a.gif.is_some() {
                gif_frames.push(pts);
            }
        }
        bar.set_position(frame as u64);
    }
    bar.finish_and_clear();
    pc.finish().map_err(io)?;
    dc.finish().map_err(io)?;
    if let Some(g) = &a.gif {
        output::publish(g, |tmp| render::gif(tmp, &sc.render, &gif_frames, dt))
            .map_err(Outcome::SolverFailed)?;
    }
    match failure {
        Some(f) => Err(Outcome::SolverFailed(f)),
        None => {
            eprintln!("wrote {} frames to {}", nframes + 1, a.out.display());
            Ok(())
        }
    }
}

fn write_ply(path: &Path, st: &[f64]) -> std::io::Result<()> {
    let n = st.len() / 6;
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "ply\nformat ascii 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nproperty float vx\nproperty float vy\nproperty float vz\nend_header")?;
    for p in st.chunks(6) {
        writeln!(
            w,
            "{} {} {} {} {} {}",
            p[0] as f32, p[1] as f32, p[2] as f32, p[3] as f32, p[4] as f32, p[5] as f32
        )?;
    }
    w.flush()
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
