//! What a run writes about each load step, not only the last: `steps.csv` (the measures of
//! every step), `centres.csv` and `centres.png` (the centres' path through a loading cycle,
//! Fig. 5g), and with `loading.save_steps` the fields of each step (`steps/NNN/fields.xdmf`).

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;
use scenarios::{Solution, StepRecord};

use fem::io::XdmfState;
use fem::{Mesh, Space};

use crate::files;
use crate::output::write_atomically;
use crate::provenance::Provenance;
use crate::run_dir::RunDir;

const FONT: &str = "sans-serif";

fn plot_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow::anyhow!("plotting failed: {e}")
}

/// Writes steps.csv, centres.csv, centres.png (two or more particles) and the saved steps'
/// fields.
/// `cycles` is the number of adaptive cycles after the load steps.
pub fn write_step_outputs(
    dir: &RunDir,
    sol: &Solution,
    cycles: usize,
    provenance: &Provenance,
) -> anyhow::Result<()> {
    write_atomically(&dir.file(files::STEPS_CSV), |p| {
        std::fs::write(p, steps_csv(&sol.steps)).map_err(Into::into)
    })?;
    let reference: Vec<[f64; 2]> = sol
        .scenario
        .geometry
        .holes
        .iter()
        .map(|h| h.centre)
        .collect();
    if reference.len() >= 2 {
        write_atomically(&dir.file(files::TETHERS_CSV), |p| {
            std::fs::write(p, tethers_csv(&sol.steps)).map_err(Into::into)
        })?;
    }
    write_atomically(&dir.file(files::RADIAL_BANDS_CSV), |p| {
        std::fs::write(p, radial_bands_csv(&sol.steps)).map_err(Into::into)
    })?;
    write_atomically(&dir.file(files::CENTRES_CSV), |p| {
        std::fs::write(p, centres_csv(&sol.steps, &reference)).map_err(Into::into)
    })?;
    if reference.len() >= 2 && sol.steps.len() >= 2 {
        write_atomically(&dir.file(files::CENTRES_PNG), |p| {
            centres_png(p, &sol.steps, &reference)
        })?;
    }
    if !sol.saved_steps.is_empty() {
        let steps_dir = dir.file(files::RUN_STEPS_DIR);
        let (mesh, space) = saved_mesh(sol);
        for saved in &sol.saved_steps {
            let step_dir = steps_dir.join(format!("{:03}", saved.step));
            std::fs::create_dir_all(&step_dir)?;
            fem::io::write_fields(
                &step_dir,
                files::FIELDS,
                mesh,
                space,
                &saved.u,
                &saved.fields,
                &provenance.attributes(),
            )?;
        }
    }
    for saved in &sol.saved_cycles {
        let cycle_dir = dir
            .file(files::RUN_CYCLES_DIR)
            .join(format!("{:03}", saved.cycle));
        std::fs::create_dir_all(&cycle_dir)?;
        fem::io::write_fields(
            &cycle_dir,
            files::FIELDS,
            &saved.mesh,
            &saved.space,
            &saved.u,
            &saved.fields,
            &provenance.attributes(),
        )?;
    }
    fem::io::write_xdmf(&dir.file(files::FIELDS_XDMF), &time_series(sol, cycles))?;
    Ok(())
}

/// `fields.xdmf`: the saved load steps and the final state as a time series, the time being
/// the load step (its contraction is in `steps.csv`). Without adaptive cycles the final state
/// is the last step's. With them the count goes on past the last load step N: N + k is cycle
/// k's state on its own mesh (saved ones under `cycles/`), and the final state, the last
/// cycle's, is N + `cycles`; the last step's state on the first mesh keeps time N.
fn time_series(sol: &Solution, cycles: usize) -> Vec<XdmfState> {
    let last = sol.steps.last().map_or(1, |r| r.step);
    let numbered = |dir: &str, n: usize| format!("{dir}/{n:03}/{}", files::FIELDS_H5);
    let mut states: Vec<XdmfState> = sol
        .saved_steps
        .iter()
        .filter(|saved| saved.step < last || cycles > 0)
        .map(|saved| {
            let (mesh, space) = saved_mesh(sol);
            let h5 = numbered(files::RUN_STEPS_DIR, saved.step);
            XdmfState::of(h5, Some(saved.step as f64), mesh, space)
        })
        .collect();
    for saved in &sol.saved_cycles {
        let h5 = numbered(files::RUN_CYCLES_DIR, saved.cycle);
        let time = (last + saved.cycle) as f64;
        states.push(XdmfState::of(h5, Some(time), &saved.mesh, &saved.space));
    }
    states.push(XdmfState::of(
        files::FIELDS_H5.to_string(),
        Some((last + cycles) as f64),
        &sol.mesh,
        &sol.space,
    ));
    states
}

/// The mesh and space the saved steps are on.
fn saved_mesh(sol: &Solution) -> (&Mesh, &Space) {
    match &sol.saved_steps_mesh {
        Some(on) => (&on.0, &on.1),
        None => (&sol.mesh, &sol.space),
    }
}

fn steps_csv(steps: &[StepRecord]) -> String {
    let mut t = String::from(
        "step,contraction_percent,energy,iterations,evaluations,hessian_products,grad_inf_norm,converged,min_j,densified_area_fraction,tether,tether_width,tethers,centre_distance,radial_bands,ring_coverage\n",
    );
    for r in steps {
        let m = &r.measures;
        let distance = match m.centres.as_slice() {
            [a, b, ..] => format!("{:.10e}", (a[0] - b[0]).hypot(a[1] - b[1])),
            _ => String::new(),
        };
        let join = |v: Vec<String>| v.join(";");
        let _ = writeln!(
            t,
            "{},{:.6},{:.16e},{},{},{},{:.6e},{},{:.6},{:.6e},{},{},{},{},{},{}",
            r.step,
            r.contraction_percent,
            r.energy,
            r.iterations,
            r.evaluations,
            r.hessian_products,
            r.grad_inf_norm,
            r.converged,
            m.min_j,
            m.densified_area_fraction,
            m.tether,
            m.tether_width.map_or(String::new(), |w| format!("{w:.6e}")),
            scenarios::sweep::pairs_cell(&scenarios::present_pairs(&m.tethers)),
            distance,
            join(m.radial_bands.iter().map(|b| b.to_string()).collect()),
            join(m.ring_coverage.iter().map(|c| format!("{c:.4}")).collect()),
        );
    }
    t
}

/// `tethers.csv`: every pair of particles at every load step, long form.
fn tethers_csv(steps: &[StepRecord]) -> String {
    let mut t =
        String::from("step,contraction_percent,i,j,present,width,narrowest_x,narrowest_y,length\n");
    let opt = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:.6e}"));
    for r in steps {
        for p in &r.measures.tethers {
            let at = p.narrowest_at;
            let _ = writeln!(
                t,
                "{},{:.6},{},{},{},{},{},{},{}",
                r.step,
                r.contraction_percent,
                p.pair[0],
                p.pair[1],
                p.present,
                opt(p.width),
                opt(at.map(|a| a[0])),
                opt(at.map(|a| a[1])),
                opt(p.length),
            );
        }
    }
    t
}

/// `radial_bands.csv`: every radial band about every particle at every load step, long form.
fn radial_bands_csv(steps: &[StepRecord]) -> String {
    let mut t = String::from("step,contraction_percent,particle,angle_deg,start,length,joins\n");
    for r in steps {
        for b in &r.measures.radial_band_table {
            let _ = writeln!(
                t,
                "{},{:.6},{},{:.2},{:.6e},{:.6e},{}",
                r.step,
                r.contraction_percent,
                b.particle,
                b.angle_deg,
                b.start,
                b.length,
                b.joins.map_or(String::new(), |j| j.to_string()),
            );
        }
    }
    t
}

fn centres_csv(steps: &[StepRecord], reference: &[[f64; 2]]) -> String {
    let mut t = String::from("step,contraction_percent,particle,x,y,dx,dy\n");
    for (i, z) in reference.iter().enumerate() {
        let _ = writeln!(t, "0,0,{i},{:.12e},{:.12e},0,0", z[0], z[1]);
    }
    for r in steps {
        for (i, (z, z0)) in r.measures.centres.iter().zip(reference).enumerate() {
            let _ = writeln!(
                t,
                "{},{:.6},{i},{:.12e},{:.12e},{:.6e},{:.6e}",
                r.step,
                r.contraction_percent,
                z[0],
                z[1],
                z[0] - z0[0],
                z[1] - z0[1]
            );
        }
    }
    t
}

/// Fig. 5g: the relative change of the distance between centres 0 and 1 against the mean
/// contraction, the steps that contract in red and those that re-expand in blue, as the
/// paper draws it.
fn centres_png(path: &Path, steps: &[StepRecord], reference: &[[f64; 2]]) -> anyhow::Result<()> {
    let d0 = (reference[0][0] - reference[1][0]).hypot(reference[0][1] - reference[1][1]);
    let mut contracting = vec![(0.0, 0.0)];
    let mut expanding: Vec<(f64, f64)> = Vec::new();
    let mut previous = 0.0;
    for r in steps {
        let c = &r.measures.centres;
        let d = (c[0][0] - c[1][0]).hypot(c[0][1] - c[1][1]);
        let p = (r.contraction_percent, 100.0 * (d - d0) / d0);
        if r.contraction_percent >= previous && expanding.is_empty() {
            contracting.push(p);
        } else {
            if expanding.is_empty() {
                expanding.push(*contracting.last().expect("starts at the origin"));
            }
            expanding.push(p);
        }
        previous = r.contraction_percent;
    }
    let all = || contracting.iter().chain(&expanding);
    let (xlo, xhi) = all().fold((0.0f64, 0.0f64), |(lo, hi), p| (lo.min(p.0), hi.max(p.0)));
    let (ylo, yhi) = all().fold((0.0f64, 0.0f64), |(lo, hi), p| (lo.min(p.1), hi.max(p.1)));
    let (xpad, ypad) = (0.05 * (xhi - xlo).max(1e-9), 0.08 * (yhi - ylo).max(1e-9));
    let root = BitMapBackend::new(path, (900, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Relative motion of centres 0 and 1 (Fig. 5g)", (FONT, 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d((xlo - xpad)..(xhi + xpad), (ylo - ypad)..(yhi + ypad))
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("mean particle contraction (% of R)")
        .y_desc("change of centre distance (% of reference)")
        .label_style((FONT, 15))
        .draw()
        .map_err(plot_err)?;
    for (points, colour, label) in [
        (&contracting, RED, "contraction"),
        (&expanding, BLUE, "re-expansion"),
    ] {
        if points.is_empty() {
            continue;
        }
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                colour.stroke_width(2),
            ))
            .map_err(plot_err)?
            .label(label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(3)));
        chart
            .draw_series(
                points
                    .iter()
                    .map(|&p| TriangleMarker::new(p, 6, colour.filled())),
            )
            .map_err(plot_err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT, 16))
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)?;
    Ok(())
}
