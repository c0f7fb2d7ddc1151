//! `cnmp bench`: the benchmarks of crate `cnmp-bench` on real
//! demonstrations: `lasa` (the via-point generalisation benchmark,
//! `lasa.rs`) and `few-demos` (three demos and a start outside their
//! range, `few_demos.rs`). This module holds what both share: the
//! subcommands and the fold flags.

use cnmp_bench::lasa::Shape;

use crate::error::{CliError, CliResult};

mod few_demos;
mod lasa;

/// Benchmarks on real data.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand, Debug)]
enum What {
    /// Leave-one-demo-out via-point generalisation on LASA-style shape folders.
    Lasa(lasa::Args),
    /// Three demos, leave one out, the held-out start moved outside the
    /// others' range: LASA shapes (--data) and a synthetic 7-joint set.
    FewDemos(few_demos::Args),
}

pub(crate) fn run(a: Args) -> CliResult {
    match a.what {
        What::Lasa(a) => lasa::run(a),
        What::FewDemos(a) => few_demos::run(a),
    }
}

/// Which folds a benchmark runs and how: shared by `bench lasa` and
/// `bench few-demos`.
#[derive(clap::Args, Debug)]
struct FoldFlags {
    /// Held-out demos: `all`, or comma-separated demo indices (0, 1, ...).
    #[arg(long, default_value = "all")]
    folds: String,
    /// Largest training time of each fold, in seconds.
    #[arg(long, default_value_t = 10.0)]
    time_budget_per_fold: f64,
    /// Folds trained at once, one thread each (1 to 1024).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
}

impl FoldFlags {
    /// The held-out demos asked for (`None`: all), once the time budget
    /// and the number of jobs are checked too.
    fn check(&self) -> CliResult<Option<Vec<usize>>> {
        let folds = parse_folds(&self.folds)?;
        if !(self.time_budget_per_fold > 0.0 && self.time_budget_per_fold.is_finite()) {
            return Err(CliError::input(
                "--time-budget-per-fold: must be positive seconds",
            ));
        }
        if !(1..=1024).contains(&self.jobs) {
            return Err(CliError::input(
                "--jobs: must be 1..=1024 (one thread each)",
            ));
        }
        Ok(folds)
    }
}

/// Checks that every fold of `--folds` names a demo of every shape (or
/// set, as `kind` says).
fn check_folds(folds: &[usize], shapes: &[Shape], kind: &str) -> CliResult {
    for s in shapes {
        if let Some(h) = folds.iter().find(|&&h| h >= s.data.demos.len()) {
            return Err(CliError::input(format!(
                "--folds: {kind} `{}` has {} demos, there is no demo {h}",
                s.name,
                s.data.demos.len()
            )));
        }
    }
    Ok(())
}

fn parse_folds(s: &str) -> CliResult<Option<Vec<usize>>> {
    if s == "all" {
        return Ok(None);
    }
    s.split(',')
        .map(|p| {
            p.trim().parse::<usize>().map_err(|_| {
                CliError::input(format!(
                    "--folds: `{p}` is not a demo index (give `all` or indices such as 0,3)"
                ))
            })
        })
        .collect::<CliResult<Vec<_>>>()
        .map(Some)
}
