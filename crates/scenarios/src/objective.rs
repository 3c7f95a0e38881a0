//! The energy functional as the optimiser sees it.

use std::sync::Mutex;

use energy::StrainEnergy;
use fem::{EnergyFunctional, Parallelism, Workspace};
use optim::{LinearOperator, Objective};

/// The energy functional as an [`Objective`] for any `optim` method, with a workspace of the
/// caller's parallelism. The optimiser evaluates through `&self`, one evaluation at a time, so
/// the workspace sits behind a lock that is never contended.
pub struct FeObjective<'a, S> {
    functional: &'a EnergyFunctional<S>,
    workspace: Mutex<Workspace>,
}

impl<'a, S: StrainEnergy> FeObjective<'a, S> {
    pub fn new(functional: &'a EnergyFunctional<S>, parallelism: Parallelism) -> Self {
        Self {
            functional,
            workspace: Mutex::new(functional.workspace(parallelism)),
        }
    }
}

struct FeHessian<'a, 'f, S> {
    objective: &'a FeObjective<'f, S>,
    x: Vec<f64>,
}

impl<S: StrainEnergy> LinearOperator for FeHessian<'_, '_, S> {
    fn apply(&self, v: &[f64], out: &mut [f64]) {
        let mut ws = self.objective.workspace.lock().unwrap();
        self.objective
            .functional
            .hessian_vector(&self.x, v, out, &mut ws);
    }
}

impl<S: StrainEnergy> Objective for FeObjective<'_, S> {
    fn dim(&self) -> usize {
        self.functional.dim()
    }
    fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        let mut ws = self.workspace.lock().unwrap();
        self.functional.value_and_gradient(x, g, &mut ws)
    }
    fn hessian(&self, x: &[f64]) -> Option<Box<dyn LinearOperator + '_>> {
        Some(Box::new(FeHessian {
            objective: self,
            x: x.to_vec(),
        }))
    }
}
