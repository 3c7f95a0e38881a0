//! Unconstrained minimisers for large, smooth, nonconvex energies, with the line searches they
//! use: nonlinear CG (PR+, Hager–Zhang and other β rules, preconditioned), L-BFGS, and
//! trust-region Newton–CG with Steihaug–Toint handling of negative curvature.
//!
//! Every method is a [`Minimizer`]: one `minimize(objective, x0, stopping, preconditioner,
//! observers)`; [`Method`] picks one at run time.
//!
//! Sees vectors, never meshes: a problem is an [`Objective`] with a fused value and gradient,
//! optionally a Hessian operator and a [`Preconditioner`]. +∞ is a legal value (an inverted
//! element): line searches and trust regions shorten the step. Every accepted point keeps the
//! gradient computed with it, so no evaluation is repeated.
//!
//! # Which method
//!
//! The default, [`Method::default`], is PR+ CG (the authors' method). With the
//! reference-stiffness preconditioner ([`SparseCholeskyPreconditioner`]) it is the fastest
//! method whose energies are no higher than unpreconditioned PR+ CG's, on the two-well chains
//! of `--example compare_methods` and on the finite-element tether pair, so pass that
//! preconditioner whenever the problem can supply it. The comparison tables are in
//! docs/perf/from-source.md.
//!
//! For large meshes, [`ComponentBlockPreconditioner`] factors one scalar matrix for every
//! displacement component (a quarter of the entries) or preconditions it by [`Multigrid`]
//! (memory linear in the unknowns); the measurements and where each fails are in
//! docs/solver.

// `!(x < 0.0)` is deliberate throughout: it is also true for NaN, which must take the safe branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod control;
mod error;
mod lbfgs;
mod linesearch;
mod minimizer;
mod ncg;
mod objective;
mod parallelism;
mod precond;
mod stepper;
mod symmetric;
mod tree_solve;
mod trust_region;
mod vecops;

pub use control::{History, IterationState, Minimum, Observer, Stopping, TerminationReason};
pub use error::OptimError;
pub use lbfgs::Lbfgs;
pub use linesearch::{
    Backtracking, HagerZhang, LinePoint, LineSearch, LineSearchOutcome, MoreThuente,
};
pub use minimizer::{Minimizer, Run};
pub use ncg::{BetaRule, NonlinearCg};
pub use objective::{IdentityPreconditioner, LinearOperator, Objective, Preconditioner};
pub use parallelism::Parallelism;
pub use precond::{
    ComponentBlockPreconditioner, DiagonalPreconditioner, FactorPrecision, FillOrdering, Multigrid,
    MultigridParameters, ScalarSolve, Smoother, SolveSplit, SparseCholeskyPreconditioner,
};
pub use symmetric::SymmetricMatrix;
pub use trust_region::TrustRegionNewtonCg;

/// Any of the methods, for callers that pick one at run time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    NonlinearCg(NonlinearCg),
    Lbfgs(Lbfgs),
    TrustRegion(TrustRegionNewtonCg),
}

impl Default for Method {
    /// PR+ nonlinear CG with a Moré–Thuente search (c2 = 0.4): see the crate docs for the
    /// measurements behind the choice.
    fn default() -> Self {
        Method::NonlinearCg(NonlinearCg::polak_ribiere_plus())
    }
}

impl Method {
    pub fn name(&self) -> String {
        match self {
            Method::NonlinearCg(c) => format!("nonlinear CG ({:?})", c.beta),
            Method::Lbfgs(l) => format!("L-BFGS (m = {})", l.memory),
            Method::TrustRegion(_) => "trust-region Newton-CG".into(),
        }
    }

    fn inner(&self) -> &dyn Minimizer {
        match self {
            Method::NonlinearCg(m) => m,
            Method::Lbfgs(m) => m,
            Method::TrustRegion(m) => m,
        }
    }
}

impl Minimizer for Method {
    fn validate(&self) -> Result<(), OptimError> {
        self.inner().validate()
    }

    fn uses_hessian(&self) -> bool {
        self.inner().uses_hessian()
    }

    fn iterate(&self, run: Run<'_, '_, '_>) -> Result<Minimum, OptimError> {
        self.inner().iterate(run)
    }
}
