//! The smooth verification case on a refinement ladder: observed orders of the energy, L2 and
//! H1 errors against theory (P1: 2, 2, 1; P2 on curved cells: 4, 3, 2), and what straight P2
//! cells lose.

use fem::{Degree, Parallelism};
use scenarios::MethodName;
use scenarios::convergence::{LadderSpec, LevelStart, run_ladder};

/// The last observed order of `quantity` (from levels 1, 2, 3 of a four-level ladder): level 0
/// is the Delaunay mesh, and the first refinement changes the cells' shapes, which leaves the
/// first order pre-asymptotic for every degree (about 3.3 for the P2 energy).
fn last_orders(degree: Degree, geometry_order: usize) -> [f64; 3] {
    let mut s = scenarios::preset("smooth-pair").unwrap();
    s.mesh.scale(2.0);
    s.discretisation.geometry_order = geometry_order;
    let spec = LadderSpec {
        levels: 4,
        degree,
        method: MethodName::PrCg,
        start: LevelStart::Cold,
    };
    let ladder = run_ladder(&s, &spec, Parallelism::Rayon, &mut |_| {}).unwrap();
    assert!(ladder.levels.iter().all(|l| l.converged));
    let last = |name: &str| {
        let o = ladder.orders.iter().find(|o| o.quantity == name).unwrap();
        o.orders.last().copied().flatten().unwrap()
    };
    [last("energy"), last("l2"), last("h1")]
}

#[test]
fn p1_converges_at_the_orders_of_theory() {
    let [e, l2, h1] = last_orders(Degree::P1, 1);
    eprintln!("P1 orders: energy {e:.2}, L2 {l2:.2}, H1 {h1:.2}");
    assert!((e - 2.0).abs() < 0.3, "energy order {e}");
    assert!((l2 - 2.0).abs() < 0.3, "L2 order {l2}");
    assert!((h1 - 1.0).abs() < 0.3, "H1 order {h1}");
}

#[test]
fn curved_p2_converges_at_the_orders_of_theory_and_straight_p2_does_not() {
    let [e, l2, h1] = last_orders(Degree::P2, 2);
    eprintln!("curved P2 orders: energy {e:.2}, L2 {l2:.2}, H1 {h1:.2}");
    assert!((e - 4.0).abs() < 0.3, "energy order {e}");
    assert!((l2 - 3.0).abs() < 0.3, "L2 order {l2}");
    assert!((h1 - 2.0).abs() < 0.3, "H1 order {h1}");
    let [e, _, _] = last_orders(Degree::P2, 1);
    eprintln!("straight P2 energy order {e:.2}");
    assert!(
        e < 3.0,
        "straight P2 energy order {e}: the chords should cap it near 2"
    );
}

/// Adaptive refinement on the smooth case: with the gradient-jump indicator, P2 reaches a
/// smaller energy error than uniform level 1 with fewer cells (measured: 2.9e-5 at 2 791 cells
/// against 4.3e-5 at 3 516, relative to a level-3 reference), and the error falls every cycle.
#[test]
fn adaptive_p2_beats_uniform_refinement_per_cell_on_the_smooth_case() {
    use scenarios::adaptive::{AdaptiveSpec, Marker, run_adaptive};
    let mut s = scenarios::preset("smooth-pair").unwrap();
    s.mesh.scale(2.0);
    let uniform = run_ladder(
        &s,
        &LadderSpec {
            levels: 4,
            degree: Degree::P2,
            method: MethodName::PrCg,
            start: LevelStart::Prolonged,
        },
        Parallelism::Rayon,
        &mut |_| {},
    )
    .unwrap();
    let reference = uniform.levels[3].quantities.values();
    let level1 = &uniform.levels[1];
    let mut run = run_adaptive(
        &s,
        &AdaptiveSpec {
            cycles: 8,
            max_cells: level1.cells,
            degree: Degree::P2,
            method: MethodName::PrCg,
            marker: Marker::GradientJump { fraction: 0.5 },
        },
        Parallelism::Rayon,
        &mut |_| {},
    )
    .unwrap();
    run.measure_against(reference);
    let errors: Vec<(usize, f64)> = run
        .cycles
        .iter()
        .map(|c| (c.cells, c.error_to_reference.unwrap()[0]))
        .collect();
    eprintln!("adaptive (cells, energy error): {errors:?}");
    eprintln!(
        "uniform level 1: {} cells, {:.3e}",
        level1.cells, level1.error_to_finest[0]
    );
    assert!(run.cycles.iter().all(|c| c.converged));
    assert!(
        errors
            .windows(2)
            .all(|w| w[1].0 > w[0].0 && w[1].1 < w[0].1)
    );
    let last = errors.last().unwrap();
    assert!(last.0 <= level1.cells);
    assert!(
        last.1 < level1.error_to_finest[0],
        "adaptive {last:?} against uniform {} cells {:.3e}",
        level1.cells,
        level1.error_to_finest[0]
    );
    // The refinement is local: the shortest edge is less than half of level 0's, on fewer
    // cells than level 1 has, whose shortest edge is half of level 0's.
    let c = run.cycles.last().unwrap();
    assert!(
        c.h_min < 0.5 * run.cycles[0].h_min,
        "{} {}",
        c.h_min,
        run.cycles[0].h_min
    );
}

/// A scenario that asks for adaptive cycles (`discretisation.adaptive_cycles`) is solved, then
/// refined: `run` returns the last cycle's state, the same one `run_adaptive` reaches from the
/// same mesh, with the cycles recorded, each on more cells and at a lower energy.
#[test]
fn a_scenario_with_adaptive_cycles_solves_then_refines_as_run_adaptive_does() {
    use scenarios::adaptive::{AdaptiveSpec, AdaptiveStop, Marker, run_adaptive};
    let mut s = scenarios::preset("smooth-pair").unwrap();
    s.mesh.scale(2.0);
    s.discretisation.degree = Degree::P2;
    s.discretisation.adaptive_cycles = 3;
    let mut refined = Vec::new();
    let out = scenarios::run(
        &s,
        Parallelism::Rayon,
        &mut |e| {
            if let scenarios::Event::Refined { cycle, cells, .. } = e {
                refined.push((cycle, cells));
            }
        },
        None,
        None,
    )
    .unwrap();
    let sol = &out.solution;
    assert!(out.converged());
    assert_eq!(out.cycles.len(), 3);
    assert_eq!(out.adaptive_stopped_by, Some(AdaptiveStop::Cycles));
    assert_eq!(sol.scenario, s, "the solution names the scenario asked for");
    assert_eq!(sol.steps.len(), s.loading.steps, "the load steps are kept");
    // The phases are the first mesh's solve (the mesh was generated, the load steps ran);
    // the cycles' time is in the wall time only.
    let p = sol.phases;
    assert!(p.mesh_s > 0.0 && p.load_steps_s > 0.0, "{p:?}");
    let phases =
        p.mesh_s + p.functional_s + p.initial_guess_s + p.preconditioner_s + p.load_steps_s;
    assert!(
        phases < sol.wall_time_s,
        "{p:?} against {} s",
        sol.wall_time_s
    );
    let cells: Vec<usize> = out.cycles.iter().map(|c| c.cells).collect();
    assert_eq!(
        refined,
        vec![(1, cells[0]), (2, cells[1]), (3, cells[2])],
        "one Refined event per cycle"
    );
    assert_eq!(sol.mesh.triangles.len(), cells[2]);
    let energies: Vec<f64> = out.cycles.iter().map(|c| c.quantities.energy).collect();
    assert!(cells.windows(2).all(|w| w[1] > w[0]), "{cells:?}");
    assert!(energies.windows(2).all(|w| w[1] < w[0]), "{energies:?}");
    let first = sol.steps.last().unwrap().energy;
    assert!(energies[0] < first, "{} against {first}", energies[0]);

    let mut plain = s.clone();
    plain.discretisation.adaptive_cycles = 0;
    let run = run_adaptive(
        &plain,
        &AdaptiveSpec {
            cycles: 4,
            max_cells: s.discretisation.adaptive_max_cells,
            degree: Degree::P2,
            method: MethodName::PrCg,
            marker: Marker::GradientJump {
                fraction: s.discretisation.marking_fraction,
            },
        },
        Parallelism::Rayon,
        &mut |_| {},
    )
    .unwrap();
    for (c, r) in out.cycles.iter().zip(&run.cycles[1..]) {
        assert_eq!(c.cells, r.cells);
        let (a, b) = (c.quantities.energy, r.quantities.energy);
        assert!(
            (a - b).abs() < 1e-9 * b.abs(),
            "cycle {}: {a} against {b}",
            c.cycle
        );
    }
}

/// The band-following loop on the smooth case (nothing is densified, so its marker is
/// Dörfler's on the gradient jumps) stops on its own error estimate, and the estimate follows
/// the true error, against a uniform run on cells an eighth the size (its own error is about
/// 2·10⁻⁷, relative), within a factor 2 (measured: effectivities 1.18 and 1.18 at cycles 2 and
/// 3, where it stopped at a true error of 7·10⁻⁶).
#[test]
fn the_cycle_estimate_stops_the_loop_and_follows_the_true_error_on_the_smooth_case() {
    use scenarios::adaptive::AdaptiveStop;
    let s = scenarios::preset("smooth-pair").unwrap();
    let mut fine = s.clone();
    fine.mesh.scale(0.125);
    let reference = scenarios::run(&fine, Parallelism::Rayon, &mut |_| {}, None, None)
        .unwrap()
        .analysis
        .energy
        .total;
    let mut adaptive = s.clone();
    adaptive.discretisation.adaptive_cycles = 12;
    adaptive.discretisation.band_cell_size = 0.01;
    adaptive.validate().unwrap();
    let run = scenarios::run(&adaptive, Parallelism::Rayon, &mut |_| {}, None, None).unwrap();
    assert_eq!(run.adaptive_stopped_by, Some(AdaptiveStop::Estimate));
    assert!(run.cycles.len() < 12);
    let mut checked = 0;
    for c in &run.cycles {
        let truth = (c.quantities.energy - reference).abs() / c.quantities.energy;
        let e = c.estimate.unwrap().energy;
        eprintln!(
            "cycle {}: {} cells, true {truth:.2e}, estimated {:.2e}{}",
            c.cycle,
            c.cells,
            e.relative,
            if e.bound { " (bound)" } else { "" }
        );
        if !e.bound {
            let effectivity = e.relative / truth;
            assert!(
                (0.5..2.0).contains(&effectivity),
                "cycle {}: {effectivity}",
                c.cycle
            );
            checked += 1;
        }
    }
    assert!(checked >= 2);
    let last = run.cycles.last().unwrap();
    assert!(last.estimate.unwrap().converged);
    assert!((last.quantities.energy - reference).abs() / reference < 1e-3);
}
