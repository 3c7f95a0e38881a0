//! The scalar preconditioners reach the states the full rest-stiffness factor reaches: on the
//! P2 tether pair (with G_ε) the same state, and on the bistable P1 pair (ε = 0, many
//! metastable states) a tether too.

use fem::Parallelism;
use scenarios::{PreconditionerName, Scenario, solve, tether_pair_fixed, tether_pair_p1};

fn run(s: &Scenario, preconditioner: PreconditionerName) -> scenarios::Solution {
    let mut s = s.clone();
    s.solver.preconditioner = preconditioner;
    let sol = solve(&s, Parallelism::Rayon, &mut |_| {}).unwrap();
    assert!(sol.converged(), "{preconditioner:?}: {:?}", sol.steps);
    sol
}

#[test]
fn the_scalar_factor_reaches_the_full_factors_state_on_the_p2_tether_pair() {
    let mut s = tether_pair_fixed();
    s.mesh.scale(2.0);
    let full = run(&s, PreconditionerName::ReferenceStiffness);
    let scalar = run(&s, PreconditionerName::ScalarReferenceStiffness);
    let (a, b) = (full.steps.last().unwrap(), scalar.steps.last().unwrap());
    assert!(a.measures.tether && b.measures.tether);
    let relative = (a.energy - b.energy).abs() / a.energy;
    assert!(relative < 1e-7, "energies {} and {}", a.energy, b.energy);
    let (da, db) = (
        a.measures.densified_area_fraction,
        b.measures.densified_area_fraction,
    );
    assert!((da - db).abs() <= 0.02 * da, "densified {da} and {db}");
}

#[test]
fn multigrid_forms_the_tether_of_the_bistable_p1_pair() {
    let mut s = tether_pair_p1();
    s.mesh.scale(2.0);
    let full = run(&s, PreconditionerName::ReferenceStiffness);
    let multigrid = run(&s, PreconditionerName::ScalarMultigrid);
    let (a, b) = (full.steps.last().unwrap(), multigrid.steps.last().unwrap());
    assert!(a.measures.tether && b.measures.tether, "{a:?}\n{b:?}");
    // Another metastable arrangement of the bands may be reached, within the spread of the
    // methods' minima on this pair (docs/peer: 1.3·10⁻³).
    let relative = (a.energy - b.energy).abs() / a.energy;
    assert!(relative < 2e-3, "energies {} and {}", a.energy, b.energy);
}
