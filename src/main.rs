//! `tangent`: the command line over the `ode` library (see `shared/spec/cli.md`).

/// `println!` that returns a closed pipe or a write error as an [`Outcome`] instead of
/// panicking (see [`output::print`]).
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::output::print(&format!("{}\n", format_args!($($arg)*)))
    };
}

mod interrupt;
mod output;
mod plot;

mod cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Numerical ODE integration and particle systems.
#[derive(Parser)]
#[command(name = "tangent", version, about)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Integrate an ODE typed as text, a built-in problem, or a problem file.
    Solve(Box<cmd::solve::SolveArgs>),
    /// Error, cost and stability studies.
    #[command(subcommand)]
    Study(cmd::study::Study),
    /// The main job on built-in defaults: the fountain scene to out/demo.gif, a
    /// work-precision and a stability-region plot into out/, and a short report.
    Demo,
    /// Particle scenes: run or check a scene file.
    #[command(subcommand)]
    Scene(cmd::scene::SceneCmd),
    /// List every method with its family, order, stages and source.
    Methods {
        /// Output format.
        #[arg(long, default_value = "text", value_parser = ["text", "json"])]
        format: String,
    },
}

/// How a command ended: the exit codes of the spec.
pub enum Outcome {
    /// Bad input (usage, unparsable equation, invalid option): exit 2.
    BadInput(String),
    /// The solver failed after writing what it had: exit 3.
    SolverFailed(String),
    /// Standard output was closed by its reader: the command stops, quietly, exit 0.
    ReaderGone,
    /// A signal ended the run after it closed its files: exit 128 + the signal.
    Interrupted(String, u8),
}

impl Outcome {
    /// An `ode` error with the message `text`, sorted by `ode`'s own classification.
    pub fn of(e: &ode::SolveError, text: String) -> Self {
        match e.kind() {
            ode::ErrorKind::BadInput => Outcome::BadInput(text),
            _ => Outcome::SolverFailed(text),
        }
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.cmd {
        Cmd::Solve(a) => cmd::solve::run(*a),
        Cmd::Methods { format } => methods(&format),
        Cmd::Study(s) => cmd::study::run(s),
        Cmd::Scene(s) => cmd::scene::run(s),
        Cmd::Demo => demo(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Outcome::BadInput(m)) => {
            eprintln!("error: {m}");
            ExitCode::from(2)
        }
        Err(Outcome::SolverFailed(m)) => {
            eprintln!("error: {m}");
            ExitCode::from(3)
        }
        Err(Outcome::ReaderGone) => ExitCode::SUCCESS,
        Err(Outcome::Interrupted(m, code)) => {
            eprintln!("{m}");
            ExitCode::from(code)
        }
    }
}

/// `tangent demo`: the built-in fountain scene and two studies, through the same code
/// paths as the subcommands.
fn demo() -> Result<(), Outcome> {
    use std::time::Instant;
    let out = std::path::PathBuf::from("out");
    std::fs::create_dir_all(&out).map_err(|e| Outcome::BadInput(format!("out/: {e}")))?;
    let scene = out.join("demo-fountain.toml");
    output::write_bytes(&scene, include_str!("../scenes/fountain.toml").as_bytes())
        .map_err(Outcome::BadInput)?;
    // Each step as its command line (no argument holds a space).
    let run = |line: &str| -> Result<f64, Outcome> {
        let t = Instant::now();
        let args = std::iter::once("tangent").chain(line.split_whitespace());
        let cli = Cli::try_parse_from(args).map_err(|e| Outcome::BadInput(e.to_string()))?;
        match cli.cmd {
            Cmd::Scene(s) => cmd::scene::run(s)?,
            Cmd::Study(s) => cmd::study::run(s)?,
            _ => {}
        }
        Ok(t.elapsed().as_secs_f64())
    };
    let s = scene.to_string_lossy();
    let t1 = run(&format!("scene run {s} --out out/demo --gif out/demo.gif"))?;
    let t2 = run("study work-precision --problem aren --methods dopri5,tsit5,vern7,dop853,rk4 --format none --plot out/demo-work-precision.png")?;
    let t3 = run("study stability --method euler,heun,rk3,rk4,dopri5,bdf3 --format none --plot out/demo-stability.png")?;
    say!("tangent demo:")?;
    say!("  out/demo.gif                  the fountain scene (scenes/fountain.toml), 4 s at 30 fps ({t1:.1} s)")?;
    say!("  out/demo/particles.csv        every particle of every frame; out/demo/diagnostics.csv: count, energies, momentum")?;
    say!("  out/demo-work-precision.png   error against time on the Arenstorf orbit, five methods ({t2:.1} s)")?;
    say!("  out/demo-stability.png        stability regions of euler, heun, rk3, rk4, dopri5 and BDF3 ({t3:.1} s)")?;
    Ok(())
}

fn methods(format: &str) -> Result<(), Outcome> {
    let infos: Vec<ode::MethodInfo> = ode::Method::all().iter().map(|m| m.info()).collect();
    if format == "json" {
        let rows: Vec<serde_json::Value> = infos
            .iter()
            .map(|i| {
                serde_json::json!({
                    "name": i.name, "family": i.family, "order": i.order,
                    "embedded_order": i.embedded_order, "stages": i.stages,
                    "implicit": i.implicit, "adaptive": i.adaptive, "system": i.system,
                    "fsal": i.fsal, "dense_output": i.dense, "dense_order": i.dense_order,
                    "dense_extra_stages": i.dense_extra_stages, "source": i.source,
                })
            })
            .collect();
        say!(
            "{}",
            serde_json::to_string_pretty(&rows).unwrap_or_default()
        )?;
        return Ok(());
    }
    say!(
        "{:<11} {:<38} {:>5} {:>4} {:>6}  {:<8} {:<8} {:<12} source",
        "name",
        "family",
        "order",
        "emb",
        "stages",
        "kind",
        "stepping",
        "system"
    )?;
    for i in infos {
        say!(
            "{:<11} {:<38} {:>5} {:>4} {:>6}  {:<8} {:<8} {:<12} {}",
            i.name,
            i.family,
            i.order,
            i.embedded_order.map_or("-".to_string(), |q| q.to_string()),
            i.stages,
            if i.implicit { "implicit" } else { "explicit" },
            if i.adaptive { "adaptive" } else { "fixed" },
            i.system,
            i.source
        )?;
    }
    Ok(())
}
