//! What a run will cost, known before meshing: cells, unknowns and peak memory, so that a
//! caller can refuse a run the machine cannot hold instead of finding out an hour in.

use fem::Degree;

use crate::error::ScenarioError;
use crate::scenario::Scenario;

/// The estimated size of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunEstimate {
    pub cells: usize,
    pub unknowns: usize,
    /// Peak resident memory of the whole run, bytes.
    pub memory_bytes: u64,
}

/// Peak resident memory per cell, measured with `/usr/bin/time -v` on the reference pair
/// (24 k cells) and the tether pair (69 k cells): P1 3.4–3.7 kB, P2 13 kB, P2 with the G_ε
/// term 28 kB (its interior-penalty matrix and the Hessian the preconditioner factors).
fn bytes_per_cell(degree: Degree, epsilon: f64) -> f64 {
    match degree {
        Degree::P1 => 3.7e3,
        Degree::P2 if epsilon > 0.0 => 28e3,
        Degree::P2 => 13e3,
    }
}

/// What the process holds besides the mesh: the binary, thread stacks, the allocator.
const BASE_BYTES: f64 = 30e6;

/// Checks the geometry against the mesh sizes (holes at least one mesh size from the outer
/// boundary) and estimates the run. The scenario must have passed [`Scenario::validate`].
pub fn estimate(s: &Scenario) -> Result<RunEstimate, ScenarioError> {
    let mesh = fem::preflight(&s.geometry, &s.mesh).map_err(ScenarioError::Geometry)?;
    let cells = mesh.cells;
    // A triangulation has about half as many vertices as cells and 1.5 edges per cell, so P1
    // has 0.5 nodes per cell and P2 (vertices and edge midpoints) 2. Two unknowns per node.
    let nodes_per_cell = match s.discretisation.degree {
        Degree::P1 => 0.5,
        Degree::P2 => 2.0,
    };
    Ok(RunEstimate {
        cells,
        unknowns: (2.0 * nodes_per_cell * cells as f64).round() as usize,
        memory_bytes: (BASE_BYTES
            + bytes_per_cell(s.discretisation.degree, s.epsilon) * cells as f64)
            as u64,
    })
}
