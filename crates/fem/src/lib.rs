//! Finite-element discretisation of the matrix energy Π[y, z] (MODEL.md §3–4).
//!
//! Will own: geometry and meshing of the paper's domains, P1/P2 vector Lagrange spaces, quadrature,
//! the bulk, particle-spring and DG ε-terms with fused value and gradient, and XDMF/HDF5 output.
//! Pointwise densities come from the `energy` crate. Nothing here is implemented yet (issue 3).
