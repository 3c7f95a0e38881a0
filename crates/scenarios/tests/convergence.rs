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
