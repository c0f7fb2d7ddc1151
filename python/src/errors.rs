//! The library's errors as Python exceptions: its one-line message, in the
//! exception class a Python user expects for that kind of error.

use std::io::ErrorKind;

use pyo3::create_exception;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    cnmp,
    ModelError,
    PyValueError,
    "A model file (or model bytes) that is not a valid CNMP model."
);
create_exception!(
    cnmp,
    UnsafeTrajectory,
    PyValueError,
    "A joint trajectory the safety check refuses; `point` and `joint` say where."
);
create_exception!(
    cnmp,
    TrainingError,
    PyRuntimeError,
    "Training failed while running (the loss diverged)."
);

/// A `ValueError` with `message`.
pub(crate) fn value_error(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

fn io(kind: ErrorKind, message: String) -> PyErr {
    if kind == ErrorKind::NotFound {
        PyFileNotFoundError::new_err(message)
    } else {
        PyOSError::new_err(message)
    }
}

/// The core's errors: missing files, corrupt models, bad inputs.
pub(crate) fn core(e: cnmp_core::Error) -> PyErr {
    let message = e.to_string();
    match e {
        cnmp_core::Error::Io { source, .. } => io(source.kind(), message),
        cnmp_core::Error::Format { .. } | cnmp_core::Error::Version { .. } => {
            ModelError::new_err(message)
        }
        _ => PyValueError::new_err(message),
    }
}

/// Dataset and training errors.
pub(crate) fn train(e: cnmp_train::Error) -> PyErr {
    let message = e.to_string();
    match e {
        cnmp_train::Error::Core(e) => core(e),
        cnmp_train::Error::Io { source, .. } => io(source.kind(), message),
        cnmp_train::Error::Diverged { .. } => TrainingError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// Blend errors.
pub(crate) fn blend(e: blend::Error) -> PyErr {
    match e {
        blend::Error::Model(e) => core(e),
        e => PyValueError::new_err(e.to_string()),
    }
}

/// Planner errors.
pub(crate) fn planner(e: concat_planner::Error) -> PyErr {
    match e {
        concat_planner::Error::Core(e) => core(e),
        e => PyValueError::new_err(e.to_string()),
    }
}

/// World-state errors.
pub(crate) fn env(e: env_state::Error) -> PyErr {
    match e {
        env_state::Error::Planner(e) => planner(e),
        e => PyValueError::new_err(e.to_string()),
    }
}

/// Robot errors: an unsafe trajectory is [`UnsafeTrajectory`] with its
/// `point` and `joint` as attributes.
pub(crate) fn robot(py: Python<'_>, e: robots::Error) -> PyErr {
    let message = e.to_string();
    match e {
        robots::Error::Unsafe { point, joint, .. } => {
            let err = UnsafeTrajectory::new_err(message);
            let value = err.value(py);
            // Setting attributes on a fresh exception instance cannot fail
            // short of memory exhaustion; the message holds the same facts.
            let _ = value.setattr("point", point);
            let _ = value.setattr("joint", joint);
            err
        }
        robots::Error::Io { source, .. } => io(source.kind(), message),
        robots::Error::Core(e) => core(e),
        _ => PyValueError::new_err(message),
    }
}
