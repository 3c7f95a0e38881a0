//! Checkpoints of a running solve, and the observer that takes them: everything a run needs to
//! continue where it stopped, saved at every load-step boundary, every so many iterations or
//! seconds, and when the caller's stop flag is raised (SIGINT, SIGTERM).
//!
//! What a checkpoint holds and what resuming from it gives:
//! - at a step boundary (`iterations_in_step == 0`): the state the next step starts from. Each
//!   step starts its method afresh, so the resumed run is bit-identical to an uninterrupted one.
//! - inside a step: the iterate x and the counters, not the method's memory (the CG direction,
//!   the L-BFGS pairs). The step restarts its method at x, so the resumed run reaches the same
//!   minimum to the gradient tolerance, along a slightly different path.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use optim::{IterationState, Observer};
use serde::{Deserialize, Serialize};

use crate::error::{SaveError, ScenarioError};
use crate::record::{Event, HistoryRow, StepRecord};

/// Format version of [`Checkpoint`]; a checkpoint of another version is refused. 2: meshes
/// come in a Hilbert order, so the unknowns of a format-1 checkpoint, regenerated on today's
/// mesh, would be another state's.
pub const CHECKPOINT_FORMAT: u32 = 2;

/// The state of a run, enough to continue it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub format: u32,
    /// The scenario, as TOML (what `scenario.toml` of the run holds).
    pub scenario: String,
    /// The load step in progress, from 1.
    pub step: usize,
    /// Iterations and evaluations the step in progress has done (0 at a step boundary).
    pub iterations_in_step: usize,
    pub evaluations_in_step: usize,
    /// The unknowns (free displacements, then free centres) at the checkpoint.
    pub x: Vec<f64>,
    /// The finished steps, and the history of all of them so far.
    pub steps: Vec<StepRecord>,
    pub history: Vec<HistoryRow>,
    pub initial_guess_evaluations: usize,
    /// Wall time of the run up to the checkpoint, over every earlier segment.
    pub wall_time_s: f64,
}

impl Checkpoint {
    /// Iterations and evaluations already done in load step `step`: the checkpoint's counts
    /// for the step in progress, none for a later one.
    pub fn done_in_step(&self, step: usize) -> (usize, usize) {
        if step == self.step {
            (self.iterations_in_step, self.evaluations_in_step)
        } else {
            (0, 0)
        }
    }

    /// Checks that the checkpoint can continue `s` (`load_path(s)` has `steps` entries):
    /// its format, a step in range with the steps before it finished, finite numbers. The
    /// length of x is checked against the functional when the solve starts.
    pub fn check(&self, steps: usize) -> Result<(), ScenarioError> {
        let bad = |m: String| Err(ScenarioError::CheckpointMismatch(m));
        if self.format != CHECKPOINT_FORMAT {
            return bad(format!(
                "format = {} is not this program's ({CHECKPOINT_FORMAT})",
                self.format
            ));
        }
        if !(1..=steps).contains(&self.step) {
            return bad(format!(
                "step = {} is out of range: the scenario has load steps 1 to {steps}",
                self.step
            ));
        }
        if self.steps.len() != self.step - 1 {
            return bad(format!(
                "step {} needs {} finished steps, the checkpoint lists {}",
                self.step,
                self.step - 1,
                self.steps.len()
            ));
        }
        if let Some(i) = self.x.iter().position(|v| !v.is_finite()) {
            return bad(format!("x[{i}] = {} is not finite", self.x[i]));
        }
        let counters_ok = self.wall_time_s.is_finite() && self.wall_time_s >= 0.0;
        let records_ok = self.steps.iter().enumerate().all(|(k, r)| {
            r.step == k + 1
                && r.energy.is_finite()
                && r.grad_inf_norm.is_finite()
                && r.grad_inf_norm >= 0.0
                && r.wall_time_s.is_finite()
                && r.wall_time_s >= 0.0
        });
        let history_ok = self.history.iter().all(|h| {
            (1..=self.step).contains(&h.step)
                && h.energy.is_finite()
                && h.grad_inf_norm.is_finite()
                && h.grad_inf_norm >= 0.0
        });
        if !(counters_ok && records_ok && history_ok) {
            return bad(
                "its wall time, step records or history hold values no run writes (negative, non-finite or out of order)".into(),
            );
        }
        Ok(())
    }
}

/// When checkpoints are taken and where they go.
pub struct Checkpointing<'a> {
    /// Save every this many iterations inside a step (0: not by count).
    pub every_iterations: usize,
    /// Save when this much time has passed since the last save (None: not by time).
    pub every: Option<Duration>,
    /// Writes a checkpoint (atomically: a reader sees the old one or the new one).
    pub save: &'a mut (dyn FnMut(&Checkpoint) -> Result<(), SaveError> + Send),
    /// Raised from outside (a signal handler): save and stop at the next iteration.
    pub stop: Option<&'a AtomicBool>,
}

impl Checkpointing<'_> {
    pub fn stop_requested(&self) -> bool {
        self.stop.is_some_and(|s| s.load(Ordering::Relaxed))
    }
}

/// What every checkpoint of one run of the load steps shares: the scenario, the counters of
/// the stages before, and when this segment of the run started.
pub(crate) struct RunRecord {
    pub scenario_toml: String,
    pub initial_guess_evaluations: usize,
    pub wall_time_before_s: f64,
    pub started: Instant,
}

impl RunRecord {
    /// The checkpoint at iteration `iterations_in_step` of load step `step`, with the steps
    /// finished before it.
    pub fn checkpoint(
        &self,
        steps: &[StepRecord],
        step: usize,
        iterations_in_step: usize,
        evaluations_in_step: usize,
        x: &[f64],
        history: &[HistoryRow],
    ) -> Checkpoint {
        Checkpoint {
            format: CHECKPOINT_FORMAT,
            scenario: self.scenario_toml.clone(),
            step,
            iterations_in_step,
            evaluations_in_step,
            x: x.to_vec(),
            steps: steps.to_vec(),
            history: history.to_vec(),
            initial_guess_evaluations: self.initial_guess_evaluations,
            wall_time_s: self.wall_time_before_s + self.started.elapsed().as_secs_f64(),
        }
    }
}

/// Why the step observer stopped a minimisation.
#[derive(Debug)]
pub(crate) enum StopCause {
    /// The stop flag was raised; the checkpoint saved (or the reason it could not be).
    Interrupted(Result<(), SaveError>),
    /// A periodic checkpoint could not be written.
    SaveFailed(SaveError),
}

/// The observer of one load step: the history and progress every `every` iterations, and the
/// checkpoints.
pub(crate) struct StepObserver<'a, 'c> {
    pub step: usize,
    pub history: &'a mut Vec<HistoryRow>,
    pub progress: &'a mut dyn FnMut(Event),
    pub every: usize,
    /// Counters of the step before this minimisation (a resumed step).
    pub iterations_before: usize,
    pub evaluations_before: usize,
    pub checkpointing: Option<&'a mut Checkpointing<'c>>,
    pub record: &'a RunRecord,
    /// The steps finished before this one.
    pub steps: &'a [StepRecord],
    pub last_save: Instant,
    pub since_save: usize,
    pub cause: Option<StopCause>,
}

impl Observer for StepObserver<'_, '_> {
    fn observe(&mut self, _s: &IterationState) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }

    fn observe_at(&mut self, s: &IterationState, x: &[f64]) -> ControlFlow<()> {
        let iteration = self.iterations_before + s.iteration;
        let evaluations = self.evaluations_before + s.evaluations;
        if s.iteration % self.every.max(1) == 0 {
            self.history.push(HistoryRow {
                step: self.step,
                iteration,
                evaluations,
                energy: s.value,
                grad_inf_norm: s.grad_inf_norm,
                grad_dual_norm: s.grad_dual_norm,
            });
            let state = IterationState {
                iteration,
                evaluations,
                ..*s
            };
            (self.progress)(Event::Iteration {
                step: self.step,
                state,
            });
        }
        let Some(c) = self.checkpointing.as_deref_mut() else {
            return ControlFlow::Continue(());
        };
        self.since_save += 1;
        let stop = c.stop_requested();
        let due = (c.every_iterations > 0 && self.since_save >= c.every_iterations)
            || c.every.is_some_and(|t| self.last_save.elapsed() >= t);
        if !(stop || due) {
            return ControlFlow::Continue(());
        }
        let saved = (c.save)(&self.record.checkpoint(
            self.steps,
            self.step,
            iteration,
            evaluations,
            x,
            self.history,
        ));
        self.last_save = Instant::now();
        self.since_save = 0;
        if stop {
            self.cause = Some(StopCause::Interrupted(saved));
            return ControlFlow::Break(());
        }
        if let Err(e) = saved {
            self.cause = Some(StopCause::SaveFailed(e));
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }
}
