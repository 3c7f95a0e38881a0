//! The quasi-static solve of a scenario: mesh, space, boundary conditions, the initial guess of
//! MODEL.md §5, then one minimisation per load step, each starting from the previous state.

use std::time::Instant;

use energy::{FibreDensity, InvariantDensity, PolyconvexGuess, StrainEnergy};
use fem::{
    BoundaryTag, DofMap, EnergyFunctional, Mesh, Particle, Space, SpringModel, Springs,
    mesh_geometry,
};
use optim::{
    IterationState, Lbfgs, LinearOperator, Method, NonlinearCg, Objective, Observer,
    Preconditioner, SparseCholeskyPreconditioner, Stopping, TrustRegionNewtonCg,
};
use serde::Serialize;

use crate::error::ScenarioError;
use crate::scenario::{MethodName, OuterBoundary, ParticleModel, PreconditionerName, Scenario};

/// What a long run reports while it works.
#[derive(Debug, Clone, Copy)]
pub enum Event {
    Meshed {
        cells: usize,
        vertices: usize,
        unknowns: usize,
        min_angle_deg: f64,
    },
    InitialGuess {
        iterations: usize,
        evaluations: usize,
    },
    StepStarted {
        step: usize,
        steps: usize,
        contraction_percent: f64,
    },
    Iteration {
        step: usize,
        state: IterationState,
    },
    StepFinished {
        step: usize,
        record: StepRecord,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepRecord {
    pub step: usize,
    pub contraction_percent: f64,
    pub energy: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub grad_inf_norm: f64,
    pub termination: &'static str,
    pub converged: bool,
    pub wall_time_s: f64,
}

/// One row of the energy/gradient history.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HistoryRow {
    pub step: usize,
    pub iteration: usize,
    pub evaluations: usize,
    pub energy: f64,
    pub grad_inf_norm: f64,
}

/// The state after the last load step, with what produced it.
pub struct Solution {
    pub scenario: Scenario,
    pub mesh: Mesh,
    pub space: Space,
    pub dofs: DofMap,
    pub functional: EnergyFunctional<FibreDensity>,
    /// Unknowns of the last step (free displacements, then free centres).
    pub x: Vec<f64>,
    /// Full displacement, two entries per node.
    pub u: Vec<f64>,
    /// Deformed centres z_i (= reference centres when fixed).
    pub centres: Vec<[f64; 2]>,
    pub steps: Vec<StepRecord>,
    pub history: Vec<HistoryRow>,
    pub initial_guess_evaluations: usize,
    pub wall_time_s: f64,
}

impl Solution {
    pub fn iterations(&self) -> usize {
        self.steps.iter().map(|s| s.iterations).sum()
    }
    pub fn evaluations(&self) -> usize {
        self.initial_guess_evaluations + self.steps.iter().map(|s| s.evaluations).sum::<usize>()
    }
}

/// The functional as the optimiser sees it.
struct FeObjective<'a, S>(&'a EnergyFunctional<S>);

struct FeHessian<'a, S> {
    f: &'a EnergyFunctional<S>,
    x: Vec<f64>,
}

impl<S: StrainEnergy> LinearOperator for FeHessian<'_, S> {
    fn apply(&self, v: &[f64], out: &mut [f64]) {
        self.f.hessian_vector(&self.x, v, out);
    }
}

impl<S: StrainEnergy> Objective for FeObjective<'_, S> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        self.0.value_and_gradient(x, g)
    }
    fn hessian(&self, x: &[f64]) -> Option<Box<dyn LinearOperator + '_>> {
        Some(Box::new(FeHessian {
            f: self.0,
            x: x.to_vec(),
        }))
    }
}

/// Forwards iterations to the caller's progress and records the history.
struct Reporter<'a> {
    step: usize,
    history: &'a mut Vec<HistoryRow>,
    progress: &'a mut dyn FnMut(Event),
    every: usize,
}

impl Observer for Reporter<'_> {
    fn every(&self) -> usize {
        self.every
    }
    fn observe(&mut self, s: &IterationState) -> std::ops::ControlFlow<()> {
        self.history.push(HistoryRow {
            step: self.step,
            iteration: s.iteration,
            evaluations: s.evaluations,
            energy: s.value,
            grad_inf_norm: s.grad_inf_norm,
        });
        (self.progress)(Event::Iteration {
            step: self.step,
            state: *s,
        });
        std::ops::ControlFlow::Continue(())
    }
}

fn method(name: MethodName) -> Method {
    match name {
        MethodName::PrCg => Method::NonlinearCg(NonlinearCg::polak_ribiere_plus()),
        MethodName::HzCg => Method::NonlinearCg(NonlinearCg::hager_zhang()),
        MethodName::Lbfgs => Method::Lbfgs(Lbfgs::default()),
        MethodName::TrustRegion => Method::TrustRegion(TrustRegionNewtonCg::default()),
    }
}

fn failed(e: impl std::fmt::Display) -> ScenarioError {
    ScenarioError::Failed(e.to_string())
}

/// Displacement dofs: the outer boundary fixed at 0 when asked, and for prescribed particles
/// u = −c_i (x − z̄_i)/R_i on Γ_i.
fn dof_map(
    s: &Scenario,
    mesh: &Mesh,
    space: &Space,
    contraction: &[f64],
    prescribe_holes: bool,
) -> DofMap {
    let mut dofs = DofMap::all_free(space);
    if s.outer_boundary == OuterBoundary::Fixed {
        dofs.fix_nodes(space, &space.nodes_on(mesh, BoundaryTag::Outer), |_| {
            [0.0, 0.0]
        });
    }
    if prescribe_holes {
        for (i, h) in s.geometry.holes.iter().enumerate() {
            let (c, r, u0) = (h.centre, h.radius, contraction[i]);
            dofs.fix_nodes(space, &space.nodes_on(mesh, BoundaryTag::Hole(i)), |p| {
                [-u0 * (p[0] - c[0]) / r, -u0 * (p[1] - c[1]) / r]
            });
        }
    }
    dofs
}

fn springs(s: &Scenario, contraction: &[f64]) -> Option<Springs> {
    let model = match s.particles.model {
        ParticleModel::Prescribed => return None,
        ParticleModel::StiffParticle => SpringModel::StiffParticle,
        ParticleModel::SoftCluster => SpringModel::SoftCluster,
    };
    Some(Springs {
        model,
        k: s.particles.k,
        particles: s
            .geometry
            .holes
            .iter()
            .enumerate()
            .map(|(i, h)| Particle {
                hole: i,
                centre: h.centre,
                radius: h.radius,
                contraction: contraction[i],
            })
            .collect(),
        free_centres: s.particles.free_centres,
    })
}

/// The load factor of each step: 1/n, 2/n, ..., 1, then back down to 0 when reversing.
fn load_factors(s: &Scenario) -> Vec<f64> {
    let n = s.loading.steps;
    let mut f: Vec<f64> = (1..=n).map(|k| k as f64 / n as f64).collect();
    if s.loading.reverse {
        f.extend((0..n).rev().map(|k| k as f64 / n as f64));
    }
    f
}

/// Runs the scenario.
pub fn solve(s: &Scenario, progress: &mut dyn FnMut(Event)) -> Result<Solution, ScenarioError> {
    s.validate()?;
    let start = Instant::now();
    let mesh =
        mesh_geometry(&s.geometry, &s.mesh).map_err(|e| ScenarioError::Invalid(e.to_string()))?;
    let space = Space::new(&mesh, s.discretisation.degree);
    let density = energy::presets::fibre_density(&s.material.parameters()).map_err(failed)?;
    let prescribed = s.particles.model == ParticleModel::Prescribed;
    let q = s.discretisation.quadrature_degree;
    let factors = load_factors(s);
    let contraction_at = |t: f64| {
        s.particles
            .contraction
            .iter()
            .map(|u| t * u)
            .collect::<Vec<f64>>()
    };

    let first = contraction_at(factors[0]);
    let dofs0 = dof_map(s, &mesh, &space, &first, prescribed);
    // Only the terms the scene needs: springs unless prescribed, G_ε only when ε > 0.
    let build = |dofs: &DofMap, c: &[f64]| {
        EnergyFunctional::new(&mesh, &space, dofs, density, q, springs(s, c))
            .and_then(|f| f.with_higher_gradient(&mesh, &space, dofs, s.epsilon, s.dg_alpha))
            .map_err(failed)
    };
    let f0 = build(&dofs0, &first)?;
    let quality = mesh.quality();
    progress(Event::Meshed {
        cells: mesh.triangles.len(),
        vertices: mesh.vertices.len(),
        unknowns: f0.dim(),
        min_angle_deg: quality.min_angle_deg,
    });
    let n_centres = f0.dim() - f0.n_free_displacements();
    let reference_centres: Vec<f64> = s.geometry.holes.iter().flat_map(|h| h.centre).collect();

    // Initial guess: the polyconvex density with the first step's contraction imposed on Γ_i.
    let mut initial_guess_evaluations = 0;
    let u_full: Vec<f64>;
    // Each particle's contraction spread into the matrix as the decaying radial field
    // f_i = −u0 R (x − z̄)/|x − z̄|², which equals the imposed −u0 (x − z̄)/R on Γ_i, blended by
    // inverse distance to the particle boundaries so that it is exactly f_i on Γ_i: a start
    // with no inverted cell, even where P2 cells between close particles are small.
    let radial = |c: &[f64]| -> Vec<f64> {
        space
            .nodes
            .iter()
            .flat_map(|p| {
                let mut fields = Vec::with_capacity(c.len());
                for (h, &u0) in s.geometry.holes.iter().zip(c) {
                    let d = [p[0] - h.centre[0], p[1] - h.centre[1]];
                    let r2 = (d[0] * d[0] + d[1] * d[1]).max(h.radius * h.radius);
                    let gap = (r2.sqrt() - h.radius).max(0.0);
                    fields.push((
                        [-u0 * h.radius * d[0] / r2, -u0 * h.radius * d[1] / r2],
                        gap,
                    ));
                }
                if let Some(&(f, _)) = fields.iter().find(|(_, g)| *g <= 1e-12) {
                    return f;
                }
                let total: f64 = fields.iter().map(|(_, g)| 1.0 / g).sum();
                let mut u = [0.0; 2];
                for (f, g) in &fields {
                    u[0] += f[0] / g / total;
                    u[1] += f[1] / g / total;
                }
                u
            })
            .collect()
    };
    let zero_contraction = vec![0.0; s.geometry.holes.len()];
    if s.solver.polyconvex_initial_guess {
        let dofs_g = dof_map(s, &mesh, &space, &first, true);
        let guess = EnergyFunctional::new(
            &mesh,
            &space,
            &dofs_g,
            InvariantDensity(PolyconvexGuess),
            q,
            None,
        )
        .map_err(failed)?;
        // Preconditioned by its stiffness in the undeformed state (polyconvex: positive definite).
        let dofs_rest = dof_map(s, &mesh, &space, &zero_contraction, true);
        let at_rest = EnergyFunctional::new(
            &mesh,
            &space,
            &dofs_rest,
            InvariantDensity(PolyconvexGuess),
            q,
            None,
        )
        .map_err(failed)?;
        let m_guess = SparseCholeskyPreconditioner::new(
            guess.dim(),
            &at_rest.hessian_triplets(&vec![0.0; guess.dim()]),
        )
        .map_err(failed)?;
        let stop = Stopping {
            gradient_tolerance: 1e-6,
            max_iterations: 5_000,
            ..Default::default()
        };
        let start = dofs_g.restrict(&radial(&first));
        let r = NonlinearCg::polak_ribiere_plus()
            .minimize(&FeObjective(&guess), start, &stop, Some(&m_guess), &mut [])
            .map_err(|e| failed(format!("initial guess: {e}")))?;
        initial_guess_evaluations = r.evaluations;
        progress(Event::InitialGuess {
            iterations: r.iterations,
            evaluations: r.evaluations,
        });
        u_full = dofs_g.expand(&r.x);
    } else {
        u_full = radial(&first);
    }
    let mut x = dofs0.restrict(&u_full);
    if n_centres > 0 {
        x.extend_from_slice(&reference_centres);
    }

    let preconditioner = match s.solver.preconditioner {
        PreconditionerName::None => None,
        PreconditionerName::ReferenceStiffness => {
            // The stiffness of the undeformed state: every displacement, prescribed ones
            // included, at zero.
            let dofs_rest = dof_map(s, &mesh, &space, &zero_contraction, prescribed);
            let rest = build(&dofs_rest, &zero_contraction)?;
            let mut at_rest = vec![0.0; rest.dim()];
            if n_centres > 0 {
                at_rest[rest.n_free_displacements()..].copy_from_slice(&reference_centres);
            }
            let t = rest.hessian_triplets(&at_rest);
            Some(SparseCholeskyPreconditioner::new(rest.dim(), &t).map_err(failed)?)
        }
    };
    let m = method(s.solver.method);
    let stopping = Stopping {
        gradient_tolerance: s.solver.gradient_tolerance,
        max_iterations: s.solver.max_iterations,
        ..Default::default()
    };
    let mut steps = Vec::new();
    let mut history = Vec::new();
    let mut functional = f0;
    let mut dofs = dofs0;
    for (k, &t) in factors.iter().enumerate() {
        let step = k + 1;
        let c = contraction_at(t);
        if k > 0 {
            let new_dofs = dof_map(s, &mesh, &space, &c, prescribed);
            // Same free set, new prescribed values (only prescribed particles move them).
            let u = dofs.expand(&x);
            let mut nx = new_dofs.restrict(&u);
            nx.extend_from_slice(&x[dofs.n_free..]);
            x = nx;
            dofs = new_dofs;
            functional = build(&dofs, &c)?;
        }
        progress(Event::StepStarted {
            step,
            steps: factors.len(),
            contraction_percent: t * s.contraction_percent(),
        });
        let step_start = Instant::now();
        let r = {
            let mut reporter = Reporter {
                step,
                history: &mut history,
                progress: &mut *progress,
                every: 10,
            };
            let p: Option<&dyn Preconditioner> =
                preconditioner.as_ref().map(|p| p as &dyn Preconditioner);
            m.minimize(
                &FeObjective(&functional),
                x,
                &stopping,
                p,
                &mut [&mut reporter],
            )
            .map_err(|e| failed(format!("load step {step}: {e}")))?
        };
        if !r.value.is_finite() {
            return Err(failed(format!("step {step}: the energy is not finite")));
        }
        let record = StepRecord {
            step,
            contraction_percent: t * s.contraction_percent(),
            energy: r.value,
            iterations: r.iterations,
            evaluations: r.evaluations,
            grad_inf_norm: r.grad_inf_norm,
            termination: r.termination.name(),
            converged: r.termination.converged(),
            wall_time_s: step_start.elapsed().as_secs_f64(),
        };
        progress(Event::StepFinished { step, record });
        steps.push(record);
        x = r.x;
    }
    let u = dofs.expand(&x);
    let centres = if n_centres > 0 {
        x[dofs.n_free..].chunks(2).map(|c| [c[0], c[1]]).collect()
    } else {
        s.geometry.holes.iter().map(|h| h.centre).collect()
    };
    Ok(Solution {
        scenario: s.clone(),
        mesh,
        space,
        dofs,
        functional,
        x,
        u,
        centres,
        steps,
        history,
        initial_guess_evaluations,
        wall_time_s: start.elapsed().as_secs_f64(),
    })
}
