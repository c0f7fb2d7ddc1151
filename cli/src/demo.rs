//! `cnmp demo`: the main job on built-in data. Trains on `updown` and
//! `three-skills`, writes predictions, the thesis tables and figures.

use std::path::{Path, PathBuf};

use cnmp_core::{Batch, Cnmp, Predictor};
use cnmp_train::{evaluate, Dataset, EvalReport, TrainConfig};
use serde_json::{json, Value};

use crate::error::{io_err, CliResult};
use crate::plot::{line_panels, Series, PALETTE};
use crate::util::{num, Table};

/// Run the main job on built-in data: train, predict, evaluate, draw.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Folder for every file the demo writes.
    #[arg(long, default_value = "demo-out")]
    out: PathBuf,
    /// Training seconds per built-in dataset.
    #[arg(long, default_value_t = 40.0)]
    time_budget: f64,
    /// Seed of every training run.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A folder of LASA-style shape folders: the first shape is drawn with demo 0 held out (skipped when the folder does not exist).
    #[arg(long, default_value = "data/lasa")]
    lasa: PathBuf,
    /// Training seconds of the LASA fold.
    #[arg(long, default_value_t = 10.0)]
    lasa_time_budget: f64,
    /// No progress bars.
    #[arg(long, short)]
    quiet: bool,
}

/// Trains one built-in set with the default settings and writes its files.
fn one_dataset(name: &str, a: &Args) -> CliResult<(Cnmp, Dataset, Value)> {
    eprintln!("demo: training on `{name}` for {} s", a.time_budget);
    let data = Dataset::builtin(name)?;
    let config = TrainConfig {
        time_budget: Some(a.time_budget),
        seed: a.seed,
        checkpoint: None,
        ..crate::train::default_config()
    };
    let report = crate::train::train_with_progress(&data, &config, None, a.quiet)?;
    let model = report.model;
    model.save(a.out.join(format!("{name}.cnmp")))?;
    let eval = evaluate(&model, &data)?;
    write_predictions(
        &model,
        &data,
        &a.out.join(format!("{name}_predictions.csv")),
    )?;
    plot_predictions(
        &model,
        &data,
        &a.out.join(format!("{name}_predictions.png")),
        name,
    )?;
    write_eval(&eval, &a.out.join(format!("{name}_eval.json")))?;
    let summary = json!({
        "steps": report.steps,
        "seconds": report.seconds,
        "steps_per_s": report.steps_per_s,
        "best_valid_mse": report.best_valid_mse,
        "eval": crate::eval::report_json(&eval),
    });
    println!(
        "== {name}: {} steps in {:.1} s",
        report.steps, report.seconds
    );
    crate::eval::print_table(&eval);
    Ok((model, data, summary))
}

/// Each demo predicted from its first point: `demo, validation, t, <dim>, <dim>_mean, <dim>_std`.
fn write_predictions(model: &Cnmp, data: &Dataset, path: &Path) -> CliResult {
    let pred = predict_demos(model, data)?;
    let mut header = vec![
        "demo".to_string(),
        "validation".to_string(),
        "t".to_string(),
    ];
    for n in &model.info().value_names {
        header.extend([n.clone(), format!("{n}_mean"), format!("{n}_std")]);
    }
    let mut table = Table::new(header);
    for (s, d) in data.demos.iter().enumerate() {
        for (i, q) in pred.set_range(s).enumerate() {
            let mut row = vec![d.name.clone(), d.validation.to_string(), num(d.phase[i])];
            for k in 0..data.d_y() {
                row.extend([num(d.row(i)[k]), num(pred.mean(q)[k]), num(pred.std(q)[k])]);
            }
            table.push(row);
        }
    }
    table.write(path)
}

fn predict_demos(model: &Cnmp, data: &Dataset) -> CliResult<cnmp_core::Prediction> {
    let mut batch = Batch::new(data.d_tp(), data.d_y());
    for d in &data.demos {
        batch.begin_set();
        batch.observe(d.phase[0], &d.tp, d.row(0))?;
        for &t in &d.phase {
            batch.query(t, &d.tp)?;
        }
    }
    Ok(model.predict(&batch)?)
}

/// Demonstrations (dashed) and predictions from their first point (solid, ±2 std band),
/// training demos left, validation demos right; first value dimension.
fn plot_predictions(model: &Cnmp, data: &Dataset, path: &Path, name: &str) -> CliResult {
    let pred = predict_demos(model, data)?;
    let dim = &model.info().value_names[0];
    let mut panels = Vec::new();
    for (title, validation) in [("demonstrated", false), ("interpolated", true)] {
        let mut series = Vec::new();
        for (s, d) in data
            .demos
            .iter()
            .enumerate()
            .filter(|(_, d)| d.validation == validation)
        {
            let color = PALETTE[s % PALETTE.len()];
            let range = pred.set_range(s);
            let mean: Vec<(f64, f64)> = range
                .clone()
                .zip(&d.phase)
                .map(|(q, &t)| (t, pred.mean(q)[0]))
                .collect();
            let band: Vec<f64> = range.map(|q| 2.0 * pred.std(q)[0]).collect();
            let truth: Vec<(f64, f64)> = d
                .phase
                .iter()
                .enumerate()
                .map(|(i, &t)| (t, d.row(i)[0]))
                .collect();
            let tp = cnmp_train::tp_label(&d.tp);
            series.push(Series {
                band: Some(band),
                ..Series::line(format!("CNMP tp {tp}"), mean, color)
            });
            series.push(Series {
                dashed: true,
                ..Series::line("", truth, color)
            });
            series.push(Series {
                markers: true,
                ..Series::line("", vec![(d.phase[0], d.row(0)[0])], color)
            });
        }
        panels.push((
            format!("{name}: {title}"),
            "phase t".to_string(),
            dim.clone(),
            series,
        ));
    }
    line_panels(path, &panels, (640, 480))
}

fn write_eval(eval: &EvalReport, path: &Path) -> CliResult {
    let text = serde_json::to_string_pretty(&crate::eval::report_json(eval)).expect("json");
    cnmp_core::write_atomic(path, text.as_bytes())?;
    Ok(())
}

pub(crate) fn run(a: Args) -> CliResult {
    std::fs::create_dir_all(&a.out).map_err(io_err(&a.out))?;
    // The folder must take files before minutes of training go into it.
    cnmp_core::check_writable(&a.out.join("summary.json"))?;
    let (updown_model, _, updown) = one_dataset("updown", &a)?;
    let (_, _, three) = one_dataset("three-skills", &a)?;
    let (arms_model, _, arms) = one_dataset("two-arms", &a)?;
    eprintln!("demo: blending up and down");
    let blend = crate::blend_cmd::demo(&updown_model, &a.out)?;
    eprintln!("demo: concatenating up and down");
    let plan = crate::plan_cmd::demo(&updown_model, &a.out)?;
    eprintln!("demo: planning the two-arm example");
    let arms_plan = crate::plan_cmd::two_arms_demo(&arms_model, &a.out)?;
    let lasa = if a.lasa.is_dir() {
        eprintln!(
            "demo: LASA from {} ({} s of training)",
            a.lasa.display(),
            a.lasa_time_budget
        );
        let config = cnmp_train::lasa::BenchConfig {
            train: TrainConfig {
                time_budget: Some(a.lasa_time_budget),
                seed: a.seed,
                checkpoint: None,
                ..crate::train::default_config()
            },
            pass_through: Some(cnmp_train::lasa::DEFAULT_PASS_THROUGH),
        };
        crate::lasa_demo::demo(&a.lasa, 0, &config, &a.out)?
    } else {
        eprintln!(
            "demo: no LASA figure ({} is not a folder; give --lasa DIR)",
            a.lasa.display()
        );
        Value::Null
    };
    let summary = json!({
        "lasa": lasa,
        "updown": updown,
        "three-skills": three,
        "two-arms": arms,
        "blend": blend,
        "plan": plan,
        "two-arms-plan": arms_plan,
    });
    let path = a.out.join("summary.json");
    cnmp_core::write_atomic(
        &path,
        serde_json::to_string_pretty(&summary)
            .expect("json")
            .as_bytes(),
    )?;
    println!("demo: wrote {}", a.out.display());
    Ok(())
}
