/// Errors of the fem crate, with the context needed to act on them.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FemError {
    #[error("geometry: {0}")]
    Geometry(String),
    #[error("{field} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        field: String,
        value: f64,
        allowed: &'static str,
    },
    #[error("meshing failed: {0}")]
    Meshing(String),
    #[error("gmsh file, line {line}: {message}")]
    Gmsh { line: usize, message: String },
    #[error("{0}")]
    Space(String),
    #[error("I/O: {0}")]
    Io(String),
}

pub(crate) fn positive(field: &str, value: f64) -> Result<f64, FemError> {
    if value > 0.0 && value.is_finite() {
        Ok(value)
    } else {
        Err(FemError::OutOfRange {
            field: field.to_string(),
            value,
            allowed: "finite and > 0",
        })
    }
}
