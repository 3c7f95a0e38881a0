//! Stage 5, the load steps: one minimisation per step from the previous state, the load
//! changed in place, each step's state measured, with checkpoints and the stop flag.

use std::time::Instant;

use super::*;
use crate::error::chain;

/// What the load steps produced.
pub struct LoadSteps {
    /// Unknowns after the last step.
    pub x: Vec<f64>,
    pub steps: Vec<StepRecord>,
    pub history: Vec<HistoryRow>,
    /// With `loading.save_steps`, the state after each step run in this call (a resumed run
    /// lacks the steps before its checkpoint), read under the step's own load.
    pub saved: Vec<SavedStep>,
}

/// The start of the load steps of a fresh run: step 1 from `x`.
pub fn first_step(s: &Scenario, x: Vec<f64>, initial_guess_evaluations: usize) -> Checkpoint {
    Checkpoint {
        format: CHECKPOINT_FORMAT,
        scenario: s.to_toml(),
        step: 1,
        iterations_in_step: 0,
        evaluations_in_step: 0,
        x,
        steps: Vec::new(),
        history: Vec::new(),
        initial_guess_evaluations,
        wall_time_s: 0.0,
    }
}

/// Stage 5: one minimisation per load step, each from the previous state; the load changes
/// in place (the free set, and so x, is the same at every step).
pub fn load_steps(
    s: &Scenario,
    mesh: &Mesh,
    f: &mut EnergyFunctional<FibreDensity>,
    x: Vec<f64>,
    preconditioner: Option<&dyn Preconditioner>,
    parallelism: Parallelism,
    progress: &mut dyn FnMut(Event),
) -> Result<LoadSteps, ScenarioError> {
    load_steps_from(
        s,
        mesh,
        f,
        first_step(s, x, 0),
        preconditioner,
        parallelism,
        progress,
        None,
    )
}

/// [`load_steps`] from a checkpoint (a fresh run's is [`first_step`]), saving checkpoints as
/// `checkpointing` says: at every step boundary, periodically, and when its stop flag is
/// raised (then the run ends with [`ScenarioError::Interrupted`]).
// Each stage is a plain function of what it reads (MODEL.md's stages); a struct of these
// arguments would be built by both callers only to be taken apart here.
#[allow(clippy::too_many_arguments)]
pub fn load_steps_from(
    s: &Scenario,
    mesh: &Mesh,
    f: &mut EnergyFunctional<FibreDensity>,
    mut start: Checkpoint,
    preconditioner: Option<&dyn Preconditioner>,
    parallelism: Parallelism,
    progress: &mut dyn FnMut(Event),
    mut checkpointing: Option<&mut Checkpointing<'_>>,
) -> Result<LoadSteps, ScenarioError> {
    let m = method(s.solver.method);
    let path = load_path(s);
    check_start(&start, path.len(), f.dim())?;
    let run = RunRecord {
        scenario_toml: s.to_toml(),
        initial_guess_evaluations: start.initial_guess_evaluations,
        wall_time_before_s: start.wall_time_s,
        started: Instant::now(),
    };
    // The start's vectors become the run's; its step and counters stay to resume from.
    let mut x = std::mem::take(&mut start.x);
    let mut steps = std::mem::take(&mut start.steps);
    let mut history = std::mem::take(&mut start.history);
    let wells = wells_of(f.density());
    let mut saved = Vec::new();
    for (k, contraction) in path.iter().enumerate().skip(start.step - 1) {
        let step = k + 1;
        let (iterations_before, evaluations_before) = start.done_in_step(step);
        // Every step sets its load, so the stage can run again (a cycle, a restart) on a
        // functional left at any load.
        f.set_load(&Load::contraction(contraction.clone()))
            .map_err(ScenarioError::Discretisation)?;
        let contraction_percent = s.percent_of(contraction);
        progress(Event::StepStarted {
            step,
            steps: path.len(),
            contraction_percent,
        });
        let stopping = step_stopping(s, iterations_before);
        let step_start = Instant::now();
        let (r, cause) = {
            let mut observer = StepObserver {
                step,
                history: &mut history,
                progress: &mut *progress,
                every: 10,
                iterations_before,
                evaluations_before,
                checkpointing: checkpointing.as_deref_mut(),
                record: &run,
                steps: &steps,
                last_save: Instant::now(),
                since_save: 0,
                cause: None,
            };
            let r = m
                .minimize(
                    &FeObjective::new(f, parallelism),
                    x,
                    &stopping,
                    preconditioner,
                    &mut [&mut observer],
                )
                .map_err(|source| minimize_error(source, step, iterations_before))?;
            (r, observer.cause)
        };
        stopped_by(cause, step)?;
        if !r.value.is_finite() || r.x.iter().any(|v| !v.is_finite()) {
            return Err(ScenarioError::NotFinite { step });
        }
        let iterations = iterations_before + r.iterations;
        let evaluations = evaluations_before + r.evaluations;
        if history
            .last()
            .is_none_or(|h| h.step != step || h.iteration != iterations)
        {
            history.push(HistoryRow::at_end(step, iterations, evaluations, &r));
        }
        let wall_time_s = step_start.elapsed().as_secs_f64();
        let (fields, measures) = step_measures(s, mesh, f, &r.x, &wells);
        let record = StepRecord {
            step,
            contraction_percent,
            energy: r.value,
            iterations,
            evaluations,
            hessian_products: r.hessian_products,
            grad_inf_norm: r.grad_inf_norm,
            termination: r.termination,
            converged: r.termination.converged(),
            wall_time_s,
            measures,
        };
        progress(Event::StepFinished {
            step,
            record: Box::new(record.clone()),
        });
        steps.push(record);
        if s.loading.save_steps {
            // The fields measured above, and the displacement under this step's load.
            saved.push(SavedStep {
                step,
                u: f.dofs().expand(&r.x),
                fields,
            });
        }
        x = r.x;
        if let Some(c) = checkpointing.as_deref_mut() {
            if step < path.len() {
                save_before_step(c, &run, step + 1, &steps, &x, &history)?;
            }
        }
    }
    Ok(LoadSteps {
        x,
        steps,
        history,
        saved,
    })
}

/// The stopping rule of one load step, less the iterations a resumed step has already done.
fn step_stopping(s: &Scenario, iterations_before: usize) -> Stopping {
    Stopping {
        gradient_tolerance: s.solver.gradient_tolerance,
        max_iterations: s.solver.max_iterations.saturating_sub(iterations_before),
        confirm_iterations: s.solver.confirm_iterations,
        ..Default::default()
    }
}

/// A failed minimisation of load step `step` as the scenario's error.
fn minimize_error(
    source: optim::OptimError,
    step: usize,
    iterations_before: usize,
) -> ScenarioError {
    match source {
        // A state saved inside a step had finite energy: the file was changed.
        optim::OptimError::NonFiniteStart { value } if iterations_before > 0 => {
            ScenarioError::CheckpointMismatch(format!(
                "its state has energy {value} (an inverted cell or a non-finite value), which no run saves"
            ))
        }
        source => ScenarioError::Solve { step, source },
    }
}

/// The error a step's observer stopped it with, if any.
fn stopped_by(cause: Option<StopCause>, step: usize) -> Result<(), ScenarioError> {
    match cause {
        Some(StopCause::Interrupted(saved)) => Err(ScenarioError::Interrupted {
            step,
            checkpoint_error: saved.err().map(|e| chain(e.as_ref())),
        }),
        Some(StopCause::SaveFailed(source)) => Err(ScenarioError::Checkpoint { source }),
        None => Ok(()),
    }
}

/// A checkpoint to resume from fits the load path (`steps` steps) and the functional (`dim`
/// unknowns).
fn check_start(start: &Checkpoint, steps: usize, dim: usize) -> Result<(), ScenarioError> {
    start.check(steps)?;
    if start.x.len() != dim {
        return Err(ScenarioError::CheckpointMismatch(format!(
            "it holds {} unknowns, the scenario's mesh has {dim}",
            start.x.len(),
        )));
    }
    Ok(())
}

/// At the boundary before load step `next`: the checkpoint of the state `x` reached, then
/// the stop flag asked.
fn save_before_step(
    c: &mut Checkpointing<'_>,
    run: &RunRecord,
    next: usize,
    steps: &[StepRecord],
    x: &[f64],
    history: &[HistoryRow],
) -> Result<(), ScenarioError> {
    (c.save)(&run.checkpoint(steps, next, 0, 0, x, history))
        .map_err(|source| ScenarioError::Checkpoint { source })?;
    if c.stop_requested() {
        return Err(ScenarioError::Interrupted {
            step: next,
            checkpoint_error: None,
        });
    }
    Ok(())
}

/// The cell fields of the state `x` at the end of a step, and its measures.
fn step_measures(
    s: &Scenario,
    mesh: &Mesh,
    f: &EnergyFunctional<FibreDensity>,
    x: &[f64],
    wells: &[(f64, f64)],
) -> (CellFields, StepMeasures) {
    let fields = state_fields(f, x, wells);
    let analysis = analyse_state(&s.geometry.holes, mesh, f, x, &fields, Vec::new());
    (fields, StepMeasures::from(&analysis))
}
