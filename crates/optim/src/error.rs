/// Errors that stop a minimisation before it starts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptimError {
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        allowed: &'static str,
    },
    #[error("starting point has dimension {got}, the objective {expected}")]
    DimensionMismatch { expected: usize, got: usize },
    #[error("the objective is not finite at the starting point (f = {value})")]
    NonFiniteStart { value: f64 },
    #[error("this method needs Hessian products and the objective provides none")]
    HessianUnavailable,
    #[error("preconditioner factorisation failed: {0}")]
    Factorisation(String),
}

pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), OptimError> {
    if ok && !value.is_nan() {
        Ok(())
    } else {
        Err(OptimError::InvalidParameter {
            name,
            value,
            allowed,
        })
    }
}
