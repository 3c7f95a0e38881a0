//! One test per figure preset (MODEL.md §6), each on a mesh coarse enough for CI (all mesh
//! sizes doubled unless it says otherwise), asserting what the paper reports, measured by the
//! analysis functions; where the project does not reproduce the paper, the test asserts what
//! it does and says so.

use fem::Parallelism;
use scenarios::{Analysis, Scenario, Solution, analyse, cell_fields, preset, solve};

fn coarse(name: &str) -> Scenario {
    let mut s = preset(name).unwrap();
    s.mesh.scale(2.0);
    s
}

fn run(s: &Scenario) -> (Solution, Analysis) {
    let sol = solve(s, Parallelism::Rayon, &mut |_| {}).unwrap();
    assert!(sol.converged(), "{}: {:?}", s.name, sol.steps);
    let a = analyse(&sol);
    assert!(a.min_j > 0.0, "{}: {a:?}", s.name);
    (sol, a)
}

/// Fig. 1d: the higher-gradient term coarsens the radial bands (the band count includes the
/// tether where it crosses the circle r = 1.5 R); above a critical ε (between 0.01 R and
/// 0.1 R here) only the tether is left.
#[test]
fn fig_1d_epsilon_thins_out_the_bands_and_keeps_the_tether() {
    let bands = |name: &str| {
        let (_, a) = run(&coarse(name));
        assert!(a.tether, "{name}: {a:?}");
        a.radial_bands
    };
    let (none, small, large) = (
        bands("epsilon-pair-0"),
        bands("epsilon-pair-0.01R"),
        bands("epsilon-pair-0.1R"),
    );
    for i in 0..2 {
        assert!(
            none[i] >= 4 && small[i] <= none[i] && large[i] <= small[i] && large[i] == 1,
            "bands per particle: ε = 0 {none:?}, 0.01 R {small:?}, 0.1 R {large:?}"
        );
    }
}

/// Fig. 1f: with ε = 0 the bands are as fine as the mesh: halving the cells near the
/// clusters gives more of them.
#[test]
fn fig_1f_with_epsilon_zero_a_finer_mesh_gives_more_bands() {
    let (_, c) = run(&coarse("mesh-pair-coarse"));
    let (_, f) = run(&coarse("mesh-pair-fine"));
    assert!(c.tether && f.tether);
    let (nc, nf): (usize, usize) = (c.radial_bands.iter().sum(), f.radial_bands.iter().sum());
    assert!(
        nf > nc + 2,
        "bands: coarse {:?}, fine {:?}",
        c.radial_bands,
        f.radial_bands
    );
}

/// Fig. 1e: soft clusters (k = 1) joined by a tether are drawn out toward each other, more
/// than the stiff ones (k = 100); with free centres they also move toward each other.
#[test]
fn fig_1e_soft_clusters_turn_pointed_and_free_ones_approach() {
    let (_, stiff) = run(&coarse("epsilon-pair-0"));
    let (_, soft) = run(&coarse("cluster-pair-k1-fixed"));
    let (_, free) = run(&coarse("cluster-pair-k1-free"));
    for a in [&soft, &free] {
        assert!(a.tether, "{a:?}");
    }
    for i in 0..2 {
        let (s, k) = (soft.shapes[i], stiff.shapes[i]);
        assert!(
            s.towards_partner > 1.02 && s.towards_partner > k.towards_partner,
            "k = 1 {s:?} against k = 100 {k:?}"
        );
    }
    let change = free.centre_distance_change.unwrap();
    assert!(change < -0.05, "free centres: distance change {change}");
    assert_eq!(soft.centre_distance_change, Some(0.0));
}

/// Fig. 3d,e: at 52 % contraction the tether meets each particle in one band or two, not in
/// the many thin strands of a split tether.
#[test]
fn fig_3de_a_full_contact_tether_is_not_split() {
    let mut s = coarse("full-contact-pair");
    s.loading.steps = 3;
    let (_, a) = run(&s);
    assert!(a.tether, "{a:?}");
    for c in &a.tether_contact {
        assert!(c.strands <= 2 && c.coverage > 0.3, "{:?}", a.tether_contact);
    }
}

/// Fig. 3f: at 80 % contraction the densified phase envelops both particles.
#[test]
fn fig_3f_at_80_percent_the_densified_phase_envelops_the_particles() {
    let (_, a) = run(&coarse("enveloping-pair"));
    assert!(a.tether, "{a:?}");
    assert!(
        a.ring_coverage.iter().all(|&c| c > 0.75),
        "{:?}",
        a.ring_coverage
    );
    assert!(
        a.tether_contact.iter().all(|c| c.coverage > 0.75),
        "{:?}",
        a.tether_contact
    );
}

/// Fig. 7c,d: with a cut across the line between the particles, the densified phase passes
/// the cut at both its ends, and nothing densified lies on the line of centres beside the cut
/// (the straight tether of the uncut pair would).
#[test]
fn fig_7cd_the_tether_bypasses_the_cut_around_its_ends() {
    let (sol, _) = run(&coarse("crack-pair"));
    let (fields, _) = cell_fields(&sol);
    let threshold = scenarios::densified_threshold(sol.functional.density());
    let cut = sol.scenario.geometry.cuts[0];
    let dense: Vec<[f64; 2]> = (0..sol.mesh.triangles.len())
        .filter(|&t| fields.det_f[t] < threshold)
        .map(|t| fem::centroid(sol.mesh.triangles[t].map(|v| sol.mesh.vertices[v])))
        .collect();
    let near = |p: [f64; 2], q: [f64; 2], r: f64| (p[0] - q[0]).hypot(p[1] - q[1]) < r;
    for tip in [cut.a, cut.b] {
        assert!(
            dense.iter().any(|&p| near(p, tip, 0.5)),
            "nothing densified within 0.5 of the tip {tip:?}"
        );
    }
    let on_axis = dense
        .iter()
        .filter(|p| p[0].abs() < 1.5 && p[1].abs() < 0.2)
        .count();
    assert_eq!(
        on_axis, 0,
        "densified cells on the line of centres next to the cut"
    );
}

/// Fig. 7a,b: ten soft acini with free centres: tethers join several pairs into a network,
/// and the acini move.
#[test]
fn fig_7ab_many_acini_form_a_network_of_tethers() {
    let (_, a) = run(&coarse("acini"));
    assert!(a.tethers.len() >= 5, "tethers {:?}", a.tethers);
    let joined: std::collections::BTreeSet<usize> = a.tethers.iter().flatten().copied().collect();
    assert!(joined.len() >= 8, "acini in the network: {joined:?}");
    assert!(
        a.shapes.iter().all(|s| s.elongation > 1.05),
        "every acinus distorts: {:?}",
        a.shapes
    );
    let moved = a
        .centre_displacements
        .iter()
        .filter(|d| d[0].hypot(d[1]) > 0.02)
        .count();
    assert!(moved >= 5, "{:?}", a.centre_displacements);
}
