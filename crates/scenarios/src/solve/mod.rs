//! The quasi-static solve of a scenario as named stages, each a function of its own:
//!
//! [`mesh`] → [`space`] → [`functional`] (every term the scene needs, under the first
//! load) → [`initial_guess`] (MODEL.md §5) → [`preconditioner`] → [`load_steps`] (one
//! minimisation per load step, each from the previous state, the load changed in place) →
//! [`crate::analyse`]. [`solve`] runs them in order.

mod load_steps;
mod preconditioner;

pub use load_steps::{LoadSteps, first_step, load_steps, load_steps_from};
pub use preconditioner::{ScenePreconditioner, preconditioner};

use preconditioner::guess_preconditioner;

use std::time::Instant;

use energy::{FibreDensity, InvariantDensity, PolyconvexGuess};
use fem::io::CellFields;
use fem::{
    BoundaryTag, DofMap, EnergyFunctional, Load, Mesh, Parallelism, ParticleModel, ParticleSet,
    Space, mesh_geometry, starting_displacement,
};
use optim::{Lbfgs, Method, Minimizer, NonlinearCg, Preconditioner, Stopping, TrustRegionNewtonCg};

use crate::analysis::{Analysis, analyse_state, state_fields, wells_of};
use crate::checkpoint::{
    CHECKPOINT_FORMAT, Checkpoint, Checkpointing, RunRecord, StepObserver, StopCause,
};
use crate::error::ScenarioError;
use crate::objective::FeObjective;
use crate::record::{Event, HistoryRow, SavedCycle, SavedStep, StepMeasures, StepRecord};
use crate::scenario::{MethodName, OuterBoundary, Scenario};

/// The state after the last load step, with what produced it.
pub struct Solution {
    pub scenario: Scenario,
    pub mesh: Mesh,
    pub space: Space,
    /// The functional under the last load; its dof map holds the prescribed values.
    pub functional: EnergyFunctional<FibreDensity>,
    /// Unknowns of the last step (free displacements, then free centres).
    pub x: Vec<f64>,
    /// Full displacement, two entries per node.
    pub u: Vec<f64>,
    /// Deformed centres z_i (= reference centres when fixed).
    pub centres: Vec<[f64; 2]>,
    pub steps: Vec<StepRecord>,
    pub history: Vec<HistoryRow>,
    /// With `loading.save_steps`: the state after each load step run in this process (a
    /// resumed run lacks those before its checkpoint).
    pub saved_steps: Vec<SavedStep>,
    /// The mesh and space of `saved_steps` where they are not this solution's: after adaptive
    /// cycles, the steps' fields are on the first mesh.
    pub saved_steps_mesh: Option<Box<(Mesh, Space)>>,
    /// With `loading.save_steps` and adaptive cycles: each cycle's state but the last's.
    pub saved_cycles: Vec<SavedCycle>,
    pub initial_guess_evaluations: usize,
    pub wall_time_s: f64,
    /// Where this process's part of `wall_time_s` went.
    pub phases: Phases,
}

/// Where a solve's wall time went, in seconds, in the process that ran it (a resumed run's
/// count starts at its resume; adaptive cycles are in `wall_time_s` only). Peers such as
/// DOLFINx time their minimisation without the mesh and the compiled forms: the last two
/// phases are the like-for-like part.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Phases {
    /// Generating the mesh (0 where the mesh was given).
    pub mesh_s: f64,
    /// The finite-element space and the energy functional (quadrature, curved geometry).
    pub functional_s: f64,
    /// The initial guess: the polyconvex pre-solve where it is on, else the blended field.
    pub initial_guess_s: f64,
    /// The preconditioner's set-up: assembly and factorisation, or the multigrid hierarchy.
    pub preconditioner_s: f64,
    /// The load steps' minimisation.
    pub load_steps_s: f64,
}

impl Solution {
    /// Iterations of the load steps (the cycles count evaluations only).
    pub fn iterations(&self) -> usize {
        self.steps.iter().map(|s| s.iterations).sum()
    }
    /// Evaluations of the initial guess and the load steps.
    pub fn evaluations(&self) -> usize {
        self.initial_guess_evaluations + self.steps.iter().map(|s| s.evaluations).sum::<usize>()
    }
    /// Whether every load step met the tolerance.
    pub fn converged(&self) -> bool {
        self.steps.iter().all(|s| s.converged)
    }
}

/// Cell fields of the solution with phases against the material's wells.
pub fn cell_fields(sol: &Solution) -> (CellFields, Vec<(f64, f64)>) {
    let wells = wells_of(sol.functional.density());
    (state_fields(&sol.functional, &sol.x, &wells), wells)
}

/// The measures of MODEL.md §7 of the solution's state.
pub fn analyse(sol: &Solution) -> Analysis {
    let (fields, wells) = cell_fields(sol);
    analyse_fields(sol, &fields, wells)
}

/// [`analyse`] with the cell fields (and the wells their phases refer to) already computed.
pub fn analyse_fields(sol: &Solution, fields: &CellFields, wells: Vec<(f64, f64)>) -> Analysis {
    analyse_state(
        &sol.scenario.geometry.holes,
        &sol.mesh,
        &sol.functional,
        &sol.x,
        fields,
        wells,
    )
}

fn method(name: MethodName) -> Method {
    match name {
        MethodName::PrCg => Method::NonlinearCg(NonlinearCg::polak_ribiere_plus()),
        MethodName::HzCg => Method::NonlinearCg(NonlinearCg::hager_zhang()),
        MethodName::Lbfgs => Method::Lbfgs(Lbfgs::default()),
        MethodName::TrustRegion => Method::TrustRegion(TrustRegionNewtonCg::default()),
    }
}

/// Stage 1: the mesh of the scenario's geometry at its sizes.
pub fn mesh(s: &Scenario) -> Result<Mesh, ScenarioError> {
    mesh_geometry(&s.geometry, &s.mesh).map_err(ScenarioError::Mesh)
}

/// Stage 1b: the Lagrange space of the scenario's degree on `mesh`, its P2 cells curved along
/// the circles unless `discretisation.geometry_order` is 1.
pub fn space(s: &Scenario, mesh: &Mesh) -> Space {
    let degree = s.discretisation.degree;
    if s.discretisation.geometry_order >= 2 {
        Space::curved(mesh, degree, &s.geometry)
    } else {
        Space::new(mesh, degree)
    }
}

/// The particles of the scenario (its holes, in order) under `model`.
pub fn particle_set(s: &Scenario, model: ParticleModel) -> ParticleSet {
    let free_centres = s.particles.free_centres && model.has_springs();
    ParticleSet::on_holes(&s.geometry.holes, model, s.particles.k, free_centres)
}

/// The contraction of every particle at each load step: u0·k/n for k = 1..n, then, when
/// reversing, `loading.reverse_steps` (n when absent) steps back to `loading.reverse_to`
/// (zero when absent) along a straight line.
pub fn load_path(s: &Scenario) -> Vec<Vec<f64>> {
    let n = s.loading.steps;
    let full = &s.particles.contraction;
    let scaled = |t: f64, from: &[f64], to: &[f64]| -> Vec<f64> {
        from.iter().zip(to).map(|(a, b)| b + t * (a - b)).collect()
    };
    let zero = vec![0.0; full.len()];
    let mut path: Vec<Vec<f64>> = (1..=n)
        .map(|k| scaled(k as f64 / n as f64, full, &zero))
        .collect();
    if s.loading.reverse {
        let end = s.loading.reverse_to.as_deref().unwrap_or(&zero);
        let back = s.loading.reverse_steps.unwrap_or(n);
        path.extend(
            (0..back)
                .rev()
                .map(|k| scaled(k as f64 / back as f64, full, end)),
        );
    }
    path
}

/// One load step of [`load_path`] as a run records it (`summary.json`'s `loading_path`):
/// which leg it is on and every particle's contraction, so that a result can be read with the
/// history that produced it (the energy has many local minima; Fig. 5's tether depends on
/// the way there).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoadPoint {
    pub step: usize,
    pub leg: Leg,
    /// u0 of each particle (reference length).
    pub contraction: Vec<f64>,
    /// Their mean in percent of the radii.
    pub contraction_percent: f64,
}

/// Which way a load step goes: `contraction` up to the full load, `re-expansion` on the
/// reverse leg (the names in `summary.json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Leg {
    Contraction,
    ReExpansion,
}

/// [`load_path`] with each step's leg and percentage.
pub fn loading_path(s: &Scenario) -> Vec<LoadPoint> {
    load_path(s)
        .into_iter()
        .enumerate()
        .map(|(k, contraction)| LoadPoint {
            step: k + 1,
            leg: if k < s.loading.steps {
                Leg::Contraction
            } else {
                Leg::ReExpansion
            },
            contraction_percent: s.percent_of(&contraction),
            contraction,
        })
        .collect()
}

/// The load at factor `t` of the full contraction, centres at rest.
pub fn load_at(s: &Scenario, t: f64) -> Load {
    Load::contraction(s.particles.contraction.iter().map(|u| t * u).collect())
}

/// The dofs the outer boundary prescribes (at 0): all of them when fixed, none when free,
/// and per side of a rectangle the components its condition holds.
pub fn outer_dofs(s: &Scenario, mesh: &Mesh, space: &Space) -> DofMap {
    let mut dofs = DofMap::all_free(space);
    let outer = space.nodes_on(mesh, BoundaryTag::Outer);
    match s.outer_boundary {
        OuterBoundary::Fixed => dofs.fix_nodes(space, &outer, |_| [0.0, 0.0]),
        OuterBoundary::Free => {}
        OuterBoundary::Sides(sides) => {
            let fem::Outer::Rectangle { min, max } = s.geometry.outer else {
                unreachable!("validate admits sides only on a rectangle")
            };
            // Boundary nodes lie on the sides to round-off of the mesher's interpolation.
            let tol = 1e-9 * (max[0] - min[0]).max(max[1] - min[1]);
            let on = |axis: usize, at: f64| -> Vec<usize> {
                outer
                    .iter()
                    .copied()
                    .filter(|&n| (space.nodes[n][axis] - at).abs() <= tol)
                    .collect()
            };
            for (nodes, condition) in [
                (on(0, min[0]), sides.left),
                (on(0, max[0]), sides.right),
                (on(1, min[1]), sides.bottom),
                (on(1, max[1]), sides.top),
            ] {
                for c in 0..2 {
                    if condition.fixes(c) {
                        dofs.fix_component(space, &nodes, c, |_| 0.0);
                    }
                }
            }
        }
    }
    dofs
}

/// Stage 2: the energy functional with only the terms the scene needs (springs unless
/// prescribed, centre unknowns only when free, G_ε only when ε > 0), under `load`.
pub fn functional(
    s: &Scenario,
    mesh: &Mesh,
    space: &Space,
    load: Load,
) -> Result<EnergyFunctional<FibreDensity>, ScenarioError> {
    functional_with_dofs(s, mesh, space, load, outer_dofs(s, mesh, space))
}

/// [`functional`] with a dof map of the caller's: the outer boundary's ([`outer_dofs`]) with
/// more nodes prescribed, for example a region held in a computed state
/// ([`fem::DofMap::hold_nodes`]).
pub fn functional_with_dofs(
    s: &Scenario,
    mesh: &Mesh,
    space: &Space,
    load: Load,
    dofs: DofMap,
) -> Result<EnergyFunctional<FibreDensity>, ScenarioError> {
    let density = energy::presets::fibre_density(&s.material.parameters())
        .map_err(ScenarioError::Material)?;
    EnergyFunctional::builder(mesh, space, density)
        .dofs(dofs)
        .quadrature_degree(s.discretisation.quadrature_degree)
        .particles(particle_set(s, s.particles.model), load)
        .higher_gradient(s.epsilon, s.dg_alpha)
        .build()
        .map_err(ScenarioError::Discretisation)
}

/// The start of the first load step, with the evaluations it took.
pub struct InitialGuess {
    pub x: Vec<f64>,
    pub evaluations: usize,
}

/// Stage 3: the start of the first load step. With `polyconvex_initial_guess`, the minimiser of
/// the polyconvex density with the first load's displacement prescribed on every Γ_i
/// (MODEL.md §5), from the particles' blended radial field; otherwise that field itself.
pub fn initial_guess(
    s: &Scenario,
    mesh: &Mesh,
    space: &Space,
    f: &EnergyFunctional<FibreDensity>,
    parallelism: Parallelism,
    progress: &mut dyn FnMut(Event),
) -> Result<InitialGuess, ScenarioError> {
    // The particles and load of `f`, with the particles' displacement prescribed.
    let (prescribed, load) = match (f.particles(), f.load()) {
        (Some(p), Some(l)) => (
            ParticleSet {
                model: ParticleModel::Prescribed,
                free_centres: false,
                ..p.clone()
            },
            l.clone(),
        ),
        _ => (
            particle_set(s, ParticleModel::Prescribed),
            Load::contraction(load_path(s)[0].clone()),
        ),
    };
    let field = |t: f64| -> Vec<f64> {
        let l = scaled_load(&load, t);
        space
            .nodes
            .iter()
            .flat_map(|&p| starting_displacement(&prescribed, &l, p))
            .collect()
    };
    if !s.solver.polyconvex_initial_guess {
        return Ok(InitialGuess {
            x: f.unknowns(&field(1.0)),
            evaluations: 0,
        });
    }
    let mut guess = EnergyFunctional::builder(mesh, space, InvariantDensity(PolyconvexGuess))
        .dofs(outer_dofs(s, mesh, space))
        .quadrature_degree(s.discretisation.quadrature_degree)
        .particles(prescribed.clone(), load.clone())
        .build()
        .map_err(ScenarioError::Discretisation)?;
    let m = guess_preconditioner(s, space, &mut guess, parallelism)?;
    let stop = Stopping {
        gradient_tolerance: 1e-6,
        max_iterations: 5_000,
        ..Default::default()
    };
    // Continuation in the load: the particles' field at the full load can invert cells (a
    // large expansion near the fixed outer boundary or another particle). Then the load is
    // reached in smaller steps, each starting from the last solution plus the change of the
    // field, halving a step whose start is inadmissible.
    let (mut done, mut dt) = (0.0f64, 1.0f64);
    let mut solved = vec![0.0; 2 * space.nodes.len()];
    let mut field_done = vec![0.0; solved.len()];
    let mut evaluations = 0;
    let mut iterations = 0;
    while done < 1.0 {
        let t = (done + dt).min(1.0);
        guess
            .set_load(&scaled_load(&load, t))
            .map_err(ScenarioError::Discretisation)?;
        let field_t = field(t);
        let start: Vec<f64> = solved
            .iter()
            .zip(field_t.iter().zip(&field_done))
            .map(|(u, (a, b))| u + a - b)
            .collect();
        let result = NonlinearCg::polak_ribiere_plus().minimize(
            &FeObjective::new(&guess, parallelism),
            guess.dofs().restrict(&start),
            &stop,
            Some(&m),
            &mut [],
        );
        match result {
            Ok(r) => {
                evaluations += r.evaluations;
                iterations += r.iterations;
                solved = guess.dofs().expand(&r.x);
                field_done = field_t;
                done = t;
            }
            Err(optim::OptimError::NonFiniteStart { .. }) if dt > 1.0 / 1024.0 => {
                evaluations += 1;
                dt /= 2.0;
            }
            Err(e) => return Err(ScenarioError::InitialGuess(e)),
        }
    }
    progress(Event::InitialGuess {
        iterations,
        evaluations,
    });
    Ok(InitialGuess {
        x: f.unknowns(&solved),
        evaluations,
    })
}

/// `load` with every contraction scaled by `t` (held centres unchanged).
fn scaled_load(load: &Load, t: f64) -> Load {
    Load {
        contraction: load.contraction.iter().map(|u| t * u).collect(),
        centres: load.centres.clone(),
    }
}

/// Runs the scenario: every stage in order. Element loops run as `parallelism` says (on the
/// current rayon pool, or on the calling thread).
pub fn solve(
    s: &Scenario,
    parallelism: Parallelism,
    progress: &mut dyn FnMut(Event),
) -> Result<Solution, ScenarioError> {
    solve_with(s, parallelism, progress, None, None)
}

/// [`solve`], continued from `resume` when given (its scenario must be `s`: the initial guess
/// is skipped, the load steps go on from the checkpoint's), saving checkpoints as
/// `checkpointing` says. The scenario's adaptive cycles are not run here: [`crate::run`]
/// runs them after this.
pub fn solve_with(
    s: &Scenario,
    parallelism: Parallelism,
    progress: &mut dyn FnMut(Event),
    resume: Option<Checkpoint>,
    checkpointing: Option<&mut Checkpointing<'_>>,
) -> Result<Solution, ScenarioError> {
    s.validate()?;
    let start = Instant::now();
    let mesh = mesh(s)?;
    let mesh_s = start.elapsed().as_secs_f64();
    let from = match resume {
        Some(c) => Start::Resume(c),
        None => Start::Fresh,
    };
    let mut sol = solve_from(s, mesh, from, start, parallelism, progress, checkpointing)?;
    sol.phases.mesh_s = mesh_s;
    Ok(sol)
}

/// A state to start from on another mesh: the full displacement (two entries per node of the
/// scenario's space on that mesh) and the centres.
pub struct StartState {
    pub u: Vec<f64>,
    pub centres: Vec<[f64; 2]>,
}

/// [`solve`] on a given mesh of the scenario's geometry (a refined one, say), from the initial
/// guess, or from `start` when given (the initial guess is then skipped: the state must be
/// admissible for the first load step; prescribed dofs take the functional's values).
pub fn solve_on_mesh(
    s: &Scenario,
    mesh: Mesh,
    start: Option<StartState>,
    parallelism: Parallelism,
    progress: &mut dyn FnMut(Event),
) -> Result<Solution, ScenarioError> {
    s.validate()?;
    let from = match start {
        Some(state) => Start::From(state),
        None => Start::Fresh,
    };
    solve_from(s, mesh, from, Instant::now(), parallelism, progress, None)
}

/// The seconds since `lap`, which restarts.
fn split(lap: &mut Instant) -> f64 {
    let now = Instant::now();
    let t = now.duration_since(*lap).as_secs_f64();
    *lap = now;
    t
}

/// Where the load steps of a solve begin.
enum Start {
    /// From the initial guess (MODEL.md §5).
    Fresh,
    /// From a checkpoint of the same scenario.
    Resume(Checkpoint),
    /// From a given state at step 1.
    From(StartState),
}

fn solve_from(
    s: &Scenario,
    mesh: Mesh,
    from: Start,
    start: Instant,
    parallelism: Parallelism,
    progress: &mut dyn FnMut(Event),
    checkpointing: Option<&mut Checkpointing<'_>>,
) -> Result<Solution, ScenarioError> {
    let interrupted = |c: &Option<&mut Checkpointing<'_>>, step| {
        if c.as_ref().is_some_and(|c| c.stop_requested()) {
            Err(ScenarioError::Interrupted {
                step,
                checkpoint_error: Some("interrupted before the first checkpoint".into()),
            })
        } else {
            Ok(())
        }
    };
    let mut lap = Instant::now();
    let space = space(s, &mesh);
    let path = load_path(s);
    if let Start::Resume(c) = &from {
        c.check(path.len())?;
    }
    let first = match &from {
        Start::Resume(c) => c.step,
        _ => 1,
    };
    let mut functional = functional(s, &mesh, &space, Load::contraction(path[first - 1].clone()))?;
    let functional_s = split(&mut lap);
    progress(Event::Meshed {
        cells: mesh.triangles.len(),
        vertices: mesh.vertices.len(),
        unknowns: functional.dim(),
        min_angle_deg: mesh.quality().min_angle_deg,
    });
    interrupted(&checkpointing, first)?;
    let from = match from {
        Start::Resume(c) => c,
        Start::From(state) => {
            if state.u.len() != space.n_dofs() {
                return Err(ScenarioError::Invalid(format!(
                    "the starting displacement has {} entries, the space {}",
                    state.u.len(),
                    space.n_dofs()
                )));
            }
            let mut x = functional.dofs().restrict(&state.u);
            if functional.dim() > x.len() {
                x.extend(state.centres.iter().flatten());
            }
            if x.len() != functional.dim() {
                return Err(ScenarioError::Invalid(format!(
                    "the starting state gives {} unknowns, the functional has {}",
                    x.len(),
                    functional.dim()
                )));
            }
            first_step(s, x, 0)
        }
        Start::Fresh => {
            let guess = initial_guess(s, &mesh, &space, &functional, parallelism, progress)?;
            first_step(s, guess.x, guess.evaluations)
        }
    };
    interrupted(&checkpointing, first)?;
    let initial_guess_s = split(&mut lap);
    let initial_guess_evaluations = from.initial_guess_evaluations;
    let wall_time_before = from.wall_time_s;
    let m = preconditioner(s, &space, &mut functional, parallelism)?;
    interrupted(&checkpointing, first)?;
    let preconditioner_s = split(&mut lap);
    let done = load_steps_from(
        s,
        &mesh,
        &mut functional,
        from,
        m.as_ref().map(|p| p as &dyn Preconditioner),
        parallelism,
        progress,
        checkpointing,
    )?;
    let phases = Phases {
        mesh_s: 0.0, // solve_with's, where it generates the mesh
        functional_s,
        initial_guess_s,
        preconditioner_s,
        load_steps_s: split(&mut lap),
    };
    let u = functional.dofs().expand(&done.x);
    let centres = functional.centres(&done.x);
    Ok(Solution {
        scenario: s.clone(),
        mesh,
        space,
        functional,
        x: done.x,
        u,
        centres,
        steps: done.steps,
        history: done.history,
        saved_steps: done.saved,
        saved_steps_mesh: None,
        saved_cycles: Vec::new(),
        initial_guess_evaluations,
        wall_time_s: wall_time_before + start.elapsed().as_secs_f64(),
        phases,
    })
}
