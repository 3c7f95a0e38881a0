//! What a minimiser sees of a problem: fused value and gradient, optional Hessian, optional
//! preconditioner.

/// A smooth objective f: Rⁿ → R ∪ {+∞}.
///
/// `value_and_gradient` computes both in one pass because finite-element assembly does. A value
/// of +∞ (or NaN) is a legal answer, for example an inverted element behind a barrier: line
/// searches and trust regions then shorten the step; the gradient is not read.
pub trait Objective: Sync {
    fn dim(&self) -> usize;
    /// Returns f(x) and writes ∇f(x) into `gradient`.
    fn value_and_gradient(&self, x: &[f64], gradient: &mut [f64]) -> f64;
    /// The Hessian at x as an operator, for methods that use it. The operator may cache
    /// whatever it needs at x (tangents, an assembled matrix) for many products.
    fn hessian(&self, _x: &[f64]) -> Option<Box<dyn LinearOperator + '_>> {
        None
    }
}

/// A linear map v ↦ A v on Rⁿ.
pub trait LinearOperator {
    fn apply(&self, v: &[f64], out: &mut [f64]);
}

/// An approximation M ≈ ∇²f, applied as z = M⁻¹ r. Must be symmetric positive definite.
pub trait Preconditioner: Sync {
    fn apply(&self, r: &[f64], z: &mut [f64]);
    /// Whether `apply` is exactly the copy z = r, so that a method may skip the vectors it
    /// would keep for M⁻¹ (L-BFGS's M⁻¹y) and use r in place of z. True for anything else
    /// gives wrong directions.
    fn is_identity(&self) -> bool {
        false
    }
}

/// M = I.
#[derive(Debug, Clone, Copy, Default)]
pub struct IdentityPreconditioner;

impl Preconditioner for IdentityPreconditioner {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        z.copy_from_slice(r);
    }
    fn is_identity(&self) -> bool {
        true
    }
}
