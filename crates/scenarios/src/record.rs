//! What a run produces, as plain data: the events a long run reports, the record of each load
//! step and of the energy history, the state kept after a step, and the measures of a state.
//! Every stage (the solve, the analysis, the ladders, adaptive refinement, the checkpoints) and
//! every writer depends on these types; this module depends on none of them.

use optim::{IterationState, Minimum, TerminationReason};
use serde::{Deserialize, Serialize};

use crate::measure::Measure;

/// What a long run reports while it works.
#[derive(Debug, Clone)]
pub enum Event {
    Meshed {
        cells: usize,
        vertices: usize,
        unknowns: usize,
        min_angle_deg: f64,
    },
    InitialGuess {
        iterations: usize,
        evaluations: usize,
    },
    StepStarted {
        step: usize,
        steps: usize,
        contraction_percent: f64,
    },
    Iteration {
        step: usize,
        state: IterationState,
    },
    StepFinished {
        step: usize,
        /// Boxed: a step's measures (every tether and band) would make every event as large.
        record: Box<StepRecord>,
    },
    /// Adaptive refinement (`discretisation.adaptive_cycles`): cycle `cycle` of `cycles` starts
    /// on a mesh of `cells` cells.
    Refined {
        cycle: usize,
        cycles: usize,
        cells: usize,
    },
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    pub step: usize,
    pub contraction_percent: f64,
    pub energy: f64,
    pub iterations: usize,
    pub evaluations: usize,
    /// Hessian–vector products of the step's minimisation (0 for the first-order methods;
    /// a resumed step counts those since its checkpoint).
    #[serde(default)]
    pub hessian_products: usize,
    pub grad_inf_norm: f64,
    /// Why the step's minimisation stopped (written by [`TerminationReason::name`]).
    #[serde(with = "termination_name")]
    pub termination: TerminationReason,
    pub converged: bool,
    pub wall_time_s: f64,
    /// The state at the end of the step, measured as [`crate::analyse`] measures the last
    /// (absent from checkpoints written before steps were measured).
    #[serde(default)]
    pub measures: StepMeasures,
}

/// One row of the energy/gradient history.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HistoryRow {
    pub step: usize,
    pub iteration: usize,
    pub evaluations: usize,
    pub energy: f64,
    pub grad_inf_norm: f64,
    /// The gradient in the preconditioner's dual norm (`optim::IterationState::grad_dual_norm`);
    /// absent for methods that do not apply it, and in checkpoints written before it existed.
    #[serde(default)]
    pub grad_dual_norm: Option<f64>,
}

impl HistoryRow {
    /// The row of a minimisation's end point, `iterations` and `evaluations` into step `step`.
    pub fn at_end(step: usize, iterations: usize, evaluations: usize, m: &Minimum) -> Self {
        Self {
            step,
            iteration: iterations,
            evaluations,
            energy: m.value,
            grad_inf_norm: m.grad_inf_norm,
            grad_dual_norm: m.grad_dual_norm,
        }
    }
}

/// The state at the end of one load step (`loading.save_steps`).
pub struct SavedStep {
    pub step: usize,
    /// Full displacement, two entries per node.
    pub u: Vec<f64>,
    /// Cell fields, phases against the material's wells.
    pub fields: fem::io::CellFields,
}

/// With `loading.save_steps` and adaptive cycles: the state a cycle reached, on its own mesh,
/// for each cycle but the last (whose state is the solution's own).
#[derive(Debug, Clone)]
pub struct SavedCycle {
    /// 1 for the first refinement.
    pub cycle: usize,
    pub mesh: fem::Mesh,
    pub space: fem::Space,
    /// Full displacement, two entries per node.
    pub u: Vec<f64>,
    pub fields: fem::io::CellFields,
}

/// The measures of one load step, kept for every step (a cycle's path, Fig. 5g): what
/// [`crate::Analysis`] says of the state at the end of the step.
#[derive(Debug, Clone, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct StepMeasures {
    /// Deformed centres z_i.
    pub centres: Vec<[f64; 2]>,
    pub min_j: f64,
    pub densified_area_fraction: f64,
    /// Whether particles 0 and 1 are joined by a tether.
    pub tether: bool,
    pub tether_width: Option<f64>,
    pub radial_bands: Vec<usize>,
    /// Each radial band followed ([`crate::Analysis::radial_band_table`]); empty in a
    /// checkpoint written before it was recorded.
    #[serde(default)]
    pub radial_band_table: Vec<crate::RadialBand>,
    pub ring_coverage: Vec<f64>,
    /// Every pair of particles' tether ([`crate::Analysis::tether_table`]); empty in a
    /// checkpoint written before it was recorded.
    #[serde(default)]
    pub tethers: Vec<crate::PairTether>,
}

/// The scalar quantities compared between levels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quantities {
    pub energy: f64,
    /// Area of the densified cells (reference configuration).
    pub densified_area: f64,
    /// Narrowest width of the tether between particles 0 and 1 (0 when there is none).
    pub tether_width: f64,
    /// |z₀ − Z₀|: how far particle 0's centre moved (0 with fixed centres).
    pub centre_displacement: f64,
    pub max_density_ratio: f64,
    /// Radial bands around particle 0 (a count: with ε = 0 it need not converge, Fig. 1f).
    pub radial_bands: f64,
}

/// How many quantities a level has.
pub const QUANTITIES: usize = 6;

impl Quantities {
    /// The measure of each field, in order, as the CSV writes them.
    pub const MEASURES: [Measure; QUANTITIES] = [
        Measure::Energy,
        Measure::DensifiedArea,
        Measure::TetherWidth,
        Measure::CentreDisplacement,
        Measure::MaxDensityRatio,
        Measure::RadialBands,
    ];

    pub fn values(&self) -> [f64; QUANTITIES] {
        [
            self.energy,
            self.densified_area,
            self.tether_width,
            self.centre_displacement,
            self.max_density_ratio,
            self.radial_bands,
        ]
    }
}

/// A [`TerminationReason`] in files by its name ([`TerminationReason::name`]), so a
/// checkpoint or a summary reads "gradient tolerance", and an unknown name is refused.
/// For `#[serde(with = "termination_name")]` fields here and in the writers.
pub mod termination_name {
    use optim::TerminationReason;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(t: &TerminationReason, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(t.name())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<TerminationReason, D::Error> {
        String::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}
