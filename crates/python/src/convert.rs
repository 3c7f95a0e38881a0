//! Rust values as Python ones: numpy arrays moved rather than copied, JSON as dicts; and
//! Python strings as the library's named values.

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;

use crate::errors::InputError;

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

/// The value among `all` that `name` calls `value`, through the library type's own name
/// table; an InputError naming `what` and the allowed names otherwise.
pub(crate) fn by_name<T: Copy>(
    all: &[T],
    name: fn(T) -> &'static str,
    value: &str,
    what: &str,
) -> PyResult<T> {
    all.iter()
        .copied()
        .find(|&v| name(v) == value)
        .ok_or_else(|| {
            let names: Vec<String> = all.iter().map(|&v| format!("{:?}", name(v))).collect();
            let allowed = match names.split_last() {
                Some((last, [])) => last.clone(),
                Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
                None => String::new(),
            };
            InputError::new_err(format!("{what} = {value:?}: allowed {allowed}"))
        })
}
