//! Preconditioners for finite-element energies: Jacobi and a sparse Cholesky factorisation
//! (faer) of a stiffness-like matrix, shifted until it is positive definite, factored once,
//! in f64 or f32.
//!
//! f32 is offered because every apply reads the whole factor and is memory bound, and on a P2
//! run the apply is most of the time (measurements: docs/perf/from-source.md).
//!
//! | module | owns |
//! |---|---|
//! | `jacobi` | [`DiagonalPreconditioner`] |
//! | `ordering` | [`FillOrdering`]: METIS's nested dissection (postordered) or minimum degree |
//! | `factor` | the numeric factor and its shift search, [`FactorPrecision`], faer's solve |
//! | `amg` | [`Multigrid`]: smoothed-aggregation algebraic multigrid for a scalar stiffness (memory linear in the unknowns) |
//! | `blocks` | [`ComponentBlockPreconditioner`]: one scalar factor for every displacement component |
//! | `csr` | compressed sparse rows and their products, for `amg` |
//! | `cholesky` | [`SparseCholeskyPreconditioner`]: builds the factor, applies it from preallocated scratch |

mod amg;
mod blocks;
mod cholesky;
pub(crate) mod csr;
mod factor;
mod jacobi;
mod ordering;
#[cfg(test)]
mod tests;

pub use crate::tree_solve::SolveSplit;
pub use amg::{Multigrid, MultigridParameters, Smoother};
pub use blocks::{ComponentBlockPreconditioner, ScalarSolve};
pub use cholesky::SparseCholeskyPreconditioner;
pub use factor::FactorPrecision;
pub use jacobi::DiagonalPreconditioner;
pub use ordering::FillOrdering;
