//! `Scenario`: presets, TOML and overrides, with the library's validation.

use std::path::Path;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use scenarios::Scenario;

use crate::errors::{InputError, scenario_error};

/// A scenario: geometry, mesh sizes, material, particles, loading and solver, validated.
#[pyclass(name = "Scenario", module = "ecm_remodel")]
#[derive(Clone)]
pub(crate) struct PyScenario {
    pub(crate) inner: Scenario,
}

/// A Python value as the TOML value a scenario field takes.
fn toml_value(value: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if let Ok(b) = value.extract::<bool>() {
        return Ok(toml::Value::Boolean(b));
    }
    if let Ok(i) = value.extract::<i64>() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(x) = value.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    if let Ok(s) = value.extract::<String>() {
        return Ok(toml::Value::String(s));
    }
    if let Ok(items) = value.extract::<Vec<Bound<'_, PyAny>>>() {
        let values = items.iter().map(toml_value).collect::<PyResult<_>>()?;
        return Ok(toml::Value::Array(values));
    }
    Err(InputError::new_err(format!(
        "{}: a scenario value is a number, a bool, a string or a list of them",
        value.repr()?
    )))
}

#[pymethods]
impl PyScenario {
    /// The preset `name` (see `presets()`), with `overrides` applied as by `set`: a keyword's
    /// `__` stands for a dot (`loading__steps=2`).
    #[staticmethod]
    #[pyo3(signature = (name, **overrides))]
    fn preset(name: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut s = Self {
            inner: scenarios::preset(name).map_err(scenario_error)?,
        };
        if let Some(kw) = overrides {
            for (key, value) in kw.iter() {
                let field = key.extract::<String>()?.replace("__", ".");
                s.set_field(&field, &value)?;
            }
        }
        Ok(s)
    }

    /// A scenario from TOML text, or from the file at that path; validated.
    #[staticmethod]
    fn from_toml(text_or_path: &str) -> PyResult<Self> {
        let path = Path::new(text_or_path);
        let text = if !text_or_path.contains('\n') && path.is_file() {
            std::fs::read_to_string(path).map_err(|e| {
                InputError::new_err(format!("cannot read scenario file {text_or_path}: {e}"))
            })?
        } else {
            text_or_path.to_string()
        };
        let inner = Scenario::from_toml(&text).map_err(scenario_error)?;
        Ok(Self { inner })
    }

    /// The scenario as TOML, as `scenario.toml` holds it.
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Sets `field` and validates, as a sweep's axis would: `contraction` (percent of each
    /// radius), `centre_distance`, `mesh_scale`, or a dotted path into the TOML
    /// (`particles.k`, `loading.steps`). Raises InputError naming the field. Returns self.
    fn set<'py>(
        mut slf: PyRefMut<'py, Self>,
        field: &str,
        value: &Bound<'py, PyAny>,
    ) -> PyResult<PyRefMut<'py, Self>> {
        slf.set_field(field, value)?;
        Ok(slf)
    }

    fn __repr__(&self) -> String {
        format!("Scenario({:?})", self.inner.name)
    }
}

impl PyScenario {
    fn set_field(&mut self, field: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = toml_value(value)?;
        let s = scenarios::sweep::set_field(self.inner.clone(), field, &v)
            .map_err(|e| InputError::new_err(format!("{field}: {}", e.chain())))?;
        s.validate()
            .map_err(|e| InputError::new_err(format!("{field}: {}", e.chain())))?;
        self.inner = s;
        Ok(())
    }
}
