//! Stage 4, the preconditioner: the rest stiffness (the Hessian in the undeformed state),
//! factored whole, or as one scalar matrix for both displacement components (factored, or
//! preconditioned by multigrid): docs/solver.

use energy::FibreDensity;
use fem::{EnergyFunctional, Load, Parallelism, Space};
use optim::{
    ComponentBlockPreconditioner, FillOrdering, Preconditioner, ScalarSolve,
    SparseCholeskyPreconditioner,
};

use crate::error::ScenarioError;
use crate::scenario::{FactorPrecisionName, PreconditionerName, Scenario};

/// Stage 4: the preconditioner the scenario asks for (the reference stiffness, factored once).
pub fn preconditioner(
    s: &Scenario,
    space: &Space,
    f: &mut EnergyFunctional<FibreDensity>,
    parallelism: Parallelism,
) -> Result<Option<ScenePreconditioner>, ScenarioError> {
    match s.solver.preconditioner {
        PreconditionerName::None => Ok(None),
        PreconditionerName::ReferenceStiffness => {
            stiffness_at_rest(f, s.solver.factor_precision, parallelism)
                .map(|m| Some(ScenePreconditioner::Full(Box::new(m))))
        }
        PreconditionerName::ScalarReferenceStiffness | PreconditionerName::ScalarMultigrid => {
            scalar_stiffness_at_rest(f, space, scalar_solve(s), parallelism)
                .map(|m| Some(ScenePreconditioner::Blocks(Box::new(m))))
        }
    }
}

/// How the scenario's scalar preconditioner solves with the scalar stiffness.
fn scalar_solve(s: &Scenario) -> ScalarSolve {
    match s.solver.preconditioner {
        PreconditionerName::ScalarMultigrid => ScalarSolve::Multigrid(Default::default()),
        _ => ScalarSolve::Cholesky {
            precision: s.solver.factor_precision.precision(),
            ordering: FillOrdering::default(),
        },
    }
}

/// [`stiffness_at_rest`] as one scalar stiffness for both displacement components.
fn scalar_stiffness_at_rest<S: energy::StrainEnergy>(
    f: &mut EnergyFunctional<S>,
    space: &Space,
    solve: ScalarSolve,
    parallelism: Parallelism,
) -> Result<ComponentBlockPreconditioner, ScenarioError> {
    let a = lower_stiffness_at_rest(f, parallelism)?;
    let blocks = f.component_blocks(space);
    ComponentBlockPreconditioner::new(&a, blocks.unknowns, Some(&blocks.positions), solve)
        .map(|m| m.with_parallelism(parallelism))
        .map_err(ScenarioError::Preconditioner)
}

/// The preconditioner a scenario names.
pub enum ScenePreconditioner {
    /// `reference-stiffness`.
    Full(Box<SparseCholeskyPreconditioner>),
    /// `scalar-reference-stiffness` and `scalar-multigrid`.
    Blocks(Box<ComponentBlockPreconditioner>),
}

impl ScenePreconditioner {
    /// Entries of its Cholesky factor.
    pub fn factor_entries(&self) -> usize {
        match self {
            Self::Full(m) => m.factor_entries(),
            Self::Blocks(m) => m.factor_entries(),
        }
    }
}

impl Preconditioner for ScenePreconditioner {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        match self {
            Self::Full(m) => m.apply(r, z),
            Self::Blocks(m) => m.apply(r, z),
        }
    }
}

/// The initial guess's preconditioner: the scenario's kind of rest-stiffness factor for the
/// polyconvex functional `f` (the full one when the scenario asks for none).
pub(super) fn guess_preconditioner<S: energy::StrainEnergy>(
    s: &Scenario,
    space: &Space,
    f: &mut EnergyFunctional<S>,
    parallelism: Parallelism,
) -> Result<ScenePreconditioner, ScenarioError> {
    let precision = s.solver.factor_precision;
    Ok(match s.solver.preconditioner {
        PreconditionerName::ScalarReferenceStiffness | PreconditionerName::ScalarMultigrid => {
            ScenePreconditioner::Blocks(Box::new(scalar_stiffness_at_rest(
                f,
                space,
                scalar_solve(s),
                parallelism,
            )?))
        }
        _ => ScenePreconditioner::Full(Box::new(stiffness_at_rest(f, precision, parallelism)?)),
    })
}

/// The sparse Cholesky factor of the Hessian of `f` in the undeformed state (no load, every
/// displacement zero, centres at rest): positive definite for the polyconvex density, and the
/// reference stiffness of the scene's density. The load of `f` is restored.
fn stiffness_at_rest<S: energy::StrainEnergy>(
    f: &mut EnergyFunctional<S>,
    precision: FactorPrecisionName,
    parallelism: Parallelism,
) -> Result<SparseCholeskyPreconditioner, ScenarioError> {
    let a = lower_stiffness_at_rest(f, parallelism)?;
    SparseCholeskyPreconditioner::from_lower_with(a, precision.precision())
        .map(|m| m.with_parallelism(parallelism))
        .map_err(ScenarioError::Preconditioner)
}

/// The lower triangle of the Hessian of `f` at rest (see [`stiffness_at_rest`]).
fn lower_stiffness_at_rest<S: energy::StrainEnergy>(
    f: &mut EnergyFunctional<S>,
    parallelism: Parallelism,
) -> Result<faer::sparse::SparseColMat<usize, f64>, ScenarioError> {
    let load = f.load().cloned();
    let n_particles = f.particles().map_or(0, |p| p.particles.len());
    if n_particles > 0 {
        f.set_load(&Load::none(n_particles))
            .map_err(ScenarioError::Discretisation)?;
    }
    let rest = f.unknowns(&vec![0.0; f.dofs().free_index.len()]);
    let a = f
        .hessian_lower_matrix(&rest, parallelism)
        .map_err(ScenarioError::Discretisation)?;
    if let Some(load) = load {
        f.set_load(&load).map_err(ScenarioError::Discretisation)?;
    }
    Ok(a)
}
