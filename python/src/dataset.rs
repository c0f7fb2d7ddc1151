//! `cnmp.Dataset`: demonstrations from a built-in set, a CSV folder or
//! NumPy arrays.

use std::path::PathBuf;

use cnmp_train::{Dataset, Demo};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyTuple};

use crate::convert::{fmt_shape, matrix, to_matrix, vector};
use crate::errors::{value_error, Error};

/// Demonstrations sharing their dimensions and names: each a trajectory of
/// values over phase in [0, 1], with task parameters, an optional skill name
/// and a validation flag (validation demos are not trained on).
#[pyclass(name = "Dataset", module = "cnmp", frozen)]
#[derive(Debug)]
pub(crate) struct PyDataset {
    pub(crate) inner: Dataset,
}

/// An optional per-demo list argument: `None`, or exactly `n` entries.
fn per_demo<'py>(
    arg: Option<&Bound<'py, PyAny>>,
    n: usize,
    what: &str,
) -> PyResult<Option<Vec<Bound<'py, PyAny>>>> {
    let Some(arg) = arg.filter(|a| !a.is_none()) else {
        return Ok(None);
    };
    let items: Vec<Bound<'py, PyAny>> = arg
        .try_iter()
        .map_err(|_| value_error(format!("{what}: expected a list with one entry per demo")))?
        .collect::<PyResult<_>>()?;
    if items.len() != n {
        return Err(value_error(format!(
            "{what}: {} entries given for {n} demos",
            items.len()
        )));
    }
    Ok(Some(items))
}

fn dim_names(
    arg: Option<Vec<String>>,
    n: usize,
    prefix: &str,
    what: &str,
) -> PyResult<Vec<String>> {
    match arg {
        None => Ok((0..n).map(|i| format!("{prefix}{i}")).collect()),
        Some(v) if v.len() == n => Ok(v),
        Some(v) => Err(value_error(format!(
            "{what}: {} names given for {n} dimensions",
            v.len()
        ))),
    }
}

#[pymethods]
impl PyDataset {
    /// A built-in dataset: "updown", "three-skills" or "two-arms" (the
    /// thesis's experiments), or "reach" (a UR10 reaching one goal from
    /// different starts).
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        Ok(PyDataset {
            inner: Dataset::builtin(name).map_err(Error::from)?,
        })
    }

    /// A folder of CSV demos, one per file (header row; time column `t`,
    /// `time` or `Time`), with `dataset.toml` in the folder or the
    /// `manifest` file given.
    #[staticmethod]
    #[pyo3(signature = (path, manifest=None))]
    fn from_dir(path: PathBuf, manifest: Option<PathBuf>) -> PyResult<Self> {
        let inner = Dataset::from_dir(&path, manifest.as_deref()).map_err(Error::from)?;
        Ok(PyDataset { inner })
    }

    /// Demonstrations from NumPy arrays.
    ///
    /// demos: list of (T_i, d_y) arrays, values in data units.
    /// times: optional list of (T_i,) increasing times, mapped to phase
    ///     [0, 1]; default: evenly spaced phase.
    /// task_parameters: optional list of per-demo sequences of d_tp numbers.
    /// skills: optional per-demo skill names (None for unnamed).
    /// validation: optional per-demo flags; True demos are not trained on.
    /// names, task_parameter_names: optional dimension names (default y0,
    ///     y1, ... and tp0, ...).
    /// orientations: optional list of orientation groups, each the four
    ///     value names [x, y, z, w] of a unit quaternion (scalar last, as in
    ///     ROS): normalised, made sign-continuous and put in one hemisphere
    ///     as loading a folder does (`flipped` counts the rows negated).
    #[staticmethod]
    #[pyo3(signature = (demos, times=None, task_parameters=None, skills=None, validation=None, names=None, task_parameter_names=None, orientations=None))]
    #[allow(clippy::too_many_arguments)]
    fn from_arrays(
        demos: &Bound<'_, PyAny>,
        times: Option<&Bound<'_, PyAny>>,
        task_parameters: Option<&Bound<'_, PyAny>>,
        skills: Option<&Bound<'_, PyAny>>,
        validation: Option<&Bound<'_, PyAny>>,
        names: Option<Vec<String>>,
        task_parameter_names: Option<Vec<String>>,
        orientations: Option<Vec<[String; 4]>>,
    ) -> PyResult<Self> {
        let demos: Vec<Bound<'_, PyAny>> = demos
            .try_iter()
            .map_err(|_| value_error("demos: expected a list of (T, d_y) arrays"))?
            .collect::<PyResult<_>>()?;
        if demos.is_empty() {
            return Err(value_error("demos: at least one demo is needed"));
        }
        let n = demos.len();
        let times = per_demo(times, n, "times")?;
        let tps = per_demo(task_parameters, n, "task_parameters")?;
        let skills = per_demo(skills, n, "skills")?;
        let validation = per_demo(validation, n, "validation")?;
        let mut out = Vec::with_capacity(n);
        let mut d_y = None;
        let mut d_tp = None;
        for (i, d) in demos.iter().enumerate() {
            let what = format!("demos[{i}]");
            let (rows, cols, values) = matrix(d, &what)?;
            if *d_y.get_or_insert(cols) != cols {
                return Err(value_error(format!(
                    "{what}: {cols} value columns, demos[0] has {}",
                    d_y.unwrap_or_default()
                )));
            }
            if rows < 2 {
                return Err(value_error(format!(
                    "{what}: {rows} rows; a demo needs at least 2"
                )));
            }
            let phase = match &times {
                None => (0..rows).map(|r| r as f64 / (rows - 1) as f64).collect(),
                Some(ts) => {
                    let w = format!("times[{i}]");
                    let t = vector(&ts[i], &w)?;
                    if t.len() != rows {
                        return Err(value_error(format!(
                            "{w}: shape {} for a demo of {rows} rows",
                            fmt_shape(&[t.len()])
                        )));
                    }
                    if let Some(k) = t
                        .windows(2)
                        .position(|p| p[1].partial_cmp(&p[0]).is_none_or(|o| o.is_le()))
                    {
                        return Err(value_error(format!(
                            "{w}: time does not increase (or is not a number) at entry {}",
                            k + 1
                        )));
                    }
                    cnmp_train::phase_of(&t).map_err(|e| value_error(format!("{w}: {e}")))?
                }
            };
            let tp = match &tps {
                None => Vec::new(),
                Some(tps) => {
                    let w = format!("task_parameters[{i}]");
                    let v: Vec<f64> = tps[i]
                        .extract()
                        .map_err(|_| value_error(format!("{w}: expected a sequence of numbers")))?;
                    v
                }
            };
            if *d_tp.get_or_insert(tp.len()) != tp.len() {
                return Err(value_error(format!(
                    "task_parameters[{i}]: {} numbers, task_parameters[0] has {}",
                    tp.len(),
                    d_tp.unwrap_or_default()
                )));
            }
            let skill = match &skills {
                None => None,
                Some(s) => s[i]
                    .extract::<Option<String>>()
                    .map_err(|_| value_error(format!("skills[{i}]: expected a name or None")))?,
            };
            let validation = match &validation {
                None => false,
                Some(v) => v[i]
                    .extract::<bool>()
                    .map_err(|_| value_error(format!("validation[{i}]: expected True or False")))?,
            };
            if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                return Err(value_error(format!(
                    "{what}: non-finite value at row {}, column {}",
                    k / cols,
                    k % cols
                )));
            }
            out.push(Demo {
                name: format!("demo_{i}"),
                phase,
                values,
                tp,
                skill,
                validation,
            });
        }
        let d_y = d_y.unwrap_or_default();
        let d_tp = d_tp.unwrap_or_default();
        let mut inner = Dataset {
            value_names: dim_names(names, d_y, "y", "names")?,
            tp_names: dim_names(task_parameter_names, d_tp, "tp", "task_parameter_names")?,
            demos: out,
            ..Default::default()
        };
        if let Some(groups) = orientations {
            let columns = inner
                .orientation_columns(&groups)
                .map_err(|e| value_error(format!("orientations: {e}")))?;
            inner
                .set_orientations(columns)
                .map_err(|e| value_error(format!("orientations: {e}")))?;
        }
        inner.check().map_err(Error::from)?;
        Ok(PyDataset { inner })
    }

    fn __len__(&self) -> usize {
        self.inner.demos.len()
    }

    /// The orientation groups, each the value names [x, y, z, w].
    #[getter]
    fn orientations(&self) -> Vec<[String; 4]> {
        self.inner
            .orientations
            .iter()
            .map(|g| g.map(|c| self.inner.value_names[c].clone()))
            .collect()
    }

    /// How many rows' quaternions loading negated (sign continuity, one
    /// hemisphere).
    #[getter]
    fn flipped(&self) -> usize {
        self.inner.flipped
    }

    /// Number of value dimensions.
    #[getter]
    fn d_y(&self) -> usize {
        self.inner.d_y()
    }

    /// Number of task parameters.
    #[getter]
    fn d_tp(&self) -> usize {
        self.inner.d_tp()
    }

    /// Names of the value dimensions.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.value_names.clone()
    }

    /// Names of the task parameters.
    #[getter]
    fn task_parameter_names(&self) -> Vec<String> {
        self.inner.tp_names.clone()
    }

    /// The skills the data names: a dict name -> task parameters.
    #[getter]
    fn skills<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for s in self.inner.skills() {
            d.set_item(s.name, s.tp)?;
        }
        Ok(d)
    }

    /// Demo `i` as a dict: "name", "phase" (T,), "values" (T, d_y), "tp",
    /// "skill", "validation".
    fn demo<'py>(&self, py: Python<'py>, i: isize) -> PyResult<Bound<'py, PyDict>> {
        let n = self.inner.demos.len() as isize;
        let k = if i < 0 { i + n } else { i };
        if !(0..n).contains(&k) {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "demo {i} out of range for {n} demos"
            )));
        }
        let d = &self.inner.demos[k as usize];
        let out = PyDict::new(py);
        out.set_item("name", &d.name)?;
        out.set_item("phase", numpy::PyArray1::from_slice(py, &d.phase))?;
        out.set_item(
            "values",
            to_matrix(py, d.len(), self.inner.d_y(), d.values.clone())?,
        )?;
        out.set_item("tp", d.tp.clone())?;
        out.set_item("skill", d.skill.clone())?;
        out.set_item("validation", d.validation)?;
        Ok(out)
    }

    /// Every demo, as [`Dataset.demo`] gives them.
    fn demos<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for i in 0..self.inner.demos.len() {
            l.append(self.demo(py, i as isize)?)?;
        }
        Ok(l)
    }

    /// The dataset as bytes (what pickling sends to another process: a
    /// Ray task's, a process pool's).
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let b =
            serde_json::to_vec(&self.inner).map_err(|e| value_error(format!("dataset: {e}")))?;
        Ok(PyBytes::new(py, &b))
    }

    /// A dataset from [`Dataset.to_bytes`], checked as any loaded one.
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> PyResult<Self> {
        let inner: Dataset = serde_json::from_slice(data)
            .map_err(|e| value_error(format!("not a dataset's bytes: {e}")))?;
        inner.check().map_err(Error::from)?;
        Ok(PyDataset { inner })
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let ctor = py.get_type::<PyDataset>().getattr("from_bytes")?;
        let args = PyTuple::new(py, [self.to_bytes(py)?])?;
        PyTuple::new(py, [ctor, args.into_any()])
    }

    fn __repr__(&self) -> String {
        let d = &self.inner;
        format!(
            "Dataset({} demos ({} validation), d_y={} {:?}, d_tp={} {:?}, skills={:?})",
            d.demos.len(),
            d.validation().count(),
            d.d_y(),
            d.value_names,
            d.d_tp(),
            d.tp_names,
            d.skills()
                .iter()
                .map(|s| s.name.clone())
                .collect::<Vec<_>>()
        )
    }
}
