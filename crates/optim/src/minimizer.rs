//! The one interface of every method: [`Minimizer::minimize`] validates, evaluates the start
//! and checks it, then hands the method a [`Run`] to iterate.

use crate::control::{Minimum, Observer, Progress, Stopping};
use crate::error::OptimError;
use crate::objective::{IdentityPreconditioner, Objective, Preconditioner};
use crate::stepper::{Iterate, start};

/// What [`Minimizer::minimize`] hands a method once the start is evaluated and not yet
/// converged: the objective, the preconditioner (M = I when none is given), the iterate and
/// the counters with the stopping rules. Opaque outside this crate.
pub struct Run<'r, 'a, 'o>(
    pub(crate) &'r dyn Objective,
    pub(crate) &'r dyn Preconditioner,
    pub(crate) Iterate,
    pub(crate) Progress<'a, 'o>,
);

/// A minimisation method: this crate's [`crate::NonlinearCg`], [`crate::Lbfgs`],
/// [`crate::TrustRegionNewtonCg`] and the run-time choice [`crate::Method`]. Callers need the
/// trait in scope (`use optim::Minimizer`) to call `minimize`. [`Run`] is opaque, so the trait
/// is for calling methods, not for implementing new ones outside this crate.
pub trait Minimizer {
    /// Checks the method's own parameters.
    fn validate(&self) -> Result<(), OptimError>;

    /// Whether the method calls [`Objective::hessian`] (the caller can skip building one).
    fn uses_hessian(&self) -> bool {
        false
    }

    /// Iterates from the evaluated start to a [`Minimum`]. Called by [`Minimizer::minimize`].
    fn iterate(&self, run: Run<'_, '_, '_>) -> Result<Minimum, OptimError>;

    /// Minimises `obj` from `x0` until a rule of `stopping` fires, preconditioned by
    /// `preconditioner` (M = I when `None`), reporting to `observers`.
    fn minimize(
        &self,
        obj: &dyn Objective,
        x0: Vec<f64>,
        stopping: &Stopping,
        preconditioner: Option<&dyn Preconditioner>,
        observers: &mut [&mut dyn Observer],
    ) -> Result<Minimum, OptimError> {
        self.validate()?;
        let mut progress = Progress::new(stopping, observers);
        let it = start(obj, x0, &mut progress)?;
        if let Some(r) = progress.check_start(it.f, &it.g) {
            return Ok(progress.finish(it.x, it.f, it.g, r));
        }
        let m = preconditioner.unwrap_or(&IdentityPreconditioner);
        self.iterate(Run(obj, m, it, progress))
    }
}
