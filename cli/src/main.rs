//! `cnmp`: the command line of the CNMP toolkit.
//!
//! Each subcommand lives in its own module with a clap `Args` struct and a
//! `run(Args) -> CliResult` function; `main` only dispatches and turns
//! errors into one line on stderr and an exit code (2: bad input, 1: a
//! failure while running).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod args;
mod bench;
mod blend_cmd;
mod demo;
mod error;
mod eval;
mod plan_cmd;
mod plot;
mod predict;
mod recorder_out;
mod report;
mod robot;
mod train;
mod util;

/// Robot skill synthesis with Conditional Neural Movement Primitives.
#[derive(Parser, Debug)]
#[command(name = "cnmp", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Train a model on a built-in dataset or a folder of CSV demos.
    Train(train::Args),
    /// Predict a trajectory from observations with a trained model.
    Predict(predict::Args),
    /// Evaluate a model: the thesis table of MSE, MAE and RMSE.
    Eval(eval::Args),
    /// The main job on built-in data: train, predict, evaluate and draw figures.
    Demo(demo::Args),
    /// Chain skills from a start state to a goal: a search tree with pruning.
    Plan(plan_cmd::Args),
    /// Blend skills through conditions by shifting the task parameters in time.
    Blend(blend_cmd::Args),
    /// Check, convert (FK/IK), play and record robot trajectories.
    Robot(robot::Args),
    /// Draw figures of trajectories.
    Plot(plot::robot::Args),
    /// Benchmarks on real demonstrations (LASA via-point generalisation, few demos).
    Bench(bench::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_error(e),
    };
    let result = match cli.command {
        Command::Train(a) => train::run(a),
        Command::Predict(a) => predict::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Demo(a) => demo::run(a),
        Command::Plan(a) => plan_cmd::run(a),
        Command::Blend(a) => blend_cmd::run(a),
        Command::Robot(a) => robot::run(a),
        Command::Plot(a) => plot::robot::run(a),
        Command::Bench(a) => bench::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", e.message);
            ExitCode::from(e.code)
        }
    }
}

/// Help and version print as clap prints them; every other argument error
/// is one line on stderr with exit code 2. A value that its type refused
/// (an [`args::FlagError`] from a value parser) prints as the library and
/// the flag word it, the same line as any other bad input.
fn clap_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit();
    }
    let refused = std::error::Error::source(&e).and_then(|s| s.downcast_ref::<args::FlagError>());
    if let (ErrorKind::ValueValidation, Some(flag)) = (e.kind(), refused) {
        eprintln!("error: {flag}");
        return ExitCode::from(2);
    }
    let text = e.render().to_string();
    let first = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .unwrap_or("bad arguments");
    let first = first.strip_prefix("error: ").unwrap_or(first);
    eprintln!("error: {first} (see --help)");
    ExitCode::from(2)
}
