//! `cnmp eval`: the thesis table of a model on a dataset.

use std::path::PathBuf;

use cnmp_core::Cnmp;
use cnmp_train::{evaluate, EvalReport};
use serde_json::Value;

use crate::error::CliResult;
use crate::train::DataSource;

/// Evaluate a model: MSE, MAE and RMSE by demonstrated / interpolated and task parameter.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Model file.
    #[arg(long)]
    model: PathBuf,
    #[command(flatten)]
    data: DataSource,
    /// Print the table as one JSON line.
    #[arg(long)]
    json: bool,
}

/// `{"demonstrated": {"<tp>": {...}}, "interpolated": {...}}`.
pub(crate) fn report_json(r: &EvalReport) -> Value {
    r.to_json()
}

/// The table in text, on stdout.
pub(crate) fn print_table(r: &EvalReport) {
    println!(
        "{:<14} {:<12} {:>6} {:>11} {:>11} {:>11}",
        "kind", "tp", "demos", "MSE", "MAE", "RMSE"
    );
    for (kind, groups) in [
        ("demonstrated", &r.demonstrated),
        ("interpolated", &r.interpolated),
    ] {
        for g in groups {
            println!(
                "{:<14} {:<12} {:>6} {:>11.3e} {:>11.3e} {:>11.3e}",
                kind, g.tp, g.demos, g.metrics.mse, g.metrics.mae, g.metrics.rmse
            );
        }
    }
}

pub(crate) fn run(a: Args) -> CliResult {
    let model = Cnmp::load(&a.model)?;
    let dataset = a.data.load()?;
    let report = evaluate(&model, &dataset)?;
    if a.json {
        println!("{}", report_json(&report));
    } else {
        print_table(&report);
    }
    Ok(())
}
