//! The library's errors as Python exceptions, in one type: [`Error`] has a
//! `From` conversion for every library crate's error (so `?` works at
//! every call) and becomes the exception a Python user expects for that
//! kind of error, with the library's one-line message; a refused setting
//! is worded with its keyword ([`keyword_of`], the one place where the
//! library's setting names become keywords).

use std::fmt::Display;
use std::io::ErrorKind;

use cnmp_core::SettingError;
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

/// An error on its way to Python: a library error converted by `From`, or
/// an exception already made.
#[derive(Debug)]
pub(crate) struct Error(PyErr);

/// The result of the binding's functions.
pub(crate) type Result<T, E = Error> = std::result::Result<T, E>;

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        e.0
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Self {
        Error(e)
    }
}

/// A `ValueError` with `message`.
pub(crate) fn value_error(message: impl Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// The Python keyword that gives the library setting `name` (the name the
/// library's settings types and errors use), if one does.
pub(crate) fn keyword_of(name: &str) -> Option<&str> {
    match name {
        // The network's widths come from one keyword.
        "hidden" | "representation" => Some("width"),
        // Settings no keyword gives: the library's message as it is.
        "d_y" | "dimensions" | "adam" | "std_floor" | "normaliser" | "search_points"
        | "time_weight" | "speed_limit" => None,
        "tolerance" => Some("tol"),
        name => Some(name),
    }
}

/// A library error's message, a refused setting as `KEYWORD: REASON`.
pub(crate) fn worded(e: &(impl SettingError + Display)) -> String {
    cnmp_core::worded_with(e, keyword_of)
}

fn io(kind: ErrorKind, message: String) -> PyErr {
    if kind == ErrorKind::NotFound {
        PyFileNotFoundError::new_err(message)
    } else {
        PyOSError::new_err(message)
    }
}

impl From<cnmp_core::Error> for Error {
    /// Missing files, corrupt models, bad inputs.
    fn from(e: cnmp_core::Error) -> Self {
        let message = worded(&e);
        Error(match e {
            cnmp_core::Error::Io { source, .. } | cnmp_core::Error::Write { source, .. } => {
                io(source.kind(), message)
            }
            // An output that cannot be a file here: FileNotFoundError when
            // its folder is missing, as open() says, else OSError.
            cnmp_core::Error::NotWritable { path, .. } => {
                let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
                let missing = dir.is_some_and(|d| !d.exists());
                io(
                    if missing {
                        ErrorKind::NotFound
                    } else {
                        ErrorKind::Other
                    },
                    message,
                )
            }
            cnmp_core::Error::Format { .. } | cnmp_core::Error::Version { .. } => {
                ModelError::new_err(message)
            }
            _ => PyValueError::new_err(message),
        })
    }
}

impl From<cnmp_train::Error> for Error {
    /// Dataset and training errors.
    fn from(e: cnmp_train::Error) -> Self {
        let message = worded(&e);
        match e {
            cnmp_train::Error::Core(e) => Error::from(e),
            cnmp_train::Error::Io { source, .. } => Error(io(source.kind(), message)),
            cnmp_train::Error::Diverged { .. } => Error(TrainingError::new_err(message)),
            cnmp_train::Error::Checkpoint { .. } => Error(PyOSError::new_err(message)),
            _ => Error(PyValueError::new_err(message)),
        }
    }
}

impl From<cnmp_bench::Error> for Error {
    /// Benchmark errors: its data's and training's as theirs, a missing
    /// folder as the system's, the rest as `ValueError`.
    fn from(e: cnmp_bench::Error) -> Self {
        match e {
            cnmp_bench::Error::Train(e) => Error::from(e),
            cnmp_bench::Error::Core(e) => Error::from(e),
            cnmp_bench::Error::Io { ref source, .. } => Error(io(source.kind(), e.to_string())),
            e => Error(PyValueError::new_err(worded(&e))),
        }
    }
}

/// `From` for the errors of library crates above the core: each variant
/// named holds a lower crate's error and converts as that error does;
/// every other variant is a `ValueError` ([`worded`]).
macro_rules! from_library_error {
    ($($krate:ident { $($wraps:ident),* }),* $(,)?) => {$(
        impl From<$krate::Error> for Error {
            fn from(e: $krate::Error) -> Self {
                match e {
                    $($krate::Error::$wraps(e) => Error::from(e),)*
                    e => Error(PyValueError::new_err(worded(&e))),
                }
            }
        }
    )*};
}

from_library_error!(
    blend { Model },
    concat_planner { Core },
    env_state { Planner }
);

impl From<robots::Error> for Error {
    /// Robot errors: an unsafe trajectory is [`UnsafeTrajectory`] with its
    /// `point` and `joint` as attributes.
    fn from(e: robots::Error) -> Self {
        let message = e.to_string();
        Error(match e {
            robots::Error::Unsafe { point, joint, .. } => Python::attach(|py| {
                let err = UnsafeTrajectory::new_err(message);
                let value = err.value(py);
                // Setting attributes on a fresh exception instance cannot fail
                // short of memory exhaustion; the message holds the same facts.
                let _ = value.setattr("point", point);
                let _ = value.setattr("joint", joint);
                err
            }),
            robots::Error::Io { source, .. } => io(source.kind(), message),
            robots::Error::Core(e) => return Error::from(e),
            _ => PyValueError::new_err(message),
        })
    }
}

/// Robot errors as [`From<robots::Error>`] converts them (for callers
/// that hold the interpreter already).
pub(crate) fn robot(_py: Python<'_>, e: robots::Error) -> PyErr {
    Error::from(e).into()
}
