use std::path::PathBuf;

/// Errors of the fem crate, with the context needed to act on them; a failed read or write
/// keeps the error that failed it as its source.
#[derive(Debug, thiserror::Error)]
pub enum FemError {
    #[error("geometry: {0}")]
    Geometry(String),
    #[error("{field} = {} is out of range: allowed {allowed}", energy::number(*.value))]
    OutOfRange {
        field: String,
        value: f64,
        allowed: &'static str,
    },
    #[error("meshing failed: {0}")]
    Meshing(String),
    #[error("gmsh file, line {line}: {message}")]
    Gmsh { line: usize, message: String },
    #[error("cell {cell} is degenerate or clockwise (det J = {})", energy::number(*.det))]
    InvertedCell { cell: usize, det: f64 },
    #[error("dof map has {dof_map} dofs, the space {space}")]
    DofCount { dof_map: usize, space: usize },
    #[error("particle {particle}: no boundary edge is tagged hole {hole}")]
    NoParticleEdges { particle: usize, hole: usize },
    #[error(
        "epsilon > 0 needs P2: the element Hessians of P1 vanish, so P1 cannot carry the higher-gradient term"
    )]
    HigherGradientNeedsP2,
    #[error("prescribed particles follow the load: their centres cannot be unknowns")]
    PrescribedCentresFree,
    #[error("the load holds centres that are unknowns: give centres only when they are not free")]
    HeldCentresButFree,
    #[error(
        "the functional has no particles: a load of {contractions} contractions has nothing to act on"
    )]
    NoParticles { contractions: usize },
    #[error("the load has {got} {what} for {particles} particles: give one per particle")]
    LoadLength {
        what: &'static str,
        got: usize,
        particles: usize,
    },
    #[error("sparse Hessian: {0}")]
    SparseMatrix(String),
    /// A file that could not be read, written or renamed.
    #[error("I/O: {}", .path.display())]
    File {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// HDF5 failed on a file or dataset (`what`).
    #[error("HDF5: {what}")]
    Hdf5 {
        what: String,
        #[source]
        source: hdf5::Error,
    },
    /// A results file that reads but does not hold what this version writes.
    #[error("results file: {0}")]
    Fields(String),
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
