//! `cnmp.train`: the training loop with the `cnmp train` settings as
//! keywords, the GIL released while it runs, Ctrl-C and a callback.

use std::path::PathBuf;
use std::sync::Mutex;

use cnmp_core::Variant;
use cnmp_train::{StopReason, TrainOverrides};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyString};

use crate::dataset::PyDataset;
use crate::errors::{value_error, Result};
use crate::model::PyModel;
use crate::wrap::Wrap;

/// The text form of a keyword's value, as the flag would be written: a
/// bool as `true`/`false`, a float in its shortest round-trip form
/// (`repr`), a path as the path, anything else as `str()` gives it; the
/// library parses it by the setting's own `FromStr`.
fn text_of(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(if b.is_true() { "true" } else { "false" }.into());
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(v.repr()?.to_string());
    }
    if let Ok(p) = v.extract::<PathBuf>() {
        if !v.is_instance_of::<PyString>() {
            return Ok(p.display().to_string());
        }
    }
    Ok(v.str()?.to_string())
}

/// `options` applied to `o` by name ([`TrainOverrides::set`], the
/// library's one list of training settings); the resume checkpoint, if one
/// is named.
pub(crate) fn apply(
    o: &mut TrainOverrides,
    options: &Bound<'_, PyDict>,
) -> Result<Option<PathBuf>> {
    let mut resume = None;
    for (k, v) in options.iter() {
        let key: String = k.extract()?;
        if v.is_none() {
            continue;
        }
        if key == "resume" {
            resume = Some(v.extract::<PathBuf>().map_err(|_| {
                value_error(format!(
                    "resume: expected a path, got {}",
                    v.repr().map_or_else(|_| "?".into(), |r| r.to_string())
                ))
            })?);
            continue;
        }
        match o.set(&key, &text_of(&v)?) {
            Err(cnmp_train::Error::UnknownSetting { .. }) => {
                let known: Vec<&str> = TrainOverrides::NAMES
                    .iter()
                    .copied()
                    .filter(|n| !EXPLICIT.contains(n))
                    .chain(["resume"])
                    .collect();
                return Err(PyTypeError::new_err(format!(
                    "train() got an unexpected keyword argument '{key}' (options: {})",
                    known.join(", ")
                ))
                .into());
            }
            r => r?,
        }
    }
    Ok(resume)
}

/// The settings `train` takes as named parameters rather than as options.
const EXPLICIT: [&str; 4] = ["variant", "steps", "time_budget", "seed"];

/// The names of `train`'s options (every training setting of the library
/// that is not a named parameter, and `resume`), for the stubs' test.
#[pyfunction]
pub(crate) fn train_options() -> Vec<&'static str> {
    TrainOverrides::NAMES
        .iter()
        .copied()
        .filter(|n| !EXPLICIT.contains(n))
        .chain(["resume"])
        .collect()
}

/// Trains a CNMP on `dataset` and returns the model with the best
/// validation error seen.
///
/// variant: "both", "condition-only" or "query-only" (where the task
///     parameters enter the network; default "both", or the checkpoint's
///     when resuming).
/// steps, time_budget: the largest number of steps and of seconds (the
///     defaults: 1,000,000 steps, no time limit).
/// seed: initialisation and sampling seed (the same seed, the same model).
/// progress: show the `cnmp train` progress line on stderr (when it is a
///     terminal).
/// callback: called as callback(step, loss, valid_mse) at each validation.
/// options: every other `cnmp train` flag in snake case: batch, targets,
///     obs_max, lr, schedule, normalise, augment, obs_noise, start_obs, width,
///     validate_every, patience, thesis, precision ("f64" or "f32"),
///     activation ("silu", the default, "relu", "gelu-tanh", "softplus",
///     "tanh"), phase_scale (the first layers' initial phase weights, a
///     number or "torch"), checkpoint, checkpoint_every, resume.
///
/// The GIL is released while training runs. Ctrl-C stops it within about
/// 0.1 s and raises KeyboardInterrupt; with `checkpoint`, the checkpoint
/// then holds the state at the interrupt.
#[pyfunction]
#[pyo3(signature = (dataset, variant=None, steps=None, time_budget=None, seed=0, progress=true, callback=None, **options))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn train(
    py: Python<'_>,
    dataset: &PyDataset,
    variant: Option<Wrap<Variant>>,
    steps: Option<u64>,
    time_budget: Option<f64>,
    seed: u64,
    progress: bool,
    callback: Option<Py<PyAny>>,
    options: Option<&Bound<'_, PyDict>>,
) -> Result<PyModel> {
    let mut o = TrainOverrides {
        // None: the default (`both`), or the checkpoint's when resuming.
        variant: variant.map(|v| v.0),
        steps,
        time_budget,
        seed: Some(seed),
        ..TrainOverrides::default()
    };
    let resume = match options {
        Some(opts) => apply(&mut o, opts)?,
        None => None,
    };
    // The library checks the settings once; a resumed run adopts the
    // checkpoint's network unless `width` or `variant` name one.
    let config = match &resume {
        Some(path) => o.config_resuming(path)?,
        None => o.config()?,
    };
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
    let report = result?;
    if let Some(e) = pending.into_inner().ok().flatten() {
        return Err(e.into());
    }
    if report.stop == StopReason::Interrupted {
        return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err("training interrupted").into());
    }
    Ok(PyModel::new(report.model))
}
