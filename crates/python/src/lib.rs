//! `ecm_remodel._native`: the Python package's native module. Scenarios (presets, TOML,
//! overrides with the library's validation), runs in this process with their fields as numpy
//! arrays, results read back from a run's directory, sampling at points, and the energy
//! density over arrays of deformation gradients. The physics is the library crates'; this
//! converts and reports. `python/ecm_remodel/__init__.py` re-exports it with the docs.

//!
//! | module | owns |
//! |---|---|
//! | `errors` | `Error`, `InputError`, `RunError`, and a library error as one of them |
//! | `convert` | read-only numpy arrays moved out of Rust vectors, JSON as Python objects |
//! | `scenario` | `Scenario` |
//! | `result` | `Result`: arrays, summary, steps, `load`, `probe` |
//! | `run` | `run` and `sweep` |
//! | `density` | `strain_energy` and `landscape` |

mod convert;
mod density;
mod errors;
mod result;
mod run;
mod scenario;

use pyo3::prelude::*;

use errors::{Error, InputError, RunError};

/// The preset scenarios: (name, description) pairs.
#[pyfunction]
fn presets() -> Vec<(&'static str, &'static str)> {
    scenarios::PRESETS.to_vec()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("Error", m.py().get_type::<Error>())?;
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("RunError", m.py().get_type::<RunError>())?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(density::strain_energy, m)?)?;
    m.add_function(wrap_pyfunction!(density::landscape, m)?)?;
    m.add_function(wrap_pyfunction!(run::sweep, m)?)?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<result::PyResult_>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
