/// Errors of the energy crate: a parameter outside the range where the model is defined, or a
/// state where the energy is not finite.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnergyError {
    #[error("{field} = {} is out of range: allowed {allowed}", number(*.value))]
    OutOfRange {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
    #[error("stretches ({}, {}): the energy is infinite there", number(*.l1), number(*.l2))]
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

/// A number as a message shows it: plain where that is short, in scientific notation where plain
/// would print hundreds of digits (1e300) or a run of zeros (1e-20). Every crate's errors use it.
pub fn number(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn numbers_in_messages_stay_short() {
        assert_eq!(number(2.5), "2.5");
        assert_eq!(number(-1.0), "-1");
        assert_eq!(number(2e9), "2000000000");
        assert_eq!(number(1e300), "1e300");
        assert_eq!(number(1e-20), "1e-20");
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(f64::INFINITY), "inf");
    }
}
