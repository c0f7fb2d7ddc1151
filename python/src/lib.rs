//! # cnmp (Python)
//!
//! The Python package `cnmp` over the toolkit's Rust crates: datasets from
//! NumPy arrays or CSV folders, training, prediction, blending, planning,
//! the robots' kinematics and safety check, and closed-loop execution. The
//! binding converts arrays and errors and calls the library; no algorithm
//! lives here.
//! Built with maturin (`pip install ./python`); the Python-side tests are
//! in `python/tests`.

mod arms;
mod bench;
mod blending;
mod convert;
mod dataset;
mod errors;
mod executor;
mod model;
mod plan;
mod train;
mod wrap;

use pyo3::prelude::*;

/// The compiled part of the `cnmp` package (import `cnmp`, not this).
#[pymodule]
#[pyo3(name = "_cnmp")]
fn cnmp_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<dataset::PyDataset>()?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<executor::PyExecutor>()?;
    m.add_class::<bench::PyBenchData>()?;
    m.add_function(wrap_pyfunction!(train::train, m)?)?;
    m.add_function(wrap_pyfunction!(train::train_options, m)?)?;
    m.add_function(wrap_pyfunction!(blending::blend_skills, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add("ModelError", py.get_type::<errors::ModelError>())?;
    m.add(
        "UnsafeTrajectory",
        py.get_type::<errors::UnsafeTrajectory>(),
    )?;
    m.add("TrainingError", py.get_type::<errors::TrainingError>())?;
    m.add("ExecutionFault", py.get_type::<executor::ExecutionFault>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    let r = PyModule::new(py, "robots")?;
    r.add_function(wrap_pyfunction!(arms::fk, &r)?)?;
    r.add_function(wrap_pyfunction!(arms::ik, &r)?)?;
    r.add_function(wrap_pyfunction!(arms::check, &r)?)?;
    r.add_function(wrap_pyfunction!(arms::joint_names, &r)?)?;
    r.add_class::<arms::PyArm>()?;
    m.add_submodule(&r)?;
    Ok(())
}
