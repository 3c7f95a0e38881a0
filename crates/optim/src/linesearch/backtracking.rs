//! Armijo backtracking with quadratic-interpolation shrinking.

use super::{Counted, LinePoint};

/// Backtracking to the Armijo condition φ(α) ≤ φ(0) + c1 α φ'(0), each step shrunk by the
/// minimiser of the quadratic through φ(0), φ'(0), φ(α), kept within [0.1, 0.5] of the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Backtracking {
    pub c1: f64,
    pub max_evaluations: usize,
}

impl Default for Backtracking {
    fn default() -> Self {
        Self {
            c1: 1e-4,
            max_evaluations: 50,
        }
    }
}

pub(super) fn backtracking(
    b: &Backtracking,
    phi: &mut Counted,
    p0: LinePoint,
    alpha0: f64,
) -> (LinePoint, bool) {
    let mut alpha = alpha0;
    for _ in 0..b.max_evaluations {
        let p = phi.eval(alpha);
        if p.value <= p0.value + b.c1 * alpha * p0.slope {
            return (p, true);
        }
        let shrink = if p.value.is_finite() {
            // Minimiser of q(t) = φ0 + φ0' t + (φ(α) − φ0 − φ0' α) t²/α².
            let curvature = p.value - p0.value - p0.slope * alpha;
            (-p0.slope * alpha / (2.0 * curvature)).clamp(0.1, 0.5)
        } else {
            0.1
        };
        alpha *= shrink;
    }
    (phi.best, false)
}
