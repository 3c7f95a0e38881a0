//! Unconstrained minimisers for large, nonconvex, smooth energies (nonlinear CG, L-BFGS,
//! trust-region Newton–CG) with their line searches.
//!
//! Sees vectors, never meshes. Nothing here is implemented yet (issue 4).
