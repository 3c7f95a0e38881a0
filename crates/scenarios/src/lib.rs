//! The paper's cases as data (tether pair, reference pair, ...), the quasi-static solve of a
//! scenario, and the analysis of its solution (MODEL.md §6–7).
//!
//! A [`Scenario`] is plain data read from TOML and validated field by field. [`run`] is a
//! whole run: [`solve_with`] (the named stages of `solve`: [`mesh`], [`space`] (P2 curved along
//! circles), [`functional`] (only the energy terms the scene needs: no centre unknowns when
//! centres are fixed, no G_ε when ε = 0), [`initial_guess`], [`preconditioner`], [`load_steps`]
//! (the load changed in place between steps), saving [`Checkpoint`]s and continuing from one),
//! then the adaptive cycles the scenario asks for ([`adaptive`]), then the analysis of the
//! final state (the numbers of MODEL.md §7), as a [`Run`]. What a run records is in `record`
//! ([`StepRecord`], [`Event`], ...), which depends on no stage. [`probe`] samples a solution
//! at points; [`convergence`] runs a scenario on a ladder of nested refinements and measures
//! its discretisation error; [`error_estimate`] gives what such a ladder measured for a preset
//! as it is; [`sweep`] turns a base scenario and axes over its fields into the points of a
//! parameter study (Fig. 3g).

pub mod adaptive;
mod analysis;
mod checkpoint;
pub mod convergence;
pub mod cycle_estimate;
mod error;
mod measure;
mod measured_errors;
mod objective;
mod preflight;
mod preset_names;
mod presets;
mod probe;
mod record;
mod run;
mod scenario;
mod solve;
mod suggest;
pub mod sweep;

pub use analysis::{
    Analysis, BACKGROUND_QUANTILE, BAND_CIRCLE, BAND_HYSTERESIS, BAND_MIN_DEPTH,
    BAND_STEP_FRACTION, CONTACT_HALF_ANGLE_DEG, Contact, PROFILE_SAMPLES, PROFILE_WINDOW_DEG,
    PairTether, ParticleShape, RING_CIRCLE, RadialBand, SHORT_BAND_CIRCLE,
    TETHER_MIN_WIDTH_FRACTION, TETHER_REACH_FRACTION, analyse_state, densified_threshold,
    present_pairs, radial_band_table, radial_bands, state_fields, tether_table, tether_width,
    tethers, wells_of,
};
pub use checkpoint::{CHECKPOINT_FORMAT, Checkpoint, Checkpointing};
pub use error::{SaveError, ScenarioError};
/// The particle model of a scenario is the one of `fem` (one home for particles); how element
/// loops run is `fem`'s too.
pub use fem::{Parallelism, ParticleModel};
pub use measure::Measure;
pub use measured_errors::{ErrorEstimate, error_estimate};
pub use objective::FeObjective;
/// Why a minimisation stopped: the enum of `optim`, kept as it is in every record.
pub use optim::TerminationReason;
pub use preflight::{RunEstimate, estimate};
pub use presets::{
    PRESETS, preset, reference_pair, tether_pair, tether_pair_fixed, tether_pair_p1,
};
pub use probe::{PointState, line_points, probe, probe_with};
pub use record::{
    Event, HistoryRow, QUANTITIES, Quantities, SavedCycle, SavedStep, StepMeasures, StepRecord,
    termination_name,
};
pub use run::{Run, admissible_analysis, run};
pub use scenario::{
    Discretisation, FactorPrecisionName, Loading, MAX_LINE_SAMPLES, Material, MethodName,
    OuterBoundary, Particles, PreconditionerName, ProbeLine, Probes, RectangleSides, Scenario,
    SideCondition, Solver,
};
pub use solve::{
    InitialGuess, Leg, LoadPoint, LoadSteps, Phases, ScenePreconditioner, Solution, StartState,
    analyse, analyse_fields, cell_fields, first_step, functional, functional_with_dofs,
    initial_guess, load_at, load_path, load_steps, load_steps_from, loading_path, mesh, outer_dofs,
    particle_set, preconditioner, solve, solve_on_mesh, solve_with, space,
};
