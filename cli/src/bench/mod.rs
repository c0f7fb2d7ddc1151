//! `cnmp bench`: the benchmarks of crate `cnmp-bench` on real
//! demonstrations: `lasa` (the via-point generalisation benchmark,
//! `lasa.rs`) and `few-demos` (three demos and a start outside their
//! range, `few_demos.rs`). This module holds what both share: the
//! subcommands and the fold flags.

use cnmp_bench::{FoldConfig, Folds};

use crate::args::setting;
use crate::error::CliResult;

mod few_demos;
mod lasa;
mod poses;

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
    /// Leave one demo out on pose data (orientation groups): the held-out
    /// orientation error (geodesic angle, rad) per group and the other
    /// dimensions' RMSE, against Markley's mean and a ProMP.
    Poses(poses::Args),
}

pub(crate) fn run(a: Args) -> CliResult {
    match a.what {
        What::Lasa(a) => lasa::run(a),
        What::FewDemos(a) => few_demos::run(a),
        What::Poses(a) => poses::run(a),
    }
}

/// Which folds a benchmark runs and how: shared by `bench lasa` and
/// `bench few-demos`.
#[derive(clap::Args, Debug)]
struct FoldFlags {
    /// Held-out demos: `all`, or comma-separated demo indices (0, 1, ...).
    #[arg(long, default_value = "all", value_parser = setting::<Folds>("--folds"))]
    folds: Folds,
    /// Largest training time of each fold, in seconds [default: 10; with
    /// --steps, none: the step count alone, so that a run at a fixed step
    /// count is reproducible (a budget also paces the learning-rate
    /// schedule by the clock)].
    #[arg(long)]
    time_budget_per_fold: Option<f64>,
    /// Folds trained at once, one thread each (1 to 1024).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
}

impl FoldFlags {
    /// The time budget of each fold: the one given, else none with a step
    /// count given (`steps_given`), else 10 s.
    fn budget(&self, steps_given: bool) -> Option<f64> {
        match self.time_budget_per_fold {
            Some(b) => Some(b),
            None if steps_given => None,
            None => Some(10.0),
        }
    }

    /// The library's fold settings (checked with the benchmark's).
    fn config(&self, steps_given: bool) -> FoldConfig {
        FoldConfig {
            folds: self.folds.clone(),
            time_budget_per_fold: self.budget(steps_given),
            jobs: self.jobs,
        }
    }
}

/// How a run's start line names the per-fold budget.
fn budget_words(budget: Option<f64>) -> String {
    budget.map_or_else(|| "the step count alone".into(), |b| format!("{b} s"))
}
