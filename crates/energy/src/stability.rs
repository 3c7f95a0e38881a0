//! The second variation of a density at a state F = diag(λ1, λ2) over every 2×2 perturbation
//! of F (shear and rotation included), for the stability of a phase at zero stress.
//!
//! For an isotropic density the tangent at diag(λ1, λ2) splits into the block of the
//! stretches, W_ij = ∂²W/∂λi∂λj, and the block of the off-diagonal entries (F12, F21),
//! [[α, β], [β, α]] with α + β = (W_1 − W_2)/(λ1 − λ2) and α − β = (W_1 + W_2)/(λ1 + λ2)
//! ([`crate::KnowlesSternberg`]). At a stress-free state (W_1 = W_2 = 0) with λ1 ≠ λ2 both
//! vanish: besides the rotation (frame indifference), the shear along the principal axes costs
//! nothing at second order, and Knowles–Sternberg's condition α > 0 holds only marginally.
//! Along that shear, U(t) = [[λ1, t], [t, λ2]], the stretches move apart by t²/(λ2 − λ1) each,
//! so W(U(t)) − W(U(0)) = c t⁴ + O(t⁶) with c = (W_11 + W_22 − 2 W_12) / (2 (λ2 − λ1)²):
//! positive exactly when W curves up along (−1, 1) in the stretches.

use nalgebra::{Matrix2, SymmetricEigen};
use serde::Serialize;

use crate::density::StrainEnergy;
use crate::ellipticity::knowles_sternberg_of;

/// The second variation of a density at F = diag(λ1, λ2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SecondVariation {
    pub l1: f64,
    pub l2: f64,
    /// |P| (Frobenius) at F: zero at a stress-free state.
    pub stress_norm: f64,
    /// The eigenvalues of ∂²W/∂F∂F over all four entries of F, ascending.
    pub hessian_eigenvalues: [f64; 4],
    /// The smallest eigenvalue of the 2×2 Hessian in the stretches, (W_ij): > 0 at a strict
    /// minimum over stretches.
    pub stretch_min_eigenvalue: f64,
    /// The principal-axis shear moduli A_1212 and A_1221.
    pub alpha: f64,
    pub beta: f64,
    /// Knowles–Sternberg's smallest margin (condition 3 is α > 0).
    pub ellipticity_margin: f64,
    /// (W(U(t)) − W(U(0))) / t⁴ as t → 0, U(t) = [[λ1, t], [t, λ2]] (Richardson of
    /// t = 0.02 and 0.01): the quartic coefficient of the energy along the principal shear.
    pub shear_quartic: f64,
    /// The same from the stretches, (W_11 + W_22 − 2 W_12) / (2 (λ2 − λ1)²), which holds at a
    /// stress-free state with λ1 ≠ λ2 (NaN at λ1 = λ2).
    pub shear_quartic_predicted: f64,
}

/// The second variation of `s` at diag(`l1`, `l2`); `None` where the energy is +∞.
pub fn second_variation<S: StrainEnergy + ?Sized>(
    s: &S,
    l1: f64,
    l2: f64,
) -> Option<SecondVariation> {
    let f0 = Matrix2::new(l1, 0.0, 0.0, l2);
    let (w0, p, t) = s.energy_stress_tangent(&f0);
    if !w0.is_finite() {
        return None;
    }
    let ks = knowles_sternberg_of(&t);
    let symmetric = 0.5 * (t + t.transpose());
    let mut eig: Vec<f64> = SymmetricEigen::new(symmetric)
        .eigenvalues
        .iter()
        .copied()
        .collect();
    eig.sort_by(f64::total_cmp);
    let (w11, w22, w12) = (ks.w11, ks.w22, ks.w12);
    let stretch = Matrix2::new(w11, w12, w12, w22);
    let stretch_min = SymmetricEigen::new(stretch)
        .eigenvalues
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let along = |h: f64| (s.energy(&Matrix2::new(l1, h, h, l2)) - w0) / h.powi(4);
    let (coarse, fine) = (along(0.02), along(0.01));
    // g(h) = c + c6 h² + …: one Richardson step removes the h² term.
    let shear_quartic = (4.0 * fine - coarse) / 3.0;
    Some(SecondVariation {
        l1,
        l2,
        stress_norm: p.norm(),
        hessian_eigenvalues: [eig[0], eig[1], eig[2], eig[3]],
        stretch_min_eigenvalue: stretch_min,
        alpha: ks.alpha,
        beta: ks.beta,
        ellipticity_margin: ks.min_margin(),
        shear_quartic,
        shear_quartic_predicted: (w11 + w22 - 2.0 * w12) / (2.0 * (l2 - l1).powi(2)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wells::{WellSearch, find_wells};
    use crate::{Preset, StrainEnergy};

    fn bistable() -> Box<dyn StrainEnergy> {
        Box::new(Preset::Bistable.density())
    }

    #[test]
    fn the_densified_well_is_flat_in_shear_at_second_order_and_rises_as_t_to_the_fourth() {
        let s = bistable();
        let wells = find_wells(s.as_ref(), &WellSearch::default());
        let dense = wells
            .iter()
            .find(|w| w.compatible && w.lambda1 < 0.5)
            .expect("the bistable density has a compatible densified well");
        let v = second_variation(s.as_ref(), dense.lambda1, dense.lambda2).unwrap();
        let scale = v.hessian_eigenvalues[3];
        assert!(v.stress_norm < 1e-9 * scale, "{v:?}");
        // Two modes vanish: the rotation and the principal shear.
        assert!(v.hessian_eigenvalues[0].abs() < 1e-8 * scale, "{v:?}");
        assert!(v.hessian_eigenvalues[1].abs() < 1e-8 * scale, "{v:?}");
        assert!(v.hessian_eigenvalues[2] > 1e-3 * scale, "{v:?}");
        assert!(
            v.alpha.abs() < 1e-8 * scale && v.stretch_min_eigenvalue > 0.0,
            "{v:?}"
        );
        // The energy along the shear: quartic, positive, as the stretches predict.
        assert!(v.shear_quartic > 0.0, "{v:?}");
        let rel = (v.shear_quartic - v.shear_quartic_predicted).abs() / v.shear_quartic_predicted;
        assert!(rel < 1e-3, "{v:?}");
    }

    #[test]
    fn the_undeformed_well_resists_shear_at_second_order() {
        let s = bistable();
        let v = second_variation(s.as_ref(), 1.0, 1.0).unwrap();
        let scale = v.hessian_eigenvalues[3];
        // Only the rotation vanishes; the shear modulus is α = μ > 0.
        assert!(v.hessian_eigenvalues[0].abs() < 1e-10 * scale, "{v:?}");
        assert!(v.hessian_eigenvalues[1] > 1e-3 * scale, "{v:?}");
        assert!(v.alpha > 0.05 && v.ellipticity_margin > 0.0, "{v:?}");
    }
}
