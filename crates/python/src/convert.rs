//! Rust values as Python ones: numpy arrays moved rather than copied, JSON as dicts.

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;

/// `values` (rows of `cols`) as a read-only numpy array, moved rather than copied.
pub(crate) fn matrix<'py, T: numpy::Element>(
    py: Python<'py>,
    values: Vec<T>,
    cols: usize,
) -> PyResult<Py<PyArray2<T>>> {
    let rows = values.len().checked_div(cols).unwrap_or(0);
    let a = values.into_pyarray(py).reshape([rows, cols])?;
    a.call_method1("setflags", (false,))?;
    Ok(a.unbind())
}

pub(crate) fn vector<'py, T: numpy::Element>(
    py: Python<'py>,
    values: Vec<T>,
) -> PyResult<Py<PyArray1<T>>> {
    let a = values.into_pyarray(py);
    a.call_method1("setflags", (false,))?;
    Ok(a.unbind())
}

/// JSON text as Python objects.
pub(crate) fn from_json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}
