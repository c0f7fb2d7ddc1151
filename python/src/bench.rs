//! `cnmp.bench`'s compiled half: a benchmark's data ([`PyBenchData`],
//! picklable, so that it crosses processes and a Ray cluster's object store
//! whole), one fold by the library's own fold function, a run on this
//! process's threads (the library's `run`, as `cnmp bench --jobs`), the
//! folds a run holds and its JSON report (`cnmp_bench::lasa_json`,
//! `few_demos_json`: the dict `cnmp bench ... --json` prints). The Python
//! module `cnmp.bench` hands the folds to an executor; no scheduling lives
//! here.

use std::sync::Mutex;

use cnmp_bench::few_demos::{self, FewConfig, FewFold};
use cnmp_bench::lasa::{self, BenchConfig, FoldResult, Shape};
use cnmp_bench::{FoldBench, FoldConfig, Folds};
use cnmp_core::{Checked, PassThroughSetting, Settings};
use cnmp_train::TrainOverrides;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyString, PyTuple};
use serde::{Deserialize, Serialize};

use crate::errors::{value_error, Error, Result};
use crate::wrap::Wrap;

/// Which benchmark a [`PyBenchData`] serves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Kind {
    /// `cnmp bench lasa`: shape folders, every demo.
    Lasa,
    /// `cnmp bench few-demos`: sets of three demos.
    FewDemos,
}

/// The data of a benchmark run: its sets (LASA shapes, or few-demos
/// sets), loaded once on the driver and sent whole to the workers.
#[pyclass(name = "BenchData", module = "cnmp.bench", frozen)]
#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct PyBenchData {
    kind: Kind,
    shapes: Vec<Shape>,
}

/// A benchmark's checked settings.
enum Config {
    Lasa(Checked<BenchConfig>),
    FewDemos(Checked<FewConfig>),
}

impl Config {
    fn folds(&self) -> &FoldConfig {
        match self {
            Config::Lasa(c) => c.folds(),
            Config::FewDemos(c) => c.folds(),
        }
    }
}

/// `folds` as a word (`"all"`, `"0,3"`) or a list of demo indices.
fn folds_of(v: &Bound<'_, PyAny>) -> Result<Folds> {
    let text = if let Ok(s) = v.cast::<PyString>() {
        s.to_cow()?.into_owned()
    } else {
        let ix: Vec<usize> = v.extract().map_err(|_| {
            value_error("folds: expected \"all\" or a list of demo indices such as [0, 3]")
        })?;
        ix.iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(",")
    };
    Ok(text.parse::<Folds>()?)
}

/// The benchmark settings in `options` (`folds`, `time_budget_per_fold`,
/// `jobs`, `pass_through`, `margin` for few demos, every other key a
/// training setting by [`TrainOverrides::set`]), checked by the library.
fn config(kind: Kind, options: &Bound<'_, PyDict>) -> Result<Config> {
    let rest = options.copy()?;
    let take = |key: &str| -> PyResult<Option<Bound<'_, PyAny>>> {
        let v = rest.get_item(key)?;
        rest.del_item(key).ok();
        Ok(v.filter(|v| !v.is_none()))
    };
    let folds = match take("folds")? {
        Some(v) => folds_of(&v)?,
        None => Folds::All,
    };
    let time_budget_per_fold: Option<f64> = take("time_budget_per_fold")?
        .map(|v| v.extract())
        .transpose()
        .map_err(|_| value_error("time_budget_per_fold: expected seconds or None"))?;
    let jobs: usize = take("jobs")?
        .map(|v| v.extract())
        .transpose()
        .map_err(|_| value_error("jobs: expected a whole number"))?
        .unwrap_or(1);
    let pass_through: Option<PassThroughSetting> = take("pass_through")?
        .map(|v| v.extract::<Wrap<PassThroughSetting>>().map(|w| w.0))
        .transpose()?;
    let margin: Option<f64> = match take("margin")? {
        Some(_) if kind == Kind::Lasa => {
            return Err(PyTypeError::new_err(
                "lasa() got an unexpected keyword argument 'margin' (a few-demos setting)",
            )
            .into())
        }
        Some(v) => Some(
            v.extract()
                .map_err(|_| value_error("margin: expected a fraction >= 0"))?,
        ),
        None => None,
    };
    let mut train = TrainOverrides::default();
    if crate::train::apply(&mut train, &rest)?.is_some() {
        return Err(PyTypeError::new_err(
            "a benchmark trains each fold afresh: it takes no `resume`",
        )
        .into());
    }
    let folds = FoldConfig {
        folds,
        time_budget_per_fold,
        jobs,
    };
    Ok(match kind {
        Kind::Lasa => {
            let d = BenchConfig::default();
            Config::Lasa(
                BenchConfig {
                    train: train.unchecked(),
                    pass_through: pass_through.unwrap_or(d.pass_through),
                    folds,
                }
                .check()?,
            )
        }
        Kind::FewDemos => {
            let d = FewConfig::default();
            Config::FewDemos(
                FewConfig {
                    train: train.unchecked(),
                    margin: margin.unwrap_or(d.margin),
                    pass_through: pass_through.unwrap_or(d.pass_through),
                    folds,
                }
                .check()?,
            )
        }
    })
}

/// A fold result sent between processes: its JSON text (exact round trip).
fn fold_text<T: Serialize>(fold: &T) -> Result<String> {
    serde_json::to_string(fold).map_err(|e| value_error(format!("fold result: {e}")).into())
}

/// One fold of `config` (the library's fold function) with the GIL
/// released, as JSON text.
fn one_fold<C: FoldBench>(
    py: Python<'_>,
    config: &Checked<C>,
    shape: &Shape,
    held_out: usize,
) -> Result<String>
where
    C::Fold: Serialize,
{
    fold_text(&py.detach(|| C::fold(config, shape, held_out))?)
}

/// Every fold of `config` (the library's `run`) with the GIL released,
/// calling `report(line, done, total)` after each; the results as JSON
/// text, in order.
fn all_folds<C: FoldBench>(
    py: Python<'_>,
    shapes: &[Shape],
    config: &Checked<C>,
    report: &(dyn Fn(String, usize, usize) + Sync),
) -> Result<Vec<String>>
where
    C::Fold: Serialize + std::fmt::Display,
{
    let done = |f: &C::Fold, k: usize, n: usize| report(f.to_string(), k, n);
    let r = py.detach(|| cnmp_bench::run(shapes, config, &done))?;
    r.iter().map(fold_text).collect()
}

fn fold_from<T: for<'de> Deserialize<'de>>(text: &str) -> Result<T> {
    serde_json::from_str(text)
        .map_err(|e| value_error(format!("not a fold result of this benchmark: {e}")).into())
}

impl PyBenchData {
    /// The sets' names, in order.
    fn names(&self) -> Vec<String> {
        self.shapes.iter().map(|s| s.name.clone()).collect()
    }

    /// The checked settings of `options`, their folds checked against the
    /// sets.
    fn checked(&self, options: &Bound<'_, PyDict>) -> Result<Config> {
        let c = config(self.kind, options)?;
        let what = match self.kind {
            Kind::Lasa => "shape",
            Kind::FewDemos => "set",
        };
        c.folds().check_shapes(&self.shapes, what)?;
        Ok(c)
    }
}

#[pymethods]
impl PyBenchData {
    /// The LASA benchmark's data: every sub-folder of `path` holding CSV
    /// demos is a shape (as `cnmp bench lasa --data`).
    #[staticmethod]
    fn lasa(py: Python<'_>, path: std::path::PathBuf) -> Result<Self> {
        let shapes = py.detach(|| lasa::load_shapes(&path))?;
        Ok(PyBenchData {
            kind: Kind::Lasa,
            shapes,
        })
    }

    /// The few-demos benchmark's data: the first three demos of each shape
    /// folder of `path` (if given) and the synthetic 7-joint set of
    /// `synthetic_seed` (if `synthetic`), as `cnmp bench few-demos`.
    #[staticmethod]
    #[pyo3(signature = (path=None, synthetic=true, synthetic_seed=0))]
    fn few_demos(
        py: Python<'_>,
        path: Option<std::path::PathBuf>,
        synthetic: bool,
        synthetic_seed: u64,
    ) -> Result<Self> {
        if path.is_none() && !synthetic {
            return Err(value_error(
                "synthetic=False: nothing left to run; give the data's path as well",
            )
            .into());
        }
        let mut shapes = match &path {
            Some(p) => py.detach(|| few_demos::lasa_sets(p))?,
            None => Vec::new(),
        };
        if synthetic {
            shapes.push(few_demos::synthetic(synthetic_seed));
        }
        Ok(PyBenchData {
            kind: Kind::FewDemos,
            shapes,
        })
    }

    /// `"lasa"` or `"few_demos"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.kind {
            Kind::Lasa => "lasa",
            Kind::FewDemos => "few_demos",
        }
    }

    /// The names of the shapes (or sets), in order.
    #[getter]
    fn set_names(&self) -> Vec<String> {
        self.names()
    }

    /// The folds `options` asks for, as (set index, held-out demo) in the
    /// order of the results; every setting is checked first.
    fn folds(&self, options: &Bound<'_, PyDict>) -> Result<Vec<(usize, usize)>> {
        let c = self.checked(options)?;
        Ok(c.folds().work(&self.shapes))
    }

    /// Runs one fold (the library's `run_fold`) with the GIL released and
    /// returns its result as JSON text.
    fn run_fold(
        &self,
        py: Python<'_>,
        set: usize,
        held_out: usize,
        options: &Bound<'_, PyDict>,
    ) -> Result<String> {
        let c = config(self.kind, options)?;
        let shape = self.shapes.get(set).ok_or_else(|| {
            value_error(format!("set {set}: there are {} sets", self.shapes.len()))
        })?;
        match &c {
            Config::Lasa(c) => one_fold(py, c, shape, held_out),
            Config::FewDemos(c) => one_fold(py, c, shape, held_out),
        }
    }

    /// Runs every fold on this process's `jobs` threads (the library's
    /// `run`, as `cnmp bench --jobs`), the GIL released, calling
    /// `progress(done, total, line)` after each fold; returns the folds'
    /// results as JSON text, in order.
    #[pyo3(signature = (options, progress=None))]
    fn run(
        &self,
        py: Python<'_>,
        options: &Bound<'_, PyDict>,
        progress: Option<Py<PyAny>>,
    ) -> Result<Vec<String>> {
        let c = self.checked(options)?;
        let pending: Mutex<Option<PyErr>> = Mutex::new(None);
        let report = |line: String, k: usize, n: usize| {
            if let Some(cb) = &progress {
                if let Err(e) = Python::attach(|py| cb.call1(py, (k, n, line)).map(drop)) {
                    if let Ok(mut p) = pending.lock() {
                        p.get_or_insert(e);
                    }
                }
            }
        };
        let texts = match &c {
            Config::Lasa(c) => all_folds(py, &self.shapes, c, &report)?,
            Config::FewDemos(c) => all_folds(py, &self.shapes, c, &report)?,
        };
        if let Some(e) = pending.into_inner().ok().flatten() {
            return Err(e.into());
        }
        Ok(texts)
    }

    /// The progress line of one fold's result (as `cnmp bench` prints it
    /// after `[k/n] `).
    fn line(&self, fold: &str) -> Result<String> {
        Ok(match self.kind {
            Kind::Lasa => fold_from::<FoldResult>(fold)?.to_string(),
            Kind::FewDemos => fold_from::<FewFold>(fold)?.to_string(),
        })
    }

    /// The JSON summary of `folds` (results as `run_fold` gives them) under
    /// `options`: the text `cnmp bench ... --json` prints.
    fn report(&self, folds: Vec<String>, options: &Bound<'_, PyDict>) -> Result<String> {
        let c = self.checked(options)?;
        let names = self.names();
        let v = match &c {
            Config::Lasa(_) => {
                let r: Vec<FoldResult> =
                    folds.iter().map(|f| fold_from(f)).collect::<Result<_>>()?;
                cnmp_bench::lasa_json(&names, &r)
            }
            Config::FewDemos(c) => {
                let r: Vec<FewFold> = folds.iter().map(|f| fold_from(f)).collect::<Result<_>>()?;
                cnmp_bench::few_demos_json(&names, &r, c)
            }
        };
        Ok(v.to_string())
    }

    /// The data as bytes (what pickling sends).
    fn to_bytes<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyBytes>> {
        let b = serde_json::to_vec(self).map_err(|e| value_error(format!("bench data: {e}")))?;
        Ok(PyBytes::new(py, &b))
    }

    /// Data from [`BenchData.to_bytes`], checked as any loaded data.
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> Result<Self> {
        let d: PyBenchData = serde_json::from_slice(data)
            .map_err(|e| value_error(format!("not benchmark data: {e}")))?;
        for s in &d.shapes {
            s.data.check().map_err(Error::from)?;
        }
        Ok(d)
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyTuple>> {
        let ctor = py.get_type::<PyBenchData>().getattr("from_bytes")?;
        let args = PyTuple::new(py, [self.to_bytes(py)?])?;
        Ok(PyTuple::new(py, [ctor, args.into_any()])?)
    }

    fn __len__(&self) -> usize {
        self.shapes.len()
    }

    fn __repr__(&self) -> String {
        let demos: usize = self.shapes.iter().map(|s| s.data.demos.len()).sum();
        format!(
            "BenchData({}, {} sets, {} demos: {:?})",
            self.kind(),
            self.shapes.len(),
            demos,
            self.names()
        )
    }
}
