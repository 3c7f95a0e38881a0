//! What a run will cost, known before meshing: cells, unknowns and peak memory, so that a
//! caller can refuse a run the machine cannot hold instead of finding out an hour in.

use fem::Degree;

use crate::error::ScenarioError;
use crate::scenario::{FactorPrecisionName, Scenario};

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

/// The peak with `factor_precision = "single-throughout"` against the f64 factorisation's
/// (which `single` and `double` share: `single` rounds the factor after it is made):
/// measured on the P2 tether pair with ε = 0.01 R, 509 MB against 798 MB at 43 748 cells.
/// At 990 000 cells the run peaked at 16.5 GB, where 28 kB per cell predicted 27.7 GB
/// (25.8 GiB; 0.60 of it was used); with this ratio the estimate is 17.8 GB.
const SINGLE_THROUGHOUT_PEAK: f64 = 0.64;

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
    let precision = match s.solver.factor_precision {
        FactorPrecisionName::SingleThroughout => SINGLE_THROUGHOUT_PEAK,
        FactorPrecisionName::Single | FactorPrecisionName::Double => 1.0,
    };
    Ok(RunEstimate {
        cells,
        unknowns: (2.0 * nodes_per_cell * cells as f64).round() as usize,
        memory_bytes: (BASE_BYTES
            + precision * bytes_per_cell(s.discretisation.degree, s.epsilon) * cells as f64)
            as u64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The f32 factorisation's smaller peak reaches the estimate, and nothing else moves it.
    #[test]
    fn single_throughout_lowers_the_memory_estimate_by_its_measured_ratio() {
        let mut s = crate::presets::preset("tether-pair").unwrap();
        let by = |s: &Scenario| estimate(s).unwrap();
        s.solver.factor_precision = FactorPrecisionName::Double;
        let double = by(&s);
        s.solver.factor_precision = FactorPrecisionName::Single;
        assert_eq!(by(&s), double);
        s.solver.factor_precision = FactorPrecisionName::SingleThroughout;
        let single = by(&s);
        assert_eq!(
            (single.cells, single.unknowns),
            (double.cells, double.unknowns)
        );
        let ratio =
            (single.memory_bytes as f64 - BASE_BYTES) / (double.memory_bytes as f64 - BASE_BYTES);
        assert!((ratio - SINGLE_THROUGHOUT_PEAK).abs() < 1e-6, "{ratio}");
    }
}
