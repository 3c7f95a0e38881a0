//! `Result`: a solved state's mesh and fields as numpy arrays, its summary and load steps;
//! read back from a run's directory, and sampled at points.

use std::path::Path;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{by_name, from_json, matrix, vector};
use crate::errors::{InputError, RunError, scenario_error};

/// A solved run's state: the mesh and every field as numpy arrays (owned by Python: moved,
/// not copied, out of the solve), the summary as a dict and the load steps as a list of dicts.
/// `probe` samples the displacement array itself on the kept space.
#[pyclass(name = "Result", module = "ecm_remodel")]
pub(crate) struct PyResult_ {
    space: fem::Space,
    #[pyo3(get)]
    summary: Py<PyDict>,
    #[pyo3(get)]
    steps: Py<PyList>,
    #[pyo3(get)]
    nodes: Py<PyArray2<f64>>,
    #[pyo3(get)]
    cells: Py<PyArray2<i64>>,
    #[pyo3(get)]
    displacement: Py<PyArray2<f64>>,
    #[pyo3(get)]
    deformed: Py<PyArray2<f64>>,
    #[pyo3(get)]
    det_f: Py<PyArray1<f64>>,
    #[pyo3(get)]
    density_ratio: Py<PyArray1<f64>>,
    #[pyo3(get)]
    lambda1: Py<PyArray1<f64>>,
    #[pyo3(get)]
    lambda2: Py<PyArray1<f64>>,
    #[pyo3(get)]
    phase: Py<PyArray1<i32>>,
    /// The run directory the result was written to or read from; None for a run in memory.
    #[pyo3(get)]
    pub(crate) run_dir: Option<std::path::PathBuf>,
}

/// The fields of a state as the result's arrays.
pub(crate) struct Arrays {
    pub(crate) det_f: Vec<f64>,
    pub(crate) density_ratio: Vec<f64>,
    pub(crate) lambda1: Vec<f64>,
    pub(crate) lambda2: Vec<f64>,
    pub(crate) phase: Vec<i32>,
}

impl PyResult_ {
    pub(crate) fn new(
        py: Python<'_>,
        space: fem::Space,
        u: Vec<f64>,
        fields: Arrays,
        summary_json: &str,
        steps_json: &str,
    ) -> PyResult<Self> {
        let nodes: Vec<f64> = space.nodes.iter().flat_map(|p| *p).collect();
        let deformed: Vec<f64> = space.deformed_nodes(&u).into_iter().flatten().collect();
        Ok(Self {
            summary: from_json(py, summary_json)?.cast_into::<PyDict>()?.unbind(),
            steps: from_json(py, steps_json)?.cast_into::<PyList>()?.unbind(),
            nodes: matrix(py, nodes, 2)?,
            cells: matrix(py, space.cell_node_rows(), space.degree.nodes_per_cell())?,
            displacement: matrix(py, u, 2)?,
            deformed: matrix(py, deformed, 2)?,
            det_f: vector(py, fields.det_f)?,
            density_ratio: vector(py, fields.density_ratio)?,
            lambda1: vector(py, fields.lambda1)?,
            lambda2: vector(py, fields.lambda2)?,
            phase: vector(py, fields.phase)?,
            space,
            run_dir: None,
        })
    }
}

/// A dataset of a results file.
fn dataset<T: hdf5::H5Type>(file: &hdf5::File, path: &str) -> PyResult<Vec<T>> {
    file.dataset(path)
        .and_then(|d| d.read_raw::<T>())
        .map_err(|e| RunError::new_err(format!("{path}: {e}")))
}

#[pymethods]
impl PyResult_ {
    /// The result in a run's output directory (or its `fields.h5`): the fields as written
    /// and `summary.json`.
    #[staticmethod]
    fn load(py: Python<'_>, run_dir: &str) -> PyResult<Self> {
        let path = Path::new(run_dir);
        let (h5, dir) = if path.is_dir() {
            (path.join("fields.h5"), path.to_path_buf())
        } else {
            (
                path.to_path_buf(),
                path.parent().unwrap_or(Path::new(".")).to_path_buf(),
            )
        };
        let stored = fem::io::read_fields(&h5).map_err(|e| RunError::new_err(e.to_string()))?;
        let (space, u) = stored
            .space()
            .map_err(|e| RunError::new_err(e.to_string()))?;
        let file = hdf5::File::open(&h5).map_err(|e| RunError::new_err(e.to_string()))?;
        let fields = Arrays {
            det_f: stored.det_f,
            density_ratio: dataset(&file, "fields/density_ratio")?,
            lambda1: dataset(&file, "fields/lambda1")?,
            lambda2: dataset(&file, "fields/lambda2")?,
            phase: dataset(&file, "fields/phase")?,
        };
        let summary = std::fs::read_to_string(dir.join("summary.json")).map_err(|e| {
            RunError::new_err(format!("{}: {e}", dir.join("summary.json").display()))
        })?;
        let steps = serde_json::from_str::<serde_json::Value>(&summary)
            .ok()
            .and_then(|v| v.get("steps").map(|s| s.to_string()))
            .unwrap_or_else(|| "[]".into());
        let mut result = Self::new(py, space, u, fields, &summary, &steps)?;
        result.run_dir = Some(dir);
        Ok(result)
    }

    /// The state at `points` ((n, 2)), or at `samples` points along `line` ((x0, y0), (x1,
    /// y1)), both in `frame` ("reference" or "deformed"), from the finite-element fields: a
    /// dict of arrays (`inside`, `reference`, `deformed`, `displacement`, `det_f`,
    /// `density_ratio`, `lambda1`, `lambda2`, `lambda2_direction`, and along a line
    /// `distance`), NaN where a point is outside the matrix.
    #[pyo3(signature = (points = None, frame = "reference", line = None, samples = 201))]
    fn probe<'py>(
        &self,
        py: Python<'py>,
        points: Option<Vec<[f64; 2]>>,
        frame: &str,
        line: Option<([f64; 2], [f64; 2])>,
        samples: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (points, distance) = match (points, line) {
            (Some(p), None) => (p, None),
            (None, Some((from, to))) => {
                if !(2..=100_000).contains(&samples) {
                    return Err(InputError::new_err(format!(
                        "samples = {samples}: allowed 2 to 100000"
                    )));
                }
                let along = scenarios::line_points(&scenarios::ProbeLine { from, to, samples });
                let distance: Vec<f64> = along.iter().map(|(d, _)| *d).collect();
                (along.into_iter().map(|(_, p)| p).collect(), Some(distance))
            }
            _ => return Err(InputError::new_err("give points or line, one of them")),
        };
        let frame = by_name(&fem::Frame::ALL, fem::Frame::name, frame, "frame")?;
        let u = self.displacement.bind(py).readonly();
        let u = u.as_slice().map_err(|e| RunError::new_err(e.to_string()))?;
        let states = scenarios::probe(&self.space, u, frame, &points).map_err(scenario_error)?;
        let nan2 = [f64::NAN; 2];
        let pairs = |f: &dyn Fn(&scenarios::PointState) -> [f64; 2]| -> Vec<f64> {
            states
                .iter()
                .flat_map(|s| s.as_ref().map_or(nan2, f))
                .collect()
        };
        let scalars = |f: &dyn Fn(&scenarios::PointState) -> f64| -> Vec<f64> {
            states
                .iter()
                .map(|s| s.as_ref().map_or(f64::NAN, f))
                .collect()
        };
        let out = PyDict::new(py);
        out.set_item(
            "inside",
            vector(py, states.iter().map(Option::is_some).collect())?,
        )?;
        out.set_item("reference", matrix(py, pairs(&|s| s.reference), 2)?)?;
        out.set_item("deformed", matrix(py, pairs(&|s| s.deformed), 2)?)?;
        out.set_item("displacement", matrix(py, pairs(&|s| s.displacement), 2)?)?;
        out.set_item(
            "lambda2_direction",
            matrix(py, pairs(&|s| s.lambda2_direction), 2)?,
        )?;
        out.set_item("det_f", vector(py, scalars(&|s| s.det_f))?)?;
        out.set_item("density_ratio", vector(py, scalars(&|s| s.density_ratio))?)?;
        out.set_item("lambda1", vector(py, scalars(&|s| s.lambda1))?)?;
        out.set_item("lambda2", vector(py, scalars(&|s| s.lambda2))?)?;
        if let Some(d) = distance {
            out.set_item("distance", vector(py, d)?)?;
        }
        Ok(out)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let summary = self.summary.bind(py);
        let get = |k: &str| {
            summary
                .get_item(k)
                .ok()
                .flatten()
                .map_or("?".to_string(), |v| v.to_string())
        };
        format!(
            "Result(scenario={}, energy={}, tether={}, cells={})",
            get("scenario"),
            get("energy"),
            get("tether"),
            get("cells")
        )
    }
}
