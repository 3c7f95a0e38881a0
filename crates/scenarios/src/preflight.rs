//! What a run will cost, known before meshing: cells, unknowns and peak memory, so that a
//! caller can refuse a run the machine cannot hold instead of finding out an hour in.

use fem::Degree;

use crate::error::ScenarioError;
use crate::scenario::{FactorPrecisionName, PreconditionerName, Scenario};

/// The estimated size of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunEstimate {
    pub cells: usize,
    pub unknowns: usize,
    /// Peak resident memory of the whole run, bytes.
    pub memory_bytes: u64,
}

/// Peak resident memory of a run of `cells` cells besides [`BASE_BYTES`]: P2 as
/// c · n · (ln n + d), the fill of a nested-dissection factor of a 2-D mesh, which is most of
/// the peak (c = 1 027 bytes with the G_ε term, 449 without, d = 3.71), and P1 linear (1.7 kB
/// a cell), fitted through runs measured with GNU time (docs/perf/from-source.md); the test
/// below checks the fit against two of them.
fn run_bytes(degree: Degree, epsilon: f64, cells: f64) -> f64 {
    const D: f64 = 3.71;
    let n_log_n = cells * (cells.max(1.0).ln() + D);
    match degree {
        Degree::P1 => 1.7e3 * cells,
        Degree::P2 if epsilon > 0.0 => 1027.0 * n_log_n,
        Degree::P2 => 449.0 * n_log_n,
    }
}

/// The peak with `factor_precision = "single-throughout"` against the f64 factorisation's
/// (which `single` and `double` share: `single` rounds the factor after it is made), as
/// measured on the P2 tether pair (docs/perf/from-source.md).
const SINGLE_THROUGHOUT_PEAK: f64 = 0.64;

/// The peak with a scalar preconditioner (`scalar-reference-stiffness`, `scalar-multigrid`)
/// against the full factor's, besides [`BASE_BYTES`]: measured 0.48 at 21 757 cells and 0.43
/// at 172 337 with the scalar factor on the P2 tether pair (docs/solver). Multigrid's is
/// lower still at large sizes (its memory is linear); the factor's ratio bounds it.
const SCALAR_PEAK: f64 = 0.5;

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
    let preconditioner = match s.solver.preconditioner {
        PreconditionerName::ScalarReferenceStiffness | PreconditionerName::ScalarMultigrid => {
            SCALAR_PEAK
        }
        PreconditionerName::ReferenceStiffness | PreconditionerName::None => 1.0,
    };
    Ok(RunEstimate {
        cells,
        unknowns: (2.0 * nodes_per_cell * cells as f64).round() as usize,
        memory_bytes: (BASE_BYTES
            + preconditioner
                * precision
                * run_bytes(s.discretisation.degree, s.epsilon, cells as f64))
            as u64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The P2 factor's fill grows faster than the cells, so the memory per cell does too; P1's
    /// does not.
    #[test]
    fn memory_per_cell_grows_with_the_mesh_for_p2_only() {
        let per_cell = |degree, epsilon, n: f64| run_bytes(degree, epsilon, n) / n;
        for epsilon in [0.0, 0.02] {
            assert!(per_cell(Degree::P2, epsilon, 1e6) > 1.2 * per_cell(Degree::P2, epsilon, 2e4));
        }
        assert_eq!(
            per_cell(Degree::P1, 0.0, 1e6),
            per_cell(Degree::P1, 0.0, 2e4)
        );
        // The fit reproduces the two runs it was made from, within 1 %.
        for (cells, peak) in [(21_757.0, 336e6), (172_337.0, 2.82e9)] {
            let estimate = BASE_BYTES + run_bytes(Degree::P2, 0.02, cells);
            assert!(
                (estimate / peak - 1.0).abs() < 0.01,
                "{cells}: {estimate:.3e}"
            );
        }
    }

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
        s.solver.preconditioner = PreconditionerName::ScalarReferenceStiffness;
        let scalar = by(&s);
        let ratio =
            (scalar.memory_bytes as f64 - BASE_BYTES) / (single.memory_bytes as f64 - BASE_BYTES);
        assert!((ratio - SCALAR_PEAK).abs() < 1e-6, "{ratio}");
    }
}
