//! `cnmp bench few-demos`: three demos per task, leave one out, the
//! held-out demo's start moved outside the others' range, the prediction
//! conditioned on that start (`cnmp_bench::few_demos`). This module only
//! turns flags into settings and results into a table or JSON.

use std::path::PathBuf;

use cnmp_bench::few_demos::{self, FewConfig, FewFold, FewSummary};
use cnmp_core::Settings;

use super::FoldFlags;
use crate::args::setting;
use crate::args::TrainFlags;
use crate::error::{CliError, CliResult};

/// Few demonstrations and a start outside their range.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// A folder of LASA-style shape folders (CSV demos `t,x,y`); the first
    /// 3 demos of each shape are a set. Without it only the synthetic set runs.
    #[arg(long)]
    data: Option<PathBuf>,
    /// Leave out the synthetic 7-joint set (then --data is needed).
    #[arg(long)]
    no_synthetic: bool,
    /// Seed of the synthetic set.
    #[arg(long, default_value_t = 0)]
    synthetic_seed: u64,
    #[command(flatten)]
    folds: FoldFlags,
    /// How far outside the training starts' bounding box the held-out start
    /// is moved, as a fraction of each dimension's range over the training demos.
    #[arg(long, default_value_t = few_demos::MARGIN, allow_negative_numbers = true)]
    margin: f64,
    /// How the CNMP's prediction meets the start: `auto` (the length the
    /// model recorded at training), a kernel length, or `off`.
    #[arg(long, default_value = "auto", allow_negative_numbers = true, value_parser = setting::<cnmp_core::PassThroughSetting>("--pass-through"))]
    pass_through: cnmp_core::PassThroughSetting,
    #[command(flatten)]
    flags: TrainFlags,
    /// Print a JSON summary as the last stdout line.
    #[arg(long)]
    json: bool,
}

pub(super) fn run(a: Args) -> CliResult {
    // Every setting is checked (once, by the library) before any data loads.
    let config = FewConfig {
        train: a.flags.overrides().unchecked(),
        margin: a.margin,
        pass_through: a.pass_through,
        folds: a.folds.config(a.flags.steps_given()),
    }
    .check()?;
    if a.no_synthetic && a.data.is_none() {
        return Err(CliError::input(
            "--no-synthetic: nothing left to run; give --data DIR as well",
        ));
    }
    let (budget, jobs) = (
        super::budget_words(a.folds.budget(a.flags.steps_given())),
        a.folds.jobs,
    );
    let mut sets = match &a.data {
        Some(dir) => few_demos::lasa_sets(dir)?,
        None => Vec::new(),
    };
    if !a.no_synthetic {
        sets.push(few_demos::synthetic(a.synthetic_seed));
    }
    // A fold no set has is refused before the run is reported.
    config.folds.check_shapes(&sets, "set")?;
    eprintln!(
        "{} set(s) of {} demos, {} per fold, {} job(s), pass-through {}",
        sets.len(),
        few_demos::DEMOS,
        budget,
        jobs,
        config.pass_through
    );
    let done = |f: &FewFold, k: usize, n: usize| eprintln!("[{k}/{n}] {f}");
    let results = cnmp_bench::run(&sets, &config, &done)?;
    let overall = few_demos::summarise(&results);
    let per_set: Vec<(String, FewSummary)> = sets
        .iter()
        .map(|s| {
            let sum = few_demos::summarise(results.iter().filter(|r| r.set == s.name));
            (s.name.clone(), sum)
        })
        .collect();
    if a.json {
        let names: Vec<String> = sets.iter().map(|s| s.name.clone()).collect();
        println!("{}", cnmp_bench::few_demos_json(&names, &results, &config));
        return Ok(());
    }
    println!(
        "{:<20} {:>4} {:>10} {:>9} {:>11} {:>10} {:>10} {:>11} {:>8} {:>8}",
        "set",
        "demo",
        "cnmp",
        "start_err",
        "model_alone",
        "mean_demo",
        "promp",
        "promp_start",
        "length",
        "steps"
    );
    for f in &results {
        println!(
            "{:<20} {:>4} {:>10.4} {:>9.1e} {:>11.4} {:>10.4} {:>10.4} {:>11.1e} {:>8} {:>8}",
            f.set,
            f.held_out,
            f.rmse,
            f.start_error,
            f.raw_rmse,
            f.mean_demo,
            f.promp,
            f.promp_start_error,
            cnmp_bench::length_words(f.length),
            f.steps
        );
    }
    println!();
    println!(
        "{:<20} {:>5} {:>10} {:>9} {:>11} {:>10} {:>10} {:>10} {:>11} {:>7} {:>6}",
        "set",
        "folds",
        "cnmp",
        "start_max",
        "model_alone",
        "mean_demo",
        "promp",
        "worst/mean",
        "worst/promp",
        "beats",
        "target"
    );
    let mut rows = per_set;
    rows.push(("all".into(), overall));
    for (name, s) in &rows {
        println!(
            "{:<20} {:>5} {:>10.4} {:>9.1e} {:>11.4} {:>10.4} {:>10.4} {:>10.3} {:>11.3} {:>7} {:>6}",
            name,
            s.folds,
            s.rmse,
            s.start_error_max,
            s.raw_rmse,
            s.mean_demo,
            s.promp,
            s.worst_ratio_to_mean_demo,
            s.worst_ratio_to_promp,
            format!("{}/{}", s.folds_beating_both, s.folds),
            if s.target_met { "met" } else { "missed" }
        );
    }
    Ok(())
}
