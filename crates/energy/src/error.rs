/// Errors of the energy crate: a parameter outside the range where the model is defined, or a
/// state where the energy is not finite.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnergyError {
    #[error("{field} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
    #[error("stretches ({l1}, {l2}): the energy is infinite there")]
    InfiniteAt { l1: f64, l2: f64 },
}

/// Returns `Ok(value)` when `ok` holds, otherwise an [`EnergyError::OutOfRange`] naming `field`.
pub(crate) fn require(
    field: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<f64, EnergyError> {
    if ok && value.is_finite() {
        Ok(value)
    } else {
        Err(EnergyError::OutOfRange {
            field,
            value,
            allowed,
        })
    }
}
