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
//! Measured with `cargo run --release -p optim --example compare_methods`: 12 two-well chains
//! (the paper's bistable uniaxial density, 1000 elements, fixed ends at mean stretches 0.45,
//! 0.55, 0.65, 0.75 inside the spinodal region, 3 starting wiggles each), all to
//! ‖∇f‖∞ < 10⁻⁷; "Cholesky" is [`SparseCholeskyPreconditioner`] of the stiffness of the
//! undeformed bar, factored once. Totals over the 12 runs (one core of this 2-core machine):
//!
//! | method | evaluations | Hessian products | time (s) | E ≤ E(PR+) | mean (E − E(PR+))/E(PR+) |
//! |---|---|---|---|---|---|
//! | PR+ CG (authors) | 210 576 | 0 | 4.905 | 12/12 | +0.000 |
//! | HZ CG | 121 021 | 0 | 3.185 | 7/12 | −0.018 |
//! | L-BFGS m=10 | 44 452 | 0 | 1.649 | 9/12 | −0.014 |
//! | TR Newton-CG | 1 097 | 39 951 | 0.248 | 8/12 | +0.046 |
//! | PR+ CG + Cholesky | 1 362 | 0 | 0.036 | 7/12 | −0.248 |
//! | HZ CG + Cholesky | 1 300 | 0 | 0.039 | 8/12 | −0.203 |
//! | L-BFGS m=10 + Cholesky | 1 262 | 0 | 0.054 | 7/12 | −0.231 |
//! | TR Newton-CG + Cholesky | 632 | 1 369 | 0.063 | 10/12 | −0.298 |
//!
//! Every run converged. The energy is nonconvex, so methods stop in different metastable phase
//! mixtures; preconditioned methods reach markedly lower energies on average. The default,
//! [`Method::default`], is PR+ CG: with the reference-stiffness preconditioner it is the
//! fastest method whose mean energy is no higher than unpreconditioned PR+ CG's (155× fewer
//! evaluations, 136× less time); pass that preconditioner whenever the problem can supply it.
//!
//! On the finite-element problems (the `scenarios` crate, P1, max |∇Π| < 10⁻⁵; "Cholesky" =
//! sparse Cholesky of the Hessian of the undeformed state):
//!
//! | reference pair, fixed centres, 24 276 cells | evaluations | time (s) | Π |
//! |---|---|---|---|
//! | PR+ CG | 1 247 | 1.69 | 4.223241 |
//! | HZ CG | 1 267 | 1.56 | 4.223188 |
//! | L-BFGS m=10 | 508 | 0.84 | 4.223241 |
//! | TR Newton-CG | 55 | 1.80 | 4.223241 |
//! | PR+ CG + Cholesky | 266 | 0.96 | 4.223214 |
//! | HZ CG + Cholesky | 251 | 0.97 | 4.223214 |
//! | L-BFGS m=10 + Cholesky | 184 | 1.05 | 4.223214 |
//! | TR Newton-CG + Cholesky | 35 | 1.94 | 4.223214 |
//!
//! | tether pair, bistable, 4 load steps, mesh × 1.5 (≈ 31 000 cells) | evaluations | time (s) | Π |
//! |---|---|---|---|
//! | PR+ CG | 27 007 | 18.5 | 0.772535 |
//! | HZ CG | 35 293 | 34.5 | 0.771987 |
//! | L-BFGS m=10 | 12 053 | 21.2 | 0.771854 |
//! | PR+ CG + Cholesky | 2 537 | 5.0 | 0.771919 |
//! | HZ CG + Cholesky | 3 072 | 8.3 | 0.771256 |
//! | L-BFGS m=10 + Cholesky | 1 898 | 6.7 | 0.771182 |
//!
//! On the bistable problem, where the choice matters, preconditioned PR+ CG is the fastest
//! method reaching an energy no higher than PR+ CG's (3.7× less time, 10.6× fewer evaluations);
//! it is the default of the scenarios.

// `!(x < 0.0)` is deliberate throughout: it is also true for NaN, which must take the safe branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod control;
mod error;
mod lbfgs;
mod linesearch;
mod minimizer;
mod ncg;
mod objective;
mod precond;
mod stepper;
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
pub use precond::{
    DiagonalPreconditioner, FactorPrecision, FillOrdering, SolveSplit, SparseCholeskyPreconditioner,
};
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
