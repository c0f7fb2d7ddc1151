//! `cnmp.train`: the training loop with the `cnmp train` settings as
//! keywords, the GIL released while it runs, Ctrl-C and a callback.

use std::path::PathBuf;
use std::sync::Mutex;

use cnmp_train::{Augment, LrSchedule, StopReason, TrainOverrides};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::dataset::PyDataset;
use crate::errors::{self, value_error};
use crate::model::PyModel;

/// The keywords of `train(**options)`, as `cnmp train`'s flags in snake case.
const OPTIONS: [&str; 17] = [
    "precision",
    "batch",
    "targets",
    "obs_max",
    "lr",
    "schedule",
    "normalise",
    "augment",
    "obs_noise",
    "start_obs",
    "activation",
    "width",
    "validate_every",
    "patience",
    "thesis",
    "checkpoint",
    "checkpoint_every",
    "resume",
];

fn get<'py, T: FromPyObjectOwned<'py>>(
    v: &Bound<'py, PyAny>,
    key: &str,
    expected: &str,
) -> PyResult<T> {
    v.extract::<T>()
        .map_err(|_| value_error(format!("{key}: expected {expected}, got {}", repr(v))))
}

fn repr(v: &Bound<'_, PyAny>) -> String {
    v.repr().map_or_else(|_| "?".into(), |r| r.to_string())
}

/// `options` applied to `o`; the resume checkpoint, if one is named.
fn apply(o: &mut TrainOverrides, options: &Bound<'_, PyDict>) -> PyResult<Option<PathBuf>> {
    let mut resume = None;
    for (k, v) in options.iter() {
        let key: String = k.extract()?;
        if v.is_none() {
            continue;
        }
        match key.as_str() {
            "batch" => o.batch = Some(get(&v, &key, "an integer >= 1")?),
            "targets" => o.targets = Some(get(&v, &key, "an integer >= 1")?),
            "obs_max" => o.obs_max = Some(get(&v, &key, "an integer >= 1")?),
            "width" => o.width = Some(get(&v, &key, "an integer >= 1")?),
            "validate_every" => o.validate_every = Some(get(&v, &key, "an integer >= 1")?),
            "patience" => o.patience = Some(get(&v, &key, "an integer >= 0")?),
            "lr" => o.lr = Some(get(&v, &key, "a number")?),
            "activation" => {
                let s: String = get(&v, &key, "an activation name")?;
                o.activation = Some(
                    s.parse()
                        .map_err(|e| value_error(format!("activation: {e}")))?,
                );
            }
            "start_obs" => o.start_obs = Some(get(&v, &key, "a number in [0, 1]")?),
            "obs_noise" => {
                o.obs_noise = Some(match v.extract::<String>() {
                    Ok(s) => s
                        .parse()
                        .map_err(|e| value_error(format!("obs_noise: {e}")))?,
                    Err(_) => cnmp_train::ObsNoise::Fixed(get(&v, &key, "\"auto\" or a number")?),
                })
            }
            "checkpoint_every" => o.checkpoint_every = Some(get(&v, &key, "a number of seconds")?),
            "normalise" => o.normalise = Some(get(&v, &key, "True or False")?),
            "thesis" => o.thesis = get(&v, &key, "True or False")?,
            "schedule" => {
                let s: String = get(&v, &key, "`constant` or `cosine[:FINAL]`")?;
                o.schedule = Some(s.parse::<LrSchedule>().map_err(|e| match e {
                    cnmp_train::Error::InvalidSetting { reason, .. } => {
                        value_error(format!("schedule: {reason}"))
                    }
                    e => errors::train(e),
                })?);
            }
            "augment" => {
                let s: String = get(&v, &key, "none, convex[:F] or gaussian[:F[:SCALE]]")?;
                o.augment = Some(
                    s.parse::<Augment>()
                        .map_err(|e| value_error(format!("augment: {e}")))?,
                );
            }
            "checkpoint" => o.checkpoint = Some(get(&v, &key, "a path")?),
            "precision" => {
                let s: String = get(&v, &key, "\"f64\" or \"f32\"")?;
                o.precision = Some(s.parse().map_err(|e| match e {
                    cnmp_core::Error::InvalidConfig { reason, .. } => {
                        value_error(format!("precision: {reason}"))
                    }
                    e => errors::core(e),
                })?);
            }
            "resume" => resume = Some(get::<PathBuf>(&v, &key, "a path")?),
            _ => {
                return Err(PyTypeError::new_err(format!(
                    "train() got an unexpected keyword argument '{key}' (options: {})",
                    OPTIONS.join(", ")
                )))
            }
        }
    }
    Ok(resume)
}

/// Trains a CNMP on `dataset` and returns the model with the best
/// validation error seen.
///
/// variant: "both", "condition-only" or "query-only" (where the task
///     parameters enter the network).
/// steps, time_budget: the largest number of steps and of seconds (the
///     defaults: 1,000,000 steps, no time limit).
/// seed: initialisation and sampling seed (the same seed, the same model).
/// progress: show the `cnmp train` progress line on stderr (when it is a
///     terminal).
/// callback: called as callback(step, loss, valid_mse) at each validation.
/// options: every other `cnmp train` flag in snake case: batch, targets,
///     obs_max, lr, schedule, normalise, augment, obs_noise, start_obs,
///     activation ("relu", "silu", "gelu-tanh", "softplus" or "tanh"), width,
///     validate_every, patience, thesis, precision ("f64" or "f32"),
///     checkpoint, checkpoint_every, resume.
///
/// The GIL is released while training runs. Ctrl-C stops it within about
/// 0.1 s and raises KeyboardInterrupt; with `checkpoint`, the checkpoint
/// then holds the state at the interrupt.
#[pyfunction]
#[pyo3(signature = (dataset, variant="both", steps=None, time_budget=None, seed=0, progress=true, callback=None, **options))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn train(
    py: Python<'_>,
    dataset: &PyDataset,
    variant: &str,
    steps: Option<u64>,
    time_budget: Option<f64>,
    seed: u64,
    progress: bool,
    callback: Option<Py<PyAny>>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyModel> {
    let mut o = TrainOverrides {
        variant: Some(variant.parse().map_err(errors::core)?),
        steps,
        time_budget,
        seed: Some(seed),
        ..TrainOverrides::default()
    };
    let resume = match options {
        Some(opts) => apply(&mut o, opts)?,
        None => None,
    };
    let config = o.config().map_err(errors::train)?;
    let bar = if progress {
        ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {percent:>3}% {msg}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    let pending: Mutex<Option<PyErr>> = Mutex::new(None);
    let data = &dataset.inner;
    let result = py.detach(|| {
        let fail = |e: PyErr| {
            if let Ok(mut p) = pending.lock() {
                p.get_or_insert(e);
            }
        };
        let failed = || pending.lock().map_or(true, |p| p.is_some());
        let mut on_progress = |p: &cnmp_train::Progress<'_>| {
            bar.set_position((p.fraction * 1000.0) as u64);
            bar.set_message(p.message());
            if let Some(cb) = &callback {
                let r = Python::attach(|py| {
                    cb.call1(py, (p.step, p.loss, p.report.selection_mse()))
                        .map(drop)
                });
                if let Err(e) = r {
                    fail(e);
                }
            }
        };
        let mut interrupted = || {
            if let Err(e) = Python::attach(|py| py.check_signals()) {
                fail(e);
            }
            failed()
        };
        cnmp_train::train_with(
            data,
            &config,
            resume.as_deref(),
            &mut on_progress,
            &mut interrupted,
        )
    });
    bar.finish_and_clear();
    let report = result.map_err(errors::train)?;
    if let Some(e) = pending.into_inner().ok().flatten() {
        return Err(e);
    }
    if report.stop == StopReason::Interrupted {
        return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
            "training interrupted",
        ));
    }
    Ok(PyModel::new(report.model))
}
