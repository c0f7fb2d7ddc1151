//! The training part of `cnmp demo`: each built-in set trained with the
//! defaults, its predictions, table and figure.

use std::path::Path;

use cnmp_core::{Batch, Cnmp, Predictor, Settings};
use cnmp_train::{evaluate, Dataset, EvalReport, TrainConfig};
use serde_json::{json, Value};

use super::Args;
use crate::error::CliResult;
use crate::util::{num, Table};

/// Trains one built-in set with the default settings and writes its files.
pub(super) fn one_dataset(name: &str, a: &Args) -> CliResult<(Cnmp, Dataset, Value)> {
    one_dataset_for(name, a, a.time_budget)
}

/// [`one_dataset`] for `seconds` of training.
pub(super) fn one_dataset_for(
    name: &str,
    a: &Args,
    seconds: f64,
) -> CliResult<(Cnmp, Dataset, Value)> {
    eprintln!("demo: training on `{name}` for {seconds} s");
    let data = Dataset::builtin(name)?;
    let config = TrainConfig {
        time_budget: Some(seconds),
        seed: a.seed,
        checkpoint: None,
        ..crate::train::default_config()
    };
    let report = crate::train::train_with_progress(&data, &config.check()?, None, a.quiet)?;
    let model = report.model;
    model.save(a.out.join(format!("{name}.cnmp")))?;
    let eval = evaluate(&model, &data)?;
    // The figure is `cnmp plot` of the CSV: one code path for both.
    let csv = a.out.join(format!("{name}_predictions.csv"));
    write_predictions(&model, &data, &csv)?;
    crate::plot::command::draw(
        &csv,
        &a.out.join(format!("{name}_predictions.png")),
        None,
        0,
        crate::plot::command::Dims::Auto,
    )?;
    write_eval(&eval, &a.out.join(format!("{name}_eval.json")))?;
    let summary = json!({
        "steps": report.steps,
        "seconds": report.seconds,
        "steps_per_s": report.steps_per_s,
        "best_valid_mse": report.best_valid_mse,
        "eval": eval.to_json(),
    });
    println!(
        "== {name}: {} steps in {:.1} s",
        report.steps, report.seconds
    );
    crate::report::print_table(&eval);
    Ok((model, data, summary))
}

/// Each demo predicted from its first point: `demo, validation, skill,
/// <tp>..., t, <dim>, <dim>_mean, <dim>_std`.
fn write_predictions(model: &Cnmp, data: &Dataset, path: &Path) -> CliResult {
    let pred = predict_demos(model, data)?;
    let mut header = vec![
        "demo".to_string(),
        "validation".to_string(),
        "skill".to_string(),
    ];
    header.extend(data.tp_names.iter().cloned());
    header.push("t".to_string());
    for n in &model.info().value_names {
        header.extend([n.clone(), format!("{n}_mean"), format!("{n}_std")]);
    }
    let mut table = Table::new(header);
    for (s, d) in data.demos.iter().enumerate() {
        for (i, q) in pred.set_range(s).enumerate() {
            let mut row = vec![
                d.name.clone(),
                d.validation.to_string(),
                d.skill.clone().unwrap_or_default(),
            ];
            row.extend(d.tp.iter().map(|v| num(*v)));
            row.push(num(d.phase[i]));
            for k in 0..data.d_y() {
                row.extend([num(d.row(i)[k]), num(pred.mean(q)[k]), num(pred.std(q)[k])]);
            }
            table.push(row);
        }
    }
    Ok(table.write(path)?)
}

fn predict_demos(model: &Cnmp, data: &Dataset) -> CliResult<cnmp_core::Prediction> {
    let mut batch = Batch::new(data.d_tp(), data.d_y());
    for d in &data.demos {
        batch.push_trajectory([(d.phase[0], d.row(0))], &d.tp, &d.phase)?;
    }
    Ok(model.predict(&batch)?)
}

pub(super) fn write_eval(eval: &EvalReport, path: &Path) -> CliResult {
    let text = serde_json::to_string_pretty(&eval.to_json()).expect("json");
    cnmp_core::write_atomic(path, text.as_bytes())?;
    Ok(())
}
