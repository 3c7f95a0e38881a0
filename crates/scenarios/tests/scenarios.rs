//! Scenarios as data, their validation, and the physics the paper reports for a pair.

use fem::Parallelism;
use scenarios::{
    Scenario, ScenarioError, analyse, preset, solve, tether_pair, tether_pair_fixed, tether_pair_p1,
};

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

/// The tether pair on its own mesh (P2 on curved cells, ε = 0.01 R) twice as coarse: the
/// tether is two strands beside the centre line about 0.48 wide, and the regularised bands are
/// few (the P1, ε = 0 pair has five or more per particle on a coarser mesh still).
#[test]
fn the_regularised_tether_pair_forms_a_tether_of_two_strands() {
    let mut s = tether_pair_fixed();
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
    // The measured estimate belongs to the preset as it is, not to this coarser mesh; the
    // default tether pair estimates its own error from its adaptive cycles.
    assert!(scenarios::error_estimate(&tether_pair_fixed()).is_some());
    assert!(scenarios::error_estimate(&tether_pair()).is_none());
    assert!(tether_pair().discretisation.adaptive_cycles > 0);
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
        (
            "outer_boundary: a condition per side needs geometry.outer of kind \"rectangle\"",
            Box::new(|s| {
                s.outer_boundary = scenarios::OuterBoundary::Sides(scenarios::RectangleSides {
                    left: scenarios::SideCondition::Fixed,
                    right: scenarios::SideCondition::Fixed,
                    bottom: scenarios::SideCondition::Free,
                    top: scenarios::SideCondition::FixedY,
                })
            }),
        ),
        (
            "probes.lines[0].samples = 1 is out of range: allowed 2 to 100000",
            Box::new(|s| s.probes.lines[0].samples = 1),
        ),
        (
            "probes.lines[0]: from and to are the same point",
            Box::new(|s| s.probes.lines[0].to = s.probes.lines[0].from),
        ),
        (
            "probes.points[0] = [NaN, 0] is out of range: allowed finite coordinates",
            Box::new(|s| s.probes.points[0] = [f64::NAN, 0.0]),
        ),
        (
            "loading.reverse_to needs loading.reverse = true",
            Box::new(|s| s.loading.reverse_to = Some(vec![0.1, 0.1])),
        ),
        (
            "loading.reverse_to has 1 values for 2 holes",
            Box::new(|s| {
                s.loading.reverse = true;
                s.loading.reverse_to = Some(vec![0.1])
            }),
        ),
        (
            "loading.reverse_to[1] = -0.1 is out of range: allowed between 0 and particles.contraction[1]",
            Box::new(|s| {
                s.loading.reverse = true;
                s.loading.reverse_to = Some(vec![0.1, -0.1])
            }),
        ),
        (
            "loading.reverse_steps needs loading.reverse = true",
            Box::new(|s| s.loading.reverse_steps = Some(4)),
        ),
        (
            "loading.reverse_steps = 0 is out of range: allowed 1 to 1000",
            Box::new(|s| {
                s.loading.reverse = true;
                s.loading.reverse_steps = Some(0)
            }),
        ),
    ];
    for (needle, change) in cases {
        let mut s = tether_pair_fixed();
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
    // TOML's message is the error's source: in the chain the command line prints.
    assert!(
        Scenario::from_toml(&text)
            .unwrap_err()
            .chain()
            .contains("extra")
    );
    assert!(matches!(
        preset("no-such"),
        Err(ScenarioError::UnknownPreset {
            suggestion: None,
            ..
        })
    ));
    // A typo gets the preset it meant.
    let e = preset("tether-pairs").unwrap_err().to_string();
    assert!(e.contains("did you mean 'tether-pair'?"), "{e}");
    let e = preset("cycle-par-monostable").unwrap_err().to_string();
    assert!(e.contains("did you mean 'cycle-pair-monostable'?"), "{e}");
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

/// The coarse pair contracted by 0.8 and 0.4 in two steps, then back.
fn coarse_cycle() -> Scenario {
    let mut s = coarse_pair();
    s.particles.contraction = vec![0.8, 0.4];
    s.loading.steps = 2;
    s.loading.reverse = true;
    s
}

/// The load path of a cycle: up in equal steps, then back in as many to `reverse_to`
/// (per particle), or to zero without it.
#[test]
fn a_reversed_loading_runs_back_to_reverse_to_or_to_zero() {
    let mut s = coarse_cycle();
    let close = |path: Vec<Vec<f64>>, expected: [[f64; 2]; 4]| {
        assert_eq!(path.len(), 4);
        for (p, e) in path.iter().zip(expected) {
            assert!(
                (p[0] - e[0]).abs() < 1e-15 && (p[1] - e[1]).abs() < 1e-15,
                "{path:?} against {expected:?}"
            );
        }
    };
    close(
        scenarios::load_path(&s),
        [[0.4, 0.2], [0.8, 0.4], [0.4, 0.2], [0.0, 0.0]],
    );
    s.loading.reverse_to = Some(vec![0.2, 0.0]);
    s.validate().unwrap();
    close(
        scenarios::load_path(&s),
        [[0.4, 0.2], [0.8, 0.4], [0.5, 0.2], [0.2, 0.0]],
    );
}

/// A re-expansion in more steps than the contraction: the way up is unchanged (the same
/// contracted state), the way back is finer.
#[test]
fn the_reverse_leg_takes_its_own_number_of_steps() {
    let mut s = coarse_cycle();
    s.loading.reverse_steps = Some(4);
    s.validate().unwrap();
    let path = scenarios::load_path(&s);
    let expected = [0.4, 0.8, 0.6, 0.4, 0.2, 0.0];
    assert_eq!(path.len(), expected.len());
    for (p, e) in path.iter().zip(expected) {
        assert!(
            (p[0] - e).abs() < 1e-15 && (p[1] - e / 2.0).abs() < 1e-15,
            "{path:?}"
        );
    }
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
    let sol = solve(
        &coarse("expanding-particle"),
        Parallelism::Rayon,
        &mut |_| {},
    )
    .unwrap();
    let a = analyse(&sol);
    assert!(a.ring_coverage[0] > 0.95, "{:?}", a.ring_coverage);
    assert_eq!(a.radial_bands[0], 1, "one closed ring, not separate bands");

    // Fig. 6a,b along the preset's radial profile: across the ring's outer edge λ1 jumps
    // (densified to undensified), λ2 does not. P1 strains are constant per cell, so both
    // step from cell to cell: where λ1 steps the most, λ2 steps little.
    let p = &sol.scenario.probes;
    let line = scenarios::line_points(&p.lines[0]);
    let xs: Vec<[f64; 2]> = line.iter().map(|l| l.1).collect();
    let states = scenarios::probe(&sol.space, &sol.u, p.frame, &xs).unwrap();
    let states: Vec<_> = states
        .into_iter()
        .map(|s| s.expect("on the matrix"))
        .collect();
    let steps = |f: &dyn Fn(&scenarios::PointState) -> f64| -> Vec<f64> {
        states
            .windows(2)
            .map(|w| (f(&w[1]) - f(&w[0])).abs())
            .collect()
    };
    let (steps1, steps2) = (steps(&|s| s.lambda1), steps(&|s| s.lambda2));
    let edge = (0..steps1.len())
        .max_by(|&a, &b| steps1[a].total_cmp(&steps1[b]))
        .unwrap();
    let (jump1, jump2) = (steps1[edge], steps2[edge]);
    assert!(
        jump1 > 0.3 && jump2 < 0.1 * jump1,
        "at sample {edge} of the profile: λ1 steps by {jump1}, λ2 by {jump2}"
    );
    assert!(states[0].density_ratio > 3.0 && states.last().unwrap().density_ratio < 1.1);

    // Fig. 6g: just outside the particle the fibres align tangent to it (the particle is at
    // the origin, the point on the x axis): g peaks along y.
    let at = scenarios::probe(&sol.space, &sol.u, p.frame, &p.points).unwrap()[0].unwrap();
    assert!(at.lambda2_direction[0].abs() < 0.2, "{at:?}");
    let half_pi = std::f64::consts::FRAC_PI_2;
    assert!(
        at.orientation_density(half_pi) > 5.0 * at.orientation_density(0.0),
        "{at:?}"
    );
}

fn distance(c: &[[f64; 2]]) -> f64 {
    (c[0][0] - c[1][0]).hypot(c[0][1] - c[1][1])
}

/// Fig. 5 (Table S2's pair, contracted to 19 µm and re-expanded to 36.9 and 38.8 µm), on a
/// coarse mesh in two steps each way. Reproduced: the tether forms during contraction, the
/// centres approach and then move apart again without reaching their reference distance
/// (Fig. 5g: 189.3 → 185.9 → 187.4 µm), most radial bands disappear. Not reproduced: the
/// paper's residual tether and the densified ring at each particle; here almost all the
/// densified phase goes with the load (README, gallery).
#[test]
fn a_contraction_cycle_forms_a_tether_and_re_expansion_undoes_most_of_it() {
    let sol = solve(&coarse("cycle-pair"), Parallelism::Rayon, &mut |_| {}).unwrap();
    assert!(sol.converged(), "{:?}", sol.steps);
    assert_eq!(sol.steps.len(), 4);
    assert_eq!(sol.saved_steps.len(), 4, "every step's fields are kept");
    let (peak, last) = (&sol.steps[1].measures, &sol.steps[3].measures);
    let reference = distance(
        &sol.scenario
            .geometry
            .holes
            .iter()
            .map(|h| h.centre)
            .collect::<Vec<_>>(),
    );
    assert!(peak.tether, "{peak:?}");
    let (d_peak, d_last) = (distance(&peak.centres), distance(&last.centres));
    assert!(
        d_peak < d_last && d_last < reference,
        "centre distance: reference {reference}, contracted {d_peak}, re-expanded {d_last}"
    );
    assert!(
        last.radial_bands
            .iter()
            .zip(&peak.radial_bands)
            .all(|(l, p)| 3 * l < *p),
        "radial bands at the peak {:?}, after {:?}",
        peak.radial_bands,
        last.radial_bands
    );
    assert!(
        !last.tether && last.densified_area_fraction < 0.1 * peak.densified_area_fraction,
        "{last:?}"
    );
    let a = analyse(&sol);
    assert!(
        a.ring_coverage.iter().all(|&c| c < 0.5),
        "no densified ring forms: {:?}",
        a.ring_coverage
    );
}

/// Fig. 5, the monostable control: the tether of the contraction leaves nothing densified
/// once the particles re-expand (the densified phase is not stable at zero stress).
#[test]
fn with_the_monostable_density_nothing_densified_outlasts_the_cycle() {
    let sol = solve(
        &coarse("cycle-pair-monostable"),
        Parallelism::Rayon,
        &mut |_| {},
    )
    .unwrap();
    assert!(sol.converged(), "{:?}", sol.steps);
    let (peak, last) = (&sol.steps[1].measures, &sol.steps[3].measures);
    assert!(peak.densified_area_fraction > 0.01, "{peak:?}");
    assert_eq!(last.densified_area_fraction, 0.0, "{last:?}");
    assert!(!last.tether);
}

/// The authors' ε example on a coarse P1 mesh in one step, with the conditions of its sides
/// `left` and `top` (right fixed, bottom free).
fn rectangle_with(left: scenarios::SideCondition, top: scenarios::SideCondition) -> Scenario {
    let mut s = preset("epsilon-rectangle").unwrap();
    s.mesh.scale(3.0);
    s.discretisation.degree = fem::Degree::P1;
    s.epsilon = 0.0;
    s.loading.steps = 1;
    s.set_contraction_percent(25.0);
    s.outer_boundary = scenarios::OuterBoundary::Sides(scenarios::RectangleSides {
        left,
        right: scenarios::SideCondition::Fixed,
        bottom: scenarios::SideCondition::Free,
        top,
    });
    s.validate().unwrap();
    s
}

/// Each side of a rectangle holds the components its condition names and no others: the
/// fixed sides do not move, a free side is pulled in by the contracting particles, a roller
/// (fixed-x) slides along itself only.
#[test]
fn each_side_of_a_rectangle_holds_what_its_condition_says() {
    use scenarios::SideCondition::{Fixed, FixedX, FixedY, Free};
    let node_u = |sol: &scenarios::Solution, n: usize| [sol.u[2 * n], sol.u[2 * n + 1]];
    let on = |sol: &scenarios::Solution, pick: &dyn Fn([f64; 2]) -> bool| -> Vec<usize> {
        sol.space
            .nodes_on(&sol.mesh, fem::BoundaryTag::Outer)
            .into_iter()
            .filter(|&n| pick(sol.space.nodes[n]))
            .collect()
    };
    let (left, right) = (|p: [f64; 2]| p[0] == -12.0, |p: [f64; 2]| p[0] == 12.0);
    // Away from the corners, which belong to two sides.
    let top_inner = |p: [f64; 2]| p[1] == 10.0 && p[0].abs() < 11.0;
    let left_inner = |p: [f64; 2]| p[0] == -12.0 && p[1].abs() < 9.0;

    let sol = solve(
        &rectangle_with(Fixed, Free),
        Parallelism::Rayon,
        &mut |_| {},
    )
    .unwrap();
    assert!(sol.converged(), "{:?}", sol.steps);
    for n in on(&sol, &left).into_iter().chain(on(&sol, &right)) {
        assert_eq!(
            node_u(&sol, n),
            [0.0, 0.0],
            "node {n} of a fixed side moved"
        );
    }
    let top = on(&sol, &top_inner);
    assert!(top.len() > 10);
    // The free top side sags towards the particles: the most above the gap between them.
    let middle = *top
        .iter()
        .min_by(|&&a, &&b| {
            sol.space.nodes[a][0]
                .abs()
                .total_cmp(&sol.space.nodes[b][0].abs())
        })
        .unwrap();
    let sag = -node_u(&sol, middle)[1];
    assert!(sag > 1e-3, "top side above the gap moved by {sag}");
    let corner_sag = top
        .iter()
        .filter(|&&n| sol.space.nodes[n][0].abs() > 10.0)
        .map(|&n| -node_u(&sol, n)[1])
        .fold(f64::INFINITY, f64::min);
    assert!(
        corner_sag < 0.5 * sag,
        "{corner_sag} near the fixed sides, {sag} mid-span"
    );

    // A roller on the left: u_x held, u_y free (the side slides towards the particles' line).
    let roller = solve(
        &rectangle_with(FixedX, Free),
        Parallelism::Rayon,
        &mut |_| {},
    )
    .unwrap();
    assert!(roller.converged(), "{:?}", roller.steps);
    let left_nodes = on(&roller, &left_inner);
    assert!(left_nodes.iter().all(|&n| node_u(&roller, n)[0] == 0.0));
    let slide = left_nodes
        .iter()
        .map(|&n| node_u(&roller, n)[1].abs())
        .fold(0.0, f64::max);
    assert!(
        slide > 1e-4,
        "the roller side did not slide: max |u_y| {slide}"
    );

    // A roller on the top: u_y held, u_x free (it slides towards the gap, mirror images on
    // either side); its corner with the fixed right side holds both.
    let top_roller = solve(
        &rectangle_with(Fixed, FixedY),
        Parallelism::Rayon,
        &mut |_| {},
    )
    .unwrap();
    assert!(top_roller.converged(), "{:?}", top_roller.steps);
    let top_nodes = on(&top_roller, &top_inner);
    assert!(top_nodes.iter().all(|&n| node_u(&top_roller, n)[1] == 0.0));
    let slide = top_nodes
        .iter()
        .map(|&n| node_u(&top_roller, n)[0].abs())
        .fold(0.0, f64::max);
    assert!(
        slide > 1e-4,
        "the top roller did not slide: max |u_x| {slide}"
    );
    let corner = on(&top_roller, &|p| p == [12.0, 10.0]);
    assert_eq!(corner.len(), 1);
    assert_eq!(node_u(&top_roller, corner[0]), [0.0, 0.0]);

    // Fixing the top as well takes its freedom away.
    let held = solve(
        &rectangle_with(Fixed, Fixed),
        Parallelism::Rayon,
        &mut |_| {},
    )
    .unwrap();
    assert!(
        on(&held, &top_inner)
            .iter()
            .all(|&n| node_u(&held, n) == [0.0, 0.0])
    );
    assert!(held.steps[0].energy > sol.steps[0].energy);
}

/// `particles.contraction_percent` gives the contraction in the command line's unit; the
/// messages say which unit a value is in.
#[test]
fn contraction_in_percent_of_the_radius_reads_as_the_absolute_one() {
    let s = tether_pair();
    let radii: Vec<f64> = s.geometry.holes.iter().map(|h| h.radius).collect();
    let text = s.to_toml();
    assert!(
        !text.contains("contraction_percent"),
        "written as the absolute contraction"
    );
    let block = |values: &str| {
        let start = text.find("contraction = [").unwrap();
        let end = start + text[start..].find(']').unwrap() + 1;
        format!("{}{values}{}", &text[..start], &text[end..])
    };
    let read = Scenario::from_toml(&block("contraction_percent = [30.0, 20.0]")).unwrap();
    assert_eq!(
        read.particles.contraction,
        vec![0.3 * radii[0], 0.2 * radii[1]]
    );
    assert_eq!(read.particles.contraction_percent, None);
    let both = block("contraction = [0.1, 0.1]\ncontraction_percent = [30.0, 20.0]");
    let e = Scenario::from_toml(&both).unwrap_err().chain();
    assert!(e.contains("not both"), "{e}");
    let e = Scenario::from_toml(&block("contraction_percent = [30.0]"))
        .unwrap_err()
        .chain();
    assert!(e.contains("1 values for 2 holes"), "{e}");
    let e = Scenario::from_toml(&block("contraction_percent = [30.0, 120.0]"))
        .unwrap_err()
        .chain();
    assert!(e.contains("contraction_percent[1] = 120"), "{e}");
    // An absolute value too large says the radius and the unit.
    let e = Scenario::from_toml(&block("contraction = [50.0, 50.0]"))
        .unwrap_err()
        .chain();
    assert!(
        e.contains("particles.contraction[0] = 50 is out of range")
            && e.contains(&format!("R = {}", energy::number(radii[0])))
            && e.contains("contraction_percent"),
        "{e}"
    );
    // A sweep over the percent replaces the absolute contraction.
    let swept = scenarios::sweep::set_field(
        tether_pair(),
        "particles.contraction_percent",
        &toml::Value::try_from(vec![10.0, 10.0]).unwrap(),
    )
    .unwrap();
    assert_eq!(
        swept.particles.contraction,
        vec![0.1 * radii[0], 0.1 * radii[1]]
    );
    swept.validate().unwrap();
}
