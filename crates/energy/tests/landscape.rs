//! The energy-landscape statements of the paper (MODEL.md §2, Fig. 2, Supplementary Figs S2, S3).

use energy::{
    CubicLaw, NumericalAverage, Preset, StrainEnergy, WellSearch, find_wells, knowles_sternberg,
    min_acoustic_eigenvalue, presets, rotation, standard_uniaxial_analysis, uniaxial_point,
};
use nalgebra::Matrix2;

fn cubic_without_penalty() -> NumericalAverage<CubicLaw> {
    NumericalAverage::new(CubicLaw::new(1.0).unwrap(), 256, None).unwrap()
}

#[test]
fn bistable_density_has_a_compatible_densified_well() {
    let wells = find_wells(&presets::bistable(), &WellSearch::default());
    let densified = wells
        .iter()
        .find(|w| w.lambda1 < 0.3)
        .expect("a densified well");
    // Paper: (0.2, 1.06), density ratio about 4.7.
    assert!((densified.lambda1 - 0.2).abs() < 0.01, "{densified:?}");
    assert!((densified.lambda2 - 1.06).abs() < 0.02, "{densified:?}");
    assert!((densified.density_ratio - 4.7).abs() < 0.1, "{densified:?}");
    assert!(densified.compatible);
    // a_m was chosen for wells of equal height.
    let undeformed = wells
        .iter()
        .find(|w| (w.lambda1 - 1.0).abs() < 1e-6 && (w.lambda2 - 1.0).abs() < 1e-6)
        .expect("the undeformed well");
    assert!((densified.energy - undeformed.energy).abs() < 1e-4);
}

#[test]
fn bistable_third_well_is_not_compatible_with_the_identity() {
    let wells = find_wells(&presets::bistable(), &WellSearch::default());
    assert_eq!(wells.len(), 3, "{wells:?}");
    let third = wells
        .iter()
        .find(|w| (w.lambda1 - w.lambda2).abs() < 1e-6 && w.lambda1 < 0.9)
        .expect("an equi-biaxial well");
    assert!((third.lambda1 - 0.45).abs() < 0.02, "{third:?}");
    assert!(!third.compatible && third.rank_one.is_none());
}

#[test]
fn monostable_density_has_the_undeformed_state_as_its_only_well() {
    let wells = find_wells(&presets::monostable(), &WellSearch::default());
    assert_eq!(wells.len(), 1, "{wells:?}");
    assert!((wells[0].lambda1 - 1.0).abs() < 1e-6 && (wells[0].lambda2 - 1.0).abs() < 1e-6);
}

#[test]
fn rank_one_connection_joins_the_densified_well_to_the_identity() {
    let wells = find_wells(&presets::bistable(), &WellSearch::default());
    let w = wells.iter().find(|w| w.lambda1 < 0.3).unwrap();
    let c = w.rank_one.unwrap();
    let f = Matrix2::new(c.f[0][0], c.f[0][1], c.f[1][0], c.f[1][1]);
    let a = nalgebra::Vector2::new(c.a[0], c.a[1]);
    let n = nalgebra::Vector2::new(c.n[0], c.n[1]);
    assert!((f - Matrix2::identity() - a * n.transpose()).norm() < 1e-12);
    assert!((n.norm() - 1.0).abs() < 1e-14);
    let p = energy::principal_stretches(&f);
    assert!((p.lambda1 - w.lambda1).abs() < 1e-12 && (p.lambda2 - w.lambda2).abs() < 1e-12);
    // And the well energy is the energy of that F (isotropy).
    assert!((presets::bistable().energy(&f) - w.energy).abs() < 1e-14);
}

#[test]
fn averaged_cubic_law_loses_uniaxial_stability_below_about_0_45() {
    let u = standard_uniaxial_analysis(&cubic_without_penalty());
    assert_eq!(u.unstable.len(), 1, "{u:?}");
    let [lo, hi] = u.unstable[0];
    assert_eq!(lo, 0.05);
    assert!((hi - 0.45).abs() < 0.01, "{hi}");
    // No left stable branch, so no coexistence.
    assert!(u.maxwell.is_none());
}

#[test]
fn bistable_uniaxial_curve_has_two_stable_stress_free_states() {
    let s = presets::bistable();
    let u = standard_uniaxial_analysis(&s);
    assert_eq!(u.zero_stress.len(), 3, "{u:?}");
    let slopes: Vec<f64> = u
        .zero_stress
        .iter()
        .map(|&l| uniaxial_point(&s, l).slope)
        .collect();
    assert!(
        slopes[0] > 0.0 && slopes[1] < 0.0 && slopes[2] > 0.0,
        "{slopes:?}"
    );
    assert!((u.zero_stress[2] - 1.0).abs() < 1e-9);
    assert!(u.zero_stress[0] < 0.3);
}

#[test]
fn monostable_uniaxial_curve_has_a_maxwell_stress_in_compression() {
    let s = presets::monostable();
    let u = standard_uniaxial_analysis(&s);
    assert_eq!(u.unstable.len(), 1);
    assert_eq!(u.zero_stress.len(), 1);
    let m = u.maxwell.expect("a Maxwell construction");
    assert!(m.stress < 0.0);
    let (d, up) = (
        uniaxial_point(&s, m.lambda_d),
        uniaxial_point(&s, m.lambda_u),
    );
    assert!((d.stress - m.stress).abs() < 1e-10 && (up.stress - m.stress).abs() < 1e-10);
    // Equal areas: W(λu) − W(λd) = S0 (λu − λd), checked against a quadrature of S1.
    let n = 20_000;
    let h = (m.lambda_u - m.lambda_d) / n as f64;
    let area: f64 = (0..n)
        .map(|k| uniaxial_point(&s, m.lambda_d + h * (k as f64 + 0.5)).stress - m.stress)
        .sum::<f64>()
        * h;
    assert!(area.abs() < 1e-8, "{area}");
    let [lo, hi] = u.unstable[0];
    assert!(m.lambda_d < lo && m.lambda_u > hi);
}

#[test]
fn knowles_sternberg_agrees_with_the_acoustic_tensor_scan() {
    let cubic = cubic_without_penalty();
    let densities: [(&str, &dyn StrainEnergy); 3] = [
        ("monostable", &presets::monostable()),
        ("bistable", &presets::bistable()),
        ("cubic", &cubic),
    ];
    for (name, s) in densities {
        let (mut fails, mut holds) = (0, 0);
        for i in 1..40 {
            for j in i..40 {
                let (l1, l2) = (0.05 * i as f64, 0.05 * j as f64);
                let ks = knowles_sternberg(s, l1, l2).unwrap();
                // Evaluate the scan at a rotated F with the same stretches.
                let f = rotation(0.7) * Matrix2::new(l1, 0.0, 0.0, l2) * rotation(-1.9);
                let (m, _) = min_acoustic_eigenvalue(s, &f, 90).unwrap();
                if ks.min_margin().abs() > 1e-9 && m.abs() > 1e-9 {
                    assert_eq!(ks.is_elliptic(), m > 0.0, "{name} at ({l1}, {l2})");
                }
                if ks.is_elliptic() {
                    holds += 1
                } else {
                    fails += 1
                }
            }
        }
        // Supplementary Fig. S2d,e: ellipticity fails on a region, holds on another.
        assert!(fails > 0 && holds > 0, "{name}: {fails} fail, {holds} hold");
        assert!(
            knowles_sternberg(s, 1.0, 1.0).unwrap().is_elliptic(),
            "{name} at I"
        );
    }
}

#[test]
fn principal_axis_shear_moduli_match_their_quotient_formulas() {
    // α = (λ1W1 − λ2W2)/(λ1² − λ2²), β = (λ2W1 − λ1W2)/(λ1² − λ2²) away from λ1 = λ2.
    let s = presets::bistable();
    for &(l1, l2) in &[(0.3, 1.1), (0.8, 1.4), (0.2, 0.5)] {
        let (_, p) = s.energy_and_stress(&Matrix2::new(l1, 0.0, 0.0, l2));
        let (w1, w2) = (p[(0, 0)], p[(1, 1)]);
        let ks = knowles_sternberg(&s, l1, l2).unwrap();
        let d = l1 * l1 - l2 * l2;
        assert!((ks.alpha - (l1 * w1 - l2 * w2) / d).abs() < 1e-12);
        assert!((ks.beta - (l2 * w1 - l1 * w2) / d).abs() < 1e-12);
    }
}

#[test]
fn presets_carry_table_s1() {
    let m = Preset::Monostable.parameters();
    assert_eq!((m.a, m.penalty_a, m.penalty_b), (0.0, 80.0, 0.22));
    let b = Preset::Bistable.parameters();
    assert_eq!((b.a, b.penalty_a, b.penalty_b), (0.4696, 80.0, 0.11));
    assert!("trimodal".parse::<Preset>().is_err());
}
