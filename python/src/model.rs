//! `cnmp.Model`: a trained CNMP, its predictions and its file.

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use cnmp_core::{
    AnyCnmp, Batch, Cnmp, PassThroughSetting, Precision, PredictConfig, Predictor, Settings,
};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};

use crate::convert::{json, matrix, to_cube, to_matrix, vector};
use crate::dataset::PyDataset;
use crate::errors::{value_error, Result};
use crate::wrap::Wrap;

/// A trained CNMP: predicts a trajectory's mean and std per phase from a
/// few observations, in data units. The same model files as the `cnmp`
/// command, both ways.
#[pyclass(name = "Model", module = "cnmp", frozen)]
#[derive(Debug)]
pub(crate) struct PyModel {
    pub(crate) inner: Arc<Cnmp>,
    /// The model in each precision ([`Precision::ALL`]'s order), made on
    /// first use.
    by_precision: [OnceLock<Arc<AnyCnmp>>; 2],
}

impl PyModel {
    pub(crate) fn new(model: Cnmp) -> Self {
        PyModel {
            inner: Arc::new(model),
            by_precision: Default::default(),
        }
    }

    /// The model in `precision` (`f64`: as trained; `f32`: its
    /// single-precision copy), made once.
    fn predictor(&self, precision: Precision) -> Arc<AnyCnmp> {
        let slot = Precision::ALL
            .iter()
            .position(|p| *p == precision)
            .unwrap_or(0);
        let model = self.by_precision[slot]
            .get_or_init(|| Arc::new(AnyCnmp::new(Cnmp::clone(&self.inner), precision)));
        Arc::clone(model)
    }

    /// `batch` predicted as `settings` ask, the GIL released while it
    /// runs: the means and the stds, row-major.
    fn predicted(
        &self,
        py: Python<'_>,
        settings: &cnmp_core::Checked<PredictConfig>,
        batch: Batch,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let predictor = self.predictor(settings.precision);
        let pass = settings.pass_through;
        Ok(py.detach(move || pass.predict(&*predictor, &batch).map(|p| (p.mean, p.std)))?)
    }

    /// The checked settings of a prediction from its keywords.
    fn settings(
        pass_through: Option<Wrap<PassThroughSetting>>,
        precision: Wrap<Precision>,
    ) -> Result<cnmp_core::Checked<PredictConfig>> {
        Ok(PredictConfig {
            pass_through: pass_through.map_or(PassThroughSetting::Auto, |w| w.0),
            precision: precision.0,
        }
        .check()?)
    }
}

/// Task parameters given as `None` (none), a skill name stored in the
/// model, or a sequence of numbers; checked against the model.
pub(crate) fn task_parameters(
    model: &Cnmp,
    tp: Option<&Bound<'_, PyAny>>,
    what: &str,
) -> PyResult<Vec<f64>> {
    let info = model.info();
    let tp = match tp.filter(|t| !t.is_none()) {
        None => Vec::new(),
        Some(t) => match t
            .is_instance_of::<pyo3::types::PyString>()
            .then(|| t.extract::<String>())
        {
            Some(Ok(name)) => match info.skill(&name) {
                Some(s) => s.tp.clone(),
                None => {
                    let known: Vec<&str> = info.skills.iter().map(|s| s.name.as_str()).collect();
                    return Err(value_error(format!(
                        "{what}: unknown skill `{name}` (known: {})",
                        if known.is_empty() {
                            "none".to_string()
                        } else {
                            known.join(", ")
                        }
                    )));
                }
            },
            _ => {
                let sequence = t.is_instance_of::<pyo3::types::PyList>()
                    || t.is_instance_of::<pyo3::types::PyTuple>();
                match sequence.then(|| t.extract::<Vec<f64>>()) {
                    Some(Ok(v)) => v,
                    _ if t.hasattr("__len__")? => vector(t, what)?,
                    _ => vec![t.extract::<f64>().map_err(|_| {
                        value_error(format!("{what}: expected numbers or a skill name"))
                    })?],
                }
            }
        },
    };
    if let Some(e) = cnmp_core::count_mismatch(tp.len(), "task parameters", &info.tp_names) {
        return Err(value_error(format!("{what}: {e}")));
    }
    if let Some(i) = tp.iter().position(|v| !v.is_finite()) {
        return Err(value_error(format!("{what}: entry {i} is not finite")));
    }
    Ok(tp)
}

/// Observations `(n, 1 + d_y)` rows of (phase, values...), checked.
pub(crate) fn observations(
    model: &Cnmp,
    obs: &Bound<'_, PyAny>,
    what: &str,
) -> PyResult<Vec<(f64, Vec<f64>)>> {
    let d_y = model.d_y();
    let (rows, cols, v) = matrix(obs, what)?;
    if cols != d_y + 1 {
        return Err(value_error(format!(
            "{what}: {cols} columns, expected {} (phase and {d_y} values: {})",
            d_y + 1,
            model.info().value_names.join(", ")
        )));
    }
    if rows == 0 {
        return Err(value_error(format!(
            "{what}: at least one observation is needed"
        )));
    }
    let mut out = Vec::with_capacity(rows);
    for r in 0..rows {
        let row = &v[r * cols..(r + 1) * cols];
        if let Some(c) = row.iter().position(|x| !x.is_finite()) {
            return Err(value_error(format!(
                "{what}: row {r}, column {c} is not finite"
            )));
        }
        if let Some(c) = row.iter().position(|x| x.abs() > cnmp_core::MAX_MAGNITUDE) {
            return Err(value_error(format!(
                "{what}: row {r}, column {c} is beyond +-1e100 (the network's arithmetic overflows)"
            )));
        }
        cnmp_core::check_phase(row[0]).map_err(|e| value_error(format!("{what}: row {r}: {e}")))?;
        out.push((row[0], row[1..].to_vec()));
    }
    Ok(out)
}

/// The number of phases a prediction has when none are given.
const DEFAULT_PHASES: usize = 200;

/// Query phases: a count (evenly spaced from 0 to 1) or a 1-D array;
/// [`DEFAULT_PHASES`] when None.
pub(crate) fn query_phases(phases: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<f64>> {
    let Some(phases) = phases.filter(|p| !p.is_none()) else {
        let n = DEFAULT_PHASES;
        return Ok((0..n).map(|i| i as f64 / (n - 1) as f64).collect());
    };
    if let Ok(n) = phases.extract::<i64>() {
        if !phases.hasattr("__len__")? {
            // The library's bound on a phase grid, under this keyword.
            let n = usize::try_from(n).unwrap_or(0);
            return cnmp_core::phases(n).map_err(|e| match cnmp_core::SettingError::setting(&e) {
                Some((_, reason)) => value_error(format!("phases: {reason}")),
                None => value_error(e),
            });
        }
    }
    let v = vector(phases, "phases")?;
    if v.is_empty() {
        return Err(value_error("phases: at least one phase is needed"));
    }
    for (i, &t) in v.iter().enumerate() {
        cnmp_core::check_phase(t).map_err(|e| value_error(format!("phases: entry {i}: {e}")))?;
    }
    Ok(v)
}

/// A prediction's (mean, std) arrays.
type MeanStd<'py, A> = (Bound<'py, A>, Bound<'py, A>);

#[pymethods]
impl PyModel {
    /// Loads a model file written by `cnmp train` or `Model.save`.
    #[staticmethod]
    fn load(path: PathBuf) -> Result<Self> {
        Ok(PyModel::new(Cnmp::load(&path)?))
    }

    /// A model from the bytes of a model file (`Model.to_bytes`).
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> Result<Self> {
        Ok(PyModel::new(Cnmp::from_bytes(data)?))
    }

    /// Saves the model (atomically) in the format the `cnmp` command reads.
    fn save(&self, path: PathBuf) -> Result<()> {
        Ok(self.inner.save(&path)?)
    }

    /// The bytes of the model file.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.inner.to_bytes())
    }

    /// Pickling goes through the model file's bytes.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let ctor = py.get_type::<PyModel>().getattr("from_bytes")?;
        let args = PyTuple::new(py, [self.to_bytes(py)])?;
        PyTuple::new(py, [ctor, args.into_any()])
    }

    /// Predicts the trajectory given observations (the GIL is released
    /// while it runs).
    ///
    /// obs: (n, 1 + d_y) rows of (phase, values...), values in data units.
    /// tp: the task parameters (a sequence of d_tp numbers, or the name of
    ///     a skill stored in the model); None for a model without any.
    /// phases: a count of evenly spaced phases from 0 to 1, or a 1-D array.
    /// pass_through: how the mean meets the observations. None or "auto"
    ///     (the default): bent through every observation with a Gaussian
    ///     kernel of the length training chose from the demos
    ///     (`Model.pass_through`); a number: that kernel length (phase);
    ///     "off" or 0: the model as it is.
    /// precision: "f64" (the model as trained) or "f32" (its
    ///     single-precision copy: faster, within f32's rounding of the
    ///     data's scale).
    ///
    /// Returns (mean, std), two (P, d_y) float64 arrays.
    #[pyo3(signature = (obs, tp=None, phases=None, pass_through=None, precision=Wrap(Precision::F64)))]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        obs: &Bound<'py, PyAny>,
        tp: Option<&Bound<'py, PyAny>>,
        phases: Option<&Bound<'py, PyAny>>,
        pass_through: Option<Wrap<PassThroughSetting>>,
        precision: Wrap<Precision>,
    ) -> Result<MeanStd<'py, numpy::PyArray2<f64>>> {
        let settings = Self::settings(pass_through, precision)?;
        let model = &self.inner;
        let obs = observations(model, obs, "obs")?;
        let tp = task_parameters(model, tp, "tp")?;
        let ts = query_phases(phases)?;
        let mut batch = Batch::new(model.d_tp(), model.d_y());
        batch.push_trajectory(obs.iter().map(|(t, y)| (*t, y.as_slice())), &tp, &ts)?;
        let d_y = model.d_y();
        let (mean, std) = self.predicted(py, &settings, batch)?;
        Ok((
            to_matrix(py, ts.len(), d_y, mean)?,
            to_matrix(py, ts.len(), d_y, std)?,
        ))
    }

    /// Predicts many trajectories in one batched call (the GIL is released
    /// while it runs).
    ///
    /// obs_sets: a list of (n_i, 1 + d_y) observation arrays.
    /// tps: None, or one task-parameter entry per set (numbers or a skill
    ///     name).
    /// phases: a count or a 1-D array, the same for every set.
    /// pass_through, precision: as for `predict`.
    ///
    /// Returns (means, stds), two (B, P, d_y) float64 arrays.
    #[pyo3(signature = (obs_sets, tps=None, phases=None, pass_through=None, precision=Wrap(Precision::F64)))]
    fn predict_many<'py>(
        &self,
        py: Python<'py>,
        obs_sets: &Bound<'py, PyAny>,
        tps: Option<&Bound<'py, PyAny>>,
        phases: Option<&Bound<'py, PyAny>>,
        pass_through: Option<Wrap<PassThroughSetting>>,
        precision: Wrap<Precision>,
    ) -> Result<MeanStd<'py, numpy::PyArray3<f64>>> {
        let settings = Self::settings(pass_through, precision)?;
        let model = Arc::clone(&self.inner);
        let sets: Vec<Bound<'py, PyAny>> = obs_sets
            .try_iter()
            .map_err(|_| value_error("obs_sets: expected a list of observation arrays"))?
            .collect::<PyResult<_>>()?;
        let tps: Option<Vec<Bound<'py, PyAny>>> = match tps.filter(|t| !t.is_none()) {
            None => None,
            Some(t) => Some(
                t.try_iter()
                    .map_err(|_| value_error("tps: expected one entry per observation set"))?
                    .collect::<PyResult<_>>()?,
            ),
        };
        if let Some(t) = &tps {
            if t.len() != sets.len() {
                return Err(value_error(format!(
                    "tps: {} entries for {} observation sets",
                    t.len(),
                    sets.len()
                ))
                .into());
            }
        }
        let ts = query_phases(phases)?;
        let mut batch = Batch::new(model.d_tp(), model.d_y());
        for (i, set) in sets.iter().enumerate() {
            let obs = observations(&model, set, &format!("obs_sets[{i}]"))?;
            let tp = task_parameters(&model, tps.as_ref().map(|t| &t[i]), &format!("tps[{i}]"))?;
            batch.push_trajectory(obs.iter().map(|(t, y)| (*t, y.as_slice())), &tp, &ts)?;
        }
        let n_sets = sets.len();
        let (mean, std) = self.predicted(py, &settings, batch)?;
        let shape = (n_sets, ts.len(), self.inner.d_y());
        Ok((to_cube(py, shape, mean)?, to_cube(py, shape, std)?))
    }

    /// The thesis table of the model on `dataset`: a dict shaped as `cnmp
    /// eval --json` prints it ({"demonstrated": {tp: {"mse", "mae",
    /// "rmse", "smoothness"}}, "interpolated": {...}}); "smoothness" is
    /// {"velocity_jump_ratio", "jerk_ratio"} of the group's roughest
    /// prediction (conditioned on its demo's start, at 1000 phases) against
    /// that demo resampled by a cubic spline: 1 is as smooth as the demo.
    fn evaluate<'py>(&self, py: Python<'py>, dataset: &PyDataset) -> Result<Bound<'py, PyAny>> {
        let model = Arc::clone(&self.inner);
        let data = &dataset.inner;
        let report = py.detach(|| cnmp_train::evaluate(&model, data))?;
        Ok(json(py, &report.to_json())?)
    }

    /// Task-parameter placement: "both", "condition-only" or "query-only".
    #[getter]
    fn variant(&self) -> &'static str {
        self.inner.config().variant.name()
    }

    /// Number of value dimensions (four per orientation group).
    #[getter]
    fn d_y(&self) -> usize {
        self.inner.d_y()
    }

    /// The orientation groups, each the value names [x, y, z, w]; every
    /// predicted group is a unit quaternion, its std one angle (radians).
    #[getter]
    fn orientations(&self) -> Vec<[String; 4]> {
        let info = self.inner.info();
        info.orientations
            .iter()
            .map(|g| g.columns.map(|c| info.value_names[c].clone()))
            .collect()
    }

    /// The pose distance weight rho (value units per radian) of
    /// |dp| + rho * angle(dq), recorded at training (1 without one).
    #[getter]
    fn pose_weight(&self) -> f64 {
        self.inner.info().pose_weight()
    }

    /// Number of task parameters.
    #[getter]
    fn d_tp(&self) -> usize {
        self.inner.d_tp()
    }

    /// Names of the value dimensions.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.info().value_names.clone()
    }

    /// Names of the task parameters.
    #[getter]
    fn task_parameter_names(&self) -> Vec<String> {
        self.inner.info().tp_names.clone()
    }

    /// The skills stored with the model: a dict name -> task parameters.
    #[getter]
    fn skills<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for s in &self.inner.info().skills {
            d.set_item(&s.name, s.tp.clone())?;
        }
        Ok(d)
    }

    /// The kernel length (phase) with which predictions pass through
    /// their observations by default (`pass_through="auto"`): the one
    /// training chose from the demos, or 0.1 for a model file that
    /// records none.
    #[getter]
    fn pass_through(&self) -> f64 {
        self.inner.info().pass_through_length()
    }

    /// The observation noise the model was trained with (a fraction of
    /// each value dimension's std, chosen from the demos unless a level was
    /// given); None for a model file that records none.
    #[getter]
    fn obs_noise(&self) -> Option<f64> {
        self.inner.info().obs_noise
    }

    /// The probability with which a training task observed its demo's
    /// start first; None for a model file that records none.
    #[getter]
    fn start_obs(&self) -> Option<f64> {
        self.inner.info().start_obs
    }

    /// Number of trained parameters.
    #[getter]
    fn n_params(&self) -> usize {
        self.inner.n_params()
    }

    fn __repr__(&self) -> String {
        let m = &self.inner;
        format!(
            "Model(variant={:?}, d_y={} {:?}, d_tp={} {:?}, skills={:?}, params={}, pass_through={})",
            m.config().variant.name(),
            m.d_y(),
            m.info().value_names,
            m.d_tp(),
            m.info().tp_names,
            m.info()
                .skills
                .iter()
                .map(|s| s.name.as_str())
                .collect::<Vec<_>>(),
            m.n_params(),
            m.info().pass_through_length()
        )
    }
}
