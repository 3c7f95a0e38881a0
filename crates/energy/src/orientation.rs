//! Fibre orientation after a homogeneous deformation (Supplement eq. S2).

/// Density g(φ) of deformed fibre directions for an initially uniform network, with φ the angle
/// from the direction of largest stretch in the deformed state (eigenvector of FFᵀ for λ2²),
/// λ2 ≥ λ1 > 0:
///
/// g(φ) = (1/2π) / ((λ1/λ2) cos²φ + (λ2/λ1) sin²φ),   ∫₀^{2π} g = 1, peak λ2/(2πλ1) at φ = 0.
///
/// The Supplement prints λ1/λ2 and λ2/λ1 the other way round; its own derivation
/// (tan φ = (λ2/λ1) tan θ) measures φ from the λ1 axis, and with φ from the λ2 axis, as its text
/// says, the expression is this one, which peaks along the largest stretch as the text states.
pub fn fibre_orientation_density(lambda1: f64, lambda2: f64, phi: f64) -> f64 {
    let r = lambda2 / lambda1;
    let (s, c) = phi.sin_cos();
    1.0 / (2.0 * std::f64::consts::PI * (c * c / r + r * s * s))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn orientation_density_is_normalised_and_peaks_along_largest_stretch() {
        for &(l1, l2) in &[(0.2, 1.06), (0.113, 1.5), (1.0, 1.0), (0.7, 0.9)] {
            let n = 20_000;
            let integral: f64 = (0..n)
                .map(|k| fibre_orientation_density(l1, l2, 2.0 * PI * k as f64 / n as f64))
                .sum::<f64>()
                * 2.0
                * PI
                / n as f64;
            assert!((integral - 1.0).abs() < 1e-10, "({l1}, {l2}): {integral}");
            let peak = fibre_orientation_density(l1, l2, 0.0);
            assert!((peak - l2 / (2.0 * PI * l1)).abs() < 1e-12);
            assert!(peak >= fibre_orientation_density(l1, l2, 0.3));
        }
    }

    /// Push a uniform sample of reference directions through diag(λ1, λ2) and histogram the
    /// deformed angles: the histogram must follow g.
    #[test]
    fn orientation_density_matches_deformed_directions() {
        let (l1, l2) = (0.2, 1.06);
        let bins = 36;
        let mut hist = vec![0.0; bins];
        let n = 360_000;
        for k in 0..n {
            let t = 2.0 * PI * (k as f64 + 0.5) / n as f64;
            // Angle from the λ2 (second) axis of the deformed direction.
            let phi = (l1 * t.cos()).atan2(l2 * t.sin()).rem_euclid(2.0 * PI);
            hist[((phi / (2.0 * PI)) * bins as f64) as usize % bins] += 1.0;
        }
        for (b, &count) in hist.iter().enumerate() {
            let (a, c) = (
                2.0 * PI * b as f64 / bins as f64,
                2.0 * PI * (b + 1) as f64 / bins as f64,
            );
            let m = 200;
            let expected: f64 = (0..m)
                .map(|i| {
                    fibre_orientation_density(l1, l2, a + (c - a) * (i as f64 + 0.5) / m as f64)
                })
                .sum::<f64>()
                * (c - a)
                / m as f64;
            assert!((count / n as f64 - expected).abs() < 2e-4, "bin {b}");
        }
    }
}
