//! `tangent`: the command line over the `ode` library (see `shared/spec/cli.md`).

mod plot;
mod scene_cmd;
mod solve_cmd;
mod study;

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
    Solve(Box<solve_cmd::SolveArgs>),
    /// Error, cost and stability studies.
    #[command(subcommand)]
    Study(study::Study),
    /// Particle scenes: run or check a scene file.
    #[command(subcommand)]
    Scene(scene_cmd::SceneCmd),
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
        Cmd::Solve(a) => solve_cmd::run(*a),
        Cmd::Methods { format } => methods(&format),
        Cmd::Study(s) => study::run(s),
        Cmd::Scene(s) => scene_cmd::run(s),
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
    }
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
        println!(
            "{}",
            serde_json::to_string_pretty(&rows).unwrap_or_default()
        );
        return Ok(());
    }
    println!(
        "{:<11} {:<38} {:>5} {:>4} {:>6}  {:<8} {:<8} {:<12} source",
        "name", "family", "order", "emb", "stages", "kind", "stepping", "system"
    );
    for i in infos {
        println!(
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
        );
    }
    Ok(())
}
