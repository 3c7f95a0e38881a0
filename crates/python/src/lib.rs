//! `ecm_remodel._native`: the Python package's native module. Scenarios (presets, TOML,
//! overrides with the library's validation), runs in this process with their fields as numpy
//! arrays, results read back from a run's directory, sampling at points, and the energy
//! density over arrays of deformation gradients. The physics is the library crates'; this
//! converts and reports. `python/ecm_remodel/__init__.py` re-exports it with the docs.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::Matrix2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray3};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use scenarios::{Event, Parallelism, Scenario, ScenarioError};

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
fn scenario_error(e: ScenarioError) -> PyErr {
    if matches!(e, ScenarioError::Interrupted { .. }) {
        return PyKeyboardInterrupt::new_err(e.chain());
    }
    if e.is_input() {
        InputError::new_err(e.chain())
    } else {
        RunError::new_err(e.chain())
    }
}

/// The preset scenarios: (name, description) pairs.
#[pyfunction]
fn presets() -> Vec<(&'static str, &'static str)> {
    scenarios::PRESETS.to_vec()
}

/// A scenario: geometry, mesh sizes, material, particles, loading and solver, validated.
#[pyclass(name = "Scenario", module = "ecm_remodel")]
#[derive(Clone)]
struct PyScenario {
    inner: Scenario,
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

/// A solved run's state: the mesh and every field as numpy arrays (owned by Python: moved,
/// not copied, out of the solve), the summary as a dict and the load steps as a list of dicts.
#[pyclass(name = "Result", module = "ecm_remodel")]
struct PyResult_ {
    space: fem::Space,
    u: Vec<f64>,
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
}

/// `values` (rows of `cols`) as a read-only numpy array, moved rather than copied.
fn matrix<'py, T: numpy::Element>(
    py: Python<'py>,
    values: Vec<T>,
    cols: usize,
) -> PyResult<Py<PyArray2<T>>> {
    let rows = values.len().checked_div(cols).unwrap_or(0);
    let a = values.into_pyarray(py).reshape([rows, cols])?;
    a.call_method1("setflags", (false,))?;
    Ok(a.unbind())
}

fn vector<'py, T: numpy::Element>(py: Python<'py>, values: Vec<T>) -> PyResult<Py<PyArray1<T>>> {
    let a = values.into_pyarray(py);
    a.call_method1("setflags", (false,))?;
    Ok(a.unbind())
}

/// JSON text as Python objects.
fn from_json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// The fields of a state as the result's arrays.
struct Arrays {
    det_f: Vec<f64>,
    density_ratio: Vec<f64>,
    lambda1: Vec<f64>,
    lambda2: Vec<f64>,
    phase: Vec<i32>,
}

impl PyResult_ {
    fn new(
        py: Python<'_>,
        space: fem::Space,
        u: Vec<f64>,
        fields: Arrays,
        summary_json: &str,
        steps_json: &str,
    ) -> PyResult<Self> {
        let npc = space.degree.nodes_per_cell();
        let nodes: Vec<f64> = space.nodes.iter().flat_map(|p| *p).collect();
        let cells: Vec<i64> = space
            .cell_nodes
            .iter()
            .flat_map(|c| c[..npc].iter().map(|&n| n as i64))
            .collect();
        let deformed: Vec<f64> = space
            .nodes
            .iter()
            .enumerate()
            .flat_map(|(n, p)| [p[0] + u[2 * n], p[1] + u[2 * n + 1]])
            .collect();
        Ok(Self {
            summary: from_json(py, summary_json)?.cast_into::<PyDict>()?.unbind(),
            steps: from_json(py, steps_json)?.cast_into::<PyList>()?.unbind(),
            nodes: matrix(py, nodes, 2)?,
            cells: matrix(py, cells, npc)?,
            displacement: matrix(py, u.clone(), 2)?,
            deformed: matrix(py, deformed, 2)?,
            det_f: vector(py, fields.det_f)?,
            density_ratio: vector(py, fields.density_ratio)?,
            lambda1: vector(py, fields.lambda1)?,
            lambda2: vector(py, fields.lambda2)?,
            phase: vector(py, fields.phase)?,
            space,
            u,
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
            det_f: dataset(&file, "fields/det_F")?,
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
        Self::new(py, space, u, fields, &summary, &steps)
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
        let frame = match frame {
            "reference" => fem::Frame::Reference,
            "deformed" => fem::Frame::Deformed,
            other => {
                return Err(InputError::new_err(format!(
                    "frame = {other:?}: allowed \"reference\" or \"deformed\""
                )));
            }
        };
        let states =
            scenarios::probe(&self.space, &self.u, frame, &points).map_err(scenario_error)?;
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

/// One line on stderr per event worth a line, as the command line prints them.
fn print_event(e: &Event) {
    match e {
        Event::Meshed {
            cells, unknowns, ..
        } => {
            eprintln!("mesh: {cells} cells, {unknowns} unknowns");
        }
        Event::StepStarted {
            step,
            steps,
            contraction_percent,
        } => eprintln!("load step {step}/{steps}: contraction {contraction_percent:.1} %"),
        Event::StepFinished { step, record } => eprintln!(
            "load step {step}: energy {:.10e}, {} iterations, {}",
            record.energy, record.iterations, record.termination
        ),
        Event::Refined {
            cycle,
            cycles,
            cells,
        } => {
            eprintln!("adaptive refinement {cycle}/{cycles}: {cells} cells");
        }
        _ => {}
    }
}

/// The tqdm bar of a run: made at the first load step (its total the run's steps), advanced
/// with the energy at each step's end.
fn step_bar(
    py: Python<'_>,
    tqdm: &Py<PyAny>,
    bar: &std::sync::Mutex<Option<Py<PyAny>>>,
    e: &Event,
) -> PyResult<()> {
    let mut bar = bar
        .lock()
        .map_err(|_| RunError::new_err("the progress bar's lock"))?;
    match e {
        Event::StepStarted { steps, .. } if bar.is_none() => {
            let kwargs = PyDict::new(py);
            kwargs.set_item("total", steps)?;
            kwargs.set_item("unit", "step")?;
            kwargs.set_item("desc", "load steps")?;
            *bar = Some(tqdm.bind(py).call((), Some(&kwargs))?.unbind());
        }
        Event::StepFinished { record, .. } => {
            if let Some(b) = bar.as_ref() {
                let b = b.bind(py);
                b.call_method1(
                    "set_postfix_str",
                    (format!("energy {:.8e}", record.energy),),
                )?;
                b.call_method1("update", (1,))?;
            }
        }
        _ => {}
    }
    Ok(())
}

/// Runs `scenario` in this process and returns its result; nothing is written. `progress`
/// shows the load steps (a tqdm bar where tqdm is installed, else lines on stderr); `threads` (default: all cores) sizes the pool. Ctrl-C
/// stops it at the next iteration and raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (scenario, progress = true, threads = None))]
fn run(
    py: Python<'_>,
    scenario: &PyScenario,
    progress: bool,
    threads: Option<usize>,
) -> PyResult<PyResult_> {
    let s = scenario.inner.clone();
    let stop = AtomicBool::new(false);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| RunError::new_err(format!("cannot start the thread pool: {e}")))?;
    // A tqdm bar over the load steps where tqdm is installed; the command line's lines else.
    let tqdm = if progress {
        py.import("tqdm")
            .and_then(|m| m.getattr("tqdm"))
            .ok()
            .map(Bound::unbind)
    } else {
        None
    };
    let bar: std::sync::Mutex<Option<Py<PyAny>>> = std::sync::Mutex::new(None);
    let solve = || {
        let mut on_event = |e: Event| match &tqdm {
            Some(tqdm) => Python::attach(|py| {
                let _ = step_bar(py, tqdm, &bar, &e);
            }),
            None if progress => print_event(&e),
            None => {}
        };
        let mut save = |_: &scenarios::Checkpoint| Ok(());
        let mut checkpointing = scenarios::Checkpointing {
            every_iterations: 0,
            every: None,
            save: &mut save,
            stop: Some(&stop),
        };
        // On a thread of the pool, as the command line solves (a quarter faster than beside it).
        pool.install(|| {
            let run = scenarios::run(
                &s,
                Parallelism::Rayon,
                &mut on_event,
                None,
                Some(&mut checkpointing),
            )?;
            // The keys of summary.json where the run has them: the analysis, with the energy's
            // total as `energy` and its parts as `energy_parts`.
            let mut summary = serde_json::to_value(&run.analysis).unwrap_or_default();
            if let Some(map) = summary.as_object_mut() {
                if let Some(parts) = map.remove("energy") {
                    map.insert("energy_parts".into(), parts);
                }
                map.insert("scenario".into(), s.name.clone().into());
                map.insert("energy".into(), run.analysis.energy.total.into());
                map.insert("evaluations".into(), run.evaluations().into());
                map.insert("converged".into(), run.converged().into());
                map.insert("wall_time_s".into(), run.solution.wall_time_s.into());
            }
            let steps = serde_json::to_string(&run.solution.steps).unwrap_or_else(|_| "[]".into());
            Ok::<_, ScenarioError>((run, summary.to_string(), steps))
        })
    };
    // Python sees Ctrl-C only on its main thread: this one waits there, without the GIL, and
    // raises the solve's stop flag when a signal is pending.
    let outcome = py.detach(|| {
        std::thread::scope(|scope| {
            let solving = scope.spawn(solve);
            while !solving.is_finished() {
                std::thread::sleep(std::time::Duration::from_millis(50));
                if Python::attach(|py| py.check_signals()).is_err() {
                    stop.store(true, Ordering::Relaxed);
                }
            }
            solving.join()
        })
    });
    if let Some(b) = bar.lock().map(|mut b| b.take()).ok().flatten() {
        let _ = b.bind(py).call_method0("close");
    }
    let outcome = outcome.map_err(|_| RunError::new_err("the solve panicked"))?;
    let (run, summary, steps) = outcome.map_err(scenario_error)?;
    let fields = Arrays {
        det_f: run.fields.det_f,
        density_ratio: run.fields.density_ratio,
        lambda1: run.fields.lambda1,
        lambda2: run.fields.lambda2,
        phase: run.fields.phase,
    };
    PyResult_::new(
        py,
        run.solution.space,
        run.solution.u,
        fields,
        &summary,
        &steps,
    )
}

/// W (n,) and P (n, 2, 2).
type EnergyAndStress<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, numpy::PyArray3<f64>>);

/// W and P = ∂W/∂F of a Table S1 preset at deformation gradients `f` ((n, 2, 2)): W as (n,)
/// and P as (n, 2, 2). W is +inf where det F ≤ 0.
#[pyfunction]
#[pyo3(signature = (f, preset = "bistable"))]
fn strain_energy<'py>(
    py: Python<'py>,
    f: PyReadonlyArray3<'py, f64>,
    preset: &str,
) -> PyResult<EnergyAndStress<'py>> {
    use energy::StrainEnergy;
    let density = match preset {
        "bistable" => energy::presets::bistable(),
        "monostable" => energy::presets::monostable(),
        other => {
            return Err(InputError::new_err(format!(
                "preset = {other:?}: allowed \"bistable\" or \"monostable\""
            )));
        }
    };
    let f = f.as_array();
    let shape = f.shape().to_vec();
    if shape[1..] != [2, 2] {
        return Err(InputError::new_err(format!(
            "f has shape {shape:?}: expected (n, 2, 2)"
        )));
    }
    let (mut w, mut p) = (
        Vec::with_capacity(shape[0]),
        Vec::with_capacity(4 * shape[0]),
    );
    for k in 0..shape[0] {
        let m = Matrix2::new(f[[k, 0, 0]], f[[k, 0, 1]], f[[k, 1, 0]], f[[k, 1, 1]]);
        let (wk, pk) = if m.determinant() > 0.0 {
            density.energy_and_stress(&m)
        } else {
            (f64::INFINITY, Matrix2::repeat(f64::NAN))
        };
        w.push(wk);
        p.extend([pk[(0, 0)], pk[(0, 1)], pk[(1, 0)], pk[(1, 1)]]);
    }
    let p = p.into_pyarray(py).reshape([shape[0], 2, 2])?;
    Ok((w.into_pyarray(py), p))
}

/// A sweep's spec from TOML text or a file, and its base scenario (a preset, or a file
/// relative to the spec's folder).
fn sweep_spec(text_or_path: &str) -> PyResult<(scenarios::sweep::SweepSpec, Scenario)> {
    let path = Path::new(text_or_path);
    let (text, dir) = if !text_or_path.contains('\n') && path.is_file() {
        let text = std::fs::read_to_string(path).map_err(|e| {
            InputError::new_err(format!("cannot read sweep spec {text_or_path}: {e}"))
        })?;
        (text, path.parent().unwrap_or(Path::new(".")).to_path_buf())
    } else {
        (text_or_path.to_string(), std::path::PathBuf::from("."))
    };
    let spec = scenarios::sweep::SweepSpec::from_toml(&text).map_err(scenario_error)?;
    let file = dir.join(&spec.base);
    let base = if spec.base.ends_with(".toml") || file.is_file() {
        let text = std::fs::read_to_string(&file).map_err(|e| {
            InputError::new_err(format!(
                "base = {:?}: cannot read {}: {e}",
                spec.base,
                file.display()
            ))
        })?;
        Scenario::from_toml(&text)
    } else {
        scenarios::preset(&spec.base)
    }
    .map_err(|e| InputError::new_err(format!("base = {:?}: {}", spec.base, e.chain())))?;
    Ok((spec, base))
}

/// A sweep (the `ecm-remodel sweep` spec, as text or a file): every point solved in this
/// process, points in parallel over `threads`, then the refinement rounds' midpoints where the
/// tether flag changes. A list of rows, one per point in the order solved: the swept fields,
/// the measures of `sweep.csv` (`None` where a point failed) and `error`. Nothing is written.
#[pyfunction]
#[pyo3(signature = (spec, progress = true, threads = None))]
fn sweep<'py>(
    py: Python<'py>,
    spec: &str,
    progress: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    use rayon::prelude::*;
    use scenarios::sweep::{Point, PointMeasures};
    let (spec, base) = sweep_spec(spec)?;
    for p in &spec.points {
        spec.scenario_at(&base, p).map_err(scenario_error)?;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| RunError::new_err(format!("cannot start the thread pool: {e}")))?;
    let solve = |p: &Point| -> Result<PointMeasures, String> {
        let s = spec.scenario_at(&base, p).map_err(|e| e.chain())?;
        let run = scenarios::run(&s, Parallelism::Serial, &mut |_| {}, None, None)
            .map_err(|e| e.chain())?;
        Ok(PointMeasures::of(&run))
    };
    let rounds = spec.refine.as_ref().map_or(0, |r| r.rounds);
    let mut done: Vec<(Point, bool)> = Vec::new();
    let mut rows: Vec<(Point, Result<PointMeasures, String>)> = Vec::new();
    for round in 0..=rounds {
        let batch = if round == 0 {
            spec.points.clone()
        } else {
            spec.bisect(&done)
        };
        if batch.is_empty() {
            break;
        }
        if progress {
            eprintln!(
                "sweep {}: round {round}/{rounds}, {} points",
                spec.name,
                batch.len()
            );
        }
        let solved: Vec<_> = py
            .detach(|| pool.install(|| batch.par_iter().map(|p| (p.clone(), solve(p))).collect()));
        for (p, r) in solved {
            if let Ok(m) = &r {
                done.push((p.clone(), m.tether));
            }
            rows.push((p, r));
        }
    }
    let out = PyList::empty(py);
    for (p, r) in rows {
        let mut row = serde_json::Map::new();
        for (f, v) in spec.fields.iter().zip(&p.0) {
            row.insert(f.clone(), serde_json::to_value(v).unwrap_or_default());
        }
        let measures = r
            .as_ref()
            .ok()
            .map(|m| serde_json::to_value(m).unwrap_or_default());
        for m in PointMeasures::COLUMNS {
            let value = measures.as_ref().and_then(|v| v.get(m.name()).cloned());
            row.insert(m.name().into(), value.unwrap_or(serde_json::Value::Null));
        }
        row.insert("error".into(), r.err().unwrap_or_default().into());
        out.append(from_json(py, &serde_json::Value::Object(row).to_string())?)?;
    }
    Ok(out)
}

/// The energy landscape of a density, as `ecm-remodel energy --json` reports it: the
/// parameters, the wells and the rank-one connections between them, the uniaxial curve and
/// its stability, and, at `stretches` ((λ1, λ2) pairs), the Knowles–Sternberg ellipticity test.
#[pyfunction]
#[pyo3(signature = (preset = "bistable", fibre_law = "paper", stretches = None))]
fn landscape<'py>(
    py: Python<'py>,
    preset: &str,
    fibre_law: &str,
    stretches: Option<Vec<(f64, f64)>>,
) -> PyResult<Bound<'py, PyAny>> {
    let named = |all: &[(&'static str, usize)], value: &str, what: &str| {
        all.iter()
            .find(|(n, _)| *n == value)
            .map(|&(_, k)| k)
            .ok_or_else(|| {
                let names: Vec<&str> = all.iter().map(|(n, _)| *n).collect();
                InputError::new_err(format!("{what} = {value:?}: allowed {}", names.join(", ")))
            })
    };
    let presets: Vec<(&str, usize)> = energy::Preset::ALL
        .iter()
        .enumerate()
        .map(|(k, p)| (p.name(), k))
        .collect();
    let laws: Vec<(&str, usize)> = energy::FibreLawKind::ALL
        .iter()
        .enumerate()
        .map(|(k, l)| (l.name(), k))
        .collect();
    let spec = energy::DensitySpec {
        preset: energy::Preset::ALL[named(&presets, preset, "preset")?],
        fibre_law: energy::FibreLawKind::ALL[named(&laws, fibre_law, "fibre_law")?],
        a: None,
        penalty_a: None,
        penalty_b: None,
        no_penalty: false,
        average_points: 256,
    };
    let density = spec
        .build()
        .map_err(|e| InputError::new_err(e.to_string()))?;
    let report = energy::landscape(&density, stretches.as_deref())
        .map_err(|e| InputError::new_err(e.to_string()))?;
    let text = serde_json::to_string(&report).map_err(|e| RunError::new_err(e.to_string()))?;
    from_json(py, &text)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("Error", m.py().get_type::<Error>())?;
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("RunError", m.py().get_type::<RunError>())?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(strain_energy, m)?)?;
    m.add_function(wrap_pyfunction!(landscape, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_class::<PyScenario>()?;
    m.add_class::<PyResult_>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
