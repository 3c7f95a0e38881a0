//! Adaptive refinement (issue 8, item 5): solve, estimate where the error is, mark, refine the
//! marked cells by longest-edge bisection (new boundary vertices on the true circles), move the
//! solution onto the refined mesh, minimise again; repeat to a cycle or cell budget.
//!
//! Cycle 0 is the scenario's own run on its own mesh (the first level of a uniform ladder);
//! every later cycle starts from the previous solution, prolonged through the parent map
//! ([`fem::transfer::prolong_to_children`]), under the final load in one step. Two markers
//! ([`fem::estimate`]):
//! - [`Marker::GradientJump`]: Dörfler marking (bulk fraction θ) on the Kelly-type indicator of
//!   the gradient jumps across edges, which is large where the strain jumps across a phase
//!   interface the mesh does not resolve and where a smooth solution is under-resolved;
//! - [`Marker::PhaseInterface`]: the paper's strategy, every cell in another phase (J below or
//!   above the densified threshold) than a neighbour, and one ring of cells around those.
//!
//! A cycle's cost is the time of its own solve, and the cumulative time of all cycles up to it
//! (its mesh cannot be had without them); its errors are against a reference the caller
//! supplies (the finest level or the Richardson value of a uniform ladder, see
//! [`AdaptiveRun::measure_against`]).

use std::time::Instant;

use fem::estimate::{dorfler_marking, gradient_jumps, interface_cells};
use fem::{Degree, Parallelism};
use serde::Serialize;

use crate::analysis::{analyse_fields, cell_fields, densified_threshold};
use crate::convergence::{LadderEvent, QUANTITIES, Quantities};
use crate::error::ScenarioError;
use crate::scenario::{MethodName, Scenario};
use crate::solve::{StartState, mesh, solve_on_mesh, space};

/// Which cells a cycle refines.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Marker {
    /// Dörfler marking with bulk fraction `fraction` on the gradient-jump indicator.
    GradientJump { fraction: f64 },
    /// Cells at a phase interface, and one ring around them.
    PhaseInterface,
}

impl Marker {
    pub fn name(self) -> &'static str {
        match self {
            Marker::GradientJump { .. } => "gradient_jump",
            Marker::PhaseInterface => "phase_interface",
        }
    }
}

/// One adaptive run: a degree, a method and a marker, for at most `cycles` cycles and no mesh
/// above `max_cells` cells (the cycle that would exceed it is not solved).
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveSpec {
    pub cycles: usize,
    pub max_cells: usize,
    pub degree: Degree,
    pub method: MethodName,
    pub marker: Marker,
}

/// What one cycle gave.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cycle {
    pub cycle: usize,
    pub cells: usize,
    pub curved_cells: usize,
    pub dofs: usize,
    /// Shortest and longest cell edge.
    pub h_min: f64,
    pub h_max: f64,
    pub min_angle_deg: f64,
    /// Seconds of this cycle's solve; and of every solve and refinement up to this one.
    pub wall_time_s: f64,
    pub cumulative_time_s: f64,
    pub evaluations: usize,
    pub converged: bool,
    pub quantities: Quantities,
    /// (Σ_T η_T²)^½ of the gradient-jump indicator on this cycle's solution.
    pub jump_estimate: f64,
    /// Cells this cycle's solution marked for the next (0 on the last).
    pub marked: usize,
    /// |Q − Q_ref| per quantity once measured against a reference.
    pub error_to_reference: Option<[f64; QUANTITIES]>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AdaptiveRun {
    pub degree: Degree,
    pub method: MethodName,
    pub marker: Marker,
    pub cycles: Vec<Cycle>,
    /// Why the run stopped: the cycle count, the cell budget, or nothing left to mark.
    pub stopped_by: &'static str,
}

impl AdaptiveRun {
    /// Fills every cycle's error against `reference` (values in [`Quantities::values`] order).
    pub fn measure_against(&mut self, reference: [f64; QUANTITIES]) {
        for c in &mut self.cycles {
            let v = c.quantities.values();
            c.error_to_reference = Some(std::array::from_fn(|k| (v[k] - reference[k]).abs()));
        }
    }
}

/// Runs `s` adaptively as `spec` says.
pub fn run_adaptive(
    s: &Scenario,
    spec: &AdaptiveSpec,
    parallelism: Parallelism,
    progress: &mut dyn FnMut(LadderEvent),
) -> Result<AdaptiveRun, ScenarioError> {
    if spec.cycles < 1 {
        return Err(ScenarioError::Invalid(
            "cycles = 0 is out of range: an adaptive run needs at least 1".into(),
        ));
    }
    if let Marker::GradientJump { fraction } = spec.marker {
        if !(fraction > 0.0 && fraction <= 1.0) {
            return Err(ScenarioError::Invalid(format!(
                "marking fraction = {fraction} is out of range: it must be in (0, 1]"
            )));
        }
    }
    let mut s = s.clone();
    s.discretisation.degree = spec.degree;
    s.solver.method = spec.method;
    if spec.degree == Degree::P1 && s.epsilon > 0.0 {
        return Err(ScenarioError::Invalid(
            "degree p1 with epsilon > 0: the higher-gradient term needs P2".into(),
        ));
    }
    if s.loading.reverse {
        return Err(ScenarioError::Invalid(
            "adaptive refinement needs a loading without reverse: later cycles restart from the final state"
                .into(),
        ));
    }
    s.validate()?;
    let mut one_step = s.clone();
    one_step.loading.steps = 1;
    let area = s.geometry.area();
    let began = Instant::now();
    let mut current = mesh(&s)?;
    let mut start: Option<StartState> = None;
    let mut cycles: Vec<Cycle> = Vec::new();
    let mut stopped_by = "cycles";
    for cycle in 0..spec.cycles {
        progress(LadderEvent::LevelStarted {
            level: cycle,
            levels: spec.cycles,
            cells: current.triangles.len(),
        });
        let scenario = if start.is_some() { &one_step } else { &s };
        let solve_began = Instant::now();
        let sol = solve_on_mesh(scenario, current, start.take(), parallelism, &mut |e| {
            progress(LadderEvent::Solve(e))
        })?;
        let wall_time_s = solve_began.elapsed().as_secs_f64();
        progress(LadderEvent::CycleSolved(&sol));
        let (fields, wells) = cell_fields(&sol);
        let analysis = analyse_fields(&sol, &fields, wells);
        let eta2 = gradient_jumps(&sol.mesh, &sol.space, &sol.u);
        let quality = sol.mesh.quality();
        let last = cycle + 1 == spec.cycles;
        let marked = if last {
            vec![false; eta2.len()]
        } else {
            match spec.marker {
                Marker::GradientJump { fraction } => dorfler_marking(&eta2, fraction),
                Marker::PhaseInterface => {
                    let threshold = densified_threshold(sol.functional.density());
                    let phase: Vec<bool> = fields.det_f.iter().map(|&j| j < threshold).collect();
                    interface_cells(&sol.space, &phase, 1)
                }
            }
        };
        let n_marked = marked.iter().filter(|&&m| m).count();
        let mut record = Cycle {
            cycle,
            cells: sol.mesh.triangles.len(),
            curved_cells: sol.functional.curved_cells(),
            dofs: sol.functional.dim(),
            h_min: quality.h_min,
            h_max: quality.h_max,
            min_angle_deg: quality.min_angle_deg,
            wall_time_s,
            cumulative_time_s: 0.0,
            evaluations: sol.evaluations(),
            converged: sol.steps.iter().all(|r| r.converged),
            quantities: Quantities::of(&analysis, area),
            jump_estimate: eta2.iter().sum::<f64>().sqrt(),
            marked: n_marked,
            error_to_reference: None,
        };
        if last {
            record.cumulative_time_s = began.elapsed().as_secs_f64();
            progress(LadderEvent::CycleFinished(&record));
            cycles.push(record);
            break;
        }
        if n_marked == 0 {
            record.cumulative_time_s = began.elapsed().as_secs_f64();
            progress(LadderEvent::CycleFinished(&record));
            cycles.push(record);
            stopped_by = "nothing to mark";
            break;
        }
        let (fine, parents) = sol.mesh.refine_with_parents(&marked, Some(&s.geometry));
        if fine.triangles.len() > spec.max_cells {
            record.cumulative_time_s = began.elapsed().as_secs_f64();
            progress(LadderEvent::CycleFinished(&record));
            cycles.push(record);
            stopped_by = "cell budget";
            break;
        }
        let fine_space = space(&s, &fine);
        let u = fem::transfer::prolong_to_children(&sol.space, &fine_space, &parents, &sol.u)
            .map_err(ScenarioError::Discretisation)?;
        start = Some(StartState {
            u,
            centres: sol.centres.clone(),
        });
        current = fine;
        record.cumulative_time_s = began.elapsed().as_secs_f64();
        progress(LadderEvent::CycleFinished(&record));
        cycles.push(record);
    }
    Ok(AdaptiveRun {
        degree: spec.degree,
        method: spec.method,
        marker: spec.marker,
        cycles,
        stopped_by,
    })
}
