//! Keyword values to library settings: [`Wrap<T>`] extracts a setting
//! from Python by the setting's own [`FromStr`] (polars' `Wrap<T>`), so a
//! keyword takes exactly the words its flag takes, refused with the
//! library's reason under the keyword's name.

use std::fmt::Display;
use std::str::FromStr;

use cnmp_core::{PassThroughSetting, Precision, SettingError, Variant};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyString};

use crate::errors::{keyword_of, value_error};

/// A library setting taken from a Python value.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Wrap<T>(pub(crate) T);

/// The settings written as a word (`"cosine:0.1"`, `"beam:4"`): a Python
/// `str`, parsed by the type's `FromStr`.
pub(crate) trait Word: FromStr<Err: SettingError + Display> {
    /// What the keyword takes, for a value of the wrong type.
    const EXPECTED: &'static str;
}

impl Word for Variant {
    const EXPECTED: &'static str = "\"both\", \"condition-only\" or \"query-only\"";
}
impl Word for Precision {
    const EXPECTED: &'static str = "\"f64\" or \"f32\"";
}
impl Word for blend::ScheduleKind {
    const EXPECTED: &'static str = "a schedule name such as \"linear\" or \"sigmoid:10\"";
}
impl Word for blend::Search {
    const EXPECTED: &'static str = "\"all-pairs\" or \"same-time\"";
}
impl Word for blend::Window {
    const EXPECTED: &'static str = "\"span\" or \"closest[:W]\"";
}
impl Word for blend::PathKind {
    const EXPECTED: &'static str = "\"follow\" or \"thesis\"";
}
impl Word for concat_planner::Strategy {
    const EXPECTED: &'static str = "\"exhaustive\", \"bfs\", \"astar\" or \"beam:K\"";
}

/// `text` parsed by `T`'s `FromStr`, a refusal as `KEYWORD: REASON`.
fn parse<T: FromStr<Err: SettingError + Display>>(text: &str) -> PyResult<T> {
    text.parse::<T>().map_err(|e| {
        value_error(match e.setting() {
            Some((name, reason)) => format!("{}: {reason}", keyword_of(name).unwrap_or(name)),
            None => e.to_string(),
        })
    })
}

impl<T: Word> FromPyObject<'_, '_> for Wrap<T> {
    type Error = PyErr;

    fn extract(ob: Borrowed<'_, '_, PyAny>) -> PyResult<Self> {
        match ob.cast::<PyString>() {
            Ok(s) => parse(&s.to_cow()?).map(Wrap),
            Err(_) => Err(PyTypeError::new_err(format!(
                "expected {}, got {}",
                T::EXPECTED,
                ob.repr().map_or_else(|_| "?".into(), |r| r.to_string())
            ))),
        }
    }
}

impl FromPyObject<'_, '_> for Wrap<PassThroughSetting> {
    type Error = PyErr;

    /// `"auto"`, `"off"` or a kernel length as a word, or a number (0 is
    /// off); not a bool.
    fn extract(ob: Borrowed<'_, '_, PyAny>) -> PyResult<Self> {
        if let Ok(s) = ob.cast::<PyString>() {
            return parse(&s.to_cow()?).map(Wrap);
        }
        if ob.is_instance_of::<PyBool>() {
            return Err(value_error(
                "pass_through: expected \"auto\", \"off\" or a kernel length, not a bool",
            ));
        }
        match ob.extract::<f64>() {
            Ok(l) => PassThroughSetting::from_length(l)
                .map(Wrap)
                .map_err(|e| value_error(crate::errors::worded(&e))),
            Err(_) => Err(value_error(
                "pass_through: expected \"auto\", \"off\" or a kernel length",
            )),
        }
    }
}
