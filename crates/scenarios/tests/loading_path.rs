//! The state depends on the loading path (docs/fig5, item 5): a contraction–re-expansion
//! cycle of the tether pair passes through different states at the same contraction on its way
//! up and its way back, and returns to rest.

use fem::Parallelism;
use scenarios::{solve, tether_pair_fixed};

/// The tether pair twice as coarse, 16 steps up to 31.5 % and 16 back to zero. On the way
/// back a band is still there at a contraction where the way up had nothing densified yet, and
/// it is the lower state there: the way up was held in the undensified state by the barrier a
/// band must cross to nucleate. Away from that window the two legs are the same state.
#[test]
fn a_band_outlasts_on_the_way_back_the_contraction_at_which_it_formed() {
    let mut s = tether_pair_fixed();
    s.mesh.scale(2.0);
    s.loading.steps = 16;
    s.loading.reverse = true;
    let sol = solve(&s, Parallelism::Rayon, &mut |_| {}).unwrap();
    assert!(sol.converged(), "{:?}", sol.steps);
    let (up, down) = sol.steps.split_at(16);
    assert_eq!(down.len(), 16);
    // Step k of the way up and step 32 − k (the 16 − k-th of the way back) share a contraction.
    let pairs: Vec<_> = (1..16).map(|k| (&up[k - 1], &down[15 - k])).collect();
    for (a, b) in &pairs {
        assert!((a.contraction_percent - b.contraction_percent).abs() < 1e-9);
    }
    let relative = |a: f64, b: f64| (a - b).abs() / a.abs().max(b.abs());
    let outlasting: Vec<_> = pairs
        .iter()
        .filter(|(a, b)| {
            a.measures.densified_area_fraction == 0.0 && b.measures.densified_area_fraction > 0.0
        })
        .collect();
    assert!(
        !outlasting.is_empty(),
        "no contraction where the way back keeps a band the way up had not formed"
    );
    for (a, b) in &outlasting {
        assert!(
            b.energy < a.energy && relative(a.energy, b.energy) > 1e-3,
            "at {} %: up {} (nothing densified), down {} (a band)",
            a.contraction_percent,
            a.energy,
            b.energy
        );
    }
    // Below 10 % nothing is densified either way, and the two legs are the same state.
    for (a, b) in pairs.iter().filter(|(a, _)| a.contraction_percent < 10.0) {
        assert!(b.measures.densified_area_fraction == 0.0, "{b:?}");
        assert!(relative(a.energy, b.energy) < 1e-8, "{a:?} against {b:?}");
    }
    let rest = down.last().unwrap();
    assert!(
        rest.contraction_percent == 0.0 && rest.energy.abs() < 1e-10,
        "{rest:?}"
    );
}
