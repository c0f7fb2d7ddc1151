//! `cnmp`: the command line of the CNMP toolkit.
//!
//! Each subcommand lives in its own module with a clap `Args` struct and a
//! `run(Args) -> CliResult` function; `main` only dispatches and turns
//! errors into one line on stderr and an exit code (2: bad input, 1: a
//! failure while running).

use std::process::ExitCode;

use clap::error::{ContextKind, ContextValue};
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
    /// Draw the figure of a CSV the toolkit wrote (prediction, blend, plan, recording).
    Plot(plot::command::Args),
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
        Command::Plot(a) => plot::command::run(a),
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
    let see = usage_command(&e).map_or_else(|| "--help".to_string(), |c| format!("{c} --help"));
    if e.kind() == ErrorKind::MissingRequiredArgument {
        if let Some(ContextValue::Strings(missing)) = e.get(ContextKind::InvalidArg) {
            eprintln!("error: missing {} (see {see})", missing_list(missing));
            return ExitCode::from(2);
        }
    }
    let text = e.render().to_string();
    let first = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .unwrap_or("bad arguments");
    let first = first.strip_prefix("error: ").unwrap_or(first);
    eprintln!("error: {first} (see {see})");
    ExitCode::from(2)
}

/// The command a clap error's usage line is for (`cnmp train`, `cnmp robot
/// play`): its words up to the first argument.
fn usage_command(e: &clap::Error) -> Option<String> {
    let usage = match e.get(ContextKind::Usage)? {
        ContextValue::StyledStr(s) => s.to_string(),
        _ => return None,
    };
    let line = usage.lines().find(|l| !l.trim().is_empty())?.trim();
    let line = line.strip_prefix("Usage:").unwrap_or(line);
    let words: Vec<&str> = line
        .split_whitespace()
        .take_while(|w| !w.starts_with(['-', '<', '[']) && *w != "OPTIONS" && *w != "COMMAND")
        .collect();
    (!words.is_empty()).then(|| words.join(" "))
}

/// The missing arguments clap lists (`--out <OUT>`, a required group as
/// `<--dataset <DATASET>|--data <DATA>>`, a positional as `<FILE>`) as one
/// phrase: `--out and one of --dataset, --data`.
fn missing_list(missing: &[String]) -> String {
    let items: Vec<String> = missing.iter().map(|m| missing_item(m)).collect();
    match items.as_slice() {
        [] => "required arguments".to_string(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

/// One entry of [`missing_list`]: a flag without its value placeholder,
/// a positional by its name, a group as `one of A, B`.
fn missing_item(m: &str) -> String {
    let m = m.trim();
    // A group: `<A|B|...>` whose members contain flags.
    if let Some(inner) = m.strip_prefix('<').and_then(|r| r.strip_suffix('>')) {
        if inner.contains('|') {
            let members: Vec<String> = split_top(inner).iter().map(|a| missing_item(a)).collect();
            return format!("one of {}", members.join(", "));
        }
        // A positional argument `<FILE>`.
        return inner.to_string();
    }
    // A flag: its name, without `<VALUE>` or `...`.
    m.split_whitespace().next().unwrap_or(m).to_string()
}

/// Splits `a <X>|b <Y>` at the `|` outside angle brackets.
fn split_top(s: &str) -> Vec<&str> {
    let (mut depth, mut start, mut parts) = (0i32, 0, Vec::new());
    for (i, c) in s.char_indices() {
        match c {
            '<' => depth += 1,
            '>' => depth -= 1,
            '|' if depth == 0 => {
                parts.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&s[start..]);
    parts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_arguments_read_as_one_phrase() {
        let list = |v: &[&str]| missing_list(&v.iter().map(|s| s.to_string()).collect::<Vec<_>>());
        assert_eq!(
            list(&["--out <OUT>", "<--dataset <DATASET>|--data <DATA>>"]),
            "--out and one of --dataset, --data"
        );
        assert_eq!(
            list(&["--model <MODEL>", "--obs <OBS>", "--out <OUT>"]),
            "--model, --obs and --out"
        );
        assert_eq!(list(&["<FILE>"]), "FILE");
        assert_eq!(list(&["--cond <CONDS>..."]), "--cond");
    }
}
