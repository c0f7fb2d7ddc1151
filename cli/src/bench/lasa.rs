//! `cnmp bench lasa`: the via-point generalisation benchmark on real
//! demonstrations (`cnmp_bench::lasa`). This module only turns flags into
//! settings and results into a table or JSON.

use std::path::PathBuf;

use cnmp_bench::lasa::{self, BenchConfig, FoldResult};
use cnmp_core::{PassThroughSetting, Settings};

use super::FoldFlags;
use crate::args::{setting, TrainFlags};
use crate::error::CliResult;

#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// A folder of shape folders, each holding one CSV demo per file (t,x,y).
    #[arg(long)]
    data: PathBuf,
    #[command(flatten)]
    folds: FoldFlags,
    /// How the conditioned mean meets the via-points: bent through them with a Gaussian kernel of this length (phase units), `auto` (the length the model recorded at training), or `off` (or 0: the model alone).
    #[arg(long, default_value = "0.1", allow_negative_numbers = true, value_parser = setting::<PassThroughSetting>("--pass-through"))]
    pass_through: PassThroughSetting,
    #[command(flatten)]
    flags: TrainFlags,
    /// Print a JSON summary as the last stdout line.
    #[arg(long)]
    json: bool,
}

pub(super) fn run(a: Args) -> CliResult {
    // Every setting is checked (once, by the library) before any data loads.
    let config = BenchConfig {
        train: a.flags.overrides().unchecked(),
        pass_through: a.pass_through,
        folds: a.folds.config(a.flags.steps_given()),
    }
    .check()?;
    let (budget, jobs) = (
        super::budget_words(a.folds.budget(a.flags.steps_given())),
        a.folds.jobs,
    );
    let shapes = lasa::load_shapes(&a.data)?;
    // A fold no shape has is refused before the run is reported.
    config.folds.check_shapes(&shapes, "shape")?;
    eprintln!(
        "{} shapes, {} per fold, {} job(s)",
        shapes.len(),
        budget,
        jobs
    );
    let done = |f: &FoldResult, k: usize, n: usize| eprintln!("[{k}/{n}] {f}");
    let results = cnmp_bench::run(&shapes, &config, &done)?;
    let overall = lasa::summarise(&results);
    let mut rows = Vec::new();
    for s in &shapes {
        let sum = lasa::summarise(results.iter().filter(|r| r.shape == s.name));
        rows.push((s.name.clone(), sum));
    }
    if a.json {
        let names: Vec<String> = shapes.iter().map(|s| s.name.clone()).collect();
        println!("{}", cnmp_bench::lasa_json(&names, &results));
    } else {
        println!(
            "{:<20} {:>8} {:>9} {:>8} {:>9} {:>8} | model alone: {:>8} {:>9} {:>8} {:>8}",
            "shape",
            "start",
            "start_mid",
            "three",
            "mean_demo",
            "via_max",
            "start",
            "start_mid",
            "three",
            "via_max"
        );
        rows.push(("all".into(), overall));
        for (name, s) in &rows {
            println!(
                "{:<20} {:>8.3} {:>9.3} {:>8.3} {:>9.3} {:>8.3} | {:>20.3} {:>9.3} {:>8.3} {:>8.3}",
                name,
                s.rmse[0],
                s.rmse[1],
                s.rmse[2],
                s.mean_demo,
                s.via_error_max,
                s.raw_rmse[0],
                s.raw_rmse[1],
                s.raw_rmse[2],
                s.raw_via_error_max
            );
        }
        println!();
        println!(
            "{:<20} {:>8} {:>9} {:>8} | CNMP / ProMP: {:>6} {:>9} {:>6} | 2-std coverage: {:>6} {:>9} {:>6}",
            "ProMP (20, ycov 1)",
            "start",
            "start_mid",
            "three",
            "start",
            "start_mid",
            "three",
            "start",
            "start_mid",
            "three"
        );
        for (name, s) in &rows {
            println!(
                "{:<20} {:>8.3} {:>9.3} {:>8.3} | {:>20.3} {:>9.3} {:>6.3} | {:>22.3} {:>9.3} {:>6.3}",
                name,
                s.promp[0],
                s.promp[1],
                s.promp[2],
                s.ratio_to_promp[0],
                s.ratio_to_promp[1],
                s.ratio_to_promp[2],
                s.coverage_2std[0],
                s.coverage_2std[1],
                s.coverage_2std[2]
            );
        }
        println!();
        println!(
            "{:<20} {:>8} {:>9} {:>8} | largest jerk / demo's: {:>6} {:>9} {:>6}",
            "largest v-jump/demo", "start", "start_mid", "three", "start", "start_mid", "three"
        );
        for (name, s) in &rows {
            let m = &s.smoothness_max;
            println!(
                "{:<20} {:>8.2} {:>9.2} {:>8.2} | {:>29.2} {:>9.2} {:>6.2}",
                name,
                m[0].velocity_jump_ratio,
                m[1].velocity_jump_ratio,
                m[2].velocity_jump_ratio,
                m[0].jerk_ratio,
                m[1].jerk_ratio,
                m[2].jerk_ratio
            );
        }
    }
    Ok(())
}
