//! `run` and `sweep`: solves in this process, on a thread of their own pool, with progress and
//! Ctrl-C.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use scenarios::{Event, Parallelism, Scenario, ScenarioError};

use crate::convert::from_json;
use crate::errors::{InputError, RunError, scenario_error};
use crate::result::{Arrays, PyResult_};
use crate::scenario::PyScenario;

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

/// A run directory's error as its Python exception, naming `out` where the command line
/// names `--out`.
fn dir_error(e: &anyhow::Error) -> PyErr {
    let message = format!("{e:#}");
    let message = match message.strip_prefix("--out ") {
        Some(rest) => format!("out = {rest}"),
        None => message,
    };
    if cli::embed::is_input_error(e) {
        InputError::new_err(message)
    } else {
        RunError::new_err(message)
    }
}

/// The error of a run into `out` that failed with `e`: its directory abandoned, and where a
/// checkpoint stays, the message says how to continue it.
fn abandoned(
    py: Python<'_>,
    dir: cli::embed::RunDirectory,
    s: &Scenario,
    out: Option<&Path>,
    e: ScenarioError,
) -> PyErr {
    let message = e.chain();
    let error = scenario_error(e);
    let Some(kept) = dir.abandon(s, &anyhow::anyhow!("{message}")) else {
        return error;
    };
    let how = format!(
        "{message}; the last checkpoint is in {}: continue with `ecm-remodel run --resume {}`",
        kept.display(),
        out.unwrap_or(Path::new("")).display()
    );
    if error.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
        pyo3::exceptions::PyKeyboardInterrupt::new_err(how)
    } else if error.is_instance_of::<InputError>(py) {
        InputError::new_err(how)
    } else {
        RunError::new_err(how)
    }
}

/// Runs `scenario` in this process and returns its result. With `out` (a directory) it also
/// writes what `ecm-remodel run --out OUT` writes, checkpoints included, and the result's
/// `run_dir` is that directory; without it nothing is written. `progress` shows the load steps
/// (a tqdm bar where tqdm is installed, else lines on stderr); `threads` (default: all cores)
/// sizes the pool. Ctrl-C stops it at the next iteration and raises KeyboardInterrupt; with
/// `out` the last checkpoint stays, and `ecm-remodel run --resume OUT` continues it.
#[pyfunction]
#[pyo3(signature = (scenario, out = None, progress = true, threads = None))]
pub fn run(
    py: Python<'_>,
    scenario: &PyScenario,
    out: Option<std::path::PathBuf>,
    progress: bool,
    threads: Option<usize>,
) -> PyResult<PyResult_> {
    let s = scenario.inner.clone();
    let mut run_dir = None;
    let dir = match &out {
        Some(target) => {
            Some(cli::embed::RunDirectory::create(target, &s).map_err(|e| dir_error(&e))?)
        }
        None => None,
    };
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
        let mut save = |c: &scenarios::Checkpoint| match &dir {
            Some(d) => d.save_checkpoint(c).map_err(Into::into),
            None => Ok(()),
        };
        // Into a directory, as the command line by default: a checkpoint every 60 s too.
        let mut checkpointing = scenarios::Checkpointing {
            every_iterations: 0,
            every: dir.is_some().then(|| std::time::Duration::from_secs(60)),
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
            let summary = cli::embed::summary_json(&s, &run);
            let steps = serde_json::to_string(&run.solution.steps).unwrap_or_else(|_| "[]".into());
            Ok::<_, ScenarioError>((run, summary, steps))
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
    let (run, summary, steps) = match (outcome, dir) {
        (Ok(solved), None) => solved,
        (Ok(solved), Some(d)) => {
            let path = py
                .detach(|| d.finish(&s, &solved.0))
                .map_err(|e| dir_error(&e))?;
            run_dir = Some(path);
            solved
        }
        (Err(e), None) => return Err(scenario_error(e)),
        (Err(e), Some(d)) => return Err(abandoned(py, d, &s, out.as_deref(), e)),
    };
    let fields = Arrays {
        det_f: run.fields.det_f,
        density_ratio: run.fields.density_ratio,
        lambda1: run.fields.lambda1,
        lambda2: run.fields.lambda2,
        phase: run.fields.phase,
    };
    let mut result = PyResult_::new(
        py,
        run.solution.space,
        run.solution.u,
        fields,
        &summary,
        &steps,
    )?;
    result.run_dir = run_dir;
    Ok(result)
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
pub fn sweep<'py>(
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
