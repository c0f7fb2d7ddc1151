//! `cnmp eval`: the thesis table of a model on a dataset.

use std::path::PathBuf;

use cnmp_core::Cnmp;
use cnmp_train::evaluate;

use crate::args::DataSource;
use crate::error::CliResult;
use crate::report::print_table;

/// Evaluate a model: MSE, MAE and RMSE by demonstrated / interpolated and task parameter
/// (of the dimensions outside orientation groups), and for each orientation group the
/// mean and RMS geodesic angle in radians.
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

pub(crate) fn run(a: Args) -> CliResult {
    let model = Cnmp::load(&a.model)?;
    let dataset = a.data.load()?;
    let report = evaluate(&model, &dataset)?;
    if a.json {
        println!("{}", report.to_json());
    } else {
        print_table(&report);
    }
    Ok(())
}
