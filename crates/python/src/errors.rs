//! The package's exceptions, and a library error as one of them.

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt};
use pyo3::prelude::*;
use scenarios::ScenarioError;

create_exception!(_native, Error, PyException, "An error of ecm_remodel.");
create_exception!(
    _native,
    InputError,
    Error,
    "Bad input: a scenario or value out of range; the message names the field and what is allowed (the command line's exit code 2)."
);
create_exception!(
    _native,
    RunError,
    Error,
    "A run that failed: a minimiser error, an inadmissible state, a file that cannot be read."
);

/// A scenario error as its Python exception, with every source in the message.
pub(crate) fn scenario_error(e: ScenarioError) -> PyErr {
    if matches!(e, ScenarioError::Interrupted { .. }) {
        return PyKeyboardInterrupt::new_err(e.chain());
    }
    if e.is_input() {
        InputError::new_err(e.chain())
    } else {
        RunError::new_err(e.chain())
    }
}
