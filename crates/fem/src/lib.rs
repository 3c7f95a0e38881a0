//! Finite-element discretisation of the matrix energy Π[y, z] (MODEL.md §3–4).
//!
//! Owns geometry ([`Geometry`]), meshing ([`mesh_geometry`]), meshes and their refinement
//! ([`Mesh`]), and (in progress) P1/P2 spaces, quadrature, assembly and XDMF/HDF5 output.
//! Pointwise densities come from the `energy` crate.

// Kernels index several small arrays in lockstep; `!(x > 0.0)` deliberately catches NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

mod assembly;
mod dg;
mod error;
mod geometry;
pub mod gmsh;
pub mod io;
mod mesh;
mod meshing;
pub mod quadrature;
mod space;

pub use assembly::{EnergyFunctional, EnergyParts, Particle, SpringModel, Springs};
pub use error::FemError;
pub use geometry::{Circle, Cut, Geometry, Outer, Point};
pub use mesh::{BoundaryEdge, BoundaryTag, Edges, Mesh, QualityReport};
pub use meshing::{LocalSize, MeshSizing, mesh_geometry};
pub use space::{Degree, DofMap, Space};
