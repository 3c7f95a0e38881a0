//! Finite-element discretisation of the matrix energy Π[y, z] (MODEL.md §3–4).
//!
//! Owns geometry ([`Geometry`]), meshing ([`mesh_geometry`]), meshes and their refinement
//! ([`Mesh`]), P1/P2 spaces ([`Space`]), the dof layer ([`DofMap`]), particles and their load
//! ([`ParticleSet`], [`Load`]), quadrature, the energy functional with one module per term
//! ([`EnergyFunctional`]), transfer between refinement levels ([`transfer`]), error indicators and
//! markings for adaptive refinement ([`estimate`]), sampling a displacement at any point
//! ([`Sampler`]) and XDMF/HDF5 output ([`io`]). Pointwise densities come from the
//! `energy` crate; nothing here knows a scenario.

// Kernels index several small arrays in lockstep; `!(x > 0.0)` deliberately catches NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

mod assembly;
mod dofs;
mod error;
pub mod estimate;
mod geometry;
pub mod gmsh;
pub mod io;
mod locate;
mod mesh;
mod meshing;
mod particles;
mod preflight;
mod probe;
pub mod quadrature;
mod sizing;
mod space;
pub mod transfer;

pub use assembly::{
    ComponentBlocks, EnergyFunctional, EnergyParts, FunctionalBuilder, HessianPattern, Parallelism,
    Workspace, check_higher_gradient,
};
pub use dofs::DofMap;
pub use error::FemError;
pub use geometry::{Circle, Cut, Geometry, Outer, Point, centroid, segment_distance};
pub use locate::CellLocator;
pub use mesh::{BoundaryEdge, BoundaryTag, Edges, Mesh, QualityReport};
pub use meshing::mesh_geometry;
pub use particles::{Load, Particle, ParticleModel, ParticleSet, starting_displacement};
pub use preflight::{MeshEstimate, preflight};
pub use probe::{Frame, Sample, Sampler};
pub use sizing::{LocalSize, MeshSizing};
pub use space::{Degree, Space};
