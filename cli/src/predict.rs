//! `cnmp predict`: a trajectory from observations.

use std::path::PathBuf;

use cnmp_core::{Batch, Cnmp};

use crate::args::setting;
use crate::error::{CliError, CliResult};
use crate::util::{num, parse_f64_list, Table};

/// Predict a trajectory conditioned on observations.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Model file written by `cnmp train`.
    #[arg(long)]
    model: PathBuf,
    /// Observations `t,v1,v2,...;t,v1,...`: phase in [0, 1], then one value
    /// per output dimension in the data's units.
    #[arg(long)]
    obs: String,
    /// Task parameters for the whole prediction (where the model's variant
    /// takes them): numbers `a,b,...` or the name of a skill stored in the
    /// model (`up`), as in `cnmp blend --cond`.
    #[arg(long, default_value = "")]
    tp: String,
    /// Number of evenly spaced phases to predict, from 0 to 1 (2 to 1000000).
    #[arg(long, default_value_t = 200)]
    steps: usize,
    /// Output CSV: `t`, then `<dim>_mean`, `<dim>_std` per dimension.
    #[arg(long)]
    out: PathBuf,
    /// How the mean meets the observations: `auto` bends it through every
    /// observation with a Gaussian kernel of the length training chose from
    /// the demos (recorded in the model; 0.1 for models that record none),
    /// a number (phase units, for example 0.3) uses that length, `off` or 0
    /// gives the model as it is.
    #[arg(long, default_value = "auto", allow_negative_numbers = true, value_parser = setting::<cnmp_core::PassThroughSetting>("--pass-through"))]
    pass_through: cnmp_core::PassThroughSetting,
    #[command(flatten)]
    format: crate::recorder_out::OutputFormat,
}

/// Parses `t,v1,...;t,v1,...` into (t, values) pairs for a model with `d_y` values.
pub(crate) fn parse_obs(s: &str, d_y: usize) -> CliResult<Vec<(f64, Vec<f64>)>> {
    s.split(';')
        .filter(|p| !p.trim().is_empty())
        .enumerate()
        .map(|(i, part)| {
            let v = parse_f64_list(part, &format!("--obs observation {}", i + 1))?;
            if v.len() != d_y + 1 {
                return Err(CliError::input(format!(
                    "--obs observation {}: {} numbers, expected {} (t and {d_y} values)",
                    i + 1,
                    v.len(),
                    d_y + 1
                )));
            }
            cnmp_core::check_phase(v[0])
                .map_err(|e| CliError::input(format!("--obs observation {}: {e}", i + 1)))?;
            Ok((v[0], v[1..].to_vec()))
        })
        .collect()
}

/// Checks a task-parameter vector against the model.
pub(crate) fn check_tp(model: &Cnmp, tp: &[f64], flag: &str) -> CliResult {
    match cnmp_core::count_mismatch(tp.len(), "task parameters", &model.info().tp_names) {
        Some(m) => Err(CliError::input(format!("{flag}: {m}"))),
        None => Ok(()),
    }
}

pub(crate) fn run(a: Args) -> CliResult {
    let model = Cnmp::load(&a.model)?;
    // Data rows: four numbers per orientation group.
    let d_y = model.d_data();
    let obs = parse_obs(&a.obs, d_y)?;
    if obs.is_empty() {
        return Err(CliError::input("--obs: at least one observation is needed"));
    }
    let tp = cnmp_core::resolve_tp(model.info(), &a.tp, "--tp")?;
    check_tp(&model, &tp, "--tp")?;
    let ts = crate::args::phases(a.steps)?;
    let mut batch = Batch::new(tp.len(), d_y);
    batch.push_trajectory(obs.iter().map(|(t, y)| (*t, y.as_slice())), &tp, &ts)?;
    let pred = a.pass_through.predict(&model, &batch)?;
    if a.format.is_recorder() {
        return a
            .format
            .write_recorder(&a.out, &ts, &model.info().value_names, &pred.mean);
    }
    let mut table =
        Table::new([vec!["t".to_string()], crate::report::value_header(&model)].concat());
    for (i, &t) in ts.iter().enumerate() {
        let mut row = vec![num(t)];
        for k in 0..d_y {
            row.push(num(pred.mean(i)[k]));
            row.push(num(pred.std(i)[k]));
        }
        table.push(row);
    }
    Ok(table.write(&a.out)?)
}
