//! Errors of a scenario: bad input (parse, validation, a geometry that cannot be meshed) or a
//! failed run, each with the error that caused it as its source.

use energy::EnergyError;
use fem::FemError;
use optim::OptimError;

/// Why a checkpoint could not be written, with its sources (from the caller's `save`).
pub type SaveError = Box<dyn std::error::Error + Send + Sync>;

#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("scenario file")]
    Parse(#[source] toml::de::Error),
    #[error("{0}")]
    Invalid(String),
    #[error("{field} = {} is out of range: allowed {allowed}", energy::number(*.value))]
    OutOfRange {
        field: String,
        value: f64,
        allowed: &'static str,
    },
    #[error(
        "unknown scenario '{name}'{}: `ecm-remodel scenarios` lists the presets",
        match suggestion { Some(s) => format!(" (did you mean '{s}'?)"), None => String::new() }
    )]
    UnknownPreset {
        name: String,
        /// The preset whose name is nearest, where one is near.
        suggestion: Option<&'static str>,
    },
    /// `[geometry]` fails validation.
    #[error(transparent)]
    Geometry(FemError),
    /// `[material]` gives no valid density.
    #[error("material")]
    Material(#[source] EnergyError),
    /// The geometry is valid but cannot be meshed at the sizes asked.
    #[error("mesh")]
    Mesh(#[source] FemError),
    /// The mesh is not one the energy can be built on (an inverted cell, a particle without
    /// boundary edges).
    #[error("building the energy functional")]
    Discretisation(#[source] FemError),
    #[error("reference-stiffness preconditioner")]
    Preconditioner(#[source] OptimError),
    #[error("polyconvex initial guess")]
    InitialGuess(#[source] OptimError),
    #[error("load step {step}")]
    Solve {
        step: usize,
        #[source]
        source: OptimError,
    },
    #[error("load step {step}: the energy is not finite")]
    NotFinite { step: usize },
    /// A checkpoint could not be written.
    #[error("checkpoint")]
    Checkpoint {
        #[source]
        source: SaveError,
    },
    /// A checkpoint to resume from does not fit the scenario or holds values no run writes.
    #[error("the checkpoint does not fit: {0}")]
    CheckpointMismatch(String),
    /// The caller's stop flag was raised; the checkpoint was saved unless an error is given.
    #[error("interrupted in load step {step}{}", match checkpoint_error { Some(e) => format!(" ({e})"), None => String::new() })]
    Interrupted {
        step: usize,
        checkpoint_error: Option<String>,
    },
    /// The stop flag was raised between adaptive cycles (`discretisation.adaptive_cycles`):
    /// the checkpoint is the load steps' last, and a resume repeats the cycles.
    #[error(
        "interrupted before adaptive cycle {cycle}, after load step {step}; a resume starts from the load steps' last checkpoint, where one was saved, and runs the cycles again"
    )]
    InterruptedInCycle { cycle: usize, step: usize },
    /// The final state has an inverted cell or a non-finite energy (a bug to report: the line
    /// searches reject +∞); no output is written from it.
    #[error(
        "the final state is not admissible (min det F = {}, energy {}): nothing written",
        energy::number(*.min_j),
        energy::number(*.energy)
    )]
    Inadmissible { min_j: f64, energy: f64 },
}

impl ScenarioError {
    /// Whether the error is the user's input (exit code 2) rather than a failed run (1).
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            ScenarioError::Parse(_)
                | ScenarioError::Invalid(_)
                | ScenarioError::OutOfRange { .. }
                | ScenarioError::UnknownPreset { .. }
                | ScenarioError::Geometry(_)
                | ScenarioError::Material(_)
                | ScenarioError::Mesh(_)
                | ScenarioError::CheckpointMismatch(_)
        )
    }

    /// The message with every source, joined by ": " (what `{:#}` prints through anyhow).
    pub fn chain(&self) -> String {
        chain(self)
    }
}

/// An error's message with every source, joined by ": ".
pub(crate) fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}
