//! `cnmp.blend`: a trajectory through conditions of several skills.

use blend::{BlendConfig, Blender, PathKind, ScheduleKind, Search, Window};
use cnmp_core::{Observation, Predictor};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{to_matrix, vector};
use crate::errors::{self, value_error};
use crate::model::{pass_through, task_parameters, PyModel};

fn setting<T: std::str::FromStr<Err = blend::Error>>(s: &str, what: &str) -> PyResult<T> {
    s.parse().map_err(|e| match e {
        blend::Error::InvalidSetting { reason, .. } => value_error(format!("{what}: {reason}")),
        e => value_error(format!("{what}: {e}")),
    })
}

fn condition(model: &PyModel, c: &Bound<'_, PyAny>, i: usize) -> PyResult<Observation> {
    let what = format!("conditions[{i}]");
    let d = c
        .cast::<PyDict>()
        .map_err(|_| value_error(format!("{what}: expected a dict with t, tp and y")))?;
    for k in d.keys() {
        let k: String = k.extract()?;
        if !matches!(k.as_str(), "t" | "tp" | "y") {
            return Err(value_error(format!(
                "{what}: unknown key `{k}` (expected t, tp and y)"
            )));
        }
    }
    let t: f64 = d
        .get_item("t")?
        .ok_or_else(|| value_error(format!("{what}: `t` is missing")))?
        .extract()
        .map_err(|_| value_error(format!("{what}: t must be a number")))?;
    if !(0.0..=1.0).contains(&t) {
        return Err(value_error(format!(
            "{what}: phase t={t} is outside [0, 1]"
        )));
    }
    let m = &model.inner;
    let tp_item = d.get_item("tp")?;
    if tp_item.is_none() && m.d_tp() > 0 {
        return Err(value_error(format!(
            "{what}: `tp` is missing (the model has {} task parameters: {})",
            m.d_tp(),
            m.info().tp_names.join(", ")
        )));
    }
    let tp = task_parameters(m, tp_item.as_ref(), &format!("{what} tp"))?;
    let y_item = d
        .get_item("y")?
        .ok_or_else(|| value_error(format!("{what}: `y` is missing")))?;
    let y = if y_item.hasattr("__len__")? {
        vector(&y_item, &format!("{what} y"))?
    } else {
        vec![y_item
            .extract::<f64>()
            .map_err(|_| value_error(format!("{what}: y must be numbers")))?]
    };
    if let Some(e) = cnmp_core::count_mismatch(y.len(), "values", &m.info().value_names) {
        return Err(value_error(format!("{what}: {e}")));
    }
    if let Some(k) = y.iter().position(|v| !v.is_finite()) {
        return Err(value_error(format!("{what}: y entry {k} is not finite")));
    }
    Ok(Observation::new(t, tp, y))
}

/// Blends the model's skills through `conditions`: the task parameters
/// shift in time so that the trajectory passes every condition.
///
/// conditions: a list of dicts `dict(t=PHASE, tp=[...] or a skill name,
///     y=[...])`, two or more.
/// schedule: how the task parameters move between two conditions:
///     "linear", "sigmoid:K", "step:S", "log" or "minjerk".
/// steps: the number of evenly spaced phases from 0 to 1.
/// search: "all-pairs" or "same-time" (closest-point search).
/// window: "span" or "closest[:W]".
/// path: "follow" or "thesis" (how the conditioning point moves).
/// pass_through: kernel length with which the blend meets its
///     observations (0 for the model as it is).
/// weights: per-dimension weights of the closest-point distance.
///
/// Returns a dict: "t" (P,), "mean" and "std" (P, d_y), "tp" (P, d_tp),
/// "path" (P, 1 + d_tp + d_y: the observation used at each t),
/// "condition_errors", "max_step", "baseline_condition_errors",
/// "baseline_max_step".
#[pyfunction]
#[pyo3(name = "blend", signature = (model, conditions, schedule="linear", steps=200, search="all-pairs", window="span", path="follow", pass_through=blend::DEFAULT_PASS_THROUGH, weights=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn blend_skills<'py>(
    py: Python<'py>,
    model: &PyModel,
    conditions: &Bound<'py, PyAny>,
    schedule: &str,
    steps: i64,
    search: &str,
    window: &str,
    path: &str,
    pass_through: f64,
    weights: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let conds: Vec<Bound<'py, PyAny>> = conditions
        .try_iter()
        .map_err(|_| value_error("conditions: expected a list of dicts"))?
        .collect::<PyResult<_>>()?;
    if conds.len() < 2 {
        return Err(value_error(format!(
            "conditions: {} given; a blend needs two or more",
            conds.len()
        )));
    }
    let conds = conds
        .iter()
        .enumerate()
        .map(|(i, c)| condition(model, c, i))
        .collect::<PyResult<Vec<_>>>()?;
    let m = &model.inner;
    if let Some(w) = &weights {
        if let Some(e) = cnmp_core::count_mismatch(w.len(), "weights", &m.info().value_names) {
            return Err(value_error(format!("weights: {e}")));
        }
    }
    let schedule: ScheduleKind = setting(schedule, "schedule")?;
    let settings = BlendConfig {
        search: setting::<Search>(search, "search")?,
        window: setting::<Window>(window, "window")?,
        path: setting::<PathKind>(path, "path")?,
        weights,
        pass_through: self::pass_through(Some(pass_through))?,
        speed_limit: blend::speed_limit_of(m.info(), &conds),
        ..Default::default()
    };
    if !(2..=cnmp_core::MAX_PHASES as i64).contains(&steps) {
        return Err(value_error(format!(
            "steps: {steps} is not in [2, {}]",
            cnmp_core::MAX_PHASES
        )));
    }
    let times = cnmp_core::phases(steps as usize).map_err(errors::core)?;
    let model = std::sync::Arc::clone(m);
    let r = py
        .detach(|| Blender::new(schedule, settings)?.blend(&*model, &conds, &times))
        .map_err(errors::blend)?;
    let (p, d_y, d_tp) = (r.trajectory.t.len(), model.d_y(), model.d_tp());
    let out = PyDict::new(py);
    out.set_item("t", numpy::PyArray1::from_slice(py, &r.trajectory.t))?;
    out.set_item("mean", to_matrix(py, p, d_y, r.trajectory.mean.clone())?)?;
    out.set_item("std", to_matrix(py, p, d_y, r.trajectory.std.clone())?)?;
    let tps: Vec<f64> = r.path.iter().flat_map(|o| o.tp.iter().copied()).collect();
    out.set_item("tp", to_matrix(py, p, d_tp, tps)?)?;
    let path: Vec<f64> = r
        .path
        .iter()
        .flat_map(|o| {
            std::iter::once(o.t)
                .chain(o.tp.iter().copied())
                .chain(o.y.iter().copied())
        })
        .collect();
    out.set_item("path", to_matrix(py, p, 1 + d_tp + d_y, path)?)?;
    let q = &r.metrics;
    out.set_item("condition_errors", q.blend.condition_errors.clone())?;
    out.set_item("max_step", q.blend.max_step.clone())?;
    out.set_item(
        "baseline_condition_errors",
        q.baseline.condition_errors.clone(),
    )?;
    out.set_item("baseline_max_step", q.baseline.max_step.clone())?;
    out.set_item(
        "baseline_mean",
        to_matrix(py, p, d_y, r.baseline.mean.clone())?,
    )?;
    Ok(out)
}
