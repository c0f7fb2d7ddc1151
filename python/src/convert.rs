//! NumPy arrays in and out: any array-like of real numbers (any float or
//! integer dtype, any layout) is converted once to contiguous float64;
//! results are new float64 arrays the caller owns.

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray2, PyArray3, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyString;

use crate::errors::value_error;

/// A real array-like as contiguous float64 values and its shape; `what`
/// names the argument in errors.
pub(crate) fn array(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let py = obj.py();
    // A contiguous float64 array needs no conversion.
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        if a.is_c_contiguous() {
            let ro = a.readonly();
            if let Ok(values) = ro.as_slice() {
                return Ok((ro.shape().to_vec(), values.to_vec()));
            }
        }
    }
    if obj.is_instance_of::<PyString>() {
        return Err(value_error(format!(
            "{what}: expected an array of numbers, got a string"
        )));
    }
    let np = py.import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj,))
        .map_err(|_| value_error(format!("{what}: expected an array of numbers")))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u" | "b") {
        let dtype = arr.getattr("dtype")?.str()?.to_string();
        return Err(value_error(format!(
            "{what}: expected real numbers, got an array of dtype {dtype}"
        )));
    }
    let contiguous = np.call_method1("ascontiguousarray", (arr, "float64"))?;
    let a = contiguous
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| value_error(format!("{what}: could not be converted to float64")))?;
    let ro = a.readonly();
    let shape = ro.shape().to_vec();
    let values = ro
        .as_slice()
        .map_err(|_| value_error(format!("{what}: could not be read as a contiguous array")))?
        .to_vec();
    Ok((shape, values))
}

/// A 2-D real array-like: (rows, columns, row-major values).
pub(crate) fn matrix(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(usize, usize, Vec<f64>)> {
    let (shape, values) = array(obj, what)?;
    match shape.as_slice() {
        [r, c] => Ok((*r, *c, values)),
        _ => Err(value_error(format!(
            "{what}: expected a 2-D array, got shape {}",
            fmt_shape(&shape)
        ))),
    }
}

/// A 1-D real array-like (a scalar is refused).
pub(crate) fn vector(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let (shape, values) = array(obj, what)?;
    match shape.as_slice() {
        [_] => Ok(values),
        _ => Err(value_error(format!(
            "{what}: expected a 1-D array, got shape {}",
            fmt_shape(&shape)
        ))),
    }
}

/// `(3, 2)` as Python writes a shape.
pub(crate) fn fmt_shape(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A new (rows, cols) float64 array.
pub(crate) fn to_matrix<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    values: Vec<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = Array2::from_shape_vec((rows, cols), values).map_err(value_error)?;
    Ok(a.into_pyarray(py))
}

/// A new (a, b, c) float64 array.
pub(crate) fn to_cube<'py>(
    py: Python<'py>,
    shape: (usize, usize, usize),
    values: Vec<f64>,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let a = Array3::from_shape_vec(shape, values).map_err(value_error)?;
    Ok(a.into_pyarray(py))
}

/// A `serde_json` value as the Python object `json.loads` would give.
pub(crate) fn json<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (v.to_string(),))
}
