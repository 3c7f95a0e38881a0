//! The paper's cases as data (tether pair, reference pair, ...), the quasi-static solve of a
//! scenario, and the analysis of its solution (MODEL.md §6–7).
//!
//! A [`Scenario`] is plain data read from TOML and validated field by field; [`solve`] meshes
//! it, builds only the energy terms it needs (no centre unknowns when centres are fixed, no
//! Hessian for a gradient-only method), steps the contraction quasi-statically and returns a
//! [`Solution`]; [`analyse`] turns that into the numbers of MODEL.md §7.

mod analysis;
mod error;
mod presets;
mod scenario;
mod solve;

pub use analysis::{Analysis, analyse, analyse_fields, cell_fields, densified_threshold};
pub use error::ScenarioError;
pub use presets::{PRESETS, preset, reference_pair, tether_pair};
pub use scenario::{
    Discretisation, Loading, Material, MethodName, OuterBoundary, ParticleModel, Particles,
    PreconditionerName, Scenario, Solver,
};
pub use solve::{Event, HistoryRow, Solution, StepRecord, solve};
