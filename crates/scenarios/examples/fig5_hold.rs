//! Fig. 5 by construction (issue 31, item 2): does a residual band survive re-expansion when
//! it is given every chance?
//!
//!     cargo run --release -p scenarios --example fig5_hold -- CYCLE.toml OUT_DIR [MESH_SCALE [all|away]]
//!
//! CYCLE.toml is a contraction–re-expansion scenario (`loading.reverse = true`). From the same
//! contracted state (the contraction leg, solved once), three end states at the re-expansion's
//! end load:
//!
//! - **free**: the reverse leg as a run of the scenario does it;
//! - **held**: the reverse leg with every node of the densified cells of the contracted state
//!   held where it was, so the band cannot narrow while the rest of the matrix relaxes (`away`:
//!   only those farther than R/4 from every particle);
//! - **released**: the held end state, let go at the end load.
//!
//! Prints one row per step of each leg and writes it to OUT_DIR/legs.csv, with the three end
//! states' energies in OUT_DIR/ends.csv. With a band that survives, `released` keeps a tether
//! at an energy next to `free`'s; without, it falls to `free`'s state.

use std::fmt::Write as _;
use std::path::PathBuf;

use fem::{EnergyFunctional, Parallelism};
use optim::Preconditioner;
use scenarios::{
    Checkpoint, Scenario, StepRecord, analyse_fields, cell_fields, functional_with_dofs, load_path,
    load_steps_from, outer_dofs, preconditioner, solve,
};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: fig5_hold CYCLE.toml OUT_DIR [MESH_SCALE [all|away]]";
    let (toml, out, mesh_scale, region) = match args.as_slice() {
        [_, t, o] => (t, o, 1.0, "all"),
        [_, t, o, m] => (t, o, m.parse().expect("MESH_SCALE is a number"), "all"),
        [_, t, o, m, r] if r == "all" || r == "away" => {
            (t, o, m.parse().expect("MESH_SCALE is a number"), r.as_str())
        }
        _ => {
            eprintln!("{usage}");
            std::process::exit(2);
        }
    };
    let out = PathBuf::from(out);
    std::fs::create_dir_all(&out).expect("OUT_DIR can be made");
    let text = std::fs::read_to_string(toml).expect("the scenario file reads");
    let mut cycle = Scenario::parse_toml(&text).expect("a valid scenario");
    assert!(cycle.loading.reverse, "a cycle: loading.reverse = true");
    cycle.mesh.scale(mesh_scale);
    cycle.loading.save_steps = false;
    let par = Parallelism::Rayon;
    let quiet = &mut |_| {};

    // The contraction leg alone: the same steps, and so the same state, as the cycle's.
    let mut up = cycle.clone();
    up.loading.reverse = false;
    up.loading.reverse_to = None;
    up.loading.reverse_steps = None;
    let peak = solve(&up, par, quiet).expect("the contraction leg solves");
    let (fields, wells) = cell_fields(&peak);
    let peak_analysis = analyse_fields(&peak, &fields, wells);
    let threshold = peak_analysis.densified_below_j;
    // "away": only the densified cells farther than R/4 from every particle, so that the
    // particles re-expand into free matrix and the band is held only where it lies between
    // them.
    let away =
        |c: usize| {
            let p = fem::centroid(peak.mesh.corners(c));
            cycle.geometry.holes.iter().all(|h| {
                (p[0] - h.centre[0]).hypot(p[1] - h.centre[1]) - h.radius > 0.25 * h.radius
            })
        };
    let mut held: Vec<usize> = fields
        .det_f
        .iter()
        .enumerate()
        .filter(|&(c, &j)| j < threshold && (region == "all" || away(c)))
        .flat_map(|(c, _)| peak.space.cell_nodes[c].iter().copied())
        .collect();
    held.sort_unstable();
    held.dedup();
    println!(
        "contracted: {} cells, energy {:.10}, densified area {:.4e}, tether {} (width {:?}); holding {} nodes",
        peak.mesh.triangles.len(),
        peak_analysis.energy.total,
        peak_analysis.densified_area_fraction,
        peak_analysis.tether,
        peak_analysis.tether_width,
        held.len()
    );

    let path = load_path(&cycle);
    let reverse_from = cycle.loading.steps + 1;
    let start_at = |step: usize, x: Vec<f64>, steps: &[StepRecord]| Checkpoint {
        step,
        steps: steps[..step - 1].to_vec(),
        ..scenarios::first_step(&cycle, x, 0)
    };
    // The preconditioner is the stiffness at rest of `at_rest`: a functional with the same
    // free set whose held nodes are held at zero (at rest with them held where they are, the
    // cells around them would be inverted).
    let leg = |f: &mut EnergyFunctional<energy::FibreDensity>,
               at_rest: &mut EnergyFunctional<energy::FibreDensity>,
               start: Checkpoint| {
        let m =
            preconditioner(&cycle, &peak.space, at_rest, par).expect("the preconditioner factors");
        load_steps_from(
            &cycle,
            &peak.mesh,
            f,
            start,
            m.as_ref().map(|p| p as &dyn Preconditioner),
            par,
            &mut |_| {},
            None,
        )
        .expect("the leg solves")
    };
    let functional_with = |dofs: fem::DofMap| {
        let load = fem::Load::contraction(path[reverse_from - 1].clone());
        functional_with_dofs(&cycle, &peak.mesh, &peak.space, load, dofs)
            .expect("the functional builds")
    };
    let free_dofs = || outer_dofs(&cycle, &peak.mesh, &peak.space);
    let centres_of = |x: &[f64], f: &EnergyFunctional<energy::FibreDensity>| -> Vec<f64> {
        x[f.dofs().n_free..].to_vec()
    };
    let mut csv = String::from(
        "leg,step,contraction_percent,energy,iterations,converged,densified_area_fraction,tether,tether_width,radial_bands,ring_coverage\n",
    );
    let mut rows = |name: &str, steps: &[StepRecord], from: usize| {
        for r in &steps[from - 1..] {
            let m = &r.measures;
            let line = format!(
                "{name},{},{:.4},{:.10e},{},{},{:.6e},{},{},{},{}",
                r.step,
                r.contraction_percent,
                r.energy,
                r.iterations,
                r.converged,
                m.densified_area_fraction,
                m.tether,
                m.tether_width.map_or(String::new(), |w| format!("{w:.4}")),
                m.radial_bands
                    .iter()
                    .map(|b| b.to_string())
                    .collect::<Vec<_>>()
                    .join(";"),
                m.ring_coverage
                    .iter()
                    .map(|c| format!("{c:.3}"))
                    .collect::<Vec<_>>()
                    .join(";"),
            );
            println!("{line}");
            let _ = writeln!(csv, "{line}");
        }
    };

    // Free: the scenario's own reverse leg.
    let mut f_free = functional_with(free_dofs());
    let mut f_free_rest = functional_with(free_dofs());
    let free = leg(
        &mut f_free,
        &mut f_free_rest,
        start_at(reverse_from, peak.x.clone(), &peak.steps),
    );
    rows("free", &free.steps, reverse_from);

    // Held: the densified nodes frozen at the contracted state.
    let mut dofs = free_dofs();
    dofs.hold_nodes(&held, &peak.u);
    let mut f_held = functional_with(dofs);
    let mut rest_dofs = free_dofs();
    rest_dofs.hold_nodes(&held, &vec![0.0; peak.u.len()]);
    let mut f_held_rest = functional_with(rest_dofs);
    let mut x_held = f_held.dofs().restrict(&peak.u);
    x_held.extend(centres_of(&peak.x, &peak.functional));
    let held_leg = leg(
        &mut f_held,
        &mut f_held_rest,
        start_at(reverse_from, x_held, &peak.steps),
    );
    rows("held", &held_leg.steps, reverse_from);

    // Released: the held end state under the free dof map, one more solve at the end load.
    let u_held = f_held.dofs().expand(&held_leg.x);
    let mut x_rel = f_free.dofs().restrict(&u_held);
    x_rel.extend(centres_of(&held_leg.x, &f_held));
    let last = path.len();
    let released = leg(
        &mut f_free,
        &mut f_free_rest,
        start_at(last, x_rel, &held_leg.steps),
    );
    rows("released", &released.steps, last);
    std::fs::write(out.join("legs.csv"), &csv).expect("legs.csv writes");

    let end = |name: &str, steps: &[StepRecord]| {
        let r = steps.last().expect("a leg has steps");
        let m = &r.measures;
        format!(
            "{name},{:.10e},{:.6e},{},{}\n",
            r.energy,
            m.densified_area_fraction,
            m.tether,
            m.tether_width.map_or(String::new(), |w| format!("{w:.4}")),
        )
    };
    let ends = String::from("state,energy,densified_area_fraction,tether,tether_width\n")
        + &end("free", &free.steps)
        + &end("held", &held_leg.steps)
        + &end("released", &released.steps);
    print!("{ends}");
    std::fs::write(out.join("ends.csv"), ends).expect("ends.csv writes");
}
