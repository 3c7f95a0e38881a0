//! Unconstrained minimisers for large, smooth, nonconvex energies, with the line searches they
//! use: nonlinear CG (PR+, Hager–Zhang and other β rules, preconditioned), L-BFGS, and
//! trust-region Newton–CG with Steihaug–Toint handling of negative curvature.
//!
//! Sees vectors, never meshes: a problem is an [`Objective`] with a fused value and gradient,
//! optionally a Hessian operator and a [`Preconditioner`]. +∞ is a legal value (an inverted
//! element): line searches and trust regions shorten the step. Every accepted point keeps the
//! gradient computed with it, so no evaluation is repeated.

// `!(x < 0.0)` is deliberate throughout: it is also true for NaN, which must take the safe branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod control;
mod error;
mod lbfgs;
mod linesearch;
mod ncg;
mod objective;
mod precond;
mod stepper;
mod trust_region;
mod vecops;

pub use control::{History, IterationState, Minimum, Observer, Stopping, TerminationReason};
pub use error::OptimError;
pub use lbfgs::Lbfgs;
pub use linesearch::{
    Backtracking, HagerZhang, LinePoint, LineSearch, LineSearchOutcome, MoreThuente,
};
pub use ncg::{BetaRule, NonlinearCg};
pub use objective::{IdentityPreconditioner, LinearOperator, Objective, Preconditioner};
pub use precond::{DiagonalPreconditioner, SparseCholeskyPreconditioner};
pub use trust_region::TrustRegionNewtonCg;

/// Any of the methods, for callers that pick one at run time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    NonlinearCg(NonlinearCg),
    Lbfgs(Lbfgs),
    TrustRegion(TrustRegionNewtonCg),
}

impl Method {
    pub fn name(&self) -> String {
        match self {
            Method::NonlinearCg(c) => format!("nonlinear CG ({:?})", c.beta),
            Method::Lbfgs(l) => format!("L-BFGS (m = {})", l.memory),
            Method::TrustRegion(_) => "trust-region Newton-CG".into(),
        }
    }

    /// Whether the method calls [`Objective::hessian`].
    pub fn uses_hessian(&self) -> bool {
        matches!(self, Method::TrustRegion(_))
    }

    pub fn minimize(
        &self,
        obj: &dyn Objective,
        x0: Vec<f64>,
        stopping: &Stopping,
        preconditioner: Option<&dyn Preconditioner>,
        observers: &mut [&mut dyn Observer],
    ) -> Result<Minimum, OptimError> {
        match self {
            Method::NonlinearCg(m) => m.minimize(obj, x0, stopping, preconditioner, observers),
            Method::Lbfgs(m) => m.minimize(obj, x0, stopping, preconditioner, observers),
            Method::TrustRegion(m) => m.minimize(obj, x0, stopping, preconditioner, observers),
        }
    }
}
