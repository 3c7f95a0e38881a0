//! A scenario's whole run, the composition of the stages below it: the load steps
//! ([`crate::solve_with`]), then the adaptive cycles the scenario asks for
//! (`discretisation.adaptive_cycles`, [`crate::adaptive`]), then the analysis of the final
//! state, refused when that state is not admissible.

use std::sync::atomic::Ordering;

use fem::Parallelism;
use fem::io::CellFields;

use crate::adaptive::{AdaptiveStop, Cycle, refine_solution};
use crate::analysis::Analysis;
use crate::checkpoint::{Checkpoint, Checkpointing};
use crate::error::ScenarioError;
use crate::record::Event;
use crate::scenario::Scenario;
use crate::solve::{Solution, analyse_fields, cell_fields, solve_with};

/// What a run produced: the final solution, the adaptive cycles after the load steps, and the
/// final state's fields and measures.
pub struct Run {
    /// The last cycle's solution (the load steps' when there are no cycles), with the load
    /// steps and history of the first mesh.
    pub solution: Solution,
    /// The adaptive cycles after the load steps, each with its mesh, cost and quantities;
    /// empty without.
    pub cycles: Vec<Cycle>,
    /// Why the adaptive cycles ended; `None` without cycles.
    pub adaptive_stopped_by: Option<AdaptiveStop>,
    /// Cell fields of the final state, phases against the material's wells.
    pub fields: CellFields,
    pub analysis: Analysis,
}

impl Run {
    /// Evaluations of the whole run: initial guess, load steps and adaptive cycles.
    pub fn evaluations(&self) -> usize {
        self.solution.evaluations() + self.cycles.iter().map(|c| c.evaluations).sum::<usize>()
    }

    /// Whether every load step and every adaptive cycle met the tolerance.
    pub fn converged(&self) -> bool {
        self.solution.converged() && self.cycles.iter().all(|c| c.converged)
    }
}

/// Runs the scenario: [`solve_with`] (continued from `resume` when given, saving checkpoints
/// as `checkpointing` says), the adaptive cycles, and the analysis of the final state.
pub fn run(
    s: &Scenario,
    parallelism: Parallelism,
    progress: &mut dyn FnMut(Event),
    resume: Option<Checkpoint>,
    checkpointing: Option<&mut Checkpointing<'_>>,
) -> Result<Run, ScenarioError> {
    let stop = checkpointing.as_ref().and_then(|c| c.stop);
    let first = solve_with(s, parallelism, progress, resume, checkpointing)?;
    let (solution, cycles, adaptive_stopped_by) = if s.discretisation.adaptive_cycles == 0 {
        (first, Vec::new(), None)
    } else {
        let stop_requested = || stop.is_some_and(|f| f.load(Ordering::Relaxed));
        let max_cells = s.discretisation.adaptive_max_cells;
        let (last, cycles, stopped_by) =
            refine_solution(s, first, max_cells, parallelism, progress, &stop_requested)?;
        (last, cycles, Some(stopped_by))
    };
    let (fields, analysis) = admissible_analysis(&solution)?;
    Ok(Run {
        solution,
        cycles,
        adaptive_stopped_by,
        fields,
        analysis,
    })
}

/// The cell fields and analysis of a finished solve, refused when the state is not
/// admissible (min det F ≤ 0 or NaN, or a non-finite energy). The line searches reject +∞, so
/// such a state is a bug to report; it is never written as a result.
pub fn admissible_analysis(sol: &Solution) -> Result<(CellFields, Analysis), ScenarioError> {
    let (fields, wells) = cell_fields(sol);
    let analysis = analyse_fields(sol, &fields, wells);
    if analysis.min_j.is_nan() || analysis.min_j <= 0.0 || !analysis.energy.total.is_finite() {
        return Err(ScenarioError::Inadmissible {
            min_j: analysis.min_j,
            energy: analysis.energy.total,
        });
    }
    Ok((fields, analysis))
}
