//! Principal stretches and directions of a 2×2 deformation gradient.

use nalgebra::{Matrix2, Vector2};

/// F = λ1 u1⊗v1 + λ2 u2⊗v2 with 0 ≤ λ1 ≤ λ2 (λ1 carries the sign of det F when F is inverted;
/// `det_sign` records it). v are reference (right) and u spatial (left) principal directions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrincipalStretches {
    /// Smallest stretch λ1 ≥ 0.
    pub lambda1: f64,
    /// Largest stretch λ2 ≥ λ1.
    pub lambda2: f64,
    /// Sign of det F (−1 for an inverted F, in which case F = −λ1 u1⊗v1 + λ2 u2⊗v2).
    pub det_sign: f64,
    /// Reference direction of λ1 (eigenvector of FᵀF).
    pub reference_dir1: Vector2<f64>,
    /// Reference direction of λ2.
    pub reference_dir2: Vector2<f64>,
    /// Spatial direction of λ1 (eigenvector of FFᵀ).
    pub spatial_dir1: Vector2<f64>,
    /// Spatial direction of λ2, the direction of largest stretch in the deformed state.
    pub spatial_dir2: Vector2<f64>,
}

/// Closed-form 2×2 singular value decomposition F = R(φ) diag(σ1, σ2) R(θ), with
/// σ1 = q + r ≥ |σ2|, σ2 = q − r, q = |(E, H)|, r = |(G, K)| from the conformal and anti-conformal
/// parts E = (F11+F22)/2, H = (F21−F12)/2, G = (F11−F22)/2, K = (F21+F12)/2.
///
/// No eigenvalue quotient appears, so it stays accurate as λ1 → λ2 (where the directions are
/// arbitrary and a valid orthonormal pair is returned).
pub fn principal_stretches(f: &Matrix2<f64>) -> PrincipalStretches {
    let e = 0.5 * (f[(0, 0)] + f[(1, 1)]);
    let g = 0.5 * (f[(0, 0)] - f[(1, 1)]);
    let k = 0.5 * (f[(1, 0)] + f[(0, 1)]);
    let h = 0.5 * (f[(1, 0)] - f[(0, 1)]);
    let q = e.hypot(h);
    let r = g.hypot(k);
    let a1 = k.atan2(g);
    let a2 = h.atan2(e);
    let theta = 0.5 * (a2 - a1);
    let phi = 0.5 * (a2 + a1);
    let (sigma1, sigma2) = (q + r, q - r);
    // F = R(φ) diag(σ1, σ2) R(θ): reference directions are the columns of R(θ)ᵀ,
    // spatial ones those of R(φ).
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    let v_big = Vector2::new(ct, -st);
    let v_small = Vector2::new(st, ct);
    let u_big = Vector2::new(cp, sp);
    let u_small = Vector2::new(-sp, cp);
    PrincipalStretches {
        lambda1: sigma2.abs(),
        lambda2: sigma1,
        det_sign: if sigma2 < 0.0 { -1.0 } else { 1.0 },
        reference_dir1: v_small,
        reference_dir2: v_big,
        spatial_dir1: u_small,
        spatial_dir2: u_big,
    }
}

/// The rotation by angle t.
pub fn rotation(t: f64) -> Matrix2<f64> {
    let (s, c) = t.sin_cos();
    Matrix2::new(c, -s, s, c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn reconstruct(p: &PrincipalStretches) -> Matrix2<f64> {
        p.spatial_dir1 * p.reference_dir1.transpose() * (p.det_sign * p.lambda1)
            + p.spatial_dir2 * p.reference_dir2.transpose() * p.lambda2
    }

    proptest! {
        #[test]
        fn decomposition_reconstructs_f(
            f11 in -3.0..3.0f64, f12 in -3.0..3.0f64, f21 in -3.0..3.0f64, f22 in -3.0..3.0f64,
        ) {
            let f = Matrix2::new(f11, f12, f21, f22);
            let p = principal_stretches(&f);
            prop_assert!(p.lambda1 <= p.lambda2 + 1e-15);
            prop_assert!((reconstruct(&p) - f).norm() < 1e-12 * (1.0 + f.norm()));
            prop_assert!((p.lambda1 * p.lambda2 * p.det_sign - f.determinant()).abs() < 1e-11 * (1.0 + f.norm_squared()));
            prop_assert!(p.reference_dir1.dot(&p.reference_dir2).abs() < 1e-14);
            prop_assert!(p.spatial_dir1.dot(&p.spatial_dir2).abs() < 1e-14);
        }

        #[test]
        fn nearly_equal_stretches_stay_accurate(
            l in 0.1..2.0f64, eps_exp in -14.0..-4.0f64, a in 0.0..6.3f64, b in 0.0..6.3f64,
        ) {
            let eps = 10f64.powf(eps_exp);
            let f = rotation(a) * Matrix2::new(l, 0.0, 0.0, l + eps) * rotation(b);
            let p = principal_stretches(&f);
            prop_assert!((p.lambda1 - l).abs() < 1e-13 * l.max(1.0));
            prop_assert!((p.lambda2 - l - eps).abs() < 1e-13 * l.max(1.0));
        }
    }

    #[test]
    fn directions_of_a_stretch_along_a_rotated_axis() {
        // Stretch by 2 along e(30°), then rotate by 50°.
        let t = 30f64.to_radians();
        let n = Vector2::new(t.cos(), t.sin());
        let u = Matrix2::identity() + n * n.transpose();
        let r = rotation(50f64.to_radians());
        let p = principal_stretches(&(r * u));
        assert!((p.lambda2 - 2.0).abs() < 1e-14 && (p.lambda1 - 1.0).abs() < 1e-14);
        assert!(p.reference_dir2.dot(&n).abs() > 1.0 - 1e-14);
        assert!(p.spatial_dir2.dot(&(r * n)).abs() > 1.0 - 1e-14);
    }
}
