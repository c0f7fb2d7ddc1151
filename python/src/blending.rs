//! `cnmp.blend`: a trajectory through conditions of several skills.

use blend::{BlendConfig, Blender, PathKind, ScheduleKind, Search, Window};
use cnmp_core::{Observation, PassThroughSetting, Predictor};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{to_matrix, vector};
use crate::errors::{value_error, Result};
use crate::model::{task_parameters, PyModel};
use crate::wrap::Wrap;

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
    cnmp_core::check_phase(t).map_err(|e| value_error(format!("{what}: {e}")))?;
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
/// pass_through: how the blend meets its observations: a kernel length
///     (phase), "auto" (the length the model recorded at training), or
///     "off" or 0 (the model as it is).
/// weights: per-dimension weights of the closest-point distance.
///
/// Returns a dict: "t" (P,), "mean" and "std" (P, d_y), "tp" (P, d_tp),
/// "path" (P, 1 + d_tp + d_y: the observation used at each t),
/// "condition_errors", "max_step", "baseline_condition_errors",
/// "baseline_max_step".
#[pyfunction]
#[pyo3(name = "blend", signature = (model, conditions, schedule=Wrap(ScheduleKind::default()), steps=200, search=Wrap(Search::AllPairs), window=Wrap(Window::Span), path=Wrap(PathKind::Follow), pass_through=Wrap(PassThroughSetting::Length(blend::DEFAULT_PASS_THROUGH)), weights=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn blend_skills<'py>(
    py: Python<'py>,
    model: &PyModel,
    conditions: &Bound<'py, PyAny>,
    schedule: Wrap<ScheduleKind>,
    steps: i64,
    search: Wrap<Search>,
    window: Wrap<Window>,
    path: Wrap<PathKind>,
    pass_through: Wrap<PassThroughSetting>,
    weights: Option<Vec<f64>>,
) -> Result<Bound<'py, PyDict>> {
    let conds: Vec<Bound<'py, PyAny>> = conditions
        .try_iter()
        .map_err(|_| value_error("conditions: expected a list of dicts"))?
        .collect::<PyResult<_>>()?;
    if conds.len() < 2 {
        return Err(value_error(format!(
            "conditions: {} given; a blend needs two or more",
            conds.len()
        ))
        .into());
    }
    let conds = conds
        .iter()
        .enumerate()
        .map(|(i, c)| condition(model, c, i))
        .collect::<PyResult<Vec<_>>>()?;
    let m = &model.inner;
    if let Some(w) = &weights {
        if let Some(e) = cnmp_core::count_mismatch(w.len(), "weights", &m.info().value_names) {
            return Err(value_error(format!("weights: {e}")).into());
        }
    }
    let settings = BlendConfig {
        search: search.0,
        window: window.0,
        path: path.0,
        weights,
        pass_through: pass_through.0,
        speed_limit: blend::speed_limit_of(m.info(), &conds),
        ..Default::default()
    };
    let blender = Blender::new(schedule.0, settings)?;
    let times = cnmp_core::phases(usize::try_from(steps).unwrap_or(0))?;
    let model = std::sync::Arc::clone(m);
    let r = py.detach(|| blender.blend(&*model, &conds, &times))?;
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
