//! `run`, `tether-pair`, `scenarios`, `scenario show`: solve a scenario and write its outputs.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use clap::{Args, ValueEnum};
use fem::Parallelism;
use scenarios::{Event, Scenario, ScenarioError, Solution, analyse_fields, cell_fields, preset};
use serde::Serialize;

use crate::energy_cmd::PresetArg;
use crate::input::input_error;
use crate::output::write_atomically;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DegreeArg {
    P1,
    P2,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    PrCg,
    HzCg,
    Lbfgs,
    TrustRegion,
}

/// Overrides of the common knobs of a scenario.
#[derive(Debug, Args, Clone)]
pub struct RunArgs {
    /// Output directory (default: out/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Multiply every mesh size by this factor (< 1 is finer), 0.05 to 20.
    #[arg(long, value_name = "FACTOR")]
    pub mesh_scale: Option<f64>,
    #[arg(long, value_enum)]
    pub degree: Option<DegreeArg>,
    /// Material preset (Table S1).
    #[arg(long, value_enum)]
    pub energy: Option<PresetArg>,
    /// Contraction of every particle in percent of its radius, −99 to 99 (negative expands).
    #[arg(long, value_name = "PERCENT", allow_hyphen_values = true)]
    pub contraction: Option<f64>,
    /// Quasi-static load steps, 1 to 1000.
    #[arg(long)]
    pub steps: Option<usize>,
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Stop each step when max |∂Π/∂x| is below this (> 0).
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// Worker threads for assembly (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress display on stderr.
    #[arg(long)]
    pub quiet: bool,
}

pub fn apply_overrides(s: &mut Scenario, a: &RunArgs) -> anyhow::Result<()> {
    if let Some(f) = a.mesh_scale {
        if !(f.is_finite() && (0.05..=20.0).contains(&f)) {
            return Err(input_error(format!(
                "--mesh-scale = {f} is out of range: allowed 0.05 to 20"
            )));
        }
        s.mesh.scale(f);
    }
    if let Some(d) = a.degree {
        s.discretisation.degree = match d {
            DegreeArg::P1 => fem::Degree::P1,
            DegreeArg::P2 => fem::Degree::P2,
        };
    }
    if let Some(e) = a.energy {
        s.material = scenarios::Material::of(e.preset());
    }
    if let Some(p) = a.contraction {
        if !(p.is_finite() && p > -99.0 && p < 99.0) {
            return Err(input_error(format!(
                "--contraction = {p} is out of range: allowed -99 to 99 (percent)"
            )));
        }
        s.set_contraction_percent(p);
    }
    if let Some(n) = a.steps {
        s.loading.steps = n;
    }
    if let Some(m) = a.method {
        s.solver.method = match m {
            MethodArg::PrCg => scenarios::MethodName::PrCg,
            MethodArg::HzCg => scenarios::MethodName::HzCg,
            MethodArg::Lbfgs => scenarios::MethodName::Lbfgs,
            MethodArg::TrustRegion => scenarios::MethodName::TrustRegion,
        };
    }
    if let Some(t) = a.tolerance {
        s.solver.gradient_tolerance = t;
    }
    if let Some(t) = a.threads {
        if t == 0 || t > 256 {
            return Err(input_error(format!(
                "--threads = {t} is out of range: allowed 1 to 256"
            )));
        }
    }
    s.validate().map_err(scenario_error)?;
    Ok(())
}

pub fn scenario_error(e: ScenarioError) -> anyhow::Error {
    if e.is_input() {
        input_error(e.chain())
    } else {
        anyhow::Error::from(e)
    }
}

/// Loads a preset name or a TOML file.
pub fn load(name_or_file: &str) -> anyhow::Result<Scenario> {
    let path = Path::new(name_or_file);
    if name_or_file.ends_with(".toml") || path.exists() {
        let text = std::fs::read_to_string(path).map_err(|e| {
            input_error(format!("cannot read scenario file {}: {e}", path.display()))
        })?;
        Scenario::parse_toml(&text).map_err(|e| input_error(format!("{}: {e}", path.display())))
    } else {
        preset(name_or_file).map_err(scenario_error)
    }
}

#[derive(Serialize)]
struct Summary<'a> {
    scenario: &'a str,
    energy: f64,
    energy_parts: fem::EnergyParts,
    iterations: usize,
    evaluations: usize,
    wall_time_s: f64,
    grad_inf_norm: f64,
    termination: &'a str,
    converged: bool,
    min_j: f64,
    max_density_ratio: f64,
    densified_below_j: f64,
    densified_area_fraction: f64,
    tether: bool,
    tethers: &'a [[usize; 2]],
    cells: usize,
    dofs: usize,
    degree: &'a str,
    contraction_percent: f64,
    centres: &'a [[f64; 2]],
    centre_displacements: &'a [[f64; 2]],
    centre_distance_change: Option<f64>,
    radial_bands: &'a [usize],
    ring_coverage: &'a [f64],
    steps: &'a [scenarios::StepRecord],
}

fn progress_printer(quiet: bool) -> impl FnMut(Event) {
    let start = Instant::now();
    move |e: Event| {
        if quiet {
            return;
        }
        let t = start.elapsed().as_secs_f64();
        let mut err = std::io::stderr().lock();
        let _ = match e {
            Event::Meshed {
                cells,
                vertices,
                unknowns,
                min_angle_deg,
            } => writeln!(
                err,
                "[{t:7.1}s] mesh: {cells} triangles, {vertices} vertices, min angle {min_angle_deg:.1}°; {unknowns} unknowns"
            ),
            Event::InitialGuess {
                iterations,
                evaluations,
            } => writeln!(
                err,
                "[{t:7.1}s] initial guess (polyconvex, contraction imposed): {iterations} iterations, {evaluations} evaluations"
            ),
            Event::StepStarted {
                step,
                steps,
                contraction_percent,
            } => {
                writeln!(
                    err,
                    "[{t:7.1}s] load step {step}/{steps}: contraction {contraction_percent:.1} %"
                )
            }
            Event::Iteration { step, state } if state.iteration % 100 == 0 => writeln!(
                err,
                "[{t:7.1}s]   step {step} iteration {:6}  evaluations {:6}  energy {:.10e}  max|grad| {:.2e}",
                state.iteration, state.evaluations, state.value, state.grad_inf_norm
            ),
            Event::Iteration { .. } => Ok(()),
            Event::StepFinished { step, record } => writeln!(
                err,
                "[{t:7.1}s] step {step} done: energy {:.10e}, {} iterations, {} evaluations, max|grad| {:.2e} ({})",
                record.energy,
                record.iterations,
                record.evaluations,
                record.grad_inf_norm,
                record.termination
            ),
        };
    }
}

/// Solves `s` and writes every output into the run directory. Returns the directory.
pub fn run_scenario(s: Scenario, a: &RunArgs) -> anyhow::Result<PathBuf> {
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&s.name));
    std::fs::create_dir_all(&out)
        .with_context(|| format!("cannot create output directory {}", out.display()))?;
    let solve = |parallelism| scenarios::solve(&s, parallelism, &mut progress_printer(a.quiet));
    let sol: Solution = match a.threads {
        Some(1) => solve(Parallelism::Serial),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .context("cannot start the thread pool")?
            .install(|| solve(Parallelism::Rayon)),
        None => solve(Parallelism::Rayon),
    }
    .map_err(scenario_error)?;
    let (fields, wells) = cell_fields(&sol);
    let analysis = analyse_fields(&sol, &fields, wells);
    let last = sol.steps.last().expect("at least one step");
    let degree = match sol.space.degree {
        fem::Degree::P1 => "p1",
        fem::Degree::P2 => "p2",
    };
    let summary = Summary {
        scenario: &s.name,
        energy: analysis.energy.total,
        energy_parts: analysis.energy,
        iterations: sol.iterations(),
        evaluations: sol.evaluations(),
        wall_time_s: sol.wall_time_s,
        grad_inf_norm: last.grad_inf_norm,
        termination: last.termination,
        converged: sol.steps.iter().all(|s| s.converged),
        min_j: analysis.min_j,
        max_density_ratio: analysis.max_density_ratio,
        densified_below_j: analysis.densified_below_j,
        densified_area_fraction: analysis.densified_area_fraction,
        tether: analysis.tether,
        tethers: &analysis.tethers,
        cells: analysis.cells,
        dofs: analysis.dofs,
        degree,
        contraction_percent: last.contraction_percent,
        centres: &analysis.centres,
        centre_displacements: &analysis.centre_displacements,
        centre_distance_change: analysis.centre_distance_change,
        radial_bands: &analysis.radial_bands,
        ring_coverage: &analysis.ring_coverage,
        steps: &sol.steps,
    };
    fem::io::write_fields(&out, "fields", &sol.mesh, &sol.space, &sol.u, &fields)?;
    write_atomically(&out.join("density.png"), |p| {
        crate::density_plot::write_density_png(p, &sol, &fields.density_ratio)
    })?;
    write_atomically(&out.join("history.csv"), |p| {
        let mut text = String::from("step,iteration,evaluations,energy,grad_inf_norm\n");
        for h in &sol.history {
            text.push_str(&format!(
                "{},{},{},{:.16e},{:.6e}\n",
                h.step, h.iteration, h.evaluations, h.energy, h.grad_inf_norm
            ));
        }
        std::fs::write(p, text).map_err(Into::into)
    })?;
    write_atomically(&out.join("scenario.toml"), |p| {
        std::fs::write(p, s.to_toml()).map_err(Into::into)
    })?;
    write_atomically(&out.join("summary.json"), |p| {
        std::fs::write(p, serde_json::to_string_pretty(&summary)? + "\n").map_err(Into::into)
    })?;
    for r in sol.steps.iter().filter(|r| !r.converged) {
        // Shown even with --quiet: the results are written, but they are not a minimiser.
        eprintln!(
            "warning: load step {} stopped by '{}' at max|grad| {:.2e} (tolerance {:.1e}); summary.json has converged = false",
            r.step, r.termination, r.grad_inf_norm, s.solver.gradient_tolerance
        );
    }
    if !a.quiet {
        eprintln!(
            "done in {:.1} s: energy {:.8e}, tether {}, densified area {:.2} %, max ρ/ρ0 {:.2}; outputs in {}",
            sol.wall_time_s,
            analysis.energy.total,
            if analysis.tether { "yes" } else { "no" },
            100.0 * analysis.densified_area_fraction,
            analysis.max_density_ratio,
            out.display()
        );
    }
    println!("{}", out.join("summary.json").display());
    Ok(out)
}
