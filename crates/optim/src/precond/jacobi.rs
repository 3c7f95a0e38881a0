//! Jacobi: M = diag(m_i).

use crate::error::{OptimError, check};
use crate::objective::Preconditioner;

/// M = diag(m_i), m_i > 0.
#[derive(Debug, Clone, PartialEq)]
pub struct DiagonalPreconditioner {
    inverse: Vec<f64>,
}

impl DiagonalPreconditioner {
    pub fn new(diagonal: &[f64]) -> Result<Self, OptimError> {
        if let Some(&bad) = diagonal.iter().find(|&&v| !(v > 0.0 && v.is_finite())) {
            check("diagonal[i]", bad, false, "finite and > 0")?;
        }
        Ok(Self {
            inverse: diagonal.iter().map(|v| 1.0 / v).collect(),
        })
    }
}

impl Preconditioner for DiagonalPreconditioner {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        for ((zi, ri), mi) in z.iter_mut().zip(r).zip(&self.inverse) {
            *zi = ri * mi;
        }
    }
}
