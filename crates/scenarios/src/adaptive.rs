//! Adaptive refinement: solve, estimate where the error is, mark, refine the
//! marked cells by longest-edge bisection (new boundary vertices on the true circles), move the
//! solution onto the refined mesh, minimise again; repeat to a cycle or cell budget.
//!
//! Cycle 0 is the scenario's own run on its own mesh (the first level of a uniform ladder);
//! every later cycle starts from the previous solution, prolonged through the parent map
//! ([`fem::transfer::prolong_to_children`]), under the final load in one step. Three markers
//! ([`fem::estimate`]):
//! - [`Marker::GradientJump`]: Dörfler marking (bulk fraction θ) on the Kelly-type indicator of
//!   the gradient jumps across edges, which is large where the strain jumps across a phase
//!   interface the mesh does not resolve and where a smooth solution is under-resolved;
//! - [`Marker::PhaseInterface`]: the paper's strategy, every cell in another phase (J below or
//!   above the densified threshold) than a neighbour, and one ring of cells around those;
//! - [`Marker::Bands`]: every coarse cell near the (nearly) densified matrix, with Dörfler's set;
//!   its runs stop on the error estimated from their cycles ([`crate::cycle_estimate`]).
//!
//! A cycle's cost is the time of its own solve, and the cumulative time of all cycles up to it
//! (its mesh cannot be had without them); its errors are against a reference the caller
//! supplies (the finest level or the Richardson value of a uniform ladder, see
//! [`AdaptiveRun::measure_against`]).

use std::time::Instant;

use fem::estimate::{coarse_cells_near, dorfler_marking, gradient_jumps, interface_cells};
use fem::{Degree, Parallelism};
use serde::Serialize;

use optim::TerminationReason;

use crate::analysis::densified_threshold;
use crate::cycle_estimate::{CycleEstimate, cycle_estimate};
use crate::error::ScenarioError;
use crate::record::{Event, QUANTITIES, Quantities, SavedCycle, termination_name};
use crate::scenario::{MethodName, Scenario};
use crate::solve::{Solution, StartState, analyse_fields, cell_fields, mesh, solve_on_mesh, space};

/// Which cells a cycle refines.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Marker {
    /// Dörfler marking with bulk fraction `fraction` on the gradient-jump indicator.
    GradientJump { fraction: f64 },
    /// Cells at a phase interface, and one ring around them.
    PhaseInterface,
    /// Every cell larger than `size` within `buffer` of a cell whose J is below the middle of
    /// the densified threshold and 1 (densified, or a diffuse band's tip on its way there),
    /// so the interfaces get cells of `size` and a growing band meets no coarse cell; and,
    /// for the error of the smooth field elsewhere, Dörfler's set at `fraction` of the
    /// gradient-jump indicator.
    Bands {
        size: f64,
        buffer: f64,
        fraction: f64,
    },
}

impl Marker {
    pub fn name(self) -> &'static str {
        match self {
            Marker::GradientJump { .. } => "gradient_jump",
            Marker::PhaseInterface => "phase_interface",
            Marker::Bands { .. } => "bands",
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
    /// Why the cycle's minimisation stopped, and max|∇Π| there.
    #[serde(with = "termination_name")]
    pub termination: TerminationReason,
    pub grad_inf_norm: f64,
    pub quantities: Quantities,
    /// (Σ_T η_T²)^½ of the gradient-jump indicator on this cycle's solution.
    pub jump_estimate: f64,
    /// Cells this cycle's solution marked for the next (0 on the last).
    pub marked: usize,
    /// |Q − Q_ref| per quantity once measured against a reference.
    pub error_to_reference: Option<[f64; QUANTITIES]>,
    /// The error estimated from the cycles up to this one ([`crate::cycle_estimate`]);
    /// `None` on cycle 0.
    pub estimate: Option<CycleEstimate>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AdaptiveRun {
    pub degree: Degree,
    pub method: MethodName,
    pub marker: Marker,
    pub cycles: Vec<Cycle>,
    /// Why the run stopped: the cycle count, the cell budget, nothing left to mark, or the
    /// error estimate.
    pub stopped_by: AdaptiveStop,
}

/// Why an adaptive run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdaptiveStop {
    /// As many cycles as asked.
    Cycles,
    /// The next mesh would exceed the cell budget.
    CellBudget,
    /// The marker marked no cell.
    NothingToMark,
    /// The band-following marker's run reached its error estimate's targets
    /// ([`crate::cycle_estimate::TARGETS`]).
    Estimate,
}

impl AdaptiveStop {
    pub const ALL: [AdaptiveStop; 4] = [
        Self::Cycles,
        Self::CellBudget,
        Self::NothingToMark,
        Self::Estimate,
    ];

    /// The name in files and messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Cycles => "cycles",
            Self::CellBudget => "cell budget",
            Self::NothingToMark => "nothing to mark",
            Self::Estimate => "error estimate",
        }
    }
}

impl std::fmt::Display for AdaptiveStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Serialize for AdaptiveStop {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// What an adaptive run reports while it works.
pub enum AdaptiveEvent<'a> {
    /// Cycle `cycle` of `cycles` (counting cycle 0, the scenario's own mesh) starts on a mesh
    /// of `cells` cells.
    CycleStarted {
        cycle: usize,
        cycles: usize,
        cells: usize,
    },
    Solve(Event),
    /// The solution of a cycle, before it is refined (to draw it, say).
    CycleSolved(&'a Solution),
    /// A cycle is done.
    CycleFinished(&'a Cycle),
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

/// Checks `spec` against `s` and returns `s` with its degree and method, and the scenario of
/// the later cycles (the final load in one step).
fn prepare(s: &Scenario, spec: &AdaptiveSpec) -> Result<(Scenario, Scenario), ScenarioError> {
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
    let mut s = s.with_discretisation(spec.degree, spec.method)?;
    if s.loading.reverse {
        return Err(ScenarioError::Invalid(
            "adaptive refinement needs a loading without reverse: later cycles restart from the final state"
                .into(),
        ));
    }
    s.validate()?;
    let mut one_step = s.clone();
    one_step.loading.steps = 1;
    // The saved steps are the load steps' (on the first mesh), not the cycles' one step.
    one_step.loading.save_steps = false;
    // The cycles' own solves do not refine again.
    one_step.discretisation.adaptive_cycles = 0;
    s.discretisation.adaptive_cycles = 0;
    Ok((s, one_step))
}

/// Runs `s` adaptively as `spec` says.
pub fn run_adaptive(
    s: &Scenario,
    spec: &AdaptiveSpec,
    parallelism: Parallelism,
    progress: &mut dyn FnMut(AdaptiveEvent),
) -> Result<AdaptiveRun, ScenarioError> {
    let (s, one_step) = prepare(s, spec)?;
    let began = Instant::now();
    let first_mesh = mesh(&s)?;
    progress(AdaptiveEvent::CycleStarted {
        cycle: 0,
        cycles: spec.cycles,
        cells: first_mesh.triangles.len(),
    });
    let first = solve_on_mesh(&s, first_mesh, None, parallelism, &mut |e| {
        progress(AdaptiveEvent::Solve(e))
    })?;
    let first_time = began.elapsed().as_secs_f64();
    let (_, cycles, stopped_by) = cycles_from(
        &s,
        &one_step,
        spec,
        first,
        first_time,
        began,
        parallelism,
        progress,
        &|| false,
    )?;
    Ok(AdaptiveRun {
        degree: spec.degree,
        method: spec.method,
        marker: spec.marker,
        cycles,
        stopped_by,
    })
}

/// The marker a scenario's adaptive cycles use: band-following where
/// `discretisation.band_cell_size` > 0, Dörfler marking on the gradient jumps otherwise.
pub fn marker_of(s: &Scenario) -> Marker {
    let d = &s.discretisation;
    if d.band_cell_size > 0.0 {
        let smallest = s
            .geometry
            .holes
            .iter()
            .map(|h| h.radius)
            .fold(f64::INFINITY, f64::min);
        let buffer = if d.band_buffer > 0.0 {
            d.band_buffer
        } else if smallest.is_finite() {
            0.25 * smallest
        } else {
            10.0 * d.band_cell_size
        };
        Marker::Bands {
            size: d.band_cell_size,
            buffer,
            fraction: d.marking_fraction,
        }
    } else {
        Marker::GradientJump {
            fraction: d.marking_fraction,
        }
    }
}

/// Refines the solution of a scenario whose `discretisation.adaptive_cycles` > 0 (what
/// [`crate::run`] does after the load steps): that many cycles with the scenario's marker
/// ([`marker_of`]), no mesh above `max_cells`. `stop` is asked between
/// cycles; when it says so the run ends with [`ScenarioError::InterruptedInCycle`] (the load
/// steps' last checkpoint resumes it, cycles and all). The returned solution is the last
/// cycle's, with the scenario, load steps and history of `first`; with it come the cycles
/// after cycle 0 and why they stopped.
pub(crate) fn refine_solution(
    s: &Scenario,
    mut first: Solution,
    max_cells: usize,
    parallelism: Parallelism,
    progress: &mut dyn FnMut(Event),
    stop: &dyn Fn() -> bool,
) -> Result<(Solution, Vec<Cycle>, AdaptiveStop), ScenarioError> {
    let spec = AdaptiveSpec {
        cycles: s.discretisation.adaptive_cycles + 1,
        max_cells,
        degree: s.discretisation.degree,
        method: s.solver.method,
        marker: marker_of(s),
    };
    let (plain, one_step) = prepare(s, &spec)?;
    let began = Instant::now();
    let before = first.wall_time_s;
    let steps = first.steps.clone();
    let history = first.history.clone();
    let initial_guess_evaluations = first.initial_guess_evaluations;
    // The phases are the first mesh's solve; the cycles are in the wall time only.
    let phases = first.phases;
    let saved_steps = std::mem::take(&mut first.saved_steps);
    let saved_steps_mesh =
        (!saved_steps.is_empty()).then(|| Box::new((first.mesh.clone(), first.space.clone())));
    let n_steps = steps.len();
    // Each refined cycle's state as it is solved; the last is the returned solution's own.
    let mut saved_cycles: Vec<SavedCycle> = Vec::new();
    let mut solved = 0;
    let (mut last, cycles, stopped_by) = cycles_from(
        &plain,
        &one_step,
        &spec,
        first,
        0.0,
        began,
        parallelism,
        &mut |e| match e {
            AdaptiveEvent::Solve(e) => progress(e),
            AdaptiveEvent::CycleSolved(sol) => {
                if s.loading.save_steps && solved > 0 {
                    saved_cycles.push(SavedCycle {
                        cycle: solved,
                        mesh: sol.mesh.clone(),
                        space: sol.space.clone(),
                        u: sol.u.clone(),
                        fields: cell_fields(sol).0,
                    });
                }
                solved += 1;
            }
            AdaptiveEvent::CycleStarted {
                cycle,
                cycles,
                cells,
            } if cycle > 0 => progress(Event::Refined {
                cycle,
                cycles: cycles - 1,
                cells,
            }),
            _ => {}
        },
        stop,
    )
    .map_err(|e| match e {
        ScenarioError::InterruptedInCycle { cycle, .. } => ScenarioError::InterruptedInCycle {
            cycle,
            step: n_steps,
        },
        e => e,
    })?;
    // The record of cycle 0 is the load steps' own result: the cycles are the rest, timed
    // from the start of the run.
    let cycles: Vec<Cycle> = cycles
        .into_iter()
        .skip(1)
        .map(|mut c| {
            c.cumulative_time_s += before;
            c
        })
        .collect();
    last.scenario = s.clone();
    last.steps = steps;
    last.history = history;
    last.saved_steps = saved_steps;
    last.saved_steps_mesh = saved_steps_mesh;
    saved_cycles.pop();
    last.saved_cycles = saved_cycles;
    last.initial_guess_evaluations = initial_guess_evaluations;
    last.phases = phases;
    last.wall_time_s = before + began.elapsed().as_secs_f64();
    Ok((last, cycles, stopped_by))
}

/// The cells `marker` marks on the solution `sol`, with its cell J and gradient-jump
/// indicator η².
fn marked_cells(marker: Marker, sol: &Solution, det_f: &[f64], eta2: &[f64]) -> Vec<bool> {
    let threshold = || densified_threshold(sol.functional.density());
    match marker {
        Marker::GradientJump { fraction } => dorfler_marking(eta2, fraction),
        Marker::PhaseInterface => {
            let threshold = threshold();
            let phase: Vec<bool> = det_f.iter().map(|&j| j < threshold).collect();
            interface_cells(&sol.space, &phase, 1)
        }
        Marker::Bands {
            size,
            buffer,
            fraction,
        } => {
            let lead = 0.5 * (threshold() + 1.0);
            let near: Vec<bool> = det_f.iter().map(|&j| j < lead).collect();
            let bands = coarse_cells_near(&sol.mesh, &near, buffer, size);
            let jumps = dorfler_marking(eta2, fraction);
            bands.iter().zip(&jumps).map(|(a, b)| *a || *b).collect()
        }
    }
}

/// The cycles from `first`, the solution on the scenario's own mesh that took `first_time`
/// seconds: its record, then refine, prolong and solve `one_step` until `spec` stops it.
#[allow(clippy::too_many_arguments)]
fn cycles_from(
    s: &Scenario,
    one_step: &Scenario,
    spec: &AdaptiveSpec,
    first: Solution,
    first_time: f64,
    began: Instant,
    parallelism: Parallelism,
    progress: &mut dyn FnMut(AdaptiveEvent),
    stop: &dyn Fn() -> bool,
) -> Result<(Solution, Vec<Cycle>, AdaptiveStop), ScenarioError> {
    let area = s.geometry.area();
    let mut sol = first;
    let mut wall_time_s = first_time;
    let mut cycles: Vec<Cycle> = Vec::new();
    let mut cycle = 0;
    let stopped_by = loop {
        progress(AdaptiveEvent::CycleSolved(&sol));
        let (fields, wells) = cell_fields(&sol);
        let analysis = analyse_fields(&sol, &fields, wells);
        let eta2 = gradient_jumps(&sol.mesh, &sol.space, &sol.u);
        let quality = sol.mesh.quality();
        let last = cycle + 1 == spec.cycles;
        let marked = if last {
            vec![false; eta2.len()]
        } else {
            marked_cells(spec.marker, &sol, &fields.det_f, &eta2)
        };
        let n_marked = marked.iter().filter(|&&m| m).count();
        let final_step = sol
            .steps
            .last()
            .expect("a solve has at least one load step");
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
            termination: final_step.termination,
            grad_inf_norm: final_step.grad_inf_norm,
            quantities: Quantities::of(&analysis, area),
            jump_estimate: eta2.iter().sum::<f64>().sqrt(),
            marked: n_marked,
            error_to_reference: None,
            estimate: None,
        };
        let mut so_far: Vec<Quantities> = cycles.iter().map(|c| c.quantities).collect();
        so_far.push(record.quantities);
        record.estimate = cycle_estimate(&so_far);
        let estimated = matches!(spec.marker, Marker::Bands { .. })
            && record.estimate.is_some_and(|e| e.converged);
        let mut finish = |record: &mut Cycle, cycles: &mut Vec<Cycle>| {
            record.cumulative_time_s = began.elapsed().as_secs_f64();
            progress(AdaptiveEvent::CycleFinished(record));
            cycles.push(record.clone());
        };
        if last {
            finish(&mut record, &mut cycles);
            break AdaptiveStop::Cycles;
        }
        if estimated {
            record.marked = 0;
            finish(&mut record, &mut cycles);
            break AdaptiveStop::Estimate;
        }
        if n_marked == 0 {
            finish(&mut record, &mut cycles);
            break AdaptiveStop::NothingToMark;
        }
        let (fine, parents) = sol.mesh.refine_with_parents(&marked, Some(&s.geometry));
        if fine.triangles.len() > spec.max_cells {
            finish(&mut record, &mut cycles);
            break AdaptiveStop::CellBudget;
        }
        if stop() {
            return Err(ScenarioError::InterruptedInCycle {
                cycle: cycle + 1,
                step: 1,
            });
        }
        let fine_space = space(s, &fine);
        let u = fem::transfer::prolong_to_children(&sol.space, &fine_space, &parents, &sol.u)
            .map_err(ScenarioError::Discretisation)?;
        let start = StartState {
            u,
            centres: sol.centres.clone(),
        };
        finish(&mut record, &mut cycles);
        cycle += 1;
        progress(AdaptiveEvent::CycleStarted {
            cycle,
            cycles: spec.cycles,
            cells: fine.triangles.len(),
        });
        let solve_began = Instant::now();
        let next = solve_on_mesh(one_step, fine, Some(start), parallelism, &mut |e| {
            progress(AdaptiveEvent::Solve(e))
        })?;
        wall_time_s = solve_began.elapsed().as_secs_f64();
        sol = next;
    };
    Ok((sol, cycles, stopped_by))
}
