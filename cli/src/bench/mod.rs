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
    #[arg(long, default_value = "all", value_parser = setting::<Folds>("--folds"))]
    folds: Folds,
    /// Largest training time of each fold, in seconds.
    #[arg(long, default_value_t = 10.0)]
    time_budget_per_fold: f64,
    /// Folds trained at once, one thread each (1 to 1024).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
}

impl FoldFlags {
    /// The library's fold settings (checked with the benchmark's).
    fn config(&self) -> FoldConfig {
        FoldConfig {
            folds: self.folds.clone(),
            time_budget_per_fold: Some(self.time_budget_per_fold),
            jobs: self.jobs,
        }
    }
}
