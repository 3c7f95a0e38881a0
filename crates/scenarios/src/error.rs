/// Errors of a scenario: bad input (parse, validation) or a failed run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    #[error("scenario file: {0}")]
    Parse(String),
    #[error("{0}")]
    Invalid(String),
    #[error("{field} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        field: String,
        value: f64,
        allowed: &'static str,
    },
    #[error("unknown scenario '{0}': see `cli scenarios` for the list")]
    UnknownPreset(String),
    #[error("run failed: {0}")]
    Failed(String),
}

impl ScenarioError {
    /// Whether the error is the user's input (exit code 2) rather than a failed run (1).
    pub fn is_input(&self) -> bool {
        !matches!(self, ScenarioError::Failed(_))
    }
}
