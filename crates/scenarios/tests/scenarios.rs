//! Scenarios as data, their validation, and the physics the paper reports for a pair.

use fem::Parallelism;
use scenarios::{Scenario, ScenarioError, analyse, preset, solve, tether_pair, tether_pair_p1};

/// The P1, ε = 0 tether pair on a mesh 1.7 times as coarse (7 765 cells), in two load steps:
/// seconds, and the physics of Fig. 3a,b with bands one cell wide. With ε = 0 which bands
/// survive depends on the mesh and on the path (Fig. 1f), down to round-off: twice as coarse
/// (5 651 cells) the tether formed in 1 of 4 load-step counts (1 to 4), at 1.7 in 4 of 4, at
/// 1.5 in 3 of 4 (measured with the plateau check on); at 2.5 the strands are one cell wide,
/// below the tether's minimum width. The regularised pair's test below is the robust one.
fn coarse_pair() -> Scenario {
    let mut s = tether_pair_p1();
    s.mesh.scale(1.7);
    s.loading.steps = 2;
    s
}

#[test]
fn tether_forms_between_two_contracting_particles() {
    let sol = solve(&coarse_pair(), Parallelism::Rayon, &mut |_| {}).unwrap();
    assert!(sol.steps.iter().all(|s| s.converged), "{:?}", sol.steps);
    let a = analyse(&sol);
    assert!(a.tether, "{a:?}");
    // Densified bands reach the densified well: density ratio above 4 somewhere, min J > 0.
    assert!(a.max_density_ratio > 4.0 && a.min_j > 0.0, "{a:?}");
    // Radial hair-like bands around each particle.
    assert!(
        a.radial_bands.iter().all(|&b| b >= 5),
        "{:?}",
        a.radial_bands
    );
    // Free centres move toward each other (Fig. 1g: by up to ~10 % of their distance).
    let change = a.centre_distance_change.unwrap();
    assert!(change < -0.05 && change > -0.2 * 6.14, "{change}");
    assert!(a.centre_displacements[0][0] > 0.0 && a.centre_displacements[1][0] < 0.0);
}

/// The default tether pair (P2 on curved cells, ε = 0.01 R) on a mesh twice as coarse: the
/// tether is two strands beside the centre line about 0.48 wide, and the regularised bands are
/// few (the P1, ε = 0 pair has five or more per particle on a coarser mesh still).
#[test]
fn the_regularised_tether_pair_forms_a_tether_of_two_strands() {
    let mut s = tether_pair();
    s.mesh.scale(2.0);
    let sol = solve(&s, Parallelism::Rayon, &mut |_| {}).unwrap();
    assert!(sol.steps.iter().all(|s| s.converged), "{:?}", sol.steps);
    assert!(sol.functional.curved_cells() > 0);
    let a = analyse(&sol);
    assert!(a.tether && a.energy.higher_gradient > 0.0, "{a:?}");
    let w = a.tether_width.unwrap();
    assert!((0.35..0.65).contains(&w), "tether width {w}");
    assert!(
        a.radial_bands.iter().all(|&b| b <= 4),
        "{:?}",
        a.radial_bands
    );
    // The ladder's estimate belongs to the preset as it is, not to this coarser mesh.
    assert!(scenarios::error_estimate(&tether_pair()).is_some());
    assert!(scenarios::error_estimate(&s).is_none());
}

#[test]
fn no_tether_forms_at_small_contraction() {
    let mut s = coarse_pair();
    s.set_contraction_percent(5.0);
    let a = analyse(&solve(&s, Parallelism::Rayon, &mut |_| {}).unwrap());
    assert!(!a.tether && a.densified_area_fraction == 0.0, "{a:?}");
    assert!(a.max_density_ratio < 1.2);
}

#[test]
fn scenario_files_round_trip() {
    for (name, _) in scenarios::PRESETS {
        let s = preset(name).unwrap();
        let back = Scenario::from_toml(&s.to_toml()).unwrap();
        assert_eq!(back, s, "{name}");
    }
}

#[test]
fn every_validation_error_names_its_field() {
    type Change = Box<dyn Fn(&mut Scenario)>;
    let cases: Vec<(&str, Change)> = vec![
        (
            "particles.contraction[0]",
            Box::new(|s| s.particles.contraction[0] = 5.0),
        ),
        (
            "particles.contraction has 1 values for 2 holes",
            Box::new(|s| s.particles.contraction.truncate(1)),
        ),
        ("particles.k", Box::new(|s| s.particles.k = -1.0)),
        (
            "epsilon > 0 needs discretisation.degree",
            Box::new(|s| {
                s.discretisation.degree = fem::Degree::P1;
                s.epsilon = 0.1
            }),
        ),
        ("epsilon = -0.1", Box::new(|s| s.epsilon = -0.1)),
        ("dg_alpha", Box::new(|s| s.dg_alpha = 0.0)),
        ("loading.steps", Box::new(|s| s.loading.steps = 0)),
        (
            "solver.gradient_tolerance",
            Box::new(|s| s.solver.gradient_tolerance = 0.0),
        ),
        ("mesh.h", Box::new(|s| s.mesh.h = 0.0)),
        (
            "holes 0 and 1 overlap",
            Box::new(|s| s.geometry.holes[1].centre = [-2.0, 0.0]),
        ),
        (
            "material: penalty A",
            Box::new(|s| s.material.penalty_a = Some(-3.0)),
        ),
        (
            "particles.free_centres",
            Box::new(|s| s.particles.model = scenarios::ParticleModel::Prescribed),
        ),
        (
            "discretisation.quadrature_degree",
            Box::new(|s| s.discretisation.quadrature_degree = 0),
        ),
        (
            "solver.confirm_iterations = 200000",
            Box::new(|s| s.solver.confirm_iterations = 200_000),
        ),
        (
            "discretisation.adaptive_cycles = 31",
            Box::new(|s| s.discretisation.adaptive_cycles = 31),
        ),
        (
            "discretisation.marking_fraction = 1.5",
            Box::new(|s| s.discretisation.marking_fraction = 1.5),
        ),
        (
            "discretisation.adaptive_max_cells = 99",
            Box::new(|s| s.discretisation.adaptive_max_cells = 99),
        ),
        (
            "discretisation.adaptive_cycles > 0 needs loading.reverse = false",
            Box::new(|s| {
                s.discretisation.adaptive_cycles = 2;
                s.loading.reverse = true
            }),
        ),
    ];
    for (needle, change) in cases {
        let mut s = tether_pair();
        change(&mut s);
        let e = s.validate().unwrap_err();
        assert!(e.is_input());
        // The message with its sources, as the command line prints it.
        let text = e.chain();
        assert!(text.contains(needle), "`{needle}` not in `{text}`");
    }
    let e = Scenario::from_toml("name = 'x'\nbogus = 1\n").unwrap_err();
    assert!(matches!(e, ScenarioError::Parse(_)), "{e}");
    let mut text = tether_pair().to_toml();
    text.push_str("\n[extra]\nkey = 1\n");
    assert!(
        Scenario::from_toml(&text)
            .unwrap_err()
            .to_string()
            .contains("extra")
    );
    assert!(matches!(
        preset("no-such"),
        Err(ScenarioError::UnknownPreset(_))
    ));
}

#[test]
fn p2_with_the_higher_gradient_term_runs_and_reports_its_energy() {
    let mut s = coarse_pair();
    s.discretisation.degree = fem::Degree::P2;
    s.epsilon = 0.05;
    s.loading.steps = 1;
    s.set_contraction_percent(20.0);
    let sol = solve(&s, Parallelism::Rayon, &mut |_| {}).unwrap();
    assert!(sol.steps[0].converged, "{:?}", sol.steps);
    let a = analyse(&sol);
    assert!(
        a.energy.higher_gradient > 0.0 && a.energy.total.is_finite(),
        "{:?}",
        a.energy
    );
    assert!(a.min_j > 0.0);
}

/// A contraction–expansion cycle: the loading runs back to zero contraction, each step from the
/// previous state. (Fully re-expanded stiff particles on this coarse mesh pull the matrix back
/// to the undeformed state; the paper's Fig. 5 re-expands only part of the way.)
#[test]
fn a_reversed_loading_returns_to_zero_contraction() {
    let mut s = coarse_pair();
    s.loading = scenarios::Loading {
        steps: 2,
        reverse: true,
    };
    let sol = solve(&s, Parallelism::Rayon, &mut |_| {}).unwrap();
    let c: Vec<f64> = sol.steps.iter().map(|r| r.contraction_percent).collect();
    assert_eq!(c.len(), 4);
    assert!(c[1] > c[0] && c[2] < c[1] && c[3] == 0.0, "{c:?}");
    assert!(sol.steps.iter().all(|r| r.converged), "{:?}", sol.steps);
    let a = analyse(&sol);
    assert!(a.energy.total < 1e-6 && a.min_j > 0.99, "{:?}", a.energy);
}

fn coarse(name: &str) -> Scenario {
    let mut s = preset(name).unwrap();
    s.mesh.scale(2.0);
    s.loading.steps = 2;
    s
}

/// Fig. 4c: a contracting particle grows radial hair-like bands, breaking radial symmetry.
#[test]
fn a_contracting_particle_grows_radial_bands() {
    let a = analyse(&solve(&coarse("single-particle"), Parallelism::Rayon, &mut |_| {}).unwrap());
    assert!(a.radial_bands[0] >= 8, "{:?}", a.radial_bands);
    assert!(a.ring_coverage[0] < 0.8, "{:?}", a.ring_coverage);
    assert!(a.max_density_ratio > 4.0);
}

/// Fig. 4f: an expanding particle is enveloped by a circumferential densified ring, radial
/// symmetry kept.
#[test]
fn an_expanding_particle_is_enveloped_by_a_densified_ring() {
    let a = analyse(
        &solve(
            &coarse("expanding-particle"),
            Parallelism::Rayon,
            &mut |_| {},
        )
        .unwrap(),
    );
    assert!(a.ring_coverage[0] > 0.95, "{:?}", a.ring_coverage);
    assert_eq!(a.radial_bands[0], 1, "one closed ring, not separate bands");
}
